"""Four (or N) instances of the LV2 and of the VST3 in one Ardour 7 session, each its own clip, exported K times:
is every export the sum of ``render --midi`` of the clips? (issue 30: "two and four instances, 10 exports
each"). The suite plays two instances three times (tests/test_plugin.py); this measures more, once.

    python tools/ardour_study/many_instances.py PLUGINS_DIR [--instances 4] [--exports 10] [--kinds LV2,VST3]

PLUGINS_DIR holds singingbowl.lv2 and singingbowl.vst3 (``singingbowl plugin build -o PLUGINS_DIR``, 16 voices).
Prints one line per export: the difference from the sum re its peak (dB) and each instance's share (least
squares on the clips' renders: 1.00 each when every instance sounds).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import soundfile as sf

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

import test_plugin as T  # noqa: E402  (the suite's clip writer, renderer and comparison)


def clips(n):
    """``n`` different clips: strikes and rubs on different keys and times, the fourth with a program change."""
    base = [T.ARDOUR_CLIPS[0], [e for e in T.ARDOUR_CLIPS[1] if e[1][0] & 0xF0 != 0xC0]]
    for k in range(2, n):
        shift = 3 * k
        base.append([(t + 40 * k, [d[0], min(127, d[1] + shift)] + d[2:]) for t, d in base[k % 2]])
    return base[:n]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("plugins", type=Path)
    ap.add_argument("--instances", type=int, default=4)
    ap.add_argument("--exports", type=int, default=10)
    ap.add_argument("--kinds", default="LV2,VST3")
    ap.add_argument("--preload", help="an LD_PRELOAD for ardour7-export (delay_export.so, SB_PRE_EXPORT_MS in the "
                    "environment: a pause before the export starts)")
    args = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="many-instances-"))
    home = work / "home"
    for kind in ("lv2", "vst3"):
        (home / f".{kind}").mkdir(parents=True)
        (home / f".{kind}" / f"singingbowl.{kind}").symlink_to((args.plugins / f"singingbowl.{kind}").resolve())
    subprocess.run(["/usr/lib/ardour7/ardour-vst3-scanner", "-f", str(home / ".vst3" / "singingbowl.vst3")],
                   env=dict(os.environ, HOME=str(home), LD_LIBRARY_PATH="/usr/lib/ardour7"), capture_output=True,
                   timeout=180)
    parts = clips(args.instances)
    refs = [T.rendered(work, c, T.ARDOUR_SECONDS, name=f"clip{i}") for i, c in enumerate(parts)]
    mids = [str(work / f"clip{i}.mid") for i in range(len(parts))]
    expected = sum(refs)
    summary = {}
    for kind in args.kinds.split(","):
        name = f"many{kind.lower()}"
        folder = work / name
        env = dict(os.environ, HOME=str(home), SB_SESSION_DIR=str(folder), SB_SESSION_NAME=name,
                   SB_NTRACKS=str(len(parts)), SB_PTYPE=kind,
                   SB_URI="urn:singingbowl:instrument" if kind == "LV2" else T._vst3_uid(home))
        made = subprocess.run(["ardour7-lua", str(T.ARDOUR_TOOLS / "create_session.lua")], env=env,
                              capture_output=True, text=True, timeout=300)
        if made.returncode != 0:
            print(made.stdout[-1500:], made.stderr[-1500:])
            return 1
        subprocess.run([sys.executable, str(T.ARDOUR_TOOLS / "inject_midi.py"), str(folder), name, ",".join(mids),
                        str(T.ARDOUR_SECONDS)], check=True, capture_output=True, timeout=60)
        exact = 0
        for attempt in range(args.exports):
            out = work / f"{name}-{attempt}.wav"
            done = subprocess.run(["ardour7-export", "-b", "float", "-o", str(out), str(folder), name],
                                  env=dict(env, LD_PRELOAD=args.preload) if args.preload else env,
                                  capture_output=True, text=True, timeout=300)
            if done.returncode != 0:
                print(kind, attempt, "export failed:", done.stderr[-500:])
                continue
            got = sf.read(out, dtype="float32", always_2d=True)[0].T
            n = min(got.shape[1], expected.shape[1]) - 480
            db = T.db_re_peak(got[:, :n], expected[:, :n])
            basis = np.stack([r[:, :n].ravel() for r in refs], axis=1)
            share = np.linalg.lstsq(basis, got[:, :n].ravel(), rcond=None)[0]
            exact += db < -100.0
            print(f"{kind} export {attempt}: {db:8.1f} dB re peak; shares " + " ".join(f"{s:.2f}" for s in share),
                  flush=True)
        summary[kind] = exact
    for kind, exact in summary.items():
        print(f"{kind}: {exact} of {args.exports} exports of {len(parts)} instances equal the sum (-100 dB)")
    shutil.rmtree(work, ignore_errors=True)
    return 0 if all(v == args.exports for v in summary.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
