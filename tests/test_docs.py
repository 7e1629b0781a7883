"""The documentation cannot drift from the code: generated pages are current, links, paths and symbols resolve,
every doc is in the index, and every number of the performance page and the README's install cost is a report's."""

import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
REPORTS = DOCS / "reports"


def _tool(name):
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        return __import__(name)
    finally:
        sys.path.pop(0)


def _pages():
    """README.md and every Markdown page under docs/."""
    return [ROOT / "README.md"] + sorted(DOCS.glob("**/*.md"))


def test_the_control_page_is_made_from_the_code_tables():
    control_doc = _tool("control_doc")
    text = control_doc.page()
    assert (DOCS / "control.md").read_text() == text, "run python tools/control_doc.py"
    from singingbowl.params import PARAMETERS
    from singingbowl.synth.midi import MidiMap

    for p in PARAMETERS:  # every parameter, and its range, is on the page
        assert f"`{p.id}`" in text and (p.taper == "choice" or f"{p.maximum:g}" in text)
    from dataclasses import fields

    for f in fields(MidiMap):
        assert f"| `{f.name}` |" in text, f.name


def test_the_performance_page_and_the_readmes_install_cost_are_made_from_the_reports():
    performance_doc = _tool("performance_doc")
    assert (DOCS / "performance.md").read_text() == performance_doc.page(), "run python tools/performance_doc.py"
    readme = (ROOT / "README.md").read_text()
    assert readme == performance_doc.readme(readme), "run python tools/performance_doc.py"


def test_every_report_the_performance_page_reads_is_cited_with_its_command():
    page = (DOCS / "performance.md").read_text()
    for name, command in (("bench.json", "python tools/bench.py"),
                          ("bench_realtime.json", "python tools/bench_realtime.py"),
                          ("bench_plugin.md", "python tools/bench_plugin.py"),
                          ("bench_map.json", "python tools/bench_map.py"),
                          ("bench_startup.md", "python tools/bench_startup.py"),
                          ("panel_soak.md", "python tools/panel_soak.py")):
        assert f"(reports/{name})" in page and command in page, name
    assert "{{" not in page


def test_the_readmes_install_cost_is_the_startup_reports_within_5_s():
    """The README says what the build's compile adds to ``pip install .`` as the startup benchmark measured it
    (read here from the report itself, not from the tool that writes the sentence)."""
    readme = (ROOT / "README.md").read_text()
    said = re.search(r"adds about (\d+(?:\.\d+)?) s to the install", readme)
    assert said, "the README says what the compile adds to the install"
    assert "(docs/reports/bench_startup.md)" in readme
    report = (REPORTS / "bench_startup.md").read_text()
    mean = re.search(r"Mean difference ([+-]?[0-9.]+) s", report)
    if mean:
        measured = float(mean.group(1))
    else:  # one pair: the two installs of the report
        took = dict(re.findall(r"## (compiled at install|compiled on first use): `pip install \.` took ([0-9.]+) s",
                               report))
        measured = float(took["compiled at install"]) - float(took["compiled on first use"])
    assert abs(float(said.group(1)) - measured) <= 5, (said.group(0), measured)


def test_the_readme_is_a_landing_page_whose_links_resolve():
    readme = (ROOT / "README.md").read_text()
    assert len(readme) < 8000, "the reference lives in docs/"
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", readme):
        assert (ROOT / target).exists(), target


def _slug(heading: str) -> str:
    """A heading's anchor as GitHub makes it."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page: Path) -> set:
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    return {_slug(h) for h in re.findall(r"^#+ (.+)$", text, re.M)}


@pytest.mark.parametrize("page", _pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_of_a_page_resolves_with_its_anchor(page):
    for target, anchor in re.findall(r"\]\(([^)#\s]*)(?:#([^)\s]*))?\)", page.read_text()):
        if re.match(r"^[a-z]+:", target):
            continue  # a web address
        path = (page.parent / target) if target else page
        assert path.exists(), (page.name, target)
        if anchor and path.suffix == ".md":
            assert anchor in _anchors(path), (page.name, target, anchor)


#: a path in the repository as the docs write it (a placeholder in capitals, GITREF or NAME, is not a path)
_PATH = re.compile(r"(?<![\w/.-])((?:docs|synth|singingbowl|tools|tests|examples|presets)/[\w./-]*[\w/])")


def _mentioned_paths(text):
    return [p for p in _PATH.findall(text) if not re.search(r"[A-Z]{3,}", p)]


def test_every_path_the_docs_and_the_tools_name_exists():
    """A moved file is moved in every page and every tool's docstring that names it."""
    missing = []
    for page in _pages():
        missing += [(page.name, p) for p in _mentioned_paths(page.read_text()) if not (ROOT / p).exists()]
    for tool in sorted((ROOT / "tools").glob("*.py")):
        doc = ast.get_docstring(ast.parse(tool.read_text())) or ""
        missing += [(tool.name, p) for p in _mentioned_paths(doc) if not (ROOT / p).exists()]
    assert not missing


def _defines(path: Path, dotted: str) -> bool:
    """Whether the module at ``path`` defines ``dotted`` (a function, class or constant, or Class.method)."""
    scope = ast.parse(path.read_text()).body
    for name in dotted.split("."):
        found = None
        for node in scope:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.name == name:
                found = node
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                if any(isinstance(t, ast.Name) and t.id == name for t in targets):
                    found = node
        if found is None:
            return False
        scope = getattr(found, "body", [])
    return True


def test_every_file_and_symbol_the_docs_name_exists():
    """``synth/block.py:render_block``: the file exists and defines the symbol (architecture.md's pictures)."""
    named = 0
    for page in _pages():
        for path, symbol in re.findall(r"((?:synth|singingbowl)/[\w/]+\.py):([A-Za-z_][\w.]*\w)", page.read_text()):
            named += 1
            assert (ROOT / path).exists() and _defines(ROOT / path, symbol), (page.name, f"{path}:{symbol}")
    assert named > 40


def test_every_doc_is_in_the_index():
    index = (DOCS / "README.md").read_text()
    linked = {(DOCS / t).resolve() for t in re.findall(r"\]\(([^)#\s]+)", index)}
    docs = [p for p in sorted(DOCS.glob("**/*")) if p.suffix in (".md", ".json") and p != DOCS / "README.md"]
    assert docs and not [str(p.relative_to(DOCS)) for p in docs if p.resolve() not in linked]


def test_the_reports_are_apart_from_the_guides():
    """docs/ holds guides; what a tool measured is in docs/reports/."""
    assert not list(DOCS.glob("*.json"))
    for page in DOCS.glob("*.md"):
        head = page.read_text()[:400]
        # pages made by a tool: from templates, or (why-internal.md) the research answer tools/why_internal.py writes
        generated = page.name in ("control.md", "performance.md", "plugin.md", "why-internal.md")
        assert generated or not re.search(r"^(Written|Made) by `", head, re.M), page.name


def test_the_architecture_page_has_a_line_for_every_room_and_every_tool():
    page = (DOCS / "architecture.md").read_text()
    rooms = ["singingbowl/", "synth/*.py"] + [f"synth/{p.parent.name}/" for p in sorted((ROOT / "synth").glob(
        "*/__init__.py"))]
    for room in rooms:
        assert re.search(rf"^\| `{re.escape(room)}`", page, re.M), room
    for tool in sorted((ROOT / "tools").glob("*.py")):
        assert re.search(rf"^\| `tools/{tool.name}` \|", page, re.M), tool.name
