"""Tracking a body: the annealed particle filter over frames, set up for a body and voxels.

:class:`Tracker` is :class:`~core.tracking.filter.AnnealedParticleFilter`
(the thesis's algorithm 2) with its pieces made from a body: the search space
from the joint limits, the partitions from ``params.partitioning``'s scheme
(:mod:`core.tracking.schemes`), the scorer of the body's rasterised parts
(:class:`core.measure.weight.Scorer`), the spreads between frames from the
frame rate (thesis 4.4.4), the evaluation points by forward kinematics, and
limb recovery (:mod:`core.tracking.recovery`) as a refinement step when
``partitioning.recovery`` is on.
"""

from __future__ import annotations

import numpy as np

from core.measure.weight import Observation, Scorer
from core.model.body import Body
from core.model.kinematics import forward_kinematics
from core.tracking.apf import DIAGNOSTICS
from core.tracking.filter import AnnealedParticleFilter, FrameResult
from core.tracking.params import FilterParams
from core.tracking.recovery import LimbRecovery
from core.tracking.schemes import Partition, parts_of, resolve_partitions, tree_partitions
from core.tracking.search import SearchSpace


def transition_sigma(body: Body, params: FilterParams, fps: float) -> np.ndarray:
    """Per-DOF spread between frames: typical speed divided by the frame rate."""
    t = params.transition
    angular = np.where(body.dof_segment == 0, t.root_angular_speed, t.angular_speed)
    return np.where(body.dof_axis < 3, t.linear_speed, angular) / float(fps)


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
        return Observation.from_grid(grid, self.params.weighting.roi_margin)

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
    "DIAGNOSTICS",
    "FrameResult",
    "Partition",
    "Tracker",
    "parts_of",
    "resolve_partitions",
    "transition_sigma",
    "tree_partitions",
]
