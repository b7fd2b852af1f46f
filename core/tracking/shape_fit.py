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


#: the shape fields :func:`fit_sizes` scales (the cross-section, never a length along the segment)
SIZE_FIELDS = {"elliptic_cylinder": ("r1", "r2"), "ellipsoid": ("a", "b"), "sphere": ("r",), "box": ("sx",)}

#: the segments whose sizes :func:`fit_sizes` fits by default, left and right together
SIZE_GROUPS = (
    ("pelvis",),
    ("abdomen",),
    ("thorax",),
    ("thigh_l", "thigh_r"),
    ("shank_l", "shank_r"),
    ("upperarm_l", "upperarm_r"),
    ("forearm_l", "forearm_r"),
)


@dataclass(frozen=True)
class SizeFit:
    """Result of :func:`fit_sizes`: the new body, each group's factors per size field (``"thigh_l+thigh_r":
    {"r1": 1.1, "r2": 0.95}``), and the weight of the pose before and after."""

    body: Body
    factors: dict
    weight_before: float
    weight_after: float


def scale_sizes(body: Body, factors: dict) -> Body:
    """A new body with each named segment's shapes scaled across: ``{segment: {field: factor}}``."""
    segs = []
    for seg in body.segments:
        f = factors.get(seg.name)
        if f:
            shapes = []
            for sh in seg.shapes:
                change = {k: getattr(sh, k) * v for k, v in f.items() if k in SIZE_FIELDS.get(sh.kind, ())}
                shapes.append(replace(sh, **change) if change else sh)
            seg = replace(seg, shapes=tuple(shapes))
        segs.append(seg)
    return Body(segs, body.name)


def fit_sizes(
    body: Body,
    state,
    obs: Observation,
    groups=SIZE_GROUPS,
    low: float = 0.7,
    high: float = 1.5,
    step: float = 0.05,
    rounds: int = 2,
    params: WeightParams = WeightParams(),
) -> SizeFit:
    """Scale the cross-sections of the ``groups`` ' segments so that ``body`` in ``state`` weighs most on ``obs``.

    Each group (segments scaled alike: a left and a right limb) has a factor per size field of its
    shapes (:data:`SIZE_FIELDS`: an elliptic cylinder's two radii apart, so a trunk's width and depth
    fit each their own), searched on the grid ``low .. high`` by ``step``, field after field, group
    after group, ``rounds`` times; lengths along the segments, joints and evaluation points stay.
    Groups naming segments the body lacks are left out.
    """
    if not 0 < low <= 1 <= high or not 0 < step <= high - low:
        raise ValueError(f"size fit: need 0 < low <= 1 <= high and 0 < step <= high - low, got {low}, {high}, {step}")
    state = body.check_state(state)
    names = set(body.segment_names)
    groups = [tuple(g) for g in groups if all(n in names for n in g)]
    grid = np.unique(np.round(np.append(np.arange(low, high + 1e-9, step), 1.0), 6))
    fields_of = {
        g: sorted(
            {k for n in g for sh in body.segments[body.segment_index(n)].shapes for k in SIZE_FIELDS.get(sh.kind, ())}
        )
        for g in groups
    }
    factors = {g: dict.fromkeys(fields_of[g], 1.0) for g in groups}

    def weigh(fs):
        per_segment = {n: f for g, f in fs.items() for n in g}
        b = scale_sizes(body, per_segment)
        return float(Scorer(b, obs.voxel_size, params).weigh(obs, state[None])[0])

    before = best = weigh(factors)
    for _ in range(rounds):
        for g in groups:
            for k in fields_of[g]:
                for v in grid:
                    if v == factors[g][k]:
                        continue
                    trial = {**factors, g: {**factors[g], k: float(v)}}
                    w = weigh(trial)
                    if w > best + 1e-12:
                        best, factors = w, trial
    kept = {
        "+".join(g): {k: round(v, 4) for k, v in f.items()}
        for g, f in factors.items()
        if any(v != 1 for v in f.values())
    }
    per_segment = {n: f for g, f in factors.items() for n in g}
    return SizeFit(scale_sizes(body, per_segment), kept, before, best)


__all__ = ["ShapeFit", "SizeFit", "fit_shapes", "fit_sizes", "scale_sizes", "shift_shapes"]
