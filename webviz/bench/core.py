"""The planning back end's sections: kinematics, laws (against plain numpy and the seed),
methods, quality, the verdict's cost, the oracles (ruckig, toppra). Seed-arm motions."""

from __future__ import annotations

import itertools
import time

import numpy as np

from ..arm import load_arm
from ..kinematics import fk, ik
from .timing import _stats, ik_stats, time_interleaved


def bench_kinematics(quick: bool = False) -> dict:
    arm = load_arm()
    rng = np.random.default_rng(0)
    n = 10_000
    q = rng.uniform(arm.limits[:, 0], arm.limits[:, 1], (n, arm.dof))
    T = fk(arm, q)
    rounds = 5 if quick else 30
    batched = time_interleaved(
        {
            f"fk, {n} configurations": lambda: fk(arm, q),
            f"ik (analytic), {n} poses": lambda: ik(arm, T),
        },
        rounds,
    )

    numeric = ik_stats(arm, T[: 200 if quick else 2000])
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
    pos = np.where(
        up,
        q0 + s * 0.5 * acc * t**2,
        np.where(
            down, q1 - s * 0.5 * acc * (T - t) ** 2, q0 + s * (0.5 * acc * tb**2 + vc * (t - tb))
        ),
    )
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
    from ..laws import METHODS
    from ..limits import Limits
    from ..planning import plan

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
            group[f"{method}, {n} samples"] = lambda m=method, n=n: plan(
                m, W, duration=T, samples=n, limits=lim
            )
            group[f"plain numpy {method}, {n} samples"] = lambda m=method, n=n: PLAIN[m](
                q0, q1, T, n
            )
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
    big = time_interleaved(
        {
            "quintic, 1,000,000 samples": lambda: plan(
                "quintic", W, duration=T, samples=1_000_000, limits=lim
            )
        },
        2 if quick else 5,
        warmup=1,
    )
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
        cons = [
            constraint.JointVelocityConstraint(vlim),
            constraint.JointAccelerationConstraint(alim),
        ]
        inst = algo.TOPPRA(
            cons,
            path,
            gridpoints=np.linspace(0, s[-1], grid + 1),
            parametrizer="ParametrizeConstAccel",
        )
        return inst.compute_trajectory()

    return run


def bench_oracles(quick: bool = False) -> dict:
    """scurve vs ruckig and optimal vs toppra, in the same run (both optional packages)."""
    import logging

    from ..laws import LAWS, LawInput
    from ..limits import Limits
    from ..planning import plan

    cases, notes = {}, []
    W2 = np.stack([BENCH_QA, BENCH_QB])
    v, a, j = np.full(5, 2 * np.pi), np.full(5, 10.0), np.full(5, 100.0)
    rounds = 10 if quick else 100
    group = {"scurve, 5 axes: plan + 1000 samples": lambda: plan("scurve", W2, samples=1000)}
    try:
        group["ruckig, 5 axes: calculate + 1000 at_time"] = _ruckig_case(
            BENCH_QA, BENCH_QB, v, a, j, 1000
        )
    except ImportError:
        notes.append("ruckig is not installed (pip install ruckig): no comparison")
    cases.update(time_interleaved(group, rounds))

    rng = np.random.default_rng(0)
    W5 = rng.uniform(-1.0, 1.0, (5, 5))
    lim = Limits(tuple(v / 3), tuple(a / 2), 1e9).resolve(5, {})
    logging.getLogger("toppra").setLevel(logging.ERROR)
    for grid in (100, 1000):
        spec = LawInput(W5, None, lim, "pass", {}, {"grid": grid})
        group = {
            f"optimal, 5 waypoints x 5 axes, grid {grid}": (
                lambda spec=spec: LAWS["optimal"].build(spec)
            )
        }
        try:
            group[f"toppra (ParametrizeConstAccel), grid {grid}"] = _toppra_case(
                W5, lim.vel, lim.acc, grid
            )
        except ImportError:
            if grid == 100:
                notes.append("toppra is not installed (pip install toppra): no comparison")
        cases.update(time_interleaved(group, max(3, rounds // (10 if grid == 1000 else 2))))
    return {"cases": cases, "notes": notes}


# ----------------------------------------------------------------------------- methods, quality

SEED_TASK = np.array([[0.15, 0.15, 0.35], [0.05, -0.25, 0.4]])  # the seed's task benchmark


def _random_motions(count: int, seed: int = 2026) -> list[tuple[str, np.ndarray]]:
    """Seeded random waypoint sets the arm reaches: joint sets, and tool-position sets."""
    from ..errors import WebvizError
    from ..kinematics import fk
    from ..planning import plan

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
            plan("linear", W, kind="position", space="task", samples=50, on_violation="report")
        except WebvizError:
            continue
        out.append(("position", W))
    return out


def bench_methods(quick: bool = False) -> dict:
    """Every method, joint (5 axes) and task (3 axes) space, 50 and 1000 samples, on the seed's
    benchmark motion and on seeded random waypoint sets; as fast as the limits allow."""
    from ..errors import WebvizError
    from ..laws import LAWS, METHODS
    from ..planning import plan

    motions = [
        ("seed", "joint", np.stack([BENCH_QA, BENCH_QB]), "joint"),
        ("seed", "task", SEED_TASK, "position"),
    ]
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
                        plan(
                            method,
                            W,
                            kind=kind,
                            space=space,
                            samples=n,
                            via=via,
                            on_violation="report",
                        )
                    except WebvizError:
                        failures += 1
                        continue
                    samples.setdefault((method, space, n, name == "seed"), []).append(
                        time.perf_counter() - t0
                    )
    cases = {}
    for (method, space, n, seed), s in sorted(samples.items()):
        label = f"{method:<9} {space:<5} {n:>4} samples, {'seed' if seed else 'random'}"
        cases[label] = _stats(s[len(s) // (rounds + 1) :] if len(s) > rounds else s)
    notes = [f"{failures} plans refused (unreachable random task-space paths)"] if failures else []
    return {"cases": cases, "notes": notes}


def bench_quality(quick: bool = False) -> dict:
    """Per method on the same waypoints and limits: duration, peak use of the limits, ISJ,
    LDLJ, SPARC, planning time."""
    from ..laws import LAWS, METHODS
    from ..metrics import metrics, quality
    from ..planning import plan

    sets = {
        "seed task motion": (SEED_TASK, "task"),
        "4 task waypoints": (
            np.array(
                [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25], [0.05, -0.2, 0.35]]
            ),
            "task",
        ),
        "seed joint motion": (np.stack([BENCH_QA, BENCH_QB]), "joint"),
    }
    rows = []
    for label, (W, space) in sets.items():
        for method in METHODS:
            # pass first (the law's way through waypoints); two waypoints: one motion either way
            vias = LAWS[method].vias[::-1] if len(W) > 2 else LAWS[method].vias[:1]
            for via in vias:
                t0 = time.perf_counter()
                traj = plan(method, W, space=space, samples=1000, via=via, on_violation="report")
                seconds = time.perf_counter() - t0
                m, q = metrics(traj), quality(traj)
                rows.append(
                    {
                        "motion": label,
                        "method": method,
                        "via": via,
                        "label": method if len(vias) == 1 else f"{method} {via}",
                        "duration": traj.duration,
                        "vel_pct": float(m.percent["vel"].max()),
                        "acc_pct": float(m.percent["acc"].max()),
                        "jerk_pct": float(m.percent["jerk"].max()),
                        "impulsive": [q for q in ("vel", "acc", "jerk") if m.impulsive[q].any()],
                        "continuity": m.continuity,
                        "isj": q.isj,
                        "ldlj": q.ldlj,
                        "sparc": q.sparc,
                        "max_deviation_mm": 1e3 * q.max_deviation,
                        "plan_ms": 1e3 * seconds,
                    }
                )
    return {"cases": {}, "quality": rows}


# ----------------------------------------------------------------------------- jerk limits


def jerk_paths(count: int, seed: int = 2611):
    """Seeded random paths: 4-6 waypoints of 5 joints, per-joint limits (rad/s, /s^2, /s^3)."""
    from ..limits import Limits

    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        K = int(rng.integers(4, 7))
        W = rng.uniform(-1.5, 1.5, (K, 5))
        lim = Limits(
            tuple(rng.uniform(0.3, 4, 5)),
            tuple(rng.uniform(0.5, 20, 5)),
            tuple(10 ** rng.uniform(0.5, 2.5, 5)),
        )
        out.append((W, lim.resolve(5, {})))
    return out


def _spread(x) -> dict:
    x = np.asarray(x, float)
    p10, med, p90 = np.percentile(x, [10, 50, 90])
    return {"p10": p10, "median": med, "p90": p90, "min": x.min(), "max": x.max(), "n": len(x)}


def bench_jerk(quick: bool = False) -> dict:
    """What jerk limits cost and what passing through waypoints saves, on seeded random paths
    (``jerk_paths``): ``optimal_jerk`` against ``optimal`` (no jerk limit: a lower bound) and
    against the faster of ``spline`` at its limits and ``scurve`` stopping at every
    waypoint; ``scurve`` through the waypoints against ``scurve`` stopping; and the plan time
    of both against the grid (5 waypoints)."""
    from ..laws import LAWS, LawInput

    def duration(method, W, lim, via, **options):
        return LAWS[method].build(LawInput(W, None, lim, via, {}, options))[0].duration

    paths = jerk_paths(20 if quick else 200)
    to_opt, to_best, gain = [], [], []
    for i, (W, lim) in enumerate(paths):
        oj = duration("optimal_jerk", W, lim, "pass")
        stop = duration("scurve", W, lim, "stop")
        to_opt.append(oj / duration("optimal", W, lim, "pass"))
        to_best.append(oj / min(duration("spline", W, lim, "pass"), stop))
        if i < (10 if quick else 50):
            gain.append(1 - duration("scurve", W, lim, "pass") / stop)
    five = [(W[:5], lim) for W, lim in paths if len(W) >= 5][: 4 if quick else 10]

    def planner(method, via, **options):
        """Each call plans the next of the five-waypoint paths: the spread is over paths."""
        turn = itertools.cycle(five)

        def run():
            W, lim = next(turn)
            return LAWS[method].build(LawInput(W, None, lim, via, {}, options))

        return run

    group = {}
    for grid in (20, 40, 80, 160, 320):
        group[f"optimal_jerk, 5 waypoints x 5 joints, grid {grid}"] = planner(
            "optimal_jerk", "pass", grid=grid
        )
    group["optimal, 5 waypoints x 5 joints, grid 1000"] = planner("optimal", "pass")
    group["scurve pass, 5 waypoints x 5 joints"] = planner("scurve", "pass")
    group["scurve stop, 5 waypoints x 5 joints"] = planner("scurve", "stop")
    per_plan = time_interleaved(group, len(five) * (1 if quick else 3), warmup=1)
    return {
        "cases": per_plan,
        "jerk": {
            "optimal_jerk / optimal": _spread(to_opt),
            "optimal_jerk / min(spline, scurve stop)": _spread(to_best),
            "scurve: 1 - pass / stop": _spread(gain),
        },
    }


# ----------------------------------------------------------------------------- verdict


def bench_verdict(quick: bool = False) -> dict:
    """What the whole-path checks cost: per method, joint and task space, 1000 samples, the
    seed's motions, as fast as the limits allow. ``plan`` is webviz's plan with its verdict;
    ``sampled`` is the plan as it was before the verdict, timed in the same run: the same law
    and sampling, in task space the pitch and the branch chosen at the samples (the IK on
    every branch at every sample, the first that stays in range), nothing checked between
    them. ``ratio`` = plan / sampled."""
    from ..laws import METHODS
    from ..planning import plan

    motions = {"joint": np.stack([BENCH_QA, BENCH_QB]), "task": SEED_TASK}
    group, rows = {}, []
    for space, W in motions.items():
        for method in METHODS:
            group[f"{method:<9} {space:<5} plan"] = lambda m=method, W=W, space=space: plan(
                m, W, space=space, samples=1000, on_violation="report"
            )
            group[f"{method:<9} {space:<5} sampled"] = lambda m=method, W=W, space=space: (
                sampled_plan(m, W, space, 1000)
            )
            rows.append((method, space))
    timed = time_interleaved(group, 5 if quick else 40)
    comparison = []
    for method, space in rows:
        full = timed[f"{method:<9} {space:<5} plan"]["median"]
        old = timed[f"{method:<9} {space:<5} sampled"]["median"]
        comparison.append(
            {"method": method, "space": space, "plan": full, "sampled": old, "ratio": full / old}
        )
    return {"cases": timed, "verdict": comparison}


def sampled_plan(method: str, W, space: str, samples: int):
    """The plan without the verdict, as webviz planned before it (see ``bench_verdict``):
    (t, joints (N, dof)). Seed-family arm, default limits, tool positions in task space."""
    from ..arm5 import ik_jets
    from ..laws import LAWS, LawInput
    from ..limits import robot_limits
    from ..planning import _limits, default_arm
    from ..robot_arm5 import pitch_candidates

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
        angles = angles + 2 * np.pi * np.round(
            ((start - lo) % (2 * np.pi) + lo - start) / (2 * np.pi)
        )
        ok = (np.abs(c[0, :, 0]) < 1)[:, None] & np.all((angles >= lo) & (angles <= hi), axis=2)
        whole = ok.all(axis=0)
        if whole.any():
            return t, angles[:, int(np.argmax(whole))]
    raise RuntimeError("no branch for the bench motion")
