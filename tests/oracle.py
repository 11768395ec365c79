"""An independent dense evaluation of a planned trajectory, for the verdict's tests.

Nothing here uses the verdict's machinery: joints come from the analytic IK (``webviz.ik``,
closed-form angles, not the Taylor jets); where several solutions exist, the one the plan
itself takes at that instant (the same plan at the dense samples: the law does not depend on
them), and the plan's joints must be that solution; speeds are mean values over dense steps
((q[i+1] - q[i]) / dt can never exceed the true peak, so an excess there is real); link
heights come from the seed's DH product, not from the FK the verdict uses.
"""

import math
from dataclasses import replace

import numpy as np

from webviz.kinematics import dh_frames, ik, tool_pose


def dh_heights(arm, q) -> np.ndarray:
    """Heights (..., 4) of the elbow, the wrist, the wrist-roll origin and the tool centre
    point, from the standard DH product of the seed's table (``dh_frames``), not the FK the
    verdict uses."""
    F = dh_frames(arm, q)
    wrist = F[..., 2, 2, 3]
    roll_origin = wrist + arm.family.lengths[3] * F[..., 4, 2, 2]
    return np.stack([F[..., 1, 2, 3], wrist, roll_origin, F[..., 4, 2, 3]], axis=-1)


def dense_joints(dense):
    """(t, q, miss): the joints at the samples of ``dense`` (a plan at many samples) from the
    analytic IK without joint limits, the solution the plan takes; NaN where there is none.
    ``miss``: how far the plan's own joints are from it (rad)."""
    t = np.asarray(dense.t)
    if dense.space == "joint":
        return t, np.asarray(dense.q), 0.0
    p = np.asarray(dense.pos)
    free = replace(dense.arm, limits=np.array([[-1e3, 1e3]] * dense.arm.dof))
    sols = ik(free, tool_pose(p, dense.options["pitch"], dense.options["roll"]), tol=1e-7)
    d = (sols - dense.q[:, None, :] + np.pi) % (2 * np.pi) - np.pi  # (n, 4, dof), NaN: none
    gap = np.where(np.isnan(d[..., 0]), np.inf, np.abs(d).max(axis=-1))
    k = np.argmin(gap, axis=1)
    rows = np.arange(len(t))
    q = dense.q + d[rows, k]
    q[np.isinf(gap[rows, k])] = np.nan
    return t, q, float(np.nanmax(np.abs(d[rows, k]))) if np.isfinite(q).any() else np.inf


def silent_excesses(traj, dense, rtol: float = 1e-6) -> list[tuple]:
    """Excesses a dense evaluation finds that no violation reported for ``traj`` covers:
    (quantity, axis, time, value). ``dense``: the same plan at many samples. Empty when the
    verdict told everything."""
    arm = traj.arm
    t, q, miss = dense_joints(dense)
    reported = traj.verdict.violations
    step = traj.duration / (len(t) - 1)

    def covered(quantity, axis, when):
        return any(
            v.quantity == quantity and v.axis == axis and v.t0 - 2 * step <= when <= v.t1 + 2 * step
            for v in reported
        )

    if np.isnan(q).any():  # the plan said the arm follows the path: it must
        return [("reach", "", float(t[np.argmax(np.isnan(q[:, 0]))]), math.nan)]
    if miss > 1e-6:  # the plan's joints must be the IK of its tool path
        return [("ik", "", math.nan, miss)]
    found = []
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    vlim = traj.verdict.joint_limits["vel"]
    if traj.space == "joint":
        vlim = np.minimum(vlim, traj.limits.vel)
    speed = np.diff(q, axis=0) / np.diff(t)[:, None]  # mean values: never above the peak
    z = dh_heights(arm, q)
    frames = [name for name, _ in arm.family.moving_frames]
    for j, name in enumerate(arm.joint_names):
        tol = rtol * max(abs(lo[j]), abs(hi[j]))
        for i in np.nonzero((q[:, j] < lo[j] - tol) | (q[:, j] > hi[j] + tol))[0]:
            if not covered("position", name, t[i]):
                found.append(("position", name, float(t[i]), float(q[i, j])))
        for i in np.nonzero(np.abs(speed[:, j]) > vlim[j] * (1 + rtol))[0]:
            if not covered("vel", name, t[i]):
                found.append(("vel", name, float(t[i]), float(speed[i, j])))
    for k, name in enumerate(frames):
        for i in np.nonzero(z[:, k] < -1e-9)[0]:
            if not covered("ground", name, t[i]):
                found.append(("ground", name, float(t[i]), float(z[i, k])))
    return found
