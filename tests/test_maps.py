"""Playability maps (the linear check over a grid of force and speed): issue 9, the linear part."""

import json

import numpy as np

from singingbowl.maps import playability_map
from singingbowl.synth.cli import main


def test_the_linear_map_says_outside_sings_and_inside_does_not_whatever_the_workers():
    forces, speeds = np.geomspace(1, 8, 4), np.geomspace(0.1, 0.6, 4)
    outside = playability_map("inacio-bowl2", "soft", "external", forces, speeds, workers=1)
    inside = playability_map("inacio-bowl2", "soft", "internal", forces, speeds, workers=1)
    assert np.all(outside.growth_rate > 0) and np.all(outside.order == 2)
    # inside: no singing at the paper's speed and above, but a region at slow speed and a hard press
    assert np.all(inside.growth_rate[:, inside.speeds_m_per_s >= 0.29] < 0)
    assert inside.growth_rate[-1, 0] > 0 and inside.growth_rate[0, -1] < 0
    assert all(point and point[0][0] == 2 for row in outside.unstable for point in row)
    again = playability_map("inacio-bowl2", "soft", "external", forces, speeds, workers=2)
    assert np.array_equal(again.growth_rate, outside.growth_rate), "the same numbers whatever the workers"


def test_the_map_command_draws_and_writes_the_numbers(tmp_path, capsys):
    png, data = tmp_path / "m.png", tmp_path / "m.json"
    assert main(["map", str(png), "--side", "internal", "--force", "1:8:3", "--speed", "0.3:0.6:3",
                 "--json", str(data), "--workers", "1", "--linear"]) == 0
    assert png.stat().st_size > 10000
    numbers = json.loads(data.read_text())
    assert len(numbers["growth_rate_per_s"]) == 3 and max(max(r) for r in numbers["growth_rate_per_s"]) < 0
    assert main(["map", str(tmp_path / "nodir" / "m.png")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_the_map_shows_where_friction_feeds_the_singing_mode_and_where_it_takes(tmp_path, capsys):
    """``--show power`` (issue 34): the power split of the singing mode, tangential (2,0), at every point. Inside,
    slow and pressed hard, the slope of the friction curve feeds it; fast, the normal force's part takes from it
    (docs/why-internal.md); the parts are power_split's and sum to its growth rate."""
    from singingbowl import load_bowl, load_puja
    from singingbowl.linear import power_split

    png, csv = tmp_path / "power.png", tmp_path / "power.csv"
    assert main(["map", str(png), "--side", "internal", "--force", "1:8:3", "--speed", "0.1:0.6:3", "--show", "power",
                 "--linear", "--csv", str(csv), "--workers", "1", "--no-progress"]) == 0
    assert png.stat().st_size > 10000
    head, *lines = csv.read_text().splitlines()
    rows = [dict(zip(head.split(","), line.split(","))) for line in lines]
    assert len(rows) == 9
    feeds = sum(float(r["singing_friction_normal_per_s"]) + float(r["singing_friction_slope_per_s"]) > 0 for r in rows)
    assert 0 < feeds < 9
    assert f"friction feeds the singing mode at {feeds}, takes from it at {9 - feeds}" in capsys.readouterr().out
    slow_hard = next(r for r in rows if float(r["force_n"]) == 8 and float(r["speed_m_per_s"]) == 0.1)
    fast_light = next(r for r in rows if float(r["force_n"]) == 1 and float(r["speed_m_per_s"]) == 0.6)
    assert float(slow_hard["singing_friction_slope_per_s"]) > -float(slow_hard["singing_friction_normal_per_s"]) > 0
    assert float(fast_light["singing_friction_normal_per_s"]) < -float(fast_light["singing_friction_slope_per_s"]) < 0
    m = playability_map("inacio-bowl2", "soft", "internal", [3.0], [0.3], workers=1, power=True)
    mode = next(x for x in power_split(load_bowl("inacio-bowl2"), load_puja("soft"), "internal", 3.0, 0.3)
                if (x.order, x.motion) == (2, "tangential"))
    assert m.power.friction_normal[0, 0] == mode.friction_normal and m.power.growth_rate[0, 0] == mode.growth_rate
    assert m.power.friction[0, 0] + m.power.contact[0, 0] + m.power.modal_damping[0, 0] == pytest.approx(
        mode.growth_rate, rel=1e-9)
    assert m.power.dominant()[0, 0] == 0  # mu dF_N: inside at the paper's point the normal force's part wins
    assert "power" in m.to_json() and m.growth_rate[0, 0] == pytest.approx(mode.growth_rate, rel=1e-6)


# --- the time domain (issue 9) ------------------------------------------------------------------------------

import pytest  # noqa: E402

from singingbowl.regimes import REGIMES  # noqa: E402
from singingbowl.sweep import SweepError  # noqa: E402

FORCES, SPEEDS = [0.5, 3.0, 9.0], [0.1, 0.3, 1.0]


@pytest.fixture(scope="module")
def outside():
    return playability_map("inacio-bowl2", "soft", "external", FORCES, SPEEDS, workers=1, time_domain=True)


def test_the_time_domain_map_tells_singing_from_chatter_and_gives_level_and_time_to_speak(outside):
    td = outside.time_domain
    assert td.sample_rate == 24000.0, "Bowl 2's modes are all below 6 kHz: the maps' rate"
    # 3 N, 0.3 m/s (the paper's point) sings (2,0), steady, with a level and a time to speak
    assert REGIMES[td.regime[1, 1]] == "sings" and td.order[1, 1] == 2
    assert 300 < td.frequency_hz[1, 1] < 325 and -20 < td.level_db[1, 1] < 0 and 0.5 < td.speak_s[1, 1] < 5
    assert td.steadiness[1, 1] < 0.05 and td.contact_fraction[1, 1] == 1.0
    # 0.5 N at 1 m/s: the puja bounces off the rim
    assert REGIMES[td.regime[0, 2]] == "chatter" and td.contact_fraction[0, 2] < 0.9
    # the speed sets the level, the force how soon it speaks (a performer's first lesson)
    assert all(REGIMES[td.regime[i, j]] == "sings" for i in (1, 2) for j in (0, 1))
    assert td.level_db[1, 1] > td.level_db[1, 0] + 6
    assert abs(td.level_db[2, 1] - td.level_db[1, 1]) < 1.5
    assert td.speak_s[2, 1] < td.speak_s[1, 1]


def test_rubbed_inside_the_ring_of_the_touch_dies_away_at_the_linear_checks_rate():
    fast = playability_map("inacio-bowl2", "soft", "internal", [3.0], [0.6], workers=1, time_domain=True)
    assert REGIMES[fast.time_domain.regime[0, 0]] == "silent" and np.isnan(fast.time_domain.speak_s[0, 0])
    assert fast.growth_rate[0, 0] < -1
    # a slow decay (rigid puja, 5 N, 0.37 m/s): the time domain's own rate is the linear check's, to 5 %
    slow = playability_map("inacio-bowl2", "rigid", "internal", [5.0], [0.37], workers=1, time_domain=True)
    assert REGIMES[slow.time_domain.regime[0, 0]] == "silent"
    assert -0.5 < slow.growth_rate[0, 0] < -0.1
    assert slow.time_domain.growth_rate[0, 0] == pytest.approx(slow.growth_rate[0, 0], rel=0.05)


def test_the_linear_verdict_agrees_with_the_time_domain_away_from_the_margin():
    forces, speeds = [1.0, 4.0, 12.0], [0.1, 0.3, 0.6]
    for side in ("external", "internal"):
        m = playability_map("inacio-bowl2", "rigid", side, forces, speeds, workers=2, time_domain=True)
        judged = np.abs(m.growth_rate) > 0.05
        linear_sings = m.growth_rate > 0
        time_sings = m.time_domain.regime != REGIMES.index("silent")
        assert judged.sum() >= 6
        assert np.array_equal(linear_sings[judged], time_sings[judged]), side


def test_the_time_domain_numbers_do_not_depend_on_the_workers(outside):
    again = playability_map("inacio-bowl2", "soft", "external", FORCES, SPEEDS, workers=2, time_domain=True)
    for name in ("regime", "order", "frequency_hz", "level_db", "speak_s", "growth_rate", "steadiness"):
        assert np.array_equal(getattr(again.time_domain, name), getattr(outside.time_domain, name),
                              equal_nan=True), name


def test_an_interrupted_sweep_resumes_from_its_partial_results(tmp_path, outside):
    partial = tmp_path / "sweep.partial.jsonl"
    seen = []

    def interrupt(done, total):
        seen.append(done)
        if done >= 13:  # the 9 linear points and some of the 9 time-domain ones
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        playability_map("inacio-bowl2", "soft", "external", FORCES, SPEEDS, workers=1, time_domain=True,
                        partial=str(partial), progress=interrupt)
    stopped_at = seen[-1]  # points are done in chunks (4 a job for the time domain)
    assert 13 <= stopped_at < 18
    assert len(partial.read_text().splitlines()) == 1 + stopped_at, "the key and one line per finished point"
    with open(partial, "a") as fh:
        fh.write('{"i": 16, "r": {"regime": 1}}\n[1, 2]\n"x"\n')  # lines that are not results: run again
        fh.write('{"i": 15, "r": {"regime"')  # a line a kill cut short is ignored
    resumed = []
    m = playability_map("inacio-bowl2", "soft", "external", FORCES, SPEEDS, workers=1, time_domain=True,
                        partial=str(partial), progress=lambda d, t: resumed.append(d))
    assert resumed[0] == stopped_at, "it starts from the points already done"
    for name in ("regime", "level_db", "speak_s"):
        assert np.array_equal(getattr(m.time_domain, name), getattr(outside.time_domain, name), equal_nan=True)
    with pytest.raises(SweepError, match="another sweep"):
        playability_map("inacio-bowl2", "soft", "external", FORCES, [0.1, 0.3, 0.9], workers=1, time_domain=True,
                        partial=str(partial))


def test_a_sweep_runs_on_a_dask_cluster_with_the_same_numbers(outside):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c, \
            distributed.Client(c) as client:
        m = playability_map("inacio-bowl2", "soft", "external", FORCES, SPEEDS, time_domain=True, dask=client)
        by_address = playability_map("inacio-bowl2", "soft", "external", [3.0], [0.3], dask=c.scheduler_address)
    for name in ("regime", "order", "level_db", "speak_s"):
        assert np.array_equal(getattr(m.time_domain, name), getattr(outside.time_domain, name), equal_nan=True)
    assert np.array_equal(m.growth_rate, outside.growth_rate)
    assert by_address.growth_rate[0, 0] == outside.growth_rate[1, 1]


def test_the_map_command_draws_the_time_domain_and_names_a_missing_cluster(tmp_path, capsys):
    png, csv = tmp_path / "td.png", tmp_path / "td.csv"
    # a grid this small is rubbed at every point by default: the linear map alone reads "it sings everywhere"
    assert main(["map", str(png), "--force", "4:8:2", "--speed", "0.15:0.3:2", "--csv", str(csv),
                 "--workers", "1", "--no-progress"]) == 0
    assert png.stat().st_size > 20000 and not (tmp_path / "td.png.partial.jsonl").exists()
    lines = csv.read_text().splitlines()
    assert "regime" in lines[0] and len(lines) == 5 and all(",sings," in line for line in lines[1:])
    assert "time domain: 4 sings" in capsys.readouterr().out
    assert main(["map", str(png), "--force", "1:4:2", "--speed", "0.2:0.4:2", "--dask", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--dask tcp://127.0.0.1:9" in err


def test_the_kinetic_energy_of_a_ringing_bowl_is_half_its_modal_energy():
    import singingbowl as sb

    r = sb.simulate("inacio-bowl2", "rigid", force=0.0, speed=0.0, strike=1.0, duration=0.5, sample_rate=48000.0)
    kin, total = r["energy_modal_kinetic"][2400:], r["energy_modal"][2400:]
    assert np.all(kin <= total * (1 + 1e-12))
    assert kin.mean() / total.mean() == pytest.approx(0.5, abs=0.02)
