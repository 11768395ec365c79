"""``plan()``: the one entry point from waypoints to a Trajectory, with its verdict.

It validates everything once (raising errors that name the value), turns the waypoints into
the space being interpolated, calls the method's law, checks every limit of the robot and the
plan along the whole motion (``webviz.verdict``), samples the law, and maps the samples to
joint angles and tool positions.

Spaces and waypoint kinds:
- ``space="joint"`` interpolates joint angles. Joint waypoints (K, dof) are used as given
  (they must lie within the joint limits); tool-position waypoints (K, 3) go through the
  analytic IK, the first to the solution nearest ``q_start`` (default: the zero pose), each
  next one to the solution nearest the previous. The law runs within the planned limits and
  the robot's joint limits, whichever is smaller per joint.
- ``space="task"`` interpolates the tool centre point (x, y, z, metres) and solves the IK along
  the whole path on one branch (it never flips shoulder or elbow mid-motion), with the joints'
  exact derivatives (Taylor jets through the closed-form IK). Joint waypoints are turned into
  tool positions by FK. The robot's joint limits apply too: with ``duration=None`` the motion
  is slowed by the one factor that brings the joints' speed (and acceleration and jerk, when
  given) within them, since along a fixed path time-scaling by k divides the joints' velocity
  by k, acceleration by k^2, jerk by k^3.

Orientation: a 5-DOF arm's tool is stated by an approach pitch and a roll (see
``webviz.ToolTarget``). Tool-position waypoints are reached with one constant ``pitch`` and
``roll`` (in task space, held along the whole path; default roll 0; for joint waypoints in
task space the first waypoint's roll, and its pitch when that reaches every waypoint).
``pitch=None`` chooses it: among pitches every 5 degrees, those that reach every waypoint, best
first by the worst waypoint's margin (distance from the stretched/folded elbow and from the
joint limits); in task space the first whose whole path is reachable within the joint range.
The choice looks at the law itself, never at the output samples.

Verdict (``traj.verdict``): loud by default. A motion that breaks a limit anywhere raises a
``LimitError`` naming the first violation and how many there are; ``on_violation="report"``
returns the trajectory with them (``metrics(traj).violations``). A motion that cannot exist at
all (out of reach, through a singularity) always raises.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import jets
from ._checks import choice, finite_array, number, whole
from .arm import Arm, load_arm
from .errors import (
    InfeasibleError,
    InvalidInputError,
    LimitError,
    SingularityError,
    UnreachableError,
)
from .kinematics import (
    JOINTS_AND_PLANE,
    PLANE_SIGNS,
    fk,
    frame_height_bounds,
    frame_heights,
    ik,
    ik_jets,
    tool_frame_heights,
    tool_pose,
    tool_target,
)
from .laws import LAWS, LawInput, get_law
from .limits import JOINT_DEFAULTS, TASK_DEFAULTS, Limits, as_limits, robot_limits
from .ppoly import PiecewisePoly
from .trajectory import SPACES, TASK_AXES, Trajectory, frozen
from .verdict import (
    RTOL,
    Check,
    Cover,
    Verdict,
    Violation,
    law_violations,
    sort_violations,
)

MAX_SAMPLES = 1_000_000
DURATION_RANGE = (1e-6, 1e6)  # s: given durations and the motions planned must lie within
MIN_SEGMENT = 1e-9  # consecutive waypoints closer than this (rad or m, on every axis) are refused
KINDS = ("joint", "position")
PITCH_STEP = math.radians(5.0)
ON_AXIS = 1e-7  # m: the tool this close to the base axis leaves base_yaw undefined (and
# rounding in x^2 + y^2 hides anything closer)
MAX_CANDIDATES = 8  # (pitch, branch) pairs certified before settling for the best found
UNITS = {"joint": ("rad", "rad/s", "rad/s²", "rad/s³"), "task": ("m", "m/s", "m/s²", "m/s³")}
QUANTITIES = ("vel", "acc", "jerk")
CHECKED = {
    "joint": ("the planned limits", "joint range", "joint speed", "joint acceleration and "
              "jerk where given", "the ground"),
    "task": ("the planned limits", "reach", "singularities", "joint range", "joint speed",
             "joint acceleration and jerk where given", "the ground"),
}


@lru_cache(maxsize=1)
def default_arm() -> Arm:
    """The built-in arm, loaded once per process."""
    return load_arm()


# ----------------------------------------------------------------------------- validation


def _duration(duration) -> float | None:
    if duration is None:
        return None
    d = number("duration", duration, "seconds")
    if d <= 0:
        raise InvalidInputError(f"duration = {d} must be > 0 (seconds)")
    lo, hi = DURATION_RANGE
    if not lo <= d <= hi:
        raise InvalidInputError(f"duration = {d:g} s is outside the supported range "
                                f"[{lo:g}, {hi:g}] s")
    return d


def _limits(limits, dim: int, space: str, arm: Arm):
    if limits is None:
        return _default_limits(arm, space, dim)
    return as_limits("limits", limits).resolve(dim, _defaults(arm, space))


def _defaults(arm: Arm, space: str) -> dict:
    return {"vel": arm.vel_limits, **JOINT_DEFAULTS} if space == "joint" else dict(TASK_DEFAULTS)


@lru_cache(maxsize=64)
def _default_limits(arm: Arm, space: str, dim: int):
    return Limits().resolve(dim, _defaults(arm, space))


@lru_cache(maxsize=16)
def _default_robot(arm: Arm) -> dict:
    return robot_limits(None, arm.vel_limits, arm.dof)


@lru_cache(maxsize=16)
def _default_joint_limits(arm: Arm, dim: int):
    return _default_limits(arm, "joint", dim).minimum(_default_robot(arm))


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
    kind = choice("kind", kind, KINDS)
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


def _check_segments(W: np.ndarray, unit: str) -> None:
    step = np.abs(W[1:] - W[:-1]).max(axis=1)
    same = step == 0
    if same.any():
        k = int(np.argmax(same)) + 1
        raise InvalidInputError(
            f"waypoints[{k}] repeats waypoints[{k - 1}]: a zero-length segment; remove it")
    near = step < MIN_SEGMENT
    if near.any():
        k = int(np.argmax(near)) + 1
        raise InvalidInputError(
            f"waypoints[{k}] is {step[k - 1]:.3g} {unit} from waypoints[{k - 1}], closer than "
            f"{MIN_SEGMENT:g} {unit}: merge or remove one of them")


def _options(law, given: dict) -> dict:
    """The law's own options (given or default), validated; any other option is refused."""
    out = {}
    for name, value in given.items():
        option = law.option(name)
        if option is None:
            owners = [m for m, other in LAWS.items() if other.option(name) is not None]
            takes = ", ".join(o.name for o in law.options) or "none"
            if owners:
                raise InvalidInputError(f"{name} is not an option of {law.name} (it takes: "
                                        f"{takes}); {name} belongs to {', '.join(owners)}")
            raise InvalidInputError(f"plan() has no argument {name!r}")
        if value is not None:
            out[name] = option.validate(value)
    for option in law.options:
        out.setdefault(option.name, option.default)
    return out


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


def _check_duration(total: float) -> None:
    lo, hi = DURATION_RANGE
    if not lo <= total <= hi:
        raise InfeasibleError(f"the motion would take {total:.3g} s, outside the supported "
                              f"range [{lo:g}, {hi:g}] s: change the limits or the waypoints")


# ----------------------------------------------------------------------------- IK at waypoints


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
    # rounding in the IK must not make a joint that stays put move by 1e-16 (a still joint is
    # still: it reads 0 %, never "impulsive")
    for k in range(1, len(out)):
        still = np.abs(out[k] - out[k - 1]) <= 1e-12
        out[k, still] = out[k - 1, still]
    return out, pitch


# ----------------------------------------------------------------------------- the verdict


def _rate_checks(law, duration, limits, robot=None) -> list[tuple[int, np.ndarray]]:
    """(order, limit) pairs of the law's rates that need checking: the planned limits the law
    uses, unless it keeps them by construction (``respects_limits``, or any law timed with
    ``duration=None``: it is built or scaled onto them exactly); in joint space also the
    robot's acceleration / jerk limits the law does not use."""
    out = []
    for nu, q in enumerate(QUANTITIES, start=1):
        if q in law.uses:
            if duration is not None and not law.respects_limits:
                out.append((nu, limits[nu]))
        elif robot is not None and robot.get(q) is not None:
            out.append((nu, robot[q]))
    return out


def _rate_violations(pp, checks, names, space: str) -> list[Violation]:
    """Finite excesses of the law's rates, exact."""
    out, fine = [], []
    for nu, lim in checks:
        out += law_violations(pp, nu, -lim, lim, names, QUANTITIES[nu - 1], UNITS[space][nu],
                              fine=fine)
    return out


def _impulses(pp, robot: dict, names, unit_of) -> list[Violation]:
    """Impulses against the robot's acceleration / jerk limits, where given (joint space)."""
    out = []
    for nu, q in ((2, "acc"), (3, "jerk")):
        lim = robot.get(q)
        if lim is None:
            continue
        jumps = pp.jumps(nu - 1)
        if len(jumps):
            jumps = jumps[jumps[:, 2] > RTOL * lim[jumps[:, 1].astype(int)]]
        for t, axis, _ in jumps:
            d = int(axis)
            out.append(Violation(q, names[d], d, float(t), float(t), float(t), math.inf,
                                 float(lim[d]), unit_of(nu)))
    return out


def _ground_violations(frames, covered) -> list[Violation]:
    return [Violation("ground", frames[comp], comp, float(t0), float(t1), float(tp),
                      float(value), 0.0, "m")
            for comp, t0, t1, tp, value in covered.spans()]


def _joint_space_verdict(arm: Arm, pp: PiecewisePoly, rates, robot: dict,
                         waypoints: np.ndarray | None = None) -> Verdict:
    """``waypoints``: given when every axis moves monotonically between them (the law says
    so, ``Law.monotone``): then they bound the joints on each segment, no hull needed."""
    names = arm.joint_names
    vio = _rate_violations(pp, rates, names, "joint")
    vio += _impulses(pp, robot, names, lambda nu: UNITS["joint"][nu])
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    dof = arm.dof
    if waypoints is not None:  # inside the limits, as plan() checked: so is every segment
        # a plane angle is a sum of monotone joints: bound it joint by joint
        q_lo, q_hi = np.minimum(waypoints[:-1], waypoints[1:]), np.maximum(waypoints[:-1],
                                                                            waypoints[1:])
        up, down = PLANE_SIGNS
        plane = (q_lo @ up + q_hi @ down, q_hi @ up + q_lo @ down)
    else:  # one Bernstein pass bounds the joints (range) and the plane angles (ground)
        low, high = PiecewisePoly(pp.x, pp.c @ JOINTS_AND_PLANE).piece_bounds(0)
        tol = RTOL * np.maximum(np.abs(lo), np.abs(hi))
        if not ((low[:, :dof] >= lo - tol).all() and (high[:, :dof] <= hi + tol).all()):
            vio += law_violations(pp, 0, lo, hi, names, "position", "rad")
        plane = (low[:, dof:], high[:, dof:])
    frames = [name for name, _ in arm.moving_frames]
    if (frame_height_bounds(arm, *plane) >= 0.0).all():
        return Verdict(sort_violations(vio), {}, robot, CHECKED["joint"])  # clear everywhere

    def evaluate(t, piece):
        return {"z": frame_heights(arm, pp.taylor(t, piece, 4))}

    ground = Check("ground", "z", 0, np.zeros(len(frames)), np.full(len(frames), np.inf),
                   np.ones(len(frames)))
    cover = Cover(evaluate, pp.x)
    cover.refine([ground])
    more = _ground_violations(frames, cover.results([ground])[0])
    return Verdict(sort_violations(vio + more), {}, robot, CHECKED["joint"])


# ----------------------------------------------------------------------------- task space


class _ToolPath:
    """The joints along a task-space law for one tool pitch and one IK branch."""

    def __init__(self, arm: Arm, pp: PiecewisePoly, pitch: float, roll: float, branch: int,
                 order: int):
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
        out[:, i:i + d1, 0] += c[:, i:i + 1, 0] * c[:, :, 0] + c[:, i:i + 1, 1] * c[:, :, 1]
    return PiecewisePoly(pp.x, out)


def _on_axis_check(arm: Arm, pp: PiecewisePoly) -> None:
    rho2 = _rho2(pp)
    if len(pp.x) <= 65 and rho2.subdivided(8).piece_bounds(0)[0].min() > ON_AXIS**2:
        return  # the hulls (of eighths of each piece: tight) already keep clear of the axis
    low, when = rho2.extrema(0, which="min")
    if low[0] <= ON_AXIS**2:
        t = float(when[0])
        p = pp(np.array([t]))[0]
        where = f"t = {t:.4g} s, {_point(p)}"
        joint = arm.joint_names[0]
        if t <= 0.0 or t >= pp.duration:
            raise SingularityError(f"the tool is on the base axis at {where}: {joint} is "
                                   "undefined there; move the waypoint off the axis")
        raise SingularityError(f"the tool crosses the base axis at {where}: {joint} would "
                               "need unbounded speed")


def _point(p) -> str:
    """A tool position for a message, rounding noise shown as 0."""
    return "(" + ", ".join(f"{0.0 if abs(v) < 1e-12 else v:.4g}" for v in p) + ") m"


def _screen_times(pp: PiecewisePoly) -> np.ndarray:
    """Where candidates are screened: 65 even times, and the law's breakpoints if few."""
    even = np.linspace(0.0, pp.duration, 65)
    return np.unique(np.concatenate([pp.x, even])) if len(pp.x) <= 65 else even


def _candidates(arm: Arm, pp, pitches, roll, q_ref, failure: list):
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
        angles = np.unwrap(q, axis=0)
        start = angles[:1]
        angles = angles + 2 * np.pi * np.round(((start - lo) % (2 * np.pi) + lo - start)
                                               / (2 * np.pi))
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
        f"tool pitch {math.degrees(pitch):.1f} deg on every branch)")


def _certify(arm: Arm, pp: PiecewisePoly, pitch: float, roll: float, branch: int,
             robot: dict):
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
    position = Check("position", "q", 0, lo, hi, np.maximum(np.abs(lo), np.abs(hi)),
                     angle=angle)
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
            f"{_point(p)}: the joints would need unbounded speed")
    checked = [position, *rate_checks.values()] + ([ground] if F else [])
    results = dict(zip([c.name for c in checked], cover.results(checked)))
    return _TaskJoints(path, cover, results, offsets, robot), None


@dataclass(frozen=True, eq=False)
class _TaskJoints:
    """A certified joint path: its cover and each check's models there."""

    path: _ToolPath
    cover: Cover
    results: dict
    offsets: dict  # frames rigid with the tool: index -> height below the tool
    robot: dict

    @property
    def ranged(self) -> bool:
        """Whether the joints leave their range somewhere."""
        return bool(self.results["position"].spans())

    def peaks(self) -> dict:
        """quantity -> (estimate (dof,), time (dof,), upper bound (dof,)) of |rate|."""
        out = {}
        for q in QUANTITIES:
            if q in self.results:
                est, upper, when = self.results[q].peak()
                out[q] = (est, when, upper)
        return out

    def violations(self, k: float = 1.0) -> list[Violation]:
        """Every excess, for the path traversed k times slower (rates / k^nu, times * k)."""
        arm, pp = self.path.arm, self.path.pp
        names, frames = arm.joint_names, [name for name, _ in arm.moving_frames]
        lo, hi = arm.limits[:, 0], arm.limits[:, 1]
        out = []
        for comp, t0, t1, tp, value in self.results["position"].spans():
            limit = hi[comp] if value > hi[comp] else lo[comp]
            out.append(Violation("position", names[comp], comp, k * t0, k * t1, k * tp,
                                 float(value), float(limit), "rad"))
        for nu, q in enumerate(QUANTITIES, start=1):
            if q not in self.results:
                continue
            lim = self.robot[q]
            for comp, t0, t1, tp, value in self.results[q].spans(k**nu):
                out.append(Violation(q, names[comp], comp, k * t0, k * t1, k * tp,
                                     abs(float(value)) / k**nu, float(lim[comp]),
                                     UNITS["joint"][nu]))
        if "ground" in self.results:
            for v in _ground_violations([frames[i] for i in self.path.frames],
                                        self.results["ground"]):
                out.append(Violation("ground", v.axis, frames.index(v.axis), k * v.t0,
                                     k * v.t1, k * v.time, v.value, 0.0, "m"))
        if self.offsets:  # the frames rigid with the tool: the tool's z, shifted: exact
            rigid = list(self.offsets)
            c = np.repeat(pp.c[:, :, 2:3], len(rigid), axis=2)
            c[:, 0, :] -= [self.offsets[i] for i in rigid]
            names_rigid = [frames[i] for i in rigid]
            out += [Violation("ground", v.axis, frames.index(v.axis), k * v.t0, k * v.t1,
                              k * v.time, v.value, 0.0, "m")
                    for v in law_violations(PiecewisePoly(pp.x, c), 0, 0.0, np.inf,
                                            names_rigid, "position", "m")]
        for v in _path_impulses(self.cover, pp, self.robot, names):
            out.append(Violation(v.quantity, v.axis, v.index, k * v.t0, k * v.t1, k * v.time,
                                 v.value, v.limit, v.unit))
        return out


def _path_impulses(cover: Cover, pp: PiecewisePoly, robot: dict, names) -> list[Violation]:
    """Jumps of the joints' velocity (acceleration) at the law's breakpoints and against rest
    at both ends, where the robot's acceleration (jerk) limit is given."""
    out = []
    order = np.argsort(cover.a, kind="stable")
    a, b = cover.a[order], cover.b[order]
    Fa, Fb = cover.Fa["q"][:, order], cover.Fb["q"][:, order]
    for nu, q in ((2, "acc"), (3, "jerk")):
        lim = robot.get(q)
        if lim is None:
            continue
        k = nu - 1  # the derivative that jumps
        f = math.factorial(k)
        left = np.concatenate([np.zeros((1, Fa.shape[2])), Fb[k] * f])  # before each node
        right = np.concatenate([Fa[k] * f, np.zeros((1, Fa.shape[2]))])
        times = np.concatenate([a, b[-1:]])
        scale = np.maximum(np.abs(left).max(axis=0), np.abs(right).max(axis=0))
        size = np.abs(right - left)
        hit = size > np.maximum(RTOL * lim, 1e-9 * scale)
        for i, d in zip(*np.nonzero(hit)):
            t = float(times[i])
            out.append(Violation(q, names[d], int(d), t, t, t, math.inf, float(lim[d]),
                                 UNITS["joint"][nu]))
    return out


def _task_joints(arm: Arm, pp, pitches, roll, q_ref, robot: dict):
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


def _sample_joints(path: _ToolPath, cover: Cover, t: np.ndarray, k: float):
    """Joints (q, qd, qdd, qddd) at times t of the law scaled k times slower."""
    pp = path.pp
    ts = t / k
    piece = np.clip(np.searchsorted(pp.x, ts, side="right") - 1, 0, len(pp.x) - 2)
    P = pp.taylor(ts, piece, 3)
    q, _, _ = ik_jets(path.arm, P, path.pitch, path.roll, (path.branch,))
    q = q[:, :, 0]  # (4, n, dof)
    d = jets.derivatives(q)
    q0 = cover.continuous_at("q", ts, d[0])
    return q0, d[1] / k, d[2] / k**2, d[3] / k**3


# ----------------------------------------------------------------------------- plan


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
    joint_limits: Limits | dict | None = None,
    on_violation: str = "raise",
    v0=None, v1=None, a0=None, a1=None, j0=None, j1=None,
    **options,
) -> Trajectory:
    """Plan a trajectory through ``waypoints`` (K, D), K >= 2, with the law named ``method``.

    ``duration=None``: as fast as every limit allows (the planned limits and the robot's);
    a given duration is honoured exactly (a law that keeps to the limits raises
    InfeasibleError naming the minimum if it is too short). ``samples`` evenly spaced samples
    including both ends. ``limits``: ``webviz.Limits`` (or a dict with vel / acc / jerk) in the
    planned space, defaults per space (``webviz.limits``). ``joint_limits``: the robot's joint
    speed (default: the URDF's), acceleration and jerk (default: none). ``kind``: 'joint' or
    'position', inferred from the number of columns. ``via``: 'stop' or 'pass' at interior
    waypoints (default: the law's first). ``v0`` ... ``j1``: boundary derivatives, where the
    law takes them. ``options``: the method's own (``webviz.METHODS``; e.g. ``bc``, ``knots``
    for spline, ``grid`` for optimal). ``on_violation``: "raise" (a LimitError naming the first
    excess) or "report" (the trajectory, with ``traj.verdict``). See the module docstring.
    """
    law = get_law(method)
    samples = whole("samples", samples, 2, MAX_SAMPLES)
    duration = _duration(duration)
    space = choice("space", space, SPACES)
    on_violation = choice("on_violation", on_violation, ("raise", "report"))
    if arm is None:
        arm = default_arm()
    elif not isinstance(arm, Arm):
        raise InvalidInputError(f"arm must be a webviz.Arm (from webviz.load_arm), got "
                                f"{type(arm).__name__} {arm!r}")
    W, kind = _waypoints(waypoints, kind, arm)
    via = law.vias[0] if via is None else choice("via", via, ("stop", "pass"))
    if via not in law.vias:
        other = {"stop": "it passes through its waypoints",
                 "pass": "it stops at every waypoint"}[via]
        raise InvalidInputError(f"via = {via!r} is not offered by {law.name} ({other}); "
                                f"use via={law.vias[0]!r}")
    roll = None if roll is None else number("roll", roll, "radians")
    pitch = None if pitch is None else number("pitch", pitch, "radians")
    if q_start is not None:
        q_start = finite_array("q_start", q_start, last=(arm.dof,))
        if q_start.shape != (arm.dof,):
            raise InvalidInputError(f"q_start must have shape ({arm.dof},)")
    law_options = _options(law, options)
    robot = _default_robot(arm) if joint_limits is None else \
        robot_limits(joint_limits, arm.vel_limits, arm.dof)

    extra = {}
    if space == "joint":
        roll = 0.0 if roll is None else roll
        if kind == "position":
            q_ref = np.zeros(arm.dof) if q_start is None else q_start
            W, pitch = _joint_waypoints(arm, W, pitch, roll, q_ref)
            extra.update(pitch=pitch, roll=roll)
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
    _check_segments(W, UNITS[space][0])
    dim = W.shape[1]
    if space == "joint" and limits is None and joint_limits is None:
        resolved = _default_joint_limits(arm, dim)
    else:
        resolved = _limits(limits, dim, space, arm)
        if space == "joint":
            resolved = resolved.minimum(robot)  # the robot's own limits bound the law too
    boundary = _boundary(law, {"v0": v0, "v1": v1, "a0": a0, "a1": a1, "j0": j0, "j1": j1},
                         dim)

    pp, times, info = law.build(LawInput(W, duration, resolved, via, boundary, law_options))
    _check_duration(float(pp.x[-1]))
    limiting = info.get("active", ())
    if space == "joint":
        monotone = via in law.monotone and not boundary
        verdict = _joint_space_verdict(arm, pp, _rate_checks(law, duration, resolved, robot),
                                       robot, W if monotone else None)
    else:
        found = _task_joints(arm, pp, pitches, roll, q_ref, robot)
        path, cover = found.path, found.cover
        peaks = found.peaks()
        k = 1.0
        if duration is None:  # as fast as the joints allow too: one exact time scaling
            for q, (_, _, upper) in peaks.items():
                nu = QUANTITIES.index(q) + 1
                k = max(k, float(np.max((upper / robot[q]) ** (1.0 / nu))))
        if k > 1.0:
            k *= 1.0 + 1e-12
            pp = pp.scaled(k)
            times = times * k
            limiting = tuple((t0 * k, t1 * k, what, axis) for t0, t1, what, axis in limiting)
            _check_duration(float(pp.x[-1]))
        planned = _rate_violations(pp, _rate_checks(law, duration, resolved), axis_names,
                                   "task")
        verdict = Verdict(sort_violations(planned + found.violations(k)),
                          {q: (p[0] / k ** (QUANTITIES.index(q) + 1), p[1] * k)
                           for q, p in peaks.items()}, robot, CHECKED["task"])
        extra.update(pitch=path.pitch, roll=roll, branch=path.branch)
    total = float(pp.x[-1]) if duration is None else duration
    t = np.arange(samples) * (total / (samples - 1))
    t[-1] = total
    pos, vel, acc, jerk = pp.evaluate(t)
    if space == "joint":
        q, qd, qdd, qddd = pos, vel, acc, jerk
    else:
        q, qd, qdd, qddd = _sample_joints(path, cover, t, k)
    traj = Trajectory(
        t=frozen(t), pos=frozen(pos), vel=frozen(vel), acc=frozen(acc), jerk=frozen(jerk),
        axis_names=tuple(axis_names), method=law.name, space=space, duration=total,
        limits=resolved, waypoints=frozen(W), via=via, waypoint_times=frozen(times),
        joint_names=arm.joint_names, q=frozen(q), q_vel=frozen(qd), q_acc=frozen(qdd),
        q_jerk=frozen(qddd), options={**law_options, **extra, "duration": duration}, law=pp,
        arm=arm, verdict=verdict,
        limiting=tuple((t0, t1, what, axis_names[k]) for t0, t1, what, k in limiting),
    )
    if verdict.violations and on_violation == "raise":
        raise limit_error(traj)
    return traj


def limit_error(traj: Trajectory) -> LimitError:
    """The LimitError of a trajectory with violations: the first, and how many in all."""
    vio = traj.verdict.violations
    count = f"{len(vio)} violation{'s' if len(vio) > 1 else ''} in all"
    return LimitError(f"{vio[0].describe()} ({count}; on_violation='report' returns the "
                      "trajectory with them)", vio, traj)
