"""The verdict: every limit of the robot and the plan, along the whole motion, not at samples.

What is checked (``plan`` does it for every trajectory; ``Verdict`` holds the outcome):

- the planned space's limits (``Limits``: velocity, acceleration, jerk), exactly, from the law's
  piecewise polynomials (``PiecewisePoly.spans``); an impulse there (the acceleration of
  ``linear``, the jerk of ``trapezoid``) is the law's nature, shown by ``metrics`` as
  ``impulsive`` but not a violation;
- the robot's joints: position range and speed (URDF), acceleration and jerk when given
  (``plan(..., joint_limits=Limits(...))``; then an impulse *is* a violation);
- the ground plane z = 0: the tool centre point and every link frame origin of the chain (the
  base link's own origin excepted) stay at or above it.

In joint space the joints are the law's polynomials: ranges and rates are exact. Whatever is not
a polynomial of time (the joints of a task-space motion, through the IK; the height of a link,
through the FK) is checked by ``Cover``: the motion's time is cut into intervals that never
straddle a breakpoint of the law; on each, the function's Taylor jets (``webviz.jets``) at both
ends and the middle give a cubic Taylor model around the middle and a remainder bound from the
fourth-order coefficients. An interval is cut in two until every question is settled: the
model's bound is on one side of each limit, or is within 1e-9 of it (relative); the model must
also reproduce the values and slopes at both ends within its remainder, and the interval must be
well inside the model's radius of convergence (estimated from the coefficients' growth, as
Taylor-series ODE solvers do), so that a narrow peak between two nodes cannot hide. Nothing
depends on the output samples: ``plan(..., samples=2)`` and ``samples=20001`` give the same
verdict, and the same duration.

What it does not cover: collisions of links with each other or with obstacles, the links'
bodies (only their frame origins meet the ground test), torques and dynamics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import InfeasibleError

N = 3  # degree of the Taylor model on each interval; its remainder uses order N + 1
SIGMA = 2.0  # safety factor on the remainder estimated from the order N + 1 coefficients
RTOL = 1e-9  # a limit counts as exceeded beyond this relative margin
PEAK_RTOL = 1e-4  # a check's largest peak (as a share of its limit) is located to this:
# a motion scaled onto the joints' limits is within 0.01 % of the fastest (never over)
PEAK_RTOL_EACH = 1e-2  # and every component's peak to this share of max(peak, limit)
EXCESS_RTOL = 1e-4  # a broken limit's worst excess is located to this share of the excess
ORDERS = N + 2  # jet orders a check needs beyond its derivative order: 0 .. N + 1

QUANTITY_WORDS = {
    "position": "position",
    "vel": "velocity",
    "acc": "acceleration",
    "jerk": "jerk",
    "ground": "height",
}


# ----------------------------------------------------------------------------- violations


@dataclass(frozen=True)
class Violation:
    """One excess of one limit over one contiguous stretch of the motion.

    ``quantity``: "position" (a joint outside its range), "vel", "acc", "jerk", "ground"
    (a link frame below z = 0), or "time" (a time stamp of an audited file that does not
    increase; ``unit`` then says "repeated" or "backward"). ``axis`` names the joint, the
    planned axis (x, y, z) or the link; ``index`` is its position in that list. From ``t0``
    to ``t1`` (s) the limit is exceeded; ``time`` is where the excess is largest and
    ``value`` the value there (signed for positions and heights, absolute for rates; inf for
    an impulse). ``limit`` is the bound crossed (the range end for a position, 0 for the
    ground). ``unit`` is the value's SI unit.
    """

    quantity: str
    axis: str
    index: int
    t0: float
    t1: float
    time: float
    value: float
    limit: float
    unit: str = ""

    @property
    def impulsive(self) -> bool:
        return self.value == math.inf

    @property
    def excess(self) -> float:
        """How far beyond the limit, in the value's unit (inf for an impulse)."""
        if self.quantity in ("position", "ground"):
            return abs(self.value - self.limit)
        return self.value - self.limit

    def _span(self) -> str:
        if self.t1 - self.t0 <= 1e-12 * max(abs(self.t1), 1.0):
            return f"at t = {self.time:.4g} s"
        return f"from t = {self.t0:.4g} to {self.t1:.4g} s"

    def describe(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        if self.quantity == "time":  # an audited file's stamps (webviz.check): unit says how
            how = "repeats" if self.unit == "repeated" else f"comes after {self.limit:.9g} s"
            return (
                f"the time stamp at row {self.index + 1}, t = {self.value:.9g} s, {how}: "
                "time must increase"
            )
        if self.quantity == "ground":
            return (
                f"{self.axis} goes below the ground {self._span()} (lowest z = "
                f"{self.value:.4g} m at t = {self.time:.4g} s)"
            )
        if self.quantity == "position":
            side = "above its upper" if self.value > self.limit else "below its lower"
            return (
                f"{self.axis} position {self.value:.4g}{u} is {side} limit "
                f"{self.limit:.4g}{u} {self._span()} (furthest at t = {self.time:.4g} s)"
            )
        what = QUANTITY_WORDS[self.quantity]
        if self.impulsive:
            return (
                f"{self.axis} {what} is impulsive at t = {self.time:.4g} s (its limit is "
                f"{self.limit:.4g}{u})"
            )
        pct = 100.0 * self.value / self.limit
        peak = "" if self._span().startswith("at") else f", peak at t = {self.time:.4g} s"
        return (
            f"{self.axis} {what} {self.value:.4g}{u} exceeds its limit {self.limit:.4g}{u} "
            f"({pct:.1f} %) {self._span()}{peak}"
        )


@dataclass(frozen=True, eq=False)
class Verdict:
    """What was checked along the whole motion, and what broke.

    ``violations``: every excess, in time order. ``joint_peaks``: per quantity ("vel", "acc",
    "jerk") the peak |derivative| of each joint over the whole motion (dof,) and its time;
    ``joint_limits``: the robot's limits they were held against (None where not given).
    ``checked``: what was covered, in words.
    """

    violations: tuple[Violation, ...] = ()
    joint_peaks: dict = field(default_factory=dict)
    joint_limits: dict = field(default_factory=dict)
    checked: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return not self.violations


def sort_violations(violations) -> tuple[Violation, ...]:
    order = ("time", "position", "ground", "vel", "acc", "jerk")
    return tuple(sorted(violations, key=lambda v: (v.t0, order.index(v.quantity), v.index)))


# ----------------------------------------------------------------------------- exact checks


def law_violations(
    pp, nu: int, lo, hi, names, quantity: str, unit: str, rtol: float = RTOL, fine=None
) -> list[Violation]:
    """Exact excesses of the law's nu-th derivative beyond [lo, hi] (per axis). ``unit``: one
    for every axis, or one per axis. ``fine``: a list holding ``pp.subdivided(4)`` once made
    (callers checking several orders share it)."""
    lo = np.broadcast_to(np.asarray(lo, dtype=float), (pp.dim,))
    hi = np.broadcast_to(np.asarray(hi, dtype=float), (pp.dim,))
    with np.errstate(invalid="ignore"):  # inf - inf where a side has no bound
        scale = np.fmax(
            np.where(np.isinf(hi), 0.0, np.abs(hi)), np.where(np.isinf(lo), 0.0, np.abs(lo))
        )
    tol = rtol * np.maximum(scale, 1e-300)
    lo_t, hi_t = lo - tol, hi + tol
    bl, bh = pp.bounds(nu)
    if (bl >= lo_t).all() and (bh <= hi_t).all():
        return []  # the Bernstein hulls already lie inside: certified, no root finding
    if len(pp.x) <= 257:  # hulls of quarter pieces are much tighter (a quintic's speed bump:
        fine = [] if fine is None else fine  # 5 D/T whole, 2 D/T in quarters, 1.875 true)
        if not fine:
            fine.append(pp.subdivided(4))
        bl, bh = fine[0].bounds(nu)
        if (bl >= lo_t).all() and (bh <= hi_t).all():
            return []
    out = []
    for axis, t0, t1, tp, value in pp.spans(nu, lo, hi, tol):
        if quantity == "position":
            limit = hi[axis] if value > hi[axis] else lo[axis]
            shown = value
        else:
            limit, shown = hi[axis], abs(value)
        out.append(
            Violation(
                quantity,
                names[axis],
                int(axis),
                float(t0),
                float(t1),
                float(tp),
                float(shown),
                float(limit),
                unit if isinstance(unit, str) else unit[axis],
            )
        )
    return out


# ----------------------------------------------------------------------------- the cover


@dataclass(frozen=True)
class Check:
    """One question about one function of time, per component.

    The function is ``key`` of what the cover evaluates, differentiated ``nu`` times; it must
    stay within [lo, hi] (arrays per component, +-inf for no bound). ``scale`` (per
    component) sets the tolerance: RTOL * scale. ``peak``: its largest |value| is wanted: the
    largest over the components (relative to ``scale``) to PEAK_RTOL, each component's to
    PEAK_RTOL_EACH, always with a bound that is never below the true peak. ``fatal``: a
    definite excess settles the question for the whole motion (it stops refining there).
    ``angle``: components that are angles (revolute joints): their values are made
    continuous along the motion, and their model kept accurate to pi/4.
    """

    name: str
    key: str
    nu: int
    lo: np.ndarray
    hi: np.ndarray
    scale: np.ndarray
    peak: bool = False
    fatal: bool = False
    angle: np.ndarray | None = None


class CoverError(InfeasibleError):
    """The cover could not settle a question (a singularity): ``time`` is where."""

    def __init__(self, message: str, time: float, value: float):
        super().__init__(message)
        self.time, self.value = time, value


class Cover:
    """An adaptive partition of a law's time domain, with the jets of some functions of time at
    both ends and the middle of each interval (see the module docstring).

    ``evaluate(t, piece) -> {key: jets (K + 1, n, C)}`` gives the normalised Taylor coefficients
    of each function at times t on the given pieces of the law (the left or the right limit at a
    breakpoint). K must be at least nu + N + 1 for every check.
    """

    MAX_INTERVALS = 400_000

    def __init__(self, evaluate, x: np.ndarray, *, min_intervals: int = 64):
        self.evaluate = evaluate
        x = np.asarray(x, dtype=float)
        self.T = float(x[-1] - x[0])
        self.min_r = 1e-13 * max(self.T, 1e-300)
        self.short = 1e-7 * self.T  # an interval this short cannot hide a feature of the motion
        h = np.diff(x)
        keep = np.nonzero(h > 0)[0]
        m = len(keep)
        n0 = max(1, -(-min_intervals // max(m, 1)))
        frac = np.arange(2 * n0 + 1) / (2 * n0)
        t = x[keep, None] + h[keep, None] * frac[None, :]  # (m, 2 n0 + 1)
        t[:, -1] = x[keep + 1]
        piece = np.repeat(keep[:, None], 2 * n0 + 1, axis=1)
        F = evaluate(t.ravel(), piece.ravel())
        self.keys = tuple(F)
        self.a = t[:, 0:-1:2].ravel()
        self.m = t[:, 1::2].ravel()
        self.b = t[:, 2::2].ravel()
        self.piece = np.repeat(keep, n0)
        # key -> jets (3, K + 1, intervals, C) at each interval's start, middle and end
        self.F: dict[str, np.ndarray] = {}
        for key, arr in F.items():
            arr = arr.reshape(arr.shape[0], m, 2 * n0 + 1, arr.shape[-1])
            nodes = np.empty((3, arr.shape[0], m * n0, arr.shape[-1]))
            for s, part in enumerate((arr[:, :, 0:-1:2], arr[:, :, 1::2], arr[:, :, 2::2])):
                nodes[s] = part.reshape(arr.shape[0], -1, arr.shape[-1])
            self.F[key] = nodes
        self.continuous: dict[str, np.ndarray] = {}  # key -> angle mask, once unwrapped
        self._cache: dict[str, dict] = {}  # check name -> each settled interval's model
        self.unresolved = np.zeros(len(self.a), dtype=bool)
        self.fatal = np.zeros(len(self.a), dtype=bool)

    @property
    def size(self) -> int:
        return len(self.a)

    # -- the models ---------------------------------------------------------------------

    def _rows(self, checks, idx) -> np.ndarray:
        """Every check's components side by side: Taylor coefficients (3, N + 2, n, R) of the
        function each differentiates, at the start, the middle and the end of intervals ``idx``
        (the middle's for the model, the ends' to test it, the order N + 1 ones of all three
        for its remainder)."""
        n, idx = len(idx), _run(idx)
        out = np.empty((3, ORDERS, n, sum(len(c.lo) for c in checks)))
        gathered = {}  # key -> its jets on these intervals, gathered once
        start = 0
        for c in checks:
            G = gathered.get(c.key)
            if G is None:
                G = gathered[c.key] = self.F[c.key][:, :, idx]
            cols = slice(start, start + len(c.lo))
            start += len(c.lo)
            part = G[:, c.nu : c.nu + ORDERS]
            if c.nu:  # (for nu = 0 the factors are 1)
                part = part * _shift_factors(c.nu)[:, None, None]
            # (made whole, then copied into its columns: numpy is much slower multiplying
            # into a few columns of a wider array than copying there)
            out[:, :, :, cols] = part
        return out

    def _bounds(self, checks):
        lo = np.concatenate([c.lo for c in checks])
        hi = np.concatenate([c.hi for c in checks])
        tol = RTOL * np.concatenate([c.scale for c in checks])
        sizes = [len(c.lo) for c in checks]
        peak = np.repeat(np.array([c.peak for c in checks], bool), sizes)
        fatal = np.repeat(np.array([c.fatal for c in checks], bool), sizes)
        angle = np.concatenate(
            [c.angle if c.angle is not None else np.zeros(len(c.lo), bool) for c in checks]
        )
        group = np.repeat(np.arange(len(checks)), sizes)
        return lo, hi, tol, peak, fatal, angle, group

    def _model(self, G, r, angle, tol, decide=True, bounded=None):
        """The cubic Taylor model around each middle (``G``: ``_rows``): its extremes on the
        interval, and R, a bound on its error there: the remainder estimated from the order
        N + 1 coefficients, or what the model misses at the ends if that is more (rounding in
        the jets near a singular configuration can dominate). ``ok``: the model explains the
        ends (within R and 1e-9 of the function's size, or within a quarter of the tolerance,
        or the interval is shorter than 1e-7 of the motion: then the miss is rounding, and in
        R); ``converging``: well inside its radius of convergence. ``angle``: the components that
        are angles (None: none); ``bounded``: those whose extremes are wanted (None: all). Call
        it ignoring invalid, divide and overflow (``_QUIET``): a singular point's jets are not
        finite."""
        ga, gm, gb = G
        g0, g1, g2, g3 = gm[0], gm[1], gm[2], gm[3]
        A = np.abs(G)  # |g_k| at the three nodes
        top = A[:, N + 1]  # |order N + 1|
        M = np.maximum(np.maximum(top[1], top[0]), top[2])
        # the half-widths and their powers, one per value: numpy is much faster on arrays of
        # one shape than broadcasting a column over a short last axis
        powers = np.empty((4,) + g0.shape)
        powers[0], powers[3] = r[:, None], (r ** (N + 1))[:, None]
        np.multiply(powers[0], powers[0], out=powers[1])
        np.multiply(powers[1], powers[0], out=powers[2])
        r, r2, r3, rn = powers
        R = SIGMA * M * rn
        u1, u2, u3 = g1 * r, g2 * r2, g3 * r3  # the model's terms at t = r
        v2, v3 = 2 * g2 * r, 3 * g3 * r2  # and its slope's
        ends = np.empty((4,) + g0.shape)  # what it misses at the start and the end: values,
        np.subtract(g0 - u1 + u2 - u3, ga[0], out=ends[0])  # then slopes (as value errors)
        np.subtract(g0 + u1 + u2 + u3, gb[0], out=ends[1])
        if angle is not None:  # an angle's miss is to the nearest full turn (before unwrap)
            e = ends[:2]
            ends[:2] = np.where(angle, e - _TURN * np.rint(e / _TURN), e)
        np.multiply(g1 - v2 + v3 - ga[1], r, out=ends[2])
        np.multiply(g1 + v2 + v3 - gb[1], r, out=ends[3])
        np.abs(ends, out=ends)
        miss = np.maximum(np.maximum(ends[0], ends[1]), np.maximum(ends[2], ends[3]) / (N + 1))
        # what is kept of the model, in one block: R, pmax, tmax, pmin, tmin, the three nodes
        block = np.empty((_KEPT,) + g0.shape)
        np.fmax(R, miss, out=block[0])
        if bounded is None:
            _cubic_extrema(g0, g1, g2, g3, r, out=block[1:5])
        else:  # rows with no bound and no peak wanted need no extremes: their values stand in
            cols = np.nonzero(bounded)[0]
            block[1], block[3] = g0, g0
            block[2], block[4] = 0.0, 0.0
            if len(cols):
                ext = _cubic_extrema(*(g[:, cols] for g in (g0, g1, g2, g3, r)))
                block[1:5, :, cols] = ext
        block[len(_MODEL) :] = G[:, 0]
        out = _model_views(block)
        out["block"] = block
        if not decide:
            return out
        # the function's size at each node: |g_0| + |g_1| r + |g_2| r^2 + |g_3| r^3
        S = A[:, 0] + A[:, 1] * r + A[:, 2] * r2 + A[:, 3] * r3
        R_eff, pmax, pmin = block[0], block[1], block[3]
        # (the jets themselves carry rounding, 1e-11 relative seen at extreme scales)
        consistent = (
            (miss <= R + 1e-9 * S[1] + 1e-300) | (miss <= 0.25 * tol) | (r <= self.short)
        )  # so short, what it misses is rounding (in R)
        # radius of convergence, from the growth of the coefficients at the three nodes:
        # r <= rho / 2 with rho = (size / |g_(N+1)|)^(1 / (N + 1))
        growth = 2.0 ** (N + 1) * top * rn <= S
        converging = growth[0] & growth[1] & growth[2]
        finite = np.isfinite(pmax) & np.isfinite(pmin) & np.isfinite(R_eff)
        out.update(ok=consistent & finite, converging=converging)
        return out

    # -- refinement ---------------------------------------------------------------------

    def refine(self, checks) -> None:
        """Cut intervals until every check is settled on every interval (see Check)."""
        if not checks:
            return
        lo, hi, tol, peak, fatal, angle, group = self._bounds(checks)
        scale = tol / RTOL
        bounded = np.isfinite(lo) | np.isfinite(hi) | peak
        hi_t, lo_t = hi + tol, lo - tol
        any_peak, any_angle = bool(peak.any()), bool(angle.any())
        angles, wanted = (angle if any_angle else None), (None if bounded.all() else bounded)
        fatal_cols = np.nonzero(fatal)[0]
        sizes = [len(c.lo) for c in checks]
        starts = np.cumsum([0] + sizes[:-1]) if min(sizes) else None  # each check's first column
        PL = np.zeros(len(lo))  # best lower bound of each component's peak |value|
        worst_hi = np.zeros(len(lo))  # each component's largest excess seen at a node
        worst_lo = np.zeros(len(lo))
        todo = np.nonzero(~self.fatal)[0]
        while len(todo):
            G = self._rows(checks, todo)
            rows = _run(todo)
            r = 0.5 * (self.b[rows] - self.a[rows])
            with np.errstate(**_QUIET):
                md = self._model(G, r, angles, tol, bounded=wanted)
                nodes = md["nodes"]
                top = np.fmax(np.fmax(nodes[0], nodes[1]), nodes[2])
                bottom = np.fmin(np.fmin(nodes[0], nodes[1]), nodes[2])
                if any_peak:
                    here = np.fmax.reduce(np.abs(nodes).reshape(-1, nodes.shape[-1]), axis=0)
                    PL = np.fmax(PL, here)
                    ratio = PL / scale
                    shares = np.where(peak, ratio, 0.0)  # each check's largest peak, as a share
                    if starts is None:
                        best = np.zeros(len(checks))
                        np.maximum.at(best, group, shares)
                    else:
                        best = np.maximum.reduceat(shares, starts)  # (shares >= 0)
                    best = best[group]
                R, pmax, pmin = md["R"], md["pmax"], md["pmin"]
                # the bounds and which intervals are short, one per value (numpy is much
                # faster on arrays of one shape than broadcasting over a short last axis)
                his, los, short = np.empty(R.shape), np.empty(R.shape), np.empty(R.shape, bool)
                his[...], los[...], short[...] = hi_t, lo_t, (r <= self.short)[:, None]
                # an interval shorter than 1e-7 of the motion is settled as it is: its model's
                # uncertainty is rounding (1e-9 relative and more at extreme scales), which
                # more cuts cannot reduce; only a non-finite model (a singular point) is cut on
                precise = (R <= tol) | short
                need = ~md["ok"] | ~(md["converging"] | precise)
                # a fatal check's definite excess at a node settles the whole motion
                fc = fatal_cols
                beyond = (top[:, fc] > hi_t[fc]) | (bottom[:, fc] < lo_t[fc])
                upper, lower = pmax + R, pmin - R
                need |= ~((upper <= his) | (lower > his) | precise)  # safe, out or precise
                need |= ~((lower >= los) | (upper < los) | precise)
                # where a limit breaks, its worst excess is located to EXCESS_RTOL
                worst_hi = np.fmax(worst_hi, np.fmax.reduce(top - hi, axis=0))
                worst_lo = np.fmax(worst_lo, np.fmax.reduce(lo - bottom, axis=0))
                broken_hi, broken_lo = worst_hi > tol, worst_lo > tol
                if (broken_hi | broken_lo).any():
                    coarse = ~short & ~fatal
                    need |= (
                        coarse
                        & broken_hi
                        & (upper - hi > worst_hi * (1 + EXCESS_RTOL))
                        & (R > 0.5 * EXCESS_RTOL * worst_hi)
                    )
                    need |= (
                        coarse
                        & broken_lo
                        & (lo - pmin + R > worst_lo * (1 + EXCESS_RTOL))
                        & (R > 0.5 * EXCESS_RTOL * worst_lo)
                    )
                if any_peak:
                    top = np.maximum(np.abs(pmax), np.abs(pmin)) + R
                    each = (top > PL * (1 + PEAK_RTOL_EACH)) & (
                        R > 0.5 * PEAK_RTOL_EACH * np.maximum(PL, scale)
                    )
                    share = top / scale
                    most = (share > best * (1 + PEAK_RTOL)) & (
                        R / scale > 0.5 * PEAK_RTOL * np.maximum(best, 1.0)
                    )
                    need |= (each | most) & peak & ~short
                if any_angle:
                    need |= angle & ~(R <= math.pi / 4)
            dead = beyond.any(axis=1)
            self.fatal[todo[dead]] = True
            split = need.any(axis=1) & ~dead
            self._remember(checks, rows, todo[~split], G[1], md)
            tiny_r = r <= self.min_r
            self.unresolved[todo[split & tiny_r]] = True
            split &= ~tiny_r
            idx = todo[split]
            if not len(idx):
                break
            if self.size + len(idx) > self.MAX_INTERVALS:
                i = int(idx[np.argmin(self.b[idx] - self.a[idx])])
                raise CoverError(
                    "the motion could not be verified: it needs ever finer steps "
                    f"near t = {self.m[i]:.6g} s",
                    float(self.m[i]),
                    math.nan,
                )
            todo = self._split(idx)

    def _split(self, idx: np.ndarray) -> np.ndarray:
        """Cut intervals ``idx`` in ``k`` equal parts: 2, or 4 or 8 when few are cut (a round
        costs about the same for a few points, and more parts settle a peak in fewer rounds:
        the remainder falls as the part's length to the fourth)."""
        k = 8 if len(idx) <= 8 else (4 if len(idx) <= 32 else 2)
        a, m, b, piece = self.a[idx], self.m[idx], self.b[idx], self.piece[idx]
        h = b - a
        frac = np.arange(2 * k + 1) / (2 * k)  # nodes of the parts: ends (even), middles (odd)
        t = a[:, None] + h[:, None] * frac[None, :]
        t[:, 0], t[:, k], t[:, -1] = a, m, b
        # the nodes not known yet: the parts' middles (odd j), then their inner ends (even j
        # but the parent's middle j = k)
        new = [*range(1, 2 * k, 2), *(j for j in range(2, 2 * k, 2) if j != k)]
        n = len(idx)
        F = self.evaluate(t[:, new].T.ravel(), np.tile(piece, len(new)))
        for key, mask in self.continuous.items():  # new nodes continue their parent's angles
            raw = F[key][0]
            tau = np.empty(raw.shape)  # one per value (faster than a broadcast column)
            tau[...] = (t[:, new] - m[:, None]).T.reshape(-1, 1)
            g = self.F[key][1][:, np.tile(idx, len(new))]
            pred = g[0] + tau * (g[1] + tau * (g[2] + tau * (g[3] + tau * g[4])))
            fixed = raw + 2 * math.pi * np.rint((pred - raw) / (2 * math.pi))
            F[key][0] = np.where(mask, fixed, raw)
        keep = np.ones(self.size, dtype=bool)
        keep[idx] = False
        start = self.size - n  # (idx: distinct intervals)
        # the parts in order j // 2 (the part), then interval: starts, middles, ends
        self.a = np.concatenate([self.a[keep], t[:, 0 : 2 * k : 2].T.ravel()])
        self.m = np.concatenate([self.m[keep], t[:, 1 : 2 * k : 2].T.ravel()])
        self.b = np.concatenate([self.b[keep], t[:, 2 : 2 * k + 1 : 2].T.ravel()])
        self.piece = np.concatenate([self.piece[keep], np.tile(piece, k)])
        inner = [j // 2 for j in range(2, 2 * k, 2) if j != k]  # where the new ends go
        for key in self.keys:
            J, got = self.F[key], F[key]
            K1, C = J.shape[1], J.shape[3]
            ends = np.empty((K1, k + 1, n, C))  # every end of the parts, j // 2 in order
            ends[:, 0], ends[:, k // 2], ends[:, k] = J[0][:, idx], J[1][:, idx], J[2][:, idx]
            ends[:, inner] = got[:, k * n :].reshape(K1, len(inner), n, C)
            out = np.empty((3, K1, self.size, C))
            out[:, :, :start] = J[:, :, keep]
            out[0, :, start:] = ends[:, :k].reshape(K1, k * n, C)
            out[1, :, start:] = got[:, : k * n]
            out[2, :, start:] = ends[:, 1:].reshape(K1, k * n, C)
            self.F[key] = out
        self.unresolved = np.concatenate([self.unresolved[keep], np.zeros(k * n, bool)])
        self.fatal = np.concatenate([self.fatal[keep], np.zeros(k * n, bool)])
        for entry in self._cache.values():  # the new intervals have no model yet
            block = np.zeros(entry["block"].shape[:1] + (self.size,) + entry["block"].shape[2:])
            block[:, :start] = np.compress(keep, entry["block"], axis=1)
            entry["block"] = block
            entry["valid"] = np.concatenate([entry["valid"][keep], np.zeros(k * n, bool)])
        return np.arange(start, self.size)

    def _remember(self, checks, rows, settled, gm, md) -> None:
        """Keep this round's models (intervals ``rows``; ``gm`` their Taylor coefficients at
        the middles) per check: one block (``_KEPT`` rows, then g_0 .. g_N), valid for the
        intervals ``settled`` (the others are cut next: their models go with them)."""
        start = 0
        kept, g = md["block"], gm[: N + 1]
        for c in checks:
            cols = slice(start, start + len(c.lo))
            start += len(c.lo)
            entry = self._cache.get(c.name)
            if entry is None or entry["valid"].shape[0] != self.size:
                entry = self._cache[c.name] = {
                    "valid": np.zeros(self.size, bool),
                    "block": np.zeros((_KEPT + N + 1, self.size, len(c.lo))),
                }
            entry["valid"][settled] = True
            block = entry["block"]
            block[:_KEPT, rows] = kept[:, :, cols]
            block[_KEPT:, rows] = g[:, :, cols]

    def angles_accurate(self, check: Check) -> bool:
        """Whether every interval's model of ``check`` (an angle check) is accurate to pi/4
        already, so that ``unwrap`` may run before any refinement."""
        order = check.nu + N + 1  # (its coefficients, as ``_rows`` has them)
        top = np.abs(self.F[check.key][:, order] * _shift_factors(check.nu)[N + 1])
        M = np.maximum(np.maximum(top[1], top[0]), top[2])
        r = (0.5 * (self.b - self.a))[:, None]
        with np.errstate(invalid="ignore", over="ignore"):
            return bool(np.all(SIGMA * M * r ** (N + 1) <= math.pi / 8))

    # -- angles ---------------------------------------------------------------------------

    def unwrap(self, key: str, angle: np.ndarray, lo: np.ndarray) -> None:
        """Make the angle components of ``key`` continuous along the motion, starting at their
        representative in [lo, lo + 2 pi) (a full turn is the same angle, never a jump).

        Needs every interval's model accurate to pi/4 (``Check.angle`` during ``refine``):
        each step between neighbouring nodes is then the model's increment, to the nearest
        full turn.
        """
        self._sort()
        J = self.F[key]
        n, C = J.shape[2], J.shape[3]
        half = 0.5 * (self.b - self.a)
        r, r3 = np.empty((n, C)), np.empty((n, C))  # one per value (faster than a column)
        r[...], r3[...] = half[:, None], (half**3)[:, None]
        g1, g2, g3 = J[1, 1], J[1, 2], J[1, 3]
        u1, u2, u3 = g1 * r, g2 * r * r, g3 * r3
        inc = np.empty((n, 3, C))  # each node's increment from the previous one: start (none),
        inc[:, 0] = 0.0  # middle (the model from the start), end (from the middle)
        inc[:, 1] = u1 - u2 + u3
        inc[:, 2] = u1 + u2 + u3
        inc = inc.reshape(3 * n, C)
        raw = J[:, 0].transpose(1, 0, 2).reshape(3 * n, C)  # start, middle, end, ... in time
        step = np.zeros_like(raw)
        step[1:] = np.rint((raw[:-1] + inc[1:] - raw[1:]) / (2 * math.pi))
        turns = np.cumsum(step, axis=0)
        cont = raw + 2 * math.pi * turns
        start = cont[0]
        cont += 2 * math.pi * np.round(((start - lo) % (2 * math.pi) + lo - start) / (2 * math.pi))
        cont = (cont if angle.all() else np.where(angle, cont, raw)).reshape(n, 3, C)
        J[:, 0] = cont.transpose(1, 0, 2)
        self.continuous[key] = angle

    def _sort(self) -> None:
        """The intervals in time order (as made, until a split appends parts at the end)."""
        if not np.all(self.a[1:] >= self.a[:-1]):
            self._reorder(np.argsort(self.a, kind="stable"))

    def _reorder(self, order):
        self.a, self.m, self.b, self.piece = (
            v[order] for v in (self.a, self.m, self.b, self.piece)
        )
        for key in self.keys:
            self.F[key] = self.F[key][:, :, order]
        self.unresolved, self.fatal = self.unresolved[order], self.fatal[order]
        for entry in self._cache.values():
            entry["block"], entry["valid"] = entry["block"][:, order], entry["valid"][order]

    def continuous_at(
        self, key: str, t: np.ndarray, raw: np.ndarray, spread: np.ndarray | None = None
    ) -> np.ndarray:
        """Values ``raw`` (n, C) of ``key`` at times ``t``, moved by whole turns onto the
        continuous angles of the interval that holds each time: to those of its model, or
        of its middle where ``spread`` (intervals (sorted), C), how far each component moves
        at most within an interval, is below pi / 2 (the middle's value is as good a guide
        then: within pi of the angle, it picks the same turn)."""
        mask = self.continuous.get(key)
        if mask is None or not mask.any():
            return raw
        if np.all(self.a[1:] >= self.a[:-1]):  # sorted already (after ``results``)
            i = np.clip(np.searchsorted(self.a, t, side="right") - 1, 0, len(self.a) - 1)
        else:
            order = np.argsort(self.a, kind="stable")
            a = self.a[order]
            i = order[np.clip(np.searchsorted(a, t, side="right") - 1, 0, len(a) - 1)]
            spread = None
        if spread is not None and np.all(spread[i] < math.pi / 2):
            middle = self.F[key][1][0, i]
            fixed = raw + 2 * math.pi * np.rint((middle - raw) / (2 * math.pi))
            return fixed if mask.all() else np.where(mask, fixed, raw)
        g = self.F[key][1][:5, i]
        tau = np.empty(g.shape[1:])  # one per value (faster than a broadcast column)
        tau[...] = (t - self.m[i])[:, None]
        pred = g[0] + tau * (g[1] + tau * (g[2] + tau * (g[3] + tau * g[4])))
        fixed = raw + 2 * math.pi * np.rint((pred - raw) / (2 * math.pi))
        return np.where(mask, fixed, raw)

    # -- results --------------------------------------------------------------------------

    def results(self, checks) -> list[Covered]:
        """Each check's models over the final intervals, sorted in time."""
        self._sort()
        cached = [self._cache.get(c.name) for c in checks]
        if all(
            e is not None and e["valid"].shape[0] == self.size and e["valid"].all() for e in cached
        ):  # every model is known from the refinement
            return [
                Covered(
                    self.a,
                    self.b,
                    self.m,
                    e["block"][_KEPT:],
                    _model_views(e["block"]),
                    self.unresolved,
                    self.fatal,
                    c,
                    self.T,
                )
                for c, e in zip(checks, cached)
            ]
        idx = np.arange(self.size)
        G = self._rows(checks, idx)
        r = 0.5 * (self.b - self.a)
        bounds = self._bounds(checks)
        angle = bounds[5] if bounds[5].any() else None
        with np.errstate(**_QUIET):
            md = self._model(G, r, angle, bounds[2], decide=False)
        out, start = [], 0
        for c in checks:
            cols = slice(start, start + len(c.lo))
            start += len(c.lo)
            out.append(
                Covered(
                    self.a,
                    self.b,
                    self.m,
                    G[1, : N + 1, :, cols],
                    _model_views(md["block"][:, :, cols]),
                    self.unresolved,
                    self.fatal,
                    c,
                    self.T,
                )
            )
        return out


@dataclass(frozen=True, eq=False)
class Covered:
    """One check's models over the final intervals (sorted in time)."""

    a: np.ndarray
    b: np.ndarray
    m: np.ndarray
    g: np.ndarray  # (N + 1, n, C) Taylor coefficients around m
    model: dict
    unresolved: np.ndarray
    fatal: np.ndarray
    check: Check
    T: float
    _spans: dict = field(default_factory=dict, repr=False)  # scale -> spans, once found

    def peak(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(estimate, upper bound, time) of max |value| per component."""
        md = self.model
        absmax = np.where(
            np.abs(md["pmax"]) >= np.abs(md["pmin"]), np.abs(md["pmax"]), np.abs(md["pmin"])
        )
        tau = np.where(np.abs(md["pmax"]) >= np.abs(md["pmin"]), md["tmax"], md["tmin"])
        absmax = np.where(np.isfinite(absmax), absmax, -np.inf)
        i = np.argmax(absmax, axis=0)
        cols = np.arange(absmax.shape[1])
        est = absmax[i, cols]
        upper = (absmax + md["R"]).max(axis=0)
        return est, upper, self.m[i] + tau[i, cols]

    def extreme(self, side: int) -> tuple[np.ndarray, np.ndarray]:
        """(value, time) of the max (side=+1) or min (side=-1) per component."""
        md = self.model
        v = md["pmax"] if side > 0 else md["pmin"]
        tau = md["tmax"] if side > 0 else md["tmin"]
        v = np.where(np.isfinite(v), v, -side * np.inf)
        i = np.argmax(side * v, axis=0)
        cols = np.arange(v.shape[1])
        return v[i, cols], self.m[i] + tau[i, cols]

    def spans(self, scale: float = 1.0) -> list[tuple]:
        """Where the check's function leaves [lo, hi] * scale: (component, t0, t1, t_peak,
        value). (A rate of a path traversed k times slower is the rate / k^nu: its excesses
        are those beyond the bounds times k^nu.) Found once per scale (a plan asks whether
        the joints leave their range, then for the violations)."""
        found = self._spans.get(scale)
        if found is None:
            found = self._spans[scale] = self._find_spans(scale)
        return list(found)

    def _find_spans(self, scale: float) -> list[tuple]:
        c, md = self.check, self.model
        tol = RTOL * c.scale * scale
        out = []
        for side, bound in ((1, c.hi * scale + tol), (-1, c.lo * scale - tol)):
            extreme = md["pmax"] if side > 0 else md["pmin"]
            other = md["pmin"] if side > 0 else md["pmax"]
            over = side * extreme > side * bound
            whole = side * other > side * bound  # beyond on the whole interval
            for comp in np.nonzero(over.any(axis=0))[0]:
                stretches = []
                for i in np.nonzero(over[:, comp])[0]:
                    if whole[i, comp]:
                        t0, t1 = self.a[i], self.b[i]
                    else:
                        t0, t1 = self._crossings(i, comp, bound[comp], side)
                    v = md["pmax"][i, comp] if side > 0 else md["pmin"][i, comp]
                    tp = self.m[i] + (md["tmax"] if side > 0 else md["tmin"])[i, comp]
                    stretches.append([t0, t1, tp, v])
                merged = []
                for s in stretches:
                    if merged and s[0] <= merged[-1][1] + 1e-12 * self.T:
                        last = merged[-1]
                        last[1] = max(last[1], s[1])
                        if side * s[3] > side * last[3]:
                            last[2], last[3] = s[2], s[3]
                    else:
                        merged.append(s)
                out += [(int(comp), s[0], s[1], s[2], s[3]) for s in merged]
        return out

    def _crossings(self, i: int, comp: int, bound: float, side: int) -> tuple[float, float]:
        """The stretch of interval i where the model is beyond the bound."""
        r = 0.5 * (self.b[i] - self.a[i])
        g = self.g[:, i, comp].copy()
        g[0] -= bound
        g *= side  # > 0: beyond
        roots = np.roots(g[::-1]) if np.any(g[1:] != 0) else np.array([])
        roots = np.sort(roots[np.abs(roots.imag) <= 1e-12 * max(r, 1e-300)].real)
        cuts = [-r, *[x for x in roots if -r < x < r], r]
        inside = [
            (lo_, hi_)
            for lo_, hi_ in zip(cuts[:-1], cuts[1:])
            if np.polyval(g[::-1], 0.5 * (lo_ + hi_)) > 0
        ]
        if not inside:  # the excess is within the remainder: the point of the extreme
            tau = (self.model["tmax"] if side > 0 else self.model["tmin"])[i, comp]
            return self.m[i] + tau, self.m[i] + tau
        return self.m[i] + inside[0][0], self.m[i] + inside[-1][1]


# ----------------------------------------------------------------------------- helpers


_FACTORS: dict[int, np.ndarray] = {}


def _shift_factors(nu: int) -> np.ndarray:
    """(n + nu)! / n! for n = 0 .. N + 1: Taylor coefficients of the nu-th derivative."""
    f = _FACTORS.get(nu)
    if f is None:
        f = _FACTORS[nu] = np.array(
            [math.factorial(n + nu) / math.factorial(n) for n in range(ORDERS)], dtype=float
        )
    return f


_TURN = 2 * math.pi
_QUIET = {"invalid": "ignore", "divide": "ignore", "over": "ignore"}  # a singular point's jets
# A model block's rows: these, then the values at the three nodes (start, middle, end); the
# cache of a check's models adds the Taylor coefficients g_0 .. g_N around the middle.
_MODEL = ("R", "pmax", "tmax", "pmin", "tmin")
_KEPT = len(_MODEL) + 3


def _model_views(block: np.ndarray) -> dict:
    """The model (``Covered.model``) held in the first ``_KEPT`` rows of ``block``."""
    out = dict(zip(_MODEL, block))
    out["nodes"] = block[len(_MODEL) : _KEPT]
    return out


def _run(idx: np.ndarray):
    """Increasing interval indices ``idx`` as a slice when they are one contiguous run (then
    indexing gives a view, not a copy), else as they are."""
    if len(idx) and idx[-1] - idx[0] == len(idx) - 1:
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


def _cubic_extrema(g0, g1, g2, g3, r, out=None):
    """Max and min of g0 + g1 t + g2 t^2 + g3 t^3 on [-r, r] (r: one per value), with where
    (t): (pmax, tmax, pmin, tmin), written into ``out`` (4, ...) if given. The candidates: both
    ends and the critical points inside, the first of equal values kept. Call it ignoring
    invalid, divide and overflow (``_QUIET``)."""
    A, B, C = 3.0 * g3, 2.0 * g2, g1
    T = np.empty((4,) + g0.shape)  # the candidates: -r, r, the two critical points
    disc = B * B - 4.0 * A * C
    sq = np.sqrt(np.maximum(disc, 0.0))
    q = -0.5 * (B + np.where(B >= 0, sq, -sq))
    linear = np.abs(A) <= 1e-300  # no t^3 term: the one critical point -C / B
    ok = disc >= 0
    np.negative(r, out=T[0])
    T[1] = r
    # (a quotient by 0 is never inside: its inf or NaN fails |t| < r)
    t1 = np.where(linear, -C / B, q / A)
    T[2] = np.where(ok & (np.abs(t1) < r) & ~(linear & (B == 0)), t1, T[0])
    t2 = C / q
    T[3] = np.where(ok & ~linear & (np.abs(t2) < r), t2, T[0])
    both = np.empty((2,) + T.shape)  # the values and their negatives: max, then min
    np.add(g0, T * (g1 + T * (g2 + T * g3)), out=both[0])
    if out is None:
        out = np.empty((4,) + g0.shape)
    V = both[0]
    if np.isfinite(V).all():  # the first largest and smallest, as a scan would keep
        np.negative(V, out=both[1])
        best = both.max(axis=1)
        first = np.where(
            both[:, 0] == best,
            T[0],
            np.where(both[:, 1] == best, T[1], np.where(both[:, 2] == best, T[2], T[3])),
        )
        out[0], out[1], out[3] = best[0], first[0], first[1]
        np.negative(best[1], out=out[2])
        return out
    # a scan, candidate by candidate: a NaN never wins, and a NaN first value stays
    pmax, tmax, pmin, tmin = V[0], T[0], V[0], T[0]
    for v, t in zip(V[1:], T[1:]):
        up = v > pmax
        pmax, tmax = np.where(up, v, pmax), np.where(up, t, tmax)
        down = v < pmin
        pmin, tmin = np.where(down, v, pmin), np.where(down, t, tmin)
    out[0], out[1], out[2], out[3] = pmax, tmax, pmin, tmin
    return out
