"""The Compare tab's overlaid profiles, without viser: the compared methods' velocity and
acceleration of one planned axis, or of the tool's speed, on one common time grid.

Every value comes from the law itself (``Trajectory.at``), never from differencing samples:
an axis's velocity and acceleration are the law's first and second derivatives; the tool
speed |d tool/dt| and its rate d|v|/dt come from the tool's exact velocity and acceleration
(the task law's in task space; in joint space the forward kinematics pushed through the
joints' Taylor jets, ``webviz.chain.fk_jets``: v = J(q) q', a = J(q) q'' + J'(q) q').

Methods last different times: the grid runs from 0 to the longest duration, with each
method's own end on it, and a method's values are NaN after its end (uPlot draws a gap, so
its line stops there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..chain import fk_jets
from ..display import SUFFIX, axis_scales, joint_units
from ..jets import derivatives
from ..trajectory import Trajectory
from . import model

TOOL_SPEED = "tool speed"
POINTS = 600  # the most points of the common time grid
QUANTITIES = ("vel", "acc")


def choices(traj: Trajectory) -> tuple[str, ...]:
    """What the "Profile of" dropdown offers for plans like ``traj``: each planned axis
    (joint names in joint space, x/y/z in task space), then the tool speed."""
    return tuple(traj.axis_names) + (TOOL_SPEED,)


def grid(durations, points: int = POINTS) -> np.ndarray:
    """Times from 0 to the longest duration: evenly spaced, plus every duration itself (so
    each method's line ends exactly at its end); at most ``points`` in all."""
    ends = np.unique(np.asarray(durations, dtype=float))
    base = np.linspace(0.0, float(ends.max()), max(2, points - len(ends)))
    return np.unique(np.concatenate([base, ends]))


def tool_motion(traj: Trajectory, t) -> tuple[np.ndarray, np.ndarray]:
    """The tool centre point's exact velocity and acceleration (M, 3), m/s and m/s², at times
    ``t`` (clipped to the motion)."""
    if traj.space == "task":
        vel, acc = traj.at(t, orders=(1, 2))
        return vel, acc
    q, qd, qdd = traj.at(t, orders=(0, 1, 2))
    p = derivatives(fk_jets(traj.arm, np.stack([q, qd, qdd / 2.0]))["p"])
    return p[1], p[2]


def tool_speed(traj: Trajectory, t) -> tuple[np.ndarray, np.ndarray]:
    """|v| (m/s) and its rate d|v|/dt = v.a / |v| (m/s², the tangential acceleration) at
    times ``t``; where the tool is at rest the rate is taken as 0."""
    vel, acc = tool_motion(traj, t)
    speed = np.linalg.norm(vel, axis=1)
    rest = speed <= 1e-12 * max(1.0, float(speed.max(initial=0.0)))
    rate = np.einsum("ij,ij->i", vel, acc) / np.where(rest, 1.0, speed)
    return speed, np.where(rest, 0.0, rate)


def axis_profile(traj: Trajectory, axis: int, t) -> tuple[np.ndarray, np.ndarray]:
    """One planned axis's velocity and acceleration at times ``t``, display units (deg/s for
    a revolute joint, mm/s for a prismatic one, m/s in task space)."""
    k = axis_scales(traj)[axis]
    vel, acc = traj.at(t, orders=(1, 2))
    return vel[:, axis] * k, acc[:, axis] * k


def units(traj: Trajectory, choice: str) -> dict[str, str]:
    """Display units of the profile ``choice`` of plans like ``traj``, per quantity."""
    if choice == TOOL_SPEED or traj.space != "joint":
        base = "m"
    else:
        base = joint_units(traj.arm)[traj.axis_names.index(choice)]
    return {q: base + SUFFIX[q] for q in QUANTITIES}


def titles(choice: str) -> dict[str, str]:
    if choice == TOOL_SPEED:
        return {"vel": "velocity: tool speed |v|", "acc": "acceleration: d|v|/dt (tool)"}
    return {"vel": f"velocity: {choice}", "acc": f"acceleration: {choice}"}


def axis_size(arrays, most: int = 110) -> int:
    """Width (CSS px) for a y axis whose tick labels must fit, minus sign included: from the
    longest label uPlot would print for these values (about 7 px a character at its 12 px
    font, plus the ticks and the gap), at most ``most``."""
    values = np.concatenate([np.asarray(a, dtype=float).ravel() for a in arrays] or [[0.0]])
    values = values[np.isfinite(values)]
    lo, hi = (float(values.min()), float(values.max())) if len(values) else (0.0, 0.0)
    span = max(hi - lo, abs(hi), abs(lo))
    if span < 1e-300:  # nothing, or all zero: one "0"
        return 50
    step = span / 4  # uPlot puts a tick about every 50 px on charts this size
    decimals = max(0, -math.floor(math.log10(step)))
    widest = max(len(f"{v:,.{decimals}f}") for v in (lo, hi, -max(abs(lo), abs(hi))))
    return int(min(most, max(50, 22 + 7 * widest)))


@dataclass(frozen=True, eq=False)
class Profiles:
    """The overlay of one profile: per compared method with a plan (in the rows' order), its
    velocity and acceleration on the grid ``t``, NaN after its end."""

    choice: str
    t: np.ndarray
    methods: tuple[str, ...]
    colors: tuple[str, ...]  # each method's colour: its row's (model.COMPARE_COLORS)
    durations: tuple[float, ...]
    values: dict  # quantity -> tuple of arrays, one per method
    units: dict  # quantity -> unit
    titles: dict  # quantity -> chart title

    def data(self, quantity: str) -> tuple[np.ndarray, ...]:
        """uPlot data: (t, one series per method)."""
        return (self.t,) + tuple(self.values[quantity])


def profiles(rows, choice: str, points: int = POINTS) -> Profiles | None:
    """The profile ``choice`` (an axis name or ``TOOL_SPEED``; one the plans do not have
    falls back to the tool speed) of every row with a plan; None when no row has one."""
    planned = [(i, r) for i, r in enumerate(rows) if r.outcome is not None]
    if not planned:
        return None
    first = planned[0][1].outcome.traj
    if choice not in choices(first):
        choice = TOOL_SPEED
    durations = [float(r.outcome.traj.duration) for _, r in planned]
    t = grid(durations, points)
    values = {q: [] for q in QUANTITIES}
    for (_, row), end in zip(planned, durations):
        traj = row.outcome.traj
        if choice == TOOL_SPEED:
            vel, acc = tool_speed(traj, t)
        else:
            vel, acc = axis_profile(traj, traj.axis_names.index(choice), t)
        after = t > end
        for q, v in zip(QUANTITIES, (vel, acc)):
            values[q].append(np.where(after, np.nan, v))
    colors = model.COMPARE_COLORS
    return Profiles(
        choice=choice,
        t=t,
        methods=tuple(r.method for _, r in planned),
        colors=tuple(colors[i % len(colors)] for i, _ in planned),
        durations=tuple(durations),
        values={q: tuple(v) for q, v in values.items()},
        units=units(first, choice),
        titles=titles(choice),
    )
