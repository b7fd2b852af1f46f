"""Tracking a body: the annealed particle filter over frames, set up for a body and voxels.

:class:`Tracker` is :class:`~core.tracking.filter.AnnealedParticleFilter`
(the thesis's algorithm 2) with its pieces made from a body: the search space
from the joint limits, the partitions from ``params.partitioning``'s scheme
(:mod:`core.tracking.schemes`), the scorer of the body's rasterised parts
(:class:`core.measure.weight.Scorer`), the spreads between frames from the
frame rate (thesis 4.4.4), the evaluation points by forward kinematics, and
limb recovery (:mod:`core.tracking.recovery`) as a refinement step when
``partitioning.recovery`` is on. Each frame's result also carries a
per-joint confidence (:meth:`Tracker.confidence`), computed after the
estimate and without changing it. With ``partitioning.restart`` on, a frame
whose weight falls below that fraction of the recent frames' median is
searched afresh from its voxels (:meth:`Tracker.restart`), and the result says
whether it was (``restarted``).
"""

from __future__ import annotations

import numpy as np

from core.measure.weight import Observation, Scorer, observe
from core.model.body import Body
from core.model.kinematics import forward_kinematics
from core.tracking.apf import DIAGNOSTICS
from core.tracking.filter import AnnealedParticleFilter, FrameResult
from core.tracking.params import FilterParams
from core.tracking.recovery import LimbRecovery
from core.tracking.schemes import Partition, parts_of, resolve_partitions, tree_partitions
from core.tracking.search import SearchSpace

#: Frames of recent whole-body weights a frame's weight is compared with (:meth:`Tracker.confidence`).
CONFIDENCE_WINDOW = 15
#: Fraction of its parts' best share so far that a joint keeping it is fully sure at (confidence 1).
CONFIDENCE_FULL = 0.9
#: Power the confidence is raised to below that: it keeps the joints' order and puts the workbench's mark
#: (below 0.3) on the frames whose worst joint keeps under 49 % of its parts' best share so far.
CONFIDENCE_POWER = 2.0
#: The ends of evaluation points' names that pair a limb's joint with its fellow on the other side.
CONFIDENCE_SIDES = {"_l": "_r", "_r": "_l"}


def transition_sigma(body: Body, params: FilterParams, fps: float) -> np.ndarray:
    """Per-DOF spread between frames: typical speed divided by the frame rate."""
    t = params.transition
    angular = np.where(body.dof_segment == 0, t.root_angular_speed, t.angular_speed)
    return np.where(body.dof_axis < 3, t.linear_speed, angular) / float(fps)


def mirror_points(names) -> np.ndarray:
    """``(J,)``: for each evaluation point named in ``names``, the index of its fellow on the other side
    of the body (``wrist_l`` and ``wrist_r``, :data:`CONFIDENCE_SIDES`), or its own where it has none."""
    names = list(names)
    out = np.arange(len(names))
    for j, name in enumerate(names):
        other = name[:-2] + CONFIDENCE_SIDES.get(name[-2:], name[-2:])
        if other in names:
            out[j] = names.index(other)
    return out


def chain_down(fit: np.ndarray, seg: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Per evaluation point, the least of ``fit (J,)`` over the point and the points on the segments above
    its own (``seg (J,)`` each point's segment, ``parents (S,)``): a wrist is never surer than its elbow."""
    out = np.array(fit, dtype=float, copy=True)
    for j, s in enumerate(seg):
        s = parents[s]
        while s >= 0:
            out[j] = min(out[j], fit[seg == s].min(initial=1.0))
            s = parents[s]
    return out


class Tracker(AnnealedParticleFilter):
    """Tracks a body through observed frames with the annealed particle filter.

    Parameters
    ----------
    body : Body
    voxel_size : float
        The observations' voxel size (the model is rasterised at it).
    params : FilterParams
    fps : float
        Frame rate of the observations (sizes the transition spreads).
    """

    def __init__(self, body: Body, voxel_size: float, params: FilterParams = FilterParams(), fps: float = 30.0):
        self.body = body
        self.fps = float(fps)
        scorer = Scorer(body, voxel_size, params.weighting)
        partitions = resolve_partitions(body, params)
        #: limb recovery, when on (``None`` when off)
        self.recovery = (
            None
            if params.partitioning.recovery <= 0
            else LimbRecovery.for_body(body, partitions, np.diff(scorer.offsets), params)
        )
        self._reference: dict[str, float] = {}
        #: the weights of the frames tracked so far (the last :data:`CONFIDENCE_WINDOW` are used)
        self.recent_weights: list[float] = []
        #: each evaluation point's highest share of fitting model points so far in the run (:meth:`confidence`)
        self.confidence_reference: np.ndarray | None = None
        self._restarted: np.ndarray | None = None  # the last re-started pose (the next frame has no motion prior)
        super().__init__(
            SearchSpace(body.lower, body.upper, body.circular),
            scorer,
            partitions,
            transition_sigma(body, params, fps),
            params,
            refinements=[] if self.recovery is None else [self.recovery],
            points=lambda state: forward_kinematics(body, state)[1],
        )

    def observe(self, grid) -> Observation:
        """A frame's voxel grid as the scorer's observation (its region of interest)."""
        return observe(grid, self.params.weighting)

    def track_frame(self, obs, previous: np.ndarray, before: np.ndarray | None = None) -> FrameResult:
        """:meth:`AnnealedParticleFilter.track_frame`, its result with :meth:`confidence` added (and
        ``restarted``: whether :meth:`restart` replaced the estimate).

        The frame after a re-start has no motion prior (``before`` is dropped when ``previous`` is the
        re-started pose): the jump to it is no motion."""
        if before is not None and self._restarted is not None and np.array_equal(previous, self._restarted):
            before = None
        r = super().track_frame(obs, previous, before)
        r.restarted = False
        if self.params.partitioning.restart > 0:
            self.restart(obs, r)
        r.confidence = self.confidence(obs, r.state, r.weight)
        return r

    def restart(self, obs: Observation, r: FrameResult) -> bool:
        """Search the frame's pose afresh (:func:`core.tracking.auto_init.find_pose`) when its weight is below
        ``partitioning.restart`` times the median of the last :data:`CONFIDENCE_WINDOW` frames' weights
        (:attr:`recent_weights`; none at a run's first frame), and keep the found pose if it weighs more.

        Changes ``r`` in place (state, points, weight, evaluations and seconds; ``restarted``) and returns
        whether the pose was replaced. The search's seed is drawn from the filter's random stream.
        """
        recent = self.recent_weights[-CONFIDENCE_WINDOW:]
        if not recent or r.weight >= self.params.partitioning.restart * float(np.median(recent)):
            return False
        import time

        from core.tracking.auto_init import find_pose

        t0, evals0 = time.perf_counter(), self.scorer.evaluations
        found = find_pose(self.body, obs, self.params, seed=int(self.rng.integers(2**31)), scorer=self.scorer)
        r.evaluations += self.scorer.evaluations - evals0
        r.seconds += time.perf_counter() - t0
        if not found.weight > r.weight:
            return False
        r.state, r.weight, r.points = found.state, float(found.weight), self.points(found.state)
        r.restarted = True
        self._restarted = found.state
        return True

    def confidence(self, obs: Observation, state: np.ndarray, weight: float) -> np.ndarray:
        """How sure the estimate ``state`` (weighing ``weight``) is, per evaluation point: ``(J,)`` in [0, 1].

        The product of two signs that a joint is where the voxels are, over :data:`CONFIDENCE_FULL` (at
        most 1), raised to :data:`CONFIDENCE_POWER`:

        * its parts fit, and those above it: the share of the model points of the segment carrying the
          point and of its parent together (the point is a joint between them; the root's point: the root
          alone), that land on observed voxels no earlier part claimed (overlap detection: a limb hidden inside
          the trunk finds its voxels claimed), as a fraction of the highest that share has been in the run
          so far (:attr:`confidence_reference`, raised to this frame's where it is higher), and at most
          that share against the same share of its fellow on the other side (``wrist_l`` and ``wrist_r``:
          a limb off its voxels fits worse than the other one does); then the least of that over the
          point and the points above it in the body's tree (a wrist is no surer than its elbow: a lost
          upper arm carries the forearm off with it);
        * the whole body did not fall: ``min(1, weight / median)`` over the last
          :data:`CONFIDENCE_WINDOW` frames' weights (1 at a run's first frame).

        The weight is appended to :attr:`recent_weights`. One count of the estimate by the scorer (a
        copy of ``state``; no random numbers, not in the frame's ``evaluations``): the tracked states
        and weights are those without it. Scored on the robustness suite in docs/accuracy.md.
        """
        state = np.array(state, dtype=float)
        counts = self.scorer.state_counts(obs, state[None])
        hits, n = counts.hits_first[0].astype(float), counts.n_points.astype(float)
        seg = self.body.point_segment
        parents = self.body.parents
        parent = parents[seg]
        up = np.maximum(parent, 0)
        hits = np.where(parent >= 0, hits[seg] + hits[up], hits[seg])
        n = np.where(parent >= 0, n[seg] + n[up], n[seg])
        near = np.where(n > 0, hits / np.maximum(n, 1.0), 1.0)  # parts without points say nothing
        best = np.maximum(near, 1e-3)
        if self.confidence_reference is not None:
            best = np.maximum(best, self.confidence_reference)
        self.confidence_reference = best
        fit = np.minimum(1.0, near / best)
        other = mirror_points(self.body.point_names)  # a limb fits no better than its fellow does
        paired = other != np.arange(len(other))
        fit = np.where(paired, np.minimum(fit, near / np.maximum(near[other], 1e-3)), fit)
        chained = chain_down(fit, seg, parents)
        recent = self.recent_weights[-CONFIDENCE_WINDOW:]
        ref = float(np.median(recent)) if recent else 0.0
        fall = min(1.0, float(weight) / ref) if ref > 0 else 1.0
        self.recent_weights.append(float(weight))
        del self.recent_weights[:-CONFIDENCE_WINDOW]
        return np.clip(chained * fall / CONFIDENCE_FULL, 0.0, 1.0) ** CONFIDENCE_POWER

    @property
    def reference_shares(self) -> dict[str, float]:
        """Limb recovery's references (:attr:`LimbRecovery.reference`; empty when recovery is off)."""
        return self._reference if self.recovery is None else self.recovery.reference

    @reference_shares.setter
    def reference_shares(self, value: dict[str, float]) -> None:
        if self.recovery is None:
            self._reference = dict(value)
        else:
            self.recovery.reference = dict(value)


__all__ = [
    "CONFIDENCE_FULL",
    "CONFIDENCE_POWER",
    "CONFIDENCE_SIDES",
    "CONFIDENCE_WINDOW",
    "DIAGNOSTICS",
    "FrameResult",
    "Partition",
    "Tracker",
    "chain_down",
    "mirror_points",
    "parts_of",
    "resolve_partitions",
    "transition_sigma",
    "tree_partitions",
]
