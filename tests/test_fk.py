"""Forward kinematics: closed form == the seed's DH product == the URDF as yourdfpy reads it."""

import numpy as np
import pytest

import webviz
from webviz.kinematics import dh_fk

from conftest import random_q


def test_urdf_equals_dh_and_fk_at_2000_configurations(arm, rng):
    import yourdfpy

    robot = yourdfpy.URDF.load(str(arm.urdf_path), load_meshes=False)
    # beyond the limits too: fk must not clip, and the URDF equivalence holds for any q
    q = rng.uniform(-2 * np.pi, 2 * np.pi, (2000, 5))
    q[:1000] = random_q(arm, rng, 1000)
    T_fk = webviz.fk(arm, q)
    T_dh = dh_fk(arm, q)
    T_urdf = np.empty_like(T_fk)
    for i, qi in enumerate(q):
        robot.update_cfg(qi)
        T_urdf[i] = robot.get_transform(arm.tool_link, arm.base_link)
    assert np.abs(T_urdf - T_dh).max() <= 1e-12
    assert np.abs(T_fk - T_dh).max() <= 1e-12


def test_dh_rows_are_the_seeds(arm):
    l1, l2, l3, l4, l5 = 0.155, 0.099, 0.095, 0.055, 0.105
    h = np.pi / 2
    expected = [
        [0, l1, 0, h],
        [h, 0, l2, np.pi],
        [0, 0, l3, np.pi],
        [-h, 0, 0, -h],
        [0, l4 + l5, 0, 0],
    ]
    np.testing.assert_allclose(arm.family.dh, expected, rtol=0, atol=1e-15)


def test_batched_shapes_and_consistency(arm, rng):
    q = random_q(arm, rng, 24).reshape(2, 3, 4, 5)
    T = webviz.fk(arm, q)
    assert T.shape == (2, 3, 4, 4, 4)
    assert np.array_equal(T[1, 2, 3], webviz.fk(arm, q[1, 2, 3]))
    R = T[..., :3, :3]
    assert np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max() < 1e-14
    assert np.allclose(np.linalg.det(R), 1.0)
    assert np.array_equal(T[..., 3, :], np.broadcast_to([0, 0, 0, 1.0], T.shape[:-2] + (4,)))


def test_out_of_limit_q_is_computed_as_given(arm):
    q = np.array([0.0, -2.0, 0.0, 0.0, 0.0])  # shoulder below its -pi/3 limit
    T = webviz.fk(arm, q)
    assert np.allclose(T, dh_fk(arm, q), atol=1e-15)
    assert not np.allclose(T, webviz.fk(arm, np.clip(q, arm.limits[:, 0], arm.limits[:, 1])))


@pytest.mark.parametrize(
    "q, message",
    [
        ([0.0, 0.0, 0.0, np.nan, 0.0], r"q\[3\] = nan must be finite"),
        ([0.0, np.inf, 0.0, 0.0, 0.0], r"q\[1\] = inf must be finite"),
        ([0.0, 0.0, 0.0], r"q must have shape \(\.\.\., 5\), got shape \(3,\)"),
        ([[0.0] * 5, [0.0, 0.0, 0.0, 0.0, np.nan]], r"q\[1, 4\] = nan"),
        ("abc", "q must be an array of numbers"),
        ([[1.0, 2.0], [3.0]], "q must be an array of numbers"),
    ],
)
def test_bad_q_names_the_entry(arm, q, message):
    for f in (webviz.fk, webviz.jacobian):
        with pytest.raises(webviz.InvalidInputError, match=message):
            f(arm, q)
