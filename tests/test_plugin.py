"""The plugin: the compiled block as LV2 / VST3 / CLAP, played in real hosts.

Built once per session with Debian's DPF (``dpf-source``) and g++ (skipped with the
reason when they are missing; ``.ci/run`` installs them). The VST3 runs in
pedalboard (JUCE's VST3 hosting) and must sound as ``singingbowl render --midi``
of the same clip, sample for sample.

A host quirk the clips work around: JUCE's VST3 host (pedalboard) turns MIDI
controllers into VST3 parameter changes at the first sample of its block (VST3
carries no MIDI CC events; DPF itself honours a change's sample offset), so the
clips move controllers only on samples that start a host block (multiples of
12800 samples: 50 ticks of the file at 48 kHz and every block size used here), and
never on the sample of a note, and the two bytes of a 14-bit controller in different host
blocks (two changes in one block reach the plugin in the host's order of parameters, not
the file's: LSB before MSB gives another force). Notes arrive at their exact frame. (The quirk
reported with pedalboard 0.9.26, a clip's first note-on put at frame 0, is not
seen with this plugin: a lone note at 0.5 s starts at sample 24000.)
"""

import gc
import os
import shutil
import subprocess
import sys
from pathlib import Path

import mido
import numpy as np
import pytest
import soundfile as sf

from singingbowl.synth.cli import main

ROOT = Path(__file__).resolve().parents[1]

FS = 48000
TICKS_PER_S = 960  # 480 ticks a beat at 120 bpm
CC_STEP = 256  # ticks between the samples where a controller may move (12800 samples)
VOICES = 16


def _dpf_missing():
    from singingbowl.synth.plugin.builder import PluginBuildError, check_tools

    try:
        check_tools()
    except PluginBuildError as exc:
        return str(exc)
    return None


@pytest.fixture(scope="session")
def plugins(tmp_path_factory):
    """The plugins, built once (about 30 s)."""
    reason = _dpf_missing()
    if reason:
        pytest.skip(reason)
    from singingbowl.synth.plugin.builder import build

    out = tmp_path_factory.mktemp("plugins")
    # native: the CPU level play and render run at here, so that the plugin sounds as render bit for bit
    return build(out, voices=VOICES, cpu="native", log=lambda text: None)


@pytest.fixture(scope="session")
def pedalboard():
    return pytest.importorskip("pedalboard", reason="pip install pedalboard (a VST3 host) to test the VST3")


@pytest.fixture(scope="session")
def vst3(plugins, pedalboard):
    """One instance of the VST3, loaded once: pedalboard (JUCE) takes about 25 s to list the 2080
    hidden parameters through which DPF's VST3 receives MIDI controllers (16 channels x 130).

    Released in the fixture's teardown, inside the test session: what DPF prints when JUCE unloads it
    ("asked to delete component while ... still active") is then captured with the tests, not printed
    after pytest's summary when the interpreter exits."""
    instance = pedalboard.load_plugin(str(plugins["vst3"]))
    yield instance
    del instance
    gc.collect()


def clip_events():
    """A 20 s performance: (tick, bytes). Strikes, rubs, CC 1 and CC 2 moves, sustain, a side switch."""
    cc = lambda k: k * CC_STEP  # a controller's tick
    ev = [
        (0, [0x90, 62, 100]),  # strike
        (120, [0x90, 55, 30]),  # rub
        (cc(2), [0xB0, 1, 100]), (cc(3), [0xB0, 33, 40]),  # 14-bit force: MSB, then LSB
        (700, [0x90, 69, 40]),  # rub
        (cc(4), [0xB0, 2, 90]),  # speed
        (cc(5), [0xB0, 64, 127]),  # sustain down
        (1500, [0x80, 55, 0]),  # note off while sustained: keeps rubbing
        (2000, [0x90, 74, 110]),  # strike
        (cc(9), [0xB0, 4, 100]),  # rub inside: the rubbing voices go round to the inside
        (cc(12), [0xB0, 64, 0]),  # sustain up: 55 lifts
        (cc(15), [0xB0, 4, 0]),  # back outside
        (4200, [0x90, 50, 120]),  # strike
        (cc(18), [0xB0, 1, 20]),  # lighter
        (cc(22), [0xD0, 90]),  # channel pressure: force
        (6500, [0x80, 69, 0]),  # lift
        (7000, [0x90, 45, 35]),  # rub a large bowl
        (cc(31), [0xB0, 2, 127]),  # faster
        (9000, [0x90, 66, 90]),  # strike
        (11000, [0x80, 45, 0]),
        (12500, [0x90, 58, 100]),
        (14000, [0x90, 60, 25]),
        (17500, [0x80, 60, 0]),
    ]
    return sorted(ev, key=lambda e: e[0])


def write_clip(path, events):
    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    track.append(mido.MetaMessage("set_tempo", tempo=500000, time=0))
    last = 0
    for tick, data in events:
        msg = mido.Message.from_bytes(data)
        track.append(msg.copy(time=tick - last))
        last = tick
    mid.save(path)
    return path


def rendered(tmp_path, events, seconds, rate=FS, name="ref", midi_map=None, options=()):
    """``singingbowl render --midi`` of the clip, channels x samples (``midi_map``: the [midi] table of a
    map file, as TOML lines; ``options``: more of render's options)."""
    clip = write_clip(tmp_path / f"{name}.mid", events)
    wav = tmp_path / f"{name}.wav"
    extra = list(options)
    if midi_map:
        (tmp_path / f"{name}-map.toml").write_text("[midi]\n" + "\n".join(midi_map) + "\n")
        extra += ["--midi-map", str(tmp_path / f"{name}-map.toml")]
    assert main(["render", str(wav), "--midi", str(clip), "--voices", str(VOICES), "--seconds", str(seconds),
                 "--tail", "0", "--sample-rate", str(rate), "--no-progress", *extra]) == 0
    audio, fs = sf.read(wav, dtype="float32", always_2d=True)
    return audio.T


def hosted(plugin, events, seconds, rate=FS, block=512):
    # the sample render --midi puts it on (rounded), a quarter sample late: pedalboard truncates a time
    midi = [(bytes(data), (round(tick * rate / TICKS_PER_S) + 0.25) / rate) for tick, data in events]
    return plugin(midi, duration=seconds, sample_rate=rate, num_channels=2, buffer_size=block, reset=True)


def db_re_peak(a, ref, rate=96000):
    """The largest difference re the reference's peak, dB, leaving out the render's last 10 ms at ``rate``
    (its fade; by default at 96 kHz, which covers every lower rate)."""
    n = min(a.shape[1], ref.shape[1]) - int(0.010 * rate) - 1
    diff = np.abs(a[:, :n].astype(np.float64) - ref[:, :n]).max()
    return 20 * np.log10(max(diff, 1e-30) / np.abs(ref).max())


def _plugin_doc():
    import importlib.util

    spec = importlib.util.spec_from_file_location("plugin_doc", ROOT / "tools" / "plugin_doc.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_plugin_page_is_made_from_the_code():
    """docs/plugin.md's parameters, defaults, rates and sizes are the code's (its symbols: the test below)."""
    doc = _plugin_doc()
    current = (ROOT / "docs" / "plugin.md").read_text()
    assert doc.page(doc.symbols_on_page(current)) == current, "run python tools/plugin_doc.py"
    from singingbowl.synth.midi import MidiBank
    from singingbowl.synth.plugin.params import plugin_parameters

    for pid, name, unit, lo, hi, default, what, labels in plugin_parameters(MidiBank()):
        assert f"| {name} (`{pid}`) |" in current and f"| {default:g} |" in current, pid


def test_the_dsp_object_needs_only_libm(tmp_path):
    """The compiled block, voices, kernel and MIDI map as one object: it calls libm and
    libc's memory copies, and nothing else (no allocator, no lock, no Python, no Numba runtime)."""
    reason = _dpf_missing()
    if reason and "nm" in reason:
        pytest.skip(reason)
    from singingbowl.synth.plugin.builder import ALLOWED_SYMBOLS, dsp_object, undefined_symbols

    obj = tmp_path / "dsp.o"
    needed = dsp_object(obj)
    assert needed == undefined_symbols(obj)
    # docs/plugin.md lists what the object needs (tools/plugin_doc.py writes it from a build)
    assert _plugin_doc().symbols_on_page((ROOT / "docs" / "plugin.md").read_text()) == needed, \
        "run python tools/plugin_doc.py"
    assert set(needed) <= ALLOWED_SYMBOLS, needed
    for bad in ("malloc", "free", "calloc", "realloc", "pthread_mutex_lock", "NRT_Allocate", "PyGILState_Ensure",
                "numba_gil_ensure", "PyErr_WriteUnraisable"):
        assert bad not in needed
    defined = subprocess.run(["nm", "--defined-only", str(obj)], capture_output=True, text=True).stdout
    exported = sorted(line.split()[-1] for line in defined.splitlines() if " T " in line)
    assert exported == ["sb_midi_numba", "sb_param_numba", "sb_rate_numba", "sb_render_numba", "sb_room_numba",
                        "sb_view_numba"], exported
    # the default level, x86-64-v3: AVX2 and FMA, no AVX-512
    if shutil.which("objdump"):
        code = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(obj)], capture_output=True, text=True).stdout
        assert "%ymm" in code and "%zmm" not in code


def test_the_plugin_refuses_a_cpu_it_was_not_built_for():
    """The generated check (sb_cpu_missing) names the first requirement of the object this CPU lacks, and
    none where it has them all: compiled with g++ for each level and for a native build, against what
    /proc/cpuinfo says of this CPU (the shell then stays silent and says why instead of dying on an illegal
    instruction)."""
    import tempfile

    from singingbowl.synth.plugin.builder import cpu_check_code, cpu_requirements

    if shutil.which("g++") is None or not Path("/proc/cpuinfo").exists():
        pytest.skip("needs g++ and /proc/cpuinfo")
    flags = set(Path("/proc/cpuinfo").read_text().split("flags\t\t: ", 1)[1].splitlines()[0].split())
    v2 = {"pni", "ssse3", "sse4_1", "sse4_2", "popcnt"}  # cpuinfo's names (SSE3 is "pni")
    v3 = v2 | {"avx", "avx2", "fma", "bmi1", "bmi2", "f16c", "movbe"}
    v4 = v3 | {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"}
    expect = {"x86-64-v2": v2 <= flags, "x86-64-v3": v3 <= flags, "x86-64-v4": v4 <= flags, "native": True}
    with tempfile.TemporaryDirectory() as tmp:
        for level, ok in expect.items():
            source = Path(tmp) / "check.cpp"
            code = cpu_check_code(level) if level != "x86-64-v4" else cpu_check_code("x86-64-v2").replace(
                "x86-64-v2", "x86-64-v4")
            source.write_text("#include <cstdio>\n" + code + "\nint main() { const char* m = sb_cpu_missing(); "
                              "std::printf(\"%s\", m ? m : \"\"); return 0; }\n")
            subprocess.run(["g++", "-o", str(Path(tmp) / "check"), str(source)], check=True)
            missing = subprocess.run([str(Path(tmp) / "check")], capture_output=True, text=True).stdout
            assert (missing == "") == ok, (level, missing, ok)
    assert cpu_requirements("x86-64-v3") == ["x86-64-v3"] and "sse2" in cpu_requirements("native")


@pytest.mark.slow
@pytest.mark.parametrize("block", [512, 256])
def test_vst3_in_pedalboard_sounds_as_render_midi(tmp_path, vst3, block):
    """20 s of strikes, rubs, controllers, sustain and a side switch: the VST3 in a host equals
    ``render --midi`` of the same file to -100 dB re peak (here: bit for bit), at two block sizes."""
    events = clip_events()
    ref = rendered(tmp_path, events, 20.0)
    out = hosted(vst3, events, 20.0, block=block)
    assert out.shape == ref.shape
    assert np.abs(ref).max() > 0.05, "the clip sounds"
    assert db_re_peak(out, ref) < -100.0, f"{db_re_peak(out, ref):.1f} dB"


@pytest.mark.slow
def test_blocks_of_any_size_and_one_frame(tmp_path, vst3):
    """Host blocks of 1, 7 and 1500 frames (beyond the block's own 1024) give the same samples."""
    events = [(0, [0x90, 62, 100]), (100, [0x90, 55, 30]), (300, [0x80, 55, 0])]
    ref = rendered(tmp_path, events, 0.6)
    for block in (1, 7, 1500):
        assert db_re_peak(hosted(vst3, events, 0.6, block=block), ref) < -100.0, block


@pytest.mark.slow
@pytest.mark.parametrize("rate", [22050, 32000, 44100, 96000, 176400, 192000])
def test_any_sample_rate_sounds_as_render_midi(tmp_path, vst3, rate):
    """The plugin is baked at one rate and computes its rows for the host's at activation: at each rate
    it equals ``render --sample-rate`` of it (here: bit for bit)."""
    events = [(0, [0x90, 62, 100]), (210, [0x90, 57, 30]), (750, [0x80, 57, 0])]  # no sample half-way
    ref = rendered(tmp_path, events, 1.0, rate=rate)
    out = hosted(vst3, events, 1.0, rate=rate)
    assert np.abs(ref).max() > 0.05 and db_re_peak(out, ref, max(rate, 96000)) < -100.0


@pytest.mark.slow
def test_the_rows_at_a_rate_are_those_python_prepares():
    """What the plugin computes at activation (:func:`~singingbowl.synth.plugin.dsp.at_rate`, here called
    from Python) from the instrument baked at 48 kHz is, array for array and bit for bit, the instrument
    that Python prepares at that rate (for ``play`` and ``render``); a rate outside the range is refused and
    leaves the arrays as they were."""
    from singingbowl.synth.arrays import BLOCK_ARRAYS, BlockArrays
    from singingbowl.synth.plugin import dsp
    from singingbowl.synth.plugin.builder import BAKED_RATE, instrument_at

    names = [row[0] for row in BLOCK_ARRAYS] + [row[0] for row in dsp.MAP_ARRAYS]
    index = {name: k for k, name in enumerate(row[0] for row in dsp.MAP_ARRAYS)}
    block0, maps0, _ = instrument_at(BAKED_RATE, 2)

    def at(rate):
        block, maps = [x.copy() for x in block0], [x.copy() for x in maps0]
        got = dsp.at_rate(BlockArrays(*block), *(maps[index[k]] for k in (
            "cfg", "p_desc", "p_audible", "bank_modal", "bank_orders", "pair_params")), float(rate))
        return got, block + maps

    for rate in (22050.0,):  # (every rate is played against render in the host: the test above)
        got, arrays = at(rate)
        assert got == 0
        block, maps, _ = instrument_at(rate, 2)
        for name, x, y in zip(names, arrays, block + maps):
            assert np.array_equal(x, y, equal_nan=True), (rate, name)
        assert not np.array_equal(arrays[names.index("coefs")], block0[names.index("coefs")])
    got, arrays = at(400000.0)
    assert got == -1
    for name, x, y in zip(names, arrays, block0 + maps0):
        assert np.array_equal(x, y, equal_nan=True), name


def _binaries(plugins):
    return [next(plugins["lv2"].glob("*.so")), plugins["clap"],
            next((plugins["vst3"] / "Contents").glob("*/singingbowl.so"))]


def test_lv2_validate_finds_no_error(plugins):
    """The LV2 bundle's TTL against the LV2 specifications (lv2_validate, from lv2-dev; it needs sordi)."""
    if shutil.which("lv2_validate") is None or shutil.which("sordi") is None:
        pytest.skip("lv2_validate or sordi is missing: apt-get install lv2-dev sordi")
    ttls = sorted(str(p) for p in plugins["lv2"].glob("*.ttl"))
    done = subprocess.run(["lv2_validate", *ttls], capture_output=True, text=True, timeout=120)
    report = done.stdout + done.stderr
    assert "Found 0 errors" in report, report[-3000:]


def test_the_binaries_carry_no_build_path(plugins):
    """The temporary build folder (DPF's assertions name their files) is mapped out of the binaries."""
    for path in _binaries(plugins):
        data = path.read_bytes()
        assert b"singingbowl-plugin-" not in data and b"/tmp/" not in data, path


def test_the_patches_of_dpf_apply_to_this_dpf():
    """Each change the build makes to DPF's VST3 and CLAP wrappers finds its text (or DPF has it already)."""
    from singingbowl.synth.plugin.builder import DPF_PATCHES, DPF_PATH

    for name, patches in DPF_PATCHES.items():
        source = DPF_PATH / name
        if not source.exists():
            pytest.skip("DPF is missing: apt-get install dpf-source")
        text = source.read_text()
        for old, new, why in patches:
            assert old in text or new in text, why


def test_lv2_bundle_lists_its_ports_and_parameters_with_units(plugins, tmp_path):
    from singingbowl.synth.plugin.builder import lv2_binary

    if shutil.which("lv2info") is None:
        pytest.skip("lv2info is missing: apt-get install lilv-utils")
    folder = tmp_path / "lv2"
    shutil.copytree(plugins["lv2"], folder / "singingbowl.lv2")
    env = dict(os.environ, LV2_PATH=str(folder))
    listed = subprocess.run(["lv2ls"], env=env, capture_output=True, text=True).stdout
    assert "urn:singingbowl:instrument" in listed
    info = subprocess.run(["lv2info", "urn:singingbowl:instrument"], env=env, capture_output=True, text=True).stdout
    main_ttl = plugins["lv2"] / lv2_binary(True).replace(".so", ".ttl")  # the plugin's (built with its window)
    assert "lv2:InstrumentPlugin" in main_ttl.read_text()
    for symbol in ("force", "speed", "side", "contact_angle", "gain", "mic", "mic_distance", "mic_height",
                   "mic_azimuth", "reference_pitch", "room", "room_level"):
        assert f"Symbol:      {symbol}" in info, symbol
    ttl = main_ttl.read_text()
    for unit in ('unit:symbol "N"', 'unit:symbol "m/s"', "unit:unit unit:db", 'unit:symbol "deg"'):
        assert unit in ttl, unit
    assert "Has latency:       no" in info


def test_the_plugin_binaries_need_no_python(plugins):
    from singingbowl.synth.plugin.builder import undefined_symbols

    for path in _binaries(plugins):
        needed = undefined_symbols(path)
        assert not [s for s in needed if s.startswith(("Py", "_Py", "NRT_", "numba_"))], path


def test_build_says_what_to_install_when_dpf_is_missing(tmp_path, capsys, monkeypatch):
    import singingbowl.synth.plugin.builder as plugin

    monkeypatch.setattr(plugin, "DPF_PATH", tmp_path / "no-dpf")
    assert main(["plugin", "build", "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "apt-get install dpf-source" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_jalv_plays_the_lv2_on_a_jack_server_in_tune(plugins, jack_server, tmp_path):
    """jalv (an LV2 host) runs the plugin on a private JACK dummy server; a JACK client sends a
    soft note 69 (a rub) on jalv's MIDI input and records its output: it sings A4 within 3 cents."""
    import time

    import jack

    from singingbowl.analysis import heard_pitch

    if shutil.which("jalv") is None:
        pytest.skip("jalv is missing: apt-get install jalv")
    folder = tmp_path / "lv2"
    shutil.copytree(plugins["lv2"], folder / "singingbowl.lv2")
    env = dict(os.environ, LV2_PATH=str(folder), JACK_DEFAULT_SERVER=jack_server.name)
    host = subprocess.Popen(["jalv", "-x", "-n", "sbjalv", "urn:singingbowl:instrument"], stdin=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)  # stdin kept open
    seconds = 7.0
    recorded = np.zeros((2, int(seconds * FS) + 4096), dtype=np.float32)
    state = {"pos": 0, "send": None, "recording": False}
    client = jack.Client("sb-keys", servername=jack_server.name, no_start_server=True)
    keys = client.midi_outports.register("keys")
    ears = [client.inports.register(f"ear{c}") for c in (0, 1)]

    @client.set_process_callback
    def process(frames):
        keys.clear_buffer()
        if state["send"] is not None:
            keys.write_midi_event(0, state["send"])
            state["send"] = None
            state["recording"] = True
        if state["recording"]:
            pos = state["pos"]
            n = min(frames, recorded.shape[1] - pos)
            for c, port in enumerate(ears):
                recorded[c, pos:pos + n] = port.get_array()[:n]
            state["pos"] = pos + n

    try:
        deadline = time.monotonic() + 10
        while not client.get_ports("sbjalv:", is_audio=True, is_output=True) and time.monotonic() < deadline:
            assert host.poll() is None, "jalv exited"
            time.sleep(0.1)
        client.activate()
        outs = client.get_ports("sbjalv:", is_audio=True, is_output=True)
        midi_in = client.get_ports("sbjalv:", is_midi=True, is_input=True)
        assert len(outs) == 2 and midi_in, (outs, midi_in)
        client.connect(keys, midi_in[0])
        for port, ear in zip(outs, ears):
            client.connect(port, ear)
        time.sleep(0.3)
        state["send"] = bytes([0x90, 69, 40])
        deadline = time.monotonic() + seconds + 10
        while state["pos"] < int(seconds * FS) and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        client.deactivate()
        client.close()
        host.stdin.close()
        host.terminate()
        host.wait(timeout=10)
    audio = recorded[:, :state["pos"]].astype(np.float64)
    assert audio.shape[1] >= int(seconds * FS) * 0.9 and np.abs(audio).max() > 1e-3, "the note sounds"
    heard = heard_pitch(audio[:, int(4 * FS):], FS, 440 * 2 ** (-3 / 12), 440 * 2 ** (3 / 12))
    assert abs(1200 * np.log2(heard / 440.0)) < 3.0, heard


@pytest.mark.slow
def test_host_parameters_gain_and_side(vst3):
    """Automation reaches the instrument: the gain parameter scales the output (smoothed, then
    exact), and the side parameter moves the rub inside, where the bowl does not sing."""
    strike = [(bytes([0x90, 62, 100]), 0.0)]
    rub = [(bytes([0x90, 62, 30]), 0.0)]
    # pedalboard sets a value to its parameter's step grid (-12.0 becomes -11.984): the defaults are
    # put back as the raw (normalised) values they had, or every later test would play 0.016 dB louder
    saved = {name: vst3.parameters[name].raw_value for name in ("gain_db", "side")}
    try:
        loud = vst3(strike, duration=1.0, sample_rate=FS, num_channels=2, reset=True)
        vst3.gain_db = -18.0
        soft = vst3(strike, duration=1.0, sample_rate=FS, num_channels=2, reset=True)
        tail = slice(int(0.1 * FS), None)
        assert np.allclose(soft[:, tail], loud[:, tail] * 10 ** (-6 / 20), rtol=1e-4, atol=1e-7)
        vst3.gain_db = -12.0
        outside = vst3(rub, duration=6.0, sample_rate=FS, num_channels=2, reset=True)
        vst3.side = True
        inside = vst3(rub, duration=6.0, sample_rate=FS, num_channels=2, reset=True)
        late = slice(int(4 * FS), None)
        level = lambda a: np.sqrt(np.mean(a[:, late].astype(np.float64) ** 2))
        assert level(outside) > 0.01 and level(inside) < 0.05 * level(outside), (level(outside), level(inside))
    finally:
        for name, raw in saved.items():
            vst3.parameters[name].raw_value = raw


class _Settings:
    """Host parameters set for a test, by raw (normalised) value, and put back as they were: the VST3 instance
    is the session's."""

    def __init__(self, plugin, **raw):
        self.plugin, self.raw = plugin, raw

    def __enter__(self):
        self.saved = {name: self.plugin.parameters[name].raw_value for name in self.raw}
        for name, value in self.raw.items():
            self.plugin.parameters[name].raw_value = value
        return self.plugin

    def __exit__(self, *exc):
        for name, value in self.saved.items():
            self.plugin.parameters[name].raw_value = value


def _raw(pid, value):
    """A parameter's normalised value (VST3) for ``value`` in its unit."""
    from singingbowl.synth.midi import MidiBank
    from singingbowl.synth.plugin.params import CHOICES, PLUGIN_PARAMETERS

    _, _, _, lo, hi, _, _ = next(row for row in PLUGIN_PARAMETERS if row[0] == pid)
    if pid in CHOICES:
        hi = len(CHOICES[pid](MidiBank())) - 1
    return (value - lo) / (hi - lo)


BOWL_CLIP = [(0, [0x90, 50, 100]), (150, [0x90, 57, 30]), (700, [0x80, 57, 0]), (900, [0x90, 66, 20]),
             (1400, [0x90, 62, 110])]


@pytest.mark.slow
@pytest.mark.parametrize("pid, value, midi_map, options", [
    ("bowl", "inacio-bowl1", ['bowl = "inacio-bowl1"'], ()),
    ("bowl", "scaled-600", ['bowl = "scaled-600"'], ()),
    ("puja", "felt", ['puja = "felt"'], ()),
    ("puja", "rigid", ['puja = "rigid"'], ()),
    ("split_velocity", 25, ["split_velocity = 25"], ()),
    ("split_velocity", 120, ["split_velocity = 120"], ()),
    ("force", 1.5, ["rub_force_n = 1.5"], ()),
    ("force", 6.0, ["rub_force_n = 6.0"], ()),
    ("speed", 0.15, ["rub_speed_m_per_s = 0.15"], ()),
    ("speed", 0.6, ["rub_speed_m_per_s = 0.6"], ()),
    ("gain", -30.0, None, ("--gain-db", "-30")),
    ("gain", 0.0, None, ("--gain-db", "0")),
    ("mic", "ab", None, ("--mic", "ab")),
    ("mic", "xy", None, ("--mic", "xy")),
    ("mic_distance", 3.5, None, ("--mic-distance", "3.5")),
    ("mic_height", -0.25, None, ("--mic-height", "-0.25")),
    ("mic_azimuth", -40.0, None, ("--mic-azimuth", "-40")),
    ("reference_pitch", 432.0, None, ("--reference-pitch", "432")),
    ("reference_pitch", 466.0, ['reference_pitch_hz = 466.0'], ()),
    ("side", 1.0, None, ()),  # render: the clip with CC 4 = 127 first (the map's side controller)
    # angles whose normalised values are exact in single precision (a rub is sensitive to the last bit)
    ("contact_angle", 90.0, ["contact_angle_deg = 90.0"], ()),
    ("contact_angle", -90.0, ["contact_angle_deg = -90.0"], ()),
    ("mic", "nos", None, ("--mic", "nos")),
    ("mic_distance", 0.4, None, ("--mic-distance", "0.4")),
    ("room", "small", None, ("--room", "small")),
    ("room", "hall", None, ("--room", "hall")),
    ("room,room_level", ("hall", -9.0), None, ("--room", "hall", "--room-level-db", "-9")),
    ("room,room_level", ("small", 6.0), None, ("--room", "small", "--room-level-db", "6")),
])
def test_each_parameter_means_in_the_plugin_what_it_means_in_render(tmp_path, vst3, pid, value, midi_map, options):
    """A host parameter at a value sounds as ``render --midi`` with the same setting (the map's key or
    render's option; the third value of each is its default, which every other test plays): strikes and
    rubs on a clip, within -100 dB re peak."""
    from singingbowl.synth.midi import MidiBank
    from singingbowl.synth.plugin.params import CHOICES, PLUGIN_PARAMETERS

    settings = {}  # "a,b" with (value of a, value of b): parameters set together
    for one, v in zip(pid.split(","), value if isinstance(value, tuple) else (value,)):
        if one in CHOICES:
            v = CHOICES[one](MidiBank()).index(v)
        title = next(row[1] for row in PLUGIN_PARAMETERS if row[0] == one)
        settings[next(key for key, p in vst3.parameters.items() if p.name == title)] = _raw(one, v)
    clip = ([(0, [0xB0, 4, 127])] if pid == "side" else []) + BOWL_CLIP
    ref = rendered(tmp_path, clip, 1.6, midi_map=midi_map, options=options)
    with _Settings(vst3, **settings):
        out = hosted(vst3, BOWL_CLIP, 1.6)
    assert np.abs(ref).max() > 0.01
    assert db_re_peak(out, ref) < -100.0, f"{pid} = {value}: {db_re_peak(out, ref):.1f} dB"


@pytest.mark.slow
def test_the_presets_the_host_lists_play_as_their_settings_in_render(tmp_path, vst3, plugins):
    """The host lists the keyboard bank, each bank bowl on every key and the factory playing presets (VST3
    programs; LV2 presets in the bundle); choosing one plays as ``render --midi`` with its settings: a bowl
    on every key (the map's bowl), and a playing preset's bowl, puja, side, force and speed."""
    from singingbowl.presets import available, load_playing
    from singingbowl.synth.midi import MidiBank

    bank = MidiBank()
    program = vst3.parameters["current_program"]
    names = program.valid_values
    assert names[0] == "Keyboard bank" and names[1:len(bank.choices)] == [f"{b} on every key"
                                                                          for b in bank.choices[1:]]
    assert names[len(bank.choices):] == available("playing")
    gentle = load_playing("gentle-internal-rub")
    cases = [("inacio-bowl3 on every key", BOWL_CLIP, ['bowl = "inacio-bowl3"']),
             ("gentle-internal-rub", [(0, [0xB0, 4, 127])] + BOWL_CLIP[1:4],  # inside: CC 4 in render
              [f'bowl = "{gentle["bowl"]}"', f'puja = "{gentle["puja"]}"', f"rub_force_n = {gentle['force_n']}",
               f"rub_speed_m_per_s = {gentle['speed_m_per_s']}"])]
    saved = {key: p.raw_value for key, p in vst3.parameters.items() if not key.startswith("midi_")}
    try:
        for k, (preset, clip, midi_map) in enumerate(cases):
            ref = rendered(tmp_path, clip, 2.5, name=f"preset{k}", midi_map=midi_map)
            vst3.current_program = preset
            out = hosted(vst3, [e for e in clip if e[1][0] != 0xB0], 2.5)
            assert np.abs(ref).max() > 0.001 and db_re_peak(out, ref) < -100.0, (preset, db_re_peak(out, ref))
    finally:
        for key, raw in saved.items():
            vst3.parameters[key].raw_value = raw
    ttl = (plugins["lv2"] / "manifest.ttl").read_text()
    assert ttl.count("a pset:Preset") == len(names)
    assert 'rdfs:label "gentle-internal-rub"' in ttl


def test_a_users_bank_is_what_the_plugin_bakes(tmp_path, monkeypatch):
    """--bank DIR: the folder's bowl presets become the MIDI bank baked into the plugin (a bowl fitted
    from a recording becomes a plugin); a folder without presets is one clear error."""
    from singingbowl.presets import factory_dir
    from singingbowl.synth.plugin.builder import PluginBuildError, _bank_map, instrument_at

    folder = tmp_path / "mybank"
    folder.mkdir()
    monkeypatch.setenv("SINGINGBOWL_PRESET_DIR", str(folder))  # the build points the presets there; undone after
    for src, name in (("inacio-bowl2", "my-low"), ("inacio-bowl3", "my-high")):
        text = (factory_dir() / "bowls" / f"{src}.toml").read_text().replace(f'name = "{src}"', f'name = "{name}"')
        (folder / f"{name}.toml").write_text(text)
    mapping = _bank_map(folder)
    assert mapping.bank == ("my-low", "my-high"), "ordered by pitch"
    block, maps, baked = instrument_at(48000.0, 2, mapping)
    from singingbowl.synth.midi import MidiBank

    bank = MidiBank(mapping)
    assert {name for name, _, _ in bank.presets} == {"my-low", "my-high"}
    assert baked.choices == ("bank", "my-low", "my-high"), "each of the user's bowls a choice (and a preset)"
    assert np.array_equal(maps[4], bank.note_table), "the baked note table is the bank's"
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(PluginBuildError, match="no .toml bowl presets"):
        _bank_map(empty)


def _clap_host(tmp_path, source):
    """The test CLAP host ``tests/hosts/<source>`` built, and the environment that preloads
    shared/tools/malloc_counter.c for it: ``(host, env)`` (skips without the counter, DPF's headers or gcc)."""
    counter = Path(__file__).resolve().parents[2] / "shared" / "tools" / "malloc_counter.c"
    headers = Path("/usr/share/dpf/distrho/src/clap")
    if not counter.exists() or not headers.is_dir() or shutil.which("gcc") is None:
        pytest.skip("needs shared/tools/malloc_counter.c, DPF's CLAP headers and gcc")
    host, lib = tmp_path / Path(source).stem, tmp_path / "libmc.so"
    subprocess.run(["gcc", "-O1", f"-I{headers}", "-o", str(host), str(Path(__file__).parent / "hosts" / source),
                    "-ldl", "-lm"], check=True)
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", str(lib), str(counter), "-ldl"], check=True)
    return host, dict(os.environ, LD_PRELOAD=str(lib))


def test_the_clap_plugin_does_not_allocate_on_its_processing_thread(plugins, tmp_path):
    """A minimal CLAP host (tests/hosts/clap_alloc_host.c) plays 3000 blocks of changing sizes with notes
    (preset loads), controllers, the pitch wheel and side changes; shared/tools/malloc_counter.c, preloaded,
    counts the allocations of that thread from block 20 on: none (and it sees the host's own one)."""
    host, env = _clap_host(tmp_path, "clap_alloc_host.c")
    runs = [subprocess.run([str(host), str(plugins["clap"]), *extra], capture_output=True, text=True, env=env,
                           timeout=120) for extra in ([], ["--check"])]
    counts = [int(r.stdout.split()[1]) for r in runs]
    assert float(runs[0].stdout.split()[3]) > 0.01, "it played"
    assert counts == [0, 1], (counts, runs[0].stderr[-500:])


#: DPF's messages a hostile state may bring out (its state parser and program bound, on the host's main thread,
#: the load refused): any other assertion fails the hostile-host test
STATE_PARSER_ASSERTIONS = ("read >= 0", "program >= 0", "queryingType", "index < fData->programCount")


def test_a_hostile_clap_host_gets_no_crash_no_burst_and_no_allocation(plugins, tmp_path):
    """Issue 31: a CLAP host that sends anything (tests/hosts/clap_fuzz_host.c: MIDI with every status byte
    and data bytes above 127, SysEx of any length, floods of 10000 events in a block, notes and parameter
    changes out of range, unknown parameter ids, NaN and infinities, blocks of 1 to 8192 frames, activation
    cycles at rates in and outside those served, states from garbage, nothing, a truncated or edited state
    and another version's), three seeds of 3000 blocks: the plugin neither crashes nor allocates on its
    processing thread, every sample is finite and no burst, every parameter reads back finite and in its
    range (a NaN in a state came through: -ffast-math had taken isfinite away); then an all-notes-off lets
    held notes go exactly as their note-offs do, an all-sound-off silences, and after a restart a normal clip
    plays as render --midi (DPF's CLAP wrapper wrote an unknown parameter's value past its cache and crashed,
    and it had no state extension, so a CLAP host saved nothing: the build patches both,
    builder.DPF_CLAP_PATCHES)."""
    host, env = _clap_host(tmp_path, "clap_fuzz_host.c")
    events = clip_events()
    seconds = 20.0
    frames = int(seconds * FS)
    with open(tmp_path / "clip.txt", "w") as fh:
        for tick, data in events:
            fh.write(f"{round(tick * FS / TICKS_PER_S)} {' '.join(map(str, data))}\n")
    ref = rendered(tmp_path, events, seconds)
    for seed in (1, 2, 3):
        out = tmp_path / f"clip-{seed}.f32"
        run = subprocess.run([str(host), str(plugins["clap"]), str(seed), "3000", "0", str(tmp_path / "clip.txt"),
                              str(out), str(frames)], capture_output=True, text=True, env=env, timeout=300)
        assert run.returncode == 0, (seed, run.returncode, run.stderr[-2000:])
        words = run.stdout.split()
        got = dict(zip(words[::2], words[1::2]))
        assert got["blocks"] == "3000" and int(got["events"]) > 100000 and int(got["states"]) > 20, run.stdout
        assert (got["nonfinite"], got["over"], got["allocations"], got["badparams"]) == ("0",) * 4, (seed, run.stdout)
        assert float(got["peak"]) > 0.01, "it played"
        assert float(got["held"]) > 0.005 and float(got["stuck"]) == 0.0, ("an all-notes-off is every note-off",
                                                                           run.stdout)
        assert float(got["silence"]) == 0.0, run.stdout
        others = [line for line in run.stderr.splitlines() if "assertion failure" in line
                  and not any(expr in line for expr in STATE_PARSER_ASSERTIONS)]
        assert not others, others[:5]
        played = np.fromfile(out, dtype=np.float32).reshape(-1, 2).T
        assert db_re_peak(played, ref) < -100.0, (seed, f"{db_re_peak(played, ref):.1f} dB re peak")


def test_the_vst3_takes_hostile_midi_and_every_parameter_at_its_ends_in_pedalboard(vst3):
    """Issue 31, through a real host: 3000 MIDI messages of random bytes (every status byte, data bytes to
    255, truncated ones) and a SysEx in 2 s, with every instrument parameter at its lower end and then at its
    upper end (raw 0 and 1): the output is finite and no burst (within the limit the room can reach, as the
    hostile CLAP host checks), and the instance plays on as before afterwards."""
    from singingbowl.synth.plugin.params import PLUGIN_PARAMETERS

    rng = np.random.default_rng(5)
    midi = []
    for _ in range(3000):
        n = int(rng.integers(1, 4))
        data = bytes([int(rng.integers(0x80, 0x100))] + [int(x) for x in rng.integers(0, 256, n - 1)])
        midi.append((data, float(rng.uniform(0.0, 2.0))))
    midi.append((bytes([0xF0, *(int(x) for x in rng.integers(0, 128, 200)), 0xF7]), 0.5))
    titles = {row[1] for row in PLUGIN_PARAMETERS}
    names = [key for key, p in vst3.parameters.items() if p.name in titles]
    assert len(names) == len(PLUGIN_PARAMETERS)
    before = hosted(vst3, [(0, [0x90, 62, 100])], 0.5)
    for end in (0.0, 1.0):
        with _Settings(vst3, **{name: end for name in names}):
            out = vst3(sorted(midi, key=lambda m: m[1]), duration=2.0, sample_rate=FS, num_channels=2,
                       buffer_size=512, reset=True)
        assert np.all(np.isfinite(out)) and np.abs(out).max() < 8.0, end
    assert np.array_equal(hosted(vst3, [(0, [0x90, 62, 100])], 0.5), before), "it plays on as before"


@pytest.mark.slow
def test_mpe_in_the_vst3_sounds_as_render_midi_and_a_reset_forgets_it(tmp_path, vst3):
    """An MPE performance (the zone set by the controller's MPE Configuration Message, per-note
    pressure, slide and bend, release velocities) plays in the plugin as in ``render --midi``; the
    host's reset returns the plugin to the map it was built with (no zones)."""
    cc = lambda k: k * CC_STEP  # noqa: E731  (JUCE moves controllers, pressure and bends on block starts)
    events = sorted([
        # MCM: the lower zone, 15 member channels. CC 101 goes to 127 first: JUCE's VST3 host drops a
        # controller's first message in a render when its value is 0, once the instance has rendered
        (cc(0), [0xB0, 101, 127]), (cc(1), [0xB0, 101, 0]), (cc(2), [0xB0, 100, 6]), (cc(3), [0xB0, 6, 15]),
        (cc(3) + 40, [0x91, 60, 40]), (cc(3) + 60, [0x92, 67, 40]), (cc(3) + 80, [0x93, 64, 110]),
        (cc(4), [0xD1, 0]), (cc(5), [0xD1, 100]), (cc(6), [0xB2, 74, 120]), (cc(7), [0xE2, 0x00, 0x44]),
        (cc(8), [0xD1, 30]), (cc(9), [0xE0, 0x7F, 0x5F]),  # the manager's wheel: every note of the zone
        (cc(10) + 17, [0x81, 60, 127]), (cc(11) + 33, [0x82, 67, 1]), (cc(12), [0xB2, 74, 10]),
    ], key=lambda e: e[0])
    seconds = 14.0
    ref = rendered(tmp_path, events, seconds, name="mpe")
    out = hosted(vst3, events, seconds)
    assert np.abs(ref).max() > 0.05
    assert db_re_peak(out, ref) < -100.0, f"{db_re_peak(out, ref):.1f} dB"
    plain = [(0, [0x91, 62, 100]), (100, [0x92, 55, 30]), (300, [0x82, 55, 0])]  # channels 2, 3: no zone now
    assert db_re_peak(hosted(vst3, plain, 0.6), rendered(tmp_path, plain, 0.6, name="plain")) < -100.0


# -- Ardour 7 headless (Debian's ardour; the session tools in shared/tools/ardour beside the checkout) --------
ARDOUR_TOOLS = ROOT.parent / "shared" / "tools" / "ardour"
ARDOUR_SECONDS = 4.0
#: two clips that differ (ticks at 960 a second): strikes, rubs and their lifts
ARDOUR_CLIPS = (
    [(96, [0x90, 60, 110]), (864, [0x80, 60, 0]), (960, [0x90, 64, 40]), (1728, [0x80, 64, 0]),
     (1920, [0x90, 67, 120]), (2688, [0x80, 67, 0])],
    [(192, [0x90, 55, 115]), (960, [0x80, 55, 0]), (1100, [0xC0, 8]), (1248, [0x90, 62, 30]),
     (2016, [0x80, 62, 0]), (2208, [0x90, 69, 120]), (2976, [0x80, 69, 0])],
)
#: the program change of the second clip chooses the bank's 8th bowl (terwagne-tibet1) for its last two notes


@pytest.fixture(scope="session")
def ardour_home(plugins, tmp_path_factory):
    """A $HOME whose ~/.lv2 and ~/.vst3 hold the built plugins, scanned by Ardour's VST3 scanner."""
    for tool in ("ardour7-lua", "ardour7-export"):
        if shutil.which(tool) is None:
            pytest.skip("Ardour is missing: apt-get install ardour")
    if not (ARDOUR_TOOLS / "create_session.lua").exists():
        pytest.skip("needs shared/tools/ardour beside the checkout (create_session.lua, inject_midi.py)")
    home = tmp_path_factory.mktemp("ardour-home")
    for kind in ("lv2", "vst3"):
        (home / f".{kind}").mkdir()
        (home / f".{kind}" / plugins[kind].name).symlink_to(plugins[kind])
    scan = subprocess.run(["/usr/lib/ardour7/ardour-vst3-scanner", "-f", str(home / ".vst3" / plugins["vst3"].name)],
                          env=dict(os.environ, HOME=str(home), LD_LIBRARY_PATH="/usr/lib/ardour7"),
                          capture_output=True, text=True, timeout=180)
    assert "DPF warning" not in scan.stdout + scan.stderr, scan.stderr[-2000:]
    # Ardour's headless exporter starts before the session's first disk fill and may drop a track's clip
    # (tools/ardour_study, findings 1 and 4; the GUI's export waits): a 300 ms pause before it starts
    shim = home / "delay_export.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(shim), str(ROOT / "tools/ardour_study/delay_export.c"),
                    "-ldl"], check=True, capture_output=True)
    return home


def _export_env(env, home):
    return dict(env, LD_PRELOAD=str(home / "delay_export.so"), SB_PRE_EXPORT_MS="300")


def _vst3_uid(home) -> str:
    import re

    for cache in (home / ".cache" / "ardour7" / "vst").glob("*.v3i"):
        found = re.search(r'uid="([0-9A-Fa-f]{32})"', cache.read_text())
        if found:
            return found.group(1)
    pytest.fail("Ardour's VST3 scanner did not list the plugin")


def _ardour_session(home, folder, name, kind, mids):
    """A headless Ardour session ``folder/name`` with one MIDI track and instance of the ``kind`` plugin per
    clip of ``mids`` (each injected on its track); returns the environment its tools run in."""
    env = dict(os.environ, HOME=str(home), SB_SESSION_DIR=str(folder), SB_SESSION_NAME=name,
               SB_NTRACKS=str(len(mids)), SB_PTYPE=kind,
               SB_URI="urn:singingbowl:instrument" if kind == "LV2" else _vst3_uid(home))
    made = subprocess.run(["ardour7-lua", str(ARDOUR_TOOLS / "create_session.lua")], env=env, capture_output=True,
                          text=True, timeout=300)
    assert made.returncode == 0 and (folder / f"{name}.ardour").exists(), made.stdout[-2000:] + made.stderr[-2000:]
    subprocess.run([sys.executable, str(ARDOUR_TOOLS / "inject_midi.py"), str(folder), name, ",".join(mids),
                    str(ARDOUR_SECONDS)], check=True, capture_output=True, timeout=60)
    return env


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["LV2", "VST3"])
def test_two_instances_in_ardour_export_the_sum_of_render_midi(kind, ardour_home, tmp_path):
    """Two MIDI tracks, each with its own instance playing its own clip (the second, for the LV2, with a
    program change that chooses a bowl, received at its frame as ``render --midi`` takes it): every export of
    the session is the sum of ``render --midi`` of the clips (a second VST3 instance exported exact zeros in 6
    of 21 exports while DPF's 2080 MIDI-controller parameters were automatable); the instrument's own
    parameters are automatable in the session, and loading it warns of no automation data."""
    import xml.etree.ElementTree as ET

    clips = list(ARDOUR_CLIPS)
    if kind == "VST3":
        # VST3 has no MIDI program-change event and DPF maps none to a parameter: a program change reaches
        # the VST3 only as the host's choice of program, which Ardour 7.3 makes outside the audio stream
        # (measured: dropped in 3 exports in a row, and taken at an unknown moment in one other): the VST3
        # clip has none (docs/plugin.md)
        clips[1] = [e for e in clips[1] if e[1][0] & 0xF0 != 0xC0]
    refs = [rendered(tmp_path, clip, ARDOUR_SECONDS, name=f"clip{i}") for i, clip in enumerate(clips)]
    mids = [str(tmp_path / f"clip{i}.mid") for i in range(len(clips))]
    expected = refs[0] + refs[1]
    name = f"two{kind.lower()}"
    folder = tmp_path / name
    env = _ardour_session(ardour_home, folder, name, kind, mids)
    session = ET.parse(folder / f"{name}.ardour").getroot()
    from singingbowl.synth.plugin.params import PLUGIN_PARAMETERS

    for _, title, *_ in PLUGIN_PARAMETERS:
        controls = [c for c in session.iter("Controllable") if c.get("name") == title]
        assert len(controls) == 2 and not any("NotAutomatable" in c.get("flags", "") for c in controls), title
    for attempt in range(3):
        out = tmp_path / f"export{attempt}.wav"
        done = subprocess.run(["ardour7-export", "-b", "float", "-o", str(out), str(folder), name],
                              env=_export_env(env, ardour_home), capture_output=True, text=True, timeout=180)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
        assert "Ignored automation data" not in done.stdout + done.stderr
        audio, fs = sf.read(out, dtype="float32", always_2d=True)
        assert fs == FS
        got = audio.T
        n = min(got.shape[1], expected.shape[1]) - int(0.010 * FS)
        assert n > 3.5 * FS
        assert db_re_peak(got[:, :n], expected[:, :n]) < -100.0, f"export {attempt}"


#: what a saved session holds for the second instance in the restore test: the LV2 port / VST3 state values
#: (written with as many characters as the defaults, so that the VST3 state's sizes hold), and the same
#: setting for render --midi
RESTORED = {"bowl": ("7", 'bowl = "inacio-bowl1"'), "puja": ("2", 'puja = "felt"'),
            "force": ("3", "rub_force_n = 3.0"), "gain": ("-20", None)}


def _restore_in_session(path, kind):
    """Set :data:`RESTORED` in the second instance of the session file, as a host would have saved it."""
    import base64
    import xml.etree.ElementTree as ET

    from singingbowl.synth.plugin.params import PLUGIN_PARAMETERS

    tree = ET.parse(path)
    titles = {pid: title for pid, title, *_ in PLUGIN_PARAMETERS}
    index = {pid: k for k, (pid, *_) in enumerate(PLUGIN_PARAMETERS)}
    procs = [p for p in tree.getroot().iter("Processor") if p.find(kind.lower()) is not None]
    assert len(procs) == 2
    proc = procs[1]
    state = proc.find(kind.lower())
    for c in proc.iter("Controllable"):
        for pid, (value, _) in RESTORED.items():
            if c.get("name") == titles[pid]:
                c.set("value", value)
    ports = state.findall("Port")
    for pid, (value, _) in RESTORED.items():
        if kind == "LV2":
            next(p for p in ports if p.get("symbol") == pid).set("value", value)
        else:
            ports[index[pid]].set("value", value)  # the instrument's ports, in the parameters' order
    if kind == "VST3":
        chunk = state.find("chunk")
        raw = base64.b64decode(chunk.text)
        for pid, (value, _) in RESTORED.items():
            default = "0" if pid != "gain" else "-12"
            old, new = f"{pid}\0{default}\0".encode(), f"{pid}\0{value}\0".encode()
            assert raw.count(old) == 1 and len(old) == len(new), pid
            raw = raw.replace(old, new)
        chunk.text = base64.b64encode(raw).decode()
    tree.write(path, encoding="UTF-8", xml_declaration=True)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["LV2", "VST3"])
def test_a_saved_session_restores_the_instruments_parameters(kind, ardour_home, tmp_path):
    """A session saved with the second instance's Bowl, Puja, Force and Gain changed exports, when loaded,
    as ``render --midi`` with the same settings (the map's bowl, puja and rub_force_n, --gain-db): the host
    restores the instrument with the project. (The VST3's Bowl, its first parameter, came back as the
    keyboard bank until the build fixed DPF's off-by-one at the end of the MIDI-controller ids: builder.py,
    DPF_VST3_PATCHES.)"""
    clips = [ARDOUR_CLIPS[0], [e for e in ARDOUR_CLIPS[1] if e[1][0] & 0xF0 != 0xC0]]
    refs = [rendered(tmp_path, clips[0], ARDOUR_SECONDS, name="clip0"),
            rendered(tmp_path, clips[1], ARDOUR_SECONDS, name="clip1",
                     midi_map=[m for _, m in RESTORED.values() if m],
                     options=("--gain-db", RESTORED["gain"][0]))]
    plain = rendered(tmp_path, clips[1], ARDOUR_SECONDS, name="plain")
    name = f"restore{kind.lower()}"
    folder = tmp_path / name
    env = _ardour_session(ardour_home, folder, name, kind, [str(tmp_path / f"clip{i}.mid") for i in range(2)])
    _restore_in_session(folder / f"{name}.ardour", kind)
    out = tmp_path / "export.wav"
    done = subprocess.run(["ardour7-export", "-b", "float", "-o", str(out), str(folder), name],
                          env=_export_env(env, ardour_home), capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    got = sf.read(out, dtype="float32", always_2d=True)[0].T
    expected = refs[0] + refs[1]
    n = min(got.shape[1], expected.shape[1]) - int(0.010 * FS)
    assert db_re_peak(got[:, :n], expected[:, :n]) < -100.0
    assert db_re_peak(refs[1], plain) > -20.0, "the restored settings change the sound"


#: the automation test's clip (ticks at 960 a second): a strike, a rub held through the lanes' changes,
#: a strike after them
AUTOMATED_CLIP = [(96, [0x90, 60, 110]), (288, [0x90, 64, 30]), (864, [0x80, 60, 0]), (1536, [0x90, 67, 120]),
                  (2304, [0x80, 67, 0]), (3360, [0x80, 64, 0])]


def _automate(env, folder, name, param, points):
    """An automation lane in Play on parameter ``param`` of the session's instrument: ``points``
    ``[(seconds, value)]`` (tools/ardour_study/automate.lua, Ardour's own Lua)."""
    lane = dict(env, SB_TRACK="0", SB_PARAM=str(param),
                SB_POINTS=",".join(f"{round(t * FS)}:{v}" for t, v in points))
    done = subprocess.run(["ardour7-lua", str(ROOT / "tools/ardour_study/automate.lua")], env=lane,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "automated" in done.stdout, done.stdout[-2000:] + done.stderr[-2000:]


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["LV2", "VST3"])
def test_automation_lanes_on_bowl_and_force_change_the_sound_where_they_should(kind, ardour_home, tmp_path):
    """Issue 30: an automation lane in Ardour on the Bowl (the keyboard bank, then the bank's 8th bowl from
    1.2 s) exports as ``render --midi`` of the clip with a program change 8 at that time (the Bowl is the
    program change's setting), and one on Force (2 N, rising to 5 N from 0.9 to 1.0 s) exports as render
    with ``rub_force_n = 2`` until the lane moves and differs from it after: the held rub follows the lane."""
    from singingbowl.synth.plugin.params import PARAM_BOWL, PARAM_FORCE

    name = f"lanes{kind.lower()}"
    folder = tmp_path / name
    clip = write_clip(tmp_path / "clip.mid", AUTOMATED_CLIP)
    # a second, silent track: Ardour 7.3's Lua fails to make a session of one LV2 instrument track
    # ("Port already exists: Bowl/audio_out 1")
    rest = write_clip(tmp_path / "rest.mid", [(3000, [0x80, 40, 0])])
    env = _ardour_session(ardour_home, folder, name, kind, [str(clip), str(rest)])
    session = folder / f"{name}.ardour"
    shutil.copy(session, tmp_path / "unautomated.ardour")

    def export(tag):
        out = tmp_path / f"{tag}.wav"
        done = subprocess.run(["ardour7-export", "-b", "float", "-o", str(out), str(folder), name],
                              env=_export_env(env, ardour_home), capture_output=True, text=True, timeout=180)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
        assert "Ignored automation data" not in done.stdout + done.stderr
        return sf.read(out, dtype="float32", always_2d=True)[0].T

    _automate(env, folder, name, PARAM_BOWL, [(0.0, 0), (1.2, 0), (1.21, 8)])
    got = export("bowl")
    changed = sorted(AUTOMATED_CLIP + [(1162, [0xC0, 8])])
    want = rendered(tmp_path, changed, ARDOUR_SECONDS, name="program")
    plain = rendered(tmp_path, AUTOMATED_CLIP, ARDOUR_SECONDS, name="plain")
    n = min(got.shape[1], want.shape[1]) - int(0.010 * FS)
    assert db_re_peak(got[:, :n], want[:, :n]) < -100.0, "the Bowl lane plays as the program change"
    assert db_re_peak(want[:, int(1.6 * FS):n], plain[:, int(1.6 * FS):n]) > -20.0, "the lane changed the bowl"

    shutil.copy(tmp_path / "unautomated.ardour", session)
    _automate(env, folder, name, PARAM_FORCE, [(0.0, 2.0), (0.9, 2.0), (1.0, 5.0)])
    got = export("force")
    want = rendered(tmp_path, AUTOMATED_CLIP, ARDOUR_SECONDS, name="force2", midi_map=["rub_force_n = 2.0"])
    before, after = int(0.85 * FS), int(1.1 * FS)
    assert db_re_peak(got[:, :before], want[:, :before]) < -100.0, "2 N until the lane moves"
    assert db_re_peak(got[:, after:n], want[:, after:n]) > -40.0, "the rub follows the lane to 5 N"


#: a clip whose events fall on whole samples at every rate of the DawDreamer test, at times exact in binary
#: (DawDreamer truncates an event's time in samples, render --midi rounds it: 1/6 s at 22.05 kHz is
#: 3674.9999 samples): every half second (ticks at 960 a second)
DAW_CLIP = [(0, [0x90, 50, 100]), (480, [0x90, 57, 30]), (960, [0x90, 66, 20]), (1440, [0x90, 62, 110]),
            (1440, [0x80, 57, 0])]


@pytest.mark.slow
def test_dawdreamer_plays_the_vst3_as_render_at_each_rate_and_setting(tmp_path, plugins):
    """DawDreamer (JUCE's VST3 host, a second one beside pedalboard's; it loads the plugin at once): a clip
    (events on whole samples) at 22.05, 44.1, 96 and 192 kHz equals ``render --midi --sample-rate``, and with
    Bowl, Microphones, Room and Gain set (normalised values, by parameter name) equals render with the
    same settings, each within -100 dB re peak."""
    daw = pytest.importorskip("dawdreamer", reason="pip install dawdreamer (a VST3 host) to test the VST3 in it")
    from singingbowl.synth.midi import MidiBank
    from singingbowl.synth.plugin.params import CHOICES, PLUGIN_PARAMETERS

    clip = write_clip(tmp_path / "clip.mid", DAW_CLIP)

    def play(rate, settings=()):
        engine = daw.RenderEngine(rate, 128)
        synth = engine.make_plugin_processor("bowl", str(plugins["vst3"]))
        index = {p["name"]: p["index"] for p in synth.get_parameters_description()}
        for pid, value in settings:
            if pid in CHOICES:
                value = CHOICES[pid](MidiBank()).index(value)
            title = next(row[1] for row in PLUGIN_PARAMETERS if row[0] == pid)
            synth.set_parameter(index[title], _raw(pid, value))
        synth.load_midi(str(clip), clear_previous=True, beats=False, all_events=True)
        engine.load_graph([(synth, [])])
        engine.render(1.6)
        return engine.get_audio().astype(np.float32)

    for rate in (22050, 44100, 96000, 192000):
        ref = rendered(tmp_path, DAW_CLIP, 1.6, rate=rate, name=f"r{rate}")
        assert np.abs(ref).max() > 0.05 and db_re_peak(play(rate), ref, max(rate, 96000)) < -100.0, rate
    settings = [("bowl", "inacio-bowl1"), ("mic", "ab"), ("room", "hall"), ("gain", -30.0)]
    ref = rendered(tmp_path, DAW_CLIP, 1.6, name="set", midi_map=['bowl = "inacio-bowl1"'],
                   options=("--mic", "ab", "--room", "hall", "--gain-db", "-30"))
    assert db_re_peak(play(FS, settings), ref) < -100.0


# -- the window (issue 32): DPF's DGL with NanoVG, under a headless X server ---------------------------------
@pytest.fixture(scope="module")
def xdisplay():
    """A private X server (Debian's xvfb), its display name; skipped with what to install."""
    for tool, package in (("Xvfb", "xvfb"), ("xdotool", "xdotool"), ("import", "imagemagick")):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} is missing: apt-get install {package}")
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as fh:
        number = fh.readline().strip()
    if not number:
        server.kill()
        pytest.skip("Xvfb did not start")
    try:
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=10)


def _grab(display, box=None):
    """The screen (or ``box``: left, top, width, height) as an RGB array."""
    from PIL import ImageGrab

    bbox = None if box is None else (box[0], box[1], box[0] + box[2], box[1] + box[3])
    return np.asarray(ImageGrab.grab(bbox=bbox, xdisplay=display).convert("RGB")).astype(int)


def _window(display, name, timeout=20.0):
    """The id and geometry (x, y, width, height) of the window called ``name``, once it is mapped."""
    import time

    env = dict(os.environ, DISPLAY=display)
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        ids = subprocess.run(["xdotool", "search", "--onlyvisible", "--name", name], capture_output=True, text=True,
                             env=env).stdout.split()
        if ids:
            geo = subprocess.run(["xdotool", "getwindowgeometry", "--shell", ids[0]], capture_output=True, text=True,
                                 env=env).stdout
            g = dict(line.split("=") for line in geo.split())
            if int(g["WIDTH"]) > 100:
                return ids[0], (int(g["X"]), int(g["Y"]), int(g["WIDTH"]), int(g["HEIGHT"]))
        time.sleep(0.1)
    raise AssertionError(f"no window {name!r} within {timeout} s")


def _xdo(display, *args):
    subprocess.run(["xdotool", *[str(a) for a in args]], check=True, env=dict(os.environ, DISPLAY=display))


def _close_to(pixel, colour, tol=4):
    return all(abs(int(a) - b) <= tol for a, b in zip(pixel, colour))


def _centre(box, origin=(0, 0), fx=0.5):
    return origin[0] + int(box[0] + box[2] * fx), origin[1] + int(box[1] + box[3] / 2)


def test_the_window_opens_in_jalv_where_its_layout_says_and_a_note_shows_within_200_ms(plugins, jack_server, xdisplay,
                                                                                      tmp_path, monkeypatch):
    """The LV2's window in jalv.gtk3 on a JACK dummy server under Xvfb: it opens, is not blank, and its bowl
    view, meters and controls are where singingbowl.synth.plugin.window says (their colours sampled); a note
    from a JACK MIDI client makes the bowl view and the meters change within 200 ms."""
    import time

    import rtmidi

    from singingbowl.synth.plugin import window as W
    from singingbowl.synth.plugin.params import PLUGIN_PARAMETERS

    if shutil.which("jalv.gtk3") is None:
        pytest.skip("jalv.gtk3 is missing: apt-get install jalv")
    only = tmp_path / "lv2"
    only.mkdir()
    (only / plugins["lv2"].name).symlink_to(plugins["lv2"])
    monkeypatch.setenv("JACK_DEFAULT_SERVER", jack_server.name)  # the MIDI client's server (rtmidi's JACK API)
    env = dict(os.environ, DISPLAY=xdisplay, LV2_PATH=str(only))
    jalv = subprocess.Popen(["jalv.gtk3", "--no-menu", "--jack-name", "sb-window", "urn:singingbowl:instrument"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    port = None
    try:
        _, (x0, y0, w, h) = _window(xdisplay, "Singing Bowl")
        assert (w, h) == (W.WIDTH, W.HEIGHT), (w, h)
        time.sleep(1.0)  # drawn
        shot = _grab(xdisplay, (x0, y0, w, h))
        assert len(np.unique(shot.reshape(-1, 3), axis=0)) > 50, "not blank"
        view = W.VIEW
        assert _close_to(shot[view[1] + 100, view[0] + 6], W.VIEW_BACKGROUND), shot[view[1] + 100, view[0] + 6]
        meter_top = W.METERS[1] + W.CLIP_HEIGHT + 8
        mx = W.METERS[0] + 4 + W.METER_BAR_WIDTH // 2
        assert _close_to(shot[meter_top + 10, mx], W.METER_BACKGROUND), "a silent meter is empty"
        boxes = W.control_boxes([row[0] for row in PLUGIN_PARAMETERS])
        bar = boxes["gain"][1]  # -12 dB of -80 .. 24: a filled bar from its left end
        assert _close_to(shot[bar[1] + bar[3] // 2, bar[0] + 6], W.BAR_FILL), shot[bar[1] + bar[3] // 2, bar[0] + 6]
        side = boxes["side"][1]  # outside: the left half filled, the right not
        assert _close_to(shot[side[1] + side[3] // 2, side[0] + 10], W.BAR_FILL)
        assert not _close_to(shot[side[1] + side[3] // 2, side[0] + side[2] - 10], W.BAR_FILL)
        # a note from a JACK MIDI client: the view and the meters change within 200 ms
        out = rtmidi.MidiOut(rtmidi.API_UNIX_JACK, name="sb-window-notes")
        out.open_virtual_port("notes")
        port = out
        subprocess.run(["jack_connect", "sb-window-notes:notes", "sb-window:lv2_events_in"], check=True,
                       capture_output=True, env=env)
        before_view = _grab(xdisplay, (x0 + view[0], y0 + view[1], view[2], view[3]))
        meters = (x0 + W.METERS[0], y0 + meter_top, W.METERS[2], W.METERS[3] - W.CLIP_HEIGHT - 8)
        before_meters = _grab(xdisplay, meters)
        out.send_message([0x90, 62, 110])  # a strike
        t0 = time.monotonic()
        seen = {}
        while time.monotonic() - t0 < 2.0 and len(seen) < 2:
            now = time.monotonic() - t0
            if "view" not in seen and np.abs(_grab(xdisplay, (x0 + view[0], y0 + view[1], view[2], view[3]))
                                             - before_view).sum() > 1000:
                seen["view"] = now
            if "meters" not in seen and np.abs(_grab(xdisplay, meters) - before_meters).sum() > 1000:
                seen["meters"] = now
        assert set(seen) == {"view", "meters"}, seen
        assert max(seen.values()) < 0.2, seen
    finally:
        if port is not None:
            port.close_port()
        jalv.terminate()
        try:
            jalv.wait(timeout=10)
        except subprocess.TimeoutExpired:
            jalv.kill()


def _gui_host(tmp_path):
    """The CLAP host with a window (tests/hosts/clap_gui_host.c) built, and its environment (the allocation
    counter preloaded)."""
    counter = Path(__file__).resolve().parents[2] / "shared" / "tools" / "malloc_counter.c"
    headers = Path("/usr/share/dpf/distrho/src/clap")
    if not counter.exists() or not headers.is_dir() or shutil.which("gcc") is None:
        pytest.skip("needs shared/tools/malloc_counter.c, DPF's CLAP headers and gcc")
    host, lib = tmp_path / "clap_gui_host", tmp_path / "libmc.so"
    subprocess.run(["gcc", "-O1", f"-I{headers}", "-o", str(host), str(Path(__file__).parent / "hosts" / "clap_gui_host.c"),
                    "-ldl", "-lm", "-lpthread", "-lX11"], check=True)
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", str(lib), str(counter), "-ldl"], check=True)
    return host, dict(os.environ, LD_PRELOAD=str(lib))


def _summary(stdout):
    words = stdout.strip().splitlines()[-1].split()
    return {k: int(float(v)) for k, v in zip(words[::2], words[1::2])}


def test_the_window_moves_parameters_the_host_sees_and_the_sound_changes_as_by_the_host(plugins, xdisplay, tmp_path):
    """In a CLAP host with a window (tests/hosts/clap_gui_host.c, eight rubbed notes held, a real-time audio thread):
    the host's own automation (Gain to 0 dB) moves the Gain control; xdotool clicks the Side switch, drags
    Force, double-clicks Force and turns the wheel on Contact angle. The host sees each change with its gesture; played again with those changes sent by the host at the same
    blocks and no window, the output is the same sample for sample (and the rub, gone inside, drops); no
    allocation on the audio thread with the window open."""
    import time

    from singingbowl.synth.plugin import window as W
    from singingbowl.synth.plugin.params import PLUGIN_PARAMETERS

    host, env = _gui_host(tmp_path)
    env = dict(env, DISPLAY=xdisplay)
    ids = [row[0] for row in PLUGIN_PARAMETERS]
    boxes = W.control_boxes(ids)
    ui = subprocess.Popen([str(host), str(plugins["clap"]), "ui", "7", str(tmp_path / "ui.f32")], env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, (x0, y0, _, _) = _window(xdisplay, "sb-clap-host")
    time.sleep(1.5)
    assert ids.index("gain") == 7  # the host's own automation (the host's HOST_CHANGE_PARAM): 0 dB at 0.53 s
    gain = boxes["gain"][1]
    u = (0.0 + 80.0) / 104.0 - 0.10  # left of the knob at 0 dB: its bar is filled there; at -12 dB its knob is
    shot = _grab(xdisplay, (x0, y0, W.WIDTH, W.HEIGHT))
    assert _close_to(shot[gain[1] + gain[3] // 2, int(gain[0] + gain[2] * u)], W.BAR_FILL), "the host moved Gain"
    side, force, angle = boxes["side"][1], boxes["force"][1], boxes["contact_angle"][1]
    _xdo(xdisplay, "mousemove", *_centre(side, (x0, y0), 0.8), "click", "1")
    time.sleep(0.8)
    fx, fy = _centre(force, (x0, y0), 0.05)
    _xdo(xdisplay, "mousemove", fx, fy, "mousedown", "1", "mousemove", fx + 30, fy, "mousemove", fx + 60, fy, "mouseup", "1")
    time.sleep(0.6)
    _xdo(xdisplay, "mousemove", fx + 60, fy, "click", "--repeat", "2", "--delay", "80", "1")  # back to its default
    time.sleep(0.6)
    _xdo(xdisplay, "mousemove", *_centre(angle, (x0, y0)), "click", "4", "click", "4")  # the wheel, up twice
    out, err = ui.communicate(timeout=60)
    assert ui.returncode == 0, (ui.returncode, err[-2000:])
    changes = [line.split() for line in out.splitlines() if line.startswith(("param", "gesture"))]
    by = {}
    for kind, block, pid, value in changes:
        if kind == "param" and int(pid) < len(ids):
            by.setdefault(ids[int(pid)], []).append((int(block), float(value)))
    assert by["side"][-1][1] == 1.0, by.get("side")
    forces = [v for _, v in by["force"]]
    assert max(forces) > 3.0 and forces[-1] == 0.0, forces  # dragged up, then the double-click's default
    angles = [v for _, v in by["contact_angle"]]
    assert len(angles) == 2 and angles[-1] > angles[0] > 9.0, angles  # two steps of the wheel from 9 deg
    gestures = [(c[0], c[2], c[3]) for c in changes if c[0] == "gesture"]
    assert ("gesture", str(ids.index("side")), "begin") in gestures and ("gesture", str(ids.index("force")), "end") \
        in gestures
    assert _summary(out)["allocations"] == 0, out.splitlines()[-1]
    (tmp_path / "changes.txt").write_text("\n".join(line for line in out.splitlines() if line.startswith("param")) + "\n")
    replay = subprocess.run([str(host), str(plugins["clap"]), "replay", "7", str(tmp_path / "replay.f32"),
                             str(tmp_path / "changes.txt")], env=env, capture_output=True, text=True, timeout=60)
    assert replay.returncode == 0, replay.stderr[-2000:]
    none = subprocess.run([str(host), str(plugins["clap"]), "replay", "7", str(tmp_path / "none.f32"), "/dev/null"],
                          env=env, capture_output=True, text=True, timeout=60)
    assert none.returncode == 0, none.stderr[-2000:]
    a, b, c = (np.fromfile(tmp_path / f"{n}.f32", dtype=np.float32) for n in ("ui", "replay", "none"))
    assert len(a) == len(b) == len(c) > 48000
    assert np.array_equal(a, b), "the window's changes sound as the host's"
    k = by["side"][-1][0] * 256 * 2
    rms = lambda x: float(np.sqrt(np.mean(x.astype(np.float64) ** 2)))  # noqa: E731
    assert rms(a[k + 96000:k + 192000]) < 0.5 * rms(c[k + 96000:k + 192000]), "the rub went inside: it stops singing"


def test_the_window_opened_and_closed_100_times_leaks_nothing_and_costs_no_xrun(plugins, xdisplay, tmp_path):
    """The CLAP's window opened and closed 100 times while the audio thread plays in real time: no crash, no
    allocation on the audio thread, resident memory flat (from the 10th to the 100th: within 1.5 MB; measured
    7 kB a cycle, of which libGLX keeps about 0.6 kB of each window's configurations), and no more late
    blocks than the machine's floor (the same host with no window) explains. The host's audio thread runs
    SCHED_FIFO where it may, as a DAW's does (without it, the window's software OpenGL on two cores made 126
    blocks in 23 s late against 1 in 8 s)."""
    from helpers import xruns_beyond_floor

    host, env = _gui_host(tmp_path)
    env = dict(env, DISPLAY=xdisplay)
    floor = subprocess.run([str(host), str(plugins["clap"]), "floor", "5"], env=env, capture_output=True, text=True,
                           timeout=60)
    assert floor.returncode == 0, floor.stderr[-2000:]
    cycles = subprocess.run([str(host), str(plugins["clap"]), "cycles", "60", "100"], env=env, capture_output=True,
                            text=True, timeout=120)
    assert cycles.returncode == 0, (cycles.returncode, cycles.stderr[-2000:])
    f, c = _summary(floor.stdout), _summary(cycles.stdout)
    assert c["allocations"] == 0 and f["allocations"] == 0, (f, c)
    assert c["rss1"] - c["rss0"] < 1536, c
    seconds = lambda s: s["blocks"] * 256 / 48000.0  # noqa: E731
    assert not xruns_beyond_floor(c["late"], seconds(c), f["late"], seconds(f), margin=5), (f, c)


# -- Windows (issue 33): cross-built with MinGW-w64, played under Wine ------------------------------------
def test_the_windows_plugin_plays_under_wine_as_the_linux_plugin(plugins, tmp_path):
    """``plugin build --target windows --cpu x86-64-v2`` cross-builds singingbowl.vst3 and singingbowl.clap with
    MinGW-w64 (the DSP object emitted as COFF from the same IR): each DLL imports only Windows' own libraries,
    exports only its format's entry and has no AVX instruction. A CLAP host compiled with MinGW (tests/hosts/clap_play_host.c) plays a clip of
    strikes and rubs into two instances under Wine at 44.1 and 96 kHz: each equals the Linux plugin's output
    in the same host within -100 dB re peak (the C runtimes' sin, exp and pow differ in the last bits)."""
    from singingbowl.synth.plugin.builder import (MINGW_CC, WINDOWS_DLLS, WINDOWS_EXPORTS, build, pe_imports_exports,
                                                  windows_binary)

    wine = shutil.which("wine") or shutil.which("wine64")
    if shutil.which(MINGW_CC) is None or wine is None:
        pytest.skip("needs MinGW-w64 and Wine: apt-get install g++-mingw-w64-x86-64 wine64")
    # for x86-64-v2, the level any x86-64 CPU since about 2009 runs: no AVX register anywhere in the DLLs. Without
    # the window (its MinGW build of DGL took 20 s of the suite's 10 minutes; it is built by default and imports
    # USER32, GDI32, COMDLG32 and OPENGL32 besides, docs/plugin.md)
    built = build(tmp_path / "win", voices=VOICES, system="windows", cpu="x86-64-v2", ui=False,
                  log=lambda text: None)
    for kind in ("vst3", "clap"):
        dll = windows_binary(built, kind)
        imports, exports = pe_imports_exports(dll)
        assert set(imports) <= WINDOWS_DLLS and "kernel32.dll" in imports, (kind, imports)
        assert set(exports) <= WINDOWS_EXPORTS[kind] and exports, (kind, exports)
        code = subprocess.run(["x86_64-w64-mingw32-objdump", "-d", "--no-show-raw-insn", str(dll)],
                              capture_output=True, text=True).stdout
        assert "%ymm" not in code and "%zmm" not in code and "vfmadd" not in code, kind
    headers = "/usr/share/dpf/distrho/src/clap"
    source = str(Path(__file__).parent / "hosts" / "clap_play_host.c")
    subprocess.run(["gcc", "-O1", f"-I{headers}", "-o", str(tmp_path / "play"), source, "-ldl", "-lm"], check=True)
    subprocess.run([MINGW_CC, "-O1", f"-I{headers}", "-o", str(tmp_path / "play.exe"), source, "-lm", "-static"],
                   check=True)
    events = [e for e in clip_events() if e[0] < 5000]  # 5 s: strikes, rubs, controllers, the sustain, a side switch
    with open(tmp_path / "clip.txt", "w") as fh:
        for tick, data in events:
            fh.write(f"{round(tick * FS / TICKS_PER_S)} {' '.join(map(str, data))}\n")
    env = dict(os.environ, WINEPREFIX=str(tmp_path / "wine"), WINEDEBUG="-all")
    subprocess.run([wine, "wineboot", "--init"], env=env, capture_output=True, timeout=300)
    for rate in (44100, 96000):
        frames = int(6 * rate)
        linux = subprocess.run([str(tmp_path / "play"), str(plugins["clap"]), str(rate), str(frames),
                                str(tmp_path / "clip.txt"), str(tmp_path / f"linux{rate}"), "2"], capture_output=True,
                               text=True, timeout=120)
        assert linux.returncode == 0, linux.stderr[-2000:]
        win = subprocess.run([wine, str(tmp_path / "play.exe"), "Z:" + str(built["clap"]).replace("/", "\\"),
                              str(rate), str(frames), "Z:" + str(tmp_path / "clip.txt").replace("/", "\\"),
                              "Z:" + str(tmp_path / f"win{rate}").replace("/", "\\"), "2"], env=env,
                             capture_output=True, text=True, timeout=300)
        assert win.returncode == 0 and "instances 2" in win.stdout, (win.returncode, win.stdout, win.stderr[-2000:])
        outputs = []
        for k in (0, 1):
            a = np.fromfile(tmp_path / f"win{rate}.{k}", dtype=np.float32).reshape(-1, 2).T
            b = np.fromfile(tmp_path / f"linux{rate}.{k}", dtype=np.float32).reshape(-1, 2).T
            assert a.shape == b.shape == (2, frames) and np.abs(b).max() > 0.05
            assert db_re_peak(a, b, rate) < -100.0, (rate, k, f"{db_re_peak(a, b, rate):.1f} dB")
            outputs.append(a)
        assert np.abs(outputs[0] - outputs[1]).max() > 0.01, "two instances, two clips"
