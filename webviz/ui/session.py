"""One browser tab: its state (``state.State``), scene (``scene.Scene``), panels (``panels``)
and two threads (``worker``), wired together.

Every user event lands in a method here that reads widgets, calls one back-end function
(``model.compute``, an IK, a state action) and writes widgets. Planning runs on the session's
own worker thread and coalesces (latest wins); the release of a drag asks for one more, full
plan. Playback only indexes the stored trajectory. viser runs callbacks on a shared 32-thread
pool, so the state is guarded by one lock per session.
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager

import numpy as np
import viser

from ..arm import Arm, load_arm
from ..errors import WebvizError, counted
from ..files import csv_bytes, npz_bytes, ros_yaml_bytes, sidecar_bytes
from ..kinematics import fk
from . import client, model
from .panels.arm import ArmPanel, current_choice
from .panels.compare import ComparePanel
from .panels.plots import PlotsPanel
from .panels.trajectory import EXPORTS, START, TrajectoryPanel
from .panels.waypoints import WaypointsPanel
from .scene import BAD_RED, IK_BLUE, Scene
from .state import State
from .worker import Planner, Player

BUSY_AFTER = 0.15  # s: a plan taking longer shows the busy bar
GUI_FIRST = 0.1  # s: at most this long the scene waits for the GUI's batch (see _gui_first)
READOUT_EVERY = 0.2  # s: the text readouts during playback (the cursor moves every frame)
SLIDER_EVERY = 0.25  # s: the time slider during playback (each move re-renders the panel)


class Session:
    """The state and widgets of one browser tab (``target``: a ClientHandle, or for headless
    tests the server itself). ``notify(title, body)`` and ``download(name, bytes)`` reach
    this tab only."""

    def __init__(self, target, arm: Arm, *, notify, download):
        self.target = target
        self.gui = target.gui
        self.notify, self.download = notify, download
        self.lock = threading.RLock()
        self.state = State(arm)
        self.errors: list[str] = []  # every notification sent, newest last (tests read it)
        self.frames = 0  # playback frames drawn
        self._readout_at = 0.0  # when the text readouts were last written (time.monotonic)
        self._slider_at = 0.0  # when the time slider was last moved by playback
        self._by_hand = False  # the arm shows a pose set by hand, not the trajectory's
        self._planning = None  # the plan under way (see _show_busy)
        self._scene_thread: threading.Thread | None = None  # sends a plan's scene after its GUI
        self._local = threading.local()  # see quiet
        self._closed = threading.Event()
        # A new tab's robot, panels, waypoints and first plan travel as one batch (viser's
        # atomic block), the first plan made here rather than on the planner's thread: the page
        # lays them out and draws them in the same frames. (Sent as they were written, the
        # first plan's plots could land behind the panels' first layout, 0.3-0.5 s later
        # under software WebGL.)
        with target.atomic():
            self.scene = Scene(
                target,
                arm,
                size=self.state.size,
                on_click=self.on_scene_click,
                on_drag=self.on_waypoint_drag,
                on_ik=self.solve_ik,
            )
            self._build_gui()
            self._refresh_waypoints()
            self._show_q()
            if self.scene.note:
                self._error("Meshes", self.scene.note)
            self.planner = Planner(
                self.replan_now,
                lambda exc: self._error("Unexpected error", f"{type(exc).__name__}: {exc}"),
                self._closed,
            )
            self.player = Player(self._tick, self._closed)
            try:
                self.replan_now(first=True)
            except Exception as exc:  # as on the planner's thread: said, and the tab goes on
                self.planner.on_error(exc)

    def _build_gui(self) -> None:
        """The controls in the main panel, docked left; the plots and limits in a panel docked
        right: both stay on screen beside the 3D view."""
        gui = self.gui
        gui.main_panel.dock_left()
        self.status = gui.add_markdown("Planning…")
        self.busy = gui.add_progress_bar(100.0, animated=True, visible=False)
        tabs = gui.add_tab_group()
        self.trajectory = TrajectoryPanel(
            gui, self, tabs.add_tab("Trajectory", viser.Icon.CHART_LINE)
        )
        self.waypoints = WaypointsPanel(gui, self, tabs.add_tab("Waypoints", viser.Icon.MAP_PIN))
        self.arm_panel = ArmPanel(gui, self, tabs.add_tab("Arm", viser.Icon.ROBOT))
        self.compare = ComparePanel(gui, self, tabs.add_tab("Compare", viser.Icon.LAYOUT_COLUMNS))
        self.plots = PlotsPanel(gui, self)
        self.limits = self.plots.limits
        gui.add_command(
            "Play / pause", description="the trajectory's playback", hotkey="space"
        ).on_trigger(lambda _: self.toggle_play())

    # ------------------------------------------------------------------ quiet writes

    @property
    def quiet(self) -> int:
        """> 0 while this thread writes widgets itself: the callbacks those writes trigger
        (synchronously, in this thread) stay silent. Per thread, so a user's event handled on
        another thread at the same moment is never mistaken for our own write."""
        return getattr(self._local, "quiet", 0)

    @contextmanager
    def silently(self):
        """Write widgets without their callbacks reacting (see quiet)."""
        self._local.quiet = self.quiet + 1
        try:
            yield
        finally:
            self._local.quiet = self.quiet - 1

    # ------------------------------------------------------------------ life cycle

    @property
    def arm(self) -> Arm:
        return self.state.arm

    def close(self) -> None:
        with self.lock:  # after this, no thread of ours writes to the tab
            self._closed.set()
        self.planner.wake()

    def wait_closed(self, timeout: float = 5.0) -> bool:
        """After close(): block until the planner and player threads have stopped."""
        end = time.monotonic() + timeout
        for thread in (self.planner._thread, self.player._thread):
            thread.join(max(0.0, end - time.monotonic()))
        return not any(t.is_alive() for t in (self.planner._thread, self.player._thread))

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until every requested plan is done and drawn (tests and benchmarks)."""
        end = time.monotonic() + timeout
        if not self.planner.wait_idle(timeout):
            return False
        thread = self._scene_thread
        if thread is not None:
            thread.join(max(0.0, end - time.monotonic()))
            return not thread.is_alive()
        return True

    def _error(self, title: str, body: str) -> None:
        body = counted(body)  # waypoints numbered from 1, as the list shows them
        self.errors.append(f"{title}: {body}")
        if self._closed.is_set():  # the tab is gone: nobody to tell
            return
        try:
            self.notify(title, body)
        except Exception:  # a tab that just closed cannot be told
            pass

    # ------------------------------------------------------------------ planning

    def changed(self) -> None:
        if not self.quiet:
            self.request_replan()

    def request_replan(self) -> None:
        self.planner.request()

    def on_space(self) -> None:
        """Joint <-> task space: keep each space's limits, relabel the units."""
        with self.lock:
            st = self.state
            old, new = st.space, self.trajectory.space.value
            if old == new:
                return
            st.limits[old] = self.trajectory.limits(old)
            st.space = new
            with self.silently():
                self.trajectory.set_limits(new, st.limits[new], st.arm)
        self.request_replan()

    def replan_now(self, first: bool = False) -> model.Outcome | None:
        """Plan the current waypoints with the current settings and show the result.

        On failure the previous trajectory stays on screen and the user gets a notification.
        ``first``: the tab's first plan, sent with the tab's panels and scene (nothing is on
        screen yet for its GUI to overtake: see ``_gui_first``).
        """
        served = self.planner.requested  # a request after this one supersedes the compare
        self._planning = token = object()
        busy = threading.Timer(BUSY_AFTER, self._show_busy, (token,))
        busy.daemon = True
        busy.start()
        try:
            with self.lock:
                arm = self.state.arm
                points, kind, q_start = self._plan_input()
                try:
                    settings = self.trajectory.settings(arm)
                except WebvizError as exc:  # a value refused at the edge: its widget is reset
                    busy.cancel()
                    self._error("Refused", str(exc))
                    self.request_replan()  # with the widget's good value again
                    return None
            outcome = model.compute(arm, points, settings, q_start=q_start, kind=kind)
        except WebvizError as exc:
            busy.cancel()
            self._error("Cannot plan", str(exc))
            with self.lock:
                self._show_stale(counted(str(exc)))
            return None
        finally:
            busy.cancel()
            self._planning = None
        with self.lock:
            if self._closed.is_set() or arm is not self.state.arm:  # gone, or another robot
                return None
            st = self.state
            st.outcome = outcome
            st.stale = ""
            st.play_t = min(st.play_t, outcome.traj.duration)
            self._show_outcome(outcome, settings)
            methods = self.compare.methods()
        if first:
            self._show_outcome_scene(outcome)
        else:
            self._gui_first(outcome)

        def progress(k: int, n: int) -> None:
            with self.lock:
                if not self._closed.is_set() and arm is self.state.arm:
                    self.compare.progress(k, n)

        rows = model.compare(
            arm,
            points,
            settings,
            methods,
            q_start=q_start,
            known=outcome,
            kind=kind,
            stop=lambda: self._closed.is_set() or self.planner.requested > served,
            progress=progress,
        )
        with self.lock:
            if self._closed.is_set() or arm is not self.state.arm:
                return None
            if rows is None:  # superseded: the next job plans the newer request's rows
                self.compare.done()
                return outcome
            self.state.compared = rows
            with self.target.atomic():
                self.compare.show(rows)
                self.scene.draw_compare(rows)
        return outcome

    def _plan_input(self) -> tuple[np.ndarray, str, np.ndarray]:
        """(waypoints, their kind, q_start) for the planner, from the state and the start
        pose chosen: the Arm tab's pose, the ready pose, or the Arm tab's pose as the motion's
        first point too."""
        st = self.state
        start = self.trajectory.start.value
        q_start = model.start_pose(st.arm) if start == START[1] else st.q.copy()
        points = np.array(st.waypoints, dtype=float)
        if st.kind == "joint" and len(points) and start != START[2]:
            q_start = points[0].copy()  # joint waypoints: the motion starts at the first one
        if start == START[2]:
            first = st.q if st.kind == "joint" else fk(st.arm, st.q)[:3, 3]
            points = np.vstack(
                [np.asarray(first, dtype=float)[None], points.reshape(len(points), -1)]
            )
        return points, st.kind, q_start

    def _show_busy(self, token) -> None:
        """A plan taking longer than BUSY_AFTER: say so (the page never waits for it)."""
        with self.lock:
            if self._closed.is_set() or self._planning is not token:  # (done meanwhile)
                return
            self.busy.visible = True

    def _show_outcome(self, outcome: model.Outcome, settings: model.Settings) -> None:
        """The new plan's panels: status, controls, plots, limits (GUI messages only; the
        scene follows in ``_show_outcome_scene``, see ``_gui_first``)."""
        with self.silently():
            with self.target.atomic():
                self.busy.visible = False
                self.status.content = model.summary_text(outcome)
                self.trajectory.show(outcome, settings, self.state.play_t)
                self.plots.show(outcome)

    def _show_outcome_scene(self, outcome: model.Outcome) -> None:
        """The new plan in the 3D scene, if it is still the current one: its path, and the
        arm at the playback time."""
        with self.lock:
            if self._closed.is_set() or self.state.outcome is not outcome:  # superseded
                return
            try:
                with self.silently():
                    with self.target.atomic():
                        self.scene.draw_path(outcome.traj)
                        if not self._by_hand:  # the arm posed by hand stays where it was put
                            self._show_time(self.state.play_t, force=True)
            except Exception:  # the tab closed under us
                pass

    def _gui_first(self, outcome: model.Outcome) -> None:
        """Send the plan's GUI messages on their own, then its scene messages in a later batch.

        The page applies a batch that holds a scene message in its next 3D frame, after
        rendering (50-150 ms under software WebGL); a batch of GUI messages only, at once.
        viser groups what is written within one send window (1/60 s) into one batch: flush,
        and write the scene (on a thread of its own: the planner goes on) once viser has taken
        the GUI messages into a batch, so that the plots reach the page before the path and
        the arm, not behind their frame. Measured: edit -> plots in the browser p50 123-177 ms
        -> 45-50 ms (``bench --only app``)."""
        try:
            sent = client.sent_check(self.target)
            self.target.flush()
        except Exception:  # the tab closed under us
            return

        if sent is None:  # (viser's buffer not found: the pause alone)
            sent = lambda: False  # noqa: E731

        def scene() -> None:
            end = time.monotonic() + GUI_FIRST
            while not sent() and time.monotonic() < end:
                time.sleep(0.002)
            self._show_outcome_scene(outcome)

        thread = threading.Thread(target=scene, daemon=True, name="webviz-scene")
        self._scene_thread = thread
        thread.start()

    def _show_stale(self, reason: str) -> None:
        """No plan for what the controls say: the reason stays on screen (not only in a
        notification), and the last good plan, if any, is greyed and named as such."""
        st = self.state
        st.stale = reason
        with self.silently():
            with self.target.atomic():
                self.busy.visible = False
                if st.outcome is None:
                    self.status.content = f"⚠ **Not planned**: {reason}"
                    return
                traj = st.outcome.traj
                self.status.content = (
                    f"⚠ **Not planned**: {reason}  \nShown greyed: the last good plan "
                    f"({traj.method}, {traj.space} space, {traj.duration:.3f} s)."
                )
                self.plots.show(st.outcome, stale=reason)
                self.scene.draw_path(traj, stale=True)
                self.compare.mark_stale(reason)

    # ------------------------------------------------------------------ waypoints

    def on_scene_click(self, origin, direction) -> None:
        """A click on a waypoint's ball selects it (the gizmo moves there); elsewhere, with
        *Add by clicking*, it adds a waypoint where the ray meets the plane z = the plane
        height."""
        with self.lock:
            hit = self.scene.pick(origin, direction)
        if hit is not None:
            self.select(str(hit + 1))
            return
        if not self.waypoints.click.value:
            return
        try:
            p = self.state.click_point(origin, direction, float(self.waypoints.plane.value))
        except WebvizError as exc:
            self._error("Too far", str(exc))
            return
        if p is not None:
            self.add_waypoint(p)

    def add_waypoint(self, p) -> None:
        """A waypoint at tool position p (m); to a joint set, the IK nearest the last one."""
        try:
            with self.lock:
                self.state.add(p)
                self._refresh_waypoints()
        except WebvizError as exc:
            self._error("Waypoint not added", str(exc))
            return
        self.request_replan()

    def on_waypoint_drag(self, i: int, position, phase: str) -> None:
        """A waypoint's gizmo moves (the whole drag is one undo step); the release refreshes
        the list and the flags, and snaps a joint waypoint that could not follow back."""
        with self.lock:
            try:
                moved = self.state.drag(i, position, phase)
            except WebvizError as exc:
                self._error("Unreachable", str(exc))
                moved = False
            if phase == "end":
                self._refresh_waypoints()
            elif moved:  # (a moved waypoint is the selected one: state.drag selects it)
                with self.silently():
                    self.waypoints.show_entry(self.state.entry_fields(), self.state.entry_texts())
        if moved or phase == "end":
            self.request_replan()

    def edit_waypoints(self, action: str) -> None:
        with self.lock:
            self.state.edit(action)
            self._refresh_waypoints()
        self.request_replan()

    def select(self, value: str) -> None:
        """Waypoint ``value`` (counted from 1, as the list shows) is the selected one: its
        values in the entry, the gizmo on it."""
        with self.lock:
            self.state.select(value)
            self.scene.select(self.state.selected)
            with self.silently():
                if self.waypoints.pick.value != str(self.state.selected + 1):
                    self.waypoints.pick.value = str(self.state.selected + 1)
                self.waypoints.show_entry(self.state.entry_fields(), self.state.entry_texts())

    def enter_waypoint(self) -> None:
        """The entry's values become the selected waypoint; refused values leave it as it was
        (and the entry shows it again)."""
        with self.lock:
            try:
                changed = self.state.enter(self.waypoints.entry_texts())
            except WebvizError as exc:
                self._error("Waypoint not changed", str(exc))
                changed = False
            if changed:
                self._refresh_waypoints()
            else:
                with self.silently():
                    self.waypoints.show_entry(self.state.entry_fields(), self.state.entry_texts())
        if changed:
            self.request_replan()

    def undo(self) -> None:
        with self.lock:
            if not self.state.undo():
                return
            self._refresh_waypoints()
        self.request_replan()

    def redo(self) -> None:
        with self.lock:
            if not self.state.redo():
                return
            self._refresh_waypoints()
        self.request_replan()

    def _refresh_waypoints(self) -> None:
        st = self.state
        notes = st.notes()
        self.scene.set_waypoints(st.positions(), [not n for n in notes], st.selected)
        with self.silently():
            self.waypoints.show(st.view(notes))

    def upload(self, name: str, content: bytes) -> None:
        try:
            with self.lock:
                what = self.state.load(name, content)
                self._refresh_waypoints()
        except WebvizError as exc:
            self._error("Upload refused", str(exc))
            return
        self._ok("Waypoints loaded", what)
        self.request_replan()

    def _ok(self, title: str, body: str) -> None:
        """A notification that something worked (green)."""
        if self._closed.is_set():
            return
        try:
            self.notify(title, body, color="green")
        except Exception:  # a tab that just closed cannot be told
            pass

    def save_waypoints(self) -> None:
        with self.lock:
            data = self.state.waypoint_file()
        self.download("waypoints.yml", data)

    def export(self) -> None:
        """Download the trajectory in the format chosen: the bytes ``webviz plan --out`` (or
        ``webviz replay``) writes for it."""
        with self.lock:
            outcome, stale = self.state.outcome, self.state.stale
            choice = self.trajectory.export_format.value
        if outcome is None:
            self._error("Nothing to export", "plan a trajectory first")
            return
        if stale:
            self._error("Exporting the last good plan", f"not the current settings: {stale}")
        traj = outcome.traj
        names = EXPORTS[choice]
        if names[0].endswith(".csv"):
            self.download(names[0], csv_bytes(traj))
            self.download(names[1], sidecar_bytes(traj))
        elif names[0].endswith(".yaml"):
            self.download(names[0], ros_yaml_bytes(traj))
        elif names[0].endswith(".npz"):
            self.download(names[0], npz_bytes(traj))
        else:
            from ..replay import replay_html

            self.download(names[0], replay_html(traj).encode("utf-8"))

    # ------------------------------------------------------------------ playback

    def toggle_play(self) -> None:
        with self.lock:
            st = self.state
            if st.outcome is None:
                return
            st.playing = not st.playing
            self._by_hand = False
            if st.playing and st.play_t >= st.outcome.traj.duration:
                st.play_t = 0.0
            self.trajectory.playing(st.playing)
            if not st.playing:
                self._show_time(st.play_t, force=True)
                with self.silently():
                    self.trajectory.time.value = min(st.play_t, self.trajectory.time.max)

    def stop_playing(self) -> None:
        """Playback stops (the arm is posed by hand): the button says Play again."""
        st = self.state
        if st.playing:
            st.playing = False
            self.trajectory.playing(False)

    def seek(self, t: float) -> None:
        with self.lock:
            self._by_hand = False
            self.state.play_t = float(t)
            self._show_time(self.state.play_t, force=True)

    def _show_time(self, t: float, force: bool = False) -> None:
        """Pose the arm at time t of the stored trajectory (nearest sample) and move the plots'
        cursor there; the text readouts and the joint sliders follow at most every
        READOUT_EVERY s during playback, and at once otherwise (``force``)."""
        st = self.state
        if st.outcome is None:
            return
        traj = st.outcome.traj
        i = st.sample_at(t)
        st.shown = np.array(traj.q[i])
        self.scene.show_q(traj.q[i], marker=True)
        self.plots.time(traj.t[i])
        self.frames += 1
        now = time.monotonic()
        if not force and now - self._readout_at < READOUT_EVERY:
            return
        self._readout_at = now
        k = model.axis_scales(traj)
        with self.target.atomic():
            fmt = "{:.1f}" if traj.space == "joint" else "{:.3f}"
            values = ", ".join(
                f"{n} {fmt.format(round(v * s, 3) + 0.0)}"
                for n, v, s in zip(traj.axis_names, traj.pos[i], k)
            )
            values += f" {model.units(traj.space, 'pos', traj.arm)}"
            text = f"t = {traj.t[i]:.3f} s of {traj.duration:.3f} s: {values}"
            self.trajectory.readout.content = text
            self.plots.readout.content = text
            if force or not st.playing:
                with self.silently():
                    self.arm_panel.set_joints(st.shown)
                    self.arm_panel.show_pose(st.arm, st.shown)

    def _tick(self, dt: float) -> bool:
        with self.lock:
            if self._closed.is_set():
                return False
            st = self.state
            if not st.playing or st.outcome is None:
                return True
            if not st.advance(dt, float(self.trajectory.speed.value), self.trajectory.loop.value):
                self.trajectory.playing(False)
            try:
                self._show_time(st.play_t, force=not st.playing)
                now = time.monotonic()
                if not st.playing or now - self._slider_at >= SLIDER_EVERY:
                    self._slider_at = now
                    with self.silently():
                        self.trajectory.time.value = min(st.play_t, self.trajectory.time.max)
            except Exception:  # the tab closed under us
                return False
        return True

    # ------------------------------------------------------------------ the robot

    def switch_robot(self, choice: str) -> None:
        """Another robot: the scene, the sliders, the limits and the waypoints start afresh;
        the planner keeps running. A robot that cannot be loaded leaves the current one."""
        try:
            arm = load_arm(choice)
        except WebvizError as exc:
            self._error("Cannot load the robot", str(exc))
            with self.silently():
                self.arm_panel.robot.value = current_choice(self.state.arm)
            return
        with self.lock:
            old = self.state.arm
            try:
                self.scene.set_robot(
                    arm, 2.0 * float(np.linalg.norm(fk(arm, model.start_pose(arm))[:3, 3]))
                )
            except WebvizError as exc:
                self._error("Cannot draw the robot", str(exc))
                self.scene.set_robot(old, self.state.size)
                with self.silently():
                    self.arm_panel.robot.value = current_choice(old)
                return
            self.state.set_arm(arm)
            self.state.space = self.trajectory.space.value
            self.scene.clear_paths()
            with self.silently():
                self.arm_panel.build_joints(arm)
                self.arm_panel.set_joints(self.state.q)
                self.arm_panel.ik.value = False
                self.trajectory.set_arm(arm)
                self.trajectory.set_limits(
                    self.state.space, self.state.limits[self.state.space], arm
                )
                self.waypoints.set_height(float(np.mean([p[2] for p in self.state.waypoints])))
            self.scene.place_ik(np.eye(4), False)
            self._refresh_waypoints()
            self._show_q()
            if self.scene.note:
                self._error("Meshes", self.scene.note)
        self.request_replan()

    def _show_q(self) -> None:
        self.state.shown = self.state.q.copy()
        self.scene.show_q(self.state.q)
        self.arm_panel.show_pose(self.state.arm, self.state.q)

    def _posed(self, q) -> None:
        """The arm posed by hand at q (sliders, jog, IK): playback stops, the sliders show q,
        and a plan that starts from the Arm tab's pose is planned again."""
        st = self.state
        self.stop_playing()
        self._by_hand = True
        st.q = np.array(q, dtype=float)
        self._show_q()
        with self.silently():
            self.arm_panel.set_joints(st.q)
        if self.trajectory.start.value != START[1]:
            self.request_replan()

    def on_joint_sliders(self) -> None:
        with self.lock:
            q, refused = self.arm_panel.joint_values_checked()
            if refused:
                self._error("Out of range", refused)
            self._posed(q)

    def jog(self, direction: str, step: float = 0.01) -> None:
        """Move the tool 1 cm along a base axis by resolved rate, from the pose on screen; say
        when it stops short."""
        with self.lock:
            q, moved = model.jog(self.state.arm, self.state.shown, direction, step)
            self._posed(q)
            if moved < 0.9 * step:
                self.arm_panel.pose.content += (
                    f"  \nJog stopped short ({1000 * moved:.1f} mm of {1000 * step:.0f}): a "
                    "singularity or a joint limit."
                )

    def use_tool_position(self) -> None:
        """A waypoint where the arm is shown: its tool position, or its joints in a joint set."""
        with self.lock:
            self.state.add_configuration(self.state.shown)
            self._refresh_waypoints()
        self.request_replan()

    def on_ik_toggle(self) -> None:
        with self.lock:
            on = self.arm_panel.ik.value
            self.scene.place_ik(fk(self.state.arm, self.state.shown), on)

    def solve_ik(self) -> None:
        """Solve for the gizmo's pose; show the arm there, or say why not."""
        with self.lock:
            if not self.arm_panel.ik.value:
                return
            arm, panel = self.state.arm, self.arm_panel
            T = self.scene.ik_target()
            ref = self.state.shown
            sols, kind = model.ik_solutions(arm, T, ref, panel.numeric.value)
            with self.silently():
                keep = panel.show_solutions(sols)
            if len(sols) == 0:
                self.scene.ik_ball.color = BAD_RED
                panel.ik_note.content = (
                    "✗ **unreachable**: "
                    + model.why_unreachable(arm, T)
                    + " The arm stays where it was."
                )
                return
            self.scene.ik_ball.color = IK_BLUE
            if keep == "nearest":
                d = np.abs((sols - ref + np.pi) % (2 * np.pi) - np.pi).sum(axis=1)
                q = sols[int(np.argmin(d))]
            else:
                q = sols[int(keep.split(":")[0]) - 1]
            panel.ik_note.content = f"{len(sols)} {kind} solution(s)"
            self._posed(q)
