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
        num = up_a[:, None, :] - lo_a[:, :, None]  # pair (k lower, l upper): (N, 2D, 2D)
        den = b[:, :, None] - b[:, None, :]
        ok = (den > 0) & np.isfinite(num)
        pair = np.where(ok, num / np.where(ok, den, 1.0), np.inf).min(axis=(1, 2))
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

    # backward pass: the controllable interval [xlo, xhi] at each grid point (rest at the end):
    # the x from which some admissible u lands inside the next interval
    xlo, xhi = [0.0] * (N + 1), [0.0] * (N + 1)
    # the path leaves and reaches its ends with q' = 0, so the joints are at rest there at any
    # path speed: the end may be reached with the largest x that its acceleration allows
    with np.errstate(divide="ignore"):
        xhi[N] = float(np.min(np.where(np.abs(d2[-1]) > 0, amax / np.abs(d2[-1]), np.inf)))
    why = [-1] * (N + 1)  # the line whose braking bounds xhi (-1: the point's own bound)
    h2 = 2.0 * ds
    active = np.isfinite(lo_a)
    den = 1.0 + h2[:, None] * lo_b
    rows = []  # per interval, its active lines: (k, den, 2 ds lo_a, 2 ds up_a, lo_a, up_a, b)
    for i, (act, dn, la, ua, b) in enumerate(
        zip(active.tolist(), den.tolist(), lo_a.tolist(), up_a.tolist(), lo_b.tolist())
    ):
        h = float(h2[i])
        rows.append(
            [
                (k, dn[k], h * la[k], h * ua[k], la[k], ua[k], b[k])
                for k in range(len(act))
                if act[k]
            ]
        )
    xm = xmax.tolist()
    for i in range(N - 1, -1, -1):
        top, bottom, arg = xm[i], 0.0, -1
        nhi, nlo = xhi[i + 1], xlo[i + 1]
        for k, dn, hla, hua, _, _, _ in rows[i]:
            if dn > 0:  # x dn <= nhi - 2 ds lo_a (slowest next x <= xhi'), and >= for xlo'
                bound = (nhi - hla) / dn
                if bound < top:
                    top, arg = bound, k
                bound = (nlo - hua) / dn
                if bound > bottom:
                    bottom = bound
            elif dn < 0:
                bound = (nhi - hla) / dn
                if bound > bottom:
                    bottom = bound
                bound = (nlo - hua) / dn
                if bound < top:
                    top = bound
            elif nhi < hla or nlo > hua:
                top = -1.0
        if top < bottom:
            raise InfeasibleError(
                f"the path cannot be followed within the limits near "
                f"s = {s[i]:.4g} of {knots[-1]:.4g}"
            )
        xlo[i], xhi[i], why[i] = bottom, top, arg
    if xlo[0] > xhi[0]:
        raise InfeasibleError("the path cannot start within the limits")

    # forward pass: the largest admissible u that stays controllable
    x = [0.0] * (N + 1)
    active_axis = [0] * N
    active_kind = [1] * N  # 0 vel, 1 acc
    xi = x[0] = xhi[0]  # the fastest start (the joints are at rest whatever x is, see above)
    h2l = h2.tolist()
    for i in range(N):
        h = h2l[i]
        ui, arg = (xhi[i + 1] - xi) / h, -2  # -2: the controllable bound ahead
        floor = (xlo[i + 1] - xi) / h
        for k, _, _, _, la, ua, b in rows[i]:
            up = ua + b * xi
            if up < ui:
                ui, arg = up, k
            lo = la + b * xi
            if lo > floor:
                floor = lo
        if ui < floor:  # rounding only: the interval is non-empty by construction
            ui = floor
        if arg >= 0:
            active_axis[i] = arg
        elif why[i + 1] >= 0:  # on the boundary ahead: braking for an axis's acceleration
            active_axis[i] = why[i + 1]
        else:  # the next point's own bound: its velocity limit (or an acceleration pair)
            active_axis[i] = -1
        xi = xi + h * ui
        if xi > xhi[i + 1]:  # back onto the controllable set (rounding, see the docstring)
            xi = xhi[i + 1]
        if xi < 0.0:
            xi = 0.0
        x[i + 1] = xi
    x = np.array(x)
    u = (x[1:] - x[:-1]) / (2.0 * ds)
    # name the constraints: line k is axis k % D; -1 is the velocity bound ahead
    D = q.shape[1]
    active_axis = np.array(active_axis)
    speed_axis = np.argmax(np.abs(d1[1:]) / vmax, axis=1)  # the axis whose speed binds
    on_speed = active_axis < 0
    active_kind = np.where(on_speed & (np.array(xhi[1:]) >= xv[1:] * (1 - 1e-9)), 0, 1)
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
    out = []
    start = None
    for i in range(len(kind) + 1):
        same = (
            start is not None
            and i < len(kind)
            and used[i]
            and kind[i] == kind[start]
            and axis[i] == axis[start]
        )
        if start is not None and not same:
            out.append((float(t[start]), float(t[i]), QUANTITY[kind[start]], int(axis[start])))
            start = None
        if start is None and i < len(kind) and used[i]:
            start = i
    return tuple(out)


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
