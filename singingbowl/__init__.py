"""singingbowl: physical model of a Tibetan singing bowl rubbed or struck by a puja.

The physics of the seed paper ("When singing bowls don't sing") and of Inacio,
Henrique & Antunes (2006): modal pairs of a bowl, a rigid puja with penalty
contact and velocity-weakening friction travelling round the rim, an exact
modal integrator and a Numba block kernel. No audio I/O, no threads.
"""

from . import checkout as _checkout

_checkout.install()  # a source checkout: synth/ and presets/ are singingbowl.synth and singingbowl.bank

from .engine import BowlEngine  # noqa: E402
from .linear import steady_sliding_stability  # noqa: E402
from .model import Bowl, Listener, Puja  # noqa: E402
from .presets import PresetError, load_bowl, load_puja  # noqa: E402
from .simulate import SimulationResult, simulate  # noqa: E402

__all__ = [
    "Bowl", "BowlEngine", "Listener", "PresetError", "Puja", "SimulationResult",
    "load_bowl", "load_puja", "simulate", "steady_sliding_stability",
]
__version__ = "0.1.0"
