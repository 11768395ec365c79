"""Truncated Taylor arithmetic in time: values with their first three derivatives.

A jet is a tuple (f, f', f'', f''') of equal-shape arrays. Pushing the tool's position,
velocity, acceleration and jerk through the closed-form inverse kinematics with these
operations gives the joints' exact derivatives (no finite differences), which is how webviz
turns a task-space trajectory into joint trajectories with consistent derivatives.
"""

from __future__ import annotations

import numpy as np

Jet = tuple  # (f, f1, f2, f3)


def const(value, like) -> Jet:
    z = np.zeros_like(like)
    return (z + value, z, z, z)


def add(u: Jet, v: Jet) -> Jet:
    return tuple(a + b for a, b in zip(u, v))


def sub(u: Jet, v: Jet) -> Jet:
    return tuple(a - b for a, b in zip(u, v))


def scale(u: Jet, k) -> Jet:
    return tuple(k * a for a in u)


def shift(u: Jet, k) -> Jet:
    return (u[0] + k, u[1], u[2], u[3])


def mul(u: Jet, v: Jet) -> Jet:
    u0, u1, u2, u3 = u
    v0, v1, v2, v3 = v
    return (u0 * v0, u1 * v0 + u0 * v1, u2 * v0 + 2 * u1 * v1 + u0 * v2,
            u3 * v0 + 3 * u2 * v1 + 3 * u1 * v2 + u0 * v3)


def div(u: Jet, v: Jet) -> Jet:
    u0, u1, u2, u3 = u
    v0, v1, v2, v3 = v
    w0 = u0 / v0
    w1 = (u1 - w0 * v1) / v0
    w2 = (u2 - 2 * w1 * v1 - w0 * v2) / v0
    w3 = (u3 - 3 * w2 * v1 - 3 * w1 * v2 - w0 * v3) / v0
    return (w0, w1, w2, w3)


def _chain(g0, g1, g2, g3, u: Jet) -> Jet:
    """Faa di Bruno to third order: derivatives of g(u(t)) from g's derivatives at u."""
    _, u1, u2, u3 = u
    return (g0, g1 * u1, g2 * u1 * u1 + g1 * u2, g3 * u1**3 + 3 * g2 * u1 * u2 + g1 * u3)


def sqrt(u: Jet) -> Jet:
    r = np.sqrt(u[0])
    return _chain(r, 0.5 / r, -0.25 / (r * u[0]), 0.375 / (r * u[0] * u[0]), u)


def acos(u: Jet) -> Jet:
    x = u[0]
    w = 1.0 - x * x
    s = np.sqrt(w)
    return _chain(np.arccos(x), -1.0 / s, -x / (w * s), -(1.0 + 2.0 * x * x) / (w * w * s), u)


def atan2(y: Jet, x: Jet) -> Jet:
    """theta = atan2(y, x); theta' = (x y' - y x') / (x^2 + y^2), differentiated twice more."""
    y0, y1, y2, y3 = y
    x0, x1, x2, x3 = x
    n0 = x0 * y1 - y0 * x1
    n1 = x0 * y2 - y0 * x2
    n2 = x1 * y2 + x0 * y3 - y1 * x2 - y0 * x3
    m0 = x0 * x0 + y0 * y0
    m1 = 2 * (x0 * x1 + y0 * y1)
    m2 = 2 * (x1 * x1 + x0 * x2 + y1 * y1 + y0 * y2)
    d0 = n0 / m0
    d1 = (n1 - d0 * m1) / m0
    d2 = (n2 - 2 * d1 * m1 - d0 * m2) / m0
    return (np.arctan2(y0, x0), d0, d1, d2)
