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
axis exceeds its vel, acc or jerk limit. The minimum duration matches ruckig's (the free,
waypoint-less version) to 1e-6 relative; tests/test_scurve.py checks thousands.

From any state (``v0``, ``a0``, ``v1``, ``a1`` given) and through waypoints (``via="pass"``),
a segment runs between two states (p, v, a) with ``states.py``: per axis the jerk-limited
minimum time from any start state (braked first if it is outside the limits) to any target
state the limits allow arriving in, with the durations no profile can take (blocked
intervals), and the synchronised duration: the smallest every axis can take (ruckig's
Synchronization::Time; equal to ruckig's to 1e-6 relative on thousands of random problems).
Interior waypoints are at rest (``via="stop"``) or passed (``via="pass"``) with the states
(velocity v_k, acceleration a_k) of ``optimal_jerk``'s motion along the spline through the
waypoints, scaled by s (s v_k, s^2 a_k: that motion slowed by 1/s, so the states stay ones a
jerk-limited motion within the limits passes through), s the best of 1, 0.7 and 0 (at rest).
Each segment is then the synchronised minimum-time motion between its two states, not bound
to the spline: with s = 1 every segment is at least as fast as ``optimal_jerk``'s between the
same states (that motion is one of the candidates), and s = 0 is stopping, so ``pass`` is
never slower than either. Each waypoint is reached by every axis at the same time. Where the
spline has a cusp (it turns back), the waypoints are passed at rest. A given duration slows
the fastest motion uniformly (every limit still holds); with boundary states, whose speeds
must not be scaled, it is split over the segments in proportion to their minimum times, a
segment whose share its axes cannot take moved to the nearest duration they can.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InfeasibleError, InvalidInputError
from ..ppoly import PiecewisePoly
from . import states
from ._base import Built, Law, LawInput, breakpoints, limited_durations, split_duration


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
    if not spec.boundary and (spec.via == "stop" or len(spec.waypoints) == 2):
        return _rest_to_rest(spec)  # at rest at every waypoint: the closed forms
    return _through_states(spec)


def _rest_to_rest(spec: LawInput) -> Built:
    """At rest at every waypoint: closed forms per axis (above), exact and fast."""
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


# ----------------------------------------------------------------------------- any states


class _Segment:
    """One segment between two states, every axis's step 1 (minimum time, blocked times)."""

    def __init__(self, q0, v0, a0, q1, v1, a1, lim):
        self.args = [
            (q0[i], v0[i], a0[i], q1[i], v1[i], a1[i], lim.vel[i], lim.acc[i], lim.jerk[i])
            for i in range(len(q0))
        ]
        self.axes = [states.min_time_1dof(*x) for x in self.args]
        self.fastest, _ = states.sync_duration(self.axes)

    def blocked(self, T: float) -> bool:
        return T < self.fastest or any(r.is_blocked(T) for r in self.axes)

    def feasible(self, T: float, down: bool = False) -> float:
        """The duration nearest T, at or above it (or at or below it: ``down``, never below
        the fastest), that every axis can take."""
        ends = {c for r in self.axes for iv in r.blocked for c in iv}
        if down:
            for c in sorted({T, *(c for c in ends if c < T)}, reverse=True):
                if c >= self.fastest and not self.blocked(c):
                    return c
            return self.fastest
        for c in sorted({T, self.fastest, *(c for c in ends if c > T)}):
            if c >= T and not self.blocked(c):
                return c
        return max(T, self.fastest)  # past every blocked interval

    def profiles(self, T: float):
        return [
            states.profile_for_duration(*x, T, step1=r) if r.duration != T else r.profile
            for x, r in zip(self.args, self.axes)
        ]


def _segments(q, V, A, lim) -> list[_Segment]:
    return [
        _Segment(q[k], V[k], A[k], q[k + 1], V[k + 1], A[k + 1], lim) for k in range(len(q) - 1)
    ]


def _fit(total: float, segs: list[_Segment]) -> np.ndarray:
    """Segment durations summing to ``total``: in proportion to the fastest ones; a segment
    whose share its axes cannot take (a blocked interval) is moved to the nearest duration
    below it (then, if that fails, above it) and the others share the rest; InfeasibleError if
    neither works."""
    mins = np.array([s.fastest for s in segs])
    for down in (True, False):
        T, fixed = np.maximum(split_duration(total, mins), mins), np.zeros(len(segs), bool)
        for _ in range(len(segs) + 1):
            moved = False
            for k, s in enumerate(segs):
                if not fixed[k] and s.blocked(T[k]):
                    T[k], fixed[k], moved = s.feasible(T[k], down), True, True
            free = ~fixed
            rest = total - T[fixed].sum()
            if not free.any() or rest < mins[free].sum() * (1 - 1e-12):
                break
            T[free] = np.maximum(split_duration(rest, mins[free]), mins[free])
            if not moved:
                break
        T[-1] = total - T[:-1].sum()
        if T[-1] > 0 and not any(s.blocked(Tk) for s, Tk in zip(segs, T)):
            return T
    raise InfeasibleError(
        f"duration = {total:g} s cannot be met by scurve: its boundary states rule out the "
        f"segment durations that would sum to it"
    )


def _assemble(segs: list[_Segment], T: np.ndarray, total: float | None):
    """Every segment's synchronised profiles, of durations T, as one law."""
    times = breakpoints(T, total)
    xs, cs = [], []
    for k, (s, Tk) in enumerate(zip(segs, T.tolist())):
        piece = states.piecewise_poly(s.profiles(Tk), Tk)
        x = times[k] + piece.x
        x[-1] = times[k + 1]
        xs.append(x if k == 0 else x[1:])
        cs.append(piece.c)
    return PiecewisePoly(np.concatenate(xs), np.concatenate(cs)), times


def _through_states(spec: LawInput) -> Built:
    q, lim, D = spec.waypoints, spec.limits, spec.waypoints.shape[1]
    K = len(q)
    zero = np.zeros(D)
    get = spec.boundary.get
    v0, a0, v1, a1 = (np.asarray(get(k, zero), float) for k in ("v0", "a0", "v1", "a1"))
    for i in range(D):
        states.check_target(
            v1[i], a1[i], lim.vel[i], lim.acc[i], lim.jerk[i], f"v1[{i}]", f"a1[{i}]"
        )
    V, A = np.zeros((K, D)), np.zeros((K, D))
    V[0], A[0], V[-1], A[-1] = v0, a0, v1, a1
    candidates = [(_segments(q, V, A, lim), 0.0)]  # at rest at every interior waypoint
    if spec.via == "pass" and K > 2:
        candidates = _pass(q, V, A, lim, candidates[0][0])
    errors = []
    for segs, scale in candidates:  # the fastest first; the next if it cannot be had
        try:
            pp, times = _timed(segs, spec)
        except InfeasibleError as exc:
            errors.append(exc)
            continue
        return pp, times, {"pass_scale": scale}
    raise errors[0]  # the fastest candidate's reason


def _timed(segs: list[_Segment], spec: LawInput):
    T = np.array([s.fastest for s in segs])
    if spec.duration is None:
        return _assemble(segs, T, None)
    if spec.duration < T.sum() * (1 - 1e-12):
        raise InfeasibleError(
            f"duration = {spec.duration:g} s is too short for scurve within the limits: "
            f"the minimum is {T.sum():.6g} s"
        )
    if not spec.boundary:  # the fastest motion, slowed uniformly: every limit still holds
        pp, times = _assemble(segs, T, None)
        k = spec.duration / pp.duration
        pp = pp.scaled(k)
        pp.x[-1] = spec.duration
        times = times * k
        times[-1] = spec.duration
        return pp, times
    return _assemble(segs, _fit(spec.duration, segs), spec.duration)


PASS_TRIES = (1.0, 0.7)  # the scales of the path motion's waypoint states tried


def _path_states(q, lim):
    """The waypoint states (velocity, acceleration) of ``optimal_jerk``: the jerk-limited
    time-optimal motion along the spline through the waypoints (None where it cannot be had:
    the path has a cusp). They are states a jerk-limited motion within the limits passes
    through, so every scale s <= 1 of them (velocity s v, acceleration s^2 a: the same motion
    slowed by 1/s) is one too."""
    from .optimal_jerk import build as path_motion  # (it builds on this module's closed forms)

    try:
        pp, times, _ = path_motion(LawInput(q, None, lim, "pass"))
    except (InvalidInputError, InfeasibleError):  # a cusp: the path turns back
        return None
    V, A = pp(times, 1), pp(times, 2)
    return np.clip(V, -lim.vel, lim.vel), np.clip(A, -lim.acc, lim.acc)


def _pass(q, V, A, lim, rest):
    """The pass rule's candidates, fastest first, (segments, s): interior waypoint states
    s (v_k, s a_k) from ``optimal_jerk``'s motion (``_path_states``) for s in PASS_TRIES, and
    ``rest`` (s = 0, at rest). Each segment is the synchronised minimum-time motion between its
    two states: with s = 1 each is at least as fast as that motion's between the same states
    (it is one of the motions between them), and s = 0 is stopping: never slower than either.
    """
    out = [(sum(s.fastest for s in rest), 0, rest, 0.0)]
    path = _path_states(q, lim)
    if path is not None:
        Vp, Ap = path
        for i, scale in enumerate(PASS_TRIES, start=1):
            W, B = V.copy(), A.copy()
            W[1:-1], B[1:-1] = scale * Vp[1:-1], scale**2 * Ap[1:-1]
            try:
                trial = _segments(q, W, B, lim)
            except (InvalidInputError, InfeasibleError):  # a state rounding put out of reach
                continue
            out.append((sum(s.fastest for s in trial), i, trial, scale))
    out.sort(key=lambda c: (c[0], c[1]))
    return [(segs, scale) for _, _, segs, scale in out]


LAW = Law(
    name="scurve",
    build=build,
    vias=("stop", "pass"),
    boundary=("v0", "v1", "a0", "a1"),
    respects_limits=True,
    continuity=2,
    rest=2,
    closed_form=("stop",),  # through waypoints: the pass rule searches
    summary="jerk-limited S-curve, time-optimal between states, axes synchronised",
    monotone=("stop",),
)
