"""Kinematic limits: what a planner may use, per axis, in SI units.

Two kinds meet in every plan. ``limits`` bound the planned space (joint angles, or the tool's
x, y, z in task space) and shape the law. The robot's own joint limits always apply on top, in
either space: its joint range and speed from the URDF, and joint acceleration and jerk where
the caller gives them (``plan(..., joint_limits=Limits(acc=..., jerk=...))``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import finite_array
from .errors import InvalidInputError

#: Defaults when neither the caller nor the arm gives a limit. Joint space: the arm's URDF speed
#: limit (2 pi rad/s for the built-in arm), 10 rad/s^2, 100 rad/s^3. Task space: 0.5 m/s,
#: 2 m/s^2, 20 m/s^3 for the tool centre point along x, y and z.
JOINT_DEFAULTS = {"acc": 10.0, "jerk": 100.0}
TASK_DEFAULTS = {"vel": 0.5, "acc": 2.0, "jerk": 20.0}

#: The supported range of every limit (SI units): beyond it, durations and derivatives leave
#: what double precision represents well.
LIMIT_RANGE = (1e-6, 1e9)

_NAMES = {"vel": "vmax", "acc": "amax", "jerk": "jmax"}
QUANTITIES = ("vel", "acc", "jerk")


@dataclass(frozen=True)
class Limits:
    """Velocity, acceleration and jerk limits: scalars (every axis) or one value per axis.

    ``None`` means the default: the arm's URDF speed limit and ``JOINT_DEFAULTS`` in joint space,
    ``TASK_DEFAULTS`` in task space (for the robot's ``joint_limits``: the URDF speed, and no
    acceleration or jerk limit). Units: rad/s, rad/s^2, rad/s^3 (joints); m/s... (task).
    """

    vel: float | tuple[float, ...] | None = None
    acc: float | tuple[float, ...] | None = None
    jerk: float | tuple[float, ...] | None = None

    def resolve(self, dim: int, defaults: dict[str, object]) -> ResolvedLimits:
        """Per-axis arrays (dim,), validated: every value finite and within LIMIT_RANGE."""
        out = {}
        for field in QUANTITIES:
            value = getattr(self, field)
            out[field] = per_axis(_NAMES[field], defaults[field] if value is None else value, dim)
        return ResolvedLimits(**out)


def per_axis(name: str, value, dim: int) -> np.ndarray:
    """A limit as a read-only (dim,) array of floats within LIMIT_RANGE, or InvalidInputError."""
    if (
        isinstance(value, np.ndarray)
        and value.dtype == float
        and value.shape == (dim,)
        and not value.flags.writeable
    ):
        arr = value  # already validated (the arm's own limits)
    else:
        arr = finite_array(name, value)
        if arr.ndim == 0:
            arr = np.full(dim, float(arr))
        elif arr.shape != (dim,):
            raise InvalidInputError(
                f"{name} must be one number or {dim} (one per axis), got {arr.size}"
            )
        arr = arr.copy()
        arr.setflags(write=False)
    lo, hi = LIMIT_RANGE
    bad = ~((arr >= lo) & (arr <= hi))
    if bad.any():
        i = int(np.argmax(bad))
        if arr[i] <= 0:
            raise InvalidInputError(f"{name}[{i}] = {arr[i]} must be > 0")
        raise InvalidInputError(
            f"{name}[{i}] = {arr[i]:g} is outside the supported range [{lo:g}, {hi:g}]"
        )
    return arr


@dataclass(frozen=True, eq=False)
class ResolvedLimits:
    vel: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray

    def __eq__(self, other) -> bool:
        return isinstance(other, ResolvedLimits) and all(
            np.array_equal(getattr(self, f), getattr(other, f)) for f in QUANTITIES
        )

    def __getitem__(self, order: int) -> np.ndarray:
        """The limit on the derivative of this order: 1 vel, 2 acc, 3 jerk."""
        return (self.vel, self.acc, self.jerk)[order - 1]

    def as_dict(self) -> dict[str, list[float]]:
        return {f: getattr(self, f).tolist() for f in QUANTITIES}

    def minimum(self, other: dict) -> ResolvedLimits:
        """Per axis the smaller of these limits and ``other``'s (None: no limit there)."""
        out = {}
        for f in QUANTITIES:
            mine, theirs = getattr(self, f), other.get(f)
            value = mine if theirs is None else np.minimum(mine, theirs)
            value.setflags(write=False)
            out[f] = value
        return ResolvedLimits(**out)


def as_limits(name: str, value) -> Limits:
    """``value`` (None, a ``Limits`` or a dict with vel / acc / jerk) as a ``Limits``."""
    if value is None:
        return Limits()
    if isinstance(value, dict):
        unknown = set(value) - set(QUANTITIES)
        if unknown:
            raise InvalidInputError(
                f"{name} has unknown key(s) {sorted(unknown)}; use vel, acc, jerk"
            )
        return Limits(**value)
    if not isinstance(value, Limits):
        raise InvalidInputError(f"{name} must be a webviz.Limits, got {type(value).__name__}")
    return value


def robot_limits(joint_limits, vel_default: np.ndarray, dof: int) -> dict:
    """The robot's joint rate limits: {"vel": (dof,), "acc": (dof,) or None, "jerk": ...}.

    ``joint_limits`` is None, a ``Limits`` or a dict with vel / acc / jerk; the speed defaults
    to the URDF's, acceleration and jerk to none.
    """
    joint_limits = as_limits("joint_limits", joint_limits)
    out = {}
    for field in QUANTITIES:
        value = getattr(joint_limits, field)
        if value is None and field == "vel":
            value = vel_default
        out[field] = None if value is None else per_axis(f"joint {_NAMES[field]}", value, dof)
    return out
