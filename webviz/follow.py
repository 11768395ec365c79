"""Following a tool path with any arm: the joints along a task-space motion, exact to any order.

The tool's target is a function of time: its position is the law's (``pp``), its orientation
either held (the start's) or turned between the waypoints' orientations (``Target``). The
joints are defined at every instant, not sampled, as the solution q(t) of dof equations
G(q, t) = 0 that continues the start configuration q0 (an implicit function: no branch flips,
and its Taylor jets are exact):

- the tool centre point on the target: p(q) = P(t) (3 equations);
- the orientation, w = vee(skew(Rt(t)^T R(q))) (the rotation from target to tool, in the
  target's frame; zero when they agree): all of it, w = 0, for 6 or more joints; for 4 or 5
  joints the components along the ``dof - 3`` target-frame directions the arm can turn the
  tool about at the start without moving its centre point (``S0``): S0^T w = 0. About the
  remaining direction the tool turns as the arm must. For 3 joints, the position alone.
- for more than 6 joints, the self-motion held: N0^T (q - q0) = 0, N0 the Jacobian's null
  space at q0. The joints move only across the motions that would leave the tool still
  there; the arm keeps the posture of its start (an extended Jacobian; Baillieul 1985).

Values come from Newton's method started from a continuation of the start along the path
(``backbone``: steps short enough that each one's prediction is accurate), the jets from
Newton's method on power series (each iteration doubles the exact orders). Where the
equations' Jacobian is singular the jets grow without bound and the verdict's cover cannot
settle: that is a singularity, refused with its time and place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import jets as J
from .chain import _walk, fk_jets
from .ppoly import PiecewisePoly

NEWTON_TOL = 1e-12  # rad / m: a node's equations hold to this
NEWTON_ITERATIONS = 8
MAX_STEP = 0.05  # rad (or m): the backbone's largest joint change per step
MAX_MISS = 0.01  # rad: its largest miss of a step's prediction before the step is halved
MAX_STEPS = 100_000


def smoothstep7(u: np.ndarray) -> np.ndarray:
    """35 u^4 - 84 u^5 + 70 u^6 - 20 u^7: 0 -> 1 on [0, 1], at rest to the third derivative."""
    return u**4 * (35.0 + u * (-84.0 + u * (70.0 - 20.0 * u)))


_SMOOTH = np.array([0, 0, 0, 0, 35.0, -84.0, 70.0, -20.0])


def _hat(u: np.ndarray) -> np.ndarray:
    x, y, z = u
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _log(R: np.ndarray) -> tuple[np.ndarray, float]:
    """(unit axis, angle) of a rotation, angle in [0, pi]."""
    cos = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    angle = math.atan2(float(np.linalg.norm(v)), float(cos))
    if angle < 1e-12:
        return np.array([0.0, 0.0, 1.0]), 0.0
    if angle > math.pi - 1e-6:  # a half turn: the axis from R + I
        M = R + np.eye(3)
        k = int(np.argmax(np.diag(M)))
        axis = M[:, k] / np.linalg.norm(M[:, k])
        return axis, angle
    return v / np.linalg.norm(v), angle


def with_breakpoints(pp: PiecewisePoly, times) -> PiecewisePoly:
    """The same function with breakpoints added at ``times`` (those inside its domain)."""
    times = np.asarray(times, dtype=float)
    inner = times[(times > pp.x[0]) & (times < pp.x[-1])]
    x = np.unique(np.concatenate([pp.x, inner]))
    if len(x) == len(pp.x):
        return pp
    piece = np.clip(np.searchsorted(pp.x, x[:-1], side="right") - 1, 0, len(pp.x) - 2)
    c = pp.taylor(x[:-1], piece, pp.degree)  # (d + 1, m, D): each piece re-expanded
    return PiecewisePoly(x, np.ascontiguousarray(np.moveaxis(c, 0, 1)))


@dataclass(frozen=True, eq=False)
class Target:
    """The tool's target along the motion: position ``pp`` (3 axes) and orientation. With
    ``angle`` None the orientation is ``R[0]`` throughout; else on segment s (the law's pieces
    ``seg == s``) it is R[s] turned about the fixed axis ``U[s]`` (in R[s]'s frame) by
    ``angle(t)``: the shortest turn to the next waypoint's orientation, at rest at both ends
    (``smoothstep7`` in time). ``pp`` and ``angle`` share their breakpoints."""

    pp: PiecewisePoly
    R: np.ndarray
    U: np.ndarray | None = None
    angle: PiecewisePoly | None = None
    seg: np.ndarray | None = None

    @classmethod
    def held(cls, pp: PiecewisePoly, R0: np.ndarray) -> Target:
        return cls(pp, np.asarray(R0, dtype=float)[None])

    @classmethod
    def through(cls, pp: PiecewisePoly, times: np.ndarray, rotations: np.ndarray) -> Target:
        """Orientations ``rotations`` (K, 3, 3) at the waypoint times ``times`` (K,)."""
        times = np.asarray(times, dtype=float)
        turns = [_log(a.T @ b) for a, b in zip(rotations[:-1], rotations[1:])]
        if all(angle == 0.0 for _, angle in turns):
            return cls.held(pp, rotations[0])
        h = np.diff(times)
        # angle(t) on segment s = theta_s * smoothstep7((t - t_s) / h_s), in powers of t - t_s
        coef = np.array(
            [[th * _SMOOTH[j] / hs**j for j in range(8)] for (_, th), hs in zip(turns, h)]
        )
        angle = PiecewisePoly(times, coef[:, :, None])
        pp = with_breakpoints(pp, times)
        angle = with_breakpoints(angle, pp.x)
        mid = 0.5 * (pp.x[:-1] + pp.x[1:])
        seg = np.clip(np.searchsorted(times, mid, side="right") - 1, 0, len(h) - 1)
        return cls(
            pp,
            np.asarray(rotations[:-1], dtype=float),
            np.array([axis for axis, _ in turns]),
            angle,
            seg,
        )

    def jets(self, t: np.ndarray, piece: np.ndarray, K: int):
        """(P (K + 1, n, 3), Rt (K + 1, n, 3, 3)): the target's jets at times t on pieces."""
        P = self.pp.taylor(t, piece, K)
        n = len(t)
        if self.angle is None:
            Rt = np.zeros((K + 1, n, 3, 3))
            Rt[0] = self.R[0]
            return P, Rt
        a = self.angle.taylor(t, piece, K)[..., 0]  # (K + 1, n)
        s, c = J.sin_cos(a)
        seg = self.seg[piece]
        H = np.stack([_hat(u) for u in self.U])[seg]  # (n, 3, 3)
        H2 = H @ H
        rot = s[..., None, None] * H - c[..., None, None] * H2
        rot[0] += np.eye(3) + H2
        return P, self.R[seg] @ rot


def _vee_skew(M: np.ndarray) -> np.ndarray:
    return 0.5 * np.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]],
        axis=-1,
    )


class Follower:
    """The implicit joint path of one arm along one target, from one start q0 (see the module
    docstring). ``S0`` (3, m) and ``N0`` (dof, dof - 6) are fixed at q0."""

    def __init__(self, arm, target: Target, q0: np.ndarray):
        self.arm, self.target = arm, target
        self.q0 = np.asarray(q0, dtype=float)
        dof = arm.dof
        self.prismatic = arm.chain.prismatic
        R, p, z, o = self._frames(self.q0[None])
        Jv, Jw = self._jacobian(R, p, z, o)
        Jv, Jw = Jv[0], Jw[0]
        self.S0 = np.eye(3)
        self.N0 = np.zeros((dof, 0))
        self.condition = 1.0
        if dof >= 6:
            if dof > 6:
                _, _, Vt = np.linalg.svd(np.vstack([Jv, Jw]))
                self.N0 = Vt[6:].T
        elif dof > 3:
            _, sv, Vt = np.linalg.svd(Jv)
            Nv = Vt[3:].T  # the motions that keep the tool centre point still
            M = R[0].T @ Jw @ Nv  # how they turn the tool, in its frame
            U, sm, _ = np.linalg.svd(M)
            self.S0 = U[:, : dof - 3]
            self.condition = float(sm[dof - 4] / max(sm[0], 1e-300)) if sm[0] > 0 else 0.0
        else:
            self.S0 = np.zeros((3, 0))

    # -- values -----------------------------------------------------------------------

    def _frames(self, q: np.ndarray):
        R, p, axes, origins, _ = _walk(self.arm, q)
        return R, p, np.stack(axes, axis=1), np.stack(origins, axis=1)  # (n, dof, 3)

    def _jacobian(self, R, p, z, o):
        lever = p[:, None, :] - o
        Jv = np.where(self.prismatic[:, None], z, np.cross(z, lever))  # (n, dof, 3)
        Jw = np.where(self.prismatic[:, None], 0.0, z)
        return np.swapaxes(Jv, -1, -2), np.swapaxes(Jw, -1, -2)  # (n, 3, dof)

    def equations(self, q: np.ndarray, P: np.ndarray, Rt: np.ndarray):
        """G (n, dof) and its Jacobian dG/dq (n, dof, dof) at q (n, dof) for targets P (n, 3),
        Rt (n, 3, 3)."""
        R, p, z, o = self._frames(q)
        Jv, Jw = self._jacobian(R, p, z, o)
        E = np.swapaxes(Rt, -1, -2) @ R
        parts = [p - P]
        rows = [Jv]
        if self.S0.shape[1]:
            w = _vee_skew(E)
            u = np.einsum("nji,nkj->nki", R, z)  # R^T z_i, (n, dof, 3)
            tr = np.trace(E, axis1=-2, axis2=-1)
            D = 0.5 * (tr[:, None, None] * u - np.einsum("nji,nkj->nki", E, u))
            D = np.where(self.prismatic[:, None], 0.0, D)  # (n, dof, 3)
            parts.append(w @ self.S0)
            rows.append(np.einsum("im,nki->nmk", self.S0, D))
        if self.N0.shape[1]:
            parts.append((q - self.q0) @ self.N0)
            rows.append(np.broadcast_to(self.N0.T, (len(q),) + self.N0.T.shape))
        return np.concatenate(parts, axis=1), np.concatenate(rows, axis=1)

    def conditioning(self, t: float, q: np.ndarray) -> float:
        """The smallest singular value of dG/dq at (t, q) over the largest."""
        pp = self.target.pp
        piece = np.clip(np.searchsorted(pp.x, [t], side="right") - 1, 0, len(pp.x) - 2)
        P, Rt = self.target.jets(np.array([t]), piece, 0)
        _, A = self.equations(np.asarray(q, dtype=float)[None], P[0], Rt[0])
        s = np.linalg.svd(A[0], compute_uv=False)
        return float(s[-1] / s[0]) if s[0] > 0 else 0.0

    def solve(self, t: np.ndarray, piece: np.ndarray, hint: np.ndarray):
        """Newton from ``hint`` (n, dof) at times t: (q (n, dof), ok (n,))."""
        P, Rt = self.target.jets(t, piece, 0)
        P, Rt = P[0], Rt[0]
        q = np.array(hint, dtype=float)
        ok = np.zeros(len(q), dtype=bool)
        active = np.arange(len(q))
        for _ in range(NEWTON_ITERATIONS):
            G, A = self.equations(q[active], P[active], Rt[active])
            with np.errstate(all="ignore"):
                try:
                    dq = np.linalg.solve(A, G[..., None])[..., 0]
                except np.linalg.LinAlgError:
                    dq = np.stack([np.linalg.lstsq(a, g, rcond=None)[0] for a, g in zip(A, G)])
            q[active] -= dq
            small = np.abs(dq).max(axis=1) <= NEWTON_TOL
            done = small & (np.abs(G).max(axis=1) <= 1e-9)
            ok[active[done]] = True
            active = active[~done]
            if not len(active):
                break
        if len(active):
            G, _ = self.equations(q[active], P[active], Rt[active])
            ok[active] = np.abs(G).max(axis=1) <= 1e-10
        return q, ok & np.isfinite(q).all(axis=1)

    # -- jets -------------------------------------------------------------------------

    def _equations_jets(self, Q: np.ndarray, P: np.ndarray, Rt: np.ndarray):
        """G's jets (K + 1, n, dof) and dG/dq's (K + 1, n, dof, dof) along joint jets Q."""
        F = fk_jets(self.arm, Q, jacobian=True)
        R, p, z, o = F["R"], F["p"], F["z"], F["o"]
        lever = p[:, :, None, :] - o
        prism = self.prismatic[:, None]
        Jv = np.where(prism, z, J.cauchy(np.cross, z, lever))  # (K + 1, n, dof, 3)
        parts = [p - P]
        rows = [np.swapaxes(Jv, -1, -2)]
        if self.S0.shape[1]:
            E = J.cauchy(np.matmul, np.swapaxes(Rt, -1, -2), R)
            w = _vee_skew(E)
            u = J.cauchy(np.matmul, z, R)  # row vectors z_i^T R = (R^T z_i)^T, (.., dof, 3)
            tr = np.trace(E, axis1=-2, axis2=-1)
            D = 0.5 * (
                J.cauchy(np.multiply, tr[..., None, None], u) - J.cauchy(np.matmul, u, E)
            )  # u^T E = (E^T u)^T
            D = np.where(prism, 0.0, D)
            parts.append(w @ self.S0)
            rows.append(np.einsum("im,...ki->...mk", self.S0, D))
        if self.N0.shape[1]:
            G = Q @ self.N0
            G[0] -= self.q0 @ self.N0
            parts.append(G)
            A = np.zeros(Q.shape[:2] + self.N0.T.shape)
            A[0] = self.N0.T
            rows.append(A)
        return np.concatenate(parts, axis=-1), np.concatenate(rows, axis=-2)

    def jets(self, t: np.ndarray, piece: np.ndarray, q: np.ndarray, K: int, heights: bool = False):
        """Joint jets (K + 1, n, dof) at times t from their values q (n, dof) there (with
        ``heights``: also the moving frames' height jets (K + 1, n, F)): Newton's method on
        power series, exact to order K."""
        P, Rt = self.target.jets(t, piece, K)
        Q = np.zeros((K + 1,) + q.shape)
        Q[0] = q
        exact = 1
        with np.errstate(all="ignore"):
            while exact < K + 1:
                top = min(2 * exact, K + 1)  # orders exact after this step
                G, A = self._equations_jets(Q[:top], P[:top], Rt[:top])
                delta = _series_solve(A, G)
                Q[exact:top] -= delta[exact:top]
                exact = top
            if not heights:
                return Q, None
            return Q, fk_jets(self.arm, Q, heights=True)["z_frames"]

    # -- continuation -----------------------------------------------------------------

    def backbone(self):
        """The start continued along the whole path: (times (m,), q (m, dof)) with steps
        short enough that each is predicted to within MAX_MISS and moves no joint by more
        than MAX_STEP; or, where it cannot continue, (times, q, t_stop)."""
        pp = self.target.pp
        T = float(pp.x[-1])
        times, Q = [0.0], [self.q0.copy()]
        h = T / 64
        min_h = 1e-9 * max(T, 1e-300)
        prev_rate = np.zeros(self.arm.dof)
        for _ in range(MAX_STEPS):
            t0 = times[-1]
            if t0 >= T:
                break
            t1 = min(t0 + h, T)
            if T - t1 < 1e-3 * h:
                t1 = T
            guess = Q[-1] + prev_rate * (t1 - t0)
            piece = np.clip(np.searchsorted(pp.x, [t1], side="right") - 1, 0, len(pp.x) - 2)
            if t1 >= T:
                piece = np.array([len(pp.x) - 2])
            q, ok = self.solve(np.array([t1]), piece, guess[None])
            miss = np.abs(q[0] - guess).max() if ok[0] else math.inf
            move = np.abs(q[0] - Q[-1]).max() if ok[0] else math.inf
            if ok[0] and miss <= MAX_MISS and move <= MAX_STEP:
                prev_rate = (q[0] - Q[-1]) / (t1 - t0)
                times.append(t1)
                Q.append(q[0])
                if miss <= 0.25 * MAX_MISS and move <= 0.5 * MAX_STEP:
                    h *= 1.5
                continue
            h *= 0.5
            if h < min_h:
                return np.array(times), np.array(Q), t0
        return np.array(times), np.array(Q), None


def _series_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b in power series: A (K + 1, n, d, d), b (K + 1, n, d)."""
    K1 = len(b)
    inv = np.linalg.inv(A[0])
    x = np.empty_like(b)
    x[0] = np.einsum("nij,nj->ni", inv, b[0])
    for k in range(1, K1):
        r = b[k] - np.einsum("knij,knj->ni", A[1 : k + 1], x[k - 1 :: -1])
        x[k] = np.einsum("nij,nj->ni", inv, r)
    return x
