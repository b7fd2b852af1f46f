"""Adapting where the shapes sit in their segments to one frame's volume (``adapt="truth+shapes"``)."""

import numpy as np
import pytest

from core.measure.weight import Observation, Scorer
from core.tracking.shape_fit import fit_shapes, shift_shapes


def test_a_displaced_trunk_is_put_back(walk6):
    """The model's thorax shapes displaced by 5 cm, along one axis or another, against the walk's carved
    volume: the fit brings them back to the same place (within a grid step) and a better weight than the
    undisplaced model's; the rasterised new body weighs what the fit promised; joints and evaluation
    points do not move."""
    from core.model.kinematics import forward_kinematics

    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(0))
    original = Scorer(body, 0.02).weigh(obs, Q[0][None])[0]
    places, weights = [], []
    for d in ((0.05, 0.0, 0.0), (0.0, 0.0, 0.05), (0.0, -0.05, 0.0)):
        off = shift_shapes(body, {"thorax": d})
        np.testing.assert_allclose(forward_kinematics(off, Q[0])[1], J[0], atol=1e-9)
        fit = fit_shapes(off, Q[0], obs, ["thorax"], reach=0.08, step=0.01)
        assert fit.weight_after > max(original, fit.weight_before)
        assert Scorer(fit.body, 0.02).weigh(obs, Q[0][None])[0] == pytest.approx(fit.weight_after, abs=2e-3)
        np.testing.assert_allclose(forward_kinematics(fit.body, Q[0])[1], J[0], atol=1e-9)
        places.append(np.add(d, fit.shifts["thorax"]))
        weights.append(fit.weight_after)
    assert np.ptp(np.array(places), axis=0).max() <= 0.015
    assert np.ptp(weights) < 0.005


def test_bad_arguments_are_refused(walk6):
    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(0))
    with pytest.raises(ValueError, match="not segments"):
        fit_shapes(body, Q[0], obs, ["tail"])
    with pytest.raises(ValueError, match="step"):
        fit_shapes(body, Q[0], obs, ["thorax"], reach=0.01, step=0.02)


def test_track_adapts_shapes_and_records_them(scene8, tmp_path):
    from core.tracking.params import FilterParams
    from core.tracking.result import TrackResult
    from core.tracking.run import track

    folder, Q, J = scene8
    p = FilterParams.from_dict(
        {"partitioning": {"scheme": "hierarchical"}, "annealing": {"particles": 10, "layers": 2}}
    )
    r = track(folder, tmp_path / "s.npz", p, adapt="truth+shapes", stop=2)
    a = TrackResult.load(tmp_path / "s.npz").meta["adapt"]
    assert a["kind"] == "truth+shapes" and "factors" in a
    assert set(a["shape_shifts_m"]) <= {"pelvis", "abdomen", "thorax"}
    assert a["shape_weight"][1] >= a["shape_weight"][0]
    assert len(r) == 2


def test_shapes_made_too_thick_or_too_thin_are_sized_back(walk6):
    """The thighs' radii and the thorax's depth scaled off the walk's own body: the size fit scales them back
    (within two grid steps), weighs more than before, and moves no joint."""
    from core.model.kinematics import forward_kinematics
    from core.tracking.shape_fit import fit_sizes, scale_sizes

    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(0))
    off = scale_sizes(
        body, {"thigh_l": {"r1": 1.3, "r2": 1.3}, "thigh_r": {"r1": 1.3, "r2": 1.3}, "thorax": {"r2": 0.8}}
    )
    groups = (("thorax",), ("thigh_l", "thigh_r"))
    fit = fit_sizes(off, Q[0], obs, groups, step=0.05)
    assert fit.weight_after > fit.weight_before
    thighs = fit.factors["thigh_l+thigh_r"]
    assert thighs["r1"] * 1.3 == pytest.approx(1.0, abs=0.1) and thighs["r2"] * 1.3 == pytest.approx(1.0, abs=0.1)
    assert fit.factors["thorax"]["r2"] * 0.8 == pytest.approx(1.0, abs=0.1)
    left, right = (fit.body.segments[fit.body.segment_index(n)].shapes[0] for n in ("thigh_l", "thigh_r"))
    assert (left.r1, left.r2) == (right.r1, right.r2)  # left and right scaled alike
    np.testing.assert_allclose(forward_kinematics(fit.body, Q[0])[1], J[0], atol=1e-9)
    assert Scorer(fit.body, 0.02).weigh(obs, Q[0][None])[0] == pytest.approx(fit.weight_after, abs=1e-6)
    with pytest.raises(ValueError, match="size fit"):
        fit_sizes(body, Q[0], obs, groups, low=1.1)


def test_track_adapts_sizes_and_records_them(scene8, tmp_path):
    from core.tracking.params import FilterParams
    from core.tracking.result import TrackResult
    from core.tracking.run import track

    folder, Q, J = scene8
    p = FilterParams.from_dict(
        {"partitioning": {"scheme": "hierarchical"}, "annealing": {"particles": 10, "layers": 2}}
    )
    track(folder, tmp_path / "s.npz", p, adapt="truth+sizes", stop=2)
    a = TrackResult.load(tmp_path / "s.npz").meta["adapt"]
    assert a["kind"] == "truth+sizes" and "factors" in a and "shape_shifts_m" in a
    assert a["size_weight"][1] >= a["size_weight"][0]
    assert all(0.7 <= v <= 1.5 for f in a["size_factors"].values() for v in f.values())


def test_sizes_and_shapes_are_fitted_over_the_first_frames(scene8, tmp_path):
    """``truth+sizes`` fits the cross-sections and the trunk's shapes over the volume calibration's frames
    (the run's first frame first), each posed from its truth joints: the weight it records at the end is
    the adapted model's mean weight over those frames, and each step raised that mean."""
    from core.measure.weight import observe
    from core.model.ik import solve_ik, solve_ik_warm
    from core.model.kinematics import forward_kinematics_batch
    from core.model.xml import loads_body
    from core.tracking.params import FilterParams
    from core.tracking.result import TrackResult
    from core.tracking.run import track
    from core.tracking.shape_fit import weigh_frames
    from core.tracking.volume_calibration import calibration_frames
    from core.volume.scene import Frames

    folder, Q, J = scene8
    p = FilterParams.from_dict(
        {"partitioning": {"scheme": "hierarchical"}, "annealing": {"particles": 10, "layers": 2}}
    )
    track(folder, tmp_path / "s.npz", p, adapt="truth+sizes", stop=2)
    r = TrackResult.load(tmp_path / "s.npz")
    a = r.meta["adapt"]
    frames = Frames(folder)
    try:
        expected = calibration_frames(len(frames), 0, frames.fps)
        assert a["size_frames"] == a["shape_frames"] == expected and len(expected) == 5
        body = loads_body(r.meta["model_xml"])
        states = [solve_ik(body, J[0]).state]
        for i in expected[1:]:
            states.append(solve_ik_warm(body, J[i], x0=states[-1]).state)
        observations = [observe(frames.frame(i), p.weighting) for i in expected]
        T, _ = forward_kinematics_batch(body, np.stack(states))
        w = weigh_frames(Scorer(body, frames.voxel_size, p.weighting), observations, T)
    finally:
        frames.close()
    assert w == pytest.approx(a["shape_weight"][1], abs=2e-3)
    assert a["shape_weight"][1] >= a["shape_weight"][0] >= a["size_weight"][0]
