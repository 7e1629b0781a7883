"""The declared playing parameters, in the manner of JUCE's AudioParameterFloat / CLAP's param info.

The one table of ranges and defaults: the command line, OSC, the MIDI map,
scores and presets all read their ranges, defaults and smoothing times from
:data:`PARAMETERS`. Every parameter has a stable id, a unit, a range, a
default, a taper (how a 0..1 control maps onto the range) and a smoothing time
(read by the instrument's block). A value outside the range is an error that
names the range (:meth:`ParamInfo.check`); the live path logs and ignores it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from numba import njit


@dataclass(frozen=True)
class ParamInfo:
    """Description of one parameter.

    Attributes
    ----------
    id : str
        Stable identifier (used in saved states, OSC and scores).
    name : str
        Human-readable name.
    unit : str
        Unit label ("N", "m/s", "dB", "deg", "").
    minimum, maximum, default : float
        Range and default, in the unit.
    taper : str
        "linear", "log" (for ranges > 0), "choice" or "toggle".
    smoothing_s : float
        One-pole smoothing time applied in the audio block, s (0: none).
    per_voice : bool
        One value per voice (True) or one for the instrument.
    choices : tuple
        Allowed values of a "choice" parameter.
    """

    id: str
    name: str
    unit: str
    minimum: float = 0.0
    maximum: float = 1.0
    default: float = 0.0
    taper: str = "linear"
    smoothing_s: float = 0.0
    per_voice: bool = True
    choices: tuple = field(default=())

    def clamp(self, value: float) -> float:
        """``value`` limited to [minimum, maximum]."""
        return min(self.maximum, max(self.minimum, float(value)))

    def in_range(self, value: float) -> bool:
        return math.isfinite(value) and self.minimum <= value <= self.maximum

    def from_normalized(self, x: float) -> float:
        """Map a 0..1 control onto the range with the taper."""
        x = min(1.0, max(0.0, float(x)))
        if self.taper == "log":
            return self.minimum * (self.maximum / self.minimum) ** x
        return self.minimum + x * (self.maximum - self.minimum)

    def to_normalized(self, value: float) -> float:
        value = self.clamp(value)
        if self.taper == "log":
            return math.log(value / self.minimum) / math.log(self.maximum / self.minimum)
        span = self.maximum - self.minimum
        return 0.0 if span == 0 else (value - self.minimum) / span

    def problem(self, value):
        """What is wrong with ``value`` for this parameter, or None: ``(text, is_type)``, the
        text without a location ("must be a number (0 to 20 N), got 'x'", "25 is out of range:
        allowed 0 to 20 N"), ``is_type`` when it is not a finite number at all. The one range
        check: :meth:`check`, control events and the MIDI map's keys all use it."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"must be a number ({self.range_text()}), got {value!r}", True
        value = float(value)
        if not math.isfinite(value):
            return f"must be a finite number ({self.range_text()}), got {value!r}", True
        if not self.in_range(value):
            return f"{value:g} is out of range: allowed {self.range_text()}", False
        return None

    def check(self, value, where: str) -> float:
        """``value`` as a float, or :class:`ValueError` ``"{where}: ... allowed <range>"``."""
        wrong = self.problem(value)
        if wrong is not None:
            raise ValueError(f"{where}: {wrong[0]}")
        return float(value)

    def range_text(self) -> str:
        if self.taper == "choice":
            return "one of " + ", ".join(map(str, self.choices))
        u = f" {self.unit}" if self.unit else ""
        return f"{self.minimum:g} to {self.maximum:g}{u}"


def _default_pair():
    from .microphones import MicPair

    return MicPair().azimuths_deg()


_DEFAULT_PAIR = _default_pair()

PARAMETERS = (
    ParamInfo("force", "Normal force", "N", 0.0, 20.0, 3.0, "linear", 0.010),
    ParamInfo("speed", "Puja speed (signed: direction)", "m/s", -2.0, 2.0, 0.3, "linear", 0.030),
    ParamInfo("side", "Rubbing side", "", -1.0, 1.0, 1.0, "choice", 0.0, choices=("external", "internal")),
    ParamInfo("contact", "Puja on the rim", "", 0.0, 1.0, 0.0, "toggle", 0.050),
    ParamInfo("strike", "Strike speed", "m/s", 0.0, 5.0, 1.0, "linear", 0.0),
    # 9 deg: n theta for n = 2..8 is 18..72 deg, so both members of every pair
    # (cos n theta: A, sin n theta: B) take at least a tenth of a strike's energy
    ParamInfo("contact_angle", "Where the puja meets the rim, in the bowl's frame", "deg", -180.0, 180.0, 9.0,
              "linear", 0.0),
    ParamInfo("bowl", "Bowl preset", "", taper="choice"),
    ParamInfo("puja", "Puja preset", "", taper="choice"),
    # the azimuths from which the default microphone pair (ORTF, 1 m, 14.5 deg: singingbowl.microphones)
    # hears the bowl: every partial survives the mono sum and is heard in both channels
    ParamInfo("listener_left", "Left listener azimuth", "deg", -180.0, 180.0, _DEFAULT_PAIR[0], "linear", 0.0,
              False),
    ParamInfo("listener_right", "Right listener azimuth", "deg", -180.0, 180.0, _DEFAULT_PAIR[1], "linear", 0.0,
              False),
    ParamInfo("gain", "Output gain (full scale per m/s of rim velocity)", "dB", -80.0, 24.0, -12.0,
              "linear", 0.010, False),
    ParamInfo("transpose", "Bowl transposition", "semitones", -12.0, 12.0, 0.0, "linear", 0.0),
)
BY_ID = {p.id: p for p in PARAMETERS}


@njit(cache=True, error_model="numpy")
def one_pole_coefficient(time_s, sample_rate):
    """Per-sample coefficient of a one-pole smoother with time constant ``time_s`` (s; 0: none)
    at ``sample_rate`` (Hz). Compiled: the plugin computes it at the host's rate with this code."""
    return 1.0 if time_s <= 0.0 else 1.0 - math.exp(-1.0 / (time_s * sample_rate))
