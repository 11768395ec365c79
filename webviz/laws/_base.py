"""What every law receives and declares, and the timing helpers they share."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import InfeasibleError
from ..limits import ResolvedLimits
from ..ppoly import PiecewisePoly

BOUNDARY_KEYS = ("v0", "v1", "a0", "a1", "j0", "j1")

#: What a law builds: the law itself, the time of each waypoint (K,), and extra facts a law
#: knows about its result (e.g. ``optimal``'s active constraints), else an empty dict.
Built = tuple[PiecewisePoly, np.ndarray, dict]


@dataclass(frozen=True)
class LawInput:
    """A validated request: waypoints (K, D) with K >= 2 and no zero-length segment."""

    waypoints: np.ndarray
    duration: float | None  # None: as fast as the limits allow
    limits: ResolvedLimits
    via: str  # "stop" or "pass"
    boundary: dict[str, np.ndarray] = field(default_factory=dict)  # given v0, v1, ... (D,)
    options: dict[str, object] = field(default_factory=dict)


@dataclass(frozen=True)
class Option:
    """A law's own option: its name, default, and what values it takes (``choices`` for a
    word; ``minimum`` / ``maximum`` for a whole number)."""

    name: str
    default: object
    help: str
    choices: tuple[str, ...] = ()
    minimum: int | None = None
    maximum: int | None = None

    def validate(self, value):
        from .._checks import choice, whole

        if self.choices:
            return choice(self.name, value, self.choices)
        return whole(self.name, value, self.minimum, self.maximum)


@dataclass(frozen=True)
class Law:
    """A trajectory law and its whole contract, read by ``plan()``, the CLI, the sidecar, the
    app, the bench and the tests (nothing else lists the laws or their options).

    ``vias``: the waypoint modes offered, the first the default ("stop": at rest at every
    waypoint; "pass": through them without stopping). ``boundary``: the boundary derivatives a
    caller may set. ``continuity``: the highest derivative that is continuous everywhere (0:
    position only, 2: acceleration continuous and jerk finite). ``rest``: at either end, unless
    a boundary value is given, derivatives 1..rest are zero (and at every waypoint with
    ``via="stop"``). ``respects_limits``: never
    exceeds the limits it ``uses``, whatever the duration (else they only time it). ``options``:
    its own options, validated by ``Option.validate``; no other option is accepted.
    ``closed_form``: the vias in which the law is built in closed form (no grid, no search):
    exact to rounding, and the reversed waypoints give the same motion backwards.
    """

    name: str
    build: Callable[[LawInput], Built]
    vias: tuple[str, ...]
    boundary: tuple[str, ...]  # subset of BOUNDARY_KEYS
    respects_limits: bool
    summary: str
    continuity: int
    rest: int
    options: tuple[Option, ...] = ()
    uses: tuple[str, ...] = ("vel", "acc", "jerk")  # the planned limits that shape the law
    closed_form: tuple[str, ...] = ()
    monotone: tuple[str, ...] = ()  # vias with every axis monotone between waypoints (at rest
    # ends, no boundary derivatives given): then each axis stays between its waypoints' values

    def __post_init__(self):
        assert self.vias and set(self.vias) <= {"stop", "pass"}, self.vias
        assert set(self.boundary) <= set(BOUNDARY_KEYS), self.boundary
        assert set(self.uses) <= {"vel", "acc", "jerk"} and set(self.monotone) <= set(self.vias)
        assert set(self.closed_form) <= set(self.vias)

    def option(self, name: str) -> Option | None:
        return next((o for o in self.options if o.name == name), None)

    @property
    def guarantees(self) -> tuple[str, ...]:
        """The planned limits it never exceeds (the others, if any, are not its concern)."""
        return self.uses if self.respects_limits else ()

    @property
    def passes(self) -> bool:
        """Whether it can pass through waypoints without stopping."""
        return "pass" in self.vias

    def contract(self) -> dict:
        """The contract as plain data (the sidecar, ``python -m webviz methods``)."""
        return {
            "summary": self.summary,
            "vias": list(self.vias),
            "boundary": list(self.boundary),
            "continuity": f"C{self.continuity}",
            "at_rest": ["vel", "acc", "jerk"][: self.rest],
            "uses": list(self.uses),
            "guarantees": list(self.guarantees),
            "closed_form": list(self.closed_form),
            "options": {
                o.name: {"default": o.default, "help": o.help}
                | ({"choices": list(o.choices)} if o.choices else {})
                | ({"minimum": o.minimum, "maximum": o.maximum} if not o.choices else {})
                for o in self.options
            },
        }


def split_duration(total: float, weights: np.ndarray) -> np.ndarray:
    """Segment durations proportional to ``weights`` summing to ``total`` (exactly at the end)."""
    if len(weights) == 1:
        return np.array([total])
    durations = weights * (total / weights.sum())
    durations[-1] = total - durations[:-1].sum()
    return durations


def limited_durations(T_min: np.ndarray, duration: float | None, method: str) -> np.ndarray:
    """Segment durations for a law that keeps to its limits: the minimum times, or a given
    total split in proportion to them (never below them); too short a total raises an
    InfeasibleError that names the minimum."""
    if duration is None:
        return T_min
    total = float(T_min.sum())
    if duration < total * (1 - 1e-12):
        raise InfeasibleError(
            f"duration = {duration:g} s is too short for {method} within "
            f"the limits: the minimum is {total:.6g} s"
        )
    T = np.maximum(split_duration(duration, T_min), T_min)
    T[-1] = duration - T[:-1].sum()
    return T


def breakpoints(durations: np.ndarray, total: float | None = None) -> np.ndarray:
    x = np.empty(len(durations) + 1)
    x[0] = 0.0
    np.cumsum(durations, out=x[1:])
    if total is not None:
        x[-1] = total
    return x


def limit_factor(pp: PiecewisePoly, limits: ResolvedLimits, orders=(1, 2, 3)) -> float:
    """Smallest k such that ``pp.scaled(k)`` keeps every axis within the limits of ``orders``.

    Exact: the nu-th derivative's peaks scale as 1/k**nu.
    """
    k = 0.0
    for nu in orders:
        peak, _ = pp.peaks(nu)
        k = max(k, float(np.max((peak / limits[nu]) ** (1.0 / nu))))
    return k


def fastest_by_search(
    build: Callable[[float], PiecewisePoly], limits: ResolvedLimits, orders=(1, 2, 3)
) -> PiecewisePoly:
    """The fastest ``build(k)`` (segment durations scaled by k) within the limits, by bisection.

    For laws whose shape changes with time scaling (given non-zero boundary velocities): the
    peaks are no longer a power law in k. Assumes feasibility is monotone in k.
    """

    def ratio(k):
        pp = build(k)
        return max(float(np.max(pp.peaks(nu)[0] / limits[nu])) for nu in orders), pp

    lo, hi = 0.0, 1.0
    r, pp = ratio(hi)
    grow = 0
    while r > 1.0:
        lo, hi = hi, hi * 2.0
        grow += 1
        if grow > 60:
            raise InfeasibleError(
                "no duration keeps this motion within the limits: the given "
                "boundary velocities or accelerations exceed them"
            )
        r, pp = ratio(hi)
    best = pp
    for _ in range(60):
        mid = 0.5 * (lo + hi) if lo > 0 else hi / 2.0
        r, pp = ratio(mid)
        if r <= 1.0:
            hi, best = mid, pp
        else:
            lo = mid
        if lo > 0 and hi - lo <= 1e-13 * hi:
            break
    return best
