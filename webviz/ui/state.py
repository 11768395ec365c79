"""One tab's state and what a user can do to it, without viser: the robot, the waypoints and
the selected one, the arm's configuration, the playback clock, the last outcome. The session
(``webviz.ui.session``) turns widget events into these actions and their results into widgets;
tests drive them directly."""

from __future__ import annotations

import numpy as np

from ..arm import Arm
from ..errors import WebvizError
from ..files import parse_waypoints, waypoints_text
from ..kinematics import fk
from . import model

EDITS = ("Up", "Down", "Delete", "Clear all")


class State:
    """Everything one tab holds (guarded by the session's lock)."""

    def __init__(self, arm: Arm):
        self.set_arm(arm)

    def set_arm(self, arm: Arm) -> None:
        """A new robot: its start pose, default waypoints and limits; no outcome yet."""
        self.arm = arm
        self.q = model.start_pose(arm)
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

    def add(self, p) -> None:
        self.waypoints.append(np.asarray(p, dtype=float).copy())
        self.selected = len(self.waypoints) - 1

    def move(self, i: int, p) -> bool:
        if i >= len(self.waypoints):
            return False
        self.waypoints[i] = np.asarray(p, dtype=float).copy()
        self.selected = i
        return True

    def edit(self, action: str) -> None:
        n, i = len(self.waypoints), self.selected
        w = self.waypoints
        if action == "Clear all":
            self.waypoints = []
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

    def flags(self) -> np.ndarray:
        """Per waypoint: reachable (see ``model.reachable``)."""
        return (
            model.reachable(self.arm, np.array(self.waypoints), self.q)
            if self.waypoints
            else np.zeros(0, dtype=bool)
        )

    def load(self, name: str, content: bytes) -> None:
        """Waypoints from an uploaded file (size-capped by ``parse_waypoints``): tool
        positions, or joint values (named after the robot's joints, or one column per joint
        in chain order), which become tool positions by FK. Raises WebvizError."""
        W, kind = parse_waypoints(content, name, self.arm)
        if kind == "joint":
            if W.shape[1] != self.arm.dof:
                raise WebvizError(f"{name}: joints need {self.arm.dof} columns, got {W.shape[1]}")
            W = fk(self.arm, W)[:, :3, 3]
        elif W.shape[1] != 3:
            raise WebvizError(f"{name}: points need 3 columns (x, y, z), got {W.shape[1]}")
        self.waypoints = [np.array(p) for p in W]
        self.selected = 0

    def waypoint_file(self) -> bytes:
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
