"""Jerk-limited, time-optimal state-to-state motion (one axis, then D axes synchronised in time).

Per axis the limits are symmetric, |v| <= vmax, |a| <= amax, |j| <= jmax, and the motion goes
from (p0, v0, a0) to (pf, vf, af). Every profile is piecewise constant in jerk, so position is a
cubic on each phase and a phase of duration t and jerk J maps a state exactly:

    p' = p + v t + a t^2 / 2 + J t^3 / 6,   v' = v + a t + J t^2 / 2,   a' = a + J t.

Step 1, the minimum duration. A time-optimal profile has the jerk pattern UDDU (+J, 0, -J, 0,
-J, 0, +J with J = +jmax for a move "up", -jmax for "down"): seven phases t0..t6 where t1 and t5
are acceleration plateaus (at +-amax, reached limits ACC0 and ACC1) and t3 is a velocity plateau
at +-vmax (VEL; a = 0 there). Which phases exist gives the cases

    ACC0_ACC1_VEL, ACC1_VEL, ACC0_VEL, VEL   (velocity plateau: both halves in closed form,
                                              the plateau's length from the position)
    ACC0_ACC1                                (t3 = 0: t1, t5 from a quadratic)
    ACC0, ACC1, NONE                         (t3 = 0: one free duration s, a quartic)

Each family is written as its seven durations, Laurent polynomials in one parameter s (NONE:
s = t2, with a1 +- a5 = K / (J s), J s from a1^2 - a5^2 = J (vf - v0) + (a0^2 - af^2) / 2;
ACC0: s = t2 with t1 from the velocity; ACC1: s = t0; ACC0_ACC1: s = t1); integrating the phases
in that algebra gives the final position as a Laurent polynomial in s, whose roots (numpy.roots,
then Newton on the exact integration) are the candidates. Every candidate is integrated exactly
and kept only if it ends on the target (|dp|, |dv| < 1e-8, |da| < 1e-10) and stays within the
limits (1e-12). The fastest valid profile is the minimum; the other valid profiles bound the
*blocked* durations: T in (left, right) has no profile (at most two such intervals). Degenerate
inputs (a phase exactly zero, a0 at its limit) fall back to the two- and three-phase forms.

A start state outside the limits (|v0| > vmax, |a0| > amax, or an acceleration that will carry
the velocity past its limit: |v0 + a0 |a0| / (2 jmax)| > vmax) is first braked back inside by at
most two phases (jerk -+jmax, then constant acceleration); their time counts in the duration.
Target states must be inside the limits (and af reachable: vf - af |af| / (2 jmax) within them).

Step 2, a given duration T (>= the minimum, outside the blocked intervals): a profile that ends
on the target at exactly T within the limits (``profile_for_duration``): the cruise families
(ACC0_ACC1_VEL, VEL, ACC0_VEL, ACC1_VEL, UDDU and UDUD, both directions: one-parameter
polynomials), then the no-cruise families (_NO_CRUISE: one plateau free or at a limit, or a hold
at the start's or the target's acceleration; sampled residual, bisection). A long cruise is
made to run at an acceleration exactly 0.0 and, where rounding of its velocity would drift, at
the exact velocity (micro-phases of negligible length). No least-squares fallback. Synchronisation
(``synchronise``): the smallest T >= every axis's minimum that lies in no axis's blocked
interval, and every axis's profile for that T. The durations equal ruckig's (community version,
Synchronization::Time); tests/test_states.py checks thousands against it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleError, InvalidInputError
from ..ppoly import PiecewisePoly

_EPS = float(np.finfo(float).eps)
P_PREC, V_PREC, A_PREC = 1e-8, 1e-8, 1e-10  # end-state tolerances of a valid profile
LIM_EPS = 1e-12  # slack on the velocity and acceleration limits
BRAKE_EPS = 2.2e-14  # the brake ends this much inside the limit
T_MAX = 1e12


# ----------------------------------------------------------------------------------------------
# profiles


@dataclass(frozen=True)
class Profile:
    """A piecewise-constant-jerk motion of one axis.

    ``durations`` and ``jerks`` list every phase in order: the ``n_brake`` brake phases first
    (empty unless the start is outside the limits), then the (up to) seven phases of the profile.
    ``kind`` names the case (e.g. "ACC0_VEL", "hold"), ``direction`` is +1 (up) or -1 (down).
    """

    p0: float
    v0: float
    a0: float
    durations: tuple[float, ...]
    jerks: tuple[float, ...]
    n_brake: int = 0
    kind: str = ""
    direction: int = 1

    @property
    def duration(self) -> float:
        return float(math.fsum(self.durations))

    @property
    def brake_duration(self) -> float:
        return float(math.fsum(self.durations[: self.n_brake]))

    def phase_states(self) -> list[tuple[float, float, float]]:
        """(p, v, a) at the start of every phase and at the end (len(durations) + 1)."""
        p, v, a = self.p0, self.v0, self.a0
        out = [(p, v, a)]
        for t, j in zip(self.durations, self.jerks):
            p, v, a = _integrate(t, p, v, a, j)
            out.append((p, v, a))
        return out

    def end_state(self) -> tuple[float, float, float]:
        return self.phase_states()[-1]

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Exact (p, v, a, jerk) at times t (past the end: the end state extrapolated, a
        constant jerk-free motion)."""
        return evaluate(self, t)

    def with_hold(self, T: float) -> Profile:
        """This profile followed by a jerk-free phase up to the total duration T."""
        extra = T - self.duration
        if extra <= 0.0:
            return self
        return Profile(
            self.p0,
            self.v0,
            self.a0,
            self.durations + (extra,),
            self.jerks + (0.0,),
            self.n_brake,
            self.kind + "+hold",
            self.direction,
        )


@dataclass(frozen=True)
class MinTime:
    """Step 1 of one axis: the minimum ``duration``, its ``profile``, the ``blocked`` duration
    intervals (open (left, right) pairs) and the profiles at their right ends."""

    duration: float
    profile: Profile
    blocked: tuple[tuple[float, float], ...] = ()
    right_profiles: tuple[Profile, ...] = ()

    def is_blocked(self, T: float) -> bool:
        return T < self.duration or any(lo < T < hi for lo, hi in self.blocked)


def _integrate(t, p, v, a, j):
    return p + t * (v + t * (a / 2 + t * j / 6)), v + t * (a + t * j / 2), a + t * j


def evaluate(profile: Profile, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact position, velocity, acceleration and jerk of ``profile`` at times t (any shape)."""
    t = np.asarray(t, dtype=float)
    states = profile.phase_states()
    starts = np.concatenate([[0.0], np.cumsum(profile.durations)])
    jerks = np.asarray(profile.jerks + (0.0,))  # past the end: the end state, jerk 0
    k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(profile.durations))
    P, V, A = (np.array([s[i] for s in states]) for i in range(3))
    h = t - starts[k]
    J = jerks[k]
    return (
        P[k] + h * (V[k] + h * (A[k] / 2 + h * J / 6)),
        V[k] + h * (A[k] + h * J / 2),
        A[k] + h * J,
        J,
    )


def profile_breaks_and_coeffs(profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """Breakpoints (n + 1,) and ascending cubic coefficients (n, 4) in local time, one piece per
    phase of nonzero duration: p(t) = c0 + c1 h + c2 h^2 + c3 h^3 with h = t - breaks[i]."""
    states = profile.phase_states()
    breaks, coeffs, t = [0.0], [], 0.0
    for i, (h, j) in enumerate(zip(profile.durations, profile.jerks)):
        if h <= 0.0:
            continue
        p, v, a = states[i]
        coeffs.append((p, v, a / 2, j / 6))
        t += h
        breaks.append(t)
    if not coeffs:  # a zero-duration profile: one constant piece of zero length
        p, v, a = states[-1]
        return np.array([0.0, 0.0]), np.array([[p, v, a / 2, 0.0]])
    return np.array(breaks), np.array(coeffs)


def piecewise_poly(profiles, T: float | None = None) -> PiecewisePoly:
    """One D-axis PiecewisePoly on common breakpoints: every phase change of every axis.

    Each axis's motion is evaluated exactly on every piece (Taylor coefficients at the piece's
    start); an axis that ends before T (or a profile of a given duration) holds its end state
    jerk-free.
    """
    profiles = list(profiles)
    if T is None:
        T = max(p.duration for p in profiles)
    x = np.unique(np.concatenate([np.cumsum([0.0, *p.durations]) for p in profiles] + [[T]]))
    x = x[x <= T]
    if len(x) > 1:
        keep = np.concatenate([[True], np.diff(x) > 1e-12 * max(T, 1e-300)])
        x = x[keep]
        x[-1] = T
    if len(x) < 2:
        x = np.array([0.0, T])
    c = np.empty((len(x) - 1, 4, len(profiles)))
    mid = 0.5 * (x[:-1] + x[1:])
    for d, prof in enumerate(profiles):
        starts = np.concatenate([[0.0], np.cumsum(prof.durations)])
        k = np.clip(np.searchsorted(starts, mid, side="right") - 1, 0, len(prof.durations))
        jerks = np.asarray(prof.jerks + (0.0,))[k]
        P, V, A, _ = evaluate(prof, x[:-1])
        # the jerk of the phase the piece lies in (the start may sit on the previous phase's end)
        states = prof.phase_states()
        h = x[:-1] - starts[k]
        Pk, Vk, Ak = (np.array([s[i] for s in states])[k] for i in range(3))
        P = Pk + h * (Vk + h * (Ak / 2 + h * jerks / 6))
        V = Vk + h * (Ak + h * jerks / 2)
        A = Ak + h * jerks
        c[:, 0, d], c[:, 1, d], c[:, 2, d], c[:, 3, d] = P, V, A / 2, jerks / 6
    return PiecewisePoly(x, c)


# ----------------------------------------------------------------------------------------------
# Laurent polynomials in one parameter s: the phase durations of a family and what integrating
# them gives


class _L:
    """sum_k c[k] s^(lo + k)."""

    __slots__ = ("c", "lo")

    def __init__(self, c, lo: int = 0):
        self.c = np.atleast_1d(np.asarray(c, dtype=float))
        self.lo = lo

    @staticmethod
    def lift(x) -> _L:
        return x if isinstance(x, _L) else _L([float(x)])

    def __add__(self, other):
        o = _L.lift(other)
        lo = min(self.lo, o.lo)
        hi = max(self.lo + len(self.c), o.lo + len(o.c))
        c = np.zeros(hi - lo)
        c[self.lo - lo : self.lo - lo + len(self.c)] += self.c
        c[o.lo - lo : o.lo - lo + len(o.c)] += o.c
        return _L(c, lo)

    __radd__ = __add__

    def __neg__(self):
        return _L(-self.c, self.lo)

    def __sub__(self, other):
        return self + (-_L.lift(other))

    def __rsub__(self, other):
        return _L.lift(other) - self

    def __mul__(self, other):
        if not isinstance(other, _L):
            return _L(self.c * float(other), self.lo)
        return _L(np.convolve(self.c, other.c), self.lo + other.lo)

    __rmul__ = __mul__

    def __truediv__(self, x: float):
        return _L(self.c / float(x), self.lo)

    def __call__(self, s: float) -> float:
        x = 0.0
        for c in self.c[::-1]:  # Horner, then the lowest power
            x = x * s + c
        if self.lo == 0:
            return float(x)
        with np.errstate(all="ignore"):
            return float(x * np.float64(s) ** self.lo)

    def deriv(self, s: float) -> float:
        k = np.arange(self.lo, self.lo + len(self.c)).astype(float)
        with np.errstate(all="ignore"):
            return float(np.sum(self.c * k * np.float64(s) ** (k - 1)))

    def roots(self, scale: float) -> list[float]:
        """The real roots s != 0 (s = scale x, roots in x by numpy.roots, nearly real kept)."""
        c = self.c * scale ** np.arange(self.lo, self.lo + len(self.c)).astype(float)
        nz = np.nonzero(c)[0]
        if len(nz) == 0:
            return []
        c = c[nz[0] : nz[-1] + 1]  # divide out s^k: s = 0 is never a family's root
        if len(c) < 2 or not np.all(np.isfinite(c)):
            return []
        r = np.roots(c[::-1])
        real = r[np.abs(r.imag) <= 1e-6 * np.maximum(1.0, np.abs(r.real))].real
        return sorted(float(x) * scale for x in real)


_S = _L([1.0], 1)  # the parameter itself


def _end_position(ts, jerks, p0, v0, a0):
    p, v, a = _L.lift(p0), _L.lift(v0), _L.lift(a0)
    for t, j in zip(ts, jerks):
        t = _L.lift(t)
        p = p + t * (v + t * (a / 2 + t * (j / 6)))
        v = v + t * (a + t * (j / 2))
        a = a + t * j
    return p


def _uddu(J: float) -> tuple[float, ...]:
    return (J, 0.0, -J, 0.0, -J, 0.0, J)


# ----------------------------------------------------------------------------------------------
# validation of a candidate (integrated exactly)


@dataclass
class _Axis:
    """One axis's problem after braking: start (p0, v0, a0), target, limits."""

    p0: float
    v0: float
    a0: float
    pf: float
    vf: float
    af: float
    v: float
    a: float
    j: float

    @property
    def pd(self) -> float:
        return self.pf - self.p0


_VEL_KINDS = ("ACC0_ACC1_VEL", "ACC1_VEL", "ACC0_VEL", "VEL")


def _check(ax: _Axis, t, J: float, kind: str, signs: str = "UDDU"):
    """The seven durations t with jerk +-J if they form a valid profile, else None."""
    t = [float(x) for x in t]
    for x in t:
        if not x >= 0.0:  # negative or NaN
            return None
    if kind in _VEL_KINDS and t[3] < _EPS:
        return None
    if kind in ("ACC0", "ACC0_ACC1") and t[1] < _EPS:
        return None
    if kind in ("ACC1", "ACC0_ACC1") and t[5] < _EPS:
        return None
    if sum(t) > T_MAX:
        return None
    if signs == "UDDU":
        pattern = (1, 0, -1, 0, -1, 0, 1)
    else:
        pattern = (1, 0, -1, 0, 1, 0, -1)
    jerks = [J * s if t[i] > 0 else 0.0 for i, s in enumerate(pattern)]
    vlim, alim = ax.v + LIM_EPS, ax.a + LIM_EPS
    p, v, a = ax.p0, ax.v0, ax.a0
    P, V, A = [p], [v], [a]
    for i in range(7):
        p, v, a = _integrate(t[i], p, v, a, jerks[i])
        if i == 2 and (kind in _VEL_KINDS or kind == "ACC0_ACC1"):
            a = 0.0
        if kind == "ACC1" and i == 2:
            a = -J / abs(J) * ax.a
        if kind == "ACC0_ACC1":
            if i == 0:
                a = J / abs(J) * ax.a
            if i == 4:
                a = -J / abs(J) * ax.a
        if i > 1 and a * A[i] < -_EPS and jerks[i] != 0.0:  # the velocity peaks in this phase
            v_peak = V[i] - A[i] * A[i] / (2 * jerks[i])
            if abs(v_peak) > vlim:
                return None
        P.append(p)
        V.append(v)
        A.append(a)
    ok = (
        abs(P[7] - ax.pf) < P_PREC
        and abs(V[7] - ax.vf) < V_PREC
        and abs(A[7] - ax.af) < A_PREC
        and all(abs(A[k]) <= alim for k in (1, 3, 5))
        and all(abs(V[k]) <= vlim for k in (3, 4, 5, 6))
    )
    if not ok:
        return None
    prof = Profile(ax.p0, ax.v0, ax.a0, tuple(t), tuple(jerks), 0, kind, 1 if J > 0 else -1)
    return _refined(prof, ax.pf, ax.vf, ax.af)


# ----------------------------------------------------------------------------------------------
# step 1: the extremal profiles of every family


def _sqrt(x: float) -> float:
    return math.sqrt(x) if x >= 0.0 else math.nan


def _limits(ax: _Axis, sgn: int) -> tuple[float, float, float, float]:
    """(J, vmax, amax, amin) of the direction sgn: the limits the profile heads for first."""
    return sgn * ax.j, sgn * ax.v, sgn * ax.a, -sgn * ax.a


def _with_cruise(ax: _Axis, t, J: float):
    """t with t[3] (the cruise at the velocity the first three phases reach, a = 0 there) set
    so that the position ends on the target."""
    t = list(t)
    p3, v3, _ = ax.p0, ax.v0, ax.a0
    a = ax.a0
    for i, j in zip(range(3), (J, 0.0, -J)):
        p3, v3, a = _integrate(t[i], p3, v3, a, j)
    pb, vb, ab = 0.0, v3, 0.0
    for i, j in zip(range(4, 7), (-J, 0.0, J)):
        pb, vb, ab = _integrate(t[i], pb, vb, ab, j)
    t[3] = (ax.pf - p3 - pb) / v3 if v3 != 0.0 else math.nan
    return t


def _time_all_vel(ax: _Axis, sgn: int, out: list) -> None:
    """The four cases with a velocity plateau at vmax (first valid one only)."""
    J, VM, AM, Am = _limits(ax, sgn)
    v0, a0, vf, af = ax.v0, ax.a0, ax.vf, ax.af
    ta = _sqrt(a0 * a0 / (2 * J * J) + (VM - v0) / J)
    tb = _sqrt(af * af / (2 * J * J) + (VM - vf) / J)
    first_acc = ((AM - a0) / J, (a0 * a0 / 2 - AM * AM - J * (v0 - VM)) / (AM * J), AM / J)
    first_tri = (ta - a0 / J, 0.0, ta)
    second_acc = (-Am / J, -(af * af / 2 - Am * Am - J * (vf - VM)) / (Am * J), (af - Am) / J)
    second_tri = (tb, 0.0, tb + af / J)
    for kind, first, second in (
        ("ACC0_ACC1_VEL", first_acc, second_acc),
        ("ACC1_VEL", first_tri, second_acc),
        ("ACC0_VEL", first_acc, second_tri),
        ("VEL", first_tri, second_tri),
    ):
        t = _with_cruise(ax, (*first, 0.0, *second), J)
        prof = _check(ax, t, J, kind)
        if prof is not None:
            out.append(prof)
            return


def _solve_family(ax: _Axis, J: float, ts, kind: str, lo: float, hi: float, out, first_only):
    """Candidates of a one-parameter family: the durations ts are Laurent polynomials in s; the
    roots of (final position - pf) in [lo, hi] (s > 0), polished by Newton on the exact
    integration, each validated. Returns True when first_only and one was found."""
    jerks = _uddu(J)
    resid = _end_position(ts, jerks, ax.p0, ax.v0, ax.a0) - ax.pf
    scale = ax.a / ax.j
    ts = [_L.lift(t) for t in ts]

    def exact(s):
        p, v, a = ax.p0, ax.v0, ax.a0
        for t, j in zip(ts, jerks):
            p, v, a = _integrate(t(s), p, v, a, j)
        return p - ax.pf

    tol = 1e-9 * scale
    for s in resid.roots(scale):
        if not (s >= 0.0 and lo - tol <= s <= hi + tol):
            continue
        best, fbest = s, exact(s)
        for _ in range(4):
            if not abs(fbest) > 1e-15 * (1.0 + abs(ax.pf)):
                break
            d = resid.deriv(best)
            if not d or not math.isfinite(d):
                break
            nxt = best - fbest / d
            f = exact(nxt)
            if not abs(f) < abs(fbest):
                break
            best, fbest = nxt, f
        # a root on the family's edge: a duration off zero by rounding is zero
        cand = [t(best) for t in ts]
        cand = [0.0 if -1e-12 * scale < x < 0.0 else x for x in cand]
        prof = _check(ax, cand, J, kind)
        if prof is not None:
            out.append(prof)
            if first_only:
                return True
    return False


def _time_none_acc0_acc1(ax: _Axis, sgn: int, out: list, first_only: bool) -> None:
    """No velocity plateau: NONE (s = t2), ACC0 (a1 = amax, s = t2), ACC1 (a5 = amin, s = t0)."""
    J, _, AM, Am = _limits(ax, sgn)
    v0, a0, vf, af = ax.v0, ax.a0, ax.vf, ax.af
    vd = vf - v0
    s = _S
    inv = _L([1.0], -1)
    # NONE: a1^2 - a5^2 = K, a1 - a5 = J s
    K = J * vd + (a0 * a0 - af * af) / 2
    ts = [K / (2 * J * J) * inv + (-a0 / J) + s * 0.5, 0, s, 0, 0, 0]
    ts.append(-K / (2 * J * J) * inv + af / J + s * 0.5)
    if _solve_family(ax, J, ts, "NONE", (a0 - af) / J, (AM - Am) / J, out, first_only):
        return
    # ACC0: t0 to amax, plateau t1, then -J for s down to a5, +J to af
    a5 = AM - J * s
    dvj = (AM * AM - a0 * a0) / (2 * J) + (AM * AM - a5 * a5) / (2 * J)
    dvj = dvj + (af * af - a5 * a5) / (2 * J)
    ts = [(AM - a0) / J, (vd - dvj) / AM, s, 0, 0, 0, (af - AM) / J + s]
    if _solve_family(ax, J, ts, "ACC0", (AM - af) / J, (AM - Am) / J, out, first_only):
        return
    # ACC1: +J for s up to a1, -J down to amin, plateau t5, +J to af
    a1 = a0 + J * s
    dvj = (a1 * a1 - a0 * a0) / (2 * J) + (a1 * a1 - Am * Am) / (2 * J)
    dvj = dvj + (af * af - Am * Am) / (2 * J)
    ts = [s, 0, s + (a0 - Am) / J, 0, 0, (vd - dvj) / Am, (af - Am) / J]
    _solve_family(ax, J, ts, "ACC1", (Am - a0) / J, (AM - a0) / J, out, first_only)


def _time_acc0_acc1(ax: _Axis, sgn: int, out: list, first_only: bool) -> None:
    """Both acceleration plateaus at their limits, no cruise: s = t1, t5 from the velocity."""
    J, _, AM, Am = _limits(ax, sgn)
    v0, a0, vf, af = ax.v0, ax.a0, ax.vf, ax.af
    dvj = (AM * AM - a0 * a0) / (2 * J) + (AM * AM - Am * Am) / (2 * J)
    dvj += (af * af - Am * Am) / (2 * J)
    s = _S
    ts = [(AM - a0) / J, s, AM / J, 0, -Am / J, (vf - v0 - dvj - AM * s) / Am, (af - Am) / J]
    jerks = _uddu(J)
    resid = _end_position(ts, jerks, ax.p0, ax.v0, ax.a0) - ax.pf
    ts = [_L.lift(t) for t in ts]
    for root in sorted(resid.roots(ax.a / ax.j), reverse=J < 0):
        prof = _check(ax, [t(root) for t in ts], J, "ACC0_ACC1")
        if prof is not None:
            out.append(prof)
            if first_only:
                return


def _two_step(ax: _Axis, out: list) -> None:
    """Degenerate cases the families above miss to rounding (a phase exactly zero, a0 at its
    limit): the two- and three-phase forms, first valid one only."""
    v0, a0, vf, af = ax.v0, ax.a0, ax.vf, ax.af
    vd = vf - v0

    def add(t, J, kind):
        prof = _check(ax, t, J, kind)
        if prof is not None:
            out.append(prof)
            return True
        return False

    for sgn in (1, -1):  # NONE: up-down, or one jerk phase
        J, VM, AM, Am = _limits(ax, sgn)
        h0 = sgn * _sqrt((a0 * a0 + af * af) / 2 + J * vd)
        if add(((h0 - a0) / J, 0, (h0 - af) / J, 0, 0, 0, 0), J, "NONE"):
            return
        if add(((af - a0) / J, 0, 0, 0, 0, 0, 0), J, "NONE"):
            return
    for sgn in (1, -1):  # ACC0 with two or three phases
        J, VM, AM, Am = _limits(ax, sgn)
        t1 = (af * af - a0 * a0 + 2 * J * vd) / (2 * a0 * J) if a0 else math.nan
        if add((0, t1, (a0 - af) / J, 0, 0, 0, 0), J, "ACC0"):
            return
        t1 = (a0 * a0 + af * af - 2 * AM * AM + 2 * J * vd) / (2 * AM * J)
        if add(((AM - a0) / J, t1, (AM - af) / J, 0, 0, 0, 0), J, "ACC0"):
            return
        # up to a plateau at a free level a1 (the parameter), down to af
        a1, inv = _S, _L([1.0], -1)
        dv = (a1 * a1 * 2 - (a0 * a0 + af * af)) / (2 * J)
        ts = [(a1 - a0) / J, (vd - dv) * inv, (a1 - af) / J, 0, 0, 0, 0]
        resid = _end_position(ts, _uddu(J), ax.p0, ax.v0, ax.a0) - ax.pf
        for root in resid.roots(ax.a):
            if add([_L.lift(t)(root) for t in ts], J, "ACC0"):
                return
        t = (AM - Am) / J
        t1 = (a0 * a0 - af * af) / (2 * AM * J) + (vd + J * t * t) / AM - 2 * t
        if add(((AM - a0) / J, t1, t, 0, 0, 0, (af - Am) / J), J, "ACC0"):
            return
    for sgn in (1, -1):  # a cruise after bringing a0 to zero
        J, VM, AM, Am = _limits(ax, sgn)
        tb = _sqrt(af * af / (2 * J * J) + (VM - vf) / J)
        for first in ((-a0 / J, 0, 0), (0, 0, a0 / J)):
            if add(_with_cruise(ax, (*first, 0, tb, 0, tb + af / J), J), J, "VEL"):
                return
    for sgn in (1, -1):
        J, VM, AM, Am = _limits(ax, sgn)
        second = (-Am / J, -(af * af / 2 - Am * Am + J * (VM - vf)) / (Am * J), (af - Am) / J)
        if add(_with_cruise(ax, (0, 0, a0 / J, 0, *second), J), J, "ACC1_VEL"):
            return


def _extremal_profiles(ax: _Axis) -> list[Profile]:
    """Every valid extremal profile, in a fixed order (it decides how blocked intervals pair)."""
    out: list[Profile] = []
    pd = ax.pd
    if abs(ax.vf) < _EPS and abs(ax.af) < _EPS:
        # to rest: no blocked interval, the first profile found (the direction of pd first)
        sgn = 1 if pd >= 0 else -1
        if abs(ax.v0) < _EPS and abs(ax.a0) < _EPS and abs(pd) < _EPS:
            _time_none_acc0_acc1(ax, sgn, out, True)
        else:
            for s in (sgn, -sgn):
                _time_all_vel(ax, s, out)
                if not out:
                    _time_none_acc0_acc1(ax, s, out, True)
                if not out:
                    _time_acc0_acc1(ax, s, out, True)
                if out:
                    break
    else:
        _time_none_acc0_acc1(ax, 1, out, False)
        _time_none_acc0_acc1(ax, -1, out, False)
        _time_acc0_acc1(ax, 1, out, False)
        _time_acc0_acc1(ax, -1, out, False)
        _time_all_vel(ax, 1, out)
        _time_all_vel(ax, -1, out)
    if not out:
        _two_step(ax, out)
    return out


def _blocks(profiles: list[Profile]):
    """(minimum profile, blocked intervals, profiles at their right ends) from the valid
    extremal profiles: the fastest is the minimum, the others pair into blocked intervals."""
    n = len(profiles)
    if n == 0:
        return None
    T = [p.duration for p in profiles]
    if n == 1:
        return profiles[0], (), ()

    def interval(p, q):
        if p.duration < q.duration:
            return (p.duration, q.duration), q
        return (q.duration, p.duration), p

    if n == 2:
        if abs(T[0] - T[1]) < 8 * _EPS:
            return profiles[0], (), ()
        i = 0 if T[0] < T[1] else 1
        (iv, right) = interval(profiles[i], profiles[1 - i])
        return profiles[i], (iv,), (right,)
    profiles = list(profiles)
    if n == 4:  # numerically "identical" profiles of opposite directions
        d = [p.direction for p in profiles]
        if abs(T[0] - T[1]) < 32 * _EPS and d[0] != d[1]:
            del profiles[1]
        elif abs(T[2] - T[3]) < 256 * _EPS and d[2] != d[3]:
            del profiles[3]
        elif abs(T[0] - T[3]) < 256 * _EPS and d[0] != d[3]:
            del profiles[3]
        else:
            profiles = _dedupe(profiles)
        n = len(profiles)
        T = [p.duration for p in profiles]
    if n % 2 == 0 or n > 5:
        profiles = _dedupe(profiles)
        if len(profiles) % 2 == 0:  # cannot pair them: drop the slowest
            profiles = sorted(profiles, key=lambda p: p.duration)[:-1]
        n = len(profiles)
        T = [p.duration for p in profiles]
        if n == 1:
            return profiles[0], (), ()
    i = min(range(n), key=lambda k: T[k])
    others = [profiles[(i + k) % n] for k in range(1, n)]
    if n == 3:
        iv, right = interval(others[0], others[1])
        return profiles[i], (iv,), (right,)
    if n == 5:
        if others[0].direction == others[1].direction:
            pairs = ((others[0], others[1]), (others[2], others[3]))
        else:
            pairs = ((others[0], others[3]), (others[1], others[2]))
        ivs = [interval(*pq) for pq in pairs]
        return profiles[i], tuple(iv for iv, _ in ivs), tuple(r for _, r in ivs)
    srt = sorted(others, key=lambda p: p.duration)  # more than five: pair in order
    ivs = [interval(srt[k], srt[k + 1]) for k in range(0, len(srt) - 1, 2)]
    return profiles[i], tuple(iv for iv, _ in ivs), tuple(r for _, r in ivs)


def _dedupe(profiles: list[Profile]) -> list[Profile]:
    out: list[Profile] = []
    for p in profiles:
        if not any(abs(p.duration - q.duration) < 1e-12 * max(1.0, p.duration) for q in out):
            out.append(p)
    return out


def _refine(
    p0, v0, a0, pf, vf, af, phases, T: float | None = None, first: int = 0, flat: bool = False
):
    """Newton (minimum-norm) corrections of the nonzero durations of phases[first:] so that
    integrating them from (p0, v0, a0) ends exactly on (pf, vf, af) (and, given T, the total is
    T): what a valid profile was off by rounding (a cruise of 1e3 s after an acceleration of
    1e-12 drifts). flat: only the zero-jerk phases are corrected. d(end)/d(t_k) is the state's
    rate at the end of phase k, carried on by the later phases: dp += dv L + da L^2 / 2,
    dv += da L with L the time after phase k."""
    phases = [list(x) for x in phases]
    for _ in range(3):
        free = [
            k
            for k in range(first, len(phases))
            if phases[k][0] > 0.0 and not (flat and phases[k][1] != 0.0)
        ]
        if not free:
            break
        st = [(p0, v0, a0)]
        for t, jk in phases:
            st.append(_integrate(t, *st[-1], jk))
        p, v, a = st[-1]
        r = [p - pf, v - vf, a - af]
        if T is not None:
            r.append(math.fsum(t for t, _ in phases) - T)
        if max(abs(r[0]), 1e-300) <= 1e-15 * max(1.0, abs(pf)) and all(
            abs(x) <= 1e-16 for x in r[1:]
        ):
            break
        after = np.cumsum([t for t, _ in phases][::-1])[::-1].tolist() + [0.0]
        cols = []
        for k in free:
            _, vk, ak = st[k + 1]
            jk = phases[k][1]
            L = after[k + 1]
            col = [vk + ak * L + jk * L * L / 2, ak + jk * L, jk]
            if T is not None:
                col.append(1.0)
            cols.append(col)
        Jm = np.array(cols).T
        step = np.linalg.lstsq(Jm, -np.array(r), rcond=None)[0]
        for k, dk in zip(free, step.tolist()):
            phases[k][0] = max(phases[k][0] + dk, 0.0)
    return [tuple(x) for x in phases]


def _refined(prof: Profile, pf, vf, af) -> Profile:
    phases = _refine(prof.p0, prof.v0, prof.a0, pf, vf, af, zip(prof.durations, prof.jerks))
    return Profile(
        prof.p0,
        prof.v0,
        prof.a0,
        tuple(t for t, _ in phases),
        prof.jerks,
        prof.n_brake,
        prof.kind,
        prof.direction,
    )


# ----------------------------------------------------------------------------------------------
# braking an out-of-limit start back inside


def _cmin(a: float, b: float) -> float:
    return b if b < a else a


def _cmax(a: float, b: float) -> float:
    return b if a < b else a


def _v_after(v0: float, a0: float, j: float, t: float) -> float:
    return v0 + t * (a0 + j * t / 2)


def _velocity_brake(v0, a0, vmax, vmin, amin, jmax):
    """jerk -jmax until the velocity can be held (or amin is reached, then hold amin)."""
    t_to_amin = (a0 - amin) / jmax
    t_to_vmax = a0 / jmax + _sqrt(a0 * a0 + 2 * jmax * (v0 - vmax)) / abs(jmax)
    t_to_vmin = a0 / jmax + _sqrt(a0 * a0 / 2 + jmax * (v0 - vmin)) / abs(jmax)
    t_first = _cmin(t_to_vmax, t_to_vmin)
    if t_to_amin < t_first:
        v_at_amin = _v_after(v0, a0, -jmax, t_to_amin)
        t_hold_vmax = -(v_at_amin - vmax) / amin
        t_hold_vmin = amin / (2 * jmax) - (v_at_amin - vmin) / amin
        return [_cmax(t_to_amin - BRAKE_EPS, 0.0), _cmax(_cmin(t_hold_vmax, t_hold_vmin), 0.0)]
    return [_cmax(t_first - BRAKE_EPS, 0.0), 0.0]


def _acceleration_brake(v0, a0, vmax, vmin, amax, amin, jmax):
    """a0 beyond amax: jerk -jmax back to amax (then hold it if the velocity falls too low)."""
    t_to_amax = (a0 - amax) / jmax
    v_at_amax = _v_after(v0, a0, -jmax, t_to_amax)
    v_at_azero = _v_after(v0, a0, -jmax, a0 / jmax)
    if (v_at_azero > vmax and jmax > 0) or (v_at_azero < vmax and jmax < 0):
        return _velocity_brake(v0, a0, vmax, vmin, amin, jmax)
    if (v_at_amax < vmin and jmax > 0) or (v_at_amax > vmin and jmax < 0):
        t_to_vmin = -(v_at_amax - vmin) / amax
        t_to_vmax = -amax / (2 * jmax) - (v_at_amax - vmax) / amax
        return [t_to_amax + BRAKE_EPS, _cmax(_cmin(t_to_vmin, t_to_vmax - BRAKE_EPS), 0.0)]
    return [t_to_amax + BRAKE_EPS, 0.0]


def brake_phases(v0: float, a0: float, v: float, a: float, j: float) -> list[tuple[float, float]]:
    """The (duration, jerk) phases (at most two) that bring a start state outside the limits
    back inside them: a0 beyond +-a is brought back at jerk -+j (holding the limit acceleration
    if the velocity would otherwise overshoot the other way); a velocity beyond +-v, or one an
    acceleration will carry beyond it (v0 + a0 |a0| / (2 j)), is braked at jerk -+j until the
    velocity can be held, holding -+a if that limit is reached first."""

    def v_at_azero(jerk):
        return v0 + a0 * a0 / (2 * jerk)

    t, sgn = [0.0, 0.0], 1.0
    if a0 > a:
        t = _acceleration_brake(v0, a0, v, -v, a, -a, j)
    elif a0 < -a:
        t, sgn = _acceleration_brake(v0, a0, -v, v, -a, a, -j), -1.0
    elif (v0 > v and v_at_azero(-j) > -v) or (a0 > 0 and v_at_azero(j) > v):
        t = _velocity_brake(v0, a0, v, -v, -a, j)
    elif (v0 < -v and v_at_azero(j) < v) or (a0 < 0 and v_at_azero(-j) < -v):
        t, sgn = _velocity_brake(v0, a0, -v, v, a, -j), -1.0
    if not (t[0] > 0.0 or t[1] > 0.0):  # (NaN durations: no brake)
        return []
    phases = [(t[0], -sgn * j)] if t[0] > 0.0 else []
    if t[1] > 0.0:
        phases.append((t[1], 0.0))
    return phases


# ----------------------------------------------------------------------------------------------
# input validation


def _scalar(name: str, x, positive: bool = False, index: int | None = None) -> float:
    label = name if index is None else f"{name}[{index}]"
    try:
        x = float(x)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{label} = {x!r} must be a number") from None
    if not math.isfinite(x):
        raise InvalidInputError(f"{label} = {x} must be finite")
    if positive and not x > 0.0:
        raise InvalidInputError(f"{label} = {x} must be > 0")
    return x


def _axis_input(p0, v0, a0, pf, vf, af, v, a, j, index: int | None = None):
    names = ("p0", "v0", "a0", "pf", "vf", "af")
    st = [_scalar(n, x, index=index) for n, x in zip(names, (p0, v0, a0, pf, vf, af))]
    lim = [_scalar(n, x, True, index) for n, x in zip(("vmax", "amax", "jmax"), (v, a, j))]
    p0, v0, a0, pf, vf, af = st
    v, a, j = lim
    sfx = "" if index is None else f"[{index}]"
    check_target(vf, af, v, a, j, f"vf{sfx}", f"af{sfx}")
    return p0, v0, a0, pf, vf, af, v, a, j


def check_target(vf, af, v, a, j, vname="vf", aname="af") -> None:
    """A target state must be one the limits allow arriving in: |vf| <= v, |af| <= a, and the
    velocity where the acceleration was last zero, vf - af |af| / (2 j), within +-v (a start
    state may be outside: it is braked first). InvalidInputError naming ``vname``/``aname``."""
    if abs(vf) > v:
        raise InvalidInputError(f"{vname} = {vf} must be within +-vmax = {v}")
    if abs(af) > a:
        raise InvalidInputError(f"{aname} = {af} must be within +-amax = {a}")
    v_before = vf - af * abs(af) / (2 * j)  # the velocity where a was last zero
    if abs(v_before) > v:
        raise InvalidInputError(
            f"{aname} = {af} cannot be reached at {vname} = {vf}: the velocity before "
            f"it, vf - af |af| / (2 jmax) = {v_before}, is beyond +-vmax = {v}"
        )


# ----------------------------------------------------------------------------------------------
# step 1: the minimum duration of one axis


def _brake(p0, v0, a0, v, a, j):
    phases = brake_phases(v0, a0, v, a, j)
    p, vv, aa = p0, v0, a0
    for t, jk in phases:
        p, vv, aa = _integrate(t, p, vv, aa, jk)
    return phases, (p, vv, aa)


def _prepend(phases, p0, v0, a0, prof: Profile) -> Profile:
    if not phases:
        return prof
    return Profile(
        p0,
        v0,
        a0,
        tuple(t for t, _ in phases) + prof.durations,
        tuple(jk for _, jk in phases) + prof.jerks,
        len(phases),
        prof.kind,
        prof.direction,
    )


def _min_time(p0, v0, a0, pf, vf, af, v, a, j) -> MinTime:
    phases, (pb, vb, ab) = _brake(p0, v0, a0, v, a, j)
    ax = _Axis(pb, vb, ab, pf, vf, af, v, a, j)
    at_target = not phases and pf == pb and vb == vf and ab == af
    if at_target and vf == 0.0 and af == 0.0:
        found = _blocks([Profile(pb, vb, ab, (0.0,) * 7, (0.0,) * 7, 0, "NONE", 1)])
    else:
        found = _blocks(_extremal_profiles(ax))
    if found is None:
        raise InfeasibleError(
            f"no jerk-limited profile found from (p0, v0, a0) = ({p0}, {v0}, {a0}) to "
            f"(pf, vf, af) = ({pf}, {vf}, {af}) within vmax = {v}, amax = {a}, jmax = {j}"
        )
    best, ivs, rights = found
    if at_target and best.duration > 0.0:
        # already on a moving target: the exact no-op, then nothing until the first profile
        ivs, rights = ((0.0, best.duration), *ivs), (best, *rights)
        best = Profile(pb, vb, ab, (0.0,) * 7, (0.0,) * 7, 0, "NONE", 1)
    tb = math.fsum(t for t, _ in phases)
    best = _prepend(phases, p0, v0, a0, best)
    rights = tuple(_prepend(phases, p0, v0, a0, r) for r in rights)
    ivs = tuple((lo + tb, hi + tb) for lo, hi in ivs)
    return MinTime(best.duration, best, ivs, rights)


def min_time_1dof(p0, v0, a0, pf, vf, af, v, a, j) -> MinTime:
    """Step 1 of one axis: the minimum duration, the blocked intervals, the profile.

    Start states outside the limits are braked first (the brake counts in the duration);
    the target state must be within them (InvalidInputError otherwise).
    """
    return _min_time(*_axis_input(p0, v0, a0, pf, vf, af, v, a, j))


# ----------------------------------------------------------------------------------------------
# step 2: a profile of a given duration


def _vel_transition(v1: float, a1: float, v2: float, a2: float, a: float, j: float):
    """The fastest jerk-limited change from (v1, a1) to (v2, a2), as (duration, jerk) phases:
    jerk s j to a peak acceleration ap, (a plateau at ap = s a), jerk -s j to a2, where the
    velocity gained is (2 ap^2 - a1^2 - a2^2) / (2 s j) (+ ap t_plateau). None if impossible."""
    best = None
    for s in (1.0, -1.0):
        J = s * j
        ap2 = J * (v2 - v1) + (a1 * a1 + a2 * a2) / 2
        if ap2 < 0.0:
            continue
        ap = s * math.sqrt(ap2)
        tp = 0.0
        if abs(ap) > a:
            ap = s * a
            tp = (v2 - v1 - (2 * ap * ap - a1 * a1 - a2 * a2) / (2 * J)) / ap
        t1, t3 = (ap - a1) / J, (ap - a2) / J
        if t1 < -1e-15 or t3 < -1e-15 or tp < 0.0:
            continue
        phases = [(max(t1, 0.0), J), (tp, 0.0), (max(t3, 0.0), -J)]
        total = t1 + tp + t3
        if best is None or total < best[0]:
            best = (total, phases)
    return None if best is None else best[1]


def _displacement(phases, v, a):
    p = 0.0
    for t, jk in phases:
        p, v, a = _integrate(t, p, v, a, jk)
    return p, v, a


def _valid(ax: _Axis, phases, T: float, tol: float = 1.0) -> bool:
    """Ends on the target at T, and velocity, acceleration and jerk within the limits."""
    if not all(t >= 0.0 and math.isfinite(t) for t, _ in phases):
        return False
    if abs(math.fsum(t for t, _ in phases) - T) > 1e-13 * max(1.0, T):
        return False
    p, v, a = ax.p0, ax.v0, ax.a0
    vl, al = ax.v * (1 + 1e-9) + LIM_EPS, ax.a * (1 + 1e-9) + LIM_EPS
    for t, jk in phases:
        if abs(jk) > ax.j * (1 + 1e-12):
            return False
        p1, v1, a1 = _integrate(t, p, v, a, jk)
        if abs(v1) > vl or abs(a1) > al:
            return False
        if jk != 0.0 and a * a1 < 0.0:  # a velocity extremum inside
            if abs(v - a * a / (2 * jk)) > vl:
                return False
        p, v, a = p1, v1, a1
    scale = max(1.0, abs(ax.pf), abs(ax.p0))
    return (
        abs(p - ax.pf) <= 1e-9 * scale * tol
        and abs(v - ax.vf) <= 1e-9 * max(1.0, ax.v) * tol
        and abs(a - ax.af) <= 1e-9 * max(1.0, ax.a) * tol
    )


def _accept(ax: _Axis, phases, T: float):
    """The phases corrected to end exactly on the target at T, if they are then valid.

    A long cruise (a zero-jerk phase at an acceleration zero to rounding) would turn that
    rounding into a drift (1e-15 m/s^2 over 1e4 s is 5e-8 m): the phases before it are nudged
    by ulps until the acceleration there is exactly zero, and only the zero-jerk phases are then
    corrected."""
    phases = _exact_cruise(ax, [tuple(x) for x in phases])
    first = _stretch(phases, T)
    if _valid(ax, first, T):
        return first
    tuned = _tuned_cruise(ax, first, T)
    if tuned is not None:
        return tuned
    flat = False
    k = max(range(len(phases)), key=lambda i: phases[i][0] if phases[i][1] == 0.0 else -1.0)
    if phases[k][1] == 0.0 and phases[k][0] > 0.0:
        a = ax.a0
        for t, jk in phases[:k]:
            a = a + t * jk
        flat = a == 0.0
    phases = _refine(ax.p0, ax.v0, ax.a0, ax.pf, ax.vf, ax.af, phases, T, 0, flat)
    phases = _stretch(phases, T)
    return phases if _valid(ax, phases, T) else None


def _tuned_cruise(ax: _Axis, phases, T: float):
    """A long cruise (zero jerk at an acceleration exactly 0.0) whose velocity is off by
    rounding (a difference of large velocities: 1e-15 m/s over 1e6 s is 1e-9 m) set to the
    velocity that ends on the target: two micro-phases (h, c), (h, -c) before it, h = 2^k, add
    c h^2 to the velocity and leave the acceleration exactly 0.0. None unless then valid."""
    k = max(range(len(phases)), key=lambda i: phases[i][0] if phases[i][1] == 0.0 else -1.0)
    if not (phases[k][1] == 0.0 and phases[k][0] > 0.0):
        return None
    a = ax.a0
    for t, jk in phases[:k]:
        a = a + t * jk
    if a != 0.0:
        return None
    for _ in range(3):
        L = math.fsum(t for t, _ in phases[k:])
        e = _end_state(ax, phases)[0] - ax.pf
        dv = -e / L
        if not (dv != 0.0 and math.isfinite(dv)):
            return None
        h = 2.0 ** math.ceil(math.log2(math.sqrt(abs(dv) / ax.j)))
        c = dv / (h * h)
        if not (abs(c) <= ax.j and phases[k][0] > 2 * h):
            return None
        phases = [*phases[:k], (h, c), (h, -c), (phases[k][0] - 2 * h, 0.0), *phases[k + 1 :]]
        phases = _stretch(phases, T)
        if _valid(ax, phases, T):
            return phases
        k += 2
    return None


def _exact_cruise(ax: _Axis, phases):
    """phases whose longest zero-jerk phase (the cruise) runs at an acceleration that is zero
    to rounding (|a| < 1e-9 amax) made to run at exactly 0.0: the jerk phases before it nudged
    by ulps (_zero_acceleration), else a micro-phase of duration h = 2^k >= |a| / jmax and jerk
    -a / h (both exact: a + h (-a / h) == 0.0) inserted before it."""
    k = max(range(len(phases)), key=lambda i: phases[i][0] if phases[i][1] == 0.0 else -1.0)
    if not (phases[k][1] == 0.0 and phases[k][0] > 0.0):
        return phases
    a = ax.a0
    for t, jk in phases[:k]:
        a = a + t * jk
    if a == 0.0 or not abs(a) < 1e-9 * ax.a:
        return phases
    nudged = _zero_acceleration(ax.a0, phases, k)
    if nudged is not None:
        return nudged
    h = 2.0 ** math.ceil(math.log2(abs(a) / ax.j))
    if not (h > 0.0 and abs(a / h) <= ax.j):
        return phases
    return [*phases[:k], (h, -a / h), (phases[k][0] - h, 0.0), *phases[k + 1 :]]


def _zero_acceleration(a0: float, phases, k: int):
    """phases with the last two jerk phases before phase k nudged by a few ulps so that the
    acceleration integrated up to phase k (as _integrate does) is exactly 0.0; None if no
    nudge does it."""
    idx = [i for i in range(k) if phases[i][1] != 0.0 and phases[i][0] > 0.0]
    if not idx:
        return None
    last = idx[-1]
    prev = idx[-2] if len(idx) > 1 else None
    base = [t for t, _ in phases]
    for dprev in (0, 1, -1, 2, -2, 3, -3) if prev is not None else (0,):
        t = list(base)
        if prev is not None:
            for _ in range(abs(dprev)):
                t[prev] = math.nextafter(t[prev], math.inf if dprev > 0 else -math.inf)
        a_before = a0
        for i in range(last):
            a_before = a_before + t[i] * phases[i][1]
        jk = phases[last][1]
        guess = -a_before / jk
        if not guess >= 0.0:
            continue
        cand = guess
        for _ in range(3):
            cand = math.nextafter(cand, -math.inf)
        for _ in range(7):
            a = a_before + cand * jk
            for i in range(last + 1, k):
                a = a + t[i] * phases[i][1]
            if a == 0.0:
                t[last] = cand
                return [(ti, jk_) for ti, (_, jk_) in zip(t, phases)]
            cand = math.nextafter(cand, math.inf)
    return None


def _cheb_roots(f, lo, hi, deg):
    """Real roots in [lo, hi] of the polynomial f (degree <= deg), from its values at deg + 1
    Chebyshev nodes (a fit that is exact for a polynomial, to rounding)."""
    if not (hi > lo) or not math.isfinite(hi - lo):
        return []
    n = deg + 1
    xs = [math.cos(math.pi * (k + 0.5) / n) for k in range(n)]
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    ys = [f(mid + half * x) for x in xs]
    if not all(math.isfinite(y) for y in ys):
        return []
    c = np.polynomial.chebyshev.chebfit(xs, ys, deg)
    big = max(abs(x) for x in c)
    if big == 0.0:
        return []
    c[np.abs(c) < 1e-13 * big] = 0.0
    nz = np.nonzero(c)[0]
    if len(nz) == 0 or nz[-1] == 0:
        return []
    r = np.polynomial.chebyshev.chebroots(c[: nz[-1] + 1])
    out = []
    for z in r.tolist():
        z = complex(z)
        if abs(z.imag) <= 1e-5 and -1.0 - 1e-6 <= z.real <= 1.0 + 1e-6:
            out.append(mid + half * min(1.0, max(-1.0, z.real)))
    return out


def _udxx(J: float, sg: int) -> tuple[float, ...]:
    """The jerks of UDDU (sg = -1) or UDUD (sg = +1) with +-J first."""
    return (J, 0.0, -J, 0.0, sg * J, 0.0, -sg * J)


def _cruise_families(ax: _Axis, T: float, J: float, sg: int):
    """The four velocity-plateau families of duration T (a = 0 on the cruise, t3): the cruise
    velocity is free. Each is (kind, lo, hi, degree, fn) with fn(s) = (D, seven durations) and
    D(s)^3 (final position - pf) a polynomial of that degree in s on [lo, hi]."""
    a0, af, vd, amax = ax.a0, ax.af, ax.vf - ax.v0, ax.a
    sgn = 1.0 if J > 0 else -1.0
    L1, L5 = sgn * amax, sg * sgn * amax

    def half(a1, a5):  # jerk phases t0, t2, t4, t6 and the velocity they gain
        dv = (2 * a1 * a1 - a0 * a0) / (2 * J) + sg * (2 * a5 * a5 - af * af) / (2 * J)
        return (a1 - a0) / J, a1 / J, sg * a5 / J, sg * (a5 - af) / J, dv

    def make(t0, t1, t2, t4, t5, t6):
        return (t0, t1, t2, T - (t0 + t1 + t2 + t4 + t5 + t6), t4, t5, t6)

    def f_acc0_acc1(s):
        t0, t2, t4, t6, dv = half(L1, L5)
        return 1.0, make(t0, s, t2, t4, (vd - dv - L1 * s) / L5, t6)

    def f_acc1(s):
        t0, t2, t4, t6, dv = half(s, L5)
        return 1.0, make(t0, 0.0, t2, t4, (vd - dv) / L5, t6)

    def f_acc0(s):
        t0, t2, t4, t6, dv = half(L1, s)
        return 1.0, make(t0, (vd - dv) / L1, t2, t4, 0.0, t6)

    fams = [("ACC0_ACC1_VEL", 0.0, T, 3, f_acc0_acc1)]
    if sg < 0:
        K = J * vd + (a0 * a0 - af * af) / 2

        def f_vel(u):  # a1 - a5 = u, a1 + a5 = K / u
            t0, t2, t4, t6, _ = half((u + K / u) / 2, (K / u - u) / 2)
            return u, make(t0, 0.0, t2, t4, 0.0, t6)

        # |a1|, |a5| as large as a cruise within +-vmax allows
        m1 = min(amax, math.sqrt(abs(J) * (ax.v + abs(ax.v0)) + a0 * a0 / 2))
        m5 = min(amax, math.sqrt(abs(J) * (ax.v + abs(ax.vf)) + af * af / 2))
        lo, hi = sorted((0.0, sgn * (m1 + m5)))
        fams.append(("VEL", lo, hi, 6, f_vel))
    else:
        K = J * vd + (a0 * a0 + af * af) / 2
        if K >= 0.0:
            r = sgn * math.sqrt(K)

            def f_vel(w):  # a1 = r (1 - w^2) / (1 + w^2), a5 = 2 r w / (1 + w^2)
                D = 1.0 + w * w
                t0, t2, t4, t6, _ = half(r * (1 - w * w) / D, 2 * r * w / D)
                return D, make(t0, 0.0, t2, t4, 0.0, t6)

            fams.append(("VEL", 0.0, 1.0, 6, f_vel))
    lo, hi = sorted((sg * sgn * max(0.0, sg * sgn * af), L5))
    fams.append(("ACC0_VEL", lo, hi, 6, f_acc0))
    lo, hi = sorted((sgn * max(0.0, sgn * a0), L1))
    fams.append(("ACC1_VEL", lo, hi, 6, f_acc1))
    return fams


def _end_p(ax: _Axis, t, jerks) -> float:
    p, v, a = ax.p0, ax.v0, ax.a0
    for ti, jk in zip(t, jerks):
        p, v, a = _integrate(ti, p, v, a, jk)
    return p


def _solve_family2(ax: _Axis, T: float, jerks, lo, hi, deg, fn):
    """The valid profiles of duration T of one family (its roots, polished, validated)."""

    def resid(s):
        try:
            D, t = fn(s)
            return D * D * D * (_end_p(ax, t, jerks) - ax.pf)
        except (ZeroDivisionError, OverflowError):
            return math.nan

    tiny = 1e-10 * ax.a / ax.j + 4 * _EPS * T

    def phases_at(s):  # the cruise at an acceleration exactly zero (see _accept)
        t = [0.0 if -tiny < x < 0.0 else x for x in fn(s)[1]]
        return _exact_cruise(ax, list(zip(t, jerks)))

    def f(s):
        try:
            return _end_state(ax, phases_at(s))[0] - ax.pf
        except (ZeroDivisionError, OverflowError, ValueError):
            return math.nan

    roots = []
    with np.errstate(all="ignore"):
        for k in range(3):  # three pieces: the fit resolves roots in a narrow region
            roots += _cheb_roots(resid, lo + (hi - lo) * k / 3, lo + (hi - lo) * (k + 1) / 3, deg)
    h = 1e-8 * (hi - lo)
    for s in roots:
        phases = _polish_accept(ax, T, f, phases_at, s, h)
        if phases is not None:
            return phases
    return None


def _end_state(ax: _Axis, phases):
    p, v, a = ax.p0, ax.v0, ax.a0
    for t, jk in phases:
        p, v, a = _integrate(t, p, v, a, jk)
    return p, v, a


def _polish_accept(ax: _Axis, T: float, f, phases_at, s: float, h: float):
    """Newton (central differences, step h) on the position residual f from the root s, then
    the phases there if _accept takes them."""
    fs = f(s)
    if not math.isfinite(fs):
        return None
    for _ in range(5):
        if not abs(fs) > 1e-15 * (1.0 + abs(ax.pf)):
            break
        d = (f(s + h) - f(s - h)) / (2 * h)
        if not d or not math.isfinite(d):
            break
        nxt = s - fs / d
        fnx = f(nxt)
        if not abs(fnx) < abs(fs):
            break
        s, fs = nxt, fnx
    try:
        phases = phases_at(s)
    except (ZeroDivisionError, OverflowError, ValueError):
        return None
    if not all(t >= 0.0 and math.isfinite(t) for t, _ in phases):
        return None
    return _accept(ax, phases, T)


def _cruise_step2(ax: _Axis, T: float):
    """A velocity-plateau profile of duration T (ruckig's order: the direction of pd - T v0
    first, ACC0_ACC1_VEL, VEL, ACC0_VEL, ACC1_VEL; UDDU then UDUD)."""
    up = ax.pd > T * ax.v0
    for J in (ax.j, -ax.j) if up else (-ax.j, ax.j):
        fams = {sg: {f[0]: f[1:] for f in _cruise_families(ax, T, J, sg)} for sg in (-1, 1)}
        for kind in ("ACC0_ACC1_VEL", "VEL", "ACC0_VEL", "ACC1_VEL"):
            for sg in (-1, 1):
                if kind in fams[sg]:
                    phases = _solve_family2(ax, T, _udxx(J, sg), *fams[sg][kind])
                    if phases is not None:
                        return phases
    return None


# The no-cruise families of duration T. A profile of jerks (J, 0, -J, 0, sg J, 0, -sg J) is set
# by its acceleration levels a1, a3, a5 (the plateaus t1, t3, t5 run at them; the jerk phases
# between are (a1 - a0) / J, (a1 - a3) / J, (a5 - a3) / (sg J), (a5 - af) / (sg J)). A plateau
# is absent ("0"), at its limit ("L": a1 = +-amax, a3 = -+amax in UDUD, a5 = -+amax in UDDU,
# +-amax in UDUD), or free. In UDDU without t3 the descent is one phase (a3 = a5). Each family
# has three unknowns (levels and plateau durations) for the three conditions (T, velocity,
# position): the parameter s is one level; y from the (linear) duration, x from the velocity
# (a quadratic: two branches); the position residual is sampled over s, its sign changes
# bisected, and the candidates polished and validated like the cruise families.
_NO_CRUISE = (  # (sg, t1, t3, t5 modes, the parameter s, x, y)
    (-1, "F", "0", "0", "a1", "a5", "t1"),
    (-1, "0", "0", "F", "a1", "a5", "t5"),
    (-1, "L", "0", "F", "a5", "t1", "t5"),
    (-1, "F", "0", "L", "a1", "t1", "t5"),
    (1, "0", "0", "0", "a1", "a3", "a5"),
    (1, "L", "0", "0", "a3", "a5", "t1"),
    (1, "0", "0", "L", "a1", "a3", "t5"),
    (1, "L", "0", "L", "a3", "t1", "t5"),
    (1, "0", "L", "0", "a1", "a5", "t3"),
    (1, "L", "L", "0", "a5", "t1", "t3"),
    (1, "0", "L", "L", "a1", "t3", "t5"),
    # "A": a plateau at the start's or the target's acceleration (t0 = 0 or t6 = 0: the axis
    # holds its state, e.g. a cruise at v0 = +-vmax, before or after the move)
    (-1, "A", "0", "F", "a5", "t1", "t5"),
    (-1, "F", "0", "A", "a1", "t1", "t5"),
    (1, "A", "0", "0", "a3", "a5", "t1"),
    (1, "A", "L", "0", "a5", "t1", "t3"),
    (1, "A", "0", "L", "a3", "t1", "t5"),
    (1, "0", "0", "A", "a1", "a3", "t5"),
    (1, "L", "0", "A", "a3", "t1", "t5"),
    (1, "0", "L", "A", "a1", "t3", "t5"),
    (1, "A", "0", "A", "a3", "t1", "t5"),
    # the same with s the hold's duration (a0 = af: the velocity fixes the levels alone)
    (-1, "A", "0", "F", "t1", "a5", "t5"),
    (-1, "F", "0", "A", "t5", "a1", "t1"),
    (1, "A", "0", "0", "t1", "a3", "a5"),
    (1, "A", "L", "0", "t1", "a5", "t3"),
    (1, "A", "0", "L", "t1", "a3", "t5"),
    (1, "0", "0", "A", "t5", "a3", "a1"),
    (1, "L", "0", "A", "t5", "a3", "t1"),
    (1, "0", "L", "A", "t5", "a1", "t3"),
    (1, "A", "0", "A", "t1", "a3", "t5"),
)


def _no_cruise_family(ax: _Axis, T: float, J: float, spec):
    sg, m1, m3, m5, sname, xname, yname = spec
    a0, af, amax = ax.a0, ax.af, ax.a
    sgn = 1.0 if J > 0 else -1.0
    fixed = {"t1": 0.0, "t3": 0.0, "t5": 0.0}
    if m1 in "LA":
        fixed["a1"] = sgn * amax if m1 == "L" else a0
        del fixed["t1"]
    if m3 == "L":
        fixed["a3"] = -sgn * amax
        del fixed["t3"]
    if m5 in "LA":
        fixed["a5"] = sg * sgn * amax if m5 == "L" else af
        del fixed["t5"]
    for m, k in ((m1, "t1"), (m3, "t3"), (m5, "t5")):
        if m == "F":
            del fixed[k]
    merged = sg < 0 and m3 == "0"
    sJ = sg * J
    vd = ax.vf - ax.v0

    def durations(u):
        a1, a5 = u["a1"], u["a5"]
        a3 = a5 if merged else u["a3"]
        return [
            (a1 - a0) / J,
            u["t1"],
            (a1 - a3) / J,
            u["t3"],
            (a5 - a3) / sJ,
            u["t5"],
            (a5 - af) / sJ,
        ]

    jerks = _udxx(J, sg)

    def vgain(t, u):
        a1, a5 = u["a1"], u["a5"]
        a3 = a5 if merged else u["a3"]
        lv = (a0, a1, a1, a3, a3, a5, a5)
        return sum(lv[i] * t[i] + jerks[i] * t[i] * t[i] / 2 for i in range(7))

    def solve(s):
        """The (up to two) unknown sets at s: y from the duration, x from the velocity."""
        u = dict(fixed)
        u[sname] = s
        if merged:
            u.setdefault("a3", 0.0)

        def y_of(x):
            u[xname] = x
            u[yname] = 0.0
            r0 = math.fsum(durations(u)) - T
            u[yname] = 1.0
            r1 = math.fsum(durations(u)) - T
            return -r0 / (r1 - r0)

        def g(x):
            u[xname] = x
            u[yname] = y_of(x)
            return vgain(durations(u), u) - vd

        sc = amax if xname[0] == "a" else max(T, 1e-300)
        g0, gp, gm = g(0.0), g(sc), g(-sc)
        c2 = (gp + gm - 2 * g0) / (2 * sc * sc)
        c1 = (gp - gm) / (2 * sc)
        if abs(c2) <= 1e-12 * (abs(c1) / sc + abs(g0) / (sc * sc)):
            xs = [-g0 / c1] if c1 else []
        else:
            disc = c1 * c1 - 4 * c2 * g0
            if disc < 0.0:
                return []
            q = -0.5 * (c1 + math.copysign(math.sqrt(disc), c1))
            xs = sorted([q / c2, g0 / q] if q else [0.0, 0.0])
        out = []
        for x in xs:
            if not math.isfinite(x):
                out.append(None)
                continue
            # Newton on the velocity (the quadratic fit is exact only to rounding)
            for _ in range(2):
                gx = g(x)
                d = 2 * c2 * x + c1
                if not d:
                    break
                x -= gx / d
            uu = dict(u)
            uu[xname] = x
            uu[yname] = y_of(x)
            out.append(durations(uu))
        return out

    return solve, jerks


def _no_cruise_step2(ax: _Axis, T: float, n: int = 48):
    """A no-cruise profile of duration T (see _NO_CRUISE), both directions."""
    up = ax.pd > T * ax.v0
    for J in (ax.j, -ax.j) if up else (-ax.j, ax.j):
        for spec in _NO_CRUISE:
            solve, jerks = _no_cruise_family(ax, T, J, spec)
            if spec[4][0] == "a":  # s a level in [-amax, amax], or a duration in [0, T]
                lo0, wid = -ax.a, 2.0 * ax.a
            else:
                lo0, wid = 0.0, T
            for branch in (0, 1):
                phases = _search_branch(ax, T, solve, jerks, branch, lo0, wid, n)
                if phases is not None:
                    return phases
    return None


def _search_branch(ax: _Axis, T: float, solve, jerks, branch: int, lo0: float, wid: float, n):
    """The first valid profile on one branch of a no-cruise family: the position residual at
    n + 1 points of [lo0, lo0 + wid], every sign change bisected, polished, validated."""
    tiny = 1e-10 * ax.a / ax.j + 4 * _EPS * T

    def durs(s):
        try:
            r = solve(s)
        except (ZeroDivisionError, OverflowError, ValueError):
            return None
        return r[branch] if len(r) > branch else None

    def phases_at(s):
        t = durs(s)
        if t is None:
            raise ValueError
        t = [0.0 if -tiny < x < 0.0 else x for x in t]
        return _exact_cruise(ax, list(zip(t, jerks)))

    def f(s):
        t = durs(s)
        if t is None or not all(math.isfinite(x) for x in t):
            return math.nan
        return _end_state(ax, list(zip(t, jerks)))[0] - ax.pf

    xs = [lo0 + wid * k / n for k in range(n + 1)]
    fs = [f(x) for x in xs]
    slack = 1e-6 * (T + ax.a / ax.j)
    for k in range(n):
        lo, hi, flo, fhi = xs[k], xs[k + 1], fs[k], fs[k + 1]
        if not (math.isfinite(flo) and math.isfinite(fhi)) or flo * fhi > 0.0:
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            fm = f(mid)
            if not math.isfinite(fm):
                break
            if fm == 0.0:
                lo = hi = mid
                break
            if (fm < 0.0) == (flo < 0.0):
                lo, flo = mid, fm
            else:
                hi, fhi = mid, fm
            if hi - lo <= 1e-15 * wid:
                break
        s = lo if abs(flo) < abs(fhi) else hi
        t = durs(s)
        if t is None or not all(x >= -slack for x in t):
            continue
        phases = _polish_accept(ax, T, f, phases_at, s, 1e-9 * wid)
        if phases is not None:
            return phases
    return None


def _stretch(phases, T):
    """Absorb the last rounding of the duration into the cruise (the zero-jerk phase)."""
    phases = list(phases)
    k = max(range(len(phases)), key=lambda i: phases[i][0] if phases[i][1] == 0.0 else -1.0)
    d = T - math.fsum(t for t, _ in phases)
    if phases[k][1] == 0.0 and phases[k][0] + d >= 0.0:
        phases[k] = (phases[k][0] + d, 0.0)
    return phases


def _step2(ax: _Axis, T: float, known: list[Profile]):
    """Phases (duration, jerk) of a profile of duration T from the (braked) state of ax."""
    for prof in known:  # an extremal profile of step 1 (to rounding)
        if abs(prof.duration - T) <= 1e-12 * max(1.0, T):
            return list(zip(prof.durations, prof.jerks))
    if ax.pd == 0.0 and ax.v0 == ax.vf == 0.0 and ax.a0 == ax.af == 0.0:
        return [(T, 0.0)]  # at rest on the target: the exact no-op
    phases = _cruise_step2(ax, T)
    if phases is not None:
        return phases
    phases = _no_cruise_step2(ax, T)
    if phases is not None:
        return phases
    if ax.vf == 0.0 and ax.af == 0.0:  # to rest: the fastest profile, then hold still
        prof = min(known, key=lambda p: p.duration)
        phases = _accept(ax, [*zip(prof.durations, prof.jerks), (T - prof.duration, 0.0)], T)
        if phases is not None:
            return phases
    return None


def profile_for_duration(p0, v0, a0, pf, vf, af, v, a, j, T, *, step1: MinTime | None = None):
    """Step 2 of one axis: a profile from (p0, v0, a0) to (pf, vf, af) of duration exactly T
    within the limits (after the same brake as step 1). InfeasibleError if T is below the
    minimum or in a blocked interval, or (reported, not expected) no profile was found."""
    p0, v0, a0, pf, vf, af, v, a, j = _axis_input(p0, v0, a0, pf, vf, af, v, a, j)
    T = _scalar("T", T)
    m = step1 if step1 is not None else _min_time(p0, v0, a0, pf, vf, af, v, a, j)
    tol = 1e-12 * max(1.0, T)
    if T < m.duration - tol or any(lo + tol < T < hi - tol for lo, hi in m.blocked):
        raise InfeasibleError(
            f"T = {T} is not a feasible duration: the minimum is {m.duration:.6g} s"
            + "".join(f", ({lo:.6g}, {hi:.6g}) s is blocked" for lo, hi in m.blocked)
        )
    phases, (pb, vb, ab) = _brake(p0, v0, a0, v, a, j)
    tb = math.fsum(t for t, _ in phases)
    ax = _Axis(pb, vb, ab, pf, vf, af, v, a, j)
    known = [
        Profile(pb, vb, ab, p.durations[p.n_brake :], p.jerks[p.n_brake :], 0, p.kind)
        for p in (m.profile, *m.right_profiles)
    ]
    main = _step2(ax, T - tb, known)
    if main is None:
        raise InfeasibleError(f"no profile of duration T = {T} found (minimum {m.duration})")
    return Profile(
        p0,
        v0,
        a0,
        tuple(t for t, _ in phases) + tuple(t for t, _ in main),
        tuple(jk for _, jk in phases) + tuple(jk for _, jk in main),
        len(phases),
        "step2",
    )


# ----------------------------------------------------------------------------------------------
# synchronisation of D axes


@dataclass(frozen=True)
class Synchronised:
    """D axes to their targets together: the common ``duration``, each axis's step-1 result and
    its profile of that duration."""

    duration: float
    axes: tuple[MinTime, ...]
    profiles: tuple[Profile, ...]
    limiting: int

    def piecewise_poly(self) -> PiecewisePoly:
        return piecewise_poly(self.profiles, self.duration)


def sync_duration(results) -> tuple[float, int]:
    """The smallest T >= every minimum in no blocked interval, and the axis that sets it."""
    cands = sorted(
        (T, i) for i, r in enumerate(results) for T in (r.duration, *(hi for _, hi in r.blocked))
    )
    for T, i in cands:
        if not any(r.is_blocked(T) for r in results):
            return T, i
    raise InfeasibleError("no common duration for the axes")  # (cannot happen: the last right end)


def synchronise(p0, v0, a0, pf, vf, af, v, a, j) -> Synchronised:
    """Every axis (arrays (D,), or scalars broadcast) to its target in one common duration:
    ruckig's Synchronization::Time."""
    args = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(x, float)) for x in (p0, v0, a0, pf, vf, af, v, a, j))
    )
    if args[0].ndim != 1:
        raise InvalidInputError(f"states and limits must be (D,) arrays, got {args[0].shape}")
    D = len(args[0])
    inputs = [_axis_input(*(x[i] for x in args), index=i) for i in range(D)]
    results = [_min_time(*inp) for inp in inputs]
    T, k = sync_duration(results)
    profiles = []
    for i, (inp, r) in enumerate(zip(inputs, results)):
        if i == k:
            prof = r.profile if abs(r.duration - T) <= 0.0 else _right_profile(r, T)
        else:
            prof = profile_for_duration(*inp, T, step1=r)
        profiles.append(prof)
    return Synchronised(T, tuple(results), tuple(profiles), k)


def _right_profile(r: MinTime, T: float) -> Profile:
    for p in (r.profile, *r.right_profiles):
        if p.duration == T:
            return p
    return min((r.profile, *r.right_profiles), key=lambda p: abs(p.duration - T))
