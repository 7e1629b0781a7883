"""The plugin's presets, as the host lists them (LV2 presets, VST3 programs, CLAP presets through DPF's
programs): the keyboard bank, each bank bowl on every key, and the factory playing presets
(``presets/playing``) as the instrument's parameters. Computed from the bank at build time, so that
``singingbowl plugin build --bank DIR`` lists a user's bowls too."""

from __future__ import annotations

from .params import PLUGIN_PARAMETERS, plugin_parameters

PARAMETER_IDS = [row[0] for row in PLUGIN_PARAMETERS]


def _values(bank, **changes) -> list:
    values = {row[0]: row[5] for row in plugin_parameters(bank)}
    for key, value in changes.items():
        if key not in values:
            raise KeyError(f"no plugin parameter {key!r}")
        values[key] = float(value)
    return [values[pid] for pid in PARAMETER_IDS]


def playing_program(preset: dict, bank) -> tuple:
    """A playing preset (:func:`singingbowl.presets.load_playing`) as ``(name, parameter values)``: its bowl
    on every key where the bank has it (else the keyboard bank), its puja, side, force and speed; a
    strike alone (no force) strikes every note."""
    bowl = bank.choices.index(preset["bowl"]) if preset["bowl"] in bank.choices[1:] else 0
    puja = bank.pujas.index(preset["puja"]) if preset["puja"] in bank.pujas[1:] else 0
    strike_only = preset["force_n"] == 0.0 and preset["strike_m_per_s"] > 0.0
    values = _values(bank, bowl=bowl, puja=puja, side=1.0 if preset["side"] == "internal" else 0.0,
                     force=0.0 if strike_only else preset["force_n"],
                     speed=0.0 if strike_only else preset["speed_m_per_s"],
                     split_velocity=1.0 if strike_only else 64.0)
    return preset["name"], values


def programs(bank) -> list:
    """``[(name, parameter values in the order of PLUGIN_PARAMETERS)]``: the keyboard bank (every default),
    each bank bowl on every key, then the factory playing presets."""
    from singingbowl.presets import available, load_playing

    out = [("Keyboard bank", _values(bank))]
    for k, name in enumerate(bank.choices[1:], start=1):
        out.append((f"{name} on every key", _values(bank, bowl=k)))
    for name in available("playing"):
        out.append(playing_program(load_playing(name), bank))
    return out
