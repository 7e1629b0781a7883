"""``singingbowl presets``: list, show and make presets."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .options import _error, _ranged


def add_parser(sub) -> None:
    """The ``presets`` command's actions."""
    pr = sub.add_parser("presets", help="list, show and make presets")
    psub = pr.add_subparsers(dest="presets_command", metavar="ACTION")
    pl = psub.add_parser("list", help="a table of the presets")
    pl.add_argument("--kind", choices=["bowls", "pujas", "playing"], default="bowls")
    ps = psub.add_parser("show", help="everything about one preset")
    ps.add_argument("name")
    ps.add_argument("--kind", choices=["bowls", "pujas", "playing"], default=None)
    pn = psub.add_parser("new", help="a bowl scaled from another to a new size and pitch")
    pn.add_argument("--from", dest="source", required=True, help="bowl preset to scale")
    pn.add_argument("--diameter", type=_ranged("--diameter (m)", 0.02, 3.0), help="new diameter, m")
    pn.add_argument("--fundamental", type=_ranged("--fundamental (Hz)", 10.0, 5000.0), help="new (2,0) frequency, Hz")
    pn.add_argument("--name", help="name of the new preset (default: from the source and pitch)")
    pn.add_argument("-o", "--output", help="file to write (default: the user preset folder; .toml is appended)")
    pn.add_argument("--force", action="store_true", help="replace an existing file")


def run(args, parser) -> int:
    from singingbowl import PresetError, load_bowl, load_puja
    from singingbowl.presets import available, bowl_to_toml, load_playing, origin, user_dir
    from singingbowl.scaling import scale_bowl

    try:
        if args.presets_command == "list":
            names = available(args.kind)
            if args.kind == "bowls":
                rows = [(n, load_bowl(n)) for n in names]
                rows.sort(key=lambda r: r[1].frequency_a_hz[0])
                print(f"{'name':18s} {'diameter':>9s} {'f(2,0)':>9s} {'mass':>8s} {'modes':>5s}  source")
                for n, b in rows:
                    f2 = 0.5 * (b.frequency_a_hz[0] + b.frequency_b_hz[0])
                    src = b.source[:60]
                    print(f"{n:18s} {2000 * b.radius_m:7.0f} mm {f2:7.1f} Hz {b.mass_kg:6.3f} kg {b.n_modes:5d}  "
                          f"[{origin(n, 'bowls')}] {src}")
            elif args.kind == "pujas":
                print(f"{'name':16s} {'mass':>7s} {'K_c':>9s} {'C_c':>6s} {'mu_S':>5s} {'mu_D':>5s} {'v0':>5s}")
                for n in names:
                    p = load_puja(n)
                    print(f"{n:16s} {1000 * p.mass_kg:5.0f} g {p.contact_stiffness_n_per_m:9.2g} "
                          f"{p.contact_damping_n_s_per_m:6.1f} {p.mu_s:5.2f} {p.mu_d:5.2f} {p.v0_m_per_s:5.2f}  "
                          f"[{origin(n, 'pujas')}]")
            else:
                for n in names:
                    p = load_playing(n)
                    print(f"{n:20s} {p['bowl']:16s} {p['puja']:15s} {p['side']:8s} {p['force_n']:4.1f} N "
                          f"{p['speed_m_per_s']:4.2f} m/s  strike {p['strike_m_per_s']:.1f} m/s  {p['description']}")
            return 0
        if args.presets_command == "show":
            kinds = [args.kind] if args.kind else ["bowls", "pujas", "playing"]
            for kind in kinds:
                if args.name in available(kind) or args.name.endswith(".toml"):
                    if kind == "bowls":
                        b = load_bowl(args.name)
                        print(f"{b.name}: {b.description}\nsource: {b.source}\n"
                              f"diameter {2000 * b.radius_m:.0f} mm, mass {b.mass_kg:.3f} kg, wall "
                              f"{1000 * b.thickness_m:.2f} mm, fill {b.fill_level:g}")
                        print(f"{'n':>3s} {'f_A Hz':>9s} {'f_B Hz':>9s} {'split c':>8s} {'zeta':>9s} {'m_n kg':>8s}")
                        for i, n in enumerate(b.orders):
                            split = 1200 * np.log2(b.frequency_b_hz[i] / b.frequency_a_hz[i])
                            print(f"{n:3d} {b.frequency_a_hz[i]:9.1f} {b.frequency_b_hz[i]:9.1f} {split:8.2f} "
                                  f"{b.damping_a[i]:9.2e} {b.mass_a_kg[i]:8.4f}")
                        sung = f", sings at {b.play_sung_hz:.2f} Hz" if np.isfinite(b.play_sung_hz) else ""
                        struck = f", struck heard at {b.play_strike_hz:.2f} Hz" if np.isfinite(b.play_strike_hz) else ""
                        print(f"playing defaults: {b.play_puja} puja, {b.play_force_n:g} N, "
                              f"{b.play_speed_m_per_s:g} m/s{sung}{struck}")
                    elif kind == "pujas":
                        p = load_puja(args.name)
                        print(f"{p.name}: {p.description}\nsource: {p.source}")
                        for key in ("mass_kg", "contact_stiffness_n_per_m", "contact_damping_n_s_per_m", "mu_s", "mu_d",
                                    "v0_m_per_s", "eps_m_per_s"):
                            print(f"  {key} = {getattr(p, key):g}")
                    else:
                        for key, value in load_playing(args.name).items():
                            print(f"  {key} = {value}")
                    return 0
            return _error(f"no preset named {args.name!r}")
        if args.presets_command == "new":
            src = load_bowl(args.source)
            if args.diameter is None and args.fundamental is None:
                parser.error("presets new: give --diameter and/or --fundamental")
            f2 = args.fundamental or 0.5 * (src.frequency_a_hz[0] + src.frequency_b_hz[0])
            # the name it is found by is the file's stem: they agree unless --name says otherwise
            if args.name is not None:
                from singingbowl.synth.control import MAX_NAME, is_preset_name

                if not is_preset_name(args.name):
                    return _error(f"--name {args.name!r}: a preset name is letters, digits, '-', '_', '+' and '.' "
                                  f"(at most {MAX_NAME}, starting with a letter or digit), not a path")
            name = args.name or (Path(args.output).stem if args.output else f"{src.name}-{f2:.0f}hz")
            bowl = scale_bowl(src, diameter_m=args.diameter, fundamental_hz=args.fundamental, name=name,
                              thickness_m=src.thickness_m if np.isfinite(src.thickness_m) else None)
            bowl = type(bowl)(**{**bowl.__dict__, "description": f"{2000 * bowl.radius_m:.0f} mm bowl, (2,0) at "
                                 f"{f2:.1f} Hz, scaled from {src.name}"})
            path = Path(args.output) if args.output else user_dir() / "bowls" / f"{name}.toml"
            if path.suffix != ".toml":
                path = path.with_name(path.name + ".toml")
            if path.exists() and not args.force:
                return _error(f"{path} exists; give --force to replace it")
            # what would be written must load (ranges, masses) before anything is written
            import tempfile

            text = bowl_to_toml(bowl)
            with tempfile.TemporaryDirectory() as tmp:
                probe = Path(tmp) / path.name
                probe.write_text(text)
                try:
                    load_bowl(probe)
                except PresetError as exc:
                    return _error(f"the scaled bowl is not a valid preset, nothing written: "
                                  f"{str(exc).split(': ', 1)[-1]}")
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text)
            except OSError as exc:
                return _error(f"{path}: cannot write the preset: {exc.strerror}")
            print(f"wrote {path}: {2000 * bowl.radius_m:.0f} mm, f(2,0) {f2:.1f} Hz, {bowl.mass_kg:.3f} kg, "
                  f"wall {1000 * bowl.thickness_m:.2f} mm")
            return 0
    except PresetError as exc:
        return _error(str(exc))
    parser.parse_args(["presets", "--help"])
    return 2
