"""What the plugin's window draws of the voices (singingbowl.synth.view): the mode pattern's orientation, the
stick, which voices sound."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from singingbowl.layout import C_MASS, C_STIFF, P_RADIUS, state_layout
from singingbowl.synth.processor import Processor
from singingbowl.synth.view import (N_VIEW_FIELDS, N_VIEW_GLOBAL, VF_ACTIVE, VF_CONTACT, VF_ON_RIM, VF_ORDER,
                                    VF_PATTERN, VF_RADIUS, VF_SIDE, VG_SOUNDING, pattern_of, view_length,
                                    view_snapshot)

FS = 48000.0


@pytest.fixture(scope="module")
def proc():
    p = Processor(voices=2)
    p.prepare(FS, 1024)
    return p


def _view(proc):
    out = np.full(view_length(proc.pool.arrays.states.shape[0]), np.nan)
    view_snapshot(proc.pool.arrays, out)
    return out


def _voice(out, v):
    return out[N_VIEW_GLOBAL + v * N_VIEW_FIELDS:N_VIEW_GLOBAL + (v + 1) * N_VIEW_FIELDS]


@settings(max_examples=40, deadline=None)
@given(phi=st.floats(-math.pi / 4 + 1e-6, math.pi / 4 - 1e-6, allow_subnormal=False),
       phase=st.floats(0, 2 * math.pi, allow_subnormal=False), k=st.integers(0, 3))
def test_a_standing_wave_is_seen_where_its_antinodes_are(proc, phi, phase, k):
    """A standing (n,0) wave with its antinode at phi (q_A = A cos(n phi), q_B = A sin(n phi), any phase of its
    period) is seen at phi, modulo pi / n: the view finds the pair with most energy and its orientation. (No
    subnormal draws: a plugin loaded in the session by pedalboard sets flush-to-zero for the process, DPF's
    -ffast-math, and hypothesis refuses subnormals then.)"""
    a = proc.pool.arrays
    n = a.orders.shape[1]
    L = state_layout(n)
    state = np.zeros_like(a.states[0])
    order = int(a.orders[0, k])
    stiff = 0.5 * (a.coefs[0, 0, C_STIFF, k] + a.coefs[0, 1, C_STIFF, k])
    mass = 0.5 * (a.coefs[0, 0, C_MASS, k] + a.coefs[0, 1, C_MASS, k])
    w = math.sqrt(stiff / mass)
    amp = 1e-6
    state[L.qa + k] = amp * math.cos(order * phi) * math.cos(phase)
    state[L.qb + k] = amp * math.sin(order * phi) * math.cos(phase)
    state[L.va + k] = -amp * w * math.cos(order * phi) * math.sin(phase)
    state[L.vb + k] = -amp * w * math.sin(order * phi) * math.sin(phase)
    i, seen, energy = pattern_of(state, a.coefs[0], a.orders[0], n)
    assert i == k and energy > 0
    period = math.pi / order
    d = (seen - phi) % period
    assert min(d, period - d) < 1e-6, (seen, phi, order)


def test_the_view_of_a_rub_and_a_strike(proc):
    """A rubbed voice is seen sounding, on the rim, outside, at its stick's angle, its (2,0) pattern where the
    panel's formula puts it; a voice at rest is not sounding; the count says so."""
    proc.send("/bowl/0/press")
    for _ in range(60):
        proc.pool.render(1024)
    out = _view(proc)
    rub, rest = _voice(out, 0), _voice(out, 1)
    assert out[VG_SOUNDING] == 1.0
    assert rub[VF_ACTIVE] == 1.0 and rub[VF_ON_RIM] == 1.0 and rub[VF_SIDE] == 1.0 and rub[VF_ORDER] == 2.0
    a = proc.pool.arrays
    L = state_layout(a.orders.shape[1])
    s = a.states[0]
    assert rub[VF_CONTACT] == pytest.approx(math.atan2(s[L.sin_c], s[L.cos_c]))
    assert rub[VF_RADIUS] == a.params[0, P_RADIUS] and 0.03 < rub[VF_RADIUS] < 0.3
    # the panel's formula for the (2,0) (synth/live/panel.py), the first mode pair
    w = 2 * math.pi * 0.5 * float(proc.pool.presets[0][0].frequency_a_hz[0] + proc.pool.presets[0][0].frequency_b_hz[0])
    qa, va, qb, vb = s[L.qa], s[L.va] / w, s[L.qb], s[L.vb] / w
    panel = 0.5 * math.atan2(2 * (qa * qb + va * vb), (qa * qa + va * va) - (qb * qb + vb * vb)) / 2
    d = (rub[VF_PATTERN] - panel) % (math.pi / 2)
    assert min(d, math.pi / 2 - d) < 0.02, (rub[VF_PATTERN], panel)  # the pair's mean frequency against (A+B)/2
    assert rest[VF_ACTIVE] == 0.0 and rest[VF_ON_RIM] == 0.0
    proc.send("/bowl/0/side", "internal")
    for _ in range(40):
        proc.pool.render(1024)
    assert _voice(_view(proc), 0)[VF_SIDE] == -1.0
