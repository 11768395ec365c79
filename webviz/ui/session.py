"""One browser tab: its own waypoints, settings, trajectory, playback, scene and panels.

Everything a user changes lands in a callback that reads widgets, calls one back-end function
(``model.compute``, ``ik``, ``fk``) and writes widgets. Planning runs on the session's own
worker thread and coalesces: while a waypoint is dragged, requests pile up and only the
newest is planned (latest wins); the release asks for one more, full plan. Playback only
indexes the stored trajectory. viser runs callbacks on a shared 32-thread pool, so the state
is guarded by one lock per session.
"""

from __future__ import annotations

import math
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import viser
import viser.uplot as uplot
from viser.extras import ViserUrdf

from ..arm import Arm
from ..errors import WebvizError
from ..files import csv_bytes, parse_waypoints, sidecar_bytes, waypoints_text
from ..kinematics import fk, ik, ik_numeric, resolved_rate, tool_pose, tool_target
from ..laws import METHODS
from . import model

DEG = 180.0 / math.pi
START_WAYPOINTS = ((0.15, 0.15, 0.35), (0.16, -0.05, 0.25), (0.16, 0.05, 0.25))
FPS = 40.0  # playback frame rate (frames per second)
PATH_ORANGE, PATH_RED = (250, 140, 20), (214, 39, 40)  # the tool path, and where it breaks a limit


def _wxyz_from_matrix(R: np.ndarray) -> np.ndarray:
    return viser.transforms.SO3.from_matrix(R).wxyz


class Session:
    """The state and widgets of one browser tab (``target``: a ClientHandle, or for headless
    tests the server itself). ``notify(title, body)`` and ``download(name, bytes)`` reach
    this tab only."""

    def __init__(self, target, arm: Arm, *, notify, download):
        self.target = target
        self.arm = arm
        self.gui, self.scene = target.gui, target.scene
        self.notify, self.download = notify, download
        self.lock = threading.RLock()
        self.waypoints: list[np.ndarray] = [np.array(p) for p in START_WAYPOINTS]
        self.selected = 0
        self.outcome: model.Outcome | None = None
        self.q = np.zeros(arm.dof)  # the arm as shown when not playing
        self.play_t = 0.0
        self.playing = False
        self.errors: list[str] = []  # every notification sent, newest last (tests read it)
        self.frames = 0  # playback frames drawn
        self._local = threading.local()  # see _quiet
        self._closed = threading.Event()
        self._requested = 0
        self._planned = 0
        self._cv = threading.Condition()
        self._limits = {s: model.default_limits(arm, s) for s in ("joint", "task")}
        self._space = "joint"
        self._wp_handles: list = []
        self._build_scene()
        self._build_gui()
        self._rebuild_waypoints()
        self._worker = threading.Thread(target=self._plan_loop, daemon=True, name="webviz-plan")
        self._worker.start()
        self._player = threading.Thread(target=self._play_loop, daemon=True, name="webviz-play")
        self._player.start()
        self.request_replan()

    @property
    def _quiet(self) -> int:
        """> 0 while this thread writes widgets itself: the callbacks those writes trigger
        (synchronously, in this thread) stay silent. Per thread, so a user's event handled on
        another thread at the same moment is never mistaken for our own write."""
        return getattr(self._local, "quiet", 0)

    @_quiet.setter
    def _quiet(self, value: int) -> None:
        self._local.quiet = value

    @contextmanager
    def _silently(self):
        """Write widgets without their callbacks reacting (see _quiet)."""
        self._quiet += 1
        try:
            yield
        finally:
            self._quiet -= 1

    # ------------------------------------------------------------------ life cycle

    def close(self) -> None:
        with self.lock:  # after this, no thread of ours writes to the tab
            self._closed.set()
        with self._cv:
            self._cv.notify_all()

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until every requested plan is done (tests and benchmarks)."""
        end = time.monotonic() + timeout
        with self._cv:
            while self._planned < self._requested:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cv.wait(left)
        return True

    # ------------------------------------------------------------------ scene

    def _build_scene(self) -> None:
        sc = self.scene
        sc.set_up_direction("+z")
        sc.add_grid("/ground", width=1.2, height=1.2, cell_size=0.05, section_size=0.25,
                    plane="xy")
        sc.add_frame("/robot", show_axes=False)
        self.urdf = ViserUrdf(self.target, Path(self.arm.urdf_path), root_node_name="/robot")
        self.tool_frame = sc.add_frame("/tool_frame", axes_length=0.05, axes_radius=0.003)
        self.now_marker = sc.add_icosphere("/now", radius=0.008, color=(255, 200, 0),
                                           visible=False)
        self.path_handle = None
        self.ik_gizmo = sc.add_transform_controls("/ik_target", scale=0.12, visible=False)
        self.ik_ball = sc.add_icosphere("/ik_target/ball", radius=0.012, color=(60, 140, 255))
        self.ik_gizmo.on_update(lambda _: self.solve_ik())

        @sc.on_click()
        def _(event) -> None:
            self.on_scene_click(event.ray_origin, event.ray_direction)

        self._show_q(self.q)

    def _show_q(self, q: np.ndarray) -> None:
        T = fk(self.arm, q)
        with self.target.atomic():
            self.urdf.update_cfg(np.asarray(q))
            self.tool_frame.position = T[:3, 3]
            self.tool_frame.wxyz = _wxyz_from_matrix(T[:3, :3])

    def _rebuild_waypoints(self) -> None:
        for h in self._wp_handles:
            h.remove()
        self._wp_handles = []
        flags = model.reachable(self.arm, np.array(self.waypoints)) if self.waypoints else []
        for i, (p, ok) in enumerate(zip(self.waypoints, flags)):
            g = self.scene.add_transform_controls(f"/waypoints/wp{i}", scale=0.05,
                                                  disable_rotations=True, position=p)
            color = (40, 170, 80) if ok else (220, 40, 40)
            self.scene.add_icosphere(f"/waypoints/wp{i}/ball", radius=0.01, color=color)
            self.scene.add_label(f"/waypoints/wp{i}/label", f"{i + 1}" + ("" if ok else " ✗"),
                                 position=(0.0, 0.0, 0.025))
            g.on_update(lambda event, i=i: self.on_waypoint_drag(i, event.target.position,
                                                                 event.phase))
            self._wp_handles.append(g)
        self._write_waypoint_list(flags)

    def _draw_path(self, traj) -> None:
        """The tool path, orange, and red where the motion breaks a limit."""
        tool = np.asarray(traj.tool)
        pts = np.stack([tool[:-1], tool[1:]], axis=1).astype(np.float32)
        bad = model.violation_mask(traj)
        colors = np.where((bad[:-1] | bad[1:])[:, None, None], np.array(PATH_RED, np.uint8),
                          np.array(PATH_ORANGE, np.uint8))
        colors = np.broadcast_to(colors, pts.shape).astype(np.uint8)
        self.path_handle = self.scene.add_line_segments(
            "/path", pts, colors=colors, thickness=3.0, thickness_units="screen")

    # ------------------------------------------------------------------ panels

    def _build_gui(self) -> None:
        gui = self.gui
        self.status = gui.add_markdown("Planning…")
        tabs = gui.add_tab_group()
        self._traj_tab(tabs.add_tab("Trajectory", viser.Icon.CHART_LINE))
        self._waypoint_tab(tabs.add_tab("Waypoints", viser.Icon.MAP_PIN))
        self._arm_tab(tabs.add_tab("Arm", viser.Icon.ROBOT))
        self._plots_tab(tabs.add_tab("Plots", viser.Icon.CHART_DOTS))
        self._limits_tab(tabs.add_tab("Limits", viser.Icon.ALERT_TRIANGLE))
        self._compare_tab(tabs.add_tab("Compare", viser.Icon.LAYOUT_COLUMNS))

    def _traj_tab(self, tab) -> None:
        gui = self.gui
        with tab:
            self.w_method = gui.add_dropdown("Method", METHODS, initial_value="quintic",
                                             hint="every method of webviz.METHODS")
            self.w_space = gui.add_dropdown("Space", ("joint", "task"), initial_value="joint",
                                            hint="interpolate joint angles, or the tool")
            self.w_via = gui.add_dropdown("At waypoints", ("stop", "pass"),
                                          initial_value="stop")
            self.w_fastest = gui.add_checkbox("As fast as limits allow", True)
            self.w_duration = gui.add_number("Duration (s)", 2.0, min=0.01, max=600.0,
                                             step=0.01, disabled=True)
            self.w_samples = gui.add_slider("Samples", 10, 5000, 10, 400)
            lim = self._limits["joint"]
            self.w_vel = gui.add_number("vmax (deg/s)", round(lim["vel"] * DEG, 3), min=1e-6)
            self.w_acc = gui.add_number("amax (deg/s²)", round(lim["acc"] * DEG, 3), min=1e-6)
            self.w_jerk = gui.add_number("jmax (deg/s³)", round(lim["jerk"] * DEG, 3),
                                         min=1e-6)
            self.w_auto_pitch = gui.add_checkbox("Tool pitch: automatic", True)
            self.w_pitch = gui.add_slider("Tool pitch (deg)", -180.0, 180.0, 1.0, 0.0,
                                          disabled=True)
            self.w_via_note = gui.add_markdown("")
            with gui.add_folder("Playback"):
                self.w_play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
                self.w_time = gui.add_slider("Time (s)", 0.0, 1.0, 0.001, 0.0)
                self.w_speed = gui.add_slider("Speed", 0.1, 2.0, 0.1, 1.0)
                self.w_loop = gui.add_checkbox("Loop", True)
                self.w_readout = gui.add_markdown("")
            self.w_export = gui.add_button("Download CSV + JSON", icon=viser.Icon.DOWNLOAD)
        for w in (self.w_method, self.w_via, self.w_samples, self.w_vel, self.w_acc,
                  self.w_jerk, self.w_duration, self.w_pitch):
            w.on_update(lambda _: self._changed())
        self.w_space.on_update(lambda _: self.on_space())
        self.w_fastest.on_update(lambda _: self._toggle(self.w_duration, self.w_fastest))
        self.w_auto_pitch.on_update(lambda _: self._toggle(self.w_pitch, self.w_auto_pitch))
        self.w_play.on_click(lambda _: self.toggle_play())
        self.w_time.on_update(lambda _: self._quiet or self.seek(self.w_time.value))
        self.w_export.on_click(lambda _: self.export())

    def _waypoint_tab(self, tab) -> None:
        gui = self.gui
        with tab:
            gui.add_markdown("Click in the scene to add a waypoint on the horizontal plane "
                             "at the height below; drag a waypoint's arrows to move it.")
            self.w_click = gui.add_checkbox("Add by clicking", True)
            self.w_plane = gui.add_slider("Click plane height (m)", 0.0, 0.5, 0.005, 0.25)
            self.w_list = gui.add_markdown("")
            self.w_pick = gui.add_dropdown("Selected", ("1",), initial_value="1")
            row = gui.add_button_group("Edit", ("Up", "Down", "Delete", "Clear all"))
            row.on_click(lambda e: self.edit_waypoints(e.target.value))
            self.w_upload = gui.add_upload_button("Upload waypoints (.yml/.json/.csv)",
                                                  icon=viser.Icon.UPLOAD)
            self.w_upload.on_upload(lambda e: self.upload(e.target.value.name,
                                                          e.target.value.content))
            self.w_save = gui.add_button("Download waypoints (.yml)", icon=viser.Icon.DOWNLOAD)
            self.w_save.on_click(lambda _: self.save_waypoints())
        self.w_pick.on_update(lambda _: self._quiet or self._select(self.w_pick.value))

    def _arm_tab(self, tab) -> None:
        gui = self.gui
        with tab:
            self.w_joints = []
            for name, (lo, hi) in zip(self.arm.joint_names, self.arm.limits):
                s = gui.add_slider(f"{name} (deg)", round(lo * DEG, 2), round(hi * DEG, 2),
                                   0.1, 0.0)
                s.on_update(lambda _: self._quiet or self.on_joint_sliders())
                self.w_joints.append(s)
            self.w_pose = gui.add_markdown("")
            jog = gui.add_button_group("Jog tool 1 cm", ("x-", "x+", "y-", "y+", "z-", "z+"))
            jog.on_click(lambda e: self.jog(e.target.value))
            self.w_ik = gui.add_checkbox("IK target gizmo", False)
            self.w_numeric = gui.add_checkbox("Numerical IK", False)
            self.w_branch = gui.add_dropdown("IK solution", ("nearest",),
                                             initial_value="nearest")
            self.w_ik_note = gui.add_markdown("")
            self.w_use = gui.add_button("Add the tool position as a waypoint")
        self.w_ik.on_update(lambda _: self.on_ik_toggle())
        self.w_numeric.on_update(lambda _: self.solve_ik())
        self.w_branch.on_update(lambda _: self._quiet or self.solve_ik())
        self.w_use.on_click(lambda _: self.add_waypoint(fk(self.arm, self.q)[:3, 3]))

    def _plots_tab(self, tab) -> None:
        self.plots = {}
        with tab:
            for q in model.QUANTITIES:
                self.plots[q] = self.gui.add_uplot(
                    data=(np.zeros(2), np.zeros(2)), series=(uplot.Series(label="t"),
                                                             uplot.Series(label="-")),
                    title=model.TITLES[q], scales={"x": {"time": False}}, aspect=1.6)
            self.w_plot_readout = self.gui.add_markdown("")

    def _limits_tab(self, tab) -> None:
        with tab:
            self.w_table = self.gui.add_html("")
            self.w_violations = self.gui.add_html("")
            self.w_limiting = self.gui.add_markdown("")

    def _compare_tab(self, tab) -> None:
        self.compared: list = []  # model.CompareRow, in METHODS order
        self._compare_paths: dict = {}
        with tab:
            self.gui.add_markdown("Compare methods on the current waypoints, space and "
                                  "limits; their tool paths are drawn in the scene.")
            self.w_compare = {}
            for m in METHODS:
                box = self.gui.add_checkbox(f"compare {m}", False)
                box.on_update(lambda _: self._quiet or self.request_replan())
                self.w_compare[m] = box
            self.w_compare_table = self.gui.add_html(model.compare_table([]))

    # ------------------------------------------------------------------ settings

    def settings(self) -> model.Settings:
        """Read the Trajectory panel (widgets in display units) into SI settings."""
        space = self.w_space.value
        k = model.display_scale(space)
        return model.Settings(
            method=self.w_method.value, space=space, via=self.w_via.value,
            fastest=self.w_fastest.value, duration=float(self.w_duration.value),
            samples=int(self.w_samples.value), vel=float(self.w_vel.value) / k,
            acc=float(self.w_acc.value) / k, jerk=float(self.w_jerk.value) / k,
            pitch=None if self.w_auto_pitch.value else math.radians(self.w_pitch.value))

    def _changed(self) -> None:
        if not self._quiet:
            self.request_replan()

    def _toggle(self, widget, auto) -> None:
        widget.disabled = auto.value
        self._changed()

    def on_space(self) -> None:
        """Joint <-> task space: keep each space's limits, relabel the units."""
        with self.lock:
            old, new = self._space, self.w_space.value
            if old == new:
                return
            k_old, k_new = model.display_scale(old), model.display_scale(new)
            self._limits[old] = {"vel": self.w_vel.value / k_old, "acc": self.w_acc.value / k_old,
                                 "jerk": self.w_jerk.value / k_old}
            self._space = new
            lim = self._limits[new]
            with self._silently():
                for w, q in ((self.w_vel, "vel"), (self.w_acc, "acc"), (self.w_jerk, "jerk")):
                    w.label = f"{q[0]}max ({model.units(new, q)})"
                    w.value = round(lim[q] * k_new, 6)
        self.request_replan()

    # ------------------------------------------------------------------ planning

    def request_replan(self) -> None:
        with self._cv:
            self._requested += 1
            self._cv.notify_all()

    def _plan_loop(self) -> None:
        while not self._closed.is_set():
            with self._cv:
                while self._planned >= self._requested and not self._closed.is_set():
                    self._cv.wait(0.5)
                target = self._requested
            if self._closed.is_set():
                return
            try:
                self.replan_now()
            except Exception as exc:  # the server must keep running whatever happens
                self._error("Unexpected error", f"{type(exc).__name__}: {exc}")
            with self._cv:
                self._planned = max(self._planned, target)
                self._cv.notify_all()

    def replan_now(self) -> model.Outcome | None:
        """Plan the current waypoints with the current settings and show the result.

        On failure the previous trajectory stays on screen and the user gets a notification.
        """
        with self.lock:
            settings = self.settings()
            points = np.array(self.waypoints)
            q_start = self.q.copy()
        try:
            outcome = model.compute(self.arm, points, settings, q_start=q_start)
        except WebvizError as exc:
            self._error("Cannot plan", str(exc))
            return None
        with self.lock:
            if self._closed.is_set():  # the tab went away while we planned
                return None
            self.outcome = outcome
            self.play_t = min(self.play_t, outcome.traj.duration)
            self._show_outcome(outcome, settings)
            methods = [m for m, box in self.w_compare.items() if box.value]
        rows = model.compare(self.arm, points, settings, methods, q_start=q_start,
                             known=outcome)
        with self.lock:
            if self._closed.is_set():
                return None
            self.compared = rows
            self._show_comparison(rows)
        return outcome

    def _show_comparison(self, rows) -> None:
        with self.target.atomic():
            self.w_compare_table.content = model.compare_table(rows)
            shown = set()
            for i, row in enumerate(rows):
                if row.outcome is None:
                    continue
                tool = np.asarray(row.outcome.traj.tool)
                pts = np.stack([tool[:-1], tool[1:]], axis=1).astype(np.float32)
                color = model.COMPARE_COLORS[i % len(model.COMPARE_COLORS)]
                rgb = tuple(int(color[k:k + 2], 16) for k in (1, 3, 5))
                self._compare_paths[row.method] = self.scene.add_line_segments(
                    f"/compare/{row.method}", pts, colors=rgb, thickness=2.0,
                    thickness_units="screen")
                shown.add(row.method)
            for method in list(self._compare_paths):
                if method not in shown:
                    self._compare_paths.pop(method).remove()

    def _show_outcome(self, outcome: model.Outcome, settings: model.Settings) -> None:
        traj = outcome.traj
        with self._silently():
            with self.target.atomic():
                self.status.content = model.summary_text(outcome)
                note = ""
                if outcome.via != settings.via:
                    note = f"{traj.method} offers only via = {outcome.via}"
                if settings.pitch is None and "pitch" in traj.options:
                    note += ("; " if note else "") + \
                        f"tool pitch {math.degrees(traj.options['pitch']):.0f} deg (automatic)"
                self.w_via_note.content = note
                self.w_time.max = max(traj.duration, 1e-3)
                self.w_time.step = max(traj.duration / 1000.0, 1e-4)
                self.w_time.value = min(self.play_t, self.w_time.max)
                for q, handle in self.plots.items():
                    handle.series = self._series(outcome.series[q], q)
                    handle.data = outcome.plots[q]
                    handle.title = f"{model.TITLES[q]} ({model.units(traj.space, q)})"
                self.w_table.content = model.limits_table(outcome)
                self.w_violations.content = model.violations_text(outcome)
                self.w_limiting.content = model.limiting_text(outcome)
                self._draw_path(traj)
                self._show_time(self.play_t)

    @staticmethod
    def _series(labels, quantity) -> tuple:
        out = [uplot.Series(label="t (s)")]
        for i, label in enumerate(labels):
            if label.endswith("limit"):
                out.append(uplot.Series(label=label, stroke="#999999", width=1, dash=(6, 4)))
            else:
                out.append(uplot.Series(label=label, stroke=model.PALETTE[i % 6], width=2))
        return tuple(out)

    def _error(self, title: str, body: str) -> None:
        self.errors.append(f"{title}: {body}")
        try:
            self.notify(title, body)
        except Exception:  # a tab that just closed cannot be told
            pass

    # ------------------------------------------------------------------ waypoints

    def on_scene_click(self, origin, direction) -> None:
        """A click adds a waypoint where the ray meets the plane z = the plane height."""
        if not self.w_click.value:
            return
        o, d = np.asarray(origin, float), np.asarray(direction, float)
        h = float(self.w_plane.value)
        if abs(d[2]) < 1e-9:
            return
        s = (h - o[2]) / d[2]
        if s <= 0:
            return
        p = o + s * d
        if np.hypot(p[0], p[1]) > 1.0:
            self._error("Too far", "click closer to the arm (within 1 m of its base)")
            return
        self.add_waypoint(p)

    def add_waypoint(self, p) -> None:
        with self.lock:
            self.waypoints.append(np.asarray(p, dtype=float).copy())
            self.selected = len(self.waypoints) - 1
            self._rebuild_waypoints()
        self.request_replan()

    def on_waypoint_drag(self, i: int, position, phase: str) -> None:
        with self.lock:
            if i >= len(self.waypoints):
                return
            self.waypoints[i] = np.asarray(position, dtype=float).copy()
            self.selected = i
            if phase == "end":
                self._rebuild_waypoints()  # reachability flags and the list
        self.request_replan()

    def edit_waypoints(self, action: str) -> None:
        with self.lock:
            n, i = len(self.waypoints), self.selected
            if action == "Clear all":
                self.waypoints = []
            elif n == 0:
                return
            elif action == "Delete":
                del self.waypoints[i]
                self.selected = max(0, min(i, len(self.waypoints) - 1))
            elif action == "Up" and i > 0:
                w = self.waypoints
                w[i - 1], w[i] = w[i], w[i - 1]
                self.selected = i - 1
            elif action == "Down" and i < n - 1:
                w = self.waypoints
                w[i + 1], w[i] = w[i], w[i + 1]
                self.selected = i + 1
            self._rebuild_waypoints()
        self.request_replan()

    def _select(self, value: str) -> None:
        with self.lock:
            if value.isdigit() and 0 < int(value) <= len(self.waypoints):
                self.selected = int(value) - 1

    def _write_waypoint_list(self, flags) -> None:
        rows = ["| # | x (m) | y (m) | z (m) | |", "|---|---|---|---|---|"]
        for i, (p, ok) in enumerate(zip(self.waypoints, flags)):
            rows.append(f"| {i + 1} | {p[0]:.3f} | {p[1]:.3f} | {p[2]:.3f} | "
                        f"{'✓' if ok else '✗ unreachable'} |")
        if not self.waypoints:
            rows.append("| | no waypoints: click in the scene | | | |")
        with self._silently():
            self.w_list.content = "\n".join(rows)
            options = tuple(str(i + 1) for i in range(len(self.waypoints))) or ("-",)
            self.w_pick.options = options
            self.w_pick.value = options[min(self.selected, len(options) - 1)]

    def upload(self, name: str, content: bytes) -> None:
        """A waypoint file from the browser (size-capped by ``parse_waypoints``): tool
        positions, or joint angles (through FK)."""
        try:
            W, kind = parse_waypoints(content, name)
            if kind == "joint":
                if W.shape[1] != self.arm.dof:
                    raise WebvizError(f"{name}: joints need {self.arm.dof} columns, "
                                      f"got {W.shape[1]}")
                W = fk(self.arm, W)[:, :3, 3]
            elif W.shape[1] != 3:
                raise WebvizError(f"{name}: points need 3 columns (x, y, z), got {W.shape[1]}")
        except WebvizError as exc:
            self._error("Upload refused", str(exc))
            return
        with self.lock:
            self.waypoints = [np.array(p) for p in W]
            self.selected = 0
            self._rebuild_waypoints()
        self.request_replan()

    def save_waypoints(self) -> None:
        with self.lock:
            text = waypoints_text(np.array(self.waypoints).reshape(-1, 3), "position")
        self.download("waypoints.yml", text.encode())

    # ------------------------------------------------------------------ export

    def export(self) -> None:
        with self.lock:
            outcome = self.outcome
        if outcome is None:
            self._error("Nothing to export", "plan a trajectory first")
            return
        self.download("trajectory.csv", csv_bytes(outcome.traj))
        self.download("trajectory.json", sidecar_bytes(outcome.traj))

    # ------------------------------------------------------------------ playback

    def toggle_play(self) -> None:
        with self.lock:
            if self.outcome is None:
                return
            self.playing = not self.playing
            if self.playing and self.play_t >= self.outcome.traj.duration:
                self.play_t = 0.0
            self.w_play.label = "Pause" if self.playing else "Play"
            self.w_play.icon = viser.Icon.PLAYER_PAUSE if self.playing else viser.Icon.PLAYER_PLAY

    def seek(self, t: float) -> None:
        with self.lock:
            self.play_t = float(t)
            self._show_time(self.play_t)

    def _show_time(self, t: float) -> None:
        """Pose the arm at time t of the stored trajectory (nearest sample)."""
        outcome = self.outcome
        if outcome is None:
            return
        traj = outcome.traj
        i = int(np.clip(np.searchsorted(traj.t, t), 0, traj.samples - 1))
        q = traj.q[i]
        T = fk(self.arm, q)
        k = model.display_scale(traj.space)
        with self.target.atomic():
            self.urdf.update_cfg(np.asarray(q))
            self.tool_frame.position = T[:3, 3]
            self.tool_frame.wxyz = _wxyz_from_matrix(T[:3, :3])
            self.now_marker.position = T[:3, 3]
            self.now_marker.visible = True
            fmt = "{:.1f}" if traj.space == "joint" else "{:.3f}"
            values = ", ".join(f"{n} {fmt.format(v * k + 0.0)}"
                               for n, v in zip(traj.axis_names, traj.pos[i]))
            values += " deg" if traj.space == "joint" else " m"
            text = f"t = {traj.t[i]:.3f} s of {traj.duration:.3f} s: {values}"
            self.w_readout.content = text
            self.w_plot_readout.content = text
        self.frames += 1

    def _play_loop(self) -> None:
        last = next_frame = time.monotonic()
        while True:
            next_frame += 1.0 / FPS  # a fixed rate, whatever a frame costs
            if self._closed.wait(max(0.0, next_frame - time.monotonic())):
                return
            now = time.monotonic()
            if now - next_frame > 1.0:  # fell far behind (a paused process): start afresh
                next_frame = now
            dt, last = now - last, now
            with self.lock:
                if self._closed.is_set():
                    return
                if not self.playing or self.outcome is None:
                    continue
                T = self.outcome.traj.duration
                self.play_t += dt * float(self.w_speed.value)
                if self.play_t > T:
                    if self.w_loop.value:
                        self.play_t %= T
                    else:
                        self.play_t, self.playing = T, False
                        self.w_play.label = "Play"
                        self.w_play.icon = viser.Icon.PLAYER_PLAY
                try:
                    self._show_time(self.play_t)
                    with self._silently():
                        self.w_time.value = min(self.play_t, self.w_time.max)
                except Exception:  # the tab closed under us
                    return

    # ------------------------------------------------------------------ arm and IK

    def on_joint_sliders(self) -> None:
        with self.lock:
            self.playing = False
            self.q = np.radians([s.value for s in self.w_joints])
            self._show_q(self.q)
            self._write_pose()

    def jog(self, direction: str, step: float = 0.01) -> None:
        """Move the tool 1 cm along a base axis by resolved rate (damped pseudo-inverse of the
        position Jacobian), in small steps kept inside the joint limits."""
        axis = {"x": 0, "y": 1, "z": 2}[direction[0]]
        v = np.zeros(3)
        v[axis] = step if direction[1] == "+" else -step
        with self.lock:
            self.playing = False
            q = self.q.copy()
            start = fk(self.arm, q)[:3, 3]
            for _ in range(10):  # 10 sub-steps of 1 mm
                q = np.clip(q + resolved_rate(self.arm, q, v / 10, damping=1e-3),
                            self.arm.limits[:, 0], self.arm.limits[:, 1])
            self.q = q
            self._show_q(q)
            self._set_joint_sliders(q)
            self._write_pose()
            moved = float((fk(self.arm, q)[:3, 3] - start) @ v) / step
            if moved < 0.9 * step:
                self.w_pose.content += (f"  \nJog stopped short ({1000 * moved:.1f} mm of "
                                        f"{1000 * step:.0f}): a singularity or a joint limit.")

    def _write_pose(self) -> None:
        target = tool_target(fk(self.arm, self.q))
        p = target.position
        self.w_pose.content = (f"Tool: ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, pitch "
                               f"{math.degrees(float(target.pitch)):.1f} deg, roll "
                               f"{math.degrees(float(target.roll)):.1f} deg")

    def _set_joint_sliders(self, q) -> None:
        with self._silently():
            for s, v in zip(self.w_joints, q):
                s.value = float(np.clip(round(math.degrees(v), 2), s.min, s.max))

    def on_ik_toggle(self) -> None:
        with self.lock:
            on = self.w_ik.value
            self.ik_gizmo.visible = on
            if on:
                T = fk(self.arm, self.q)
                self.ik_gizmo.position = T[:3, 3]
                self.ik_gizmo.wxyz = _wxyz_from_matrix(T[:3, :3])

    def solve_ik(self) -> None:
        """Solve for the gizmo's pose (made holdable), show the arm there or say why not."""
        with self.lock:
            if not self.w_ik.value:
                return
            R = viser.transforms.SO3(np.asarray(self.ik_gizmo.wxyz)).as_matrix()
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, np.asarray(self.ik_gizmo.position)
            T = tool_pose(*tool_target(T))  # the nearest pose a 5-DOF arm can hold
            if self.w_numeric.value:
                result = ik_numeric(self.arm, T, q0=self.q, restarts=10)
                sols = result.q[None] if result.converged else np.zeros((0, self.arm.dof))
            else:
                sols = ik(self.arm, T)
            with self._silently():
                labels = ("nearest",) + tuple(f"{i + 1}: " + ", ".join(
                    f"{math.degrees(v):.0f}" for v in s) for i, s in enumerate(sols))
                keep = self.w_branch.value if self.w_branch.value in labels else "nearest"
                self.w_branch.options = labels
                self.w_branch.value = keep
            if len(sols) == 0:
                self.ik_ball.color = (220, 40, 40)
                self.w_ik_note.content = ("✗ **unreachable**: " + self._why_unreachable(T)
                                          + " The arm stays where it was.")
                return
            self.ik_ball.color = (60, 140, 255)
            if keep == "nearest":
                d = np.abs((sols - self.q + np.pi) % (2 * np.pi) - np.pi).sum(axis=1)
                q = sols[int(np.argmin(d))]
            else:
                q = sols[int(keep.split(":")[0]) - 1]
            self.q = q
            kind = "numerical" if self.w_numeric.value else "analytic"
            self.w_ik_note.content = f"{len(sols)} {kind} solution(s)"
            self._show_q(q)
            self._set_joint_sliders(q)
            self._write_pose()

    def _why_unreachable(self, T) -> str:
        shoulder = np.array([0.0, 0.0, self.arm.lengths[0]])
        dist = float(np.linalg.norm(T[:3, 3] - shoulder))
        if dist > self.arm.reach:
            return (f"{dist:.3f} m from the shoulder, beyond the arm's {self.arm.reach:.3f} m "
                    "reach.")
        return "no solution within the joint limits for this position and approach pitch."

