"""Numerical inverse kinematics for any serial chain, joint limits as hard bounds.

What is solved, by the number of joints:

- **6 or more**: the whole pose (position and orientation), to ``tol``.
- **fewer than 6**: the position to ``tol``, and of the orientation the nearest the arm can
  hold at that position: the rotation angle between the tool's orientation and the target's
  is stationary along every motion that keeps the tool centre point in place (to ``tol``).
  For a pose the arm can reach (one made by forward kinematics) that is the pose itself; for
  any other, ``orientation_error`` says how far off the nearest one is. Random restarts look
  for a nearer one when the first is not exact.
- ``position_only=True``: the position alone, for any dof.

Redundant arms (more than 6 joints; or more than 3 with ``position_only``): with ``q0`` given,
the answer is the configuration nearest ``q0`` (Euclidean in joint space) among those that
hold the target, locally: after the solver converges, Gauss-Newton steps move the joints
along the arm's self-motion to a stationary point of |q - q0|. Without ``q0``, the first
configuration found.

The method: Levenberg-Marquardt from ``q0`` (default: the middle of each joint's range, 0 for
continuous joints), then, while not converged, from up to ``restarts`` random configurations
(drawn with ``seed``: deterministic). Each step solves (J^T J + lambda I) dq = J^T e, e the
position error and the rotation vector that turns the tool onto the target, and is projected
into the limits (a joint whose range spans a full turn or more moves by whole turns back into
it instead of stopping). ``converged`` is True only when the criterion above holds at the
returned q, which always lies within the limits.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ._checks import finite_array, positive, whole
from .errors import InvalidInputError
from .pose import TAU, IKResult, joints, pose, rotation_error, solve_spd

LAM0, DOWN, UP = 1e-3, 0.1, 10.0  # Levenberg-Marquardt damping: start, on success, on failure
STALL_ITERATIONS, STALL_RATIO = 8, 0.25  # restart unless the squared error falls 4x per 8 steps
NEAREST_TRIES = 32  # attempts at the exact pose before settling for the nearest orientation
NEAREST_FROM = 3  # ... then started from this many seeds nearest the target, and as many of
# the attempts' ends nearest to it
NEAREST_WEIGHT = 1e-2  # m per rad: how the rotation counts against the position on the way
NEAREST_PENALTY = 1e3  # 1/m: the position error's price in the last steps' merit
SEEDS = 64  # configurations spread over the joint ranges, to start from the nearest
SEED_TRIES = 4  # of which this many are tried (nearest first) before random ones


def _target(T, position_only: bool):
    if position_only:
        target = finite_array("T", T)
        if target.shape == (4, 4):
            target = pose(target)[:3, 3]
        elif target.shape != (3,):
            raise InvalidInputError(
                f"T must be a pose (4, 4) or a position (3,) when position_only=True, "
                f"got shape {target.shape}"
            )
        return target, None
    T = pose(T)
    if T.shape != (4, 4):
        raise InvalidInputError(f"T must be one pose of shape (4, 4), got shape {T.shape}")
    return T[:3, 3], T[:3, :3]


def _bounds(arm):
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    finite = np.isfinite(lo) & np.isfinite(hi)
    mid = np.where(finite, (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)) / 2, 0.0)
    draw_lo = np.where(np.isfinite(lo), lo, -math.pi)
    draw_hi = np.where(np.isfinite(hi), hi, math.pi)
    return lo, hi, mid, draw_lo, draw_hi


@lru_cache(maxsize=32)
def _seed_table(arm):
    """SEEDS configurations (the middle of the ranges, then a Halton sequence over them) and
    their tool poses."""
    from scipy.stats import qmc

    from .chain import fk

    lo, hi, mid, draw_lo, draw_hi = _bounds(arm)
    S = qmc.Halton(arm.dof, scramble=False).random(SEEDS + 1)[1:] * (draw_hi - draw_lo) + draw_lo
    S[0] = mid
    T = fk(arm, S)
    return S, T[:, :3, 3].copy(), T[:, :3, :3].copy()


def seeds_near(arm, position, R, count: int) -> list:
    """The ``count`` seed configurations whose tool poses are nearest (position, and rotation
    angle at 0.2 m per rad when R is given), nearest first."""
    S, P, Rs = _seed_table(arm)
    d = ((P - position) ** 2).sum(axis=1)
    if R is not None:
        cos = np.clip((np.einsum("nij,ij->n", Rs, R) - 1.0) / 2.0, -1.0, 1.0)
        d = d + (0.2 * np.arccos(cos)) ** 2
    order = np.argsort(d, kind="stable")[:count]
    return [S[i].tolist() for i in order]


def into_limits(q: list, lo: list, hi: list, turn: list) -> list:
    """q projected into the limits: a joint whose range spans a full turn comes back by whole
    turns, any other stops at the limit it crossed."""
    out = []
    for v, a, b, t in zip(q, lo, hi, turn):
        if v > b:
            v = v - TAU * math.ceil((v - b) / TAU) if t else b
        elif v < a:
            v = v + TAU * math.ceil((a - v) / TAU) if t else a
        out.append(min(max(v, a), b))
    return out


def ik_numeric(
    arm,
    T,
    q0=None,
    position_only: bool = False,
    *,
    tol: float = 1e-9,
    max_iterations: int = 60,
    restarts: int = 100,
    seed: int = 0,
    model=None,
) -> IKResult:
    """Numerical IK of one pose ``T`` (4, 4), or with ``position_only=True`` of a pose or a
    tool position (3,). See the module docstring for what is solved and how.

    Returns an ``IKResult``; ``.solution()`` returns q or raises NotConvergedError.
    ``model``: the scalar kinematics to use (default ``webviz.chain.scalar_model(arm)``).
    """
    from .chain import scalar_model

    target, Rt = _target(T, position_only)
    tol = positive("tol", tol)
    max_iterations = whole("max_iterations", max_iterations, 1, 100_000)
    restarts = whole("restarts", restarts, 0, 100_000)
    seed = whole("seed", seed, 0)
    lo_a, hi_a, mid, draw_lo, draw_hi = _bounds(arm)
    lo, hi = lo_a.tolist(), hi_a.tolist()
    turn = [h - low >= TAU - 1e-12 for low, h in zip(lo, hi)]
    reference = None
    if q0 is None:
        start = None
    else:
        q0 = joints(arm, q0, "q0")
        if q0.shape != (arm.dof,):
            raise InvalidInputError(f"q0 must have shape ({arm.dof},), got shape {q0.shape}")
        reference = q0
        start = into_limits(q0.tolist(), lo, hi, turn)
    model = model or scalar_model(arm)
    dof = arm.dof
    full = Rt is not None and dof >= 6
    nearest = Rt is not None and dof < 6
    Rt_l = None if Rt is None else Rt.tolist()
    target_l = [float(v) for v in target]
    total = 0
    best = None  # (q, error, position error, orientation error, merit): the nearest miss
    found = None  # the answer, once one converges
    attempt = 0
    pool = []  # where the attempts ended, and how near: the nearest orientation starts there
    starts = [start] if start is not None else []
    if start is None or restarts:  # the library's configurations nearest the target first
        starts += seeds_near(arm, target, Rt, SEED_TRIES + (start is None))
    rng = None
    for attempt in range(restarts + 1):
        if attempt < len(starts):
            q = starts[attempt]
        else:
            rng = rng or np.random.default_rng(seed)
            q = rng.uniform(draw_lo, draw_hi).tolist()
        q, err, pos_err, rot_err, merit, n = _lm(
            model, q, target_l, Rt_l, 1.0, lo, hi, turn, tol, max_iterations
        )
        total += n
        if err <= tol:  # the whole target, exactly
            found = (q, err, pos_err, rot_err)
            break
        if best is None or merit < best[4]:
            best = (q, err, pos_err, rot_err, merit)
        pool.append((merit, q))
        if nearest and (attempt + 1 == NEAREST_TRIES or attempt == restarts):
            # no exact pose from that many starts: the orientation may be out of the arm's
            # reach at this position; settle for the nearest it can hold. The remaining
            # restarts still look for the exact pose (one the first attempts missed).
            ends = [qe for _, qe in sorted(pool, key=lambda x: x[0])[:NEAREST_FROM]]
            for qn in starts[:NEAREST_FROM] + ends:
                qn, ok, p_n, r_n, stat, n = _nearest_orientation(
                    model, qn, target_l, Rt_l, lo, hi, turn, tol, max_iterations
                )
                total += n
                if ok and (found is None or r_n < found[3]):
                    found = (qn, max(p_n, stat), p_n, r_n)
    q, err, pos_err, rot_err = found if found is not None else best[:4]
    converged = found is not None
    redundant = dof > 6 if Rt is not None else dof > 3
    if converged and reference is not None and redundant:
        q, total = _nearest_to(model, q, reference, target_l, Rt_l, lo, hi, turn, tol, total)
        _, err, pos_err, rot_err, _, _ = _residual(model, q, target_l, Rt_l, 1.0)
    what = "position" if Rt is None else "pose" if full else "position and the nearest orientation"
    q = np.array(q)
    q.setflags(write=False)
    return IKResult(
        q=q,
        converged=bool(converged),
        iterations=total,
        error=err,
        position_error=pos_err,
        orientation_error=rot_err,
        restarts=attempt,
        tol=tol,
        solved=what,
    )


def _residual(model, q, target, Rt, w):
    """(e, error, position error, rotation angle, cols, merit) at q: e the position error and
    w times the rotation vector (none without Rt), cols the Jacobian's columns with their
    angular rows times w, merit |e|^2. error: max(position error, angle)."""
    p, R, cols = model(q)
    e0, e1, e2 = target[0] - p[0], target[1] - p[1], target[2] - p[2]
    pp = e0 * e0 + e1 * e1 + e2 * e2
    pos_err = math.sqrt(pp)
    if Rt is None:
        return (e0, e1, e2), pos_err, pos_err, 0.0, cols, pp
    r0, r1, r2 = rotation_error(Rt, R)
    rr = r0 * r0 + r1 * r1 + r2 * r2
    rot_err = math.sqrt(rr)
    if w != 1.0:
        r0, r1, r2 = w * r0, w * r1, w * r2
        cols = [(c[0], c[1], c[2], w * c[3], w * c[4], w * c[5]) for c in cols]
    return (e0, e1, e2, r0, r1, r2), max(pos_err, rot_err), pos_err, rot_err, cols, pp + w * w * rr


def _lm(model, q, target, Rt, w, lo, hi, turn, tol, max_iterations):
    """Levenberg-Marquardt from q until the error is within tol, or it stalls. Returns (q,
    error, position error, rotation angle, merit, iterations)."""
    dof = len(q)
    e, err, pos_err, rot_err, cols, merit = _residual(model, q, target, Rt, w)
    rows = len(e)
    lam = LAM0
    checkpoint = merit
    it = 0
    for it in range(max_iterations):
        if err <= tol:
            break
        if it and it % STALL_ITERATIONS == 0:
            if merit > STALL_RATIO * checkpoint:
                break  # too slow to be heading for a solution: restart
            checkpoint = merit
        if rows == 6:
            A = [
                [
                    ci[0] * cj[0]
                    + ci[1] * cj[1]
                    + ci[2] * cj[2]
                    + ci[3] * cj[3]
                    + ci[4] * cj[4]
                    + ci[5] * cj[5]
                    for cj in cols
                ]
                for ci in cols
            ]
            g = [
                ci[0] * e[0]
                + ci[1] * e[1]
                + ci[2] * e[2]
                + ci[3] * e[3]
                + ci[4] * e[4]
                + ci[5] * e[5]
                for ci in cols
            ]
        else:
            A = [[ci[0] * cj[0] + ci[1] * cj[1] + ci[2] * cj[2] for cj in cols] for ci in cols]
            g = [ci[0] * e[0] + ci[1] * e[1] + ci[2] * e[2] for ci in cols]
        scale = max(A[i][i] for i in range(dof)) or 1.0
        for i in range(dof):
            A[i][i] += lam * scale
        dq = solve_spd([row[:] for row in A], g[:])
        # a joint held at a limit the step pushes against stays there: solve without it
        blocked = [
            i
            for i in range(dof)
            if not turn[i] and ((dq[i] < 0 and q[i] <= lo[i]) or (dq[i] > 0 and q[i] >= hi[i]))
        ]
        if blocked:
            for i in blocked:
                for j in range(dof):
                    A[i][j] = A[j][i] = 0.0
                A[i][i], g[i] = 1.0, 0.0
            dq = solve_spd(A, g)
        q_try = into_limits([a + b for a, b in zip(q, dq)], lo, hi, turn)
        e2, err2, p2, r2, cols2, merit2 = _residual(model, q_try, target, Rt, w)
        if merit2 < merit:
            q, e, err, pos_err, rot_err, cols, merit = q_try, e2, err2, p2, r2, cols2, merit2
            lam = max(lam * DOWN, 1e-12)
        else:
            lam *= UP
            if lam > 1e3:
                break  # stalled in a local minimum or against a limit: restart
    else:
        it = max_iterations
    return q, err, pos_err, rot_err, merit, it


def _nearest_orientation(model, q, target, Rt, lo, hi, turn, tol, max_iterations):
    """From q, the tool centre point onto the target position and the orientation to the
    nearest the arm can hold there: Levenberg-Marquardt on the position alone, then with the
    rotation weighted in (NEAREST_WEIGHT, m per rad: the position dominates), then
    Gauss-Newton steps that keep the position exact to first order and turn the tool as far
    as they can in what it leaves free (each step halved until it lowers the exact-penalty
    merit theta^2 / 2 + NEAREST_PENALTY |position error|, whose minima are the constrained
    ones). Returns (q, ok, position error, rotation angle, stationarity, iterations); ok iff
    the position is reached and the rotation angle is stationary along every motion of the
    free joints (those not held at a limit) that keeps the position (to tol)."""
    q, _, _, _, _, n = _lm(model, q, target, None, 1.0, lo, hi, turn, tol, max_iterations)
    q, _, _, _, _, m = _lm(model, q, target, Rt, NEAREST_WEIGHT, lo, hi, turn, 0.0, max_iterations)
    n += m
    target_a = np.array(target)
    lo_a, hi_a, turn_a = np.array(lo), np.array(hi), np.array(turn)

    def errors(q):
        p, R, cols = model(q)
        ep = target_a - np.array(p)
        eo = np.array(rotation_error(Rt, R))
        return ep, eo, cols, float(0.5 * (eo @ eo) + NEAREST_PENALTY * math.sqrt(ep @ ep))

    ep, eo, cols, merit = errors(q)
    stat = math.inf
    it = 0
    for it in range(max_iterations + 1):
        Jm = np.array(cols).T  # (6, dof)
        qa = np.array(q)
        at_lo = ~turn_a & (qa <= lo_a)
        at_hi = ~turn_a & (qa >= hi_a)
        free = np.ones(len(q), dtype=bool)
        for _ in range(len(q) + 1):  # joints at a limit the step pushes against stay there
            dq, stat = _constrained_step(Jm, ep, eo, free)
            push = (at_lo & (dq < 0)) | (at_hi & (dq > 0))
            if not push.any():
                break
            free &= ~push
        pos_err = float(np.linalg.norm(ep))
        if pos_err <= tol and stat <= tol:
            return q, True, pos_err, float(np.linalg.norm(eo)), stat, n + it
        if it == max_iterations:
            break
        shrink = 1.0
        for _ in range(40):
            q_try = into_limits((qa + shrink * dq).tolist(), lo, hi, turn)
            ep2, eo2, cols2, merit2 = errors(q_try)
            if merit2 < merit:
                break
            shrink *= 0.5
        else:
            break  # no step lowers the error: as near as this start gets
        q, ep, eo, cols, merit = q_try, ep2, eo2, cols2, merit2
    return q, False, float(np.linalg.norm(ep)), float(np.linalg.norm(eo)), stat, n + it


def _constrained_step(Jm, ep, eo, free):
    """The Gauss-Newton step of the free joints for the position ep exactly and the rotation
    vector eo in least squares in what remains (zeros for the others), and the stationarity
    of the rotation angle along the free joints' motions that keep the position."""
    dq = np.zeros(Jm.shape[1])
    Jf = Jm[:, free]
    U, s, Vt = np.linalg.svd(Jf[:3])
    rank = int((s > 1e-9 * max(s[0] if len(s) else 0.0, 1e-300)).sum())
    N = Vt[rank:].T  # null space of the free position columns
    step = Vt[:rank].T @ ((U[:, :rank].T @ ep) / s[:rank])
    g = N.T @ (Jf[3:].T @ eo) if N.size else np.zeros(0)
    if N.size:
        z = np.linalg.lstsq(Jf[3:] @ N, eo - Jf[3:] @ step, rcond=1e-9)[0]
        step = step + N @ z
    dq[free] = step
    return dq, float(np.abs(g).max()) if g.size else 0.0


def _nearest_to(model, q, reference, target, Rt, lo, hi, turn, tol, total):
    """Move a converged q along the self-motion to a stationary point of |q - reference|,
    keeping the target (and the limits); the converged q if that fails."""
    rows = 3 if Rt is None else 6
    ref = np.asarray(reference, dtype=float)
    cur = np.array(q)
    for _ in range(50):
        total += 1
        p, R, cols = model(cur.tolist())
        Jm = np.array(cols).T[:rows]
        e = np.array(target) - np.array(p)
        if rows == 6:
            e = np.concatenate([e, rotation_error(Rt, R)])
        pinv = np.linalg.pinv(Jm, rcond=1e-9)
        d = ref - cur
        dq = pinv @ e + d - pinv @ (Jm @ d)
        nxt = np.array(into_limits((cur + dq).tolist(), lo, hi, turn))
        if np.abs(nxt - cur).max() <= 1e-12:
            cur = nxt
            break
        cur = nxt
    p, R, _ = model(cur.tolist())
    err = float(np.linalg.norm(np.array(target) - np.array(p)))
    if rows == 6:
        err = max(err, float(np.linalg.norm(rotation_error(Rt, R))))
    if err <= tol and np.linalg.norm(cur - ref) <= np.linalg.norm(np.array(q) - ref):
        return cur.tolist(), total
    return q, total
