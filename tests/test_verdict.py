"""The verdict: every limit of the robot and the plan along the whole motion, or a loud error.

The issue's own findings first (each was silent before), then seeded random plans at scale
against an independent dense evaluation (tests/oracle.py), then what must not depend on the
samples, singularities and the ground.
"""

import numpy as np
import pytest

import webviz
from webviz.verdict import Violation

from oracle import dh_heights, silent_excesses

QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])
QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])


# ----------------------------------------------------------------------------- the findings


def test_task_space_keeps_the_joints_speed_limit():
    W = [[0.15, 0.01, 0.3], [-0.15, 0.01, 0.3]]  # passes 1 cm from the base axis
    traj = webviz.plan("quintic", W, space="task")  # as fast as every limit allows
    peak, _ = traj.verdict.joint_peaks["vel"]
    assert peak.max() <= 2 * np.pi * (1 + 1e-9) and peak[0] >= 2 * np.pi * (1 - 2e-4)
    assert not webviz.metrics(traj).violations
    # at the duration the tool's own limits would allow, base_yaw runs far too fast: loudly
    fast = webviz.plan(
        "quintic",
        W,
        space="task",
        limits=webviz.Limits(jerk=1e9),
        joint_limits=webviz.Limits(vel=1e3),
    )
    with pytest.raises(
        webviz.LimitError,
        match=r"base_yaw velocity [0-9.]+ rad/s exceeds its "
        r"limit 6.283 rad/s \([0-9.]+ %\) from t = [0-9.]+ to [0-9.]+ s",
    ):
        webviz.plan("quintic", W, space="task", duration=fast.duration)


def test_pass_through_laws_keep_the_joint_range_or_say_so():
    W = [[0, 0, -2.8, 0, 0], [0, 0, 2.35, 0, 0], [0, 0, 2.28, 0, 0]]
    with pytest.raises(
        webviz.LimitError,
        match=r"elbow position 2.854 rad is above its upper "
        r"limit 2.356 rad from t = [0-9.]+ to [0-9.]+ s",
    ):
        webviz.plan("spline", W)
    traj = webviz.plan("spline", W, on_violation="report")
    (v,) = traj.verdict.violations
    assert (v.quantity, v.axis, v.limit) == ("position", "elbow", 2.356194490192345)
    t = np.linspace(v.t0, v.t1, 1001)
    assert (traj.at(t, (0,))[0][1:-1, 2] > v.limit).all()  # the span is the excursion
    assert traj.at([v.time], (0,))[0][0, 2] == pytest.approx(v.value, rel=1e-12)


def test_crossing_the_base_axis_is_named_at_every_sample_count():
    for samples in (2, 50, 101, 200, 201, 20001):
        with pytest.raises(
            webviz.SingularityError,
            match=r"the tool crosses the base axis at "
            r"t = 0.75 s, \(0, 0, 0.2\) m: base_yaw would need unbounded speed",
        ):
            webviz.plan(
                "quintic", [[0.2, 0.0, 0.2], [-0.2, 0.0, 0.2]], space="task", samples=samples
            )


def test_a_waypoint_on_the_base_axis_is_named():
    with pytest.raises(
        webviz.SingularityError,
        match=r"the tool is on the base axis at "
        r"t = 0 s, \(0, 0, 0.4\) m: base_yaw is undefined there",
    ):
        webviz.plan("quintic", [[0.0, 0.0, 0.4], [0.2, 0.1, 0.3]], space="task")


def test_acceptance_does_not_depend_on_the_samples():
    W = [[0.25, 0.05, 0.05], [-0.25, 0.05, 0.05]]  # low, past the base: outside the range
    outcomes = set()
    for samples in (2, 7, 200, 2001):
        with pytest.raises(webviz.LimitError) as err:
            webviz.plan("quintic", W, space="task", samples=samples)
        outcomes.add(str(err.value))
    assert len(outcomes) == 1, outcomes


def test_the_ground_is_checked_in_joint_space():
    q0 = np.array([0.719, -0.928, 0.886, -2.788, 1.621])  # every frame above the floor
    q1 = np.array([0.08, 2.845, -2.534, 1.966, -2.723])  # at both ends
    arm = webviz.load_arm()
    assert (dh_heights(arm, np.array([q0, q1])) > 0.02).all()
    with pytest.raises(webviz.LimitError, match="tool goes below the ground from t = "):
        webviz.plan("quintic", [q0, q1])
    traj = webviz.plan("quintic", [q0, q1], on_violation="report")
    lows = {v.axis: v for v in traj.verdict.violations if v.quantity == "ground"}
    t = np.linspace(0, traj.duration, 20001)
    z = dh_heights(arm, traj.at(t, (0,))[0])
    for k, (name, _) in enumerate(arm.family.moving_frames):  # exactly the frames that go below
        assert (name in lows) == bool((z[:, k] < 0).any()), name
        if name in lows:
            v = lows[name]
            assert v.value <= z[:, k].min() + 1e-12  # the lowest point, not a sample of it
            assert v.value == pytest.approx(z[:, k].min(), rel=1e-4)
            inside = t[z[:, k] < 0]
            assert v.t0 <= inside[0] and inside[-1] <= v.t1


def test_describe_names_quantity_axis_span_value_and_limit():
    v = Violation("vel", "base_yaw", 0, 0.5, 0.9, 0.75, 50.2, 6.283185307179586, "rad/s")
    assert v.describe() == (
        "base_yaw velocity 50.2 rad/s exceeds its limit 6.283 rad/s "
        "(799.0 %) from t = 0.5 to 0.9 s, peak at t = 0.75 s"
    )
    g = Violation("ground", "link4", 1, 1.0, 1.5, 1.2, -0.032, 0.0, "m")
    assert g.describe() == (
        "link4 goes below the ground from t = 1 to 1.5 s (lowest z = -0.032 m at t = 1.2 s)"
    )
    p = Violation("position", "elbow", 2, 0.1, 0.3, 0.2, 2.5, 2.356, "rad")
    assert (
        "elbow position 2.5 rad is above its upper limit 2.356 rad from t = 0.1 to 0.3 s"
        in p.describe()
    )
    i = Violation("acc", "shoulder", 1, 0.4, 0.4, 0.4, float("inf"), 5.0, "rad/s²")
    assert i.describe() == "shoulder acceleration is impulsive at t = 0.4 s (its limit is 5 rad/s²)"


def test_limit_error_names_the_first_and_counts_them_and_carries_the_trajectory():
    with pytest.raises(webviz.LimitError) as err:
        webviz.plan("quintic", [QA, QB], duration=0.2)
    e = err.value
    assert isinstance(e, webviz.InfeasibleError) and len(e.violations) > 1
    assert str(e).startswith(e.violations[0].describe())
    assert f"({len(e.violations)} violations in all; on_violation='report'" in str(e)
    assert e.trajectory.verdict.violations == e.violations
    assert webviz.metrics(e.trajectory).violations == e.violations


# ----------------------------------------------------------------------------- robot limits


def test_robot_acceleration_and_jerk_limits_apply_when_given():
    lim = webviz.Limits(acc=3.0, jerk=20.0)
    traj = webviz.plan("quintic", [QA, QB], joint_limits=lim)
    m = webviz.metrics(traj)
    assert m.joint_percent["acc"].max() <= 100 + 1e-6 and m.joint_percent["jerk"].max() <= 100
    # trapezoid's jerk is impulsive: against a robot jerk limit that is a violation
    with pytest.raises(webviz.LimitError, match="jerk is impulsive at t = 0 s"):
        webviz.plan("trapezoid", [QA, QB], joint_limits=lim)
    # task space: linear's tool velocity jumps at the ends, so do the joints'
    W = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25]]
    with pytest.raises(webviz.LimitError, match="acceleration is impulsive at t = 0 s"):
        webviz.plan("linear", W, space="task", joint_limits=webviz.Limits(acc=50.0))
    task = webviz.plan("quintic", W, space="task", joint_limits=lim)
    peaks = task.verdict.joint_peaks
    assert peaks["acc"][0].max() <= 3.0 * (1 + 1e-9) and peaks["jerk"][0].max() <= 20 * (1 + 1e-9)
    assert max(
        peaks["acc"][0].max() / 3.0,
        (peaks["jerk"][0].max() / 20.0),
        peaks["vel"][0].max() / (2 * np.pi),
    ) == pytest.approx(1.0, abs=2e-4)


def test_task_space_duration_none_is_the_slowest_limit_exactly():
    """Along a fixed path, time-scaling by k divides joint speed by k: the result sits on the
    joints' limit (to 1e-4: the peak is located that finely) when they bind, never above."""
    W = [[0.2, 0.05, 0.25], [-0.05, 0.2, 0.25], [-0.2, -0.02, 0.3]]
    for method in webviz.METHODS:
        traj = webviz.plan(method, W, space="task")
        free = webviz.plan(method, W, space="task", joint_limits=webviz.Limits(vel=1e3))
        peak = traj.verdict.joint_peaks["vel"][0].max()
        assert peak <= 2 * np.pi * (1 + 1e-9), method
        if free.verdict.joint_peaks["vel"][0].max() > 2 * np.pi:  # the joints bind
            assert peak == pytest.approx(2 * np.pi, rel=2e-4), method
            assert traj.duration > free.duration
        else:
            assert traj.duration == free.duration


# ----------------------------------------------------------------------------- at scale


def _random_plan(rng, space, method):
    arm = webviz.load_arm()
    K = int(rng.integers(2, 5))
    qs = rng.uniform(arm.limits[:, 0] * 0.8, arm.limits[:, 1] * 0.8, (K, arm.dof))
    W = webviz.fk(arm, qs)[:, :3, 3] if space == "task" else qs
    duration = None if rng.random() < 0.6 else float(rng.uniform(0.3, 3.0))
    samples = int(rng.integers(2, 100))
    return W, dict(space=space, samples=samples, duration=duration, on_violation="report")


@pytest.mark.parametrize("space, count", [("task", 2100), ("joint", 2100)])
def test_zero_silent_excess_against_a_dense_evaluation(space, count):
    """Seeded random plans (task space: straight lines between random tool positions; joint
    space: pass-through and stop laws through random configurations); each one checked at
    20x its samples (at least 1000 times) by the independent oracle."""
    rng = np.random.default_rng(2024 if space == "task" else 4202)
    tally = {"clean": 0, "reported": 0, "refused": 0}
    methods = webviz.METHODS
    for case in range(count):
        method = methods[case % len(methods)]
        W, kw = _random_plan(rng, space, method)
        try:
            traj = webviz.plan(method, W, **kw)
        except webviz.WebvizError:
            tally["refused"] += 1  # unreachable or a singular path: said, not silent
            continue
        dense = webviz.plan(method, W, **{**kw, "samples": max(1000, 20 * kw["samples"])})
        silent = silent_excesses(traj, dense)
        assert not silent, (case, method, kw, W.tolist(), silent[:3])
        tally["reported" if traj.verdict.violations else "clean"] += 1
    # the sweep exercises all three outcomes in numbers
    assert tally["clean"] >= count // 10 and tally["reported"] >= count // 10, tally


def test_the_verdict_does_not_depend_on_the_samples():
    rng = np.random.default_rng(77)
    for case in range(120):
        space = ("joint", "task")[case % 2]
        method = webviz.METHODS[case % len(webviz.METHODS)]
        W, kw = _random_plan(rng, space, method)
        seen = []
        for samples in (2, 20001):
            try:
                traj = webviz.plan(method, W, **{**kw, "samples": samples})
                seen.append((traj.duration, [v.describe() for v in traj.verdict.violations]))
            except webviz.WebvizError as exc:
                seen.append(str(exc))
        assert seen[0] == seen[1], (case, method, space)


def test_no_sample_to_sample_jump_beyond_the_speed_limit():
    rng = np.random.default_rng(5)
    checked = 0
    for case in range(300):
        method = webviz.METHODS[case % len(webviz.METHODS)]
        W, kw = _random_plan(rng, "task", method)
        try:
            traj = webviz.plan(
                method, W, **{**kw, "on_violation": "raise", "duration": None, "samples": 500}
            )
        except webviz.WebvizError:
            continue
        step = np.abs(np.diff(traj.q, axis=0)) / np.diff(traj.t)[:, None]
        assert (step <= 2 * np.pi * (1 + 1e-9)).all(), case
        checked += 1
    assert checked >= 50


def test_joint_space_pass_through_laws_exactly_at_their_range_edge():
    """The exact check plays no tolerance game: a spline bulging 1e-7 rad past the elbow's
    limit between its waypoints is caught, one peaking 1e-7 rad inside is not. (A constant
    shift of every waypoint shifts the spline and keeps its timing.)"""
    hi = 2.356194490192345
    W = np.array([[0, 0, 0.4, 0, 0], [0, 0, 1.8, 0, 0], [0, 0, 1.7, 0, 0]])
    peak = webviz.plan("spline", W).law.extrema(0)[2][2]
    assert peak > W[:, 2].max() + 0.01  # it does bulge past its waypoints
    for gap, broken in ((1e-7, True), (-1e-7, False)):
        shifted = W + [0, 0, hi + gap - peak, 0, 0]
        assert shifted[:, 2].max() < hi
        traj = webviz.plan("spline", shifted, on_violation="report")
        over = [v for v in traj.verdict.violations if v.quantity == "position"]
        assert bool(over) == broken, gap
        if broken:
            assert over[0].value == pytest.approx(hi + gap, abs=1e-12)
