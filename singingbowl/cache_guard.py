"""Keep Numba's on-disk cache of the kernels in step with their sources.

Numba invalidates a cached function when *its own* source file changes, but it
freezes module-level constants imported from other modules (the array layout
in :mod:`singingbowl.layout`) and inlines functions from other files
(:mod:`singingbowl.friction`). Editing one of those files alone would leave a
stale kernel that indexes the arrays with old offsets. This guard hashes all
the sources the kernels are built from and, when the hash changes, removes
the cached kernels before Numba loads them.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent
#: the files the physics kernel is compiled from
KERNEL_SOURCES = tuple(_PACKAGE / name for name in ("layout.py", "integrator.py", "friction.py", "numba_flags.py",
                                                      "rim.py", "substep.py", "kernel.py", "lanes.py"))


def sources_hash(sources) -> str:
    """SHA-256 of the given source files."""
    digest = hashlib.sha256()
    for path in sources:
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


def ensure_fresh_cache(package_dir=_PACKAGE, modules=("kernel", "friction", "rim", "substep", "lanes"),
                       sources=KERNEL_SOURCES, tag="singingbowl-kernel") -> None:
    """Remove the cached Numba functions of ``modules`` (in ``package_dir``) if any
    of ``sources`` changed since they were cached."""
    cache = Path(package_dir) / "__pycache__"
    stamp = cache / f"{tag}-sources.sha256"
    current = sources_hash(sources)
    try:
        if stamp.read_text() == current:
            return
    except OSError:
        pass
    try:
        for module in modules:
            for path in cache.glob(f"{module}.*.nb[ic]"):
                path.unlink()
        cache.mkdir(exist_ok=True)
        stamp.write_text(current)
    except OSError:
        # read-only install: Numba then caches elsewhere, keyed on reinstalled files
        pass
