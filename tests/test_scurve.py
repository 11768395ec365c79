"""scurve: jerk-limited, time-optimal rest to rest, proven against ruckig."""

import math

import numpy as np
import pytest

import webviz
from webviz.laws import LAWS, LawInput
from webviz.laws.scurve import fastest
from webviz.limits import Limits

from conftest import free_arm

ruckig = pytest.importorskip("ruckig")

GOLDEN = [  # ../shared/notes/references.md: ruckig 0.19.4, one axis from 0 to p
    (1, 1, 1, 1, 3.1748021039363987),
    (1, 1, 1, 2, 2.5615528128088303),
    (1, 0.4, 1, 1, 3.764911064067352),
    (10, 2, 5, 50, 5.5),
    (0.01, 2, 5, 50, 0.18566355334451115),
]


def build(W, v, a, j, duration=None):
    D = np.shape(W)[1]
    lim = Limits(v, a, j).resolve(D, {})
    pp, times, _ = LAWS["scurve"].build(LawInput(np.asarray(W, float), duration, lim, "stop"))
    return pp, times, lim


def ruckig_duration(p0, p1, v, a, j):
    dofs = len(p0)
    otg = ruckig.Ruckig(dofs)
    inp = ruckig.InputParameter(dofs)
    inp.current_position, inp.target_position = list(p0), list(p1)
    inp.current_velocity = inp.current_acceleration = [0.0] * dofs
    inp.target_velocity = inp.target_acceleration = [0.0] * dofs
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(v), list(a), list(j)
    traj = ruckig.Trajectory(dofs)
    result = otg.calculate(inp, traj)
    assert result in (ruckig.Result.Working, ruckig.Result.Finished)
    return traj.duration


@pytest.mark.parametrize("p, v, a, j, expected", GOLDEN)
def test_golden_durations(p, v, a, j, expected):
    pp, _, _ = build([[0.0], [p]], v, a, j)
    assert pp.duration == pytest.approx(expected, rel=1e-12)


def test_minimum_time_per_axis_equals_ruckig_on_4000_random_moves():
    rng = np.random.default_rng(20261213)
    n = 4000
    d = 10 ** rng.uniform(-4, 1.5, n)
    v, a, j = 10 ** rng.uniform(-1, 1, n), 10 ** rng.uniform(-1, 1.5, n), 10 ** rng.uniform(0, 3, n)
    ours, _ = fastest(d, v, a, j)
    theirs = np.array([ruckig_duration([0.0], [d[i]], [v[i]], [a[i]], [j[i]]) for i in range(n)])
    rel = np.abs(ours - theirs) / theirs
    assert rel.max() <= 1e-6, f"worst case {np.argmax(rel)}: {rel.max():.3g}"


def test_synchronised_duration_equals_ruckig_on_1000_random_5_axis_moves():
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(1000):
        p0, p1 = rng.uniform(-2, 2, 5), rng.uniform(-2, 2, 5)
        hold = rng.random(5) < 0.1  # some axes do not move
        p1[hold] = p0[hold]
        v, a, j = rng.uniform(0.5, 5, 5), rng.uniform(1, 20, 5), rng.uniform(10, 300, 5)
        pp, _, _ = build([p0, p1], tuple(v), tuple(a), tuple(j))
        theirs = ruckig_duration(p0, p1, v, a, j)
        worst = max(worst, abs(pp.duration - theirs) / theirs)
    assert worst <= 1e-6


def test_every_axis_within_its_limits_on_a_dense_grid_and_synchronised():
    rng = np.random.default_rng(3)
    for _ in range(300):
        K = int(rng.integers(2, 5))
        W = rng.uniform(-2, 2, (K, 4))
        W[1:, 0] = W[0, 0] if rng.random() < 0.3 else W[1:, 0]  # an axis that does not move
        v, a, j = rng.uniform(0.3, 4, 4), rng.uniform(0.5, 20, 4), rng.uniform(2, 500, 4)
        pp, times, lim = build(W, tuple(v), tuple(a), tuple(j))
        t = np.linspace(0, pp.duration, 10_000)
        P, V, A, J = pp.evaluate(t)
        for nu, X in ((1, V), (2, A), (3, J)):
            assert (np.abs(X) / lim[nu]).max() <= 1 + 1e-9
        assert np.abs(pp(times) - W).max() <= 1e-9 * max(1, np.abs(W).max())
        assert np.abs(pp(times, 1)).max() <= 1e-9 and np.abs(pp(times, 2)).max() <= 1e-9
        # acceleration continuous everywhere (the jerk is bounded, never impulsive)
        assert len(pp.jumps(2)) == 0 or (pp.jumps(2)[:, 2] < 1e-9 * a.max()).all()
        # every axis starts and stops together in each segment
        moving = np.abs(np.diff(W, axis=0)) > 0
        for k in range(K - 1):
            inside = (t > times[k] + 1e-9) & (t < times[k + 1] - 1e-9)
            if inside.any():
                assert (np.abs(V[inside][:, moving[k]]) > 0).all()


def test_a_zero_length_axis_is_an_exact_no_op():
    pp, _, _ = build([[0.3, 1.0], [0.3, 2.0]], 1.0, 2.0, 10.0)
    t = np.linspace(0, pp.duration, 1000)
    P, V, A, J = pp.evaluate(t)
    assert np.all(P[:, 0] == 0.3) and not V[:, 0].any() and not A[:, 0].any()


def test_duration_given_or_too_short():
    pp, _, _ = build([[0.0], [1.0]], 1, 1, 1, duration=5.0)
    assert pp.duration == 5.0
    t = np.linspace(0, 5, 5000)
    assert np.abs(pp(t, 1)).max() <= 1.0 and np.abs(pp(t, 3)).max() <= 1.0 + 1e-12
    with pytest.raises(webviz.InfeasibleError, match="the minimum is 3.1748 s"):
        build([[0.0], [1.0]], 1, 1, 1, duration=3.0)


def test_scurve_is_never_faster_than_trapezoid_with_the_same_vel_acc():
    rng = np.random.default_rng(11)
    for _ in range(300):
        W = rng.uniform(-2, 2, (int(rng.integers(2, 5)), 5))
        lim = webviz.Limits(
            vel=tuple(rng.uniform(0.5, 5, 5)),
            acc=tuple(rng.uniform(1, 20, 5)),
            jerk=float(rng.uniform(5, 500)),
        )
        kw = dict(limits=lim, kind="joint", arm=free_arm(), samples=10, on_violation="report")
        s = webviz.plan("scurve", W, **kw)
        tr = webviz.plan("trapezoid", W, **kw)
        assert s.duration >= tr.duration * (1 - 1e-12)


def test_plan_api_in_task_space():
    traj = webviz.plan(
        "scurve",
        [[0.15, 0.15, 0.35], [0.05, -0.25, 0.4]],
        space="task",
        samples=300,
        limits=webviz.Limits(0.3, 1.0, jerk=5.0),
    )
    m = webviz.metrics(traj)
    assert not m.violations and m.continuity >= 2
    assert math.isclose(max(m.percent["jerk"]), 100.0, rel_tol=1e-9)


def ruckig_states(p0, v0, a0, p1, v1, a1, v, a, j):
    dofs = len(p0)
    otg, inp = ruckig.Ruckig(dofs), ruckig.InputParameter(dofs)
    inp.current_position, inp.current_velocity = list(p0), list(v0)
    inp.current_acceleration = list(a0)
    inp.target_position, inp.target_velocity = list(p1), list(v1)
    inp.target_acceleration = list(a1)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(v), list(a), list(j)
    traj = ruckig.Trajectory(dofs)
    try:
        result = otg.calculate(inp, traj)
    except RuntimeError:
        return None
    return traj.duration if result in (ruckig.Result.Working, ruckig.Result.Finished) else None


def random_states(rng, D):
    """A start state (a fifth of them outside the limits: braked first) and a target state
    the limits allow arriving in."""
    v, a, j = rng.uniform(0.5, 5, D), rng.uniform(1, 20, D), rng.uniform(10, 300, D)
    p0, p1 = rng.uniform(-2, 2, D), rng.uniform(-2, 2, D)
    out = rng.random() < 0.2
    v0 = rng.uniform(-1.3, 1.3, D) * v if out else rng.uniform(-1, 1, D) * v
    a0 = rng.uniform(-1, 1, D) * a * (1.3 if out else 1.0)
    a1 = rng.uniform(-1, 1, D) * np.minimum(a, np.sqrt(2 * v * j))  # a1^2 / (2 j) <= v
    shift = a1 * np.abs(a1) / (2 * j)  # arriving at v1 with a1: the velocity was v1 - shift
    v1 = rng.uniform(np.maximum(-v, shift - v), np.minimum(v, shift + v))
    if rng.random() < 0.2:
        v1, a1 = np.zeros(D), np.zeros(D)  # to rest
    return p0, v0, a0, p1, v1, a1, v, a, j


def test_from_any_state_to_any_state_the_duration_equals_ruckigs():
    """2,400 seeded problems, 1-6 axes: the synchronised minimum time from any start state
    (including ones that must brake first) to any target state, equal to ruckig's; the ends
    are exactly the given states."""
    rng = np.random.default_rng(20261213)
    worst, compared = 0.0, 0
    for case in range(2400):
        D = 1 + case % 6
        p0, v0, a0, p1, v1, a1, v, a, j = random_states(rng, D)
        theirs = ruckig_states(p0, v0, a0, p1, v1, a1, v, a, j)
        lim = Limits(tuple(v), tuple(a), tuple(j)).resolve(D, {})
        spec = LawInput(
            np.stack([p0, p1]), None, lim, "stop", {"v0": v0, "a0": a0, "v1": v1, "a1": a1}
        )
        pp, times, _ = LAWS["scurve"].build(spec)
        P, V, A, _ = pp.evaluate(np.array([0.0, pp.duration]))
        scale = 1 + np.abs(np.stack([p0, p1])).max()
        assert np.abs(P - [p0, p1]).max() <= 1e-9 * scale, case
        assert np.abs(V - [v0, v1]).max() <= 1e-9 * (1 + v.max()), case
        assert np.abs(A - [a0, a1]).max() <= 1e-9 * (1 + a.max()), case
        if theirs is None:
            continue
        compared += 1
        worst = max(worst, abs(pp.duration - theirs) / theirs)
    assert compared >= 2300 and worst <= 1e-6, (compared, worst)


def pass_case(rng, D=5):
    K = int(rng.integers(3, 7))
    W = np.cumsum(rng.uniform(-1, 1, (K, D)), axis=0)
    lim = webviz.Limits(
        vel=tuple(rng.uniform(0.5, 5, D)),
        acc=tuple(rng.uniform(1, 20, D)),
        jerk=tuple(rng.uniform(10, 300, D)),
    )
    return W, lim


def test_through_waypoints_without_stopping_within_limits_and_never_slower():
    """The pass rule's promises: every waypoint exactly, within every limit, at rest at both
    ends, never slower than stopping, nor than optimal_jerk (whose waypoint states it starts
    from), and a clear margin over stopping on typical paths."""
    rng = np.random.default_rng(5)
    gains = []
    for _ in range(40):
        W, limits = pass_case(rng)
        lim = limits.resolve(5, {})
        stop, _, _ = LAWS["scurve"].build(LawInput(W, None, lim, "stop"))
        pp, times, info = LAWS["scurve"].build(LawInput(W, None, lim, "pass"))
        along, _, _ = LAWS["optimal_jerk"].build(LawInput(W, None, lim, "pass"))
        assert pp.duration <= stop.duration * (1 + 1e-12)
        assert pp.duration <= along.duration * (1 + 1e-12)
        gains.append(1 - pp.duration / stop.duration)
        assert np.abs(pp(times) - W).max() <= 1e-9 * np.abs(W).max()  # every waypoint, exactly
        for nu in (1, 2, 3):
            assert pp.peak_ratio(nu, lim[nu]) <= 1 + 1e-9
        assert np.abs(pp(times[[0, -1]], 1)).max() <= 1e-9  # at rest at the ends
        assert np.abs(pp(times[[0, -1]], 2)).max() <= 1e-9
        if info["pass_scale"] > 0:  # moving through interior waypoints
            assert np.abs(pp(times[1:-1], 1)).max() > 0
    assert np.median(gains) > 0.1, np.median(gains)  # a clear margin on typical paths


def test_a_given_duration_with_and_without_boundary_states():
    W = np.array([[0.0, 0.0], [1.0, 0.4], [0.3, 1.2]])
    lim = Limits(2.0, 5.0, 50.0).resolve(2, {})
    fast, _, _ = LAWS["scurve"].build(LawInput(W, None, lim, "pass"))
    pp, times, _ = LAWS["scurve"].build(LawInput(W, 2 * fast.duration, lim, "pass"))
    assert pp.duration == 2 * fast.duration and np.abs(pp(times) - W).max() < 1e-12
    given = {"v0": np.array([0.5, -0.3]), "a1": np.array([1.0, 0.0])}
    for via in ("stop", "pass"):
        fast, _, _ = LAWS["scurve"].build(LawInput(W, None, lim, via, given))
        pp, times, _ = LAWS["scurve"].build(LawInput(W, fast.duration * 1.7, lim, via, given))
        assert pp.duration == fast.duration * 1.7
        assert np.abs(pp(times) - W).max() < 1e-9
        assert np.allclose(pp(0.0, 1), given["v0"]) and np.allclose(pp(pp.duration, 2), [1, 0])
        for nu in (1, 2, 3):
            assert pp.peak_ratio(nu, lim[nu]) <= 1 + 1e-9
        with pytest.raises(webviz.InfeasibleError, match="too short for scurve"):
            LAWS["scurve"].build(LawInput(W, fast.duration * 0.99, lim, via, given))


def test_an_end_state_the_limits_forbid_is_named():
    W = [[0.0] * 5, [1.0] * 5]
    with pytest.raises(webviz.InvalidInputError, match=r"v1\[2\] = 9.0 must be within"):
        webviz.plan("scurve", W, v1=[0, 0, 9, 0, 0])
    with pytest.raises(webviz.InvalidInputError, match=r"a1\[0\] = 9.0 cannot be reached"):
        webviz.plan("scurve", W, v1=[-6, 0, 0, 0, 0], a1=[9, 0, 0, 0, 0])


def test_missing_jerk_limit_uses_the_documented_default():
    traj = webviz.plan("scurve", [[0.0] * 5, [1.0, 0, 0, 0, 0]])
    assert traj.limits.jerk.tolist() == [100.0] * 5  # webviz.limits.JOINT_DEFAULTS
    with pytest.raises(webviz.InvalidInputError, match=r"jmax\[0\] = 0.0 must be > 0"):
        webviz.plan("scurve", [[0.0] * 5, [1.0, 0, 0, 0, 0]], limits=webviz.Limits(jerk=0.0))
