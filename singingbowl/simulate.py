"""``simulate``: run one bowl and its puja for a given time and collect the results."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .engine import GAP_M, LIFT_S, BowlEngine
from .layout import DIAG_NAMES, N_DIAG, STATUS_OK
from .model import Bowl, Listener, Puja
from .params import BY_ID
from .presets import load_bowl, load_puja


@dataclass
class SimulationResult:
    """Audio and diagnostics of a run, at the output rate.

    Attributes
    ----------
    sample_rate : float
        Output rate, Hz.
    t : np.ndarray [shape=(n,)]
        Time at the end of each output sample, s.
    listener : np.ndarray [shape=(channels, n)]
        What each listener hears: radial rim velocity at its azimuth, weighted
        per mode, m/s.
    diagnostics : dict[str, np.ndarray]
        Per-sample quantities named in :data:`singingbowl.layout.DIAG_NAMES`
        (velocities m/s, forces N, powers W, energies J, positions m).
    parameters : dict
        Everything the run used (bowl, puja, side, force, speed, steps ...).
    state : np.ndarray
        Final state vector (can be given back to ``simulate`` to resume).
    unstable : bool
        True when the voice went unstable and was muted and reset.
    """

    sample_rate: float
    t: np.ndarray
    listener: np.ndarray
    diagnostics: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    state: np.ndarray = None
    unstable: bool = False

    def __getitem__(self, name):
        return self.diagnostics[name]

    def energy_residual(self) -> np.ndarray:
        """Energy balance residual per sample, J.

        ``(E_modal + E_puja)[i] - (E_modal + E_puja)[i-1]`` minus the works
        of friction, push and moving load less the modal and contact damping
        losses over sample ``i`` (powers times the sample period). The first
        sample is compared with the initial energy ``0`` when the run started
        from rest.
        """
        d = self.diagnostics
        e = d["energy_modal"] + d["energy_puja"]
        e0 = self.parameters.get("initial_energy_j", 0.0)
        de = np.diff(np.concatenate([[e0], e]))
        net = d["power_friction"] + d["power_push"] + d["power_moving_load"] \
            - d["power_modal_damping"] - d["power_contact_damping"]
        return de - net / self.sample_rate


def _per_sample(name, value, n):
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected a number or {n} values (one per output sample), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: values must be finite")
    return arr


def simulate(bowl="inacio-bowl2", puja="soft", *, side="external", force=3.0, speed=0.3,
             duration=1.0, sample_rate=48000.0, dt=None, substeps=None, scheme="implicit",
             convective=True, listener=None, strike=None, contact_angle=None, state=None, block_size=None,
             diagnostics=True, progress=None) -> SimulationResult:
    """Rub or strike a bowl and return what a listener hears and what the model did.

    Parameters
    ----------
    bowl : Bowl or str
        A :class:`Bowl` or a preset name / path.
    puja : Puja or str
        A :class:`Puja` or a preset name / path.
    side : {"external", "internal"}
        Rub outside the rim (puja pushes in) or inside (puja pushes out).
    force : float or np.ndarray
        Player's normal force F_N, N (>= 0); one value or one per output sample.
    speed : float or np.ndarray
        Puja tangential speed v_T, m/s; its sign is the direction of travel.
        The contact angle integrates Omega = v_T / R.
    duration : float
        Length of the run, s.
    sample_rate : float
        Output sample rate, Hz.
    dt, substeps : float or int, optional
        Sub-step in s (rounded to a whole number per sample) or sub-steps per
        output sample. Default: 1 sub-step per sample (the live setting).
    scheme : {"implicit", "explicit"}
        ``"explicit"`` holds the forces from the start of each sub-step (the
        paper's scheme, use with dt = 1e-6 s); ``"implicit"`` solves them with
        the step (the live setting).
    convective : bool
        Include the convective terms of Eq. 11.
    listener : Listener or sequence of float, optional
        Listener azimuths in degrees, in the bowl's frame (default stereo at
        -27 and +70: see :class:`singingbowl.Listener`).
    strike : float, optional
        Launch the puja at the rim with this speed, m/s (a strike; with
        ``force > 0`` the rub starts from the strike). Without it, the puja
        starts at rest on the rim and the push starts at t = 0.
    contact_angle : float, optional
        Where the puja meets the rim at the start, degrees in the bowl's frame
        (the A family's radial shape is cos n theta): the strike lands there
        and the rub starts there. Default 9 degrees
        (:data:`singingbowl.params.BY_ID` ``["contact_angle"]``): every pair
        n = 2..8 is then struck on both members. Not with ``state`` (a resumed
        run continues from its own angle).
    state : np.ndarray, optional
        State to resume from (``SimulationResult.state``).
    block_size : int, optional
        Samples per kernel call (the result does not depend on it).
    diagnostics : bool
        Collect the diagnostics (a little slower).
    progress : callable, optional
        Called as ``progress(done_samples, total_samples)`` after each block.

    Returns
    -------
    SimulationResult
    """
    run = Run(bowl, puja, side=side, force=force, speed=speed, duration=duration, sample_rate=sample_rate, dt=dt,
              substeps=substeps, scheme=scheme, convective=convective, listener=listener, strike=strike,
              contact_angle=contact_angle, state=state)
    n, engine = run.n, run.engine
    out = np.empty((engine.n_channels, n))
    diag = np.empty((N_DIAG, n if diagnostics else 0))
    for start, stop, o, d in run.blocks(n if block_size is None else block_size, diagnostics, progress):
        out[:, start:stop] = o
        if diagnostics:
            diag[:, start:stop] = d
    t = np.arange(1, n + 1) / sample_rate
    diags = {name: diag[i] for i, name in enumerate(DIAG_NAMES)} if diagnostics else {}
    return SimulationResult(sample_rate=float(sample_rate), t=t, listener=out, diagnostics=diags,
                            parameters=run.parameters(), state=engine.get_state(), unstable=run.unstable)


class Run:
    """One bowl and puja set up for a run of ``duration`` seconds, stepped block by block
    (:meth:`blocks`), so that a long render streams to a file in constant memory.
    The arguments are those of :func:`simulate`; ``force`` and ``speed`` may be
    numbers (kept as numbers: no per-sample array) or one value per output sample."""

    def __init__(self, bowl, puja, *, side="external", force=3.0, speed=0.3, duration=1.0, sample_rate=48000.0,
                 dt=None, substeps=None, scheme="implicit", convective=True, listener=None, strike=None,
                 contact_angle=None, state=None):
        bowl = bowl if isinstance(bowl, Bowl) else load_bowl(bowl)
        puja = puja if isinstance(puja, Puja) else load_puja(puja)
        if listener is not None and not isinstance(listener, Listener):
            listener = Listener(azimuths_deg=tuple(float(a) for a in np.atleast_1d(listener)))
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"duration: must be > 0 s, got {duration!r}")
        engine = BowlEngine(bowl, puja, sample_rate, substeps=substeps, dt=dt, side=side, scheme=scheme,
                            convective=convective, listener=listener)
        n = int(round(duration * sample_rate))
        self.force = _control("force", force, n)
        self.speed = _control("speed", speed, n)
        if np.any(np.asarray(self.force) < 0):
            raise ValueError("force: the normal force F_N must be >= 0 N (use side to choose the direction)")
        if state is not None:
            if contact_angle is not None:
                raise ValueError("contact_angle: a resumed run continues from the angle in its state; give one "
                                 "or the other")
            engine.set_state(state)
            self.angle = float("nan")
        else:
            angle = BY_ID["contact_angle"].default if contact_angle is None else contact_angle
            angle = BY_ID["contact_angle"].check(angle, "contact_angle (deg)")
            engine.contact_angle = np.deg2rad(angle)
            self.angle = float(np.rad2deg(np.arctan2(np.sin(np.deg2rad(angle)), np.cos(np.deg2rad(angle)))))
        if strike is not None:
            engine.launch(float(strike))
        self.bowl, self.puja, self.engine, self.n = bowl, puja, engine, n
        self.sample_rate, self.side, self.scheme, self.convective = float(sample_rate), side, scheme, convective
        self.strike = strike
        self.e0 = engine.energy()
        self.unstable = False

    def blocks(self, block_size=4800, diagnostics=False, progress=None):
        """Yield ``(start, stop, out, diag)`` per block: listener signals (channels x samples, m/s)
        and diagnostics (rows of DIAG_NAMES, or an empty array); the arrays are reused."""
        block = int(block_size)
        if block < 1:
            raise ValueError(f"block_size: must be >= 1, got {block_size!r}")
        n, engine = self.n, self.engine
        out = np.empty((engine.n_channels, min(block, n)))
        diag = np.empty((N_DIAG, min(block, n) if diagnostics else 0))
        # a number stays one array, filled once: no allocation per block
        held = {name: np.full(min(block, n), value) for name, value in (("force", self.force), ("speed", self.speed))
                if isinstance(value, float)}
        for start in range(0, n, block):
            stop = min(n, start + block)
            m = stop - start
            o = out[:, :m]
            d = diag[:, :m] if diagnostics else diag
            force = held["force"][:m] if "force" in held else self.force[start:stop]
            speed = held["speed"][:m] if "speed" in held else self.speed[start:stop]
            if start == 0 or m != block:
                engine.run(force, speed, o, d)  # the arrays checked
            else:
                engine.run_checked(force, speed, o, d)  # views of the same shapes as the first block's
            self.unstable |= engine.status != STATUS_OK
            if progress is not None:
                progress(stop, n)
            yield start, stop, o, d

    def ring_blocks(self, block_size=4800, lift_s=LIFT_S, gap_m=GAP_M):
        """After :meth:`blocks`: the puja lifts (force and speed ease to 0 over ``lift_s``, then
        it is held ``gap_m`` off the rim, at rest) and the bowl rings freely. Yields listener
        blocks (channels x samples, m/s; reused arrays) for as long as they are asked for."""
        engine, block = self.engine, int(block_size)
        out = np.empty((engine.n_channels, block))
        no_diag = np.empty((N_DIAG, 0))
        f_end = float(self.force if isinstance(self.force, float) else self.force[-1])
        s_end = float(self.speed if isinstance(self.speed, float) else self.speed[-1])
        n_lift = max(1, int(round(lift_s * self.sample_rate)))
        ease = 1.0 - np.arange(1, n_lift + 1) / n_lift
        force, speed = f_end * ease, s_end * ease
        pos = 0
        while pos < n_lift:
            m = min(block, n_lift - pos)
            engine.run(force[pos:pos + m], speed[pos:pos + m], out[:, :m], no_diag)
            self.unstable |= engine.status != STATUS_OK
            pos += m
            yield out[:, :m]
        engine.hold_off_rim(gap_m)
        zeros = np.zeros(block)
        while True:
            engine.run(zeros, zeros, out, no_diag)
            self.unstable |= engine.status != STATUS_OK
            yield out

    def parameters(self) -> dict:
        """Everything the run used (the ``parameters`` of a SimulationResult)."""
        bowl, puja, engine, n = self.bowl, self.puja, self.engine, self.n
        return {
            "bowl": bowl.name, "puja": puja.name, "side": self.side, "scheme": self.scheme,
            "convective": self.convective, "sample_rate_hz": self.sample_rate, "substeps": engine.substeps,
            "dt_s": engine.h, "duration_s": n / self.sample_rate, "force_n": _full(self.force, n),
            "speed_m_per_s": _full(self.speed, n),
            "strike_m_per_s": float("nan") if self.strike is None else float(self.strike),
            "listener_azimuths_deg": np.asarray(engine.listener.azimuths_deg), "initial_energy_j": self.e0,
            "contact_angle_deg": self.angle, "radius_m": bowl.radius_m, "orders": np.asarray(bowl.orders),
            "contact_stiffness_n_per_m": puja.contact_stiffness_n_per_m,
            "contact_damping_n_s_per_m": puja.contact_damping_n_s_per_m, "puja_mass_kg": puja.mass_kg,
            "mu_s": puja.mu_s, "mu_d": puja.mu_d, "v0_m_per_s": puja.v0_m_per_s,
            "eps_m_per_s": puja.eps_m_per_s,
        }


def _control(name, value, n):
    """A number stays a number; an array must have one value per output sample."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        if not np.isfinite(arr):
            raise ValueError(f"{name}: values must be finite")
        return float(arr)
    return _per_sample(name, arr, n)


def _full(control, n):
    return np.full(n, control) if isinstance(control, float) else control
