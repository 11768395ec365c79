"""The Arm tab: the robot picker, one slider per joint (degrees; prismatic joints in mm), the
tool's pose, jogging, the IK gizmo."""

from __future__ import annotations

import math

import numpy as np

from ... import robots
from ...display import joint_scales, joint_units
from .. import model

JOG = ("x-", "x+", "y-", "y+", "z-", "z+")


def robot_choices(arm) -> tuple[str, ...]:
    """The picker's options: the robots installed by name (``webviz.robots.names()``: webviz's
    arm first), and the running one when it came from a URDF path."""
    out = list(robots.names())
    if current_choice(arm) not in out:
        out.append(current_choice(arm))
    return tuple(out)


def current_choice(arm) -> str:
    for name in robots.names():
        path, _, _ = robots.resolve(name)
        if path.resolve() == arm.urdf_path:
            return name
    return f"{arm.name} ({arm.urdf_path.name})"


class ArmPanel:
    def __init__(self, gui, session, tab):
        self.gui, self.session = gui, session
        arm = session.state.arm
        with tab:
            self.robot = gui.add_dropdown(
                "Robot",
                robot_choices(arm),
                initial_value=current_choice(arm),
                hint="the installed robots (pip install '.[robots]'); switching starts afresh",
            )
            self.about = gui.add_markdown("")
            self.folder = gui.add_folder("Joints")
            self.pose = gui.add_markdown("")
            jog = gui.add_button_group("Jog tool 1 cm", JOG)
            jog.on_click(lambda e: session.jog(e.target.value))
            self.ik = gui.add_checkbox("IK target gizmo", False)
            self.numeric = gui.add_checkbox("Numerical IK", False)
            self.branch = gui.add_dropdown("IK solution", ("nearest",), initial_value="nearest")
            self.ik_note = gui.add_markdown("")
            self.use = gui.add_button("Add the tool position as a waypoint")
        self.joints: list = []
        self.build_joints(arm)
        self.robot.on_update(lambda _: session.quiet or session.switch_robot(self.robot.value))
        self.ik.on_update(lambda _: session.on_ik_toggle())
        self.numeric.on_update(lambda _: session.solve_ik())
        self.branch.on_update(lambda _: session.quiet or session.solve_ik())
        self.use.on_click(lambda _: session.use_tool_position())

    def build_joints(self, arm) -> None:
        """One slider per joint of ``arm`` (replacing the last robot's)."""
        for s in self.joints:
            s.remove()
        self.joints = []
        self.scales = joint_scales(arm)
        with self.folder:
            units = joint_units(arm)
            for name, (lo, hi), k, unit in zip(arm.joint_names, arm.limits, self.scales, units):
                if not np.isfinite(lo):  # a continuous joint: one turn either way
                    lo, hi = -2 * math.pi, 2 * math.pi
                lo, hi = round(lo * k, 2), round(hi * k, 2)
                s = self.gui.add_slider(f"{name} ({unit})", lo, hi, 0.1, min(max(0.0, lo), hi))
                s.on_update(lambda _: self.session.quiet or self.session.on_joint_sliders())
                self.joints.append(s)
        kinds = ", ".join(
            f"{arm.kinds.count(k)} {k}"
            for k in ("revolute", "continuous", "prismatic")
            if arm.kinds.count(k)
        )
        ik = "analytic and numerical IK" if arm.family is not None else "numerical IK"
        self.about.content = (
            f"**{arm.name}**: {arm.dof} joints ({kinds}), tool `{arm.tool_link}`; {ik}."
        )
        self.numeric.visible = arm.family is not None
        self.branch.visible = arm.family is not None

    def joint_values(self) -> np.ndarray:
        return np.array([s.value for s in self.joints]) / self.scales

    def joint_values_checked(self) -> tuple[np.ndarray, str]:
        """The sliders' configuration, each value brought within its slider's range (a value
        typed past it is set back to the nearest end); and what was refused ("" if nothing)."""
        refused = []
        with self.session.silently():
            for s in self.joints:
                v = float(s.value)
                if not (s.min <= v <= s.max):  # (NaN too)
                    near = s.min if not v > s.min else s.max
                    refused.append(f"{s.label} = {v:g} is outside {s.min:g} .. {s.max:g}")
                    s.value = near
        return self.joint_values(), "; ".join(refused) + (
            "; set to the nearest end" if refused else ""
        )

    def set_joints(self, q) -> None:
        for s, v, k in zip(self.joints, q, self.scales):
            s.value = float(np.clip(round(v * k, 2), s.min, s.max))

    def show_pose(self, arm, q) -> None:
        T = model.fk(arm, q)
        p = T[:3, 3]
        text = f"Tool: ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m"
        if arm.family is not None:
            target = model.tool_target(T)
            text += (
                f", pitch {math.degrees(float(target.pitch)):.1f} deg, roll "
                f"{math.degrees(float(target.roll)):.1f} deg"
            )
        else:
            z = T[:3, 2]
            text += f", tool z axis ({z[0]:.2f}, {z[1]:.2f}, {z[2]:.2f})"
        self.pose.content = text

    def show_solutions(self, sols) -> str:
        """List the solutions in the dropdown; returns the choice kept."""
        labels = ("nearest",) + tuple(
            f"{i + 1}: " + ", ".join(f"{math.degrees(v):.0f}" for v in s)
            for i, s in enumerate(sols)
        )
        keep = self.branch.value if self.branch.value in labels else "nearest"
        self.branch.options = labels
        self.branch.value = keep
        return keep
