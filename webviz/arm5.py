"""The seed's 5-DOF arm family: closed-form kinematics, analytic IK, the pitch/roll tool target.

A capability of an ``Arm``, detected from its URDF (``detect``), never assumed: five revolute
joints, base yaw (axis z), three parallel pitch joints (axes -y, +y, -y at q = 0) and a roll
about the approach axis (z), all stacked on the base axis when q = 0, with the tool frame
parallel to the base frame there. The seed's arm (``urdf/arm5.urdf``) is one; any URDF with
that structure and other link lengths or limits is another.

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

from ._checks import finite_array, positive
from .pose import POSE_TOL, TAU, joints, pose

DOF = 5
_AXES_AT_ZERO = np.array([[0, 0, 1], [0, -1, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
_GEOMETRY_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class Arm5:
    """What the family's closed forms need: ``lengths`` (l1 .. l5, m), the standard DH table
    ``dh`` (one row [theta_offset, d, a, alpha] per joint: joint i's DH angle is
    ``q[i] + dh[i, 0]``), ``moving_frames`` (name, height at q = 0) of the chain's link frames
    that can move up or down (above the shoulder; the tool centre point last)."""

    lengths: tuple[float, float, float, float, float]
    dh: np.ndarray
    moving_frames: tuple[tuple[str, float], ...]

    @property
    def reach(self) -> float:
        """Largest distance from the shoulder to the tool centre point (m)."""
        _, l2, l3, l4, l5 = self.lengths
        return l2 + l3 + l4 + l5


def detect(arm) -> Arm5 | None:
    """The family's geometry if the arm's chain is one of it, else None."""
    c = arm.chain
    if arm.dof != DOF or any(k != "revolute" for k in arm.kinds):
        return None
    T = np.eye(4)
    points, axes, frame_points, moving = [], [], [], [np.eye(4)]
    for i in range(DOF):
        T = T @ c.F[i]
        axes.append(T[:3, 2].copy())
        points.append(T[:3, 3].copy())
        moving.append(T.copy())  # at q = 0 a joint's moving frame is its frame
    tool = T @ c.tip
    points.append(tool[:3, 3].copy())
    for name, j, offset in c.frames:
        frame_points.append((name, (moving[j + 1] @ offset)[:3, 3]))
    if any(np.abs(a - b).max() > _GEOMETRY_TOL for a, b in zip(axes, _AXES_AT_ZERO)):
        return None
    if any(abs(p[0]) > _GEOMETRY_TOL or abs(p[1]) > _GEOMETRY_TOL for p in points):
        return None
    if any(abs(p[0]) > _GEOMETRY_TOL or abs(p[1]) > _GEOMETRY_TOL for _, p in frame_points):
        return None
    if np.abs(tool[:3, :3] - np.eye(3)).max() > _GEOMETRY_TOL:
        return None
    z = [p[2] for p in points]
    # rounded to 1e-12 m so that 0.155 + 0.099 - 0.155 reads back as 0.099
    lengths = tuple(
        round(float(v), 12) for v in (z[1], z[2] - z[1], z[3] - z[2], z[4] - z[3], z[5] - z[4])
    )
    if min(lengths[:3]) <= 0 or lengths[3] + lengths[4] <= 0 or abs(z[0]) > _GEOMETRY_TOL:
        return None
    l1, l2, l3, l4, l5 = lengths
    half = math.pi / 2
    dh = np.array(
        [
            [0.0, l1, 0.0, half],
            [half, 0.0, l2, math.pi],
            [0.0, 0.0, l3, math.pi],
            [-half, 0.0, 0.0, -half],
            [0.0, l4 + l5, 0.0, 0.0],
        ]
    )
    dh.setflags(write=False)
    moving_frames = tuple(
        (name, round(float(p[2]), 12)) for name, p in frame_points if p[2] > l1 + _GEOMETRY_TOL
    )
    return Arm5(lengths=lengths, dh=dh, moving_frames=moving_frames)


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
    return (
        c1 * c4c5 - s1 * s5,
        -c1 * c4s5 - s1 * c5,
        c1 * s4,
        c1 * rho,
        s1 * c4c5 + c1 * s5,
        -s1 * c4s5 + c1 * c5,
        s1 * s4,
        s1 * rho,
        -s4 * c5,
        s4 * s5,
        c4,
        z,
    )


def fk(arm, q) -> np.ndarray:
    """Base->tool transform(s) for q (dof,) or (..., dof) -> (4, 4) or (..., 4, 4).

    Out-of-limit q is computed as given (never clipped).
    """
    q = joints(arm, q)
    parts = _fk_parts(arm.family.lengths, *np.moveaxis(q, -1, 0))
    T = np.empty((16,) + q.shape[:-1])
    T[:12] = parts
    T[12:15] = 0.0
    T[15] = 1.0
    return np.moveaxis(T, 0, -1).reshape(q.shape[:-1] + (4, 4))


def dh_fk(arm, q) -> np.ndarray:
    """The same transform as ``fk``, as the product of the standard DH matrices H1...H5.

    Slower; kept as the seed's definition that ``fk`` and the URDF are tested against.
    """
    return dh_frames(arm, q)[..., -1, :, :]


def dh_frames(arm, q) -> np.ndarray:
    """Every partial product H1...Hi of the DH table (..., dof, 4, 4): the DH frames."""
    q = joints(arm, q)
    T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4)).copy()
    frames = []
    for i, (offset, d, a, alpha) in enumerate(arm.family.dh):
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


def jacobian(arm, q) -> np.ndarray:
    """Geometric Jacobian (6, dof) or (..., 6, dof): linear rows then angular rows, base frame.

    Column i maps q_dot[i] to the tool centre point's linear velocity and the tool's angular
    velocity, both expressed in the base frame.
    """
    q = joints(arm, q)
    l1, l2, l3, _, _ = arm.family.lengths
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


# ----------------------------------------------------------------------------- tool targets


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
    R = (
        _rz(np.broadcast_to(psi, shape))
        @ _ry(np.broadcast_to(math.pi / 2 - pitch, shape))
        @ _rz(np.broadcast_to(roll, shape))
    )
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
    T = pose(T)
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


BRANCHES = ("front, q3 >= 0", "front, q3 <= 0", "back, q3 >= 0", "back, q3 <= 0")


def _wrap(x):
    return x - TAU * np.floor((x + math.pi) / TAU)


def _ik_slots(arm, T: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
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
    l1, l2, l3, l4, l5 = arm.family.lengths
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
    for k, part in enumerate(_fk_parts(arm.family.lengths, *cand)):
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


def ik(arm, T, *, tol: float = POSE_TOL) -> np.ndarray:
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
    T = pose(T)
    tol = positive("tol", tol)
    flat = T.reshape(-1, 4, 4)
    q, valid = _ik_slots(arm, flat, tol)
    if T.ndim == 2:
        return q[0][valid[0]]
    return q.reshape(T.shape[:-2] + (len(BRANCHES), arm.dof))


# ----------------------------------------------------------------------------- along a motion


def ik_jets(arm, P: np.ndarray, pitch: float, roll: float, branches=(0, 1, 2, 3)):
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

    l1, l2, l3, l4, l5 = arm.family.lengths
    L = l4 + l5
    cp, sp = math.cos(pitch), math.sin(pitch)
    px, py, pz = P[..., 0], P[..., 1], P[..., 2]
    K = len(P) - 1
    rest = px.shape[1:]
    # several jets at once side by side on axis 1, (K + 1, C, n ...): each component's values
    # stay contiguous (numpy is slow on a short last axis)
    xy = np.empty((K + 1, 2) + rest)
    xy[:, 0], xy[:, 1] = px, py
    xy2 = J.mul(xy, xy)
    rho2 = xy2[:, 0] + xy2[:, 1]  # px^2 + py^2
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = np.empty((K + 1, 2) + rest)
        rs[:, 0], rs[:, 1] = J.sqrt(rho2), pz
        rs[0, 0] -= L * cp  # r: the wrist's radial coordinate along the tool's azimuth
        rs[0, 1] -= L * sp + l1  # s: its height above the shoulder
        r, s = rs[:, 0], rs[:, 1]
        rs2 = J.mul(rs, rs)
        d2 = rs2[:, 0] + rs2[:, 1]  # r^2 + s^2: the wrist's squared distance from the shoulder
        c = J.shifted(d2, -(l2 * l2 + l3 * l3)) / (2 * l2 * l3)
        sin3 = J.sqrt(J.shifted(-J.mul(c, c), 1.0))
        # q3 = acos(c) and the angles psi = atan2(py, px) (the azimuth), beta = atan2(l3 sin q3,
        # l2 + l3 c) and gamma = atan2(r, s) (the back branch's atan2(-r, s) is -gamma, exactly:
        # every step is odd in r), all in one go, from their rates: q3' = -c' / sin q3 (J.acos's
        # own sqrt(1 - c^2) is sin3's lower orders: a jet's order n depends on orders <= n only,
        # the same numbers) and atan2(y, x)' = (x y' - y x') / (x^2 + y^2), whose denominators
        # are known: rho2, and d2 for both beta and gamma ((l2 + l3 c)^2 + l3^2 (1 - c^2) =
        # l2^2 + l3^2 + 2 l2 l3 c = d2). B: the three angles' x, their y, then c.
        B = np.empty((K + 1, 7) + rest)
        B[:, 0], B[:, 1], B[:, 2] = px, l3 * c, s
        B[0, 1] += l2
        B[:, 3], B[:, 4], B[:, 5], B[:, 6] = py, l3 * sin3, r, c
        xs, ys = B[:, 0:3], B[:, 3:6]
        if K == 0:
            q3, angles = np.arccos(c), np.arctan2(ys, xs)
        else:
            D = J.diff(B)
            cross = J.mul(B[:K, :6], np.concatenate([D[:, 3:6], D[:, 0:3]], axis=1))  # x y', y x'
            num = np.empty((K, 4) + rest)  # the rates' numerators, then denominators
            np.negative(D[:, 6], out=num[:, 0])
            np.subtract(cross[:, :3], cross[:, 3:], out=num[:, 1:])
            den = np.empty((K, 4) + rest)
            den[:, 0], den[:, 1], den[:, 2], den[:, 3] = sin3[:K], rho2[:K], d2[:K], d2[:K]
            start = np.empty((4,) + rest)
            start[0] = np.arccos(c[0])
            np.arctan2(ys[0], xs[0], out=start[1:])
            out = J._integrate(J.div(num, den), start)
            q3, angles = out[:, 0], out[:, 1:]
        psi, beta = angles[:, 0], angles[:, 1]
        back, e, phi4 = _branch_constants(tuple(branches), cp, sp)  # every branch at once
        gamma = angles[:, 2, ..., None] * (1.0 - 2.0 * back)  # a back branch's is -gamma
        phi2 = gamma - e * beta[..., None]
        eq3 = e * q3[..., None]
        q = np.empty(P.shape[:2] + (len(branches), 5))
        q[..., 0] = psi[..., None]
        q[0, ..., 0] += math.pi * back
        q[..., 1] = -phi2
        q[..., 2] = eq3
        q[..., 3] = phi2 + eq3
        q[0, ..., 3] -= phi4
        q[..., 4] = 0.0
        q[0, ..., 4] = roll - math.pi * back
    return q, c[..., None], rho2[..., None]


@lru_cache(maxsize=64)
def _branch_constants(branches: tuple, cp: float, sp: float):
    """Per branch of ``ik_jets`` (axis -1 of each): q1 toward the azimuth (0) or opposite
    (back, 1), the elbow's sign e, the approach axis's angle phi4 in the arm's plane."""
    back = np.array([b // 2 for b in branches], dtype=float)
    e = 1.0 - 2.0 * np.array([b % 2 for b in branches], dtype=float)
    phi4 = np.array([math.atan2(-cp if b // 2 else cp, sp) for b in branches])
    for a in (back, e, phi4):
        a.setflags(write=False)
    return back, e, phi4


def frame_heights(arm, q: np.ndarray, frames=None) -> np.ndarray:
    """Heights z (m) of the link frames that can move vertically, as jets.

    ``q`` (K + 1, ..., dof) joint jets; returns (K + 1, ..., F): for each frame of
    ``arm.family.moving_frames`` (the chain's link frames above the shoulder, in chain order,
    the tool centre point last), or of its indices ``frames``, its height as the joints move.
    """
    from . import jets as J

    c = J.cos(plane_angles(q))
    cos = [c[..., 0], c[..., 1], c[..., 2]]
    l1, l2, l3, _, _ = arm.family.lengths
    knee = (l1, l1 + l2, l1 + l2 + l3)
    base = (np.zeros_like(cos[0]), l2 * cos[0], l2 * cos[0] + l3 * cos[1])
    out = []
    moving = arm.family.moving_frames
    chosen = moving if frames is None else [moving[i] for i in frames]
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


def frame_height_bounds(arm, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Lower bounds (..., F) of the heights of ``arm.family.moving_frames`` while the plane angles
    (``plane_angles``) stay within [lo, hi] (..., 3): interval arithmetic, exact for the worst
    case of each segment."""
    k = np.ceil((lo - math.pi) / TAU)  # the first odd multiple of pi at or above lo
    cmin = np.where(math.pi + TAU * k <= hi, -1.0, np.minimum(np.cos(lo), np.cos(hi)))
    return arm.family.lengths[0] + cmin @ _height_weights(arm)


@lru_cache(maxsize=16)
def _height_weights(arm) -> np.ndarray:
    """(3, F): each moving frame's height is l1 + sum over the plane angles of weight * cos."""
    l1, l2, l3, _, _ = arm.family.lengths
    knee = (l1, l1 + l2, l1 + l2 + l3)
    W = np.zeros((3, len(arm.family.moving_frames)))
    for i, (_, z0) in enumerate(arm.family.moving_frames):
        seg = 0 if z0 <= knee[1] else (1 if z0 <= knee[2] else 2)
        W[:seg, i] = (l2, l3)[:seg]
        W[seg, i] = z0 - knee[seg]
    return W


def tool_frame_heights(arm, pitch: float):
    """How each of ``arm.family.moving_frames`` moves vertically along a task-space path at a
    constant tool pitch: (offsets, lows, rest). A frame at or beyond the wrist is rigid with the
    tool: its height is the tool's z minus ``offsets[i]`` (a polynomial of time when the tool's path
    is). A frame on the upper arm is never lower than ``lows[i]`` (the shoulder height minus its
    distance from the shoulder). ``rest``: the indices of the others, which need the IK.
    """
    l1, l2, l3, l4, l5 = arm.family.lengths
    knee = (l1, l1 + l2, l1 + l2 + l3)
    sp = math.sin(pitch)
    offsets, lows, rest = {}, {}, []
    for i, (_, z0) in enumerate(arm.family.moving_frames):
        if z0 >= knee[2] - 1e-12:
            offsets[i] = (l4 + l5 - (z0 - knee[2])) * sp
        elif z0 <= knee[1] + 1e-12 and l1 - (z0 - l1) >= 0.0:
            lows[i] = l1 - (z0 - l1)
        else:
            rest.append(i)
    return offsets, lows, rest
