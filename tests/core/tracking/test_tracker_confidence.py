"""The tracker's per-joint confidence: computed after the estimate without changing it, low where a limb is off
its voxels (and below it in the body's tree) or the weight falls, against the best fit so far rather than the
first frame's, saved in the result and read back (NaN from files without it)."""

from dataclasses import replace

import numpy as np
import pytest

from core.model.kinematics import forward_kinematics_batch
from core.tracking.filter import AnnealedParticleFilter
from core.tracking.params import AnnealingParams, FilterParams
from core.tracking.result import ARRAYS, TrackResult
from core.tracking.run import track
from core.tracking.tracker import CONFIDENCE_FULL, CONFIDENCE_POWER, CONFIDENCE_WINDOW, Tracker

PARAMS = replace(FilterParams(), annealing=AnnealingParams(particles=30, layers=4, seed=3))


class WithoutConfidence(Tracker):
    """The tracker as it is without the confidence step."""

    def track_frame(self, obs, previous, before=None):
        return AnnealedParticleFilter.track_frame(self, obs, previous, before)


def test_confidence_leaves_the_tracking_bit_for_bit(walk6):
    body, Q, frames, J = walk6
    runs = []
    for cls in (Tracker, WithoutConfidence):
        tr = cls(body, 0.02, PARAMS, fps=30.0)
        runs.append((tr, tr.run(frames, Q[0])))
    (a, with_c), (b, without) = runs
    for ra, rb in zip(with_c, without):
        np.testing.assert_array_equal(ra.state, rb.state)
        np.testing.assert_array_equal(ra.points, rb.points)
        assert ra.weight == rb.weight and ra.evaluations == rb.evaluations and ra.recovered == rb.recovered
        np.testing.assert_array_equal(ra.diagnostics[:, :6], rb.diagnostics[:, :6])
        assert rb.confidence is None
        assert ra.confidence.shape == (body.n_points,) and np.all((ra.confidence >= 0) & (ra.confidence <= 1))
    assert a.rng.bit_generator.state == b.rng.bit_generator.state  # no random number drawn
    assert a.recent_weights == [r.weight for r in with_c]


def test_low_where_a_limb_is_off_its_voxels(walk6):
    body, Q, frames, J = walk6
    tr = Tracker(body, 0.02, PARAMS, fps=30.0)
    obs = tr.observe(frames.frame(2))
    good = tr.confidence(obs, Q[2], 0.8)
    assert good.min() > 0.5  # the true pose lies on its voxels
    off = Q[2].copy()
    off[body.dof("shoulder_r.rx")] += np.radians(90)  # the right arm swung off its voxels
    c = tr.confidence(obs, off, 0.8)
    arm = [body.point(n) for n in ("elbow_r", "wrist_r")]
    assert c[arm].max() < good[arm].min() - 0.2
    np.testing.assert_allclose(c[body.point("ankle_l")], good[body.point("ankle_l")], atol=0.02)
    assert tr.scorer.evaluations == 2  # one count of the estimate each


def test_a_falling_weight_lowers_every_joint(walk6):
    body, Q, frames, J = walk6
    tr = Tracker(body, 0.02, PARAMS, fps=30.0)
    obs = tr.observe(frames.frame(1))
    first = tr.confidence(obs, Q[1], 0.4)  # a run's first frame: nothing to fall from
    tr.recent_weights = [0.8] * CONFIDENCE_WINDOW
    steady = tr.confidence(obs, Q[1], 0.8)
    np.testing.assert_allclose(first, steady)
    tr.recent_weights = [0.8] * CONFIDENCE_WINDOW
    fallen = tr.confidence(obs, Q[1], 0.4)
    assert np.all(fallen < steady) and np.all(fallen <= (0.5 / CONFIDENCE_FULL) ** CONFIDENCE_POWER + 1e-12)
    assert len(tr.recent_weights) == CONFIDENCE_WINDOW


def test_saved_loaded_and_resumed(scene8, tmp_path):
    folder, Q, J = scene8
    p = FilterParams().with_annealing(particles=20, layers=3, elites=2, seed=5)
    whole = track(folder, tmp_path / "whole.npz", p, adapt="none")
    assert "confidence" not in ARRAYS  # optional: older files lack it
    r = TrackResult.load(tmp_path / "whole.npz")
    assert r.confidence.shape == (8, 15) and np.isfinite(r.confidence).all()
    np.testing.assert_array_equal(r.confidence, whole.confidence)

    polls = []
    out = tmp_path / "part.npz"
    track(folder, out, p, adapt="none", should_stop=lambda: polls.append(1) or len(polls) > 3)
    resumed = track(folder, out, p, adapt="none", resume=True)
    np.testing.assert_array_equal(resumed.confidence, whole.confidence)  # the recent weights carried over

    # a file written before confidence existed loads with NaN
    arrays = {k: getattr(r, k) for k in ARRAYS}
    import json

    meta = np.array(json.dumps({"format": "wombat-result", "version": 1, **r.meta}))
    old = tmp_path / "old.npz"
    np.savez(old, meta=meta, **arrays)
    o = TrackResult.load(old)
    assert o.confidence.shape == (8, 15) and np.isnan(o.confidence).all()
    np.testing.assert_array_equal(o.states, r.states)
    bad = tmp_path / "bad.npz"
    np.savez(bad, meta=meta, confidence=np.zeros((3, 15)), **arrays)
    with pytest.raises(Exception, match="confidence has shape"):
        TrackResult.load(bad)


def test_points_and_result_rows_agree(walk6):
    body, Q, frames, J = walk6
    _, P = forward_kinematics_batch(body, Q[:1])
    res = TrackResult.empty(body.n_dofs, body.n_points, 0, {})
    assert res.confidence.shape == (0, body.n_points)
    tr = Tracker(body, 0.02, PARAMS, fps=30.0)
    r = tr.run(frames, Q[0], indices=[0])[0]
    res.diagnostics = np.zeros((0,) + r.diagnostics.shape)
    res.append(0, r)
    np.testing.assert_array_equal(res.confidence, r.confidence[None])
    assert P.shape[1] == res.confidence.shape[1]


def test_a_lost_upper_arm_takes_the_forearm_with_it(walk6):
    """The confidence is chained down the body's tree: a joint is no surer than the joints above it. The upper
    arm swung off its voxels lowers the elbow and the wrist alike; the forearm alone swung off lowers the
    wrist, not the shoulder."""
    body, Q, frames, J = walk6
    tr = Tracker(body, 0.02, PARAMS, fps=30.0)
    obs = tr.observe(frames.frame(2))
    good = tr.confidence(obs, Q[2], 0.8)
    shoulder, elbow, wrist = (body.point(n) for n in ("shoulder_r", "elbow_r", "wrist_r"))
    upper = Q[2].copy()
    upper[body.dof("shoulder_r.rx")] += np.radians(90)
    c = tr.confidence(obs, upper, 0.8)
    assert c[wrist] <= c[elbow] + 1e-12 and c[elbow] < good[elbow] - 0.2
    fore = Q[2].copy()
    fore[body.dof("elbow_r.rx")] += np.radians(90)
    c = tr.confidence(obs, fore, 0.8)
    assert c[wrist] < good[wrist] - 0.2
    assert c[shoulder] == pytest.approx(good[shoulder], abs=0.02)
    for j, s in enumerate(body.point_segment):  # everywhere: no joint surer than the one above it
        p = body.parents[s]
        while p >= 0 and p not in body.point_segment:
            p = body.parents[p]
        if p >= 0:
            assert c[j] <= c[list(body.point_segment).index(p)] + 1e-12


def test_a_wrong_first_frame_does_not_spoil_the_reference(walk6):
    """The fit is against the best share so far and the other side's: a run whose first pose has the arm off its
    voxels is unsure of it there (the other arm fits), sure of it once it fits, and unsure again when it goes off;
    the reference never falls."""
    body, Q, frames, J = walk6
    obs = Tracker(body, 0.02, PARAMS).observe(frames.frame(2))
    fresh = Tracker(body, 0.02, PARAMS, fps=30.0).confidence(obs, Q[2], 0.8)
    off = Q[2].copy()
    off[body.dof("shoulder_r.rx")] += np.radians(90)
    tr = Tracker(body, 0.02, PARAMS, fps=30.0)
    first = tr.confidence(obs, off, 0.8)  # a wrong first frame: nothing better seen yet but the other arm
    ref = tr.confidence_reference.copy()
    arm = [body.point(n) for n in ("elbow_r", "wrist_r")]
    fellow = [body.point(n) for n in ("elbow_l", "wrist_l")]
    np.testing.assert_allclose(first[fellow], 1.0)
    assert first[arm].max() < 0.5  # the left arm fits where the right one does not
    legs = [body.point(n) for n in ("hip_l", "knee_l", "ankle_l", "hip_r", "knee_r", "ankle_r")]
    assert first[legs].min() > 0.7  # the legs fit on both sides, much alike
    np.testing.assert_allclose(tr.confidence(obs, Q[2], 0.8), fresh)  # the arm fits: as sure as a fresh run
    assert np.all(tr.confidence_reference >= ref)
    assert tr.confidence(obs, off, 0.8)[arm].max() < fresh[arm].min() - 0.2
