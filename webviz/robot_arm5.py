"""What the planner asks of a robot, for the seed's 5-DOF arm family: its closed forms
(``webviz.arm5``) make each answer exact and fast. ``webviz.robot_chain`` answers the same
questions for any other chain.

Orientation: the family's tool is stated by an approach pitch and a roll (see
``webviz.ToolTarget``). Tool-position waypoints are reached with one constant ``pitch`` and
``roll`` (in task space, held along the whole path; default roll 0; for joint waypoints in
task space the first waypoint's roll, and its pitch when that reaches every waypoint).
``pitch=None`` chooses it: among pitches every 5 degrees, those that reach every waypoint, best
first by the worst waypoint's margin (distance from the stretched/folded elbow and from the
joint limits); in task space the first whose whole path is reachable within the joint range.
The choice looks at the law itself, never at the output samples.

- Joint waypoints from tool positions: the analytic IK, the first to the solution nearest
  ``q_start`` (default: the zero pose), each next one to the solution nearest the previous.
- The ground in joint space: the frames' heights are sums of cosines of the arm plane's angles,
  linear in the joints: interval bounds clear most motions at once, the cover the rest.
- Task space: the IK along the whole path on one branch (it never flips shoulder or elbow
  mid-motion), with the joints' exact derivatives (Taylor jets through the closed-form IK).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import jets
from .arm5 import (
    JOINTS_AND_PLANE,
    PLANE_SIGNS,
    _ik_slots,
    frame_height_bounds,
    frame_heights,
    ik_jets,
    tool_frame_heights,
    tool_pose,
    tool_target,
)
from .errors import SingularityError, UnreachableError
from .excess import (
    QUANTITIES,
    ground_violations,
    joint_peaks,
    joint_rate_violations,
    path_impulses,
    range_violations,
)
from .kinematics import fk
from .pose import POSE_TOL
from .ppoly import PiecewisePoly
from .verdict import RTOL, Check, Cover, Violation, law_violations

PITCH_STEP = math.radians(5.0)
ON_AXIS = 1e-7  # m: the tool this close to the base axis leaves base_yaw undefined (and
# rounding in x^2 + y^2 hides anything closer)
MAX_CANDIDATES = 8  # (pitch, branch) pairs certified before settling for the best found
SAMPLE_BLOCK = 1 << 13  # samples the joints are computed for at a time (memory O(block))


# ----------------------------------------------------------------------------- IK at waypoints


def _angle_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi).sum(axis=-1)


def _margin(arm, q: np.ndarray) -> np.ndarray:
    """How comfortably each solution (..., dof) sits: 0 at a limit or a stretched elbow, 1 best."""
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    to_limit = 2.0 * np.minimum(q - lo, hi - q) / (hi - lo)
    return np.minimum(np.abs(np.sin(q[..., 2])), to_limit.min(axis=-1))


def _unreachable_point(arm, k: int, p: np.ndarray) -> UnreachableError:
    l1 = arm.family.lengths[0]
    dist = float(np.linalg.norm(p - (0.0, 0.0, l1)))
    reach = arm.family.reach
    where = f"waypoints[{k}] = ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) m"
    if dist > reach:
        return UnreachableError(
            f"{where} is out of reach: {dist:.3f} m from the shoulder, "
            f"the arm reaches {reach:.3f} m"
        )
    return UnreachableError(f"{where} is unreachable with any tool pitch within the joint limits")


def pitch_grid_ik(arm, points: np.ndarray, roll: float = 0.0):
    """(pitches (G,), IK solutions (G, K, 4, dof)) of tool positions (K, 3) at every pitch of
    the grid (PITCH_STEP apart), NaN where a branch gives none. Read-only arrays, kept for
    the last few waypoint sets (the app asks again for the same set at every replan)."""
    points = np.asarray(points, dtype=float)
    key = ("grid", arm, float(roll), points.shape, points.tobytes())
    hit = _cached(key)
    if hit is not None:
        return hit
    grid = np.arange(-math.pi, math.pi, PITCH_STEP)
    P = np.broadcast_to(points[None], (len(grid),) + points.shape)
    S = _ik_of_targets(arm, tool_pose(P, grid[:, None], roll))
    grid.setflags(write=False)
    S.setflags(write=False)
    return _remember(key, (grid, S))


def _ik_of_targets(arm, T: np.ndarray) -> np.ndarray:
    """``ik`` of poses (..., 4, 4) made by ``tool_pose`` (rigid by construction: not checked
    again): (..., 4, dof), NaN where a slot gives no solution."""
    q, _ = _ik_slots(arm, T.reshape(-1, 4, 4), POSE_TOL)
    return q.reshape(T.shape[:-2] + q.shape[1:])


_CACHE: OrderedDict = OrderedDict()
_CACHE_LOCK = threading.Lock()
CACHE_SIZE = 64  # pitch grids and candidate orders kept (waypoint sets, a few per set)


def _cached(key):
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
        if hit is not None:
            _CACHE.move_to_end(key)
        return hit


def _remember(key, value):
    with _CACHE_LOCK:
        _CACHE[key] = value
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    return value


def pitch_candidates(
    arm, points: np.ndarray, pitch: float | None, roll: float, prefer: float | None = None
) -> list:
    """Pitches to try for tool-position waypoints, best first (see the module docstring);
    ``prefer`` goes first when it reaches every waypoint. The same waypoints give the same
    list (kept for the last few sets); an unreachable set raises every time."""
    points = np.asarray(points, dtype=float)
    key = ("order", arm, pitch, float(roll), prefer, points.shape, points.tobytes())
    hit = _cached(key)
    if hit is None:
        hit = _remember(key, tuple(_pitch_candidates(arm, points, pitch, roll, prefer)))
    return list(hit)


def _pitch_candidates(arm, points, pitch, roll, prefer) -> list:
    if pitch is not None:
        S = _ik_of_targets(arm, tool_pose(points, pitch, roll))
        ok = ~np.isnan(S[..., 0])
        if not ok.any(axis=1).all():
            k = int(np.argmin(ok.any(axis=1)))
            raise UnreachableError(
                f"waypoints[{k}] = ({', '.join(f'{v:.4g}' for v in points[k])}) m is "
                f"unreachable with pitch {math.degrees(pitch):.1f} deg"
            )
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
        raise UnreachableError(
            "every waypoint is reachable, but no single tool pitch reaches "
            "them all; give pitch= explicitly or move a waypoint"
        )
    worst = score.min(axis=1)
    order = [float(grid[i]) for i in np.argsort(-worst, kind="stable") if good[i]]
    if prefer is not None:
        S = _ik_of_targets(arm, tool_pose(points, prefer, roll))
        if (~np.isnan(S[..., 0])).any(axis=-1).all():
            order.insert(0, prefer)
    return order


def joint_waypoints(arm, points: np.ndarray, *, pitch, roll, q_ref) -> tuple[np.ndarray, dict]:
    """Joint waypoints (K, dof) for tool positions (K, 3), and the pitch and roll used."""
    roll = 0.0 if roll is None else roll
    q_ref = np.zeros(arm.dof) if q_ref is None else q_ref
    pitch = pitch_candidates(arm, points, pitch, roll)[0]
    S = _ik_of_targets(arm, tool_pose(points, pitch, roll))  # (K, 4, dof)
    out = np.empty((len(points), arm.dof))
    prev = q_ref
    for k, sols in enumerate(S):
        sols = sols[~np.isnan(sols[:, 0])]
        prev = out[k] = sols[np.argmin(_angle_distance(sols, prev))]
    # rounding in the IK must not make a joint that stays put move by 1e-16 (a still joint is
    # still: it reads 0 %, never "impulsive")
    for k in range(1, len(out)):
        still = np.abs(out[k] - out[k - 1]) <= 1e-12
        out[k, still] = out[k - 1, still]
    return out, {"pitch": pitch, "roll": roll}


# ----------------------------------------------------------------------------- joint space


def joint_space(arm, pp: PiecewisePoly, waypoints: np.ndarray | None = None) -> list[Violation]:
    """The joints' range and the ground along the joint law ``pp``, exact. ``waypoints``:
    given when every axis moves monotonically between them (the law says so,
    ``Law.monotone``): then they bound the joints on each segment, no hull needed."""
    names = arm.joint_names
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    dof = arm.dof
    vio = []
    if waypoints is not None:  # inside the limits, as plan() checked: so is every segment
        # a plane angle is a sum of monotone joints: bound it joint by joint
        q_lo, q_hi = (
            np.minimum(waypoints[:-1], waypoints[1:]),
            np.maximum(waypoints[:-1], waypoints[1:]),
        )
        up, down = PLANE_SIGNS
        plane = (q_lo @ up + q_hi @ down, q_hi @ up + q_lo @ down)
    else:  # one Bernstein pass bounds the joints (range) and the plane angles (ground)
        low, high = PiecewisePoly(pp.x, pp.c @ JOINTS_AND_PLANE).piece_bounds(0)
        tol = RTOL * np.maximum(np.abs(lo), np.abs(hi))
        if not ((low[:, :dof] >= lo - tol).all() and (high[:, :dof] <= hi + tol).all()):
            vio += law_violations(pp, 0, lo, hi, names, "position", "rad")
        plane = (low[:, dof:], high[:, dof:])
    frames = [name for name, _ in arm.family.moving_frames]
    if (frame_height_bounds(arm, *plane) >= 0.0).all():
        return vio  # clear of the ground everywhere

    def evaluate(t, piece):
        return {"z": frame_heights(arm, pp.taylor(t, piece, 4))}

    ground = Check(
        "ground", "z", 0, np.zeros(len(frames)), np.full(len(frames), np.inf), np.ones(len(frames))
    )
    cover = Cover(evaluate, pp.x)
    cover.refine([ground])
    return vio + ground_violations(frames, cover.results([ground])[0])


# ----------------------------------------------------------------------------- task space


class _ToolPath:
    """The joints along a task-space law for one tool pitch and one IK branch."""

    def __init__(self, arm, pp: PiecewisePoly, pitch: float, roll: float, branch: int, order: int):
        self.arm, self.pp, self.pitch, self.roll, self.branch = arm, pp, pitch, roll, branch
        self.order = order
        self.frames: list[int] = []  # the frames whose height needs the IK (see _certify)

    def evaluate(self, t, piece) -> dict:
        P = self.pp.taylor(t, piece, self.order)
        q, c, _ = ik_jets(self.arm, P, self.pitch, self.roll, (self.branch,))
        q = q[:, :, 0]
        out = {"q": q, "c": c}
        if self.frames:
            with np.errstate(invalid="ignore", over="ignore"):
                out["z"] = frame_heights(self.arm, q, self.frames)
        return out


def _rho2(pp: PiecewisePoly) -> PiecewisePoly:
    """The tool's squared distance from the base axis, x^2 + y^2, as a piecewise polynomial."""
    c = pp.c
    m, d1, _ = c.shape
    out = np.zeros((m, 2 * d1 - 1, 1))
    for i in range(d1):
        out[:, i : i + d1, 0] += c[:, i : i + 1, 0] * c[:, :, 0] + c[:, i : i + 1, 1] * c[:, :, 1]
    return PiecewisePoly(pp.x, out)


def _on_axis_check(arm, pp: PiecewisePoly) -> None:
    if pp.degree == 1 and _straight_clear(pp):
        return  # straight segments (the linear law's), each well clear of the axis
    rho2 = _rho2(pp)
    if rho2.piece_bounds(0)[0].min() > ON_AXIS**2:
        return  # the hulls of the pieces already keep clear of the axis
    if len(pp.x) <= 65 and rho2.subdivided(8).piece_bounds(0)[0].min() > ON_AXIS**2:
        return  # the hulls (of eighths of each piece: tight) already keep clear of the axis
    low, when = rho2.extrema(0, which="min")
    if low[0] <= ON_AXIS**2:
        t = float(when[0])
        p = pp(np.array([t]))[0]
        where = f"t = {t:.4g} s, {_point(p)}"
        joint = arm.joint_names[0]
        if t <= 0.0 or t >= pp.duration:
            raise SingularityError(
                f"the tool is on the base axis at {where}: {joint} is "
                "undefined there; move the waypoint off the axis"
            )
        raise SingularityError(
            f"the tool crosses the base axis at {where}: {joint} would need unbounded speed"
        )


def _straight_clear(pp: PiecewisePoly) -> bool:
    """Whether the straight pieces of a degree-1 tool path all keep well clear of the base
    axis (4 ON_AXIS^2 in x^2 + y^2, far beyond rounding): each piece's closest point to it in
    closed form, the foot of the perpendicular clipped to the piece. Anything closer is left
    to the exact minimum."""
    (x0, y0), (vx, vy) = pp.c[:, 0, :2].T, pp.c[:, 1, :2].T
    v2 = vx * vx + vy * vy
    with np.errstate(invalid="ignore", divide="ignore"):
        tau = np.clip(-(x0 * vx + y0 * vy) / v2, 0.0, np.diff(pp.x))
    tau = np.where(v2 > 0.0, tau, 0.0)  # a piece at rest in x, y: any point is the closest
    x, y = x0 + vx * tau, y0 + vy * tau
    return bool((x * x + y * y).min() > 4.0 * ON_AXIS**2)


def _straight_above(pp: PiecewisePoly, drop: float) -> bool:
    """Whether a degree-1 tool path (straight pieces) keeps the tool's z above ``drop`` (m)
    everywhere, with room to spare (1e-12 m, far beyond rounding): a straight piece is lowest
    at one of its ends. Anything else (any other law, or closer) is left to the exact check."""
    if pp.degree != 1:
        return False
    z0 = pp.c[:, 0, 2]
    z1 = z0 + pp.c[:, 1, 2] * np.diff(pp.x)
    return bool(min(z0.min(), z1.min()) - drop >= 1e-12)


def _point(p) -> str:
    """A tool position for a message, rounding noise shown as 0."""
    return "(" + ", ".join(f"{0.0 if abs(v) < 1e-12 else v:.4g}" for v in p) + ") m"


def _screen_times(pp: PiecewisePoly) -> np.ndarray:
    """Where candidates are screened: 65 even times, and the law's breakpoints if few."""
    even = np.linspace(0.0, pp.duration, 65)
    return np.unique(np.concatenate([pp.x, even])) if len(pp.x) <= 65 else even


def _candidates(arm, pp, pitches, roll, q_ref, failure: list):
    """(pitch, branch, inside) in the order to certify them: pitch by pitch (best first), the
    branches that reach and keep the joint range at every screening point, nearest q_ref
    first; then those that only reach. The first failure (time, pitch, why) goes into
    ``failure``."""
    t = _screen_times(pp)
    P = pp(t)[None]
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    outside = []  # reachable, but leaving the range at a screening point: tried last
    for pitch in pitches:
        q, c, _ = ik_jets(arm, P, pitch, roll)
        q, c = q[0], c[0, :, 0]  # (n, 4, dof), (n,)
        reach = np.abs(c) < 1.0
        if not reach.all():
            if not failure:
                failure.append((float(t[np.argmin(reach)]), pitch, "out of reach"))
            continue
        # continuous angles: np.unwrap adds nothing when no step reaches pi (the usual case)
        angles = np.unwrap(q, axis=0) if np.abs(q[1:] - q[:-1]).max() >= np.pi else q
        start = angles[:1]
        angles = angles + 2 * np.pi * np.round(
            ((start - lo) % (2 * np.pi) + lo - start) / (2 * np.pi)
        )
        valid = np.all((angles >= lo - 1e-9) & (angles <= hi + 1e-9), axis=2)  # (n, 4)
        inside = valid.all(axis=0)
        if not inside.any() and not failure:
            b = int(np.argmax(valid.sum(axis=0)))
            failure.append((float(t[np.argmin(valid[:, b])]), pitch, "outside the joint limits"))
        order = np.argsort(_angle_distance(angles[0], q_ref), kind="stable")
        for b in order:
            if inside[b]:
                yield pitch, int(b), True
            else:
                outside.append((pitch, int(b), False))
    yield from outside


def _unreachable(pp, failure) -> UnreachableError:
    t, pitch, why = failure
    p = pp(np.array([t]))[0]
    return UnreachableError(
        f"the tool path is unreachable at t = {t:.4g} s, position {_point(p)} ({why} with "
        f"tool pitch {math.degrees(pitch):.1f} deg on every branch)"
    )


def _certify(arm, pp: PiecewisePoly, pitch: float, roll: float, branch: int, robot: dict):
    """Check the joints along the path on one branch: None if the tool leaves the arm's reach
    somewhere (with where), else the cover and the checks' results."""
    rates = [(nu, q) for nu, q in enumerate(QUANTITIES, start=1) if robot.get(q) is not None]
    max_nu = max(nu for nu, _ in rates)
    path = _ToolPath(arm, pp, pitch, roll, branch, max_nu + 4)
    dof = arm.dof
    offsets, _, path.frames = tool_frame_heights(arm, pitch)
    F = len(path.frames)
    angle = np.ones(dof, dtype=bool)
    inf = np.full(dof, np.inf)
    reach = Check("reach", "c", 0, np.array([-1.0]), np.array([1.0]), np.ones(1), fatal=True)
    angles = Check("angles", "q", 0, -inf, inf, np.ones(dof), angle=angle)
    checks = [reach]
    ground = Check("ground", "z", 0, np.zeros(F), np.full(F, np.inf), np.ones(F))
    if F:
        checks.append(ground)
    rate_checks = {}
    for nu, q in rates:
        lim = robot[q]
        rate_checks[q] = Check(q, "q", nu, -lim, lim, lim.copy(), peak=True)
        checks.append(rate_checks[q])
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    position = Check("position", "q", 0, lo, hi, np.maximum(np.abs(lo), np.abs(hi)), angle=angle)
    cover = Cover(path.evaluate, pp.x)
    # the joints' range needs continuous angles: unwrap first when the models already allow
    # it (then one pass settles everything), else refine them first
    if cover.angles_accurate(angles):
        cover.unwrap("q", angle, lo)
        cover.refine([*checks, position])
    else:
        cover.refine([*checks, angles])
        if not cover.fatal.any():
            cover.unwrap("q", angle, lo)
            cover.refine([position])
    if cover.fatal.any():
        i = int(np.argmax(cover.fatal))
        return None, (float(cover.m[i]), pitch, "out of reach")
    if cover.unresolved.any():
        i = int(np.argmax(cover.unresolved))
        t = float(cover.m[i])
        p = pp(np.array([t]))[0]
        raise SingularityError(
            f"the motion passes through a singularity near t = {t:.4g} s, tool at "
            f"{_point(p)}: the joints would need unbounded speed"
        )
    checked = [position, *rate_checks.values()] + ([ground] if F else [])
    results = dict(zip([c.name for c in checked], cover.results(checked)))
    return TaskJoints(path, cover, results, offsets, robot), None


@dataclass(frozen=True, eq=False)
class TaskJoints:
    """A certified joint path: its cover and each check's models there."""

    path: _ToolPath
    cover: Cover
    results: dict
    offsets: dict  # frames rigid with the tool: index -> height below the tool
    robot: dict

    @cached_property
    def _spread(self) -> np.ndarray:
        """How far each joint moves at most within each interval of the cover: its model's
        range, and the model's error on either side (the position check's)."""
        md = self.results["position"].model
        with np.errstate(invalid="ignore"):
            return md["pmax"] - md["pmin"] + 2.0 * md["R"]

    @property
    def ranged(self) -> bool:
        """Whether the joints leave their range somewhere."""
        return bool(self.results["position"].spans())

    def peaks(self) -> dict:
        """quantity -> (estimate (dof,), time (dof,), upper bound (dof,)) of |rate|."""
        return joint_peaks(self.results)

    def violations(self, k: float = 1.0) -> list[Violation]:
        """Every excess, for the path traversed k times slower (rates / k^nu, times * k)."""
        arm, pp = self.path.arm, self.path.pp
        frames = [name for name, _ in arm.family.moving_frames]
        out = range_violations(self.results["position"], arm, k)
        out += joint_rate_violations(self.results, arm, self.robot, k)
        if "ground" in self.results:
            for v in ground_violations(
                [frames[i] for i in self.path.frames], self.results["ground"], k
            ):
                out.append(
                    Violation(
                        "ground",
                        v.axis,
                        frames.index(v.axis),
                        v.t0,
                        v.t1,
                        v.time,
                        v.value,
                        0.0,
                        "m",
                    )
                )
        if self.offsets and not _straight_above(pp, max(self.offsets.values())):
            # the frames rigid with the tool: the tool's z, shifted: exact
            rigid = list(self.offsets)
            c = np.repeat(pp.c[:, :, 2:3], len(rigid), axis=2)
            c[:, 0, :] -= [self.offsets[i] for i in rigid]
            names_rigid = [frames[i] for i in rigid]
            out += [
                Violation(
                    "ground",
                    v.axis,
                    frames.index(v.axis),
                    k * v.t0,
                    k * v.t1,
                    k * v.time,
                    v.value,
                    0.0,
                    "m",
                )
                for v in law_violations(
                    PiecewisePoly(pp.x, c), 0, 0.0, np.inf, names_rigid, "position", "m"
                )
            ]
        return out + path_impulses(self.cover, self.robot, arm, k)

    @property
    def extra(self) -> dict:
        return {"pitch": self.path.pitch, "roll": self.path.roll, "branch": self.path.branch}

    def sample(self, t: np.ndarray, k: float, block: int = SAMPLE_BLOCK):
        """Joints (q, qd, qdd, qddd) at times t of the law scaled k times slower, ``block``
        samples at a time (memory O(len(t)); each sample's arithmetic is the same in any
        block)."""
        step = max(1, int(block))
        if len(t) <= step:
            return self._sample(t, k)
        n, dof = len(t), self.path.arm.dof
        out = tuple(np.empty((n, dof)) for _ in range(4))
        for a in range(0, n, step):
            b = min(a + step, n)
            part = self._sample(t[a:b], k)
            for arr, values in zip(out, part):
                arr[a:b] = values
        return out

    def _sample(self, t: np.ndarray, k: float):
        path = self.path
        pp = path.pp
        ts = t / k
        piece = np.clip(np.searchsorted(pp.x, ts, side="right") - 1, 0, len(pp.x) - 2)
        P = pp.taylor(ts, piece, 3)
        q, _, _ = ik_jets(path.arm, P, path.pitch, path.roll, (path.branch,))
        q = q[:, :, 0]  # (4, n, dof)
        d = jets.derivatives(q)
        q0 = self.cover.continuous_at("q", ts, d[0], self._spread)
        return q0, d[1] / k, d[2] / k**2, d[3] / k**3


@dataclass(frozen=True, eq=False)
class TaskSetup:
    """Task-space waypoints made ready for the law: ``points`` (K, 3), the tool pitches to try
    (best first), the roll, and the configuration the first branch should be nearest."""

    points: np.ndarray
    pitches: list
    roll: float
    q_ref: np.ndarray


def task_setup(arm, W: np.ndarray, kind: str, *, pitch, roll, q_ref) -> TaskSetup:
    if kind == "joint":
        q_ref = W[0] if q_ref is None else q_ref
        points = fk(arm, W)[:, :3, 3]
        first = tool_target(fk(arm, W[0]))  # by default, keep the first pose's attitude
        prefer = float(first.pitch)
        roll = float(first.roll) if roll is None else roll
    else:
        q_ref = np.zeros(arm.dof) if q_ref is None else q_ref
        points = W
        roll = 0.0 if roll is None else roll
        prefer = None
    return TaskSetup(points, pitch_candidates(arm, points, pitch, roll, prefer), roll, q_ref)


def task_joints(arm, setup: TaskSetup, pp, times, robot: dict) -> TaskJoints:
    """The joints along the task-space law ``pp``, certified (see ``_task_joints``)."""
    return _task_joints(arm, pp, setup.pitches, setup.roll, setup.q_ref, robot)


def _task_joints(arm, pp, pitches, roll, q_ref, robot: dict):
    """The best certified (pitch, branch): the first whose joints keep their range, else the
    first the arm can follow at all (its range violations are reported)."""
    _on_axis_check(arm, pp)
    failure: list = []
    fallback = None
    tried = 0
    for pitch, branch, inside in _candidates(arm, pp, pitches, roll, q_ref, failure):
        if tried >= MAX_CANDIDATES and fallback is not None:
            break
        if not inside and fallback is not None:
            break  # only branches known to leave the range are left: the fallback is as good
        tried += 1
        found, why = _certify(arm, pp, pitch, roll, branch, robot)
        if found is None:
            if not failure:
                failure.append(why)
            continue
        if not found.ranged:
            return found
        fallback = fallback or found
    if fallback is not None:
        return fallback
    raise _unreachable(pp, failure[0] if failure else (0.0, pitches[0], "out of reach"))
