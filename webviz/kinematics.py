"""Kinematics of any robot, behind one interface the planner and the app use without knowing
which robot it is (numpy, no viser).

- ``fk``, ``jacobian``: exact, batched, for any serial chain (``webviz.chain``); for the seed's
  5-DOF family, its closed forms (``webviz.arm5``, the same values).
- ``ik_numeric``: numerical IK for any chain, joint limits as hard bounds
  (``webviz.numeric_ik``: full pose for 6 or more joints, position and the nearest
  orientation for fewer, the configuration nearest a reference for redundant arms).
- ``ik``: every analytic solution, for the arms that have one (the seed's family); other
  arms raise an InvalidInputError that points to ``ik_numeric``.
- ``resolved_rate``: joint velocities for a tool velocity (damped pseudo-inverse).
- ``tool_pose`` / ``tool_target`` / ``ToolTarget`` / ``BRANCHES``: the seed family's
  pitch/roll parameterisation of the poses a 5-DOF arm of it can hold, and its IK branches.

Conventions: base frame z up; ``q`` in radians (metres for prismatic joints), (dof,) or
(..., dof); a pose ``T`` is a 4x4 homogeneous base->tool transform, (4, 4) or (..., 4, 4).
"""

from __future__ import annotations

import numpy as np

from . import arm5, chain
from ._checks import finite_array, number
from .arm5 import BRANCHES, ToolTarget, dh_fk, dh_frames, tool_pose, tool_target
from .errors import InfeasibleError, InvalidInputError
from .numeric_ik import ik_numeric
from .pose import POSE_TOL, RIGID_TOL, IKResult, joints

__all__ = [
    "BRANCHES",
    "POSE_TOL",
    "RIGID_TOL",
    "IKResult",
    "ToolTarget",
    "dh_fk",
    "dh_frames",
    "fk",
    "ik",
    "ik_numeric",
    "jacobian",
    "resolved_rate",
    "tool_pose",
    "tool_target",
]


def fk(arm, q) -> np.ndarray:
    """Base->tool transform(s) for q (dof,) or (..., dof) -> (4, 4) or (..., 4, 4).

    Out-of-limit q is computed as given (never clipped).
    """
    return arm5.fk(arm, q) if arm.family is not None else chain.fk(arm, q)


def jacobian(arm, q) -> np.ndarray:
    """Geometric Jacobian (6, dof) or (..., 6, dof): linear rows then angular rows, base frame.

    Column i maps q_dot[i] to the tool centre point's linear velocity and the tool's angular
    velocity, both expressed in the base frame.
    """
    return arm5.jacobian(arm, q) if arm.family is not None else chain.jacobian(arm, q)


def has_analytic_ik(arm) -> bool:
    return arm.family is not None


def ik(arm, T, *, tol: float = POSE_TOL) -> np.ndarray:
    """Every analytic inverse-kinematics solution of pose(s) T (the seed's 5-DOF family; see
    ``webviz.arm5.ik`` for the order and the shapes). Other arms have no closed form here:
    InvalidInputError, pointing to ``ik_numeric``."""
    if arm.family is None:
        raise InvalidInputError(
            f"{arm.name} has no analytic IK (only the seed's 5-DOF arm family has one); use "
            "webviz.ik_numeric(arm, T), which solves any chain"
        )
    return arm5.ik(arm, T, tol=tol)


def resolved_rate(arm, q, twist, *, damping: float = 1e-3) -> np.ndarray:
    """Joint velocities that best produce a tool velocity (damped pseudo-inverse).

    ``twist`` is (6,) [vx, vy, vz, wx, wy, wz] in the base frame (m/s, rad/s), or (3,) for the
    tool centre point's linear velocity only. Returns q_dot = J^T (J J^T + damping^2 I)^-1 twist,
    which stays bounded near singularities (an arm of fewer than 6 joints meets the 6-D twist
    in least squares; with ``damping=0`` this is the plain pseudo-inverse, defined away from
    singularities).
    """
    q = joints(arm, q)
    twist = finite_array("twist", twist)
    if twist.shape[-1:] not in ((6,), (3,)):
        raise InvalidInputError(f"twist must have shape (..., 6) or (..., 3), got {twist.shape}")
    damping = number("damping", damping)
    if damping < 0:
        raise InvalidInputError(f"damping = {damping} must be >= 0")
    J = jacobian(arm, q)[..., : twist.shape[-1], :]
    Jt = np.swapaxes(J, -1, -2)
    rows, cols = J.shape[-2:]
    # the same damped inverse, solved in the smaller space (exact at damping 0 for full rank)
    try:
        if rows > cols:
            A = Jt @ J + damping**2 * np.eye(cols)
            return np.linalg.solve(A, (Jt @ twist[..., None]))[..., 0]
        A = J @ Jt + damping**2 * np.eye(rows)
        return (Jt @ np.linalg.solve(A, twist[..., None]))[..., 0]
    except np.linalg.LinAlgError:
        raise InfeasibleError(
            "the Jacobian is singular at this configuration (the arm is at a singularity): "
            "no joint velocity gives this tool velocity; use damping > 0"
        ) from None
