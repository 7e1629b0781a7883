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
                 "--json", str(data), "--workers", "1"]) == 0
    assert png.stat().st_size > 10000
    numbers = json.loads(data.read_text())
    assert len(numbers["growth_rate_per_s"]) == 3 and max(max(r) for r in numbers["growth_rate_per_s"]) < 0
    assert main(["map", str(tmp_path / "nodir" / "m.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
