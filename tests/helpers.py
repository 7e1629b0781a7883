"""Small helpers shared by the tests."""

from dataclasses import replace

import numpy as np

from singingbowl import BowlEngine


def damped(bowl, zeta=0.02):
    """The same bowl with heavy modal damping, to reach equilibrium quickly."""
    n = bowl.n_modes
    return replace(bowl, damping_a=np.full(n, zeta), damping_b=np.full(n, zeta))


def run_engine(bowl, puja, seconds, *, force=3.0, speed=0.3, side="external", sample_rate=48000.0,
               theta=0.0, **kw):
    """Run a BowlEngine from rest; returns (engine, out, diag)."""
    e = BowlEngine(bowl, puja, sample_rate, side=side, **kw)
    e.contact_angle = theta
    n = int(round(seconds * sample_rate))
    out, diag = e.run(np.full(n, force), np.full(n, speed))
    return e, out, diag


def modal_energies(engine):
    """Energy per mode pair (J) from the engine's state."""
    n = engine.bowl.n_modes
    st, c = engine.state, engine.coef
    qa, va, qb, vb = st[:n], st[n:2 * n], st[2 * n:3 * n], st[3 * n:4 * n]
    return 0.5 * (c[0, 6] * va**2 + c[0, 8] * qa**2 + c[1, 6] * vb**2 + c[1, 8] * qb**2)
