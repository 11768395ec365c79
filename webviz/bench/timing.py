"""Timing: repeated calls after a warm-up, the cases of a group interleaved round by round so
that machine noise hits them alike; medians and spreads."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def _stats(seconds: list[float]) -> dict:
    a = np.asarray(seconds)
    return {
        "median": float(np.median(a)),
        "p10": float(np.percentile(a, 10)),
        "p90": float(np.percentile(a, 90)),
        "worst": float(a.max()),
        "n": int(a.size),
    }


def time_interleaved(
    cases: dict[str, Callable[[], object]], rounds: int, warmup: int = 2
) -> dict[str, dict]:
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


def ik_stats(arm, poses) -> dict:
    """Timing of ``ik_numeric`` on each pose, one at a time, with its solve rate and median
    iterations."""
    from ..kinematics import ik_numeric

    seconds, converged, iterations = [], 0, []
    for T in poses:
        t0 = time.perf_counter()
        r = ik_numeric(arm, T)
        seconds.append(time.perf_counter() - t0)
        converged += r.converged
        iterations.append(r.iterations)
    out = _stats(seconds)
    out["solve_rate"] = converged / len(poses)
    out["median_iterations"] = float(np.median(iterations))
    return out


_SECTION = {"name": "", "index": 0, "count": 0}


def section(name: str, index: int, count: int) -> None:
    """Say on stderr which section runs (k of n); ``progress`` notes carry its name."""
    import sys

    _SECTION.update(name=name, index=index, count=count)
    if name:
        print(f"webviz bench: section {index} of {count}: {name}", file=sys.stderr, flush=True)


def progress(message: str) -> None:
    """A progress note on stderr, within the running section (stdout stays the results')."""
    import sys

    s = _SECTION
    where = f"[{s['index']}/{s['count']} {s['name']}] " if s["name"] else ""
    print(f"webviz bench: {where}{message}", file=sys.stderr, flush=True)
