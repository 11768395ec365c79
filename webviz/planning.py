"""``plan()``: the one entry point from waypoints to a Trajectory.

It validates everything once (raising errors that name the value), turns the waypoints into
the space being interpolated, calls the method's law, samples it, and maps the samples to
joint angles and tool positions.

Spaces and waypoint kinds:
- ``space="joint"`` interpolates joint angles. Joint waypoints (K, dof) are used as given
  (they must lie within the joint limits); tool-position waypoints (K, 3) go through the
  analytic IK, the first to the solution nearest ``q_start`` (default: the zero pose), each
  next one to the solution nearest the previous.
- ``space="task"`` interpolates the tool centre point (x, y, z, metres) and solves the IK at
  every sample on one branch throughout (the branch that works for the whole path and starts
  nearest ``q_start``; it never flips shoulder or elbow mid-motion). Joint waypoints are
  turned into tool positions by FK. The joint derivatives are exact (Taylor jets through the
  closed-form IK). An unreachable sample raises an UnreachableError naming its time and
  position.

Orientation: a 5-DOF arm's tool is stated by an approach pitch and a roll (see
``webviz.ToolTarget``). Tool-position waypoints are reached with one constant ``pitch`` and
``roll`` (in task space, held along the whole path; default roll 0; for joint waypoints in
task space the first waypoint's roll, and its pitch when that reaches every waypoint).
``pitch=None`` chooses it: among pitches
every 5 degrees, those that reach every waypoint, best first by the worst waypoint's margin
(distance from the stretched/folded elbow and from the joint limits); in task space the first
whose whole path is reachable.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ._checks import finite_array
from .arm import Arm, load_arm
from .errors import InvalidInputError, UnreachableError
from .kinematics import fk, ik, ik_path, tool_pose, tool_target
from .laws import LawInput, get_law
from .limits import JOINT_DEFAULTS, TASK_DEFAULTS, Limits
from .trajectory import SPACES, TASK_AXES, Trajectory, frozen

MAX_SAMPLES = 1_000_000
KINDS = ("joint", "position")
PITCH_STEP = math.radians(5.0)


@lru_cache(maxsize=1)
def default_arm() -> Arm:
    """The built-in arm, loaded once per process."""
    return load_arm()


def _samples(samples) -> int:
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)):
        if isinstance(samples, float) and samples.is_integer():
            samples = int(samples)
        else:
            raise InvalidInputError(f"samples = {samples!r} must be a whole number >= 2")
    if samples < 2:
        raise InvalidInputError(f"samples = {samples} must be >= 2")
    if samples > MAX_SAMPLES:
        raise InvalidInputError(f"samples = {samples} is too many (at most {MAX_SAMPLES:,})")
    return int(samples)


def _duration(duration) -> float | None:
    if duration is None:
        return None
    try:
        d = float(duration)
    except (TypeError, ValueError):
        raise InvalidInputError(f"duration = {duration!r} must be a number of seconds") from None
    if not math.isfinite(d) or d <= 0:
        raise InvalidInputError(f"duration = {d} must be > 0 (seconds)")
    return d


def _limits(limits, dim: int, space: str, arm: Arm):
    if limits is None:
        return _default_limits(arm, space, dim)
    if isinstance(limits, dict):
        unknown = set(limits) - {"vel", "acc", "jerk"}
        if unknown:
            raise InvalidInputError(f"limits has unknown key(s) {sorted(unknown)}; "
                                    "use vel, acc, jerk")
        limits = Limits(**limits)
    elif not isinstance(limits, Limits):
        raise InvalidInputError(f"limits must be a webviz.Limits, got {type(limits).__name__}")
    return limits.resolve(dim, _defaults(arm, space))


def _defaults(arm: Arm, space: str) -> dict:
    return {"vel": arm.vel_limits, **JOINT_DEFAULTS} if space == "joint" else dict(TASK_DEFAULTS)


@lru_cache(maxsize=64)
def _default_limits(arm: Arm, space: str, dim: int):
    return Limits().resolve(dim, _defaults(arm, space))


def _waypoints(waypoints, kind, arm: Arm) -> tuple[np.ndarray, str]:
    W = finite_array("waypoints", waypoints)
    if W.ndim != 2:
        raise InvalidInputError(f"waypoints must be a (K, D) array, one row per waypoint; "
                                f"got shape {W.shape}")
    if len(W) < 2:
        raise InvalidInputError(f"need at least 2 waypoints, got {len(W)}")
    D = W.shape[1]
    if kind is None:
        if D == 3:
            kind = "position"
        elif D == arm.dof:
            kind = "joint"
        else:
            raise InvalidInputError(
                f"waypoints have {D} columns: give 3 (tool x, y, z in m) or {arm.dof} "
                f"(joint angles in rad)")
    if kind not in KINDS:
        raise InvalidInputError(f"kind = {kind!r} must be 'joint' or 'position'")
    want = arm.dof if kind == "joint" else 3
    if D != want:
        raise InvalidInputError(f"{kind} waypoints need {want} columns, got {D}")
    if kind == "joint":
        lo, hi = arm.limits[:, 0], arm.limits[:, 1]
        bad = (W < lo) | (W > hi)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise InvalidInputError(
                f"waypoints[{k}, {j}] = {W[k, j]:.6g} rad is outside {arm.joint_names[j]}'s "
                f"limits [{lo[j]:.6g}, {hi[j]:.6g}]")
    return W, kind


def _check_segments(W: np.ndarray) -> None:
    same = ((W[1:] - W[:-1]) == 0).all(axis=1)
    if same.any():
        k = int(np.argmax(same)) + 1
        raise InvalidInputError(
            f"waypoints[{k}] repeats waypoints[{k - 1}]: a zero-length segment; remove it")


def _angle_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi).sum(axis=-1)


def _margin(arm: Arm, q: np.ndarray) -> np.ndarray:
    """How comfortably each solution (..., dof) sits: 0 at a limit or a stretched elbow, 1 best."""
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    to_limit = 2.0 * np.minimum(q - lo, hi - q) / (hi - lo)
    return np.minimum(np.abs(np.sin(q[..., 2])), to_limit.min(axis=-1))


def _unreachable_point(arm: Arm, k: int, p: np.ndarray) -> UnreachableError:
    l1 = arm.lengths[0]
    dist = float(np.linalg.norm(p - (0.0, 0.0, l1)))
    reach = arm.reach
    where = f"waypoints[{k}] = ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) m"
    if dist > reach:
        return UnreachableError(f"{where} is out of reach: {dist:.3f} m from the shoulder, "
                                f"the arm reaches {reach:.3f} m")
    return UnreachableError(f"{where} is unreachable with any tool pitch within the joint limits")


def pitch_grid_ik(arm: Arm, points: np.ndarray, roll: float = 0.0):
    """(pitches (G,), IK solutions (G, K, 4, dof)) of tool positions (K, 3) at every pitch of
    the grid (PITCH_STEP apart), NaN where a branch gives none."""
    grid = np.arange(-math.pi, math.pi, PITCH_STEP)
    P = np.broadcast_to(points[None], (len(grid),) + points.shape)
    return grid, ik(arm, tool_pose(P, grid[:, None], roll))


def pitch_candidates(arm: Arm, points: np.ndarray, pitch: float | None, roll: float,
                     prefer: float | None = None) -> list:
    """Pitches to try for tool-position waypoints, best first (see the module docstring);
    ``prefer`` goes first when it reaches every waypoint."""
    if pitch is not None:
        S = ik(arm, tool_pose(points, pitch, roll))
        ok = ~np.isnan(S[..., 0])
        if not ok.any(axis=1).all():
            k = int(np.argmin(ok.any(axis=1)))
            raise UnreachableError(
                f"waypoints[{k}] = ({', '.join(f'{v:.4g}' for v in points[k])}) m is "
                f"unreachable with pitch {math.degrees(pitch):.1f} deg")
        return [pitch]
    grid, S = pitch_grid_ik(arm, points, roll)
    ok = ~np.isnan(S[..., 0])
    score = np.where(ok, _margin(arm, np.nan_to_num(S)), -1.0).max(axis=-1)  # (G, K)
    reachable = ok.any(axis=-1)  # (G, K)
    good = reachable.all(axis=1)
    if not good.any():
        never = ~reachable.any(axis=0)
        if never.any():
            k = int(np.argmax(never))
            raise _unreachable_point(arm, k, points[k])
        raise UnreachableError("every waypoint is reachable, but no single tool pitch reaches "
                               "them all; give pitch= explicitly or move a waypoint")
    worst = score.min(axis=1)
    order = [float(grid[i]) for i in np.argsort(-worst, kind="stable") if good[i]]
    if prefer is not None:
        S = ik(arm, tool_pose(points, prefer, roll))
        if (~np.isnan(S[..., 0])).any(axis=-1).all():
            order.insert(0, prefer)
    return order


def _joint_waypoints(arm: Arm, points: np.ndarray, pitch, roll, q_ref) -> tuple[np.ndarray, float]:
    pitch = pitch_candidates(arm, points, pitch, roll)[0]
    S = ik(arm, tool_pose(points, pitch, roll))  # (K, 4, dof)
    out = np.empty((len(points), arm.dof))
    prev = q_ref
    for k, sols in enumerate(S):
        sols = sols[~np.isnan(sols[:, 0])]
        prev = out[k] = sols[np.argmin(_angle_distance(sols, prev))]
    return out, pitch


def _task_joints(arm: Arm, t, pos, vel, acc, jerk, pitches, roll, q_ref):
    """Joint jets along the sampled tool path, on one branch: (q, qd, qdd, qddd, pitch)."""
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    first_failure = None
    for pitch in pitches:
        q, ok = ik_path(arm, pos, vel, acc, jerk, pitch, roll)
        # every joint continuous along the path, starting at its representative within the
        # limits (a full turn of 2 pi is the same angle, never a jump)
        angles = np.unwrap(q[0], axis=1)  # (4 branches, N, dof)
        start = angles[:, :1]
        angles = angles + 2 * np.pi * np.round(((start - lo) % (2 * np.pi) + lo - start)
                                               / (2 * np.pi))
        inside = np.all((angles >= lo - 1e-9) & (angles <= hi + 1e-9), axis=-1)  # (4, N)
        valid = ok & inside
        whole = valid.all(axis=1)
        if whole.any():
            candidates = np.nonzero(whole)[0]
            best = candidates[np.argmin(_angle_distance(angles[candidates, 0], q_ref))]
            q_out = np.clip(angles[best], lo, hi)
            return q_out, q[1, best], q[2, best], q[3, best], pitch
        if first_failure is None:
            branch = int(np.argmax(valid.sum(axis=1)))
            i = int(np.argmin(valid[branch])) if valid[branch].any() else 0
            why = "out of reach" if not ok[branch, i] else "outside the joint limits"
            first_failure = (i, pitch, why)
    i, pitch, why = first_failure
    p = pos[i]
    raise UnreachableError(
        f"the tool path is unreachable at t = {t[i]:.4g} s, position ({p[0]:.4g}, {p[1]:.4g}, "
        f"{p[2]:.4g}) m ({why} with tool pitch {math.degrees(pitch):.1f} deg on every branch)")


def _boundary(law, given: dict, dim: int) -> dict:
    out = {}
    for key, value in given.items():
        if value is None:
            continue
        if key not in law.boundary:
            takes = ", ".join(law.boundary) if law.boundary else "none"
            raise InvalidInputError(
                f"{key} is not a boundary condition of {law.name} (it takes: {takes})")
        arr = finite_array(key, value)
        if arr.ndim == 0:
            arr = np.full(dim, float(arr))
        if arr.shape != (dim,):
            raise InvalidInputError(f"{key} must be one number or {dim}, got shape {arr.shape}")
        out[key] = arr
    return out


def plan(
    method: str,
    waypoints,
    *,
    duration: float | None = None,
    samples: int = 200,
    limits: Limits | dict | None = None,
    space: str = "joint",
    kind: str | None = None,
    via: str | None = None,
    arm: Arm | None = None,
    pitch: float | None = None,
    roll: float | None = None,
    q_start=None,
    bc: str = "clamped",
    knots: str = "chord",
    grid: int | None = None,
    v0=None, v1=None, a0=None, a1=None, j0=None, j1=None,
) -> Trajectory:
    """Plan a trajectory through ``waypoints`` (K, D), K >= 2, with the law named ``method``.

    ``duration=None``: as fast as the limits allow; a given duration is honoured exactly (a
    law that keeps to the limits raises InfeasibleError naming the minimum if it is too short).
    ``samples`` evenly spaced samples including both ends. ``limits``: ``webviz.Limits`` (or a
    dict with vel / acc / jerk), defaults per space (``webviz.limits``). ``kind``: 'joint' or
    'position', inferred from the number of columns. ``via``: 'stop' or 'pass' at interior
    waypoints (default: the law's first). ``v0`` ... ``j1``: boundary derivatives, where the
    law takes them. ``bc`` and ``knots``: spline options; ``grid``: optimal's grid intervals.
    See the module docstring for spaces, IK branches and the tool pitch.
    """
    law = get_law(method)
    samples = _samples(samples)
    duration = _duration(duration)
    if space not in SPACES:
        raise InvalidInputError(f"space = {space!r} must be 'joint' or 'task'")
    arm = default_arm() if arm is None else arm
    W, kind = _waypoints(waypoints, kind, arm)
    via = law.vias[0] if via is None else via
    if via not in ("stop", "pass"):
        raise InvalidInputError(f"via = {via!r} must be 'stop' or 'pass'")
    if via not in law.vias:
        other = {"stop": "it passes through its waypoints",
                 "pass": "it stops at every waypoint"}[via]
        raise InvalidInputError(f"via = {via!r} is not offered by {law.name} ({other}); "
                                f"use via={law.vias[0]!r}")
    if roll is not None:
        roll = float(finite_array("roll", roll))
    if pitch is not None:
        pitch = float(finite_array("pitch", pitch))
    if q_start is not None:
        q_start = finite_array("q_start", q_start, last=(arm.dof,))
        if q_start.shape != (arm.dof,):
            raise InvalidInputError(f"q_start must have shape ({arm.dof},)")

    options = {"bc": bc, "knots": knots, "duration": duration}
    if grid is not None:
        options["grid"] = grid
    if space == "joint":
        roll = 0.0 if roll is None else roll
        if kind == "position":
            q_ref = np.zeros(arm.dof) if q_start is None else q_start
            W, pitch = _joint_waypoints(arm, W, pitch, roll, q_ref)
            options.update(pitch=pitch, roll=roll)
        axis_names = arm.joint_names
    else:
        if kind == "joint":
            q_ref = W[0] if q_start is None else q_start
            points = fk(arm, W)[:, :3, 3]
            first = tool_target(fk(arm, W[0]))  # by default, keep the first pose's attitude
            prefer = float(first.pitch)
            roll = float(first.roll) if roll is None else roll
        else:
            q_ref = np.zeros(arm.dof) if q_start is None else q_start
            points = W
            roll = 0.0 if roll is None else roll
            prefer = None
        pitches = pitch_candidates(arm, points, pitch, roll, prefer)
        W = points
        axis_names = TASK_AXES
    _check_segments(W)
    dim = W.shape[1]
    resolved = _limits(limits, dim, space, arm)
    boundary = {}
    if not (v0 is None and v1 is None and a0 is None and a1 is None and j0 is None
            and j1 is None):
        given = {"v0": v0, "v1": v1, "a0": a0, "a1": a1, "j0": j0, "j1": j1}
        boundary = _boundary(law, given, dim)

    pp, times, info = law.build(LawInput(W, duration, resolved, via, boundary, options))
    total = float(pp.x[-1]) if duration is None else duration
    t = np.arange(samples) * (total / (samples - 1))
    t[-1] = total
    pos, vel, acc, jerk = pp.evaluate(t)

    if space == "joint":
        q, qd, qdd, qddd = pos, vel, acc, jerk
    else:
        q, qd, qdd, qddd, pitch = _task_joints(arm, t, pos, vel, acc, jerk, pitches, roll, q_ref)
        options.update(pitch=pitch, roll=roll)
    return Trajectory(
        t=frozen(t), pos=frozen(pos), vel=frozen(vel), acc=frozen(acc), jerk=frozen(jerk),
        axis_names=tuple(axis_names), method=law.name, space=space, duration=total,
        limits=resolved, waypoints=frozen(W), via=via, waypoint_times=frozen(times),
        joint_names=arm.joint_names, q=frozen(q), q_vel=frozen(qd), q_acc=frozen(qdd),
        q_jerk=frozen(qddd), options=options, law=pp, arm=arm,
        limiting=tuple((t0, t1, what, axis_names[k]) for t0, t1, what, k in
                       info.get("active", ())),
    )
