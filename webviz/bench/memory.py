"""Memory at a million samples: peak RSS growth and the tracemalloc peak of one
``webviz.plan(..., samples=1_000_000)``, against the size of its output arrays.

Each case runs in a fresh interpreter (peak RSS is a process's high-water mark): a warm-up plan
at 1000 samples, then the plan at 1,000,000 samples (RSS growth from just before it to the
process's peak), then the same plan again under tracemalloc (its peak: every numpy buffer it
held at once). "output" is the Trajectory's t, pos, vel, acc, jerk, q and tool arrays, each
distinct buffer once (in joint space q is pos; in task space tool is pos); "all outputs" adds
the task space's q_vel, q_acc, q_jerk. Goal: peak <= 3x output.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

SAMPLES = 1_000_000


def waypoints(count: int) -> np.ndarray:
    """Tool positions the seed's arm reaches: the app's first three, or ``count`` points along
    a smooth curve in front of it (every consecutive pair a few mm apart)."""
    if count == 3:
        return np.array([(0.15, 0.15, 0.35), (0.16, -0.05, 0.25), (0.16, 0.05, 0.25)])
    th = np.linspace(0.0, 1.5, count)
    return np.stack(
        [0.16 + 0.03 * np.sin(7 * th), 0.1 * np.cos(th), 0.28 + 0.03 * np.cos(5 * th)], axis=1
    )


_CHILD = (
    "import json, sys\n"
    "from webviz.bench.memory import measure\n"
    "print(json.dumps(measure(*json.loads(sys.argv[1]))))\n"
)


def _rss() -> int:
    with open("/proc/self/statm") as fh:
        import os

        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def measure(method: str, space: str, count: int, samples: int = SAMPLES) -> dict:
    """One case, in this process (see the module docstring): sizes in bytes, time in s."""
    import resource
    import time
    import tracemalloc

    from ..laws import LAWS
    from ..planning import plan

    W = waypoints(count)
    via = LAWS[method].vias[-1]

    def run(n):
        return plan(
            method, W, kind="position", space=space, samples=n, via=via, on_violation="report"
        )

    warm = run(1000)
    assert warm.tool.shape == (1000, 3)
    del warm
    before = _rss()
    t0 = time.perf_counter()
    traj = run(samples)
    seconds = time.perf_counter() - t0
    tool = traj.tool
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - before
    named = [traj.t, traj.pos, traj.vel, traj.acc, traj.jerk, traj.q, tool]
    more = [traj.q_vel, traj.q_acc, traj.q_jerk]

    def size(arrays):
        seen, total = set(), 0
        for a in arrays:
            if id(a) not in seen:
                seen.add(id(a))
                total += a.nbytes
        return total

    output, everything = size(named), size(named + more)
    del traj, tool, named, more
    tracemalloc.start()
    traj = run(samples)
    assert traj.tool.shape == (samples, 3)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "method": method,
        "space": space,
        "waypoints": count,
        "samples": samples,
        "seconds": seconds,
        "rss_growth": rss,
        "traced_peak": peak,
        "output": output,
        "all_outputs": everything,
        "traced_over_output": peak / output,
        "rss_over_output": rss / output,
    }


def bench_memory(quick: bool = False) -> dict:
    from .timing import progress

    methods = ("quintic",) if quick else ("quintic", "spline", "optimal", "scurve")
    cases = [
        (m, space, count)
        for count in ((3,) if quick else (3, 200))
        for m in methods
        for space in ("joint", "task")
        if not (m == "scurve" and count > 3)  # scurve through 200 waypoints: a minute per plan
    ]
    import os
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[2])  # this webviz, whatever else is installed
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    rows, notes = [], []
    for i, case in enumerate(cases, start=1):
        progress(f"case {i} of {len(cases)}: {case[0]}, {case[1]} space, {case[2]} waypoints")
        done = subprocess.run(
            [sys.executable, "-c", _CHILD, json.dumps(case)],
            capture_output=True,
            text=True,
            check=False,
            env=env,
        )
        if done.returncode != 0:
            notes.append(f"{case}: failed: {done.stderr.strip().splitlines()[-1:]}")
            continue
        rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
    notes.append(
        f"{SAMPLES:,} samples, each case in a fresh process; goal: peak <= 3x output (t, pos, "
        "vel, acc, jerk, q, tool)"
    )
    return {"cases": {}, "memory": rows, "notes": notes}
