"""Forward, inverse and velocity kinematics of webviz's 5-DOF arm family (pure numpy).

Conventions: base frame z up; ``q`` in radians, shape (dof,) or (..., dof); a pose ``T`` is a
4x4 homogeneous base->tool transform, shape (4, 4) or (..., 4, 4).

Geometry used throughout. With ``phi2 = -q2``, ``phi3 = phi2 + q3``, ``phi4 = phi3 - q4`` the
angles of the upper arm, forearm and approach axis from the vertical, in the vertical plane at
azimuth q1, and ``L = l4 + l5``:

    rho = l2 sin(phi2) + l3 sin(phi3) + L sin(phi4)      (radial distance of the tool)
    z   = l1 + l2 cos(phi2) + l3 cos(phi3) + L cos(phi4)
    T   = [Rz(q1) Ry(phi4) Rz(q5),  (rho cos q1, rho sin q1, z)]

which equals the seed's DH product H1 H2 H3 H4 H5 (``dh_fk``, kept as the reference).
A 5-DOF arm cannot reach every orientation: the approach axis (the tool's z axis) always lies
in the vertical plane through the base axis and the wrist. ``tool_pose`` builds poses that
satisfy this from a position, an approach pitch and a roll; ``tool_target`` goes back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from ._checks import finite_array, number, positive, whole
from .arm import Arm
from .errors import InfeasibleError, InvalidInputError, NotConvergedError

TAU = 2.0 * math.pi
RIGID_TOL = 1e-9  # how far from a rigid transform an input pose may be
POSE_TOL = 1e-9  # every analytic IK solution reproduces its pose to this (m and rotation entries)


# ----------------------------------------------------------------------------- validation


def _joints(arm: Arm, q, name: str = "q") -> np.ndarray:
    return finite_array(name, q, last=(arm.dof,))


def _pose(T, name: str = "T") -> np.ndarray:
    """T as (..., 4, 4) float array, checked to be a rigid transform (to RIGID_TOL)."""
    T = finite_array(name, T, last=(4, 4))
    if T.ndim == 2:  # one pose: a few small numpy calls beat the component-wise path
        (x0, x1, x2, _), (y0, y1, y2, _), (z0, z1, z2, _), (b0, b1, b2, b3) = T.tolist()
        bottom = max(abs(b0), abs(b1), abs(b2), abs(b3 - 1.0))
        cols = ((x0, y0, z0), (x1, y1, z1), (x2, y2, z2))
        ortho = max(abs(u[0] * v[0] + u[1] * v[1] + u[2] * v[2] - (i == j))
                    for i, u in enumerate(cols) for j, v in enumerate(cols) if j >= i)
        det = x2 * (y0 * z1 - z0 * y1) + y2 * (z0 * x1 - x0 * z1) + z2 * (x0 * y1 - y0 * x1)
    else:
        C = np.moveaxis(T.reshape(T.shape[:-2] + (16,)), -1, 0)  # C[4 * row + col]
        bottom = np.maximum.reduce([np.abs(C[12]), np.abs(C[13]), np.abs(C[14]),
                                    np.abs(C[15] - 1)])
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


# ----------------------------------------------------------------------------- forward


def _plane_angles(q: np.ndarray):
    q2, q3, q4 = q[..., 1], q[..., 2], q[..., 3]
    phi2 = -q2
    phi3 = phi2 + q3
    return phi2, phi3, phi3 - q4


def _fk_parts(lengths, q1, q2, q3, q4, q5):
    """fk as 12 arrays (R00, R01, R02, px, R10, R11, R12, py, R20, R21, R22, pz), row-major."""
    l1, l2, l3, l4, l5 = lengths
    phi2 = -q2
    phi3 = phi2 + q3
    phi4 = phi3 - q4
    c1, s1 = np.cos(q1), np.sin(q1)
    c4, s4 = np.cos(phi4), np.sin(phi4)
    c5, s5 = np.cos(q5), np.sin(q5)
    rho = l2 * np.sin(phi2) + l3 * np.sin(phi3) + (l4 + l5) * s4
    z = l1 + l2 * np.cos(phi2) + l3 * np.cos(phi3) + (l4 + l5) * c4
    c4c5, c4s5 = c4 * c5, c4 * s5
    return (c1 * c4c5 - s1 * s5, -c1 * c4s5 - s1 * c5, c1 * s4, c1 * rho,
            s1 * c4c5 + c1 * s5, -s1 * c4s5 + c1 * c5, s1 * s4, s1 * rho,
            -s4 * c5, s4 * s5, c4, z)


def fk(arm: Arm, q) -> np.ndarray:
    """Base->tool transform(s) for q (dof,) or (..., dof) -> (4, 4) or (..., 4, 4).

    Out-of-limit q is computed as given (never clipped).
    """
    q = _joints(arm, q)
    parts = _fk_parts(arm.lengths, *np.moveaxis(q, -1, 0))
    T = np.empty((16,) + q.shape[:-1])
    T[:12] = parts
    T[12:15] = 0.0
    T[15] = 1.0
    return np.moveaxis(T, 0, -1).reshape(q.shape[:-1] + (4, 4))


def dh_fk(arm: Arm, q) -> np.ndarray:
    """The same transform as ``fk``, as the product of the standard DH matrices H1...H5.

    Slower; kept as the seed's definition that ``fk`` and the URDF are tested against.
    """
    return dh_frames(arm, q)[..., -1, :, :]


def dh_frames(arm: Arm, q) -> np.ndarray:
    """Every partial product H1...Hi of the DH table (..., dof, 4, 4): the DH frames."""
    q = _joints(arm, q)
    T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4)).copy()
    frames = []
    for i, (offset, d, a, alpha) in enumerate(arm.dh):
        th = q[..., i] + offset
        ct, st, ca, sa = np.cos(th), np.sin(th), math.cos(alpha), math.sin(alpha)
        H = np.zeros(q.shape[:-1] + (4, 4))
        H[..., 0, 0], H[..., 0, 1], H[..., 0, 2], H[..., 0, 3] = ct, -st * ca, st * sa, a * ct
        H[..., 1, 0], H[..., 1, 1], H[..., 1, 2], H[..., 1, 3] = st, ct * ca, -ct * sa, a * st
        H[..., 2, 1], H[..., 2, 2], H[..., 2, 3] = sa, ca, d
        H[..., 3, 3] = 1.0
        T = T @ H
        frames.append(T)
    return np.stack(frames, axis=-3)


def jacobian(arm: Arm, q) -> np.ndarray:
    """Geometric Jacobian (6, dof) or (..., 6, dof): linear rows then angular rows, base frame.

    Column i maps q_dot[i] to the tool centre point's linear velocity and the tool's angular
    velocity, both expressed in the base frame.
    """
    q = _joints(arm, q)
    l1, l2, l3, _, _ = arm.lengths
    phi2, phi3, _ = _plane_angles(q)
    T = fk(arm, q)
    p = T[..., :3, 3]
    c1, s1 = np.cos(q[..., 0]), np.sin(q[..., 0])
    zero = np.zeros_like(c1)
    pitch_axis = np.stack([s1, -c1, zero], axis=-1)  # joint 2's axis, Rz(q1) (0, -1, 0)
    up = np.stack([zero, zero, np.ones_like(c1)], axis=-1)
    radial = np.stack([c1, s1, zero], axis=-1)
    o2 = l1 * up
    o3 = o2 + l2 * (np.sin(phi2)[..., None] * radial + np.cos(phi2)[..., None] * up)
    o4 = o3 + l3 * (np.sin(phi3)[..., None] * radial + np.cos(phi3)[..., None] * up)
    w = np.stack([up, pitch_axis, -pitch_axis, pitch_axis, T[..., :3, 2]], axis=-1)  # (...,3,5)
    origins = np.stack([np.zeros_like(p), o2, o3, o4, p], axis=-1)
    lever = p[..., :, None] - origins
    J = np.empty(q.shape[:-1] + (6, 5))
    J[..., :3, :] = np.cross(w, lever, axis=-2)
    J[..., 3:, :] = w
    return J


# ----------------------------------------------------------------------------- task-space targets


class ToolTarget(NamedTuple):
    """A tool pose a 5-DOF arm can hold: position (m), approach pitch and roll (rad).

    ``pitch`` is the approach axis's angle above the horizontal, measured in the vertical plane
    through the base axis and the tool, from the direction pointing away from the base: 0 points
    outward, pi/2 straight up, -pi/2 straight down, pi back toward the base. ``roll`` turns the
    tool about its approach axis (it equals q5 on the arm's front branches).
    """

    position: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray


def _azimuth(position: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    horizontal = np.hypot(position[..., 0], position[..., 1])
    psi = np.arctan2(position[..., 1], position[..., 0])
    return np.where(horizontal > 1e-12, psi, fallback)


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(np.shape(a) + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(np.shape(a) + (3, 3))
    R[..., 0, 0], R[..., 0, 2], R[..., 2, 0], R[..., 2, 2], R[..., 1, 1] = c, s, -s, c, 1.0
    return R


def tool_pose(position, pitch, roll=0.0) -> np.ndarray:
    """The base->tool transform (..., 4, 4) of a tool target (see ``ToolTarget``).

    Always a pose the arm's structure allows (reachability still depends on distance and limits).
    On the base axis, where the vertical plane is not defined, the plane x-z (azimuth 0) is used.
    """
    p = finite_array("position", position, last=(3,))
    pitch = finite_array("pitch", pitch)
    roll = finite_array("roll", roll)
    psi = _azimuth(p, np.zeros(p.shape[:-1]))
    shape = np.broadcast_shapes(psi.shape, pitch.shape, roll.shape)
    R = _rz(np.broadcast_to(psi, shape)) @ _ry(np.broadcast_to(math.pi / 2 - pitch, shape)) \
        @ _rz(np.broadcast_to(roll, shape))
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = np.broadcast_to(p, shape + (3,))
    T[..., 3, 3] = 1.0
    return T


def tool_target(T) -> ToolTarget:
    """Position, pitch and roll of a pose; inverse of ``tool_pose`` for the poses it makes.

    Any other rotation is first turned about the vertical (the smaller way) until its approach
    axis lies in the vertical plane through the base axis and the tool: the nearest pose a 5-DOF
    arm can hold with that approach elevation. Useful for a free 6-DOF gizmo.
    """
    T = _pose(T)
    p, R = T[..., :3, 3], T[..., :3, :3]
    a = R[..., :, 2]
    a_az = np.arctan2(a[..., 1], a[..., 0])
    a_h = np.hypot(a[..., 0], a[..., 1])
    psi = _azimuth(p, np.where(a_h > 1e-12, a_az, 0.0))
    outward = np.cos(a_az - psi) >= 0
    delta = np.where(a_h > 1e-12, psi - a_az + np.where(outward, 0.0, math.pi), 0.0)
    R = _rz(delta) @ R
    a = R[..., :, 2]
    along = a[..., 0] * np.cos(psi) + a[..., 1] * np.sin(psi)
    pitch = np.arctan2(a[..., 2], along)
    N = np.swapaxes(_rz(psi) @ _ry(math.pi / 2 - pitch), -1, -2) @ R
    roll = np.arctan2(N[..., 1, 0], N[..., 0, 0])
    return ToolTarget(p.copy(), pitch, roll)


# ----------------------------------------------------------------------------- analytic IK

#: The analytic IK's branch slots, in order: shoulder (q1 toward the wrist, or q1 + pi) x elbow.
BRANCHES = ("front, q3 >= 0", "front, q3 <= 0", "back, q3 >= 0", "back, q3 <= 0")


def _wrap(x):
    return x - TAU * np.floor((x + math.pi) / TAU)


def _ik_slots(arm: Arm, T: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Candidates of every branch for poses T (N, 4, 4): q (N, 4, 5) and valid (N, 4).

    The seed's derivation has 2 x 2 x 2 combinations: q1 = atan2(y, x) or + pi, r = +-sqrt(x^2 +
    y^2), elbow +-(pi - beta). The sign of r is not free: it is the wrist's coordinate along the
    arm's radial direction (cos q1, sin q1), so r = x cos q1 + y sin q1. The other four
    combinations put the wrist on the wrong side of the base axis and never reproduce the pose
    (with the wrist on the axis they coincide with these four); tests/test_ik.py checks this
    against a literal enumeration of all eight.

    Works on (N,) arrays per component, which is several times faster than arrays with a short
    last axis, and uses that the back branch (q1 + pi) mirrors the front one: r -> -r, so
    phi2 -> atan2(-r, s) and phi4 -> -phi4, q5 -> q5 + pi; the elbow's two signs negate q3.
    """
    l1, l2, l3, l4, l5 = arm.lengths
    L = l4 + l5
    n = len(T)
    C = np.ascontiguousarray(T.reshape(n, 16).T)  # C[4 * row + col] is (N,)
    ax, ay, az = C[2], C[6], C[10]
    wx, wy, wz = C[3] - L * ax, C[7] - L * ay, C[11] - L * az
    w_h = np.hypot(wx, wy)
    a_h = np.hypot(ax, ay)
    # q1 turns the arm's vertical plane onto the wrist or, with the wrist on the base axis, onto
    # the approach axis; with both vertical q1 is free and 0 is used (q5 takes up the turn).
    on_axis = w_h <= 1e-6
    psi = np.arctan2(np.where(on_axis, ay, wy), np.where(on_axis, ax, wx))
    psi[on_axis & (a_h <= 1e-12)] = 0.0
    c1, s1 = np.cos(psi), np.sin(psi)
    r = wx * c1 + wy * s1  # the wrist's radial coordinate on the front branch
    s = wz - l1
    c = (r**2 + s**2 - l2**2 - l3**2) / (2 * l2 * l3)
    # a stretched elbow (|c| = 1) is ill-conditioned: snap what rounding moved off it
    c = np.where(np.abs(np.abs(c) - 1.0) <= 1e-12, np.sign(c), c)
    reach_ok = np.abs(c) <= 1.0
    cc = np.clip(c, -1.0, 1.0)
    q3 = np.arccos(cc)
    beta = np.arctan2(l3 * np.sqrt(1.0 - cc * cc), l2 + l3 * cc)  # = atan2(l3 sin q3, ...)
    gamma = np.arctan2(r, s), np.arctan2(-r, s)  # front, back
    phi4 = np.arctan2(ax * c1 + ay * s1, az)
    # q5 from Ry(phi4)^T Rz(q1)^T R
    n00 = c1 * C[0] + s1 * C[4]
    n10 = -s1 * C[0] + c1 * C[4]
    q5 = np.arctan2(n10, np.cos(phi4) * n00 - np.sin(phi4) * C[8])

    q = np.empty((5, 4, n))  # joint, slot, pose
    for slot, (back, sign) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
        phi2 = gamma[back] - sign * beta
        p4 = -phi4 if back else phi4
        q[0, slot] = psi + math.pi * back
        q[1, slot] = -phi2
        q[2, slot] = sign * q3
        q[3, slot] = phi2 + sign * q3 - p4
        q[4, slot] = q5 + math.pi * back

    # each angle into its limits (adding a multiple of 2 pi), else the slot is out
    valid = np.broadcast_to(reach_ok, (4, n)).copy()
    for i, (lo, hi) in enumerate(arm.limits):
        base = lo - 1e-10
        qi = q[i] - TAU * np.floor((q[i] - base) / TAU)  # the representative just above lo
        valid &= qi <= hi + 1e-10
        np.clip(qi, lo, hi, out=q[i])

    # every remaining candidate must reproduce the whole pose
    slot, pose = np.nonzero(valid)
    cand = q[:, slot, pose]
    err = np.zeros(len(pose))
    for k, part in enumerate(_fk_parts(arm.lengths, *cand)):
        err = np.maximum(err, np.abs(part - C[k, pose]))
    valid[slot, pose] = err <= tol

    # drop duplicates (same angles modulo 2 pi), keeping the first slot
    for j in range(1, 4):
        for i in range(j):
            d = np.zeros(n)
            for qk in q:
                d = np.maximum(d, np.abs(_wrap(qk[j] - qk[i])))
            valid[j] &= ~(valid[i] & (d < 1e-9))
    out = q.transpose(2, 1, 0) + 0.0  # (N, 4, 5), and no -0.0
    out[~valid.T] = np.nan
    return out, valid.T


def ik(arm: Arm, T, *, tol: float = POSE_TOL) -> np.ndarray:
    """Every analytic inverse-kinematics solution of pose(s) T.

    ``T`` (4, 4) -> array (k, dof), k = 0 when the pose is unreachable (too far, too close, an
    orientation a 5-DOF arm cannot hold, or outside the joint limits). Each solution lies within
    the joint limits and reproduces the **whole** pose (position and rotation) to ``tol``.

    Order: the slots of ``BRANCHES``: q1 toward the wrist ("front") before q1 + pi ("back");
    within each, the elbow with q3 >= 0 before q3 <= 0. Slots that fail or repeat an earlier
    solution (modulo 2 pi) are dropped. With the wrist on the base axis q1 follows the approach
    axis; with the approach vertical as well, q1 is free and 0 is used (q5 absorbs the rotation).

    ``T`` (..., 4, 4) -> array (..., 4, dof), one row per slot of ``BRANCHES``, NaN where that
    combination gives no (new) solution: ``ok = ~np.isnan(sols[..., 0])``.
    """
    T = _pose(T)
    tol = positive("tol", tol)
    flat = T.reshape(-1, 4, 4)
    q, valid = _ik_slots(arm, flat, tol)
    if T.ndim == 2:
        return q[0][valid[0]]
    return q.reshape(T.shape[:-2] + (len(BRANCHES), arm.dof))


# ----------------------------------------------------------------------------- numerical IK


@dataclass(frozen=True, eq=False)
class IKResult:
    """Outcome of ``ik_numeric``. ``error`` is max(position error in m, rotation error in rad)
    (position only when solving for position only); ``converged`` iff ``error <= tol``."""

    q: np.ndarray
    converged: bool
    iterations: int
    error: float
    position_error: float
    orientation_error: float
    restarts: int
    tol: float

    def solution(self) -> np.ndarray:
        """``q`` if converged, else raise NotConvergedError."""
        if not self.converged:
            raise NotConvergedError(
                f"numerical IK did not converge: error {self.error:.3g} > tol {self.tol:.3g} "
                f"after {self.iterations} iterations and {self.restarts} restarts")
        return self.q


def _pose_jacobian_scalar(lengths, q):
    """Position, rotation (row-major 3x3) and 6x5 Jacobian of one configuration, pure Python.

    The same closed forms as ``fk`` and ``jacobian``; scalar math is ~10x faster than numpy on
    one configuration, which is what an iterative solver needs.
    """
    l1, l2, l3, l4, l5 = lengths
    L = l4 + l5
    q1, q2, q3, q4, q5 = q
    phi2 = -q2
    phi3 = phi2 + q3
    phi4 = phi3 - q4
    c1, s1 = math.cos(q1), math.sin(q1)
    c2, s2 = math.cos(phi2), math.sin(phi2)
    c3, s3 = math.cos(phi3), math.sin(phi3)
    c4, s4 = math.cos(phi4), math.sin(phi4)
    c5, s5 = math.cos(q5), math.sin(q5)
    rho3 = l2 * s2
    z3 = l1 + l2 * c2
    rho4 = rho3 + l3 * s3
    z4 = z3 + l3 * c3
    rho = rho4 + L * s4
    z = z4 + L * c4
    p = (c1 * rho, s1 * rho, z)
    R = (
        (c1 * c4 * c5 - s1 * s5, -c1 * c4 * s5 - s1 * c5, c1 * s4),
        (s1 * c4 * c5 + c1 * s5, -s1 * c4 * s5 + c1 * c5, s1 * s4),
        (-s4 * c5, s4 * s5, c4),
    )
    # In the arm plane, a pitch joint at (rho_o, z_o) rotating by +1 about (s1, -c1, 0) moves
    # the tool by (z - z_o) radially and -(rho - rho_o) vertically (phi decreases).
    def pitch(rho_o, z_o, sign):
        dr, dz = sign * -(z - z_o), sign * (rho - rho_o)
        return (c1 * dr, s1 * dr, dz, sign * s1, sign * -c1, 0.0)

    col1 = (-s1 * rho, c1 * rho, 0.0, 0.0, 0.0, 1.0)
    col2 = pitch(0.0, l1, 1.0)
    col3 = pitch(rho3, z3, -1.0)
    col4 = pitch(rho4, z4, 1.0)
    col5 = (0.0, 0.0, 0.0, c1 * s4, s1 * s4, c4)
    return p, R, (col1, col2, col3, col4, col5)


def _rotation_error(Rt, R):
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


def _solve_spd(A, b):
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


def ik_numeric(
    arm: Arm,
    T,
    q0=None,
    position_only: bool = False,
    *,
    tol: float = 1e-9,
    max_iterations: int = 60,
    restarts: int = 100,
    seed: int = 0,
) -> IKResult:
    """Numerical IK: Levenberg-Marquardt (damped least squares) within the joint limits.

    ``T`` is a pose (4, 4), or with ``position_only=True`` a pose or a tool position (3,).
    Starts from ``q0`` (default: the middle of the joint ranges), then, while not converged,
    from up to ``restarts`` random configurations drawn with ``seed`` (deterministic). Each
    step solves (J^T J + lambda I) dq = J^T e, e = [position error; rotation vector], and is
    projected into the limits (full-turn joints wrap); lambda shrinks 10x on an improving step
    and grows 4x otherwise, and a run that stalls (lambda > 1e4) restarts.

    Returns an ``IKResult``: ``converged`` is True only if the tool reaches the target within
    ``tol`` (m for position, rad for rotation); ``.solution()`` returns q or raises.
    The inner loop is scalar Python on purpose: for one 5x5 system it is several times faster
    than numpy's per-call overhead.
    """
    if position_only:
        target = finite_array("T", T)
        if target.shape == (4, 4):
            target = _pose(target)[:3, 3]
        elif target.shape != (3,):
            raise InvalidInputError(
                f"T must be a pose (4, 4) or a position (3,) when position_only=True, "
                f"got shape {target.shape}")
        Rt = None
    else:
        T = _pose(T)
        if T.shape != (4, 4):
            raise InvalidInputError(f"T must be one pose of shape (4, 4), got shape {T.shape}")
        target, Rt = T[:3, 3], T[:3, :3].tolist()
    tol = positive("tol", tol)
    max_iterations = whole("max_iterations", max_iterations, 1, 100_000)
    restarts = whole("restarts", restarts, 0, 100_000)
    seed = whole("seed", seed, 0)
    lo_a, hi_a = arm.limits[:, 0], arm.limits[:, 1]
    lo, hi = lo_a.tolist(), hi_a.tolist()
    full_turn = [h - low >= TAU - 1e-12 for low, h in zip(lo, hi)]
    if q0 is None:
        start = ((lo_a + hi_a) / 2).tolist()
    else:
        q0 = _joints(arm, q0, "q0")
        if q0.shape != (arm.dof,):
            raise InvalidInputError(f"q0 must have shape ({arm.dof},), got shape {q0.shape}")
        start = np.clip(q0, lo_a, hi_a).tolist()
    rng = None
    lengths = arm.lengths
    tx, ty, tz = (float(v) for v in target)
    rows = 3 if position_only else 6

    def residual(q):
        p, R, cols = _pose_jacobian_scalar(lengths, q)
        e0, e1, e2 = tx - p[0], ty - p[1], tz - p[2]
        pos_err = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        if Rt is None:
            return (e0, e1, e2), pos_err, pos_err, 0.0, cols
        r0, r1, r2 = _rotation_error(Rt, R)
        rot_err = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        return (e0, e1, e2, r0, r1, r2), max(pos_err, rot_err), pos_err, rot_err, cols

    def step(q, dq):
        out = []
        for i in range(5):
            v = q[i] + dq[i]
            out.append(lo[i] + (v - lo[i]) % TAU if full_turn[i] else min(max(v, lo[i]), hi[i]))
        return out

    total, best, attempt = 0, None, 0
    for attempt in range(restarts + 1):
        if attempt == 0:
            q = start
        else:
            rng = rng or np.random.default_rng(seed)
            q = rng.uniform(lo_a, hi_a).tolist()
        e, err, pos_err, rot_err, cols = residual(q)
        lam = 0.1
        for _ in range(max_iterations):
            if err <= tol:
                break
            total += 1
            if rows == 6:
                A = [[ci[0] * cj[0] + ci[1] * cj[1] + ci[2] * cj[2] + ci[3] * cj[3]
                      + ci[4] * cj[4] + ci[5] * cj[5] for cj in cols] for ci in cols]
                g = [ci[0] * e[0] + ci[1] * e[1] + ci[2] * e[2] + ci[3] * e[3] + ci[4] * e[4]
                     + ci[5] * e[5] for ci in cols]
            else:
                A = [[ci[0] * cj[0] + ci[1] * cj[1] + ci[2] * cj[2] for cj in cols] for ci in cols]
                g = [ci[0] * e[0] + ci[1] * e[1] + ci[2] * e[2] for ci in cols]
            for i in range(5):
                A[i][i] += lam
            q_try = step(q, _solve_spd(A, g))
            e2, err2, p2, r2, cols2 = residual(q_try)
            if err2 < err:
                q, e, err, pos_err, rot_err, cols = q_try, e2, err2, p2, r2, cols2
                lam = max(lam * 0.1, 1e-12)
            else:
                lam *= 4.0
                if lam > 1e4:
                    break  # stalled in a local minimum or against a limit: restart
        if best is None or err < best[1]:
            best = (q, err, pos_err, rot_err)
        if err <= tol:
            break
    q, err, pos_err, rot_err = best
    q = np.array(q)
    q.setflags(write=False)
    return IKResult(q=q, converged=bool(err <= tol), iterations=total, error=err,
                    position_error=pos_err, orientation_error=rot_err, restarts=attempt, tol=tol)


# ----------------------------------------------------------------------------- velocity


def resolved_rate(arm: Arm, q, twist, *, damping: float = 1e-3) -> np.ndarray:
    """Joint velocities that best produce a tool velocity (damped pseudo-inverse).

    ``twist`` is (6,) [vx, vy, vz, wx, wy, wz] in the base frame (m/s, rad/s), or (3,) for the
    tool centre point's linear velocity only. Returns q_dot = J^T (J J^T + damping^2 I)^-1 twist,
    which stays bounded near singularities (a 5-DOF arm meets the 6-D twist in least squares;
    with ``damping=0`` this is the plain pseudo-inverse, defined away from singularities).
    """
    q = _joints(arm, q)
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
            "no joint velocity gives this tool velocity; use damping > 0") from None


# ----------------------------------------------------------------------------- along a motion


def ik_jets(arm: Arm, P: np.ndarray, pitch: float, roll: float, branches=(0, 1, 2, 3)):
    """The closed-form IK along a tool path, as Taylor jets of any order.

    ``P`` (K + 1, n, 3): normalised Taylor coefficients of the tool centre point at n instants
    (``webviz.jets``); the approach pitch and the roll (see ``ToolTarget``) stay constant.
    Returns ``(q, c, rho2)``: q (K + 1, n, len(branches), dof), the joints on each of the
    ``branches`` (slots of ``BRANCHES``: q1 toward the tool's azimuth or opposite, elbow
    q3 >= 0 or <= 0); c (K + 1, n, 1), the
    cosine of the elbow angle (the tool is within reach where |c| < 1, the elbow stretched or
    folded at |c| = 1); rho2 (K + 1, n, 1), the tool's squared distance from the base axis (q1
    is undefined where it vanishes). Joint limits are not applied; angles are not unwrapped.
    """
    from . import jets as J

    l1, l2, l3, l4, l5 = arm.lengths
    L = l4 + l5
    cp, sp = math.cos(pitch), math.sin(pitch)
    px, py, pz = P[..., 0], P[..., 1], P[..., 2]
    rho2 = J.mul(px, px) + J.mul(py, py)
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = J.sqrt(rho2)
        r = J.shifted(rho, -L * cp)  # the wrist's radial coordinate along the tool's azimuth
        s = J.shifted(pz, -(L * sp + l1))
        c = J.shifted(J.mul(r, r) + J.mul(s, s), -(l2 * l2 + l3 * l3)) / (2 * l2 * l3)
        q3 = J.acos(c)
        sin3 = J.sqrt(J.shifted(-J.mul(c, c), 1.0))
        # the four angles in one go: azimuth psi, beta, gamma front, gamma back
        ys = np.stack([py, l3 * sin3, r, -r], axis=-1)
        xs = np.stack([px, J.shifted(l3 * c, l2), s, s], axis=-1)
        angles = J.atan2(ys, xs)
        psi, beta = angles[..., 0], angles[..., 1]
        q = np.empty(P.shape[:2] + (len(branches), 5))
        for slot, branch in enumerate(branches):
            back, e = branch // 2, 1.0 - 2.0 * (branch % 2)
            gamma = angles[..., 2 + back]
            phi2 = gamma - e * beta
            phi4 = math.atan2(-cp if back else cp, sp)
            q[:, :, slot, 0] = psi
            q[0, :, slot, 0] += math.pi * back
            q[:, :, slot, 1] = -phi2
            q[:, :, slot, 2] = e * q3
            q[:, :, slot, 3] = phi2 + e * q3
            q[0, :, slot, 3] -= phi4
            q[:, :, slot, 4] = 0.0
            q[0, :, slot, 4] = roll - math.pi * back
    return q, c[..., None], rho2[..., None]


def frame_heights(arm: Arm, q: np.ndarray, frames=None) -> np.ndarray:
    """Heights z (m) of the link frames that can move vertically, as jets.

    ``q`` (K + 1, ..., dof) joint jets; returns (K + 1, ..., F): for each frame of
    ``arm.moving_frames`` (the chain's link frames above the shoulder, in chain order, the tool
    centre point last), or of its indices ``frames``, its height as the joints move.
    """
    from . import jets as J

    c = J.cos(plane_angles(q))
    cos = [c[..., 0], c[..., 1], c[..., 2]]
    l1, l2, l3, _, _ = arm.lengths
    knee = (l1, l1 + l2, l1 + l2 + l3)
    base = (np.zeros_like(cos[0]), l2 * cos[0], l2 * cos[0] + l3 * cos[1])
    out = []
    chosen = arm.moving_frames if frames is None else [arm.moving_frames[i] for i in frames]
    for _, z0 in chosen:
        seg = 0 if z0 <= knee[1] else (1 if z0 <= knee[2] else 2)
        z = base[seg] + (z0 - knee[seg]) * cos[seg]
        z = z.copy()
        z[0] += l1
        out.append(z)
    return np.stack(out, axis=-1)


def plane_angles(q: np.ndarray) -> np.ndarray:
    """The arm plane's angles (phi2, phi3, phi4) from the vertical, (..., 3), of joint values
    q (..., dof); linear in q, so this maps joint polynomials' coefficients too."""
    return q @ _PLANE


#: joints -> plane angles: phi2 = -q2, phi3 = phi2 + q3, phi4 = phi3 - q4
_PLANE = np.array([[0, 0, 0], [-1, -1, -1], [0, 1, 1], [0, 0, -1], [0, 0, 0]], dtype=float)
#: joints -> (joints, plane angles), for one pass over a joint law's coefficients
JOINTS_AND_PLANE = np.hstack([np.eye(5), _PLANE])
#: the positive and negative parts of joints -> plane angles (for interval arithmetic)
PLANE_SIGNS = (np.maximum(_PLANE, 0.0), np.minimum(_PLANE, 0.0))


def frame_height_bounds(arm: Arm, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Lower bounds (..., F) of the heights of ``arm.moving_frames`` while the plane angles
    (``plane_angles``) stay within [lo, hi] (..., 3): interval arithmetic, exact for the worst
    case of each segment."""
    k = np.ceil((lo - math.pi) / TAU)  # the first odd multiple of pi at or above lo
    cmin = np.where(math.pi + TAU * k <= hi, -1.0, np.minimum(np.cos(lo), np.cos(hi)))
    return arm.lengths[0] + cmin @ _height_weights(arm)


@lru_cache(maxsize=16)
def _height_weights(arm: Arm) -> np.ndarray:
    """(3, F): each moving frame's height is l1 + sum over the plane angles of weight * cos."""
    l1, l2, l3, _, _ = arm.lengths
    knee = (l1, l1 + l2, l1 + l2 + l3)
    W = np.zeros((3, len(arm.moving_frames)))
    for i, (_, z0) in enumerate(arm.moving_frames):
        seg = 0 if z0 <= knee[1] else (1 if z0 <= knee[2] else 2)
        W[:seg, i] = (l2, l3)[:seg]
        W[seg, i] = z0 - knee[seg]
    return W


def tool_frame_heights(arm: Arm, pitch: float):
    """How each of ``arm.moving_frames`` moves vertically along a task-space path at a constant
    tool pitch: (offsets, lows, rest). A frame at or beyond the wrist is rigid with the tool:
    its height is the tool's z minus ``offsets[i]`` (a polynomial of time when the tool's path
    is). A frame on the upper arm is never lower than ``lows[i]`` (the shoulder height minus its
    distance from the shoulder). ``rest``: the indices of the others, which need the IK.
    """
    l1, l2, l3, l4, l5 = arm.lengths
    knee = (l1, l1 + l2, l1 + l2 + l3)
    sp = math.sin(pitch)
    offsets, lows, rest = {}, {}, []
    for i, (_, z0) in enumerate(arm.moving_frames):
        if z0 >= knee[2] - 1e-12:
            offsets[i] = (l4 + l5 - (z0 - knee[2])) * sp
        elif z0 <= knee[1] + 1e-12 and l1 - (z0 - l1) >= 0.0:
            lows[i] = l1 - (z0 - l1)
        else:
            rest.append(i)
    return offsets, lows, rest
