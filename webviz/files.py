"""File formats: trajectory CSV + JSON sidecar, and waypoint files (YAML, JSON, CSV).

Trajectory CSV: a header row, then one row per sample. Columns: ``t``; the positions, named
after the axes (joint names, or ``x, y, z``); ``<axis>_vel``, ``<axis>_acc``, ``<axis>_jerk``;
then joint-space files carry the tool position ``ee_x, ee_y, ee_z`` and task-space files the
joint angles (joint names). Floats are written in their shortest exact form (``repr``), so
reading gives back the same numbers and the same input gives byte-identical files.

The JSON sidecar beside it (same name, ``.json``) holds what produced it: method, space, via,
limits, the waypoints in the planned space, duration, samples, options and webviz's version;
``plan_arguments`` in it reproduce the file with ``webviz.plan``.

``write_trajectory(traj, path)`` picks the format by the extension: ``.csv`` (CSV + sidecar),
``.yaml``/``.yml`` (a ROS 2 ``trajectory_msgs/msg/JointTrajectory``, block style as ``ros2
topic echo`` prints it: the joints' positions, velocities and accelerations, ``effort: []``,
``time_from_start`` as sec/nanosec, so 1 ns resolution) or ``.npz`` (a NumPy archive of every
array and the sidecar's JSON). Floats are written in their shortest exact form in all three.

Waypoint files: YAML or JSON with ``points: [[x, y, z], ...]`` (tool positions, m; the seed's
``waypoints.yml``) or ``joints: [[q1, ..., q5], ...]`` (rad); or CSV with a header row
(``x,y,z`` or the joint names). Waypoint files above ``MAX_WAYPOINT_BYTES`` are refused.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import tempfile
import zipfile
from fractions import Fraction
from pathlib import Path

import numpy as np

from ._checks import first_non_number
from .errors import InvalidInputError
from .limits import ResolvedLimits
from .trajectory import TASK_AXES, Trajectory, frozen

MAX_WAYPOINT_BYTES = 1_000_000
MAX_WAYPOINTS = 10_000
TOOL_COLUMNS = ("ee_x", "ee_y", "ee_z")


# ----------------------------------------------------------------------------- trajectories


def csv_columns(traj: Trajectory) -> tuple[list[str], np.ndarray]:
    """Header and data matrix (N, columns) of a trajectory's CSV."""
    names = list(traj.axis_names)
    header = ["t", *names]
    for suffix in ("vel", "acc", "jerk"):
        header += [f"{n}_{suffix}" for n in names]
    blocks = [traj.t[:, None], traj.pos, traj.vel, traj.acc, traj.jerk]
    if traj.space == "joint":
        header += list(TOOL_COLUMNS)
        blocks.append(traj.tool)
    else:
        header += list(traj.joint_names)
        blocks.append(traj.q)
    return header, np.hstack(blocks)


def csv_bytes(traj: Trajectory) -> bytes:
    header, data = csv_columns(traj)
    lines = [",".join(header)]
    lines.extend(",".join(map(repr, row)) for row in data.tolist())
    return ("\n".join(lines) + "\n").encode()


def sidecar(traj: Trajectory) -> dict:
    from . import __version__
    from .laws import LAWS

    options = {k: v for k, v in traj.options.items() if v is not None and k != "duration"}
    law = LAWS.get(traj.method)
    own = [o.name for o in law.options] + list(law.boundary) if law is not None else []
    verdict = traj.verdict
    robot = (
        {}
        if verdict is None
        else {q: (None if v is None else v.tolist()) for q, v in verdict.joint_limits.items()}
    )
    arguments = {
        "method": traj.method,
        "waypoints": traj.waypoints.tolist(),
        "kind": "position" if traj.space == "task" else "joint",
        "space": traj.space,
        "duration": traj.options.get("duration"),  # None: as fast as the limits allow
        "samples": traj.samples,
        "limits": traj.limits.as_dict(),
        "joint_limits": robot,
        "via": traj.via,
        **{k: options[k] for k in ("pitch", "roll", *own) if k in options},
    }
    if traj.space == "task":
        arguments["q_start"] = traj.q[0].tolist()
    out = {
        "webviz": __version__,
        "method": traj.method,
        **({"law": law.contract()} if law is not None else {}),  # what the method promises
        "space": traj.space,
        "via": traj.via,
        "duration": traj.duration,
        "samples": traj.samples,
        "axis_names": list(traj.axis_names),
        "joint_names": list(traj.joint_names),
        "robot": _robot(traj.arm),
        "units": "SI: s, m or rad and their derivatives",
        "limits": traj.limits.as_dict(),
        "joint_limits": robot,
        "waypoints": traj.waypoints.tolist(),
        "waypoint_times": traj.waypoint_times.tolist(),
        "options": options,
        "plan_arguments": arguments,
    }
    if verdict is not None:
        out["verdict"] = {
            "checked": list(verdict.checked),
            "violations": [
                {
                    "quantity": v.quantity,
                    "axis": v.axis,
                    "t0": v.t0,
                    "t1": v.t1,
                    "time": v.time,
                    "value": _json_number(v.value),
                    "limit": v.limit,
                    "unit": v.unit,
                    "text": v.describe(),
                }
                for v in verdict.violations
            ],
        }
    return out


def _robot(arm) -> dict | None:
    """Which robot: its name, URDF, base and tool links, and the name to load it by (when it
    is an installed one)."""
    if arm is None:
        return None
    from . import robots

    by_name = next(
        (n for n in robots.names() if robots.resolve(n)[0].resolve() == arm.urdf_path), None
    )
    return {
        "name": arm.name,
        "load_as": by_name,
        "urdf": str(arm.urdf_path),
        "base_link": arm.base_link,
        "tool_link": arm.tool_link,
        "joint_kinds": list(arm.kinds),
    }


def _json_number(x: float):
    return "inf" if x == float("inf") else x


def sidecar_bytes(traj: Trajectory) -> bytes:
    return (json.dumps(sidecar(traj), indent=2) + "\n").encode()


def sidecar_path(csv_path: str | Path) -> Path:
    return Path(csv_path).with_suffix(".json")


def write_csv(traj: Trajectory, path: str | Path) -> tuple[Path, Path]:
    """Write ``path`` and its JSON sidecar, both or neither (temporary files, then rename)."""
    path = Path(path)
    side = sidecar_path(path)
    if path.resolve() == side.resolve():
        raise InvalidInputError(f"output {path} must not end in .json (that is the sidecar)")
    _write_files([(path, csv_bytes(traj)), (side, sidecar_bytes(traj))], path)
    return path, side


def _write_files(payloads: list[tuple[Path, bytes]], path: Path) -> None:
    """Write every (target, bytes), all or none: temporary files beside them, then rename."""
    temps = []
    try:
        for target, data in payloads:
            fd, tmp = tempfile.mkstemp(
                dir=target.parent if str(target.parent) else ".",
                prefix=f".{target.name}.",
                suffix=".tmp",
            )
            temps.append(tmp)
            if hasattr(os, "fchmod"):  # mkstemp's files are 0600: give the usual 0666 - umask
                os.fchmod(fd, 0o666 & ~_umask())
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        for (target, _), tmp in zip(payloads, temps):
            os.replace(tmp, target)
    except OSError as exc:
        for tmp in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise InvalidInputError(f"cannot write {path}: {exc.strerror or exc}") from exc


_UMASK: list[int] = []


def _umask() -> int:
    """The process's umask (read once; from /proc where it can be read without setting it)."""
    if not _UMASK:
        try:
            status = Path("/proc/self/status").read_text()
            _UMASK.append(
                int(next(x for x in status.splitlines() if x.startswith("Umask:"))[6:], 8)
            )
        except (OSError, StopIteration, ValueError):
            mask = os.umask(0o022)
            os.umask(mask)
            _UMASK.append(mask)
    return _UMASK[0]


def read_csv(path: str | Path) -> Trajectory:
    """A Trajectory from a CSV written by webviz (with its JSON sidecar, when present).

    The result equals the written trajectory (samples and metadata); it carries no law, so
    ``at()`` is unavailable and metrics come from the samples.
    """
    path = Path(path)
    text = _read_text(path, limit=None)
    rows = text.splitlines()
    if not rows:
        raise InvalidInputError(f"{path} is empty")
    header = rows[0].split(",")
    try:
        data = np.array([[float(v) for v in r.split(",")] for r in rows[1:] if r], dtype=float)
    except ValueError as exc:
        raise InvalidInputError(f"{path}: not a webviz trajectory CSV ({exc})") from exc
    if data.ndim != 2 or data.shape[1] != len(header) or len(data) < 2 or header[0] != "t":
        raise InvalidInputError(f"{path}: not a webviz trajectory CSV (header {header[:4]}...)")
    n_axes = next((i for i, h in enumerate(header) if h.endswith("_vel")), 0) - 1
    if n_axes < 1:
        raise InvalidInputError(f"{path}: no velocity columns in the header")
    axes = tuple(header[1 : 1 + n_axes])
    block = [data[:, 1 + k * n_axes : 1 + (k + 1) * n_axes] for k in range(4)]
    extra_names = header[1 + 4 * n_axes :]
    extra = data[:, 1 + 4 * n_axes :]
    meta = {}
    side = sidecar_path(path)
    if side.exists():
        try:
            meta = json.loads(side.read_text())
        except (OSError, ValueError) as exc:
            raise InvalidInputError(f"{side}: unreadable sidecar ({exc})") from exc
    space = meta.get("space", "task" if axes == TASK_AXES else "joint")
    t = data[:, 0]
    if space == "joint":
        q, qd, qdd, qddd = block
        tool = extra if tuple(extra_names) == TOOL_COLUMNS else None
        joint_names = axes
    else:
        q = extra
        qd = qdd = qddd = np.full_like(extra, np.nan)
        tool = block[0]
        joint_names = tuple(extra_names)
    return _from_file(meta, t, block, axes, space, joint_names, q, (qd, qdd, qddd), tool)


def _from_file(meta, t, block, axes, space, joint_names, q, rates, tool) -> Trajectory:
    """A Trajectory (no law) from a file's samples and its sidecar's metadata (or {})."""
    n_axes = len(axes)
    lim = meta.get("limits")
    limits = ResolvedLimits(
        *(
            frozen(np.asarray(lim[k], dtype=float)) if lim else frozen(np.full(n_axes, np.nan))
            for k in ("vel", "acc", "jerk")
        )
    )
    return Trajectory(
        t=frozen(t),
        pos=frozen(block[0]),
        vel=frozen(block[1]),
        acc=frozen(block[2]),
        jerk=frozen(block[3]),
        axis_names=axes,
        method=meta.get("method", "unknown"),
        space=space,
        duration=float(meta.get("duration", t[-1])),
        limits=limits,
        waypoints=frozen(np.asarray(meta.get("waypoints", []), dtype=float)),
        via=meta.get("via", ""),
        waypoint_times=frozen(np.asarray(meta.get("waypoint_times", []), dtype=float)),
        joint_names=tuple(meta.get("joint_names", joint_names)),
        q=frozen(q),
        q_vel=frozen(rates[0]),
        q_acc=frozen(rates[1]),
        q_jerk=frozen(rates[2]),
        options=meta.get("options", {}),
        tool_positions=None if tool is None else frozen(tool),
    )


# ----------------------------------------------------------------------------- other formats

FORMATS = {".csv": "csv", ".yaml": "ros_yaml", ".yml": "ros_yaml", ".npz": "npz"}
NS_PER_S = 1_000_000_000
INT32_MAX = 2**31 - 1
MAX_TRAJECTORY_BYTES = 1_000_000_000


def trajectory_format(path: str | Path) -> str:
    """``"csv"``, ``"ros_yaml"`` or ``"npz"``, from the extension of ``path``; any other
    extension is an InvalidInputError naming the three."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise InvalidInputError(
            f"{path}: unknown trajectory format {suffix or '(no extension)'!r}; use .csv (CSV + "
            ".json sidecar), .yaml or .yml (ROS 2 JointTrajectory) or .npz (NumPy archive)"
        )
    return FORMATS[suffix]


def write_trajectory(traj: Trajectory, path: str | Path) -> tuple[Path, ...]:
    """Write ``traj`` in the format the extension of ``path`` names (``trajectory_format``):
    CSV + sidecar, ROS 2 JointTrajectory YAML or NumPy archive. Returns the files written; on
    any error nothing is written."""
    fmt = trajectory_format(path)
    if fmt == "csv":
        return write_csv(traj, path)
    if fmt == "ros_yaml":
        return (write_ros_yaml(traj, path),)
    return (write_npz(traj, path),)


# ROS 2 trajectory_msgs/msg/JointTrajectory

POINT_FIELDS = ("positions", "velocities", "accelerations", "effort", "time_from_start")
MESSAGE_FIELDS = ("header", "joint_names", "points")


def ros_time(t) -> tuple[np.ndarray, np.ndarray]:
    """``(sec, nanosec)`` (int64 arrays) of times ``t`` (s) as ROS 2 durations: each rounded to
    the nearest nanosecond (ties to even), sec within int32, 0 <= nanosec < 1e9.

    Raises InvalidInputError for a time that is not finite, negative or beyond int32 seconds,
    and where the rounded times do not increase strictly (samples closer than 1 ns, the
    resolution of ``time_from_start``)."""
    t = np.asarray(t, dtype=float).reshape(-1)
    bad = np.flatnonzero(~np.isfinite(t) | (t < 0) | (t >= INT32_MAX + 1.0))
    if len(bad):
        i = int(bad[0])
        raise InvalidInputError(
            f"t[{i}] = {float(t[i])!r} s: a time_from_start must be finite, >= 0 and below 2^31 s"
        )
    p = t * 1e9  # within half an ulp of the exact product
    spacing = np.spacing(p)
    frac = p - np.floor(p)
    ns = np.rint(p).astype(np.int64)
    for i in np.flatnonzero((np.abs(frac - 0.5) <= 2 * spacing) | (spacing >= 0.25)):
        ns[i] = round(Fraction(float(t[i])) * NS_PER_S)  # near a tie: exactly
    bad = np.flatnonzero(np.diff(ns) <= 0)
    if len(bad):
        i = int(bad[0])
        if t[i + 1] <= t[i]:
            raise InvalidInputError(
                f"t[{i + 1}] = {float(t[i + 1])!r} s does not come after "
                f"t[{i}] = {float(t[i])!r} s: time_from_start must increase"
            )
        raise InvalidInputError(
            f"t[{i}] = {float(t[i])!r} s and t[{i + 1}] = {float(t[i + 1])!r} s are closer than "
            "1 ns, the resolution of a JointTrajectory's time_from_start: use fewer samples"
        )
    return ns // NS_PER_S, ns % NS_PER_S


def ros_seconds(sec, nanosec) -> np.ndarray:
    """Times (s) of ROS 2 durations: the float nearest sec + nanosec * 1e-9 (exactly as
    written, to the float's precision)."""
    ns = np.asarray(sec, dtype=np.int64) * NS_PER_S + np.asarray(nanosec, dtype=np.int64)
    t = ns / 1e9  # ns < 2^53 converts exactly, and the division rounds once
    for i in np.flatnonzero(np.abs(ns) >= 2**53):
        t[i] = int(ns[i]) / NS_PER_S  # Python's int division rounds correctly at any size
    return t


def _yaml_float(x: float) -> str:
    """The shortest exact form (repr), spelled so that YAML 1.1 reads a float (1.0e-05)."""
    text = repr(x)
    if "e" in text and "." not in text:
        mantissa, _, exponent = text.partition("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def _finite_block(name: str, values, optional: bool = False) -> np.ndarray | None:
    """(N, D) floats, every one finite; all NaN and ``optional``: None (none to write)."""
    values = np.asarray(values, dtype=float)
    bad = ~np.isfinite(values)
    if optional and bad.all():
        return None
    if bad.any():
        i, j = np.argwhere(bad)[0]
        value = float(values[i, j])
        raise InvalidInputError(f"{name}[{i}, {j}] = {value!r} is not a finite number")
    return values


def ros_yaml_bytes(traj: Trajectory) -> bytes:
    """``traj`` as a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` in YAML, as ``ros2 topic
    echo`` prints one (block style): ``header`` (stamp 0, frame_id ''), ``joint_names`` (the
    robot's), one point per sample with the joints' ``positions`` (``traj.q``, in either
    space), ``velocities`` and ``accelerations`` (``traj.q_vel``, ``traj.q_acc``: the law's in
    joint space, the exact derivatives through the IK in task space; empty lists when the
    trajectory has none, as one read from a task-space CSV), ``effort: []`` and
    ``time_from_start`` (``ros_time``). Floats in their shortest exact form."""
    import yaml

    names = list(traj.joint_names)
    q = _finite_block("q", traj.q)
    rates = [
        _finite_block("q_vel", traj.q_vel, optional=True),
        _finite_block("q_acc", traj.q_acc, optional=True),
    ]
    sec, nanosec = ros_time(traj.t)
    head = yaml.safe_dump(
        {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}, "joint_names": names},
        default_flow_style=False,
        sort_keys=False,
    )
    rows = [r.tolist() if r is not None else None for r in rates]
    lines = [head.rstrip("\n"), "points:"]
    for i, positions in enumerate(q.tolist()):
        lines.append("- positions:")
        lines.extend("  - " + _yaml_float(v) for v in positions)
        for field, values in zip(("velocities", "accelerations"), rows):
            if values is None:
                lines.append(f"  {field}: []")
            else:
                lines.append(f"  {field}:")
                lines.extend("  - " + _yaml_float(v) for v in values[i])
        lines.append("  effort: []")
        lines.append("  time_from_start:")
        lines.append(f"    sec: {int(sec[i])}")
        lines.append(f"    nanosec: {int(nanosec[i])}")
    return ("\n".join(lines) + "\n").encode()


def write_ros_yaml(traj: Trajectory, path: str | Path) -> Path:
    """Write ``ros_yaml_bytes(traj)`` to ``path`` (whole or not at all)."""
    path = Path(path)
    _write_files([(path, ros_yaml_bytes(traj))], path)
    return path


def read_ros_yaml(path: str | Path) -> dict:
    """A ROS 2 JointTrajectory from YAML (``write_ros_yaml``'s, or one message as ``ros2 topic
    echo`` prints it, with or without its ``---``).

    Returns ``joint_names`` (tuple), ``t`` (N,) s (``ros_seconds``: sec + nanosec * 1e-9, so
    the written times to 1 ns), ``sec`` and ``nanosec`` (N,) ints, ``positions`` (N, D),
    ``velocities``, ``accelerations`` and ``effort`` ((N, D), or None where the points leave
    them empty) and ``frame_id``. A field a JointTrajectory does not have, a missing one, a
    length that is not the joints', a value that is not a number is an error naming the point
    and the field."""
    import yaml

    path = Path(path)
    if path.is_file() and path.stat().st_size > MAX_TRAJECTORY_BYTES:
        raise InvalidInputError(f"{path} is larger than {MAX_TRAJECTORY_BYTES:,} bytes")
    text = _read_text(path, limit=None)
    doc = _block_message(text)
    if doc is None:  # not in ros2 topic echo's block style: the YAML parser reads it
        loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        try:
            docs = [d for d in yaml.load_all(text, Loader=loader) if d is not None]
        except yaml.YAMLError as exc:
            raise InvalidInputError(
                f"{path}: not valid YAML ({str(exc).splitlines()[0]})"
            ) from None
        if len(docs) != 1:
            raise InvalidInputError(
                f"{path}: {'no' if not docs else len(docs)} YAML documents; a trajectory file "
                "holds one JointTrajectory message"
            )
        doc = docs[0]
    what = f"{path}: not a ROS 2 JointTrajectory"
    if not isinstance(doc, dict):
        raise InvalidInputError(f"{what} (expected a mapping with joint_names and points)")
    for key in doc:
        if key not in MESSAGE_FIELDS:
            raise InvalidInputError(
                f"{what}: unknown field {key!r} (its fields: {', '.join(MESSAGE_FIELDS)})"
            )
    names = doc.get("joint_names")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) and n for n in names):
        raise InvalidInputError(f"{what}: joint_names must be a list of joint names")
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise InvalidInputError(f"{path}: joint {twice!r} appears twice in joint_names")
    header = doc.get("header", {})
    frame_id = header.get("frame_id", "") if isinstance(header, dict) else None
    if not isinstance(frame_id, str):
        raise InvalidInputError(f"{what}: header must be a mapping with a frame_id string")
    points = doc.get("points")
    if not isinstance(points, list) or not points:
        raise InvalidInputError(f"{what}: points must be a non-empty list of points")
    D, n = len(names), len(points)
    arrays = {f: np.empty((n, D)) for f in POINT_FIELDS[:4]}
    present: dict[str, bool] = {}
    sec = np.empty(n, dtype=np.int64)
    nanosec = np.empty(n, dtype=np.int64)
    for i, point in enumerate(points):
        if not isinstance(point, dict):
            raise InvalidInputError(f"{path}: points[{i}] is not a mapping")
        for key in point:
            if key not in POINT_FIELDS:
                raise InvalidInputError(
                    f"{path}: points[{i}] has an unknown field {key!r} (a JointTrajectoryPoint "
                    f"has {', '.join(POINT_FIELDS)})"
                )
        for field in POINT_FIELDS[:4]:
            values = point.get(field, [] if field != "positions" else None)
            if not isinstance(values, list):
                raise InvalidInputError(f"{path}: points[{i}].{field} must be a list of numbers")
            has = bool(values)
            if present.setdefault(field, has) != has:
                raise InvalidInputError(
                    f"{path}: points[{i}].{field} is {'given' if has else 'empty'}, but "
                    f"points[0].{field} is {'given' if present[field] else 'empty'}"
                )
            if not has:
                if field == "positions":
                    raise InvalidInputError(f"{path}: points[{i}].positions is empty")
                continue
            if len(values) != D:
                raise InvalidInputError(
                    f"{path}: points[{i}].{field} has {len(values)} values for {D} joint_names"
                )
            for j, v in enumerate(values):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise InvalidInputError(
                        f"{path}: points[{i}].{field}[{j}] ({names[j]}) is {v!r}, not a "
                        "finite number"
                    )
            arrays[field][i] = values
        stamp = point.get("time_from_start")
        s_ns = [stamp.get(k) for k in ("sec", "nanosec")] if isinstance(stamp, dict) else None
        if (
            s_ns is None
            or set(stamp) != {"sec", "nanosec"}
            or any(isinstance(v, bool) or not isinstance(v, int) for v in s_ns)
        ):
            raise InvalidInputError(
                f"{path}: points[{i}].time_from_start must be {{sec: int, nanosec: int}}"
            )
        if not (0 <= s_ns[0] <= INT32_MAX and 0 <= s_ns[1] < NS_PER_S):
            raise InvalidInputError(
                f"{path}: points[{i}].time_from_start is sec {s_ns[0]}, nanosec {s_ns[1]}: "
                f"sec must be in [0, 2^31), nanosec in [0, {NS_PER_S})"
            )
        sec[i], nanosec[i] = s_ns
    out = {
        "joint_names": tuple(names),
        "t": ros_seconds(sec, nanosec),
        "sec": sec,
        "nanosec": nanosec,
        "frame_id": frame_id,
    }
    for field in POINT_FIELDS[:4]:
        out[field] = arrays[field] if present[field] else None
    return out


_FLOAT = re.compile(r"[-+]?[0-9]+\.[0-9]*(?:[eE][-+][0-9]+)?")  # YAML 1.1 reads these as floats
_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]*)")  # ... and these as decimal ints


def _block_message(text: str) -> dict | None:
    """The message as ``yaml.safe_load`` would give it, for a file in ``ros2 topic echo``'s
    block style (``write_ros_yaml``'s): its points read line by line, 30 times faster than the
    YAML parser. None for anything else (the caller then asks the YAML parser): every line
    that is not exactly that style, and every scalar but plain decimal floats and ints, so
    that the result is always the parser's."""
    import yaml

    lines = text.split("\n")
    try:
        start = lines.index("points:")
    except ValueError:
        return None
    try:
        head = yaml.safe_load("\n".join(lines[:start]))
    except yaml.YAMLError:
        return None
    if not isinstance(head, dict) or "points" in head:
        return None
    points: list[dict] = []
    items: list | None = None
    stamp: dict | None = None
    for n, raw in enumerate(lines[start + 1 :], start=start + 1):
        line = raw.rstrip("\r")
        if not line.strip():
            continue
        if line in ("---", "..."):  # the end of the message: nothing may follow
            return (
                None if any(rest.strip() for rest in lines[n + 1 :]) else {**head, "points": points}
            )
        if line.startswith("    ") and stamp is not None:
            key, sep, value = line[4:].partition(": ")
            if (
                not sep
                or key not in ("sec", "nanosec")
                or key in stamp
                or not _INT.fullmatch(value)
            ):
                return None
            stamp[key] = int(value)
            continue
        stamp = None
        if line.startswith("  - ") and items is not None:
            value = line[4:]
            if _FLOAT.fullmatch(value):
                items.append(float(value))
            elif _INT.fullmatch(value):
                items.append(int(value))
            else:
                return None
            continue
        items = None
        if line.startswith("- "):
            points.append({})
            line = "  " + line[2:]
        if not points or not line.startswith("  ") or line[2] == " ":
            return None
        key, _, rest = line[2:].partition(":")
        if key not in POINT_FIELDS or key in points[-1] or rest not in ("", " []"):
            return None
        if key == "time_from_start":
            if rest:
                return None
            stamp = points[-1][key] = {}
        else:
            items = points[-1][key] = []
    return {**head, "points": points}


# NumPy archive

NPZ_ARRAYS = ("t", "pos", "vel", "acc", "jerk", "q", "q_vel", "q_acc", "q_jerk", "tool")


def npz_bytes(traj: Trajectory) -> bytes:
    """``traj`` as a NumPy archive (``np.load`` reads it, no pickles): ``t`` (N,); ``pos``,
    ``vel``, ``acc``, ``jerk`` (N, D) in the planned space; ``q`` (N, dof) and the joints'
    ``q_vel``, ``q_acc``, ``q_jerk``; ``tool`` (N, 3); ``axis_names``, ``joint_names``
    (strings); ``sidecar``: the JSON sidecar's text. The same input gives the same bytes."""
    arrays = {name: np.asarray(getattr(traj, name), dtype=float) for name in NPZ_ARRAYS[:-1]}
    try:
        arrays["tool"] = np.asarray(traj.tool, dtype=float)
    except ValueError:  # a trajectory without an arm to place its tool with
        pass
    arrays["axis_names"] = np.array(list(traj.axis_names), dtype=str)
    arrays["joint_names"] = np.array(list(traj.joint_names), dtype=str)
    arrays["sidecar"] = np.array(sidecar_bytes(traj).decode())
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            with archive.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, array, allow_pickle=False)
    return buffer.getvalue()


def write_npz(traj: Trajectory, path: str | Path) -> Path:
    """Write ``npz_bytes(traj)`` to ``path`` (whole or not at all)."""
    path = Path(path)
    _write_files([(path, npz_bytes(traj))], path)
    return path


def load_npz(path: str | Path) -> tuple[dict, dict]:
    """The arrays of a webviz .npz (name -> array, checked: shapes agree, floats) and its
    sidecar's metadata ({} without one)."""
    path = Path(path)
    if not path.exists():
        raise InvalidInputError(f"{path} does not exist")
    if not path.is_file():
        raise InvalidInputError(f"{path} is not a file")
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {k: archive[k] for k in archive.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InvalidInputError(f"{path}: not a NumPy .npz archive ({reason})") from None
    what = f"{path}: not a webviz trajectory archive"
    required = ("t", "pos", "vel", "acc", "jerk", "q", "axis_names", "joint_names")
    missing = [k for k in required if k not in arrays]
    if missing:
        raise InvalidInputError(f"{what} (no array {missing[0]!r})")
    for key in ("axis_names", "joint_names"):
        if arrays[key].dtype.kind != "U" or arrays[key].ndim != 1:
            raise InvalidInputError(f"{what} ({key} must be a list of strings)")
    t = arrays["t"]
    if t.dtype.kind not in "iuf" or t.ndim != 1 or len(t) < 2:
        raise InvalidInputError(f"{what} (t must be at least 2 times)")
    shapes = {
        **{k: (len(t), len(arrays["axis_names"])) for k in ("pos", "vel", "acc", "jerk")},
        **{k: (len(t), len(arrays["joint_names"])) for k in ("q", "q_vel", "q_acc", "q_jerk")},
        "tool": (len(t), 3),
    }
    for key, shape in shapes.items():
        if key not in arrays:
            continue
        a = arrays[key]
        if a.dtype.kind not in "iuf" or a.shape != shape:
            raise InvalidInputError(
                f"{what} ({key} is {a.dtype.name} {a.shape}, expected float {shape})"
            )
        arrays[key] = a.astype(float, copy=False)
    arrays["t"] = t.astype(float, copy=False)
    meta = {}
    if "sidecar" in arrays:
        try:
            meta = json.loads(arrays.pop("sidecar").item())
        except ValueError as exc:
            raise InvalidInputError(f"{path}: unreadable sidecar ({exc})") from None
        if not isinstance(meta, dict):
            raise InvalidInputError(f"{path}: unreadable sidecar (not a JSON object)")
    return arrays, meta


def read_npz(path: str | Path) -> Trajectory:
    """A Trajectory from a .npz written by webviz: equal to the written one (samples,
    metadata, the joints' derivatives and the tool positions, bit for bit); no law."""
    arrays, meta = load_npz(path)
    axes = tuple(str(n) for n in arrays["axis_names"])
    joints = tuple(str(n) for n in arrays["joint_names"])
    space = meta.get("space", "task" if axes == TASK_AXES else "joint")
    nan = np.full(arrays["q"].shape, np.nan)
    return _from_file(
        meta,
        arrays["t"],
        [arrays[k] for k in ("pos", "vel", "acc", "jerk")],
        axes,
        space,
        joints,
        arrays["q"],
        [arrays.get(k, nan) for k in ("q_vel", "q_acc", "q_jerk")],
        arrays.get("tool"),
    )


# ----------------------------------------------------------------------------- waypoints


def _read_text(path: Path, limit: int | None = MAX_WAYPOINT_BYTES) -> str:
    if not path.exists():
        raise InvalidInputError(f"{path} does not exist")
    if not path.is_file():
        raise InvalidInputError(f"{path} is not a file")
    size = path.stat().st_size
    if limit is not None and size > limit:
        raise InvalidInputError(
            f"{path} is {size:,} bytes; waypoint files are at most {limit:,} bytes"
        )
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"cannot read {path}: {exc}") from exc


def read_waypoints(path: str | Path, arm=None) -> tuple[np.ndarray, str]:
    """(waypoints (K, D), kind) from a YAML, JSON or CSV waypoint file ('position' or 'joint').

    Joint waypoints may name their columns: a CSV header of joint names, or ``joint_names:``
    beside ``joints:`` in YAML/JSON. With ``arm`` given, named columns must be its joints (in
    any order: they come back in the arm's chain order), and a name it does not have is an
    error naming it.
    """
    path = Path(path)
    return parse_waypoints(_read_text(path), path.name, arm)


def parse_waypoints(text: str | bytes, name: str, arm=None) -> tuple[np.ndarray, str]:
    """Parse waypoint file contents; ``name`` (its file name) picks the format by extension
    (see ``read_waypoints``)."""
    if isinstance(text, bytes):
        if len(text) > MAX_WAYPOINT_BYTES:
            raise InvalidInputError(
                f"{name} is {len(text):,} bytes; waypoint files are at "
                f"most {MAX_WAYPOINT_BYTES:,} bytes"
            )
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError:
            raise InvalidInputError(f"{name} is not a UTF-8 text file") from None
    suffix = Path(name).suffix.lower()
    if suffix == ".csv":
        rows, kind, columns = _parse_csv(text, name)
    elif suffix in (".yml", ".yaml", ".json"):
        rows, kind, columns = _parse_mapping(text, name, suffix)
    else:
        raise InvalidInputError(
            f"{name}: unknown waypoint format {suffix or '(none)'!r}; use .yml/.yaml, .json or .csv"
        )
    bad = first_non_number(rows)
    if bad is not None and len(bad[0]) == 2:  # YAML true is not 1.0, "0.2" is not 0.2
        (k, j), item = bad
        raise InvalidInputError(f"{name}: waypoint {k + 1} value {j + 1} is {item!r}, not a number")
    try:
        W = np.array(rows, dtype=float) if bad is None else None
    except (TypeError, ValueError):
        W = None
    if W is None:
        raise InvalidInputError(
            f"{name}: every waypoint must be a list of numbers, all of the same length"
        )
    if W.ndim != 2:
        raise InvalidInputError(
            f"{name}: every waypoint must be a list of numbers, all of the same length"
        )
    if len(W) > MAX_WAYPOINTS:
        raise InvalidInputError(f"{name}: {len(W)} waypoints; at most {MAX_WAYPOINTS}")
    if len(W) < 2:
        raise InvalidInputError(f"{name}: need at least 2 waypoints, found {len(W)}")
    bad = ~np.isfinite(W)
    if bad.any():
        k, j = np.argwhere(bad)[0]
        raise InvalidInputError(
            f"{name}: waypoint {k + 1} value {j + 1} is {W[k, j]}, not a number"
        )
    if kind == "joint" and columns is not None and arm is not None:
        W = W[:, _joint_order(columns, arm, name)]
    return W, kind


def _joint_order(columns: list[str], arm, name: str) -> list[int]:
    """Where each of the arm's joints is among the named columns."""
    known = set(arm.joint_names)
    for c in columns:
        if c not in known:
            raise InvalidInputError(
                f"{name}: column {c!r} is not a joint of {arm.name} (its "
                f"joints: {', '.join(arm.joint_names)})"
            )
    if len(set(columns)) != len(columns):
        twice = next(c for c in columns if columns.count(c) > 1)
        raise InvalidInputError(f"{name}: joint {twice!r} has two columns")
    missing = [j for j in arm.joint_names if j not in columns]
    if missing:
        raise InvalidInputError(f"{name}: no column for joint {missing[0]!r} of {arm.name}")
    return [columns.index(j) for j in arm.joint_names]


def _parse_mapping(text: str, name: str, suffix: str):
    if suffix == ".json":
        try:
            doc = json.loads(text)
        except ValueError as exc:
            raise InvalidInputError(f"{name}: not valid JSON ({exc})") from None
    else:
        import yaml

        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise InvalidInputError(
                f"{name}: not valid YAML ({str(exc).splitlines()[0]})"
            ) from None
    if not isinstance(doc, dict):
        raise InvalidInputError(f"{name}: expected a mapping with 'points' or 'joints'")
    keys = [k for k in ("points", "joints") if k in doc]
    if len(keys) != 1:
        raise InvalidInputError(
            f"{name}: give exactly one of 'points' (tool positions, m) or "
            "'joints' (joint angles, rad)"
        )
    rows = doc[keys[0]]
    if not isinstance(rows, list):
        raise InvalidInputError(f"{name}: '{keys[0]}' must be a list of waypoints")
    columns = doc.get("joint_names")
    if columns is not None:
        if (
            keys[0] != "joints"
            or not isinstance(columns, list)
            or not all(isinstance(c, str) for c in columns)
        ):
            raise InvalidInputError(
                f"{name}: 'joint_names' must be a list of names, beside 'joints'"
            )
        if rows and isinstance(rows[0], list) and len(rows[0]) != len(columns):
            raise InvalidInputError(
                f"{name}: {len(columns)} joint_names, but waypoint 1 has {len(rows[0])} values"
            )
    return rows, "position" if keys[0] == "points" else "joint", columns


def _parse_csv(text: str, name: str):
    reader = list(csv.reader(io.StringIO(text)))
    reader = [r for r in reader if any(c.strip() for c in r)]
    if not reader:
        raise InvalidInputError(f"{name} is empty")
    header = [h.strip() for h in reader[0]]
    if all(is_number(h) for h in header):
        raise InvalidInputError(f"{name}: the first row must be a header (x,y,z or joint names)")
    kind = "position" if [h.lower() for h in header] == ["x", "y", "z"] else "joint"
    columns = header if kind == "joint" else None
    rows = []
    for i, r in enumerate(reader[1:], start=2):
        if len(r) != len(header):
            raise InvalidInputError(
                f"{name}: line {i} has {len(r)} values, the header has {len(header)}"
            )
        try:
            rows.append([float(v) for v in r])
        except ValueError:
            raise InvalidInputError(
                f"{name}: line {i} holds a value that is not a number"
            ) from None
    return rows, kind, columns


def waypoints_text(W, kind: str, joint_names=None) -> str:
    """A YAML waypoint file (readable by ``read_waypoints``) for waypoints of this kind (joint
    waypoints with their ``joint_names`` when given)."""
    key = "points" if kind == "position" else "joints"
    unit = "tool positions, m" if kind == "position" else "joint values, rad or m"
    rows = ",\n  ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in W)
    names = (
        ""
        if kind == "position" or joint_names is None
        else "joint_names: [" + ", ".join(json.dumps(n) for n in joint_names) + "]\n"
    )
    return f"# webviz waypoints ({unit})\n{names}{key}: [\n  {rows}]\n"


def is_number(text: str) -> bool:
    """Whether a CSV cell reads as a number (a header row holds none)."""
    try:
        float(text)
    except ValueError:
        return False
    return True
