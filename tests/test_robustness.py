"""What a careful user found (issue 9, section 3): each one now a right answer or a clear error."""

import subprocess
import sys
import warnings

import numpy as np
import pytest

import webviz
from webviz.laws import LAWS, LawInput
from webviz.limits import Limits

QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])
QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])
T3 = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]


def _random_path(rng):
    K, D = int(rng.integers(2, 7)), int(rng.choice([3, 5]))
    W = rng.uniform(-1.5, 1.5, (K, D))
    lim = Limits(tuple(rng.uniform(0.3, 4, D)), tuple(rng.uniform(0.5, 20, D)), 1e9)
    return W, lim.resolve(D, {})


def test_optimal_is_never_slower_on_a_finer_grid():
    """Finer grids only remove discretisation: never more than 0.5 % slower than grid 1000
    (before the fix, 17 of 60 paths were > 1 % slower at 50,000, the worst 3.7x)."""
    rng = np.random.default_rng(3)
    for case in range(60):
        W, lim = _random_path(rng)
        base = LAWS["optimal"].build(LawInput(W, None, lim, "pass", {}, {"grid": 1000}))[0]
        for grid in (20_000, 50_000) if case < 20 else (20_000,):
            fine = LAWS["optimal"].build(LawInput(W, None, lim, "pass", {}, {"grid": grid}))[0]
            assert fine.duration <= base.duration * 1.005, (case, grid)


def test_optimal_grid_is_bounded_before_memory_runs_out():
    with pytest.raises(
        webviz.InvalidInputError,
        match=r"grid = 1000000 is too many \(at most "
        r"100,000\)",
    ):
        webviz.plan("optimal", T3, grid=10**6)


def test_scurve_over_a_long_time_ends_on_its_waypoints():
    W = np.array([[0, 0.5, 0, 0, 0], [1e-6, 1.5, 0, 0, 0]])
    traj = webviz.plan("scurve", W, duration=3600.0, samples=11)
    assert np.abs(traj.pos[-1] - W[1]).max() <= 1e-12 * np.abs(W).max()
    assert np.abs(traj.at(traj.waypoint_times, (0,))[0] - W).max() <= 1e-12
    rng = np.random.default_rng(9)  # tiny moves, long durations, several axes
    for _ in range(300):
        W = rng.uniform(-1, 1, (int(rng.integers(2, 5)), 5)) * 10.0 ** rng.uniform(-7, 0)
        W[:, 0] += np.arange(len(W)) * 1e-3  # no zero-length segment
        fastest = webviz.plan("scurve", W, samples=2).duration
        T = fastest * 10.0 ** rng.uniform(0, 5)
        traj = webviz.plan("scurve", W, duration=T, samples=2, on_violation="report")
        reached = traj.at(traj.waypoint_times, (0,))[0]
        assert np.abs(reached - W).max() <= 1e-12 * max(np.abs(W).max(), 1.0), T / fastest


EXTREMES = (1e-300, 1e-12, 1e-6, 1.0, 1e6, 1e9, 1e12, 1e300)


@pytest.mark.parametrize("field", ["duration", "vel", "acc", "jerk", "all"])
def test_extremes_give_a_named_error_or_a_finite_answer(field):
    """Durations and limits from 1e-300 to 1e300, every method, both spaces: an
    InvalidInputError or InfeasibleError (naming the supported range), or finite output;
    never NaN, a RuntimeWarning, OverflowError or MemoryError."""
    outcomes = set()
    for method in webviz.METHODS:
        for space, W in (("joint", [QA, QB]), ("task", T3)):
            for v in EXTREMES:
                if field == "duration":
                    kw = {"duration": v}
                elif field == "all":
                    kw = {"limits": webviz.Limits(v, v, v)}
                else:
                    kw = {"limits": webviz.Limits(**{field: v})}
                with warnings.catch_warnings():
                    warnings.simplefilter("error")
                    try:
                        traj = webviz.plan(
                            method, W, space=space, samples=30, on_violation="report", **kw
                        )
                    except (webviz.InvalidInputError, webviz.InfeasibleError) as exc:
                        text = str(exc)
                        if "supported range" in text:
                            outcomes.add("range")
                        continue
                for a in (
                    traj.t,
                    traj.pos,
                    traj.vel,
                    traj.acc,
                    traj.jerk,
                    traj.q,
                    traj.q_vel,
                    traj.q_acc,
                    traj.q_jerk,
                ):
                    assert np.isfinite(a).all(), (method, space, field, v)
                assert 1e-6 <= traj.duration <= 1e6
                outcomes.add("finite")
    assert outcomes == {"range", "finite"}


@pytest.mark.parametrize(
    "args, message",
    [
        (["--duration", "1e300"], r"duration = 1e\+300 s is outside the supported range"),
        (["--duration", "1e-300"], "is outside the supported range"),
        (["--vmax", "1e-300"], r"vmax\[0\] = 1e-300 is outside the supported range"),
        (["--jmax", "1e300"], "is outside the supported range"),
        (["--samples", "1000000000"], "samples = 1000000000 is too many"),
        (["--method", "optimal", "--grid", "10000000"], "grid = 10000000 is too many"),
    ],
)
def test_extremes_on_the_command_line(tmp_path, args, message):
    import re

    (tmp_path / "w.yml").write_text("joints: [[0.1, 0.2, 0.3, 0.1, 0], [0.9, 0.5, 0.9, 0.4, 0]]\n")
    argv = ["plan", "--method", "quintic", "--waypoints", "w.yml", "--out", "t.csv", *args]
    if "--method" in args:
        argv = ["plan", "--waypoints", "w.yml", "--out", "t.csv", *args]
    out = subprocess.run(
        [sys.executable, "-W", "error", "-m", "webviz", *argv],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and re.search(message, out.stderr)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.yml"]


def test_near_duplicate_waypoints_are_refused_with_a_message():
    for W in ([[0.15, 0.15, 0.35], [0.15 + 1e-12, 0.15, 0.35], [0.16, 0.05, 0.25]],):
        for method in ("spline", "quintic", "optimal"):
            with pytest.raises(
                webviz.InvalidInputError,
                match=r"waypoints\[1\] is 1e-12 m from "
                r"waypoints\[0\], closer than 1e-09 m: merge or remove",
            ):
                webviz.plan(method, W, space="task")


def test_numbers_follow_one_rule():
    for name, value in (
        ("duration", "2"),
        ("samples", "200"),
        ("duration", True),
        ("samples", False),
        ("roll", "0.1"),
        ("pitch", np.array([0.1, 0.2])),
    ):
        with pytest.raises(webviz.InvalidInputError, match=f"{name} = .* must be a "):
            webviz.plan("quintic", T3, **{name: value})
    assert webviz.plan("quintic", T3, samples=200.0).samples == 200  # integral floats are fine
    with pytest.raises(
        webviz.InvalidInputError,
        match=r"w.yml: waypoint 2 value 3 is True, "
        "not a number",
    ):
        webviz.files.parse_waypoints("points: [[0.1, 0.1, 0.3], [0.2, 0.1, true]]", "w.yml")


def test_options_a_method_does_not_use_are_refused_and_never_stored():
    with pytest.raises(webviz.InvalidInputError, match="bc is not an option of quintic"):
        webviz.plan("quintic", [QA, QB], bc="natural")
    with pytest.raises(
        webviz.InvalidInputError, match="bc = 'periodic' must be 'clamped' or 'natural'"
    ):
        webviz.plan("spline", [QA, QB], bc="periodic")
    quintic = webviz.files.sidecar(webviz.plan("quintic", [QA, QB]))
    assert set(quintic["options"]) == set() and "grid" not in quintic["plan_arguments"]
    optimal = webviz.files.sidecar(webviz.plan("optimal", [QA, QB], grid=300))
    assert optimal["options"] == {"grid": 300, "knots": "chord"}


def test_raw_exceptions_became_named_errors():
    arm = webviz.load_arm()
    T = webviz.fk(arm, np.zeros(5))
    with pytest.raises(
        webviz.InfeasibleError,
        match="the Jacobian is singular at this configuration .* use damping > 0",
    ):
        webviz.resolved_rate(arm, np.zeros(5), [0.1, 0, 0], damping=0)
    with pytest.raises(webviz.InvalidInputError, match="restarts = 'x' must be a whole number"):
        webviz.ik_numeric(arm, T, restarts="x")
    with pytest.raises(webviz.InvalidInputError, match="arm must be a webviz.Arm"):
        webviz.plan("quintic", T3, arm="arm5")
    with pytest.raises(webviz.InvalidInputError, match="path must be a URDF file path"):
        webviz.load_arm(3)


def test_linear_offers_no_stop_it_cannot_keep():
    assert LAWS["linear"].vias == ("pass",)
    with pytest.raises(webviz.InvalidInputError, match="via = 'stop' is not offered by linear"):
        webviz.plan("linear", [QA, QB, QA + 0.1], via="stop")


def test_limiting_names_only_constraints_in_use():
    rng = np.random.default_rng(12)
    for _ in range(40):
        W, lim = _random_path(rng)
        pp, _, info = LAWS["optimal"].build(LawInput(W, None, lim, "pass", {}, {}))
        for t0, t1, quantity, axis in info["active"]:
            nu, limit = (1, lim.vel) if quantity == "vel" else (2, lim.acc)
            inside = pp.x[(pp.x >= t0) & (pp.x <= t1)]
            t = np.concatenate([np.linspace(t0, t1, 101), inside, np.nextafter(inside, -1)])
            assert (np.abs(pp(t, nu)[:, axis]) / limit[axis]).max() >= 0.99 - 1e-9
    traj = webviz.plan("optimal", T3, space="task")
    assert traj.limiting and all(a in traj.axis_names for *_, a in traj.limiting)


def test_a_still_joint_is_never_impulsive():
    """The app's default waypoints in joint space: wrist_roll does not move (the IK's rounding
    used to make it move by 1e-16 rad, and then read as impulsive with +-100 rad/s^3 jerk)."""
    start = [(0.15, 0.15, 0.35), (0.16, -0.05, 0.25), (0.16, 0.05, 0.25)]
    for method in ("scurve", "trapezoid", "quintic"):
        traj = webviz.plan(method, start, samples=400)
        m = webviz.metrics(traj)
        roll = traj.joint_names.index("wrist_roll")
        assert not any(m.impulsive[q][roll] for q in ("vel", "acc", "jerk")), method
        assert all(m.percent[q][roll] == 0.0 for q in ("vel", "acc", "jerk")), method
        assert np.all(traj.jerk[:, roll] == 0.0) and np.all(traj.vel[:, roll] == 0.0)
        assert not m.violations
