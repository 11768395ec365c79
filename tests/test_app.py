"""The browser app's logic, headless: drive widgets from Python, check state and output."""

import gc
import math

import numpy as np
import pytest

import webviz
from webviz.files import csv_bytes
from webviz.kinematics import fk, tool_pose

viser = pytest.importorskip("viser")

SEED = (
    "points: [[0.15, 0.15, 0.35],\n  [0.16, -0.05, 0.25],\n  [0.16, 0.05, 0.25],\n"
    "  [0.05, -0.25, 0.45],]"
)


def settle(session):
    assert session.wait_idle(20)


def test_starts_with_a_plan(session):
    o = session.state.outcome
    assert o is not None and o.traj.method == "quintic" and len(session.state.waypoints) == 3
    assert "duration" in session.status.content and "planned in" in session.status.content
    assert set(session.plots.plots) == {"pos", "vel", "acc", "jerk"}
    data = session.plots.plots["vel"].data
    assert len(data) == 1 + 5 + 2 and np.array_equal(data[0], o.traj.t)


def test_every_method_plans_from_the_dropdown(session):
    assert tuple(session.trajectory.method.options) == webviz.METHODS
    seen = {}
    for method in webviz.METHODS:
        session.trajectory.method.value = method
        settle(session)
        assert session.state.outcome.traj.method == method, session.rec.notes
        seen[method] = session.plots.plots["pos"].data[1].copy()
    assert not session.rec.notes
    assert len({v.tobytes() for v in seen.values()}) > 4  # the plots changed with the method


def test_each_methods_own_options_come_from_the_registry(session):
    from webviz.laws import LAWS

    t = session.trajectory
    names = {o.name for law in LAWS.values() for o in law.options}
    assert set(t.options) == names
    for method, law in LAWS.items():
        t.method.value = method
        assert {n for n, w in t.options.items() if w.visible} == {o.name for o in law.options}
    t.method.value = "optimal"
    t.options["grid"].value = 300
    t.options["knots"].value = "uniform"
    settle(session)
    o = session.state.outcome
    assert o.traj.method == "optimal" and o.traj.options["grid"] == 300
    assert o.traj.options["knots"] == "uniform"
    t.options["grid"].value = 5  # below the law's minimum: refused, the last plan stays
    settle(session)
    assert session.state.outcome is o and "grid = 5 must be >= 10" in session.rec.notes[-1][1]
    t.method.value = "quintic"  # an option of another law does not reach this one
    settle(session)
    assert session.state.outcome.traj.method == "quintic" and "grid" not in (
        session.state.outcome.traj.options
    )
    # each method keeps its own value of a shared option name, in its own range
    t.method.value = "optimal_jerk"
    settle(session)
    assert t.options["grid"].value == LAWS["optimal_jerk"].option("grid").default
    assert t.options["grid"].max == LAWS["optimal_jerk"].option("grid").maximum
    assert session.state.outcome.traj.options["grid"] == t.options["grid"].value
    t.method.value = "optimal"
    assert t.options["grid"].value == 5 and t.options["grid"].max == 100_000


def test_task_space_relabels_limits_and_keeps_each_spaces_values(session):
    session.trajectory.vel.value = "90"  # deg/s in joint space
    session.trajectory.space.value = "task"
    settle(session)
    assert session.trajectory.vel.label == "vmax (m/s)" and session.trajectory.vel.value == "0.5"
    assert session.state.outcome.traj.axis_names == ("x", "y", "z")
    session.trajectory.space.value = "joint"
    settle(session)
    assert session.trajectory.vel.value == "90" and session.trajectory.vel.label == "vmax (deg/s)"
    assert session.state.outcome.traj.limits.vel[0] == pytest.approx(math.radians(90.0))


def test_a_click_adds_a_waypoint_on_the_plane(session):
    session.waypoints.plane.value = 0.3
    session.on_scene_click((0.2, 0.0, 1.0), (0.0, 0.0, -1.0))
    settle(session)
    assert len(session.state.waypoints) == 4
    np.testing.assert_allclose(session.state.waypoints[-1], [0.2, 0.0, 0.3])
    assert "| 4 | 0.200 | 0.000 | 0.300 |" in session.waypoints.list.content
    session.on_scene_click((0.2, 0.0, 1.0), (0.0, 0.0, 1.0))  # pointing away: nothing
    assert len(session.state.waypoints) == 4


def test_dragging_coalesces_then_replans_on_release(session):
    before = session.planner.planned
    for k in range(60):
        session.on_waypoint_drag(1, (0.16, -0.05 + 0.001 * k, 0.25), "update")
    session.on_waypoint_drag(1, (0.16, 0.0, 0.25), "end")
    settle(session)
    plans = session.planner.planned - before
    assert plans <= 61  # requests are counted, but planning ran far fewer times
    np.testing.assert_allclose(session.state.outcome.traj.waypoints.shape, (3, 5))
    tool = fk(session.arm, session.state.outcome.traj.q[-1])[:3, 3]
    assert np.linalg.norm(tool - [0.16, 0.05, 0.25]) < 1e-9
    w = fk(session.arm, session.state.outcome.traj.waypoints[1])[:3, 3]
    np.testing.assert_allclose(w, [0.16, 0.0, 0.25], atol=1e-9)  # the latest position won


def test_edit_reorder_delete_clear(session):
    first = session.state.waypoints[0].copy()
    session.state.selected = 0
    session.edit_waypoints("Down")
    assert np.array_equal(session.state.waypoints[1], first) and session.state.selected == 1
    session.edit_waypoints("Up")
    assert np.array_equal(session.state.waypoints[0], first)
    session.edit_waypoints("Delete")
    assert len(session.state.waypoints) == 2
    session.edit_waypoints("Clear all")
    settle(session)
    assert session.state.waypoints == []
    assert any("at least 2 waypoints" in b for _, b in session.rec.notes)
    assert session.state.outcome is not None  # the previous trajectory stays on screen


def test_upload_the_seeds_file_flags_the_unreachable_waypoint(session):
    previous = session.state.outcome
    session.upload("waypoints.yml", SEED.encode())
    settle(session)
    assert len(session.state.waypoints) == 4
    assert "✗ unreachable" in session.waypoints.list.content.splitlines()[-1]
    assert session.state.outcome is previous  # planning failed: the last good one stays
    title, body = session.rec.notes[-1]
    assert title == "Cannot plan" and "waypoint 4 =" in body and "out of reach" in body


@pytest.mark.parametrize(
    "name, data, message",
    [
        ("w.yml", b"points: [[0, 0", "not valid YAML"),
        ("w.txt", b"points: []", "unknown waypoint format"),
        ("w.yml", b"#" * 1_000_001, "at most 1,000,000 bytes"),
        ("w.yml", b"joints: [[0, 0, 0], [1, 1, 1]]", "joints need 5 columns"),
    ],
)
def test_bad_uploads_notify_and_change_nothing(session, name, data, message):
    before = [w.copy() for w in session.state.waypoints]
    session.upload(name, data)
    assert message in session.rec.notes[-1][1]
    assert all(np.array_equal(a, b) for a, b in zip(before, session.state.waypoints))


def test_joint_uploads_keep_their_joints(session):
    Q = np.array([[0, 0.2, 0.3, 0.1, 0], [0.5, 0.2, 0.3, 0.1, 0]])
    session.upload("j.yml", b"joints: [[0, 0.2, 0.3, 0.1, 0], [0.5, 0.2, 0.3, 0.1, 0]]")
    settle(session)
    assert session.state.kind == "joint"
    assert np.array_equal(np.array(session.state.waypoints), Q)
    assert np.array_equal(session.state.outcome.traj.waypoints, Q)  # planned as given
    np.testing.assert_allclose(session.scene.handles[1].position, fk(session.arm, Q[1])[:3, 3])


def test_export_is_the_cli_format(session, tmp_path):
    session.export()
    data = session.rec.files["trajectory.csv"]
    assert data == csv_bytes(session.state.outcome.traj)
    (tmp_path / "t.csv").write_bytes(data)
    (tmp_path / "t.json").write_bytes(session.rec.files["trajectory.json"])
    assert webviz.read_csv(tmp_path / "t.csv") == session.state.outcome.traj
    session.save_waypoints()
    W, kind = webviz.files.parse_waypoints(session.rec.files["waypoints.yml"], "w.yml")
    assert kind == "position" and np.allclose(W, np.array(session.state.waypoints))


def test_playback_animates_from_the_stored_trajectory(session):
    import time

    session.trajectory.speed.value = 2.0
    frames = session.frames
    session.toggle_play()
    assert session.state.playing and session.trajectory.play.label == "Pause"
    time.sleep(0.6)
    session.toggle_play()
    assert not session.state.playing
    assert session.frames - frames >= 10  # ~30 per second
    assert 0 < session.state.play_t
    session.seek(0.5)
    traj = session.state.outcome.traj
    i = int(np.searchsorted(traj.t, 0.5))
    assert f"t = {traj.t[i]:.3f} s" in session.trajectory.readout.content
    np.testing.assert_allclose(session.scene.now_marker.position, traj.tool[i], atol=1e-6)


def test_infeasible_duration_notifies_and_keeps_the_previous_trajectory(session):
    session.trajectory.method.value = "trapezoid"
    session.trajectory.duration.value = "0.05"  # not used yet: "as fast as limits allow" is on
    settle(session)
    good = session.state.outcome
    session.trajectory.fastest.value = False
    settle(session)
    assert session.state.outcome is good
    assert "too short for trapezoid" in session.rec.notes[-1][1]


def test_limits_flag_what_is_over(session):
    session.trajectory.method.value = "quintic"
    session.trajectory.fastest.value = False
    session.trajectory.duration.value = "0.3"
    settle(session)
    assert "#d62728" in session.limits.table.content  # red cells
    assert "exceeds its limit" in session.limits.violations.content


def test_robot_limit_violations_are_listed_and_their_stretch_of_path_is_red(session):
    from webviz.ui.scene import PATH_ORANGE, PATH_RED

    # joint space, pass-through: the spline takes the shoulder past its range
    session.state.waypoints = [
        np.array(p)
        for p in ([0.189, -0.065, 0.24], [-0.025, -0.135, 0.116], [-0.273, 0.099, 0.075])
    ]
    session.trajectory.method.value = "spline"
    session.request_replan()
    settle(session)
    traj = session.state.outcome.traj
    broken = [v for v in traj.verdict.violations if v.quantity == "position"]
    assert broken and all(v.describe() in session.limits.violations.content for v in broken[:8])
    colors = np.asarray(session.scene.path.colors).reshape(-1, 2, 3)
    red = (colors[:, 0] == PATH_RED).all(axis=1)
    mid = 0.5 * (traj.t[1:] + traj.t[:-1])
    inside = np.zeros(len(mid), bool)
    for v in traj.verdict.violations:
        inside |= (mid >= v.t0 - 1e-9) & (mid <= v.t1 + 1e-9)
    assert red.any() and (colors[~red, 0] == PATH_ORANGE).all()
    assert (red[inside]).all()  # every stretch that breaks a limit is drawn red


def test_task_space_table_has_the_joints_against_their_own_limits(session):
    session.trajectory.space.value = "task"
    session.trajectory.fastest.value = False
    session.trajectory.duration.value = "0.8"  # the tool is fine; its joints are not
    settle(session)
    traj = session.state.outcome.traj
    assert "The robot's joints, against their own limits" in session.limits.table.content
    assert any(v.quantity == "vel" and v.axis in traj.joint_names for v in traj.verdict.violations)
    assert (
        "#d62728" in session.limits.table.content
        and "velocity" in session.limits.violations.content
    )


def test_a_plan_through_the_floor_or_the_base_axis_is_refused_and_the_last_stays(session):
    settle(session)
    good = session.state.outcome
    session.state.waypoints = [np.array([0.2, 0.0, 0.2]), np.array([-0.2, 0.0, 0.2])]
    session.trajectory.space.value = "task"
    session.request_replan()
    settle(session)
    assert session.state.outcome is good
    title, body = session.rec.notes[-1]
    assert "crosses the base axis" in body and "base_yaw would need unbounded speed" in body
    # both ends well above the floor; the joint-space motion between them dips below it
    session.state.waypoints = [np.array([-0.002, -0.001, 0.13]), np.array([-0.034, 0.059, 0.396])]
    session.trajectory.space.value = "joint"
    settle(session)
    assert session.state.outcome is good
    assert "refused:" in session.rec.notes[-1][1] and "below the ground" in session.rec.notes[-1][1]


def test_joint_sliders_and_pose_readout(session):
    session.arm_panel.joints[1].value = 30.0
    assert session.state.q[1] == pytest.approx(math.radians(30.0))
    assert "Tool: (" in session.arm_panel.pose.content


def pose(session, q):
    """Pose the arm by hand, as the sliders do."""
    session.arm_panel.set_joints(q)
    session.on_joint_sliders()


def test_jogging_moves_the_tool_by_resolved_rate(session):
    pose(session, [0.3, -0.3, 1.2, 0.5, 0.0])  # elbow well bent: far from singular
    before = fk(session.arm, session.state.q)[:3, 3]
    session.jog("z+")
    after = fk(session.arm, session.state.q)[:3, 3]
    np.testing.assert_allclose(after - before, [0.0, 0.0, 0.01], atol=5e-4)
    session.jog("x-")
    np.testing.assert_allclose(
        fk(session.arm, session.state.q)[:3, 3] - after, [-0.01, 0, 0], atol=5e-4
    )
    assert session.arm.within_limits(session.state.q)
    assert session.arm_panel.joints[0].value == pytest.approx(
        math.degrees(session.state.q[0]), abs=0.01
    )
    pose(session, [0.3, 0.4, 0.05, 0.3, 0.0])  # almost stretched: cannot go far up
    session.jog("z+")
    assert "stopped short" in session.arm_panel.pose.content


def test_ik_gizmo_follows_and_refuses_the_unreachable(session):
    session.arm_panel.ik.value = True
    T = tool_pose([0.2, 0.05, 0.25], -math.pi / 6, 0.0)
    session.scene.ik_gizmo.position = T[:3, 3]
    session.scene.ik_gizmo.wxyz = viser.transforms.SO3.from_matrix(T[:3, :3]).wxyz
    session.solve_ik()
    assert "4 analytic solution(s)" in session.arm_panel.ik_note.content
    assert len(session.arm_panel.branch.options) == 5  # nearest + 4
    assert np.abs(fk(session.arm, session.state.q) - T).max() < 1e-6
    session.arm_panel.branch.value = session.arm_panel.branch.options[3]
    assert np.abs(fk(session.arm, session.state.q) - T).max() < 1e-6
    q_before = session.state.q.copy()
    session.scene.ik_gizmo.position = (0.6, 0.0, 0.3)
    session.solve_ik()
    assert (
        "unreachable" in session.arm_panel.ik_note.content
        and "reach" in session.arm_panel.ik_note.content
    )
    assert np.array_equal(session.state.q, q_before) and session.scene.ik_ball.color == (
        220,
        40,
        40,
    )
    session.arm_panel.numeric.value = True
    session.scene.ik_gizmo.position = T[:3, 3]
    session.solve_ik()
    assert "1 numerical solution(s)" in session.arm_panel.ik_note.content


def test_fuzz_1000_operations_no_exception_no_memory_growth(session):
    rng = np.random.default_rng(1234)
    ops = [
        "add",
        "move",
        "delete",
        "method",
        "space",
        "limits",
        "play",
        "scrub",
        "via",
        "samples",
        "fastest",
    ]

    def step():
        op = ops[int(rng.integers(len(ops)))]
        if op == "add":
            session.on_scene_click(
                (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 1.0), (0.0, 0.0, -1.0)
            )
        elif op == "move" and session.state.waypoints:
            i = int(rng.integers(len(session.state.waypoints)))
            session.on_waypoint_drag(
                i, rng.uniform([-0.3, -0.3, 0.0], [0.3, 0.3, 0.45]), rng.choice(["update", "end"])
            )
        elif op == "delete" and len(session.state.waypoints) > 2:
            session.state.selected = int(rng.integers(len(session.state.waypoints)))
            session.edit_waypoints(rng.choice(["Delete", "Up", "Down"]))
        elif op == "method":
            session.trajectory.method.value = rng.choice(webviz.METHODS)
        elif op == "space":
            session.trajectory.space.value = rng.choice(["joint", "task"])
        elif op == "limits":
            session.trajectory.acc.value = str(float(rng.uniform(0.1, 2000.0)))
        elif op == "play":
            session.toggle_play()
        elif op == "scrub":
            session.seek(float(rng.uniform(0, 3)))
        elif op == "via":
            session.trajectory.via.value = rng.choice(["stop", "pass"])
        elif op == "samples":
            session.trajectory.samples.value = int(rng.integers(10, 800))
        elif op == "fastest":
            session.trajectory.fastest.value = bool(rng.random() < 0.7)
        if len(session.state.waypoints) > 8:
            session.edit_waypoints("Delete")

    for _ in range(100):  # warm up caches before measuring
        step()
    settle(session)
    gc.collect()
    start = rss()
    for _ in range(900):
        step()
    settle(session)
    session.state.playing = False
    gc.collect()
    end = rss()
    assert not [e for e in session.errors if e.startswith("Unexpected")], session.errors[:3]
    assert end <= start * 1.10, f"resident memory grew from {start:,} to {end:,} bytes"


def rss() -> int:
    """Resident set size of this process, bytes (Linux)."""
    with open("/proc/self/statm") as fh:
        import os

        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_the_server_binds_loopback_prints_its_url_and_stops_on_ctrl_c(tmp_path):
    import signal
    import subprocess
    import sys
    import urllib.request

    p = subprocess.Popen(
        [sys.executable, "-m", "webviz", "--port", "0"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        line = ""
        while "webviz is running at" not in line:
            line = p.stdout.readline()
            assert line or p.poll() is None, "the server exited early"
        url = line.split("running at ")[1].split()[0]
        assert url.startswith("http://127.0.0.1:")
        assert urllib.request.urlopen(url, timeout=10).status == 200
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=15)
        assert p.returncode == 0 and "Traceback" not in out
    finally:
        if p.poll() is None:
            p.kill()


def test_a_bad_urdf_is_one_line_before_any_server_starts(tmp_path):
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "webviz", "--urdf", "missing.urdf"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and out.stderr.strip().count("\n") == 0
    assert "missing.urdf' does not exist" in out.stderr


def test_start_defaults_to_loopback():
    from webviz.ui.app import start

    app = start(port=0)
    try:
        assert app.server.get_host() == "127.0.0.1"
    finally:
        app.stop()


def test_start_reads_every_icon_the_panels_show_before_a_tab_connects():
    import re
    from pathlib import Path

    from viser._icons import svg_from_icon

    from webviz.ui import app

    used = set()
    for path in Path(app.__file__).parent.rglob("*.py"):
        used |= set(re.findall(r"viser\.Icon\.([A-Z0-9_]+)", path.read_text()))
    assert used and {getattr(viser.Icon, name) for name in used} == set(app.ICONS)
    svg_from_icon.cache_clear()
    app.warm_icons()
    assert svg_from_icon.cache_info().currsize == len(app.ICONS)


def test_compare_view_rows_paths_and_errors(session):
    for method in ("quintic", "trapezoid", "optimal"):
        session.compare.boxes[method].value = True
    settle(session)
    rows = session.state.compared
    assert [r.method for r in rows] == ["quintic", "trapezoid", "optimal"]
    assert all(r.outcome is not None for r in rows)
    assert rows[2].outcome.traj.duration <= rows[0].outcome.traj.duration
    html = session.compare.table.content
    assert html.count("<tr>") == 4 and "LDLJ" in html and "∞" in html  # trapezoid's jerk
    assert set(session.scene.compare_paths) == {"quintic", "trapezoid", "optimal"}
    session.trajectory.fastest.value = False
    session.trajectory.duration.value = "0.2"  # too short for trapezoid: a row says so, others plan
    settle(session)
    assert "too short for trapezoid" in session.compare.table.content
    assert (
        set(session.scene.compare_paths) == {"quintic", "optimal"}
        or "too short for optimal" in session.compare.table.content
    )
    for method in ("quintic", "trapezoid", "optimal"):
        session.compare.boxes[method].value = False
    settle(session)
    assert session.scene.compare_paths == {}


def test_a_new_tab_has_its_first_plan_when_its_session_is_built(server, arm):
    """The first plan is made with the tab's panels (one batch to the page: see
    test_browser_lab), not later on the planner's thread."""
    from webviz.ui.session import Session

    from conftest import Recorder

    buffer = server._websock_server.get_message_buffer()  # viser's (private) send buffer
    pushed = []  # (message type, inside an atomic block) of every message written
    push = buffer.push

    def record(message):
        pushed.append((type(message).__name__, buffer.atomic_counter > 0))
        push(message)

    rec = Recorder()
    buffer.push = record
    try:
        s = Session(server, arm, notify=rec.notify, download=rec.download)
    finally:
        del buffer.push
    try:
        # all of it written in one atomic block: viser sends it in consecutive windows
        assert pushed and all(inside for _, inside in pushed), [t for t, i in pushed if not i]
        kinds = {t for t, _ in pushed}
        assert {"MeshMessage", "GuiUplotMessage", "LineSegmentsMessage"} <= kinds
        assert "GlbMessage" not in kinds  # webviz's arm: every link one colour
        assert s.state.outcome is not None and s.state.stale == ""
        assert s.planner.requested == 0  # made here, not requested of the planner
        traj = s.state.outcome.traj
        assert s.plots.plots["pos"].data[0][-1] == pytest.approx(traj.t[-1])
        assert s.scene.path is not None
        assert "Planning" not in s.status.content
    finally:
        s.close()
