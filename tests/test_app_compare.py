"""The Compare view, headless: the overlaid profiles (webviz.ui.profiles) against the laws,
the tool speed against finite differences of FK, the dropdown, the scene's labels, and a
newer edit superseding a compare under way."""

import time
from pathlib import Path

import numpy as np
import pytest

import webviz
from webviz.kinematics import fk
from webviz.ui import model, profiles

viser = pytest.importorskip("viser")

DATA = Path(__file__).parent / "data"
METHODS = ("quintic", "trapezoid", "optimal")


def rows_for(arm, space="joint", methods=METHODS):
    q0 = model.start_pose(arm)
    lim = model.default_limits(arm, space)
    settings = model.Settings(space=space, vel=lim["vel"], acc=lim["acc"], jerk=lim["jerk"])
    rows = model.compare(arm, model.default_waypoints(arm, q0), settings, methods, q_start=q0)
    assert all(r.outcome is not None for r in rows), [r.error for r in rows]
    return rows


def tool_at(traj, t):
    """The tool centre point at times t, from the law's positions (task) or FK (joint)."""
    (pos,) = traj.at(t, orders=(0,))
    return pos if traj.space == "task" else fk(traj.arm, pos)[:, :3, 3]


@pytest.fixture(scope="module")
def joint_rows(arm):
    return rows_for(arm, "joint")


@pytest.fixture(scope="module")
def task_rows(arm):
    return rows_for(arm, "task")


def test_the_grid_spans_the_longest_motion_and_holds_every_end(joint_rows):
    ends = [r.outcome.traj.duration for r in joint_rows]
    assert len(set(ends)) == 3  # the methods last different times
    t = profiles.grid(ends)
    assert len(t) <= profiles.POINTS and t[0] == 0.0 and t[-1] == max(ends)
    assert np.all(np.diff(t) > 0) and all(e in t for e in ends)


@pytest.mark.parametrize("space", ["joint", "task"])
def test_axis_profiles_are_the_laws_values_and_nan_after_each_end(arm, space, request):
    rows = request.getfixturevalue(f"{space}_rows")
    names = rows[0].outcome.traj.axis_names
    assert profiles.choices(rows[0].outcome.traj) == names + ("tool speed",)
    for axis, name in enumerate(names):
        p = profiles.profiles(rows, name)
        assert p.choice == name and p.methods == METHODS
        assert p.colors == model.COMPARE_COLORS[:3]
        assert p.units == (
            {"vel": "deg/s", "acc": "deg/s²"} if space == "joint" else {"vel": "m/s", "acc": "m/s²"}
        )
        k = 180 / np.pi if space == "joint" else 1.0
        for i, row in enumerate(rows):
            traj = row.outcome.traj
            inside = p.t <= traj.duration
            vel, acc = traj.at(p.t[inside], orders=(1, 2))
            np.testing.assert_allclose(p.values["vel"][i][inside], vel[:, axis] * k, rtol=1e-12)
            np.testing.assert_allclose(p.values["acc"][i][inside], acc[:, axis] * k, rtol=1e-12)
            assert np.isnan(p.values["vel"][i][~inside]).all()
            assert np.isnan(p.values["acc"][i][~inside]).all()
            assert inside.sum() < len(p.t) or traj.duration == p.t[-1]
            assert p.data("vel")[0] is p.t and len(p.data("vel")) == 1 + len(rows)


@pytest.mark.parametrize("space", ["joint", "task"])
def test_tool_speed_is_exact_against_finite_differences_of_fk(space, request):
    rows = request.getfixturevalue(f"{space}_rows")
    p = profiles.profiles(rows, "tool speed")
    assert p.units == {"vel": "m/s", "acc": "m/s²"}
    h = 1e-5
    for i, row in enumerate(rows):
        traj = row.outcome.traj
        t = p.t[(p.t > 2 * h) & (p.t < traj.duration - 2 * h)]
        sel = np.isin(p.t, t)

        def speed(s, traj=traj):
            return np.linalg.norm((tool_at(traj, s + h) - tool_at(traj, s - h)) / (2 * h), axis=1)

        fd_speed = speed(t)
        fd_rate = (speed(t + h) - speed(t - h)) / (2 * h)
        got_speed, got_rate = p.values["vel"][i][sel], p.values["acc"][i][sel]
        # away from the law's knots (where trapezoid's and optimal's acceleration jumps, a
        # difference straddling one is off by h times the jump)
        knots = np.asarray(traj.law.x)
        clear = np.abs(t[:, None] - knots[None]).min(axis=1) > 4 * h
        assert clear.sum() > 0.9 * len(t)
        scale = max(1.0, fd_speed.max())
        np.testing.assert_allclose(got_speed[clear], fd_speed[clear], atol=1e-7 * scale)
        # the rate, where the tool moves too (at rest it is 0 by definition)
        ok = clear & (fd_speed > 1e-2 * fd_speed.max())
        assert ok.sum() > 0.5 * len(t)
        np.testing.assert_allclose(
            got_rate[ok], fd_rate[ok], atol=1e-4 * max(1.0, np.abs(fd_rate).max())
        )


def test_a_prismatic_axis_is_in_mm():
    arm = webviz.load_arm(DATA / "scara4_prismatic.urdf")
    rows = rows_for(arm, "joint", ("quintic", "scurve"))
    traj = rows[0].outcome.traj
    quill = traj.axis_names[2]
    p = profiles.profiles(rows, quill)
    assert p.units == {"vel": "mm/s", "acc": "mm/s²"}
    inside = p.t <= traj.duration
    vel, _ = traj.at(p.t[inside], orders=(1, 2))
    np.testing.assert_allclose(p.values["vel"][0][inside], 1000 * vel[:, 2], rtol=1e-12)
    assert profiles.profiles(rows, traj.axis_names[0]).units["vel"] == "deg/s"


def test_an_unknown_choice_falls_back_to_the_tool_speed_and_failed_rows_are_skipped(joint_rows):
    rows = [joint_rows[0], model.CompareRow("linear", None, "nope"), joint_rows[2]]
    p = profiles.profiles(rows, "x")  # a task axis, for joint-space plans
    assert p.choice == "tool speed" and p.methods == ("quintic", "optimal")
    assert p.colors == (model.COMPARE_COLORS[0], model.COMPARE_COLORS[2])  # by row index
    assert profiles.profiles([model.CompareRow("linear", None, "nope")], "x") is None
    assert profiles.profiles([], "x") is None


def test_the_y_axis_is_wide_enough_for_a_minus_sign():
    assert profiles.axis_size([np.array([-5000.0, 4000.0, np.nan])]) >= 60
    assert profiles.axis_size([np.array([-12345.0, 0.0])]) > profiles.axis_size(
        [np.array([-5.0, 0.0])]
    )
    assert profiles.axis_size([np.array([np.nan])]) == 50


def test_the_compare_colours_are_distinct_and_not_the_plans_own(arm):
    colours = model.COMPARE_COLORS
    assert len(set(colours)) == len(colours) >= len(webviz.METHODS)
    for c in colours:  # none orange, red or yellow (the plan's path, its breaches, "now")
        r, g, b = (int(c[k : k + 2], 16) for k in (1, 3, 5))
        assert not (r > 180 and g < 200 and b < 100), c


def test_compare_stops_between_methods_and_reports_progress(arm, monkeypatch):
    calls, seen = [], []
    real = model.compute
    monkeypatch.setattr(
        model, "compute", lambda *a, **k: calls.append(a[2].method) or real(*a, **k)
    )
    q0 = model.start_pose(arm)
    W = model.default_waypoints(arm, q0)
    s = model.Settings()
    rows = model.compare(
        arm, W, s, webviz.METHODS, q_start=q0, progress=lambda k, n: seen.append((k, n))
    )
    assert [r.method for r in rows] == list(webviz.METHODS)
    assert seen == [(k, 9) for k in range(1, 10)]
    calls.clear()
    seen.clear()
    out = model.compare(
        arm,
        W,
        s,
        webviz.METHODS,
        q_start=q0,
        stop=lambda: len(calls) >= 2,
        progress=lambda k, n: seen.append((k, n)),
    )
    assert out is None and calls == list(webviz.METHODS[:2]) and seen == [(1, 9), (2, 9)]
    known = real(arm, W, s, q_start=q0)
    calls.clear()
    seen.clear()
    rows = model.compare(
        arm,
        W,
        s,
        ["linear", "quintic"],
        q_start=q0,
        known=known,
        stop=lambda: False,
        progress=lambda k, n: seen.append((k, n)),
    )
    assert rows[1].outcome is known and calls == ["linear"] and seen == [(1, 2)]


# -- the session ------------------------------------------------------------------------


def settle(session):
    assert session.wait_idle(60)


def tick(session, methods, on=True):
    for m in methods:
        session.compare.boxes[m].value = on
    settle(session)


def test_the_overlay_charts_hold_one_series_per_method_in_its_rows_colour(session):
    c = session.compare
    assert not c.profile.visible and not any(h.visible for h in c.charts.values())
    tick(session, METHODS)
    rows = session.state.compared
    assert [r.method for r in rows] == list(METHODS)
    assert c.profile.visible and c.profile.value == "tool speed"
    assert tuple(c.profile.options) == rows[0].outcome.traj.axis_names + ("tool speed",)
    expected = profiles.profiles(rows, "tool speed")
    for q, chart in c.charts.items():
        assert chart.visible
        assert [s["label"] for s in chart.series] == ["t (s)", *METHODS]
        assert [s["stroke"] for s in chart.series[1:]] == list(model.COMPARE_COLORS[:3])
        assert chart.axes[0]["label"] == "t (s)" and chart.axes[1]["label"] == expected.units[q]
        assert chart.axes[1]["size"] >= 50 and chart.legend == {"live": False}
        data = chart.data
        assert len(data) == 4 and len(data[0]) <= profiles.POINTS
        for i, row in enumerate(rows):
            after = data[0] > row.outcome.traj.duration
            assert np.isnan(data[1 + i][after]).all() and np.isfinite(data[1 + i][~after]).all()
            np.testing.assert_array_equal(data[1 + i], expected.values[q][i])
    # the table's swatches are the same colours
    html = c.table.content
    for i in range(3):
        assert f'color:{model.COMPARE_COLORS[i]}">■' in html
    # the scene: each path with a label naming its method; unticking removes both
    labels = session.scene.compare_labels
    assert set(labels) == set(METHODS) == set(session.scene.compare_paths)
    assert [labels[m].text for m in METHODS] == list(METHODS)
    heights = [labels[m].position[2] for m in METHODS]
    assert len(set(np.round(heights, 6))) == 3  # stacked, not on top of each other
    tick(session, ["trapezoid"], on=False)
    assert set(session.scene.compare_labels) == {"quintic", "optimal"}
    assert [s["label"] for s in c.charts["vel"].series] == ["t (s)", "quintic", "optimal"]
    tick(session, ["quintic", "optimal"], on=False)
    assert session.scene.compare_labels == {} and session.scene.compare_paths == {}
    assert not c.profile.visible and not c.charts["acc"].visible
    assert "In the scene: **orange**" in c.colours.content and "yellow dot" in c.colours.content


def test_choosing_a_profile_redraws_from_the_stored_rows_without_replanning(session):
    tick(session, METHODS)
    c, rows = session.compare, session.state.compared
    requested, outcome = session.planner.requested, session.state.outcome
    c.profile.value = "shoulder"
    assert session.planner.requested == requested and session.state.compared is rows
    assert session.state.outcome is outcome
    assert c.charts["vel"].title == "velocity: shoulder"
    assert c.charts["vel"].axes[1]["label"] == "deg/s"
    assert c.charts["acc"].axes[1]["label"] == "deg/s²"
    for i, row in enumerate(rows):
        traj = row.outcome.traj
        t = c.charts["acc"].data[0]
        inside = t <= traj.duration
        (acc,) = traj.at(t[inside], orders=(2,))
        np.testing.assert_allclose(c.charts["acc"].data[1 + i][inside], np.degrees(acc[:, 1]))
    # another space: the choices follow (x, y, z), an axis the plans lack falls back
    session.trajectory.space.value = "task"
    settle(session)
    assert tuple(c.profile.options) == ("x", "y", "z", "tool speed")
    assert c.profile.value == "tool speed" and c.charts["vel"].axes[1]["label"] == "m/s"
    requested = session.planner.requested
    c.profile.value = "z"
    assert c.charts["vel"].title == "velocity: z" and session.planner.requested == requested


def test_a_newer_edit_supersedes_a_compare_under_way(session, monkeypatch):
    """Every method slowed to 0.15 s: an edit during a compare of all nine stops it between
    methods, and the table says "computing k of n…" meanwhile."""
    tick(session, webviz.METHODS)
    real, calls = model.compute, []

    def slow(*args, **kwargs):
        calls.append((args[2].method, args[2].samples))
        time.sleep(0.15)
        return real(*args, **kwargs)

    monkeypatch.setattr(model, "compute", slow)
    seen = []
    session.trajectory.samples.value = 410  # edit A
    deadline = time.monotonic() + 20
    while len([c for c in calls if c[1] == 410]) < 5 and time.monotonic() < deadline:
        seen.append(session.compare.table.content)
        time.sleep(0.01)
    session.trajectory.samples.value = 420  # edit B, during A's compare
    settle(session)
    a = [c for c in calls if c[1] == 410]
    b = [c for c in calls if c[1] == 420]
    assert 5 <= len(a) <= 6 < 9, a  # A's compare stopped after the method under way
    assert len(b) == 9  # B: its plan and the 8 other methods
    assert {r.outcome.traj.samples for r in session.state.compared} == {420}
    assert any("computing" in s and " of 9…" in s for s in seen)
    assert "computing" not in session.compare.table.content
