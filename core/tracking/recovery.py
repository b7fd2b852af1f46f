"""Limb recovery: a refinement step of the per-frame loop (thesis outlook 6.2).

After a limb's search (a partition without the root's DOFs), the limb is
checked: when the share of its points that land on observed voxels — or that
of one step of its chain (a forearm with its hand) — is below
``threshold`` times the share it had in the run's initial pose, it is
searched again over its whole joint range from the first collapsed step down
its chain while the rest holds, and the candidate is kept only if the whole
body weighs more with it.

:class:`LimbRecovery` talks to the filter through the small protocol of
:class:`~core.tracking.filter.Refinement`: the filter's ``scorer``
(``weigh(obs, states, parts)`` and ``state_counts(obs, states)``), ``space``,
``sigma`` and ``rng``, and its ``seed_particles`` and ``search``; a test can
hand it a stand-in. Only :meth:`LimbRecovery.for_body` and :func:`limb_steps`
know about bodies.
"""

from __future__ import annotations

import numpy as np

from core.model.body import Body
from core.tracking.apf import search_evaluations
from core.tracking.params import AnnealingParams, FilterParams
from core.tracking.schemes import Partition, parts_of


def shares(scorer, obs, state: np.ndarray, masks) -> list[float]:
    """For one state, each part mask's share of points that land on observed voxels (claimed first);
    1 for a mask without points. One weighting for all the masks."""
    c = scorer.state_counts(obs, state[None])
    out = []
    for m in masks:
        n = c.n_points[m].sum()
        out.append(float(c.hits_first[0, m].sum() / n) if n else 1.0)
    return out


def limb_steps(body: Body, limb: Partition, n_points: np.ndarray) -> list[Partition]:
    """The steps of a limb's wide search, down its chain: the DOFs of one segment each,
    weighed on that segment (and the DOF-less ones hanging from it).

    ``n_points (S,)``: each segment's number of model points. A segment with
    fewer than half the points of its only child that has DOFs (a clavicle
    before its upper arm) is searched together with it, and so is the last
    segment of a chain with fewer than half the points of its parent (a hand
    with its forearm, a foot with its shank): too small to be searched, or
    judged, on its own.
    """
    b = body
    segs = [s for s in range(b.n_segments) if (limb.dofs & (b.dof_segment == s)).any()]
    carry, groups = {}, []
    for s in segs:
        group = carry.pop(s, []) + [s]
        kids = [c for c in b.children(s) if c in segs]
        if len(kids) == 1 and n_points[s] < 0.5 * n_points[kids[0]]:
            carry[kids[0]] = group
        elif not kids and groups and b.parents[s] in groups[-1] and n_points[s] < 0.5 * n_points[b.parents[s]]:
            groups[-1] = groups[-1] + group
        else:
            groups.append(group)
    steps = []
    for group in groups:
        dofs = limb.dofs & np.isin(b.dof_segment, group)
        steps.append(Partition("+".join(b.segment_names[g] for g in group), dofs, parts_of(b, dofs)))
    return steps


class LimbRecovery:
    """The refinement step that searches a collapsed limb again over its whole range.

    Parameters
    ----------
    limbs : list of Partition
        The partitions watched (the filter's own objects: a search is refined when its
        partition is one of them).
    steps : dict
        Each limb's steps down its chain, by limb name (:func:`limb_steps`).
    threshold : float
        The fraction of a limb's (or step's) reference share below which it has collapsed.
    wide_factor : float
        The chain steps' spread: the filter's ``sigma`` times this.
    annealing : AnnealingParams
        The annealing of every recovery search.
    proposals : bool
        Also search from poses read off the unexplained voxels (:meth:`propose`).
    budget : int
        The most evaluations recovery may spend in one frame, 0 = no limit: a search that would take
        the frame's recovery past it is not run (the collapse checks and the final comparison, a few
        evaluations a limb, are always run and counted).

    Attributes
    ----------
    reference : dict
        Each limb's share of explained points in the initial pose, and each step's
        (``"limb/step"``); thresholds are fractions of them. Set by :meth:`prepare`
        at a run's first frame unless already set (a resumed run restores it).
    """

    def __init__(
        self,
        limbs,
        steps: dict,
        threshold: float,
        wide_factor: float,
        annealing: AnnealingParams,
        proposals: bool = False,
        budget: int = 0,
    ):
        self.limbs = list(limbs)
        self.budget = int(budget)
        #: evaluations spent by recovery in the frame last seen (for :attr:`budget`)
        self.spent = 0
        self._frame = None
        self.proposals = bool(proposals)
        self._proposer = None
        self.steps = steps
        self.threshold = float(threshold)
        self.wide_factor = wide_factor
        self.annealing = annealing
        self.reference: dict[str, float] = {}

    @classmethod
    def for_body(cls, body: Body, partitions, n_points, params: FilterParams) -> "LimbRecovery":
        """Watch the ``partitions`` without the root's DOFs (limbs and the head), with the thresholds
        of ``params.partitioning.recovery``; ``n_points (S,)`` per segment sizes the chain steps."""
        root = body.dof_segment == 0
        limbs = [p for p in partitions if p.parts is not None and not p.dofs[root].any()]
        return cls(
            limbs,
            {p.name: limb_steps(body, p, n_points) for p in limbs},
            params.partitioning.recovery,
            params.transition.wide_factor,
            params.annealing,
            params.partitioning.proposals,
            params.partitioning.recovery_budget,
        )

    # -- the refinement protocol -------------------------------------------------------------
    def prepare(self, flt, obs, state: np.ndarray) -> None:
        """Before a frame: take the references from ``state`` unless there are some already."""
        if not self.reference:
            self.set_reference(flt, obs, state)

    def refine(self, flt, obs, estimate: np.ndarray, partition: Partition) -> tuple[np.ndarray, int]:
        """After ``partition`` 's search: ``(estimate, 0)``, or the recovered estimate and 1."""
        if not any(partition is p for p in self.limbs):
            return estimate, 0
        return self.recover(flt, obs, estimate, partition)

    # -- the step itself -----------------------------------------------------------------------
    def set_reference(self, flt, obs, state: np.ndarray) -> None:
        """Each limb's share of explained points in ``state`` (the initial pose), and that of every
        step of its chain (``"limb/step"``)."""
        state = flt.space.clip(np.asarray(state, dtype=float))
        ref = {}
        for p in self.limbs:
            steps = self.steps[p.name]
            got = shares(flt.scorer, obs, state, [p.parts] + [q.parts for q in steps])
            ref[p.name] = got[0]
            if len(steps) > 1:
                ref.update({f"{p.name}/{q.name}": sh for q, sh in zip(steps, got[1:])})
        self.reference = ref

    def collapsed(self, flt, obs, state: np.ndarray, limb: Partition) -> int | None:
        """Where ``limb`` has collapsed: ``0`` when the limb as a whole explains less than
        ``threshold`` times its reference share, else the index of the first step of its chain
        that does (a forearm turned away inside an arm that still fits); ``None`` when nothing has."""
        r = self.threshold
        steps = self.steps[limb.name]
        got = shares(flt.scorer, obs, state, [limb.parts] + [q.parts for q in steps])
        if got[0] < r * self.reference.get(limb.name, 1.0):
            return 0
        for i, (q, sh) in enumerate(zip(steps, got[1:])):
            ref = self.reference.get(f"{limb.name}/{q.name}")
            if ref is not None and sh < r * ref:
                return i
        return None

    def recover(self, flt, obs, estimate: np.ndarray, limb: Partition) -> tuple[np.ndarray, int]:
        """Search ``limb`` again over its whole joint range where it has collapsed.

        From the first collapsed step of the limb's chain (:meth:`collapsed`;
        the whole chain when the limb as a whole has) down to its end, each
        step's DOFs are drawn from their whole range (the current values
        compete too) and annealed on that step's segments alone, the steps
        above it holding; then the whole limb is annealed from what was found,
        on the limb's parts. The candidate replaces the estimate only if the
        whole body weighs more with it, so a limb cannot win by taking voxels
        another part explains. With a :attr:`budget`, a search that would take
        the frame's recovery past it is skipped (a step cut short ends the
        chain there), and the best of what was found is compared.
        """
        scorer = flt.scorer
        if obs is not self._frame:  # a new frame: its budget is whole again
            self._frame, self.spent = obs, 0
        mark = getattr(scorer, "evaluations", 0)  # (a stand-in that does not count has no budget)
        try:
            return self._recover(flt, obs, estimate, limb, mark)
        finally:
            self.spent += getattr(scorer, "evaluations", 0) - mark

    def _recover(self, flt, obs, estimate: np.ndarray, limb: Partition, mark: int) -> tuple[np.ndarray, int]:
        first = self.collapsed(flt, obs, estimate, limb)
        if first is None:
            return estimate, 0
        a, scorer = self.annealing, flt.scorer
        wide_sigma = flt.sigma * self.wide_factor
        searched = False

        def search(S, dofs, parts, sigma):
            """One search within the budget (``None`` when it would overrun it)."""
            nonlocal searched
            weigh, coarse = self._weighing(flt, obs, parts, dofs, S[-1], a)
            cost = search_evaluations(a, len(S), coarse is not None)
            if self.budget and self.spent + (getattr(scorer, "evaluations", 0) - mark) + cost > self.budget:
                return None
            searched = True
            return (
                flt.search(weigh, S, dofs, sigma, a, coarse)
                if coarse is not None
                else flt.search(weigh, S, dofs, sigma, a)
            )

        candidate = estimate.copy()
        for step in self.steps[limb.name][first:]:
            S = np.repeat(candidate[None], a.particles, axis=0)
            S[1:, step.dofs] = flt.space.random(flt.rng, a.particles - 1)[:, step.dofs]
            alt = search(S, step.dofs, step.parts, wide_sigma)
            if alt is None:
                break
            candidate = np.where(step.dofs, alt.estimate, candidate)
        candidates = [estimate]
        S = flt.seed_particles(candidate, limb.dofs)
        alt = search(S, limb.dofs, limb.parts, flt.sigma)
        candidates.append(candidate if alt is None else np.where(limb.dofs, alt.estimate, candidate))
        room = (
            not self.budget
            or self.spent + getattr(scorer, "evaluations", 0) - mark + search_evaluations(a) <= self.budget
        )
        for proposal in self.propose(flt, obs, estimate, limb) if room else []:  # (none read off when none fits)
            S = flt.seed_particles(proposal, limb.dofs)
            S[0] = proposal
            alt = search(S, limb.dofs, limb.parts, flt.sigma)
            if alt is not None:
                candidates.append(np.where(limb.dofs, alt.estimate, proposal))
        if not searched:
            return estimate, 0
        w = scorer.weigh(obs, np.stack(candidates))
        best = int(np.argmax(w))
        return (candidates[best], 1) if best > 0 and w[best] > w[0] else (estimate, 0)

    @staticmethod
    def _weighing(flt, obs, parts, dofs, base, a):
        """The filter's weighings of a search (:meth:`AnnealedParticleFilter.weighing`), or the scorer's
        plain ``weigh`` for a filter without them."""
        if hasattr(flt, "weighing"):
            return flt.weighing(obs, parts, dofs, base, a)
        return (lambda X: flt.scorer.weigh(obs, X, parts)), None

    def propose(self, flt, obs, estimate: np.ndarray, limb: Partition) -> list[np.ndarray]:
        """With ``proposals`` on and a scorer that knows its body: the limb's poses read off the voxels the
        rest of the body leaves unexplained (:class:`core.tracking.proposals.LimbProposer`); else ``[]``."""
        scorer = flt.scorer
        if not self.proposals or not hasattr(scorer, "raster") or limb.parts is None:
            return []
        if self._proposer is None:
            from core.tracking.proposals import LimbProposer

            self._proposer = LimbProposer(scorer.body, scorer.raster.points, scorer.raster.segment)
        return [flt.space.clip(q) for q in self._proposer.propose(obs, estimate, limb.parts, limb.dofs)]
