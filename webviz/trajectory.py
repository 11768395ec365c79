"""The Trajectory value: a planned motion, its samples and the law that produced them."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .arm import Arm
from .limits import ResolvedLimits
from .ppoly import PiecewisePoly
from .verdict import Verdict

SPACES = ("joint", "task")
TASK_AXES = ("x", "y", "z")
TOOL_BLOCK = 1 << 14  # configurations per FK call for ``Trajectory.tool`` (memory O(block))


def frozen(a) -> np.ndarray:
    """A read-only float array (a copy only when needed)."""
    if type(a) is not np.ndarray or a.dtype != np.float64:
        a = np.asarray(a, dtype=float)
    if a.flags.writeable:
        a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A planned motion, sampled: rows are time. Immutable; arrays are read-only.

    ``t`` (N,) s; ``pos``, ``vel``, ``acc``, ``jerk`` (N, D) in the planned ``space``: joint
    angles (rad, rad/s, ...) or tool positions (m, m/s, ...), with ``axis_names``. The
    derivatives come from the law itself, never from differencing positions. ``q`` (N, dof) are
    the joint angles at every sample in both spaces, ``tool`` (N, 3) the tool centre point.
    In task space ``q_vel``, ``q_acc``, ``q_jerk`` are the joints' exact derivatives (through
    the IK); in joint space they are ``vel``, ``acc``, ``jerk``.

    ``at(t)`` evaluates the law at any times (planned space), e.g. to resample for a plot.
    ``waypoint_times`` (K,) are the times the motion reaches each waypoint. ``verdict``: every
    limit of the robot and the plan, checked along the whole motion (``webviz.verdict``).
    """

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray
    axis_names: tuple[str, ...]
    method: str
    space: str
    duration: float
    limits: ResolvedLimits
    waypoints: np.ndarray
    via: str
    waypoint_times: np.ndarray
    joint_names: tuple[str, ...]
    q: np.ndarray
    q_vel: np.ndarray
    q_acc: np.ndarray
    q_jerk: np.ndarray
    options: dict = field(default_factory=dict)
    limiting: tuple = ()  # (t0, t1, "vel" or "acc", axis name): what is tight, when (optimal)
    law: PiecewisePoly | None = field(default=None, repr=False)
    arm: Arm | None = field(default=None, repr=False)
    tool_positions: np.ndarray | None = field(default=None, repr=False)
    verdict: Verdict | None = field(default=None, repr=False)

    @property
    def samples(self) -> int:
        return len(self.t)

    @property
    def dim(self) -> int:
        return self.pos.shape[1]

    @cached_property
    def tool(self) -> np.ndarray:
        """Tool centre point (N, 3), m: the planned positions in task space, FK in joint space."""
        if self.tool_positions is not None:
            return self.tool_positions
        if self.space == "task":
            return self.pos
        if self.arm is None:
            raise ValueError("this trajectory has no arm to compute tool positions with")
        from .kinematics import fk

        out = np.empty((len(self.q), 3))  # the positions alone: not views of (N, 4, 4) poses
        for a in range(0, len(self.q), TOOL_BLOCK):
            out[a : a + TOOL_BLOCK] = fk(self.arm, self.q[a : a + TOOL_BLOCK])[:, :3, 3]
        return frozen(out)

    def at(self, t, orders=(0, 1, 2, 3)) -> list[np.ndarray]:
        """The law at times ``t`` (clipped to [0, duration]): [pos, vel, acc, jerk] (M, D)."""
        if self.law is None:
            raise ValueError("this trajectory was read from a file without its law")
        t = np.clip(np.asarray(t, dtype=float).reshape(-1), 0.0, self.duration)
        return self.law.evaluate(t, orders)

    def __eq__(self, other) -> bool:
        if not isinstance(other, Trajectory):
            return NotImplemented
        arrays = ("t", "pos", "vel", "acc", "jerk", "q", "waypoints", "waypoint_times")
        same = (
            self.axis_names == other.axis_names
            and self.method == other.method
            and self.space == other.space
            and self.duration == other.duration
            and self.via == other.via
            and self.joint_names == other.joint_names
            and self.limits == other.limits
        )
        return same and all(np.array_equal(getattr(self, a), getattr(other, a)) for a in arrays)

    __hash__ = None
