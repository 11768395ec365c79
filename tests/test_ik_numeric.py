"""Numerical IK: solves what is reachable, says so when it cannot, never pretends."""

import numpy as np
import pytest

import webviz

from conftest import random_q


def test_solve_rate_over_2000_random_reachable_poses(arm, rng):
    q = random_q(arm, rng, 2000)
    T = webviz.fk(arm, q)
    converged = 0
    for Ti in T:
        r = webviz.ik_numeric(arm, Ti)
        if r.converged:
            converged += 1
            assert arm.within_limits(r.q)
            assert np.abs(webviz.fk(arm, r.q) - Ti).max() < 1e-8
            assert r.error <= r.tol
    assert converged / len(T) >= 0.999, f"solve rate {converged / len(T):.4f}"


def test_position_only_over_2000_random_reachable_positions(arm, rng):
    q = random_q(arm, rng, 2000)
    P = webviz.fk(arm, q)[:, :3, 3]
    rate = 0
    for p in P:
        r = webviz.ik_numeric(arm, p, position_only=True)
        if r.converged:
            rate += 1
            assert np.linalg.norm(webviz.fk(arm, r.q)[:3, 3] - p) <= 1e-9
            assert arm.within_limits(r.q)
    assert rate / len(P) >= 0.999


def test_unreachable_targets_are_reported_not_hidden(arm):
    far = webviz.tool_pose([0.6, 0.0, 0.3], 0.0, 0.0)
    r = webviz.ik_numeric(arm, far, restarts=5)
    assert not r.converged
    assert r.error > 0.1 and r.position_error > 0.1
    assert arm.within_limits(r.q)
    with pytest.raises(webviz.NotConvergedError, match="did not converge: error"):
        r.solution()


def test_an_orientation_a_5dof_arm_cannot_hold_gets_the_nearest_it_can(arm):
    T = webviz.fk(arm, np.array([0.3, 0.5, 0.4, 0.2, 0.1]))
    T[:3, :3] = webviz.arm5._rz(0.5) @ T[:3, :3]
    r = webviz.ik_numeric(arm, T, restarts=40)
    assert r.converged and r.solved == "position and the nearest orientation"
    assert r.position_error <= 1e-9 and r.orientation_error > 1e-3
    np.testing.assert_allclose(webviz.fk(arm, r.q)[:3, 3], T[:3, 3], rtol=0, atol=1e-9)
    # at least as near as the family's own projection (turned about the vertical)
    target = webviz.tool_target(T)
    projected = webviz.tool_pose(target.position, target.pitch, target.roll)
    assert len(webviz.ik(arm, projected))
    angle = np.arccos(np.clip((np.trace(projected[:3, :3].T @ T[:3, :3]) - 1) / 2, -1, 1))
    assert r.orientation_error <= angle + 1e-9
    # and stationary: no small motion that keeps the position turns the tool nearer
    J = webviz.jacobian(arm, r.q)
    _, s, Vt = np.linalg.svd(J[:3])
    for direction in Vt[3:]:
        for h in (1e-4, -1e-4):
            q = r.q + h * direction
            fix = webviz.ik_numeric(arm, webviz.fk(arm, q)[:3, 3], q0=q, position_only=True)
            R = webviz.fk(arm, fix.q)[:3, :3]
            a = np.arccos(np.clip((np.trace(R.T @ T[:3, :3]) - 1) / 2, -1, 1))
            assert a >= r.orientation_error - 1e-7


def test_result_is_frozen_and_seeded(arm):
    T = webviz.fk(arm, np.array([1.0, 0.5, -0.5, 0.3, -1.0]))
    a = webviz.ik_numeric(arm, T, seed=3)
    b = webviz.ik_numeric(arm, T, seed=3)
    assert np.array_equal(a.q, b.q) and a.iterations == b.iterations
    assert a.solution() is a.q
    with pytest.raises(ValueError):
        a.q[0] = 0.0
    with pytest.raises(AttributeError):
        a.converged = False


def test_starts_from_q0(arm):
    q = np.array([1.0, 0.5, -0.5, 0.3, -1.0])
    T = webviz.fk(arm, q)
    r = webviz.ik_numeric(arm, T, q0=q + 0.01)
    assert r.converged and r.restarts == 0
    assert np.abs(r.q - q).max() < 1e-6  # the nearby branch, not another


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"T": np.eye(3)}, r"T must have shape \(\.\.\., 4, 4\)"),
        ({"T": np.zeros(2), "position_only": True}, "a pose .* or a position"),
        ({"T": [0.1, np.nan, 0.2], "position_only": True}, r"T\[1\] = nan"),
        ({"T": np.eye(4), "q0": [0, 0, np.inf, 0, 0]}, r"q0\[2\] = inf"),
        ({"T": np.eye(4), "tol": 0}, "tol = 0.0 must be > 0"),
        ({"T": np.eye(4), "restarts": "x"}, "restarts = 'x' must be a whole number, not a str"),
        ({"T": np.eye(4), "max_iterations": 2.5}, "max_iterations = 2.5 must be a whole number"),
        ({"T": np.eye(4), "seed": True}, "seed = True must be a whole number, not a boolean"),
    ],
)
def test_bad_input(arm, kwargs, message):
    with pytest.raises(webviz.InvalidInputError, match=message):
        webviz.ik_numeric(arm, **kwargs)
