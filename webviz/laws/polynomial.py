"""Odd-order polynomial segments: cubic, quintic and septic are one solver, A x = b.

On a segment of duration T, the polynomial of odd degree n = 2m + 1 is fixed by position and
the first m derivatives at both ends (the seed's derivation). We solve it in normalised time
s = t / T, where the matrix A is a constant per degree (inverted once), then rescale:
a_i(t) = a_i(s) / T**i.

Boundary and waypoint conditions:
- the two ends are at rest (zero derivatives) unless the caller gives v0 / v1, a0 / a1
  (quintic, septic) or j0 / j1 (septic);
- ``via="stop"``: rest at every interior waypoint;
- ``via="pass"``: at interior waypoint k, with slopes d = (q_k - q_{k-1}) / T_{k-1} and
  d' = (q_{k+1} - q_k) / T_k, the velocity is 0 where the slopes change sign and their mean
  otherwise (Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines and Robots*,
  2008, eq. 4.9); the acceleration is the central difference of those velocities,
  (v_{k+1} - v_{k-1}) / (T_{k-1} + T_k); the jerk is 0. Both sides of a waypoint share these
  values, so a cubic path is C1, quintic C2 and septic C3 at every waypoint.

Timing: each segment's minimum time at rest-to-rest is exact (the peaks of the normalised
profile are constants: quintic 1.875 D/T, 5.7735 D/T^2, 60 D/T^3). With ``duration=None`` a
stop path uses them directly; a pass path is built on them and then scaled by the one factor
that brings its largest peak onto its limit. A given duration is split in proportion to the
segments' minimum times and honoured exactly, limits or not (metrics report any excess).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from ..ppoly import PiecewisePoly
from ._base import (
    Built,
    Law,
    LawInput,
    breakpoints,
    fastest_by_search,
    limit_factor,
    split_duration,
)


@cache
def _inverse(n: int) -> np.ndarray:
    """A^-1 for degree n in normalised time: rows = derivative k at s = 0, then at s = 1."""
    m = (n - 1) // 2
    A = np.zeros((n + 1, n + 1))
    for k in range(m + 1):
        A[k, k] = math.factorial(k)
        for i in range(k, n + 1):
            A[m + 1 + k, i] = math.prod(range(i - k + 1, i + 1))
    return np.linalg.inv(A)


def solve_odd(n: int, T: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Coefficients (S, n + 1, D), ascending in t, of S segments of durations T (S,).

    ``start`` and ``end`` are (S, m + 1, D): position then derivatives 1..m at each end.
    """
    m = (n - 1) // 2
    Tk = T[:, None, None] ** _POWERS[: m + 1, None]
    b = np.concatenate([start * Tk, end * Tk], axis=1)  # (S, n + 1, D), in s-derivatives
    return (_inverse(n) @ b) / (T[:, None, None] ** _POWERS[: n + 1, None])


_POWERS = np.arange(8.0)


@cache
def rest_peaks(n: int) -> np.ndarray:
    """Peaks of |d^k/ds^k| (k = 1, 2, 3) of the unit rest-to-rest polynomial of degree n."""
    zeros = np.zeros((1, (n - 1) // 2 + 1, 1))
    start, end = zeros.copy(), zeros.copy()
    end[0, 0, 0] = 1.0
    pp = PiecewisePoly(np.array([0.0, 1.0]), solve_odd(n, np.ones(1), start, end))
    return np.array([pp.peaks(k)[0][0] for k in (1, 2, 3)])


def rest_times(n: int, dq: np.ndarray, limits) -> np.ndarray:
    """Minimum rest-to-rest duration of each segment (S,) for distances dq (S, D)."""
    cv, ca, cj = rest_peaks(n)
    d = np.abs(dq)
    T = np.maximum(
        np.maximum(d * (cv / limits.vel), np.sqrt(d * (ca / limits.acc))),
        np.cbrt(d * (cj / limits.jerk)),
    )
    return T.max(axis=1)


def via_conditions(q: np.ndarray, T: np.ndarray, m: int) -> np.ndarray:
    """Derivatives 1..m (K, m, D) at every waypoint for a pass-through path (see module doc)."""
    K, D = q.shape
    out = np.zeros((K, m, D))
    slopes = np.diff(q, axis=0) / T[:, None]  # (K - 1, D)
    left, right = slopes[:-1], slopes[1:]
    v = np.where(np.sign(left) == np.sign(right), 0.5 * (left + right), 0.0)
    out[1:-1, 0] = v
    if m >= 2:
        vel = out[:, 0]
        out[1:-1, 1] = (vel[2:] - vel[:-2]) / (T[:-1] + T[1:])[:, None]
    return out


def _build(n: int, spec: LawInput) -> Built:
    q = spec.waypoints
    K, D = q.shape
    m = (n - 1) // 2
    keys = ("v", "a", "j")[:m]
    given = {k: spec.boundary[k] for k in spec.boundary}
    rest_ends = not any(np.any(v != 0) for v in given.values())
    via = "stop" if K == 2 else spec.via  # no interior waypoint: both modes are one motion

    def make(T: np.ndarray, total: float | None = None) -> PiecewisePoly:
        if via == "stop" and not given:  # rest at both ends: a_s = q0 e0 + dq * basis
            basis = _inverse(n)[:, m + 1] / T[:, None] ** _POWERS[: n + 1]  # (S, n + 1)
            c = basis[:, :, None] * (q[1:] - q[:-1])[:, None, :]
            c[:, 0] += q[:-1]
            return PiecewisePoly(breakpoints(T, total), c)
        start = np.zeros((K - 1, m + 1, D))
        end = np.zeros((K - 1, m + 1, D))
        start[:, 0], end[:, 0] = q[:-1], q[1:]
        if via == "pass":
            cond = via_conditions(q, T, m)
            start[:, 1:], end[:, 1:] = cond[:-1], cond[1:]
        for order, key in enumerate(keys, start=1):
            if key + "0" in given:
                start[0, order] = given[key + "0"]
            if key + "1" in given:
                end[-1, order] = given[key + "1"]
        return PiecewisePoly(breakpoints(T, total), solve_odd(n, T, start, end))

    if spec.duration is not None and K == 2:
        return (pp := make(np.array([spec.duration]), spec.duration)), pp.x, {}
    T_min = rest_times(n, q[1:] - q[:-1], spec.limits)
    if spec.duration is not None:
        pp = make(split_duration(spec.duration, T_min), spec.duration)
    elif via == "stop" and rest_ends:
        pp = make(T_min)
    elif rest_ends:  # pass-through: the shape scales exactly with time
        pp = make(T_min)
        pp = pp.scaled(limit_factor(pp, spec.limits))
    else:
        pp = fastest_by_search(lambda k: make(T_min * k), spec.limits)
    return pp, pp.x, {}


def _law(name: str, n: int, summary: str) -> Law:
    m = (n - 1) // 2  # derivatives 1..m are matched at every waypoint: C^m
    boundary = tuple(f"{k}{e}" for k in ("v", "a", "j")[:m] for e in "01")
    return Law(
        name=name,
        build=lambda spec: _build(n, spec),
        vias=("stop", "pass"),
        boundary=boundary,
        respects_limits=False,
        summary=summary,
        continuity=m,
        rest=m,
        closed_form=("stop", "pass"),
        monotone=("stop",),
    )


CUBIC = _law("cubic", 3, "cubic segments: continuous velocity, linear acceleration")
QUINTIC = _law("quintic", 5, "quintic segments: continuous acceleration (minimum jerk)")
SEPTIC = _law("septic", 7, "septic segments: continuous jerk")
