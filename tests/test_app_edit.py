"""Precise waypoint editing, headless: joint-angle files keep their joints, typed entry of the
selected waypoint, undo / redo of every edit, messages that count waypoints from 1."""

import math
from pathlib import Path

import numpy as np
import pytest

import webviz
from webviz.files import parse_waypoints
from webviz.kinematics import fk, tool_target

from conftest import Recorder

viser = pytest.importorskip("viser")
from webviz.ui.session import Session  # noqa: E402
from webviz.ui.state import UNDO_STEPS  # noqa: E402

SWEEP = Path(__file__).resolve().parents[1] / "static" / "joints_sweep.yml"


class ColorRecorder(Recorder):
    """Notifications with their colour (the app's notify takes ``color``, red by default)."""

    def notify(self, title, body, color="red"):
        self.notes.append((title, body))
        self.colors = getattr(self, "colors", []) + [color]


@pytest.fixture
def session(server, arm):
    rec = ColorRecorder()
    s = Session(server, arm, notify=rec.notify, download=rec.download)
    s.rec = rec
    assert s.wait_idle()
    yield s
    s.close()


def settle(s):
    assert s.wait_idle(20)


def file_joints():
    W, kind = parse_waypoints(SWEEP.read_bytes(), SWEEP.name, webviz.load_arm())
    assert kind == "joint"
    return W


def load_sweep(s):
    s.upload(SWEEP.name, SWEEP.read_bytes())
    settle(s)


def entry(s):
    return [f.value for f in s.waypoints.fields]


def type_in(s, texts):
    for f, t in zip(s.waypoints.fields, texts):
        f.value = t
    s.waypoints.set.value = True  # the "Set waypoint" button (fires its on_click)


def same(a, b):
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))


# -- joint-angle files keep their joints ------------------------------------------------


def test_a_joint_file_keeps_its_exact_joints_is_listed_and_planned(session):
    load_sweep(session)
    W = file_joints()
    st = session.state
    assert st.kind == "joint" and np.array_equal(np.array(st.waypoints), W)
    traj = st.outcome.traj
    assert np.array_equal(traj.waypoints, W) and np.array_equal(traj.q[0], W[0])
    np.testing.assert_allclose(np.degrees(traj.q[0]), [44.99, -0.9, 38.32, -41.09, 0.44], atol=5e-3)
    # the list in degrees, the scene at the FK tool positions
    listed = session.waypoints.list.content
    assert (
        "base_yaw (deg)" in listed and "| 1 | 44.99 | -0.90 | 38.32 | -41.09 | 0.44 | ✓ |" in listed
    )
    P = fk(session.arm, W)[:, :3, 3]
    for h, p in zip(session.scene.handles, P):
        np.testing.assert_allclose(h.position, p, atol=1e-6)
    # a green notification says what was loaded
    loaded = ("Waypoints loaded", "3 joint waypoints from joints_sweep.yml")
    assert loaded in session.rec.notes
    assert session.rec.colors[session.rec.notes.index(loaded)] == "green"
    assert set(session.rec.colors) == {"green"}  # the plan went through: no error
    assert entry(session) == ["44.99", "-0.9", "38.319", "-41.09", "0.44"]


def test_downloading_a_joint_set_writes_joints(session):
    load_sweep(session)
    session.save_waypoints()
    data = session.rec.files["waypoints.yml"]
    assert b"joints:" in data and b'joint_names: ["base_yaw"' in data
    W, kind = parse_waypoints(data, "w.yml", session.arm)
    assert kind == "joint" and np.array_equal(W, file_joints())


def test_dragging_a_joint_waypoint_solves_near_its_own_joints(session):
    load_sweep(session)
    st = session.state
    before = st.waypoints[0].copy()
    T0 = fk(session.arm, before)
    goal = T0[:3, 3] + [0.0, 0.0, 0.01]
    for k in range(1, 6):
        session.on_waypoint_drag(0, T0[:3, 3] + [0.0, 0.0, 0.002 * k], "update")
    session.on_waypoint_drag(0, goal, "end")
    settle(session)
    q = st.waypoints[0]
    assert st.kind == "joint" and q.shape == (5,)
    np.testing.assert_allclose(fk(session.arm, q)[:3, 3], goal, atol=1e-9)
    # the same branch (near the stretched arm a cm is many degrees of elbow)
    assert q[0] == pytest.approx(before[0]) and np.sign(q[2]) == np.sign(before[2])
    a, b = tool_target(T0), tool_target(fk(session.arm, q))
    assert a.pitch == pytest.approx(b.pitch, abs=1e-9) and a.roll == pytest.approx(b.roll, abs=1e-9)
    assert np.array_equal(st.outcome.traj.waypoints[0], q)  # planned from the new joints
    assert entry(session) == list(st.entry_texts()) and entry(session)[2] != "38.319"
    # the whole drag is one undo step; the one before it is the upload
    session.undo()
    assert np.array_equal(st.waypoints[0], before) and st.kind == "joint"
    session.undo()
    assert st.kind == "position" and not st.can_undo
    settle(session)


def test_a_joint_waypoint_dragged_out_of_reach_keeps_its_joints(session):
    load_sweep(session)
    st = session.state
    before = [w.copy() for w in st.waypoints]
    n = len(session.rec.notes)
    session.on_waypoint_drag(1, (0.9, 0.0, 0.3), "update")
    session.on_waypoint_drag(1, (0.9, 0.0, 0.3), "end")
    settle(session)
    assert same(st.waypoints, before) and st.kind == "joint"
    title, body = session.rec.notes[n]
    assert title == "Unreachable" and "waypoint 2" in body and "(900, 0, 300) mm" in body
    np.testing.assert_allclose(  # the gizmo is back on the waypoint
        session.scene.handles[1].position, fk(session.arm, before[1])[:3, 3], atol=1e-6
    )


def test_a_click_adds_a_joint_waypoint_near_the_last_or_says_why_not(session):
    load_sweep(session)
    st = session.state
    last = st.waypoints[-1].copy()
    p_last = fk(session.arm, last)[:3, 3]
    session.waypoints.plane.value = round(float(p_last[2]), 3)
    session.on_scene_click((p_last[0] + 0.02, p_last[1], 1.0), (0.0, 0.0, -1.0))
    settle(session)
    assert len(st.waypoints) == 4 and st.kind == "joint" and st.waypoints[-1].shape == (5,)
    np.testing.assert_allclose(
        fk(session.arm, st.waypoints[-1])[:3, 3],
        [p_last[0] + 0.02, p_last[1], session.waypoints.plane.value],
        atol=1e-9,
    )
    assert np.abs(st.waypoints[-1] - last).max() < 0.5
    n = len(session.rec.notes)
    session.waypoints.plane.value = 0.3
    session.on_scene_click((0.9, 0.0, 1.0), (0.0, 0.0, -1.0))  # out of the arm's reach
    assert len(st.waypoints) == 4
    title, body = session.rec.notes[n]
    assert title == "Waypoint not added" and "(900, 0, 300) mm" in body and "out of reach" in body


def test_use_the_tool_position_adds_the_arms_joints_to_a_joint_set(session):
    load_sweep(session)
    q = np.array([0.1, 0.2, 0.5, -0.3, 0.1])
    session.state.q = q
    session.state.shown = q.copy()
    session.use_tool_position()
    settle(session)
    assert np.array_equal(session.state.waypoints[-1], q) and session.state.kind == "joint"


# -- typed entry of the selected waypoint -----------------------------------------------


def test_typed_positions_in_mm_accept_scientific_notation_and_replan(session):
    st = session.state
    session.waypoints.pick.value = "2"
    assert st.selected == 1 and entry(session) == ["160", "-50", "250"]
    type_in(session, ["2e2", "-5e1", "250"])
    settle(session)
    np.testing.assert_allclose(st.waypoints[1], [0.2, -0.05, 0.25])
    assert "| 2 | 0.200 | -0.050 | 0.250 |" in session.waypoints.list.content
    tool = fk(session.arm, st.outcome.traj.waypoints[1])[:3, 3]
    np.testing.assert_allclose(tool, [0.2, -0.05, 0.25], atol=1e-9)  # the plan goes there
    assert entry(session) == ["200", "-50", "250"]


def test_set_with_the_shown_values_changes_nothing(session):
    st = session.state
    st.waypoints[0] = np.array([0.1234567, 0.15, 0.35])  # finer than the entry shows
    session.edit_waypoints("Up")  # (no change: refreshes the widgets)
    session.waypoints.pick.value = "1"
    assert entry(session) == ["123.457", "150", "350"]
    type_in(session, entry(session))
    assert st.waypoints[0][0] == 0.1234567 and not st.can_undo


@pytest.mark.parametrize(
    "text, message",
    [
        ("abc", "waypoint 3: y = 'abc' is not a number"),
        ("nan", "waypoint 3: y = nan is not a finite number"),
        ("-inf", "waypoint 3: y = -inf is not a finite number"),
        ("1,5", "waypoint 3: y = '1,5' is not a number"),
    ],
)
def test_bad_numbers_are_refused_visibly_and_the_entry_resets(session, text, message):
    st = session.state
    session.waypoints.pick.value = "3"
    before, shown = [w.copy() for w in st.waypoints], entry(session)
    type_in(session, [shown[0], text, shown[2]])
    title, body = session.rec.notes[-1]
    assert title == "Waypoint not changed" and body.startswith(message)
    assert same(st.waypoints, before) and entry(session) == shown and not st.can_undo


def test_an_unreachable_typed_position_is_refused_with_the_reach(session):
    st = session.state
    session.waypoints.pick.value = "2"
    before = [w.copy() for w in st.waypoints]
    type_in(session, ["600", "0", "300"])
    title, body = session.rec.notes[-1]
    assert title == "Waypoint not changed" and body.startswith("waypoint 2: (600, 0, 300) mm")
    assert "beyond the arm's reach of" in body and "mm" in body
    assert same(st.waypoints, before)


def test_typed_joint_values_in_degrees_within_their_range(session, arm):
    load_sweep(session)
    st = session.state
    session.waypoints.pick.value = "2"
    labels = [f.label for f in session.waypoints.fields]
    assert labels == [f"{n} (deg)" for n in arm.joint_names]
    shown = entry(session)
    type_in(session, [shown[0], "-20", *shown[2:]])
    settle(session)
    assert st.waypoints[1][1] == pytest.approx(math.radians(-20))
    assert np.array_equal(st.waypoints[1][[0, 2, 3, 4]], file_joints()[1][[0, 2, 3, 4]])
    assert st.outcome.traj.waypoints[1][1] == pytest.approx(math.radians(-20))
    before = [w.copy() for w in st.waypoints]
    type_in(session, [shown[0], "-70", *shown[2:]])  # the shoulder's lower limit is -60 deg
    title, body = session.rec.notes[-1]
    assert title == "Waypoint not changed"
    assert body == "waypoint 2: shoulder = -70 deg is outside its range [-60, 180] deg"
    assert same(st.waypoints, before) and entry(session)[1] == "-20"


def test_the_entry_follows_the_selection_drags_and_undo(session):
    st = session.state
    session.waypoints.pick.value = "1"
    assert entry(session) == ["150", "150", "350"]
    session.waypoints.pick.value = "3"
    assert entry(session) == ["160", "50", "250"]
    session.on_waypoint_drag(2, (0.17, 0.05, 0.25), "start")
    session.on_waypoint_drag(2, (0.17, 0.05, 0.25), "update")
    assert entry(session) == ["170", "50", "250"]
    session.on_waypoint_drag(2, (0.18, 0.05, 0.25), "end")
    assert entry(session) == ["180", "50", "250"]
    session.undo()
    assert entry(session) == ["160", "50", "250"] and st.selected == 2
    settle(session)


# -- undo / redo ------------------------------------------------------------------------


def test_every_kind_of_edit_is_one_undo_step_and_redo_replays_it(session):
    st = session.state
    edits = [
        lambda: session.on_scene_click((0.2, 0.0, 1.0), (0.0, 0.0, -1.0)),
        lambda: (
            [
                session.on_waypoint_drag(0, (0.15, 0.15 - 0.002 * k, 0.35), "update")
                for k in range(10)
            ]
            + [session.on_waypoint_drag(0, (0.15, 0.12, 0.35), "end")]
        ),
        lambda: type_in(session, ["150", "100", "300"]),
        lambda: session.edit_waypoints("Down"),
        lambda: session.state.select("2") or session.edit_waypoints("Up"),
        lambda: session.edit_waypoints("Delete"),
        lambda: session.edit_waypoints("Clear all"),
        lambda: session.upload(SWEEP.name, SWEEP.read_bytes()),
        lambda: session.use_tool_position(),
    ]
    history = [([w.copy() for w in st.waypoints], st.kind)]
    for edit in edits:
        session.state.select("1")
        edit()
        history.append(([w.copy() for w in st.waypoints], st.kind))
        assert not same(history[-1][0], history[-2][0]) or history[-1][1] != history[-2][1]
    settle(session)
    for waypoints, kind in reversed(history[:-1]):
        assert st.can_undo and not session.waypoints.undo.disabled
        session.undo()
        assert same(st.waypoints, waypoints) and st.kind == kind
    assert not st.can_undo and session.waypoints.undo.disabled
    settle(session)
    tool = fk(session.arm, st.outcome.traj.waypoints[1])[:3, 3]
    np.testing.assert_allclose(tool, history[0][0][1], atol=1e-9)  # each undo replans
    for waypoints, kind in history[1:]:
        assert st.can_redo and not session.waypoints.redo.disabled
        session.redo()
        assert same(st.waypoints, waypoints) and st.kind == kind
    assert not st.can_redo and session.waypoints.redo.disabled
    settle(session)
    assert np.array_equal(st.outcome.traj.waypoints, np.array(st.waypoints))


def test_a_new_edit_after_undo_clears_redo(session):
    session.edit_waypoints("Delete")
    session.undo()
    assert session.state.can_redo and not session.waypoints.redo.disabled
    session.edit_waypoints("Down")
    assert not session.state.can_redo and session.waypoints.redo.disabled
    assert not session.state.redo()
    settle(session)


def test_edits_that_change_nothing_are_not_steps(session):
    session.state.select("1")
    session.edit_waypoints("Up")  # already first
    session.on_waypoint_drag(0, (0.15, 0.15, 0.35), "start")
    session.on_waypoint_drag(0, (0.15, 0.15, 0.35), "end")  # released where it was
    assert not session.state.can_undo and session.waypoints.undo.disabled
    settle(session)


def test_the_history_is_bounded(session):
    for k in range(UNDO_STEPS + 20):
        session.on_waypoint_drag(0, (0.15, 0.15, 0.30 + 0.0005 * k), "end")
    undone = 0
    while session.state.undo():
        undone += 1
    assert undone == UNDO_STEPS
    np.testing.assert_allclose(session.state.waypoints[0], (0.15, 0.15, 0.30 + 0.0005 * 19))
    settle(session)


def test_the_undo_hotkeys_are_command_palette_commands(session):
    u, r = session.waypoints.undo_key, session.waypoints.redo_key
    assert (u.hotkey, u.modifier) == ("Z", "cmd/ctrl")
    assert (r.hotkey, r.modifier) == ("Z", "cmd/ctrl+shift")
    assert not u.disabled and not r.disabled  # always on: with nothing to do they do nothing
    n = session.planner.requested
    session.undo()
    session.redo()
    assert session.planner.requested == n and len(session.state.waypoints) == 3
    session.edit_waypoints("Delete")
    for cb in u._impl.trigger_cb:  # what the key press runs
        cb(None)
    assert len(session.state.waypoints) == 3 and session.state.can_redo
    for cb in r._impl.trigger_cb:
        cb(None)
    assert len(session.state.waypoints) == 2
    settle(session)


def test_switching_the_robot_clears_the_history(session):
    session.edit_waypoints("Delete")
    assert session.state.can_undo
    session.switch_robot("ur5")
    settle(session)
    assert session.arm.name == "ur5"
    assert not session.state.can_undo and session.waypoints.undo.disabled
    assert [f.label for f in session.waypoints.fields] == ["x (mm)", "y (mm)", "z (mm)"]


def test_a_ur5_joint_set_stays_joint_valued_when_dragged(server):
    rec = ColorRecorder()
    s = Session(server, webviz.load_arm("ur5"), notify=rec.notify, download=rec.download)
    try:
        assert s.wait_idle(30)
        q0 = s.state.q
        Q = np.array([q0, q0 + 0.2, q0 - 0.2])
        text = "joints: [" + ", ".join(str([float(v) for v in q]) for q in Q) + "]"
        s.upload("u.yml", text.encode())
        assert s.wait_idle(30) and s.state.kind == "joint"
        assert [f.label for f in s.waypoints.fields] == [f"{n} (deg)" for n in s.arm.joint_names]
        T = fk(s.arm, Q[1])
        goal = T[:3, 3] + [0.0, 0.01, 0.0]
        s.on_waypoint_drag(1, goal, "end")
        assert s.wait_idle(30)
        q = s.state.waypoints[1]
        np.testing.assert_allclose(fk(s.arm, q)[:3, 3], goal, atol=1e-8)
        np.testing.assert_allclose(fk(s.arm, q)[:3, :3], T[:3, :3], atol=1e-8)  # the whole pose
        assert np.abs(q - Q[1]).max() < 0.2
    finally:
        s.close()


# -- upload messages --------------------------------------------------------------------


def test_a_csv_with_an_unknown_header_lists_the_accepted_ones(session, arm):
    before = [w.copy() for w in session.state.waypoints]
    session.upload("w.csv", b"a,b\n1,2\n3,4\n")
    title, body = session.rec.notes[-1]
    assert title == "Upload refused" and "'a,b'" in body
    assert "x,y,z" in body and ",".join(arm.joint_names) in body
    assert same(session.state.waypoints, before)
    session.upload("w.csv", b"1,2,3\n4,5,6\n")
    assert "x,y,z" in session.rec.notes[-1][1] and "base_yaw" in session.rec.notes[-1][1]
    session.upload("w.csv", b"base_yaw,shoulder\n1,2\n3,4\n")  # joints, but not all
    assert "no column for joint 'elbow'" in session.rec.notes[-1][1]


def test_a_joint_file_of_the_wrong_width_names_the_joints(session):
    session.upload("w.yml", b"joints: [[0, 0, 0], [1, 1, 1]]")
    body = session.rec.notes[-1][1]
    assert "joints need 5 columns" in body and "base_yaw, shoulder, elbow" in body


def test_joint_values_outside_their_range_are_flagged_in_the_list(session):
    session.upload("w.yml", b"joints: [[0, 0, 0, 0, 0], [0, -1.5, 0, 0, 0]]")
    settle(session)
    assert "| 2 |" in session.waypoints.list.content
    assert "✗ shoulder outside its range" in session.waypoints.list.content
    assert session.rec.notes[-1][0] == "Cannot plan"  # the planner refuses it


def gizmos(s):
    """The waypoints' scene nodes that are drag gizmos."""
    handles = s.scene.handles
    return [i for i, h in enumerate(handles) if isinstance(h, viser.TransformControlsHandle)]


def test_one_gizmo_rides_the_selected_waypoint_and_a_click_on_a_ball_selects(session):
    st = session.state
    P = [np.array(p) for p in st.positions()]
    assert len(P) >= 3 and gizmos(session) == [st.selected]
    for i in (2, 0, 1):  # a ray from above through each ball, off its centre but inside PICK
        session.on_scene_click(P[i] + [0.012, 0.0, 1.0], (0.0, 0.0, -1.0))
        settle(session)
        assert st.selected == i and len(st.waypoints) == len(P)  # selected, nothing added
        assert gizmos(session) == [i] and session.waypoints.pick.value == str(i + 1)
        np.testing.assert_allclose(session.scene.handles[i].position, P[i], atol=1e-7)
        np.testing.assert_allclose(  # the entry shows the selected waypoint, in mm
            [float(v) for v in entry(session)], P[i] * 1000.0, atol=0.05
        )
    # the nearest ball along the ray wins: a ray along the line through balls 0 and 1
    d = P[1] - P[0]
    session.on_scene_click(P[0] - 0.5 * d, d)
    assert st.selected == 0
    session.on_scene_click(P[1] + 0.5 * d, -d)
    assert st.selected == 1
    # just outside the ball: a new waypoint where the ray meets the click plane
    session.waypoints.plane.value = round(float(P[2][2]), 3)
    session.on_scene_click(P[2] + [0.03, 0.0, 1.0], (0.0, 0.0, -1.0))
    settle(session)
    assert len(st.waypoints) == len(P) + 1 and st.selected == len(P)
    assert gizmos(session) == [len(P)]
    # the list's picker, Delete and Up move the gizmo with the selection
    session.waypoints.pick.value = "1"
    assert st.selected == 0 and gizmos(session) == [0]
    session.edit_waypoints("Delete")
    settle(session)
    assert gizmos(session) == [st.selected] == [0]
    session.select("3")
    session.edit_waypoints("Up")
    settle(session)
    assert gizmos(session) == [st.selected] == [1]


def test_a_pick_needs_a_ray_towards_the_ball(session):
    P = session.state.positions()
    scene = session.scene
    assert scene.pick(P[0] + np.array([0.0, 0.0, 1.0]), (0.0, 0.0, 1.0)) is None  # away from it
    assert scene.pick(P[0] + np.array([0.0, 0.0, 1.0]), (0.0, 0.0, 0.0)) is None  # no direction
    assert scene.pick(P[0] + np.array([0.0, 0.0, 1.0]), (0.0, 0.0, -3.0)) == 0  # any length
    assert scene.pick(P[0] + np.array([0.016, 0.0, 1.0]), (0.0, 0.0, -1.0)) is None
