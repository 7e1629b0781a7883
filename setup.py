"""Build hook: compile the kernels into the wheel (pyproject.toml holds everything else).

``pip install .`` builds a wheel; after the sources are copied into the build tree, the kernels are
compiled there (``python -m singingbowl.precompile``; what it adds to the install: docs/reports/bench_startup.md), so that Numba's cache files
sit beside the sources they were compiled from and are installed with them: the first ``render``,
``play``, score, MIDI file or map then starts within a few seconds instead of compiling for 10-50 s.
Numba loads them only where the source content, its version and the CPU match (else it compiles, as
without them). ``SINGINGBOWL_NO_PRECOMPILE=1`` skips it; an editable install compiles on first use.
"""

import os
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildPyPrecompiled(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        build_lib = os.path.abspath(self.build_lib)
        # a build folder reused: no cache of an earlier build in this wheel (also when this one skips the compile)
        for folder, _, files in os.walk(build_lib):
            for name in files:
                if name.endswith((".nbi", ".nbc", "-sources.sha256")):
                    os.unlink(os.path.join(folder, name))
        if os.environ.get("SINGINGBOWL_NO_PRECOMPILE"):
            return
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        # the build tree first; the rest of the path is where the build's own requirements are
        env["PYTHONPATH"] = os.pathsep.join([build_lib] + [p for p in [os.environ.get("PYTHONPATH")] if p])
        print("singingbowl: compiling the kernels for this machine, once (docs/performance.md)", flush=True)
        done = subprocess.run([sys.executable, "-m", "singingbowl.precompile"], env=env, cwd=build_lib)
        if done.returncode != 0:
            print("singingbowl: the kernels were not compiled ahead (the first run of each command will)",
                  flush=True)


setup(cmdclass={"build_py": BuildPyPrecompiled})
