"""The 3D scene of one tab: the robot with its meshes, the tool frame, the waypoints (numbered
balls, the selected one on the drag gizmo), the tool path (red where a limit breaks), the
compared paths and the IK gizmo."""

from __future__ import annotations

import warnings

import numpy as np
import viser
from viser.extras import ViserUrdf

from ..kinematics import fk
from ..meshes import display_model
from . import model

PATH_ORANGE, PATH_RED = (250, 140, 20), (214, 39, 40)  # the tool path, and where it breaks a limit
PATH_GREY = (170, 170, 170)  # a path that is not the current settings' plan
OK_GREEN, BAD_RED, IK_BLUE = (40, 170, 80), (220, 40, 40), (60, 140, 255)
BALL, PICK = 0.01, 0.015  # m: a waypoint ball's radius; a click this close to it selects it


def wxyz(R: np.ndarray) -> np.ndarray:
    return viser.transforms.SO3.from_matrix(R).wxyz


def solid_color(mesh) -> tuple | None:
    """(sRGB 0-255, opacity or None) of a trimesh drawn in one colour without a texture, else
    None. A URDF's material colour (one face or vertex colour) is shown as it is written, as
    RViz shows it; a mesh file's material keeps the look its GLB had (glTF takes a base colour
    as linear: it is converted to the sRGB that viser's plain meshes take)."""
    visual = mesh.visual
    kind = getattr(visual, "kind", None)
    if kind in ("face", "vertex"):
        colors = np.asarray(visual.face_colors if kind == "face" else visual.vertex_colors)
        if len(colors) == 0 or np.any(colors != colors[0]):
            return None
        rgba = colors[0].astype(float) / 255.0
        srgb = rgba[:3]
    elif kind == "texture":
        material = visual.material
        if any(getattr(material, k, None) is not None for k in ("image", "baseColorTexture")):
            return None
        base = getattr(material, "baseColorFactor", None)
        if base is None:
            return None
        base = np.asarray(base)
        rgba = np.concatenate([base.astype(float), [1.0]])[:4]
        if base.dtype.kind in "ui":
            rgba[: len(base)] /= 255.0
        lin = np.clip(rgba[:3], 0.0, 1.0)
        srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1.0 / 2.4) - 0.055)
    else:
        return None
    rgb = tuple(int(round(255.0 * c)) for c in np.clip(srgb, 0.0, 1.0))
    alpha = float(np.clip(rgba[3], 0.0, 1.0))
    return rgb, (None if alpha >= 1.0 else alpha)


def _add_mesh(sc, glb, name, mesh):
    """``mesh`` as plain vertices and faces when it has one colour, else through ``glb``."""
    solid = solid_color(mesh)
    if solid is None:
        return glb(name, mesh)
    rgb, opacity = solid
    return sc.add_mesh_simple(name, mesh.vertices, mesh.faces, color=rgb, opacity=opacity)


class Scene:
    """``on_click(origin, direction)``, ``on_drag(i, position, phase)`` and ``on_ik()`` are the
    session's handlers."""

    def __init__(self, target, arm, *, size: float, on_click, on_drag, on_ik):
        self.target, self.sc = target, target.scene
        self.on_drag = on_drag
        sc = self.sc
        sc.set_up_direction("+z")
        # No HDRI environment map and no shadows: in software WebGL (a machine without a GPU)
        # the map's pre-filtering froze the page for seconds after load, and every pose of
        # the arm re-rendered the shadows; a hemisphere light gives the ambient light instead.
        sc.configure_environment_map(hdri=None)
        sc.add_light_hemisphere(
            "/ambient", sky_color=(255, 255, 255), ground_color=(120, 120, 130), intensity=2.0
        )
        sc.add_light_directional("/key", intensity=2.0, position=(1.0, -0.8, 1.5))
        sc.configure_default_lights(True, cast_shadow=False)
        self.grid = None
        sc.add_frame("/robot", show_axes=False)
        self.urdf = None
        self.note = ""
        self.tool_frame = sc.add_frame("/tool_frame", axes_length=0.05, axes_radius=0.003)
        self.now_marker = sc.add_icosphere("/now", radius=0.008, color=(255, 200, 0), visible=False)
        self.path = None
        self.compare_paths: dict = {}
        self.ik_gizmo = sc.add_transform_controls("/ik_target", scale=0.12, visible=False)
        self.ik_ball = sc.add_icosphere("/ik_target/ball", radius=0.012, color=IK_BLUE)
        self.ik_gizmo.on_update(lambda _: on_ik())
        self.handles: list = []  # per waypoint its scene node (the selected one's: the gizmo)
        self._points: list = []
        self._flags: list = []
        self.selected = 0

        @sc.on_click()
        def _(event) -> None:
            on_click(event.ray_origin, event.ray_direction)

        self.set_robot(arm, size)

    def set_robot(self, arm, size: float) -> None:
        """Draw ``arm`` (replacing any robot drawn before); its held joints at their values.
        Raises InvalidInputError for a mesh that is missing (see ``webviz.meshes``)."""
        urdf, self.note = display_model(arm)
        if self.urdf is not None:
            with warnings.catch_warnings():  # ViserUrdf removes child nodes twice
                warnings.simplefilter("ignore", UserWarning)
                self.urdf.remove()
        self.arm = arm
        sc = self.sc
        glb = sc.add_mesh_trimesh
        # ViserUrdf sends every link as a GLB, which the page parses asynchronously: the
        # robot came last, after the panels and the first render (0.5 s later in software
        # WebGL). A link of one colour goes as plain vertices and faces instead, drawn in the
        # frame it arrives; textured or multi-coloured links stay GLB.
        sc.add_mesh_trimesh = lambda name, mesh: _add_mesh(sc, glb, name, mesh)
        try:
            self.urdf = ViserUrdf(self.target, urdf, root_node_name="/robot")
        finally:
            del sc.add_mesh_trimesh
        names = self.urdf.get_actuated_joint_names()
        index = {n: i for i, n in enumerate(arm.joint_names)}
        self._slots = [index.get(n) for n in names]
        self._held = np.array([arm.held.get(n, 0.0) for n in names])
        span = max(1.2, round(2.0 * size, 1))
        if self.grid is not None:
            self.grid.remove()
        self.grid = self.sc.add_grid(
            "/ground", width=span, height=span, cell_size=0.05, section_size=0.25, plane="xy"
        )
        self.ik_gizmo.scale = max(0.05, 0.12 * size)

    def show_q(self, q: np.ndarray, marker: bool = False) -> None:
        """Pose the robot at q (the tool frame, and the playback marker when asked)."""
        cfg = self._held.copy()
        for i, slot in enumerate(self._slots):
            if slot is not None:
                cfg[i] = q[slot]
        T = fk(self.arm, q)
        with self.target.atomic():
            self.urdf.update_cfg(cfg)
            self.tool_frame.position = T[:3, 3]
            self.tool_frame.wxyz = wxyz(T[:3, :3])
            if marker:
                self.now_marker.position = T[:3, 3]
                self.now_marker.visible = True

    def set_waypoints(self, points, flags, selected: int = 0) -> None:
        """Each waypoint a numbered ball (green: reachable, red: not); the ``selected`` one's
        ball rides the one drag gizmo. One gizmo, however many waypoints: each gizmo is
        dozens of meshes the page draws every frame, and a view full of arrows hides the
        motion. A click on a ball selects it (see ``pick``)."""
        for h in self.handles:
            h.remove()
        self.handles = []
        self._points = [np.asarray(p, dtype=float).copy() for p in points]
        self._flags = list(flags)
        self.selected = max(0, min(int(selected), len(self._points) - 1))
        for i, (p, ok) in enumerate(zip(self._points, self._flags)):
            name = f"/waypoints/wp{i}"
            if i == self.selected:
                node = self.sc.add_transform_controls(
                    name, scale=0.05, disable_rotations=True, position=p
                )
                node.on_update(
                    lambda event, i=i: self.on_drag(i, event.target.position, event.phase)
                )
            else:
                node = self.sc.add_frame(name, show_axes=False, position=p)
            self.sc.add_icosphere(f"{name}/ball", radius=BALL, color=OK_GREEN if ok else BAD_RED)
            self.sc.add_label(
                f"{name}/label", f"{i + 1}" + ("" if ok else " ✗"), position=(0.0, 0.0, 0.025)
            )
            self.handles.append(node)

    def select(self, i: int) -> None:
        """Move the gizmo to waypoint ``i`` (the balls and their flags as last drawn)."""
        if self._points and i != self.selected:
            self.set_waypoints(self._points, self._flags, i)

    def pick(self, origin, direction) -> int | None:
        """The waypoint whose ball a click's ray hits first (within PICK of its centre), or
        None."""
        if not self._points:
            return None
        o = np.asarray(origin, dtype=float)
        d = np.asarray(direction, dtype=float)
        norm = float(np.linalg.norm(d))
        if not norm > 0.0:
            return None
        d = d / norm
        c = np.asarray(self._points) - o
        along = c @ d
        miss = np.linalg.norm(c - along[:, None] * d, axis=1)
        hit = np.flatnonzero((along > 0.0) & (miss <= PICK))
        return int(hit[np.argmin(along[hit])]) if hit.size else None

    def draw_path(self, traj, stale: bool = False) -> None:
        """The tool path, orange, and red where the motion breaks a limit; all grey when it is
        not the current settings' plan (``stale``)."""
        idx = model.plot_indices(traj)  # (every sample up to PLOT_POINTS)
        tool = np.asarray(traj.tool)[idx]
        pts = np.stack([tool[:-1], tool[1:]], axis=1).astype(np.float32)
        bad = model.violation_mask(traj)[idx]
        colors = np.where(
            (bad[:-1] | bad[1:])[:, None, None],
            np.array(PATH_GREY if stale else PATH_RED, np.uint8),
            np.array(PATH_GREY if stale else PATH_ORANGE, np.uint8),
        )
        colors = np.broadcast_to(colors, pts.shape).astype(np.uint8)
        self.path = self.sc.add_line_segments(
            "/path", pts, colors=colors, thickness=3.0, thickness_units="screen"
        )

    def draw_compare(self, rows) -> None:
        """Each compared method's tool path in its row's colour, and a label naming it near
        the path's end (stacked upwards where paths end together); a path and its label go
        when the method is no longer compared."""
        labels = self.__dict__.setdefault("compare_labels", {})  # method -> its label
        drawn = [(i, row) for i, row in enumerate(rows) if row.outcome is not None]
        ends = [np.asarray(row.outcome.traj.tool)[-1] for _, row in drawn]
        size = max(
            (float(np.ptp(row.outcome.traj.tool, axis=0).max()) for _, row in drawn), default=0
        )
        step = max(0.02, 0.12 * size)  # the labels' spacing: a fraction of the motion's size
        placed: list = []
        shown = set()
        for (i, row), end in zip(drawn, ends):
            tool = np.asarray(row.outcome.traj.tool)
            pts = np.stack([tool[:-1], tool[1:]], axis=1).astype(np.float32)
            color = model.COMPARE_COLORS[i % len(model.COMPARE_COLORS)]
            rgb = tuple(int(color[k : k + 2], 16) for k in (1, 3, 5))
            self.compare_paths[row.method] = self.sc.add_line_segments(
                f"/compare/{row.method}", pts, colors=rgb, thickness=2.0, thickness_units="screen"
            )
            above = sum(float(np.linalg.norm(end - p)) < step for p in placed)
            placed.append(end)
            labels[row.method] = self.sc.add_label(
                f"/compare_labels/{row.method}",
                row.method,
                position=tuple(end + np.array([0.0, 0.0, step * (above + 2)])),
                anchor="bottom-left",
                font_screen_scale=0.8,
            )
            shown.add(row.method)
        for method in list(self.compare_paths):
            if method not in shown:
                self.compare_paths.pop(method).remove()
                label = labels.pop(method, None)
                if label is not None:
                    label.remove()

    def clear_paths(self) -> None:
        if self.path is not None:
            self.path.remove()
            self.path = None
        self.draw_compare([])
        self.now_marker.visible = False

    def ik_target(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = viser.transforms.SO3(np.asarray(self.ik_gizmo.wxyz)).as_matrix()
        T[:3, 3] = np.asarray(self.ik_gizmo.position)
        return T

    def place_ik(self, T: np.ndarray, visible: bool) -> None:
        self.ik_gizmo.visible = visible
        if visible:
            self.ik_gizmo.position = T[:3, 3]
            self.ik_gizmo.wxyz = wxyz(T[:3, :3])
