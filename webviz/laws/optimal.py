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

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import InfeasibleError, InvalidInputError
from ..ppoly import PiecewisePoly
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
    length = float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum())
    s = _knots(q, knots) * length
    return s, CubicSpline(s, q, bc_type="clamped")


def _grid(knots: np.ndarray, n: int) -> np.ndarray:
    s = np.unique(np.concatenate([np.linspace(0.0, knots[-1], n + 1), knots]))
    keep = np.concatenate([[True], np.diff(s) > 1e-12 * knots[-1]])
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
    with np.errstate(divide="ignore"):
        xv = np.where(np.abs(d1) > 0, (v / np.abs(d1)) ** 2, np.inf).min(axis=1)
    c = np.concatenate([d1[:-1], d1[1:] + 2 * ds[:, None] * d2[1:]], axis=1)  # (N, 2D)
    e = np.concatenate([d2[:-1], d2[1:]], axis=1)
    lim = np.concatenate([a, a])
    tiny = 1e-12 * np.abs(d1).max()
    active = np.abs(c) > tiny
    inv = np.where(active, 1.0 / np.where(active, c, 1.0), 0.0)
    pos = c > 0
    lo_a = np.where(active, np.where(pos, -lim * inv, lim * inv), -np.inf)
    up_a = np.where(active, np.where(pos, lim * inv, -lim * inv), np.inf)
    b = np.where(active, -e * inv, 0.0)
    # a line with c = 0 bounds x alone: |e| x <= a
    with np.errstate(divide="ignore"):
        xq = np.where(~active & (np.abs(e) > 0), lim / np.abs(e), np.inf).min(axis=1)
        # a pair of lines: k's lower one meets l's upper one at x = (up_l - lo_k) / (b_k - b_l)
        # where b_k > b_l; lo = -up, so each pair {k, l} is one (up_k + up_l) / |b_k - b_l|
        k, l_ = np.triu_indices(c.shape[1], 1)
        num = up_a[:, k] + up_a[:, l_]  # (N, pairs), inf where a line is inactive
        den = np.abs(b[:, k] - b[:, l_])
        ok = (den > 0) & np.isfinite(num)
        pair = np.where(ok, num / np.where(ok, den, 1.0), np.inf).min(axis=1, initial=np.inf)
    xmax = np.minimum(np.minimum(xv[:-1], xq), pair)
    return xv, xmax, lo_a, b, up_a


def _compose(spline: CubicSpline, s, x, u, dt):
    """q(s(t)) on each interval as degree-6 polynomials in local time: (N, 7, D)."""
    knots = spline.x
    piece = np.clip(
        np.searchsorted(knots, 0.5 * (s[:-1] + s[1:]), side="right") - 1, 0, len(knots) - 2
    )
    c = spline.c[::-1, piece, :]  # (4, N, D) ascending in sigma = s - knot
    a0 = (s[:-1] - knots[piece])[:, None]
    a1 = np.sqrt(x[:-1])[:, None]
    a2 = (0.5 * u)[:, None]
    # powers of sigma(tau) = a0 + a1 tau + a2 tau^2, as coefficient arrays in tau (N, 7, 1)
    one = np.zeros((len(u), 7, 1))
    one[:, 0] = 1.0
    sig = np.zeros((len(u), 7, 1))
    sig[:, 0], sig[:, 1], sig[:, 2] = a0, a1, a2
    out = np.zeros((len(u), 7, c.shape[2]))
    power = one
    for k in range(4):
        out += power * c[k][:, None, :]
        if k < 3:
            nxt = np.zeros_like(power)
            nxt[:, :7] += power * a0[:, None]
            nxt[:, 1:] += power[:, :-1] * a1[:, None]
            nxt[:, 2:] += power[:, :-2] * a2[:, None]
            power = nxt
    return out


def build(spec: LawInput) -> Built:
    q = spec.waypoints
    vmax, amax = spec.limits.vel, spec.limits.acc
    grid = GRID.validate(spec.options.get("grid", DEFAULT_GRID))
    knots, spline = _path(q, spec.options.get("knots", KNOTS.default))
    s = _grid(knots, int(grid))
    d1, d2 = spline(s, 1), spline(s, 2)
    speed = np.linalg.norm(d1, axis=1)
    if speed[1:-1].min() <= 1e-9 * speed.max():
        i = int(np.argmin(speed[1:-1])) + 1
        raise InvalidInputError(
            f"the path through the waypoints has a cusp (it stops and turns back) at "
            f"s = {s[i]:.4g} of {knots[-1]:.4g}; move or remove a waypoint"
        )
    ds = np.diff(s)
    N = len(ds)
    xv, xmax, lo_a, lo_b, up_a = _lines(d1, d2, ds, vmax, amax)  # both lines share the slope
    # the path leaves and reaches its ends with q' = 0, so the joints are at rest there at any
    # path speed: the end may be reached with the largest x that its acceleration allows
    with np.errstate(divide="ignore"):
        end = float(np.min(np.where(np.abs(d2[-1]) > 0, amax / np.abs(d2[-1]), np.inf)))
    h2 = 2.0 * ds
    xlo, xhi, why = _backward(s, knots, xmax, end, h2, lo_a, lo_b, up_a)
    x, active_axis = _forward(xlo, xhi, why, h2, lo_a, lo_b, up_a)
    u = (x[1:] - x[:-1]) / (2.0 * ds)
    # name the constraints: line k is axis k % D; -1 is the velocity bound ahead
    D = q.shape[1]
    speed_axis = np.argmax(np.abs(d1[1:]) / vmax, axis=1)  # the axis whose speed binds
    on_speed = active_axis < 0
    active_kind = np.where(on_speed & (xhi[1:] >= xv[1:] * (1 - 1e-9)), 0, 1)
    active_axis = np.where(on_speed, speed_axis, active_axis % D)
    sd = np.sqrt(x)
    dt = 2.0 * ds / (sd[:-1] + sd[1:])
    if not np.all(np.isfinite(dt)) or np.any(dt <= 0):
        raise InfeasibleError(
            "the time scaling degenerated (a zero-speed interval); try a finer grid"
        )
    t = np.concatenate([[0.0], np.cumsum(dt)])
    pp = PiecewisePoly(t, _compose(spline, s, x, u, dt))

    # guarantee: the exact peaks between grid points, and the one slow-down that fixes them
    k = 1.0
    for nu, lim in ((1, vmax), (2, amax)):
        k = max(k, pp.peak_ratio(nu, lim) ** (1.0 / nu))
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
    at_knots = np.searchsorted(s, knots)
    times = t[at_knots] * scale
    times[-1] = pp.duration
    t_scaled = t * scale
    used = _usage(pp, active_kind, active_axis, vmax, amax) >= ACTIVE
    active = _intervals(t_scaled, active_kind, active_axis, used)
    return pp, times, {"active": active, "grid": N, "slowdown": k}


# ----------------------------------------------------------------------------- the two passes
#
# Both passes are sequential scalar recurrences over the grid, in plain Python floats. What makes
# them cheap is done beforehand, for all intervals at once: of each interval's lines, only those
# that can decide its step are kept (``_needed``), in their order, in flat lists of floats (no
# per-interval tuples: thousands of small containers per plan would feed the garbage
# collector). The recurrences themselves are the same operations on the same numbers as with
# every line, so the result is the same to the last bit (tests/test_perf_regressions.py).


def _needed(v0, v1, scale, cand, c0=None, c1=None, cscale=None):
    """Which affine functions of one variable on an interval (N, L: values ``v0`` and ``v1`` at
    its two ends, ``scale`` bounding their rounding) can be the smallest somewhere on it, among
    ``cand``: those whose values are not beaten at both ends, by far more than any rounding
    (1e-9 of the scales), by another candidate (the smallest at either end, or the competitor
    ``c0``, ``c1``, ``cscale`` (N,) that is always there). Where a function is beaten that way
    it is beaten everywhere on the interval (the difference of two affine functions is affine),
    and so it can neither be the minimum nor tie with it, in floating point too."""
    big = np.where(cand, v0, np.inf)
    rows = np.arange(len(v0))
    refs = [np.argmin(big, axis=1), np.argmin(np.where(cand, v1, np.inf), axis=1)]
    beaten = np.zeros(v0.shape, dtype=bool)
    with np.errstate(invalid="ignore"):
        for r in refs:
            ok = cand[rows, r][:, None]
            eps = 1e-9 * (scale + scale[rows, r][:, None])
            beaten |= ok & (v0[rows, r][:, None] < v0 - eps) & (v1[rows, r][:, None] < v1 - eps)
        if c0 is not None:
            eps = 1e-9 * (scale + cscale[:, None])
            beaten |= (c0[:, None] < v0 - eps) & (c1[:, None] < v1 - eps)
    return cand & ~beaten


def _flat(keep, *columns):
    """The kept entries of (N, L) columns, row by row in order, as flat lists, and each row's
    start in them (N + 1,)."""
    counts = keep.sum(axis=1)
    starts = np.concatenate([[0], np.cumsum(counts)]).tolist()
    return starts, [c[keep].tolist() for c in columns]


def _backward(s, knots, xm, end, h2, lo_a, lo_b, up_a):
    """The controllable interval [xlo, xhi] at each grid point (rest at the end): the x from
    which some admissible u lands inside the next interval. Also, per point, the line whose
    braking bounds xhi there (-1: the point's own bound). Returns (xlo, xhi, why) arrays."""
    N, L = lo_a.shape
    active = np.isfinite(lo_a)
    den = 1.0 + h2[:, None] * lo_b
    hla, hua = h2[:, None] * lo_a, h2[:, None] * up_a
    line = np.broadcast_to(np.arange(L), (N, L))
    Y = np.append(xm[1:], end)  # no x beyond this at the next point: xhi' <= Y, xlo' <= xhi'
    # an interval whose lines all have den > 0 (all but very coarse grids): its xhi is the
    # smallest of (xhi' - 2 ds lo_a) / den, increasing in xhi', and its xlo the largest of
    # (xlo' - 2 ds up_a) / den; any other goes line by line through every case
    general = (active & (den <= 0.0)).any(axis=1) | ~np.isfinite(Y)
    simple = active & ~general[:, None]
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        Yc = np.where(general, 0.0, Y)[:, None]
        top0 = np.where(simple, (0.0 - hla) / den, np.inf)
        # a line already at or above the point's own bound at xhi' = 0 never lowers xhi
        cand = simple & (top0 < xm[:, None])
        top1 = (Yc - hla) / den
        scale = (Yc + np.abs(hla)) / den
        top = _needed(top0, top1, scale, cand)
        bot0 = np.where(simple, (0.0 - hua) / den, -np.inf)
        bot1 = (Yc - hua) / den
        cand = simple & (bot1 > 0.0)  # never above 0 for any xlo' <= Y: never raises xlo
        bot = _needed(-bot0, -bot1, (Yc + np.abs(hua)) / den, cand)
        at_zero = np.maximum(np.where(bot, bot0, 0.0).max(axis=1), 0.0)  # xlo for xlo' = 0
    ts, (t_k, t_hla, t_den) = _flat(top, line, hla, den)
    bs, (b_hua, b_den) = _flat(bot, hua, den)
    gs, (g_k, g_den, g_hla, g_hua) = _flat(active & general[:, None], line, den, hla, hua)
    xm, at_zero, general = xm.tolist(), at_zero.tolist(), general.tolist()
    xlo, xhi, why = [0.0] * (N + 1), [0.0] * (N + 1), [-1] * (N + 1)
    xhi[N] = end
    for i in range(N - 1, -1, -1):
        top, bottom, arg = xm[i], 0.0, -1
        nhi, nlo = xhi[i + 1], xlo[i + 1]
        if general[i]:
            for j in range(gs[i], gs[i + 1]):
                dn, hl, hu = g_den[j], g_hla[j], g_hua[j]
                if dn > 0:  # x dn <= nhi - 2 ds lo_a (slowest next x <= xhi'), and >= for xlo'
                    bound = (nhi - hl) / dn
                    if bound < top:
                        top, arg = bound, g_k[j]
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
            for j in range(ts[i], ts[i + 1]):
                bound = (nhi - t_hla[j]) / t_den[j]
                if bound < top:
                    top, arg = bound, t_k[j]
            if nlo == 0.0:
                bottom = at_zero[i]
            else:
                for j in range(bs[i], bs[i + 1]):
                    bound = (nlo - b_hua[j]) / b_den[j]
                    if bound > bottom:
                        bottom = bound
        if top < bottom:
            raise InfeasibleError(
                f"the path cannot be followed within the limits near "
                f"s = {s[i]:.4g} of {knots[-1]:.4g}"
            )
        xlo[i], xhi[i], why[i] = bottom, top, arg
    if xlo[0] > xhi[0]:
        raise InfeasibleError("the path cannot start within the limits")
    return np.array(xlo), np.array(xhi), np.array(why)


def _forward(xlo, xhi, why, h2, lo_a, lo_b, up_a):
    """The greedy forward pass: at each step the largest admissible u that stays controllable.
    Returns x (N + 1,) and per interval the line that bounds u (its index; -1: the next
    point's own bound, the velocity limit or an acceleration pair)."""
    N, L = lo_a.shape
    active = np.isfinite(lo_a)
    line = np.broadcast_to(np.arange(L), (N, L))
    X = xhi[:-1][:, None]  # x_i lies in [0, xhi_i] (the pass keeps it there)
    h = h2[:, None]
    with np.errstate(invalid="ignore", over="ignore"):
        up0 = np.where(active, up_a, np.inf)
        up1 = up0 + lo_b * X
        scale = np.abs(up0) + np.abs(lo_b) * X
        # the competitor: the controllable bound ahead, (xhi' - x) / 2 ds
        c0, c1, cs = xhi[1:] / h2, (xhi[1:] - X[:, 0]) / h2, (xhi[1:] + X[:, 0]) / h2
        up = _needed(up0, up1, scale, active, c0, c1, cs)
        lo0 = np.where(active, lo_a, -np.inf)
        lo1 = lo0 + lo_b * X
        scale = np.abs(lo0) + np.abs(lo_b) * X
        f0, f1, fs = xlo[1:] / h2, (xlo[1:] - X[:, 0]) / h2, (xlo[1:] + X[:, 0]) / h2
        lo = _needed(-lo0, -lo1, scale, active, -f0, -f1, fs)
    del h
    us, (u_k, u_a, u_b) = _flat(up, line, up_a, lo_b)
    fs_, (f_a, f_b) = _flat(lo, lo_a, lo_b)
    h2l, xhi_l, xlo_l, why_l = h2.tolist(), xhi.tolist(), xlo.tolist(), why.tolist()
    x = [0.0] * (N + 1)
    axis = [0] * N
    xi = x[0] = xhi_l[0]  # the fastest start (the joints are at rest whatever x is, see above)
    for i in range(N):
        h = h2l[i]
        nhi = xhi_l[i + 1]
        ui, arg = (nhi - xi) / h, -2  # -2: the controllable bound ahead
        floor = (xlo_l[i + 1] - xi) / h
        for j in range(us[i], us[i + 1]):
            bound = u_a[j] + u_b[j] * xi
            if bound < ui:
                ui, arg = bound, u_k[j]
        for j in range(fs_[i], fs_[i + 1]):
            bound = f_a[j] + f_b[j] * xi
            if bound > floor:
                floor = bound
        if ui < floor:  # rounding only: the interval is non-empty by construction
            ui = floor
        if arg >= 0:
            axis[i] = arg
        elif why_l[i + 1] >= 0:  # on the boundary ahead: braking for an axis's acceleration
            axis[i] = why_l[i + 1]
        else:  # the next point's own bound: its velocity limit (or an acceleration pair)
            axis[i] = -1
        xi = xi + h * ui
        if xi > nhi:  # back onto the controllable set (rounding, see the module docstring)
            xi = nhi
        if xi < 0.0:
            xi = 0.0
        x[i + 1] = xi
    return np.array(x), np.array(axis)


def _usage(pp: PiecewisePoly, kind: np.ndarray, axis: np.ndarray, vmax, amax) -> np.ndarray:
    """Per grid interval, the share of its named constraint's limit in use (at its ends)."""
    h = np.diff(pp.x)
    rows = np.arange(len(h))
    out = np.zeros(len(h))
    for k, nu, lim in ((0, 1, vmax), (1, 2, amax)):
        dc = pp.derivative_coefficients(nu)[rows, :, axis]  # (N, d + 1) on each named axis
        start = np.abs(dc[:, 0])
        end = np.abs((dc * h[:, None] ** np.arange(dc.shape[1])).sum(axis=1))
        out = np.where(kind == k, np.maximum(start, end) / lim[axis], out)
    return out


QUANTITY = ("vel", "acc", "jerk")  # kind 0, 1, 2


def _intervals(t, kind, axis, used):
    """Merge consecutive grid intervals (t[i], t[i + 1]) with the same constraint in use,
    (kind, axis), into (t0, t1, quantity, axis); intervals not ``used`` are dropped."""
    key = np.where(used, kind * (int(axis.max(initial=0)) + 1) + axis, -1)
    cut = np.flatnonzero(np.diff(key)) + 1  # where a run of one key ends and the next starts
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
