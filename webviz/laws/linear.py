"""Linear interpolation: constant velocity on each segment.

The velocity jumps at every waypoint and at both ends, so the acceleration is impulsive there
(a Dirac impulse; between waypoints it is exactly 0, and so is the jerk). The samples show
a = 0; ``metrics`` reports the impulses. Only the velocity limit can be honoured:
with ``duration=None`` each segment takes max_axis |dq| / vmax. It passes through its
waypoints at constant speed and never rests there (``via="pass"`` only: a rest would need
the velocity to drop to zero in no time, which is the same impulse).
"""

from __future__ import annotations

import numpy as np

from ..ppoly import PiecewisePoly
from ._base import Built, Law, LawInput, breakpoints, split_duration


def build(spec: LawInput) -> Built:
    q = spec.waypoints
    dq = np.diff(q, axis=0)
    T_min = (np.abs(dq) / spec.limits.vel).max(axis=1)
    if spec.duration is None:
        T, total = T_min, None
    else:
        T, total = split_duration(spec.duration, T_min), spec.duration
    c = np.stack([q[:-1], dq / T[:, None]], axis=1)  # (S, 2, D)
    x = breakpoints(T, total)
    return PiecewisePoly(x, c), x, {}


LAW = Law(
    name="linear",
    build=build,
    vias=("pass",),
    boundary=(),
    respects_limits=False,
    continuity=0,
    rest=0,
    closed_form=("pass",),
    summary="constant velocity per segment; impulsive acceleration",
    uses=("vel",),
    monotone=("pass",),
)
