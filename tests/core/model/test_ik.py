"""Inverse kinematics: recovery of joint positions on random in-limit poses."""

import numpy as np
import pytest

from core.errors import StateError
from core.model.default import build_default_body
from core.model.ik import deepest_segment, ik_stages, kabsch, least_squares_bounded, solve_ik
from core.model.kinematics import forward_kinematics
from core.model.motion import synthetic_walk
from core.model.rotations import euler_zyx


@pytest.fixture(scope="module")
def body():
    return build_default_body()


def test_random_in_limit_poses_recovered_within_5mm(body):
    rng = np.random.default_rng(20261214)
    states = body.random_states(rng, 40, translation_spread=0.5)
    worst = []
    for q in states:
        _, P = forward_kinematics(body, q)
        r = solve_ik(body, P)
        assert body.within_limits(r.state)
        worst.append(r.max_error)
    assert max(worst) < 0.005, np.round(np.array(worst) * 1000, 2)
    assert np.median(worst) < 1e-4


def test_walk_recovered_and_deterministic(body):
    Q = synthetic_walk(body, 8, fps=10.0)
    for q in Q:
        _, P = forward_kinematics(body, q)
        a = solve_ik(body, P, seed=3)
        b = solve_ik(body, P, seed=3)
        assert a.max_error < 1e-4
        np.testing.assert_array_equal(a.state, b.state)


def test_missing_targets_and_weights(body):
    rng = np.random.default_rng(5)
    q = body.random_states(rng, 1, translation_spread=0.3)[0]
    _, P = forward_kinematics(body, q)
    P = P.copy()
    P[body.point("wrist_l")] = np.nan
    r = solve_ik(body, P)
    assert np.isnan(r.errors[body.point("wrist_l")])
    assert np.nanmax(r.errors) < 0.005


def test_targets_outside_reach_stay_within_limits(body):
    _, P = forward_kinematics(body, body.rest_state())
    P = P.copy()
    P[body.point("wrist_r")] += [0.0, 0.0, 2.0]  # far above the head: unreachable
    r = solve_ik(body, P, restarts=1)
    assert body.within_limits(r.state)
    assert r.errors[body.point("wrist_r")] > 0.5


def test_active_mask_holds_other_dofs(body):
    q = body.rest_state()
    q[body.dof("elbow_r.rx")] = np.radians(60)
    _, P = forward_kinematics(body, q)
    active = np.zeros(body.n_dofs, bool)
    active[body.dof("elbow_r.rx")] = True
    r = solve_ik(body, P, x0=body.rest_state(), active=active)
    assert r.state[body.dof("elbow_r.rx")] == pytest.approx(np.radians(60), abs=1e-6)
    np.testing.assert_array_equal(np.delete(r.state, body.dof("elbow_r.rx")), 0.0)


def test_bad_targets_raise(body):
    with pytest.raises(StateError, match="expected"):
        solve_ik(body, np.zeros((3, 3)))
    with pytest.raises(StateError, match="no valid"):
        solve_ik(body, np.full((body.n_points, 3), np.nan))


def test_deepest_segment_and_stages(body):
    # a joint centre is decided by the segment above it
    assert body.segment_names[deepest_segment(body, body.point("elbow_l"))] == "upperarm_l"
    assert body.segment_names[deepest_segment(body, body.point("hip_r"))] == "pelvis"
    assert body.segment_names[deepest_segment(body, body.point("head"))] == "head"
    stages = ik_stages(body)
    assert stages[-1][1].all()  # the last stage sees every point
    for (d0, p0, _), (d1, p1, _) in zip(stages, stages[1:]):
        assert np.all(d1 >= d0) and np.all(p1 >= p0)  # stages only grow


def test_kabsch_recovers_rigid_motion():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(10, 3))
    R = euler_zyx(0.3, -0.7, 2.0)
    dst = src @ R.T + [1.0, 2.0, 3.0]
    R2, t2 = kabsch(src, dst)
    np.testing.assert_allclose(R2, R, atol=1e-12)
    np.testing.assert_allclose(t2, [1.0, 2.0, 3.0], atol=1e-12)


def test_least_squares_bounded_respects_bounds():
    # minimise (x - 3)^2 + (y + 1)^2 within [0, 2] x [-5, 5]
    def fun(x):
        return x - np.array([3.0, -1.0]), np.eye(2)

    x = least_squares_bounded(fun, np.zeros(2), np.array([0.0, -5.0]), np.array([2.0, 5.0]))
    np.testing.assert_allclose(x, [2.0, -1.0], atol=1e-9)
