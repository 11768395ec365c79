"""Kinematic limits: what a planner may use, per axis, in SI units."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError

#: Defaults when neither the caller nor the arm gives a limit. Joint space: the URDF's speed
#: limit (2 pi rad/s for the built-in arm), 10 rad/s^2, 100 rad/s^3. Task space: 0.5 m/s,
#: 2 m/s^2, 20 m/s^3 for the tool centre point along x, y and z.
JOINT_DEFAULTS = {"acc": 10.0, "jerk": 100.0}
TASK_DEFAULTS = {"vel": 0.5, "acc": 2.0, "jerk": 20.0}

_NAMES = {"vel": "vmax", "acc": "amax", "jerk": "jmax"}


@dataclass(frozen=True)
class Limits:
    """Velocity, acceleration and jerk limits: scalars (every axis) or one value per axis.

    ``None`` means the default: the arm's URDF speed limit and ``JOINT_DEFAULTS`` in joint space,
    ``TASK_DEFAULTS`` in task space. Units: rad/s, rad/s^2, rad/s^3 (joints); m/s... (task).
    """

    vel: float | tuple[float, ...] | None = None
    acc: float | tuple[float, ...] | None = None
    jerk: float | tuple[float, ...] | None = None

    def resolve(self, dim: int, defaults: dict[str, object]) -> ResolvedLimits:
        """Per-axis arrays (dim,), validated: every value finite and > 0."""
        out = {}
        for field in ("vel", "acc", "jerk"):
            value = getattr(self, field)
            out[field] = per_axis(_NAMES[field], defaults[field] if value is None else value, dim)
        return ResolvedLimits(**out)


def per_axis(name: str, value, dim: int) -> np.ndarray:
    """A limit as a read-only (dim,) array of finite positive floats, or InvalidInputError."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a number or one per axis, got {value!r}") from exc
    if arr.ndim == 0:
        arr = np.full(dim, float(arr))
    elif arr.shape != (dim,):
        raise InvalidInputError(f"{name} must be one number or {dim} (one per axis), "
                                f"got {arr.size}")
    bad = ~(np.isfinite(arr) & (arr > 0))
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidInputError(f"{name}[{i}] = {arr[i]} must be > 0")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class ResolvedLimits:
    vel: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray

    def __eq__(self, other) -> bool:
        return isinstance(other, ResolvedLimits) and all(
            np.array_equal(getattr(self, f), getattr(other, f)) for f in ("vel", "acc", "jerk"))

    def __getitem__(self, order: int) -> np.ndarray:
        """The limit on the derivative of this order: 1 vel, 2 acc, 3 jerk."""
        return (self.vel, self.acc, self.jerk)[order - 1]

    def as_dict(self) -> dict[str, list[float]]:
        return {f: getattr(self, f).tolist() for f in ("vel", "acc", "jerk")}
