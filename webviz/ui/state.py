"""One tab's state and what a user can do to it, without viser: the robot, the waypoints and
the selected one, their undo history, the arm's configuration, the playback clock, the last
outcome. The session (``webviz.ui.session``) turns widget events into these actions and their
results into widgets; tests drive them directly.

The waypoints are all of one kind (``State.kind``): tool positions (m, K x 3), or joint values
(rad; m for prismatic joints; K x dof) as a joint-angle file gives them. A joint set stays
joint-valued whatever is done to it: a drag or a click solves the IK near a waypoint's own
joints, a typed entry gives joint values. Every edit is one step of a bounded undo history.
"""

from __future__ import annotations

import csv
import io
import math
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..arm import Arm
from ..display import joint_scales, joint_units
from ..errors import WebvizError
from ..files import is_number, parse_waypoints, waypoints_text
from ..kinematics import fk, ik, ik_numeric, tool_pose, tool_target
from ..robot_arm5 import pitch_grid_ik
from . import model

EDITS = ("Up", "Down", "Delete", "Clear all")
UNDO_STEPS = 100  # the most edits a tab can undo


@dataclass(frozen=True)
class View:
    """What the Waypoints tab shows: the list (column titles, one row of display numbers and
    a note per waypoint), the selected one, its entry fields and the undo buttons."""

    columns: tuple[str, ...]
    rows: tuple[tuple[float, ...], ...]
    notes: tuple[str, ...]  # per waypoint: "" when fine, else what is wrong
    decimals: int
    selected: int
    fields: tuple[str, ...]  # the entry's labels
    texts: tuple[str, ...]  # the selected waypoint's values, as the entry shows them
    can_undo: bool
    can_redo: bool


def _text(value: float) -> str:
    """A display number as the entry shows it: 3 decimals at most, no trailing zeros."""
    out = f"{value + 0.0:.3f}".rstrip("0").rstrip(".")
    return "0" if out in ("-0", "") else out


def _mm(p) -> str:
    return "(" + ", ".join(_text(1000.0 * v) for v in p) + ") mm"


def solve_near(arm: Arm, p, q_ref, *, restarts: int = 10, any_pitch: bool = False):
    """Joints that put the tool at position p (m), nearest q_ref, or None. The seed's family:
    the analytic IK at q_ref's approach pitch and roll (with ``any_pitch``, then at any pitch);
    any other arm: numerical IK from q_ref toward q_ref's tool orientation."""
    q_ref = np.asarray(q_ref, dtype=float)
    T = fk(arm, q_ref)
    T[:3, 3] = np.asarray(p, dtype=float)
    if arm.family is None:
        r = ik_numeric(arm, T, q0=q_ref, restarts=restarts)
        return np.array(r.q) if r.converged else None
    target = tool_target(T)
    sols = ik(arm, tool_pose(*target))
    if len(sols) == 0 and any_pitch:
        _, S = pitch_grid_ik(arm, T[None, :3, 3], float(target.roll))
        sols = S.reshape(-1, arm.dof)
        sols = sols[~np.isnan(sols[:, 0])]
    if len(sols) == 0:
        return None
    d = np.abs((sols - q_ref + np.pi) % (2 * np.pi) - np.pi).sum(axis=1)
    return np.array(sols[int(np.argmin(d))])


def _header_problem(name: str, content: bytes, arm: Arm) -> str | None:
    """For a CSV whose header is neither x,y,z nor the robot's joint names: a message listing
    the headers webviz reads (None for any other file, or a header that is fine)."""
    if Path(name).suffix.lower() != ".csv":
        return None
    try:
        rows = list(csv.reader(io.StringIO(content.decode("utf-8"))))
    except (UnicodeDecodeError, csv.Error):
        return None
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        return None
    header = [h.strip() for h in rows[0]]
    accepted = (
        f"x,y,z (tool positions, m) or the joint names of {arm.name} in any order: "
        f"{','.join(arm.joint_names)} (joint values, rad; m for prismatic joints)"
    )
    if all(is_number(h) for h in header):
        return f"{name}: the first row must be a header: {accepted}"
    if [h.lower() for h in header] == ["x", "y", "z"] or set(header) <= set(arm.joint_names):
        return None
    return f"{name}: the header {','.join(header)!r} is not one webviz reads; use {accepted}"


class State:
    """Everything one tab holds (guarded by the session's lock)."""

    def __init__(self, arm: Arm):
        self.set_arm(arm)

    def set_arm(self, arm: Arm) -> None:
        """A new robot: its start pose, default waypoints and limits; no outcome yet; no
        undo history."""
        self.arm = arm
        self.q = model.start_pose(arm)
        self.shown = self.q.copy()  # the joints the arm is drawn at (playback moves it)
        self.stale = ""  # why the controls have no plan ("": the outcome is current)
        self.waypoints: list[np.ndarray] = model.default_waypoints(arm, self.q)
        self.kind = "position"  # the waypoints are tool positions (m), or "joint" values
        self.selected = 0
        self.outcome: model.Outcome | None = None
        self.compared: list = []
        self.play_t = 0.0
        self.playing = False
        self.limits = {s: model.default_limits(arm, s) for s in ("joint", "task")}
        self.space = "joint"
        tool = fk(arm, self.q)[:3, 3]
        self.size = max(0.3, 2.0 * float(np.linalg.norm(tool)))  # about the arm's reach, m
        self._undo: list[tuple] = []  # snapshots before each edit, oldest first
        self._redo: list[tuple] = []
        self._drag: tuple | None = None  # the snapshot from before the drag under way

    # -- undo history -------------------------------------------------------------------

    def _snapshot(self) -> tuple:
        return self.kind, [w.copy() for w in self.waypoints], self.selected

    def _restore(self, snap: tuple) -> None:
        self.kind, waypoints, self.selected = snap
        self.waypoints = [w.copy() for w in waypoints]

    def _differs(self, snap: tuple) -> bool:
        kind, waypoints, _ = snap
        return (
            kind != self.kind
            or len(waypoints) != len(self.waypoints)
            or any(not np.array_equal(a, b) for a, b in zip(waypoints, self.waypoints))
        )

    def _push(self, snap: tuple) -> None:
        self._undo.append(snap)
        del self._undo[:-UNDO_STEPS]
        self._redo.clear()

    def _end_drag(self) -> None:
        """Close the drag under way: it is one step, if it changed anything."""
        if self._drag is not None and self._differs(self._drag):
            self._push(self._drag)
        self._drag = None

    @contextmanager
    def _step(self):
        """One undoable edit: the state before it goes on the undo stack if it changed."""
        self._end_drag()
        before = self._snapshot()
        yield
        if not self.waypoints:
            self.kind = "position"  # an empty set takes clicks: tool positions
        if self._differs(before):
            self._push(before)

    @property
    def can_undo(self) -> bool:
        return bool(self._undo) or (self._drag is not None and self._differs(self._drag))

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def undo(self) -> bool:
        """Back one edit (False: nothing to undo)."""
        self._end_drag()
        if not self._undo:
            return False
        self._redo.append(self._snapshot())
        self._restore(self._undo.pop())
        return True

    def redo(self) -> bool:
        """Forward one undone edit (False: nothing to redo)."""
        self._end_drag()
        if not self._redo:
            return False
        self._undo.append(self._snapshot())
        self._restore(self._redo.pop())
        return True

    # -- waypoints ----------------------------------------------------------------------

    def click_point(self, origin, direction, height: float) -> np.ndarray | None:
        """Where a click's ray meets the plane z = height (None: it never does). A point
        further from the base than about twice the arm's reach (at least 1 m) is refused."""
        o, d = np.asarray(origin, float), np.asarray(direction, float)
        if abs(d[2]) < 1e-9:
            return None
        s = (height - o[2]) / d[2]
        if s <= 0:
            return None
        p = o + s * d
        far = max(1.0, self.size)
        if np.hypot(p[0], p[1]) > far:
            raise WebvizError(f"click closer to the arm (within {far:.1f} m of its base)")
        return p

    def positions(self) -> np.ndarray:
        """The waypoints' tool positions (K, 3), m (joint waypoints by FK)."""
        if not self.waypoints:
            return np.zeros((0, 3))
        W = np.array(self.waypoints)
        return fk(self.arm, W)[:, :3, 3] if self.kind == "joint" else W

    def add(self, p) -> None:
        """A waypoint at tool position p (m), after the last. To a joint set: the IK nearest
        the last waypoint's joints (WebvizError naming the point when there is none)."""
        p = np.asarray(p, dtype=float)
        if self.kind == "joint":
            q_ref = self.waypoints[-1] if self.waypoints else self.q
            q = solve_near(self.arm, p, q_ref, any_pitch=True)
            if q is None:
                raise WebvizError(
                    f"{_mm(p)} is out of reach of {self.arm.name} near waypoint "
                    f"{len(self.waypoints)}'s joints: not added"
                )
            p = q
        with self._step():
            self.waypoints.append(p.copy())
            self.selected = len(self.waypoints) - 1

    def add_configuration(self, q) -> None:
        """A waypoint where the arm is at joints q: its tool position, or q in a joint set."""
        q = np.asarray(q, dtype=float)
        with self._step():
            self.waypoints.append(q.copy() if self.kind == "joint" else fk(self.arm, q)[:3, 3])
            self.selected = len(self.waypoints) - 1

    def drag(self, i: int, p, phase: str) -> bool:
        """Waypoint i's gizmo is at tool position p (m) in a drag's ``phase`` (start, update,
        end); the whole drag is one undo step. A joint waypoint follows by the IK nearest its
        own joints; where there is none it stays, and at the end that raises WebvizError.
        Returns whether the waypoint moved."""
        if i >= len(self.waypoints):
            return False
        if self._drag is None:
            self._drag = self._snapshot()
        end = phase == "end"
        try:
            if phase == "start":  # the gizmo has not moved yet
                return False
            p = np.asarray(p, dtype=float)
            if self.kind == "joint":
                q = solve_near(self.arm, p, self.waypoints[i], restarts=10 if end else 0)
                if q is None:
                    if end:
                        raise WebvizError(
                            f"waypoint {i + 1} cannot reach {_mm(p)} with its joints' tool "
                            "orientation within the joint limits: it keeps its joints"
                        )
                    return False
                p = q
            self.waypoints[i] = p.copy()
            self.selected = i
            return True
        finally:
            if end:
                self._end_drag()

    def edit(self, action: str) -> None:
        with self._step():
            n, i = len(self.waypoints), self.selected
            w = self.waypoints
            if action == "Clear all":
                self.waypoints = []
                self.selected = 0
            elif n == 0:
                return
            elif action == "Delete":
                del w[i]
                self.selected = max(0, min(i, len(w) - 1))
            elif action == "Up" and i > 0:
                w[i - 1], w[i] = w[i], w[i - 1]
                self.selected = i - 1
            elif action == "Down" and i < n - 1:
                w[i + 1], w[i] = w[i], w[i + 1]
                self.selected = i + 1

    def select(self, value: str) -> None:
        if value.isdigit() and 0 < int(value) <= len(self.waypoints):
            self.selected = int(value) - 1

    # -- the selected waypoint, typed -----------------------------------------------------

    def _axes(self) -> list[tuple[str, str, float]]:
        """Per entry field: name, display unit, display units per SI unit."""
        if self.kind == "joint":
            units, k = joint_units(self.arm), joint_scales(self.arm)
            return [(n, u, float(s)) for n, u, s in zip(self.arm.joint_names, units, k)]
        return [(a, "mm", 1000.0) for a in ("x", "y", "z")]

    def entry_fields(self) -> tuple[str, ...]:
        return tuple(f"{n} ({u})" for n, u, _ in self._axes())

    def entry_texts(self) -> tuple[str, ...]:
        """The selected waypoint in display units (mm, deg), as the entry shows it."""
        if not self.waypoints:
            return tuple("" for _ in self._axes())
        w = self.waypoints[self.selected]
        return tuple(_text(v * s) for v, (_, _, s) in zip(w, self._axes()))

    def enter(self, texts) -> bool:
        """Set the selected waypoint from the entry's texts (display units; any float
        notation, 2e2 too). A text left as shown keeps its exact value. Refused with a
        WebvizError naming the waypoint, the value and the limit: a text that is not a finite
        number, a joint value outside its range, a position the arm cannot reach. Returns
        whether anything changed."""
        if not self.waypoints:
            raise WebvizError("no waypoint to set: add one first")
        i, axes = self.selected, self._axes()
        old, shown = self.waypoints[i], self.entry_texts()
        if len(texts) != len(axes):
            raise WebvizError(f"waypoint {i + 1} takes {len(axes)} values, got {len(texts)}")
        new = old.copy()
        for j, (text, (name, unit, k)) in enumerate(zip(texts, axes)):
            text = str(text).strip()
            if text == shown[j]:
                continue
            try:
                value = float(text)
            except ValueError:
                raise WebvizError(
                    f"waypoint {i + 1}: {name} = {text!r} is not a number (in {unit}, e.g. 150 "
                    "or 1.5e2)"
                ) from None
            if not math.isfinite(value):
                raise WebvizError(f"waypoint {i + 1}: {name} = {text} is not a finite number")
            new[j] = value / k
        if self.kind == "joint":
            lo, hi = self.arm.limits[:, 0], self.arm.limits[:, 1]
            for j, (name, unit, k) in enumerate(axes):
                if not lo[j] <= new[j] <= hi[j]:
                    raise WebvizError(
                        f"waypoint {i + 1}: {name} = {_text(new[j] * k)} {unit} is outside its "
                        f"range [{_text(lo[j] * k)}, {_text(hi[j] * k)}] {unit}"
                    )
        elif not model.reachable(self.arm, new[None], self.q)[0]:
            raise WebvizError(f"waypoint {i + 1}: {self._why_not(new)}")
        with self._step():
            self.waypoints[i] = new
        return not np.array_equal(new, old)

    def _why_not(self, p: np.ndarray) -> str:
        """Why the arm cannot reach tool position p (m), with the limit it breaks."""
        arm = self.arm
        if arm.family is not None:
            shoulder = np.array([0.0, 0.0, arm.family.lengths[0]])
            dist = float(np.linalg.norm(p - shoulder))
            if dist > arm.family.reach:
                return (
                    f"{_mm(p)} is {_text(1000 * dist)} mm from the shoulder, beyond the arm's "
                    f"reach of {_text(1000 * arm.family.reach)} mm"
                )
            return f"{_mm(p)} is unreachable at any approach pitch within the joint limits"
        T = fk(arm, self.q)
        T[:3, 3] = p
        r = ik_numeric(arm, T, q0=self.q, restarts=20)
        return (
            f"{_mm(p)} is unreachable with the tool's orientation within the joint limits "
            f"(the nearest found is {_text(1000 * r.position_error)} mm away)"
        )

    # -- what the tab shows ---------------------------------------------------------------

    def notes(self) -> list[str]:
        """Per waypoint, what is wrong with it ("" when nothing): a tool position the arm
        cannot reach (see ``model.reachable``), a joint value outside its range."""
        if not self.waypoints:
            return []
        W = np.array(self.waypoints)
        if self.kind == "joint":
            lo, hi = self.arm.limits[:, 0], self.arm.limits[:, 1]
            out = []
            for w in W:
                bad = [n for n, v, a, b in zip(self.arm.joint_names, w, lo, hi) if not a <= v <= b]
                out.append(f"{bad[0]} outside its range" if bad else "")
            return out
        return ["" if ok else "unreachable" for ok in model.reachable(self.arm, W, self.q)]

    def flags(self) -> np.ndarray:
        """Per waypoint: fine (reachable, within the joint ranges)."""
        return np.array([not n for n in self.notes()], dtype=bool)

    def view(self, notes=None) -> View:
        notes = self.notes() if notes is None else notes
        if self.kind == "joint":
            k = joint_scales(self.arm)
            columns = tuple(f"{n} ({u})" for n, u, _ in self._axes())
            decimals = 2
        else:
            k, columns, decimals = np.ones(3), ("x (m)", "y (m)", "z (m)"), 3
        return View(
            columns=columns,
            rows=tuple(tuple(float(v) for v in w * k) for w in self.waypoints),
            notes=tuple(notes),
            decimals=decimals,
            selected=self.selected,
            fields=self.entry_fields(),
            texts=self.entry_texts(),
            can_undo=self.can_undo,
            can_redo=self.can_redo,
        )

    # -- files ----------------------------------------------------------------------------

    def load(self, name: str, content: bytes) -> str:
        """Waypoints from an uploaded file (size-capped by ``parse_waypoints``): tool
        positions, or joint values (named after the robot's joints, or one column per joint
        in chain order), kept as they are. One undoable edit. Returns what was loaded, in
        words; raises WebvizError."""
        try:
            W, kind = parse_waypoints(content, name, self.arm)
        except WebvizError as exc:
            better = _header_problem(name, content, self.arm)
            if better is None:
                raise
            raise WebvizError(better) from exc
        if kind == "joint" and W.shape[1] != self.arm.dof:
            raise WebvizError(
                f"{name}: joints need {self.arm.dof} columns (one per joint of {self.arm.name}: "
                f"{', '.join(self.arm.joint_names)}), got {W.shape[1]}"
            )
        if kind == "position" and W.shape[1] != 3:
            raise WebvizError(f"{name}: points need 3 columns (x, y, z), got {W.shape[1]}")
        with self._step():
            self.kind = kind
            self.waypoints = [np.array(w) for w in W]
            self.selected = 0
        what = "joint waypoints" if kind == "joint" else "tool positions"
        return f"{len(W)} {what} from {name}"

    def waypoint_file(self) -> bytes:
        """The waypoints as a YAML file: ``points`` (m), or ``joints`` with ``joint_names``."""
        if self.kind == "joint":
            W = np.array(self.waypoints).reshape(-1, self.arm.dof)
            return waypoints_text(W, "joint", self.arm.joint_names).encode()
        return waypoints_text(np.array(self.waypoints).reshape(-1, 3), "position").encode()

    # -- playback -----------------------------------------------------------------------

    def sample_at(self, t: float) -> int:
        traj = self.outcome.traj
        return int(np.clip(np.searchsorted(traj.t, t), 0, traj.samples - 1))

    def advance(self, dt: float, speed: float, loop: bool) -> bool:
        """Move the clock on; False when it stopped at the end."""
        T = self.outcome.traj.duration
        self.play_t += dt * speed
        if self.play_t > T:
            if loop:
                self.play_t %= T
            else:
                self.play_t, self.playing = T, False
                return False
        return True
