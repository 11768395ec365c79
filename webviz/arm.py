"""The robot: read once from a URDF, then passed explicitly to every kinematics call.

``load_arm`` takes any URDF whose root link reaches the tool link through a serial chain of
revolute, continuous, prismatic and fixed joints, or the name of a robot an installed package
ships (``webviz.robots``). The ``Arm`` it returns is all the rest of webviz knows of a robot:
joint names (chain order), kinds and limits (range, speed), the chain's geometry (each joint's
origin and axis), the link frames the ground test watches, and optional capabilities: the seed's
5-DOF family (``webviz.arm5``: closed-form kinematics, analytic IK, the pitch/roll tool
target) is detected from the URDF's geometry, never assumed.

The tool link (``tip``), when not given: walk down from the root, following the one child
subtree that holds movable joints; where the tree branches into several such subtrees (the
fingers of a gripper), or holds no more of them, or only prismatic ones beside a fixed child
named like a tool frame, continue down fixed joints only, one at a time; where several fixed
children are left, prefer ``tool0``, then a name ending in ``tcp``, then one starting with
``ee`` or ``tool`` or ending in ``end_effector`` or ``eef``, then the first by name. (UR5 ->
``tool0``, Panda -> ``panda_hand_tcp``, webviz's arm -> ``tool``.) Joints off that chain
(gripper fingers, mimic joints) are held at 0 (or the limit nearest 0), a mimic joint at its
multiplier times its leader plus its offset, and still drawn.

Continuous joints have limits (-inf, inf): a full turn is the same angle. A joint's speed limit
is the URDF's ``velocity``; where the URDF gives none (or 0), ``DEFAULT_SPEED`` (revolute and
continuous joints, rad/s) or ``DEFAULT_LINEAR_SPEED`` (prismatic, m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InvalidInputError

MOVABLE = ("revolute", "continuous", "prismatic")
DEFAULT_SPEED = math.pi  # rad/s, when the URDF gives no velocity limit
DEFAULT_LINEAR_SPEED = 0.5  # m/s, for a prismatic joint without one


def default_urdf() -> Path:
    """Path of the built-in arm: inside an installed package, or in the source checkout."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "urdf" / "arm5.urdf", here.parent / "urdf" / "arm5.urdf"):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError("webviz's built-in arm urdf/arm5.urdf is missing from this install")


@dataclass(frozen=True, eq=False)
class Chain:
    """The chain's geometry, joint by joint (dof movable joints, base to tool), with every
    joint turned to move about (revolute) or along (prismatic) its own z axis.

    ``F`` (dof, 4, 4): joint i's frame in joint i - 1's moving frame (the base for i = 0), the
    URDF's fixed joints between them folded in; the moving frame of joint i is that frame times
    Rz(q_i) (revolute) or a shift of q_i along z (prismatic). ``tip`` (4, 4): the tool frame in
    the last joint's moving frame. ``frames``: the chain's link frames as (name, joint index j,
    offset (4, 4)): the link frame is joint j's moving frame times the offset (j = -1: the base
    frame). The URDF's axes are recovered as ``F``'s rotations applied to z.
    """

    F: np.ndarray
    prismatic: np.ndarray
    tip: np.ndarray
    frames: tuple = ()


@dataclass(frozen=True, eq=False)
class Arm:
    """A robot arm: a serial chain read from a URDF. Lengths in metres, angles in radians.

    ``joint_names`` and ``kinds`` ("revolute", "continuous", "prismatic") in chain order;
    ``limits`` (dof, 2) [lower, upper] (+-inf for continuous joints), ``vel_limits`` (dof,)
    rad/s or m/s. ``link_names``: the chain's links, base first, tool last. ``held``: joints off
    the chain and their fixed values (for drawing). ``family``: the seed's 5-DOF family
    (``webviz.arm5.Arm5``) when the URDF is one, else None. ``packages``: package name ->
    directory, to find ``package://`` meshes.
    """

    name: str
    urdf_path: Path | None
    joint_names: tuple[str, ...]
    kinds: tuple[str, ...]
    limits: np.ndarray
    vel_limits: np.ndarray
    base_link: str
    tool_link: str
    link_names: tuple[str, ...]
    chain: Chain = field(repr=False)
    held: dict = field(default_factory=dict, repr=False)
    family: object = field(default=None, repr=False)
    packages: dict = field(default_factory=dict, repr=False)

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def revolute(self) -> np.ndarray:
        """(dof,) bool: the joints that are angles (revolute or continuous)."""
        return ~self.chain.prismatic

    def units(self, nu: int = 0) -> tuple[str, ...]:
        """Each joint's unit for its nu-th derivative: rad, rad/s, ... or m, m/s, ...."""
        suffix = ("", "/s", "/s²", "/s³")[nu]
        return tuple(("m" if p else "rad") + suffix for p in self.chain.prismatic)

    def within_limits(self, q, tol: float = 0.0) -> np.ndarray:
        """Whether each configuration of q (..., dof) lies inside the joint limits (± tol)."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.limits[:, 0] - tol) & (q <= self.limits[:, 1] + tol), axis=-1)


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def load_arm(
    path: str | Path | None = None, *, tip: str | None = None, package_dirs: dict | None = None
) -> Arm:
    """Load a robot: a URDF file, the name of an installed robot (``webviz.robots.names()``),
    or None for webviz's built-in 5-DOF arm.

    ``tip``: the tool link (default: see the module docstring). ``package_dirs``: package name
    -> directory, where ``package://NAME/...`` mesh paths point (a URDF's own directory is
    always tried). Raises InvalidInputError naming the file, link or joint that is missing or
    not a chain of joints webviz handles.
    """
    import yourdfpy  # URDF parsing only

    from . import robots

    packages = dict(package_dirs or {})
    if path is not None and not isinstance(path, (str, Path)):
        raise InvalidInputError(
            f"path must be a URDF file path or a robot name, got {type(path).__name__} {path!r}"
        )
    if path is None:
        urdf_path = default_urdf()
    elif isinstance(path, str) and (
        path in robots.ROBOTS or (not Path(path).exists() and robots.is_name(path))
    ):
        urdf_path, named_tip, named_packages = robots.resolve(path)
        tip = named_tip if tip is None else tip
        packages = {**named_packages, **packages}
    else:
        urdf_path = Path(path)
    if not urdf_path.exists():
        raise InvalidInputError(f"URDF file '{urdf_path}' does not exist")
    if not urdf_path.is_file():
        raise InvalidInputError(f"URDF path '{urdf_path}' is not a file")
    if tip is not None and not isinstance(tip, str):
        raise InvalidInputError(f"tip must be a link name, got {type(tip).__name__}")
    try:
        robot = yourdfpy.URDF.load(
            str(urdf_path),
            load_meshes=False,
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_collision_meshes=False,
        ).robot
    except Exception as exc:  # lxml, KeyError, ... : whatever the parser says, name the file
        raise InvalidInputError(f"'{urdf_path}' is not a readable URDF: {exc}") from exc
    if robot is None or not robot.links:
        raise InvalidInputError(f"'{urdf_path}' is not a URDF: it has no <robot> with links")
    arm = _build(robot, urdf_path.resolve(), tip, packages)
    from .arm5 import detect

    family = detect(arm)
    if family is not None:
        from dataclasses import replace

        arm = replace(arm, family=family)
    return arm


# ----------------------------------------------------------------------------- the chain


def _tree(robot, where: Path):
    by_child = {}
    for j in robot.joints:
        if j.child in by_child:
            raise InvalidInputError(
                f"'{where}': link '{j.child}' has two parent joints "
                f"('{by_child[j.child].name}' and '{j.name}'): not a tree"
            )
        by_child[j.child] = j
    children: dict[str, list] = {}
    for j in robot.joints:
        children.setdefault(j.parent, []).append(j)
    names = {link.name for link in robot.links}
    roots = sorted(n for n in names if n not in by_child)
    if len(roots) != 1:
        raise InvalidInputError(
            f"'{where}': expected one root link, found {len(roots)}: "
            f"{', '.join(roots) or 'none (the joints form a loop)'}"
        )
    return by_child, children, names, roots[0]


def _movable(j) -> bool:
    return j.type in MOVABLE or j.type in ("floating", "planar")  # (the last refused later)


def _count(link: str, children: dict, seen: set | None = None) -> int:
    """Movable joints (mimic ones included) in the subtree below ``link``."""
    seen = set() if seen is None else seen
    if link in seen:
        return 0
    seen.add(link)
    return sum(_movable(j) + _count(j.child, children, seen) for j in children.get(link, ()))


def _tool_rank(name: str) -> int:
    n = name.lower()
    return (
        0
        if n == "tool0"
        else 1
        if n.endswith("tcp")
        else 2
        if n.startswith(("ee", "tool")) or n.endswith(("end_effector", "eef"))
        else 3
    )


def _preferred(joints):
    return min(joints, key=lambda j: (_tool_rank(j.child), j.child))


def default_tip(robot, children: dict, root: str) -> str:
    """The tool link by the rule of the module docstring."""
    link = root
    for _ in range(10_000):
        kids = children.get(link, [])
        with_motion = [j for j in kids if _movable(j) or _count(j.child, children) > 0]
        tools = [
            j
            for j in kids
            if j.type == "fixed" and _count(j.child, children) == 0 and _tool_rank(j.child) < 3
        ]
        if (
            tools
            and with_motion
            and all(not _movable(j) or j.type == "prismatic" for j in with_motion)
        ):
            # a tool frame beside a gripper's fingers: the tool
            return _settle(_preferred(tools).child, children)
        if len(with_motion) == 1:
            link = with_motion[0].child
            continue
        fixed = [j for j in kids if j.type == "fixed" and _count(j.child, children) == 0]
        if not fixed:
            return link
        return _settle((fixed[0] if len(fixed) == 1 else _preferred(fixed)).child, children)
    return link


def _settle(link: str, children: dict) -> str:
    """Below a branch or past the last movable joint: down fixed joints only."""
    for _ in range(10_000):
        fixed = [j for j in children.get(link, []) if j.type == "fixed"]
        if not fixed:
            return link
        link = (fixed[0] if len(fixed) == 1 else _preferred(fixed)).child
    return link


def _onto_z(axis: np.ndarray) -> np.ndarray:
    """A rotation (4, 4) whose z column is the unit ``axis``: exact (a signed permutation) for
    the principal axes URDFs mostly use, so that they add no rounding."""
    A = np.eye(4)
    k = int(np.argmax(np.abs(axis)))
    if abs(abs(axis[k]) - 1.0) <= 1e-15:
        sign = 1.0 if axis[k] > 0 else -1.0
        # z -> sign e_k, with the other two columns a right-handed pair
        cols = {2: (0, 1), 0: (1, 2), 1: (2, 0)}[k]
        R = np.zeros((3, 3))
        R[k, 2] = sign
        R[cols[0], 0] = sign
        R[cols[1], 1] = 1.0
        A[:3, :3] = R
        return A
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, axis)
    s, c = np.linalg.norm(v), float(axis[2])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]) / s
    A[:3, :3] = np.eye(3) + s * K + (1 - c) * K @ K
    return A


def _origin(joint) -> np.ndarray:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)


def _build(robot, urdf_path: Path, tip: str | None, packages: dict) -> Arm:
    by_child, children, names, root = _tree(robot, urdf_path)
    if tip is None:
        tip = default_tip(robot, children, root)
    if tip not in names:
        raise InvalidInputError(
            f"'{urdf_path}' has no link named '{tip}' (links: {', '.join(sorted(names))})"
        )
    path, link = [], tip
    while link in by_child:
        path.append(by_child[link])
        link = by_child[link].parent
    path.reverse()
    joint_names, kinds, limits, vel, origins, axes, prismatic, frames = (
        [],
        [],
        [],
        [],
        [],
        [],
        [],
        [],
    )
    pending = np.eye(4)  # fixed transforms since the last movable joint
    for joint in path:
        if joint.type in ("floating", "planar"):
            raise InvalidInputError(
                f"'{urdf_path}': joint '{joint.name}' is {joint.type}: "
                "webviz plans fixed-base serial arms; give a tip below it "
                "or a URDF without a free base"
            )
        if joint.type not in MOVABLE + ("fixed",):
            raise InvalidInputError(
                f"'{urdf_path}': joint '{joint.name}' has type "
                f"{joint.type!r}, which webviz does not handle"
            )
        if joint.mimic is not None:
            raise InvalidInputError(
                f"'{urdf_path}': joint '{joint.name}' on the chain to "
                f"'{tip}' mimics '{joint.mimic.joint}': a coupled chain "
                "is not handled; choose another tip"
            )
        pending = pending @ _origin(joint)
        if joint.type == "fixed":
            frames.append((joint.child, len(joint_names) - 1, pending.copy()))
            continue
        axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), float)
        if not np.linalg.norm(axis) > 0:
            raise InvalidInputError(f"'{urdf_path}': joint '{joint.name}' has a zero axis")
        lim = joint.limit
        if joint.type == "continuous":
            lo, hi = -math.inf, math.inf
        else:
            if lim is None or lim.lower is None or lim.upper is None:
                raise InvalidInputError(
                    f"'{urdf_path}': joint '{joint.name}' has no position limits"
                )
            lo, hi = float(lim.lower), float(lim.upper)
            if not lo < hi:
                raise InvalidInputError(
                    f"'{urdf_path}': joint '{joint.name}' limits "
                    f"[{lo}, {hi}] must have lower < upper"
                )
        speed = None if lim is None else lim.velocity
        if speed is not None and speed < 0:
            raise InvalidInputError(
                f"'{urdf_path}': joint '{joint.name}' velocity limit {speed} must be > 0"
            )
        if not speed:
            speed = DEFAULT_LINEAR_SPEED if joint.type == "prismatic" else DEFAULT_SPEED
        joint_names.append(joint.name)
        kinds.append(joint.type)
        limits.append((lo, hi))
        vel.append(float(speed))
        origins.append(pending)
        axes.append(axis / np.linalg.norm(axis))
        prismatic.append(joint.type == "prismatic")
        frames.append((joint.child, len(joint_names) - 1, np.eye(4)))
        pending = np.eye(4)
    if not joint_names:
        raise InvalidInputError(
            f"'{urdf_path}': no movable joint between the root link '{root}' and '{tip}'"
        )
    on_chain = {j.name for j in path}
    held = {}
    for j in robot.joints:
        if j.name in on_chain or j.type not in MOVABLE:
            continue
        if j.mimic is not None:
            continue  # after the joints they follow
        else:
            lo = -math.inf if j.limit is None or j.limit.lower is None else j.limit.lower
            hi = math.inf if j.limit is None or j.limit.upper is None else j.limit.upper
            value = min(max(0.0, lo), hi)
        held[j.name] = float(value)
    for j in robot.joints:  # a mimic joint: multiplier * its leader + offset
        if j.name not in on_chain and j.type in MOVABLE and j.mimic is not None:
            lead = held.get(j.mimic.joint, 0.0)
            held[j.name] = float(
                (j.mimic.multiplier if j.mimic.multiplier is not None else 1.0) * lead
                + (j.mimic.offset or 0.0)
            )
    # turn each joint's axis onto z: F_i = A_(i-1)^T O_i A_i with A_i taking z to axis i
    A = [_onto_z(a) for a in axes]
    F = [(A[i - 1].T if i else np.eye(4)) @ origins[i] @ A[i] for i in range(len(A))]
    frames = [(n, j, o if j < 0 else A[j].T @ o) for n, j, o in frames]
    chain = Chain(
        F=_readonly(F),
        prismatic=np.array(prismatic, dtype=bool),
        tip=_readonly(A[-1].T @ pending),
        frames=tuple((n, i, _readonly(o)) for n, i, o in frames),
    )
    chain.prismatic.setflags(write=False)
    return Arm(
        name=robot.name,
        urdf_path=urdf_path,
        joint_names=tuple(joint_names),
        kinds=tuple(kinds),
        limits=_readonly(limits),
        vel_limits=_readonly(vel),
        base_link=root,
        tool_link=tip,
        link_names=(root, *(j.child for j in path)),
        chain=chain,
        held=held,
        packages={**packages},
    )
