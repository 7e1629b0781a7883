"""The documentation cannot drift from the code: generated tables are current, links resolve."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_control_page_is_made_from_the_code_tables():
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import control_doc
    finally:
        sys.path.pop(0)
    text = control_doc.page()
    assert (ROOT / "docs" / "control.md").read_text() == text, "run python tools/control_doc.py"
    from singingbowl.params import PARAMETERS
    from singingbowl.synth.midi import MidiMap

    for p in PARAMETERS:  # every parameter, and its range, is on the page
        assert f"`{p.id}`" in text and (p.taper == "choice" or f"{p.maximum:g}" in text)
    from dataclasses import fields

    for f in fields(MidiMap):
        assert f"| `{f.name}` |" in text, f.name


def test_the_readme_is_a_landing_page_whose_links_resolve():
    readme = (ROOT / "README.md").read_text()
    assert len(readme) < 8000, "the reference lives in docs/"
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", readme):
        assert (ROOT / target).exists(), target
    for doc in (ROOT / "docs").glob("*.md"):
        for target in re.findall(r"\]\(([^)#:]+\.(?:md|png))(?:#[^)]*)?\)", doc.read_text()):
            assert (doc.parent / target).exists(), (doc.name, target)
