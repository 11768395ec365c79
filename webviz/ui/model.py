"""What the browser app computes, without viser: settings in, a complete outcome out.

The app's callbacks read widgets into ``Settings``, call ``compute`` (the one back-end
function: plan, metrics, plot data), and write the ``Outcome`` back to widgets. Keeping it
here makes every piece of the app's logic testable without a browser or a server.
Display units (``units``, ``axis_scales``, ``joint_scales``, ``SUFFIX``, ``DEG``) and the limits
table come from ``webviz.display`` (shared with the replay) and are re-exported here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import display
from ..arm import Arm
from ..display import (  # noqa: F401 (re-exported)
    DEG,
    MM,
    PALETTE,
    QUANTITIES,
    RED,
    SUFFIX,
    TITLES,
    axis_scales,
    joint_scales,
    units,
)
from ..errors import WebvizError
from ..kinematics import fk, ik, ik_numeric, resolved_rate, tool_pose, tool_target
from ..laws import LAWS
from ..limits import JOINT_DEFAULTS, TASK_DEFAULTS, Limits
from ..metrics import Metrics, metrics, quality
from ..planning import plan
from ..robot_arm5 import pitch_grid_ik
from ..trajectory import Trajectory

SEED_WAYPOINTS = ((0.15, 0.15, 0.35), (0.16, -0.05, 0.25), (0.16, 0.05, 0.25))
MM_PER_DEG = MM / DEG  # a sliding joint's display number per revolute one (mm vs deg)


def display_scale(space: str) -> float:
    """Factor from SI to display units for angles (degrees) and the tool (metres)."""
    return DEG if space == "joint" else 1.0


def start_pose(arm: Arm) -> np.ndarray:
    """Where the app shows a robot first: the seed's arm upright (q = 0), any other in its
    ready pose (``webviz.robot_chain.home``)."""
    if arm.family is not None:
        return np.zeros(arm.dof)
    from ..robot_chain import home

    return np.array(home(arm))


def default_waypoints(arm: Arm, q) -> list[np.ndarray]:
    """Three waypoints to start with: the seed's for its arm; for any other robot, its tool
    position at q and two points beside it, a tenth of its reach away (those it reaches)."""
    if arm.family is not None:
        return [np.array(p) for p in SEED_WAYPOINTS]
    p0 = fk(arm, q)[:3, 3]
    s = max(0.02, 0.1 * float(np.linalg.norm(p0)))
    points = [p0, p0 + s * np.array([0.0, -1.0, -0.5]), p0 + s * np.array([0.0, 1.0, -0.5])]
    ok = reachable(arm, np.array(points), q)
    return [p for p, good in zip(points, ok) if good] or [p0]


def default_limits(arm: Arm, space: str) -> dict[str, float]:
    """The planner's default limits (SI), as one number per quantity for the UI (in joint
    space for the revolute joints; a prismatic joint takes the same number in mm for deg)."""
    if space == "joint":
        rev = arm.vel_limits[~arm.chain.prismatic]
        vel = float(rev.min()) if len(rev) else float(arm.vel_limits.min()) / MM_PER_DEG * 1e3
        return {"vel": vel, **JOINT_DEFAULTS}
    return dict(TASK_DEFAULTS)


def limits_for(arm: Arm, settings: Settings) -> Limits:
    """The Trajectory panel's limits per planned axis, SI."""
    values = (settings.vel, settings.acc, settings.jerk)
    if settings.space != "joint" or not arm.chain.prismatic.any():
        return Limits(*values)
    factor = np.where(arm.chain.prismatic, DEG / 1000.0, 1.0)  # rad/s -> the same number mm/s
    return Limits(*(tuple(float(v) for v in value * factor) for value in values))


@dataclass(frozen=True)
class Settings:
    """Everything the Trajectory panel sets. Limits in SI for the chosen space (rad/s... for
    the revolute joints in joint space; ``limits_for`` scales them for prismatic ones)."""

    method: str = "quintic"
    space: str = "joint"
    via: str = "stop"  # wish; a law that does not offer it uses its own (see Outcome.via)
    fastest: bool = True
    duration: float = 2.0
    samples: int = 400
    vel: float = 2 * math.pi  # the built-in arm's URDF speed limit
    acc: float = JOINT_DEFAULTS["acc"]
    jerk: float = JOINT_DEFAULTS["jerk"]
    pitch: float | None = None  # rad; None: chosen (the seed family's arms only)
    options: tuple = ()  # (name, value) of law options; each law takes those it declares
    start: str = "arm"  # plans start from: "arm" (the Arm tab's pose), "ready" (the robot's
    # ready pose), "from_arm" (the Arm tab's pose, and the motion starts there too)


@dataclass(frozen=True, eq=False)
class Outcome:
    """A computed trajectory with everything the UI shows about it."""

    traj: Trajectory
    metrics: Metrics
    seconds: float  # planning time
    via: str  # the waypoint mode actually used
    plots: dict = field(default_factory=dict)  # quantity -> tuple of arrays (x, series...)
    series: dict = field(default_factory=dict)  # quantity -> series labels (after x)


def reachable(arm: Arm, points, q=None) -> np.ndarray:
    """Per tool-position waypoint: can the arm reach it? The seed's family: with any approach
    pitch within the limits; any other arm: with the tool's orientation at q (the one plans
    hold), within the limits."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(P) == 0:
        return np.zeros(0, dtype=bool)
    if arm.family is not None:
        _, S = pitch_grid_ik(arm, P)
        return (~np.isnan(S[..., 0])).any(axis=(0, 2))
    q = start_pose(arm) if q is None else np.asarray(q, dtype=float)
    T = fk(arm, q)
    out = []
    for p in P:
        T[:3, 3] = p
        out.append(ik_numeric(arm, T, q0=q, restarts=8).converged)
    return np.array(out, dtype=bool)


def ik_solutions(arm: Arm, T, q, numeric: bool) -> tuple[np.ndarray, str]:
    """IK solutions (k, dof) for a gizmo pose T from the arm at q, and what was solved. The
    seed's family: the nearest pose it can hold (its pitch/roll projection), by the analytic
    IK (every solution) or numerically; any other arm: numerical IK from q (the whole pose for
    6 joints or more, else the position and the nearest orientation)."""
    if arm.family is not None:
        T = tool_pose(*tool_target(T))
        if not numeric:
            return ik(arm, T), "analytic"
    r = ik_numeric(arm, T, q0=q, restarts=10)
    kind = (
        "numerical" if r.solved == "pose" or arm.family is not None else f"numerical ({r.solved})"
    )  # (the family's target is one it can hold exactly)
    return (r.q[None] if r.converged else np.zeros((0, arm.dof))), kind


def why_unreachable(arm: Arm, T) -> str:
    """Why a pose has no IK solution, in words."""
    if arm.family is not None:
        shoulder = np.array([0.0, 0.0, arm.family.lengths[0]])
        dist = float(np.linalg.norm(T[:3, 3] - shoulder))
        if dist > arm.family.reach:
            return (
                f"{dist:.3f} m from the shoulder, beyond the arm's {arm.family.reach:.3f} m reach."
            )
        return "no solution within the joint limits for this position and approach pitch."
    r = ik_numeric(arm, T, restarts=20)
    if r.position_error > 1e-6:
        return (
            f"no configuration within the joint limits reaches it: the nearest found is "
            f"{1000 * r.position_error:.1f} mm away."
        )
    return (
        f"the position is reachable, but not with this orientation (the nearest found is "
        f"{math.degrees(r.orientation_error):.1f} deg off)."
    )


def jog(arm: Arm, q, direction: str, step: float = 0.01) -> tuple[np.ndarray, float]:
    """Move the tool ``step`` m along a base axis ("x+", "z-", ...) by resolved rate (damped
    pseudo-inverse; an arm of 6 joints or more keeps its orientation), in 10 sub-steps kept
    inside the joint limits. Returns (q, how far it moved along the axis, m)."""
    axis = {"x": 0, "y": 1, "z": 2}[direction[0]]
    v = np.zeros(6 if arm.dof >= 6 else 3)
    v[axis] = step if direction[1] == "+" else -step
    q = np.asarray(q, dtype=float).copy()
    start = fk(arm, q)[:3, 3]
    for _ in range(10):
        q = np.clip(
            q + resolved_rate(arm, q, v / 10, damping=1e-3), arm.limits[:, 0], arm.limits[:, 1]
        )
    moved = float((fk(arm, q)[:3, 3] - start) @ v[:3]) / step
    return q, moved


def compute(
    arm: Arm, waypoints, settings: Settings, q_start=None, kind: str = "position"
) -> Outcome:
    """Plan the waypoints (``kind`` "position": tool positions, K x 3; "joint": joint values,
    K x dof) with these settings; raises WebvizError."""
    W = np.asarray(waypoints, dtype=float).reshape(-1, arm.dof if kind == "joint" else 3)
    if len(W) < 2:
        raise WebvizError("add at least 2 waypoints (click in the scene, or upload a file)")
    law = LAWS[settings.method]
    via = settings.via if settings.via in law.vias else law.vias[0]
    t0 = time.perf_counter()
    traj = plan(
        settings.method,
        W,
        kind=kind,
        space=settings.space,
        arm=arm,
        duration=None if settings.fastest else settings.duration,
        samples=settings.samples,
        via=via,
        q_start=q_start,
        pitch=settings.pitch if arm.family is not None else None,
        limits=limits_for(arm, settings),
        on_violation="report",  # the lab shows what overshoots; it does not hide it
        **{k: v for k, v in settings.options if law.option(k) is not None},
    )
    ground = [v for v in traj.verdict.violations if v.quantity == "ground"]
    if ground:  # not a limit to compare against: the arm would hit the floor
        more = f" (and {len(ground) - 1} more)" if len(ground) > 1 else ""
        raise WebvizError(f"refused: {ground[0].describe()}{more}")
    m = metrics(traj)
    seconds = time.perf_counter() - t0
    plots, series = plot_data(traj)
    return Outcome(traj, m, seconds, via, plots, series)


PLOT_POINTS = 1200  # the most samples a plot shows (each axis's extremes always among them)
BAD = "#d62728"  # the red of a broken limit: tables, plots and the path


def plot_indices(traj: Trajectory, limit: int = PLOT_POINTS) -> np.ndarray:
    """Which samples the plots show: all of them up to ``limit``, else evenly spaced ones plus
    every axis's largest and smallest value of each quantity (so no peak is lost)."""
    n = traj.samples
    if n <= limit:
        return np.arange(n)
    keep = [np.linspace(0, n - 1, limit - 8 * traj.dim).round().astype(int)]
    for values in (traj.pos, traj.vel, traj.acc, traj.jerk):
        keep += [np.argmax(values, axis=0), np.argmin(values, axis=0)]
    keep += [np.flatnonzero(np.diff(violation_mask(traj).astype(np.int8)))]
    return np.unique(np.concatenate(keep))


def plot_data(traj: Trajectory) -> tuple[dict, dict]:
    """uPlot data and series per quantity, in display units: t, one series per axis (the
    palette's colours), then dashed limit lines in the axis's colour (the joint range on the
    position plot in joint space; +-limit of each axis on the others), then the stretches
    where the verdict finds a limit broken, shaded red on a 0..1 scale of their own.

    Returns (data: quantity -> tuple of arrays, series: quantity -> tuple of dicts with the
    uPlot series options after the x series: label, stroke, width, dash, scale, fill)."""
    idx = plot_indices(traj)
    k = axis_scales(traj)
    t = np.asarray(traj.t, dtype=float)[idx]
    bad = violation_mask(traj)[idx]
    plots, series = {}, {}
    for order, name in enumerate(QUANTITIES):
        values = np.asarray((traj.pos, traj.vel, traj.acc, traj.jerk)[order])[idx] * k
        tiny = 1e-12 * max(1.0, float(np.abs(values).max(initial=0.0)))
        values = np.where(np.abs(values) < tiny, 0.0, values)  # no "-0" in the legend
        data = [t] + [values[:, i].copy() for i in range(traj.dim)]
        specs = [
            {"label": a, "stroke": PALETTE[i % len(PALETTE)], "width": 2}
            for i, a in enumerate(traj.axis_names)
        ]
        if order == 0:
            bounds = np.asarray(traj.arm.limits) * k[:, None] if traj.space == "joint" else None
        else:
            lim = np.asarray(traj.limits[order], dtype=float) * k
            bounds = np.stack([-lim, lim], axis=1)
        if bounds is not None:
            same = np.ptp(bounds, axis=0).max() <= 1e-9 * max(1.0, np.abs(bounds).max())
            for i in range(traj.dim):
                if not np.isfinite(bounds[i]).all() or (same and i > 0):
                    continue
                label = "limit"  # (lab.js keeps the legend for the axes)
                color = "#888888" if same else PALETTE[i % len(PALETTE)]
                for value in bounds[i]:
                    data.append(np.full_like(t, value))
                    specs.append(
                        {
                            "label": label,
                            "stroke": color,
                            "width": 1,
                            "dash": (6, 4),
                        }
                    )
        if bad.any():
            data.append(np.where(bad, 1.0, np.nan))
            specs.append(
                {
                    "label": "over a limit",
                    "stroke": "rgba(214,39,40,0.0)",
                    "fill": "rgba(214,39,40,0.22)",
                    "width": 0,
                    "scale": "bad",
                    "fillTo": 0,
                }
            )
        plots[name], series[name] = tuple(data), tuple(specs)
    return plots, series


TABLE = '<table style="width:100%;font-size:0.85em;border-collapse:collapse">'
NOTE = "<p style='font-size:0.8em;margin:0.4em 0 0'>"  # before the joints' table (task space)


def limits_table(outcome: Outcome) -> str:
    """HTML: per axis the peak and its % of the limit; anything over 100 % in red. In task
    space a second table gives the robot's joints against their own limits
    (``webviz.display.limits_table``, in the app's styling)."""
    return display.limits_table(outcome.traj, outcome.metrics, table=TABLE, note=NOTE)


def violations_text(outcome: Outcome, limit: int = 8) -> str:
    """HTML list of every limit broken along the motion (the planned limits, the robot's joint
    range and rates), with the joint, the quantity and the time span."""
    v = outcome.metrics.violations
    if not v:
        return '<p style="color:#2ca02c">✓ within every limit, along the whole motion</p>'
    items = [f"<li {RED}>{x.describe()}</li>" for x in v[:limit]]
    if len(v) > limit:
        items.append(f"<li>… and {len(v) - limit} more</li>")
    return '<ul style="font-size:0.85em;padding-left:1.2em">' + "".join(items) + "</ul>"


def violation_mask(traj: Trajectory) -> np.ndarray:
    """Per sample: whether it lies in the time span of a violation (the nearest sample, for a
    violation at one instant)."""
    t = np.asarray(traj.t)
    mask = np.zeros(len(t), dtype=bool)
    for v in traj.verdict.violations if traj.verdict is not None else ():
        inside = (t >= v.t0) & (t <= v.t1)
        if not inside.any():
            inside[int(np.argmin(np.abs(t - v.time)))] = True
        mask |= inside
    return mask


def limiting_text(outcome: Outcome) -> str:
    """Why it is slow (optimal): the share of time each axis's velocity or acceleration binds."""
    traj = outcome.traj
    if not traj.limiting:
        return ""
    share: dict[tuple[str, str], float] = {}
    for t0, t1, quantity, axis in traj.limiting:
        share[(axis, quantity)] = share.get((axis, quantity), 0.0) + (t1 - t0)
    top = sorted(share.items(), key=lambda kv: -kv[1])[:5]
    parts = [f"{axis} {q} {100 * d / traj.duration:.0f} %" for (axis, q), d in top]
    return "What limits the motion (share of time): " + ", ".join(parts)


def summary_text(outcome: Outcome) -> str:
    traj = outcome.traj
    return (
        f"**{traj.method}**, {traj.space} space, via {outcome.via}: duration "
        f"**{traj.duration:.3f} s**, planned in {outcome.seconds * 1e3:.1f} ms"
    )


def lean(outcome: Outcome) -> Outcome:
    """An outcome without its plot data (a compared method's: its plots are never shown)."""
    return replace(outcome, plots={}, series={})


@dataclass(frozen=True)
class CompareRow:
    method: str
    outcome: Outcome | None
    error: str = ""


def compare(
    arm: Arm,
    waypoints,
    settings: Settings,
    methods,
    q_start=None,
    known: Outcome | None = None,
    kind: str = "position",
    stop=None,
    progress=None,
) -> list[CompareRow] | None:
    """The same waypoints, limits and space with each of ``methods``; a failure is a row.
    ``known``: an outcome already computed with ``settings`` (its method is not planned again).

    ``stop()`` is asked before each method is planned: True (a newer request is pending)
    abandons the work and returns None, the rows being stale anyway. ``progress(k, n)`` is
    told before method k (1-based) of the n is planned."""
    rows = []
    methods = list(methods)
    for k, method in enumerate(methods, 1):
        if known is not None and method == settings.method:
            rows.append(CompareRow(method, known))
            continue
        if stop is not None and stop():
            return None
        if progress is not None:
            progress(k, len(methods))
        try:
            rows.append(
                CompareRow(
                    method,
                    lean(  # another method: its own options at their defaults
                        compute(
                            arm,
                            waypoints,
                            replace(settings, method=method, options=()),
                            q_start=q_start,
                            kind=kind,
                        )
                    ),
                )
            )
        except WebvizError as exc:
            rows.append(CompareRow(method, None, str(exc)))
    return rows


def compare_table(rows: list[CompareRow]) -> str:
    """HTML: duration, peak use of each limit, ISJ, LDLJ, SPARC and planning time per method."""
    if not rows:
        return "<p>Tick methods above to compare them on the current waypoints and limits.</p>"
    head = (
        "<tr><th></th><th>method</th><th>T (s)</th><th>vel %</th><th>acc %</th>"
        "<th>jerk %</th><th>limits</th><th>ISJ</th><th>LDLJ</th><th>SPARC</th>"
        "<th>ms</th></tr>"
    )
    body = []
    for i, row in enumerate(rows):
        swatch = f'<td style="color:{COMPARE_COLORS[i % len(COMPARE_COLORS)]}">■</td>'
        if row.outcome is None:
            body.append(
                f"<tr>{swatch}<td>{row.method}</td><td colspan=9 {RED}>{row.error}</td></tr>"
            )
            continue
        o = row.outcome
        m, q = o.metrics, quality(o.traj)
        cells = [f"{o.traj.duration:.3f}"]
        for name in ("vel", "acc", "jerk"):
            if m.impulsive[name].any():
                cells.append(f"<span {RED}>∞</span>")
            else:
                pct = float(m.percent[name].max())
                cells.append(f"<span {RED}>{pct:.0f}</span>" if pct > 100 + 1e-7 else f"{pct:.0f}")
        n = len(m.violations)
        cells.append(f"<span {RED}>{n} ✗</span>" if n else "✓")
        cells += [f"{q.isj:.3g}", f"{q.ldlj:.2f}", f"{q.sparc:.3f}", f"{o.seconds * 1e3:.1f}"]
        body.append(
            f"<tr>{swatch}<td>{row.method}</td>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"
        )
    return (
        '<table style="width:100%;font-size:0.8em;border-collapse:collapse">'
        + head
        + "".join(body)
        + "</table><p style='font-size:0.75em'>∞: impulsive (a jump in "
        "the derivative below). limits: how many limits of the plan or the robot it breaks "
        "(see Limits). LDLJ, SPARC: closer to 0 is smoother.</p>"
    )


COMPARE_COLORS = (  # one per method (9), none orange, red or yellow: the plan's own colours
    "#1f77b4",
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#7f7f7f",
    "#393b79",
    "#637939",
)
