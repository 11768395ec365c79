"""Smoothness and quality metrics: golden values, the reference code's doctests, invariances."""

import numpy as np
import pytest

import webviz
from webviz.metrics import dimensionless_jerk, log_dimensionless_jerk, sparc

from conftest import free_arm

QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])
QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])


@pytest.mark.parametrize("method, golden", [("cubic", 144), ("quintic", 720), ("septic", 1120)])
def test_integrated_squared_jerk_golden_values(method, golden):
    for D, T in ((0.8, 1.7), (2.0, 0.5), (1e-3, 3.0)):
        traj = webviz.plan(
            method, [[0.0] * 5, [D, 0, 0, 0, 0]], duration=T, samples=20, on_violation="report"
        )  # some of these break the default limits
        assert webviz.quality(traj).isj == pytest.approx(golden * D**2 / T**5, rel=1e-9)


def test_quintic_has_the_least_squared_jerk_of_all_rest_to_rest_laws():
    D, T = 1.2, 2.0
    isj = {
        m: webviz.quality(
            webviz.plan(
                m, [[0.0] * 5, [D, 0, 0, 0, 0]], duration=T, samples=20, on_violation="report"
            )
        ).isj
        for m in ("quintic", "septic", "scurve")
    }
    assert isj["quintic"] == pytest.approx(720 * D**2 / T**5)
    assert all(isj["quintic"] < v for k, v in isj.items() if k != "quintic")


def test_ldlj_and_sparc_match_the_reference_implementations_doctests():
    """siva82kb/SPARC scripts/smoothness.py: a Gaussian speed profile sampled at 100 Hz."""
    t = np.arange(-1, 1, 0.01)
    move = np.exp(-5 * t**2)
    assert f"{sparc(move, fs=100.0):.5f}" == "-1.41403"
    assert f"{dimensionless_jerk(move, fs=100.0):.5f}" == "-335.74684"
    assert f"{log_dimensionless_jerk(move, fs=100.0):.5f}" == "-5.81636"


@pytest.mark.parametrize("method", webviz.METHODS)
def test_ldlj_and_sparc_do_not_depend_on_amplitude_or_duration(method):
    """The same motion, scaled: amplitude k with every limit x k, or time s with the limits
    v / s, a / s^2, j / s^3 (as fast as they allow). Every law then scales exactly, so only the
    metrics' own invariance is tested."""
    W = np.stack([QA, QB, 0.5 * (QA + QB) + 0.2]) * 0.5
    v, a, j = 2.0, 8.0, 60.0

    def measure(k, s):  # the robot's own limits scale too, so that only the law decides
        lim = webviz.Limits(vel=k * v / s, acc=k * a / s**2, jerk=k * j / s**3)
        traj = webviz.plan(
            method,
            W * k,
            limits=lim,
            joint_limits=webviz.Limits(vel=1e3),
            arm=free_arm(),
            on_violation="report",
        )
        return webviz.quality(traj), traj.duration

    q0, T0 = measure(1.0, 1.0)
    for k, s in ((0.3, 1.0), (1.7, 1.0), (1.0, 0.4), (1.0, 2.5), (0.5, 3.0)):
        q, T = measure(k, s)
        assert T == pytest.approx(T0 * s, rel=1e-6)
        assert q.ldlj == pytest.approx(q0.ldlj, abs=1e-6), (k, s)
        assert q.sparc == pytest.approx(q0.sparc, abs=1e-6), (k, s)


def test_path_lengths_and_the_deviation_from_straight_segments():
    W = np.array([[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]])
    straight = webviz.quality(webviz.plan("quintic", W, space="task"))
    expected = np.linalg.norm(np.diff(W, axis=0), axis=1).sum()
    assert straight.tool_path_length == pytest.approx(expected, rel=1e-4)
    assert straight.path_length == straight.tool_path_length
    assert straight.max_deviation < 1e-9  # straight segments in task space
    curved = webviz.quality(webviz.plan("spline", W, space="task"))
    assert curved.max_deviation > 1e-3 and curved.tool_path_length > expected
    joint = webviz.quality(webviz.plan("quintic", W))  # joint space: the tool path bends
    assert joint.max_deviation > 1e-3


def test_quality_of_a_trajectory_read_from_csv(tmp_path):
    traj = webviz.plan("septic", [QA, QB], samples=4001)
    webviz.write_csv(traj, tmp_path / "t.csv")
    back = webviz.quality(webviz.read_csv(tmp_path / "t.csv"))
    exact = webviz.quality(traj)
    assert back.isj == pytest.approx(exact.isj, rel=1e-5)  # from the jerk samples
    assert back.ldlj == pytest.approx(exact.ldlj, abs=0.05)
