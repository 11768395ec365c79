"""Jerk-limited S-curve (double S, seven phases), time-optimal rest to rest, axes synchronised.

Per axis, a move of length d under limits v, a, j runs: jerk +j, constant acceleration, jerk -j
(reaching the peak velocity vp), cruise at vp, then the mirror image. With Tj the jerk phases'
duration and Ta the whole acceleration phase (Biagiotti & Melchiorri, *Trajectory Planning for
Automatic Machines and Robots*, 2008, sec. 3.4):

- the acceleration limit is reached when vp >= a^2 / j: Tj = a / j, Ta = Tj + vp / a;
  otherwise Tj = sqrt(vp / j), Ta = 2 Tj (a triangular acceleration, peak j Tj < a);
- the phase distance is vp Ta / 2 each way, so the total time is T = Ta + d / vp;
- the fastest profile takes vp = v if v Ta(v) <= d (the cruise speed is reached), else the vp
  that makes the cruise vanish, vp Ta(vp) = d: vp = (sqrt(a^4/j^2 + 4 a d) - a^2/j) / 2 when
  the acceleration limit is still reached, vp = (d^2 j / 4)^(1/3) when it is not. These are the
  short-move cases; a zero-length move is an exact no-op (the axis holds still).

Synchronisation: a segment takes its slowest axis's minimum time (or its share of a given
duration); every other axis keeps its a and j and lowers its peak velocity until it takes
exactly that time (T(vp) = Ta(vp) + d / vp decreases in vp, so the solution is unique). No
axis exceeds its vel, acc or jerk limit. The motion stops at every waypoint (``via="stop"``;
for pass-through motion under limits use ``optimal``). The minimum duration matches ruckig's
(the free, waypoint-less version) to 1e-6 relative; tests/test_scurve.py checks thousands.
"""

from __future__ import annotations

import math

import numpy as np

from ..ppoly import PiecewisePoly
from ._base import Built, Law, LawInput, breakpoints, limited_durations


def _accel_time(vp: float, a: float, j: float) -> tuple[float, float]:
    """Ta and Tj of an acceleration phase reaching vp >= 0."""
    if vp * j >= a * a:
        return a / j + vp / a, a / j
    Tj = math.sqrt(vp / j)
    return 2.0 * Tj, Tj


def fastest1(d: float, v: float, a: float, j: float) -> tuple[float, float]:
    """Minimum time and peak velocity of one rest-to-rest move of length d >= 0."""
    if d <= 0.0:
        return 0.0, 0.0
    if v * _accel_time(v, a, j)[0] <= d:
        vp = v  # the cruise speed is reached
    else:
        k = a * a / j  # vp^2 + k vp - a d = 0, the positive root without cancellation
        vp = 2.0 * a * d / (math.sqrt(k * k + 4.0 * a * d) + k)
        if vp * j < a * a:  # nor the acceleration limit
            vp = (d * d * j / 4.0) ** (1.0 / 3.0)
    return _accel_time(vp, a, j)[0] + d / vp, vp


#: ``fastest1`` over arrays: (T, vp) for moves d with limits v, a, j.
fastest = np.vectorize(fastest1, otypes=[float, float])


def peak_for_time(d: float, T: float, a: float, j: float, vp_fast: float) -> float:
    """The peak velocity that makes a move of length d take exactly T (>= its minimum).

    Both cases are solved without cancellation, so that a tiny move over a long time (1e-6 rad
    in an hour) still ends on its waypoint to rounding.
    """
    # acceleration limit reached: vp^2 - b vp + a d = 0 with b = a (T - a/j), the smaller root
    b = a * (T - a / j)
    disc = b * b - 4.0 * a * d
    if b > 0.0 and disc >= -1e-12 * b * b:  # else no profile of this kind takes T
        vp = 2.0 * a * d / (b + math.sqrt(max(disc, 0.0)))
        if vp * j >= a * a:
            return min(vp, vp_fast)
    # not reached: T = 2 sqrt(vp / j) + d / vp. With y = sqrt(vp), f(y) = y^3 - B y^2 + C = 0,
    # B = T sqrt(j) / 2, C = d sqrt(j) / 2: f(0) = C > 0 and f falls on (0, 2B/3), so the
    # smallest positive root is there; safeguarded Newton from the small-root estimate
    sj = math.sqrt(j)
    B, C = 0.5 * T * sj, 0.5 * d * sj
    lo, hi = 0.0, 2.0 * B / 3.0
    if hi * hi * (hi - B) + C >= 0.0:
        return vp_fast  # no slower profile of this kind: the fastest one
    y = min(max(math.sqrt(C / B), lo), hi)
    for _ in range(200):
        f = y * y * (y - B) + C
        if f > 0.0:
            lo = y
        else:
            hi = y
        fp = y * (3.0 * y - 2.0 * B)
        step = f / fp if fp != 0.0 else 0.0
        nxt = y - step
        if not lo < nxt < hi:
            nxt = 0.5 * (lo + hi)
        if abs(nxt - y) <= 1e-16 * y or hi - lo <= 4e-16 * hi:
            y = nxt
            break
        y = nxt
    return min(y * y, vp_fast)


def _phases(d: float, vp: float, T: float, a: float, j: float, sign: float):
    """Durations and jerks of the seven phases of one axis over a segment of duration T."""
    if d <= 0.0:
        return (0.0, 0.0, 0.0, T, 0.0, 0.0, 0.0), (0.0,) * 7  # hold still: an exact no-op
    Ta, Tj = _accel_time(vp, a, j)
    Tv = max(T - 2.0 * Ta, 0.0)
    Tc = max(Ta - 2.0 * Tj, 0.0)
    sj = sign * j
    return (Tj, Tc, Tj, Tv, Tj, Tc, Tj), (sj, 0.0, -sj, 0.0, -sj, 0.0, sj)


def build(spec: LawInput) -> Built:
    q = spec.waypoints
    v, a, j = (x.tolist() for x in (spec.limits.vel, spec.limits.acc, spec.limits.jerk))
    dq = (q[1:] - q[:-1]).tolist()
    D = q.shape[1]
    fast = [[fastest1(abs(row[i]), v[i], a[i], j[i]) for i in range(D)] for row in dq]
    T_min = np.array([max(f[0] for f in seg) for seg in fast])
    T = limited_durations(T_min, spec.duration, "scurve")
    times = breakpoints(T, spec.duration)
    starts = times[:-1].tolist()

    # every axis to its segment's time: the limiting axis keeps its own fastest profile,
    # the others keep a and j and lower their peak velocity
    phases = [[] for _ in range(D)]  # per axis, per segment: seven (start, duration, jerk)
    for k, Tk in enumerate(T.tolist()):
        for i in range(D):
            d = abs(dq[k][i])
            T_ax, vp = fast[k][i]
            if T_ax < Tk * (1 - 1e-12):
                vp = peak_for_time(d, Tk, a[i], j[i], vp)
            durations, jerks = _phases(d, vp, Tk, a[i], j[i], math.copysign(1.0, dq[k][i]))
            t, segment = starts[k], []
            for h, jk in zip(durations, jerks):
                segment.append((t, h, jk))
                t += h
            phases[i].append(segment)
    # one law for all axes: every phase change of every axis is a breakpoint
    x = np.unique(np.concatenate([[p[0] for ax in phases for seg in ax for p in seg], times]))
    x = x[np.concatenate([[True], np.diff(x) > 1e-12 * times[-1]])]
    x[-1] = times[-1]
    x_list = x.tolist()
    c = np.empty((len(x) - 1, 4, D))
    for i in range(D):
        c[:, :, i] = _axis_coefficients(phases[i], q[:, i].tolist(), x_list)
    return PiecewisePoly(x, c), times, {}


def _axis_coefficients(phases, q, x):
    """Taylor coefficients (P, 4) of one axis at each piece start x[:-1]. ``phases`` holds, per
    segment, its seven (start, duration, jerk); each segment starts at rest on its waypoint and
    each phase is integrated exactly (a cubic)."""
    states = []  # (start, p, v, a, jerk) of every phase
    for k, segment in enumerate(phases):
        p, v, acc = q[k], 0.0, 0.0
        for t, h, jk in segment:
            states.append((t, p, v, acc, jk))
            p += v * h + acc * h * h / 2 + jk * h * h * h / 6
            v += acc * h + jk * h * h / 2
            acc += jk * h
    out = []
    k, n = 0, len(states)
    for i in range(len(x) - 1):
        mid = 0.5 * (x[i] + x[i + 1])
        while k + 1 < n and states[k + 1][0] <= mid:
            k += 1
        t0, p, v, acc, jk = states[k]
        h = x[i] - t0
        out.append(
            (
                p + v * h + acc * h * h / 2 + jk * h * h * h / 6,
                v + acc * h + jk * h * h / 2,
                (acc + jk * h) / 2,
                jk / 6,
            )
        )
    return np.array(out)


LAW = Law(
    name="scurve",
    build=build,
    vias=("stop",),
    boundary=(),
    respects_limits=True,
    continuity=2,
    rest=2,
    summary="jerk-limited S-curve (7 phases), time-optimal, axes synchronised",
    monotone=("stop",),
)
