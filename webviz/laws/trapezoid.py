"""Trapezoidal velocity (linear segment with parabolic blends, LSPB), time-synchronised.

Per segment and axis: accelerate at amax, cruise, decelerate at amax. The minimum time for a
distance D is D/v + v/a when D >= v^2/a (the cruise speed v is reached), else 2 sqrt(D/a)
(a triangle). Every axis of a segment starts and stops together: the segment takes the
slowest axis's minimum time (or its share of a given duration), and every other axis is
re-profiled to exactly that time at its own amax with a lower cruise speed
v_c = (aT - sqrt(a^2 T^2 - 4 a D)) / 2 <= vmax. Velocity and acceleration never exceed their
limits; the jerk is impulsive at each blend (metrics report it). The motion stops at every
waypoint (``via="stop"`` only); for pass-through motion use spline, the polynomials with
``via="pass"``, or optimal. A given duration shorter than the minimum raises an
InfeasibleError that names the minimum.
"""

from __future__ import annotations

import numpy as np

from ..ppoly import PiecewisePoly
from ._base import Built, Law, LawInput, breakpoints, limited_durations


def min_times(dq: np.ndarray, vel: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """Minimum rest-to-rest time per segment and axis (S, D)."""
    d = np.abs(dq)
    full = d >= vel**2 / acc
    return np.where(full, d / vel + vel / acc, 2.0 * np.sqrt(d / acc))


def build(spec: LawInput) -> Built:
    q = spec.waypoints
    vel, acc = spec.limits.vel, spec.limits.acc
    dq = q[1:] - q[:-1]
    T_axis = min_times(dq, vel, acc)
    T = limited_durations(T_axis.max(axis=1), spec.duration, "trapezoid")
    times = breakpoints(T, spec.duration)
    starts = times[:-1]

    # per segment and axis: cruise speed and blend time at the axis's own amax
    d = np.abs(dq)
    sign = np.sign(dq)
    Ts = T[:, None]
    vc = 0.5 * (acc * Ts - np.sqrt(np.maximum((acc * Ts) ** 2 - 4.0 * acc * d, 0.0)))
    # an axis that sets the segment's time runs its own fastest profile; the formula above is
    # ill-conditioned there (a square root of rounding noise at the triangle)
    own = np.where(d >= vel**2 / acc, vel, np.sqrt(acc * d))
    vc = np.where(T_axis >= Ts * (1 - 1e-12), own, np.minimum(vc, vel))
    tb = vc / acc

    # every phase change of every axis is a breakpoint of the whole law
    local = np.concatenate([np.zeros_like(tb), tb, Ts - tb], axis=1) + starts[:, None]
    x = np.unique(np.concatenate([local.ravel(), times]))
    x = x[np.concatenate([[True], np.diff(x) > 1e-12 * times[-1]])]
    x[-1] = times[-1]
    x0, mid = x[:-1], 0.5 * (x[:-1] + x[1:])
    k = np.clip(np.searchsorted(times, mid, side="right") - 1, 0, len(T) - 1)
    tau, tau_mid = (x0 - starts[k])[:, None], (mid - starts[k])[:, None]
    a, s, v, b, Tk = acc, sign[k], vc[k], tb[k], T[k][:, None]
    q0, q1 = q[k], q[k + 1]
    accel, cruise = tau_mid < b, tau_mid < Tk - b
    rest = Tk - tau
    pos = np.where(
        accel,
        q0 + s * 0.5 * a * tau**2,
        np.where(cruise, q0 + s * (0.5 * a * b**2 + v * (tau - b)), q1 - s * 0.5 * a * rest**2),
    )
    speed = np.where(accel, s * a * tau, np.where(cruise, s * v, s * a * rest))
    half_acc = np.where(accel, 0.5 * s * a, np.where(cruise, 0.0, -0.5 * s * a))
    return PiecewisePoly(x, np.stack([pos, speed, half_acc], axis=1)), times, {}


LAW = Law(
    name="trapezoid",
    build=build,
    vias=("stop",),
    boundary=(),
    respects_limits=True,
    continuity=1,
    rest=1,
    closed_form=("stop",),
    summary="trapezoidal velocity (LSPB), axes synchronised, within vel/acc limits",
    uses=("vel", "acc"),
    monotone=("stop",),
)
