"""Write docs/performance.md from the benchmarks' reports, and the README's sentence on the install's cost.

Usage: python tools/performance_doc.py [--check]

Every number on the page is read from a report in docs/reports/ (the JSON where a benchmark writes one:
bench.json, bench_realtime.json, bench_map.json, bench_against_*.json; the Markdown tables where it writes
only Markdown: bench_plugin.md, bench_startup.md, panel_soak.md) or from the code's own constants (read
from the source, nothing imported or compiled). The prose around them is docs/performance.in.md:
``{{NAME}}`` marks a table or a value of :func:`values`. The README's sentence on what the install's compile
costs sits between ``<!-- install-cost -->`` and ``<!-- /install-cost -->`` and is :func:`install_sentence`.
A report that is missing or no longer reads as expected stops this tool with the report's name.
``--check`` exits 1 when docs/performance.md or the README's sentence is not what this writes
(tests/test_docs.py checks the same).
"""

from __future__ import annotations

import argparse
import ast
import glob
import json
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
REPORTS = os.path.join(ROOT, "docs", "reports")
TEMPLATE = os.path.join(ROOT, "docs", "performance.in.md")
OUT = os.path.join(ROOT, "docs", "performance.md")
README = os.path.join(ROOT, "README.md")
INSTALL_MARKS = ("<!-- install-cost -->", "<!-- /install-cost -->")


class ReportError(RuntimeError):
    """A report is missing or does not read as this tool expects; the message names it."""


# -- reading ------------------------------------------------------------------------------------------------
def report_json(name: str):
    path = os.path.join(REPORTS, name)
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError) as exc:
        raise ReportError(f"docs/reports/{name}: {exc}") from None


def report_text(name: str) -> str:
    try:
        with open(os.path.join(REPORTS, name)) as fh:
            return fh.read()
    except OSError as exc:
        raise ReportError(f"docs/reports/{name}: {exc}") from None


def find(pattern: str, text: str, name: str):
    """The groups of ``pattern``'s first match in report ``name``, or :class:`ReportError`."""
    m = re.search(pattern, text)
    if not m:
        raise ReportError(f"docs/reports/{name}: no line matches {pattern!r} (has the report's format changed?)")
    return m.groups()


def md_tables(text: str) -> list:
    """Every Markdown table of ``text``: ``[(heading above it, header cells, rows of cells)]``."""
    tables, heading, lines = [], "", text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("#"):
            heading = line.lstrip("#").strip()
        if line.startswith("|") and i + 1 < len(lines) and re.match(r"^\|(\s*:?-+:?\s*\|)+$", lines[i + 1]):
            header = _cells(line)
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(_cells(lines[i]))
                i += 1
            tables.append((heading, header, rows))
            continue
        i += 1
    return tables


def _cells(line: str) -> list:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def constant(path: str, name: str):
    """The value of the module-level constant ``name`` in ``path`` (relative to the repository), from its
    source: the documentation quotes the code without importing (or compiling) it."""
    with open(os.path.join(ROOT, path)) as fh:
        tree = ast.parse(fh.read(), path)
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(
            node, ast.AnnAssign) else []
        if any(isinstance(t, ast.Name) and t.id == name for t in targets):
            return ast.literal_eval(node.value)
    raise ReportError(f"{path}: no constant {name}")


def _g(x: float) -> str:
    return f"{x:g}"


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


# -- one bowl, offline (tools/bench.py) -----------------------------------------------------------------------
def bench_table() -> str:
    b = report_json("bench.json")
    rows = ["| setting | scheme | dt (s) | sub-steps a sample | diagnostics | times real time | ns a sub-step |",
            "|---|---|---|---|---|---|---|"]
    for s in b["settings"]:
        rows.append(f"| {s['setting']} | {s['scheme']} | {s['dt_s']:.3g} | {s['substeps']} | "
                    f"{'yes' if s['diagnostics'] else 'no'} | {s['times_real_time']:.1f} | {s['ns_per_substep']:.1f} |")
    return "\n".join(rows)


def against_table() -> str:
    """Every comparison of this tree with another commit kept in docs/reports (``tools/bench.py --against``)."""
    rows = ["| report | against | turns a setting | best, this / other | median of pairs, this / other |",
            "|---|---|---|---|---|"]
    paths = sorted(glob.glob(os.path.join(REPORTS, "*.json")))
    for path in paths:
        name = os.path.basename(path)
        r = report_json(name)
        if not isinstance(r, dict) or "against" not in r:
            continue
        best = [x["ratio_this_over_ref"] for x in r["rows"]]
        pairs = [x["median_pair_ratio"] for x in r["rows"] if "median_pair_ratio" in x]
        turns = f"{r['rounds']}" + (f" in {r['processes']} pairs of processes" if "processes" in r else "")
        rows.append(f"| [{name}](reports/{name}) | `{r['against']}` | {turns} | {min(best):.3f} to {max(best):.3f} | "
                    + (f"{min(pairs):.3f} to {max(pairs):.3f} |" if pairs else "- |"))
    return "\n".join(rows)


# -- voices, live (tools/bench_realtime.py) ------------------------------------------------------------------
def realtime_compute_table() -> str:
    r = report_json("bench_realtime.json")
    frames = sorted({c["blocksize"] for c in r["compute"]})
    voices = sorted({c["voices"] for c in r["compute"]})
    by = {(c["blocksize"], c["voices"]): c for c in r["compute"]}
    head = "| voices singing | " + " | ".join(
        f"{f} frames ({1e3 * f / _rate(r):.2f} ms): p50 / p99" for f in frames) + " |"
    rows = [head, "|---|" + "---|" * len(frames)]
    for v in voices:
        cells = [f"{_pct(by[f, v]['p50_budget'])} / {_pct(by[f, v]['p99_budget'])}" if (f, v) in by else "-"
                 for f in frames]
        rows.append(f"| {v} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _rate(r) -> float:
    """The sample rate of bench_realtime's compute rows, Hz (a row's budget is frames / rate)."""
    c = r["compute"][0]
    return c["blocksize"] / (1e-6 * c["p50_us"] / c["p50_budget"])


def realtime_partly_table() -> str:
    r = report_json("bench_realtime.json")
    full = [c for c in r["compute"] if c["blocksize"] == 128 and c["voices"] == 64]
    rows = ["| voices singing of 64 | p50 (us) | p99 (us) |", "|---|---|---|"]
    for p in r["partly_singing"] + ([dict(full[0], singing=64)] if full else []):
        rows.append(f"| {p['singing']} | {p['p50_us']:.0f} | {p['p99_us']:.0f} |")
    return "\n".join(rows)


def realtime_xrun_table() -> str:
    r = report_json("bench_realtime.json")
    streams = r["streams"]
    if not streams:
        return "No stream rows in the report (no JACK server could be started where it ran)."
    frames = sorted({s["blocksize"] for s in streams})
    compiled = sorted({s["voices"] for s in streams if s["callback"] == "compiled"})
    python = sorted({s["voices"] for s in streams if s["callback"] == "python"})

    def above(f, kind, v, load):
        hit = [s for s in streams if s["blocksize"] == f and s["callback"] == kind and s["voices"] == v
               and s["python_load"] == load]
        return f"{hit[0]['above_floor']:+d}" if hit else "-"

    cv = " / ".join(map(str, compiled))
    pv = " / ".join(map(str, python))
    rows = [f"| frames | floor, before and after | compiled, {cv} voices | the same, a Python thread busy | "
            f"Python callback, {pv} voices | the same, a Python thread busy |", "|---|---|---|---|---|---|"]
    for f in frames:
        floors = [s["xruns"] for s in streams if s["blocksize"] == f and s["callback"].startswith("compiled (floor")]
        cells = [" / ".join(above(f, kind, v, load) for v in vs)  # in the header's order
                 for kind, vs in (("compiled", compiled), ("python", python)) for load in (False, True)]
        rows.append(f"| {f} | {', '.join(map(str, floors))} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


# -- the plugin (tools/bench_plugin.py) ----------------------------------------------------------------------
def plugin_values() -> dict:
    name = "bench_plugin.md"
    text = report_text(name)
    command, when = find(r"`(python tools/bench_plugin\.py[^`]*)` on [^,]+, ([0-9-]+)", text, name)
    ratio, = find(r"Plugin / render: \*\*([0-9.]+)\*\*", text, name)
    p50, p99 = find(r"p50 \*\*([0-9.]+) %\*\*, p99 \*\*([0-9.]+) %\*\*", text, name)
    heading, header, rows = next(t for t in md_tables(text) if "real time" in t[1])
    render = next(r for r in rows if "render" in r[0])
    plug = next(r for r in rows if "VST3" in r[0])
    clip, = find(r"## ([^:\n]+): the VST3", text, name)
    voices_line, = find(r"## ([^\n]*host blocks[^\n]*)", text, name)
    same = "bit for bit the same" in text
    return {"PLUGIN_COMMAND": command, "PLUGIN_DATE": when, "PLUGIN_RATIO": ratio, "PLUGIN_P50": p50,
            "PLUGIN_P99": p99, "PLUGIN_RENDER_S": render[1], "PLUGIN_RENDER_X": render[3], "PLUGIN_VST3_S": plug[1],
            "PLUGIN_VST3_X": plug[3], "PLUGIN_CLIP": clip, "PLUGIN_VOICES": voices_line,
            "PLUGIN_SAME": "the two outputs bit for bit the same" if same else "the outputs differ"}


# -- maps (tools/bench_map.py) -------------------------------------------------------------------------------
def map_table() -> str:
    r = report_json("bench_map.json")
    rows = ["| map (Bowl 2, soft puja, outside) | points | wall (s) | ms a point | simulated s a wall s |",
            "|---|---|---|---|---|"]
    for x in r["rows"]:
        sim = f"{x['simulated_s_per_wall_s']:.0f}" if "simulated_s_per_wall_s" in x else "-"
        rows.append(f"| {x['map']} | {x['points']} | {x['wall_s']:.2f} | {x['ms_per_point']:.2f} | {sim} |")
    return "\n".join(rows)


# -- install and the first run (tools/bench_startup.py) --------------------------------------------------------
def startup() -> dict:
    """bench_startup.md read back: ``installs`` {label: seconds}, ``commands`` {label: {command: (first, warm)}},
    ``pairs`` [(with, without, difference)], ``mean``, ``low``, ``high`` (the install's extra seconds, as the
    report gives them), ``command`` (that wrote it), ``cores`` (None where the report does not say)."""
    name = "bench_startup.md"
    text = report_text(name)
    command, = find(r"Written by `(python tools/bench_startup\.py[^`]*)`", text, name)
    cores = re.search(r"\((\d+) CPU cores\)", text)
    installs, commands, pairs = {}, {}, []
    for heading, header, rows in md_tables(text):
        m = re.match(r"(.+): `pip install \.` took ([0-9.]+) s", heading)
        if m:
            installs[m.group(1)] = float(m.group(2))
            commands[m.group(1)] = {r[0].strip("`"): (float(r[1]), float(r[2])) for r in rows}
        elif header[:2] == ["pair", "compiled at install (s)"]:
            pairs = [(float(r[1]), float(r[2]), float(r[3])) for r in rows]  # the difference as the report gives it
    if set(installs) != {"compiled at install", "compiled on first use"}:
        raise ReportError(f"docs/reports/{name}: expected an install compiled at install and one compiled on first "
                          f"use, found {sorted(installs)}")
    if pairs:
        mean, low, high = map(float, find(r"Mean difference ([+-][0-9.]+) s \(from ([+-][0-9.]+) to ([+-][0-9.]+) s\)",
                                          text, name))
        if "--install-rounds" not in command:  # reports before the tool wrote its options: as many rounds as pairs
            command += f" --install-rounds {len(pairs)}"
    else:  # one pair: the two installs above
        a, b = installs["compiled at install"], installs["compiled on first use"]
        pairs = [(a, b, a - b)]
        mean = low = high = a - b
    return {"installs": installs, "commands": commands, "pairs": pairs, "mean": mean, "low": low, "high": high,
            "command": command, "cores": int(cores.group(1)) if cores else None}


def first_run_table() -> str:
    s = startup()
    at, lazy = s["commands"]["compiled at install"], s["commands"]["compiled on first use"]
    rows = ["| command | compiled at install: first run (s) | warm (s) | compiled on first use: first run (s) | "
            "warm (s) |", "|---|---|---|---|---|"]
    for cmd in at:
        b = lazy.get(cmd, (float("nan"), float("nan")))
        rows.append(f"| `{cmd}` | {at[cmd][0]:.2f} | {at[cmd][1]:.2f} | {b[0]:.2f} | {b[1]:.2f} |")
    return "\n".join(rows)


def install_table() -> str:
    s = startup()
    rows = ["| pair | `pip install .` (s) | with `SINGINGBOWL_NO_PRECOMPILE=1` (s) | the compile's cost (s) |",
            "|---|---|---|---|"]
    rows += [f"| {k + 1} | {a:.1f} | {b:.1f} | {d:+.1f} |" for k, (a, b, d) in enumerate(s["pairs"])]
    return "\n".join(rows)


def install_sentence() -> str:
    """The README's words on the install's compile, from bench_startup.md."""
    s = startup()
    n = len(s["pairs"])
    spread = (f"{s['low']:.0f} to {s['high']:.0f} s over {n} pairs of fresh installs" if n > 1
              else "one pair of installs")
    where = f" on {s['cores']} cores" if s["cores"] else ""
    return (f"the compile adds about {s['mean']:.0f} s to the install{where}, {spread} in "
            "[docs/reports/bench_startup.md](docs/reports/bench_startup.md)")


# -- the panel left open (tools/panel_soak.py) ---------------------------------------------------------------
def panel_values() -> dict:
    name = "panel_soak.md"
    text = report_text(name)
    command, = find(r"Written by `(python tools/panel_soak\.py[^`]*)`", text, name)
    memory, = find(r"- memory: ([^;\n]+)", text, name)
    xruns, = find(r"- xruns with the panel open: ([^;\n]+)", text, name)
    return {"PANEL_COMMAND": command, "PANEL_MEMORY": memory, "PANEL_XRUNS": xruns}


# -- the page ------------------------------------------------------------------------------------------------
def values() -> dict:
    b = report_json("bench.json")
    live = next(s for s in b["settings"] if s["setting"] == "live default")
    ref = next(s for s in b["settings"] if s["setting"] == "reference")
    rt = report_json("bench_realtime.json")
    full = next(c for c in rt["compute"] if c["blocksize"] == 128 and c["voices"] == 64)
    paths = rt["paths_s_per_block"]
    maps = report_json("bench_map.json")
    s = startup()
    v = {
        "BENCH_TABLE": bench_table(), "AGAINST_TABLE": against_table(),
        "BENCH_CORES": str(b["cpu_count"]), "BENCH_BOWL": b["bowl"], "BENCH_PUJA": b["puja"],
        "LIVE_X": f"{live['times_real_time']:.0f}", "REFERENCE_X": f"{ref['times_real_time']:.0f}",
        "LIVE_TARGET_X": _g(b["targets"]["live_times_real_time"]),
        "REFERENCE_TARGET_X": _g(b["targets"]["reference_times_real_time"]),
        "COLD_S": f"{b['startup']['cold_compile_s']:.1f}", "WARM_S": f"{b['startup']['warm_cache_s']:.1f}",
        "E2E_SECONDS": _g(b["end_to_end"]["seconds"]), "E2E_CLI_X": f"{b['end_to_end']['cli_times_real_time']:.0f}",
        "E2E_KERNEL_X": f"{b['end_to_end']['kernel_times_real_time']:.0f}",
        "E2E_RATIO": f"{b['end_to_end']['ratio']:.2f}",
        "REALTIME_COMPUTE": realtime_compute_table(), "REALTIME_PARTLY": realtime_partly_table(),
        "REALTIME_XRUNS": realtime_xrun_table(),
        "VOICE_US": f"{full['p50_us'] / 64:.1f}", "FULL_P99": _pct(full["p99_budget"]),
        "ONE_BY_ONE_US": f"{1e6 * paths['one_by_one']:.0f}", "SIDE_BY_SIDE_US": f"{1e6 * paths['side_by_side']:.0f}",
        "LANES_SPEEDUP": f"{paths['one_by_one'] / paths['side_by_side']:.2f}",
        "MAP_TABLE": map_table(), "MAP_CORES": str(maps["machine"]["cpu_count"]),
        "MAP_TARGET_LINEAR_S": _g(maps["targets"]["linear_64x64_s"]),
        "MAP_TARGET_TD_S": _g(maps["targets"]["time_domain_32x32_2_workers_s"]),
        "FIRST_RUN_TABLE": first_run_table(), "INSTALL_TABLE": install_table(),
        "STARTUP_COMMAND": s["command"], "INSTALL_MEAN": f"{s['mean']:+.1f}", "INSTALL_LOW": f"{s['low']:+.1f}",
        "INSTALL_HIGH": f"{s['high']:+.1f}", "INSTALL_PAIRS": str(len(s["pairs"])),
        "INSTALL_WITH": f"{s['installs']['compiled at install']:.1f}",
        "INSTALL_WITHOUT": f"{s['installs']['compiled on first use']:.1f}",
        # the code's own constants
        "LANES": str(constant("singingbowl/lanes.py", "LANES")),
        "LANES_MIN": str(constant("synth/block.py", "LANES_MIN")),
        "MAX_DIAGNOSTICS_S": _g(constant("synth/cli/options.py", "MAX_DIAGNOSTICS_S")),
        "PRECOMPILE_JOBS": str(len(constant("singingbowl/precompile.py", "JOBS"))),
        "PRECOMPILE_PARTS": ", ".join(f"`{p}`" for job in constant("singingbowl/precompile.py", "JOBS") for p in job),
    }
    v.update(plugin_values())
    v.update(panel_values())
    return v


def page() -> str:
    with open(TEMPLATE) as fh:
        text = fh.read()
    v = values()
    missing = sorted(set(re.findall(r"\{\{(\w+)\}\}", text)) - set(v))
    if missing:
        raise ReportError(f"docs/performance.in.md: no value for {', '.join(missing)}")
    text = re.sub(r"\{\{(\w+)\}\}", lambda m: v[m.group(1)], text)
    head = "<!-- written by tools/performance_doc.py from docs/performance.in.md and docs/reports/: edit those -->\n"
    return head + text


def readme(text: str | None = None) -> str:
    """The README with its install sentence as :func:`install_sentence` writes it."""
    if text is None:
        with open(README) as fh:
            text = fh.read()
    start, end = INSTALL_MARKS
    pattern = re.compile(re.escape(start) + ".*?" + re.escape(end), re.S)
    if not pattern.search(text):
        raise ReportError(f"README.md: no {start} ... {end} marks")
    return pattern.sub(lambda m: start + install_sentence() + end, text, count=1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when docs/performance.md or README.md is out of date")
    args = ap.parse_args(argv)
    try:
        text, new_readme = page(), readme()
    except ReportError as exc:
        print(f"performance_doc: {exc}", file=sys.stderr)
        return 2
    with open(README) as fh:
        old_readme = fh.read()
    if args.check:
        stale = [name for name, path, new in (("docs/performance.md", OUT, text), ("README.md", README, new_readme))
                 if not os.path.exists(path) or open(path).read() != new]
        if stale:
            print(f"{' and '.join(stale)} out of date: run python tools/performance_doc.py", file=sys.stderr)
            return 1
        return 0
    with open(OUT, "w") as fh:
        fh.write(text)
    if new_readme != old_readme:
        with open(README, "w") as fh:
            fh.write(new_readme)
    print("wrote", os.path.relpath(OUT, ROOT), "and README.md's install sentence")
    return 0


if __name__ == "__main__":
    sys.exit(main())
