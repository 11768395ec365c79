"""optimal_jerk: time-optimal along the spline path under vel, acc and jerk limits.

Oracles: ruckig (the 1-DOF jerk-limited minimum time) on straight paths, and the other laws
(optimal: no jerk limit, a lower bound; spline and scurve at their limits) on random paths.
"""

import numpy as np
import pytest

import webviz
from webviz.laws import LAWS, LawInput
from webviz.laws.optimal_jerk import DEFAULT_GRID, LAW, _along, build
from webviz.laws.scurve import fastest1
from webviz.limits import Limits

ruckig = pytest.importorskip("ruckig")


def plan(W, v, a, j, solver=build, **options):
    W = np.asarray(W, float)
    lim = Limits(v, a, j).resolve(W.shape[1], {})
    duration = options.pop("duration", None)
    pp, times, info = solver(LawInput(W, duration, lim, "pass", {}, options))
    return pp, times, info, lim


def other(name, W, lim):
    via = "stop" if name == "scurve" else "pass"
    return LAWS[name].build(LawInput(np.asarray(W, float), None, lim, via, {}, {}))[0]


def ruckig_1dof(v, a, j):
    otg = ruckig.Ruckig(1)
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [1.0]
    inp.current_velocity = inp.current_acceleration = [0.0]
    inp.target_velocity = inp.target_acceleration = [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    traj = ruckig.Trajectory(1)
    assert otg.calculate(inp, traj) in (ruckig.Result.Working, ruckig.Result.Finished)
    return traj.duration


def random_case(rng):
    K = int(rng.integers(4, 7))
    W = rng.uniform(-1.5, 1.5, (K, 5))
    v = rng.uniform(0.3, 4, 5)
    a = rng.uniform(0.5, 20, 5)
    j = 10 ** rng.uniform(0.5, 2.5, 5)
    return W, v, a, j


GOLDEN = [  # (start, end, v, a, j): straight paths, 1 to 6 axes
    ([0.0], [1.0], 1.0, 1.0, 1.0),
    ([0.0], [3.0], 2.0, 1.0, 50.0),  # acceleration and velocity limits reached
    ([0.0, 0.0], [2.0, 1.0], 1.0, 2.0, 5.0),
    ([0.0, 0.0, 0.0], [1.0, -2.0, 3.0], (1, 2, 3), (2, 2, 2), (10, 5, 20)),
    ([0.1, 0.2, 0.3, 0.4], [1.0, 0.0, -1.0, 0.5], (3, 1, 2, 2), (5, 8, 3, 4), (30, 80, 20, 50)),
    ([0.0] * 5, [0.5, 1.0, 1.5, 2.0, 2.5], 4.0, 10.0, 30.0),
    ([0.0] * 6, [1, 2, 3, 4, 5, 6], 2.0, 4.0, 40.0),
]


def line_limits(p0, p1, v, a, j):
    dq = np.abs(np.subtract(p1, p0))
    D = len(dq)
    return [float(np.min(np.broadcast_to(np.asarray(x, float), (D,)) / dq)) for x in (v, a, j)]


@pytest.mark.parametrize("p0, p1, v, a, j", GOLDEN)
def test_a_straight_path_takes_ruckigs_one_dof_minimum_time(p0, p1, v, a, j):
    """Two waypoints: the path is a line, and the problem is the 1-DOF one in the path
    fraction with limits min_i v_i / |dq_i| (and alike for a, j): solved exactly."""
    vp, ap, jp = line_limits(p0, p1, v, a, j)
    expected = ruckig_1dof(vp, ap, jp)
    pp, times, info, lim = plan([p0, p1], v, a, j)
    assert pp.duration == pytest.approx(expected, rel=1e-6)
    for nu, L in ((1, lim.vel), (2, lim.acc), (3, lim.jerk)):
        assert np.max(pp.peaks(nu)[0] / L) <= 1 + 1e-9
    assert np.abs(pp(times) - [p0, p1]).max() <= 1e-12 * (1 + np.abs(p1).max())
    ends = pp.evaluate([0.0, pp.duration], (1, 2))
    assert np.abs(ends[0]).max() <= 1e-12 and np.abs(ends[1]).max() <= 1e-9
    # the path: every sample on the segment from p0 to p1
    P = pp(np.linspace(0, pp.duration, 1001))
    frac = (P - p0) @ np.subtract(p1, p0) / np.sum(np.subtract(p1, p0) ** 2)
    assert np.abs(P - (np.asarray(p0) + frac[:, None] * np.subtract(p1, p0))).max() <= 1e-12
    assert {q for _, _, q, _ in info["active"]} <= {"vel", "acc", "jerk"}


@pytest.mark.parametrize("p0, p1, v, a, j", GOLDEN)
def test_the_general_solver_on_a_straight_path_is_near_ruckig(p0, p1, v, a, j):
    """The grid solver (what any path of 3 waypoints or more runs) on the same lines: within
    0.25 % of the optimum at the default grid, 0.1 % at grid 300, never below it."""
    expected = ruckig_1dof(*line_limits(p0, p1, v, a, j))
    for grid, tol in ((DEFAULT_GRID, 2.5e-3), (300, 1e-3)):
        pp, _, info, lim = plan([p0, p1], v, a, j, solver=_along, grid=grid)
        assert expected * (1 - 1e-9) <= pp.duration <= expected * (1 + tol), grid
        assert info["slowdown"] <= 1.001
        for nu, L in ((1, lim.vel), (2, lim.acc), (3, lim.jerk)):
            assert np.max(pp.peaks(nu)[0] / L) <= 1 + 1e-9


def test_1000_random_paths_limits_ends_waypoints_continuity_and_the_other_laws():
    rng = np.random.default_rng(2026)
    ratios_opt, ratios_best, over_spline, over_scurve, slowdowns = [], [], 0, 0, []
    for case in range(1000):
        W, v, a, j = random_case(rng)
        pp, times, info, lim = plan(W, tuple(v), tuple(a), tuple(j))
        T = pp.duration
        assert np.isfinite(T) and np.all(np.isfinite(pp.c)), case
        # never over a limit: the exact peaks, and 10,000 samples
        for nu, L in ((1, v), (2, a), (3, j)):
            assert np.max(pp.peaks(nu)[0] / L) <= 1 + 1e-9, (case, nu)
        t = np.linspace(0.0, T, 10_000 if case < 200 else 1000)
        _, V, A, J = pp.evaluate(t)
        assert (np.abs(V) / v).max() <= 1 + 1e-9
        assert (np.abs(A) / a).max() <= 1 + 1e-9
        assert (np.abs(J) / j).max() <= 1 + 1e-9
        # through every waypoint at its time, at rest with zero acceleration at both ends
        assert len(times) == len(W) and times[0] == 0.0 and times[-1] == T
        assert np.all(np.diff(times) > 0)
        assert np.abs(pp(times) - W).max() <= 1e-9
        ends = pp.evaluate([0.0, T], (1, 2))
        assert np.abs(ends[0]).max() <= 1e-9 and np.abs(ends[1]).max() <= 1e-9 * a.max()
        # C2: position, velocity and acceleration continuous at every breakpoint (and against
        # rest outside), the jerk finite
        for nu in (0, 1, 2):
            assert len(pp.jumps(nu, rtol=1e-7)) == 0, (case, nu, pp.jumps(nu, rtol=1e-7)[:3])
        # the other laws on the same waypoints and limits
        opt = other("optimal", W, lim).duration
        spline = other("spline", W, lim)
        scurve = other("scurve", W, lim).duration
        assert T >= opt * (1 - 1e-9), case  # optimal has no jerk limit: a lower bound
        # the spline jumps to its end accelerations (its jerk is impulsive at t = 0 and T):
        # with zero end acceleration, building them at the jerk limit takes at most this
        a_ends = np.abs(spline.evaluate([0.0, spline.duration], (2,))[0])
        ramp = float((a_ends / j).max(axis=1).sum())
        assert T <= spline.duration + ramp, case
        over_spline += T > spline.duration
        over_scurve += T > scurve
        ratios_opt.append(T / opt)
        ratios_best.append(T / min(spline.duration, scurve))
        slowdowns.append(info["slowdown"])
    p = [10, 50, 90]
    print(
        f"\noptimal_jerk / optimal: p10, median, p90 = {np.percentile(ratios_opt, p).round(4)}"
        f"\noptimal_jerk / min(spline, scurve): {np.percentile(ratios_best, p).round(4)}"
        f"\nslower than spline: {over_spline} / 1000, than scurve: {over_scurve} / 1000"
        f"\nfinal slow-down: median {np.median(slowdowns):.6f}, max {max(slowdowns):.6f}"
    )
    assert np.median(ratios_best) < 1.0  # faster than both in the typical case
    assert max(slowdowns) <= 1.01 and np.median(slowdowns) <= 1.0005


def test_scurve_can_beat_any_law_on_the_spline_path():
    """Two waypoints: scurve moves each axis with its own a, j (not along the straight line),
    so whenever the axes' ratios differ it is faster than the line's 1-DOF optimum; the
    requirement "never slower than scurve" cannot hold on every path."""
    W = [[0.0, 0.0], [1.0, 1.0]]
    v, a, j = (1.0, 1.0), (0.5, 100.0), (100.0, 1.0)  # axis 0 limited by a, axis 1 by j
    pp, _, _, lim = plan(W, v, a, j, grid=300)
    scurve = other("scurve", W, lim).duration
    line = fastest1(1.0, 1.0, 0.5, 1.0)[0]  # 3.37 s; scurve: max(2.83, 3.17) s
    assert scurve < line * 0.95 and pp.duration == pytest.approx(line, rel=1e-3)


def test_a_finer_grid_changes_the_duration_little():
    rng = np.random.default_rng(11)
    for _ in range(6):
        W, v, a, j = random_case(rng)
        coarse, _, _, _ = plan(W, tuple(v), tuple(a), tuple(j))
        fine, _, _, _ = plan(W, tuple(v), tuple(a), tuple(j), grid=4 * DEFAULT_GRID)
        assert abs(fine.duration / coarse.duration - 1) < 5e-3


def test_with_an_unbounded_jerk_it_is_optimal():
    rng = np.random.default_rng(12)
    for _ in range(6):
        W, v, a, _ = random_case(rng)
        lim = Limits(tuple(v), tuple(a), 1e6).resolve(5, {})
        opt = other("optimal", W, lim).duration
        pp, _, _, _ = plan(W, tuple(v), tuple(a), 1e6, grid=4 * DEFAULT_GRID)
        assert abs(pp.duration / opt - 1) < 5e-3


def test_what_limits_the_motion_is_reported_and_true():
    W = [[0.0, 0.0, 0.0], [1.0, 0.5, -0.5], [1.5, -0.5, 0.5], [0.5, 0.5, 1.0]]
    v, a, j = np.array([1.0, 2.0, 2.0]), np.array([2.0, 4.0, 4.0]), np.array([10.0, 20.0, 20.0])
    pp, _, info, _ = plan(W, tuple(v), tuple(a), tuple(j))
    active = info["active"]
    assert active and {q for _, _, q, _ in active} <= {"vel", "acc", "jerk"}
    assert "jerk" in {q for _, _, q, _ in active}
    assert all(t1 > t0 for t0, t1, _, _ in active)
    assert all(active[i][1] <= active[i + 1][0] * (1 + 1e-12) for i in range(len(active) - 1))
    named = 0.0
    for t0, t1, quantity, axis in active:  # each named constraint is in use: >= 99 %
        nu, lim = {"vel": (1, v), "acc": (2, a), "jerk": (3, j)}[quantity]
        inside = np.linspace(t0, t1, 2001)[1:-1]
        usage = np.abs(pp(inside, nu)[:, axis]) / lim[axis]
        assert usage.max() >= 0.99, (quantity, axis, usage)
        named += t1 - t0
    assert named >= 0.5 * pp.duration


def test_errors_and_a_given_duration():
    with pytest.raises(webviz.InvalidInputError, match="has a cusp"):
        plan([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]], 1.0, 1.0, 10.0)
    with pytest.raises(webviz.InvalidInputError, match="grid = 5 must be >= 10"):
        plan([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, 10.0, grid=5)
    fastest, _, _, _ = plan([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, 10.0)
    with pytest.raises(webviz.InfeasibleError, match="too short for optimal_jerk"):
        plan([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, 10.0, duration=fastest.duration * 0.9)
    slow, times, _, _ = plan([[0.0, 0.0], [1.0, 1.0]], 1.0, 1.0, 10.0, duration=7.5)
    assert slow.duration == 7.5 and times[-1] == 7.5
    assert LAW.name == "optimal_jerk" and LAW.uses == ("vel", "acc", "jerk")
    assert LAW.respects_limits and LAW.vias == ("pass",)


def test_the_finest_grid_agrees_with_the_default_on_hard_paths():
    """MAX_GRID on random paths and on the seed arm's three waypoints (joint space: a path
    that once degenerated near its end on fine grids): finite, within 1 % of the default."""
    from webviz.laws.optimal_jerk import MAX_GRID

    rng = np.random.default_rng(21)
    cases = [random_case(rng) for _ in range(4)]
    seed = webviz.plan("quintic", [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]])
    cases.append((seed.waypoints, seed.limits.vel, seed.limits.acc, seed.limits.jerk))
    for W, v, a, j in cases:
        base, _, _, lim = plan(W, tuple(v), tuple(a), tuple(j))
        fine, _, info, _ = plan(W, tuple(v), tuple(a), tuple(j), grid=MAX_GRID)
        assert abs(fine.duration / base.duration - 1) < 1e-2
        for nu, L in ((1, lim.vel), (2, lim.acc), (3, lim.jerk)):
            assert np.max(fine.peaks(nu)[0] / L) <= 1 + 1e-9
