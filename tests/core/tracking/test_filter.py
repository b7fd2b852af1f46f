"""The per-frame loop (thesis algorithm 2) driven by a stand-in scorer: no body, no voxels.

The "observation" of each frame is a target state; the stand-in weighs a set of
states by a Gaussian of their distance to it, over the DOFs of the parts asked
for, so a partition is searched on its own DOFs as a limb on its own segments.
"""

from dataclasses import replace

import numpy as np
import pytest

from core.tracking.filter import AnnealedParticleFilter
from core.tracking.params import AnnealingParams, FilterParams, TransitionParams
from core.tracking.schemes import Partition
from core.tracking.search import SearchSpace

D = 4
SPACE = SearchSpace(np.full(D, -2.0), np.full(D, 2.0), np.array([False, False, False, True]))


class Quadratic:
    """``exp(-|x - target|² / 2σ²)`` over the DOFs of ``parts`` (a ``(D,) bool``; ``None``: all)."""

    def __init__(self, sigma=0.15):
        self.sigma = sigma
        self.evaluations = 0

    def weigh(self, target, X, parts=None):
        X = np.atleast_2d(X)
        self.evaluations += len(X)
        d = SPACE.difference(X, target)
        if parts is not None:
            d = d * parts
        return np.exp(-np.sum(d * d, axis=1) / (2 * self.sigma**2))


class Frames:
    def __init__(self, targets):
        self.targets = targets

    def frame(self, k):
        return self.targets[k]

    def __len__(self):
        return len(self.targets)


class Recorder:
    """A refinement step that changes nothing and records when it is called."""

    def __init__(self):
        self.calls = []

    def prepare(self, flt, obs, state):
        self.calls.append(("prepare", np.array(state)))

    def refine(self, flt, obs, estimate, partition):
        self.calls.append(("refine", partition.name))
        return estimate, 0


def _targets(n=8):
    """A target moving about 0.05 a frame in each DOF, the circular one across the ±π seam."""
    k = np.arange(n)[:, None]
    T = np.array([0.2, -0.3, 0.5, 3.0]) + k * np.array([0.05, 0.04, -0.05, 0.06])
    return SPACE.wrap(T)


def _params(seed=0, **annealing):
    return FilterParams(
        annealing=AnnealingParams(**{"particles": 60, "layers": 6, "seed": seed, **annealing}),
        transition=TransitionParams(wide_fraction=0.2, wide_factor=3.0),
    )


def _filter(partitions, params=None, refinements=()):
    return AnnealedParticleFilter(
        SPACE, Quadratic(), partitions, np.full(D, 0.08), params or _params(), refinements, points=lambda q: q[None, :3]
    )


GLOBAL = [Partition("all", np.ones(D, bool), None)]
SPLIT = [
    Partition("first", np.array([1, 1, 0, 0], bool), np.array([1, 1, 0, 0], bool), layer_factor=2.0),
    Partition("second", np.array([0, 0, 1, 1], bool), np.array([0, 0, 1, 1], bool)),
]


@pytest.mark.parametrize("partitions", [GLOBAL, SPLIT], ids=["global", "partitioned"])
def test_follows_a_moving_target(partitions):
    T = _targets()
    step = _filter(partitions)
    results = step.run(Frames(T), T[0])
    assert len(results) == len(T)
    for r, t in zip(results, T):
        err = np.abs(SPACE.difference(r.state, t))
        assert err.max() < 0.03, (r.state, t)
        assert r.weight > 0.95
        assert -np.pi <= r.state[3] < np.pi  # the circular DOF stays wrapped
        np.testing.assert_array_equal(r.points, r.state[None, :3])
        assert r.recovered == 0 and r.seconds > 0
    standing = np.abs(SPACE.difference(T[0], T[-1])).max()
    assert standing > 0.3  # the target did move


def test_layers_evaluations_and_partition_record():
    """Each partition anneals its own layers (the first one twice as many); elites are not weighed again."""
    T = _targets(2)
    r = _filter(SPLIT).track_frame(T[1], T[0])
    assert r.diagnostics.shape == (12 + 6, 7)
    np.testing.assert_array_equal(r.partition_of_layer, [0] * 12 + [1] * 6)
    assert r.evaluations == (60 + 11 * 55) + (60 + 5 * 55) + 1  # and the estimate once
    assert np.all(r.diagnostics[:, 4] > 0.5 - 2e-3)  # the survival rate asked for (or more, β at its cap)
    assert np.all(np.diff(r.diagnostics[:12, 0]) >= 0)  # elites: the best weight never falls


def test_only_the_partitions_dofs_move():
    """Searching the first partition leaves the second's DOFs where they were."""
    T = _targets(2)
    first = [SPLIT[0]]
    r = _filter(first).track_frame(T[1], T[0])
    np.testing.assert_array_equal(r.state[2:], T[0][2:])
    assert np.abs(r.state[:2] - T[1][:2]).max() < 0.03


def test_refinements_run_after_every_partition_and_before_every_frame():
    rec = Recorder()
    T = _targets(3)
    _filter(SPLIT, refinements=[rec]).run(Frames(T), T[0])
    kinds = [c[0] if c[0] == "prepare" else c[1] for c in rec.calls]
    assert kinds == ["prepare", "first", "second"] * 3
    np.testing.assert_array_equal(rec.calls[0][1], T[0])


def test_seeding_and_motion_prior():
    p = replace(_params(particles=2000), transition=TransitionParams(wide_fraction=0.25, wide_factor=3.0, velocity=0.5))
    f = _filter(GLOBAL, p)
    centre = np.zeros(D)
    active = np.array([True, True, False, False])
    S = f.seed_particles(centre, active, last=np.full(D, 0.1))
    np.testing.assert_array_equal(S[0], centre)
    np.testing.assert_array_equal(S[1], [0.1, 0.1, 0.0, 0.0])  # the last estimate, on the active DOFs
    assert np.all(S[:, 2:] == 0.0)
    assert S[2:1500, 0].std() == pytest.approx(0.08, rel=0.08)
    assert S[1500:, 0].std() == pytest.approx(0.24, rel=0.08)
    q1, q0 = np.array([0.2, 0.0, 0.0, 3.1]), np.array([0.0, 0.0, 0.0, -3.1])
    pred = f.predict(q1, q0)
    np.testing.assert_allclose(pred[:3], [0.3, 0.0, 0.0])
    assert pred[3] == pytest.approx(3.1 + 0.5 * (6.2 - 2 * np.pi))  # half the change the short way round
    assert f.predict(q1, None) is q1


def test_same_seed_bit_for_bit():
    T = _targets(4)
    a = _filter(SPLIT, _params(seed=3)).run(Frames(T), T[0])
    b = _filter(SPLIT, _params(seed=3)).run(Frames(T), T[0])
    c = _filter(SPLIT, _params(seed=4)).run(Frames(T), T[0])
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.state, y.state)
        np.testing.assert_array_equal(x.diagnostics[:, :6], y.diagnostics[:, :6])
    assert not np.array_equal(a[-1].state, c[-1].state)


def test_stop_and_indices():
    T = _targets(6)
    polls = []
    seen = []
    out = _filter(GLOBAL, _params(particles=10, layers=2, elites=1)).run(
        Frames(T),
        T[2],
        indices=[2, 3, 4, 5],
        on_frame=lambda k, r: seen.append(k),
        should_stop=lambda: polls.append(1) or len(polls) > 2,
    )
    assert len(out) == 2 and seen == [2, 3]


def test_the_per_frame_loop_reads_in_one_short_file():
    """The thesis's algorithm 2 stays readable on its own: one file of at most 200 lines."""
    import core.tracking.filter as module

    with open(module.__file__, encoding="utf-8") as fh:
        assert len(fh.readlines()) <= 200
