"""Scoring a run's confidence against its error: the AUC of "error > 10 cm" by low confidence, the reliability bins."""

import json

import numpy as np
import pytest

from core.evaluate.confidence import auc_low_confidence, average_ranks, reliability, score_confidence
from core.evaluate.protocol import evaluate_run, format_report
from core.model.default import default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.motion import synthetic_walk
from core.tracking.result import TrackResult


def test_average_ranks_share_ties():
    np.testing.assert_array_equal(average_ranks([3.0, 1.0, 3.0, 2.0]), [3.5, 1.0, 3.5, 2.0])


def test_exactly_anti_correlated_confidence_gives_auc_one():
    rng = np.random.default_rng(0)
    err = rng.uniform(0.0, 0.3, size=(40, 15))  # metres
    conf = 1.0 - err / 0.3  # the larger the error, the lower the confidence
    s = score_confidence(conf, err)
    assert s["auc"] == pytest.approx(1.0)
    assert s["n"] == 600 and s["n_over"] == int((err > 0.1).sum()) and s["note"] is None
    assert s["threshold_cm"] == 10
    # confidence that rises with the error is exactly wrong
    assert score_confidence(err / 0.3, err)["auc"] == pytest.approx(0.0)


def test_random_confidence_is_near_chance():
    rng = np.random.default_rng(1)
    err = rng.uniform(0.0, 0.3, size=(200, 15))
    s = score_confidence(rng.uniform(size=err.shape), err)
    assert s["auc"] == pytest.approx(0.5, abs=0.03)


def test_ties_count_half():
    bad = np.array([True, False, True, False])
    assert auc_low_confidence(np.full(4, 0.7), bad) == pytest.approx(0.5)
    # bad 0.2 and 0.5, good 0.5 and 0.9: three pairs ordered, one tied
    conf = np.array([0.2, 0.5, 0.5, 0.9])  # bad 0.2 and 0.5; good 0.5 and 0.9
    assert auc_low_confidence(conf, bad) == pytest.approx((1 + 1 + 0.5 + 1) / 4)


def test_no_bad_frames_gives_no_auc_and_a_reason():
    err = np.full((10, 15), 0.02)
    s = score_confidence(np.linspace(0, 1, 150).reshape(10, 15), err)
    assert s["auc"] is None and "no joint-frame over 10 cm" in s["note"]
    assert s["n_over"] == 0 and sum(b["n"] for b in s["reliability"]) == 150
    assert score_confidence(np.full((2, 3), 0.5), np.full((2, 3), 0.5))["note"].startswith("every joint-frame")
    assert auc_low_confidence([0.1, 0.2], [False, False]) is None


def test_reliability_bins():
    conf = np.array([0.0, 0.1, 0.3, 0.5, 0.55, 0.95, 1.0])
    bad = np.array([True, True, False, True, False, False, False])
    table = reliability(conf, bad)
    assert [b["confidence_lo"] for b in table] == [0.0, 0.2, 0.4, 0.6, 0.8]
    assert [b["n"] for b in table] == [2, 1, 2, 0, 2]  # 1.0 falls in the last bin
    assert [b["share_over_threshold"] for b in table] == [1.0, 0.0, 0.5, None, 0.0]


def test_nan_joint_frames_left_out_and_none_without_confidence():
    err = np.array([[0.2, 0.05], [np.nan, 0.01]])
    conf = np.array([[0.1, 0.9], [0.5, np.nan]])
    s = score_confidence(conf, err)
    assert s["n"] == 2 and s["auc"] == 1.0
    assert score_confidence(np.full((2, 2), np.nan), err) is None
    with pytest.raises(ValueError, match="shape"):
        score_confidence(conf[:1], err)


def _run(body, Q, confidence=None):
    _, P = forward_kinematics_batch(body, Q)
    n = len(Q)
    return TrackResult(
        np.arange(n),
        Q,
        P,
        np.full(n, 0.8),
        np.zeros((n, 0, 7)),
        np.zeros(0, np.int64),
        np.zeros(n, np.int64),
        np.zeros(n),
        np.zeros(n, np.int64),
        {},
        confidence,
    )


def test_evaluate_run_scores_the_results_confidence():
    body = default_body()
    Q = synthetic_walk(body, 12)
    _, J = forward_kinematics_batch(body, Q)
    truth = J.copy()
    wrist = body.point("wrist_r")
    truth[6:, wrist] += [0.0, 0.0, 0.3]  # the right wrist lost for the second half
    conf = np.full(J.shape[:2], 0.9)
    conf[6:, wrist] = 0.2
    rep = evaluate_run(_run(body, Q, conf), truth, body, fps=30.0, angles=False)
    c = rep["confidence"]
    assert c["auc"] == 1.0 and c["n"] == 12 * 15 and c["n_over"] == 6
    assert c["reliability"][1]["share_over_threshold"] == 1.0 and c["reliability"][4]["share_over_threshold"] == 0.0
    assert "confidence" not in rep["notes"]
    assert json.loads(json.dumps(rep)) == rep
    assert "confidence: AUC 1.000 for error > 10 cm" in format_report(rep)

    # a result without confidence (NaN: an older file, or poses that were not tracked): nothing to score
    none = evaluate_run(_run(body, Q), truth, body, fps=30.0, angles=False)
    assert none["confidence"] is None and "no per-joint confidence" in none["notes"]["confidence"]
    assert "confidence: the result holds no per-joint confidence" in format_report(none)
    # no bad joint-frame: no AUC, and the note says why
    clean = evaluate_run(_run(body, Q, conf), J, body, fps=30.0, angles=False)
    assert clean["confidence"]["auc"] is None and "no joint-frame over 10 cm" in clean["notes"]["confidence"]
    assert "confidence: AUC - (no joint-frame over 10 cm" in format_report(clean)
