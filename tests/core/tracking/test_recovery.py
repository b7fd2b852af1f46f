"""Limb recovery against a stand-in filter and a stand-in scorer: no body, no voxels.

Three DOFs, one per "segment": 0 the trunk, 1 the upper arm, 2 the forearm. A
segment's points all land on observed voxels when its DOF is within 0.1 of
``GOOD`` and none do otherwise; the whole body weighs the number of DOFs in
place. The stand-in filter's search returns a state it is told to (and records
what it was asked), so what recovery decides can be followed step by step.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from core.tracking.apf import search_evaluations
from core.tracking.params import AnnealingParams
from core.tracking.recovery import LimbRecovery, shares
from core.tracking.schemes import Partition
from core.tracking.search import SearchSpace

GOOD = np.array([0.0, 0.5, -0.4])


def M(*bits):
    return np.array(bits, bool)


ARM = Partition("arm", M(0, 1, 1), M(0, 1, 1))
TRUNK = Partition("trunk", M(1, 0, 0), M(1, 0, 0))
STEPS = {"arm": [Partition("upper", M(0, 1, 0), M(0, 1, 0)), Partition("fore", M(0, 0, 1), M(0, 0, 1))]}


class Scorer:
    def __init__(self):
        self.counts = 0

    def state_counts(self, obs, X):
        self.counts += 1
        hit = (np.abs(X - GOOD) < 0.1).astype(int) * 10
        return SimpleNamespace(n_points=np.full(3, 10), hits_first=hit)

    def weigh(self, obs, X, parts=None):
        ok = np.abs(np.atleast_2d(X) - GOOD) < 0.1
        return (ok if parts is None else ok & parts).sum(axis=1).astype(float)


class Filter:
    """Stands in for the annealed particle filter: ``search`` returns ``answer`` on the active DOFs."""

    def __init__(self, answer=GOOD):
        self.scorer = Scorer()
        self.space = SearchSpace(-np.ones(3), np.ones(3), np.zeros(3, bool))
        self.sigma = np.full(3, 0.1)
        self.rng = np.random.default_rng(0)
        self.answer = np.asarray(answer, float)
        self.searches = []

    def seed_particles(self, centre, active, last=None):
        return np.repeat(np.asarray(centre)[None], 8, axis=0)

    def search(self, weigh, S, active, sigma, annealing):
        self.searches.append(
            SimpleNamespace(S=S, active=np.asarray(active), sigma=np.asarray(sigma), annealing=annealing)
        )
        return SimpleNamespace(estimate=np.where(active, self.answer, S[0]))


def _prepared(flt, threshold=0.5):
    r = LimbRecovery([ARM], STEPS, threshold, wide_factor=3.0, annealing=AnnealingParams(particles=8, layers=2))
    r.prepare(flt, None, GOOD)
    return r


def test_references_from_the_initial_pose_once():
    flt = Filter()
    r = _prepared(flt)
    assert r.reference == {"arm": 1.0, "arm/upper": 1.0, "arm/fore": 1.0}
    r.prepare(flt, None, GOOD + 1)  # later frames keep them
    assert r.reference["arm"] == 1.0
    assert shares(flt.scorer, None, GOOD + 1, [ARM.parts])[0] == 0.0


def test_a_limb_in_place_is_left_alone():
    flt = Filter()
    r = _prepared(flt)
    est, n = r.refine(flt, None, GOOD, ARM)
    assert est is GOOD and n == 0 and flt.searches == []


def test_other_partitions_are_not_watched():
    flt = Filter()
    r = _prepared(flt)
    lost = GOOD + np.array([0.5, 0.0, 0.0])
    counted = flt.scorer.counts
    est, n = r.refine(flt, None, lost, TRUNK)
    assert est is lost and n == 0 and flt.searches == [] and flt.scorer.counts == counted


def test_a_collapsed_forearm_is_searched_from_the_forearm_down():
    flt = Filter()
    r = _prepared(flt)
    folded = GOOD + np.array([0.0, 0.0, 0.6])
    assert r.collapsed(flt, None, folded, ARM) == 1  # the arm as a whole still explains 50 %
    est, n = r.refine(flt, None, folded, ARM)
    assert n == 1
    np.testing.assert_array_equal(est, GOOD)
    fore, limb = flt.searches  # the forearm step, then the whole limb
    np.testing.assert_array_equal(fore.active, STEPS["arm"][1].dofs)
    np.testing.assert_allclose(fore.sigma, 3.0 * flt.sigma)  # the wide spread
    np.testing.assert_array_equal(fore.S[0], folded)  # the current value competes
    assert np.all(fore.S[:, :2] == folded[:2])  # the steps above hold
    assert np.all(np.abs(fore.S[1:, 2]) <= 1) and len(np.unique(fore.S[1:, 2])) == 7  # drawn over the range
    np.testing.assert_array_equal(limb.active, ARM.dofs)
    np.testing.assert_array_equal(limb.sigma, flt.sigma)
    assert fore.annealing.particles == limb.annealing.particles == 8


def test_a_collapsed_arm_is_searched_down_its_whole_chain():
    flt = Filter()
    r = _prepared(flt)
    lost = GOOD + np.array([0.0, 0.6, 0.6])
    assert r.collapsed(flt, None, lost, ARM) == 0
    est, n = r.refine(flt, None, lost, ARM)
    assert n == 1 and [s.active.tolist() for s in flt.searches] == [
        [False, True, False],
        [False, False, True],
        [False, True, True],
    ]
    np.testing.assert_array_equal(est, GOOD)


def test_a_candidate_that_weighs_less_is_refused():
    bad = GOOD + np.array([0.0, 0.7, 0.7])
    flt = Filter(answer=bad)
    r = _prepared(flt)
    folded = GOOD + np.array([0.0, 0.0, 0.6])
    est, n = r.refine(flt, None, folded, ARM)
    assert n == 0 and est is folded and len(flt.searches) == 2


@pytest.mark.parametrize("threshold, recovered", [(0.4, 0), (0.6, 1)])
def test_the_threshold_is_a_fraction_of_the_reference(threshold, recovered):
    """A limb whose reference share is low (thin parts at coarse voxels) is judged against it."""
    flt = Filter()
    r = _prepared(flt, threshold)
    r.reference = {"arm": 1.0}  # no step references: the limb as a whole
    half = GOOD + np.array([0.0, 0.0, 0.6])  # explains half its points
    assert r.refine(flt, None, half, ARM)[1] == recovered


class CountingScorer(Scorer):
    """The stand-in scorer, counting the states it weighs."""

    def __init__(self):
        super().__init__()
        self.evaluations = 0

    def state_counts(self, obs, X):
        self.evaluations += len(np.atleast_2d(X))
        return super().state_counts(obs, X)

    def weigh(self, obs, X, parts=None):
        self.evaluations += len(np.atleast_2d(X))
        return super().weigh(obs, X, parts)


class CountingFilter(Filter):
    """The stand-in filter whose searches cost what an annealing search costs."""

    def __init__(self, answer=GOOD):
        super().__init__(answer)
        self.scorer = CountingScorer()

    def search(self, weigh, S, active, sigma, annealing):
        self.scorer.evaluations += search_evaluations(annealing, len(S))
        return super().search(weigh, S, active, sigma, annealing)


def _budgeted(flt, budget):
    a = AnnealingParams(particles=8, layers=2)
    r = LimbRecovery([ARM], STEPS, 0.5, wide_factor=3.0, annealing=a, budget=budget)
    r.prepare(flt, None, GOOD)
    return r


def test_recovery_stops_at_its_budget_and_keeps_what_it_found():
    one = search_evaluations(AnnealingParams(particles=8, layers=2))  # 8 + 1 * (8 - 5) = 11
    assert one == 11
    folded = GOOD + np.array([0.0, 0.0, 0.6])
    frame = object()
    flt = CountingFilter()
    r = _budgeted(flt, budget=one + 1)  # room for the collapse check and the forearm step, not the limb
    est, n = r.refine(flt, frame, folded, ARM)
    assert n == 1 and len(flt.searches) == 1  # the forearm step found it; the limb's search was not run
    np.testing.assert_array_equal(est, GOOD)
    assert r.spent == 1 + one + 2  # the check, the search, the final comparison of two candidates
    # the same frame again: the budget is spent, nothing is searched
    est, n = r.refine(flt, frame, folded, ARM)
    assert n == 0 and est is folded and len(flt.searches) == 1
    # the next frame has its budget again
    est, n = r.refine(flt, object(), folded, ARM)
    assert n == 1 and len(flt.searches) == 2
    # without a budget both searches run
    flt = CountingFilter()
    est, n = _budgeted(flt, budget=0).refine(flt, frame, folded, ARM)
    assert n == 1 and len(flt.searches) == 2


def test_a_budget_below_one_search_searches_nothing():
    flt = CountingFilter()
    r = _budgeted(flt, budget=5)
    lost = GOOD + np.array([0.0, 0.6, 0.6])
    est, n = r.refine(flt, object(), lost, ARM)
    assert n == 0 and est is lost and flt.searches == []
    assert r.spent == 1  # the collapse check only
