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


def free_arm():
    """The built-in arm with joint limits of +-10 rad: room for random or scaled joint
    waypoints in tests of the laws (the kinematics are the built-in arm's)."""
    from dataclasses import replace

    arm = webviz.load_arm()
    limits = np.array([[-10.0, 10.0]] * 5)
    limits.setflags(write=False)
    return replace(arm, limits=limits)


class Recorder:
    """Stands in for a browser tab's notifications and downloads (app tests)."""

    def __init__(self):
        self.notes, self.files = [], {}

    def notify(self, title, body):
        self.notes.append((title, body))

    def download(self, name, data):
        self.files[name] = data
