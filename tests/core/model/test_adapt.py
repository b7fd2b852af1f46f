"""Adaptation to a subject: uniform scaling to a height, segment lengths from joints."""

import numpy as np
import pytest

from core.errors import ModelError, StateError
from core.model.adapt import (
    _mirror_groups,
    body_extent,
    body_height,
    fit_to_joints,
    scale_body,
    scale_segments,
    scale_to_height,
)
from core.model.default import build_default_body
from core.model.kinematics import forward_kinematics
from core.model.shapes import rasterise_body


@pytest.fixture(scope="module")
def body():
    return build_default_body()


BONES = [
    ("shoulder_l", "elbow_l"),
    ("elbow_l", "wrist_l"),
    ("hip_r", "knee_r"),
    ("knee_r", "ankle_r"),
    ("shoulder_l", "shoulder_r"),
    ("hip_l", "hip_r"),
    ("thorax", "head"),
    ("pelvis", "thorax"),
]


def _bones(body):
    _, P = forward_kinematics(body, body.rest_state())
    return np.array([np.linalg.norm(P[body.point(a)] - P[body.point(b)]) for a, b in BONES])


@pytest.mark.parametrize("height", [1.50, 1.62, 1.90])
def test_scale_to_height(body, height):
    scaled = scale_to_height(body, height)
    assert body_height(scaled) == pytest.approx(height, abs=1e-9)
    # all lengths scale: bones and the rasterised volume (~ factor^3)
    k = height / body_height(body)
    np.testing.assert_allclose(_bones(scaled), k * _bones(body), rtol=1e-12)
    v = 0.01
    vol = len(rasterise_body(scaled, v).points) / len(rasterise_body(body, v).points)
    assert vol == pytest.approx(k**3, rel=0.05)
    lo, _ = body_extent(scaled)
    assert lo[2] == pytest.approx(0.0, abs=1e-9)  # still standing on the floor


def test_scale_errors(body):
    with pytest.raises(ModelError, match="positive"):
        scale_to_height(body, -1.0)
    with pytest.raises(ModelError, match="positive"):
        scale_body(body, 0.0)
    with pytest.raises(ModelError, match="factors"):
        scale_segments(body, np.ones(3))


def test_scale_segments_changes_only_that_bone(body):
    k = np.ones(body.n_segments)
    k[body.segment_index("thigh_r")] = 1.2
    b2 = scale_segments(body, k)
    before, after = _bones(body), _bones(b2)
    i = BONES.index(("hip_r", "knee_r"))
    assert after[i] == pytest.approx(1.2 * before[i])
    np.testing.assert_allclose(np.delete(after, i), np.delete(before, i))
    assert b2.segment("thigh_r").shapes[0].h == pytest.approx(1.2 * body.segment("thigh_r").shapes[0].h)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fit_to_joints_recovers_segment_lengths(body, seed):
    rng = np.random.default_rng(seed)
    groups = _mirror_groups(body, True)
    factors = np.exp(rng.uniform(-0.12, 0.12, size=groups.max() + 1))[groups]
    subject = scale_segments(body, factors)
    q = body.clip(body.rest_state() + rng.normal(0.0, 0.25, body.n_dofs))
    q[:3] = rng.normal(0.0, 0.5, 3)
    _, joints = forward_kinematics(subject, q)
    fit = fit_to_joints(body, joints)
    assert np.nanmax(fit.errors) < 0.002
    got, want = _bones(fit.body), _bones(subject)
    np.testing.assert_allclose(got[:4], want[:4], atol=0.002)  # limb bones are decided exactly
    # widths trade off against clavicle and hip angles a little; the trunk's
    # split between segments is ambiguous, only its total is decided
    np.testing.assert_allclose(got[4:6], want[4:6], atol=0.005)
    np.testing.assert_allclose(got, want, atol=0.01)


def test_fit_with_height_and_missing_joint(body):
    subject = scale_to_height(body, 1.6)
    _, joints = forward_kinematics(subject, subject.rest_state())
    joints = joints.copy()
    joints[body.point("head")] = np.nan
    fit = fit_to_joints(body, joints, height=1.6)
    assert body_height(fit.body) == pytest.approx(1.6, abs=0.01)
    assert np.isnan(fit.errors[body.point("head")])
    assert np.nanmax(fit.errors) < 0.002


def test_fit_bad_input(body):
    with pytest.raises(StateError):
        fit_to_joints(body, np.zeros((2, 3)))
