"""The display units (degrees / mm / m at the UI edge; SI inside) and the limits table shared
by the app (``webviz.ui``) and the replay (``webviz.replay``). Pure numpy, no viser.

Everything inside webviz is SI: rad for a revolute joint, m for a prismatic one and for the
tool. What a person reads is shown in display units: a revolute joint in degrees, a prismatic
one in mm, the tool in m; each rate adds its /s, /s², /s³. ``joint_scales`` and
``axis_scales`` are the factors SI -> display, ``units`` the labels, ``limits_table`` the HTML
table of each axis's peak and its share of the limit (the caller gives its own table tags);
``QUANTITIES``, ``TITLES`` and ``PALETTE`` name and colour the plots.
"""

from __future__ import annotations

import html
import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .arm import Arm
    from .metrics import Metrics
    from .trajectory import Trajectory

DEG = math.degrees(1.0)  # display units (degrees) per radian
MM = 1000.0  # display units (mm) per metre, for a prismatic joint
SUFFIX = {"pos": "", "vel": "/s", "acc": "/s²", "jerk": "/s³"}
RATES = ("vel", "acc", "jerk")  # the limits table's columns
RED = 'style="color:#d62728;font-weight:bold"'  # the mark of a cell over its limit
QUANTITIES = ("pos", "vel", "acc", "jerk")  # the four plots, in order
TITLES = {"pos": "position", "vel": "velocity", "acc": "acceleration", "jerk": "jerk"}
PALETTE = ("#e6550d", "#3182bd", "#31a354", "#756bb1", "#d6616b", "#636363", "#bcbd22", "#17becf")


def joint_units(arm: Arm) -> tuple[str, ...]:
    """Per joint, its display unit of position: "mm" if prismatic, else "deg"."""
    return tuple("mm" if p else "deg" for p in arm.chain.prismatic)


def units(space: str, quantity: str, arm: Arm | None = None) -> str:
    """Display unit of ``quantity`` (pos / vel / acc / jerk) in ``space``: m for the tool; in
    joint space deg for revolute joints, mm for prismatic ones ("deg/s | mm/s" for an arm with
    both; "deg" without an arm)."""
    if space != "joint":
        return "m" + SUFFIX[quantity]
    kinds = sorted(set(joint_units(arm))) if arm is not None else ["deg"]
    return " | ".join(k + SUFFIX[quantity] for k in kinds)


def joint_scales(arm: Arm) -> np.ndarray:
    """Per joint, SI -> display: degrees per radian (revolute), mm per metre (prismatic)."""
    return np.where(arm.chain.prismatic, MM, DEG)


def axis_scales(traj: Trajectory) -> np.ndarray:
    """Per planned axis, SI -> display: the joints' scales in joint space, 1 (m) in task space."""
    return joint_scales(traj.arm) if traj.space == "joint" else np.ones(traj.dim)


def _num(value: float) -> str:
    return "0" if abs(value) < 1e-9 else f"{value:.3g}"


def _cell(pct: float, peak: float) -> str:
    """One table cell: the % of the limit and the peak; over 100 % in red; no limit: "–"."""
    if not math.isfinite(pct):
        return f"<td>– ({_num(peak)})</td>"
    style = f" {RED}" if pct > 100 + 1e-7 else ""
    return f"<td{style}>{pct:.0f} % ({_num(peak)})</td>"


def _rows(corner: str, heads, names, cells) -> str:
    head = "".join(f"<th>{h}</th>" for h in heads)
    rows = [f"<tr><th>{corner}</th>{head}</tr>"]
    for name, row in zip(names, cells):
        rows.append(f"<tr><td>{html.escape(name)}</td>{''.join(row)}</tr>")
    return "".join(rows)


def limits_table(traj: Trajectory, m: Metrics, *, table: str = "<table>", note: str = "<p>") -> str:
    """HTML: per planned axis the peak velocity, acceleration and jerk (display units) and
    its % of the limit; over 100 % and impulses in red (``RED``), an axis
    without a limit "– (peak)". In task space a second table, after the ``note`` paragraph,
    gives the robot's joints against their own limits. ``table``: the opening <table> tag;
    ``note``: the opening <p> tag. Names are escaped."""
    k = axis_scales(traj)
    cells = []
    for i in range(len(traj.axis_names)):
        row = []
        for q in RATES:
            if m.impulsive[q][i]:
                row.append(f"<td {RED}>impulsive</td>")
            else:
                row.append(_cell(float(m.percent[q][i]), float(m.peak[q][i]) * k[i]))
        cells.append(row)
    heads = [f"{q} ({units(traj.space, q, traj.arm)})" for q in RATES]
    out = table + _rows("axis", heads, traj.axis_names, cells) + "</table>"
    if traj.space == "task" and m.joint_percent:
        quantities = [q for q in RATES if q in m.joint_percent]
        kj = joint_scales(traj.arm)
        cells = [
            [
                _cell(float(m.joint_percent[q][i]), float(m.joint_peak[q][i]) * kj[i])
                for q in quantities
            ]
            for i in range(len(traj.joint_names))
        ]
        heads = [f"{q} ({units('joint', q, traj.arm)})" for q in quantities]
        out += (
            f"{note}The robot's joints, against their own limits:</p>"
            + table
            + _rows("joint", heads, traj.joint_names, cells)
            + "</table>"
        )
    return out
