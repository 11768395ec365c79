"""Excesses along a planned motion, as ``Violation``s: the pieces of the verdict every robot
and every space shares (the cover itself is ``webviz.verdict``)."""

from __future__ import annotations

import math

import numpy as np

from .verdict import RTOL, Violation, law_violations

QUANTITIES = ("vel", "acc", "jerk")
UNITS = {"joint": ("rad", "rad/s", "rad/s²", "rad/s³"), "task": ("m", "m/s", "m/s²", "m/s³")}


def joint_peaks(results: dict) -> dict:
    """quantity -> (estimate (dof,), time (dof,), upper bound (dof,)) of the joints' |rate|,
    from a cover's results per quantity."""
    out = {}
    for q in QUANTITIES:
        if q in results:
            est, upper, when = results[q].peak()
            out[q] = (est, when, upper)
    return out


def rate_checks(law, duration, limits, robot=None) -> list[tuple[int, np.ndarray]]:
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


def rate_violations(pp, checks, names, units) -> list[Violation]:
    """Finite excesses of the law's rates, exact. ``units(nu)``: the unit of each axis."""
    out, fine = [], []
    for nu, lim in checks:
        out += law_violations(pp, nu, -lim, lim, names, QUANTITIES[nu - 1], units(nu), fine=fine)
    return out


def impulses(pp, robot: dict, names, units) -> list[Violation]:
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
            out.append(
                Violation(
                    q,
                    names[d],
                    d,
                    float(t),
                    float(t),
                    float(t),
                    math.inf,
                    float(lim[d]),
                    units(nu)[d],
                )
            )
    return out


def ground_violations(frames, covered, k: float = 1.0) -> list[Violation]:
    """Where the link frames ``frames`` go below z = 0 (a cover's results; times * k)."""
    return [
        Violation(
            "ground",
            frames[comp],
            comp,
            k * float(t0),
            k * float(t1),
            k * float(tp),
            float(value),
            0.0,
            "m",
        )
        for comp, t0, t1, tp, value in covered.spans()
    ]


def range_violations(covered, arm, k: float = 1.0) -> list[Violation]:
    """Where the joints leave their range (a cover's results; times * k)."""
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    units = arm.units(0)
    out = []
    for comp, t0, t1, tp, value in covered.spans():
        limit = hi[comp] if value > hi[comp] else lo[comp]
        out.append(
            Violation(
                "position",
                arm.joint_names[comp],
                comp,
                k * t0,
                k * t1,
                k * tp,
                float(value),
                float(limit),
                units[comp],
            )
        )
    return out


def joint_rate_violations(results: dict, arm, robot: dict, k: float = 1.0) -> list[Violation]:
    """The joints' rate excesses (a cover's results per quantity) for the path traversed k
    times slower: rates / k^nu, times * k."""
    out = []
    for nu, q in enumerate(QUANTITIES, start=1):
        if q not in results:
            continue
        lim = robot[q]
        units = arm.units(nu)
        for comp, t0, t1, tp, value in results[q].spans(k**nu):
            out.append(
                Violation(
                    q,
                    arm.joint_names[comp],
                    comp,
                    k * t0,
                    k * t1,
                    k * tp,
                    abs(float(value)) / k**nu,
                    float(lim[comp]),
                    units[comp],
                )
            )
    return out


def path_impulses(cover, robot: dict, arm, k: float = 1.0) -> list[Violation]:
    """Jumps of the joints' velocity (acceleration) at the law's breakpoints and against rest
    at both ends, where the robot's acceleration (jerk) limit is given (times * k)."""
    out = []
    if robot.get("acc") is None and robot.get("jerk") is None:
        return out
    order = np.argsort(cover.a, kind="stable")
    a, b = cover.a[order], cover.b[order]
    Fa, Fb = cover.F["q"][0][:, order], cover.F["q"][2][:, order]  # at the starts, the ends
    for nu, q in ((2, "acc"), (3, "jerk")):
        lim = robot.get(q)
        if lim is None:
            continue
        j = nu - 1  # the derivative that jumps
        f = math.factorial(j)
        left = np.concatenate([np.zeros((1, Fa.shape[2])), Fb[j] * f])  # before each node
        right = np.concatenate([Fa[j] * f, np.zeros((1, Fa.shape[2]))])
        times = np.concatenate([a, b[-1:]])
        scale = np.maximum(np.abs(left).max(axis=0), np.abs(right).max(axis=0))
        size = np.abs(right - left)
        hit = size > np.maximum(RTOL * lim, 1e-9 * scale)
        units = arm.units(nu)
        for i, d in zip(*np.nonzero(hit)):
            t = k * float(times[i])
            out.append(
                Violation(q, arm.joint_names[d], int(d), t, t, t, math.inf, float(lim[d]), units[d])
            )
    return out
