"""A picture of the plugin's window while it plays: docs/sound/plugin-window.png.

Builds the plugins (unless ``--plugins DIR`` holds them), starts a private X server (xvfb) and JACK dummy
server, opens the LV2 in jalv.gtk3, plays three notes into it from a JACK MIDI client (two rubbed, one
struck), and photographs the window with ImageMagick's ``import`` after ``--wait`` seconds.

    python tools/window_figure.py [--plugins DIR] [--wait 2.5] [--out docs/sound/plugin-window.png]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugins", type=Path, help="a folder with singingbowl.lv2 (default: build one)")
    parser.add_argument("--wait", type=float, default=2.5, help="seconds of playing before the picture")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "sound" / "plugin-window.png")
    args = parser.parse_args(argv)
    from singingbowl.synth.live.jack import PrivateServer

    with tempfile.TemporaryDirectory(prefix="sb-window-") as tmp:
        tmp = Path(tmp)
        lv2 = args.plugins / "singingbowl.lv2" if args.plugins else None
        if lv2 is None:
            from singingbowl.synth.plugin.builder import build

            lv2 = build(tmp / "plugins", log=lambda text: None)["lv2"]
        only = tmp / "lv2"
        only.mkdir()
        (only / "singingbowl.lv2").symlink_to(lv2.resolve())
        read, write = os.pipe()
        xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                                pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(write)
        with os.fdopen(read) as fh:
            display = ":" + fh.readline().strip()
        server = PrivateServer(period=256).start()
        os.environ["JACK_DEFAULT_SERVER"] = server.name
        env = dict(os.environ, DISPLAY=display, LV2_PATH=str(only))
        jalv = subprocess.Popen(["jalv.gtk3", "--no-menu", "--jack-name", "sb-figure", "urn:singingbowl:instrument"],
                                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            import rtmidi

            window = None
            for _ in range(200):
                found = subprocess.run(["xdotool", "search", "--onlyvisible", "--name", "Singing Bowl"], env=env,
                                       capture_output=True, text=True).stdout.split()
                if found:
                    window = found[0]
                    break
                time.sleep(0.1)
            if window is None:
                print("window_figure: the window did not open", file=sys.stderr)
                return 1
            out = rtmidi.MidiOut(rtmidi.API_UNIX_JACK, name="sb-figure-notes")
            out.open_virtual_port("notes")
            subprocess.run(["jack_connect", "sb-figure-notes:notes", "sb-figure:lv2_events_in"], env=env, check=True,
                           capture_output=True)
            out.send_message([0x90, 57, 40])  # rubbed
            time.sleep(0.4)
            out.send_message([0x90, 64, 35])  # rubbed
            time.sleep(0.3)
            out.send_message([0x90, 69, 115])  # struck
            time.sleep(args.wait)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            subprocess.run(["import", "-window", window, str(args.out)], env=env, check=True)
            out.close_port()
        finally:
            jalv.terminate()
            jalv.wait(timeout=10)
            server.stop()
            xvfb.terminate()
            xvfb.wait(timeout=10)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
