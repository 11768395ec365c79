"""Time-optimal time scaling along the spline path under velocity, acceleration AND jerk limits.

The path is ``optimal``'s (and the ``spline`` method's): the clamped C2 cubic spline q(s)
through the waypoints, chord-length (or uniform) knots. The motion along it, s(t), is the
fastest from rest to rest (joint velocity and acceleration zero at both ends) through every
waypoint without stopping, under per-axis limits

    |q' s_dot| <= v,   |q' s_ddot + q'' s_dot^2| <= a,
    |q''' s_dot^3 + 3 q'' s_dot s_ddot + q' s_dddot| <= j.

Model. On a grid s_0 .. s_N (every knot among them), x = s_dot^2 and u = s_ddot are functions
of s with x' = 2 u; u is quadratic on each interval (its end values u_i, u_{i+1} and a bulge
c_i), so x is cubic and continuous with its slope, and s_dddot = s_dot u' is finite. Then the
acceleration is a polynomial in s, linear in (x_i, u_i, u_{i+1}, c_i), and the jerk is
sqrt(x) P(s) with P a polynomial linear in them. The velocity, acceleration and P are
constrained at 9 points of every interval, lazily: an LP starts with the rows at 5 of them
(after the first LP only those the last solution uses to at least half the limit, and x >= 0
at all 9), and every row a solution breaks joins it, in batches, until none is broken. The
path leaves and reaches rest with u constant on the end intervals (there q' -> 0, the path
starts as s^2, and the joints' acceleration is zero whatever s_ddot is).

Algorithm: sequential linear programming (HiGHS's dual simplex), as in Lee et al., "On the
performance of jerk-constrained time-optimal trajectory planning for industrial manipulators"
(2024). The first LP is the velocity/acceleration problem (TOPP, its solution the largest x);
the second bounds |P| <= j / sqrt(x_bar) with that x_bar (conservative); then Newton steps
linearise sqrt(x) P around the last solution, until the time stops changing (the objective
is the linearised time, sum of ds / x^(1/2) weights). This runs first on a coarse grid
(``grid / 4`` intervals, graded towards the ends), then on ``grid`` intervals placed evenly in
the time of that first solution (plus the knots and a few geometric points at either end,
where s ~ t^(3/2)), started from it: 2-4 Newton steps.

Solver: one HiGHS model per grid (``_Model``, through HiGHS's own Python bindings, the PyPI
package highspy) is kept from one LP to the next, the repair
step's included: rows only join it, and each LP starts from the last optimal basis (a Newton
step changes only the jerk rows' coefficients, the bounds and the cost), so it takes tens of
simplex iterations instead of hundreds. Devex pricing, no scaling and no presolve
(``HIGHS_OPTIONS``; measured: each makes these small warm-started LPs faster, with the same
results).

Exact composition and the guarantee: each interval is split at its middle; on each half s(t)
is the quintic with the model's s, s_dot, s_ddot at both ends over the model's exact duration
(the integral of ds / sqrt(x), Gauss-Legendre; closed form on the end intervals), so s(t) is
C2 and q(s(t)) is a polynomial of degree 15 per piece. Its exact velocity, acceleration and
jerk peaks (``PiecewisePoly.peak_ratio``) give the one uniform slow-down k that brings all
three within the limits (peaks scale as 1/k, 1/k^2, 1/k^3); ``info["slowdown"]`` reports it.
Before that, one repair step: where a piece's Bernstein bound exceeds a limit (the model
between its samples, or the composition, went over), that interval's limits are lowered by
the excess and one more Newton step is taken. Measured on 200 random paths: slow-down median
1.000001, largest 1.0009.

Two waypoints are a straight line: ``_straight`` solves that case exactly (the 1-DOF problem in
the path fraction). Accuracy of this grid solver (measured, see tests/test_optimal_jerk.py): on
straight paths within 0.11-0.22 % of ruckig's 1-DOF minimum time at the default grid, 0.06 % at
grid=300; a 4x finer grid changes
the duration by 0.1-0.3 %. Cost: 2-4 LPs per stage, each re-solved (from its basis) where a
lazy row is broken; for 5 waypoints on 5 axes, median ~35 ms at the default grid, ~20 ms at
grid=20, ~60 ms at grid=160 (2 loaded cores).

``info["active"]``: (t0, t1, quantity, axis) over the motion, quantity "vel", "acc" or
"jerk": the constraint most used on each piece, kept where it is used to >= 99 %.
Options: ``grid`` (intervals, default 80, from 10 to 500), ``knots``. Only ``via="pass"``.
"""

from __future__ import annotations

import numpy as np

# HiGHS's own Python bindings (PyPI highspy, pinned to the tested minor in pyproject.toml):
# a model kept from one LP to the next, warm-started from the last basis (scipy's linprog and
# milp start every LP cold: 4x slower here). _Highs is the class without highspy.Highs's
# callback layer and start-up banner.
from highspy import _core as _highs

from ..errors import InfeasibleError, InvalidInputError
from ..limits import ResolvedLimits
from ..ppoly import PiecewisePoly
from ._base import Built, Law, LawInput, Option
from .optimal import _grid, _intervals, _path
from .scurve import _phases, fastest1
from .spline import KNOTS

DEFAULT_GRID = 80
MIN_GRID = 10
MAX_GRID = 500  # finer grids degenerate near the ends on some paths (tested up to here)
ACTIVE = 0.99
GRID = Option(
    "grid", DEFAULT_GRID, "grid intervals along the path", minimum=MIN_GRID, maximum=MAX_GRID
)
STALL = 4.0  # a half interval whose time is this many times x-linear's has stalled
DEGENERATE = 1.05  # a fine stage this much slower than the coarse one has degenerated
COARSE = 4  # the first solve runs on a grid this many times coarser
END_POINTS = 6  # graded points near either end of the coarse grid (s ~ k^3)
END_GEO = 4  # geometric points (ratio 4) inside the fine grid's end intervals
TOL_COARSE, TOL_FINE = 1e-3, 1e-4
MAX_ITERS = 8
REPAIR = True
HIGHS_OPTIONS = {
    "simplex_dual_edge_weight_strategy": 1,
    "simplex_scale_strategy": 0,
    "presolve": "off",
}
SAMPLES = np.linspace(0.0, 1.0, 9)  # the constrained points of every interval
BASE = np.isin(np.arange(9), [0, 2, 4, 6, 8])  # candidates of every LP (others: if broken)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
ROWWISE, MINIMIZE = int(_highs.MatrixFormat.kRowwise), int(_highs.ObjSense.kMinimize)
OPTIMAL = _highs.HighsModelStatus.kOptimal


def _graded(knots: np.ndarray, n: int) -> np.ndarray:
    """``_grid`` with points s ~ k^3 near either end (the motion starts as s ~ t^(3/2))."""
    m = END_POINTS
    s = _grid(knots, n)
    L = knots[-1]
    R = min(m * (L / n) / 3.0, 0.25 * L)
    g = R * (np.arange(1, m) / m) ** 3
    inner = s[(s > R) & (s < L - R)]
    out = np.unique(np.concatenate([[0.0], g, [R], inner, [L - R], L - g[::-1], [L]]))
    out = out[np.concatenate([[True], np.diff(out) > 1e-12 * L])]
    out[-1] = L
    return out


def _model(s, spline):
    """At the samples of every interval: x, the acceleration and P = jerk / s_dot per axis as
    linear maps of (x_i, u_i, u_{i+1}, c_i): X (N, K, 4), acc and jerk (N, K, D, 4); and q'
    there (N, K, D)."""
    knots = spline.x
    ds = np.diff(s)
    piece = np.clip(
        np.searchsorted(knots, 0.5 * (s[:-1] + s[1:]), side="right") - 1, 0, len(knots) - 2
    )
    c = spline.c[:, piece, :]  # (4, N, D), descending powers of (s - knot)
    off = (s[:-1] - knots[piece])[:, None]
    q3 = 6 * c[0]
    q2 = 6 * c[0] * off + 2 * c[1]
    q1 = 3 * c[0] * off**2 + 2 * c[1] * off + c[2]
    r = np.broadcast_to(SAMPLES[None, :], (len(ds), len(SAMPLES)))
    h = ds[:, None]
    zero, one = np.zeros_like(r), np.ones_like(r)
    X = np.stack([one, h * (2 * r - r * r), h * r * r, h * (r * r - 2 * r**3 / 3)], -1)
    U = np.stack([zero, 1 - r, r, r * (1 - r)], -1)
    Up = np.stack([zero, -one, one, 1 - 2 * r], -1) / h[:, :, None]
    sg = (r * h)[:, :, None]
    Q1 = q1[:, None, :] + q2[:, None, :] * sg + 0.5 * q3[:, None, :] * sg**2  # (N, K, D)
    Q2 = q2[:, None, :] + q3[:, None, :] * sg
    Q3 = q3[:, None, :]
    e = (Ellipsis, None)
    acc = Q1[e] * U[:, :, None, :] + Q2[e] * X[:, :, None, :]
    jerk = Q3[e] * X[:, :, None, :] + 3 * Q2[e] * U[:, :, None, :] + Q1[e] * Up[:, :, None, :]
    return acc, jerk, X, Q1


class _Model:
    """The LPs of one grid, on one HiGHS model kept between them: minimise cost . z within
    column bounds, under the fixed rows (equalities, always in) and those rows of a table
    (4 entries each: values ``data``, columns ``cols``) that are in use. Rows join the model
    in batches (those in use, then those a solution breaks) and never leave it; every solve
    starts from the last optimal basis (new rows basic), so a Newton step, whose rows differ
    from the last only in their jerk coefficients, bounds and cost, takes few iterations."""

    def __init__(self, nv, fixed_start, fixed_index, fixed_value):
        self.h = _highs._Highs()
        self.h.setOptionValue("output_flag", False)
        for key, value in HIGHS_OPTIONS.items():
            self.h.setOptionValue(key, value)
        self.nv = nv
        self.fixed = (fixed_start, fixed_index, fixed_value)
        self.rows = np.zeros(0, np.intp)  # the table's rows in the model, in their order
        self.basis = None
        self.status = None

    def solve(self, cost, lo, hi, data, cols, rlo, rhi, keep):
        """The solution (None if there is none) and the rows now in the model (a mask):
        keep's, and every row of the table the solution breaks. Only the table's first
        len(keep) rows are considered."""
        h, m = self.h, len(keep)
        inside = np.zeros(m, bool)
        inside[self.rows] = True
        fs, fi, fv = self.fixed
        nf, rows = len(fs) - 1, self.rows
        h.passModel(
            self.nv,
            nf + len(rows),
            len(fi) + 4 * len(rows),
            ROWWISE,
            MINIMIZE,
            0.0,
            cost,
            lo,
            hi,
            np.concatenate([np.zeros(nf), rlo[rows]]),
            np.concatenate([np.zeros(nf), rhi[rows]]),
            np.concatenate([fs[:-1], len(fi) + 4 * np.arange(len(rows), dtype=np.int32)]),
            np.concatenate([fi, cols[rows].ravel().astype(np.int32)]),
            np.concatenate([fv, data[rows].ravel()]),
            np.zeros(self.nv, np.int32),
        )
        if self.basis is not None:
            h.setBasis(self.basis)
        add = np.flatnonzero(keep & ~inside)
        tol = 1e-9 * np.maximum(np.abs(rlo[:m]), np.abs(rhi[:m]))
        for _ in range(10):
            if len(add):  # new rows join with their slack basic: the basis stays valid
                h.addRows(
                    len(add),
                    rlo[add],
                    rhi[add],
                    4 * len(add),
                    4 * np.arange(len(add), dtype=np.int32),
                    cols[add].ravel().astype(np.int32),
                    data[add].ravel(),
                )
                rows = np.concatenate([rows, add])
                inside[add] = True
            h.run()
            self.status = h.getModelStatus()
            if self.status != OPTIMAL:  # the next solve starts from the last optimal basis
                return None, inside
            z = np.array(h.getSolution().col_value)
            val = np.einsum("rk,rk->r", data[:m], z[cols[:m]])
            add = np.flatnonzero(~inside & ((val > rhi[:m] + tol) | (val < rlo[:m] - tol)))
            if not len(add):
                break
        self.rows, self.basis = rows, h.getBasis()
        return (z if np.all(np.isfinite(z)) else None), inside


def _solve(
    s, spline, vmax, amax, jmax, z0=None, tol=TOL_FINE, shrink=None, iters=MAX_ITERS, model=None
):
    """The SLP on grid s: z = (x (n), u (n), c (N)), and its HiGHS model (pass it back to
    solve on the same grid again, from its rows and basis). From z0 (Newton steps only) if
    given."""
    n = len(s)
    N = n - 1
    nv = 2 * n + N
    ds = np.diff(s)
    acc, jerk, X, Q1 = _model(s, spline)
    K, D = X.shape[1], acc.shape[2]
    i = np.arange(N)
    cols = np.stack([i, n + i, n + i + 1, 2 * n + i], axis=1)  # (N, 4)
    with np.errstate(divide="ignore"):
        xv_s = np.where(np.abs(Q1) > 0, (vmax / np.abs(Q1)) ** 2, np.inf).min(axis=2)
    xv_s = np.minimum(xv_s, 1e12 * np.min(vmax) ** 2)  # (N, K)
    xv = np.append(xv_s[:, 0], xv_s[-1, -1])
    xv[0] = xv[-1] = 0.0  # rest at both ends: zero joint acceleration there too

    # the fixed rows: x_{i+1} = x_i + ds (u_i + u_{i+1} + c_i / 3); the end intervals: u
    # constant
    fixed_index = np.concatenate(
        [np.concatenate([i[:, None] + 1, cols], axis=1).ravel(), [n, n + 1, 2 * n - 2, 2 * n - 1]]
    ).astype(np.int32)
    fixed_value = np.concatenate(
        [np.stack([np.ones(N), -np.ones(N), -ds, -ds, -ds / 3], axis=1).ravel(), [1, -1, 1, -1]]
    )
    fixed_start = np.concatenate([5 * np.arange(N + 1), [5 * N + 2, 5 * N + 4]]).astype(np.int32)
    if model is None:
        model = _Model(nv, fixed_start, fixed_index, fixed_value)
    # the table: velocity (x >= 0 too) inside the intervals, acceleration at all samples but
    # the last, then the jerk rows (their coefficients change from one LP to the next)
    n_vel = N * (K - 2)
    n_va = n_vel + N * (K - 1) * D
    j_data = jerk.reshape(-1, 4)
    data = np.concatenate([X[:, 1:-1].reshape(-1, 4), acc[:, :-1].reshape(-1, 4), j_data])
    tcols = np.concatenate(
        [
            np.repeat(cols, K - 2, axis=0),
            np.repeat(cols, (K - 1) * D, axis=0),
            np.repeat(cols, K * D, axis=0),
        ]
    )
    va_lo = np.concatenate([np.zeros(n_vel), np.tile(-amax, (K - 1) * N)])
    va_hi = np.concatenate([xv_s[:, 1:-1].ravel(), np.tile(amax, (K - 1) * N)])
    j_lim = np.tile(jmax, K * N)
    if shrink is not None:  # (N, 3): per interval, the share of each limit to plan for
        va_hi[:n_vel] *= np.repeat(shrink[:, 0] ** 2, K - 2)
        va_hi[n_vel:] *= np.repeat(shrink[:, 1], (K - 1) * D)
        va_lo[n_vel:] *= np.repeat(shrink[:, 1], (K - 1) * D)
        xv[:-1] = np.minimum(xv[:-1], xv[:-1] * shrink[:, 0] ** 2)
        j_lim = (j_lim.reshape(N, K * D) * shrink[:, 2:3]).ravel()
    rlo = np.concatenate([va_lo, -j_lim])
    rhi = np.concatenate([va_hi, j_lim])
    XD = np.repeat(X[:, :, None, :], D, axis=2).reshape(-1, 4)
    base_rows = np.concatenate(
        [
            np.broadcast_to(BASE[None, 1:-1], (N, K - 2)).ravel(),
            np.broadcast_to(BASE[None, :-1, None], (N, K - 1, D)).ravel(),
            np.broadcast_to(BASE[None, :, None], (N, K, D)).ravel(),
        ]
    )
    lo = np.concatenate([np.zeros(n), np.full(n + N, -np.inf)])
    hi = np.concatenate([xv, np.full(n + N, np.inf)])
    lo[2 * n] = hi[2 * n] = lo[-1] = hi[-1] = 0.0  # no bulge on the end intervals
    lo[n], hi[2 * n - 1] = 0.0, 0.0  # accelerate from rest, brake to rest

    def lp(w, keep, box=None):
        """max w.z under the fixed rows and the table's rows in keep (and those the solution
        breaks); None if the trust region (box) has no solution."""
        clo, chi = lo, hi
        if box is not None:  # a trust region on x: within a factor 4 of the last solution
            clo = np.concatenate([np.minimum(box / 4, hi[:n]), lo[n:]])
            chi = np.concatenate([np.minimum(4 * box, hi[:n]), hi[n:]])
        z, inside = model.solve(-w, clo, chi, data, tcols, rlo, rhi, keep)
        if z is None and box is None:
            raise InfeasibleError(
                "the path cannot be followed within the limits (the jerk-limited time "
                f"scaling found no solution: {model.h.modelStatusToString(model.status)})"
            )
        return z, inside

    quad = np.full(K, 1.0 / (K - 1))  # trapezoid weights of the samples on [0, 1]
    quad[0] = quad[-1] = 0.5 / (K - 1)

    def objective(xs):
        """Weights on z of sum ds * quad * x / sqrt(xs) over all samples: the time, linearised
        (its gradient is -x^(-3/2) / 2 per unit of x; any positive weight maximises x where
        only velocity and acceleration bind)."""
        wk = ds[:, None] * quad[None, :] / np.sqrt(xs)  # (N, K)
        out = np.zeros(nv)
        np.add.at(out, cols, np.einsum("nk,nkv->nv", wk, X))
        return out

    def values(z, rows):
        return np.einsum("rk,rk->r", data[rows], z[tcols[rows]])

    w = objective(np.ones((N, K)))
    if z0 is None:  # the velocity/acceleration problem: the largest x
        z, _ = lp(w, base_rows[:n_va])
        first = 0
    else:
        z, first = z0, 1
    always = np.zeros(len(base_rows), bool)
    always[:n_vel] = True  # x >= 0 at every sample
    kept = always
    T_old = np.inf
    jr = slice(n_va, None)
    for it in range(first, first + iters):
        xs = np.maximum(np.einsum("nkv,nv->nk", X, z[cols]), 0.0)
        xs = np.maximum(xs, 1e-9 * max(xs.max(), 1e-300))
        sq = np.sqrt(np.repeat(xs[:, :, None], D, axis=2).ravel())
        weight = objective(xs) if it > 0 else w
        data[jr] = j_data
        Pb = values(z, jr)
        use = np.concatenate(
            [np.abs(values(z, slice(0, n_va))) >= 0.5 * va_hi, np.abs(Pb) * sq >= 0.5 * j_lim]
        )
        use = (use & base_rows) | kept | always
        znew = None
        if it > 0:  # sqrt(x) P linearised at z: sqrt(xb) P + P(zb) (x - xb) / (2 sqrt(xb))
            data[jr] = j_data * sq[:, None] + (Pb / (2 * sq))[:, None] * XD
            cst = Pb * sq / 2
            rlo[jr], rhi[jr] = -j_lim + cst, j_lim + cst
            znew, kept = lp(weight, use, box=z[:n])
        if znew is None:  # |P| <= j / sqrt(x_bar): conservative where x drops from x_bar (the
            # first LP, and where the linearisation has no solution)
            data[jr] = j_data
            rlo[jr], rhi[jr] = -j_lim / sq, j_lim / sq
            znew, kept = lp(weight, use | kept)
        z = znew
        sqz = np.sqrt(np.maximum(z[:n], 0.0))
        with np.errstate(divide="ignore"):
            T = float((2 * ds / (sqz[:-1] + sqz[1:])).sum())
        if it > 0 and abs(T - T_old) <= tol * T:
            break
        T_old = T
    return z, model


def _split(z, n):
    return z[:n], z[n : 2 * n], z[2 * n :]


def _at(s, z, points):
    """x and u of the model (grid s, solution z) at the given points."""
    n = len(s)
    x, u, c = _split(z, n)
    i = np.clip(np.searchsorted(s, points, side="right") - 1, 0, n - 2)
    h = s[i + 1] - s[i]
    r = (points - s[i]) / h
    xt = x[i] + h * ((2 * r - r * r) * u[i] + r * r * u[i + 1] + (r * r - 2 * r**3 / 3) * c[i])
    ut = u[i] * (1 - r) + u[i + 1] * r + c[i] * r * (1 - r)
    return np.maximum(xt, 0.0), ut


def _pieces(s, x, u, c):
    """Two time pieces per interval (split at its middle): the points S, s_dot and s_ddot
    there and each piece's duration, the integral of ds / sqrt(x(s))."""
    ds = np.diff(s)
    N = len(ds)
    h = ds[:, None]

    def x_at(r):
        return x[:-1, None] + h * (
            (2 * r - r * r) * u[:-1, None]
            + r * r * u[1:, None]
            + (r * r - 2 * r**3 / 3) * c[:, None]
        )

    dt = np.empty((N, 2))
    xm = np.maximum(x_at(np.full(1, 0.5))[:, 0], 0.0)
    ends = np.sqrt(np.stack([np.maximum(x[:-1], 0.0), xm, np.maximum(x[1:], 0.0)], axis=1))
    for half, (a, b) in enumerate(((0.0, 0.5), (0.5, 1.0))):
        r = a + (b - a) * (_GL_X + 1) / 2
        with np.errstate(divide="ignore", over="ignore"):
            root = np.sqrt(np.maximum(x_at(r[None, :]), 0.0))
            dt[:, half] = (b - a) / 2 * h[:, 0] * (_GL_W / root).sum(axis=1)
            # where x(s) nearly touches 0 inside (the model stalls between its samples; seen
            # with one limit far from binding), the time of x linear between the half's
            # ends instead: the exact peaks and the final slow-down still guarantee the limits
            linear = (b - a) * h[:, 0] * 2 / (ends[:, half] + ends[:, half + 1])
        stall = ~np.isfinite(dt[:, half]) | (dt[:, half] > STALL * linear)
        dt[stall, half] = linear[stall]
    half = np.sqrt(0.5)  # the end intervals, x linear in s from or to 0: exactly
    for i, parts in ((0, (half, 1 - half)), (N - 1, (1 - half, half))):
        slope = abs(u[0] if i == 0 else u[-1])
        if slope > 0:
            dt[i] = np.sqrt(2 * ds[i] / slope) * np.array(parts)
    S = np.empty(2 * N + 1)
    S[0::2], S[1::2] = s, s[:-1] + ds / 2
    xf = np.empty_like(S)
    xf[0::2], xf[1::2] = x, xm
    uf = np.empty_like(S)
    uf[0::2], uf[1::2] = u, 0.5 * (u[:-1] + u[1:]) + c / 4
    return S, np.sqrt(np.maximum(xf, 0.0)), uf, dt.ravel()


def _retime_grid(s, z, knots, n_fine):
    """n_fine intervals evenly spaced in the time of the solution z on s, the knots, and a few
    geometric points inside the first and the last interval."""
    S, _, _, dt = _pieces(s, *_split(z, len(s)))
    t = np.concatenate([[0.0], np.cumsum(dt)])
    fine = np.interp(np.linspace(0.0, t[-1], n_fine + 1), t, S)
    L = knots[-1]
    # no point too close to a knot (a sliver interval is ill-conditioned): a third of the
    # local spacing
    gap = np.minimum(np.diff(fine, prepend=-np.inf), np.diff(fine, append=np.inf))
    near = np.abs(fine[:, None] - knots[None, :]).min(axis=1)
    fine = fine[(near >= gap / 3) | (fine == 0.0) | (fine == L)]
    geo = 4.0 ** -np.arange(1, END_GEO + 1)
    out = np.unique(np.concatenate([fine, knots, fine[1] * geo, L - (L - fine[-2]) * geo]))
    out = out[np.concatenate([[True], np.diff(out) > 1e-9 * L])]
    out[0], out[-1] = 0.0, L
    return out


def _transfer(s, z, s_new):
    """The solution z on s as a starting point on s_new."""
    x, u = _at(s, z, s_new)
    _, um = _at(s, z, 0.5 * (s_new[:-1] + s_new[1:]))
    x = np.maximum(x, 1e-3 * x.max())
    x[0] = x[-1] = 0.0
    return np.concatenate([x, u, 4 * (um - 0.5 * (u[:-1] + u[1:]))])


def _s_of_t(s, sd, sdd, h):
    """Quintic Hermite s(tau) per piece (n, 6), ascending: s, s_dot, s_ddot at both ends."""
    p0, p1, v0, v1, a0, a1 = s[:-1], s[1:], sd[:-1], sd[1:], sdd[:-1], sdd[1:]
    P = p1 - p0 - v0 * h - a0 * h * h / 2
    V = v1 - v0 - a0 * h
    A = a1 - a0
    c3 = (20 * P - 8 * V * h + A * h * h) / (2 * h**3)
    c4 = (-30 * P + 14 * V * h - 2 * A * h * h) / (2 * h**4)
    c5 = (12 * P - 6 * V * h + A * h * h) / (2 * h**5)
    return np.stack([p0, v0, a0 / 2, c3, c4, c5], axis=1)


def _compose(spline, s, spoly):
    """q(s(tau)) on each piece: (n, 16, D), ascending in local time."""
    knots = spline.x
    piece = np.clip(
        np.searchsorted(knots, 0.5 * (s[:-1] + s[1:]), side="right") - 1, 0, len(knots) - 2
    )
    c = spline.c[::-1, piece, :]  # (4, n, D), ascending in sigma = s - knot
    sig = spoly.copy()
    sig[:, 0] -= knots[piece]
    n, k1 = sig.shape
    deg = 3 * (k1 - 1)
    out = np.zeros((n, deg + 1, c.shape[2]))
    power = np.zeros((n, deg + 1))
    power[:, 0] = 1.0
    for k in range(4):
        out += power[:, :, None] * c[k][:, None, :]
        if k < 3:
            nxt = np.zeros_like(power)
            for j in range(k1):
                nxt[:, j:] += power[:, : deg + 1 - j] * sig[:, j : j + 1]
            power = nxt
    return out


def _composed(spline, fine, z):
    S, sd, sdd, dt = _pieces(fine, *_split(z, len(fine)))
    if not (np.all(np.isfinite(dt)) and np.all(dt > 0) and np.all(np.isfinite(sdd))):
        raise InfeasibleError(
            "the jerk-limited time scaling degenerated (a zero-speed interval); try a finer grid"
        )
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return PiecewisePoly(t, _compose(spline, S, _s_of_t(S, sd, sdd, dt))), S, t


def _over(pp, vmax, amax, jmax):
    """Per piece, a bound (Bernstein hull) of the peak / limit of velocity, acc, jerk."""
    out = []
    for nu, lim in ((1, vmax), (2, amax), (3, jmax)):
        lo, hi = pp.piece_bounds(nu)
        out.append((np.maximum(-lo, hi) / lim).max(axis=1))
    return np.stack(out, axis=1)


def build(spec: LawInput) -> Built:
    GRID.validate(spec.options.get("grid", DEFAULT_GRID))
    if len(spec.waypoints) == 2:
        return _straight(spec)
    # solved in the motion's own units: its largest excursion L from the first waypoint, and
    # the time tau the slowest kind of limit needs for it (the largest of L / v, sqrt(L / a),
    # (L / j)^(1/3) with each limit's largest axis), so that the solver's tolerances mean the
    # same for every unit and scale (the same motion in mm or m, fast or slow, gives the same
    # law, scaled) and a limit far from binding (vmax = 1e9) does not swamp the others
    q0 = spec.waypoints[0]
    L = float(np.abs(spec.waypoints - q0).max())
    lim = spec.limits
    tau = max(
        L / float(lim.vel.max()),
        (L / float(lim.acc.max())) ** 0.5,
        (L / float(lim.jerk.max())) ** (1.0 / 3.0),
    )
    unit = ResolvedLimits(lim.vel * (tau / L), lim.acc * (tau**2 / L), lim.jerk * (tau**3 / L))
    pp, times, info = _along(
        LawInput((spec.waypoints - q0) / L, None, unit, spec.via, {}, spec.options)
    )
    c = pp.c * L
    c[:, 0, :] += q0
    pp = PiecewisePoly(pp.x, c).scaled(tau)
    times = times * tau
    times[-1] = pp.duration
    active = tuple((t0 * tau, t1 * tau, what, ax) for t0, t1, what, ax in info["active"])
    if spec.duration is not None:
        if spec.duration < pp.duration * (1 - 1e-12):
            raise InfeasibleError(
                f"duration = {spec.duration:g} s is too short for optimal_jerk within the "
                f"limits: the minimum is {pp.duration:.6g} s"
            )
        k = spec.duration / pp.duration
        pp = pp.scaled(k)
        pp.x[-1] = spec.duration
        times = times * k
        times[-1] = spec.duration
        if k > 1.0:  # slower than the fastest: no limit is tight
            active = ()
    return pp, times, {**info, "active": active}


def _straight(spec: LawInput) -> Built:
    """Two waypoints: the path is the segment, and the problem is exactly the 1-DOF
    jerk-limited one in the path fraction p, with limits min_i v_i / |dq_i| (alike for a,
    j): the closed-form S-curve (``scurve.fastest1``, ruckig's minimum time), composed,
    q(t) = q0 + dq p(t). Exact, no grid."""
    q0, dq = spec.waypoints[0], spec.waypoints[1] - spec.waypoints[0]
    lim = spec.limits
    moving = np.abs(dq) > 0
    ratio = [
        np.where(moving, L / np.where(moving, np.abs(dq), 1.0), np.inf)
        for L in (lim.vel, lim.acc, lim.jerk)
    ]
    vp, ap, jp = (float(r.min()) for r in ratio)
    axis = [int(np.argmin(r)) for r in ratio]
    T, peak = fastest1(1.0, vp, ap, jp)
    durations, jerks = _phases(1.0, peak, T, ap, jp, 1.0)
    x, c, p, v, a = [0.0], [], 0.0, 0.0, 0.0
    active = []
    for h, jk in zip(durations, jerks):
        if h <= 1e-15 * T:
            continue
        c.append(np.outer((p, v, a / 2, jk / 6), dq) + np.outer((1, 0, 0, 0), q0))
        kind = 2 if jk != 0.0 else (1 if a != 0.0 else 0)  # jerk, acc plateau, cruise
        active.append((x[-1], x[-1] + h, ("vel", "acc", "jerk")[kind], axis[kind]))
        p, v, a = p + h * (v + h * (a / 2 + h * jk / 6)), v + h * (a + h * jk / 2), a + h * jk
        x.append(x[-1] + h)
    x[-1] = T
    pp = PiecewisePoly(np.array(x), np.array(c))
    if spec.duration is not None:
        if spec.duration < T * (1 - 1e-12):
            raise InfeasibleError(
                f"duration = {spec.duration:g} s is too short for optimal_jerk within the "
                f"limits: the minimum is {T:.6g} s"
            )
        pp = pp.scaled(spec.duration / T)
        pp.x[-1] = spec.duration
        if pp.duration > T:  # slower than the fastest: no limit is tight
            active = []
    return pp, np.array([0.0, pp.duration]), {"active": tuple(active), "grid": 0, "slowdown": 1.0}


def _along(spec: LawInput) -> Built:
    """Any path, as fast as the limits allow: sequential linear programming on the grid (the
    module's docstring)."""
    q = spec.waypoints
    vmax, amax, jmax = spec.limits.vel, spec.limits.acc, spec.limits.jerk
    grid = int(spec.options.get("grid", DEFAULT_GRID))  # validated by build
    knots, spline = _path(q, spec.options.get("knots", KNOTS.default))
    s = _graded(knots, max(grid // COARSE, 8))
    speed = np.linalg.norm(spline(s, 1), axis=1)
    if speed[1:-1].min() <= 1e-9 * speed.max():
        i = int(np.argmin(speed[1:-1])) + 1
        raise InvalidInputError(
            f"the path through the waypoints has a cusp (it stops and turns back) at "
            f"s = {s[i]:.4g} of {knots[-1]:.4g}; move or remove a waypoint"
        )
    z, _ = _solve(s, spline, vmax, amax, jmax, tol=TOL_COARSE)
    coarse = (s, z)
    fine = _retime_grid(s, z, knots, grid)
    z0 = _transfer(s, z, fine)
    z, model = _solve(fine, spline, vmax, amax, jmax, z0=z0, tol=TOL_FINE)
    try:
        pp, S, t = _composed(spline, fine, z)
    except InfeasibleError:
        pp = None
    if pp is None or pp.duration > DEGENERATE * _composed(spline, *coarse)[0].duration:
        # the fine stage degenerated (a near-zero speed between grid points near an end, seen
        # on fine grids): the coarse stage's motion, as valid and guaranteed, a little slower
        fine, z, model = coarse[0], coarse[1], None
        pp, S, t = _composed(spline, fine, z)
    if REPAIR:  # plan again where the exact motion goes over (between samples), once
        over = _over(pp, vmax, amax, jmax)  # (pieces, 3)
        over = np.maximum(over[0::2], over[1::2])  # per interval
        if over.max() > 1 + 1e-4:
            shrink = 1.0 / np.maximum(over, 1.0) ** 1.5
            z, _ = _solve(fine, spline, vmax, amax, jmax, z0=z, shrink=shrink, iters=1, model=model)
            pp, S, t = _composed(spline, fine, z)
    # the guarantee: the exact peaks, and the one slow-down that brings all three within
    k = 1.0
    for nu, lim in ((1, vmax), (2, amax), (3, jmax)):
        k = max(k, pp.peak_ratio(nu, lim) ** (1.0 / nu))
    if not np.isfinite(k):
        raise InfeasibleError("the jerk-limited time scaling failed (non-finite peaks)")
    if k > 1.0:
        k *= 1.0 + 1e-12  # rounding in the peak search, on the safe side
        pp = pp.scaled(k)
    scale = pp.duration / t[-1]
    times = t[np.searchsorted(S, knots)] * scale
    times[0], times[-1] = 0.0, pp.duration
    active = _active(pp, vmax, amax, jmax)
    return pp, times, {"active": active, "grid": len(fine) - 1, "slowdown": k}


def _active(pp: PiecewisePoly, vmax, amax, jmax) -> tuple:
    """Per piece the most used (quantity, axis), merged into (t0, t1, quantity, axis) where it
    is used to at least ACTIVE of its limit (at the piece's ends or middle)."""
    h = np.diff(pp.x)
    use = []
    for nu, lim in ((1, vmax), (2, amax), (3, jmax)):
        dc = pp.derivative_coefficients(nu)  # (m, d + 1, D)
        k = np.arange(dc.shape[1])
        vals = [
            np.abs((dc * (f * h)[:, None, None] ** k[None, :, None]).sum(axis=1))
            for f in (0, 0.5, 1)
        ]
        use.append(np.maximum.reduce(vals) / lim)  # (m, D)
    use = np.stack(use, axis=1)  # (m, 3, D)
    flat = use.reshape(len(h), -1)
    best = flat.argmax(axis=1)
    kind, axis = np.divmod(best, use.shape[2])
    used = flat[np.arange(len(h)), best] >= ACTIVE
    return _intervals(pp.x, kind, axis, used)


LAW = Law(
    name="optimal_jerk",
    build=build,
    vias=("pass",),
    boundary=(),
    respects_limits=True,
    continuity=2,  # s(t) is C2: the joints' acceleration is continuous, their jerk finite
    rest=2,  # velocity and acceleration zero at both ends
    summary="time-optimal along the spline path (SLP), within vel/acc/jerk limits",
    options=(GRID, KNOTS),
    uses=("vel", "acc", "jerk"),
)
