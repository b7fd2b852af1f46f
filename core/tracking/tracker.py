"""Tracking runs: the annealed particle filter over a volume sequence.

Per frame: re-seed particles around the last estimate (thesis 4.4.4: spreads
sized from the frame rate, a share of them wider), then search the
partitions in order (thesis 4.5.1; one partition of all DOFs is the global
search), each weighed on its own parts, and record the estimate, its weight,
its evaluation points and every layer's diagnostics.

The filter itself (:func:`core.tracking.apf.anneal`) knows nothing about
bodies; :class:`Tracker` connects it to a body, a scorer and observations.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np

from core.measure.weight import Observation, Scorer
from core.model.body import Body
from core.model.kinematics import forward_kinematics
from core.tracking.apf import DIAGNOSTICS, anneal
from core.tracking.diffusion import respect_limits
from core.tracking.params import FilterParams

#: thesis fig. 4.8: the torso with upper arms and thighs first, then the rest
THESIS_FIRST_PARTITION = ("root", "lumbar", "thoracic", "shoulder_l", "shoulder_r", "hip_l", "hip_r")


@dataclass(frozen=True)
class Partition:
    """DOFs searched together (``dofs (D,) bool``) and the parts they are weighed on (``parts (S,) bool``)."""

    name: str
    dofs: np.ndarray
    parts: np.ndarray | None


def _names_to_mask(body: Body, names: Sequence[str], what: str) -> np.ndarray:
    mask = np.zeros(body.n_dofs, bool)
    joints = {n.split(".", 1)[0] for n in body.dof_names}
    for n in names:
        if n in body.dof_names:
            mask[body.dof(n)] = True
        elif n in joints:
            mask |= np.array([d.split(".", 1)[0] == n for d in body.dof_names])
        else:
            raise ValueError(f"{what}: {n!r} is neither a DOF nor a joint of body {body.name!r}")
    return mask


def parts_of(body: Body, dofs: np.ndarray) -> np.ndarray:
    """Segments a partition is weighed on: those carrying one of its DOFs, and the DOF-less
    segments hanging from them."""
    own = np.zeros(body.n_segments, bool)
    own[np.unique(body.dof_segment[dofs])] = True
    has_dofs = np.zeros(body.n_segments, bool)
    has_dofs[np.unique(body.dof_segment)] = True
    for s in range(body.n_segments):
        p = body.parents[s]
        if not has_dofs[s] and p >= 0 and own[p]:
            own[s] = True
    return own


def tree_partitions(body: Body) -> list[tuple[str, np.ndarray]]:
    """The hierarchical scheme: the trunk, then every limb hanging from it, in tree order.

    The trunk is every segment that branches (two or more children) and
    everything above one; each remaining subtree hanging from the trunk is a
    limb (for the default model: the head, both arms with their clavicles,
    both legs).
    """
    children = [body.children(i) for i in range(body.n_segments)]
    branching = {i for i in range(body.n_segments) if len(children[i]) >= 2} or {0}
    trunk = set()
    for b in branching:
        t = b
        while t >= 0:
            trunk.add(t)
            t = int(body.parents[t])
    out = [("trunk", np.isin(body.dof_segment, sorted(trunk)))]
    for s in sorted(trunk):
        for c in children[s]:
            if c in trunk:
                continue
            limb = body.subtree(c)
            out.append((body.segment_names[c], np.isin(body.dof_segment, limb)))
    return [(n, m) for n, m in out if m.any()]


def resolve_partitions(body: Body, params: FilterParams) -> list[Partition]:
    """The partitions of ``params.partitioning`` for ``body`` (every DOF in exactly one)."""
    p = params.partitioning
    if p.scheme == "global":
        return [Partition("global", np.ones(body.n_dofs, bool), None)]
    if p.scheme == "thesis":
        first = _names_to_mask(body, THESIS_FIRST_PARTITION, "thesis partition")
        masks = [first, ~first]
        names = ["torso+upper limbs", "rest"]
    elif p.scheme == "hierarchical":
        names, masks = zip(*tree_partitions(body))
    else:
        masks = [_names_to_mask(body, g, f"partition {i + 1}") for i, g in enumerate(p.partitions)]
        names = [f"partition {i + 1}" for i in range(len(masks))]
        overlap = np.sum(masks, axis=0)
        if np.any(overlap > 1):
            dup = [body.dof_names[i] for i in np.flatnonzero(overlap > 1)]
            raise ValueError(f"DOFs in more than one partition: {', '.join(dup)}")
        if np.any(overlap == 0):  # the rest forms a last partition
            masks.append(overlap == 0)
            names.append("rest")
    return [Partition(n, m, parts_of(body, m)) for n, m in zip(names, masks) if m.any()]


def transition_sigma(body: Body, params: FilterParams, fps: float) -> np.ndarray:
    """Per-DOF spread between frames: typical speed divided by the frame rate."""
    t = params.transition
    angular = np.where(body.dof_segment == 0, t.root_angular_speed, t.angular_speed)
    return np.where(body.dof_axis < 3, t.linear_speed, angular) / float(fps)


@dataclass
class FrameResult:
    """One tracked frame."""

    state: np.ndarray
    points: np.ndarray
    weight: float
    diagnostics: np.ndarray          # (L, 7), all partitions' layers in order
    partition_of_layer: np.ndarray   # (L,) partition index of each layer
    evaluations: int
    seconds: float
    recovered: int = 0                # limbs recovered by a wide search in this frame


class Tracker:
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
        self.params = params
        self.fps = float(fps)
        self.scorer = Scorer(body, voxel_size, params.weighting)
        self.partitions = resolve_partitions(body, params)
        self.root_dofs = body.dof_segment == 0
        self.sigma = transition_sigma(body, params, fps)
        self.rng = np.random.default_rng(params.annealing.seed)
        a = params.annealing
        trunk_layers = max(1, int(params.partitioning.trunk_factor * a.layers + 0.5))
        with_root = [k for k, p in enumerate(self.partitions) if p.dofs[self.root_dofs].any()]
        trunk = with_root[0] if len(self.partitions) > 1 and with_root else -1
        #: each partition's annealing: the trunk's (the first partition with root DOFs) may have more layers
        self._annealing = [replace(a, layers=trunk_layers) if k == trunk else a for k in range(len(self.partitions))]
        self._steps: dict[str, list[Partition]] = {}
        self._recoverable = [] if params.partitioning.recovery <= 0 else [
            p for p in self.partitions if p.parts is not None and not p.dofs[self.root_dofs].any()]
        #: each limb's share of explained points in the initial pose, and each step's of its chain
        #: (``"limb/step"``): recovery thresholds are fractions of them
        self.reference_shares: dict[str, float] = {}

    def seed_particles(self, centre: np.ndarray, active: np.ndarray, last: np.ndarray | None = None) -> np.ndarray:
        """``N`` particles around ``centre``; a share of them with the wider spread.

        ``last`` (the unpredicted last estimate, when a motion prior moved
        ``centre``) competes unchanged as the second particle.
        """
        a, t = self.params.annealing, self.params.transition
        N = a.particles
        sigma = np.where(active, self.sigma, 0.0)
        n_wide = int(round(t.wide_fraction * N))
        scale = np.ones((N, 1))
        scale[N - n_wide:] = t.wide_factor
        S = centre + self.rng.normal(size=(N, self.body.n_dofs)) * sigma * scale
        S[0] = centre  # the last estimate itself competes too
        if last is not None and N > 1:
            S[1] = np.where(active, last, centre)
        return respect_limits(S, self.body.lower, self.body.upper, self.body.circular)

    def predict(self, state: np.ndarray, before: np.ndarray | None) -> np.ndarray:
        """The motion prior: ``state`` moved on by ``velocity`` times its change since ``before``."""
        v = self.params.transition.velocity
        if v <= 0 or before is None:
            return state
        return self.body.clip(self.body.wrap(state + v * self.body.difference(state, before)))

    def track_frame(self, obs: Observation, previous: np.ndarray, before: np.ndarray | None = None) -> FrameResult:
        """Search one frame starting from the previous frame's estimate.

        ``before``: the estimate of the frame before that, for the motion prior
        (:attr:`TransitionParams.velocity`).
        """
        t0 = time.perf_counter()
        b = self.body
        last = b.clip(np.asarray(previous, dtype=float))
        estimate = self.predict(last, None if before is None else np.asarray(before, dtype=float))
        last = None if estimate is last else last
        evals0 = self.scorer.evaluations
        diags, owner = [], []
        recovered = 0
        for k, part in enumerate(self.partitions):
            S = self.seed_particles(estimate, part.dofs, last)
            result = anneal(lambda X, parts=part.parts: self.scorer.weigh(obs, X, parts), S, part.dofs,
                            b.lower, b.upper, b.circular, self.sigma, self._annealing[k], self.rng)
            estimate = np.where(part.dofs, result.estimate, estimate)
            diags.append(result.diagnostics)
            owner += [k] * len(result.diagnostics)
            if any(part is p for p in self._recoverable):
                estimate, did = self._recover(obs, estimate, part)
                recovered += did
        weight = float(self.scorer.weigh(obs, estimate[None])[0])
        _, P = forward_kinematics(b, estimate)
        return FrameResult(estimate, P, weight, np.concatenate(diags), np.array(owner),
                           self.scorer.evaluations - evals0, time.perf_counter() - t0, recovered)

    def part_score(self, obs: Observation, state: np.ndarray, parts: np.ndarray) -> float:
        """Share of the ``parts``' points that land on observed voxels (claimed first), for one state."""
        return self._shares(obs, state, [parts])[0]

    def recoverable(self) -> list[Partition]:
        """The partitions limb recovery watches: those without the root's DOFs (limbs and the head)."""
        return self._recoverable

    def set_reference(self, obs: Observation, state: np.ndarray) -> None:
        """Each recoverable limb's share of explained points in ``state`` (the initial pose), and that
        of every step of its chain (``"limb/step"``): the references recovery thresholds are fractions of."""
        state = self.body.clip(np.asarray(state, dtype=float))
        ref = {}
        for p in self.recoverable():
            steps = self.limb_steps(p)
            shares = self._shares(obs, state, [p.parts] + [q.parts for q in steps])
            ref[p.name] = shares[0]
            if len(steps) > 1:
                ref.update({f"{p.name}/{q.name}": sh for q, sh in zip(steps, shares[1:])})
        self.reference_shares = ref

    def _shares(self, obs: Observation, state: np.ndarray, masks) -> list[float]:
        """:meth:`part_score` of one state for several part masks, from one weighting."""
        c = self.scorer.state_counts(obs, state[None])
        out = []
        for m in masks:
            n = c.n_points[m].sum()
            out.append(float(c.hits_first[0, m].sum() / n) if n else 1.0)
        return out

    def collapsed(self, obs: Observation, state: np.ndarray, part: Partition) -> int | None:
        """Where limb ``part`` has collapsed: ``0`` when the limb as a whole explains less than
        ``recovery`` times its reference share, else the index of the first step of its chain
        (:meth:`limb_steps`) that does (a forearm turned away inside an arm that still fits);
        ``None`` when nothing has."""
        r = self.params.partitioning.recovery
        steps = self.limb_steps(part)
        shares = self._shares(obs, state, [part.parts] + [q.parts for q in steps])
        if shares[0] < r * self.reference_shares.get(part.name, 1.0):
            return 0
        for i, (q, sh) in enumerate(zip(steps, shares[1:])):
            ref = self.reference_shares.get(f"{part.name}/{q.name}")
            if ref is not None and sh < r * ref:
                return i
        return None

    def limb_steps(self, part: Partition) -> list[Partition]:
        """The steps of a limb's wide search, down its chain: the DOFs of one segment each,
        weighed on that segment (and the DOF-less ones hanging from it).

        A segment with fewer than half the points of its only child that has
        DOFs (a clavicle before its upper arm) is searched together with it,
        and so is the last segment of a chain with fewer than half the points
        of its parent (a hand with its forearm, a foot with its shank): too
        small to be searched, or judged, on its own.
        """
        cached = self._steps.get(part.name)
        if cached is not None:
            return cached
        b = self.body
        n_points = np.diff(self.scorer.offsets)
        segs = [s for s in range(b.n_segments) if (part.dofs & (b.dof_segment == s)).any()]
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
            dofs = part.dofs & np.isin(b.dof_segment, group)
            steps.append(Partition("+".join(b.segment_names[g] for g in group), dofs, parts_of(b, dofs)))
        self._steps[part.name] = steps
        return steps

    def _recover(self, obs: Observation, estimate: np.ndarray, part: Partition):
        """Search a limb again over its whole joint range where its own term has collapsed.

        From the first collapsed step of the limb's chain (:meth:`collapsed`;
        the whole chain when the limb as a whole has) down to its end, each
        step's DOFs are drawn from their whole range (the current values
        compete too) and annealed on that step's segments alone, the steps
        above it holding; then the whole limb is annealed from what was found,
        on the limb's parts. The candidate replaces the estimate only if the
        whole body weighs more with it, so a limb cannot win by taking voxels
        another part explains.
        """
        first = self.collapsed(obs, estimate, part)
        if first is None:
            return estimate, 0
        b, a = self.body, self.params.annealing
        wide_sigma = self.sigma * self.params.transition.wide_factor
        candidate = estimate.copy()
        for step in self.limb_steps(part)[first:]:
            S = np.repeat(candidate[None], a.particles, axis=0)
            S[1:, step.dofs] = b.random_states(self.rng, a.particles - 1)[:, step.dofs]
            alt = anneal(lambda X, parts=step.parts: self.scorer.weigh(obs, X, parts), S, step.dofs,
                         b.lower, b.upper, b.circular, wide_sigma, a, self.rng)
            candidate = np.where(step.dofs, alt.estimate, candidate)
        S = self.seed_particles(candidate, part.dofs)
        alt = anneal(lambda X: self.scorer.weigh(obs, X, part.parts), S, part.dofs, b.lower, b.upper, b.circular,
                     self.sigma, a, self.rng)
        candidate = np.where(part.dofs, alt.estimate, candidate)
        w = self.scorer.weigh(obs, np.stack([estimate, candidate]))
        return (candidate, 1) if w[1] > w[0] else (estimate, 0)

    def run(self, frames, initial_state, indices: Sequence[int] | None = None,
            on_frame: Callable[[int, FrameResult], None] | None = None,
            should_stop: Callable[[], bool] | None = None, before=None) -> list[FrameResult]:
        """Track ``frames`` (anything with ``frame(k) -> VoxelGrid`` and ``len``) from ``initial_state``.

        ``on_frame(k, result)`` is called after each frame (for progress and
        saving); ``should_stop()`` is polled between frames (cancel).
        ``before``: the state of the frame before ``initial_state`` (motion
        prior; none at the first frame of a run).
        """
        idx = list(range(len(frames))) if indices is None else list(indices)
        state = np.asarray(initial_state, dtype=float)
        out = []
        margin = self.params.weighting.roi_margin
        for k in idx:
            if should_stop is not None and should_stop():
                break
            obs = Observation.from_grid(frames.frame(k), margin)
            if self.params.partitioning.recovery > 0 and not self.reference_shares:
                self.set_reference(obs, state)
            r = self.track_frame(obs, state, before)
            before, state = state, r.state
            out.append(r)
            if on_frame is not None:
                on_frame(k, r)
        return out


__all__ = ["DIAGNOSTICS", "FrameResult", "Partition", "Tracker", "parts_of", "resolve_partitions",
           "transition_sigma"]
