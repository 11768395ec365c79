"""Truncated Taylor arithmetic in time, to any order.

A jet of order K is an array ``u`` of shape (K + 1, ...) holding the normalised Taylor
coefficients of a function of time at some instant: ``u[n] = f^(n)(t) / n!``. The trailing axes
are anything (samples, joints, branches) and broadcast as numpy does. Pushing the tool path's
coefficients through the closed-form inverse kinematics (or the joints' through the forward
kinematics) with these operations gives exact derivatives of any order: no finite differences.
Products are Cauchy products; quotients, square roots, sines and inverse trigonometric
functions use the standard recurrences (e.g. Griewank & Walther, *Evaluating Derivatives*,
2008, ch. 13).

``derivatives(u)`` turns coefficients into the derivatives themselves (times n!).
"""

from __future__ import annotations

import math

import numpy as np


def order(u: np.ndarray) -> int:
    return len(u) - 1


def const(value, like: np.ndarray) -> np.ndarray:
    """The jet of a constant, shaped like ``like``."""
    out = np.zeros_like(like)
    out[0] = value
    return out


def derivatives(u: np.ndarray) -> np.ndarray:
    """f, f', f'', ... from the normalised coefficients (multiplies u[n] by n!)."""
    f = np.array([math.factorial(n) for n in range(len(u))], dtype=float)
    return u * f.reshape((-1,) + (1,) * (u.ndim - 1))


def from_derivatives(d: np.ndarray) -> np.ndarray:
    """The normalised coefficients from f, f', f'', ... (divides d[n] by n!)."""
    f = np.array([1.0 / math.factorial(n) for n in range(len(d))])
    return d * f.reshape((-1,) + (1,) * (d.ndim - 1))


def shifted(u: np.ndarray, k) -> np.ndarray:
    """u + k (a constant)."""
    out = u.copy()
    out[0] = out[0] + k
    return out


def mul(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The product jet: w[n] = sum_i u[i] v[n - i]."""
    K = min(len(u), len(v)) - 1
    w = u[0] * v[: K + 1]
    for i in range(1, K + 1):
        w[i:] += u[i] * v[: K + 1 - i]
    return w


def square(u: np.ndarray) -> np.ndarray:
    return mul(u, u)


def div(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The quotient jet u / v (v[0] != 0)."""
    K = min(len(u), len(v)) - 1
    w = np.empty(np.broadcast_shapes(u[: K + 1].shape, v[: K + 1].shape))
    inv = 1.0 / v[0]
    w[0] = u[0] * inv
    for n in range(1, K + 1):
        acc = u[n] - v[1] * w[n - 1]
        for i in range(2, n + 1):
            acc = acc - v[i] * w[n - i]
        w[n] = acc * inv
    return w


def sqrt(u: np.ndarray) -> np.ndarray:
    """The square-root jet (u[0] > 0 for finite derivatives)."""
    K = len(u) - 1
    w = np.empty_like(u)
    w[0] = np.sqrt(u[0])
    inv = 0.5 / w[0]
    for n in range(1, K + 1):
        acc = u[n].copy()
        for i in range(1, n):
            acc -= w[i] * w[n - i]
        w[n] = acc * inv
    return w


_ORDERS: dict[tuple[int, int], np.ndarray] = {}


def _orders(K: int, ndim: int) -> np.ndarray:
    """1, 2, ..., K as a column (K, 1, ...) of ``ndim`` axes (kept: jets ask for it often)."""
    n = _ORDERS.get((K, ndim))
    if n is None:
        n = _ORDERS[K, ndim] = np.arange(1, K + 1, dtype=float).reshape((-1,) + (1,) * (ndim - 1))
        n.setflags(write=False)
    return n


def diff(u: np.ndarray) -> np.ndarray:
    """The jet (one order lower) of the time derivative."""
    return u[1:] * _orders(len(u) - 1, u.ndim)


def _integrate(du: np.ndarray, value) -> np.ndarray:
    """The jet whose derivative is ``du`` and whose value is ``value``."""
    out = np.empty((len(du) + 1,) + du.shape[1:])
    out[0] = value
    np.divide(du, _orders(len(du), du.ndim), out=out[1:])
    return out


def sin_cos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sin x, cos x) as jets: s' = c x', c' = -s x'."""
    K = len(x) - 1
    s, c = np.empty_like(x), np.empty_like(x)
    s[0], c[0] = np.sin(x[0]), np.cos(x[0])
    kx = diff(x)  # kx[k - 1] = k x[k]
    for n in range(1, K + 1):
        ds = kx[0] * c[n - 1]
        dc = kx[0] * s[n - 1]
        for k in range(2, n + 1):
            ds = ds + kx[k - 1] * c[n - k]
            dc = dc + kx[k - 1] * s[n - k]
        s[n], c[n] = ds / n, -dc / n
    return s, c


def cos(x: np.ndarray) -> np.ndarray:
    return sin_cos(x)[1]


_PAIRS: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _pairs(K: int):
    """Index pairs (i, j), i + j <= K, sorted by i + j, and where each order starts."""
    got = _PAIRS.get(K)
    if got is None:
        i, j = np.array([(a, n - a) for n in range(K + 1) for a in range(n + 1)]).T
        starts = np.array([n * (n + 1) // 2 for n in range(K + 1)])
        got = _PAIRS[K] = (i, j, starts)
    return got


def cauchy(f, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """w[n] = sum_i f(u[i], v[n - i]) for a bilinear f that broadcasts over leading axes
    (np.multiply, np.matmul, np.cross, ...): all pairs in one call, summed order by order."""
    K = min(len(u), len(v)) - 1
    i, j, starts = _pairs(K)
    terms = f(u[i], v[j])
    return np.add.reduceat(terms, starts, axis=0)
