"""Bowl, puja and playing presets: TOML files validated into :class:`Bowl` / :class:`Puja`.

A preset is given as a path, or found by name in the user's folder first
(``$SINGINGBOWL_PRESET_DIR`` or the platform's user data folder, see
:func:`user_dir`), then in the factory bank (``presets/bowls``, ``presets/pujas``,
``presets/playing``, installed inside the package as ``singingbowl/bank``).
Every error names the file, the key, the value and what is allowed. Unknown
keys are errors, with a did-you-mean, so that a misspelt key is never
silently ignored.

Schema versions: 2 (current) adds the wall thickness, ``frequency_hz`` with a
split (``split_cents`` or ``split_hz``) as an alternative to measured A/B
frequencies, and a water ``fill_level``. Version 1 files are migrated on load
(the thickness then follows the thin-shell law).
"""

from __future__ import annotations

import difflib
import math
import os
from pathlib import Path

import numpy as np

from .model import Bowl, Puja
from .params import BY_ID
from .shell import hemispherical_mass_fraction, ring_mass_fraction
from .tomlfile import InputError, Table, read_toml

SCHEMA_VERSION = 2
READABLE_VERSIONS = (1, 2)
DEFAULT_BOWL = "inacio-bowl2"
DEFAULT_PUJA = "soft"


class PresetError(InputError):
    """A preset file or name that cannot be used; the message says why."""


def factory_dir() -> Path:
    """Folder of the factory bank: the package ``singingbowl.bank`` (the source tree's ``presets/``,
    installed inside the package; an editable install maps it to ``presets/``)."""
    import singingbowl.bank as bank

    for folder in bank.__path__:
        if Path(folder).is_dir():
            return Path(folder)
    raise PresetError("the factory bank (singingbowl.bank) is not installed: pip install .")


def user_dir() -> Path:
    """The user's preset folder (``$SINGINGBOWL_PRESET_DIR``, else platformdirs'
    user data folder for "singingbowl" plus ``presets``). Presets go in ``bowls/``,
    ``pujas/`` and ``playing/`` inside it, or flat in the folder itself (the file's
    table says its kind)."""
    env = os.environ.get("SINGINGBOWL_PRESET_DIR")
    if env:
        folder = Path(env).expanduser()
        if folder.exists() and not folder.is_dir():
            raise PresetError(f"SINGINGBOWL_PRESET_DIR={env}: not a folder (set it to a folder of .toml presets, "
                              "or unset it for the default)")
        return folder
    import platformdirs

    return Path(platformdirs.user_data_dir("singingbowl")) / "presets"


_TABLE_OF_KIND = {"bowls": "bowl", "pujas": "puja", "playing": "playing"}


def _stamp(folder: Path, kind: str):
    """What changes when a preset is added to, removed from or renamed in the folder."""
    stamps = []
    for f in (folder, folder / kind):
        try:
            stamps.append(f.stat().st_mtime_ns)
        except OSError:
            stamps.append(None)
    return tuple(stamps)


_INDEX = {}  # (folder, kind) -> (stamp, {name: path}): the user folder's index, rebuilt when it changes


def _user_files(kind: str) -> dict:
    """``{name: path}`` of the user's presets of ``kind``: in the kind's subfolder
    (``bowls/``, ``pujas/``, ``playing/``) and, flat, in the folder itself, where the
    file's table (``[bowl]``, ``[puja]`` or ``[playing]``) says which kind it is. The
    subfolder wins when a name is in both.

    Indexed: the folder is read again only when it changes (a preset added, removed or
    renamed changes the folder's time stamp), so that a lookup costs a ``stat`` of two
    folders, not a read of every file (300 user presets: 14 ms a lookup before)."""
    folder = user_dir()
    key = (str(folder), kind)
    stamp = _stamp(folder, kind)
    cached = _INDEX.get(key)
    if cached is not None and cached[0] == stamp:
        return cached[1]
    found = _scan_user_files(folder, kind)
    _INDEX[key] = (stamp, found)
    return found


def _scan_user_files(folder: Path, kind: str) -> dict:
    found = {}
    table = f"[{_TABLE_OF_KIND[kind]}]"
    for path in sorted(folder.glob("*.toml")) if folder.is_dir() else ():
        try:
            with open(path, "rb") as fh:
                head = fh.read(64 * 1024)
        except OSError:
            continue
        if any(line.strip() == table.encode() for line in head.splitlines()):
            found[path.stem] = path
    for path in sorted((folder / kind).glob("*.toml")) if (folder / kind).is_dir() else ():
        found[path.stem] = path
    return found


_FACTORY = {}  # kind -> the factory bank's names (installed with the package: they do not change)


def _factory_names(kind: str) -> frozenset:
    if kind not in _FACTORY:
        _FACTORY[kind] = frozenset(p.stem for p in (factory_dir() / kind).glob("*.toml"))
    return _FACTORY[kind]


def available(kind: str) -> list[str]:
    """Names of the presets of ``kind`` ("bowls", "pujas" or "playing"), user and factory."""
    return sorted(_factory_names(kind) | set(_user_files(kind)))


def is_known(name: str, kind: str) -> bool:
    """Whether preset ``name`` of ``kind`` exists (user folder or factory bank), from the
    indexes: microseconds, so that the live path refuses unknown names at once."""
    return name in _user_files(kind) or name in _factory_names(kind)


def origin(name: str, kind: str) -> str:
    """"user" or "factory": where a preset name resolves."""
    return "user" if name in _user_files(kind) else "factory"


def _resolve(name_or_path, kind: str) -> Path:
    text = str(name_or_path)
    path = Path(text).expanduser()
    if not _is_name(text):
        if not path.is_file():
            raise PresetError(f"{text}: no such preset file")
        return path
    user = _user_files(kind)
    if text in user:
        return user[text]
    if text in _factory_names(kind):
        return factory_dir() / kind / f"{text}.toml"
    names = available(kind)
    close = difflib.get_close_matches(text, names, n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    env = os.environ.get("SINGINGBOWL_PRESET_DIR")
    if env and not user_dir().exists():
        hint += f"; SINGINGBOWL_PRESET_DIR={env} does not exist"
    raise PresetError(f"unknown {kind[:-1]} preset {text!r}{hint} (available: {', '.join(names)})")


def _is_name(name_or_path) -> bool:
    text = str(name_or_path)
    return not text.endswith(".toml") and Path(text).parent == Path(".")


def _checked_name(reader, path, by_name=True) -> str:
    """The preset's ``name`` key; for a preset found by name, a name key that differs
    from the file's stem (the name it is found by) is reported."""
    name = reader.text("name", path.stem)
    if by_name and name != path.stem:
        import warnings

        warnings.warn(f"{path}: key '{reader.prefix}name' = {name!r} differs from the file name; the preset is "
                      f"found by {path.stem!r} (rename one of them)", stacklevel=3)
    return name


def _Reader(path, table, prefix, allowed):
    """A :class:`singingbowl.tomlfile.Table` of a preset file (errors are :class:`PresetError`)."""
    return Table(path, table, prefix, allowed, PresetError)


def _load_toml(path: Path) -> dict:
    return read_toml(path, PresetError, "preset")


def _top(path: Path, data: dict, table: str) -> dict:
    top = _Reader(path, data, "", {"schema_version", table, "modes", "play"} if table == "bowl"
                  else {"schema_version", table})
    version = data.get("schema_version")
    if version is None:
        raise top.error("schema_version", None, f"missing (this version reads schema_version = {SCHEMA_VERSION})")
    if version not in READABLE_VERSIONS:
        raise top.error("schema_version", version,
                        f"unsupported: allowed {', '.join(map(str, READABLE_VERSIONS))}")
    if not isinstance(data.get(table), dict):
        raise top.error(table, data.get(table), f"missing table [{table}]")
    return migrate(data, table)


def migrate(data: dict, table: str) -> dict:
    """A preset's data at the current schema version.

    1 -> 2: bowls gain ``wall_thickness_m`` (from the thin-shell law for their
    (2,0) frequency and radius); pujas are unchanged.
    """
    if data.get("schema_version") == 1:
        data = {**data, "schema_version": 2}
        if table == "bowl":
            from .scaling import thickness_from_frequency

            bowl = dict(data["bowl"])
            modes = data.get("modes", {})
            fa = modes.get("frequency_a_hz") or modes.get("frequency_hz")
            fb = modes.get("frequency_b_hz", fa)
            if "wall_thickness_m" not in bowl and isinstance(fa, list) and fa and isinstance(bowl.get("diameter_m"),
                                                                                              (int, float)):
                f2 = 0.5 * (float(fa[0]) + float(fb[0]))
                bowl["wall_thickness_m"] = thickness_from_frequency(f2, 0.5 * float(bowl["diameter_m"]))
            data["bowl"] = bowl
    return data


BOWL_KEYS = {"name", "description", "source", "diameter_m", "mass_kg", "wall_thickness_m", "fill_level"}
MODE_KEYS = {
    "orders", "frequency_a_hz", "frequency_b_hz", "frequency_hz", "split_cents", "split_hz",
    "damping_ratio", "damping_ratio_a", "damping_ratio_b",
    "modal_mass", "modal_mass_kg", "modal_mass_scale", "radiation_weight", "notes",
}
#: a bowl's [play] table: how to rub it so that its (2,0) sings
PLAY_KEYS = {"puja", "force_n", "speed_m_per_s", "sung_hz", "strike_hz", "rub_shift_semitones", "rub_cents",
             "chosen"}
MODAL_MASS_RULES = {"hemispherical-shell": hemispherical_mass_fraction, "ring": ring_mass_fraction}


def load_bowl(name_or_path=DEFAULT_BOWL) -> Bowl:
    """Load and validate a bowl preset (factory name or path to a .toml)."""
    path = _resolve(name_or_path, "bowls")
    data = _top(path, _load_toml(path), "bowl")
    b = _Reader(path, data["bowl"], "bowl.", BOWL_KEYS)
    if not isinstance(data.get("modes"), dict):
        raise PresetError(f"{path}: missing table [modes]")
    m = _Reader(path, data["modes"], "modes.", MODE_KEYS)
    diameter = b.number("diameter_m", 0.0, 3.0, lo_open=True, unit="m")
    mass = b.number("mass_kg", 0.0, 200.0, lo_open=True, unit="kg")
    if not m.has("orders"):
        raise m.error("orders", None, "missing (a list of integers >= 2, ascending)")
    orders = m.table["orders"]
    if (not isinstance(orders, list) or not orders or any(isinstance(o, bool) or not isinstance(o, int) for o in orders)
            or any(o < 2 for o in orders) or any(b2 <= a2 for a2, b2 in zip(orders, orders[1:]))):
        raise m.error("orders", orders, "must be a list of integers >= 2, strictly ascending")
    n = len(orders)
    from .scaling import fill_factor, split_frequencies

    if m.has("frequency_hz"):
        if m.has("frequency_a_hz") or m.has("frequency_b_hz"):
            raise m.error("frequency_hz", m.table["frequency_hz"], "give frequency_hz (with a split) or "
                          "frequency_a_hz/frequency_b_hz, not both")
        f = m.numbers("frequency_hz", n, 0.0, 1e5, lo_open=True, unit="Hz", allow_scalar=False)
        if m.has("split_cents") and m.has("split_hz"):
            raise m.error("split_cents", m.table["split_cents"], "give split_cents or split_hz, not both")
        if m.has("split_hz"):
            split = m.numbers("split_hz", n, 0.0, 1e3, unit="Hz")
            fa, fb = f - 0.5 * split, f + 0.5 * split
            if np.any(fa <= 0):
                raise m.error("split_hz", m.table["split_hz"], "a split must be smaller than twice its frequency")
        else:
            fa, fb = split_frequencies(f, m.numbers("split_cents", n, 0.0, 200.0, unit="cents")
                                       if m.has("split_cents") else np.zeros(n))
    else:
        if not m.has("frequency_a_hz"):
            raise m.error("frequency_a_hz", None, "missing (a list of frequencies in Hz, one per order, "
                          "or frequency_hz with split_cents)")
        for key in ("split_cents", "split_hz"):
            if m.has(key):
                raise m.error(key, m.table[key], "a split goes with frequency_hz, not with frequency_a_hz/_b_hz")
        fa = m.numbers("frequency_a_hz", n, 0.0, 1e5, lo_open=True, unit="Hz", allow_scalar=False)
        fb = m.numbers("frequency_b_hz", n, 0.0, 1e5, lo_open=True, unit="Hz", allow_scalar=False) \
            if m.has("frequency_b_hz") else fa
    if m.has("damping_ratio"):
        if m.has("damping_ratio_a") or m.has("damping_ratio_b"):
            raise m.error("damping_ratio", m.table["damping_ratio"], "give damping_ratio or damping_ratio_a/_b, not both")
        za = zb = m.numbers("damping_ratio", n, 0.0, 1.0, hi_open=True)
    else:
        if not m.has("damping_ratio_a"):
            raise m.error("damping_ratio", None, "missing (0 <= value < 1, one number or one per order)")
        za = m.numbers("damping_ratio_a", n, 0.0, 1.0, hi_open=True)
        zb = m.numbers("damping_ratio_b", n, 0.0, 1.0, hi_open=True) if m.has("damping_ratio_b") else za
    scale = m.number("modal_mass_scale", 0.0, 100.0, lo_open=True, default=1.0)
    if m.has("modal_mass_kg"):
        if m.has("modal_mass"):
            raise m.error("modal_mass", m.table["modal_mass"], "give modal_mass (a rule) or modal_mass_kg, not both")
        masses = m.numbers("modal_mass_kg", n, 0.0, 200.0, lo_open=True, unit="kg") * scale
    else:
        rule = m.text("modal_mass", "hemispherical-shell")
        if rule not in MODAL_MASS_RULES:
            raise m.error("modal_mass", rule, f"unknown rule: allowed {', '.join(sorted(MODAL_MASS_RULES))}")
        masses = mass * MODAL_MASS_RULES[rule](orders) * scale
    weight = m.numbers("radiation_weight", n, 0.0, 1e3, unit="") if m.has("radiation_weight") else None
    thickness = b.number("wall_thickness_m", 0.0, 0.1, lo_open=True, unit="m")
    fill = b.number("fill_level", 0.0, 1.0, default=0.0)
    if fill > 0:
        # water lowers every frequency by the Terwagne & Bush factor and adds damping
        from .scaling import WATER_DAMPING_FULL

        k = fill_factor(fill, 0.5 * diameter, thickness)
        fa, fb = fa * k, fb * k
        za, zb = za + WATER_DAMPING_FULL * fill, zb + WATER_DAMPING_FULL * fill
    m.text("notes", "")
    play = _Reader(path, data.get("play", {}), "play.", PLAY_KEYS)
    play_puja = play.text("puja", DEFAULT_PUJA)
    play.text("chosen", "")
    if play.has("rub_shift_semitones") != play.has("rub_cents"):
        raise play.error("rub_cents", play.table.get("rub_cents"), "give rub_shift_semitones and rub_cents together")
    tuning = ()
    if play.has("rub_shift_semitones"):
        shifts = play.numbers("rub_shift_semitones", len(play.table["rub_shift_semitones"]), -24.0, 24.0,
                              unit="semitones", allow_scalar=False)
        cents = play.numbers("rub_cents", len(shifts), -1200.0, 1200.0, unit="cents", allow_scalar=False)
        if np.any(np.diff(shifts) <= 0):
            raise play.error("rub_shift_semitones", list(shifts), "must be strictly ascending")
        tuning = (tuple(shifts), tuple(cents))
    try:
        _resolve(play_puja, "pujas")
    except PresetError as exc:
        raise play.error("puja", play_puja, str(exc)) from None
    return Bowl(
        name=_checked_name(b, path, _is_name(name_or_path)), radius_m=0.5 * diameter, orders=tuple(orders),
        frequency_a_hz=fa, frequency_b_hz=fb, damping_a=za, damping_b=zb,
        mass_a_kg=masses, mass_b_kg=masses, radiation_weight=weight, mass_kg=mass,
        source=b.text("source", ""), description=b.text("description", ""), thickness_m=thickness,
        fill_level=fill, play_puja=play_puja,
        play_force_n=play.parameter("force_n", BY_ID["force"]),
        play_speed_m_per_s=play.parameter("speed_m_per_s", BY_ID["speed"]),
        play_sung_hz=play.number("sung_hz", 0.0, 1e5, lo_open=True, default=float("nan"), unit="Hz"),
        play_strike_hz=play.number("strike_hz", 0.0, 1e5, lo_open=True, default=float("nan"), unit="Hz"),
        play_rub_tuning=tuning,
    )


PUJA_KEYS = {
    "name", "description", "source", "mass_kg", "contact_stiffness_n_per_m", "contact_damping_n_s_per_m",
    "mu_s", "mu_d", "v0_m_per_s", "eps_m_per_s",
}


def load_puja(name_or_path=DEFAULT_PUJA) -> Puja:
    """Load and validate a puja preset (factory name or path to a .toml)."""
    path = _resolve(name_or_path, "pujas")
    data = _top(path, _load_toml(path), "puja")
    p = _Reader(path, data["puja"], "puja.", PUJA_KEYS)
    mu_s = p.number("mu_s", 0.0, 3.0)
    return Puja(
        name=_checked_name(p, path, _is_name(name_or_path)),
        mass_kg=p.number("mass_kg", 0.0, 10.0, lo_open=True, unit="kg"),
        contact_stiffness_n_per_m=p.number("contact_stiffness_n_per_m", 1.0, 1e10, unit="N/m"),
        contact_damping_n_s_per_m=p.number("contact_damping_n_s_per_m", 0.0, 1e5, unit="N s/m"),
        mu_s=mu_s,
        mu_d=p.number("mu_d", 0.0, mu_s, unit="(and <= mu_s)"),
        v0_m_per_s=p.number("v0_m_per_s", 0.0, 100.0, lo_open=True, unit="m/s"),
        eps_m_per_s=p.number("eps_m_per_s", 0.0, 0.1, lo_open=True, default=1e-4, unit="m/s"),
        source=p.text("source", ""), description=p.text("description", ""),
    )


PLAYING_KEYS = {"name", "description", "bowl", "puja", "side", "force_n", "speed_m_per_s", "strike_m_per_s",
                "duration_s"}


def load_playing(name_or_path) -> dict:
    """A playing preset: how to play a bowl (which bowl and puja, side, force,
    speed, strike, duration). Returns a dict with those keys, validated; the
    bowl and puja names are checked to resolve."""
    path = _resolve(name_or_path, "playing")
    data = _top(path, _load_toml(path), "playing")
    p = _Reader(path, data["playing"], "playing.", PLAYING_KEYS)
    out = {
        "name": _checked_name(p, path, _is_name(name_or_path)), "description": p.text("description", ""),
        "bowl": p.text("bowl"), "puja": p.text("puja"), "side": p.text("side", "external"),
        "force_n": p.parameter("force_n", BY_ID["force"]),
        "speed_m_per_s": p.parameter("speed_m_per_s", BY_ID["speed"]),
        "strike_m_per_s": p.parameter("strike_m_per_s", BY_ID["strike"], default=0.0),
        "duration_s": p.number("duration_s", 0.0, 3600.0, lo_open=True, default=12.0, unit="s"),
    }
    if out["side"] not in ("external", "internal"):
        raise p.error("side", out["side"], "allowed external or internal")
    for key, kind in (("bowl", "bowls"), ("puja", "pujas")):
        try:
            _resolve(out[key], kind)
        except PresetError as exc:
            raise p.error(key, out[key], str(exc)) from None
    return out


def _toml_list(values, digits=7):
    return "[" + ", ".join(f"{float(v):.{digits}g}" for v in values) + "]"


def _toml_text(text: str) -> str:
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"') + '"'


def bowl_to_toml(bowl: Bowl) -> str:
    """A bowl as a schema-2 preset (explicit A/B frequencies, damping and modal masses)."""
    lines = [
        f"# {bowl.description or bowl.name}", f"schema_version = {SCHEMA_VERSION}", "", "[bowl]",
        f"name = {_toml_text(bowl.name)}", f"description = {_toml_text(bowl.description)}",
        f"source = {_toml_text(bowl.source)}", f"diameter_m = {2 * bowl.radius_m:.6g}",
        f"mass_kg = {bowl.mass_kg:.6g}",
    ]
    if math.isfinite(bowl.thickness_m):
        lines.append(f"wall_thickness_m = {bowl.thickness_m:.6g}")
    lines += [
        "", "[modes]", f"orders = {list(bowl.orders)}",
        f"frequency_a_hz = {_toml_list(bowl.frequency_a_hz)}", f"frequency_b_hz = {_toml_list(bowl.frequency_b_hz)}",
        f"damping_ratio_a = {_toml_list(bowl.damping_a, 4)}", f"damping_ratio_b = {_toml_list(bowl.damping_b, 4)}",
        f"modal_mass_kg = {_toml_list(bowl.mass_a_kg, 6)}",
        f"radiation_weight = {_toml_list(bowl.radiation_weight, 4)}", "",
        "[play]", f"puja = {_toml_text(bowl.play_puja)}", f"force_n = {bowl.play_force_n:g}",
        f"speed_m_per_s = {bowl.play_speed_m_per_s:g}",
    ] + ([f"sung_hz = {bowl.play_sung_hz:.7g}"] if math.isfinite(bowl.play_sung_hz) else []) + (
        [f"strike_hz = {bowl.play_strike_hz:.7g}"] if math.isfinite(bowl.play_strike_hz) else []) + [
        "",
    ]
    if not np.allclose(bowl.mass_a_kg, bowl.mass_b_kg):
        raise ValueError("bowl_to_toml: presets hold one modal mass per order (A and B alike)")
    return "\n".join(lines)
