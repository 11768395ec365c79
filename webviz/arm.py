"""The arm model: read once from a URDF, then passed explicitly to every kinematics call.

webviz's kinematics are exact closed forms for one family of arms: five revolute joints, base yaw
(axis z), three parallel pitch joints (axes -y, +y, -y at q = 0) and a roll about the approach
axis (z), all stacked on the base axis when q = 0, with the tool frame parallel to the base frame
there. The seed's 5-DOF arm (``urdf/arm5.urdf``) is one; any URDF with that structure and other
link lengths or limits is another. ``load_arm`` reads the geometry off the URDF and refuses a file
that is not of this family, naming the joint that differs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InvalidInputError

DOF = 5
_AXES_AT_ZERO = np.array([[0, 0, 1], [0, -1, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
_GEOMETRY_TOL = 1e-9


def default_urdf() -> Path:
    """Path of the built-in arm: inside an installed package, or in the source checkout."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "urdf" / "arm5.urdf", here.parent / "urdf" / "arm5.urdf"):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError("webviz's built-in arm urdf/arm5.urdf is missing from this install")


@dataclass(frozen=True, eq=False)
class Arm:
    """A 5-DOF arm of webviz's family. Lengths in metres, angles in radians, time in seconds.

    ``limits`` is (dof, 2) [lower, upper]; ``vel_limits`` (dof,) is the URDF's joint speed limit.
    ``dh`` is the standard DH table, one row [theta_offset, d, a, alpha] per joint:
    joint i's DH angle is ``q[i] + dh[i, 0]``. ``link_names`` are the chain's links, base
    first, tool last; ``moving_frames`` (name, height at q = 0) those whose frame origin can
    move up or down (above the shoulder; the tool centre point last): the ground check's list.
    """

    name: str
    urdf_path: Path
    joint_names: tuple[str, ...]
    limits: np.ndarray
    vel_limits: np.ndarray
    lengths: tuple[float, float, float, float, float]
    base_link: str
    tool_link: str
    dh: np.ndarray = field(repr=False)
    link_names: tuple[str, ...] = ()
    moving_frames: tuple[tuple[str, float], ...] = ()

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def reach(self) -> float:
        """Largest distance from the shoulder to the tool centre point (m)."""
        _, l2, l3, l4, l5 = self.lengths
        return l2 + l3 + l4 + l5

    def within_limits(self, q, tol: float = 0.0) -> np.ndarray:
        """Whether each configuration of q (..., dof) lies inside the joint limits (± tol)."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.limits[:, 0] - tol) & (q <= self.limits[:, 1] + tol), axis=-1)


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def load_arm(path: str | Path | None = None, *, tool_link: str = "tool") -> Arm:
    """Load an arm from a URDF file (default: webviz's built-in 5-DOF arm).

    Raises InvalidInputError if the file is missing, is not a URDF, or is not an arm of
    webviz's family (see the module docstring); the message says which joint or link differs.
    """
    import yourdfpy  # URDF parsing only

    if path is not None and not isinstance(path, (str, Path)):
        raise InvalidInputError(f"path must be a URDF file path, got {type(path).__name__} "
                                f"{path!r}")
    urdf_path = default_urdf() if path is None else Path(path)
    if not urdf_path.exists():
        raise InvalidInputError(f"URDF file '{urdf_path}' does not exist")
    if not urdf_path.is_file():
        raise InvalidInputError(f"URDF path '{urdf_path}' is not a file")
    try:
        robot = yourdfpy.URDF.load(
            str(urdf_path), load_meshes=False, build_scene_graph=False,
            build_collision_scene_graph=False, load_collision_meshes=False,
        ).robot
    except Exception as exc:  # lxml, KeyError, ... : whatever the parser says, name the file
        raise InvalidInputError(f"'{urdf_path}' is not a readable URDF: {exc}") from exc
    if robot is None or not robot.links:
        raise InvalidInputError(f"'{urdf_path}' is not a URDF: it has no <robot> with links")

    chain = _chain_to(robot, tool_link, urdf_path)
    moving = [j for j in chain if j.type != "fixed"]
    if len(moving) != DOF or any(j.type != "revolute" for j in moving):
        kinds = ", ".join(f"{j.name} ({j.type})" for j in moving)
        raise InvalidInputError(
            f"'{urdf_path}': expected {DOF} revolute joints from the base to '{tool_link}', "
            f"found {len(moving)}: {kinds}")

    # Joint frames at q = 0, in the base frame.
    T = np.eye(4)
    points, axes, frames = [], [], []
    for joint in chain:
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
        T = T @ origin
        frames.append((joint.child, T[:3, 3].copy()))
        if joint.type != "fixed":
            axis = np.asarray(joint.axis if joint.axis is not None else (1, 0, 0), dtype=float)
            axes.append(T[:3, :3] @ (axis / np.linalg.norm(axis)))
            points.append(T[:3, 3].copy())
    points.append(T[:3, 3].copy())  # the tool centre point
    for i, (joint, axis) in enumerate(zip(moving, axes)):
        if np.abs(axis - _AXES_AT_ZERO[i]).max() > _GEOMETRY_TOL:
            raise InvalidInputError(
                f"'{urdf_path}': joint '{joint.name}' (joint {i}) has axis "
                f"{np.round(axis, 9).tolist()} at q = 0, expected {_AXES_AT_ZERO[i].tolist()}")
    for i, pt in enumerate(points):
        if abs(pt[0]) > _GEOMETRY_TOL or abs(pt[1]) > _GEOMETRY_TOL:
            what = f"joint '{moving[i].name}'" if i < DOF else f"link '{tool_link}'"
            raise InvalidInputError(
                f"'{urdf_path}': {what} is at {np.round(pt, 9).tolist()} at q = 0, "
                "expected on the base z axis")
    for name, pt in frames:
        if abs(pt[0]) > _GEOMETRY_TOL or abs(pt[1]) > _GEOMETRY_TOL:
            raise InvalidInputError(f"'{urdf_path}': link '{name}' is at "
                                    f"{np.round(pt, 9).tolist()} at q = 0, expected on the "
                                    "base z axis")
    if np.abs(T[:3, :3] - np.eye(3)).max() > _GEOMETRY_TOL:
        raise InvalidInputError(
            f"'{urdf_path}': link '{tool_link}' must be parallel to the base frame at q = 0")
    z = [pt[2] for pt in points]
    # rounded to 1e-12 m so that 0.155 + 0.099 - 0.155 reads back as 0.099
    lengths = tuple(round(v, 12) for v in
                    (z[1], z[2] - z[1], z[3] - z[2], z[4] - z[3], z[5] - z[4]))
    for name, value in zip(("l1", "l2", "l3"), lengths[:3]):
        if value <= 0:
            raise InvalidInputError(f"'{urdf_path}': link length {name} = {value} must be > 0")
    if lengths[3] + lengths[4] <= 0:
        raise InvalidInputError(
            f"'{urdf_path}': wrist-to-tool length l4 + l5 = {lengths[3] + lengths[4]} must be > 0")

    limits, vel = [], []
    for joint in moving:
        lim = joint.limit
        if lim is None or lim.lower is None or lim.upper is None:
            raise InvalidInputError(f"'{urdf_path}': joint '{joint.name}' has no position limits")
        if not lim.lower < lim.upper:
            raise InvalidInputError(f"'{urdf_path}': joint '{joint.name}' limits "
                                    f"[{lim.lower}, {lim.upper}] must have lower < upper")
        if lim.velocity is None or not lim.velocity > 0:
            raise InvalidInputError(f"'{urdf_path}': joint '{joint.name}' velocity limit "
                                    f"{lim.velocity} must be > 0")
        limits.append((lim.lower, lim.upper))
        vel.append(lim.velocity)

    l1, l2, l3, l4, l5 = (float(v) for v in lengths)
    half = math.pi / 2
    dh = [[0.0, l1, 0.0, half], [half, 0.0, l2, math.pi], [0.0, 0.0, l3, math.pi],
          [-half, 0.0, 0.0, -half], [0.0, l4 + l5, 0.0, 0.0]]
    return Arm(
        name=robot.name,
        urdf_path=urdf_path.resolve(),
        joint_names=tuple(j.name for j in moving),
        limits=_readonly(limits),
        vel_limits=_readonly(vel),
        lengths=(l1, l2, l3, l4, l5),
        base_link=chain[0].parent,
        tool_link=tool_link,
        dh=_readonly(dh),
        link_names=(chain[0].parent, *(name for name, _ in frames)),
        moving_frames=tuple((name, round(float(pt[2]), 12)) for name, pt in frames
                            if pt[2] > l1 + _GEOMETRY_TOL),
    )


def _chain_to(robot, tool_link: str, urdf_path: Path) -> list:
    """The joints from the root link to ``tool_link``, base first."""
    by_child = {j.child: j for j in robot.joints}
    names = {link.name for link in robot.links}
    if tool_link not in names:
        raise InvalidInputError(f"'{urdf_path}' has no link named '{tool_link}' "
                                f"(links: {', '.join(sorted(names))})")
    chain, link = [], tool_link
    while link in by_child:
        joint = by_child[link]
        chain.append(joint)
        link = joint.parent
        if len(chain) > len(robot.joints):
            raise InvalidInputError(f"'{urdf_path}': the joints form a loop at link '{link}'")
    return chain[::-1]
