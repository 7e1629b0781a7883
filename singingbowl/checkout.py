"""A source checkout imports as the installed package does.

``pip install .`` installs ``synth/`` as ``singingbowl.synth`` and ``presets/`` as ``singingbowl.bank``, by
the ``[tool.setuptools.package-dir]`` table of ``pyproject.toml``. Run from the checkout's root (a script, the
REPL, ``python -c``, ``python -m singingbowl``), Python imports this folder first, which holds the physics but
not those two. :func:`install` reads the same table and finds them where they are, so that the checkout is a
complete package by the one mapping the install uses (setuptools' editable installs work the same way). In an
installed package (no ``pyproject.toml`` beside this folder, or ``synth`` inside it) it does nothing.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys
from pathlib import Path

_HERE = Path(__file__).resolve().parent


def package_dirs(pyproject: Path) -> dict:
    """The ``package-dir`` mapping of ``pyproject`` for the subpackages of ``singingbowl``: name -> folder."""
    import tomllib

    try:
        table = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]["package-dir"]
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    return {name: (pyproject.parent / folder).resolve() for name, folder in table.items()
            if name.startswith("singingbowl.") and (pyproject.parent / folder / "__init__.py").is_file()}


class _CheckoutFinder(importlib.abc.MetaPathFinder):
    """Finds the mapped subpackages (and only those) in the checkout's folders."""

    def __init__(self, mapping: dict):
        self.mapping = mapping

    def find_spec(self, fullname, path=None, target=None):
        folder = self.mapping.get(fullname)
        if folder is None:
            return None
        return importlib.util.spec_from_file_location(fullname, folder / "__init__.py",
                                                      submodule_search_locations=[str(folder)])


def install() -> bool:
    """Map the checkout's folders when this package is a source checkout; whether it did."""
    pyproject = _HERE.parent / "pyproject.toml"
    if (_HERE / "synth").exists() or not pyproject.is_file():
        return False
    if any(isinstance(f, _CheckoutFinder) for f in sys.meta_path):
        return True
    mapping = package_dirs(pyproject)
    if not mapping:
        return False
    sys.meta_path.insert(0, _CheckoutFinder(mapping))
    return True
