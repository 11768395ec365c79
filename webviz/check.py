"""Audit a trajectory made anywhere: ``webviz.check`` and ``python -m webviz check FILE``.

A trajectory from elsewhere (a MoveIt/TOTG output exported to CSV, a colleague's file) is
samples only: a ``t`` column and one column per joint, named after the robot's joints, with
optional ``<joint>_vel``, ``<joint>_acc``, ``<joint>_jerk`` columns. webviz's own CSV is one of
these (in task space its joint columns carry the joint angles). The same columns come from a
ROS 2 JointTrajectory in YAML (``.yaml``/``.yml``, as ``ros2 topic echo`` prints one or
``webviz plan --out traj.yaml`` writes it: ``time_from_start`` is ``t``, ``joint_names`` name
the positions, velocities and accelerations) and from a webviz ``.npz`` (``t``, ``q`` and the
joints' exact derivatives, with the sidecar inside).

What is checked, at the samples and between them as far as samples allow:
- the time stamps: finite, strictly increasing (a repeated or backward stamp is reported);
- each joint's range (the URDF's limits) at every sample;
- speed, and acceleration / jerk when a limit is given (``limits=Limits(acc=..., jerk=...)`` or
  the robot limits recorded in a webviz sidecar): the given columns at every sample, and also
  divided differences of the next lower order that the file has (positions if nothing else):
  (q[i+1] - q[i]) / (t[i+1] - t[i]) is the mean velocity over that step, the second and third
  divided differences (times 2 and 6) are mean accelerations and jerks. A mean can never
  exceed the largest value, so a divided difference beyond a limit proves the limit broken
  (no false alarms: rounding is allowed for), and a position spike or step between two samples
  shows up even when the file's own velocity columns claim otherwise;
- the ground: every link frame origin and the tool centre point (FK at every sample) at or
  above z = 0.

What samples cannot show: an excess that lives entirely between two samples (a peak narrower
than the sampling), or an impulse smaller than what a divided difference over one step
reveals. Plan with webviz to have the whole motion certified (``webviz.plan``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._checks import finite_array
from .arm import Arm
from .errors import InvalidInputError
from .limits import Limits, as_limits, robot_limits
from .verdict import RTOL, Violation, sort_violations

QUANTITIES = ("vel", "acc", "jerk")
EPS = np.finfo(float).eps
MAX_BYTES = 1_000_000_000


@dataclass(frozen=True, eq=False)
class Report:
    """What ``check`` found: ``violations`` (each with ``describe()``; "time" for a bad time
    stamp), and what was checked."""

    violations: tuple[Violation, ...]
    samples: int
    duration: float
    joint_names: tuple[str, ...]
    checked: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.violations

    def summary(self) -> str:
        found = (
            f"{len(self.violations)} violation{'s' if len(self.violations) != 1 else ''}"
            if self.violations
            else "no violation"
        )
        return (
            f"checked {self.samples:,} samples over {self.duration:.4g} s of "
            f"{len(self.joint_names)} joints ({', '.join(self.checked)}): {found}"
        )


def check(source, *, arm: Arm | None = None, limits: Limits | dict | None = None) -> Report:
    """Audit a trajectory (see the module docstring).

    ``source``: the path of a CSV, a ROS 2 JointTrajectory YAML (.yaml/.yml) or a webviz .npz;
    a ``webviz.Trajectory``; or a mapping with ``t`` (N,) and one (N,) array per joint name
    (optional ``<joint>_vel`` ...). ``arm``: the robot (default: the one a webviz sidecar or
    the Trajectory names, else webviz's arm; a ROS message names no robot, only its joints,
    which must include the robot's). ``limits``: the robot's
    joint limits to hold the motion to; what it leaves out is the URDF's speed, and the
    acceleration / jerk recorded in a webviz sidecar, if any.
    """
    from .planning import default_arm
    from .trajectory import Trajectory

    if arm is not None and not isinstance(arm, Arm):
        raise InvalidInputError(f"arm must be a webviz.Arm, got {type(arm).__name__}")
    recorded = {}
    if isinstance(source, (str, Path)):
        columns, recorded = read_columns(Path(source))
        if arm is None and recorded.get("robot"):
            arm = recorded_arm(recorded["robot"], Path(source))
    elif isinstance(source, Trajectory):
        arm = source.arm if arm is None else arm
        columns = {"t": np.asarray(source.t)}
        for i, name in enumerate(source.joint_names):
            columns[name] = np.asarray(source.q[:, i])
            if source.space == "joint":
                for k, q in enumerate(QUANTITIES):
                    columns[f"{name}_{q}"] = np.asarray(
                        (source.vel, source.acc, source.jerk)[k][:, i]
                    )
    elif isinstance(source, dict):
        columns = {str(k): finite_array(str(k), v) for k, v in source.items()}
    else:
        raise InvalidInputError(
            f"check() takes a CSV path, a Trajectory or a mapping of "
            f"columns, got {type(source).__name__}"
        )
    arm = default_arm() if arm is None else arm
    named = recorded.get("joint_names")  # a ROS message's joint_names
    missing = [j for j in arm.joint_names if named is not None and j not in named]
    if missing:
        raise InvalidInputError(
            f"{source}: its joint_names ({', '.join(named)}) do not include {arm.name}'s "
            f"joint {missing[0]!r} (its joints: {', '.join(arm.joint_names)}); give the robot "
            "the trajectory is for (--robot NAME or --urdf PATH; arm= from Python)"
        )
    limits = as_limits("limits", limits)
    fields = {q: getattr(limits, q) for q in QUANTITIES}
    for q in ("acc", "jerk"):  # what the caller leaves out, the sidecar may have recorded
        if fields[q] is None:
            fields[q] = recorded.get(q)
    robot = robot_limits(Limits(**fields), arm.vel_limits, arm.dof)
    return _audit(columns, arm, robot)


def read_columns(path: Path) -> tuple[dict, dict]:
    """The columns of a trajectory file (name -> (N,) floats), and what it records of the
    robot: from a webviz sidecar its acc / jerk limits (quantity -> list) and ``robot``; from
    a ROS message its ``joint_names``. By extension: .yaml/.yml a ROS 2 JointTrajectory,
    .npz a webviz archive, anything else a CSV."""
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return _ros_columns(path)
    if suffix == ".npz":
        return _npz_columns(path)
    if not path.exists():
        raise InvalidInputError(f"{path} does not exist")
    if not path.is_file():
        raise InvalidInputError(f"{path} is not a file")
    if path.stat().st_size > MAX_BYTES:
        raise InvalidInputError(f"{path} is larger than {MAX_BYTES:,} bytes")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"cannot read {path}: {exc}") from None
    rows = [r for r in text.splitlines() if r.strip()]
    if not rows:
        raise InvalidInputError(f"{path} is empty")
    header = [h.strip() for h in rows[0].split(",")]
    if "t" not in header:
        raise InvalidInputError(
            f"{path}: no 't' column (time, s) in its header line; a "
            "trajectory CSV starts with a header such as t,<joint>,..."
        )
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise InvalidInputError(f"{path}: column {dup!r} appears twice in the header")
    data = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:], start=2):
        cells = row.split(",")
        if len(cells) != len(header):
            raise InvalidInputError(
                f"{path}: line {i} has {len(cells)} values, the header has {len(header)}"
            )
        try:
            data[i - 2] = [float(c) for c in cells]
        except ValueError:
            raise InvalidInputError(
                f"{path}: line {i} holds a value that is not a number"
            ) from None
    bad = ~np.isfinite(data)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise InvalidInputError(
            f"{path}: line {i + 2}, column {header[j]!r} is {data[i, j]}, not a finite number"
        )
    columns = {name: data[:, j] for j, name in enumerate(header)}
    recorded = {}
    side = path.with_suffix(".json")
    if side.exists():
        try:
            recorded = _recorded(json.loads(side.read_text()))
        except (OSError, ValueError):
            recorded = {}
    return columns, recorded


def _recorded(meta) -> dict:
    """What a webviz sidecar records of the robot: acc / jerk limits and ``robot``."""
    try:
        recorded = {
            q: v for q, v in (meta.get("joint_limits") or {}).items() if q in ("acc", "jerk")
        }
        if isinstance(meta.get("robot"), dict):
            recorded["robot"] = meta["robot"]
    except AttributeError:
        return {}
    return recorded


def _ros_columns(path: Path) -> tuple[dict, dict]:
    """A ROS 2 JointTrajectory's columns: t, and per joint its positions, velocities and
    accelerations (those the points give)."""
    from .files import read_ros_yaml

    message = read_ros_yaml(path)
    names = message["joint_names"]
    columns = {"t": message["t"]}
    for field, suffix in (("positions", ""), ("velocities", "_vel"), ("accelerations", "_acc")):
        block = message[field]
        if block is not None:
            columns.update({f"{name}{suffix}": block[:, j] for j, name in enumerate(names)})
    return columns, {"joint_names": names}


def _npz_columns(path: Path) -> tuple[dict, dict]:
    """A webviz archive's columns: t, the joints' values and their exact derivatives (where
    the archive has them: not for a task-space trajectory read from a CSV)."""
    from .files import load_npz

    arrays, meta = load_npz(path)
    names = [str(n) for n in arrays["joint_names"]]
    columns = {"t": arrays["t"]}
    for key, suffix in (("q", ""), ("q_vel", "_vel"), ("q_acc", "_acc"), ("q_jerk", "_jerk")):
        block = arrays.get(key)
        if block is None or (key != "q" and np.isnan(block).all()):
            continue
        bad = ~np.isfinite(block)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise InvalidInputError(
                f"{path}: {key}[{i}, {j}] ({names[j]}) is {block[i, j]}, not a finite number"
            )
        columns.update({f"{name}{suffix}": block[:, j] for j, name in enumerate(names)})
    if not np.isfinite(arrays["t"]).all():
        i = int(np.flatnonzero(~np.isfinite(arrays["t"]))[0])
        raise InvalidInputError(f"{path}: t[{i}] is {arrays['t'][i]}, not a finite number")
    return columns, _recorded(meta)


def recorded_arm(robot: dict, path: Path) -> Arm:
    """The robot a webviz sidecar names: by its name when installed, else its URDF."""
    from .arm import load_arm

    source = robot.get("load_as") or robot.get("urdf")
    try:
        return load_arm(source, tip=robot.get("tool_link"))
    except InvalidInputError as exc:
        raise InvalidInputError(
            f"{path}'s sidecar names the robot {robot.get('name')!r} "
            f"({source}), which cannot be loaded here ({exc}); give the "
            "robot (--robot NAME or --urdf PATH)"
        ) from None


def _audit(columns: dict, arm: Arm, robot: dict) -> Report:
    names = arm.joint_names
    if "t" not in columns:
        raise InvalidInputError(f"no 't' column (time, s); columns: {', '.join(columns)}")
    missing = [n for n in names if n not in columns]
    if missing:
        raise InvalidInputError(
            f"no column for joint {missing[0]!r}: give one column per joint of "
            f"{arm.name} ({', '.join(names)}), named so; columns: {', '.join(columns)}"
        )
    t = np.asarray(columns["t"], dtype=float)
    n = len(t)
    if n < 2:
        raise InvalidInputError(f"need at least 2 samples, got {n}")
    q = np.stack([np.asarray(columns[j], dtype=float) for j in names], axis=1)
    if any(len(c) != n for c in columns.values()):
        raise InvalidInputError("every column must have as many values as 't'")
    out: list[Violation] = []
    checked = ["time stamps", "range"]
    # time stamps
    dt = np.diff(t)
    for i in np.nonzero(dt <= 0)[0]:
        kind = "repeated" if dt[i] == 0 else "backward"
        out.append(
            Violation(
                "time",
                "t",
                int(i + 1),
                float(t[i]),
                float(t[i + 1]),
                float(t[i + 1]),
                float(t[i + 1]),
                float(t[i]),
                kind,
            )
        )
    good = dt > 0  # steps the divided differences may use
    # range at every sample
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    tol = RTOL * np.maximum(np.abs(lo), np.abs(hi))
    out += _runs("position", names, t, q, lo - tol, hi + tol, lo, hi, arm.units(0))
    # rates: the given columns, and divided differences of the next lower order available
    series = {0: q}
    for k, qname in enumerate(QUANTITIES, start=1):
        cols = [f"{j}_{qname}" for j in names]
        if all(c in columns for c in cols):
            series[k] = np.stack([np.asarray(columns[c], dtype=float) for c in cols], axis=1)
    for k, qname in enumerate(QUANTITIES, start=1):
        lim = robot.get(qname)
        if lim is None:
            continue
        checked.append({"vel": "speed", "acc": "acceleration", "jerk": "jerk"}[qname])
        bound = lim * (1 + RTOL)
        if k in series:
            out += _runs(
                qname, names, t, np.abs(series[k]), -np.inf, bound, -lim, lim, arm.units(k)
            )
        base = max(j for j in series if j < k)
        mean_t, mean_v, noise = _divided(t, series[base], k - base, good)
        if len(mean_t):
            out += _runs(
                qname,
                names,
                mean_t,
                np.abs(mean_v),
                -np.inf,
                bound + noise,
                -lim,
                lim,
                arm.units(k),
            )
    # the ground
    from .chain import frame_heights, moving_frames

    z = frame_heights(arm, q)  # (n, frames)
    frames = [name for name, _, _ in moving_frames(arm)]
    out += _runs(
        "ground",
        frames,
        t,
        z,
        np.full(len(frames), -1e-9),
        np.inf,
        np.zeros(len(frames)),
        np.inf,
        "m",
    )
    checked.append("ground")
    return Report(sort_violations(_merge(out)), n, float(t[-1] - t[0]), names, tuple(checked))


def _divided(t, x, order: int, good):
    """Divided differences of ``order`` of x (n, D) at t, times order!: mean values of the
    order-th derivative over each run of order + 1 samples with increasing stamps. Returns
    (times, values (m, D), rounding allowance (m, D))."""
    n = len(t)
    if n <= order:
        return np.zeros(0), np.zeros((0, x.shape[1])), np.zeros((0, x.shape[1]))
    ok = np.ones(n - order, dtype=bool)
    for s in range(order):
        ok &= good[s : n - order + s]
    d = x.astype(float)
    scale = np.abs(x).max(axis=0) + 1e-300
    err = np.full_like(d, 4 * EPS) * scale  # a float's own rounding, at the data's size
    for k in range(1, order + 1):
        span = t[k:] - t[:-k]
        with np.errstate(divide="ignore", invalid="ignore"):
            d = (d[1:] - d[:-1]) / span[:, None]
            err = (err[1:] + err[:-1]) / np.abs(span)[:, None]
    d = d * math.factorial(order)
    err = 2 * err * math.factorial(order)
    times = 0.5 * (t[order:] + t[:-order])
    return times[ok], d[ok], err[ok]


def _runs(quantity, names, t, values, lo, hi, lim_lo, lim_hi, unit) -> list[Violation]:
    """One violation per run of consecutive samples outside [lo, hi] (per column); ``unit``:
    one for every column, or one per column."""
    values = np.asarray(values)
    lo = np.broadcast_to(lo, values.shape)
    hi = np.broadcast_to(hi, values.shape)
    out = []
    outside = (values < lo) | (values > hi)
    for j in np.nonzero(outside.any(axis=0))[0]:
        idx = np.nonzero(outside[:, j])[0]
        breaks = np.nonzero(np.diff(idx) > 1)[0]
        for run in np.split(idx, breaks + 1):
            v = values[run, j]
            excess = np.maximum(v - hi[run, j], lo[run, j] - v)
            k = run[int(np.argmax(excess))]
            value = float(values[k, j])
            if quantity in ("position", "ground"):
                limit = float(
                    np.broadcast_to(lim_hi, values.shape[1:])[j]
                    if value > hi[k, j]
                    else np.broadcast_to(lim_lo, values.shape[1:])[j]
                )
            else:
                limit = float(np.broadcast_to(lim_hi, values.shape[1:])[j])
            out.append(
                Violation(
                    quantity,
                    names[j],
                    int(j),
                    float(t[run[0]]),
                    float(t[run[-1]]),
                    float(t[k]),
                    value,
                    limit,
                    unit if isinstance(unit, str) else unit[j],
                )
            )
    return out


def _merge(violations: list[Violation]) -> list[Violation]:
    """Overlapping reports of one quantity on one joint (from a column and from divided
    differences) become one, with the larger excess."""
    out: list[Violation] = []
    key = {}
    for v in sorted(violations, key=lambda v: (v.quantity, v.index, v.t0)):
        k = (v.quantity, v.index)
        last = key.get(k)
        if last is not None and v.quantity not in ("time",) and v.t0 <= out[last].t1:
            a = out[last]
            best = v if abs(v.value) > abs(a.value) else a
            out[last] = Violation(
                a.quantity,
                a.axis,
                a.index,
                a.t0,
                max(a.t1, v.t1),
                best.time,
                best.value,
                best.limit,
                best.unit,
            )
            continue
        key[k] = len(out)
        out.append(v)
    return out
