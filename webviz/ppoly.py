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

    def evaluate(self, t, orders=(0, 1, 2, 3)) -> list[np.ndarray]:
        """[p^(nu)(t) for nu in orders], each (N, D). t outside [x0, xm] extends the end pieces."""
        t = np.asarray(t, dtype=float).reshape(-1)
        m, n1, D = self.c.shape
        M = self._eval_matrix
        if m == 1:
            out = _powers(t - self.x[0], n1).T @ M[0]
        else:
            idx = np.clip(np.searchsorted(self.x, t, side="right") - 1, 0, m - 1)
            powers = _powers(t - self.x[idx], n1).T
            if m <= 12 and len(t) > 1 and np.all(idx[1:] >= idx[:-1]):  # sorted: runs per piece
                out = np.empty((len(t), 4 * D))
                bounds = np.searchsorted(idx, np.arange(m + 1), side="left")
                for i in range(m):
                    a, b = bounds[i], bounds[i + 1]
                    if b > a:
                        out[a:b] = powers[a:b] @ M[i]
            else:
                out = np.einsum("nk,nkd->nd", powers, M[idx])
        out = out.reshape(len(t), 4, D)
        return [out[:, nu] if nu < 4 else np.zeros((len(t), D)) for nu in orders]

    def __call__(self, t, nu: int = 0) -> np.ndarray:
        return self.evaluate(t, (nu,))[0]

    def scaled(self, factor: float) -> PiecewisePoly:
        """The same path traversed ``factor`` times slower: p_new(t) = p(t / factor)."""
        k = np.arange(self.degree + 1)
        return PiecewisePoly(self.x * factor, self.c / factor ** k[None, :, None])

    def peaks(self, nu: int) -> tuple[np.ndarray, np.ndarray]:
        """Exact max |p^(nu)| over the whole domain, per axis, and the time where it occurs.

        Candidates are both ends of every piece and the critical points inside. Root finding
        runs only on pieces that could beat the best end value: a piece's Bernstein
        coefficients bound the polynomial on it (convex hull property).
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
        bound = np.abs(np.einsum("ik,mid->mkd", _bernstein(d1 - 1), unit)).max(axis=1)
        pieces = np.nonzero((bound > peak * (1 + 1e-12)).any(axis=1))[0]
        if len(pieces) == 0:
            return peak, where
        roots = _unit_roots(crit[pieces], h[pieces])  # (p, D, r) in [0, h], NaN padded
        powers = np.nan_to_num(roots)[..., None] ** np.arange(d1)  # (p, D, r, d + 1)
        values = np.abs(np.einsum("pdrk,pkd->pdr", powers, dc[pieces]))
        values = np.where(np.isnan(roots), -np.inf, values)
        flat = values.transpose(1, 0, 2).reshape(D, -1)  # (D, p * r)
        j = flat.argmax(axis=1)
        inner = flat[cols, j]
        better = inner > peak
        pi, ri = np.unravel_index(j, (len(pieces), roots.shape[2]))
        where = np.where(better, self.x[pieces[pi]] + roots[pi, cols, ri], where)
        return np.where(better, inner, peak), where

    def taylor(self, t, piece, K: int) -> np.ndarray:
        """Normalised Taylor coefficients (K + 1, n, D) at times ``t`` (n,) of the polynomials of
        ``piece`` (n,): at a breakpoint, ``piece`` picks the left or the right limit."""
        t = np.asarray(t, dtype=float)
        piece = np.asarray(piece)
        c = self.c[piece]  # (n, d + 1, D)
        d1 = c.shape[1]
        P = _powers(t - self.x[piece], d1)  # (d1, n)
        out = np.zeros((K + 1, len(t), c.shape[2]))
        for k in range(min(K, d1 - 1) + 1):
            w = c[:, k:, :] * _binomials(d1 - 1, k)[None, :, None]  # C(j, k) c_j, j >= k
            out[k] = np.einsum("njd,jn->nd", w, P[: d1 - k])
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
                bern = sign * np.einsum("ik,mid->mkd", _bernstein(d1 - 1), unit)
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
        bern = np.einsum("ik,mid->mkd", _bernstein(d1 - 1), unit)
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
            bern = np.einsum("ik,mid->mkd", _bernstein(d1 - 1), unit).max(axis=1)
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
        pieces whose bound is within the limit need no root finding. The result is exact
        whenever it is above 1, and an upper bound never above 1 otherwise.
        """
        dc = self.derivative_coefficients(nu)  # (m, d + 1, D)
        m, d1, D = dc.shape
        h = np.diff(self.x)
        unit = dc * (h[:, None, None] ** np.arange(d1)[None, :, None])  # on [0, 1]
        bern = np.abs(np.einsum("ik,mid->mkd", _bernstein(d1 - 1), unit)).max(axis=1)
        ratio = bern / limit  # (m, D), >= the true ratio on each piece
        over = ratio > 1.0
        if not over.any():
            return float(ratio.max())
        pieces = np.nonzero(over.any(axis=1))[0]
        sub = PiecewisePoly(np.concatenate([[0.0], np.cumsum(h[pieces])]), self.c[pieces])
        # pieces laid end to end: the peaks of the whole subset are the peaks of those pieces
        peak, _ = sub.peaks(nu)
        return float(max(np.max(peak / limit), ratio[~over].max(initial=0.0)))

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


@cache
def _bernstein(n: int) -> np.ndarray:
    """M (n + 1, n + 1): power coefficients a on [0, 1] -> Bernstein coefficients a @ M."""
    M = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for k in range(i, n + 1):
            M[i, k] = math.comb(k, i) / math.comb(n, i)
    return M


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


def _unit_roots(coef: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Real roots in [0, h_i] of every piece/axis polynomial; coef (m, d + 1, D) ascending.

    Returns (m, D, d) with NaN where there is no root. Works on the polynomial rescaled to
    [0, 1], drops negligible leading coefficients, and finds roots as eigenvalues of companion
    matrices, batched by degree.
    """
    m, d1, D = coef.shape
    d = d1 - 1
    scaled = coef * (h[:, None, None] ** np.arange(d1)[None, :, None])  # on [0, 1]
    b = np.moveaxis(scaled, 1, -1).reshape(-1, d1)  # (m * D, d + 1)
    out = np.full((m * D, d), np.nan)
    size = np.abs(b).max(axis=1)
    significant = np.abs(b) > 1e-13 * size[:, None]
    deg = np.where(significant.any(axis=1), d1 - 1 - np.argmax(significant[:, ::-1], axis=1), 0)
    rows = np.nonzero(deg == 1)[0]
    if len(rows):  # linear: one root
        x = -b[rows, 0] / b[rows, 1]
        out[rows, 0] = np.where((x >= 0) & (x <= 1), x, np.nan)
    rows = np.nonzero(deg == 2)[0]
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
        rows = np.nonzero(deg == g)[0]
        if len(rows) == 0:
            continue
        a = b[rows, : g + 1]
        comp = np.zeros((len(rows), g, g))
        comp[:, 0, :] = -a[:, g - 1 :: -1] / a[:, g : g + 1]
        if g > 1:
            comp[:, np.arange(1, g), np.arange(g - 1)] = 1.0
        r = np.linalg.eigvals(comp)
        real = np.abs(r.imag) <= 1e-7 * np.maximum(1.0, np.abs(r.real))
        x = np.where(real & (r.real >= -1e-12) & (r.real <= 1 + 1e-12), r.real, np.nan)
        x = np.clip(x, 0.0, 1.0)
        # polish with two Newton steps on the original polynomial
        for _ in range(2):
            xs = np.nan_to_num(x)
            pw = xs[..., None] ** np.arange(g + 1)
            f = np.einsum("rjk,rk->rj", pw, a)
            da = a[:, 1:] * np.arange(1, g + 1)
            fp = np.einsum("rjk,rk->rj", pw[..., :g], da)
            step = np.where(np.abs(fp) > 1e-300, f / np.where(fp == 0, 1, fp), 0.0)
            x = np.where(np.isnan(x), np.nan, np.clip(xs - step, 0.0, 1.0))
        out[rows, :g] = x
    return out.reshape(m, D, d) * h[:, None, None]
