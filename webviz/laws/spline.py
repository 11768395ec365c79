"""C2 cubic spline through every waypoint (scipy.interpolate.CubicSpline).

Knots by chord length (the Euclidean distance between consecutive waypoints, in the space
being interpolated) or uniformly (``knots="uniform"``). End conditions: ``bc="clamped"``
(rest at both ends, or the given v0 / v1) or ``bc="natural"`` (zero acceleration at the
ends; the velocity there is whatever the spline needs). The spline passes through every
waypoint without stopping (``via="pass"`` only).

Timing: with ``duration=None`` the knots are scaled by the single factor that brings the
largest velocity, acceleration or jerk peak onto its limit (exact: peaks scale as 1/k, 1/k^2,
1/k^3); a given duration scales the knots to it exactly.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import InvalidInputError
from ..ppoly import PiecewisePoly
from ._base import Built, Law, LawInput, Option, fastest_by_search, limit_factor

BC = Option(
    "bc",
    "clamped",
    "end conditions: rest at both ends (clamped) or zero acceleration there (natural)",
    choices=("clamped", "natural"),
)
KNOTS = Option(
    "knots", "chord", "knot spacing: by chord length or uniform", choices=("chord", "uniform")
)


def _knots(q: np.ndarray, kind: str) -> np.ndarray:
    if kind == "chord":
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    elif kind == "uniform":
        s = np.arange(len(q), dtype=float)
    else:
        raise InvalidInputError(f"knots = {kind!r} must be 'chord' or 'uniform'")
    return s / s[-1]


def build(spec: LawInput) -> Built:
    q = spec.waypoints
    bc = spec.options.get("bc", BC.default)
    if bc == "natural" and spec.boundary:
        raise InvalidInputError(
            "a natural spline sets its own end velocities; give v0 / v1 with bc='clamped'"
        )
    u = _knots(q, spec.options.get("knots", KNOTS.default))
    zero = np.zeros(q.shape[1])
    v0, v1 = spec.boundary.get("v0", zero), spec.boundary.get("v1", zero)

    def make(total: float) -> PiecewisePoly:
        x = u * total
        x[-1] = total
        if bc == "natural":
            cs = CubicSpline(x, q, bc_type="natural")
        else:
            cs = CubicSpline(x, q, bc_type=((1, v0), (1, v1)))
        return PiecewisePoly(x, np.ascontiguousarray(cs.c[::-1].transpose(1, 0, 2)))

    if spec.duration is not None:
        pp = make(spec.duration)
    elif bc == "natural" or all(np.all(v == 0) for v in spec.boundary.values()):
        pp = make(1.0)  # rest or natural ends: the same spline on scaled knots is pp scaled
        pp = pp.scaled(limit_factor(pp, spec.limits))
    else:
        pp = fastest_by_search(make, spec.limits)
    return pp, pp.x, {}


LAW = Law(
    name="spline",
    build=build,
    vias=("pass",),
    boundary=("v0", "v1"),
    respects_limits=False,
    continuity=2,
    rest=1,  # clamped: at rest; bc="natural": zero acceleration instead
    closed_form=("pass",),
    summary="C2 cubic spline through all waypoints",
    options=(BC, KNOTS),
)
