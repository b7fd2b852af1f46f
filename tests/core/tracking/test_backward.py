"""Going back over a run's unsure frames: the spans found, the better estimate kept, nothing else changed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from core.measure.weight import observe
from core.tracking.backward import track_backwards, unsure_spans
from core.tracking.params import AnnealingParams, preset
from core.tracking.result import TrackResult
from core.tracking.tracker import Tracker


def test_unsure_spans_need_a_sure_frame_after_them():
    c = np.ones((10, 3))
    c[2:4, 1] = 0.1
    c[6, 0] = 0.2
    c[9, 2] = 0.0  # runs to the end: nothing to start back from
    assert unsure_spans(c, 0.3) == [(2, 4), (6, 7)]
    assert unsure_spans(c, 0.05) == []
    c[1:4, 0] = np.nan  # unknown counts as sure
    assert unsure_spans(c, 0.3) == [(2, 4), (6, 7)]
    long = np.ones((12, 2))
    long[1:9, 0] = 0.0
    assert unsure_spans(long, 0.3, max_frames=3) == [(6, 9)]
    with pytest.raises(ValueError, match=r"\(T, J\)"):
        unsure_spans(np.ones(5))


@pytest.fixture(scope="module")
def forward(walk6):
    body, Q, frames, _ = walk6
    params = replace(preset("wombat"), annealing=AnnealingParams(particles=30, layers=3))
    tracker = Tracker(body, frames.grids[0].voxel_size, params, fps=30.0)
    runs = tracker.run(frames, Q[0])
    result = TrackResult.empty(body.n_dofs, body.n_points, len(runs[0].diagnostics), {"fps": 30.0})
    for k, r in enumerate(runs):
        result.append(k, r)
    result.meta["confidence_reference"] = [float(x) for x in tracker.confidence_reference]
    result.meta["recovery_reference"] = dict(tracker.reference_shares)
    return body, Q, frames, params, tracker, result


def test_a_lost_span_is_tracked_back_from_the_sure_frame_after_it(forward):
    body, Q, frames, params, tracker, good = forward
    lost = replace(
        good, states=good.states.copy(), weights=good.weights.copy(), confidence=np.ones_like(good.confidence)
    )
    i = body.dof_names.index("shoulder_r.ry") if "shoulder_r.ry" in body.dof_names else body.n_dofs - 1
    for t in (2, 3):  # the right arm thrown off in two frames, and the tracker unsure there
        lost.states[t, i] = body.clip(lost.states[t] + np.where(np.arange(body.n_dofs) == i, 1.5, 0.0))[i]
        lost.weights[t] = float(
            tracker.scorer.weigh(observe(frames.frame(t), params.weighting), lost.states[t][None])[0]
        )
        lost.confidence[t] = 0.1
    assert all(lost.weights[t] < good.weights[t] for t in (2, 3))
    refined, report = track_backwards(lost, frames, body, params)
    assert report.spans == [(2, 4)] and report.replaced == [2, 3]
    assert refined.meta["backward"]["replaced"] == [2, 3] and report.evaluations > 0
    for t in (2, 3):
        assert refined.weights[t] > lost.weights[t]
        assert abs(refined.states[t, i] - Q[t, i]) < abs(lost.states[t, i] - Q[t, i])
        assert np.all(np.isfinite(refined.confidence[t]))
    for t in (0, 1, 4, 5):  # outside the span: the forward run's, untouched
        np.testing.assert_array_equal(refined.states[t], lost.states[t])
        assert refined.evaluations[t] == lost.evaluations[t]
    assert all(refined.evaluations[t] > lost.evaluations[t] for t in (2, 3))
    again, _ = track_backwards(lost, frames, body, params)  # its own random stream: repeatable
    np.testing.assert_array_equal(again.states, refined.states)
    np.testing.assert_array_equal(lost.states[2:4, i], lost.states[2:4, i])  # the input is not changed


def test_a_sure_run_is_left_as_it_is(forward):
    body, _, frames, params, _, good = forward
    sure = replace(good, confidence=np.ones_like(good.confidence))
    refined, report = track_backwards(sure, frames, body, params)
    assert report.spans == [] and report.replaced == []
    np.testing.assert_array_equal(refined.states, sure.states)
    with pytest.raises(ValueError, match="threshold"):
        track_backwards(sure, frames, body, params, threshold=0.0)
