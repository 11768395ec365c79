"""Planning on any robot: every method in both spaces on real arms and the small test arms,
checked against an independent evaluation (Pinocchio's forward kinematics at many samples)."""

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import webviz
from webviz import chain

DATA = Path(__file__).parent / "data"
ROBOTS = {
    "panda": [0.1, -0.4, 0.2, -2.0, 0.1, 1.8, 0.7],
    "ur5": [0.3, -1.2, 1.4, -1.5, -1.4, 0.2],
    "so100": [0.2, 1.5, -1.5, 0.5, 0.3],
    str(DATA / "arm6_continuous.urdf"): [0.2, 0.4, 0.8, 0.3, 1.2, 0.2],
    str(DATA / "scara4_prismatic.urdf"): [0.3, 0.8, 0.1, 0.2],
}
IDS = ["panda", "ur5", "so100", "continuous", "prismatic"]


@pytest.fixture(scope="module", params=list(ROBOTS.items()), ids=IDS)
def robot(request):
    name, home = request.param
    return webviz.load_arm(name), np.array(home)


class PinFK:
    """Tool poses and the moving frames' heights by Pinocchio."""

    def __init__(self, arm):
        self.model = pin.buildModelFromUrdf(str(arm.urdf_path))
        self.data = self.model.createData()
        self.tool = self.model.getFrameId(arm.tool_link, pin.BODY)
        self.frames = [self.model.getFrameId(n, pin.BODY) for n, _, _ in chain.moving_frames(arm)]
        self.slots = [self.model.joints[self.model.getJointId(n)] for n in arm.joint_names]

    def __call__(self, q):
        cfg = pin.neutral(self.model)
        for j, v in zip(self.slots, q):
            if j.nq == 2:
                cfg[j.idx_q : j.idx_q + 2] = (math.cos(v), math.sin(v))
            else:
                cfg[j.idx_q] = v
        pin.framesForwardKinematics(self.model, self.data, cfg)
        heights = [self.data.oMf[f].translation[2] for f in self.frames]
        return self.data.oMf[self.tool].homogeneous.copy(), np.array(heights)


def _motion(arm, home, rng, space):
    K = int(rng.integers(2, 4))
    lo = np.where(np.isfinite(arm.limits[:, 0]), arm.limits[:, 0], -10.0)
    hi = np.where(np.isfinite(arm.limits[:, 1]), arm.limits[:, 1], 10.0)
    spread = np.where(arm.chain.prismatic, 0.05, 0.35)
    qs = np.clip(home + rng.normal(0.0, 1.0, (K, arm.dof)) * spread, lo, hi)
    W = webviz.fk(arm, qs)[:, :3, 3] if space == "task" and rng.random() < 0.6 else qs
    duration = None if rng.random() < 0.6 else float(rng.uniform(0.3, 2.0))
    return W, dict(
        space=space,
        samples=int(rng.integers(2, 60)),
        duration=duration,
        on_violation="report",
        q_start=home,
    )


def _covered(traj, quantity, axis, when, step):
    return any(
        v.quantity == quantity and v.axis == axis and v.t0 - 2 * step <= when <= v.t1 + 2 * step
        for v in traj.verdict.violations
    )


@pytest.mark.parametrize("space", ["joint", "task"])
def test_every_method_on_every_robot_says_every_excess(robot, space):
    """Seeded random motions near a home configuration, each checked at 20x its samples (at
    least 600) by Pinocchio: the tool follows the plan's path, and every excess of the joint
    range, the joint speed and the ground the dense evaluation finds is one the plan reported."""
    arm, home = robot
    fk = PinFK(arm)
    rng = np.random.default_rng(sum(map(ord, arm.name + space)))
    tally = {"clean": 0, "reported": 0, "refused": 0}
    lo, hi = arm.limits[:, 0], arm.limits[:, 1]
    for case in range(36):
        method = webviz.METHODS[case % len(webviz.METHODS)]
        W, kw = _motion(arm, home, rng, space)
        try:
            traj = webviz.plan(method, W, arm=arm, **kw)
        except webviz.WebvizError as exc:
            assert any(w in str(exc) for w in ("t = ", "waypoints[", "too short")), str(exc)
            tally["refused"] += 1
            continue
        dense = webviz.plan(method, W, arm=arm, **{**kw, "samples": max(600, 20 * kw["samples"])})
        assert dense.duration == traj.duration
        assert [v.describe() for v in dense.verdict.violations] == [
            v.describe() for v in traj.verdict.violations
        ]
        poses, heights = zip(*(fk(q) for q in dense.q))
        poses, heights = np.array(poses), np.array(heights)
        if space == "task":  # the joints hold the tool on the law's path
            np.testing.assert_allclose(poses[:, :3, 3], dense.pos, rtol=0, atol=1e-9)
            if W.shape[1] == 3 and arm.dof >= 6:  # and at its start orientation
                np.testing.assert_allclose(
                    poses[:, :3, :3],
                    poses[:1, :3, :3].repeat(len(poses), axis=0),
                    rtol=0,
                    atol=1e-9,
                )
        t, q = dense.t, dense.q
        step = dense.duration / (len(t) - 1)
        speed = np.diff(q, axis=0) / np.diff(t)[:, None]  # mean values: never above the peak
        vlim = traj.verdict.joint_limits["vel"]
        for j, name in enumerate(arm.joint_names):
            for i in np.nonzero((q[:, j] < lo[j] - 1e-9) | (q[:, j] > hi[j] + 1e-9))[0]:
                assert _covered(traj, "position", name, t[i], step), (case, name, t[i])
            for i in np.nonzero(np.abs(speed[:, j]) > vlim[j] * (1 + 1e-6))[0]:
                assert _covered(traj, "vel", name, t[i], step), (case, name, t[i])
        for k, (name, _, _) in enumerate(chain.moving_frames(arm)):
            for i in np.nonzero(heights[:, k] < -1e-9)[0]:
                assert _covered(traj, "ground", name, t[i], step), (case, name, t[i])
        tally["reported" if traj.verdict.violations else "clean"] += 1
    assert tally["clean"] >= 6, tally


@pytest.mark.parametrize("name", ["ur5", "panda", "so100"])
def test_task_space_joint_derivatives_are_exact(name):
    arm = webviz.load_arm(name)
    home = np.array(ROBOTS[name])
    p0 = webviz.fk(arm, home)[:3, 3]
    W = [p0, p0 + [0.03, -0.04, 0.02], p0 + [0.05, 0.0, -0.03]]
    for method in ("quintic", "spline", "scurve"):
        traj = webviz.plan(method, W, arm=arm, space="task", q_start=home, samples=4001)
        h = traj.t[1] - traj.t[0]
        fd_v = (traj.q[2:] - traj.q[:-2]) / (2 * h)
        fd_a = (traj.q_vel[2:] - traj.q_vel[:-2]) / (2 * h)
        scale_v = np.abs(traj.q_vel).max()
        scale_a = np.abs(traj.q_acc).max()
        assert np.abs(fd_v - traj.q_vel[1:-1]).max() <= 1e-5 * scale_v + 1e-9, method
        inner = slice(5, -5)  # away from breakpoints where the acceleration may kink
        assert np.median(np.abs(fd_a - traj.q_acc[1:-1])[inner]) <= 1e-4 * scale_a, method
        np.testing.assert_allclose(traj.q[0], home, atol=1e-9)  # it starts where asked


def test_a_redundant_arm_holds_its_self_motion():
    arm = webviz.load_arm("panda")
    home = np.array(ROBOTS["panda"])
    p0 = webviz.fk(arm, home)[:3, 3]
    traj = webviz.plan("quintic", [p0, p0 + [0.1, 0.1, -0.05]], arm=arm, space="task", q_start=home)
    _, _, Vt = np.linalg.svd(webviz.jacobian(arm, home))
    drift = (traj.q - home) @ Vt[6]  # along the start's self-motion
    assert np.abs(drift).max() <= 1e-9
    assert np.abs(traj.q[-1] - home).max() > 0.05  # while the arm does move


def test_joint_waypoints_in_task_space_pass_through_their_poses():
    arm = webviz.load_arm("ur5")
    home = np.array(ROBOTS["ur5"])
    qs = np.array(
        [home, home + [0.2, -0.1, 0.15, 0.1, -0.2, 0.3], home + [0.3, 0.1, -0.1, 0.2, 0.1, -0.2]]
    )
    traj = webviz.plan("quintic", qs, arm=arm, space="task", samples=2001)
    at = traj.at(traj.waypoint_times, (0,))[0]  # the tool position law at the waypoints
    T = webviz.fk(arm, qs)
    np.testing.assert_allclose(at, T[:, :3, 3], atol=1e-12)
    # the tool arrives at the first and the last waypoint's pose (position and orientation)
    np.testing.assert_allclose(webviz.fk(arm, traj.q[0]), T[0], atol=1e-9)
    np.testing.assert_allclose(webviz.fk(arm, traj.q[-1]), T[-1], atol=1e-9)
    # and in between turns along the shortest arc between the waypoints' orientations
    i = int(np.argmin(np.abs(traj.t - traj.waypoint_times[1] / 2)))  # inside the first
    mid = webviz.fk(arm, traj.q[i])[:3, :3]
    a, b = (np.arccos(np.clip((np.trace(X.T @ mid) - 1) / 2, -1, 1)) for X in T[:2, :3, :3])
    whole = np.arccos(np.clip((np.trace(T[0, :3, :3].T @ T[1, :3, :3]) - 1) / 2, -1, 1))
    assert a + b == pytest.approx(whole, abs=1e-9) and min(a, b) > 0.2 * whole


def test_a_5dof_arm_keeps_the_orientation_it_can_along_the_path():
    arm = webviz.load_arm("so100")
    home = np.array(ROBOTS["so100"])
    T0 = webviz.fk(arm, home)
    traj = webviz.plan(
        "quintic",
        [T0[:3, 3], T0[:3, 3] + [0.02, 0.03, -0.02]],
        arm=arm,
        space="task",
        q_start=home,
        samples=300,
    )
    from webviz.follow import Follower, Target

    S0 = Follower(arm, Target.held(traj.law, T0[:3, :3]), home).S0  # the held directions
    R = webviz.fk(arm, traj.q)[:, :3, :3]
    E = np.swapaxes(T0[:3, :3], 0, 1) @ R
    w = 0.5 * np.stack(
        [E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], axis=1
    )
    assert S0.shape == (3, 2)
    assert np.abs(w @ S0).max() <= 1e-9  # the two directions it controls are held
    assert np.abs(w).max() > 1e-4  # about the third it turns as it must


def test_a_task_path_out_of_reach_is_refused_with_time_and_place():
    arm = webviz.load_arm("ur5")
    home = np.array(ROBOTS["ur5"])
    p0 = webviz.fk(arm, home)[:3, 3]
    with pytest.raises(
        webviz.UnreachableError,
        match=r"unreachable at t = [0-9.]+ s, tool at "
        r"\(.*\) m",
    ):
        webviz.plan("quintic", [p0, p0 + [1.5, 0.0, 0.0]], arm=arm, space="task", q_start=home)


def test_joint_space_from_tool_positions_on_any_arm():
    arm = webviz.load_arm("ur5")
    home = np.array(ROBOTS["ur5"])
    T0 = webviz.fk(arm, home)
    P = [T0[:3, 3], T0[:3, 3] + [0.05, 0.05, 0.0], T0[:3, 3] + [0.1, 0.0, -0.05]]
    traj = webviz.plan("quintic", P, arm=arm, q_start=home)
    T = webviz.fk(arm, traj.waypoints)
    np.testing.assert_allclose(T[:, :3, 3], P, atol=1e-9)
    np.testing.assert_allclose(T[:, :3, :3], np.repeat(T0[None, :3, :3], 3, axis=0), atol=1e-9)
    np.testing.assert_allclose(traj.waypoints[0], home, atol=1e-6)  # nearest the start
    with pytest.raises(webviz.InvalidInputError, match="pitch and roll describe"):
        webviz.plan("quintic", P, arm=arm, pitch=0.3)
