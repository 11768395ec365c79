"""states: jerk-limited time-optimal state-to-state motion, proven against ruckig (the oracle)."""

import math

import numpy as np
import pytest

import webviz
from webviz.laws.states import (
    brake_phases,
    evaluate,
    min_time_1dof,
    piecewise_poly,
    profile_breaks_and_coeffs,
    profile_for_duration,
    sync_duration,
    synchronise,
)

ruckig = pytest.importorskip("ruckig")

GOLDEN = [  # rest to rest, as tests/test_scurve.py: (p, v, a, j, ruckig 0.19.4's duration)
    (1, 1, 1, 1, 3.1748021039363987),
    (1, 1, 1, 2, 2.5615528128088303),
    (1, 0.4, 1, 1, 3.764911064067352),
    (10, 2, 5, 50, 5.5),
    (0.01, 2, 5, 50, 0.18566355334451115),
]


def ruckig_duration(p0, v0, a0, pf, vf, af, v, a, j):
    """ruckig's duration, or None where it reports an error (counted, not compared)."""
    D = len(p0)
    otg, inp, traj = ruckig.Ruckig(D), ruckig.InputParameter(D), ruckig.Trajectory(D)
    inp.current_position, inp.current_velocity = list(p0), list(v0)
    inp.current_acceleration, inp.target_position = list(a0), list(pf)
    inp.target_velocity, inp.target_acceleration = list(vf), list(af)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(v), list(a), list(j)
    try:
        result = otg.calculate(inp, traj)
    except Exception:  # ruckig's Python binding raises for failures in its step 1
        return None
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        return None
    return traj.duration


def random_axis(rng, outside=0.25):
    """One axis: limits log-uniform over a couple of decades, states within them (a share
    from outside, needing a brake), some components exactly zero."""
    v, a, j = 10 ** rng.uniform(-1, 1), 10 ** rng.uniform(-1, 1.5), 10 ** rng.uniform(0, 3)
    p0, pf = rng.uniform(-3, 3, 2) * 10 ** rng.uniform(-2, 0.5)
    vf = rng.uniform(-1, 1) * v if rng.random() < 0.7 else 0.0
    af = rng.uniform(-1, 1) * a if rng.random() < 0.6 else 0.0
    if abs(vf - af * abs(af) / (2 * j)) > v:
        af = 0.0
    if rng.random() < outside:
        v0, a0 = rng.uniform(-2, 2) * v, rng.uniform(-2, 2) * a
    else:
        v0 = rng.uniform(-1, 1) * v if rng.random() < 0.7 else 0.0
        a0 = rng.uniform(-1, 1) * a if rng.random() < 0.6 else 0.0
        if abs(v0 + a0 * abs(a0) / (2 * j)) > v:
            a0 = 0.0
    if rng.random() < 0.05:
        pf = p0
    return (float(p0), v0, a0, float(pf), vf, af, v, a, j)


def edge_axis(rng):
    """States exactly at the limits, zero, tiny moves; jerk from tiny to huge."""
    v, a, j = 10 ** rng.uniform(-1, 1), 10 ** rng.uniform(-1, 1.5), 10 ** rng.uniform(-0.5, 4)

    def pick(x):
        return float(rng.choice([0.0, x, -x, x / 2, -x / 2, rng.uniform(-x, x)]))

    p0 = float(rng.choice([0.0, 1.0, rng.uniform(-2, 2)]))
    pf = float(rng.choice([p0, p0 + 1e-9, rng.uniform(-2, 2), p0 + rng.uniform(-1, 1) * 1e-3]))
    v0, a0, vf, af = pick(v), pick(a), pick(v), pick(a)
    if abs(vf - af * abs(af) / (2 * j)) > v:
        af = 0.0
    if abs(v0 + a0 * abs(a0) / (2 * j)) > v:  # (edge cases stay inside the limits)
        a0 = 0.0
    return (p0, v0, a0, pf, vf, af, v, a, j)


def assert_profile_ok(prof, c, T=None):
    """Ends on the target (to 1e-9 of the move's scale) at T; jerk within +-j; velocity and
    acceleration within the limits once the state has been brought inside them (before that,
    from an out-of-limit start: the acceleration only moves toward its limit, and nothing
    exceeds the start's unavoidable excess)."""
    p0, v0, a0, pf, vf, af, v, a, j = c
    if T is not None:
        assert abs(prof.duration - T) <= 1e-12 * max(1.0, T)
    t = np.linspace(0.0, prof.duration, 1500)
    P, V, A, J = evaluate(prof, t)
    pe, ve, ae = prof.end_state()
    scale = max(1.0, abs(p0), abs(pf), np.abs(P).max())  # the move's scale
    assert abs(pe - pf) <= 1e-9 * scale, (pe, pf)
    assert abs(ve - vf) <= 1e-9 * max(1.0, v, np.abs(V).max()), (ve, vf)
    assert abs(ae - af) <= 1e-9 * max(1.0, a, np.abs(A).max()), (ae, af)
    assert np.abs(J).max() <= j * (1 + 1e-12)
    vtol, atol = v * 1e-9 + 1e-12, a * 1e-9 + 1e-12
    inside = (np.abs(V) <= v + vtol) & (np.abs(A) <= a + atol)
    inside &= np.abs(V + A * np.abs(A) / (2 * j)) <= v * (1 + 1e-6) + vtol
    start_inside = bool(inside[0])
    k = int(np.argmax(inside)) if inside.any() else len(t)
    if start_inside:
        k = 0
    rest_v, rest_a = V[k:], A[k:]
    # once inside, the velocity may still be braking from an excess it had: never beyond it
    assert np.abs(rest_a).max(initial=0.0) <= a + atol
    v_excess = max(v, abs(v0 + a0 * abs(a0) / (2 * j)), abs(v0))
    assert np.abs(rest_v).max(initial=0.0) <= v_excess * (1 + 1e-9) + vtol
    if start_inside:
        assert np.abs(V).max() <= v + vtol and np.abs(A).max() <= a + atol
    else:
        out = np.abs(A[: k + 1]) > a + atol  # beyond its limit the acceleration only falls
        excess = np.abs(A[: k + 1])[out]
        assert np.all(np.diff(excess) <= atol)
        assert np.abs(V[: k + 1]).max() <= v_excess * (1 + 1e-9) + vtol


@pytest.mark.parametrize("p, v, a, j, expected", GOLDEN)
def test_golden_rest_to_rest(p, v, a, j, expected):
    r = min_time_1dof(0.0, 0.0, 0.0, p, 0.0, 0.0, v, a, j)
    assert r.duration == pytest.approx(expected, rel=1e-12)
    assert r.blocked == ()


def test_minimum_time_equals_ruckig_on_4000_random_state_to_state_moves():
    rng = np.random.default_rng(20261214)
    cases = [random_axis(rng) for _ in range(3200)] + [edge_axis(rng) for _ in range(800)]
    worst, mismatches, skipped, noop = 0.0, [], 0, 0
    for c in cases:
        ours = min_time_1dof(*c)
        theirs = ruckig_duration(*([x] for x in c))
        assert_profile_ok(ours.profile, c)
        for prof in ours.right_profiles:
            assert_profile_ok(prof, c)
        if theirs is None:
            skipped += 1
            continue
        if c[0:3] == c[3:6] and ours.duration == 0.0 and theirs > 0.0:
            # already on a moving target: ours is the exact no-op, then nothing until ruckig's
            noop += 1
            assert ours.blocked[0][1] == pytest.approx(theirs, rel=1e-6)
            continue
        rel = abs(ours.duration - theirs) / max(theirs, 1e-300)
        worst = max(worst, rel)
        if rel > 1e-6:
            mismatches.append((c, ours.duration, theirs))
    print(
        f"1-DOF: {len(cases)} cases, {skipped} ruckig errors, {noop} no-ops on a moving target, "
        f"{len(mismatches)} mismatches, worst relative error {worst:.3g}"
    )
    assert skipped < 0.01 * len(cases)
    assert not mismatches, mismatches[:5]
    assert worst <= 1e-6


def test_synchronised_duration_equals_ruckig_on_1000_random_multi_axis_moves():
    rng = np.random.default_rng(7)
    worst, mismatches, skipped, blocked_used, step2_failures = 0.0, [], 0, 0, []
    for _ in range(1000):
        D = int(rng.integers(2, 7))
        axes = [random_axis(rng, outside=0.2) for _ in range(D)]
        c = [np.array([ax[i] for ax in axes]) for i in range(9)]
        theirs = ruckig_duration(*c)
        if theirs is None:
            skipped += 1
            continue
        results = [min_time_1dof(*ax) for ax in axes]
        T, _ = sync_duration(results)
        blocked_used += T > max(r.duration for r in results) * (1 + 1e-12)
        rel = abs(T - theirs) / theirs
        worst = max(worst, rel)
        if rel > 1e-6:
            mismatches.append((axes, T, theirs))
        try:
            s = synchronise(*c)
        except webviz.InfeasibleError:  # step 2 found no profile for an axis (reported)
            step2_failures.append(axes)
            continue
        assert s.duration == T
        for i, prof in enumerate(s.profiles):
            assert_profile_ok(prof, axes[i], s.duration)
    print(
        f"sync: 1000 cases, {skipped} ruckig errors, {blocked_used} set by a blocked interval, "
        f"{len(mismatches)} mismatches, worst relative error {worst:.3g}, "
        f"{len(step2_failures)} step-2 failures"
    )
    assert skipped < 10
    assert not step2_failures, step2_failures[:2]
    assert blocked_used > 0  # the blocked intervals are exercised
    assert not mismatches, mismatches[:3]


def test_profile_for_any_feasible_duration_ends_exactly_within_limits():
    rng = np.random.default_rng(11)
    n, failures = 0, []
    for _ in range(250):
        c = random_axis(rng, outside=0.2)
        r = min_time_1dof(*c)
        for f in (1e-9, 1e-6, 1e-3, 0.1, 1.0, 5.0):
            T = r.duration * (1 + f * rng.random()) + 1e-3 * f
            if r.is_blocked(T):
                continue
            try:
                prof = profile_for_duration(*c, T, step1=r)
            except webviz.InfeasibleError:
                failures.append((c, T))
                continue
            assert_profile_ok(prof, c, T)
            n += 1
    print(f"step 2: {n} durations, {len(failures)} failures")
    assert n > 1200 and not failures, failures[:3]


def test_a_blocked_duration_or_one_too_short_is_an_error():
    rng = np.random.default_rng(5)
    for _ in range(2000):
        c = random_axis(rng, outside=0.0)
        r = min_time_1dof(*c)
        if r.blocked:
            lo, hi = r.blocked[0]
            with pytest.raises(webviz.InfeasibleError, match="blocked"):
                profile_for_duration(*c, 0.5 * (lo + hi), step1=r)
            assert_profile_ok(profile_for_duration(*c, hi, step1=r), c, hi)
            break
    else:
        pytest.fail("no blocked interval in 2000 random moves")
    with pytest.raises(webviz.InfeasibleError, match="the minimum is 3.1748"):
        profile_for_duration(0, 0, 0, 1, 0, 0, 1, 1, 1, 3.0)


def test_degenerate_cases_give_exact_finite_profiles():
    cases = [
        (0.3, 0, 0, 0.3, 0, 0, 1, 1, 1),  # zero move
        (0.0, 0.5, 0.2, 0.0, 0.5, 0.2, 1, 1, 1),  # already on a moving target
        (0, 1.0, 0, 5, 1.0, 0, 1, 1, 1),  # v0 at the limit, cruise through
        (0, -1.0, 0, 5, 0, 0, 1, 1, 1),  # v0 at the limit, the wrong way
        (0, 0, 1.0, 1, 0, -1.0, 2, 1, 1),  # a0, af at the limit
        (0, 0, 0, 1, 0, 0, 1, 1, 1e-6),  # tiny jerk
        (0, 0, 0, 1, 0, 0, 1, 1, 1e9),  # huge jerk
        (0, 0, 0, 1e-12, 0, 0, 1, 1, 1),  # tiny move
    ]
    for c in cases:
        r = min_time_1dof(*c)
        assert math.isfinite(r.duration) and r.duration >= 0.0
        assert_profile_ok(r.profile, c)
        theirs = ruckig_duration(*([x] for x in c))
        if theirs is not None and c[:3] != c[3:6]:
            assert r.duration == pytest.approx(theirs, rel=1e-6)
        T = r.duration * 1.5 + 0.1
        if not r.is_blocked(T):
            assert_profile_ok(profile_for_duration(*c, T, step1=r), c, T)
    assert min_time_1dof(0.3, 0, 0, 0.3, 0, 0, 1, 1, 1).duration == 0.0


def test_brake_from_outside_the_limits():
    # too fast, accelerating outward: jerk back, then hold the limit acceleration
    phases = brake_phases(2.0, 0.5, 1.0, 1.0, 1.0)
    assert phases and phases[0][1] == -1.0
    c = (0.0, 2.0, 0.5, 3.0, 0.0, 0.0, 1.0, 1.0, 1.0)
    r = min_time_1dof(*c)
    assert r.profile.n_brake == len(phases)
    assert r.duration == pytest.approx(ruckig_duration(*([x] for x in c)), rel=1e-9)
    assert_profile_ok(r.profile, c)
    assert brake_phases(0.5, 0.2, 1.0, 1.0, 1.0) == []  # inside: no brake


def test_breaks_and_coefficients_give_the_profile_and_a_piecewise_poly():
    c = (0.1, 0.3, -0.2, 1.2, 0.1, 0.05, 1.0, 2.0, 5.0)
    prof = min_time_1dof(*c).profile
    breaks, coeffs = profile_breaks_and_coeffs(prof)
    assert breaks[0] == 0.0 and breaks[-1] == pytest.approx(prof.duration, rel=1e-15)
    t = np.linspace(0, prof.duration, 777)
    i = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, len(coeffs) - 1)
    h = t - breaks[i]
    mine = sum(coeffs[i, k] * h**k for k in range(4))
    assert np.allclose(mine, evaluate(prof, t)[0], atol=1e-12)

    axes = [c, (0.0, 0.0, 0.0, -0.5, 0.0, 0.0, 1.0, 1.0, 3.0), (2.0, 0, 0, 2.0, 0, 0, 1, 1, 1)]
    s = synchronise(*(np.array(x) for x in zip(*axes)))
    pp = s.piecewise_poly()
    assert pp.dim == 3 and pp.duration == pytest.approx(s.duration, rel=1e-15)
    P, V, A, J = pp.evaluate(t * s.duration / prof.duration)
    for d, prof_d in enumerate(s.profiles):
        ref = evaluate(prof_d, t * s.duration / prof.duration)
        for X, R in zip((P, V, A), ref):
            assert np.allclose(X[:, d], R, atol=1e-9)
    end = pp(s.duration)[0]
    assert np.allclose(end, [x[3] for x in axes], atol=1e-9)
    assert np.all(P[:, 2] == 2.0)  # the still axis is an exact no-op
    assert piecewise_poly([prof]).duration == pytest.approx(prof.duration)


def test_invalid_targets_and_limits_name_the_quantity():
    with pytest.raises(webviz.InvalidInputError, match=r"vf = 2.0 must be within \+-vmax = 1"):
        min_time_1dof(0, 0, 0, 1, 2.0, 0, 1, 1, 1)
    with pytest.raises(webviz.InvalidInputError, match=r"af = 3.0 must be within"):
        min_time_1dof(0, 0, 0, 1, 0, 3.0, 1, 2, 1)
    with pytest.raises(webviz.InvalidInputError, match=r"af = -1.5 cannot be reached"):
        min_time_1dof(0, 0, 0, 1, 0.9, -1.5, 1, 2, 1)
    with pytest.raises(webviz.InvalidInputError, match=r"jmax\[1\] = 0.0 must be > 0"):
        synchronise([0, 0], [0, 0], [0, 0], [1, 1], [0, 0], [0, 0], 1, 1, [1, 0.0])
    with pytest.raises(webviz.InvalidInputError, match=r"p0 = nan must be finite"):
        min_time_1dof(float("nan"), 0, 0, 1, 0, 0, 1, 1, 1)


def test_step2_probe_any_feasible_duration_from_the_minimum_to_ten_thousand_times_it():
    """3,000+ (state, T) problems: T at the minimum x (1 + 1e-9 ... 1e4) and just above the
    right ends of blocked intervals; every one gives a valid profile of exactly T (the exact
    cruise and no-cruise families, no least-squares fallback)."""
    rng = np.random.default_rng(20260301)
    n, failures = 0, []
    for i in range(400):
        c = random_axis(rng, outside=0.2) if i % 4 else edge_axis(rng)
        r = min_time_1dof(*c)
        Ts = [r.duration * (1 + f) for f in (1e-9, 1e-6, 1e-4, 0.01, 0.3, 3, 100, 1e4)]
        Ts += [hi * (1 + 1e-9) for _, hi in r.blocked] + [hi * (1 + 1e-3) for _, hi in r.blocked]
        for T in Ts:
            if T == 0.0 or r.is_blocked(T):
                continue
            n += 1
            try:
                prof = profile_for_duration(*c, T, step1=r)
                assert_profile_ok(prof, c, T)
            except (webviz.InfeasibleError, AssertionError) as e:
                failures.append((c, T, r.duration, repr(e)[:60]))
    print(f"step-2 probe: {n} cases, {len(failures)} failures")
    assert n >= 3000
    assert not failures, failures[:3]
