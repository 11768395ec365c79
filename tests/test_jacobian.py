"""The geometric Jacobian against finite differences of fk, and resolved-rate jogging."""

import numpy as np
import pytest

import webviz

from conftest import random_q


def numeric_jacobian(arm, q, h=1e-6):
    J = np.empty((6, arm.dof))
    T0 = webviz.fk(arm, q)
    for i in range(arm.dof):
        dq = np.zeros(arm.dof)
        dq[i] = h
        Tp, Tm = webviz.fk(arm, q + dq), webviz.fk(arm, q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T  # skew(omega)
        J[3:, i] = [dR[2, 1], dR[0, 2], dR[1, 0]]
    return J


def test_jacobian_matches_finite_differences(arm, rng):
    q = random_q(arm, rng, 500)
    J = webviz.jacobian(arm, q)
    assert J.shape == (500, 6, 5)
    for qi, Ji in zip(q, J):
        np.testing.assert_allclose(Ji, numeric_jacobian(arm, qi), rtol=0, atol=1e-8)


def test_jacobian_predicts_small_motions(arm, rng):
    q = random_q(arm, rng, 200)
    dq = rng.normal(0, 1e-7, q.shape)
    J = webviz.jacobian(arm, q)
    dp = webviz.fk(arm, q + dq)[:, :3, 3] - webviz.fk(arm, q)[:, :3, 3]
    predicted = (J[:, :3, :] @ dq[..., None])[..., 0]
    assert np.abs(dp - predicted).max() < 1e-12


def test_resolved_rate_tracks_a_feasible_tool_velocity(arm, rng):
    q = random_q(arm, rng, 200)
    J = webviz.jacobian(arm, q)
    qd_true = rng.normal(size=(200, 5))
    twist = (J @ qd_true[..., None])[..., 0]  # a twist the arm can make
    qd = webviz.resolved_rate(arm, q, twist, damping=0.0)
    np.testing.assert_allclose((J @ qd[..., None])[..., 0], twist, atol=1e-9)
    # linear velocity only: 3 rows, redundant, met exactly (away from singularities)
    v = rng.normal(0, 0.05, (200, 3))
    qd = webviz.resolved_rate(arm, q, v, damping=0.0)
    sigma = np.linalg.svd(J[:, :3], compute_uv=False)[:, -1]
    good = sigma > 1e-3
    np.testing.assert_allclose((J[good, :3] @ qd[good, :, None])[..., 0], v[good], atol=1e-9)


def test_resolved_rate_stays_bounded_at_a_singularity(arm):
    q = np.zeros(5)  # straight up: the tool cannot move vertically
    qd = webviz.resolved_rate(arm, q, [0, 0, 0.1, 0, 0, 0], damping=1e-2)
    assert np.isfinite(qd).all() and np.abs(qd).max() < 10


def test_resolved_rate_rejects_bad_twists(arm):
    with pytest.raises(webviz.InvalidInputError, match="twist must have shape"):
        webviz.resolved_rate(arm, np.zeros(5), [1.0, 2.0])
    with pytest.raises(webviz.InvalidInputError, match=r"twist\[1\] = nan"):
        webviz.resolved_rate(arm, np.zeros(5), [1.0, np.nan, 0.0])
    with pytest.raises(webviz.InvalidInputError, match="damping = -1"):
        webviz.resolved_rate(arm, np.zeros(5), [1.0, 0.0, 0.0], damping=-1)
