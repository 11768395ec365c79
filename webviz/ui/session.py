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
from contextlib import contextmanager

import numpy as np
import viser

from ..arm import Arm, load_arm
from ..errors import WebvizError
from ..files import csv_bytes, sidecar_bytes
from ..kinematics import fk
from . import model
from .panels.arm import ArmPanel, current_choice
from .panels.compare import ComparePanel
from .panels.limits import LimitsPanel
from .panels.plots import PlotsPanel
from .panels.trajectory import TrajectoryPanel
from .panels.waypoints import WaypointsPanel
from .scene import BAD_RED, IK_BLUE, Scene
from .state import State
from .worker import Planner, Player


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
        self._local = threading.local()  # see quiet
        self._closed = threading.Event()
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
        self.request_replan()

    def _build_gui(self) -> None:
        gui = self.gui
        self.status = gui.add_markdown("Planning…")
        tabs = gui.add_tab_group()
        self.trajectory = TrajectoryPanel(
            gui, self, tabs.add_tab("Trajectory", viser.Icon.CHART_LINE)
        )
        self.waypoints = WaypointsPanel(gui, self, tabs.add_tab("Waypoints", viser.Icon.MAP_PIN))
        self.arm_panel = ArmPanel(gui, self, tabs.add_tab("Arm", viser.Icon.ROBOT))
        self.plots = PlotsPanel(gui, self, tabs.add_tab("Plots", viser.Icon.CHART_DOTS))
        self.limits = LimitsPanel(gui, self, tabs.add_tab("Limits", viser.Icon.ALERT_TRIANGLE))
        self.compare = ComparePanel(gui, self, tabs.add_tab("Compare", viser.Icon.LAYOUT_COLUMNS))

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

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until every requested plan is done (tests and benchmarks)."""
        return self.planner.wait_idle(timeout)

    def _error(self, title: str, body: str) -> None:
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

    def replan_now(self) -> model.Outcome | None:
        """Plan the current waypoints with the current settings and show the result.

        On failure the previous trajectory stays on screen and the user gets a notification.
        """
        with self.lock:
            arm = self.state.arm
            settings = self.trajectory.settings(arm)
            points = np.array(self.state.waypoints)
            kind = self.state.kind
            q_start = self.state.q.copy()
        try:
            outcome = model.compute(arm, points, settings, q_start=q_start, kind=kind)
        except WebvizError as exc:
            self._error("Cannot plan", str(exc))
            return None
        with self.lock:
            if self._closed.is_set() or arm is not self.state.arm:  # gone, or another robot
                return None
            st = self.state
            st.outcome = outcome
            st.play_t = min(st.play_t, outcome.traj.duration)
            self._show_outcome(outcome, settings)
            methods = self.compare.methods()
        rows = model.compare(
            arm, points, settings, methods, q_start=q_start, known=outcome, kind=kind
        )
        with self.lock:
            if self._closed.is_set() or arm is not self.state.arm:
                return None
            self.state.compared = rows
            with self.target.atomic():
                self.compare.show(rows)
                self.scene.draw_compare(rows)
        return outcome

    def _show_outcome(self, outcome: model.Outcome, settings: model.Settings) -> None:
        with self.silently():
            with self.target.atomic():
                self.status.content = model.summary_text(outcome)
                self.trajectory.show(outcome, settings, self.state.play_t)
                self.plots.show(outcome)
                self.limits.show(outcome)
                self.scene.draw_path(outcome.traj)
                self._show_time(self.state.play_t)

    # ------------------------------------------------------------------ waypoints

    def on_scene_click(self, origin, direction) -> None:
        """A click adds a waypoint where the ray meets the plane z = the plane height."""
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
        with self.lock:
            self.state.add(p)
            self._refresh_waypoints()
        self.request_replan()

    def on_waypoint_drag(self, i: int, position, phase: str) -> None:
        with self.lock:
            if not self.state.move(i, position):
                return
            if phase == "end":
                self._refresh_waypoints()  # reachability flags and the list
        self.request_replan()

    def edit_waypoints(self, action: str) -> None:
        with self.lock:
            self.state.edit(action)
            self._refresh_waypoints()
        self.request_replan()

    def select(self, value: str) -> None:
        with self.lock:
            self.state.select(value)

    def _refresh_waypoints(self) -> None:
        st = self.state
        flags = st.flags()
        self.scene.set_waypoints(st.waypoints, flags)
        with self.silently():
            self.waypoints.show(st.waypoints, flags, st.selected)

    def upload(self, name: str, content: bytes) -> None:
        try:
            with self.lock:
                self.state.load(name, content)
                self._refresh_waypoints()
        except WebvizError as exc:
            self._error("Upload refused", str(exc))
            return
        self.request_replan()

    def save_waypoints(self) -> None:
        with self.lock:
            data = self.state.waypoint_file()
        self.download("waypoints.yml", data)

    def export(self) -> None:
        with self.lock:
            outcome = self.state.outcome
        if outcome is None:
            self._error("Nothing to export", "plan a trajectory first")
            return
        self.download("trajectory.csv", csv_bytes(outcome.traj))
        self.download("trajectory.json", sidecar_bytes(outcome.traj))

    # ------------------------------------------------------------------ playback

    def toggle_play(self) -> None:
        with self.lock:
            st = self.state
            if st.outcome is None:
                return
            st.playing = not st.playing
            if st.playing and st.play_t >= st.outcome.traj.duration:
                st.play_t = 0.0
            self.trajectory.playing(st.playing)

    def seek(self, t: float) -> None:
        with self.lock:
            self.state.play_t = float(t)
            self._show_time(self.state.play_t)

    def _show_time(self, t: float) -> None:
        """Pose the arm at time t of the stored trajectory (nearest sample)."""
        st = self.state
        if st.outcome is None:
            return
        traj = st.outcome.traj
        i = st.sample_at(t)
        k = model.axis_scales(traj)
        self.scene.show_q(traj.q[i], marker=True)
        with self.target.atomic():
            fmt = "{:.1f}" if traj.space == "joint" else "{:.3f}"
            values = ", ".join(
                f"{n} {fmt.format(v * s + 0.0)}" for n, v, s in zip(traj.axis_names, traj.pos[i], k)
            )
            values += f" {model.units(traj.space, 'pos', traj.arm)}"
            text = f"t = {traj.t[i]:.3f} s of {traj.duration:.3f} s: {values}"
            self.trajectory.readout.content = text
            self.plots.readout.content = text
        self.frames += 1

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
                self._show_time(st.play_t)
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
        self.scene.show_q(self.state.q)
        self.arm_panel.show_pose(self.state.arm, self.state.q)

    def on_joint_sliders(self) -> None:
        with self.lock:
            self.state.playing = False
            self.state.q = self.arm_panel.joint_values()
            self._show_q()

    def jog(self, direction: str, step: float = 0.01) -> None:
        """Move the tool 1 cm along a base axis by resolved rate; say when it stops short."""
        with self.lock:
            self.state.playing = False
            q, moved = model.jog(self.state.arm, self.state.q, direction, step)
            self.state.q = q
            self._show_q()
            with self.silently():
                self.arm_panel.set_joints(q)
            if moved < 0.9 * step:
                self.arm_panel.pose.content += (
                    f"  \nJog stopped short ({1000 * moved:.1f} mm of {1000 * step:.0f}): a "
                    "singularity or a joint limit."
                )

    def use_tool_position(self) -> None:
        self.add_waypoint(fk(self.state.arm, self.state.q)[:3, 3])

    def on_ik_toggle(self) -> None:
        with self.lock:
            on = self.arm_panel.ik.value
            self.scene.place_ik(fk(self.state.arm, self.state.q), on)

    def solve_ik(self) -> None:
        """Solve for the gizmo's pose; show the arm there, or say why not."""
        with self.lock:
            if not self.arm_panel.ik.value:
                return
            arm, panel = self.state.arm, self.arm_panel
            T = self.scene.ik_target()
            sols, kind = model.ik_solutions(arm, T, self.state.q, panel.numeric.value)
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
                d = np.abs((sols - self.state.q + np.pi) % (2 * np.pi) - np.pi).sum(axis=1)
                q = sols[int(np.argmin(d))]
            else:
                q = sols[int(keep.split(":")[0]) - 1]
            self.state.q = q
            panel.ik_note.content = f"{len(sols)} {kind} solution(s)"
            self._show_q()
            with self.silently():
                panel.set_joints(q)
