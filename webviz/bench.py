"""The benchmark behind ``python -m webviz bench``: medians and spreads, measured in one run.

Each case is timed by repeated calls after a warm-up; the cases of a section are interleaved
round by round so that machine noise hits them alike. Results are plain dicts (``run``), which
``format_table`` renders for people and ``--json`` prints for machines.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable

import numpy as np

from .arm import load_arm
from .kinematics import fk, ik, ik_numeric


def _stats(seconds: list[float]) -> dict:
    a = np.asarray(seconds)
    return {
        "median": float(np.median(a)),
        "p10": float(np.percentile(a, 10)),
        "p90": float(np.percentile(a, 90)),
        "worst": float(a.max()),
        "n": int(a.size),
    }


def time_interleaved(cases: dict[str, Callable[[], object]], rounds: int,
                     warmup: int = 2) -> dict[str, dict]:
    """Time each callable ``rounds`` times, round-robin, after ``warmup`` untimed rounds."""
    for _ in range(warmup):
        for f in cases.values():
            f()
    samples: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(rounds):
        for name, f in cases.items():
            t0 = time.perf_counter()
            f()
            samples[name].append(time.perf_counter() - t0)
    return {name: _stats(s) for name, s in samples.items()}


def bench_kinematics(quick: bool = False) -> dict:
    arm = load_arm()
    rng = np.random.default_rng(0)
    n = 10_000
    q = rng.uniform(arm.limits[:, 0], arm.limits[:, 1], (n, arm.dof))
    T = fk(arm, q)
    rounds = 5 if quick else 30
    batched = time_interleaved({
        f"fk, {n} configurations": lambda: fk(arm, q),
        f"ik (analytic), {n} poses": lambda: ik(arm, T),
    }, rounds)

    solves = 200 if quick else 2000
    targets = T[:solves]
    seconds, converged, iterations = [], 0, []
    for target in targets:
        t0 = time.perf_counter()
        result = ik_numeric(arm, target)
        seconds.append(time.perf_counter() - t0)
        converged += result.converged
        iterations.append(result.iterations)
    numeric = _stats(seconds)
    numeric["solve_rate"] = converged / solves
    numeric["median_iterations"] = float(np.median(iterations))
    return {"cases": {**batched, "ik_numeric, one reachable pose": numeric}}


# ----------------------------------------------------------------------------- laws

#: The seed's generators, 5 joints, 1000 samples (../shared/notes/references.md), in seconds.
SEED_1000 = {"quintic": 14.6e-3, "septic": 26.6e-3, "trapezoid": 2.5e-3, "spline": 53.5e-3}
SEED_50 = {"quintic": 0.75e-3, "septic": 1.4e-3, "trapezoid": 0.15e-3}
BENCH_QA = np.radians([44.99, -0.9, 38.32, -41.09, 0.44])  # the seed's joint-space benchmark
BENCH_QB = np.radians([-78.69, -24.54, 22.83, -10.93, 0.34])


def _plain_polynomial(basis):
    """A plain vectorised numpy rest-to-rest polynomial from its basis (ascending in s)."""
    b = np.asarray(basis, dtype=float)
    derivs = [b]
    for _ in range(3):
        d = derivs[-1]
        derivs.append(d[1:] * np.arange(1, len(d)))

    def run(q0, q1, T, n):
        t = np.linspace(0.0, T, n)
        s = t / T
        dq = q1 - q0
        out = []
        for k, c in enumerate(derivs):
            poly = np.polynomial.polynomial.polyval(s, c) / T**k
            out.append(np.outer(poly, dq) + (q0 if k == 0 else 0.0))
        return out

    return run


def _plain_linear(q0, q1, T, n):
    t = np.linspace(0.0, T, n)
    dq = q1 - q0
    pos = q0 + np.outer(t / T, dq)
    vel = np.broadcast_to(dq / T, pos.shape).copy()
    return pos, vel, np.zeros_like(pos), np.zeros_like(pos)


def _plain_trapezoid(q0, q1, T, n, acc=10.0):
    t = np.linspace(0.0, T, n)[:, None]
    dq = q1 - q0
    d, s = np.abs(dq), np.sign(dq)
    vc = 0.5 * (acc * T - np.sqrt(np.maximum((acc * T) ** 2 - 4 * acc * d, 0.0)))
    tb = vc / acc
    up, down = t < tb, t > T - tb
    pos = np.where(up, q0 + s * 0.5 * acc * t**2,
                   np.where(down, q1 - s * 0.5 * acc * (T - t) ** 2,
                            q0 + s * (0.5 * acc * tb**2 + vc * (t - tb))))
    vel = np.where(up, s * acc * t, np.where(down, s * acc * (T - t), s * vc))
    accel = np.where(up, s * acc, np.where(down, -s * acc, 0.0))
    return pos, vel, accel, np.zeros_like(pos)


def _plain_spline(q0, q1, T, n):
    from scipy.interpolate import CubicSpline

    t = np.linspace(0.0, T, n)
    cs = CubicSpline([0.0, T], np.stack([q0, q1]), bc_type="clamped")
    return [cs(t, k) for k in range(4)]


PLAIN = {
    "linear": _plain_linear,
    "cubic": _plain_polynomial([0, 0, 3, -2]),
    "quintic": _plain_polynomial([0, 0, 0, 10, -15, 6]),
    "septic": _plain_polynomial([0, 0, 0, 0, 35, -84, 70, -20]),
    "trapezoid": _plain_trapezoid,
    "spline": _plain_spline,
}


def bench_laws(quick: bool = False) -> dict:
    from .laws import METHODS
    from .limits import Limits
    from .planning import plan

    q0, q1, T = BENCH_QA, BENCH_QB, 1.0
    W = np.stack([q0, q1])
    # the seed had no acceleration or jerk limits: its 1 s motion breaks webviz's defaults, and
    # describing violations exactly is not what its generators did; the verdict still runs
    lim = Limits(acc=1e3, jerk=1e5)
    rounds = 20 if quick else 200
    cases, rows = {}, []
    classic = [m for m in METHODS if m in PLAIN]  # the laws a plain version exists for
    for n in (50, 1000):
        group = {}
        for method in classic:
            group[f"{method}, {n} samples"] = (
                lambda m=method, n=n: plan(m, W, duration=T, samples=n, limits=lim))
            group[f"plain numpy {method}, {n} samples"] = (
                lambda m=method, n=n: PLAIN[m](q0, q1, T, n))
        timed = time_interleaved(group, rounds)
        cases.update(timed)
        for method in classic:
            ours = timed[f"{method}, {n} samples"]["median"]
            row = {"method": method, "samples": n, "webviz": ours}
            row["plain"] = timed[f"plain numpy {method}, {n} samples"]["median"]
            row["ratio_to_plain"] = ours / row["plain"]
            seed = (SEED_1000 if n == 1000 else SEED_50).get(method)
            if seed:
                row["seed"] = seed
                row["speedup_vs_seed"] = seed / ours
            rows.append(row)
    big = time_interleaved({"quintic, 1,000,000 samples": lambda: plan(
        "quintic", W, duration=T, samples=1_000_000, limits=lim)}, 2 if quick else 5,
        warmup=1)
    cases.update(big)
    return {"cases": cases, "comparison": rows}


# ----------------------------------------------------------------------------- scurve, optimal


def _ruckig_case(q0, q1, v, a, j, n):
    import ruckig

    dofs = len(q0)

    def run():
        otg = ruckig.Ruckig(dofs)
        inp = ruckig.InputParameter(dofs)
        inp.current_position, inp.target_position = list(q0), list(q1)
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(v), list(a), list(j)
        traj = ruckig.Trajectory(dofs)
        otg.calculate(inp, traj)
        for t in np.linspace(0.0, traj.duration, n):
            traj.at_time(t)
    return run


def _toppra_case(W, v, a, grid):
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    vlim, alim = np.stack([-v, v], axis=1), np.stack([-a, a], axis=1)

    def run():
        path = toppra.SplineInterpolator(s, W, bc_type="clamped")
        cons = [constraint.JointVelocityConstraint(vlim),
                constraint.JointAccelerationConstraint(alim)]
        inst = algo.TOPPRA(cons, path, gridpoints=np.linspace(0, s[-1], grid + 1),
                           parametrizer="ParametrizeConstAccel")
        return inst.compute_trajectory()
    return run


def bench_oracles(quick: bool = False) -> dict:
    """scurve vs ruckig and optimal vs toppra, in the same run (both optional packages)."""
    import logging

    from .laws import LAWS, LawInput
    from .limits import Limits
    from .planning import plan

    cases, notes = {}, []
    W2 = np.stack([BENCH_QA, BENCH_QB])
    v, a, j = np.full(5, 2 * np.pi), np.full(5, 10.0), np.full(5, 100.0)
    rounds = 10 if quick else 100
    group = {"scurve, 5 axes: plan + 1000 samples": lambda: plan("scurve", W2, samples=1000)}
    try:
        group["ruckig, 5 axes: calculate + 1000 at_time"] = _ruckig_case(
            BENCH_QA, BENCH_QB, v, a, j, 1000)
    except ImportError:
        notes.append("ruckig is not installed (pip install ruckig): no comparison")
    cases.update(time_interleaved(group, rounds))

    rng = np.random.default_rng(0)
    W5 = rng.uniform(-1.0, 1.0, (5, 5))
    lim = Limits(tuple(v / 3), tuple(a / 2), 1e9).resolve(5, {})
    logging.getLogger("toppra").setLevel(logging.ERROR)
    for grid in (100, 1000):
        spec = LawInput(W5, None, lim, "pass", {}, {"grid": grid})
        group = {f"optimal, 5 waypoints x 5 axes, grid {grid}": (
            lambda spec=spec: LAWS["optimal"].build(spec))}
        try:
            group[f"toppra (ParametrizeConstAccel), grid {grid}"] = _toppra_case(
                W5, lim.vel, lim.acc, grid)
        except ImportError:
            if grid == 100:
                notes.append("toppra is not installed (pip install toppra): no comparison")
        cases.update(time_interleaved(group, max(3, rounds // (10 if grid == 1000 else 2))))
    return {"cases": cases, "notes": notes}


# ----------------------------------------------------------------------------- app


def bench_app(quick: bool = False) -> dict:
    """Server-side replan latency, playback frame rate and (with chromium) page-ready time."""
    import contextlib
    import sys

    with contextlib.redirect_stdout(sys.stderr):  # viser's banners: keep --json output clean
        return _bench_app(quick)


def _bench_app(quick: bool) -> dict:
    import shutil

    try:
        import viser

        from .ui.session import Session
    except ImportError:
        return {"cases": {}, "notes": ["viser is not installed: no app benchmark"]}
    from .laws import METHODS

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    notes = []
    try:
        session = Session(server, load_arm(), notify=lambda *a: notes.append(a[1]),
                          download=lambda *a: None)
        session.wait_idle()
        session.state.waypoints = [np.array(p) for p in ((0.15, 0.15, 0.35), (0.16, -0.05, 0.25),
                                                    (0.16, 0.05, 0.25), (0.05, -0.2, 0.35))]
        session.trajectory.samples.value = 1000
        session.wait_idle()
        cases = {}
        for method in METHODS:
            with session.silently():
                session.trajectory.method.value = method
                session.trajectory.via.value = "pass" if method in ("spline", "optimal") else "stop"
            cases.update(time_interleaved(
                {f"replan + send, 4 waypoints, 1000 samples: {method}": session.replan_now},
                3 if quick else 15, warmup=1))
        frames = session.frames
        session.state.playing = True
        time.sleep(1.0 if quick else 3.0)
        session.state.playing = False
        fps = (session.frames - frames) / (1.0 if quick else 3.0)
        session.close()
    finally:
        server.stop()
    out = {"cases": cases, "notes": notes, "playback_fps": fps}
    out["notes"].append(f"playback: {fps:.1f} frames per second (target >= 30)")
    chromium = shutil.which("chromium")
    if chromium:
        try:
            out["page_ready_s"] = _page_ready(chromium, 2 if quick else 5)
            out["notes"].append(f"page ready in headless chromium: median "
                                f"{np.median(out['page_ready_s']):.2f} s over "
                                f"{len(out['page_ready_s'])} loads")
        except ImportError:
            out["notes"].append("playwright is not installed: no page-ready time")
    return out


def _page_ready(chromium: str, loads: int) -> list[float]:
    """Seconds from navigation to the GUI's first widget, in fresh browser contexts."""
    from playwright.sync_api import sync_playwright

    from .ui.app import start

    app = start(port=0)
    times = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=[
                "--no-sandbox", "--disable-gpu", "--headless=new",
                "--enable-unsafe-swiftshader", "--disable-background-networking"])
            for _ in range(loads):
                context = browser.new_context()
                page = context.new_page()
                t0 = time.perf_counter()
                page.goto(app.url)
                page.wait_for_selector("text=Method", timeout=30_000)
                times.append(time.perf_counter() - t0)
                context.close()
            browser.close()
    finally:
        app.stop()
    return times


# ----------------------------------------------------------------------------- methods, quality

SEED_TASK = np.array([[0.15, 0.15, 0.35], [0.05, -0.25, 0.4]])  # the seed's task benchmark


def _random_motions(count: int, seed: int = 2026) -> list[tuple[str, np.ndarray]]:
    """Seeded random waypoint sets the arm reaches: joint sets, and tool-position sets."""
    from .errors import WebvizError
    from .kinematics import fk
    from .planning import plan

    arm = load_arm()
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        K = int(rng.integers(2, 6))
        lo, hi = arm.limits[:, 0] * 0.6, arm.limits[:, 1] * 0.6
        q = rng.uniform(lo, hi, (K, arm.dof))
        if len(out) % 2 == 0:
            out.append(("joint", q))
            continue
        W = fk(arm, q)[:, :3, 3]
        try:  # keep tool-position sets whose straight segments the arm can follow
            plan("linear", W, kind="position", space="task", samples=50,
                 on_violation="report")
        except WebvizError:
            continue
        out.append(("position", W))
    return out


def bench_methods(quick: bool = False) -> dict:
    """Every method, joint (5 axes) and task (3 axes) space, 50 and 1000 samples, on the seed's
    benchmark motion and on seeded random waypoint sets; as fast as the limits allow."""
    from .errors import WebvizError
    from .laws import LAWS, METHODS
    from .planning import plan

    motions = [("seed", "joint", np.stack([BENCH_QA, BENCH_QB]), "joint"),
               ("seed", "task", SEED_TASK, "position")]
    for i, (kind, W) in enumerate(_random_motions(4 if quick else 12)):
        motions.append((f"random {i}", "joint" if i % 2 == 0 else "task", W, kind))
    rounds = 2 if quick else 7
    samples: dict[tuple, list[float]] = {}
    failures = 0
    for _ in range(rounds + 1):  # the first round warms up
        for name, space, W, kind in motions:
            for n in (50, 1000):
                for method in METHODS:
                    via = LAWS[method].vias[-1]  # pass where offered
                    t0 = time.perf_counter()
                    try:
                        plan(method, W, kind=kind, space=space, samples=n, via=via,
                             on_violation="report")
                    except WebvizError:
                        failures += 1
                        continue
                    samples.setdefault((method, space, n, name == "seed"), []).append(
                        time.perf_counter() - t0)
    cases = {}
    for (method, space, n, seed), s in sorted(samples.items()):
        label = f"{method:<9} {space:<5} {n:>4} samples, {'seed' if seed else 'random'}"
        cases[label] = _stats(s[len(s) // (rounds + 1):] if len(s) > rounds else s)
    notes = [f"{failures} plans refused (unreachable random task-space paths)"] if failures \
        else []
    return {"cases": cases, "notes": notes}


def bench_quality(quick: bool = False) -> dict:
    """Per method on the same waypoints and limits: duration, peak use of the limits, ISJ,
    LDLJ, SPARC, planning time."""
    from .laws import LAWS, METHODS
    from .metrics import metrics, quality
    from .planning import plan

    sets = {"seed task motion": (SEED_TASK, "task"),
            "4 task waypoints": (np.array([[0.15, 0.15, 0.35], [0.16, -0.05, 0.25],
                                           [0.16, 0.05, 0.25], [0.05, -0.2, 0.35]]), "task"),
            "seed joint motion": (np.stack([BENCH_QA, BENCH_QB]), "joint")}
    rows = []
    for label, (W, space) in sets.items():
        for method in METHODS:
            t0 = time.perf_counter()
            traj = plan(method, W, space=space, samples=1000, via=LAWS[method].vias[-1],
                        on_violation="report")
            seconds = time.perf_counter() - t0
            m, q = metrics(traj), quality(traj)
            rows.append({
                "motion": label, "method": method, "duration": traj.duration,
                "vel_pct": float(m.percent["vel"].max()), "acc_pct": float(m.percent["acc"].max()),
                "jerk_pct": float(m.percent["jerk"].max()),
                "impulsive": [q for q in ("vel", "acc", "jerk") if m.impulsive[q].any()],
                "continuity": m.continuity, "isj": q.isj, "ldlj": q.ldlj, "sparc": q.sparc,
                "max_deviation_mm": 1e3 * q.max_deviation, "plan_ms": 1e3 * seconds})
    return {"cases": {}, "quality": rows}


# ----------------------------------------------------------------------------- verdict


def bench_verdict(quick: bool = False) -> dict:
    """What the whole-path checks cost: per method, joint and task space, 1000 samples, the
    seed's motions, as fast as the limits allow. ``plan`` is webviz's plan with its verdict;
    ``sampled`` is the plan as it was before the verdict, timed in the same run: the same law
    and sampling, in task space the pitch and the branch chosen at the samples (the IK on
    every branch at every sample, the first that stays in range), nothing checked between
    them. ``ratio`` = plan / sampled."""
    from .laws import METHODS
    from .planning import plan

    motions = {"joint": np.stack([BENCH_QA, BENCH_QB]), "task": SEED_TASK}
    group, rows = {}, []
    for space, W in motions.items():
        for method in METHODS:
            group[f"{method:<9} {space:<5} plan"] = (
                lambda m=method, W=W, space=space: plan(m, W, space=space, samples=1000,
                                                        on_violation="report"))
            group[f"{method:<9} {space:<5} sampled"] = (
                lambda m=method, W=W, space=space: sampled_plan(m, W, space, 1000))
            rows.append((method, space))
    timed = time_interleaved(group, 5 if quick else 40)
    comparison = []
    for method, space in rows:
        full = timed[f"{method:<9} {space:<5} plan"]["median"]
        old = timed[f"{method:<9} {space:<5} sampled"]["median"]
        comparison.append({"method": method, "space": space, "plan": full, "sampled": old,
                           "ratio": full / old})
    return {"cases": timed, "verdict": comparison}


def sampled_plan(method: str, W, space: str, samples: int):
    """The plan without the verdict, as webviz planned before it (see ``bench_verdict``):
    (t, joints (N, dof)). Seed-family arm, default limits, tool positions in task space."""
    from .arm5 import ik_jets
    from .laws import LAWS, LawInput
    from .limits import robot_limits
    from .planning import _limits, default_arm
    from .robot_arm5 import pitch_candidates

    arm = default_arm()
    law = LAWS[method]
    W = np.asarray(W, dtype=float)
    limits = _limits(None, W.shape[1], space, arm)
    if space == "joint":
        limits = limits.minimum(robot_limits(None, arm.vel_limits, arm.dof))
    options = {o.name: o.default for o in law.options}
    pp, _, _ = law.build(LawInput(W, None, limits, law.vias[0], {}, options))
    t = np.linspace(0.0, pp.duration, samples)
    pos, vel, acc, jerk = pp.evaluate(t)
    if space == "joint":
        return t, pos
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    P = np.stack([pos, vel, acc / 2, jerk / 6])  # normalised Taylor coefficients
    for pitch in pitch_candidates(arm, W, None, 0.0):
        q, c, _ = ik_jets(arm, P, pitch, 0.0)
        angles = np.unwrap(q[0], axis=0)
        start = angles[:1]
        angles = angles + 2 * np.pi * np.round(((start - lo) % (2 * np.pi) + lo - start)
                                               / (2 * np.pi))
        ok = (np.abs(c[0, :, 0]) < 1)[:, None] & np.all((angles >= lo) & (angles <= hi),
                                                         axis=2)
        whole = ok.all(axis=0)
        if whole.any():
            return t, angles[:, int(np.argmax(whole))]
    raise RuntimeError("no branch for the bench motion")


SECTIONS = {"kinematics": bench_kinematics, "laws": bench_laws, "methods": bench_methods,
            "quality": bench_quality, "verdict": bench_verdict, "oracles": bench_oracles,
            "app": bench_app}


def machine() -> dict:
    import os

    import scipy

    from . import __version__

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh
                       if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    versions = {}
    for name in ("viser", "ruckig", "toppra"):
        try:
            from importlib.metadata import version

            versions[name] = version(name)
        except Exception:
            versions[name] = "not installed"
    return {
        "webviz": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        **versions,
        "machine": platform.machine(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "system": f"{platform.system()} {platform.release()}",
    }


def run(sections: list[str] | None = None, quick: bool = False) -> dict:
    names = list(SECTIONS) if not sections else sections
    return {"machine": machine(), "quick": quick,
            "sections": {name: SECTIONS[name](quick) for name in names}}


def chart_svg(result: dict) -> str:
    """A bar chart (SVG, no plotting library): median planning time per method, joint and
    task space, 1000 samples, the seed's motions; and each method's duration on the seed's
    task motion under the same limits."""
    cases = result["sections"]["methods"]["cases"]
    rows = result["sections"]["quality"]["quality"]
    methods = list(dict.fromkeys(r["method"] for r in rows))
    width, bar, gap, left = 760, 14, 14, 92
    top = 40
    height = top + len(methods) * (2 * bar + gap) + 40
    def find(method, space):
        for k, s in cases.items():
            parts = k.split()
            if parts[0] == method and parts[1] == space and parts[2] == "1000" and "seed" in k:
                return s["median"] * 1e3
        return float("nan")
    times = {(m, sp): find(m, sp) for m in methods for sp in ("joint", "task")}
    durations = {r["method"]: r["duration"] for r in rows if r["motion"] == "seed task motion"}
    tmax = max(v for v in times.values() if v == v)
    dmax = max(durations.values())
    half = (width - left - 40) / 2
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           'font-family="sans-serif" font-size="11">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           f'<text x="{left}" y="18" font-size="13">planning time, 1000 samples (ms, median)'
           '</text>',
           f'<text x="{left + half + 30}" y="18" font-size="13">duration, seed task motion '
           '(s)</text>']
    colors = {"joint": "#3182bd", "task": "#e6550d"}
    for i, m in enumerate(methods):
        y = top + i * (2 * bar + gap)
        out.append(f'<text x="{left - 6}" y="{y + bar + 4}" text-anchor="end">{m}</text>')
        for j, sp in enumerate(("joint", "task")):
            v = times[(m, sp)]
            w = 0 if v != v else (half - 40) * v / tmax
            out.append(f'<rect x="{left}" y="{y + j * bar}" width="{w:.1f}" height="{bar - 2}" '
                       f'fill="{colors[sp]}"/>')
            out.append(f'<text x="{left + w + 4:.1f}" y="{y + j * bar + bar - 4}">{v:.2f}</text>')
        d = durations.get(m, 0.0)
        w = (half - 40) * d / dmax
        x0 = left + half + 30
        out.append(f'<rect x="{x0}" y="{y + bar / 2}" width="{w:.1f}" height="{bar}" '
                   'fill="#31a354"/>')
        out.append(f'<text x="{x0 + w + 4:.1f}" y="{y + bar + bar / 2 - 3}">{d:.3f}</text>')
    y = height - 14
    out.append(f'<rect x="{left}" y="{y - 9}" width="10" height="10" fill="{colors["joint"]}"/>'
               f'<text x="{left + 14}" y="{y}">joint space (5 axes)</text>'
               f'<rect x="{left + 140}" y="{y - 9}" width="10" height="10" '
               f'fill="{colors["task"]}"/><text x="{left + 154}" y="{y}">task space (3 axes)'
               '</text>')
    out.append("</svg>")
    return "\n".join(out)


def _ms(s: float) -> str:
    return f"{s * 1e3:9.3f}"


def format_table(result: dict) -> str:
    m = result["machine"]
    lines = [f"webviz {m['webviz']} bench on {m['cpu']} ({m['cores']} cores), {m['system']} "
             f"{m['machine']}" + ("  (--quick)" if result["quick"] else ""),
             f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, viser "
             f"{m['viser']}, ruckig {m['ruckig']}, toppra {m['toppra']}"]
    for section, data in result["sections"].items():
        lines.append("")
        lines.append(f"[{section}]  times in ms: median  (p10 - p90)  worst, n runs")
        width = max((len(k) for k in data["cases"]), default=0)
        for name, s in data["cases"].items():
            extra = ""
            if "solve_rate" in s:
                extra = (f"  solve rate {s['solve_rate'] * 100:.2f} %, "
                         f"median {s['median_iterations']:.0f} iterations")
            lines.append(f"  {name:<{width}}  {_ms(s['median'])}  ({_ms(s['p10']).strip()} - "
                         f"{_ms(s['p90']).strip()})  {_ms(s['worst']).strip()}, n={s['n']}{extra}")
        for note in data.get("notes", ()):
            lines.append(f"  note: {note}")
        if "quality" in data:
            lines.append("  per method, same waypoints and limits (as fast as they allow): "
                         "duration s, peak % of vel/acc/jerk limits, ISJ, LDLJ, SPARC, "
                         "deviation mm")
            for r in data["quality"]:
                imp = ("  impulsive " + "/".join(r["impulsive"])) if r["impulsive"] else ""
                lines.append(
                    f"    {r['motion']:<18} {r['method']:<9} {r['duration']:7.3f} s  "
                    f"{r['vel_pct']:5.0f}/{r['acc_pct']:4.0f}/{r['jerk_pct']:5.0f} %  "
                    f"ISJ {r['isj']:9.3g}  LDLJ {r['ldlj']:7.2f}  SPARC {r['sparc']:6.3f}  "
                    f"{r['max_deviation_mm']:5.1f} mm{imp}")
        if "verdict" in data:
            lines.append("  the whole-path checks, same run: plan (with its verdict) ms, the "
                         "sampled plan as before ms, ratio")
            for r in data["verdict"]:
                lines.append(f"    {r['method']:<9} {r['space']:<5}  {_ms(r['plan'])} ms  "
                             f"{_ms(r['sampled'])} ms  {r['ratio']:5.2f}x")
        if "comparison" in data:
            lines.append("  same-run medians: webviz vs a plain vectorised numpy version of "
                         "the law, and vs the seed's figures")
            for row in data["comparison"]:
                plain = (f"{row['ratio_to_plain']:5.2f}x plain" if "ratio_to_plain" in row
                         else " " * 11)
                seed = (f"{row['speedup_vs_seed']:7.1f}x faster than the seed"
                        if "speedup_vs_seed" in row else "")
                lines.append(f"    {row['method']:<10} {row['samples']:>5} samples  "
                             f"{_ms(row['webviz'])} ms  {plain}  {seed}")
    return "\n".join(lines)
