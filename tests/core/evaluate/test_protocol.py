"""The evaluation protocol: raw, offset-corrected and aligned errors, joint angles, lost joints, one report."""

import json
import types

import numpy as np
import pytest

from core.evaluate.protocol import (
    REPORT_KEYS,
    aligned_estimate,
    calibration_window,
    evaluate_run,
    format_report,
    segment_rotations,
    spread,
)
from core.model.default import default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.rotations import euler_zyx
from core.tracking.result import TrackResult


def _result(Q, J, frames=None):
    """A run whose states are ``Q`` and points ``J`` (frames 0.. unless given)."""
    res = TrackResult.empty(Q.shape[1], J.shape[1], 1, {"fps": 30.0})
    for k in range(len(Q)):
        frame = k if frames is None else frames[k]
        res.append(
            frame,
            types.SimpleNamespace(
                state=Q[k],
                points=J[k],
                weight=0.5,
                diagnostics=np.zeros((1, 7)),
                partition_of_layer=[0],
                evaluations=1,
                seconds=0.0,
            ),
        )
    return res


@pytest.fixture(scope="module")
def body():
    return default_body()


@pytest.fixture(scope="module")
def offsets(body):
    """A different constant offset per joint, in its carrying segment's frame (2 to 6 cm)."""
    rng = np.random.default_rng(3)
    d = rng.normal(size=(body.n_points, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(0.02, 0.06, (body.n_points, 1))


def test_truth_offset_in_segment_frames_is_corrected(walk_scene, body, offsets):
    _, Q, J = walk_scene
    R = segment_rotations(body, Q)
    truth = J + np.einsum("tjik,jk->tji", R, offsets)
    rep = evaluate_run(_result(Q, J), truth, body, fps=30.0, calibration_s=0.1, angles=False)
    assert rep["calibration"] == {"seconds": 0.1, "frames": 3, "first": 0, "last": 2}
    for j, name in enumerate(body.point_names):
        length = np.linalg.norm(offsets[j]) * 100
        raw = rep["raw"]["per_joint"][name]
        assert raw["mean"] == pytest.approx(length, abs=1e-3) and raw["max"] == pytest.approx(length, abs=1e-3)
        assert rep["corrected"]["per_joint"][name]["max"] == pytest.approx(0.0, abs=1e-6)
        np.testing.assert_allclose(rep["corrected"]["offsets_cm"][name], offsets[j] * 100, atol=1e-3)
        assert rep["corrected"]["offset_length_cm"][name] == pytest.approx(length, abs=1e-3)
    assert rep["raw"]["frames"] == 6 and rep["corrected"]["frames"] == 3  # the window is not scored
    assert rep["corrected"]["segments"]["knee_l"] == "shank_l" and rep["corrected"]["segments"]["pelvis"] == "pelvis"
    assert rep["corrected"]["raw_overall"]["mean"] > 2.0
    # a world-frame offset would not be constant in the segment frames: the correction leaves some error
    world = evaluate_run(_result(Q, J), J + offsets[None], body, fps=30.0, calibration_s=0.1, angles=False)
    assert world["corrected"]["overall"]["max"] > 0.05


def test_truth_moved_rigidly_is_aligned(walk_scene, body):
    _, Q, J = walk_scene
    Rw = euler_zyx(0.3, -0.2, 1.1)
    truth = J @ Rw.T + np.array([0.4, -1.0, 0.2])
    rep = evaluate_run(_result(Q, J), truth, body, fps=30.0, angles=False)
    assert rep["aligned"]["overall"]["max"] == pytest.approx(0.0, abs=1e-6)
    assert rep["raw"]["overall"]["mean"] > 30
    # a pose that differs in shape keeps an aligned error
    bent = truth.copy()
    bent[:, body.point("wrist_l")] += 0.1
    assert evaluate_run(_result(Q, J), bent, body, fps=30.0, angles=False)["aligned"]["overall"]["max"] > 5


def test_aligned_needs_three_joints():
    est = np.zeros((2, 4, 3))
    est[:, :, 0] = [0, 1, 2, 3]
    est[:, 1, 1] = 1
    truth = est + 1.0
    truth[1, :2] = np.nan
    out = aligned_estimate(est, truth)
    np.testing.assert_allclose(out[0], truth[0], atol=1e-12)
    assert np.isnan(out[1]).all()


def test_nan_truth_frames_are_skipped(walk_scene, body):
    _, Q, J = walk_scene
    truth = J.copy()
    truth[4] = np.nan
    truth[1, body.point("head")] = np.nan
    rep = evaluate_run(_result(Q, J), truth, body, fps=30.0, calibration_s=0.1, angles=True)
    assert rep["raw"]["frames"] == 5 and rep["aligned"]["frames"] == 5 and rep["corrected"]["frames"] == 2
    assert rep["raw"]["overall"]["max"] == pytest.approx(0.0, abs=1e-9)
    assert rep["angles"]["frames"] == 4  # IK needs every joint of the frame
    assert json.loads(json.dumps(rep)) == rep  # plain JSON, no NaN


def test_report_keys_and_format(walk_scene, body):
    _, Q, J = walk_scene
    q = Q.copy()
    q[:, body.dof("knee_l.rx")] += np.radians(10)
    _, P = forward_kinematics_batch(body, q)
    rep = evaluate_run(_result(q, P, frames=np.arange(6)), J, body, fps=30.0)
    assert tuple(rep) == REPORT_KEYS
    assert set(REPORT_KEYS) >= {"raw", "corrected", "aligned", "angles", "lost", "confidence", "frames", "fps"}
    assert rep["confidence"] is None and "confidence" in rep["notes"]
    assert rep["frames"] == 6 and rep["fps"] == 30.0
    ang = rep["angles"]
    assert list(ang["per_dof"])[:6] == ["knee_l.rx", "knee_r.rx", "hip_l.rx", "hip_r.rx", "elbow_l.rx", "elbow_r.rx"]
    assert ang["per_dof"]["knee_l.rx"]["mae"] == pytest.approx(10.0, abs=0.5)
    assert ang["per_dof"]["knee_r.rx"]["mae"] < 0.5
    assert ang["per_dof"]["root.tx"]["unit"] == "cm" and ang["per_dof"]["knee_l.rx"]["unit"] == "deg"
    wrist = ang["per_dof"]["wrist_l.rx"]
    assert not wrist["determined"] and wrist["frames"] == 0 and wrist["mae"] is None  # moves no evaluation point
    assert ang["per_dof"]["knee_l.rx"]["frames"] == 6
    assert ang["frames"] == 6 and ang["ik_error_cm"]["max"] < 0.2
    # the calibration window (the first second) holds every frame: nothing corrected to score
    assert rep["corrected"]["overall"]["mean"] is None and "every frame" in rep["notes"]["corrected"]
    assert set(rep["lost"]["per_joint"]["knee_l"]) == {
        "frames",
        "seconds",
        "longest_frames",
        "longest_seconds",
        "episodes",
    }
    text = format_report(rep)
    lines = text.splitlines()
    assert lines[0].split()[:3] == ["joint", "mean", "raw"]
    assert lines[1].split()[0] == "pelvis" and lines[len(body.point_names) + 1].split()[0] == "all"
    assert "lost: 0 of 6 frames" in text and "knee_l.rx" in text and "confidence:" in text


def test_without_angles(walk_scene, body):
    _, Q, J = walk_scene
    rep = evaluate_run(_result(Q, J), J, body, fps=30.0, angles=False)
    assert rep["angles"] is None and "angles" in rep["notes"]
    assert "angles over" not in format_report(rep)


def test_calibration_window_in_seconds():
    np.testing.assert_array_equal(calibration_window(np.arange(10, 100), 30, 1.0), np.arange(10, 100) < 40)
    np.testing.assert_array_equal(calibration_window(np.arange(0, 240), 120, 0.5), np.arange(240) < 60)
    assert not calibration_window(np.arange(5), 30, 0.0).any()
    with pytest.raises(ValueError, match="calibration"):
        calibration_window(np.arange(5), 30, -1)


def test_bad_truth_is_refused(walk_scene, body):
    _, Q, J = walk_scene
    res = _result(Q, J)
    with pytest.raises(ValueError, match=r"t\.npz: the truth has 4 frames, the result reaches frame 5"):
        evaluate_run(res, J[:4], body, fps=30.0, angles=False, source="t.npz")
    with pytest.raises(ValueError, match="t.npz: the truth has 14 joints"):
        evaluate_run(res, J[:, :14], body, fps=30.0, angles=False, source="t.npz")
    with pytest.raises(ValueError, match="fps"):
        evaluate_run(res, J, body, fps=0, angles=False)


def test_spread_over_runs(walk_scene, body):
    _, Q, J = walk_scene
    a = evaluate_run(_result(Q, J), J + [0.01, 0, 0], body, fps=30.0, angles=False)
    b = evaluate_run(_result(Q, J), J + [0.03, 0, 0], body, fps=30.0, angles=False)
    s = spread([a, b])
    assert s["raw.mean_cm"] == pytest.approx({"mean": 2.0, "min": 1.0, "max": 3.0, "runs": 2}, abs=1e-6)
    assert s["aligned.max_cm"]["max"] == pytest.approx(0.0, abs=1e-6)
    assert "angles.mae_deg" not in s
