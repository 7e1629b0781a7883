"""Shared fixtures: the paper's bowl and pujas, and a small fast bowl."""

import numpy as np
import pytest

import singingbowl as sb


@pytest.fixture(scope="session")
def bowl2():
    """Inacio Bowl 2 (the seed paper's simulated bowl), from the factory bank."""
    return sb.load_bowl("inacio-bowl2")


@pytest.fixture(scope="session")
def soft():
    return sb.load_puja("soft")


@pytest.fixture(scope="session")
def rigid():
    return sb.load_puja("rigid")


@pytest.fixture(scope="session")
def small_bowl():
    """Two mode pairs with a split, for fast exact checks."""
    return sb.Bowl("two-pairs", 0.07, (2, 3), [300.0, 800.0], [302.0, 801.0], 1e-4, 2e-4,
                   [0.1, 0.06], [0.11, 0.05])


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


from jackserver import jack_server  # noqa: E402,F401  (fixture for the real-time tests)


def pytest_collection_modifyitems(config, items):
    """Every test that runs on the JACK server carries the ``realtime`` marker."""
    for item in items:
        if "jack_server" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.realtime)
