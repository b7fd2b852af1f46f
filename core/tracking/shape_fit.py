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
from core.model.kinematics import forward_kinematics_batch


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
    obs,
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
    Several frames: ``state`` ``(K, D)`` and ``obs`` a sequence of ``K`` observations, whose weights'
    mean is maximised.
    """
    if not 0 < step <= reach:
        raise ValueError(f"shape fit: step must be in (0, reach], got step {step}, reach {reach}")
    names = list(segments)
    unknown = [n for n in names if n not in body.segment_names]
    if unknown:
        raise ValueError(f"shape fit: {', '.join(unknown)} not segments of body {body.name!r}")
    states, observations = _frames_of(body, state, obs, "shape fit")
    scorer = Scorer(body, observations[0].voxel_size, params)
    T, _ = forward_kinematics_batch(body, states)
    base = scorer.points.copy()
    offsets = scorer.offsets
    grid = np.arange(-reach, reach + 1e-9, step)

    def weigh_with(shifts):
        pts = base.copy()
        for n, d in shifts.items():
            s = body.segment_index(n)
            pts[offsets[s] : offsets[s + 1]] += np.asarray(d, np.float32)
        scorer.points = pts
        return weigh_frames(scorer, observations, T)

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


def _scaled_shapes(seg, f: dict) -> tuple:
    """``seg``'s shapes with their size fields scaled by ``f`` (``{field: factor}``)."""
    shapes = []
    for sh in seg.shapes:
        change = {k: getattr(sh, k) * v for k, v in f.items() if k in SIZE_FIELDS.get(sh.kind, ())}
        shapes.append(replace(sh, **change) if change else sh)
    return tuple(shapes)


def scale_sizes(body: Body, factors: dict) -> Body:
    """A new body with each named segment's shapes scaled across: ``{segment: {field: factor}}``."""
    segs = []
    for seg in body.segments:
        f = factors.get(seg.name)
        if f:
            seg = replace(seg, shapes=_scaled_shapes(seg, f))
        segs.append(seg)
    return Body(segs, body.name)


class SegmentRasters:
    """A body's rasterised points per segment, some of them replaced: the points a changed body's
    :class:`~core.model.shapes.RasterisedBody` would have, rasterising only the segments that change.

    :func:`~core.model.shapes.rasterise_body` rasterises shape after shape, segment after segment, so
    splicing a segment's new points in gives the very points (and offsets) of rasterising the changed
    body whole. Each replaced segment's points are cached by the key the caller gives them.
    """

    def __init__(self, body: Body, voxel_size: float):
        from core.model.shapes import rasterise_body

        self.body = body
        self.voxel_size = float(voxel_size)
        r = rasterise_body(body, self.voxel_size)
        self.base = [np.asarray(r.points[r.offsets[s] : r.offsets[s + 1]]) for s in range(body.n_segments)]
        self._cache: dict = {}

    def segment_points(self, s: int, shapes, key) -> np.ndarray:
        """The points ``(K, 3)`` of segment ``s`` with ``shapes`` (cached under ``key``)."""
        from core.model.shapes import rasterise_shape

        k = (s, key)
        if k not in self._cache:
            chunks = [rasterise_shape(sh, self.voxel_size) for sh in shapes]
            self._cache[k] = np.concatenate(chunks) if chunks else np.zeros((0, 3))
        return self._cache[k]

    def assemble(self, replaced: dict) -> tuple[np.ndarray, np.ndarray]:
        """``(points (P, 3) float32, offsets (S + 1,))`` with segment ``s``'s points ``replaced[s]``."""
        chunks = [replaced.get(s, self.base[s]) for s in range(self.body.n_segments)]
        offsets = np.zeros(len(chunks) + 1, np.int64)
        offsets[1:] = np.cumsum([len(c) for c in chunks])
        return np.ascontiguousarray(np.concatenate(chunks), dtype=np.float32), offsets


def weigh_frames(scorer, observations, T, parts=None) -> float:
    """Mean weight of one pose per frame: ``T (K, S, 4, 4)`` the segments' transforms in each of the
    ``K`` observations (the scorer's points as they are now)."""
    from core.measure.weight import combine

    w = [combine(scorer.counts(o, T[k][None]), scorer.params, parts)[0] for k, o in enumerate(observations)]
    return float(np.mean(w))


def fit_sizes(
    body: Body,
    state,
    obs,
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

    Several frames: ``state`` ``(K, D)`` and ``obs`` a sequence of ``K`` observations; the weight is
    then the mean of the frames' weights. Each candidate rasterises only the segments it scales
    (:class:`SegmentRasters`), giving the weights of rasterising the scaled body whole.
    """
    if not 0 < low <= 1 <= high or not 0 < step <= high - low:
        raise ValueError(f"size fit: need 0 < low <= 1 <= high and 0 < step <= high - low, got {low}, {high}, {step}")
    states, observations = _frames_of(body, state, obs, "size fit")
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
    scorer = Scorer(body, observations[0].voxel_size, params)
    rasters = SegmentRasters(body, observations[0].voxel_size)
    T, _ = forward_kinematics_batch(body, states)  # sizes move no joint: one posing serves every candidate

    def weigh(fs):
        replaced = {}
        for g, f in fs.items():
            key = tuple(sorted(f.items()))
            for n in g:
                s = body.segment_index(n)
                replaced[s] = rasters.segment_points(s, _scaled_shapes(body.segments[s], f), key)
        scorer.points, scorer.offsets = rasters.assemble(replaced)
        return weigh_frames(scorer, observations, T)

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


def _frames_of(body: Body, state, obs, what: str) -> tuple[np.ndarray, list]:
    """``(states (K, D), [K observations])`` from one state and observation, or ``K`` of each."""
    many = not isinstance(obs, Observation)
    observations = list(obs) if many else [obs]
    states = np.asarray(state, dtype=float)
    states = states if many else states[None]
    if states.ndim != 2 or len(states) != len(observations) or not observations:
        raise ValueError(
            f"{what}: need one state per observation, got states of shape {states.shape} for "
            f"{len(observations)} observation(s)"
        )
    if any(not isinstance(o, Observation) for o in observations):
        raise ValueError(f"{what}: observations must be core.measure.weight.Observation objects")
    sizes = {o.voxel_size for o in observations}
    if len(sizes) > 1:
        raise ValueError(f"{what}: the observations have different voxel sizes {sorted(sizes)}")
    return np.stack([body.check_state(q) for q in states]), observations


__all__ = [
    "SegmentRasters",
    "ShapeFit",
    "SizeFit",
    "fit_shapes",
    "fit_sizes",
    "scale_sizes",
    "shift_shapes",
    "weigh_frames",
]
