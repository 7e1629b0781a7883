"""Fingerprints of what the physics and the instrument produce, to show that a refactoring kept the sound.

Renders, from the installed package, every bank bowl rubbed through ``singingbowl render`` (the
instrument, and so the side-by-side lanes for the chord), the examples' score and MIDI map with a
MIDI clip written here, a chord of 12 notes (lanes), the scalar kernel directly through
:func:`singingbowl.simulate` in both schemes, with and without the convective terms, on both sides
and with diagnostics, and a strike; then writes the SHA-256 of every result's float bytes as JSON.
Two runs give equal files when, and only when, every sample and every diagnostic is bit for bit the
same::

    python tools/fingerprint.py before.json          # on the old commit
    python tools/fingerprint.py after.json --against before.json

``--against`` prints each case that differs (with the largest difference, when both runs kept the
arrays with ``--keep DIR``) and exits with 1 if any does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent / "examples"


def _digest(array) -> str:
    a = np.ascontiguousarray(np.asarray(array, dtype=np.float64))
    return hashlib.sha256(a.tobytes()).hexdigest()


def _wav(path) -> np.ndarray:
    import soundfile as sf

    data, _ = sf.read(str(path), dtype="float32", always_2d=True)
    return data.astype(np.float64)


def _cli(args, cwd) -> None:
    cmd = [sys.executable, "-m", "singingbowl"] + [str(a) for a in args] + ["--no-progress"]
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, args))}: exit {done.returncode}\n{done.stderr}")


def _midi_clip(path) -> None:
    """A 20 s clip: a 12-note chord (the lanes), single notes with pressure, bend and CC 1, a strike."""
    import mido

    mid = mido.MidiFile(ticks_per_beat=480)
    tr = mido.MidiTrack()
    mid.tracks.append(tr)
    tr.append(mido.MetaMessage("set_tempo", tempo=500000))  # 1 beat = 0.5 s: 960 ticks a second
    t = 0

    def at(sec, msg):
        nonlocal t
        tick = int(round(sec * 960))
        tr.append(msg.copy(time=tick - t))
        t = tick

    notes = [48, 52, 55, 59, 62, 64, 67, 71, 72, 74, 76, 79]
    for i, note in enumerate(notes):
        at(0.05 * i, mido.Message("note_on", note=note, velocity=40 + 5 * i))
    at(2.0, mido.Message("control_change", control=1, value=90))
    at(3.0, mido.Message("pitchwheel", pitch=4096))
    at(4.0, mido.Message("aftertouch", value=100))
    at(6.0, mido.Message("pitchwheel", pitch=0))
    for i, note in enumerate(notes):
        at(8.0 + 0.1 * i, mido.Message("note_off", note=note, velocity=64 + 5 * i))
    at(10.0, mido.Message("note_on", note=60, velocity=110))
    at(10.5, mido.Message("note_on", note=84, velocity=127, channel=9))
    at(14.0, mido.Message("note_off", note=60, velocity=10))
    at(20.0, mido.Message("note_off", note=84, velocity=0, channel=9))
    mid.save(str(path))


def _kernel_cases():
    from singingbowl import simulate

    cases = {
        "kernel/implicit-external": dict(force=3.0, speed=0.3, duration=2.0),
        "kernel/implicit-internal": dict(side="internal", force=3.0, speed=0.3, duration=1.0),
        "kernel/implicit-no-convective": dict(force=3.0, speed=0.3, duration=1.0, convective=False),
        "kernel/implicit-substeps3": dict(force=4.0, speed=-0.4, duration=0.5, substeps=3),
        "kernel/explicit-dt1e-6": dict(force=3.0, speed=0.3, duration=0.05, scheme="explicit", dt=1e-6),
        "kernel/explicit-no-convective": dict(force=3.0, speed=0.3, duration=0.05, scheme="explicit", dt=1e-6,
                                              convective=False),
        "kernel/strike": dict(force=0.0, speed=0.0, duration=1.0, strike=0.5),
        "kernel/strike-then-rub": dict(force=2.0, speed=0.25, duration=1.0, strike=0.3, contact_angle=33.0),
    }
    for name, kw in cases.items():
        result = simulate("inacio-bowl2", "soft", **kw)
        arrays = {"listener": result.listener, "state": result.state}
        arrays.update({f"diag:{k}": v for k, v in result.diagnostics.items()})
        yield name, arrays


def run(keep=None) -> dict:
    from singingbowl.presets import available

    digests = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)

        def record(name, arrays):
            digests[name] = {k: _digest(v) for k, v in arrays.items()}
            if keep is not None:
                Path(keep).mkdir(parents=True, exist_ok=True)
                np.savez(Path(keep) / (name.replace("/", "__") + ".npz"), **arrays)
            print(f"{name}: {len(arrays)} arrays", file=sys.stderr)

        for name, arrays in _kernel_cases():
            record(name, arrays)
        for bowl in available("bowls"):
            out = tmp / f"{bowl}.wav"
            _cli(["render", out, "--bowl", bowl, "--seconds", "3", "--tail", "1"], tmp)
            record(f"render/{bowl}", {"audio": _wav(out)})
        out = tmp / "strike.wav"
        _cli(["render", out, "--strike", "0.6", "--seconds", "1", "--tail", "2"], tmp)
        record("render/strike", {"audio": _wav(out)})
        out = tmp / "score.wav"
        _cli(["render", out, "--score", EXAMPLES / "score.toml", "--tail", "1"], tmp)
        record("render/score", {"audio": _wav(out)})
        clip = tmp / "clip.mid"
        _midi_clip(clip)
        for name, extra in (("midi", []), ("midi-map", ["--midi-map", EXAMPLES / "midi-map.toml"]),
                            ("midi-16-voices", ["--voices", "16"])):
            out = tmp / f"{name}.wav"
            _cli(["render", out, "--midi", clip, "--tail", "1"] + extra, tmp)
            record(f"render/{name}", {"audio": _wav(out)})
    return digests


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="JSON file of the digests")
    ap.add_argument("--against", help="an earlier run's JSON: report what differs, exit 1 if anything does")
    ap.add_argument("--keep", metavar="DIR", help="also keep every array as .npz here (for the differences)")
    args = ap.parse_args(argv)
    digests = run(args.keep)
    Path(args.out).write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
    if not args.against:
        return 0
    before = json.loads(Path(args.against).read_text())
    bad = 0
    for name in sorted(set(before) | set(digests)):
        a, b = before.get(name), digests.get(name)
        if a == b:
            continue
        bad += 1
        if a is None or b is None:
            print(f"{name}: only in {'the new run' if a is None else args.against}")
            continue
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                print(f"{name} {key}: differs")
    same = len(digests) - bad
    print(f"{same} of {len(set(before) | set(digests))} cases bit-identical")
    return 1 if bad else 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONSAFEPATH", "1")
    sys.exit(main())
