"""optimal: time-optimal along the spline path, never over a limit, against toppra."""

import logging

import numpy as np
import pytest

import webviz
from webviz.laws import LAWS, LawInput
from webviz.limits import Limits

toppra = pytest.importorskip("toppra")
logging.getLogger("toppra").setLevel(logging.ERROR)


def build(W, v, a, **options):
    W = np.asarray(W, float)
    lim = Limits(v, a, 1e9).resolve(W.shape[1], {})
    return LAWS["optimal"].build(
        LawInput(W, options.pop("duration", None), lim, "pass", {}, options)
    ) + (lim,)


def toppra_duration(W, v, a, grid=400):
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    path = toppra.SplineInterpolator(s, W, bc_type="clamped")  # the same curve as ours
    cons = [
        constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
        constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1)),
    ]
    inst = algo.TOPPRA(
        cons, path, gridpoints=np.linspace(0, s[-1], grid + 1), parametrizer="ParametrizeConstAccel"
    )
    return inst.compute_trajectory().duration


def random_path(rng):
    K, D = int(rng.integers(2, 7)), int(rng.choice([3, 5]))
    W = rng.uniform(-1.5, 1.5, (K, D))
    return W, rng.uniform(0.3, 4, D), rng.uniform(0.5, 20, D)


def test_200_random_paths_against_toppra_and_the_limits():
    rng = np.random.default_rng(42)
    ratios = []
    for case in range(200):
        W, v, a = random_path(rng)
        pp, times, info, lim = build(W, tuple(v), tuple(a))
        # never over a limit: 10,000 points and 10x the planning grid
        for n in (10_000, 10 * info["grid"]):
            t = np.linspace(0, pp.duration, n)
            _, V, A, _ = pp.evaluate(t, (0, 1, 2, 3))
            assert (np.abs(V) / v).max() <= 1 + 1e-9, case
            assert (np.abs(A) / a).max() <= 1 + 1e-9, case
        # through every waypoint, from rest to rest
        assert np.abs(pp(times) - W).max() <= 1e-9
        assert np.abs(pp([0.0, pp.duration], 1)).max() <= 1e-9
        ratios.append(pp.duration / toppra_duration(W, v, a))
    assert max(ratios) <= 1.005, f"worst ratio to toppra {max(ratios):.5f}"


def test_never_slower_than_the_spline_at_its_limits():
    rng = np.random.default_rng(5)
    for _ in range(100):
        W, v, a = random_path(rng)
        pp, _, _, _ = build(W, tuple(v), tuple(a))
        lim = Limits(tuple(v), tuple(a), 1e9).resolve(W.shape[1], {})
        spline, _, _ = LAWS["spline"].build(LawInput(W, None, lim, "pass"))
        assert pp.duration <= spline.duration


def test_what_limits_the_motion_is_reported_and_true():
    W = [[0.0, 0.0, 0.0], [1.0, 0.5, -0.5], [1.5, -0.5, 0.5]]
    v, a = np.array([1.0, 2.0, 2.0]), np.array([2.0, 4.0, 4.0])
    pp, _, info, _ = build(W, tuple(v), tuple(a))
    active = info["active"]
    assert active and active[0][0] >= 0.0 and active[-1][1] <= pp.duration * (1 + 1e-12)
    assert all(t1 > t0 for t0, t1, _, _ in active)
    assert all(active[i][1] <= active[i + 1][0] * (1 + 1e-12) for i in range(len(active) - 1))
    assert {q for _, _, q, _ in active} <= {"vel", "acc"}
    named = 0.0
    for t0, t1, quantity, axis in active:  # each named constraint is in use: >= 99 %
        t = np.linspace(t0, t1, 9)
        nu, lim = (1, v) if quantity == "vel" else (2, a)
        usage = np.abs(pp(t, nu)[:, axis]) / lim[axis]
        assert usage.max() >= 0.99, (quantity, axis, usage)
        named += t1 - t0
    assert named >= 0.8 * pp.duration  # and most of the motion is explained


def test_cusp_grid_and_duration_errors():
    with pytest.raises(webviz.InvalidInputError, match="has a cusp"):
        build([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]], 1.0, 1.0)  # out and back: q'(s) = 0
    with pytest.raises(webviz.InvalidInputError, match="grid = 5 must be >= 10"):
        build([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, grid=5)
    with pytest.raises(webviz.InvalidInputError, match="grid = 100.5"):
        build([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, grid=100.5)
    with pytest.raises(
        webviz.InvalidInputError,
        match=r"grid = 10000000 is too many \(at "
        r"most 100,000\)",
    ):
        build([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, grid=10**7)
    fastest, _, _, _ = build([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0)
    with pytest.raises(webviz.InfeasibleError, match="too short for optimal"):
        build([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, duration=fastest.duration * 0.9)
    slow, _, _, _ = build([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, duration=7.5)
    assert slow.duration == 7.5


def test_a_straight_line_is_the_textbook_answer():
    """Two waypoints: a straight line, accelerate, cruise, decelerate."""
    exact = 4.0 / 1.0 + 1.0 / 1.0  # D/v + v/a: the true optimum
    for grid, tol in ((100, 5e-3), (1000, 1e-4), (4000, 1e-5)):
        pp, _, _, _ = build([[0.0], [4.0]], 1.0, 1.0, grid=grid)
        # within the limits, it cannot beat the true optimum; the grid costs a little
        assert exact * (1 - 1e-12) <= pp.duration <= exact * (1 + tol)


def test_plan_joint_and_task_space():
    W = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]
    for space in ("joint", "task"):
        traj = webviz.plan("optimal", W, space=space, samples=500)
        m = webviz.metrics(traj)
        assert not [v for v in m.violations if not v.impulsive and v.quantity != "jerk"]
        assert traj.limiting and traj.limiting[0][3] in traj.axis_names
        spline = webviz.plan(
            "spline",
            W,
            space=space,
            limits=webviz.Limits(jerk=1e9) if space == "task" else webviz.Limits(jerk=1e9),
        )
        assert traj.duration <= spline.duration
    with pytest.raises(webviz.InvalidInputError, match="not offered by optimal"):
        webviz.plan("optimal", W, via="stop")
