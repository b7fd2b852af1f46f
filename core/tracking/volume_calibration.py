"""Calibrating the model to the subject from the volume alone (``--adapt volume``).

A lab has no truth joints, so a subject's segment lengths and girths are read
off the voxels: over several frames spread over the first seconds (the arms and
legs bend and stretch, which separates a segment's length from its neighbour's),
:func:`calibrate` alternates

1. the poses: each frame's pose searched again by annealing from the last one
   (the hierarchical scheme, down the tree, :class:`~core.tracking.tracker.Tracker`);
2. where the hands' and feet's shapes sit on their joints
   (:func:`core.tracking.shape_fit.fit_shapes`, :data:`EXTREMITIES`);
3. the sizes: the shapes' cross-sections over the same frames
   (:func:`core.tracking.shape_fit.fit_sizes` with several frames);
4. the lengths: a factor per segment group, left and right tied
   (:data:`LENGTH_GROUPS`, :func:`core.model.adapt.scale_segments`), searched
   group after group on a grid, the poses' angles held, so that the summed
   weight over the frames is highest (:func:`fit_lengths`);

and finally moves the trunk's shapes (:func:`core.tracking.shape_fit.fit_shapes`).
The model is first scaled to the subject's height: the visual hull's height,
the largest over the frames (:func:`hull_height`). :func:`adapt_from_volume` is
the adaptation's entry point; its poses come from the volume
(:func:`core.tracking.auto_init.find_pose`), never from truth.

The length search moves one group a little at a time with the angles held, so it
keeps the proportions it starts from: a longer leg alone lifts the body off its
trunk's volume, narrower clavicles alone move the arms off theirs. Before it,
:func:`search_proportions` tries a few proportions of the scaled model (the legs
longer under a trunk that keeps the height, :func:`trade_factors`; the clavicles
narrower: :data:`PROPORTIONS`), each calibrated for one round, and goes on
(:func:`resume`) with the one that weighs most after it.

Every candidate length or size rasterises only the segments it changes
(:class:`~core.tracking.shape_fit.SegmentRasters`). docs/calibration.md has what it
achieves on the suite's subjects and what it costs.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from core.errors import ModelError
from core.measure.weight import Observation, Scorer, WeightParams, observe
from core.model.adapt import body_height, scale_segments, scale_to_height
from core.model.body import Body
from core.model.kinematics import forward_kinematics_batch
from core.tracking.shape_fit import SIZE_GROUPS, SegmentRasters, fit_shapes, fit_sizes, weigh_frames

#: the segment groups :func:`fit_lengths` gives a length factor each, left and right together (the
#: pelvis's factor is the hip width and height, the clavicles' the shoulder width; hands, feet and
#: head keep the height's scale: their boxes and ellipsoid do not scale along the segment)
LENGTH_GROUPS = (
    ("pelvis",),
    ("abdomen",),
    ("thorax",),
    ("clavicle_l", "clavicle_r"),
    ("upperarm_l", "upperarm_r"),
    ("forearm_l", "forearm_r"),
    ("thigh_l", "thigh_r"),
    ("shank_l", "shank_r"),
)

#: the segments whose shapes :func:`calibrate` moves on their joints before fitting lengths
EXTREMITIES = ("hand_l", "hand_r", "foot_l", "foot_r")

#: frames a calibration uses by default, and the seconds from the start they are spread over
DEFAULT_FRAMES = 5
DEFAULT_SPAN_S = 2.0


def calibration_frames(n_frames: int, start: int, fps: float, count: int = DEFAULT_FRAMES, span=DEFAULT_SPAN_S):
    """``count`` frame indices from ``start`` spread evenly over ``span`` seconds (fewer if the sequence
    is shorter), ``start`` first."""
    n_frames, start, count = int(n_frames), int(start), int(count)
    if count < 1:
        raise ValueError(f"volume calibration: frames must be at least 1, got {count}")
    if not 0 <= start < n_frames:
        raise ValueError(f"volume calibration: start frame {start} is outside the {n_frames} frames")
    if not (np.isfinite(span) and span >= 0) or not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"volume calibration: span and fps must be non-negative and positive, got {span}, {fps}")
    last = min(n_frames - 1, start + int(round(span * fps)))
    return sorted({int(round(x)) for x in np.linspace(start, last, count)})


def hull_height(grid) -> float:
    """Height in metres of the occupied voxels of ``grid`` (a :class:`~core.volume.grid.VoxelGrid` or an
    :class:`~core.measure.weight.Observation`): lowest to highest voxel, their own extent included."""
    occ = np.asarray(grid.occupancy) != 0
    z = np.flatnonzero(occ.any(axis=(0, 1)))
    if len(z) == 0:
        return 0.0
    return float((z[-1] - z[0] + 1) * grid.voxel_size)


def weigh_poses(body: Body, states, observations, params: WeightParams = WeightParams()) -> float:
    """Mean weight of ``body`` in ``states (K, D)`` on the ``K`` observations."""
    scorer = Scorer(body, observations[0].voxel_size, params)
    T, _ = forward_kinematics_batch(body, np.asarray(states, dtype=float))
    return weigh_frames(scorer, observations, T)


@dataclass(frozen=True)
class LengthFit:
    """Result of :func:`fit_lengths`: the new body, its states (the root's height moved with the
    lengths), each group's factor (``"thigh_l+thigh_r": 1.04``), the frames' mean weight before and after."""

    body: Body
    states: np.ndarray
    factors: dict
    weight_before: float
    weight_after: float


def fit_lengths(
    body: Body,
    states,
    observations,
    groups=LENGTH_GROUPS,
    low: float = 0.85,
    high: float = 1.15,
    step: float = 0.025,
    rounds: int = 1,
    params: WeightParams = WeightParams(),
    fine: float | None = None,
    trade=None,
) -> LengthFit:
    """Scale the lengths of the ``groups`` ' segments so that ``body`` in ``states`` weighs most.

    ``states (K, D)`` are poses in the ``K`` ``observations``; a candidate keeps each state's angles and
    scales one group (:func:`~core.model.adapt.scale_segments`: its children's anchors, its shapes along
    the segment), on the grid ``low .. high`` by ``step``, group after group, ``rounds`` times; the mean
    of the frames' weights decides. Each frame's root stays, or rises or sinks with a candidate so that
    the frame's lowest evaluation point keeps its height (a longer shank need not push the standing foot
    into the floor), whichever weighs more; the result's states are so placed. Groups naming segments
    the body lacks are left out.

    ``fine`` (a step smaller than ``step``): after a group's grid, the factors within one ``step`` of its
    best by ``fine`` (coarse to fine). ``trade`` (leg factors, e.g. ``(0.95, 1.05, 1.1)``): before the
    groups, the legs (:data:`LEGS`) scaled by each factor and the trunk (:data:`TRUNK`) by the factor that
    keeps the body's standing height (:func:`trade_factor`), the roots placed as above: a longer leg
    under a shorter trunk, which one group at a time cannot reach (each alone changes the height).
    """
    if not 0 < low <= 1 <= high or not 0 < step <= high - low:
        raise ValueError(f"length fit: need 0 < low <= 1 <= high and 0 < step <= high - low, got {low}, {high}, {step}")
    if int(rounds) < 1:
        raise ValueError(f"length fit: rounds must be at least 1, got {rounds}")
    if fine is not None and not 0 < fine < step:
        raise ValueError(f"length fit: fine must be in (0, step), got {fine} for step {step}")
    trade = () if trade is None else tuple(float(f) for f in trade)
    if any(not (np.isfinite(f) and f > 0) for f in trade):
        raise ValueError(f"length fit: trade factors must be positive, got {trade}")
    observations = list(observations)
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or len(states) != len(observations) or not observations:
        raise ValueError(f"length fit: need one state per observation, got {states.shape} for {len(observations)}")
    names = set(body.segment_names)
    groups = [tuple(g) for g in groups if all(n in names for n in g)]
    grid = np.unique(np.round(np.append(np.arange(low, high + 1e-9, step), 1.0), 6))
    voxel = observations[0].voxel_size
    scorer = Scorer(body, voxel, params)
    rasters = SegmentRasters(body, voxel)
    tz = int(body.dof_index[0, 2])
    _, P0 = forward_kinematics_batch(body, states)
    seg = {g: [body.segment_index(n) for n in g] for g in groups}

    def placed(b):
        """Each frame's weight and state for ``b``: the root where it was, or moved up or down so that the
        frame's lowest evaluation point keeps its height, whichever weighs more."""
        T, P = forward_kinematics_batch(b, states)
        w = np.array([weigh_frames(scorer, [o], T[k : k + 1]) for k, o in enumerate(observations)])
        if tz < 0:
            return w, states
        q = states.copy()
        q[:, tz] += P0[:, :, 2].min(axis=1) - P[:, :, 2].min(axis=1)
        T, _ = forward_kinematics_batch(b, q)
        w2 = np.array([weigh_frames(scorer, [o], T[k : k + 1]) for k, o in enumerate(observations)])
        up = w2 > w
        return np.where(up, w2, w), np.where(up[:, None], q, states)

    def weigh(k):
        try:
            b = scale_segments(body, k)
        except ModelError:  # a length out of the model's human-scale bounds
            return -np.inf
        replaced = {s: rasters.segment_points(s, b.segments[s].shapes, float(k[s])) for s in np.flatnonzero(k != 1.0)}
        scorer.points, scorer.offsets = rasters.assemble(replaced)
        return float(np.mean(placed(b)[0]))

    def with_group(k, g, v):
        out = k.copy()
        out[seg[g]] = v
        return out

    factors = np.ones(body.n_segments)
    before = best = weigh(factors)
    for f in trade:
        try:
            k = trade_factors(body, f)
        except ModelError:  # no trunk keeps the height: out of the model's bounds
            continue
        w = weigh(k)
        if w > best + 1e-12:
            best, factors = w, k
    for _ in range(int(rounds)):
        for g in groups:
            for v in grid:
                if v == factors[seg[g][0]]:
                    continue
                trial = with_group(factors, g, float(v))
                w = weigh(trial)
                if w > best + 1e-12:
                    best, factors = w, trial
            if fine is not None:
                c = factors[seg[g][0]]
                for v in np.round(np.arange(c - step + fine, c + step - 1e-9, fine), 6):
                    if v == factors[seg[g][0]] or v <= 0:
                        continue
                    trial = with_group(factors, g, float(v))
                    w = weigh(trial)
                    if w > best + 1e-12:
                        best, factors = w, trial
    known = [g for g in LENGTH_GROUPS if all(n in names for n in g) and g not in groups]
    kept = {}
    for g in groups + known:  # a trade changes the legs' and trunk's lengths, searched or not
        v = float(factors[body.segment_index(g[0])])
        if v != 1.0:
            kept["+".join(g)] = round(v, 4)
    b = scale_segments(body, factors)
    weigh(factors)  # the scorer's points: the fitted body's
    return LengthFit(b, placed(b)[1], kept, before, best)


#: the legs' segments :func:`trade_factors` lengthens or shortens together, and the trunk's that make up
#: for it so that the body keeps its height
LEGS = ("thigh_l", "thigh_r", "shank_l", "shank_r")
TRUNK = ("abdomen", "thorax")


def trade_factors(body: Body, leg: float, legs=LEGS, trunk=TRUNK) -> np.ndarray:
    """Length factors ``(S,)``: ``legs`` ' segments scaled by ``leg``, ``trunk`` ' by the factor that keeps
    ``body``'s standing height (:func:`~core.model.adapt.body_height`). Raises
    :class:`~core.errors.ModelError` where no positive factor does, or a length leaves the model's bounds."""
    missing = [n for n in (*legs, *trunk) if n not in body.segment_names]
    if missing:
        raise ModelError(f"trade of lengths: body {body.name!r} has no segment {', '.join(missing)}")
    k = np.ones(body.n_segments)
    k[[body.segment_index(n) for n in legs]] = float(leg)
    h0 = body_height(body)
    h1 = body_height(scale_segments(body, k))
    t = [body.segment_index(n) for n in trunk]
    k2 = k.copy()
    k2[t] = 0.9
    h2 = body_height(scale_segments(body, k2))
    if abs(h1 - h2) < 1e-9:
        raise ModelError("trade of lengths: the trunk's segments do not change the height")
    g = 1.0 + 0.1 * (h0 - h1) / (h1 - h2)  # the height is linear in the trunk's factor
    if not g > 0:
        raise ModelError(f"trade of lengths: legs x{leg} leave no trunk to keep the height")
    k[t] = g
    scale_segments(body, k)  # raises where a length leaves the bounds
    return k


def refine_poses(body: Body, states, observations, params, passes: int = 1) -> np.ndarray:
    """Each frame's pose searched again from ``states (K, D)`` by annealing (``passes`` times): the
    hierarchical scheme down the tree with ``params`` ' annealing and weighting, no limb recovery."""
    from core.tracking.params import PartitionParams
    from core.tracking.tracker import Tracker

    p = dataclasses.replace(
        params,
        partitioning=PartitionParams(scheme="hierarchical", recovery=0.0, trunk_factor=2.0),
    )
    tracker = Tracker(body, observations[0].voxel_size, p)
    out = np.array(states, dtype=float)
    for _ in range(int(passes)):
        for k, obs in enumerate(observations):
            out[k] = tracker.track_frame(obs, out[k]).state
    return out


@dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    body : Body
        The calibrated body.
    states : (K, D) ndarray
        Its poses in the frames calibrated on.
    length_factors : dict
        Each length group's factor over the body calibrated from (``"thigh_l+thigh_r": 1.04``).
    size_factors : dict
        Each size group's factors per size field (``{"thigh_l+thigh_r": {"r1": 1.1, "r2": 0.95}}``).
    shape_shifts : dict
        The shifts of the hands', feet's and trunk's shapes, metres in their segments' frames.
    weight_before, weight_after : float
        The frames' mean weight of the body calibrated from in the poses it was given, and after.
    history : list
        ``(step, weight)`` after each step, in order.
    """

    body: Body
    states: np.ndarray
    length_factors: dict
    size_factors: dict
    shape_shifts: dict
    weight_before: float
    weight_after: float
    history: list


def calibrate(
    body: Body,
    observations,
    states,
    params,
    rounds: int = 2,
    length_groups=LENGTH_GROUPS,
    size_groups=SIZE_GROUPS,
    extremities=EXTREMITIES,
    first_round: int = 1,
    finish: bool = True,
) -> Calibration:
    """Calibrate ``body``'s lengths and sizes to the subject seen in ``observations`` (see the module doc).

    ``states (K, D)`` are first poses in the ``K`` observations (from the volume:
    :func:`~core.tracking.auto_init.find_pose`); ``params`` a
    :class:`~core.tracking.params.FilterParams` (its annealing refines the poses, its weighting weighs).
    ``rounds`` times: the poses refined, the ``extremities`` ' shapes moved on their joints, the sizes
    fitted, the lengths fitted (sizes first: a limb's girth judged on a wrong length biases it less than
    its length judged on a wrong girth); then the poses once more and the trunk's shapes moved.

    The rounds are numbered from ``first_round`` (the first round's lengths are searched by 2.5 %, later
    ones' by 1.25 %): a calibration goes on from another's result (:func:`resume`). ``finish=False``
    leaves out the last poses and the trunk's shapes (a calibration to be resumed).
    """
    if int(first_round) < 1:
        raise ValueError(f"volume calibration: first_round must be at least 1, got {first_round}")
    observations = list(observations)
    if not observations or any(not isinstance(o, Observation) for o in observations):
        raise ValueError("volume calibration: needs one or more core.measure.weight.Observation")
    states = np.array(states, dtype=float)
    if states.shape != (len(observations), body.n_dofs):
        raise ValueError(
            f"volume calibration: needs one state of {body.n_dofs} DOFs per observation, got {states.shape} "
            f"for {len(observations)}"
        )
    if int(rounds) < 1:
        raise ValueError(f"volume calibration: rounds must be at least 1, got {rounds}")
    states = np.stack([body.check_state(q) for q in states])
    weighting = params.weighting
    before = weigh_poses(body, states, observations, weighting)
    history = [("start", round(before, 4))]
    lengths: dict = {}
    sizes: dict = {}
    shifts: dict = {}
    for r in range(int(first_round) - 1, int(first_round) - 1 + int(rounds)):
        states = refine_poses(body, states, observations, params)
        history.append((f"poses {r + 1}", round(weigh_poses(body, states, observations, weighting), 4)))
        ends = [n for n in extremities if n in body.segment_names]
        if ends:  # where hands and feet sit on their joints biases the lengths of the limbs they end
            ex = fit_shapes(body, states, observations, ends, reach=0.1, step=0.01, rounds=1, params=weighting)
            body = ex.body
            for n, d in ex.shifts.items():
                shifts[n] = tuple(round(a + b, 6) for a, b in zip(shifts.get(n, (0.0, 0.0, 0.0)), d))
            history.append((f"ends {r + 1}", round(ex.weight_after, 4)))
        sf = fit_sizes(body, states, observations, size_groups, rounds=1, params=weighting)
        body = sf.body
        for g, f in sf.factors.items():
            mine = sizes.setdefault(g, {})
            for k, v in f.items():
                mine[k] = round(mine.get(k, 1.0) * v, 4)
        history.append((f"sizes {r + 1}", round(sf.weight_after, 4)))
        step = 0.025 if r == 0 else 0.0125
        lf = fit_lengths(body, states, observations, length_groups, 1 - 6 * step, 1 + 6 * step, step, params=weighting)
        body, states = lf.body, lf.states
        for g, v in lf.factors.items():
            lengths[g] = round(lengths.get(g, 1.0) * v, 4)
        history.append((f"lengths {r + 1}", round(lf.weight_after, 4)))
    if not finish:
        return Calibration(body, states, lengths, sizes, shifts, before, lf.weight_after, history)
    states = refine_poses(body, states, observations, params)
    history.append(("poses", round(weigh_poses(body, states, observations, weighting), 4)))
    from core.tracking.schemes import tree_partitions

    trunk = np.unique(body.dof_segment[tree_partitions(body)[0][1]])
    sh = fit_shapes(body, states, observations, [body.segment_names[i] for i in trunk], params=weighting)
    body = sh.body
    shifts.update(sh.shifts)
    history.append(("trunk shapes", round(sh.weight_after, 4)))
    return Calibration(body, states, lengths, sizes, shifts, before, sh.weight_after, history)


#: the proportions :func:`search_proportions` tries, one after the other, each a name and its factors:
#: the legs' length (the trunk making up the height, :func:`trade_factors`), then the clavicles' (the
#: shoulders' width); 1 is the body as it is (:func:`proportion_factors` also knows ``arms``, left out:
#: shorter arms weighed less on every subject of docs/calibration.md)
PROPORTIONS = (("legs", (1.0, 1.05, 1.1, 1.15)), ("clavicles", (1.0, 0.85, 0.7, 0.55)))
CLAVICLES = ("clavicle_l", "clavicle_r")
ARMS = ("upperarm_l", "upperarm_r", "forearm_l", "forearm_r")


def proportion_factors(body: Body, legs: float = 1.0, clavicles: float = 1.0, arms: float = 1.0) -> np.ndarray:
    """Length factors ``(S,)`` of a proportion: the legs by ``legs`` under a trunk that keeps the
    height (:func:`trade_factors`), the clavicles by ``clavicles``, the upper arms and forearms by ``arms``."""
    k = trade_factors(body, legs) if legs != 1.0 else np.ones(body.n_segments)
    for names, v in ((CLAVICLES, clavicles), (ARMS, arms)):
        k[[body.segment_index(n) for n in names if n in body.segment_names]] = float(v)
    return k


def keep_lowest(body: Body, other: Body, states) -> np.ndarray:
    """``states (K, D)`` of ``body`` with each root moved up or down so that ``other`` in them has its
    lowest evaluation point where ``body`` has it (a longer leg stands on the same floor)."""
    states = np.array(states, dtype=float)
    tz = int(body.dof_index[0, 2])
    if tz >= 0:
        _, P0 = forward_kinematics_batch(body, states)
        _, P = forward_kinematics_batch(other, states)
        states[:, tz] += P0[:, :, 2].min(axis=1) - P[:, :, 2].min(axis=1)
    return states


@dataclass(frozen=True)
class ProportionSearch:
    """Result of :func:`search_proportions`: the body in the best proportion, its states, the
    proportion (``{"legs": 1.1, "clavicles": 0.7}``), the length factors it gave each group of
    :data:`LENGTH_GROUPS`, the ``(proportion, weight)`` of every one tried, and the best one's first
    round of calibration (unfinished, to :func:`resume`; ``None`` where none was tried)."""

    body: Body
    states: np.ndarray
    proportion: dict
    length_factors: dict
    tried: list
    calibration: Calibration | None


def search_proportions(body: Body, observations, states, params, proportions=PROPORTIONS) -> ProportionSearch:
    """The proportion of ``body`` whose first round of calibration weighs most (coordinate search over
    ``proportions``).

    :func:`fit_lengths` moves one group a little at a time with the poses' angles held, so it keeps the
    legs' and the shoulders' proportions of the body it starts from (a longer leg alone lifts the body
    off its trunk's volume, narrower clavicles alone move the arms off theirs). Here each proportion
    (``proportions``: a name of :func:`proportion_factors` and its factors, tried in turn, the best of
    each kept) is calibrated for a round (:func:`calibrate`, ``rounds=1, finish=False``, from ``states``
    with the roots kept on the floor, :func:`keep_lowest`), and the frames' weight after it decides.
    """
    known = ("legs", "clavicles", "arms")
    unknown = [name for name, _ in proportions if name not in known]
    if unknown:
        raise ValueError(f"proportion search: unknown proportion {', '.join(unknown)}; known: {', '.join(known)}")
    key_of = lambda p: tuple(sorted(p.items()))  # noqa: E731
    best = {name: 1.0 for name, _ in proportions}
    runs: dict = {}
    for name, values in proportions:
        for v in values:
            trial = {**best, name: float(v)}
            key = key_of(trial)
            if key not in runs:
                try:
                    b = scale_segments(body, proportion_factors(body, **trial))
                except ModelError:  # out of the model's bounds
                    runs[key] = None
                    continue
                runs[key] = calibrate(b, observations, keep_lowest(body, b, states), params, rounds=1, finish=False)
            mine, top = runs[key], runs.get(key_of(best))
            if mine is not None and (top is None or mine.weight_after > top.weight_after):
                best = trial
    k = proportion_factors(body, **best)
    b = scale_segments(body, k)
    names = set(body.segment_names)
    factors = {}
    for g in LENGTH_GROUPS:
        if all(n in names for n in g) and k[body.segment_index(g[0])] != 1.0:
            factors["+".join(g)] = round(float(k[body.segment_index(g[0])]), 4)
    tried = [[dict(key), None if c is None else round(float(c.weight_after), 4)] for key, c in runs.items()]
    return ProportionSearch(b, keep_lowest(body, b, states), best, factors, tried, runs.get(key_of(best)))


def resume(first: Calibration, observations, params, rounds: int = 1, **kwargs) -> Calibration:
    """``first`` (a :func:`calibrate` with ``finish=False``) calibrated ``rounds`` more rounds and finished:
    one calibration, its factors multiplied, its shifts added, its history the two's in order."""
    done = sum(1 for n, _ in first.history if n.startswith("lengths "))
    more = calibrate(first.body, observations, first.states, params, rounds=rounds, first_round=done + 1, **kwargs)
    lengths = dict(first.length_factors)
    for g, v in more.length_factors.items():
        lengths[g] = round(lengths.get(g, 1.0) * v, 4)
    sizes = {g: dict(f) for g, f in first.size_factors.items()}
    for g, f in more.size_factors.items():
        mine = sizes.setdefault(g, {})
        for k, v in f.items():
            mine[k] = round(mine.get(k, 1.0) * v, 4)
    shifts = dict(first.shape_shifts)
    for n, d in more.shape_shifts.items():
        shifts[n] = tuple(round(a + b, 6) for a, b in zip(shifts.get(n, (0.0, 0.0, 0.0)), d))
    history = list(first.history) + list(more.history[1:])
    return Calibration(more.body, more.states, lengths, sizes, shifts, first.weight_before, more.weight_after, history)


def _find_pose():
    try:
        from core.tracking.auto_init import find_pose
    except ImportError as exc:
        raise ModelError(
            "adapt from the volume needs poses found in the volume (core.tracking.auto_init.find_pose), "
            f"which this installation lacks: {exc}"
        ) from exc
    return find_pose


def adapt_from_volume(s, info: dict):
    """The ``volume`` adaptation: ``s`` (a :class:`core.app.modes.Start`) with its body calibrated to the
    subject from the volume alone, no truth read (:func:`calibrate`).

    The frames: :data:`DEFAULT_FRAMES` spread over the first :data:`DEFAULT_SPAN_S` seconds from
    ``s.start`` (empty ones left out). The body is scaled to the tallest of their visual hulls, each
    frame's first pose found in its volume (:func:`~core.tracking.auto_init.find_pose`), the
    proportions searched (:func:`search_proportions`, :data:`PROPORTIONS`) and the best one's
    calibration resumed (:func:`resume`). Records in ``info``: the frames, the hull's height and the
    scale, the proportion and each one tried with its weight, the length factors (over the scaled body:
    the proportion's times the calibration's) and size factors, the shapes' shifts, the weights before
    and after (and after each step), wall and CPU seconds (``time.process_time``).
    The start's ``state`` (where the start has one) is the calibrated body's pose at ``s.start``.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    find_pose = _find_pose()
    fps = float(getattr(s.frames, "fps", 30.0) or 30.0)
    idx = calibration_frames(len(s.frames), s.start, fps, DEFAULT_FRAMES, DEFAULT_SPAN_S)
    weighting = s.params.weighting
    grids = {k: s.frames.frame(k) for k in idx}
    idx = [k for k in idx if np.any(np.asarray(grids[k].occupancy))]
    if not idx or idx[0] != s.start:
        raise ValueError(f"adapt from the volume: frame {s.start}, the run's first, has no occupied voxels")
    observations = [observe(grids[k], weighting) for k in idx]
    height = max(hull_height(grids[k]) for k in idx)
    body = s.body
    scale = height / body_height(body)
    body = scale_to_height(body, height)
    states = np.stack([find_pose(body, o, s.params, seed=i).state for i, o in enumerate(observations)])
    prop = search_proportions(body, observations, states, s.params, PROPORTIONS)
    if prop.calibration is None:
        cal = calibrate(prop.body, observations, prop.states, s.params)
    else:
        cal = resume(prop.calibration, observations, s.params)
    lengths = dict(prop.length_factors)
    for g, v in cal.length_factors.items():
        lengths[g] = round(lengths.get(g, 1.0) * v, 4)
    info.update(
        frames=idx,
        hull_height_m=round(height, 4),
        scale=round(scale, 4),
        proportion=prop.proportion,
        proportions_tried=prop.tried,
        length_factors=lengths,
        size_factors=cal.size_factors,
        shape_shifts_m=cal.shape_shifts,
        weight=[round(cal.weight_before, 4), round(cal.weight_after, 4)],
        steps=[[n, w] for n, w in cal.history],
        seconds=round(time.perf_counter() - t0, 1),
        cpu_seconds=round(time.process_time() - c0, 1),
    )
    changes = {"body": cal.body, "ik": None}
    if any(f.name == "state" for f in dataclasses.fields(s)):
        changes["state"] = cal.states[0]
    return dataclasses.replace(s, **changes)


__all__ = [
    "ARMS",
    "CLAVICLES",
    "Calibration",
    "DEFAULT_FRAMES",
    "DEFAULT_SPAN_S",
    "LEGS",
    "LENGTH_GROUPS",
    "LengthFit",
    "PROPORTIONS",
    "ProportionSearch",
    "TRUNK",
    "adapt_from_volume",
    "calibrate",
    "calibration_frames",
    "fit_lengths",
    "hull_height",
    "keep_lowest",
    "proportion_factors",
    "refine_poses",
    "resume",
    "search_proportions",
    "trade_factors",
    "weigh_poses",
]
