"""The robots section: per robot, forward kinematics of 10,000 configurations, numerical IK on
poses made by FK (median, tail, solve rate), and every method's plan at 1000 samples in joint
and in task space, on one motion from the robot's ready pose."""

from __future__ import annotations

import numpy as np

from ..arm import load_arm
from .timing import ik_stats, time_interleaved

DEFAULT_ROBOTS = (None, "ur5", "panda", "so100")


def _motion(arm) -> np.ndarray:
    """Two joint waypoints: for the seed's arm its own benchmark motion; for any other robot,
    from its ready pose, 0.4 rad on every revolute joint, 5 cm on every prismatic one,
    alternating in sign, kept inside the limits."""
    from ..robot_chain import home
    from .core import BENCH_QA, BENCH_QB

    if arm.family is not None:
        return np.stack([BENCH_QA, BENCH_QB])
    q0 = np.array(home(arm))
    step = np.where(arm.chain.prismatic, 0.05, 0.4) * np.where(np.arange(arm.dof) % 2, -1, 1)
    lo = np.where(np.isfinite(arm.limits[:, 0]), arm.limits[:, 0], -1e3)
    hi = np.where(np.isfinite(arm.limits[:, 1]), arm.limits[:, 1], 1e3)
    return np.array([q0, np.clip(q0 + step, lo + 1e-3, hi - 1e-3)])


def bench_robots(quick: bool = False, robots=None) -> dict:
    from .. import robots as installed
    from ..errors import WebvizError
    from ..kinematics import fk
    from ..laws import LAWS, METHODS
    from ..planning import plan

    names = (
        list(robots)
        if robots
        else [r for r in DEFAULT_ROBOTS if r is None or r in installed.names()]
    )
    cases, rows, notes = {}, [], []
    for name in names:
        arm = load_arm(name)
        label = name or "webviz arm"
        rng = np.random.default_rng(0)
        lo = np.where(np.isfinite(arm.limits[:, 0]), arm.limits[:, 0], -np.pi)
        hi = np.where(np.isfinite(arm.limits[:, 1]), arm.limits[:, 1], np.pi)
        q = rng.uniform(lo, hi, (10_000, arm.dof))
        cases.update(
            time_interleaved(
                {f"{label}: fk, 10000 configurations": lambda arm=arm, q=q: fk(arm, q)},
                5 if quick else 30,
            )
        )
        s = ik_stats(arm, fk(arm, q[: 200 if quick else 2000]))
        cases[f"{label}: ik_numeric, one pose from fk ({arm.dof} DOF)"] = s
        W = _motion(arm)
        group = {}
        for space in ("joint", "task"):
            for method in METHODS:

                def case(m=method, space=space, W=W, arm=arm):
                    return plan(
                        m,
                        W,
                        arm=arm,
                        space=space,
                        samples=1000,
                        via=LAWS[m].vias[-1],
                        on_violation="report",
                    )

                try:
                    case()
                except WebvizError as exc:
                    notes.append(f"{label} {method} {space}: refused ({exc})")
                    continue
                group[f"{label}: plan {method:<9} {space:<5} 1000 samples"] = case
        timed = time_interleaved(group, 2 if quick else 7, warmup=1)
        cases.update(timed)
        for key, st in timed.items():
            method, space = key.split("plan ")[1].split()[:2]
            rows.append(
                {
                    "robot": label,
                    "dof": arm.dof,
                    "method": method,
                    "space": space,
                    "median": st["median"],
                    "p90": st["p90"],
                }
            )
    return {"cases": cases, "robots": rows, "notes": notes}
