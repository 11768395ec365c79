"""Regression tests for the speed and memory work: results must not depend on how the work is
cut (blocks of samples, pruned lines, caches), must match what webviz computed before to 1e-12,
and a million-sample plan must stay within a memory bound (tracemalloc)."""

import gc
import math
import tracemalloc

import numpy as np
import pytest

import webviz
from webviz import robot_arm5
from webviz.errors import InfeasibleError
from webviz.laws import LawInput, optimal
from webviz.limits import Limits
from webviz.ppoly import PiecewisePoly

SEED_TASK = [[0.15, 0.15, 0.35], [0.05, -0.25, 0.4]]
APP3 = [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]
APP4 = APP3 + [[0.05, -0.2, 0.35]]
MOTIONS = {"seed": SEED_TASK, "app3": APP3, "app4": APP4}


# ----------------------------------------------------------------------------- evaluation


def _random_pp(rng, m, d1, D):
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 1.0, m))])
    return PiecewisePoly(x, rng.normal(size=(m, d1, D)))


@pytest.mark.parametrize("m", [1, 2, 12, 13, 300])
def test_evaluation_in_blocks_equals_one_block_bit_for_bit(rng, m):
    for _ in range(12):
        pp = _random_pp(rng, m, int(rng.integers(1, 9)), int(rng.integers(1, 8)))
        n = int(rng.choice([1, 2, 3, 50, 2000, 20_000]))
        t = rng.uniform(-0.1, pp.x[-1] + 0.1, n)
        if rng.random() < 0.7:
            t.sort()
        whole = pp.evaluate(t, block=n)
        for block in (None, 1, 2, 3, 7, 64, 1000):
            parts = pp.evaluate(t, block=block)
            assert all(np.array_equal(a, b) for a, b in zip(whole, parts)), (m, n, block)


def test_evaluation_paths_agree_with_the_power_sum(rng):
    """The per-piece products and the gathered sums are the same polynomials (to rounding),
    and match a plain power sum at every order."""
    for m in (1, 5, 40):
        pp = _random_pp(rng, m, 6, 3)
        t = np.sort(rng.uniform(0.0, pp.x[-1], 5000))
        piece = np.clip(np.searchsorted(pp.x, t, side="right") - 1, 0, m - 1)
        tau = t - pp.x[piece]
        for nu, got in enumerate(pp.evaluate(t)):
            dc = pp.derivative_coefficients(nu)[piece]  # (n, k, D)
            ref = np.einsum("nkd,nk->nd", dc, tau[:, None] ** np.arange(dc.shape[1]))
            assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
        shuffled = rng.permutation(len(t))  # unsorted times: the gathered path
        for a, b in zip(pp.evaluate(t[shuffled]), pp.evaluate(t)):
            assert np.allclose(a, b[shuffled], rtol=1e-12, atol=1e-12 * np.abs(b).max())


def test_evaluation_memory_is_linear_in_samples_whatever_the_pieces(rng):
    n = 200_000
    for m in (1, 1000, 50_000):
        pp = _random_pp(rng, m, 7, 5)
        t = np.linspace(0.0, pp.x[-1], n)
        pp.evaluate(t[:10])  # the cached evaluation matrix is not what is measured
        tracemalloc.start()
        out = pp.evaluate(t)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        size = out[0].base.nbytes  # the (n, 4 D) array the four views share
        assert peak < 1.3 * size + 20e6, (m, peak / size)  # + an index per sample, blocks


# ----------------------------------------------------------------------------- task space


def _plan_task(method, W, samples=777, **kw):
    return webviz.plan(method, W, space="task", samples=samples, on_violation="report", **kw)


@pytest.mark.parametrize("method", ["quintic", "linear", "optimal"])
def test_task_space_samples_in_blocks_equal_one_block_bit_for_bit(method, monkeypatch):
    whole = _plan_task(method, APP4, samples=3001)
    defaults = robot_arm5.TaskJoints.sample.__defaults__
    monkeypatch.setattr(robot_arm5.TaskJoints.sample, "__defaults__", (7,) + defaults[1:])
    parts = _plan_task(method, APP4, samples=3001)
    for name in ("q", "q_vel", "q_acc", "q_jerk", "pos", "vel"):
        assert np.array_equal(getattr(whole, name), getattr(parts, name)), name


def test_chain_task_space_samples_in_blocks(monkeypatch):
    from pathlib import Path

    from webviz import robot_chain

    arm = webviz.load_arm(Path(__file__).parent / "data" / "arm6_continuous.urdf")
    q0 = np.array(robot_chain.home(arm))
    p = webviz.fk(arm, q0)[:3, 3]
    W = [p, p + [0.02, 0.01, -0.02]]

    def run():
        return webviz.plan(
            "quintic", W, arm=arm, space="task", q_start=q0, samples=500, on_violation="report"
        )

    whole = run()
    defaults = robot_chain.TaskJoints.sample.__defaults__
    monkeypatch.setattr(robot_chain.TaskJoints.sample, "__defaults__", (64,) + defaults[1:])
    parts = run()
    for name in ("q", "q_vel", "q_acc", "q_jerk"):
        assert np.allclose(getattr(whole, name), getattr(parts, name), rtol=0, atol=1e-12)


@pytest.mark.parametrize("key", ["quintic/seed", "linear/app3", "optimal/app4", "spline/app4"])
def test_task_space_results_as_before_to_1e12(key):
    """Values webviz computed before the speed work (commit a04ec23), for four task-space
    plans: the duration, the joints and their rates at four samples, the joint speed peaks."""
    method, motion = key.split("/")
    ref = GOLDEN[(method, motion)]
    traj = _plan_task(method, MOTIONS[motion])
    assert traj.duration == pytest.approx(ref["duration"], rel=1e-12)
    idx = [0, 161, 400, 776]
    for name in ("q", "q_vel", "q_acc", "q_jerk"):
        got, want = np.asarray(getattr(traj, name))[idx], np.array(ref[name])
        tol = 1e-12 * max(1.0, np.abs(want).max())
        assert np.abs(got - want).max() <= tol, name
    peaks = traj.verdict.joint_peaks["vel"][0]
    assert np.allclose(peaks, ref["peaks"], rtol=1e-12, atol=1e-12)


def test_tool_positions_in_blocks_equal_one_fk(monkeypatch):
    from webviz import trajectory
    from webviz.kinematics import fk

    traj = webviz.plan("quintic", APP3, samples=5000, kind="position")
    monkeypatch.setattr(trajectory, "TOOL_BLOCK", 7)
    assert np.array_equal(traj.tool, fk(traj.arm, traj.q)[:, :3, 3])
    assert traj.tool.base is None or traj.tool.base.nbytes == traj.tool.nbytes  # no (N, 4, 4)


def test_pitch_choice_is_cached_per_waypoint_set_and_safe_to_mutate(arm):
    P = np.array(APP3)
    first = robot_arm5.pitch_candidates(arm, P, None, 0.0)
    first.append(123.0)  # the caller's list: the cache keeps its own
    again = robot_arm5.pitch_candidates(arm, P.copy(), None, 0.0)
    assert again == first[:-1]
    grid, S = robot_arm5.pitch_grid_ik(arm, P)
    assert not S.flags.writeable and not grid.flags.writeable
    with pytest.raises(webviz.UnreachableError):  # an unreachable set raises every time
        robot_arm5.pitch_candidates(arm, np.array([[0.3, 0.3, 0.3], [0.1, 0.1, 0.3]]), None, 0.0)
    with pytest.raises(webviz.UnreachableError):
        robot_arm5.pitch_candidates(arm, np.array([[0.3, 0.3, 0.3], [0.1, 0.1, 0.3]]), None, 0.0)
    for k in range(robot_arm5.CACHE_SIZE + 5):  # bounded
        robot_arm5.pitch_candidates(arm, P + 1e-4 * k, None, 0.0)
    assert len(robot_arm5._CACHE) <= robot_arm5.CACHE_SIZE


# ----------------------------------------------------------------------------- optimal


def _reference_passes(xm, end, h2, lo_a, lo_b, up_a):
    """The two passes as webviz wrote them before: every line of every interval, in order."""
    N = len(h2)
    xlo, xhi, why = [0.0] * (N + 1), [0.0] * (N + 1), [-1] * (N + 1)
    xhi[N] = end
    active = np.isfinite(lo_a)
    den = 1.0 + h2[:, None] * lo_b
    rows = []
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
    xm = xm.tolist()
    for i in range(N - 1, -1, -1):
        top, bottom, arg = xm[i], 0.0, -1
        nhi, nlo = xhi[i + 1], xlo[i + 1]
        for k, dn, hla, hua, _, _, _ in rows[i]:
            if dn > 0:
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
            raise InfeasibleError("infeasible")
        xlo[i], xhi[i], why[i] = bottom, top, arg
    if xlo[0] > xhi[0]:
        raise InfeasibleError("infeasible")
    x, axis = [0.0] * (N + 1), [0] * N
    xi = x[0] = xhi[0]
    for i in range(N):
        h = float(h2[i])
        ui, arg = (xhi[i + 1] - xi) / h, -2
        floor = (xlo[i + 1] - xi) / h
        for k, _, _, _, la, ua, b in rows[i]:
            up = ua + b * xi
            if up < ui:
                ui, arg = up, k
            lo = la + b * xi
            if lo > floor:
                floor = lo
        if ui < floor:
            ui = floor
        axis[i] = arg if arg >= 0 else (why[i + 1] if why[i + 1] >= 0 else -1)
        xi = min(xi + h * ui, xhi[i + 1])
        x[i + 1] = max(xi, 0.0)
        xi = x[i + 1]
    return np.array(xlo), np.array(xhi), np.array(why), np.array(x), np.array(axis)


def test_optimal_passes_equal_every_line_bit_for_bit(rng):
    """The pruned passes against all lines of all intervals, on random paths and grids
    (coarse grids give intervals whose lines need every case)."""
    general = infeasible = 0
    for _ in range(120):
        K, D = int(rng.integers(2, 8)), int(rng.integers(1, 8))
        W = rng.uniform(-1.5, 1.5, (K, D))
        vmax, amax = rng.uniform(0.3, 4, D), rng.uniform(0.5, 20, D)
        knots, spline = optimal._path(W, str(rng.choice(["chord", "uniform"])))
        s = optimal._grid(knots, int(rng.choice([10, 11, 37, 100, 1000])))
        d1, d2 = spline(s, 1), spline(s, 2)
        ds = np.diff(s)
        _, xm, lo_a, lo_b, up_a = optimal._lines(d1, d2, ds, vmax, amax)
        with np.errstate(divide="ignore"):
            end = float(np.min(np.where(np.abs(d2[-1]) > 0, amax / np.abs(d2[-1]), np.inf)))
        h2 = 2.0 * ds
        general += int((np.isfinite(lo_a) & (1.0 + h2[:, None] * lo_b <= 0)).any())
        try:
            ref = _reference_passes(xm, end, h2, lo_a, lo_b, up_a)
        except InfeasibleError:
            infeasible += 1
            with pytest.raises(InfeasibleError):
                xlo, xhi, why = optimal._backward(s, knots, xm, end, h2, lo_a, lo_b, up_a)
                optimal._forward(xlo, xhi, why, h2, lo_a, lo_b, up_a)
            with pytest.raises(InfeasibleError):  # the build's way: lines pruned once for both
                optimal._passes(s, knots, xm, end, h2, lo_a, lo_b, up_a)
            continue
        xlo, xhi, why = optimal._backward(s, knots, xm, end, h2, lo_a, lo_b, up_a)
        x, axis = optimal._forward(xlo, xhi, why, h2, lo_a, lo_b, up_a)
        for a, b in zip(ref, (xlo, xhi, why, x, axis)):
            assert np.array_equal(a, b)
        (xlo, xhi, why), (x, axis) = optimal._passes(s, knots, xm, end, h2, lo_a, lo_b, up_a)
        for a, b in zip(ref, (xlo, xhi, why, x, axis)):
            assert np.array_equal(a, b)
    assert general > 0  # the cases a finer grid never reaches were exercised


def test_optimal_pair_bound_as_every_ordered_pair(rng):
    for _ in range(30):
        D = int(rng.integers(1, 7))
        W = rng.uniform(-1.5, 1.5, (int(rng.integers(2, 6)), D))
        knots, spline = optimal._path(W, "chord")
        s = optimal._grid(knots, 200)
        d1, d2, ds = spline(s, 1), spline(s, 2), np.diff(s)
        v, a = rng.uniform(0.3, 4, D), rng.uniform(0.5, 20, D)
        xv, xmax, lo_a, b, up_a = optimal._lines(d1, d2, ds, v, a)
        with np.errstate(divide="ignore", invalid="ignore"):
            num = up_a[:, None, :] - lo_a[:, :, None]
            den = b[:, :, None] - b[:, None, :]
            ok = (den > 0) & np.isfinite(num)
            pair = np.where(ok, num / np.where(ok, den, 1.0), np.inf).min(axis=(1, 2))
            e = np.concatenate([d2[:-1], d2[1:]], axis=1)
            lim = np.concatenate([a, a])
            quiet = ~np.isfinite(lo_a) & (np.abs(e) > 0)
            xq = np.where(quiet, lim / np.abs(e), np.inf).min(axis=1)
        assert np.array_equal(xmax, np.minimum(np.minimum(xv[:-1], xq), pair))
        assert np.array_equal(up_a[np.isfinite(up_a)], -lo_a[np.isfinite(lo_a)])


def test_optimal_makes_almost_no_garbage_collections():
    """A plan's grid of 1000 lines used to be thousands of tuples: ~17 young collections per
    build and, every few builds, a full one (tens of ms in the app's heap)."""
    rng = np.random.default_rng(0)
    W = rng.uniform(-1.0, 1.0, (5, 5))
    lim = Limits(tuple(np.full(5, 2 * np.pi) / 3), tuple(np.full(5, 5.0)), 1e9).resolve(5, {})
    spec = LawInput(W, None, lim, "pass", {}, {"grid": 1000})
    optimal.build(spec)
    counts = [0, 0, 0]

    def count(phase, info):
        if phase == "start":
            counts[info["generation"]] += 1

    gc.collect()
    gc.callbacks.append(count)
    try:
        for _ in range(10):
            optimal.build(spec)
    finally:
        gc.callbacks.remove(count)
    assert sum(counts) <= 10, counts  # at most about one young collection per build


def test_peak_ratio_is_the_exact_peak_ratio_above_one(rng):
    for _ in range(40):
        pp = _random_pp(rng, int(rng.integers(1, 60)), int(rng.integers(2, 8)), 3)
        for nu in (0, 1, 2):
            peak, _ = pp.peaks(nu)
            for f in (0.5, 0.99, 1.0, 1.01, 2.0):
                limit = (peak + 1e-3) * f * rng.uniform(0.9, 1.1, 3)
                ratio = pp.peak_ratio(nu, limit)
                exact = float(np.max(peak / limit))
                if exact > 1.0:
                    assert ratio == pytest.approx(exact, rel=1e-12)
                else:
                    assert ratio <= 1.0 + 1e-12


# ----------------------------------------------------------------------------- memory


def _output_bytes(traj):
    seen, total = set(), 0
    for a in (traj.t, traj.pos, traj.vel, traj.acc, traj.jerk, traj.q, traj.tool):
        if id(a) not in seen:
            seen.add(id(a))
            total += a.nbytes
    return total


@pytest.mark.parametrize(
    "method, space, count",
    [
        ("quintic", "joint", 3),
        ("quintic", "task", 3),
        ("optimal", "joint", 3),
        ("quintic", "joint", 200),
    ],
)
def test_a_million_samples_within_three_times_the_output(method, space, count):
    """The plan's peak memory (tracemalloc: every numpy buffer) against its output arrays; it
    was 5-7x (the evaluation held an (N, degree, 4 D) gather, the task-space sampling every
    sample's jets at once)."""
    from webviz.bench.memory import waypoints

    W = waypoints(count)
    webviz.plan(method, W, kind="position", space=space, samples=1000)  # caches, warm
    tracemalloc.start()
    try:
        traj = webviz.plan(
            method, W, kind="position", space=space, samples=1_000_000, on_violation="report"
        )
        assert traj.tool.shape == (1_000_000, 3)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    everything = _output_bytes(traj) + (
        traj.q_vel.nbytes + traj.q_acc.nbytes + traj.q_jerk.nbytes if space == "task" else 0
    )
    assert peak <= 3.0 * _output_bytes(traj), peak / _output_bytes(traj)
    assert peak <= 1.5 * everything + 50e6


# ----------------------------------------------------------------------------- bench


def test_bench_progress_goes_to_stderr_and_results_to_the_caller(monkeypatch, capsys):
    from webviz import bench

    monkeypatch.setitem(bench.SECTIONS, "dummy", lambda quick: {"cases": {}, "notes": ["x"]})
    result = bench.run(["dummy"], quick=True)
    out, err = capsys.readouterr()
    assert out == ""
    assert "section 1 of 1: dummy" in err and "done in" in err
    assert result["sections"]["dummy"]["notes"] == ["x"]
    assert "[dummy]" in bench.format_table(result)


def test_bench_memory_case_in_process():
    from webviz.bench.memory import measure

    row = measure("quintic", "task", 3, samples=20_000)
    assert row["output"] > 0 and row["traced_peak"] > 0
    assert math.isfinite(row["traced_over_output"]) and math.isfinite(row["seconds"])


GOLDEN = {
    ("quintic", "seed"): {
        "duration": 1.499999999999998,
        "q": [
            [
                0.7853981633974483,
                -0.055839595943288356,
                1.6946889543689856,
                0.9651303869148212,
                0.0,
            ],
            [0.7141013553096361, 0.17534147954612167, 1.8773355371151206, 0.9165958941715461, 0.0],
            [-0.5652481152175164, 0.9309375722475817, 1.9573384098523392, 0.2410026742073047, 0.0],
            [
                -1.3734007669450146,
                -0.7626076926003171,
                0.12076253394822618,
                0.09797206315109053,
                0.0,
            ],
        ],
        "q_vel": [
            [0.0, -0.0, -0.0, 0.0, 0.0],
            [-0.6736881049178879, 1.9546575756213374, 1.3091764219907696, -0.6454811536305678, 0.0],
            [
                -4.2460535300492195,
                -1.8631387521851772,
                -0.8100375202962189,
                1.0531012318889583,
                0.0,
            ],
            [
                -6.83214169000102e-16,
                -8.006766396491728e-14,
                -1.6069449121490502e-13,
                -8.062682724998774e-14,
                0.0,
            ],
        ],
        "q_acc": [
            [0.0, -0.0, -0.0, 0.0, 0.0],
            [-4.490055454793416, 9.15705371886055, 2.2165845643562387, -6.94046915450431, 0.0],
            [12.661054054211036, -18.76888135432155, -3.497100711275285, 15.271780643046265, 0.0],
            [
                3.41607084500049e-15,
                -3.491583622757795e-14,
                -7.348627603594108e-14,
                -3.8570439808363134e-14,
                0.0,
            ],
        ],
        "q_jerk": [
            [-17.777777777777814, 64.56609514424302, 58.87285748584037, -5.693237658402651, 0.0],
            [-21.830789656300592, -3.705589439921945, -55.85618933812865, -52.15059989820671, 0.0],
            [126.81289983927346, 90.77577117077013, -103.14819014464581, -193.92396131541594, 0.0],
            [
                -12.307692307692392,
                -476.57904115729104,
                -932.5918887120054,
                -456.01284755471426,
                0.0,
            ],
        ],
        "peaks": [4.690113380318428, 3.3890550846515177, 3.640387664138292, 2.670342893455153, 0.0],
    },
    ("linear", "app3"): {
        "duration": 1.4010250093133565,
        "q": [
            [0.7853981633974483, -0.0514540543624544, 0.4739589010753114, -0.958116908757418, 0.0],
            [0.520450337290093, 0.5495774815436885, 1.3594348677020558, -0.6736724780368164, 0.0],
            [
                -0.029403288204005364,
                0.9896271202880662,
                2.013765481676624,
                -0.4593915028066258,
                0.0,
            ],
            [0.3028848683749716, 0.9919668902056096, 2.2757034821864925, -0.19979327221430077, 0.0],
        ],
        "q_vel": [
            [-0.7494512896058908, 3.6465754491755256, 6.283173938419312, 2.6365984892437866, 0.0],
            [-1.0828573089264524, 1.4898894822194821, 1.9262649475422975, 0.4363754653228153, 0.0],
            [-1.354381481590671, 0.45990255138166936, 1.3102377435913624, 0.850335192209693, 0.0],
            [1.219239515373081, -0.8123519980471257, -0.07346168367381692, 0.7388903143733088, 0.0],
        ],
        "q_acc": [
            [-1.0163683308901639, -41.86157273094103, -85.91663119550783, -44.0550584645668, 0.0],
            [-1.1927129823268336, -2.2113700679978208, -3.45444934188382, -1.243079273885999, 0.0],
            [
                0.29176688269363876,
                -3.4322055112956127,
                -0.5143664506113607,
                2.9178390606842526,
                0.0,
            ],
            [
                -0.9290906224044913,
                -3.2958762446879817,
                -0.8514775539294573,
                2.4443986907585247,
                0.0,
            ],
        ],
        "q_jerk": [
            [-1.2256223387086247, 1671.2163705276823, 3414.212856074673, 1742.996485546991, 0.0],
            [0.5689033013891536, 4.467256829668087, 17.356803109575736, 12.88954627990765, 0.0],
            [4.874536588848172, -9.16166052868105, -0.46439689312220134, 8.697263635558848, 0.0],
            [-2.562923800448258, 3.093393218898176, -6.1784203583517545, -9.27181357724993, 0.0],
        ],
        "peaks": [1.3629476848287916, 3.646571395995047, 6.283165662821421, 2.636594266826373, 0.0],
    },
    ("optimal", "app4"): {
        "duration": 1.8930479481839737,
        "q": [
            [0.7853981633974483, -0.0514540543624544, 0.4739589010753114, -0.958116908757418, 0.0],
            [0.10483766629526732, 0.8551954406561051, 1.678717232774887, -0.6600080720764019, 0.0],
            [0.21423470506046188, 1.0254462944657028, 2.3177937331748297, -0.1911824254860568, 0.0],
            [
                -1.3258176636680323,
                0.01110986838065009,
                0.5391384541377885,
                -0.9555012784380453,
                0.0,
            ],
        ],
        "q_vel": [
            [0.0, -0.0, -0.0, 0.0, 0.0],
            [-3.234171283946134, 1.7743816555308962, 3.0413865965082003, 1.267004940977304, 0.0],
            [
                1.8070651748717041,
                -0.6927374227670389,
                -0.6009727158662785,
                0.09176470690076033,
                0.0,
            ],
            [
                -8.93873803850058e-18,
                1.6610661249726513e-15,
                1.8325367326869764e-15,
                1.7147060771432512e-16,
                0.0,
            ],
        ],
        "q_acc": [
            [-6.78047452022779, 28.474487654886303, 45.816173539016695, 17.341685884130392, 0.0],
            [-1.5405724518254138, -11.226143705151449, 1.7275496698618087, 12.953693375013257, 0.0],
            [-12.093336285832784, 2.176457775956574, -3.3299680140751424, -5.506425790031717, 0.0],
            [5.160743392389281, 26.16807233127752, 35.85546052480315, 9.687388193525628, 0.0],
        ],
        "q_jerk": [
            [-0.3147262636944365, 6.201095486979003, 14.040817011532278, 7.8397215245532745, 0.0],
            [176.07789642237847, -94.94919930091477, -23.21759885762922, 71.73160044328556, 0.0],
            [-23.472725665279665, 160.78361732243854, 45.53017020227151, -115.25344712016705, 0.0],
            [-1.1053141396968256, -3.767599189852583, -9.008887499517265, -5.241288309664681, 0.0],
        ],
        "peaks": [4.829799577547104, 3.469330789560688, 3.8207914227716038, 3.130943511030725, 0.0],
    },
    ("spline", "app4"): {
        "duration": 2.4260088004141225,
        "q": [
            [0.7853981633974483, -0.0514540543624544, 0.4739589010753114, -0.958116908757418, 0.0],
            [0.10776946848986334, 0.8535819872149418, 1.6759602883671518, -0.6611515630429737, 0.0],
            [0.27208098207070897, 1.0027713372408424, 2.293971533590991, -0.19232966784503525, 0.0],
            [
                -1.3258176636680326,
                0.011109868380644317,
                0.5391384541377807,
                -0.9555012784380473,
                0.0,
            ],
        ],
        "q_vel": [
            [0.0, -0.0, -0.0, 0.0, 0.0],
            [-2.2623324358575316, 1.2488563529057968, 2.1273418146508956, 0.8784854617450988, 0.0],
            [
                1.234607081980777,
                -0.4722756713802623,
                -0.6304610158291095,
                -0.15818534444884724,
                0.0,
            ],
            [
                2.612289469706248e-16,
                1.1919452639762471e-15,
                4.787139184340549e-18,
                -1.1871581247919067e-15,
                0.0,
            ],
        ],
        "q_acc": [
            [-5.996982793594524, 25.184227447998165, 40.52206133393056, 15.337833885932394, 0.0],
            [1.7047300406077437, -6.856391579170355, -1.5296184953979683, 5.326773083772387, 0.0],
            [-8.099247962072141, 4.926205204683466, -2.528723634047847, -7.454928838731313, 0.0],
            [3.6622545829928823, 18.56983297496275, 25.444362303681512, 6.874529328718761, 0.0],
        ],
        "q_jerk": [
            [14.273347705518608, -55.88208193175149, -86.5360811188501, -30.653999187098616, 0.0],
            [54.218898989666286, -9.645859555568114, -2.461508296061061, 7.1843512595070536, 0.0],
            [-37.8086664980065, 98.83098738781104, 16.807615912554358, -82.02337147525667, 0.0],
            [6.35108963732301, 33.302003245525086, 43.3309176208796, 10.02891437535452, 0.0],
        ],
        "peaks": [
            3.4931603982849153,
            2.2794374838367424,
            2.9573148804716247,
            2.2684276035206974,
            0.0,
        ],
    },
}
