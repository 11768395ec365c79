"""``plan()``: the one entry point from waypoints to a Trajectory, with its verdict.

Orchestration only: validate everything once (raising errors that name the value), turn the
waypoints into the planned space, build the method's law, check every limit of the robot and
the plan along the whole motion (``webviz.verdict``), sample the law, map the samples to
joints and tool positions. What depends on the robot is asked of ``webviz.robot``: the seed's
5-DOF family answers with its closed forms (``webviz.robot_arm5``), any other serial chain
with numerical IK and IK jets (``webviz.robot_chain``); each module's docstring says how.

Spaces and waypoint kinds:
- ``space="joint"`` interpolates joint values. Joint waypoints (K, dof) are used as given
  (they must lie within the joint limits); tool-position waypoints (K, 3) go through the IK,
  the first near ``q_start``, each next one near the previous. The law runs within the
  planned limits and the robot's joint limits, whichever is smaller per joint.
- ``space="task"`` interpolates the tool centre point (x, y, z, metres) and solves the IK along
  the whole path continuously (never flipping branch mid-motion), with the joints' exact
  derivatives. Joint waypoints are turned into tool positions by FK. The robot's joint limits
  apply too: with ``duration=None`` the motion is slowed by the one factor that brings the
  joints' speed (and acceleration and jerk, when given) within them, since along a fixed path
  time-scaling by k divides the joints' velocity by k, acceleration by k^2, jerk by k^3.

Orientation: for the seed's family, a constant approach ``pitch`` and ``roll``
(``webviz.ToolTarget``; ``pitch=None`` chooses one); for any other arm, the tool's orientation
at ``q_start`` (tool-position waypoints), or each joint waypoint's own orientation, turned from
one to the next (task space).

Verdict (``traj.verdict``): loud by default. A motion that breaks a limit anywhere raises a
``LimitError`` naming the first violation and how many there are; ``on_violation="report"``
returns the trajectory with them (``metrics(traj).violations``). A motion that cannot exist at
all (out of reach, through a singularity) always raises.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import robot as robots_api
from ._checks import choice, finite_array, number, whole
from .arm import Arm, load_arm
from .errors import InfeasibleError, InvalidInputError, LimitError
from .excess import QUANTITIES, UNITS, impulses, rate_checks, rate_violations
from .laws import LAWS, LawInput, get_law
from .limits import JOINT_DEFAULTS, TASK_DEFAULTS, Limits, as_limits, robot_limits
from .trajectory import SPACES, TASK_AXES, Trajectory, frozen
from .verdict import Verdict, sort_violations

MAX_SAMPLES = 1_000_000
DURATION_RANGE = (1e-6, 1e6)  # s: given durations and the motions planned must lie within
MIN_SEGMENT = 1e-9  # consecutive waypoints closer than this (rad or m, on every axis) are refused
KINDS = ("joint", "position")
CHECKED = {
    "joint": (
        "the planned limits",
        "joint range",
        "joint speed",
        "joint acceleration and jerk where given",
        "the ground",
    ),
    "task": (
        "the planned limits",
        "reach",
        "singularities",
        "joint range",
        "joint speed",
        "joint acceleration and jerk where given",
        "the ground",
    ),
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
        raise InvalidInputError(
            f"duration = {d:g} s is outside the supported range [{lo:g}, {hi:g}] s"
        )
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
        raise InvalidInputError(
            f"waypoints must be a (K, D) array, one row per waypoint; got shape {W.shape}"
        )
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
                f"(one value per joint of {arm.name})"
            )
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
                f"waypoints[{k}, {j}] = {W[k, j]:.6g} {arm.units(0)[j]} is outside "
                f"{arm.joint_names[j]}'s limits [{lo[j]:.6g}, {hi[j]:.6g}]"
            )
    return W, kind


def _check_segments(W: np.ndarray, unit: str) -> None:
    step = np.abs(W[1:] - W[:-1]).max(axis=1)
    same = step == 0
    if same.any():
        k = int(np.argmax(same)) + 1
        raise InvalidInputError(
            f"waypoints[{k}] repeats waypoints[{k - 1}]: a zero-length segment; remove it"
        )
    near = step < MIN_SEGMENT
    if near.any():
        k = int(np.argmax(near)) + 1
        raise InvalidInputError(
            f"waypoints[{k}] is {step[k - 1]:.3g} {unit} from waypoints[{k - 1}], closer than "
            f"{MIN_SEGMENT:g} {unit}: merge or remove one of them"
        )


def _options(law, given: dict) -> dict:
    """The law's own options (given or default), validated; any other option is refused."""
    out = {}
    for name, value in given.items():
        option = law.option(name)
        if option is None:
            owners = [m for m, other in LAWS.items() if other.option(name) is not None]
            takes = ", ".join(o.name for o in law.options) or "none"
            if owners:
                raise InvalidInputError(
                    f"{name} is not an option of {law.name} (it takes: "
                    f"{takes}); {name} belongs to {', '.join(owners)}"
                )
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
                f"{key} is not a boundary condition of {law.name} (it takes: {takes})"
            )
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
        raise InfeasibleError(
            f"the motion would take {total:.3g} s, outside the supported "
            f"range [{lo:g}, {hi:g}] s: change the limits or the waypoints"
        )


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
    v0=None,
    v1=None,
    a0=None,
    a1=None,
    j0=None,
    j1=None,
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
        raise InvalidInputError(
            f"arm must be a webviz.Arm (from webviz.load_arm), got {type(arm).__name__} {arm!r}"
        )
    W, kind = _waypoints(waypoints, kind, arm)
    via = law.vias[0] if via is None else choice("via", via, ("stop", "pass"))
    if via not in law.vias:
        other = {"stop": "it passes through its waypoints", "pass": "it stops at every waypoint"}[
            via
        ]
        raise InvalidInputError(
            f"via = {via!r} is not offered by {law.name} ({other}); use via={law.vias[0]!r}"
        )
    roll = None if roll is None else number("roll", roll, "radians")
    pitch = None if pitch is None else number("pitch", pitch, "radians")
    if q_start is not None:
        q_start = finite_array("q_start", q_start, last=(arm.dof,))
        if q_start.shape != (arm.dof,):
            raise InvalidInputError(f"q_start must have shape ({arm.dof},)")
    law_options = _options(law, options)
    robot = (
        _default_robot(arm)
        if joint_limits is None
        else robot_limits(joint_limits, arm.vel_limits, arm.dof)
    )

    robot_of = robots_api.of(arm)
    extra = {}
    if space == "joint":
        if kind == "position":
            W, extra = robot_of.joint_waypoints(arm, W, pitch=pitch, roll=roll, q_ref=q_start)
        axis_names = arm.joint_names
    else:
        setup = robot_of.task_setup(arm, W, kind, pitch=pitch, roll=roll, q_ref=q_start)
        W = setup.points
        axis_names = TASK_AXES
    _check_segments(W, UNITS[space][0])
    dim = W.shape[1]
    if space == "joint" and limits is None and joint_limits is None:
        resolved = _default_joint_limits(arm, dim)
    else:
        resolved = _limits(limits, dim, space, arm)
        if space == "joint":
            resolved = resolved.minimum(robot)  # the robot's own limits bound the law too
    boundary = _boundary(law, {"v0": v0, "v1": v1, "a0": a0, "a1": a1, "j0": j0, "j1": j1}, dim)

    pp, times, info = law.build(LawInput(W, duration, resolved, via, boundary, law_options))
    _check_duration(float(pp.x[-1]))
    limiting = info.get("active", ())
    if space == "joint":
        monotone = via in law.monotone and not boundary
        vio = rate_violations(
            pp, rate_checks(law, duration, resolved, robot), axis_names, arm.units
        )
        vio += impulses(pp, robot, axis_names, arm.units)
        vio += robot_of.joint_space(arm, pp, W if monotone else None)
        verdict = Verdict(sort_violations(vio), {}, robot, CHECKED["joint"])
    else:
        found = robot_of.task_joints(arm, setup, pp, times, robot)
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
        planned = rate_violations(
            pp, rate_checks(law, duration, resolved), axis_names, lambda nu: UNITS["task"][nu]
        )
        verdict = Verdict(
            sort_violations(planned + found.violations(k)),
            {q: (p[0] / k ** (QUANTITIES.index(q) + 1), p[1] * k) for q, p in peaks.items()},
            robot,
            CHECKED["task"],
        )
        extra.update(found.extra)
    total = float(pp.x[-1]) if duration is None else duration
    t = np.arange(samples) * (total / (samples - 1))
    t[-1] = total
    pos, vel, acc, jerk = pp.evaluate(t)
    if space == "joint":
        q, qd, qdd, qddd = pos, vel, acc, jerk
    else:
        q, qd, qdd, qddd = found.sample(t, k)
    traj = Trajectory(
        t=frozen(t),
        pos=frozen(pos),
        vel=frozen(vel),
        acc=frozen(acc),
        jerk=frozen(jerk),
        axis_names=tuple(axis_names),
        method=law.name,
        space=space,
        duration=total,
        limits=resolved,
        waypoints=frozen(W),
        via=via,
        waypoint_times=frozen(times),
        joint_names=arm.joint_names,
        q=frozen(q),
        q_vel=frozen(qd),
        q_acc=frozen(qdd),
        q_jerk=frozen(qddd),
        options={
            **law_options,
            **{k: v.tolist() for k, v in boundary.items()},
            **extra,
            "duration": duration,
        },
        law=pp,
        arm=arm,
        verdict=verdict,
        limiting=tuple((t0, t1, what, axis_names[k]) for t0, t1, what, k in limiting),
    )
    if verdict.violations and on_violation == "raise":
        raise limit_error(traj)
    return traj


def limit_error(traj: Trajectory) -> LimitError:
    """The LimitError of a trajectory with violations: the first, and how many in all."""
    vio = traj.verdict.violations
    count = f"{len(vio)} violation{'s' if len(vio) > 1 else ''} in all"
    return LimitError(
        f"{vio[0].describe()} ({count}; on_violation='report' returns the trajectory with them)",
        vio,
        traj,
    )
