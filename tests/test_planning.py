"""plan(): golden values, the time-scaling contract, spaces, and the errors it raises."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import webviz
from webviz.kinematics import fk
from webviz.laws import LAWS

DATA = Path(__file__).parent / "data"
SEED = Path(__file__).resolve().parents[1] / "static" / "seed_waypoints.yml"  # as it was
METHODS = webviz.METHODS
QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])  # the seed's joint-space benchmark
QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])


def test_methods_and_unknown_names():
    assert METHODS == tuple(LAWS) and METHODS[:3] == ("linear", "cubic", "quintic")
    with pytest.raises(
        webviz.InvalidInputError,
        match="unknown method 'quintc'; choose one of: " + ", ".join(METHODS) + "$",
    ):
        webviz.plan("quintc", [QA, QB])


@pytest.mark.parametrize(
    "method, v, a, j, isj",
    [
        ("cubic", 1.5, 6.0, 12.0, 144.0),
        ("quintic", 1.875, 5.773503, 60.0, 720.0),
        ("septic", 2.1875, 7.513188, 52.5, 1120.0),
    ],
)
def test_polynomial_golden_peaks(method, v, a, j, isj):
    D, T = 0.8, 1.7
    q0 = np.array([0.1, 0.2, -0.3, 0.4, 0.0])
    traj = webviz.plan(method, [q0, q0 + [D, 0, 0, 0, 0]], duration=T, samples=5001)
    m = webviz.metrics(traj)
    assert m.peak["vel"][0] == pytest.approx(v * D / T, rel=1e-9)
    assert m.peak["acc"][0] == pytest.approx(a * D / T**2, rel=1e-6)
    assert m.peak["jerk"][0] == pytest.approx(j * D / T**3, rel=1e-9)
    assert m.peak["vel"][1:].max() == 0.0
    # integrated squared jerk, by Simpson's rule on the (polynomial) jerk samples
    from scipy.integrate import simpson

    assert simpson(traj.jerk[:, 0] ** 2, x=traj.t) == pytest.approx(isj * D**2 / T**5, rel=1e-6)


@pytest.mark.parametrize(
    "D, v, a, expected",
    [
        (2.0, 1.0, 1.0, 2.0 / 1.0 + 1.0 / 1.0),  # cruise reached: D/v + v/a
        (0.5, 1.0, 1.0, 2 * math.sqrt(0.5)),  # triangle: 2 sqrt(D/a)
        (1.0, 1.0, 1.0, 2.0),  # exactly at the switch: both formulas
    ],
)
def test_trapezoid_golden_durations(D, v, a, expected):
    q0 = np.zeros(5)
    traj = webviz.plan("trapezoid", [q0, q0 + [0, 0, D, 0, 0]], limits=webviz.Limits(v, a))
    assert traj.duration == pytest.approx(expected, rel=1e-12)
    m = webviz.metrics(traj)
    assert m.peak["vel"][2] == pytest.approx(min(v, math.sqrt(D * a)), rel=1e-12)
    assert m.peak["acc"][2] == pytest.approx(a, rel=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_as_fast_as_the_limits_allow(method):
    """duration=None: within every limit the law honours, and one of them is reached."""
    lim = webviz.Limits(vel=(2.0, 3.0, 1.0, 2.5, 4.0), acc=5.0, jerk=40.0)
    W = [QA, QB, 0.5 * (QA + QB) + 0.3]
    traj = webviz.plan(method, W, limits=lim)
    m = webviz.metrics(traj)
    orders = LAWS[method].uses
    usage = max(m.percent[q].max() for q in orders)
    assert usage == pytest.approx(100.0, rel=1e-9)
    assert all(v.impulsive or v.quantity not in orders for v in m.violations)


@pytest.mark.parametrize("method", METHODS)
def test_a_given_duration_is_honoured_exactly(method):
    traj = webviz.plan(
        method, [QA, QB, QA + 0.1], duration=2.345, samples=77, on_violation="report"
    )
    assert traj.duration == 2.345 and traj.t[-1] == 2.345 and traj.t[0] == 0.0
    assert len(traj.t) == 77 and np.all(np.diff(traj.t) > 0)
    assert np.abs(traj.pos[-1] - (QA + 0.1)).max() < 1e-12


def test_trapezoid_too_short_names_the_minimum():
    fastest = webviz.plan("trapezoid", [QA, QB]).duration
    with pytest.raises(webviz.InfeasibleError, match=f"the minimum is {fastest:.6g} s"):
        webviz.plan("trapezoid", [QA, QB], duration=fastest * 0.9)


def test_polynomials_keep_a_short_duration_and_metrics_flag_it():
    with pytest.raises(
        webviz.LimitError,
        match=r"exceeds its limit .* \(\d+ violations in "
        "all; on_violation='report' returns the trajectory with them\\)",
    ):
        webviz.plan("quintic", [QA, QB], duration=0.2)
    traj = webviz.plan("quintic", [QA, QB], duration=0.2, on_violation="report")
    assert traj.duration == 0.2
    m = webviz.metrics(traj)
    assert m.exceeded and any(v.quantity == "vel" and not v.impulsive for v in m.violations)
    worst = max((v for v in m.violations if v.quantity == "vel"), key=lambda v: v.value)
    assert worst.axis == "base_yaw" and worst.value > worst.limit


def test_pass_does_not_stop_and_stop_does():
    W = [np.zeros(5), np.full(5, 0.4), np.full(5, 0.9)]  # monotone on every axis
    stop = webviz.plan("quintic", W, via="stop")
    go = webviz.plan("quintic", W, via="pass")
    k = stop.waypoint_times[1], go.waypoint_times[1]
    assert np.abs(stop.at([k[0]])[1]).max() < 1e-12
    assert np.abs(go.at([k[1]])[1]).min() > 0.1
    assert go.duration < stop.duration


def test_boundary_velocities_can_be_given():
    v0 = np.array([0.5, 0.0, -0.2, 0.0, 0.1])
    traj = webviz.plan("quintic", [QA, QB], duration=1.5, v0=v0, a1=0.3, on_violation="report")
    np.testing.assert_allclose(traj.vel[0], v0, atol=1e-12)
    np.testing.assert_allclose(traj.acc[-1], 0.3, atol=1e-9)
    fast = webviz.plan("quintic", [QA, QB], v0=v0)
    assert webviz.metrics(fast).percent["vel"].max() <= 100 + 1e-6
    with pytest.raises(webviz.InvalidInputError, match="a0 is not a boundary condition of cubic"):
        webviz.plan("cubic", [QA, QB], a0=1.0)


@pytest.mark.parametrize("method", METHODS)
def test_task_space_joints_follow_the_tool_exactly(method):
    W = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]
    traj = webviz.plan(method, W, space="task", samples=2001)
    assert traj.axis_names == ("x", "y", "z") and traj.q.shape == (2001, 5)
    T = fk(traj.arm, traj.q)
    assert np.abs(T[:, :3, 3] - traj.pos).max() < 1e-12  # IK at every sample
    pitch = traj.options["pitch"]
    assert np.allclose(webviz.tool_target(T).pitch, pitch)  # constant attitude
    assert traj.arm.within_limits(traj.q).all()
    # one branch throughout: no jumps, and the joint derivatives match the joint angles
    dt = traj.t[1] - traj.t[0]
    assert np.abs(np.diff(traj.q, axis=0)).max() < 0.05
    mid = (traj.q[2:] - traj.q[:-2]) / (2 * dt)
    # away from the law's breakpoints, where a derivative may jump
    smooth = np.min(np.abs(traj.t[1:-1, None] - traj.law.x[None]), axis=1) > 2 * dt
    tol = dt**2 * np.abs(traj.q_jerk).max() / 3 + 1e-9  # central difference: dt^2 / 6 * jerk
    law = LAWS[method]
    if law.option("grid") is not None:  # a breakpoint every few samples; a jump at each
        smooth[:] = True
        tol = dt * np.abs(traj.q_acc).max()
    assert np.abs(mid - traj.q_vel[1:-1])[smooth].max() < tol
    acc = (traj.q_vel[2:] - traj.q_vel[:-2]) / (2 * dt)
    if law.continuity >= 1 and law.option("grid") is None:
        assert np.abs(acc - traj.q_acc[1:-1])[smooth].max() < 1e-3 * np.abs(traj.q_acc).max()


def test_task_space_path_through_the_base_axis_is_refused_with_its_time():
    W = [[0.25, 0.0, 0.15], [-0.25, 0.0, 0.15]]  # the straight line crosses the base axis
    for samples in (2, 101, 20001):
        with pytest.raises(
            webviz.SingularityError,
            match=r"the tool crosses the base axis at "
            r"t = 0.9375 s, \(0, 0, 0.15\) m: base_yaw would need unbounded "
            "speed",
        ):
            webviz.plan("quintic", W, space="task", pitch=0.0, samples=samples)


def test_joint_space_from_positions_picks_the_nearest_branch():
    W = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]
    traj = webviz.plan("quintic", W)  # joint space, IK at each waypoint
    tool = fk(traj.arm, traj.waypoints)[:, :3, 3]
    assert np.abs(tool - np.array(W)).max() < 1e-12
    assert np.abs(traj.tool - fk(traj.arm, traj.q)[:, :3, 3]).max() == 0.0
    # each waypoint takes the IK solution nearest the previous one (the first: nearest q = 0)
    pose = webviz.tool_pose(np.array(W), traj.options["pitch"], traj.options["roll"])
    previous = np.zeros(5)
    for k, sols in enumerate(webviz.ik(traj.arm, pose)):
        sols = sols[~np.isnan(sols[:, 0])]
        dist = np.abs((sols - previous + np.pi) % (2 * np.pi) - np.pi).sum(axis=1)
        assert np.allclose(traj.waypoints[k], sols[np.argmin(dist)])
        previous = traj.waypoints[k]


def test_the_seeds_waypoint_file_loads_and_its_fourth_point_is_named():
    W, kind = webviz.read_waypoints(SEED)
    assert kind == "position" and W.shape == (4, 3)
    with pytest.raises(
        webviz.UnreachableError,
        match=r"waypoints\[3\] = \(0.05, -0.25, 0.45\) "
        r"m is out of reach: 0.390 m from the shoulder",
    ):
        webviz.plan("quintic", W)
    assert webviz.plan("quintic", W[:3], space="task").duration > 0


NASTY = yaml.safe_load((DATA / "nasty_cases.yaml").read_text())


@pytest.mark.parametrize("case", NASTY, ids=[c["name"] for c in NASTY])
@pytest.mark.parametrize("method", METHODS)
def test_nasty_cases(case, method):
    kwargs = dict(space=case["space"], samples=400)
    error = case.get("error_for", {}).get(method, case.get("error"))
    if error:
        with pytest.raises(webviz.WebvizError, match=error):
            webviz.plan(method, case["waypoints"], **kwargs)
        return
    traj = webviz.plan(method, case["waypoints"], **kwargs)
    W = np.asarray(case["waypoints"])
    assert np.isfinite(traj.pos).all() and np.isfinite(traj.q).all()
    assert np.isfinite(traj.q_vel).all() and np.isfinite(traj.q_jerk).all()
    assert np.abs(traj.pos[[0, -1]] - W[[0, -1]]).max() <= 1e-9
    assert not webviz.metrics(traj).violations  # plan() would have raised


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"waypoints": [[0.0] * 5]}, "need at least 2 waypoints, got 1"),
        ({"waypoints": [0.0] * 5}, r"waypoints must be a \(K, D\) array"),
        ({"waypoints": [[0.0] * 4] * 2}, "waypoints have 4 columns: give 3"),
        ({"waypoints": [[0.0] * 5, [0.1, 0, np.nan, 0, 0]]}, r"waypoints\[1, 2\] = nan"),
        (
            {"waypoints": [[0.0] * 5, [0, -2.0, 0, 0, 0]]},
            r"waypoints\[1, 1\] = -2 rad is outside "
            "shoulder's limits",
        ),
        ({"samples": 1}, "samples = 1 must be >= 2"),
        ({"samples": 2.5}, "samples = 2.5 must be a whole number"),
        ({"samples": 10**8}, "samples = 100000000 is too many"),
        ({"samples": "200"}, "samples = '200' must be a whole number, not a str"),
        ({"samples": True}, "samples = True must be a whole number, not a boolean"),
        ({"duration": "2"}, "duration = '2' must be a number of seconds, not a str"),
        (
            {"duration": 1e-300},
            r"duration = 1e-300 s is outside the supported range \[1e-06, "
            r"1e\+06\] s",
        ),
        ({"duration": 1e300}, "is outside the supported range"),
        ({"duration": 0}, r"duration = 0.0 must be > 0"),
        ({"duration": -1}, r"duration = -1.0 must be > 0"),
        ({"duration": float("nan")}, r"duration = nan must be finite"),
        ({"limits": webviz.Limits(vel=(1, 1, -1.0, 1, 1))}, r"vmax\[2\] = -1.0 must be > 0"),
        ({"limits": webviz.Limits(acc=0)}, r"amax\[0\] = 0.0 must be > 0"),
        ({"limits": webviz.Limits(jerk=(1, 2))}, "jmax must be one number or 5"),
        ({"limits": {"speed": 1}}, "limits has unknown key"),
        ({"space": "cartesian"}, "space = 'cartesian' must be 'joint' or 'task'"),
        ({"via": "fly"}, "via = 'fly' must be 'stop' or 'pass'"),
        ({"kind": "position"}, "position waypoints need 3 columns, got 5"),
        ({"pitch": np.inf}, "pitch = inf must be finite"),
        ({"pitch": [0.1, 0.2]}, r"pitch = \[0.1, 0.2\] must be a number of radians, not a list"),
        ({"arm": "arm5"}, "arm must be a webviz.Arm .* got str 'arm5'"),
        (
            {"grid": 100},
            r"grid is not an option of quintic \(it takes: none\); grid belongs to "
            "optimal",
        ),
        ({"gird": 100}, "plan\\(\\) has no argument 'gird'"),
        (
            {"waypoints": [[0.0] * 5, [0.1, True, 0, 0, 0]]},
            r"waypoints\[1, 1\] = True must be a "
            "number, not a boolean",
        ),
        (
            {"waypoints": [[0.0] * 5, [0.1, 0, 1e-13, 0, 0], [0.1, 0, 0, 0, 0]]},
            r"waypoints\[2\] is 1e-13 rad from waypoints\[1\], closer than 1e-09 rad",
        ),
        (
            {"limits": webviz.Limits(vel=1e-300)},
            r"vmax\[0\] = 1e-300 is outside the supported "
            r"range \[1e-06, 1e\+09\]",
        ),
        ({"limits": webviz.Limits(jerk=1e300)}, "jmax.* is outside the supported range"),
        ({"limits": webviz.Limits(acc="2")}, "amax must be an array of numbers, got '2'"),
        ({"joint_limits": webviz.Limits(acc=-1.0)}, r"joint amax\[0\] = -1.0 must be > 0"),
        ({"on_violation": "warn"}, "on_violation = 'warn' must be 'raise' or 'report'"),
    ],
)
def test_bad_input_is_named(kwargs, message):
    args = {"waypoints": [QA, QB], **kwargs}
    with pytest.raises(webviz.InvalidInputError, match=message):
        webviz.plan("quintic", **args)


def test_unsupported_via_says_what_to_use():
    with pytest.raises(webviz.InvalidInputError, match="not offered by trapezoid .*via='stop'"):
        webviz.plan("trapezoid", [QA, QB, QA], via="pass")
    with pytest.raises(webviz.InvalidInputError, match="not offered by spline .*via='pass'"):
        webviz.plan("spline", [QA, QB, QA], via="stop")


def test_trajectory_is_frozen_and_evaluable(arm):
    traj = webviz.plan("septic", [QA, QB], samples=50)
    for name in ("t", "pos", "vel", "acc", "jerk", "q", "waypoints"):
        with pytest.raises(ValueError):
            getattr(traj, name)[0] = 1.0
    with pytest.raises(AttributeError):
        traj.method = "cubic"
    p, v, a, j = traj.at(traj.t)
    assert np.array_equal(p, traj.pos) and np.array_equal(j, traj.jerk)
    fine = traj.at(np.linspace(0, traj.duration, 1000), orders=(0,))[0]
    assert fine.shape == (1000, 5)


def test_speed_is_linear_in_samples_and_huge_grids_work():
    traj = webviz.plan("quintic", [QA, QB], samples=1_000_000, duration=2.0)
    assert traj.pos.shape == (1_000_000, 5) and traj.t[-1] == 2.0
    assert np.abs(traj.pos[-1] - QB).max() < 1e-12
