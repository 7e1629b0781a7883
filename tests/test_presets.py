"""Factory presets load and play; bad presets say what is wrong and where."""

import numpy as np
import pytest

import singingbowl as sb
import singingbowl.shell
from singingbowl.presets import PresetError, available, load_bowl, load_puja

GOOD_BOWL = """schema_version = 1
[bowl]
name = "test-bowl"
diameter_m = 0.15
mass_kg = 0.5
[modes]
orders = [2, 3]
frequency_a_hz = [300.0, 800.0]
damping_ratio = 5e-5
"""


def write(tmp_path, text, name="p.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_factory_bank_has_the_papers_bowls_and_pujas():
    assert {"inacio-bowl1", "inacio-bowl2", "inacio-bowl3", "inacio-bowl4"} <= set(available("bowls"))
    assert {"soft", "rigid"} <= set(available("pujas"))


@pytest.mark.parametrize("name", available("bowls"))
def test_every_factory_bowl_strikes_and_rubs_stably(name):
    bowl = load_bowl(name)
    assert bowl.source, "every preset says where its numbers come from"
    for kw in (dict(force=0.0, speed=0.0, strike=1.0), dict(force=3.0, speed=0.3)):
        r = sb.simulate(bowl, "soft", duration=0.2, **kw)
        assert not r.unstable and np.all(np.isfinite(r.listener))
        assert np.abs(r.listener).max() > 0


def test_paper_pujas_are_exact():
    soft, rigid = load_puja("soft"), load_puja("rigid")
    assert (soft.contact_stiffness_n_per_m, soft.mu_s, soft.mu_d, soft.v0_m_per_s) == (1e5, 0.8, 0.4, 0.1)
    assert (rigid.contact_stiffness_n_per_m, rigid.mu_s, rigid.mu_d, rigid.v0_m_per_s) == (1e6, 0.4, 0.2, 0.1)
    assert soft.mass_kg == rigid.mass_kg == 0.02


def test_bowl2_frequencies_are_the_measured_ones():
    b = load_bowl("inacio-bowl2")
    np.testing.assert_array_equal(b.frequency_a_hz[:2], [310.2, 828.1])
    np.testing.assert_array_equal(b.frequency_b_hz[:2], [312.1, 828.8])
    assert b.radius_m == pytest.approx(0.076)


def test_a_preset_can_be_given_as_a_path(tmp_path):
    bowl = load_bowl(write(tmp_path, GOOD_BOWL))
    assert bowl.name == "test-bowl" and bowl.n_modes == 2
    np.testing.assert_array_equal(bowl.frequency_b_hz, bowl.frequency_a_hz)


@pytest.mark.parametrize("change,key,fragment", [
    (("mass_kg = 0.5", ""), "bowl.mass_kg", "missing"),
    (("mass_kg = 0.5", "mass_kg = -0.5"), "bowl.mass_kg", "out of range"),
    (("mass_kg = 0.5", 'mass_kg = "half a kilo"'), "bowl.mass_kg", "must be a number"),
    (("damping_ratio = 5e-5", "damping_ratio = 1.0"), "modes.damping_ratio", "out of range"),
    (("damping_ratio = 5e-5", "damping_ratio = [5e-5]"), "modes.damping_ratio", "must have 2 values"),
    (("orders = [2, 3]", "orders = [3, 2]"), "modes.orders", "ascending"),
    (("diameter_m = 0.15", "diameter_mm = 150"), "bowl.diameter_mm", "did you mean 'bowl.diameter_m'"),
    (("schema_version = 1", "schema_version = 99"), "schema_version", "unsupported"),
    (("frequency_a_hz = [300.0, 800.0]", "frequency_a_hz = [300.0, -800.0]"), "modes.frequency_a_hz", "out of range"),
])
def test_bad_bowl_presets_name_file_key_and_range(tmp_path, change, key, fragment):
    path = write(tmp_path, GOOD_BOWL.replace(*change))
    with pytest.raises(PresetError) as info:
        load_bowl(path)
    msg = str(info.value)
    assert str(path) in msg and f"'{key}" in msg and fragment in msg


def test_bad_puja_preset(tmp_path):
    text = (sb.presets.factory_dir() / "pujas" / "soft.toml").read_text().replace("mu_d = 0.4", "mu_d = 0.9")
    with pytest.raises(PresetError, match=r"'puja.mu_d' = 0.9: out of range: allowed 0.0 <= value <= 0.8"):
        load_puja(write(tmp_path, text))


def test_unknown_name_suggests_close_ones():
    with pytest.raises(PresetError, match="did you mean inacio-bowl2"):
        load_bowl("inacio-bowl22")


def test_not_toml_is_reported(tmp_path):
    with pytest.raises(PresetError, match="not valid TOML"):
        load_bowl(write(tmp_path, "schema_version = = 1"))


def test_modal_mass_rules():
    assert sb.shell.hemispherical_mass_fraction(2)[0] == pytest.approx(0.1912, abs=1e-4)
    assert sb.shell.ring_mass_fraction(2)[0] == pytest.approx(0.625)


def test_user_presets_may_sit_flat_in_the_folder_or_in_kind_subfolders(tmp_path, monkeypatch):
    import warnings

    monkeypatch.setenv("SINGINGBOWL_PRESET_DIR", str(tmp_path))
    bowl_text = (sb.presets.factory_dir() / "bowls" / "inacio-bowl2.toml").read_text()
    (tmp_path / "my-flat-bowl.toml").write_text(bowl_text.replace('name = "inacio-bowl2"', 'name = "my-flat-bowl"'))
    (tmp_path / "pujas").mkdir()
    puja_text = (sb.presets.factory_dir() / "pujas" / "soft.toml").read_text()
    (tmp_path / "pujas" / "my-puja.toml").write_text(puja_text.replace('name = "soft"', 'name = "my-puja"'))
    assert "my-flat-bowl" in available("bowls") and "my-flat-bowl" not in available("pujas")
    assert "my-puja" in available("pujas")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_bowl("my-flat-bowl").name == "my-flat-bowl"
        assert load_puja("my-puja").name == "my-puja"
    (tmp_path / "other-name.toml").write_text(bowl_text)  # its name key says inacio-bowl2
    with pytest.warns(UserWarning, match="differs from the file name"):
        load_bowl("other-name")
