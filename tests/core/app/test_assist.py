"""Assisted annotation, headless: fitting a hand-set pose to the voxels, propagating and interpolating
poses, and the document's proposals (never over a gold pose or a hand edit)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.app.document import Document
from core.app.document.assist import (
    FitFrames,
    FitOptions,
    Propagation,
    dof_mask,
    fit_to_volume,
    interpolate,
    interpolate_gap,
)
from core.errors import WombatError
from core.model.kinematics import forward_kinematics_numpy


@pytest.fixture
def doc(project_file):
    d = Document()
    assert d.open_project(project_file)
    return d


def _error_cm(doc, q) -> float:
    _, P = forward_kinematics_numpy(doc.body, np.asarray(q)[None])
    return float(np.linalg.norm(P[0] - doc.truth_joints(), axis=1).mean() * 100)


def _perturbed(doc, seed=1, angle=0.12, position=0.04):
    rng = np.random.default_rng(seed)
    body = doc.body
    return body.clip(doc.state + rng.normal(size=body.n_dofs) * np.where(body.dof_axis < 3, position, angle))


def test_fit_to_volume_brings_a_rough_pose_closer_and_never_weighs_less(doc):
    doc.set_frame(2)
    rough = _perturbed(doc)
    fit = fit_to_volume(doc.body, rough, doc.grid, doc.project.parameters)
    assert fit.weight_after > fit.weight_before + 0.05
    assert _error_cm(doc, fit.state) < 0.6 * _error_cm(doc, rough)
    assert doc.body.within_limits(fit.state)
    again = fit_to_volume(doc.body, rough, doc.grid, doc.project.parameters)  # the same seed, the same pose
    assert np.array_equal(again.state, fit.state)
    # weighed as the document weighs: the document shows the fitted pose with the weight the fit says
    doc.set_state(fit.state)
    assert doc.weight == pytest.approx(fit.weight_after)


def test_fit_keeps_the_start_pose_where_nothing_weighs_more(doc):
    """One particle of two and one layer can find nothing better than a pose already fitted."""
    doc.set_frame(1)
    best = fit_to_volume(doc.body, doc.state, doc.grid, doc.project.parameters).state
    w0 = fit_to_volume(doc.body, best, doc.grid, doc.project.parameters).weight_before
    for seed in range(4):
        fit = fit_to_volume(
            doc.body, best, doc.grid, doc.project.parameters, seed=seed, options=FitOptions(particles=2, layers=1)
        )
        assert fit.weight_before == pytest.approx(w0) and fit.weight_after >= fit.weight_before
        if fit.weight_after == fit.weight_before:
            assert np.array_equal(fit.state, best)


def test_fit_of_one_joint_moves_only_its_dofs(doc):
    doc.set_frame(3)
    body = doc.body
    rough = doc.state
    i = body.dof_names.index("knee_l.rx")
    rough[i] += math.radians(25.0)
    rough = body.clip(rough)
    fit = fit_to_volume(body, rough, doc.grid, doc.project.parameters, dofs=["knee_l"])
    moved = np.flatnonzero(fit.state != rough)
    assert set(moved) <= {body.dof_names.index(n) for n in body.dof_names if n.startswith("knee_l.")}
    assert abs(fit.state[i] - doc.state[i]) < abs(rough[i] - doc.state[i])
    assert fit.weight_after > fit.weight_before


def test_dof_choices_and_bad_ones(doc):
    body = doc.body
    assert dof_mask(body, None).all()
    assert np.flatnonzero(dof_mask(body, [0, 5])).tolist() == [0, 5]
    assert dof_mask(body, "root").sum() == 6
    assert dof_mask(body, np.arange(body.n_dofs) < 3).sum() == 3
    with pytest.raises(ValueError, match="DOF indices from 0"):
        dof_mask(body, [body.n_dofs])
    with pytest.raises(ValueError, match="neither a DOF nor a joint"):
        dof_mask(body, ["tail"])
    with pytest.raises(ValueError, match="mask must have"):
        dof_mask(body, [True, False])
    with pytest.raises(ValueError, match="none chosen"):
        fit_to_volume(body, doc.state, doc.grid, doc.project.parameters, dofs=[])
    with pytest.raises(ValueError, match="fit.particles"):
        FitOptions(particles=1)
    with pytest.raises(ValueError, match="fit.spread_angle"):
        FitOptions(spread_angle=0.0)


def test_interpolation_goes_the_short_way_round_within_limits(doc):
    body = doc.body
    rz, knee = body.dof_names.index("root.rz"), body.dof_names.index("knee_l.rx")
    a, b = body.rest_state(), body.rest_state()
    a[rz], b[rz] = math.radians(170.0), math.radians(-170.0)
    a[knee], b[knee] = body.lower[knee], body.lower[knee] + 0.4
    mid = interpolate(body, a, b, 0.5)
    assert abs(abs(mid[rz]) - math.pi) < 1e-9  # through 180°, not through 0°
    assert mid[knee] == pytest.approx(body.lower[knee] + 0.2)
    quarter = interpolate(body, a, b, 0.25)
    assert math.degrees(quarter[rz]) == pytest.approx(175.0)
    assert np.array_equal(interpolate(body, a, b, 0.0), body.clip(a))
    gap = interpolate_gap(body, 2, a, 6, b)
    assert sorted(gap) == [3, 4, 5] and np.allclose(gap[4], mid)
    assert interpolate_gap(body, 2, a, 3, b) == {}
    with pytest.raises(ValueError, match="t must be from 0 to 1"):
        interpolate(body, a, b, 1.5)
    with pytest.raises(ValueError, match="does not come after"):
        interpolate_gap(body, 4, a, 4, b)


def test_propagation_tracks_on_and_passes_anchors_through(doc):
    volumes = doc.project.resolve(doc.project.volumes)
    params = doc.project.parameters
    start = doc.state
    doc.set_frame(2)
    anchor = doc.state
    job = Propagation(doc.body, volumes, params, 0, start, 4, anchors={2: anchor}, n_frames=doc.n_frames, threads=1)
    assert job.frames == [1, 3, 4] and job.total == 3
    poses = job.execute()
    assert job.status == "finished" and job.error is None and sorted(poses) == [1, 3, 4]
    for k, q in poses.items():
        doc.set_frame(k)
        assert _error_cm(doc, q) < 6.0  # the filter on 4 small cameras
        assert 0 < job.weights()[k] <= 1
    # the same parameters, the same poses: the filter's seed
    again = Propagation(doc.body, volumes, params, 0, start, 4, anchors={2: anchor}, n_frames=doc.n_frames).execute()
    assert all(np.array_equal(again[k], poses[k]) for k in poses)
    backwards = Propagation(doc.body, volumes, params, 5, start, 9, direction=-1, n_frames=doc.n_frames)
    assert backwards.frames == [4, 3, 2, 1, 0]


def test_propagation_cancels_and_refuses_bad_input(doc):
    volumes = doc.project.resolve(doc.project.volumes)
    params = doc.project.parameters
    job = Propagation(doc.body, volumes, params, 0, doc.state, 5, n_frames=doc.n_frames)
    job.cancel()
    assert job.execute() == {} and job.status == "cancelled"
    with pytest.raises(ValueError, match="number of frames must be a whole number from 1"):
        Propagation(doc.body, volumes, params, 0, doc.state, 0)
    with pytest.raises(ValueError, match="no frames after frame 5"):
        Propagation(doc.body, volumes, params, 5, doc.state, 3, n_frames=6)
    broken = Propagation(doc.body, volumes.parent / "missing", params, 0, doc.state, 2)
    broken.execute()
    assert broken.status == "failed" and "missing" in broken.error


def test_fit_frames_fits_each_pose(doc):
    doc.set_frame(4)
    rough = _perturbed(doc, seed=3)
    job = doc.fit_frames({4: rough})
    poses = job.execute()
    assert job.status == "finished" and sorted(poses) == [4]
    assert job.weights()[4] > job.before[4]
    assert _error_cm(doc, poses[4]) < _error_cm(doc, rough)
    assert isinstance(job, FitFrames)


def test_proposals_never_go_over_gold_poses_or_hand_edits(doc):
    body = doc.body
    i = body.dof_names.index("elbow_l.rx")
    doc.set_frame(1)
    doc.set_state(_perturbed(doc))
    hand = doc.state
    doc.set_frame(2)
    assert doc.save_gold()
    gold = doc.gold_state(2)
    doc.set_frame(3)
    offered = {k: np.where(np.arange(body.n_dofs) == i, 0.5, body.rest_state()) for k in (1, 2, 3, 4)}
    applied, replaced, kept = doc.propose(offered)
    assert sorted(applied) == [3, 4] and replaced == {} and kept == [1, 2]
    assert np.array_equal(doc.edited_state(1), hand) and np.array_equal(doc.gold_state(2), gold)
    assert doc.proposed_frames == [3, 4] and doc.pose_source == "proposed"
    assert doc.edited_frames == [1, 3, 4] and doc.dirty
    assert doc.user_pose_frames().keys() == {1, 2}
    # touched, a proposal is the user's: a new proposal keeps it, withdrawing leaves it
    q = doc.state
    q[i] = 0.7
    doc.set_state(q)
    assert doc.pose_source == "edited" and doc.proposed_frames == [4]
    assert doc.propose({3: offered[3]})[2] == [3]
    assert doc.withdraw(offered) == [4] and doc.edited_frames == [1, 3]
    # a proposal replaces an untouched proposal, and says which
    doc.propose({4: offered[4]})
    second = {4: body.rest_state()}
    assert list(doc.propose(second)[1]) == [4]
    with pytest.raises(WombatError, match="sequence has 6 frames"):
        doc.propose({9: offered[4]})


def test_accepting_stores_gold_poses_and_is_undone(doc, project_file):
    from core.project.file import load_project

    body = doc.body
    states = {k: body.rest_state() + 0.01 * k for k in (3, 4)}
    doc.propose(states)
    doc.set_frame(3)
    assert doc.pose_source == "proposed"
    assert doc.accept() == [3, 4]
    assert doc.gold_frames == [3, 4] and doc.proposed_frames == [] and doc.edited_frames == []
    assert doc.pose_source == "gold"
    assert sorted(load_project(project_file).gold_states()) == [3, 4]  # written at once
    accepted = {k: doc.gold_state(k) for k in (3, 4)}
    assert doc.unaccept(accepted) == [3, 4]
    assert doc.gold_frames == [] and doc.proposed_frames == [3, 4] and doc.pose_source == "proposed"
    assert load_project(project_file).gold_states() == {}


def test_gold_gaps_and_their_interpolation(doc):
    for k in (1, 4):
        doc.set_frame(k)
        q = doc.state
        assert doc.save_gold(k, q)
    assert doc.gold_gap(2) == (1, 4) and doc.gold_gap(1) == (1, 4) and doc.gold_gap(4) == (1, 4)
    assert doc.gold_gap(0) is None and doc.gold_gap(5) is None
    poses = doc.interpolation(3)
    assert sorted(poses) == [2, 3]
    assert np.allclose(poses[2], interpolate(doc.body, doc.gold_state(1), doc.gold_state(4), 1 / 3))


def test_fit_pose_on_the_document(doc):
    doc.set_frame(2)
    doc.set_state(_perturbed(doc))
    before = doc.weight
    fit = doc.fit_pose()
    assert fit.weight_before == pytest.approx(before) and fit.weight_after > before
    assert doc.weight == pytest.approx(before)  # the document's pose is the caller's to change
    empty = Document()
    assert empty.fit_pose() is None
