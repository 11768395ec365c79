"""The laws harness: every segment law x D in {1, 3, 5} x seeded random waypoints.

(``optimal`` has its own oracle tests in test_optimal.py: its cost per case is higher.)

Each case checks exact endpoints and waypoint passes, boundary derivatives, the continuity
class at every breakpoint and the limits on a grid ten times denser than the output; every
fourth case also checks the derivatives against finite differences of the law and
time-reversal symmetry.

``WEBVIZ_SOAK=k`` multiplies the number of cases (the CI run has >= 100,000 in all).
A failure prints the seed that reproduces it.
"""

import os

import numpy as np
import pytest

from webviz.errors import InfeasibleError
from webviz.laws import LAWS, LawInput
from webviz.limits import Limits

SOAK = int(os.environ.get("WEBVIZ_SOAK", "1"))
# every law in the vias it builds in closed form (the numerical ones: test_optimal.py,
# test_optimal_jerk.py, test_scurve.py and test_contract.py); its contract (continuity, rest,
# uses, closed_form) comes from the registry
CLASSIC = tuple(m for m, law in LAWS.items() if law.closed_form)
CASES_PER_GROUP = int(os.environ.get("WEBVIZ_CASES", "4800"))  # x 7 x 3 = 100,800
DENSE_CASES = 200  # per group, output grid of 200 samples (a dense grid of 2000)
ORDER = {"vel": 1, "acc": 2, "jerk": 3}


def random_case(rng, method, D):
    law = LAWS[method]
    K = int(rng.integers(2, 6))
    scale = 10.0 ** rng.uniform(-6, 0.5) if rng.random() < 0.1 else rng.uniform(0.2, 3.0)
    W = rng.uniform(-1, 1, (K, D)) * scale
    if rng.random() < 0.3:  # some axes stand still on some segments
        hold = rng.random((K - 1, D)) < 0.4
        for k in range(1, K):
            W[k, hold[k - 1]] = W[k - 1, hold[k - 1]]
    for k in range(1, K):  # never a zero-length segment
        if np.all(W[k] == W[k - 1]):
            W[k, 0] += scale * 0.5
    limits = Limits(
        vel=tuple(rng.uniform(0.3, 6.0, D)),
        acc=tuple(rng.uniform(0.5, 30.0, D)),
        jerk=tuple(rng.uniform(5.0, 500.0, D)),
    )
    resolved = limits.resolve(D, {})
    via = law.closed_form[int(rng.integers(len(law.closed_form)))]
    options = {  # a word option: its default 70 % of the time, else another of its choices
        o.name: o.default
        if rng.random() < 0.7
        else str(rng.choice([c for c in o.choices if c != o.default]))
        for o in law.options
        if o.choices
    }
    duration = None
    if rng.random() < 0.35:
        fastest, _, _ = law.build(LawInput(W, None, resolved, via, {}, options))
        duration = float(fastest.duration * rng.uniform(1.0, 3.0))
    return LawInput(W, duration, resolved, via, {}, options)


def check_case(method, spec, samples, seed, full=True):
    law = LAWS[method]
    pp, times, _ = law.build(spec)
    W, T = spec.waypoints, pp.duration
    K = len(W)
    where = f"{method} seed={seed} D={W.shape[1]} K={K} via={spec.via} {spec.options}"
    size = np.abs(W).max()
    # duration honoured, waypoints in order
    if spec.duration is not None:
        assert T == spec.duration, where
    assert times[0] == 0.0 and times[-1] == T and np.all(np.diff(times) > 0), where
    dense = np.linspace(0.0, T, 10 * samples)  # 10x the output grid
    values = pp.evaluate(np.concatenate([times, dense]))
    at_way = [v[:K] for v in values]
    values = [v[K:] for v in values]
    # sizes of each derivative over the whole law, to judge rounding by
    bounds, gaps = [], []
    h_piece = np.diff(pp.x)
    for nu in range(4):
        dc = pp.derivative_coefficients(nu)
        powers = h_piece[:, None] ** np.arange(dc.shape[1])
        end = np.einsum("mkd,mk->md", dc, powers)
        bounds.append(np.einsum("mkd,mk->md", np.abs(dc), powers).max() + size / T**nu)
        gaps.append(np.abs(dc[1:, 0, :] - end[:-1]))
    # waypoints reached exactly
    assert np.abs(at_way[0] - W).max() <= 1e-9 * max(1.0, size), where
    # boundary derivatives: rest at the ends (natural spline: zero acceleration instead)
    natural = spec.options.get("bc") == "natural"
    for nu in range(1, law.rest + 1):
        if not natural:
            assert np.abs(at_way[nu][[0, -1]]).max() <= 1e-9 * bounds[nu], (where, nu)
        if spec.via == "stop" and K > 2 and method != "linear":
            assert np.abs(at_way[nu][1:-1]).max() <= 1e-9 * bounds[nu], (where, nu)
    if natural:
        assert np.abs(at_way[2][[0, -1]]).max() <= 1e-9 * bounds[2], where
    # continuity class at every breakpoint
    for nu in range(law.continuity + 1):
        assert gaps[nu].max(initial=0.0) <= 1e-9 * bounds[nu], (where, nu)
    # a law that says it moves every axis monotonically between waypoints does
    if spec.via in law.monotone:
        seg = np.clip(np.searchsorted(times, dense, side="right") - 1, 0, K - 2)
        lo = np.minimum(W[seg], W[seg + 1]) - 1e-12 * max(1.0, size)
        hi = np.maximum(W[seg], W[seg + 1]) + 1e-12 * max(1.0, size)
        assert ((values[0] >= lo) & (values[0] <= hi)).all(), where
    # the limits hold at every point of the dense grid
    if spec.duration is None or law.respects_limits:
        for nu in (ORDER[q] for q in law.uses):
            ratio = np.abs(values[nu]) / spec.limits[nu]
            assert ratio.max() <= 1 + 1e-9, (where, nu, ratio.max())
    if not full:
        return
    # derivatives agree with finite differences of the law, away from breakpoints
    h = 1e-6 * T
    t = dense[1:-1]
    t = t[np.min(np.abs(t[:, None] - pp.x[None, :]), axis=1) > 10 * h][:20]
    if len(t):
        plus, minus = pp.evaluate(t + h), pp.evaluate(t - h)
        exact = pp.evaluate(t)
        for nu in range(1, min(pp.degree, 3) + 1):
            fd = (plus[nu - 1] - minus[nu - 1]) / (2 * h)
            tol = 1e-5 * bounds[nu] + 1e-13 * bounds[nu - 1] / h  # truncation + rounding
            assert np.abs(fd - exact[nu]).max() <= tol, (where, nu)
    # time reversal: the reversed waypoints give the same motion backwards
    rev = LawInput(W[::-1].copy(), spec.duration, spec.limits, spec.via, {}, spec.options)
    pr, _, _ = law.build(rev)
    assert abs(pr.duration - T) <= 1e-9 * T, where
    back = pr.evaluate(T - dense)
    off = np.min(np.abs(dense[:, None] - pp.x[None, :]), axis=1) > 1e-9 * T
    for nu in range(4):
        sel = slice(None) if nu <= law.continuity else off  # one-sided at a jump
        diff = np.abs(back[nu][sel] * (-1) ** nu - values[nu][sel])
        assert diff.max(initial=0.0) <= 1e-7 * bounds[nu], (where, nu)


@pytest.mark.parametrize("D", [1, 3, 5])
@pytest.mark.parametrize("method", CLASSIC)
def test_laws_harness(method, D):
    base = 1000 * CLASSIC.index(method) + D
    for i in range(CASES_PER_GROUP * SOAK):
        seed = base * 1_000_003 + i
        rng = np.random.default_rng(seed)
        spec = random_case(rng, method, D)
        check_case(method, spec, 200 if i < DENSE_CASES else 10, seed, full=i % 4 == 0)


def test_trapezoid_refuses_a_duration_below_its_minimum():
    W = np.array([[0.0, 0.0], [1.0, -2.0]])
    lim = Limits(vel=1.0, acc=1.0).resolve(2, {"jerk": 1.0})
    pp, _, _ = LAWS["trapezoid"].build(LawInput(W, None, lim, "stop"))
    assert pp.duration == pytest.approx(3.0)  # D/v + v/a for the 2 rad axis
    with pytest.raises(InfeasibleError, match="minimum is 3 s"):
        LAWS["trapezoid"].build(LawInput(W, 2.9, lim, "stop"))
