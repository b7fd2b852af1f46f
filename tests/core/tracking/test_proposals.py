"""Limb poses read off the voxels the rest of the body leaves unexplained (``partitioning.proposals``)."""

from __future__ import annotations

import numpy as np
import pytest

from core.measure.weight import Observation
from core.model.kinematics import forward_kinematics
from core.tracking.params import FilterParams
from core.tracking.proposals import LimbProposer
from core.tracking.tracker import Tracker


def _tracker(body, proposals=True, seed=5):
    p = FilterParams.from_dict(
        {
            "partitioning": {"scheme": "hierarchical", "recovery": 0.6, "proposals": proposals},
            "annealing": {"particles": 30, "layers": 4, "seed": seed},
        }
    )
    return Tracker(body, 0.02, p, fps=30.0)


def _thrown(body, Q0, limb, seed):
    """``Q0`` with the limb's DOFs drawn at random over their range: a limb thrown off its voxels."""
    q = Q0.copy()
    q[limb.dofs] = body.random_states(np.random.default_rng(seed), 1)[0][limb.dofs]
    return q


@pytest.mark.parametrize("name", ["thigh_l", "thigh_r", "clavicle_l", "clavicle_r"])
def test_a_thrown_limb_is_proposed_back_onto_its_voxels(walk6, name):
    """The limb's middle and end joints of the first proposal lie within a few cm of the truth; the limb's
    first joint and every other DOF stay where they were."""
    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(0))
    tracker = _tracker(body)
    limb = next(p for p in tracker.partitions if p.name == name)
    proposer = LimbProposer(body, tracker.scorer.raster.points, tracker.scorer.raster.segment)
    chain = proposer.chain(limb.parts)
    assert [body.point_names[j].split("_")[0] for j in chain] in (
        ["hip", "knee", "ankle"],
        ["shoulder", "elbow", "wrist"],
    )
    thrown = _thrown(body, Q[0], limb, seed=1)
    off = np.linalg.norm(forward_kinematics(body, thrown)[1][chain] - J[0][chain], axis=1)
    assert off[1:].max() > 0.3
    props = proposer.propose(obs, thrown, limb.parts, limb.dofs)
    assert props
    first = forward_kinematics(body, props[0])[1]
    err = np.linalg.norm(first[chain] - J[0][chain], axis=1)
    assert err[1:].max() < 0.08
    np.testing.assert_array_equal(props[0][~limb.dofs], thrown[~limb.dofs])


def test_nothing_is_proposed_without_unexplained_voxels(walk6):
    """The head has too few joints to read a pose from; an empty frame leaves nothing to explain."""
    body, Q, frames, J = walk6
    tracker = _tracker(body)
    proposer = LimbProposer(body, tracker.scorer.raster.points, tracker.scorer.raster.segment)
    head = next(p for p in tracker.partitions if p.name == "head")
    assert proposer.chain(head.parts) is None
    grid = frames.frame(0)
    empty = Observation(np.zeros_like(grid.occupancy), grid.origin, grid.voxel_size)
    arm = next(p for p in tracker.partitions if p.name == "clavicle_r")
    assert proposer.propose(empty, Q[0], arm.parts, arm.dofs) == []


def test_recovery_with_proposals_brings_a_thrown_leg_back(walk6):
    """A leg thrown to a random pose: the recovery with proposals puts the ankle back within 6 cm,
    and only because the whole body weighs more with it."""
    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(0))
    tracker = _tracker(body, proposals=True)
    tracker.recovery.set_reference(tracker, obs, Q[0])
    leg = next(p for p in tracker.partitions if p.name == "thigh_r")
    thrown = _thrown(body, Q[0], leg, seed=2)
    back, did = tracker.recovery.recover(tracker, obs, thrown, leg)
    assert did == 1
    ankle = body.point("ankle_r")
    assert np.linalg.norm(forward_kinematics(body, back)[1][ankle] - J[0][ankle]) < 0.06
    w = tracker.scorer.weigh(obs, np.stack([thrown, back]))
    assert w[1] > w[0]


def test_without_proposals_nothing_is_proposed_and_the_recovery_repeats(walk6):
    """Proposals off (the default): nothing proposed, and two recoveries with the same seed agree bit for bit
    (that the results equal those before proposals existed is checked on whole runs: docs/accuracy.md)."""
    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(0))
    a, b = _tracker(body, proposals=False), _tracker(body, proposals=False)
    for t in (a, b):
        t.recovery.set_reference(t, obs, Q[0])
    arm = next(p for p in a.partitions if p.name == "clavicle_l")
    thrown = _thrown(body, Q[0], arm, seed=3)
    ra = a.recovery.recover(a, obs, thrown, arm)
    rb = b.recovery.recover(b, obs, thrown, arm)
    np.testing.assert_array_equal(ra[0], rb[0])
    assert a.recovery.propose(a, obs, thrown, arm) == []
