"""The panel left open: memory and xruns of ``play``'s parts with a browser on the panel for minutes.

Usage: python tools/panel_soak.py [--minutes 10] [--out docs/reports/panel_soak.md] [--screenshot docs/panel.png]

On a private JACK dummy server: the real-time stream with 4 voices (two rubbed, one struck now and then),
first ``--floor-s`` seconds with no panel (the machine's floor of xruns), then headless Chromium on the
panel for ``--minutes``: the process's resident memory (``/proc/self/statm``) and the xruns are sampled
every 10 s. Writes a Markdown report, and a screenshot of the panel as it plays.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--floor-s", type=float, default=60.0)
    ap.add_argument("--out", default=str(ROOT / "docs" / "reports" / "panel_soak.md"))
    ap.add_argument("--screenshot", default=str(ROOT / "docs" / "panel.png"))
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    from singingbowl.synth.live.jack import PrivateServer
    from singingbowl.synth.live.panel import Panel
    from singingbowl.synth.processor import Processor
    from singingbowl.synth.live.stream import RealtimeStream

    server = PrivateServer(period=256).start()
    p = Processor(voices=4)
    p.prepare(48000.0, 1024, live=True)
    p.send("/gain", -14.0)
    stream = RealtimeStream(p.pool, blocksize=256).start()
    rows = []
    try:
        p.send("/bowl/0/press")
        p.send("/bowl/1/preset", "terwagne-tibet1")
        p.send("/bowl/1/press")
        time.sleep(args.floor_s / 2)
        x0 = stream.xruns
        time.sleep(args.floor_s / 2)
        floor = stream.xruns - x0
        with Panel(p, stream) as panel, sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=shutil.which("chromium"), args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.goto(panel.url)
            page.wait_for_selector(".voice-row")
            time.sleep(3.0)
            page.screenshot(path=args.screenshot, full_page=True)
            t0 = time.monotonic()
            x1 = stream.xruns
            k = 0
            while time.monotonic() - t0 < 60 * args.minutes:
                time.sleep(10.0)
                k += 1
                if k % 3 == 0:
                    p.send("/bowl/2/strike", 1.0)
                rows.append((time.monotonic() - t0, rss_mb(), stream.xruns - x1, panel.frames_sent))
                print(f"{rows[-1][0]:6.0f} s  rss {rows[-1][1]:7.1f} MB  xruns {rows[-1][2]}  frames {rows[-1][3]}",
                      flush=True)
            browser.close()
    finally:
        stream.stop()
        server.stop()
    minutes = rows[-1][0] / 60
    growth = rows[-1][1] - rows[0][1]
    per_floor = floor * (rows[-1][0] / (args.floor_s / 2))
    lines = ["# The panel left open", "",
             f"Written by `python tools/panel_soak.py --minutes {args.minutes:g}`: `play`'s parts (the real-time "
             "stream, 4 voices: two rubbed, one struck every 30 s) on a private JACK dummy server (256 frames), "
             f"headless Chromium on the panel for {minutes:.1f} minutes, resident memory and xruns every 10 s.",
             "", f"- memory: {rows[0][1]:.1f} MB after 10 s, {rows[-1][1]:.1f} MB at the end ({growth:+.1f} MB);",
             f"- xruns with the panel open: {rows[-1][2]} in {minutes:.1f} min; the floor with no panel: {floor} in "
             f"{args.floor_s / 2:g} s ({per_floor:.0f} for as long);",
             f"- the panel sent {rows[-1][3]} frames ({rows[-1][3] / rows[-1][0]:.1f} a second).", "",
             "| t (s) | RSS (MB) | xruns | frames sent |", "|---|---|---|---|"]
    lines += [f"| {t:.0f} | {m:.1f} | {x} | {f} |" for t, m, x, f in rows]
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("wrote", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
