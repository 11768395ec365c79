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


SECTIONS = {"kinematics": bench_kinematics}


def machine() -> dict:
    import scipy

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "system": f"{platform.system()} {platform.release()}",
    }


def run(sections: list[str] | None = None, quick: bool = False) -> dict:
    names = list(SECTIONS) if not sections else sections
    return {"machine": machine(), "quick": quick,
            "sections": {name: SECTIONS[name](quick) for name in names}}


def _ms(s: float) -> str:
    return f"{s * 1e3:9.3f}"


def format_table(result: dict) -> str:
    m = result["machine"]
    lines = [f"webviz bench on {m['system']} {m['machine']}, Python {m['python']}, "
             f"numpy {m['numpy']}, scipy {m['scipy']}" + ("  (--quick)" if result["quick"] else "")]
    for section, data in result["sections"].items():
        lines.append("")
        lines.append(f"[{section}]  times in ms: median  (p10 - p90)  worst, n runs")
        width = max(len(k) for k in data["cases"])
        for name, s in data["cases"].items():
            extra = ""
            if "solve_rate" in s:
                extra = (f"  solve rate {s['solve_rate'] * 100:.2f} %, "
                         f"median {s['median_iterations']:.0f} iterations")
            lines.append(f"  {name:<{width}}  {_ms(s['median'])}  ({_ms(s['p10']).strip()} - "
                         f"{_ms(s['p90']).strip()})  {_ms(s['worst']).strip()}, n={s['n']}{extra}")
    return "\n".join(lines)
