"""The one place that knows robots differ: what the planner asks of a robot (joint waypoints
from tool positions, the joints' range and the ground along a joint-space motion, the joints
along a task-space motion) is answered by the seed family's closed forms when the arm is one
of that family (``webviz.robot_arm5``), else by the methods for any serial chain
(``webviz.robot_chain``). Both modules offer the same functions: ``joint_waypoints``,
``joint_space``, ``task_setup``, ``task_joints`` (whose result has ``peaks``, ``violations``,
``sample`` and ``extra``)."""

from __future__ import annotations

from . import robot_arm5, robot_chain


def of(arm):
    """The module that answers for ``arm``."""
    return robot_arm5 if arm.family is not None else robot_chain
