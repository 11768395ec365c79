"""What the planner asks of a robot, for any serial chain (``webviz.robot`` picks this or the
seed family's closed forms, ``webviz.robot_arm5``).

- Joint waypoints from tool positions: numerical IK, each waypoint continuing from the one
  before (the first from ``q_start``, default the ready pose ``home(arm)``), the tool held
  at ``q_start``'s orientation (for arms of fewer than 6 joints, the nearest orientation they
  can hold there; for redundant arms, the configuration nearest the previous waypoint).
- The ground along a joint-space motion: every link frame whose height can change
  (``webviz.chain.moving_frames``) stays at or above z = 0, certified by the verdict's cover
  on the frames' height jets.
- The joints along a task-space motion: ``webviz.follow`` (IK continued from the start along
  the whole path, exact jets), certified by the cover against the joint range, the robot's
  joint rates and the ground. With tool-position waypoints the tool holds the orientation of
  its start (``q_start``'s); with joint waypoints it turns from each waypoint's orientation
  to the next (slerp, at rest at each waypoint). Where the arm cannot follow (out of reach,
  stretched out, a singularity) the plan is refused with the time and the place.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import jets
from .chain import first_lifting_joint, fk, fk_jets, frame_heights, moving_frames
from .chain import jacobian as jacobian_of
from .errors import InvalidInputError, SingularityError, UnreachableError
from .excess import (
    QUANTITIES,
    ground_violations,
    joint_peaks,
    joint_rate_violations,
    path_impulses,
    range_violations,
)
from .follow import Follower, Target
from .numeric_ik import ik_numeric
from .verdict import Check, Cover, CoverError, Violation, law_violations

MAX_HINT_MISS = 0.1  # rad / m: a node further than this from the backbone's guess is refused
SAMPLE_BLOCK = 1 << 12  # samples the joints are solved for at a time (memory O(block))
SINGULAR = 1e-6  # the smallest singular value of the path equations' Jacobian, relative


READY_CONDITION = 0.05  # the ready pose's Jacobian: smallest singular value / largest
READY_CLEARANCE = 0.05  # m: its moving frames at least this high


@lru_cache(maxsize=32)
def home(arm) -> np.ndarray:
    """The ready pose: where planning starts from when no ``q_start`` is given, and the app
    shows a robot first. Every joint at 0 when that lies within the limits, keeps every moving
    frame READY_CLEARANCE above the ground and is well conditioned (the Jacobian's smallest
    singular value at least READY_CONDITION of its largest; for fewer than 6 joints, of its
    position rows); else the best conditioned such configuration among 256 spread over the
    middle half of the joint ranges (a fixed Halton sequence: the same every time), a first
    joint that turns the whole arm about the vertical at 0."""
    from scipy.stats import qmc

    lo = np.where(np.isfinite(arm.limits[:, 0]), arm.limits[:, 0], -np.pi)
    hi = np.where(np.isfinite(arm.limits[:, 1]), arm.limits[:, 1], np.pi)
    zero = np.clip(np.zeros(arm.dof), lo, hi)
    mid, half = (lo + hi) / 2, (hi - lo) / 4
    cand = np.vstack(
        [zero, mid + (2 * qmc.Halton(arm.dof, scramble=False).random(257)[1:] - 1) * half]
    )
    if first_lifting_joint(arm) > 0 and not arm.chain.prismatic[0]:  # facing +x: turning
        cand[:, 0] = zero[0]  # the whole arm about the vertical changes no height, no shape
    rows = slice(0, 6) if arm.dof >= 6 else slice(0, 3)
    s = np.linalg.svd(jacobian_of(arm, cand)[:, rows], compute_uv=False)
    condition = s[:, -1] / np.maximum(s[:, 0], 1e-300)
    clear = frame_heights(arm, cand).min(axis=1) >= READY_CLEARANCE
    good = clear & (condition >= READY_CONDITION)
    pick = 0 if good[0] else int(np.argmax(np.where(clear, condition, -1.0 + condition)))
    out = cand[pick].copy()
    out.setflags(write=False)  # (cached: shared by every caller)
    return out


def _point(p) -> str:
    return "(" + ", ".join(f"{0.0 if abs(v) < 1e-12 else v:.4g}" for v in p) + ") m"


def _no_pitch(arm, pitch, roll) -> None:
    if pitch is not None or roll is not None:
        raise InvalidInputError(
            f"pitch and roll describe the tool of the seed's 5-DOF arm family; {arm.name}'s "
            "tool holds the orientation of q_start (give q_start= to choose it)"
        )


def _pose(p, R) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _solve_point(arm, k: int, p: np.ndarray, R: np.ndarray, q_prev: np.ndarray):
    r = ik_numeric(arm, _pose(p, R), q0=q_prev, restarts=40)
    if not r.converged:
        raise UnreachableError(
            f"waypoints[{k}] = {_point(p)} is unreachable with the tool's orientation at "
            f"q_start within the joint limits (nearest: {r.position_error:.3g} m away): move "
            "it, or give q_start= with another tool orientation"
        )
    return np.array(r.q)


def joint_waypoints(arm, points: np.ndarray, *, pitch, roll, q_ref) -> tuple[np.ndarray, dict]:
    """Joint waypoints (K, dof) for tool positions (K, 3); see the module docstring."""
    _no_pitch(arm, pitch, roll)
    q_prev = home(arm) if q_ref is None else q_ref
    R = fk(arm, q_prev)[:3, :3]
    out = []
    for k, p in enumerate(points):
        q_prev = _solve_point(arm, k, p, R, q_prev)
        out.append(q_prev)
    W = np.array(out)
    for k in range(1, len(W)):  # a joint that stays put stays exactly
        still = np.abs(W[k] - W[k - 1]) <= 1e-12
        W[k, still] = W[k - 1, still]
    return W, {}


# ----------------------------------------------------------------------------- the ground


def joint_space(arm, pp, waypoints=None) -> list[Violation]:
    """The joints' range and the ground along the joint law ``pp``, exact. ``waypoints``:
    given when every axis moves monotonically between them (then, inside the limits as
    plan() checked, so is every segment)."""
    vio = []
    if waypoints is None:
        lo, hi = arm.limits[:, 0], arm.limits[:, 1]
        vio += law_violations(pp, 0, lo, hi, arm.joint_names, "position", arm.units(0))
    return vio + ground(arm, pp)


def ground(arm, pp) -> list[Violation]:
    """Where the moving link frames go below z = 0 along the joint law ``pp``, exact."""
    frames = moving_frames(arm)
    names = [name for name, _, _ in frames]
    if _clear_of_ground(arm):
        return []

    def evaluate(t, piece):
        Q = pp.taylor(t, piece, 4)
        return {"z": fk_jets(arm, Q, heights=True)["z_frames"]}

    F = len(frames)
    check = Check("ground", "z", 0, np.zeros(F), np.full(F, np.inf), np.ones(F))
    cover = Cover(evaluate, pp.x)
    cover.refine([check])
    return ground_violations(names, cover.results([check])[0])


def _clear_of_ground(arm) -> bool:
    """Whether no configuration at all can take a moving frame below z = 0: none is further
    from the first joint that moves anything vertically (whose height is fixed) than the
    chain's lengths between them, prismatic travel included."""
    c = arm.chain
    first = first_lifting_joint(arm)
    if first >= arm.dof:
        return True
    T = np.eye(4)
    for i in range(first + 1):
        T = T @ c.F[i]
    anchor = T[2, 3]
    travel = np.where(
        c.prismatic, np.maximum(np.abs(arm.limits[:, 0]), np.abs(arm.limits[:, 1])), 0.0
    )
    # far[j]: the most joint j's origin can be from the anchor
    far = np.zeros(arm.dof)
    for i in range(first + 1, arm.dof):
        far[i] = far[i - 1] + travel[i - 1] + float(np.linalg.norm(c.F[i][:3, 3]))
    for _, j, offset in moving_frames(arm):
        if anchor - (far[j] + travel[j] + float(np.linalg.norm(offset[:3, 3]))) < 0.0:
            return False
    return True


# ----------------------------------------------------------------------------- task space


@dataclass(frozen=True, eq=False)
class TaskSetup:
    """Task-space waypoints made ready for the law: ``points`` (K, 3) for the law, the start
    ``q0``, and the waypoints' orientations (K, 3, 3) to turn through (None: held)."""

    points: np.ndarray
    q0: np.ndarray
    rotations: np.ndarray | None


def task_setup(arm, W: np.ndarray, kind: str, *, pitch, roll, q_ref) -> TaskSetup:
    _no_pitch(arm, pitch, roll)
    if arm.dof < 3:
        raise InvalidInputError(
            f"task space needs an arm of at least 3 joints; {arm.name} has {arm.dof}"
        )
    if kind == "joint":
        T = fk(arm, W)
        return TaskSetup(T[:, :3, 3].copy(), W[0].copy(), T[:, :3, :3].copy())
    q_prev = home(arm) if q_ref is None else q_ref
    q0 = _solve_point(arm, 0, W[0], fk(arm, q_prev)[:3, :3], q_prev)
    return TaskSetup(W, q0, None)


def task_joints(arm, setup: TaskSetup, pp, times, robot: dict) -> TaskJoints:
    """The joints along the task-space law ``pp`` (waypoint times ``times``), certified."""
    if setup.rotations is None:
        target = Target.held(pp, fk(arm, setup.q0)[:3, :3])
    else:
        target = Target.through(pp, times, setup.rotations)
    follower = Follower(arm, target, setup.q0)
    if 3 < arm.dof < 6 and follower.condition < 1e-6:
        raise SingularityError(
            f"at the start the arm cannot turn the tool about {arm.dof - 3} axes while "
            "keeping its centre point still (a singular configuration): start elsewhere"
        )
    bt, bQ, stop = follower.backbone()
    if stop is not None:
        p = target.pp(np.array([stop]))[0]
        if follower.conditioning(stop, bQ[-1]) < SINGULAR:
            raise SingularityError(
                f"the motion passes through a singularity at t = {stop:.4g} s, tool at "
                f"{_point(p)}: the arm loses a direction of motion there (the joints would "
                "need unbounded speed, or the path leaves the arm's reach)"
            )
        raise UnreachableError(
            f"the tool path is unreachable at t = {stop:.4g} s, tool at {_point(p)}: the arm "
            "cannot follow it past there (out of reach with this orientation)"
        )
    rates = [(nu, q) for nu, q in enumerate(QUANTITIES, start=1) if robot.get(q) is not None]
    order = max(nu for nu, _ in rates) + 4
    frames = moving_frames(arm)
    F = len(frames)
    tp = target.pp

    def hint(t):
        return np.stack([np.interp(t, bt, bQ[:, i]) for i in range(arm.dof)], axis=1)

    def evaluate(t, piece):
        guess = hint(t)
        q, ok = follower.solve(t, piece, guess)
        ok &= np.abs(q - guess).max(axis=1) <= MAX_HINT_MISS
        q[~ok] = np.nan
        Q, Z = follower.jets(t, piece, q, order, heights=F > 0)
        out = {"q": Q}
        if F:
            out["z"] = Z
        return out

    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    finite = np.isfinite(lo) & np.isfinite(hi)
    scale = np.where(
        finite,
        np.maximum(np.abs(np.where(finite, lo, 0.0)), np.abs(np.where(finite, hi, 0.0))),
        1.0,
    )
    position = Check("position", "q", 0, lo, hi, np.maximum(scale, 1e-300))
    checks = [position]
    rate_checks = {}
    for nu, q in rates:
        lim = robot[q]
        rate_checks[q] = Check(q, "q", nu, -lim, lim, lim.copy(), peak=True)
        checks.append(rate_checks[q])
    ground_check = Check("ground", "z", 0, np.zeros(F), np.full(F, np.inf), np.ones(F))
    if F:
        checks.append(ground_check)
    try:
        cover = Cover(evaluate, tp.x)
        cover.refine(checks)
    except CoverError as exc:
        raise _singular(target, exc.time) from None
    if cover.unresolved.any():
        raise _singular(target, float(cover.m[int(np.argmax(cover.unresolved))]))
    results = dict(zip([c.name for c in checks], cover.results(checks)))
    return TaskJoints(arm, follower, hint, cover, results, robot, [name for name, _, _ in frames])


def _singular(target: Target, t: float) -> SingularityError:
    p = target.pp(np.array([t]))[0]
    return SingularityError(
        f"the motion passes through a singularity near t = {t:.4g} s, tool at {_point(p)}: "
        "the joints would need unbounded speed"
    )


@dataclass(frozen=True, eq=False)
class TaskJoints:
    """A certified joint path of a task-space motion: the cover and each check's models."""

    arm: object
    follower: Follower
    hint: object
    cover: Cover
    results: dict
    robot: dict
    frames: list

    @property
    def extra(self) -> dict:
        """What the plan's options record of the path (nothing more for any chain)."""
        return {}

    def peaks(self) -> dict:
        """quantity -> (estimate (dof,), time (dof,), upper bound (dof,)) of |rate|."""
        return joint_peaks(self.results)

    def violations(self, k: float = 1.0) -> list[Violation]:
        """Every excess, for the path traversed k times slower (rates / k^nu, times * k)."""
        out = range_violations(self.results["position"], self.arm, k)
        out += joint_rate_violations(self.results, self.arm, self.robot, k)
        if "ground" in self.results:
            out += ground_violations(self.frames, self.results["ground"], k)
        out += path_impulses(self.cover, self.robot, self.arm, k)
        return out

    def sample(self, t: np.ndarray, k: float, block: int = SAMPLE_BLOCK):
        """Joints (q, qd, qdd, qddd) at times t of the path traversed k times slower,
        ``block`` samples at a time (memory O(len(t)))."""
        n, dof = len(t), self.arm.dof
        out = tuple(np.empty((n, dof)) for _ in range(4))
        for a in range(0, n, max(1, block)):
            b = min(a + max(1, block), n)
            for arr, part in zip(out, self._sample(t[a:b], k)):
                arr[a:b] = part
        return out

    def _sample(self, t: np.ndarray, k: float):
        pp = self.follower.target.pp
        ts = t / k
        piece = np.clip(np.searchsorted(pp.x, ts, side="right") - 1, 0, len(pp.x) - 2)
        q, ok = self.follower.solve(ts, piece, self.hint(ts))
        if not ok.all():  # the cover certified every instant: this would be a bug, loudly
            i = int(np.argmin(ok))
            raise SingularityError(f"the joints could not be solved at t = {t[i]:.6g} s")
        Q, _ = self.follower.jets(ts, piece, q, 3)
        d = jets.derivatives(Q)
        return d[0], d[1] / k, d[2] / k**2, d[3] / k**3
