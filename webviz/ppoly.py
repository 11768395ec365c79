"""Piecewise polynomials: the exact form every trajectory law in webviz produces.

A ``PiecewisePoly`` holds breakpoints ``x`` (m + 1,) and coefficients ``c`` (m, n + 1, D) in the
local power basis: on piece i, ``p(t) = sum_k c[i, k] (t - x[i])**k`` for every axis. Values and
derivatives are evaluated exactly (no finite differences), peaks are found exactly (critical
points from the eigenvalues of companion matrices), and time scaling is exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, cached_property

import numpy as np

EVAL_BUDGET = 1 << 18  # floats per block of samples (2 MB): its temporaries, and a matrix
# product small enough that OpenBLAS keeps it on one thread (m n k <= 4 x 65536); a threaded
# one waits for the other core, which on a busy machine costs milliseconds at the 90th percentile
RUN_LENGTH = 32  # sorted samples per piece (on average) from which evaluation goes piece by piece


def eval_block(n1: int, D: int) -> int:
    """Samples per block when evaluating coefficients (n1 per axis) of D axes: each block's
    temporaries (its pieces' coefficient matrices, n1 x 4 D per sample) stay near
    ``EVAL_BUDGET`` floats."""
    return max(64, EVAL_BUDGET // (n1 * 4 * D))


@cache
def _factors(n: int, nu: int) -> np.ndarray:
    """k (k-1) ... (k-nu+1) for k = nu..n: the factors d^nu/dt^nu brings down from t^k."""
    return np.array([math.prod(range(k - nu + 1, k + 1)) for k in range(nu, n + 1)], float)


@dataclass(frozen=True, eq=False)
class PiecewisePoly:
    x: np.ndarray  # (m + 1,) breakpoints, increasing
    c: np.ndarray  # (m, n + 1, D) ascending local coefficients

    @property
    def degree(self) -> int:
        return self.c.shape[1] - 1

    @property
    def dim(self) -> int:
        return self.c.shape[2]

    @property
    def duration(self) -> float:
        return float(self.x[-1] - self.x[0])

    def derivative_coefficients(self, nu: int) -> np.ndarray:
        """Coefficients (m, n + 1 - nu, D) of the nu-th derivative (zeros if nu > n)."""
        n = self.degree
        if nu > n:
            return np.zeros((len(self.c), 1, self.dim))
        return self.c[:, nu:, :] * _factors(n, nu)[None, :, None]

    @cached_property
    def _eval_matrix(self) -> np.ndarray:
        """(m, n + 1, 4 D): powers of tau times this give the value and 3 derivatives at once."""
        m, n1, D = self.c.shape
        M = _derivative_maps(n1) @ self.c[:, None]  # (m, 4, n1, D)
        return M.transpose(0, 2, 1, 3).reshape(m, n1, 4 * D)

    def evaluate(self, t, orders=(0, 1, 2, 3), *, block: int | None = None) -> list[np.ndarray]:
        """[p^(nu)(t) for nu in orders], each (N, D). t outside [x0, xm] extends the end pieces.

        Memory is O(N) whatever the number of pieces: the values are written into one
        (N, 4 D) array ``block`` samples at a time (default ``eval_block``: each block's
        temporaries near ``EVAL_BUDGET`` floats). Sorted times with runs of samples per piece
        (always when there are at most 12 pieces) go piece by piece (one matrix product per
        run), others gather each sample's coefficients; either way every sample's arithmetic
        is the same in any block, so the result does not depend on ``block``."""
        t = np.asarray(t, dtype=float).reshape(-1)
        m, n1, D = self.c.shape
        M = self._eval_matrix
        n = len(t)
        step = max(1, int(block)) if block else eval_block(n1, D)
        out = np.empty((n, 4 * D))
        if m == 1:
            x0 = self.x[0]
            for a in range(0, n, step):
                b = min(a + step, n)
                _times_powers(t[a:b] - x0, M[0], out[a:b])
        else:
            idx = np.clip(np.searchsorted(self.x, t, side="right") - 1, 0, m - 1)
            runs = (m <= 12 or n >= RUN_LENGTH * m) and n > 1 and np.all(idx[1:] >= idx[:-1])
            if runs:  # sorted, with runs of samples on each piece
                bounds = np.searchsorted(idx, np.arange(m + 1), side="left").tolist()
                for i in range(m):
                    xi = self.x[i]
                    for a in range(bounds[i], bounds[i + 1], step):
                        b = min(a + step, bounds[i + 1])
                        _times_powers(t[a:b] - xi, M[i], out[a:b])
            else:
                for a in range(0, n, step):
                    b = min(a + step, n)
                    i = idx[a:b]
                    tau = t[a:b] - self.x[i]
                    G = M[i]  # (block, n1, 4 D): each sample's own coefficients
                    acc = out[a:b]
                    acc[:] = G[:, 0]
                    power = np.ones_like(tau)
                    for k in range(1, n1):
                        power *= tau
                        acc += power[:, None] * G[:, k]
        out = out.reshape(n, 4, D)
        return [out[:, nu] if nu < 4 else np.zeros((n, D)) for nu in orders]

    def __call__(self, t, nu: int = 0) -> np.ndarray:
        return self.evaluate(t, (nu,))[0]

    def scaled(self, factor: float) -> PiecewisePoly:
        """The same path traversed ``factor`` times slower: p_new(t) = p(t / factor)."""
        k = np.arange(self.degree + 1)
        return PiecewisePoly(self.x * factor, self.c / factor ** k[None, :, None])

    def peaks(self, nu: int) -> tuple[np.ndarray, np.ndarray]:
        """Exact max |p^(nu)| over the whole domain, per axis, and the time where it occurs.

        Candidates are both ends of every piece and the critical points inside. A piece's
        Bernstein coefficients bound the polynomial on it (convex hull property): only the
        (piece, axis) pairs whose bound beats the best end value by 1e-12 of it are looked at
        further, first at 7 points inside (a better value to beat), then, those that still
        could, by their critical points.
        """
        dc = self.derivative_coefficients(nu)  # (m, d + 1, D)
        m, d1, D = dc.shape
        h = np.diff(self.x)
        unit = dc * (h[:, None, None] ** np.arange(d1)[None, :, None])  # on [0, 1]
        start, end = np.abs(unit[:, 0, :]), np.abs(unit.sum(axis=1))  # (m, D)
        ends = np.where(end > start, end, start)
        i_best = ends.argmax(axis=0)
        cols = np.arange(D)
        peak = ends[i_best, cols]
        where = self.x[i_best] + np.where(end[i_best, cols] > start[i_best, cols], h[i_best], 0.0)
        crit = self.derivative_coefficients(nu + 1)
        if crit.shape[1] < 2:
            return peak, where
        bound = np.abs(_to_bernstein(unit)).max(axis=1)
        p, a = np.nonzero(bound > peak * (1 + 1e-12))  # pairs that could beat the ends
        if len(p) == 0:
            return peak, where
        inside = np.abs(unit[p, :, a] @ _probe_powers(d1)[:, 1:-1])  # (n, 7) values inside
        j = inside.argmax(axis=1)
        _better(peak, where, a, inside[np.arange(len(p)), j], self.x[p] + _PROBES[1 + j] * h[p])
        need = np.nonzero(bound[p, a] > peak[a] * (1 + 1e-12))[0]
        if len(need) == 0:
            return peak, where
        pn, an = p[need], a[need]
        roots = _unit_roots(crit[pn, :, an][:, :, None], h[pn])[:, 0, :]  # (k, r) in [0, h]
        powers = np.nan_to_num(roots)[..., None] ** np.arange(d1)  # (k, r, d + 1)
        values = np.abs(np.einsum("krj,kj->kr", powers, dc[pn, :, an]))
        values = np.where(np.isnan(roots), -np.inf, values)
        r = values.argmax(axis=1)
        rows = np.arange(len(pn))
        _better(peak, where, an, values[rows, r], self.x[pn] + np.nan_to_num(roots[rows, r]))
        return peak, where

    def taylor(self, t, piece, K: int) -> np.ndarray:
        """Normalised Taylor coefficients (K + 1, n, D) at times ``t`` (n,) of the polynomials of
        ``piece`` (n,): at a breakpoint, ``piece`` picks the left or the right limit."""
        t = np.asarray(t, dtype=float)
        piece = np.asarray(piece)
        d1 = self.c.shape[1]
        if d1 == 2:  # straight pieces (the linear law's): the value and the velocity, directly
            c = self.c[piece]
            out = np.zeros((K + 1, len(t), self.c.shape[2]))
            out[0] = c[:, 0] + c[:, 1] * (t - self.x[piece])[:, None]
            if K:
                out[1] = c[:, 1]
            return out
        P = _powers(t - self.x[piece], d1)  # (d1, n)
        out = np.zeros((K + 1, len(t), self.c.shape[2]))
        for k in range(min(K, d1 - 1) + 1):
            w = self.c[:, k:, :]  # C(j, k) c_j, j >= k, weighted per piece, then gathered
            if k:
                w = w * _binomials(d1 - 1, k)[None, :, None]
            out[k] = np.einsum("njd,jn->nd", w[piece], P[: d1 - k])
        return out

    def extrema(self, nu: int = 0, which: str = "both"):
        """Exact (min, time of min, max, time of max) of p^(nu) per axis over the whole domain
        (``which="min"``: (min, time of min) only).

        Candidates are the ends of every piece and the critical points inside the pieces whose
        Bernstein hull could beat the best end value.
        """
        dc = self.derivative_coefficients(nu)
        m, d1, D = dc.shape
        h = np.diff(self.x)
        unit = dc * (h[:, None, None] ** np.arange(d1)[None, :, None])
        start, end = unit[:, 0, :], unit.sum(axis=1)  # (m, D)
        cols = np.arange(D)
        out = []
        for sign in (-1.0,) if which == "min" else (-1.0, 1.0):  # min as the max of -p
            s_start, s_end = sign * start, sign * end
            ends = np.maximum(s_start, s_end)
            i = ends.argmax(axis=0)
            best = ends[i, cols]
            when = self.x[i] + np.where(s_end[i, cols] > s_start[i, cols], h[i], 0.0)
            if d1 > 2:
                bern = sign * _to_bernstein(unit)
                tiny = 1e-12 * np.maximum(np.abs(best), 1e-300)
                pieces = np.nonzero((bern.max(axis=1) > best + tiny).any(axis=1))[0]
                if len(pieces):
                    crit = self.derivative_coefficients(nu + 1)[pieces]
                    roots = _unit_roots(crit, h[pieces])  # (p, D, r)
                    powers = np.nan_to_num(roots)[..., None] ** np.arange(d1)
                    values = sign * np.einsum("pdrk,pkd->pdr", powers, dc[pieces])
                    values = np.where(np.isnan(roots), -np.inf, values)
                    flat = values.transpose(1, 0, 2).reshape(D, -1)
                    j = flat.argmax(axis=1)
                    inner = flat[cols, j]
                    pi, ri = np.unravel_index(j, (len(pieces), roots.shape[2]))
                    better = inner > best
                    when = np.where(better, self.x[pieces[pi]] + roots[pi, cols, ri], when)
                    best = np.where(better, inner, best)
            out += [sign * best, when]
        return tuple(out)

    def bounds(self, nu: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Cheap enclosure (lo, hi) of p^(nu) per axis: the Bernstein hulls of the pieces."""
        lo, hi = self.piece_bounds(nu)
        return lo.min(axis=0), hi.max(axis=0)

    def subdivided(self, k: int) -> PiecewisePoly:
        """The same function on every piece cut in k equal parts (tighter hulls)."""
        h = np.diff(self.x)
        starts = (self.x[:-1, None] + h[:, None] * (np.arange(k) / k)[None]).ravel()
        x = np.append(starts, self.x[-1])
        piece = np.repeat(np.arange(len(h)), k)
        c = self.taylor(starts, piece, self.degree).transpose(1, 0, 2)  # (m k, d + 1, D)
        return PiecewisePoly(x, c)

    def piece_bounds(self, nu: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Enclosures (lo, hi), each (m, D), of p^(nu) on every piece (Bernstein hulls)."""
        dc = self.derivative_coefficients(nu)
        d1 = dc.shape[1]
        h = np.diff(self.x)
        unit = dc * (h[:, None, None] ** np.arange(d1)[None, :, None])
        bern = _to_bernstein(unit)
        return bern.min(axis=1), bern.max(axis=1)

    def spans(self, nu: int, lo: np.ndarray, hi: np.ndarray, tol: np.ndarray) -> list[tuple]:
        """Where p^(nu) leaves [lo - tol, hi + tol] (per axis; +-inf for no bound), exactly:
        a list of (axis, t0, t1, time of the largest excess, value there), one per contiguous
        stretch, in time order per axis. Roots are found for all pieces, axes and both sides
        at once (and the critical points once, where a stretch needs its peak)."""
        dc = self.derivative_coefficients(nu)
        m, d1, D = dc.shape
        h = np.diff(self.x)
        parts = []  # per side: (sign, bound (D,), candidate pieces, axes)
        for sign, bound in ((1.0, hi + tol), (-1.0, lo - tol)):
            bound = np.broadcast_to(np.asarray(bound, dtype=float), (D,))
            ok = np.isfinite(bound)
            if not ok.any():
                continue
            g = sign * dc
            unit = g * (h[:, None, None] ** np.arange(d1)[None, :, None])
            bern = _to_bernstein(unit).max(axis=1)
            pieces, axes = np.nonzero((bern - sign * np.where(ok, bound, 0.0) > 0) & ok)
            if len(pieces):
                parts.append((sign, bound, pieces, axes))
        if not parts:
            return []
        coef = np.concatenate([sign * dc[p_, :, a_] for sign, _, p_, a_ in parts])  # (n, d1)
        coef[:, 0] -= np.concatenate([sign * bound[a_] for sign, bound, _, a_ in parts])
        side = np.concatenate([np.full(len(p_), sign) for sign, _, p_, _ in parts])
        pieces = np.concatenate([p_ for _, _, p_, _ in parts])
        axes = np.concatenate([a_ for _, _, _, a_ in parts])
        excess0 = np.concatenate([sign * bound[a_] for sign, bound, _, a_ in parts])
        hp = h[pieces]
        roots = _unit_roots(coef[:, :, None], hp)[:, 0, :] if d1 > 1 else np.zeros((len(pieces), 0))
        cuts = np.concatenate([np.zeros((len(pieces), 1)), roots, hp[:, None]], axis=1)
        cuts = np.minimum(np.sort(np.where(np.isnan(cuts), np.inf, cuts), axis=1), hp[:, None])
        mids = 0.5 * (cuts[:, :-1] + cuts[:, 1:])
        val = np.einsum("nk,njk->nj", coef, mids[:, :, None] ** np.arange(d1)[None, None, :])
        inside = (val > 0) & (cuts[:, 1:] > cuts[:, :-1])
        hit = inside.any(axis=1)
        croot = np.full((len(pieces), max(d1 - 2, 0)), np.nan)
        crit = self.derivative_coefficients(nu + 1) if d1 > 2 else None
        if crit is not None and hit.any():  # the critical points, where a stretch needs them
            croot[hit] = _unit_roots(crit[pieces[hit], :, axes[hit]][:, :, None], hp[hit])[:, 0, :]
        raw = dc[pieces, :, axes]  # (n, d + 1): the derivative itself, for the peak
        found = []  # (axis, t0, t1, t_peak, value, excess)
        for i, j in zip(*np.nonzero(inside)):
            a, b = cuts[i, j], cuts[i, j + 1]
            cand = np.concatenate(
                [[a, b, 0.5 * (a + b)], croot[i][(croot[i] >= a) & (croot[i] <= b)]]
            )
            vals = (cand[:, None] ** np.arange(d1)) @ raw[i]
            k = int(np.argmax(side[i] * vals))
            x0 = self.x[pieces[i]]
            found.append(
                (
                    int(axes[i]),
                    x0 + a,
                    x0 + b,
                    x0 + cand[k],
                    float(vals[k]),
                    side[i] * vals[k] - excess0[i],
                )
            )
        found.sort()
        out, last = [], None
        gap = 1e-12 * max(self.duration, 1e-300)
        for s_ in found:
            if last is not None and s_[0] == last[0] and s_[1] <= last[2] + gap:
                best = last if last[5] >= s_[5] else s_
                last = (last[0], last[1], max(last[2], s_[2]), best[3], best[4], best[5])
                continue
            if last is not None:
                out.append(last[:5])
            last = s_
        if last is not None:
            out.append(last[:5])
        return out

    def peak_ratio(self, nu: int, limit: np.ndarray) -> float:
        """max over axes of (exact max |p^(nu)|) / limit, but cheaper than ``peaks``.

        A piece's Bernstein coefficients bound the polynomial on it (convex hull property):
        pieces whose bound is within the limit need no root finding, and of the others only
        the axes over it; values at a few points of each give the largest ratio found so far,
        and only those whose bound could beat it by more than 1e-12 of it get their critical
        points (``peaks`` prunes the same way). Whenever the exact ratio is above 1 the result
        is it, to rounding and that 1e-12; otherwise it is at most 1.
        """
        dc = self.derivative_coefficients(nu)  # (m, d + 1, D)
        m, d1, D = dc.shape
        h = np.diff(self.x)
        unit = dc * (h[:, None, None] ** np.arange(d1)[None, :, None])  # on [0, 1]
        bern = np.abs(_to_bernstein(unit)).max(axis=1)
        limit = np.broadcast_to(np.asarray(limit, dtype=float), (D,))
        ratio = bern / limit  # (m, D), >= the true ratio on each piece
        over = ratio > 1.0
        if not over.any():
            return float(ratio.max())
        p, a = np.nonzero(over)  # (piece, axis) pairs whose bound is over the limit
        u, lim = unit[p, :, a], limit[a]  # (n, d + 1) on [0, 1]
        found = np.abs(u @ _probe_powers(d1)).max(axis=1) / lim  # values at 9 points, ends too
        best = found.max()
        crit = self.derivative_coefficients(nu + 1)
        inner = np.nonzero(ratio[p, a] > best * (1 + 1e-12))[0]
        if crit.shape[1] >= 2 and len(inner):  # the critical points, where they can matter
            pi, ai = p[inner], a[inner]
            roots = _unit_roots(crit[pi, :, ai][:, :, None], h[pi])[:, 0, :]  # (k, r), NaN pad
            powers = np.nan_to_num(roots)[..., None] ** np.arange(d1)  # (k, r, d + 1)
            values = np.abs(np.einsum("krj,kj->kr", powers, dc[pi, :, ai]))
            values = np.where(np.isnan(roots), -np.inf, values).max(axis=1, initial=-np.inf)
            best = max(best, float((values / lim[inner]).max()))
        return float(max(best, ratio[~over].max(initial=0.0)))

    def slowdown(self, limits: dict) -> float:
        """The smallest k >= 1 such that ``scaled(k)`` keeps each p^(nu) within ``limits[nu]``
        (per axis), for all the orders given: max(1, peak_ratio(nu) ** (1 / nu) over them),
        since the nu-th derivative's peaks scale as 1 / k**nu.

        Pruned as ``peak_ratio`` is, but against the largest k found so far over all the
        orders, and one root finding serves them all: only the (piece, axis) pairs whose
        Bernstein bound could beat it by more than 1e-12 of it get their critical points.
        Whenever the exact k is above 1 the result is it, to rounding and that 1e-12. Orders
        nu >= 1.
        """
        h = self.x[1:] - self.x[:-1]
        hk = h[:, None] ** np.arange(self.c.shape[1])  # (m, n + 1)
        best, parts = 1.0, []
        for nu, limit in limits.items():
            dc = self.derivative_coefficients(nu)  # (m, d + 1, D)
            d1 = dc.shape[1]
            unit = dc * hk[:, :d1, None]  # on [0, 1]
            limit = np.asarray(limit, dtype=float)
            if limit.shape != (dc.shape[2],):
                limit = np.broadcast_to(limit, (dc.shape[2],))
            ratio = _hull(unit) / limit  # (m, D), >= the true ratio
            p, a = (ratio > 1.0).nonzero()  # (piece, axis) pairs whose bound is over the limit
            if len(p) == 0:
                continue
            found = np.abs(unit[p, :, a] @ _probe_powers(d1)).max(axis=1) / limit[a]  # 9 points
            best = max(best, float(found.max()) ** (1.0 / nu))
            if d1 > 2:  # else the peaks are at the ends, among the points
                parts.append((nu, dc, p, a, ratio[p, a], limit[a]))
        # the critical points of the pairs that could still beat it, for all the orders in one
        # batch of companion matrices: a lower degree p^(nu + 1) (in tau in [0, h]) is raised to
        # the highest by factors (tau + 2 h), whose root is outside the piece (and ignored)
        rows = []
        for nu, dc, p, a, bound, lim in parts:
            i = (bound > best**nu * (1 + 1e-12)).nonzero()[0]
            if len(i):
                p, a = p[i], a[i]
                crit = self.c[p, nu + 1 :, a] * _factors(self.degree, nu + 1)  # p^(nu + 1)
                rows.append((nu, dc[p, :, a], crit, p, lim[i]))
        if not rows:
            return best
        width = max(r[2].shape[1] for r in rows)
        crit = []
        for _, _, cr, p, _ in rows:
            for _ in range(width - cr.shape[1]):
                up = np.zeros((len(p), cr.shape[1] + 1))
                up[:, 1:] = cr
                up[:, :-1] += (2.0 * h[p])[:, None] * cr
                cr = up
            crit.append(cr)
        pieces = np.concatenate([r[3] for r in rows])
        roots = _unit_roots(np.concatenate(crit)[:, :, None], h[pieces])[:, 0, :]  # (K, r)
        powers = np.where(np.isnan(roots), 0.0, roots)[..., None] ** np.arange(width + 1)
        k = 0
        for nu, dc, _, p, lim in rows:
            r = slice(k, k + len(p))
            values = np.abs(np.einsum("krj,kj->kr", powers[r, :, : dc.shape[1]], dc))
            values = np.where(np.isnan(roots[r]), -np.inf, values).max(axis=1)
            best = max(best, float((values / lim).max()) ** (1.0 / nu))
            k += len(p)
        return best

    def jumps(self, nu: int, *, rest_outside: bool = True, rtol: float = 1e-9) -> np.ndarray:
        """Times (with axis) where p^(nu) is discontinuous: interior breakpoints and, with
        ``rest_outside``, the two ends against a motion at rest before and after (nu >= 1).
        Returns an array of (time, axis, size) rows, in time order."""
        dc = self.derivative_coefficients(nu)
        h = np.diff(self.x)
        powers = h[:, None] ** np.arange(dc.shape[1])
        left = np.einsum("mkd,mk->md", dc, powers)  # value at the end of each piece
        right = dc[:, 0, :]  # value at the start of each piece
        # the size of p^(nu) over the whole axis (a bound: sum |c_k| h^k), to judge a gap by
        scale = np.maximum(np.einsum("mkd,mk->md", np.abs(dc), powers).max(axis=0), 1e-300)
        times, sizes = [self.x[1:-1, None]], [np.abs(right[1:] - left[:-1])]
        if rest_outside and nu >= 1:
            times += [self.x[:1, None], self.x[-1:, None]]
            sizes += [np.abs(right[:1]), np.abs(left[-1:])]
        t = np.broadcast_to(np.concatenate(times), np.concatenate(sizes).shape)
        size = np.concatenate(sizes)
        i, d = np.nonzero(size > rtol * scale)
        rows = np.stack([t[i, d], d.astype(float), size[i, d]], axis=1)
        return rows[np.lexsort((rows[:, 1], rows[:, 0]))]


def _to_bernstein(unit: np.ndarray) -> np.ndarray:
    """Bernstein coefficients (m, d + 1, D) of polynomials on [0, 1] given by their power
    coefficients ``unit`` (m, d + 1, D): one matrix product (their hull bounds each piece)."""
    return np.matmul(_bernstein(unit.shape[1] - 1).T, unit)


def _hull(unit: np.ndarray) -> np.ndarray:
    """max |Bernstein coefficient| (m, D) of polynomials on [0, 1] given by their power
    coefficients ``unit`` (m, d + 1, D): a bound of each on [0, 1]. One matrix product per
    block of (piece, axis) columns, each within ``EVAL_BUDGET`` (one BLAS thread), rather than
    m small ones."""
    m, d1, D = unit.shape
    cols = unit.transpose(1, 0, 2).reshape(d1, m * D)
    M = _bernstein(d1 - 1).T
    out = np.empty(m * D)
    step = max(1, EVAL_BUDGET // (d1 * d1))
    for a in range(0, m * D, step):
        out[a : a + step] = np.abs(M @ cols[:, a : a + step]).max(axis=0)
    return out.reshape(m, D)


@cache
def _bernstein(n: int) -> np.ndarray:
    """M (n + 1, n + 1): power coefficients a on [0, 1] -> Bernstein coefficients a @ M."""
    M = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for k in range(i, n + 1):
            M[i, k] = math.comb(k, i) / math.comb(n, i)
    return M


_PROBES = np.linspace(0.0, 1.0, 9)  # where pieces are probed for a peak, ends included


@cache
def _probe_powers(n1: int) -> np.ndarray:
    """(n1, 9): the powers 0 .. n1 - 1 of the 9 ``_PROBES`` of [0, 1]."""
    return _PROBES[None, :] ** np.arange(n1)[:, None]


def _better(peak, where, axis, value, time) -> None:
    """Per axis, the largest of ``value`` (one per candidate, on ``axis``) replaces ``peak``
    and its ``time`` replaces ``where`` if it is larger (in place)."""
    for d in np.unique(axis).tolist():
        sel = np.nonzero(axis == d)[0]
        k = sel[np.argmax(value[sel])]
        if value[k] > peak[d]:
            peak[d], where[d] = value[k], time[k]


@cache
def _binomials(n: int, k: int) -> np.ndarray:
    """C(j, k) for j = k..n."""
    return np.array([math.comb(j, k) for j in range(k, n + 1)], dtype=float)


@cache
def _derivative_maps(n1: int) -> np.ndarray:
    """F (4, n1, n1): F[nu] @ c are the ascending coefficients of the nu-th derivative."""
    F = np.zeros((4, n1, n1))
    for nu in range(min(4, n1)):
        for k in range(n1 - nu):
            F[nu, k, k + nu] = math.prod(range(k + 1, k + nu + 1))
    return F


def _powers(tau: np.ndarray, n1: int) -> np.ndarray:
    """(n1, N): tau**0 ... tau**(n1 - 1), row by row (contiguous rows are fastest)."""
    P = np.empty((n1, len(tau)))
    P[0] = 1.0
    if n1 > 1:
        P[1] = tau
    for k in range(2, n1):
        np.multiply(P[k - 1], tau, out=P[k])
    return P


def _times_powers(tau: np.ndarray, M: np.ndarray, out: np.ndarray) -> None:
    """out[:] = (tau**0 ... tau**(n1 - 1)) @ M for M (n1, C): each row's arithmetic the same in
    a block of any length (BLAS multiplies a single row another way: it goes as two)."""
    if len(tau) == 1:
        out[:] = (_powers(np.repeat(tau, 2), len(M)).T @ M)[:1]
    elif len(tau):
        np.matmul(_powers(tau, len(M)).T, M, out=out)


def _unit_roots(coef: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Real roots in [0, h_i] of every piece/axis polynomial; coef (m, d + 1, D) ascending.

    Returns (m, D, d) with NaN where there is no root. Works on the polynomial rescaled to
    [0, 1], drops negligible leading coefficients, and finds roots as eigenvalues of companion
    matrices, batched by degree.
    """
    m, d1, D = coef.shape
    d = d1 - 1
    scaled = coef * (h[:, None, None] ** np.arange(d1)[None, :, None])  # on [0, 1]
    b = scaled.transpose(0, 2, 1).reshape(-1, d1)  # (m * D, d + 1)
    out = np.full((m * D, d), np.nan)
    ab = np.abs(b)
    significant = ab > 1e-13 * ab.max(axis=1)[:, None]
    deg = np.where(significant.any(axis=1), d1 - 1 - significant[:, ::-1].argmax(axis=1), 0)
    rows = (deg == 1).nonzero()[0]
    if len(rows):  # linear: one root
        x = -b[rows, 0] / b[rows, 1]
        out[rows, 0] = np.where((x >= 0) & (x <= 1), x, np.nan)
    rows = (deg == 2).nonzero()[0]
    if len(rows) and d >= 2:  # quadratic: the numerically stable formula
        a0, a1, a2 = b[rows, 0], b[rows, 1], b[rows, 2]
        disc = a1 * a1 - 4 * a2 * a0
        sq = np.sqrt(np.maximum(disc, 0.0))
        qq = -0.5 * (a1 + np.where(a1 >= 0, sq, -sq))
        with np.errstate(divide="ignore", invalid="ignore"):
            r1, r2 = qq / a2, np.where(qq != 0, a0 / qq, np.nan)
        for j, r in enumerate((r1, r2)):
            out[rows, j] = np.where((disc >= 0) & (r >= 0) & (r <= 1), r, np.nan)
    for g in range(3, d + 1):
        rows = (deg == g).nonzero()[0]
        if len(rows) == 0:
            continue
        a = b[rows, : g + 1]
        comp = np.zeros((len(rows), g, g))
        comp[:, 0, :] = -a[:, g - 1 :: -1] / a[:, g : g + 1]
        if g > 1:  # the subdiagonal, (i, i - 1), flattened
            comp.reshape(len(rows), g * g)[:, g :: g + 1] = 1.0
        r = np.linalg.eigvals(comp)
        real = np.abs(r.imag) <= 1e-7 * np.maximum(1.0, np.abs(r.real))
        x = np.where(real & (r.real >= -1e-12) & (r.real <= 1 + 1e-12), r.real, np.nan)
        x = x.clip(0.0, 1.0)
        # polish with two Newton steps on the original polynomial
        k, da = np.arange(g + 1), a[:, 1:] * np.arange(1, g + 1)
        for _ in range(2):
            nan = np.isnan(x)  # x is in [0, 1] or NaN
            xs = np.where(nan, 0.0, x)
            pw = xs[..., None] ** k
            f = np.einsum("rjk,rk->rj", pw, a)
            fp = np.einsum("rjk,rk->rj", pw[..., :g], da)
            with np.errstate(divide="ignore", invalid="ignore"):  # (where fp is not used)
                step = np.where(np.abs(fp) > 1e-300, f / fp, 0.0)
            x = np.where(nan, np.nan, (xs - step).clip(0.0, 1.0))
        out[rows, :g] = x
    return out.reshape(m, D, d) * h[:, None, None]
