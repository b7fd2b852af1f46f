"""Adapting where a body's shapes sit in their segments to the observed volume of one frame.

Adaptation from truth joints (:func:`core.model.adapt.fit_to_joints`) sets
segment lengths, but where the subject's flesh sits around its joints is
not in the joints: a model whose trunk is a few centimetres off the
subject's is pulled that far off the true joints by every frame's search
(the bias of the pelvis point). With the pose of one frame known (the truth
at the first frame, by inverse kinematics), :func:`fit_shapes` shifts the
shapes of chosen segments in their segment's frame, joints and evaluation
points staying where they are, so that the posed body fills the observed
voxels best (coordinate search on a grid of ``step`` up to ``reach`` along
each axis of the segment, segment after segment).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from core.measure.weight import Observation, Scorer, WeightParams
from core.model.body import Body, Placement


@dataclass(frozen=True)
class ShapeFit:
    """Result of :func:`fit_shapes`: the new body, each segment's shift (metres, in its own frame), and
    the weight of the pose before and after."""

    body: Body
    shifts: dict
    weight_before: float
    weight_after: float


def shift_shapes(body: Body, shifts: dict) -> Body:
    """A new body with the shapes of each segment named in ``shifts`` moved by its ``(3,)`` shift."""
    segs = []
    for s in body.segments:
        d = shifts.get(s.name)
        if d is not None and np.any(np.asarray(d) != 0):
            s = replace(
                s,
                shapes=tuple(
                    replace(
                        sh,
                        placement=Placement(tuple(np.add(sh.placement.translation, d).tolist()), sh.placement.rotation),
                    )
                    for sh in s.shapes
                ),
            )
        segs.append(s)
    return Body(segs, body.name)


def fit_shapes(
    body: Body,
    state,
    obs: Observation,
    segments,
    reach: float = 0.06,
    step: float = 0.01,
    rounds: int = 2,
    params: WeightParams = WeightParams(),
) -> ShapeFit:
    """Shift the shapes of ``segments`` (names) so that ``body`` in ``state`` weighs most on ``obs``.

    A shift moves a segment's rasterised points in its own frame, so each
    candidate is weighed without rasterising again; the best shift per axis
    is kept in turn, ``rounds`` times over the axes, segment after segment.
    """
    if not 0 < step <= reach:
        raise ValueError(f"shape fit: step must be in (0, reach], got step {step}, reach {reach}")
    names = list(segments)
    unknown = [n for n in names if n not in body.segment_names]
    if unknown:
        raise ValueError(f"shape fit: {', '.join(unknown)} not segments of body {body.name!r}")
    state = body.check_state(state)
    scorer = Scorer(body, obs.voxel_size, params)
    base = scorer.points.copy()
    offsets = scorer.offsets
    grid = np.arange(-reach, reach + 1e-9, step)

    def weigh_with(shifts):
        pts = base.copy()
        for n, d in shifts.items():
            s = body.segment_index(n)
            pts[offsets[s] : offsets[s + 1]] += np.asarray(d, np.float32)
        scorer.points = pts
        return float(scorer.weigh(obs, state[None])[0])

    shifts = {n: np.zeros(3) for n in names}
    before = best = weigh_with(shifts)
    for n in names:
        for _ in range(rounds):
            for axis in range(3):
                for v in grid:
                    trial = {**shifts, n: shifts[n].copy()}
                    trial[n][axis] = v
                    w = weigh_with(trial)
                    if w > best + 1e-12:
                        best, shifts = w, trial
    scorer.points = base
    out = {n: tuple(round(float(x), 6) for x in d) for n, d in shifts.items() if np.any(d != 0)}
    return ShapeFit(shift_shapes(body, out), out, before, best)


__all__ = ["ShapeFit", "fit_shapes", "shift_shapes"]
