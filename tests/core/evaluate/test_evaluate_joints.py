"""Joint errors, lost joints, the error table, and the volumetric comparison with gold poses."""

import numpy as np
import pytest

from core.evaluate.joints import (
    LOST_MIN_FRAMES,
    LOST_THRESHOLD,
    error_table,
    format_table,
    gold_comparison,
    joint_errors,
    lost_mask,
)


def _offsets(err):
    """Estimate and truth ``(T, J, 3)`` whose distances are ``err (T, J)`` (NaN: unknown truth)."""
    err = np.asarray(err, dtype=float)
    truth = np.zeros(err.shape + (3,))
    truth[np.isnan(err)] = np.nan
    est = np.zeros_like(truth)
    est[..., 0] = np.nan_to_num(err) * 0.6
    est[..., 2] = np.nan_to_num(err) * 0.8  # a 3-4-5 triangle: the distance is err
    return est, truth


def test_joint_errors():
    est, truth = _offsets([[0.1, 0.2], [np.nan, 0.05]])
    e = joint_errors(est, truth)
    assert e.shape == (2, 2)
    np.testing.assert_allclose(e[0], [0.1, 0.2])
    assert np.isnan(e[1, 0]) and e[1, 1] == pytest.approx(0.05)
    with pytest.raises(ValueError, match="T, J, 3"):
        joint_errors(np.zeros((2, 3, 3)), np.zeros((2, 4, 3)))
    with pytest.raises(ValueError, match="T, J, 3"):
        joint_errors(np.zeros((2, 3)), np.zeros((2, 3)))


def test_lost_needs_more_than_ten_frames():
    assert LOST_THRESHOLD == 0.15 and LOST_MIN_FRAMES == 10
    err = np.full((40, 3), 0.05)
    err[2:12, 0] = 0.2  # exactly 10 frames above 15 cm: not lost
    err[15:26, 1] = 0.2  # 11 frames: lost
    err[30:40, 2] = 0.16  # 10 frames up to the end: not lost
    err[20, 2] = 0.15  # at the threshold is not above it
    m = lost_mask(err)
    assert m.dtype == bool and m.shape == err.shape
    assert not m[:, 0].any() and not m[:, 2].any()
    np.testing.assert_array_equal(np.flatnonzero(m[:, 1]), np.arange(15, 26))
    err[29, 2] = 0.3  # now 11 frames up to the end
    np.testing.assert_array_equal(np.flatnonzero(lost_mask(err)[:, 2]), np.arange(29, 40))


def test_lost_ignores_nan():
    err = np.full((30, 2), np.nan)
    assert not lost_mask(err).any()
    err[:, 1] = 0.01
    err[5:16, 1] = 0.5  # 11 frames lost, NaN elsewhere in the other joint
    m = lost_mask(err)
    assert not m[:, 0].any()
    np.testing.assert_array_equal(np.flatnonzero(m[:, 1]), np.arange(5, 16))
    err[20:30, 0] = np.nan
    assert not lost_mask(err)[:, 0].any()


def test_lost_mask_parameters():
    err = np.array([[0.1], [0.1], [0.1], [0.0]])
    np.testing.assert_array_equal(lost_mask(err, threshold=0.05, min_frames=2)[:, 0], [True, True, True, False])
    assert not lost_mask(err, threshold=0.05, min_frames=3).any()


def test_error_table_hand_computed():
    # errors in cm: joint a 1, 2, 3, 4; joint b 10, (unknown), 20, 30
    est, truth = _offsets([[0.01, 0.10], [0.02, np.nan], [0.03, 0.20], [0.04, 0.30]])
    tab = error_table(est, truth, ["a", "b"], frames=[100, 101, 102, 103])
    # all finite errors: 1 2 3 4 10 20 30 -> mean 70/7, median 4, p95 at rank 5.7: 20 + 0.7 * 10
    assert tab["mean_cm"] == pytest.approx(10.0)
    assert tab["median_cm"] == pytest.approx(4.0)
    assert tab["p95_cm"] == pytest.approx(27.0)
    assert tab["max_cm"] == pytest.approx(30.0)
    a, b = tab["per_joint_cm"]["a"], tab["per_joint_cm"]["b"]
    assert a == pytest.approx({"mean": 2.5, "median": 2.5, "p95": 3.85, "max": 4.0})
    assert b == pytest.approx({"mean": 20.0, "median": 20.0, "p95": 29.0, "max": 30.0})
    assert tab["per_frame_cm"] == pytest.approx([5.5, 2.0, 11.5, 17.0])
    assert tab["lost_frames"] == [] and tab["lost_joints"] == {}
    assert tab["frames"] == 4
    assert set(tab) >= {"mean_cm", "median_cm", "p95_cm", "max_cm", "per_joint_cm", "lost_frames"}


def test_error_table_lost_frames_and_unknown_joint():
    err = np.full((20, 3), 0.02)
    err[4:15, 1] = 0.4  # joint b lost in frames 4..14
    err[:, 2] = np.nan  # joint c never known
    err[7, :] = np.nan  # a frame without any truth
    err[7, 1] = 0.4  # ... except b, keeping its run unbroken
    est, truth = _offsets(err)
    tab = error_table(est, truth, ["a", "b", "c"], frames=np.arange(50, 70))
    assert tab["lost_frames"] == list(range(54, 65))
    assert tab["lost_joints"] == {"b": 11}
    assert tab["per_joint_cm"]["c"] == {"mean": None, "median": None, "p95": None, "max": None}
    assert tab["per_joint_cm"]["b"]["max"] == pytest.approx(40.0)
    assert tab["per_frame_cm"][7] == pytest.approx(40.0)
    assert tab["per_frame_cm"][0] == pytest.approx(2.0)
    text = format_table(tab, ["a", "b", "c"])
    assert "lost: 11 of 20 frames" in text and "b 11" in text
    assert text.splitlines()[3].split() == ["c", "-"]


@pytest.mark.filterwarnings("error")
def test_error_table_without_frames_numbers_from_zero():
    err = np.full((12, 1), 0.5)
    est, truth = _offsets(err)
    tab = error_table(est, truth, ["a"])
    assert tab["lost_frames"] == list(range(12))
    all_unknown = error_table(*_offsets(np.full((3, 1), np.nan)), ["a"])
    assert all_unknown["mean_cm"] is None and all_unknown["per_frame_cm"] == [None, None, None]


@pytest.fixture(scope="module")
def observed():
    from core.cli.bench import _walk_scene
    from core.measure.weight import Observation, Scorer

    body, Q, grids = _walk_scene(1)
    return body, Q[0], Scorer(body, 0.02), Observation.from_grid(grids[0])


def test_gold_comparison_of_the_gold_itself(observed):
    body, q, scorer, obs = observed
    c = gold_comparison(scorer, obs, q, q)
    assert c["relative"] == 1.0
    assert c["weight"] == c["gold_weight"] == pytest.approx(float(scorer.weigh(obs, q[None])[0]))
    assert 0.5 < c["gold_weight"] <= 1.0


def test_gold_comparison_of_a_worse_pose(observed):
    body, q, scorer, obs = observed
    off = q.copy()
    off[body.dof("root.tx")] += 0.15
    c = gold_comparison(scorer, obs, off, q)
    assert c["relative"] < 0.9
    assert c["relative"] == pytest.approx(c["weight"] / c["gold_weight"])
    assert gold_comparison(scorer, obs, q, off)["relative"] > 1.1


def test_gold_comparison_empty_observation(observed):
    from core.measure.weight import Observation

    body, q, scorer, _ = observed
    empty = Observation(np.zeros((10, 10, 10), np.uint8), np.zeros(3), 0.02)
    c = gold_comparison(scorer, empty, q, q)
    assert c["gold_weight"] == 0.0 and c["relative"] is None
