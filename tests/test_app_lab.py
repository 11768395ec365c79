"""The lab's truthfulness, headless: what is drawn is the current plan or is marked as not,
values are validated at the edge, the Arm tab starts from the pose on screen, SI values stay
exact, and the plots' cursor and data follow the trajectory."""

import math
import re

import numpy as np
import pytest

from webviz.kinematics import fk

from conftest import Recorder

viser = pytest.importorskip("viser")
from webviz.ui import model  # noqa: E402
from webviz.ui.panels.trajectory import EXPORTS, START, parse_number  # noqa: E402
from webviz.ui.session import Session  # noqa: E402


def settle(session):
    assert session.wait_idle(20)


def clock(session) -> float:
    return float(re.search(r'data-webviz-time="([^"]+)"', session.plots.clock.content).group(1))


def greyed(session) -> bool:
    series = session.plots.plots["vel"].series
    return all(s["stroke"] == "#b0b0b0" for s in series[1:] if "fill" not in s)


# -- stale views are marked --------------------------------------------------------------


def test_a_refused_plan_leaves_the_last_good_one_marked_until_a_plan_succeeds(session):
    tr = session.trajectory
    tr.method.value = "trapezoid"
    tr.fastest.value = False
    tr.duration.value = "5"
    settle(session)
    assert session.state.outcome.traj.duration == 5.0 and not greyed(session)
    assert "Not planned" not in session.status.content
    tr.duration.value = "0.2"  # too short for trapezoid's limits
    settle(session)
    status = session.status.content
    assert "Not planned" in status and "last good plan (trapezoid, joint space, 5.000 s)" in status
    assert greyed(session) and "last good plan" in session.plots.plots["pos"].title
    assert "Not the current settings" in session.plots.note.content
    assert "Not the current settings" in session.limits.stale.content
    tr.method.value = "scurve"  # still refused (0.2 s is too short for scurve too)
    settle(session)
    assert "Not planned" in session.status.content and greyed(session)
    assert session.state.outcome.traj.method == "trapezoid"  # what is drawn, named as such
    tr.duration.value = "5"
    settle(session)
    assert session.state.outcome.traj.method == "scurve" and not greyed(session)
    assert "Not planned" not in session.status.content and session.plots.note.content == ""


def test_clear_all_marks_the_plan_as_gone(session):
    session.edit_waypoints("Clear all")
    settle(session)
    assert "Not planned" in session.status.content and "at least 2 waypoints" in (
        session.status.content
    )
    assert greyed(session)


# -- numbers at the edge -----------------------------------------------------------------


@pytest.mark.parametrize(
    "text, value", [("2e2", 200.0), ("1e-3", 0.001), (" 90 ", 90.0), ("\u22125e1", None)]
)
def test_limit_boxes_read_scientific_notation_exactly(session, text, value):
    tr = session.trajectory
    tr.vel.value = text
    settle(session)
    if value is None:  # a negative limit is refused, the box shows its last good value
        assert any("vmax" in b and "must be within" in b for _, b in session.rec.notes)
        assert tr.vel.value == "360"
        assert session.state.outcome.traj.limits.vel[0] == 2 * math.pi
        return
    assert session.state.outcome.traj.limits.vel[0] == pytest.approx(math.radians(value), 1e-15)
    assert tr.vel.value == f"{value:.6g}"


@pytest.mark.parametrize("text", ["abc", "nan", "inf", "", "1e400", "0"])
def test_bad_limit_text_is_refused_and_the_box_restored(session, text):
    before = session.state.outcome
    session.trajectory.acc.value = text
    settle(session)
    assert session.rec.notes and session.rec.notes[-1][0] == "Refused"
    assert "amax" in session.rec.notes[-1][1]
    assert session.trajectory.acc.value == "572.958"
    assert session.state.outcome.traj.limits.acc[0] == 10.0  # the exact SI value, unchanged
    assert session.state.outcome is not before  # planned again with the good value


def test_parse_number_names_the_box_and_the_range():
    assert parse_number("2e2", "vmax", 0, 1e9) == 200.0
    with pytest.raises(Exception, match=r"vmax = 'x' is not a number"):
        parse_number("x", "vmax", 0, 1)
    with pytest.raises(Exception, match=r"vmax = 5 must be within 0 .. 1"):
        parse_number("5", "vmax", 0, 1)


def test_si_limits_stay_exact_through_the_degree_boxes_and_the_export(session):
    traj = session.state.outcome.traj
    assert traj.limits.acc[0] == 10.0 and traj.limits.jerk[0] == 100.0
    assert traj.limits.vel[0] == 2 * math.pi
    session.trajectory.space.value = "task"
    settle(session)
    session.trajectory.space.value = "joint"
    settle(session)
    assert session.state.outcome.traj.limits.acc[0] == 10.0
    session.export()
    assert b'"acc": [\n      10.0' in session.rec.files["trajectory.json"] or (
        b'"acc": [10.0' in session.rec.files["trajectory.json"]
    )


@pytest.mark.parametrize(
    "widget, typed, reset",
    [("samples", 1_000_000, 400), ("samples", 2, 400)],
)
def test_values_past_a_sliders_range_are_refused(session, widget, typed, reset):
    getattr(session.trajectory, widget).value = typed
    settle(session)
    assert session.rec.notes[-1][0] == "Refused" and "Samples" in session.rec.notes[-1][1]
    assert session.trajectory.samples.value == reset
    assert session.state.outcome.traj.samples == reset


def test_a_duration_past_600_s_is_refused_before_planning(session):
    tr = session.trajectory
    tr.fastest.value = False
    settle(session)
    tr.duration.value = "1e6"
    settle(session)
    assert session.rec.notes[-1][0] == "Refused" and "Duration" in session.rec.notes[-1][1]
    assert tr.duration.value == "2" and session.state.outcome.traj.duration == 2.0


def test_a_joint_angle_past_its_range_is_brought_back_and_said(session):
    base = session.arm_panel.joints[0]
    base.value = 400.0
    settle(session)
    assert base.value == base.max == 180.0
    assert session.state.q[0] == pytest.approx(math.pi)
    assert any(t == "Out of range" and "400" in b for t, b in session.rec.notes)
    session.scene.show_q(session.state.q)  # drawn within the range


# -- the Arm tab starts from the pose on screen -----------------------------------------


def test_sliders_gizmo_and_jog_start_from_the_pose_shown(session):
    traj = session.state.outcome.traj
    shown = session.state.shown
    assert np.array_equal(shown, traj.q[0])  # the arm is drawn at the plan's start
    sliders = session.arm_panel.joint_values()
    assert np.abs(sliders - traj.q[0]).max() < math.radians(0.006)  # (0.01 deg rounding)
    session.arm_panel.ik.value = True
    gizmo = np.asarray(session.scene.ik_gizmo.position)
    assert np.abs(gizmo - fk(session.arm, shown)[:3, 3]).max() < 1e-6
    session.arm_panel.ik.value = False
    before = fk(session.arm, session.state.shown)[:3, 3]
    session.jog("x+")
    after = fk(session.arm, session.state.q)[:3, 3]
    assert after[0] - before[0] == pytest.approx(0.01, abs=1e-3)
    assert np.abs(after[1:] - before[1:]).max() < 1e-3


def test_seeking_updates_the_sliders_to_the_pose_shown(session):
    traj = session.state.outcome.traj
    session.seek(traj.duration / 2)
    i = session.state.sample_at(traj.duration / 2)
    assert np.abs(session.arm_panel.joint_values() - traj.q[i]).max() < math.radians(0.006)


def test_pausing_leaves_the_time_slider_at_the_time_shown(session):
    import time

    session.toggle_play()
    time.sleep(0.4)
    session.toggle_play()
    shown = clock(session)
    assert session.trajectory.time.value == pytest.approx(session.state.play_t)
    assert abs(shown - session.state.play_t) < 0.05


def test_moving_a_slider_stops_playback_and_the_button_says_play(session):
    session.toggle_play()
    assert session.state.playing and session.trajectory.play.label == "Pause"
    session.arm_panel.joints[1].value = 10.0
    assert not session.state.playing and session.trajectory.play.label == "Play"
    session.toggle_play()
    session.jog("z+")
    assert not session.state.playing and session.trajectory.play.label == "Play"


def test_unticking_auto_pitch_keeps_the_pitch_in_use_exactly(session):
    session.trajectory.space.value = "task"
    settle(session)
    pitch = session.state.outcome.traj.options["pitch"]
    session.trajectory.auto_pitch.value = False
    settle(session)
    traj = session.state.outcome.traj
    assert "Not planned" not in session.status.content
    assert traj.options["pitch"] == pitch  # exactly, not its rounding in degrees
    assert session.trajectory.pitch.value == round(math.degrees(pitch), 1)


# -- start pose --------------------------------------------------------------------------


def test_the_start_pose_choices(session, arm):
    tr = session.trajectory
    session.arm_panel.joints[0].value = -30.0  # a hand pose the seed's waypoints do not start at
    settle(session)
    q_arm = session.state.q.copy()
    tr.start.value = START[2]  # the motion starts at the Arm tab's pose
    settle(session)
    traj = session.state.outcome.traj
    assert np.abs(fk(arm, traj.q[0])[:3, 3] - fk(arm, q_arm)[:3, 3]).max() < 1e-9
    assert np.abs(traj.tool[-1] - session.state.waypoints[-1]).max() < 1e-9
    tr.start.value = START[1]  # the ready pose: moving the arm by hand no longer replans
    settle(session)
    plans = session.planner.planned
    session.arm_panel.joints[0].value = 20.0
    settle(session)
    assert session.planner.planned == plans


# -- the plots and their cursor ----------------------------------------------------------


def test_the_cursor_follows_seek_and_playback(session):
    traj = session.state.outcome.traj
    session.seek(0.3 * traj.duration)
    i = session.state.sample_at(0.3 * traj.duration)
    assert clock(session) == pytest.approx(traj.t[i], abs=5e-5)  # (0.1 ms: 4 decimals)
    session.toggle_play()
    t0, frames = clock(session), session.frames
    import time

    time.sleep(0.6)
    session.toggle_play()
    assert session.frames - frames >= 12  # >= 20 frames a second
    assert clock(session) != t0


def test_plots_have_limits_the_joint_range_and_violations_in_red(session):
    session.trajectory.method.value = "spline"
    session.trajectory.fastest.value = False
    session.trajectory.duration.value = "0.3"  # far too fast: the joints break their limits
    settle(session)
    o = session.state.outcome
    assert o.metrics.violations
    for q in model.QUANTITIES:
        series = session.plots.plots[q].series
        bands = [s for s in series if s.get("fill")]
        assert len(bands) == 1 and bands[0]["scale"] == "bad"
        data = session.plots.plots[q].data
        band = data[[i for i, s in enumerate(series) if s.get("fill")][0]]
        mask = model.violation_mask(o.traj)
        assert np.array_equal(~np.isnan(band), mask)  # shaded exactly where the verdict says
    pos = session.plots.plots["pos"]
    limits = [d for d, s in zip(pos.data, pos.series) if s.get("dash")]
    lo, hi = np.degrees(session.arm.limits[:, 0]), np.degrees(session.arm.limits[:, 1])
    assert sorted({float(d[0]) for d in limits}) == pytest.approx(sorted({*lo, *hi}))


def test_plots_of_a_million_samples_are_thinned_keeping_every_peak(arm):
    traj = model.compute(arm, model.SEED_WAYPOINTS, model.Settings(samples=100_000)).traj
    plots, _ = model.plot_data(traj)
    t = plots["jerk"][0]
    assert len(t) <= model.PLOT_POINTS
    for order, q in enumerate(model.QUANTITIES):
        values = np.asarray((traj.pos, traj.vel, traj.acc, traj.jerk)[order]) * model.axis_scales(
            traj
        )
        for i in range(traj.dim):
            shown = plots[q][1 + i]
            assert shown.max() == pytest.approx(
                values[:, i].max(), abs=1e-9 * (1 + abs(values).max())
            )
            assert shown.min() == pytest.approx(
                values[:, i].min(), abs=1e-9 * (1 + abs(values).max())
            )


def test_a_slow_plan_shows_the_busy_bar(session, monkeypatch):
    import time

    seen = []
    real = model.compute

    def slow(*a, **k):
        time.sleep(0.4)
        seen.append(session.busy.visible)
        return real(*a, **k)

    monkeypatch.setattr(model, "compute", slow)
    session.request_replan()
    settle(session)
    assert seen and seen[0] is True and session.busy.visible is False


# -- export ------------------------------------------------------------------------------


@pytest.mark.parametrize("choice", list(EXPORTS))
def test_export_offers_every_format_with_the_clis_bytes(session, choice, tmp_path):
    from webviz.files import csv_bytes, npz_bytes, read_ros_yaml, ros_yaml_bytes, sidecar_bytes

    session.trajectory.export_format.value = choice
    session.export()
    traj = session.state.outcome.traj
    files = session.rec.files
    if "CSV" in choice:
        assert files["trajectory.csv"] == csv_bytes(traj)
        assert files["trajectory.json"] == sidecar_bytes(traj)
    elif "ROS" in choice:
        assert files["trajectory.yaml"] == ros_yaml_bytes(traj)
        (tmp_path / "t.yaml").write_bytes(files["trajectory.yaml"])
        msg = read_ros_yaml(tmp_path / "t.yaml")
        assert list(msg["joint_names"]) == list(traj.joint_names)
        assert np.array_equal(msg["positions"], traj.q)
    elif "NumPy" in choice:
        assert files["trajectory.npz"] == npz_bytes(traj)
    else:
        from webviz.replay import embedded_data

        page = files["replay.html"].decode()
        data = embedded_data(page)
        assert any(np.array_equal(v, traj.q) for v in data.values() if isinstance(v, np.ndarray))


def test_joint_waypoints_start_at_their_own_joints(session):
    from webviz.files import read_waypoints

    path = __import__("pathlib").Path(__file__).parents[1] / "static" / "joints_sweep.yml"
    W, kind = read_waypoints(path, session.arm)
    session.upload(path.name, path.read_bytes())
    settle(session)
    traj = session.state.outcome.traj
    assert np.abs(traj.q[0] - W[0]).max() < 1e-12 and np.abs(traj.q[-1] - W[-1]).max() < 1e-12
    session.trajectory.space.value = "task"  # the tool moves between the waypoints' poses
    settle(session)
    traj = session.state.outcome.traj
    tool = fk(session.arm, W)[:, :3, 3]
    assert np.abs(traj.tool[0] - tool[0]).max() < 1e-9
    assert np.abs(traj.tool[-1] - tool[-1]).max() < 1e-9


def test_errors_count_waypoints_from_one_like_the_list():
    from webviz.errors import counted

    assert counted("waypoints[3] = (0.05, -0.25, 0.45) m is out of reach") == (
        "waypoint 4 = (0.05, -0.25, 0.45) m is out of reach"
    )
    assert counted("waypoints[1, 2] = nan") == "waypoint 2, value 3 = nan"
    assert counted("waypoints[2] repeats waypoints[1]") == "waypoint 3 repeats waypoint 2"
    assert counted("vmax[2] = -1.0 must be > 0") == "vmax[2] = -1.0 must be > 0"


def test_compared_rows_keep_no_plot_data_and_a_closed_tab_stops_its_threads(server, arm):
    rec = Recorder()
    s = Session(server, arm, notify=rec.notify, download=rec.download)
    try:
        assert s.wait_idle()
        s.compare.boxes["trapezoid"].value = True
        s.compare.boxes["quintic"].value = True  # the current method: its own outcome
        assert s.wait_idle(20)
        rows = {r.method: r.outcome for r in s.state.compared}
        assert rows["trapezoid"].plots == {} and rows["quintic"] is s.state.outcome
    finally:
        s.close()
    assert s.wait_closed(5.0)


def test_the_y_axes_widen_for_long_tick_labels(session):
    session.trajectory.fastest.value = False
    session.trajectory.duration.value = "0.01"  # accelerations of tens of millions of deg/s²
    settle(session)
    jerk = session.plots.plots["jerk"]
    assert jerk.axes[1]["size"] > session.plots.plots["pos"].axes[1]["size"]
    assert jerk.axes[1]["size"] >= 22 + 7 * len("-20,000,000,000")


def test_the_time_axis_stacks_ticks_values_and_label_without_overlap(session):
    """uPlot stacks a bottom axis as tick, gap, values (one line of the axis font) within
    ``size``, then the label within ``labelSize``: the values' line must fit above the label."""
    for handle in session.plots.plots.values():
        x = handle.axes[0]
        font_px = int(x["font"].split("px")[0].split()[-1])
        label_px = int(x["labelFont"].split("px")[0].split()[-1])
        assert x["label"] == "t (s)"
        assert x["ticks"]["size"] + x["gap"] + font_px + 2 <= x["size"]  # (2 px: descenders)
        assert x["labelGap"] + label_px <= x["labelSize"]
