"""The annealed particle filter over frames: the thesis's algorithm 2 (4.4, 4.5.1).

Per frame: predict where to search from the last estimate (an optional
motion prior), then for each partition in order re-seed the particles around
the estimate (thesis 4.4.4: a share of them wider), search the partition's
DOFs on its own parts by annealing (:func:`core.tracking.apf.anneal`, weighed
as :meth:`AnnealedParticleFilter.weighing` says), take its estimate, and hand
it to the refinement steps (limb recovery, :mod:`core.tracking.recovery`);
finally weigh the estimate and record it with its evaluation points and every layer's diagnostics.

:class:`AnnealedParticleFilter` knows nothing about bodies or voxels: it
needs a :class:`~core.tracking.search.SearchSpace`, partitions (``dofs``,
``parts``, ``annealing(a)``), the spread between frames and a scorer with
``weigh(obs, states, parts=None) -> (N,)`` and a count of ``evaluations``.
:class:`core.tracking.tracker.Tracker` builds one for a body.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np

from core.tracking.apf import SearchResult, anneal, coarse_factor
from core.tracking.params import AnnealingParams, FilterParams
from core.tracking.search import SearchSpace


@dataclass
class FrameResult:
    """One tracked frame."""

    state: np.ndarray
    points: np.ndarray
    weight: float
    diagnostics: np.ndarray  # (L, 7), all partitions' layers in order
    partition_of_layer: np.ndarray  # (L,) partition index of each layer
    evaluations: int
    seconds: float
    recovered: int = 0  # limbs recovered by a wide search in this frame
    confidence: np.ndarray | None = None  # (J,) in [0, 1] per evaluation point (Tracker.confidence)


class Refinement(Protocol):
    """A step run after each partition's search, before the next is searched from the estimate (e.g.
    :class:`core.tracking.recovery.LimbRecovery`). Both methods get the filter itself (its ``scorer``,
    ``space``, ``sigma``, ``rng``, ``seed_particles``, ``weighing`` and ``search``) and the frame's observation."""

    def prepare(self, flt, obs, state: np.ndarray) -> None:
        """Before each frame of a run, with the state the frame starts from."""

    def refine(self, flt, obs, estimate: np.ndarray, partition) -> tuple[np.ndarray, int]:
        """After ``partition`` 's search: the estimate (changed or not) and how many parts it recovered."""


class AnnealedParticleFilter:
    """Tracks a state through observed frames with the annealed particle filter.

    Parameters
    ----------
    space : SearchSpace
        Bounds and circular flags of the states.
    scorer
        ``weigh(obs, states (N, D), parts=None) -> (N,)``; ``evaluations`` counts the states weighed.
    partitions : sequence
        Searched in order: each with ``dofs (D,) bool``, ``parts`` (handed to ``weigh``) and
        ``annealing(a) -> AnnealingParams`` (e.g. :class:`core.tracking.schemes.Partition`).
    sigma : (D,) ndarray
        Spread between frames per DOF (also the first layer's spread).
    params : FilterParams
        Its ``annealing`` and ``transition`` groups.
    refinements : sequence of Refinement
    points : callable, optional
        ``state -> (J, 3)`` evaluation points recorded per frame (default none).
    """

    def __init__(
        self,
        space: SearchSpace,
        scorer,
        partitions: Sequence,
        sigma,
        params: FilterParams,
        refinements: Sequence[Refinement] = (),
        points: Callable[[np.ndarray], np.ndarray] | None = None,
    ):
        self.space = space
        self.scorer = scorer
        self.partitions = list(partitions)
        self.sigma = np.asarray(sigma, dtype=float)
        self.params = params
        self.refinements = list(refinements)
        self.points = points if points is not None else (lambda state: np.zeros((0, 3)))
        self.rng = np.random.default_rng(params.annealing.seed)

    weigh_moving_only = True  #: walk only the parts a search moves (the same weights; off: for comparison)

    def weighing(self, obs, parts, dofs: np.ndarray, base: np.ndarray, annealing: AnnealingParams):
        """``(weigh, coarse)``: a search's weighings, fine and coarse (:meth:`core.measure.weight.Scorer.weighing`)."""
        if not hasattr(self.scorer, "weighing"):
            return (lambda X: self.scorer.weigh(obs, X, parts)), None
        body = self.scorer.body
        coarse = coarse_factor(annealing, bool(np.any(dofs & (body.parents[body.dof_segment] < 0))))
        return self.scorer.weighing(obs, parts, dofs, base, self.weigh_moving_only, coarse)

    def seed_particles(self, centre: np.ndarray, active: np.ndarray, last: np.ndarray | None = None) -> np.ndarray:
        """``N`` particles around ``centre``, moving only ``active``; a share of them with the wider spread.

        ``last`` (the unpredicted last estimate, when a motion prior moved
        ``centre``) competes unchanged as the second particle.
        """
        a, t = self.params.annealing, self.params.transition
        N = a.particles
        sigma = np.where(active, self.sigma, 0.0)
        n_wide = int(round(t.wide_fraction * N))
        scale = np.ones((N, 1))
        scale[N - n_wide :] = t.wide_factor
        S = centre + self.rng.normal(size=(N, self.space.n_dofs)) * sigma * scale
        S[0] = centre  # the last estimate itself competes too
        if last is not None and N > 1:
            S[1] = np.where(active, last, centre)
        return self.space.limit(S)

    def predict(self, state: np.ndarray, before: np.ndarray | None) -> np.ndarray:
        """The motion prior: ``state`` moved on by ``velocity`` times its change since ``before``."""
        v = self.params.transition.velocity
        if v <= 0 or before is None:
            return state
        return self.space.clip(self.space.wrap(state + v * self.space.difference(state, before)))

    def search(
        self, weigh, particles: np.ndarray, active: np.ndarray, sigma, annealing: AnnealingParams, coarse=None
    ) -> SearchResult:
        """One annealing search of the ``active`` DOFs from ``particles`` (:func:`~core.tracking.apf.anneal`)."""
        return anneal(weigh, particles, self.space.only(active), sigma, annealing, self.rng, coarse=coarse)

    def track_frame(self, obs, previous: np.ndarray, before: np.ndarray | None = None) -> FrameResult:
        """Search one frame starting from the previous frame's estimate.

        ``before``: the estimate of the frame before that, for the motion prior
        (:attr:`TransitionParams.velocity`).
        """
        t0 = time.perf_counter()
        last = self.space.clip(np.asarray(previous, dtype=float))
        estimate = self.predict(last, None if before is None else np.asarray(before, dtype=float))
        last = None if estimate is last else last
        evals0 = self.scorer.evaluations
        diags, owner, recovered = [], [], 0
        for k, part in enumerate(self.partitions):
            S, a = self.seed_particles(estimate, part.dofs, last), part.annealing(self.params.annealing)
            weigh, coarse = self.weighing(obs, part.parts, part.dofs, S[-1], a)
            result = self.search(weigh, S, part.dofs, self.sigma, a, coarse)
            estimate = np.where(part.dofs, result.estimate, estimate)
            diags.append(result.diagnostics)
            owner += [k] * len(result.diagnostics)
            for step in self.refinements:
                estimate, n = step.refine(self, obs, estimate, part)
                recovered += n
        weight = float(self.scorer.weigh(obs, estimate[None])[0])
        points, diagnostics, owner = self.points(estimate), np.concatenate(diags), np.array(owner)
        evaluations, seconds = self.scorer.evaluations - evals0, time.perf_counter() - t0
        return FrameResult(estimate, points, weight, diagnostics, owner, evaluations, seconds, recovered)

    def observe(self, frame):
        """The observation the scorer weighs against, from one of the frames :meth:`run` is given."""
        return frame

    def run(
        self,
        frames,
        initial_state,
        indices: Sequence[int] | None = None,
        on_frame: Callable[[int, FrameResult], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
        before=None,
    ) -> list[FrameResult]:
        """Track ``frames`` (anything with ``frame(k)`` and ``len``) from ``initial_state``.

        ``on_frame(k, result)`` is called after each frame (for progress and
        saving); ``should_stop()`` is polled between frames (cancel).
        ``before``: the state of the frame before ``initial_state`` (motion
        prior; none at the first frame of a run).
        """
        idx = list(range(len(frames))) if indices is None else list(indices)
        state = np.asarray(initial_state, dtype=float)
        out = []
        for k in idx:
            if should_stop is not None and should_stop():
                break
            obs = self.observe(frames.frame(k))
            for step in self.refinements:
                step.prepare(self, obs, state)
            r = self.track_frame(obs, state, before)
            before, state = state, r.state
            out.append(r)
            if on_frame is not None:
                on_frame(k, r)
        return out
