"""Kinematics of any serial chain, batched and exact (numpy): forward kinematics, the link
frames, the geometric Jacobian, and their Taylor jets along a motion.

Every function takes the ``Arm`` (``webviz.load_arm``) and joint values ``q`` (dof,) or
(..., dof): radians for revolute and continuous joints, metres for prismatic ones (never
clipped to the limits). The chain is stored with each joint moving about or along its own z
axis (``webviz.arm.Chain``), so a joint is one planar rotation (or one shift) of its frame.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from . import jets as J
from .pose import joints


def _parts(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return M[..., :3, :3], M[..., :3, 3]


def _walk(arm, q: np.ndarray, keep: bool = False):
    """Rotation and position of each joint's frame (before its motion: its axis is the frame's
    z) and of the tool, for q (n, dof). ``keep``: also each joint's moving frame."""
    c = arm.chain
    n = q.shape[0]
    FR, Fp = _parts(c.F)
    R = np.broadcast_to(FR[0], (n, 3, 3)).copy()
    p = np.broadcast_to(Fp[0], (n, 3)).copy()
    axes, origins, moving = [], [], []
    cos, sin = np.cos(q), np.sin(q)
    for i in range(arm.dof):
        if i:
            p = p + R @ Fp[i]
            R = R @ FR[i]
        axes.append(R[:, :, 2])
        origins.append(p)
        if c.prismatic[i]:
            p = p + R[:, :, 2] * q[:, i, None]
        else:
            x, y = R[:, :, 0], R[:, :, 1]
            ci, si = cos[:, i, None], sin[:, i, None]
            R = np.stack([ci * x + si * y, ci * y - si * x, R[:, :, 2]], axis=-1)
        if keep:
            moving.append((R, p))
    TR, Tp = _parts(c.tip)
    return R @ TR, p + R @ Tp, axes, origins, moving


def _pose(R: np.ndarray, p: np.ndarray, shape) -> np.ndarray:
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T.reshape(shape + (4, 4))


def fk(arm, q) -> np.ndarray:
    """Base->tool transform(s): (4, 4) for q (dof,), (..., 4, 4) for (..., dof)."""
    q = joints(arm, q)
    R, p, *_ = _walk(arm, q.reshape(-1, arm.dof))
    return _pose(R, p, q.shape[:-1])


def jacobian(arm, q) -> np.ndarray:
    """Geometric Jacobian (6, dof) or (..., 6, dof): linear rows then angular rows, base frame.

    Column i maps q_dot[i] to the tool centre point's linear velocity and the tool's angular
    velocity: (z_i x (p - o_i), z_i) for a revolute joint with axis z_i through o_i, (z_i, 0)
    for a prismatic one.
    """
    q = joints(arm, q)
    flat = q.reshape(-1, arm.dof)
    _, p, axes, origins, _ = _walk(arm, flat)
    z = np.stack(axes, axis=-1)  # (n, 3, dof)
    o = np.stack(origins, axis=-1)
    prism = arm.chain.prismatic
    Jm = np.empty((len(flat), 6, arm.dof))
    Jm[:, :3] = np.where(prism, z, np.cross(z, p[:, :, None] - o, axis=1))
    Jm[:, 3:] = np.where(prism, 0.0, z)
    return Jm.reshape(q.shape[:-1] + (6, arm.dof))


def link_frames(arm, q) -> dict[str, np.ndarray]:
    """Every link frame along the chain (base to tool), name -> (..., 4, 4)."""
    q = joints(arm, q)
    flat = q.reshape(-1, arm.dof)
    R, p, _, _, moving = _walk(arm, flat, keep=True)
    out = {}
    for name, j, offset in arm.chain.frames:
        if j < 0:
            M = np.broadcast_to(offset, (len(flat), 4, 4))
        else:
            Rj, pj = moving[j]
            M = _pose(Rj @ offset[:3, :3], pj + Rj @ offset[:3, 3], (len(flat),))
        out[name] = M.reshape(q.shape[:-1] + (4, 4)).copy()
    out[arm.tool_link] = _pose(R, p, q.shape[:-1])
    return out


# ----------------------------------------------------------------------------- the ground


def first_lifting_joint(arm) -> int:
    """The first joint whose motion can move anything up or down (dof if none): before it
    there are only revolute joints about vertical axes and prismatic ones along horizontal
    axes, which keep every height as it is."""
    c = arm.chain
    T = np.eye(4)
    for i in range(arm.dof):
        T = T @ c.F[i]
        z = T[:3, 2]
        # (within 5e-5 rad: URDFs write pi/2 as 1.5708; the heights then change by < 0.1 mm)
        level = abs(z[2]) <= 5e-5 if c.prismatic[i] else 1.0 - abs(z[2]) <= 1.25e-9
        if not level:
            return i
    return arm.dof


@lru_cache(maxsize=32)
def moving_frames(arm) -> tuple[tuple[str, int, np.ndarray], ...]:
    """The link frames whose height can change, in chain order (the tool last), as (name,
    joint index j, offset (4, 4)) like ``Chain.frames``: those after
    ``first_lifting_joint``."""
    first = first_lifting_joint(arm)
    out = [(name, j, offset) for name, j, offset in arm.chain.frames if j >= first]
    if not out or out[-1][0] != arm.tool_link:  # the tool is a joint's own link
        out.append((arm.tool_link, arm.dof - 1, arm.chain.tip))
    return tuple(out)


def frame_heights(arm, q) -> np.ndarray:
    """Heights z (m) of ``moving_frames(arm)`` for q (..., dof) -> (..., F)."""
    q = joints(arm, q)
    flat = q.reshape(-1, arm.dof)
    _, _, _, _, moving = _walk(arm, flat, keep=True)
    out = []
    for _, j, offset in moving_frames(arm):
        Rj, pj = moving[j]
        out.append(pj[:, 2] + Rj[:, 2, :] @ offset[:3, 3])
    return np.stack(out, axis=-1).reshape(q.shape[:-1] + (-1,))


# ----------------------------------------------------------------------------- jets


def fk_jets(arm, Q: np.ndarray, *, jacobian: bool = False, heights: bool = False) -> dict:
    """Taylor jets of the tool pose (and optionally the Jacobian's pieces and the moving
    frames' heights) along joint jets ``Q`` (K + 1, n, dof) (``webviz.jets``).

    Returns {"R": (K + 1, n, 3, 3), "p": (K + 1, n, 3)}, with ``jacobian``: "z" and "o"
    (K + 1, n, dof, 3), each joint's axis and origin; with ``heights``: "z_frames"
    (K + 1, n, F), the heights of ``moving_frames(arm)``. Exact to the order of Q: products
    are Cauchy products, the joints' sines and cosines their jets.
    """
    c = arm.chain
    K1, n, _ = Q.shape
    FR, Fp = _parts(c.F)
    R = np.zeros((K1, n, 3, 3))
    p = np.zeros((K1, n, 3))
    R[0], p[0] = FR[0], Fp[0]
    axes, origins, moving = [], [], []
    for i in range(arm.dof):
        if i:
            p = p + R @ Fp[i]
            R = R @ FR[i]
        if jacobian:
            axes.append(R[..., :, 2])
            origins.append(p)
        if c.prismatic[i]:
            p = p + J.mul(R[..., :, 2], Q[:, :, i, None])
        else:
            s, co = J.sin_cos(Q[:, :, i])
            s, co = s[..., None], co[..., None]
            x, y = R[..., :, 0], R[..., :, 1]
            R = np.stack(
                [J.mul(co, x) + J.mul(s, y), J.mul(co, y) - J.mul(s, x), R[..., :, 2]], axis=-1
            )
        if heights:
            moving.append((R, p))
    TR, Tp = _parts(c.tip)
    out = {"R": R @ TR, "p": p + R @ Tp}
    if jacobian:
        out["z"] = np.stack(axes, axis=2)
        out["o"] = np.stack(origins, axis=2)
    if heights:
        zs = []
        for _, j, offset in moving_frames(arm):
            Rj, pj = moving[j]
            zs.append(pj[..., 2] + Rj[..., 2, :] @ offset[:3, 3])
        out["z_frames"] = np.stack(zs, axis=-1)
    return out


# ----------------------------------------------------------------------------- one configuration


@lru_cache(maxsize=32)
def scalar_model(arm):
    """A pure-Python function q (list) -> (p, R, cols): the tool position (3), rotation (row-
    major 3x3 tuple) and the Jacobian's columns (dof 6-tuples: linear, angular). For one
    configuration plain float arithmetic is several times faster than numpy's calls, which
    is what an iterative solver needs."""
    c = arm.chain
    F = [(tuple(M[:3, :3].ravel().tolist()), tuple(M[:3, 3].tolist())) for M in c.F]
    tipR, tipp = tuple(c.tip[:3, :3].ravel().tolist()), tuple(c.tip[:3, 3].tolist())
    prism = [bool(v) for v in c.prismatic]
    dof = arm.dof
    (r00, r01, r02, r10, r11, r12, r20, r21, r22), (p0, p1, p2) = F[0]

    def model(q):
        a00, a01, a02, a10, a11, a12, a20, a21, a22 = r00, r01, r02, r10, r11, r12, r20, r21, r22
        x, y, z = p0, p1, p2
        axes, origins = [], []
        for i in range(dof):
            if i:
                (f00, f01, f02, f10, f11, f12, f20, f21, f22), (t0, t1, t2) = F[i]
                x += a00 * t0 + a01 * t1 + a02 * t2
                y += a10 * t0 + a11 * t1 + a12 * t2
                z += a20 * t0 + a21 * t1 + a22 * t2
                a00, a01, a02 = (
                    a00 * f00 + a01 * f10 + a02 * f20,
                    a00 * f01 + a01 * f11 + a02 * f21,
                    a00 * f02 + a01 * f12 + a02 * f22,
                )
                a10, a11, a12 = (
                    a10 * f00 + a11 * f10 + a12 * f20,
                    a10 * f01 + a11 * f11 + a12 * f21,
                    a10 * f02 + a11 * f12 + a12 * f22,
                )
                a20, a21, a22 = (
                    a20 * f00 + a21 * f10 + a22 * f20,
                    a20 * f01 + a21 * f11 + a22 * f21,
                    a20 * f02 + a21 * f12 + a22 * f22,
                )
            axes.append((a02, a12, a22))
            origins.append((x, y, z))
            qi = q[i]
            if prism[i]:
                x += a02 * qi
                y += a12 * qi
                z += a22 * qi
            else:
                ci, si = math.cos(qi), math.sin(qi)
                a00, a01 = ci * a00 + si * a01, ci * a01 - si * a00
                a10, a11 = ci * a10 + si * a11, ci * a11 - si * a10
                a20, a21 = ci * a20 + si * a21, ci * a21 - si * a20
        f00, f01, f02, f10, f11, f12, f20, f21, f22 = tipR
        t0, t1, t2 = tipp
        x += a00 * t0 + a01 * t1 + a02 * t2
        y += a10 * t0 + a11 * t1 + a12 * t2
        z += a20 * t0 + a21 * t1 + a22 * t2
        R = (
            (
                a00 * f00 + a01 * f10 + a02 * f20,
                a00 * f01 + a01 * f11 + a02 * f21,
                a00 * f02 + a01 * f12 + a02 * f22,
            ),
            (
                a10 * f00 + a11 * f10 + a12 * f20,
                a10 * f01 + a11 * f11 + a12 * f21,
                a10 * f02 + a11 * f12 + a12 * f22,
            ),
            (
                a20 * f00 + a21 * f10 + a22 * f20,
                a20 * f01 + a21 * f11 + a22 * f21,
                a20 * f02 + a21 * f12 + a22 * f22,
            ),
        )
        cols = []
        for i in range(dof):
            u0, u1, u2 = axes[i]
            if prism[i]:
                cols.append((u0, u1, u2, 0.0, 0.0, 0.0))
            else:
                o0, o1, o2 = origins[i]
                d0, d1, d2 = x - o0, y - o1, z - o2
                cols.append((u1 * d2 - u2 * d1, u2 * d0 - u0 * d2, u0 * d1 - u1 * d0, u0, u1, u2))
        return (x, y, z), R, cols

    return model
