"""Poses and what every kinematics module shares: input checks, rotation errors, IK results.

Conventions: base frame z up; ``q`` in radians (metres for prismatic joints), shape (dof,) or
(..., dof); a pose ``T`` is a 4x4 homogeneous base->tool transform, shape (4, 4) or
(..., 4, 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import finite_array
from .errors import InvalidInputError, NotConvergedError

TAU = 2.0 * math.pi
RIGID_TOL = 1e-9  # how far from a rigid transform an input pose may be
POSE_TOL = 1e-9  # every analytic IK solution reproduces its pose to this (m and rotation entries)


def joints(arm, q, name: str = "q") -> np.ndarray:
    return finite_array(name, q, last=(arm.dof,))


def pose(T, name: str = "T") -> np.ndarray:
    """T as (..., 4, 4) float array, checked to be a rigid transform (to RIGID_TOL)."""
    T = finite_array(name, T, last=(4, 4))
    if T.ndim == 2:  # one pose: a few small numpy calls beat the component-wise path
        (x0, x1, x2, _), (y0, y1, y2, _), (z0, z1, z2, _), (b0, b1, b2, b3) = T.tolist()
        bottom = max(abs(b0), abs(b1), abs(b2), abs(b3 - 1.0))
        cols = ((x0, y0, z0), (x1, y1, z1), (x2, y2, z2))
        ortho = max(
            abs(u[0] * v[0] + u[1] * v[1] + u[2] * v[2] - (i == j))
            for i, u in enumerate(cols)
            for j, v in enumerate(cols)
            if j >= i
        )
        det = x2 * (y0 * z1 - z0 * y1) + y2 * (z0 * x1 - x0 * z1) + z2 * (x0 * y1 - y0 * x1)
    else:
        C = np.moveaxis(T.reshape(T.shape[:-2] + (16,)), -1, 0)  # C[4 * row + col]
        bottom = np.maximum.reduce([np.abs(C[12]), np.abs(C[13]), np.abs(C[14]), np.abs(C[15] - 1)])
        cols = [(C[j], C[4 + j], C[8 + j]) for j in range(3)]
        ortho = np.zeros(T.shape[:-2])
        for i in range(3):
            for j in range(i, 3):
                dot = cols[i][0] * cols[j][0] + cols[i][1] * cols[j][1] + cols[i][2] * cols[j][2]
                ortho = np.maximum(ortho, np.abs(dot - (i == j)))
        (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = cols
        det = x2 * (y0 * z1 - z0 * y1) + y2 * (z0 * x1 - x0 * z1) + z2 * (x0 * y1 - y0 * x1)
    bad = np.asarray((bottom > RIGID_TOL) | (ortho > RIGID_TOL) | (det <= 0))
    if bad.any():
        i = np.unravel_index(int(np.flatnonzero(bad)[0]), bad.shape) if bad.ndim else ()
        where = f"[{', '.join(map(str, i))}]" if bad.ndim else ""
        bottom, ortho, det = (np.asarray(v)[i] for v in (bottom, ortho, det))
        if bottom > RIGID_TOL:
            why = f"its bottom row is {T[i][3].tolist()}, not [0, 0, 0, 1]"
        elif ortho > RIGID_TOL:
            why = f"its rotation part is not orthonormal (max |R^T R - I| = {ortho:.3g})"
        else:
            why = f"its rotation part has determinant {det:.3g}, not +1"
        raise InvalidInputError(f"{name}{where} is not a rigid transform: {why}")
    return T


@dataclass(frozen=True, eq=False)
class IKResult:
    """Outcome of ``ik_numeric``. ``solved``: what was solved for ("pose", "position", or
    "position and the nearest orientation" for arms of fewer than 6 joints). ``error`` is
    max(position error in m, rotation error in rad) for a pose, the position error for a
    position, and for the nearest orientation max(position error, stationarity of the
    rotation angle); ``converged`` iff ``error <= tol``. ``orientation_error``: the rotation
    angle (rad) from the tool's orientation to the target's."""

    q: np.ndarray
    converged: bool
    iterations: int
    error: float
    position_error: float
    orientation_error: float
    restarts: int
    tol: float
    solved: str = "pose"

    def solution(self) -> np.ndarray:
        """``q`` if converged, else raise NotConvergedError."""
        if not self.converged:
            raise NotConvergedError(
                f"numerical IK did not converge: error {self.error:.3g} > tol {self.tol:.3g} "
                f"after {self.iterations} iterations and {self.restarts} restarts"
            )
        return self.q


def rotation_error(Rt, R):
    """Rotation vector (base frame) of Rt R^T: the turn that takes R to Rt. Pure Python."""
    (a0, a1, a2), (a3, a4, a5), (a6, a7, a8) = Rt
    (b0, b1, b2), (b3, b4, b5), (b6, b7, b8) = R
    e00 = a0 * b0 + a1 * b1 + a2 * b2
    e11 = a3 * b3 + a4 * b4 + a5 * b5
    e22 = a6 * b6 + a7 * b7 + a8 * b8
    e01, e10 = a0 * b3 + a1 * b4 + a2 * b5, a3 * b0 + a4 * b1 + a5 * b2
    e02, e20 = a0 * b6 + a1 * b7 + a2 * b8, a6 * b0 + a7 * b1 + a8 * b2
    e12, e21 = a3 * b6 + a4 * b7 + a5 * b8, a6 * b3 + a7 * b4 + a8 * b5
    vx, vy, vz = 0.5 * (e21 - e12), 0.5 * (e02 - e20), 0.5 * (e10 - e01)
    sin_t = math.sqrt(vx * vx + vy * vy + vz * vz)
    cos_t = 0.5 * (e00 + e11 + e22 - 1.0)
    if sin_t > 1e-9:
        f = math.atan2(sin_t, cos_t) / sin_t
        return vx * f, vy * f, vz * f
    if cos_t > 0:
        return vx, vy, vz
    E = ((e00, e01, e02), (e10, e11, e12), (e20, e21, e22))  # a half turn: axis from a column
    k = max(range(3), key=lambda i: E[i][i])
    axis = [E[i][k] + (1.0 if i == k else 0.0) for i in range(3)]
    norm = math.sqrt(sum(x * x for x in axis))
    return tuple(math.pi * x / norm for x in axis)


def solve_spd(A, b):
    """Solve A x = b for a small symmetric positive-definite A (lists), in place, pure Python."""
    n = len(b)
    for i in range(n):
        Ai, pivot = A[i], A[i][i]
        for r in range(i + 1, n):
            Ar = A[r]
            f = Ar[i] / pivot
            for c in range(i + 1, n):
                Ar[c] -= f * Ai[c]
            b[r] -= f * b[i]
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        Ai, s = A[i], b[i]
        for c in range(i + 1, n):
            s -= Ai[c] * x[c]
        x[i] = s / Ai[i]
    return x
