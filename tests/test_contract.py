"""Every law keeps the contract it declares in the registry, and everything reads it from there.

A law states its waypoint modes, boundary values, continuity, derivatives at rest, the limits it
never exceeds and its options (webviz.laws.Law). These tests take each law's word and check it
on seeded random paths, so a law added to the registry is tested without editing this file, and
a declaration that is wrong, in either direction, fails: the declared continuity is the exact
class (the next derivative does jump somewhere), the declared rest order is exact likewise.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

import webviz
from webviz.laws import LAWS, LawInput
from webviz.limits import Limits

from conftest import free_arm

ORDER = {"vel": 1, "acc": 2, "jerk": 3}
CASES = 40  # per law and via; grid laws plan at a coarse grid


def cases(method, via, n=CASES, D=3):
    law = LAWS[method]
    options = {"grid": 200} if law.option("grid") else {}
    for i in range(n):
        rng = np.random.default_rng([sum(map(ord, method)), len(via), i])
        K = int(rng.integers(2, 6))
        W = np.cumsum(rng.uniform(-1, 1, (K, D)), axis=0)
        lim = Limits(
            vel=tuple(rng.uniform(0.5, 3.0, D)),
            acc=tuple(rng.uniform(1.0, 20.0, D)),
            jerk=tuple(rng.uniform(10.0, 300.0, D)),
        ).resolve(D, {})
        duration = None
        if i % 3 == 2:  # a longer duration than the fastest
            fastest = law.build(LawInput(W, None, lim, via, {}, options))[0].duration
            duration = fastest * float(rng.uniform(1.1, 2.5))
        yield LawInput(W, duration, lim, via, {}, options)


def gaps(pp, nu):
    """|jump| of derivative nu at each interior breakpoint, (M - 1, D), and its scale."""
    dc = pp.derivative_coefficients(nu)
    h = np.diff(pp.x)
    end = np.einsum("mkd,mk->md", dc, h[:, None] ** np.arange(dc.shape[1]))
    return np.abs(dc[1:, 0] - end[:-1]), pp.peaks(nu)[0].max() + 1e-300


def law_vias():
    return [(m, v) for m, law in LAWS.items() for v in law.vias]


@pytest.mark.parametrize("method, via", law_vias())
def test_declared_continuity_is_exact(method, via):
    law = LAWS[method]
    jumped = 0.0
    for spec in cases(method, via):
        pp, _, _ = law.build(spec)
        for nu in range(law.continuity + 1):
            g, scale = gaps(pp, nu)
            assert g.max(initial=0.0) <= 1e-9 * scale, (method, via, nu)
        if pp.degree > law.continuity and len(pp.x) > 2:
            g, scale = gaps(pp, law.continuity + 1)
            jumped = max(jumped, g.max() / scale)
    # the class is not understated: the next derivative jumps on some path
    assert jumped > 1e-3, (method, via, jumped)


@pytest.mark.parametrize("method, via", law_vias())
def test_rest_passage_and_guaranteed_limits(method, via):
    law = LAWS[method]
    moving, passing = 0.0, 0
    for spec in cases(method, via):
        pp, times, _ = law.build(spec)
        W = spec.waypoints
        values = pp.evaluate(times, orders=range(4))
        assert np.abs(values[0] - W).max() <= 1e-9 * np.abs(W).max()  # through every waypoint
        ends = [0, -1] if via == "pass" else slice(None)  # "stop": at rest at every waypoint
        for nu in range(1, law.rest + 1):
            scale = pp.peaks(nu)[0].max()
            assert np.abs(values[nu][ends]).max() <= 1e-9 * scale, (method, via, nu)
        if law.rest < 3:  # the rest order is not understated: the next derivative is not zero
            nxt = law.rest + 1
            moving = max(moving, np.abs(values[nxt][[0, -1]]).max() / pp.peaks(nxt)[0].max())
        if via == "pass" and len(W) > 2:  # passes: moving at interior waypoints (most paths)
            passing += np.abs(values[1][1:-1]).max() > 1e-3 * pp.peaks(1)[0].max()
        for q in law.guarantees:  # the exact peaks, any duration
            assert pp.peak_ratio(ORDER[q], spec.limits[ORDER[q]]) <= 1 + 1e-9, (method, q)
        if spec.duration is None:  # timed by the limits it uses: they hold, one is reached
            ratios = [pp.peak_ratio(ORDER[q], spec.limits[ORDER[q]]) for q in law.uses]
            assert max(ratios) == pytest.approx(1.0, rel=1e-6) and max(ratios) <= 1 + 1e-9
    assert via == "stop" or passing >= CASES // 3, (method, passing)
    if law.rest < 3:
        assert moving > 1e-3, (method, via)


@pytest.mark.parametrize("method", webviz.METHODS)
def test_plan_takes_what_the_law_declares_and_nothing_else(method):
    law = LAWS[method]
    W = [[0.0, 0.0, 0, 0, 0], [1.0, 0.5, 0, 0, 0], [0.2, 1.5, 0, 0, 0]]
    arm = free_arm()
    plan = lambda *a, **k: webviz.plan(*a, arm=arm, **k)  # noqa: E731
    for via in ("stop", "pass"):
        if via in law.vias:
            assert plan(method, W, via=via, samples=20).via == via
        else:
            with pytest.raises(webviz.InvalidInputError, match=f"via = '{via}' is not offered"):
                plan(method, W, via=via)
    assert plan(method, W, samples=20).via == law.vias[0]
    for key in ("v0", "v1", "a0", "a1", "j0", "j1"):
        if key not in law.boundary:
            with pytest.raises(webviz.InvalidInputError, match=f"{key} is not a boundary"):
                plan(method, W, **{key: 0.1})
    # the defaults of its options are used and recorded; another law's option is refused
    traj = plan(method, W, samples=20)
    for o in law.options:
        assert traj.options[o.name] == o.default
        bad = "nonsense" if o.choices else o.maximum + 1
        with pytest.raises(webviz.InvalidInputError, match=o.name):
            plan(method, W, **{o.name: bad})
    foreign = {o.name for other in LAWS.values() for o in other.options} - {
        o.name for o in law.options
    }
    for name in foreign:
        with pytest.raises(webviz.InvalidInputError, match=f"{name} is not an option of {method}"):
            plan(method, W, **{name: "chord" if name == "knots" else 100})


@pytest.mark.parametrize("method", [m for m, law in LAWS.items() if law.boundary])
def test_given_boundary_values_are_met(method):
    law = LAWS[method]
    W = [[0.0, 0.0, 0, 0, 0], [1.0, 0.5, 0, 0, 0], [0.2, 1.5, 0, 0, 0]]
    given = {k: np.array([0.3, -0.2, 0.1, 0, 0.2]) * (1 + i) for i, k in enumerate(law.boundary)}
    traj = webviz.plan(
        method, W, arm=free_arm(), duration=4.0, samples=20, on_violation="report", **given
    )
    values = traj.law.evaluate(np.array([0.0, traj.duration]), orders=(1, 2, 3))
    for key, v in given.items():
        nu, end = "vaj".index(key[0]), int(key[1])
        assert np.allclose(values[nu][-1 if end else 0], v, rtol=1e-9, atol=1e-12), key


def test_the_sidecar_and_the_cli_state_each_contract(tmp_path):
    for method, law in LAWS.items():
        traj = webviz.plan(method, [[0.0] * 5, [0.5] * 5], samples=5)
        side = webviz.files.sidecar(traj)
        assert side["law"] == law.contract()
        json.dumps(side["law"])  # plain data
    out = subprocess.run(
        [sys.executable, "-m", "webviz", "methods"], capture_output=True, text=True, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    for method, law in LAWS.items():
        assert f"{method} " in out.stdout and law.summary in out.stdout
        assert f"C{law.continuity}" in out.stdout
