"""File formats: trajectory CSV + JSON sidecar, and waypoint files (YAML, JSON, CSV).

Trajectory CSV: a header row, then one row per sample. Columns: ``t``; the positions, named
after the axes (joint names, or ``x, y, z``); ``<axis>_vel``, ``<axis>_acc``, ``<axis>_jerk``;
then joint-space files carry the tool position ``ee_x, ee_y, ee_z`` and task-space files the
joint angles (joint names). Floats are written in their shortest exact form (``repr``), so
reading gives back the same numbers and the same input gives byte-identical files.

The JSON sidecar beside it (same name, ``.json``) holds what produced it: method, space, via,
limits, the waypoints in the planned space, duration, samples, options and webviz's version;
``plan_arguments`` in it reproduce the file with ``webviz.plan``.

Waypoint files: YAML or JSON with ``points: [[x, y, z], ...]`` (tool positions, m; the seed's
``waypoints.yml``) or ``joints: [[q1, ..., q5], ...]`` (rad); or CSV with a header row
(``x,y,z`` or the joint names). Waypoint files above ``MAX_WAYPOINT_BYTES`` are refused.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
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
    payloads = [(path, csv_bytes(traj)), (side, sidecar_bytes(traj))]
    temps = []
    try:
        for target, data in payloads:
            fd, tmp = tempfile.mkstemp(
                dir=target.parent if str(target.parent) else ".",
                prefix=f".{target.name}.",
                suffix=".tmp",
            )
            temps.append(tmp)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        for (target, _), tmp in zip(payloads, temps):
            os.replace(tmp, target)
    except OSError as exc:
        for tmp in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise InvalidInputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    return path, side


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
        q_vel=frozen(qd),
        q_acc=frozen(qdd),
        q_jerk=frozen(qddd),
        options=meta.get("options", {}),
        tool_positions=None if tool is None else frozen(tool),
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
        raise InvalidInputError(f"{name}: waypoint {k} value {j} is {item!r}, not a number")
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
        raise InvalidInputError(f"{name}: waypoint {k} value {j} is {W[k, j]}, not a number")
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
                f"{name}: {len(columns)} joint_names, but waypoint 0 has {len(rows[0])} values"
            )
    return rows, "position" if keys[0] == "points" else "joint", columns


def _parse_csv(text: str, name: str):
    reader = list(csv.reader(io.StringIO(text)))
    reader = [r for r in reader if any(c.strip() for c in r)]
    if not reader:
        raise InvalidInputError(f"{name} is empty")
    header = [h.strip() for h in reader[0]]
    if all(_is_number(h) for h in header):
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


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
