"""Property-based fuzzing (hypothesis) of every parser a user or a network client can reach.

For OSC datagrams and messages, control messages, scores, presets, MIDI maps and MIDI
byte streams: no exception escapes other than the parser's own error type, nothing
out of range reaches the engine, and the engine's output stays finite.
"""

import math
import struct

import mido
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import singingbowl as sb
from singingbowl.params import BY_ID
from singingbowl.synth import commands as C
from singingbowl.synth.control import ControlError, parse
from singingbowl.synth.midi import MidiMapError, MidiMapper, load_midi_map
from singingbowl.synth.live.osc import OscControl
from singingbowl.synth.live.oscwire import OscParseError, parse_datagram
from singingbowl.synth.processor import Processor
from singingbowl.synth.offline.score import ScoreError, load_score

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

ADDRESSES = ["/bowl/0/force", "/bowl/*/speed", "/bowl/1/side", "/bowl/0/press", "/bowl/0/lift", "/bowl/0/strike",
             "/bowl/0/preset", "/bowl/0/puja", "/bowl/0/angle", "/listener", "/gain", "/panic", "/bowl/9/force",
             "/what", "/bowl/x/force", "/bowl/0"]
ARG = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**40, 2**40), st.booleans(),
                st.text(max_size=20), st.none(), st.binary(max_size=8))


def osc_string(text: bytes) -> bytes:
    return text + b"\x00" * (4 - len(text) % 4)


@st.composite
def osc_messages(draw):
    address = draw(st.sampled_from(ADDRESSES))
    tags, payload = ",", b""
    for _ in range(draw(st.integers(0, 4))):
        kind = draw(st.sampled_from("ifsb"))
        if kind == "i":
            tags, payload = tags + "i", payload + struct.pack(">i", draw(st.integers(-2**31, 2**31 - 1)))
        elif kind == "f":
            tags, payload = tags + "f", payload + struct.pack(">f", draw(st.floats(width=32)))
        elif kind == "s":
            tags, payload = tags + "s", payload + osc_string(draw(st.binary(max_size=12)).replace(b"\x00", b""))
        else:
            blob = draw(st.binary(max_size=12))
            tags, payload = tags + "b", payload + struct.pack(">i", len(blob)) + blob + b"\x00" * (-len(blob) % 4)
    return osc_string(address.encode()) + osc_string(tags.encode()) + payload


@st.composite
def datagrams(draw, depth=0):
    if depth < 3 and draw(st.booleans()):
        elements = draw(st.lists(datagrams(depth=depth + 1), max_size=3))
        out = b"#bundle\x00" + struct.pack(">Q", draw(st.sampled_from([1, 0, 2**63])))
        for e in elements:
            size = draw(st.sampled_from([len(e), len(e), -4, 0, len(e) + 4, 2**31 - 1]))
            out += struct.pack(">i", size) + e
        return out
    data = draw(osc_messages())
    if draw(st.booleans()):  # damage it
        data = bytearray(data)
        for _ in range(draw(st.integers(1, 3))):
            if data:
                data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
        data = bytes(data)
    return data


@pytest.fixture(scope="module")
def instrument():
    p = Processor(voices=2)
    p.prepare(48000.0, 256)
    return p


def engine_is_sane(p):
    a = p.pool.arrays
    assert np.all(np.isfinite(a.ctrl)) and np.all(np.isfinite(a.states))
    force = BY_ID["force"]
    assert np.all((a.ctrl[:, C.K_FORCE_T] >= force.minimum) & (a.ctrl[:, C.K_FORCE_T] <= force.maximum))
    speed = BY_ID["speed"]
    assert np.all(np.abs(a.ctrl[:, C.K_SPEED_T]) <= speed.maximum)
    out = p.pool.render(64)
    assert np.all(np.isfinite(out))


@FUZZ
@given(st.lists(st.one_of(datagrams(), st.binary(max_size=64)), max_size=8))
def test_osc_datagrams(instrument, data):
    osc = OscControl(instrument, port=0)
    try:
        for d in data:
            try:
                parse_datagram(d)
            except OscParseError:
                pass
            osc.handle_datagram(d)  # never raises
        osc.drain()  # never raises
        assert osc.rejected["internal_error"] == 0
    finally:
        osc.sock.close()
    engine_is_sane(instrument)


@FUZZ
@given(st.sampled_from(ADDRESSES), st.lists(ARG, max_size=4))
def test_control_messages(instrument, address, args):
    try:
        actions = parse(address, args, instrument.n_voices)
    except ControlError:
        return
    from singingbowl.params import BY_ID
    from singingbowl.synth.events import PANIC, Event

    assert actions, (address, args)  # a message that parses does something
    for event in actions:
        assert isinstance(event, Event), event
        if event.pid == PANIC:
            assert event.voice is None and event.value is None
            continue
        info = BY_ID[event.pid]
        if info.per_voice:
            assert 0 <= event.voice < instrument.n_voices, event
        else:
            assert event.voice is None, event
        if info.taper == "choice" and event.pid in ("bowl", "puja"):
            assert isinstance(event.value, str) and event.value, event
        else:  # a number in the table's range (side and contact as numbers too)
            assert isinstance(event.value, float) and info.minimum <= event.value <= info.maximum, event
    try:
        instrument.send(address, *args)
    except sb.PresetError:
        pass
    engine_is_sane(instrument)


TOML_VALUE = st.one_of(st.integers(-10**6, 10**6).map(str), st.floats(allow_nan=False).map(repr),
                       st.text(max_size=10).map(lambda s: '"' + s.replace("\\", "").replace('"', "") + '"'),
                       st.just("true"), st.just("[1, 2]"), st.just('["inacio-bowl2"]'), st.just("nan"),
                       st.just("inf"))


@st.composite
def toml_documents(draw, tables, keys):
    lines = []
    for table in draw(st.lists(st.sampled_from(tables), max_size=3)):
        lines.append(f"[{table}]" if not table.startswith("[") else table)
        for key in draw(st.lists(st.sampled_from(keys), max_size=6)):
            lines.append(f"{key} = {draw(TOML_VALUE)}")
    text = "\n".join(lines)
    if draw(st.booleans()):
        text = draw(st.sampled_from(["\ufeff", "", "\x00", "= =\n"])) + text
    return text


@FUZZ
@given(toml_documents(["score", "[event]]", "[event]", "scor"],
                      ["duration_s", "voices", "bowl", "time_s", "address", "value", "args", "ramp_s", "x"]))
def test_scores(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("score") / "s.toml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        score = load_score(path)
    except ScoreError:
        return
    assert 0 < score.duration_s <= 3600 and 1 <= score.voices <= 64


@FUZZ
@given(toml_documents(["bowl", "modes", "play", "puja"],
                      ["schema_version", "name", "diameter_m", "mass_kg", "wall_thickness_m", "orders",
                       "frequency_hz", "frequency_a_hz", "damping_ratio", "force_n", "puja", "mu_s", "mu_d"]))
def test_presets(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("preset") / "p.toml"
    path.write_text(("schema_version = 2\n" if "schema" not in text else "") + text, encoding="utf-8",
                    errors="surrogatepass")
    for load in (sb.load_bowl, sb.load_puja):
        try:
            load(path)
        except sb.PresetError:
            pass


@FUZZ
@given(toml_documents(["midi"], ["channel", "mode", "bank", "force_min_n", "force_max_n", "split_velocity",
                                 "angle_cc", "tuning_a4_hz", "rub_speed_m_per_s", "puja", "x"]))
def test_midi_maps(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("map") / "m.toml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        m = load_midi_map(path)
    except (MidiMapError, sb.PresetError):
        return
    assert 0 <= m.force_min_n <= m.force_max_n <= BY_ID["force"].maximum


@FUZZ
@given(st.lists(st.binary(min_size=1, max_size=4), max_size=40))
def test_midi_byte_streams(instrument, chunks):
    mapper = MidiMapper(instrument)
    bad_before = int(instrument.pool.stats[C.S_BAD_COMMANDS])
    parser = mido.Parser()
    for chunk in chunks:
        parser.feed(chunk)
    for msg in parser:
        mapper.handle(msg)  # mapped and posted by the compiled map
    for chunk in chunks:  # and the raw bytes, whatever they are
        mapper.feed(*(list(chunk) + [0, 0])[:3])
    instrument.pool.render(64)
    assert instrument.pool.stats[C.S_BAD_COMMANDS] == bad_before, "what the map makes is always valid"
    engine_is_sane(instrument)
