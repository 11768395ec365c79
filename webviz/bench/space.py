"""Task space against joint space: what following the tool path costs beyond a joint plan.

Per method, on the same tool-position waypoints of the seed's arm, interleaved round by round:
the joint-space plan (waypoint IK, the law on the joints, its verdict), the task-space plan (the
law on the tool, the joints along the whole path with their exact derivatives, certified), and
one batched IK: the analytic IK of every sample of the task-space plan's tool path at its pitch
and roll, the least a task-space planner must add to a joint-space-like plan. ``ratio`` = task /
(joint + IK), from the medians of the same run.
"""

from __future__ import annotations

import numpy as np

from .timing import time_interleaved

MOTIONS = {
    "seed task motion": ((0.15, 0.15, 0.35), (0.05, -0.25, 0.4)),
    "app's 3 waypoints": ((0.15, 0.15, 0.35), (0.16, -0.05, 0.25), (0.16, 0.05, 0.25)),
    "app's 4 waypoints": (
        (0.15, 0.15, 0.35),
        (0.16, -0.05, 0.25),
        (0.16, 0.05, 0.25),
        (0.05, -0.2, 0.35),
    ),
}


def bench_space(quick: bool = False) -> dict:
    from ..arm5 import tool_pose
    from ..kinematics import ik
    from ..laws import LAWS, METHODS
    from ..planning import default_arm, plan
    from .timing import progress

    arm = default_arm()
    samples = 1000
    rows, cases = [], {}
    names = list(MOTIONS)[1:2] if quick else list(MOTIONS)
    for number, name in enumerate(names, start=1):
        progress(f"motion {number} of {len(names)}: {name}")
        W = np.array(MOTIONS[name])
        group, keys = {}, []
        for method in METHODS:
            via = LAWS[method].vias[-1]  # pass where offered

            def run(space, m=method, via=via, W=W):
                return plan(
                    m,
                    W,
                    kind="position",
                    space=space,
                    samples=samples,
                    via=via,
                    on_violation="report",
                )

            traj = run("task")
            pitch, roll = traj.options["pitch"], traj.options["roll"]
            pos = np.array(traj.pos)
            group[f"{method:<12} joint plan"] = lambda run=run: run("joint")
            group[f"{method:<12} task plan"] = lambda run=run: run("task")
            group[f"{method:<12} IK of the samples"] = lambda p=pos, a=pitch, r=roll: ik(
                arm, tool_pose(p, a, r)
            )
            keys.append(method)
        timed = time_interleaved(group, 3 if quick else 15, warmup=1)
        for key, st in timed.items():
            cases[f"{name}: {key}"] = st
        for method in keys:
            joint = timed[f"{method:<12} joint plan"]["median"]
            task = timed[f"{method:<12} task plan"]["median"]
            once = timed[f"{method:<12} IK of the samples"]["median"]
            rows.append(
                {
                    "motion": name,
                    "method": method,
                    "joint": joint,
                    "task": task,
                    "ik": once,
                    "task_over_joint": task / joint,
                    "ratio": task / (joint + once),
                }
            )
    notes = [
        f"{samples} samples, tool-position waypoints, pass where offered; ratio = task / "
        "(joint + IK), goal <= 2"
    ]
    return {"cases": cases, "space": rows, "notes": notes}
