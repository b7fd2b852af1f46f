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
