"""Any robot from a URDF: real arms (example-robot-data) and small test arms with continuous and
prismatic joints, checked against an independent rigid-body library (Pinocchio)."""

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import webviz
from webviz import chain

DATA = Path(__file__).parent / "data"
ROBOTS = [
    "panda",
    "ur5",
    "so100",
    str(DATA / "arm6_continuous.urdf"),
    str(DATA / "scara4_prismatic.urdf"),
]
IDS = ["panda", "ur5", "so100", "continuous", "prismatic"]


@pytest.fixture(scope="module", params=ROBOTS, ids=IDS)
def robot(request):
    return webviz.load_arm(request.param)


def sample(arm, rng, n):
    """Configurations uniform over the joint ranges (continuous joints over one turn)."""
    lo = np.where(np.isfinite(arm.limits[:, 0]), arm.limits[:, 0], -math.pi)
    hi = np.where(np.isfinite(arm.limits[:, 1]), arm.limits[:, 1], math.pi)
    return rng.uniform(lo, hi, (n, arm.dof))


class Oracle:
    """Pinocchio's model of the same URDF: a continuous joint takes (cos, sin) in its
    configuration; joints off the arm's chain are held at the arm's values."""

    def __init__(self, arm):
        self.arm = arm
        self.model = pin.buildModelFromUrdf(str(arm.urdf_path))
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(arm.tool_link, pin.BODY)
        self.slots = [self.model.joints[self.model.getJointId(n)] for n in arm.joint_names]
        self.base = pin.neutral(self.model)
        for name, value in arm.held.items():
            if self.model.existJointName(name):
                j = self.model.joints[self.model.getJointId(name)]
                if j.nq == 1:
                    self.base[j.idx_q] = value

    def config(self, q):
        cfg = self.base.copy()
        for j, v in zip(self.slots, q):
            if j.nq == 2:
                cfg[j.idx_q : j.idx_q + 2] = (math.cos(v), math.sin(v))
            else:
                cfg[j.idx_q] = v
        return cfg

    def fk(self, q):
        pin.framesForwardKinematics(self.model, self.data, self.config(q))
        return self.data.oMf[self.frame].homogeneous.copy()

    def jacobian(self, q):
        """(6, dof): linear and angular velocity of the tool frame in base axes per joint."""
        cfg = self.config(q)
        pin.computeJointJacobians(self.model, self.data, cfg)
        pin.framesForwardKinematics(self.model, self.data, cfg)
        Jf = pin.getFrameJacobian(
            self.model, self.data, self.frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return np.stack([Jf[:, j.idx_v] for j in self.slots], axis=1)


def test_the_robots_load_with_their_chains():
    names = webviz.robots.names()
    for name in ("ur5", "panda", "so100"):
        assert name in names, "example-robot-data is not installed: pip install '.[robots]'"
    ur5, panda, so100 = (webviz.load_arm(n) for n in ("ur5", "panda", "so100"))
    assert (ur5.dof, panda.dof, so100.dof) == (6, 7, 5)
    assert ur5.tool_link == "tool0" and panda.tool_link == "panda_hand_tcp"
    assert ur5.joint_names[0] == "shoulder_pan_joint" and ur5.joint_names[-1] == "wrist_3_joint"
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert set(panda.held) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert panda.link_names[0] == "panda_link0" and panda.link_names[-1] == "panda_hand_tcp"
    np.testing.assert_allclose(panda.vel_limits, [2.175] * 4 + [2.61] * 3)
    assert all(a.family is None for a in (ur5, panda, so100))
    assert webviz.load_arm().family is not None  # the seed's arm keeps its analytic IK


def test_continuous_and_prismatic_joints():
    arm = webviz.load_arm(DATA / "arm6_continuous.urdf")
    assert arm.kinds == (
        "continuous",
        "revolute",
        "revolute",
        "continuous",
        "revolute",
        "continuous",
    )
    assert np.isinf(arm.limits[[0, 3, 5]]).all() and np.isfinite(arm.limits[[1, 2, 4]]).all()
    assert arm.vel_limits[3] == webviz.arm.DEFAULT_SPEED  # no <limit>: the default
    assert arm.tool_link == "tool0"  # the tool frame, not the gripper's finger
    assert arm.held == {"finger_joint": 0.0, "jaw_joint": 0.005}  # mimic: 1 * 0 + 0.005
    # a full turn of a continuous joint is the same pose
    q = np.array([0.3, 0.2, -0.4, 1.0, 0.5, -2.0])
    turned = q + 2 * math.pi * np.array([1, 0, 0, -1, 0, 2])
    np.testing.assert_allclose(webviz.fk(arm, turned), webviz.fk(arm, q), atol=1e-12)
    scara = webviz.load_arm(DATA / "scara4_prismatic.urdf")
    assert scara.kinds[2] == "prismatic" and scara.units(1)[2] == "m/s"
    assert scara.vel_limits[2] == webviz.arm.DEFAULT_LINEAR_SPEED
    # the quill moves the tool straight down by its travel
    a, b = webviz.fk(scara, [0.3, 0.4, 0.0, 0.1]), webviz.fk(scara, [0.3, 0.4, 0.25, 0.1])
    np.testing.assert_allclose(b[:3, 3] - a[:3, 3], [0, 0, -0.25], atol=1e-15)


def test_fk_equals_pinocchio_over_2000_configurations(robot, rng):
    oracle = Oracle(robot)
    q = sample(robot, rng, 2000)
    T = webviz.fk(robot, q)
    worst = max(np.abs(oracle.fk(qi) - Ti).max() for qi, Ti in zip(q, T))
    assert worst <= 1e-10, worst
    # one configuration at a time gives the same as the batch
    np.testing.assert_array_equal(webviz.fk(robot, q[7]), T[7])


def test_jacobian_equals_pinocchio_and_finite_differences(robot, rng):
    oracle = Oracle(robot)
    q = sample(robot, rng, 300)
    J = webviz.jacobian(robot, q)
    assert max(np.abs(oracle.jacobian(qi) - Ji).max() for qi, Ji in zip(q, J)) <= 1e-10
    h = 1e-6
    for qi, Ji in zip(q[:20], J[:20]):
        T0 = webviz.fk(robot, qi)
        for j in range(robot.dof):
            d = np.zeros(robot.dof)
            d[j] = h
            Tp, Tm = webviz.fk(robot, qi + d), webviz.fk(robot, qi - d)
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T
            w = np.array([W[2, 1], W[0, 2], W[1, 0]])
            np.testing.assert_allclose(np.concatenate([v, w]), Ji[:, j], atol=1e-8)


def test_link_frames_and_heights_follow_the_chain(robot, rng):
    oracle = Oracle(robot)
    q = sample(robot, rng, 50)
    frames = chain.link_frames(robot, q)
    assert list(frames)[-1] == robot.tool_link
    for name, T in frames.items():
        fid = oracle.model.getFrameId(name, pin.BODY)
        for qi, Ti in zip(q[:10], T[:10]):
            pin.framesForwardKinematics(oracle.model, oracle.data, oracle.config(qi))
            np.testing.assert_allclose(oracle.data.oMf[fid].homogeneous, Ti, atol=1e-10)
    names = [n for n, _, _ in chain.moving_frames(robot)]
    z = chain.frame_heights(robot, q)
    np.testing.assert_allclose(z, np.stack([frames[n][:, 2, 3] for n in names], axis=1), atol=1e-14)


def test_fk_jets_are_the_derivatives_of_fk(robot, rng):
    from webviz import jets

    q0, v, a = sample(robot, rng, 3)
    Q = np.zeros((5, 1, robot.dof))
    Q[0, 0], Q[1, 0], Q[2, 0] = q0, v, a / 2  # q(t) = q0 + v t + a t^2 / 2
    F = chain.fk_jets(robot, Q, jacobian=True, heights=True)
    d = jets.derivatives(F["p"])[:, 0]
    h = 1e-4

    def p(t):
        return webviz.fk(robot, q0 + v * t + a * t * t / 2)[:3, 3]

    np.testing.assert_allclose(d[0], p(0.0), atol=1e-14)
    np.testing.assert_allclose(d[1], (p(h) - p(-h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(d[2], (p(h) - 2 * p(0.0) + p(-h)) / h**2, atol=1e-5)
    J = webviz.jacobian(robot, q0)
    np.testing.assert_allclose(d[1], J[:3] @ v, atol=1e-12)  # first order: J q_dot


def test_ik_numeric_solves_2000_poses_from_fk(robot, rng):
    q = sample(robot, rng, 2000)
    T = webviz.fk(robot, q)
    converged = 0
    for Ti in T:
        r = webviz.ik_numeric(robot, Ti)
        if robot.dof >= 6:
            assert r.solved == "pose"
        if r.converged:
            converged += 1
            assert robot.within_limits(r.q)
            got = webviz.fk(robot, r.q)
            if robot.dof >= 5:  # these poses can be held: the nearest is the pose itself
                assert np.abs(got - Ti).max() <= 1e-8
            else:  # a 4-joint SCARA holds the position and the yaw of a vertical tool
                assert np.abs(got[:3, 3] - Ti[:3, 3]).max() <= 1e-9
                assert r.orientation_error <= 1e-8
    assert converged / len(T) >= 0.995, converged / len(T)


def test_ik_numeric_never_claims_an_unreachable_pose(robot, rng):
    far = np.eye(4)
    far[:3, 3] = [5.0, 0.0, 1.0]
    r = webviz.ik_numeric(robot, far, restarts=3)
    assert not r.converged and r.position_error > 1.0
    assert robot.within_limits(r.q)
    with pytest.raises(webviz.NotConvergedError):
        r.solution()


def test_redundant_arm_takes_the_configuration_nearest_the_reference(rng):
    """Locally: a stationary point of |q - ref| along the self-motion through what the solver
    reaches from ref (a reference far away may sit nearer another branch)."""
    panda = webviz.load_arm("panda")
    for q in sample(panda, rng, 30):
        q = np.clip(q, panda.limits[:, 0] + 0.2, panda.limits[:, 1] - 0.2)
        ref = q + rng.normal(0, 0.05, 7)  # near: on the same branch of self-motion as q
        r = webviz.ik_numeric(panda, webviz.fk(panda, q), q0=ref)
        assert r.converged
        assert np.linalg.norm(r.q - ref) <= np.linalg.norm(q - ref) + 1e-9
        # stationary: q - ref has no part along the self-motion (unless a limit holds it)
        if np.all(np.abs(r.q - panda.limits[:, 0]) > 1e-6) and np.all(
            np.abs(r.q - panda.limits[:, 1]) > 1e-6
        ):
            _, _, Vt = np.linalg.svd(webviz.jacobian(panda, r.q))
            assert abs(Vt[6] @ (r.q - ref)) <= 1e-6


def test_analytic_ik_is_the_seed_familys_only():
    with pytest.raises(webviz.InvalidInputError, match="has no analytic IK.*ik_numeric"):
        webviz.ik(webviz.load_arm("ur5"), np.eye(4))


@pytest.mark.parametrize(
    "urdf, message",
    [
        (
            "<robot name='r'><link name='a'/><link name='b'/><joint name='free' "
            "type='floating'><parent link='a'/><child link='b'/></joint></robot>",
            "joint 'free' is floating",
        ),
        (
            "<robot name='r'><link name='a'/><link name='b'/>"
            "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
            "</joint></robot>",
            "joint 'j' has no position limits",
        ),
        (
            "<robot name='r'><link name='a'/><link name='b'/>"
            "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
            "<limit lower='1' upper='-1' effort='1' velocity='1'/></joint></robot>",
            r"joint 'j' limits \[1.0, -1.0\] must have lower < upper",
        ),
        (
            "<robot name='r'><link name='a'/><link name='b'/>"
            "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 0'/>"
            "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>",
            "joint 'j' has a zero axis",
        ),
        (
            "<robot name='r'><link name='a'/><link name='b'/><link name='c'/></robot>",
            "expected one root link, found 3",
        ),
        (
            "<robot name='r'><link name='a'/><link name='b'/>"
            "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
            "<limit lower='-1' upper='1' effort='1' velocity='-2'/></joint></robot>",
            "joint 'j' velocity limit -2.0 must be > 0",
        ),
    ],
)
def test_urdfs_that_are_not_a_chain_are_refused_naming_the_joint(tmp_path, urdf, message):
    path = tmp_path / "bad.urdf"
    path.write_text(urdf)
    with pytest.raises(webviz.InvalidInputError, match=message):
        webviz.load_arm(path)


def test_a_tip_that_is_missing_or_behind_a_mimic_joint_is_named():
    with pytest.raises(webviz.InvalidInputError, match="has no link named 'nope'"):
        webviz.load_arm("panda", tip="nope")
    with pytest.raises(webviz.InvalidInputError, match="joint 'jaw_joint'.*mimics"):
        webviz.load_arm(DATA / "arm6_continuous.urdf", tip="jaw")
    # a tip below a prismatic finger is a chain webviz handles: 7 joints
    assert webviz.load_arm(DATA / "arm6_continuous.urdf", tip="finger").dof == 7


def test_robot_names_resolve_offline_and_unknown_names_list_the_known():
    names = webviz.robots.names()
    assert names[0] == "arm5" and webviz.load_arm("arm5").family is not None
    for name in names[1:]:
        arm = webviz.load_arm(name)
        assert arm.urdf_path.is_file() and arm.dof >= 5
        assert "example-robot-data" in arm.packages
    with pytest.raises(webviz.InvalidInputError, match="unknown robot 'ur99'.*ur5"):
        webviz.load_arm("ur99")
