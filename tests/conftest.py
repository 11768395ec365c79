import numpy as np
import pytest

import webviz


@pytest.fixture(scope="session")
def arm():
    return webviz.load_arm()


@pytest.fixture
def rng(request):
    """A generator seeded from the test's name: reproducible, different per test."""
    seed = sum(request.node.nodeid.encode()) % (2**32)
    return np.random.default_rng(seed)


def random_q(arm, rng, n):
    return rng.uniform(arm.limits[:, 0], arm.limits[:, 1], (n, arm.dof))


def angle_diff(a, b):
    """Elementwise difference of angles, wrapped to [-pi, pi)."""
    return (np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi
