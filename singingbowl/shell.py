"""Modal masses of a bowl from thin-shell theory.

The seed paper does not publish modal masses. A thin ring that moves as a
whole with the rim has ``m_n = (M/2)(1 + 1/n^2)`` for a unit radial rim
amplitude, but a bowl's wall moves less and less towards its base. We use
Rayleigh's inextensional modes of a hemispherical shell (pole at ``phi = 0``,
rim at ``phi = pi/2``; Rayleigh, *Theory of Sound* §235; used for bowls by
Terwagne & Bush 2011)::

    U_phi = U_theta = sin(phi) tan^n(phi/2),   W = (n + cos(phi)) tan^n(phi/2)

and define the modal mass for a unit radial rim amplitude (``W = n`` at the
rim) with the mass spread evenly over the shell::

    m_n / M = (1 / (2 n^2)) * integral_0^{pi/2} (2 sin^2 phi + (n + cos phi)^2)
                                       tan^{2n}(phi/2) sin(phi) dphi

This gives 0.191 M for n = 2, falling to 0.033 M for n = 8 (the ring estimate
is 0.625 M and 0.508 M). See ``docs/physics.md`` for why this matters: the
modal masses decide whether internal rubbing is stable.
"""

from __future__ import annotations

import numpy as np

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(96)


def hemispherical_mass_fraction(n):
    """``m_n / M`` of Rayleigh's inextensional hemispherical-shell mode n.

    Parameters
    ----------
    n : int or array_like of int
        Circumferential orders (>= 2).

    Returns
    -------
    np.ndarray
        Modal mass over total shell mass, for a unit radial rim amplitude.
    """
    n = np.atleast_1d(np.asarray(n, dtype=np.float64))
    phi = 0.25 * np.pi * (_NODES + 1.0)  # Gauss-Legendre on [0, pi/2]
    w = 0.25 * np.pi * _WEIGHTS
    t = np.tan(phi / 2)[None, :] ** (2 * n[:, None])
    f = (2 * np.sin(phi) ** 2 + (n[:, None] + np.cos(phi)) ** 2) * t * np.sin(phi)
    return (f @ w) / (2 * n**2)


def ring_mass_fraction(n):
    """``m_n / M = (1 + 1/n^2) / 2`` of a thin ring moving with the rim."""
    n = np.atleast_1d(np.asarray(n, dtype=np.float64))
    return 0.5 * (1 + 1 / n**2)
