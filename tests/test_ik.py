"""Analytic IK: every returned solution is right; the configuration that made a pose is found."""

import itertools
import math

import numpy as np
import pytest

import webviz
from webviz.kinematics import BRANCHES

from conftest import angle_diff, random_q

POSE_TOL = 1e-9
SINGULAR = 1e-7  # smallest singular value of J below which a configuration counts as singular


def pose_error(arm, q, T):
    return np.abs(webviz.fk(arm, q)[..., :3, :] - T[..., :3, :]).max(axis=(-2, -1))


def check_round_trip(arm, q):
    """ik(fk(q)) for many q: all returned solutions correct, q itself found unless singular."""
    T = webviz.fk(arm, q)
    S = webviz.ik(arm, T)  # (N, 4, 5)
    assert S.shape == (len(q), len(BRANCHES), 5)
    ok = ~np.isnan(S[..., 0])
    assert np.array_equal(ok, ~np.isnan(S).any(axis=-1))
    # no returned solution is wrong: within limits, reproduces the whole pose
    sols = S[ok]
    owner = np.nonzero(ok)[0]
    assert arm.within_limits(sols).all()
    assert pose_error(arm, sols, T[owner]).max() <= POSE_TOL
    # every pose made by an in-limit configuration has a solution
    assert ok.any(axis=1).all()
    # the original configuration is among them, except at provable singularities
    d = np.abs(angle_diff(S, q[:, None, :])).max(axis=-1)
    found = np.nanmin(np.where(ok, d, np.inf), axis=1) <= 1e-9
    sigma = np.linalg.svd(webviz.jacobian(arm, q), compute_uv=False)[..., -1]
    singular = sigma < SINGULAR
    missed = ~found & ~singular
    assert not missed.any(), f"not found: {q[missed][:5]}"
    # no duplicates (modulo 2 pi) within a pose
    for i, j in itertools.combinations(range(len(BRANCHES)), 2):
        both = ok[:, i] & ok[:, j]
        assert (np.abs(angle_diff(S[both, i], S[both, j])).max(axis=-1) > 1e-9).all()
    return found, singular


def test_round_trip_10000_random_configurations(arm, rng):
    q = random_q(arm, rng, 10_000)
    found, singular = check_round_trip(arm, q)
    assert found.mean() == 1.0  # random configurations are never singular


def special_configurations(arm):
    values = (0.0, math.pi / 2, -math.pi / 2, math.pi)
    q = np.array(list(itertools.product(values, repeat=5)))
    return q[arm.within_limits(q)]


def test_round_trip_special_angles_on_every_joint(arm):
    q = special_configurations(arm)
    assert len(q) > 300
    found, singular = check_round_trip(arm, q)
    # q = 0 (arm straight up) is doubly singular, yet both its solutions come back exactly
    assert singular.any() and found[~singular].all()
    S = webviz.ik(arm, webviz.fk(arm, np.zeros(5)))
    assert np.abs(S[0]).max() == 0.0


def test_near_singular_configurations_stay_correct(arm, rng):
    q = random_q(arm, rng, 3000)
    q[:1000, 2] = rng.uniform(-1e-7, 1e-7, 1000)  # almost stretched elbow
    q[1000:2000, 1:4] = rng.normal(0, 1e-9, (1000, 3))  # arm almost vertical
    q[2000:, 3] = q[2000:, 2] - q[2000:, 1]  # approach axis vertical
    q = q[arm.within_limits(q)]
    assert len(q) > 2700
    check_round_trip(arm, q)


def test_matches_a_literal_enumeration_of_the_seeds_eight_combinations(arm, rng):
    """The seed's derivation, written out naively: 2 (q1) x 2 (r sign) x 2 (elbow) candidates,
    each checked with fk. It must give the same solution set as ik()."""
    l1, l2, l3, l4, l5 = arm.family.lengths
    q = random_q(arm, rng, 2000)
    T = webviz.fk(arm, q)
    S = webviz.ik(arm, T)
    for Ti, Si in zip(T, S):
        R, p = Ti[:3, :3], Ti[:3, 3]
        w = p - (l4 + l5) * R[:, 2]
        reference = []
        for q1 in (math.atan2(w[1], w[0]), math.atan2(w[1], w[0]) + math.pi):
            for r in (math.hypot(w[0], w[1]), -math.hypot(w[0], w[1])):
                s = w[2] - l1
                c = (r * r + s * s - l2 * l2 - l3 * l3) / (2 * l2 * l3)
                if abs(c) > 1:
                    continue
                for q3 in (math.acos(c), -math.acos(c)):
                    phi2 = math.atan2(r, s) - math.atan2(l3 * math.sin(q3), l2 + l3 * math.cos(q3))
                    R03 = webviz.arm5._rz(q1) @ webviz.arm5._ry(phi2 + q3)
                    R35 = R03.T @ R  # Ry(-q4) Rz(q5)
                    q4 = -math.atan2(R35[0, 2], R35[2, 2])
                    q5 = math.atan2(R35[1, 0], R35[1, 1])
                    cand = (np.array([q1, -phi2, q3, q4, q5]) + np.pi) % (2 * np.pi) - np.pi
                    for k in (0, 1, -1):  # bring into limits where a full turn allows
                        c2 = cand + k * 2 * np.pi
                        c2 = np.where(arm.within_limits(c2[None], 1e-12)[0], c2, cand)
                    cand = np.where((cand < arm.limits[:, 0]), cand + 2 * np.pi, cand)
                    if not arm.within_limits(cand, 1e-10):
                        continue
                    if pose_error(arm, cand, Ti) <= POSE_TOL:
                        reference.append(cand)
        mine = Si[~np.isnan(Si[:, 0])]
        for ref in reference:  # every reference solution is among ours
            assert (np.abs(angle_diff(mine, ref)).max(axis=-1) < 1e-9).any()
        for sol in mine:  # and ours among the reference's
            assert (np.abs(angle_diff(np.array(reference), sol)).max(axis=-1) < 1e-9).any()


def test_single_pose_returns_k_by_dof_in_branch_order(arm):
    T = webviz.tool_pose([0.2, 0.05, 0.25], -np.pi / 6, 0.3)
    S = webviz.ik(arm, T)
    assert S.shape == (4, 5)
    slots = webviz.ik(arm, T[None])[0]
    assert np.array_equal(S, slots[~np.isnan(slots[:, 0])])
    # front branches point q1 at the wrist, back ones q1 + pi; elbow q3 >= 0 first
    assert np.isclose(angle_diff(S[2, 0], S[0, 0]), -np.pi) or np.isclose(
        angle_diff(S[2, 0], S[0, 0]), np.pi
    )
    assert S[0, 2] >= 0 and S[1, 2] <= 0
    assert np.array_equal(S, webviz.ik(arm, T))  # deterministic


def test_unreachable_poses_have_no_solutions(arm, rng):
    n = 2000
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    far = np.array([0.0, 0.0, arm.family.lengths[0]]) + direction * rng.uniform(0.36, 2.0, (n, 1))
    T = webviz.tool_pose(far, rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n))
    assert np.isnan(webviz.ik(arm, T)).all()


def test_poses_inside_the_shoulder_have_no_solutions(arm, rng):
    """The wrist can come no closer to the shoulder than |l2 - l3|: poses whose wrist lies inside
    that core (in the shoulder housing) are unreachable whatever the orientation."""
    l1, l2, l3, l4, l5 = arm.family.lengths
    n = 2000
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    wrist = np.array([0, 0, l1]) + direction * rng.uniform(0, abs(l2 - l3) * 0.99, (n, 1))
    pitch = rng.uniform(-np.pi, np.pi, n)
    R = webviz.arm5._rz(np.arctan2(wrist[:, 1], wrist[:, 0])) @ webviz.arm5._ry(
        np.pi / 2 - pitch
    )  # approach in the vertical plane through the wrist: holdable
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = R
    T[:, :3, 3] = wrist + (l4 + l5) * R[:, :, 2]
    assert np.isnan(webviz.ik(arm, T)).all()


def test_orientation_a_5dof_arm_cannot_hold_has_no_solution(arm, rng):
    q = random_q(arm, rng, 500)
    T = webviz.fk(arm, q)
    # turn the tool about the vertical through the tool point: the approach leaves the plane
    twist = webviz.arm5._rz(np.full(500, 0.3))
    T_bad = T.copy()
    T_bad[:, :3, :3] = twist @ T[:, :3, :3]
    S = webviz.ik(arm, T_bad)
    a_h = np.hypot(T[:, 0, 2], T[:, 1, 2])
    assert np.isnan(S[a_h > 1e-3]).all()


def test_tool_target_round_trip(arm, rng):
    q = random_q(arm, rng, 5000)
    T = webviz.fk(arm, q)
    target = webviz.tool_target(T)
    assert np.abs(webviz.tool_pose(*target) - T).max() < 1e-12
    # on the front branch the roll is q5 and pitch is the approach elevation
    assert np.allclose(np.sin(target.pitch), T[:, 2, 2])


def test_tool_target_projects_any_rotation_onto_a_holdable_one(arm, rng):
    from scipy.spatial.transform import Rotation

    n = 2000
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=7).as_matrix()
    T[:, :3, 3] = rng.uniform(-0.3, 0.3, (n, 3))
    projected = webviz.tool_pose(*webviz.tool_target(T))
    assert np.allclose(projected[:, 2, 2], T[:, 2, 2])  # elevation of the approach kept
    assert np.abs(webviz.tool_pose(*webviz.tool_target(projected)) - projected).max() < 1e-12
    # the projected approach lies in the plane of the base axis and the tool point
    a, p = projected[:, :3, 2], projected[:, :3, 3]
    assert np.abs(a[:, 0] * p[:, 1] - a[:, 1] * p[:, 0]).max() < 1e-12


@pytest.mark.parametrize(
    "T, message",
    [
        (np.eye(3), r"T must have shape \(\.\.\., 4, 4\)"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "determinant"),
        (np.diag([1.0, 2.0, 1.0, 1.0]), "not orthonormal"),
        (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1.0]]), "bottom row"),
        (np.full((4, 4), np.nan), r"T\[0, 0\] = nan must be finite"),
    ],
)
def test_bad_poses_are_named(arm, T, message):
    with pytest.raises(webviz.InvalidInputError, match=message):
        webviz.ik(arm, T)


def test_bad_pose_in_a_batch_names_its_index(arm):
    T = np.tile(np.eye(4), (3, 1, 1))
    T[2, 0, 0] = 2.0
    with pytest.raises(webviz.InvalidInputError, match=r"T\[2\] is not a rigid transform"):
        webviz.ik(arm, T)


def test_folded_elbow_of_an_arm_whose_limits_allow_it(tmp_path):
    """An arm of the family with l2 = l3 and a full-turn elbow: folded, the wrist sits on the
    shoulder (r = s = 0). No NaN, the configuration is found, the two elbow signs coincide."""
    from webviz.arm import default_urdf

    text = default_urdf().read_text()
    text = text.replace('xyz="0 0 0.099"', 'xyz="0 0 0.095"').replace(
        'lower="-2.8797932657906435" upper="2.356194490192345"',
        'lower="-3.141592653589793" upper="3.141592653589793"',
    )
    path = tmp_path / "folding.urdf"
    path.write_text(text)
    arm = webviz.load_arm(path)
    assert arm.family.lengths[1] == arm.family.lengths[2] == 0.095
    q = np.array(
        [
            [0.3, 0.4, np.pi, 0.2, 0.1],
            [0.3, 0.4, -np.pi, -0.2, 0.1],
            [0.0, 0.7, np.pi, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0, 0.5],
        ]
    )
    found, singular = check_round_trip(arm, q)
    S = webviz.ik(arm, webviz.fk(arm, q))
    assert not np.isnan(S[~np.isnan(S[..., 0])]).any()
