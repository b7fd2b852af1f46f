"""Whole-body re-start mid-run (partitioning.restart): a frame that weighs far less than the recent ones is
searched afresh from its voxels; the result records it, saved, loaded and resumed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from core.tracking.params import FilterParams, PartitionParams
from core.tracking.result import TrackResult
from core.tracking.tracker import Tracker


def _params(restart: float) -> FilterParams:
    p = FilterParams().with_annealing(particles=10, layers=2, elites=1, seed=2)
    return replace(p, partitioning=PartitionParams(restart=restart))


def _lost(body, state):
    """``state`` turned half round and moved 30 cm: a pose the small search cannot come back from."""
    q = state.copy()
    q[body.dof("root.rz")] += np.pi
    q[body.dof("root.tx")] += 0.3
    return body.clip(q)


def test_a_lost_frame_is_searched_afresh_and_kept_when_it_weighs_more(walk6):
    body, Q, frames, J = walk6
    tracker = Tracker(body, 0.02, _params(0.9), fps=30.0)
    first = tracker.track_frame(tracker.observe(frames.frame(0)), Q[0])
    assert first.restarted is False  # a run's first frame has nothing to compare with
    obs = tracker.observe(frames.frame(1))
    lost = tracker.track_frame(obs, _lost(body, Q[0]), Q[0])
    assert lost.restarted is True
    assert lost.weight > 0.9 * first.weight
    assert lost.weight == pytest.approx(tracker.scorer.weigh(obs, lost.state[None])[0])
    assert np.linalg.norm(lost.points - J[1], axis=1).mean() < 0.06
    assert lost.evaluations > 1000  # the search's weighings are counted in the frame's
    # the frame after a re-start has no motion prior: the jump to the found pose is no motion
    seen = []
    predict = tracker.predict
    tracker.predict = lambda state, before: seen.append(before) or predict(state, before)
    tracker.track_frame(tracker.observe(frames.frame(2)), lost.state, Q[0])
    assert seen == [None]


def test_off_by_default_and_a_good_frame_is_not_restarted(walk6):
    body, Q, frames, J = walk6
    assert FilterParams().partitioning.restart == 0.0
    off = Tracker(body, 0.02, _params(0.0), fps=30.0)
    on = Tracker(body, 0.02, _params(0.5), fps=30.0)
    a = off.run(frames, Q[0], indices=[0, 1, 2])
    b = on.run(frames, Q[0], indices=[0, 1, 2])
    assert [r.restarted for r in a] == [r.restarted for r in b] == [False] * 3
    for x, y in zip(a, b):  # nothing fired: the same frames, the same random stream
        np.testing.assert_array_equal(x.state, y.state)
        assert x.evaluations == y.evaluations
    assert off.rng.bit_generator.state == on.rng.bit_generator.state


def _result(n: int, restarted=None) -> TrackResult:
    r = TrackResult.empty(3, 2, 1, {"fps": 30.0})
    for k in range(n):

        class F:
            state, points, weight = np.full(3, k, float), np.zeros((2, 3)), 0.5
            diagnostics, partition_of_layer, evaluations, seconds = np.zeros((1, 7)), np.zeros(1), 10, 0.1

        if restarted is not None:
            F.restarted = restarted[k]
        r.append(k, F())
    return r


def test_the_result_records_restarted_frames_and_saves_them(tmp_path):
    r = _result(3, [False, True, False])
    assert r.restarted.dtype == bool and r.restarted.tolist() == [False, True, False]
    r.save(tmp_path / "r.npz")
    back = TrackResult.load(tmp_path / "r.npz")
    assert back.restarted.tolist() == [False, True, False]
    r.export(tmp_path / "r.json", "json")
    import json

    assert json.loads((tmp_path / "r.json").read_text())["restarted"] == [False, True, False]
    assert _result(2).restarted.tolist() == [False, False]  # frames that say nothing: not re-started


def test_a_file_without_restarted_loads_as_none_restarted_and_a_bad_one_is_refused(tmp_path):
    r = _result(2, [True, False])
    r.save(tmp_path / "r.npz")
    with np.load(tmp_path / "r.npz") as data:
        arrays = {k: data[k] for k in data.files}
    older = {k: v for k, v in arrays.items() if k != "restarted"}
    np.savez(tmp_path / "old.npz", **older)
    assert TrackResult.load(tmp_path / "old.npz").restarted.tolist() == [False, False]
    np.savez(tmp_path / "bad.npz", **{**older, "restarted": np.zeros(5, bool)})
    from core.errors import ResultFileError

    with pytest.raises(ResultFileError, match=r"restarted has shape \(5,\).*expected \(2,\) flags"):
        TrackResult.load(tmp_path / "bad.npz")


def test_a_run_interrupted_after_a_restarted_frame_resumes_bit_for_bit(scene8, tmp_path):
    """The frame after a re-start has no motion prior in the run and in its resumed copy alike."""
    from core.tracking.params import TransitionParams
    from core.tracking.run import track

    folder, Q, J = scene8
    p = replace(_params(0.999), transition=TransitionParams(velocity=0.7))  # nearly every drop re-starts
    whole = track(folder, tmp_path / "whole.npz", p, adapt="none", stop=4)
    assert whole.restarted.any() and not whole.restarted[0]
    first = int(np.flatnonzero(whole.restarted)[0])
    polls = []
    part = track(
        folder,
        tmp_path / "part.npz",
        p,
        adapt="none",
        stop=4,
        should_stop=lambda: polls.append(1) or len(polls) > first + 1,
    )
    assert len(part) == first + 1 and part.restarted[-1]
    from core.app import RunSpec, prepare

    spec = RunSpec(folder, tmp_path / "part.npz", p, adapt="none", stop=4, resume=True)
    with prepare(spec, previous=TrackResult.load(tmp_path / "part.npz")) as ready:
        assert ready.resumed and ready.before is None  # the last frame re-started: no motion prior from it
    resumed = track(folder, tmp_path / "part.npz", p, adapt="none", stop=4, resume=True)
    np.testing.assert_array_equal(resumed.restarted, whole.restarted)
    for k in ("states", "points", "weights", "evaluations"):
        np.testing.assert_array_equal(getattr(resumed, k), getattr(whole, k), err_msg=k)
    assert TrackResult.load(tmp_path / "part.npz").restarted.tolist() == whole.restarted.tolist()
