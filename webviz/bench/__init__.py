"""The benchmark behind ``python -m webviz bench``: medians and spreads, measured in one run.

Each case is timed by repeated calls after a warm-up; the cases of a section are interleaved
round by round so that machine noise hits them alike (``timing``). Results are plain dicts
(``run``), which ``format_table`` renders for people and ``--json`` prints for machines.
Sections: the planning back end on the seed's arm (``core``), task against joint space
(``space``), memory at a million samples (``memory``), real robots (``robots``), the app
(``app``, the only one that imports the UI). Progress goes to stderr (which section, k of n);
stdout is only the results.
"""

from __future__ import annotations

import platform

import numpy as np

from . import timing
from .app import bench_app
from .core import (
    bench_jerk,
    bench_kinematics,
    bench_laws,
    bench_methods,
    bench_oracles,
    bench_quality,
    bench_verdict,
)
from .memory import bench_memory
from .robots import bench_robots
from .space import bench_space
from .timing import time_interleaved

__all__ = ["SECTIONS", "chart_svg", "format_table", "machine", "run", "time_interleaved"]

SECTIONS = {
    "kinematics": bench_kinematics,
    "laws": bench_laws,
    "methods": bench_methods,
    "quality": bench_quality,
    "jerk": bench_jerk,
    "verdict": bench_verdict,
    "space": bench_space,
    "memory": bench_memory,
    "robots": bench_robots,
    "oracles": bench_oracles,
    "app": bench_app,
}


def machine() -> dict:
    import os

    import scipy

    from .. import __version__

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(
                line.split(":", 1)[1].strip() for line in fh if line.startswith("model name")
            )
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


def run(sections: list[str] | None = None, quick: bool = False, robots=None) -> dict:
    """Run the sections (default: all); ``robots``: the robots section's robots by name."""
    import sys
    import time

    names = list(SECTIONS) if not sections else sections
    out = {}
    start = time.perf_counter()
    for index, name in enumerate(names, start=1):
        timing.section(name, index, len(names))
        t0 = time.perf_counter()
        out[name] = SECTIONS[name](quick, robots) if name == "robots" else SECTIONS[name](quick)
        print(
            f"webviz bench: section {index} of {len(names)}: {name} done in "
            f"{time.perf_counter() - t0:.0f} s ({time.perf_counter() - start:.0f} s in all)",
            file=sys.stderr,
            flush=True,
        )
    timing.section("", 0, 0)
    return {"machine": machine(), "quick": quick, "sections": out}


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
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        'font-family="sans-serif" font-size="11">',
        f'<rect width="{width}" height="{height}" fill="white"/>',
        f'<text x="{left}" y="18" font-size="13">planning time, 1000 samples (ms, median)</text>',
        f'<text x="{left + half + 30}" y="18" font-size="13">duration, seed task motion (s)</text>',
    ]
    colors = {"joint": "#3182bd", "task": "#e6550d"}
    for i, m in enumerate(methods):
        y = top + i * (2 * bar + gap)
        out.append(f'<text x="{left - 6}" y="{y + bar + 4}" text-anchor="end">{m}</text>')
        for j, sp in enumerate(("joint", "task")):
            v = times[(m, sp)]
            w = 0 if v != v else (half - 40) * v / tmax
            out.append(
                f'<rect x="{left}" y="{y + j * bar}" width="{w:.1f}" height="{bar - 2}" '
                f'fill="{colors[sp]}"/>'
            )
            out.append(f'<text x="{left + w + 4:.1f}" y="{y + j * bar + bar - 4}">{v:.2f}</text>')
        d = durations.get(m, 0.0)
        w = (half - 40) * d / dmax
        x0 = left + half + 30
        out.append(
            f'<rect x="{x0}" y="{y + bar / 2}" width="{w:.1f}" height="{bar}" fill="#31a354"/>'
        )
        out.append(f'<text x="{x0 + w + 4:.1f}" y="{y + bar + bar / 2 - 3}">{d:.3f}</text>')
    y = height - 14
    out.append(
        f'<rect x="{left}" y="{y - 9}" width="10" height="10" fill="{colors["joint"]}"/>'
        f'<text x="{left + 14}" y="{y}">joint space (5 axes)</text>'
        f'<rect x="{left + 140}" y="{y - 9}" width="10" height="10" '
        f'fill="{colors["task"]}"/><text x="{left + 154}" y="{y}">task space (3 axes)'
        "</text>"
    )
    out.append("</svg>")
    return "\n".join(out)


def _ms(s: float) -> str:
    return f"{s * 1e3:9.3f}"


def format_table(result: dict) -> str:
    m = result["machine"]
    lines = [
        f"webviz {m['webviz']} bench on {m['cpu']} ({m['cores']} cores), {m['system']} "
        f"{m['machine']}" + ("  (--quick)" if result["quick"] else ""),
        f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, viser "
        f"{m['viser']}, ruckig {m['ruckig']}, toppra {m['toppra']}",
    ]
    for section, data in result["sections"].items():
        lines.append("")
        lines.append(f"[{section}]  times in ms: median  (p10 - p90)  worst, n runs")
        width = max((len(k) for k in data["cases"]), default=0)
        for name, s in data["cases"].items():
            extra = ""
            if "solve_rate" in s:
                extra = (
                    f"  solve rate {s['solve_rate'] * 100:.2f} %, "
                    f"median {s['median_iterations']:.0f} iterations"
                )
            lines.append(
                f"  {name:<{width}}  {_ms(s['median'])}  ({_ms(s['p10']).strip()} - "
                f"{_ms(s['p90']).strip()})  {_ms(s['worst']).strip()}, n={s['n']}{extra}"
            )
        for note in data.get("notes", ()):
            lines.append(f"  note: {note}")
        if "quality" in data:
            lines.append(
                "  per method, same waypoints and limits (as fast as they allow): "
                "duration s, peak % of vel/acc/jerk limits, ISJ, LDLJ, SPARC, "
                "deviation mm"
            )
            for r in data["quality"]:
                imp = ("  impulsive " + "/".join(r["impulsive"])) if r["impulsive"] else ""
                lines.append(
                    f"    {r['motion']:<18} {r['label']:<14} {r['duration']:7.3f} s  "
                    f"{r['vel_pct']:5.0f}/{r['acc_pct']:4.0f}/{r['jerk_pct']:5.0f} %  "
                    f"ISJ {r['isj']:9.3g}  LDLJ {r['ldlj']:7.2f}  SPARC {r['sparc']:6.3f}  "
                    f"{r['max_deviation_mm']:5.1f} mm{imp}"
                )
        if "jerk" in data:
            lines.append("  ratios over seeded random paths: p10, median, p90 (min - max), n")
            for name, r in data["jerk"].items():
                lines.append(
                    f"    {name:<40} {r['p10']:.4f}  {r['median']:.4f}  {r['p90']:.4f}  "
                    f"({r['min']:.4f} - {r['max']:.4f}), n={r['n']}"
                )
        if "verdict" in data:
            lines.append(
                "  the whole-path checks, same run: plan (with its verdict) ms, the "
                "sampled plan as before ms, ratio"
            )
            for r in data["verdict"]:
                lines.append(
                    f"    {r['method']:<9} {r['space']:<5}  {_ms(r['plan'])} ms  "
                    f"{_ms(r['sampled'])} ms  {r['ratio']:5.2f}x"
                )
        if "space" in data:
            lines.append(
                "  task against joint space, same run (medians, ms): joint plan, task plan, "
                "IK of the samples, task / joint, task / (joint + IK)"
            )
            for r in data["space"]:
                lines.append(
                    f"    {r['motion']:<18} {r['method']:<12} {_ms(r['joint'])} {_ms(r['task'])} "
                    f"{_ms(r['ik'])}  {r['task_over_joint']:5.2f}x  {r['ratio']:5.2f}x"
                )
        if "memory" in data:
            lines.append(
                "  at 1,000,000 samples: plan s, peak RSS growth MB, tracemalloc peak MB, "
                "output MB (all outputs), peak / output"
            )
            for r in data["memory"]:
                lines.append(
                    f"    {r['method']:<9} {r['space']:<5} {r['waypoints']:>3} waypoints  "
                    f"{r['seconds']:6.2f} s  RSS {r['rss_growth'] / 1e6:6.0f}  traced "
                    f"{r['traced_peak'] / 1e6:6.0f}  output {r['output'] / 1e6:5.0f} "
                    f"({r['all_outputs'] / 1e6:4.0f})  {r['traced_over_output']:4.2f}x traced, "
                    f"{r['rss_over_output']:4.2f}x RSS"
                )
        if "compute" in data:
            lines.append(
                "  compute (edit -> new plots), ms: p50, p90, max; collections per call "
                "(gen 0/1/2); calls with a full collection; same after gc.freeze(): p50, p90, max"
            )
            frozen = data.get("compute_frozen", {})
            for name, st in data["compute"].items():
                g = st["gc_per_call"]
                fz = frozen.get(name)
                after = f"  frozen {_ms(fz['p50'])} {_ms(fz['p90'])} {_ms(fz['max'])}" if fz else ""
                lines.append(
                    f"    {name}  {_ms(st['p50'])} {_ms(st['p90'])} {_ms(st['max'])}  gc "
                    f"{g[0]:5.2f}/{g[1]:4.2f}/{g[2]:4.2f}  full in "
                    f"{st['calls_with_full_collection']:3d}/{st['n']}{after}"
                )
        if "comparison" in data:
            lines.append(
                "  same-run medians: webviz vs a plain vectorised numpy version of "
                "the law, and vs the seed's figures"
            )
            for row in data["comparison"]:
                plain = (
                    f"{row['ratio_to_plain']:5.2f}x plain" if "ratio_to_plain" in row else " " * 11
                )
                seed = (
                    f"{row['speedup_vs_seed']:7.1f}x faster than the seed"
                    if "speedup_vs_seed" in row
                    else ""
                )
                lines.append(
                    f"    {row['method']:<10} {row['samples']:>5} samples  "
                    f"{_ms(row['webviz'])} ms  {plain}  {seed}"
                )
    return "\n".join(lines)
