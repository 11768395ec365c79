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
        self.Fa, self.Fm, self.Fb = {}, {}, {}
        for key, arr in F.items():  # each its own array (``unwrap`` writes into them)
            arr = arr.reshape(arr.shape[0], m, 2 * n0 + 1, arr.shape[-1])
            for F_, part in ((self.Fa, arr[:, :, 0:-1:2]), (self.Fm, arr[:, :, 1::2])):
                F_[key] = np.ascontiguousarray(part.reshape(arr.shape[0], -1, arr.shape[-1]))
            self.Fb[key] = np.ascontiguousarray(
                arr[:, :, 2::2].reshape(arr.shape[0], -1, arr.shape[-1])
            )
        self.continuous: dict[str, np.ndarray] = {}  # key -> angle mask, once unwrapped
        self._cache: dict[str, dict] = {}  # check name -> each settled interval's model
        self.unresolved = np.zeros(len(self.a), dtype=bool)
        self.fatal = np.zeros(len(self.a), dtype=bool)

    @property
    def size(self) -> int:
        return len(self.a)

    # -- the models ---------------------------------------------------------------------

    def _rows(self, checks, idx):
        """Stack every check's components: Taylor coefficients at the middle (N + 2, n, R),
        values/slopes at the ends, the order N + 1 coefficients at the three nodes."""
        if len(idx) == self.size:
            idx = slice(None)  # every interval: a view, not a copy
        gm, ga, gb = [], [], []
        for c in checks:
            nu = c.nu
            f = _shift_factors(nu)[:, None, None]
            gm.append(self.Fm[c.key][nu : nu + ORDERS, idx] * f)
            ga.append(self.Fa[c.key][nu : nu + ORDERS, idx] * f)
            gb.append(self.Fb[c.key][nu : nu + ORDERS, idx] * f)
        if len(checks) == 1:
            return gm[0], ga[0], gb[0]
        return np.concatenate(gm, axis=2), np.concatenate(ga, axis=2), np.concatenate(gb, axis=2)

    def _bounds(self, checks):
        lo = np.concatenate([c.lo for c in checks])
        hi = np.concatenate([c.hi for c in checks])
        tol = RTOL * np.concatenate([c.scale for c in checks])
        peak = np.concatenate([np.full(len(c.lo), c.peak) for c in checks])
        fatal = np.concatenate([np.full(len(c.lo), c.fatal) for c in checks])
        angle = np.concatenate(
            [c.angle if c.angle is not None else np.zeros(len(c.lo), bool) for c in checks]
        )
        group = np.concatenate([np.full(len(c.lo), i) for i, c in enumerate(checks)])
        return lo, hi, tol, peak, fatal, angle, group

    def _model(self, gm, ga, gb, r, angle, tol, decide=True, bounded=None):
        """The cubic Taylor model around each middle: its extremes on the interval, and R, a
        bound on its error there: the remainder estimated from the order N + 1 coefficients,
        or what the model misses at the ends if that is more (rounding in the jets near a
        singular configuration can dominate). ``ok``: the model explains the ends (within R
        and 1e-9 of the function's size, or within a quarter of the tolerance, or the
        interval is shorter than 1e-7 of the motion: then the miss is rounding, and in R);
        ``converging``: well inside its radius of convergence."""
        g0, g1, g2, g3 = gm[0], gm[1], gm[2], gm[3]
        M = np.maximum(np.maximum(np.abs(gm[N + 1]), np.abs(ga[N + 1])), np.abs(gb[N + 1]))
        r = r[:, None]
        R = SIGMA * M * r ** (N + 1)
        r2, r3 = r * r, r * r * r
        ea = g0 - g1 * r + g2 * r2 - g3 * r3 - ga[0]
        eb = g0 + g1 * r + g2 * r2 + g3 * r3 - gb[0]
        if angle.any():
            ea = np.where(angle, _wrap(ea), ea)
            eb = np.where(angle, _wrap(eb), eb)
        da = (g1 - 2 * g2 * r + 3 * g3 * r2 - ga[1]) * r  # slope misses, as value errors
        db = (g1 + 2 * g2 * r + 3 * g3 * r2 - gb[1]) * r
        miss = np.maximum(
            np.maximum(np.abs(ea), np.abs(eb)), np.maximum(np.abs(da), np.abs(db)) / (N + 1)
        )
        with np.errstate(invalid="ignore"):
            R_eff = np.fmax(R, miss)
        if bounded is None or bounded.all():
            pmax, tmax, pmin, tmin = _cubic_extrema(g0, g1, g2, g3, r)
        else:  # rows with no bound and no peak wanted need no extremes: their values stand in
            cols = np.nonzero(bounded)[0]
            pmax, pmin = g0.copy(), g0.copy()
            tmax, tmin = np.zeros_like(g0), np.zeros_like(g0)
            if len(cols):
                ext = _cubic_extrema(g0[:, cols], g1[:, cols], g2[:, cols], g3[:, cols], r)
                pmax[:, cols], tmax[:, cols], pmin[:, cols], tmin[:, cols] = ext
        out = dict(
            R=R_eff, pmax=pmax, tmax=tmax, pmin=pmin, tmin=tmin, nodes=np.stack([ga[0], g0, gb[0]])
        )
        if not decide:
            return out
        size = np.abs(g0) + np.abs(g1) * r + np.abs(g2) * r2 + np.abs(g3) * r3
        with np.errstate(invalid="ignore"):
            # (the jets themselves carry rounding, 1e-11 relative seen at extreme scales)
            consistent = (
                (miss <= R + 1e-9 * size + 1e-300) | (miss <= 0.25 * tol) | (r <= self.short)
            )  # so short, what it misses is rounding (in R)
            # radius of convergence, from the growth of the coefficients at the three nodes:
            # r <= rho / 2 with rho = (size / |g_(N+1)|)^(1 / (N + 1))
            converging = np.ones(g0.shape, dtype=bool)
            for g in (gm, ga, gb):
                s_ = np.abs(g[0]) + np.abs(g[1]) * r + np.abs(g[2]) * r2 + np.abs(g[3]) * r3
                converging &= 2.0 ** (N + 1) * np.abs(g[N + 1]) * r ** (N + 1) <= s_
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
        PL = np.zeros(len(lo))  # best lower bound of each component's peak |value|
        worst_hi = np.zeros(len(lo))  # each component's largest excess seen at a node
        worst_lo = np.zeros(len(lo))
        todo = np.nonzero(~self.fatal)[0]
        while len(todo):
            gm, ga, gb = self._rows(checks, todo)
            r = 0.5 * (self.b[todo] - self.a[todo])
            md = self._model(gm, ga, gb, r, angle, tol, bounded=bounded)
            nodes = md["nodes"]
            if peak.any():
                here = np.fmax.reduce(np.abs(nodes).reshape(-1, nodes.shape[-1]), axis=0)
                PL = np.fmax(PL, here)
                ratio = PL / scale
                best = np.zeros(len(checks))  # each check's largest peak, as a share
                np.maximum.at(best, group, np.where(peak, ratio, 0.0))
                best = best[group]
            R, pmax, pmin = md["R"], md["pmax"], md["pmin"]
            with np.errstate(invalid="ignore"):
                # an interval shorter than 1e-7 of the motion is settled as it is: its model's
                # uncertainty is rounding (1e-9 relative and more at extreme scales), which
                # more cuts cannot reduce; only a non-finite model (a singular point) is cut on
                precise = (R <= tol) | (r <= self.short)[:, None]
                need = ~md["ok"] | ~(md["converging"] | precise)
                above_true = np.fmax(np.fmax(nodes[0], nodes[1]), nodes[2]) > hi + tol
                below_true = np.fmin(np.fmin(nodes[0], nodes[1]), nodes[2]) < lo - tol
                safe_hi = pmax + R <= hi + tol
                out_hi = pmin - R > hi + tol
                safe_lo = pmin - R >= lo - tol
                out_lo = pmax + R < lo - tol
                need |= ~(safe_hi | out_hi | precise)
                need |= ~(safe_lo | out_lo | precise)
                # where a limit breaks, its worst excess is located to EXCESS_RTOL
                top = np.fmax(np.fmax(nodes[0], nodes[1]), nodes[2])
                bottom = np.fmin(np.fmin(nodes[0], nodes[1]), nodes[2])
                worst_hi = np.fmax(worst_hi, np.fmax.reduce(top - hi, axis=0))
                worst_lo = np.fmax(worst_lo, np.fmax.reduce(lo - bottom, axis=0))
                coarse = ~(r <= self.short)[:, None] & ~fatal
                need |= (
                    coarse
                    & (worst_hi > tol)
                    & (pmax + R - hi > worst_hi * (1 + EXCESS_RTOL))
                    & (R > 0.5 * EXCESS_RTOL * worst_hi)
                )
                need |= (
                    coarse
                    & (worst_lo > tol)
                    & (lo - pmin + R > worst_lo * (1 + EXCESS_RTOL))
                    & (R > 0.5 * EXCESS_RTOL * worst_lo)
                )
                if peak.any():
                    top = np.maximum(np.abs(pmax), np.abs(pmin)) + R
                    each = (top > PL * (1 + PEAK_RTOL_EACH)) & (
                        R > 0.5 * PEAK_RTOL_EACH * np.maximum(PL, scale)
                    )
                    share = top / scale
                    most = (share > best * (1 + PEAK_RTOL)) & (
                        R / scale > 0.5 * PEAK_RTOL * np.maximum(best, 1.0)
                    )
                    need |= (each | most) & peak & ~(r <= self.short)[:, None]
                if angle.any():
                    need |= angle & ~(R <= math.pi / 4)
            dead = ((above_true | below_true) & fatal).any(axis=1)
            self.fatal[todo[dead]] = True
            split = need.any(axis=1) & ~dead
            self._remember(checks, todo[~split], gm, md, ~split)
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
        new = [j for j in range(1, 2 * k) if j != k]  # nodes not known yet
        n = len(idx)
        F = self.evaluate(t[:, new].T.ravel(), np.tile(piece, len(new)))
        for key, mask in self.continuous.items():  # new nodes continue their parent's angles
            raw = F[key][0]
            tau = (t[:, new] - m[:, None]).T.reshape(-1, 1)
            g = self.Fm[key][:, np.tile(idx, len(new))]
            pred = g[0] + tau * (g[1] + tau * (g[2] + tau * (g[3] + tau * g[4])))
            fixed = raw + 2 * math.pi * np.round((pred - raw) / (2 * math.pi))
            F[key][0] = np.where(mask, fixed, raw)
        keep = np.ones(self.size, dtype=bool)
        keep[idx] = False
        start = int(keep.sum())
        ends = list(range(0, 2 * k + 1, 2))
        self.a = np.concatenate([self.a[keep], *(t[:, j] for j in ends[:-1])])
        self.m = np.concatenate([self.m[keep], *(t[:, j] for j in range(1, 2 * k, 2))])
        self.b = np.concatenate([self.b[keep], *(t[:, j] for j in ends[1:])])
        self.piece = np.concatenate([self.piece[keep], *([piece] * k)])
        slot = {j: i for i, j in enumerate(new)}
        for key in self.keys:
            Fa, Fm, Fb, got = self.Fa[key], self.Fm[key], self.Fb[key], F[key]

            def node(j, Fa=Fa, Fm=Fm, Fb=Fb, got=got):
                if j == 0:
                    return Fa[:, idx]
                if j == k:
                    return Fm[:, idx]
                if j == 2 * k:
                    return Fb[:, idx]
                return got[:, slot[j] * n : (slot[j] + 1) * n]

            self.Fa[key] = np.concatenate([Fa[:, keep], *(node(j) for j in ends[:-1])], axis=1)
            self.Fm[key] = np.concatenate(
                [Fm[:, keep], *(node(j) for j in range(1, 2 * k, 2))], axis=1
            )
            self.Fb[key] = np.concatenate([Fb[:, keep], *(node(j) for j in ends[1:])], axis=1)
        self.unresolved = np.concatenate([self.unresolved[keep], np.zeros(k * n, bool)])
        self.fatal = np.concatenate([self.fatal[keep], np.zeros(k * n, bool)])
        for entry in self._cache.values():  # the new intervals have no model yet
            for name, arr in entry.items():
                axis = 1 if name in ("nodes", "g") else 0
                pad = np.zeros(arr.shape[:axis] + (k * n,) + arr.shape[axis + 1 :], arr.dtype)
                entry[name] = np.concatenate([np.compress(keep, arr, axis=axis), pad], axis=axis)
        return np.arange(start, self.size)

    def _remember(self, checks, idx, gm, md, sel) -> None:
        """Keep the models of the settled intervals ``idx`` (rows ``sel`` of this round)."""
        start = 0
        for c in checks:
            cols = slice(start, start + len(c.lo))
            start += len(c.lo)
            entry = self._cache.get(c.name)
            if entry is None or entry["valid"].shape[0] != self.size:
                C = len(c.lo)
                entry = self._cache[c.name] = {
                    "valid": np.zeros(self.size, bool),
                    **{f: np.zeros((self.size, C)) for f in ("R", "pmax", "tmax", "pmin", "tmin")},
                    "nodes": np.zeros((3, self.size, C)),
                    "g": np.zeros((N + 1, self.size, C)),
                }
            entry["valid"][idx] = True
            for f in ("R", "pmax", "tmax", "pmin", "tmin"):
                entry[f][idx] = md[f][sel, cols]
            entry["nodes"][:, idx] = md["nodes"][:, sel, cols]
            entry["g"][:, idx] = gm[: N + 1][:, sel, cols]

    def angles_accurate(self, check: Check) -> bool:
        """Whether every interval's model of ``check`` (an angle check) is accurate to pi/4
        already, so that ``unwrap`` may run before any refinement."""
        gm, ga, gb = self._rows([check], np.arange(self.size))
        M = np.maximum(np.maximum(np.abs(gm[N + 1]), np.abs(ga[N + 1])), np.abs(gb[N + 1]))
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
        Fa, Fm, Fb = self.Fa[key], self.Fm[key], self.Fb[key]
        r = (0.5 * (self.b - self.a))[:, None]
        g1, g2, g3 = Fm[1], Fm[2], Fm[3]
        inc_am = g1 * r - g2 * r * r + g3 * r**3
        inc_mb = g1 * r + g2 * r * r + g3 * r**3
        n, C = Fm.shape[1], Fm.shape[2]
        raw = np.stack([Fa[0], Fm[0], Fb[0]], axis=1).reshape(3 * n, C)
        inc = np.stack([np.zeros((n, C)), inc_am, inc_mb], axis=1).reshape(3 * n, C)
        step = np.zeros_like(raw)
        step[1:] = np.round((raw[:-1] + inc[1:] - raw[1:]) / (2 * math.pi))
        turns = np.cumsum(step, axis=0)
        cont = raw + 2 * math.pi * turns
        start = cont[0]
        cont += 2 * math.pi * np.round(((start - lo) % (2 * math.pi) + lo - start) / (2 * math.pi))
        cont = np.where(angle, cont, raw).reshape(n, 3, C)
        Fa[0], Fm[0], Fb[0] = cont[:, 0], cont[:, 1], cont[:, 2]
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
            self.Fa[key], self.Fm[key], self.Fb[key] = (
                F[key][:, order] for F in (self.Fa, self.Fm, self.Fb)
            )
        self.unresolved, self.fatal = self.unresolved[order], self.fatal[order]
        for entry in self._cache.values():
            for name, arr in entry.items():
                entry[name] = arr[:, order] if name in ("nodes", "g") else arr[order]

    def continuous_at(self, key: str, t: np.ndarray, raw: np.ndarray) -> np.ndarray:
        """Values ``raw`` (n, C) of ``key`` at times ``t``, moved by whole turns onto the
        continuous angles of the interval that holds each time."""
        mask = self.continuous.get(key)
        if mask is None or not mask.any():
            return raw
        if np.all(self.a[1:] >= self.a[:-1]):  # sorted already (after ``results``)
            i = np.clip(np.searchsorted(self.a, t, side="right") - 1, 0, len(self.a) - 1)
        else:
            order = np.argsort(self.a, kind="stable")
            a = self.a[order]
            i = order[np.clip(np.searchsorted(a, t, side="right") - 1, 0, len(a) - 1)]
        tau = (t - self.m[i])[:, None]
        g = self.Fm[key][:5, i]
        pred = g[0] + tau * (g[1] + tau * (g[2] + tau * (g[3] + tau * g[4])))
        fixed = raw + 2 * math.pi * np.round((pred - raw) / (2 * math.pi))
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
                    e["g"],
                    {f: e[f] for f in ("R", "pmax", "tmax", "pmin", "tmin", "nodes")},
                    self.unresolved,
                    self.fatal,
                    c,
                    self.T,
                )
                for c, e in zip(checks, cached)
            ]
        idx = np.arange(self.size)
        gm, ga, gb = self._rows(checks, idx)
        r = 0.5 * (self.b - self.a)
        bounds = self._bounds(checks)
        md = self._model(gm, ga, gb, r, bounds[5], bounds[2], decide=False)
        out, start = [], 0
        for c in checks:
            cols = slice(start, start + len(c.lo))
            start += len(c.lo)
            out.append(
                Covered(
                    self.a,
                    self.b,
                    self.m,
                    gm[: N + 1, :, cols],
                    {k: v[..., cols] for k, v in md.items()},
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
        are those beyond the bounds times k^nu.)"""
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


def _wrap(x):
    return (x + math.pi) % (2 * math.pi) - math.pi


def _cubic_extrema(g0, g1, g2, g3, r):
    """Max and min of g0 + g1 t + g2 t^2 + g3 t^3 on [-r, r], with where (t)."""
    r = np.broadcast_to(r, g0.shape)
    A, B, C = 3.0 * g3, 2.0 * g2, g1
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        disc = B * B - 4.0 * A * C
        sq = np.sqrt(np.maximum(disc, 0.0))
        q = -0.5 * (B + np.where(B >= 0, sq, -sq))
        linear = np.abs(A) <= 1e-300
        t1 = np.where(linear, -C / np.where(B == 0, 1.0, B), q / np.where(linear, 1.0, A))
        t2 = np.where(linear | (q == 0), -r, C / np.where(q == 0, 1.0, q))
        ok = disc >= 0
        t1 = np.where(ok & (np.abs(t1) < r) & ~(linear & (B == 0)), t1, -r)
        t2 = np.where(ok & (np.abs(t2) < r), t2, -r)
        pmax = tmax = pmin = tmin = None
        for t in (-r, r, t1, t2):
            v = g0 + t * (g1 + t * (g2 + t * g3))
            if pmax is None:
                pmax, tmax, pmin, tmin = v, t, v, t
                continue
            up = v > pmax
            pmax, tmax = np.where(up, v, pmax), np.where(up, t, tmax)
            down = v < pmin
            pmin, tmin = np.where(down, v, pmin), np.where(down, t, tmin)
    return pmax, tmax, pmin, tmin
