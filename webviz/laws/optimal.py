"""Time-optimal time scaling along the path through the waypoints (TOPP-RA).

The path is the geometric curve of the ``spline`` method: the C2 cubic spline through the
waypoints with the same knots (chord length, or ``knots="uniform"``) and clamped ends
(q'(s) = 0 there, so the joints are at rest at either end whatever the path speed). The
``spline`` method's own timing is one time scaling of this very path, so ``optimal`` is never
slower. The motion along it, s(t), is the fastest from rest to rest under per-axis velocity
and acceleration limits:

    |q'(s) s_dot| <= v,    |q'(s) s_ddot + q''(s) s_dot^2| <= a.

Algorithm: reachability analysis, TOPP-RA (H. Pham and Q.-C. Pham, "A new approach to
time-optimal path parameterization based on reachability analysis", IEEE T-RO 34(3), 2018).
On a grid s_0 .. s_N (which contains every knot), with x = s_dot^2 and u = s_ddot constant on
each interval (x_{i+1} = x_i + 2 (s_{i+1} - s_i) u_i), a backward pass computes the largest
controllable x at every grid point (ending at rest) and a greedy forward pass takes the
largest admissible u that stays controllable. In two variables the sets are intervals and
each step is closed form: no LP solver.

By construction, not by hope: between grid points the collocated constraints can be exceeded
slightly (toppra's output is, by 5-20 %). Here the result is composed exactly, q(s(t)) on each
interval being a polynomial of degree 6 in t, its exact velocity and acceleration peaks are
found (``PiecewisePoly.peaks``), and if any exceeds its limit the whole motion is slowed by
the one factor that brings it back (peaks scale as 1/k and 1/k^2). The result never exceeds a
limit, on any grid, beyond rounding (tested on 10,000-point grids).

``info["active"]`` tells what limits the motion on each grid interval: (t0, t1, quantity,
axis) with quantity "vel" or "acc" (the axis whose constraint is tight, also while braking for
one ahead), kept only where that constraint is really in use (at least 99 % of its limit).
Options: ``grid`` (intervals, default 1000, from 10 to 100,000), ``knots``. Only
``via="pass"`` (it never stops at interior waypoints; for stops use scurve or trapezoid).

The forward pass is projected onto the controllable sets at every step: riding the boundary of
those sets, rounding would otherwise push it outside, step after step, and a fine grid would
end far above the end's bound (then the final slow-down would make the whole motion slower).
A finer grid therefore never makes the motion slower beyond the discretisation's own change.
"""

from __future__ import annotations

from functools import cache
from typing import NamedTuple

import numpy as np
from scipy.interpolate import PPoly
from scipy.linalg.lapack import dgtsv

from ..errors import InfeasibleError, InvalidInputError
from ..ppoly import PiecewisePoly, _factors
from ._base import Built, Law, LawInput, Option
from .spline import KNOTS, _knots

DEFAULT_GRID = 1000
MIN_GRID = 10
MAX_GRID = 100_000  # 10x this would take minutes and gigabytes
ACTIVE = 0.99  # a constraint is named as limiting where it is used to at least this share
GRID = Option(
    "grid", DEFAULT_GRID, "grid intervals along the path", minimum=MIN_GRID, maximum=MAX_GRID
)


def _path(q: np.ndarray, knots: str):
    """The spline method's path: the same knots (scaled to the chord length), clamped ends."""
    q = np.asarray(q, dtype=float)
    dq = q[1:] - q[:-1]
    length = float(np.sqrt((dq * dq).sum(axis=1)).sum())  # np.linalg.norm's arithmetic
    s = _knots(q, knots) * length
    return s, _clamped_spline(s, q)


def _clamped_spline(x: np.ndarray, y: np.ndarray) -> PPoly:
    """``CubicSpline(x, y, bc_type="clamped")``, built as scipy builds it, operation for
    operation (the slopes from the same tridiagonal system, solved by the same LAPACK routine,
    gtsv; the same Hermite coefficients): the same spline to the last bit, without the input
    handling that costs scipy several times the arithmetic on a few waypoints."""
    y = np.asarray(y, dtype=float)
    dx = x[1:] - x[:-1]  # np.diff's arithmetic, without its overhead (here and below)
    if not ((dx > 0).all() and np.isfinite(y).all()):  # scipy's checks (NaN fails dx > 0)
        if not (np.isfinite(x).all() and np.isfinite(y).all()):
            raise ValueError("`x` and `y` must contain only finite values.")
        raise ValueError("`x` must be strictly increasing sequence.")
    n = len(x)
    dxr = dx[:, None]
    slope = (y[1:] - y[:-1]) / dxr
    A = np.zeros((3, n))  # banded: upper diagonal, diagonal, lower diagonal
    A[1, 1:-1] = 2 * (dx[:-1] + dx[1:])
    A[0, 2:] = dx[:-1]
    A[-1, :-2] = dx[1:]
    A[1, 0] = A[1, -1] = 1.0  # the clamped ends: slope 0
    b = np.empty(y.shape)
    b[1:-1] = 3 * (dxr[1:] * slope[:-1] + dxr[:-1] * slope[1:])
    b[0] = b[-1] = 0.0
    *_, d, info = dgtsv(A[2, :-1], A[1], A[0, 1:], b, True, True, True, True)
    if info != 0:
        raise np.linalg.LinAlgError("singular matrix")
    t = (d[:-1] + d[1:] - 2 * slope) / dxr
    c = np.stack((t / dxr, (slope - d[:-1]) / dxr - t, d[:-1], y[:-1]))
    return PPoly.construct_fast(c, x)


def _grid(knots: np.ndarray, n: int) -> np.ndarray:
    s = np.sort(np.concatenate([np.linspace(0.0, knots[-1], n + 1), knots]))
    # no point within 1e-12 of the length of the one before (nor equal to it: np.unique's work)
    keep = np.concatenate([[True], s[1:] - s[:-1] > 1e-12 * knots[-1]])
    s = s[keep]
    s[-1] = knots[-1]
    return s


def _lines(d1, d2, ds, v, a):
    """The constraints on each interval i, as lines in (u, x) with x = x_i, u = u_i.

    Each axis's acceleration is kept within its limit at both ends of the interval (TOPP-RA's
    first-order interpolation scheme): at s_i, d1_i u + d2_i x; at s_{i+1}, where
    x_{i+1} = x + 2 ds u, (d1_{i+1} + 2 ds d2_{i+1}) u + d2_{i+1} x. Each |c u + e x| <= a is a
    lower and an upper line u >= lo_a + b x, u <= up_a + b x (+-inf where c = 0).
    Returns the velocity bound xv (G,) per grid point, xmax (N,) (the largest x that admits any
    u on the interval), and lo_a, b, up_a (N, 2 D).
    """
    ad1 = np.abs(d1)
    c = np.concatenate([d1[:-1], d1[1:] + 2 * ds[:, None] * d2[1:]], axis=1)  # (N, 2D)
    e = np.concatenate([d2[:-1], d2[1:]], axis=1)
    lim = np.concatenate([a, a])
    active = np.abs(c) > 1e-12 * ad1.max()
    inv = 1.0 / np.where(active, c, 1.0)  # (used only where active)
    up_a = np.where(active, np.abs(lim * inv), np.inf)  # lim / |c| (as |lim (1 / c)|)
    lo_a = -up_a  # the two lines of |c u + e x| <= lim: u = -+ lim / |c| - e x / c
    b = np.where(active, -e * inv, 0.0)
    with np.errstate(divide="ignore"):
        xv = _rows(np.minimum.reduce, np.where(ad1 > 0, (v / ad1) ** 2, np.inf))
        # a pair of lines: k's lower one meets l's upper one at x = (up_l - lo_k) / (b_k - b_l)
        # where b_k > b_l; lo = -up, so each pair {k, l} is one (up_k + up_l) / |b_k - b_l|
        # (pairs, N), line-major: the gathers and the reduction go along contiguous rows
        k, l_ = _pairs(c.shape[1])
        A, B = np.ascontiguousarray(up_a.T), np.ascontiguousarray(b.T)
        num = A[k] + A[l_]  # +inf where a line is inactive, > 0 otherwise
        # +inf where b_k = b_l (no meeting) or a line is inactive
        pair = (num / np.abs(B[k] - B[l_])).min(axis=0, initial=np.inf)
        # a line with c = 0 (at either end: the path starts and ends at rest) bounds x alone
        xq = _rows(np.minimum.reduce, np.where(~active & (np.abs(e) > 0), lim / np.abs(e), np.inf))
    xmax = np.minimum(np.minimum(xv[:-1], xq), pair)
    return xv, xmax, lo_a, b, up_a


def _rows(reduce, a: np.ndarray) -> np.ndarray:
    """``reduce(a, axis=1)`` of an array with short rows (``np.maximum.reduce`` ...), along the
    first axis of its transposed copy: numpy reduces along a long contiguous axis several
    times faster than row by row. Exact for min, max, or and counts (no rounding)."""
    return reduce(np.ascontiguousarray(a.T), axis=0)


@cache
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The pairs k < l of n lines (``np.triu_indices(n, 1)``), read-only."""
    k, l_ = np.triu_indices(n, 1)
    k.flags.writeable = l_.flags.writeable = False
    return k, l_


def _compose(spline: PPoly, s, x, u):
    """q(s(t)) on each interval as degree-6 polynomials in local time: (N, 7, D).

    On interval i, about s_i, the spline's piece is q(s_i + d) = b0 + b1 d + b2 d^2 + c3 d^3,
    and s(tau) - s_i = d(tau) = a1 tau + a2 tau^2 (a1 = sqrt(x_i), the path speed; a2 = u_i / 2):
    the coefficients of tau^k are those of the powers of d(tau) written out."""
    knots = spline.x
    piece = knots[1:-1].searchsorted(0.5 * (s[:-1] + s[1:]), side="right")  # 0 .. K - 2
    c3, c2, c1, c0 = spline.c[:, piece, :]  # (N, D) each, descending in sigma = s - knot
    a0 = (s[:-1] - knots[piece])[:, None]
    t3 = 3.0 * c3  # the piece about s_i, Horner in a0:
    b2 = t3 * a0 + c2  # q''(s_i) / 2
    b1 = (b2 + c2) * a0 + c1  # q'(s_i) = (3 c3 a0 + 2 c2) a0 + c1
    b0 = ((c3 * a0 + c2) * a0 + c1) * a0 + c0  # q(s_i)
    a1 = np.sqrt(x[:-1])[:, None]
    a2 = (0.5 * u)[:, None]
    a11, a12, a22 = a1 * a1, a1 * a2, a2 * a2
    c3a11, t3a22 = c3 * a11, t3 * a22
    out = np.empty((len(u), 7, c0.shape[1]))
    out[:, 0] = b0
    out[:, 1] = b1 * a1
    out[:, 2] = b1 * a2 + b2 * a11
    out[:, 3] = (2.0 * a12) * b2 + c3a11 * a1
    out[:, 4] = b2 * a22 + 3.0 * c3a11 * a2
    out[:, 5] = t3a22 * a1
    out[:, 6] = (c3 * a22) * a2
    return out


def build(spec: LawInput) -> Built:
    q = spec.waypoints
    vmax, amax = spec.limits.vel, spec.limits.acc
    grid = GRID.validate(spec.options.get("grid", DEFAULT_GRID))
    knots, spline = _path(q, spec.options.get("knots", KNOTS.default))
    s = _grid(knots, int(grid))
    d1, d2 = spline(s, 1), spline(s, 2)
    speed = np.sqrt((d1 * d1).sum(axis=1))
    if speed[1:-1].min() <= 1e-9 * speed.max():
        i = int(np.argmin(speed[1:-1])) + 1
        raise InvalidInputError(
            f"the path through the waypoints has a cusp (it stops and turns back) at "
            f"s = {s[i]:.4g} of {knots[-1]:.4g}; move or remove a waypoint"
        )
    ds = s[1:] - s[:-1]
    N = len(ds)
    xv, xmax, lo_a, lo_b, up_a = _lines(d1, d2, ds, vmax, amax)  # both lines share the slope
    # the path leaves and reaches its ends with q' = 0, so the joints are at rest there at any
    # path speed: the end may be reached with the largest x that its acceleration allows
    with np.errstate(divide="ignore"):
        ad2 = np.abs(d2[-1])
        end = float(np.where(ad2 > 0, amax / ad2, np.inf).min())
    h2 = 2.0 * ds
    (xlo, xhi, why), (x, active_axis) = _passes(s, knots, xmax, end, h2, lo_a, lo_b, up_a)
    u = (x[1:] - x[:-1]) / (2.0 * ds)
    # name the constraints: line k is axis k % D; -1 is the velocity bound ahead
    D = q.shape[1]
    speed_axis = (np.abs(d1[1:]) / vmax).argmax(axis=1)  # the axis whose speed binds
    on_speed = active_axis < 0
    active_kind = np.where(on_speed & (xhi[1:] >= xv[1:] * (1 - 1e-9)), 0, 1)
    active_axis = np.where(on_speed, speed_axis, active_axis % D)
    sd = np.sqrt(x)
    dt = 2.0 * ds / (sd[:-1] + sd[1:])
    if not (dt.min() > 0.0 and dt.max() < np.inf):  # NaN fails too
        raise InfeasibleError(
            "the time scaling degenerated (a zero-speed interval); try a finer grid"
        )
    t = np.zeros(N + 1)
    dt.cumsum(out=t[1:])
    pp = PiecewisePoly(t, _compose(spline, s, x, u))

    # guarantee: the exact peaks between grid points, and the one slow-down that fixes them
    k = pp.slowdown({1: vmax, 2: amax})
    if k > 1.0:
        k *= 1.0 + 1e-12  # rounding in the peak search, on the safe side
        pp = pp.scaled(k)
    if spec.duration is not None:
        if spec.duration < pp.duration * (1 - 1e-12):
            raise InfeasibleError(
                f"duration = {spec.duration:g} s is too short for optimal within the limits: "
                f"the minimum is {pp.duration:.6g} s"
            )
        pp = pp.scaled(spec.duration / pp.duration)
        pp.x[-1] = spec.duration
    scale = pp.duration / t[-1]
    at_knots = s.searchsorted(knots)
    times = t[at_knots] * scale
    times[-1] = pp.duration
    t_scaled = t * scale
    used = _usage(pp, active_kind, active_axis, vmax, amax) >= ACTIVE
    active = _intervals(t_scaled, active_kind, active_axis, used)
    return pp, times, {"active": active, "grid": N, "slowdown": k}


# ----------------------------------------------------------------------------- the two passes
#
# Both passes are sequential scalar recurrences over the grid, in plain Python floats. What makes
# them cheap is done beforehand, for all intervals and both passes at once (``_prune``): of each
# interval's lines, only those that can decide its step are kept (``_needed``), in their order,
# in flat lists of floats (no per-interval tuples: thousands of small containers per plan would
# feed the garbage collector). The recurrences themselves are the same operations on the same
# numbers as with every line, so the result is the same to the last bit
# (tests/test_perf_regressions.py).


def _passes(s, knots, xm, end, h2, lo_a, lo_b, up_a):
    """Both passes, their lines pruned once: (xlo, xhi, why) and (x, axis)."""
    kept = _prune(xm, end, h2, lo_a, lo_b, up_a)
    xlo, xhi, why = _backward(s, knots, xm, end, h2, lo_a, lo_b, up_a, kept)
    return (xlo, xhi, why), _forward(xlo, xhi, why, h2, lo_a, lo_b, up_a, kept)


class _Kept(NamedTuple):
    """The lines the passes need (``_prune``), as flat lists: row r's are ``starts[r]`` to
    ``starts[r + 1]`` of ``line`` (their numbers), ``one``, ``two`` and ``three``. Rows
    0..N-1, the backward pass: on a simple interval, the lines that can lower xhi,
    (xhi' - one) / two (one = 2 ds lo_a, two = den); on a ``general`` one, every active line
    (three = 2 ds up_a). Rows N..2N-1, the forward pass: the lines that can bound u from
    above, one + two x (one = up_a, two = b); rows 2N..3N-1: from below (one = lo_a).
    ``at_zero``: xlo where xlo' = 0 (simple intervals); and what the lines that can raise xlo
    need, if ever they are (see ``_raising``)."""

    starts: list
    line: list
    one: list
    two: list
    three: list
    general: np.ndarray
    at_zero: np.ndarray
    raising: tuple


def _prune(xm, end, h2, lo_a, lo_b, up_a) -> _Kept:
    """What the two passes need of the lines, for both at once (before either runs).

    An interval whose lines all have den = 1 + 2 ds b > 0 (all but very coarse grids) is
    simple: its xhi is the smallest of (xhi' - 2 ds lo_a) / den, increasing in xhi', and its
    xlo the largest of (xlo' - 2 ds up_a) / den; any other is ``general`` and goes line by
    line through every case. The lines of a simple interval that can lower xhi, and the lines
    of every interval that bound u from above (the smallest wins) and, negated, from below
    (the largest wins) in the forward pass, are pruned in one call (``_needed``): for xhi' in
    [0, Y] (Y: the next point's own bound, or the end's), and for x in [0, xm], against the
    controllable bounds ahead, (xhi' - x) / 2 ds <= (Y - x) / 2 ds and
    (xlo' - x) / 2 ds >= -x / 2 ds. These bounds hold whatever the passes find (xhi <= xm,
    xlo >= 0), so the pruning does not wait for the backward pass."""
    N, L = lo_a.shape
    active = np.isfinite(lo_a)
    h = h2[:, None]
    den = 1.0 + h * lo_b
    hla, hua = h * lo_a, h * up_a
    Y = np.concatenate([xm[1:], [end]])  # the next point's bound: xhi' <= Y (xlo' <= xhi')
    general = _rows(np.logical_or.reduce, active & (den <= 0.0)) | ~np.isfinite(Y)
    simple = active & ~general[:, None]
    X = xm[:, None]
    none, zero = np.full(N, np.inf), np.zeros(N)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        Yc = np.where(general, 0.0, Y)[:, None]
        top0 = np.where(simple, (0.0 - hla) / den, np.inf)
        # a line already at or above the point's own bound at xhi' = 0 never lowers xhi
        cand = simple & (top0 < X)
        up0 = np.where(active, up_a, np.inf)
        lo0 = np.where(active, -lo_a, np.inf)  # negated
        bX, abX = lo_b * X, np.abs(lo_b) * X
        keep = _needed(
            np.concatenate([top0, up0, lo0]),
            np.concatenate([(Yc - hla) / den, up0 + bX, lo0 - bX]),
            np.concatenate([(Yc + np.abs(hla)) / den, np.abs(up0) + abX, np.abs(lo0) + abX]),
            np.concatenate([cand, active, active]),
            np.concatenate([none, Y / h2, zero]),
            np.concatenate([none, (Y - xm) / h2, xm / h2]),
            np.concatenate([zero, (Y + xm) / h2, xm / h2]),
        )
        bottom = np.where(simple, (0.0 - hua) / den, -np.inf)
        at_zero = np.maximum(_rows(np.maximum.reduce, bottom), 0.0)
    keep[:N] |= active & general[:, None]  # (no candidate there: general intervals)
    starts, line, (one, two, three) = _flat(
        keep,
        np.concatenate([hla, up_a, lo_a]),
        np.concatenate([den, lo_b, lo_b]),
        np.concatenate([hua, np.zeros((2 * N, L))]),
    )
    return _Kept(starts, line, one, two, three, general, at_zero, (simple, hua, den, Yc))


def _needed(v0, v1, scale, cand, c0, c1, cscale):
    """Which affine functions of one variable on an interval (N, L: values ``v0`` and ``v1`` at
    its two ends, ``scale`` bounding their rounding) can be the smallest somewhere on it, among
    ``cand``: those whose values are not beaten at both ends, by far more than any rounding
    (1e-9 of the scales), by another candidate (the smallest at either end, or the competitor
    ``c0``, ``c1``, ``cscale`` (N,) that is always there; +inf: none). Where a function is
    beaten that way it is beaten everywhere on the interval (the difference of two affine
    functions is affine), and so it can neither be the minimum nor tie with it, in floating
    point too. Each row is decided on its own: several problems may be stacked in one call.
    (Called under np.errstate(invalid="ignore"): inactive lines give inf - inf.)"""
    N, L = v0.shape
    # one margin per function: 1e-9 of its scale plus the largest of its row's candidates
    # and competitor, so at least the margin of any pair it is compared with
    big = np.maximum(_rows(np.maximum.reduce, np.where(cand, scale, 0.0)), cscale)
    eps = 1e-9 * (scale + big[:, None])
    w0, w1 = v0 - eps, v1 - eps  # beaten by what is below both
    beaten = (c0[:, None] < w0) & (c1[:, None] < w1)
    rows = np.arange(0, N * L, L)  # each row's start in the flattened arrays
    m0, m1 = np.where(cand, v0, np.inf), np.where(cand, v1, np.inf)  # +inf: no candidate
    for m in (m0, m1):  # the smallest candidate at either end, as a reference
        r = m.argmin(axis=1) + rows
        beaten |= (m0.take(r)[:, None] < w0) & (m1.take(r)[:, None] < w1)
    return cand & ~beaten


def _flat(keep, *columns):
    """The kept entries of (N, L) columns, row by row in order, as flat lists, their lines
    (column numbers), and each row's start in them (N + 1,)."""
    starts = np.zeros(len(keep) + 1, dtype=np.intp)
    _rows(np.add.reduce, keep).cumsum(out=starts[1:])
    flat = keep.ravel().nonzero()[0]
    return (
        starts.tolist(),
        (flat % keep.shape[1]).tolist(),
        [c.take(flat).tolist() for c in columns],
    )


def _backward(s, knots, xm, end, h2, lo_a, lo_b, up_a, kept: _Kept | None = None):
    """The controllable interval [xlo, xhi] at each grid point (rest at the end): the x from
    which some admissible u lands inside the next interval. Also, per point, the line whose
    braking bounds xhi there (-1: the point's own bound). Returns (xlo, xhi, why) arrays."""
    N = len(h2)
    if kept is None:
        kept = _prune(xm, end, h2, lo_a, lo_b, up_a)
    ts, t_k, t_hla, t_den, t_hua = kept.starts, kept.line, kept.one, kept.two, kept.three
    bs = None  # the lines that can raise xlo, built if ever needed (xlo' > 0)
    # from the end backwards; each point's values are the next ones (nlo, nhi) of the one before
    xlo, xhi, why = [0.0] * (N + 1), [0.0] * (N + 1), [-1] * (N + 1)
    xhi[N] = nhi = end
    nlo = 0.0
    for i, top, gen, zero, j0, j1 in zip(
        range(N - 1, -1, -1),
        xm[::-1].tolist(),
        kept.general[::-1].tolist(),
        kept.at_zero[::-1].tolist(),
        ts[N - 1 :: -1],  # ts[i], ts[i + 1]
        ts[N:0:-1],
    ):
        bottom, arg = 0.0, -1
        if gen:
            for j in range(j0, j1):
                dn, hl, hu = t_den[j], t_hla[j], t_hua[j]
                if dn > 0:  # x dn <= nhi - 2 ds lo_a (slowest next x <= xhi'), and >= for xlo'
                    bound = (nhi - hl) / dn
                    if bound < top:
                        top, arg = bound, t_k[j]
                    bound = (nlo - hu) / dn
                    if bound > bottom:
                        bottom = bound
                elif dn < 0:
                    bound = (nhi - hl) / dn
                    if bound > bottom:
                        bottom = bound
                    bound = (nlo - hu) / dn
                    if bound < top:
                        top = bound
                elif nhi < hl or nlo > hu:
                    top = -1.0
        else:
            for j in range(j0, j1):
                bound = (nhi - t_hla[j]) / t_den[j]
                if bound < top:
                    top, arg = bound, t_k[j]
            if nlo == 0.0:
                bottom = zero
            else:
                if bs is None:
                    bs, _, (b_hua, b_den) = _raising(*kept.raising)
                for j in range(bs[i], bs[i + 1]):
                    bound = (nlo - b_hua[j]) / b_den[j]
                    if bound > bottom:
                        bottom = bound
        if top < bottom:
            raise InfeasibleError(
                f"the path cannot be followed within the limits near "
                f"s = {s[i]:.4g} of {knots[-1]:.4g}"
            )
        xlo[i] = nlo = bottom
        xhi[i] = nhi = top
        why[i] = arg
    if nlo > nhi:
        raise InfeasibleError("the path cannot start within the limits")
    return np.array(xlo), np.array(xhi), np.array(why)


def _raising(simple, hua, den, Yc):
    """Of the lines of the simple intervals, those that can raise xlo (for some xlo' > 0), as
    ``_flat`` gives them (2 ds up_a, den). Never needed with the symmetric lines of ``_lines``:
    x = 0, u = 0 is then always admissible, and xlo stays 0."""
    N = len(den)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        bot0 = np.where(simple, (0.0 - hua) / den, -np.inf)
        bot1 = (Yc - hua) / den
        cand = simple & (bot1 > 0.0)  # never above 0 for any xlo' <= Y: never raises xlo
        none = np.full(N, np.inf)
        keep = _needed(-bot0, -bot1, (Yc + np.abs(hua)) / den, cand, none, none, np.zeros(N))
    return _flat(keep, hua, den)


def _forward(xlo, xhi, why, h2, lo_a, lo_b, up_a, kept: _Kept | None = None):
    """The greedy forward pass: at each step the largest admissible u that stays controllable.
    Returns x (N + 1,) and per interval the line that bounds u (its index; -1: the next
    point's own bound, the velocity limit or an acceleration pair)."""
    N = len(h2)
    if kept is None:  # pruned for x <= xhi (as tight as it gets)
        kept = _prune(xhi[:-1], xhi[-1], h2, lo_a, lo_b, up_a)
    st, k_l, a_l, b_l = kept.starts, kept.line, kept.one, kept.two
    xi = float(xhi[0])  # the fastest start (the joints are at rest whatever x is, see above)
    x, args = [xi], []
    for h, nhi, nlo, j0, j1, k0, k1 in zip(
        h2.tolist(),
        xhi[1:].tolist(),
        xlo[1:].tolist(),
        st[N : 2 * N],  # rows N + i, N + i + 1: the lines that bound u from above
        st[N + 1 : 2 * N + 1],
        st[2 * N : 3 * N],  # rows 2 N + i ...: from below
        st[2 * N + 1 :],
    ):
        ui, arg = (nhi - xi) / h, -2  # -2: the controllable bound ahead
        floor = (nlo - xi) / h
        for j in range(j0, j1):
            bound = a_l[j] + b_l[j] * xi
            if bound < ui:
                ui, arg = bound, k_l[j]
        for j in range(k0, k1):
            bound = a_l[j] + b_l[j] * xi
            if bound > floor:
                floor = bound
        if ui < floor:  # rounding only: the interval is non-empty by construction
            ui = floor
        xi = xi + h * ui
        if xi > nhi:  # back onto the controllable set (rounding, see the module docstring)
            xi = nhi
        if xi < 0.0:
            xi = 0.0
        x.append(xi)
        args.append(arg)
    # the line that bounds u or, on the boundary ahead, the line that bounds xhi there (braking
    # for an axis's acceleration), or -1: the next point's own bound (its velocity limit, or an
    # acceleration pair)
    args = np.array(args)
    return np.array(x), np.where(args >= 0, args, why[1:])


def _usage(pp: PiecewisePoly, kind: np.ndarray, axis: np.ndarray, vmax, amax) -> np.ndarray:
    """Per grid interval, the share of its named constraint's limit in use (at its ends)."""
    h = pp.x[1:] - pp.x[:-1]
    n = pp.degree
    hk = h[:, None] ** np.arange(n)
    c = pp.c[np.arange(len(h)), :, axis]  # (N, n + 1): each interval's named axis
    share = []
    for nu, lim in ((1, vmax), (2, amax)):
        dc = c[:, nu:] * _factors(n, nu)  # the nu-th derivative's coefficients (N, n + 1 - nu)
        end = np.abs((dc * hk[:, : n + 1 - nu]).sum(axis=1))
        share.append(np.maximum(np.abs(dc[:, 0]), end) / lim[axis])
    return np.where(kind == 0, *share)


QUANTITY = ("vel", "acc", "jerk")  # kind 0, 1, 2


def _intervals(t, kind, axis, used):
    """Merge consecutive grid intervals (t[i], t[i + 1]) with the same constraint in use,
    (kind, axis), into (t0, t1, quantity, axis); intervals not ``used`` are dropped."""
    key = np.where(used, kind * (int(axis.max(initial=0)) + 1) + axis, -1)
    cut = (key[1:] != key[:-1]).nonzero()[0] + 1  # where a run of one key ends and the next starts
    starts = np.concatenate([[0], cut]).tolist()
    ends = np.concatenate([cut, [len(key)]]).tolist()
    return tuple(
        (float(t[i]), float(t[j]), QUANTITY[kind[i]], int(axis[i]))
        for i, j in zip(starts, ends)
        if used[i]
    )


LAW = Law(
    name="optimal",
    build=build,
    vias=("pass",),
    boundary=(),
    respects_limits=True,
    continuity=1,  # bang-bang acceleration: it jumps between grid intervals
    rest=1,
    summary="time-optimal along the spline path (TOPP-RA), within vel/acc limits",
    options=(GRID, KNOTS),
    uses=("vel", "acc"),
)
