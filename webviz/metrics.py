"""How a trajectory uses its limits: exact peaks, percentages, violations, impulses.

Peaks come from the law itself (exact maxima of each piecewise polynomial, not the samples).
Where a derivative jumps (the velocity of ``linear`` at its waypoints, the acceleration of
``trapezoid`` at its blends, a cubic's acceleration at its ends against the rest before and
after) the next derivative is an impulse: it is reported as impulsive, at the time it occurs,
rather than as a finite peak.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trajectory import Trajectory

QUANTITIES = ("vel", "acc", "jerk")
RTOL = 1e-9  # a peak counts as over its limit beyond this relative margin


@dataclass(frozen=True)
class Violation:
    quantity: str  # "vel", "acc" or "jerk"
    axis: str
    index: int
    time: float  # s
    value: float  # |value| at that time; inf for an impulse
    limit: float

    @property
    def impulsive(self) -> bool:
        return self.value == float("inf")

    def describe(self) -> str:
        what = {"vel": "velocity", "acc": "acceleration", "jerk": "jerk"}[self.quantity]
        if self.impulsive:
            return f"{self.axis} {what} is impulsive at t = {self.time:.4g} s"
        return (f"{self.axis} {what} {self.value:.4g} exceeds its limit {self.limit:.4g} "
                f"({100 * self.value / self.limit:.1f} %) at t = {self.time:.4g} s")


@dataclass(frozen=True, eq=False)
class Metrics:
    """Per-axis peaks (exact) and their share of the limits, in the planned space.

    ``peak[q]``, ``peak_time[q]``, ``percent[q]`` are (D,) arrays for q in vel / acc / jerk
    (finite parts; impulses are in ``impulsive[q]``, a (D,) bool array, and in
    ``violations``). ``continuity`` is the highest derivative order that is continuous
    everywhere, the ends included (at rest before and after). In task space
    ``joint_vel_peak`` / ``joint_vel_percent`` give the joints' speeds against the arm's
    limits (from the samples).
    """

    duration: float
    axis_names: tuple[str, ...]
    peak: dict
    peak_time: dict
    percent: dict
    impulsive: dict
    violations: tuple[Violation, ...]
    continuity: int
    joint_vel_peak: np.ndarray | None = None
    joint_vel_percent: np.ndarray | None = None

    @property
    def exceeded(self) -> bool:
        return bool(self.violations)

    def summary(self) -> str:
        """One line: duration and peak speed per axis as % of its limit."""
        parts = ", ".join(f"{n} {p:.0f}%" for n, p in zip(self.axis_names, self.percent["vel"]))
        return f"duration {self.duration:.4g} s; peak speed {parts}"


def metrics(traj: Trajectory) -> Metrics:
    """Peaks, limit usage and violations of ``traj`` (exact, from its law)."""
    law = traj.law
    D = traj.dim
    peak, peak_time, percent, impulsive = {}, {}, {}, {}
    violations: list[Violation] = []
    continuity = 3
    for order, name in enumerate(QUANTITIES, start=1):
        limit = traj.limits[order]
        if law is not None:
            value, when = law.peaks(order)
            jumps = law.jumps(order - 1)
            if order >= 2 and len(jumps):  # a jump below 1e-9 of the lower order's limit is noise
                floor = 1e-9 * traj.limits[order - 1][jumps[:, 1].astype(int)]
                jumps = jumps[jumps[:, 2] > floor]
        else:  # read from a file: the samples are all there is
            data = (traj.vel, traj.acc, traj.jerk)[order - 1]
            i = np.abs(data).argmax(axis=0)
            value, when = np.abs(data)[i, np.arange(D)], traj.t[i]
            jumps = np.zeros((0, 3))
        peak[name], peak_time[name] = value, when
        percent[name] = 100.0 * value / limit
        imp = np.zeros(D, dtype=bool)
        if len(jumps):
            if order - 1 < continuity:
                continuity = order - 2
            imp[jumps[:, 1].astype(int)] = True
            for d in np.nonzero(imp)[0]:
                t0 = float(jumps[jumps[:, 1] == d][0, 0])
                violations.append(Violation(name, traj.axis_names[d], int(d), t0, float("inf"),
                                            float(limit[d])))
        impulsive[name] = imp
        for d in np.nonzero(value > limit * (1 + RTOL))[0]:
            violations.append(Violation(name, traj.axis_names[d], int(d), float(when[d]),
                                        float(value[d]), float(limit[d])))
    if law is not None and len(law.jumps(3)):
        continuity = min(continuity, 2)
    joint_peak = joint_pct = None
    if traj.space == "task" and traj.arm is not None:
        joint_peak = np.abs(traj.q_vel).max(axis=0)
        joint_pct = 100.0 * joint_peak / traj.arm.vel_limits
    violations.sort(key=lambda v: (v.time, v.index, QUANTITIES.index(v.quantity)))
    return Metrics(traj.duration, traj.axis_names, peak, peak_time, percent, impulsive,
                   tuple(violations), max(continuity, 0), joint_peak, joint_pct)
