import numpy as np
import pytest

import webviz

from browserkit import ARGS, CHROMIUM, Tab, require_browser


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
        self.notes, self.files, self.good = [], {}, []

    def notify(self, title, body, color="red"):
        if color == "red":  # (the errors; green notes say what went well)
            self.notes.append((title, body))
        else:
            self.good.append((title, body))

    def download(self, name, data):
        self.files[name] = data


# -- app tests, headless: one viser server per module, a fresh session (one tab) per test


@pytest.fixture(scope="module")
def server():
    viser = pytest.importorskip("viser")
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


@pytest.fixture
def session(server, arm):
    from webviz.ui.session import Session

    rec = Recorder()
    s = Session(server, arm, notify=rec.notify, download=rec.download)
    s.rec = rec
    assert s.wait_idle(30)
    yield s
    s.close()


# -- browser tests (tests/browserkit.py): one app server per module, one browser per module


@pytest.fixture(scope="module")
def app():
    require_browser()
    from webviz.ui.app import start

    a = start(host="127.0.0.1", port=0)
    yield a
    a.stop()


@pytest.fixture(scope="module")
def browser():
    pw = require_browser()
    with pw.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture
def tab(browser, app):
    t = Tab(browser, app)
    yield t
    t.close()
