"""Evaluating less: whole tracking runs weighing only what moves, coarse to fine, and recovery's budget."""

from dataclasses import replace

import numpy as np
import pytest

from core.tracking.apf import DIAGNOSTICS
from core.tracking.params import preset
from core.tracking.tracker import Tracker

COLUMNS = [i for i, c in enumerate(DIAGNOSTICS) if c != "seconds"]


def _params(**annealing):
    """The wombat preset, small: 30 particles x 3 layers (6 for the trunk)."""
    p = preset("wombat")
    return replace(p, annealing=replace(p.annealing, particles=30, layers=3, **annealing))


def _lost_arm(body, q):
    """``q`` with the left arm swung far from where the voxels are."""
    q = q.copy()
    q[body.dof("shoulder_l.ry")] = body.upper[body.dof("shoulder_l.ry")]
    q[body.dof("elbow_l.rx")] = body.lower[body.dof("elbow_l.rx")]
    return body.clip(q)


def _run(walk6, params, moving_only=True, frames=4, start=None):
    body, Q, frames_, _ = walk6
    tracker = Tracker(body, 0.02, params, fps=30.0)
    tracker.weigh_moving_only = moving_only
    if tracker.recovery is not None:  # the references of the true first pose: the lost arm is recovered
        tracker.recovery.set_reference(tracker, tracker.observe(frames_.frame(0)), Q[0])
    return tracker, tracker.run(frames_, Q[0] if start is None else start, indices=range(frames))


def test_weighing_only_what_moves_changes_no_result(walk6):
    """Bit for bit: states, weights, every layer's diagnostics, evaluations and recoveries."""
    body, Q, _, _ = walk6
    start = _lost_arm(body, Q[0])
    _, fast = _run(walk6, _params(), True, start=start)
    _, full = _run(walk6, _params(), False, start=start)
    assert sum(r.recovered for r in full) >= 1  # the recovery's searches were compared too
    for a, b in zip(fast, full):
        np.testing.assert_array_equal(a.state, b.state)
        assert a.weight == b.weight and a.evaluations == b.evaluations and a.recovered == b.recovered
        np.testing.assert_array_equal(a.diagnostics[:, COLUMNS], b.diagnostics[:, COLUMNS])
        np.testing.assert_array_equal(a.confidence, b.confidence)


@pytest.mark.parametrize("limbs", [False, True])
def test_coarse_layers_track_and_weigh_the_elites_again(walk6, limbs):
    body, Q, _, J = walk6
    params = _params(coarse_layers=2, coarse_limbs=limbs)
    params = replace(params, partitioning=replace(params.partitioning, recovery=0.0))
    tracker, out = _run(walk6, params)
    _, fine = _run(walk6, replace(params, annealing=replace(params.annealing, coarse_layers=0)))
    searches = len(tracker.partitions) if limbs else 1  # without the limbs: the trunk's search alone
    for r, f in zip(out, fine):  # the same searches, each coarse one weighing its elites once more at the switch
        assert r.evaluations == f.evaluations + searches * params.annealing.elites
        evals = r.diagnostics[:, DIAGNOSTICS.index("evaluations")]
        assert (evals == 30).sum() == len(tracker.partitions) + searches  # every first layer, each first fine one
    errors = [np.linalg.norm(r.points - j, axis=1).mean() for r, j in zip(out, J)]
    fine_errors = [np.linalg.norm(r.points - j, axis=1).mean() for r, j in zip(fine, J)]
    assert max(errors) < max(fine_errors) + 0.03, "30 particles x 3 layers: tracking, coarse as fine"
    assert tracker.scorer.coarse(2).evaluations > 0


@pytest.mark.parametrize("budget", [90, 170])
def test_recovery_budget_caps_a_frames_recovery(walk6, budget):
    body, Q, _, _ = walk6
    params = _params()
    start = _lost_arm(body, Q[0])
    tracker, free = _run(walk6, params, frames=1, start=start)
    spent_free = tracker.recovery.spent
    capped = replace(params, partitioning=replace(params.partitioning, recovery_budget=budget))
    tracker, out = _run(walk6, capped, frames=1, start=start)
    assert spent_free > budget + 20  # without the budget the frame's recovery costs more
    limbs = len(tracker.recovery.limbs)
    # the searches stay within the budget; each limb's check (1) and a final comparison (2) come on top
    assert tracker.recovery.spent <= budget + 3 * limbs
    assert out[0].evaluations < free[0].evaluations
