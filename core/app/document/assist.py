"""Assisted annotation: poses the workbench proposes for a person to accept or correct.

Three helpers for making gold poses, headless (the Pose tab is a view over them):

* :func:`fit_to_volume` — a local annealing search (:func:`core.tracking.apf.anneal`) from a
  hand-set pose on one frame's voxels, over some DOFs (a joint's) or all of them, down the
  tree (the hierarchical scheme's partitions, trunk first). It never returns a pose weighing
  less than the one it started from.
* :class:`Propagation` — tracks on from a pose for some frames with the project's filter
  (:class:`core.tracking.tracker.Tracker`), in the calling thread (the workbench's worker),
  cancellable between frames; frames that hold a pose of the user's (a gold pose, a hand
  edit) are not tracked but carried over as they are.
* :func:`interpolate` / :func:`interpolate_gap` — poses between two gold poses, per DOF, angles
  that wrap the short way round (:meth:`core.tracking.search.SearchSpace.difference`);
  :class:`FitFrames` then fits each to its frame's voxels, as a job like a propagation.

The document (:class:`AssistMixin`) shows what they propose as *proposals*: unsaved edits of
their frames, which a proposal never puts over a gold pose or a hand edit.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from core.errors import WombatError

#: first-layer spread of :func:`fit_to_volume` around the hand-set pose: rotations, radians
FIT_SPREAD_ANGLE = math.radians(14.0)
#: ... and the root's translation, metres
FIT_SPREAD_POSITION = 0.05


@dataclass(frozen=True)
class FitOptions:
    """How :func:`fit_to_volume` searches (by default two passes down the tree, some 4700 poses weighed
    for the default 39-DOF model).

    Attributes
    ----------
    particles : int
        Particles per partition's search.
    layers : int
        Annealing layers per partition (the trunk's times ``trunk_factor``).
    spread_angle : float
        First layer's spread of rotations around the start pose, radians.
    spread_position : float
        First layer's spread of the root's translation, metres.
    trunk_factor : float
        Layers factor of the trunk's search when all DOFs are fitted.
    passes : int
        Searches down the tree (or of the chosen DOFs) one after another, each from the last one's pose.
    """

    particles: int = 60
    layers: int = 6
    spread_angle: float = FIT_SPREAD_ANGLE
    spread_position: float = FIT_SPREAD_POSITION
    trunk_factor: float = 1.5
    passes: int = 2

    def __post_init__(self):
        for name, lo in (("particles", 2), ("layers", 1), ("passes", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= 100_000:
                raise ValueError(f"fit.{name} must be a whole number from {lo} to 100000, got {v!r}")
        for name in ("spread_angle", "spread_position", "trunk_factor"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ValueError(f"fit.{name} must be a positive number, got {v!r}")


class Fit(NamedTuple):
    """What :func:`fit_to_volume` found: the pose and its weight, and the start pose's weight."""

    state: np.ndarray
    weight_before: float
    weight_after: float


def dof_mask(body, dofs) -> np.ndarray:
    """``(D,) bool`` of ``dofs``: ``None`` (all), a ``(D,)`` bool mask, DOF indices or DOF/joint names."""
    from core.tracking.schemes import names_to_mask

    D = body.n_dofs
    if dofs is None:
        return np.ones(D, bool)
    items = list(dofs) if not isinstance(dofs, str) else [dofs]
    if items and all(isinstance(d, str) for d in items):
        return names_to_mask(body, items, "fit DOFs")
    a = np.asarray(items)
    if a.dtype == bool:
        if a.shape != (D,):
            raise ValueError(f"fit DOFs: a mask must have the body's {D} DOFs, got {a.shape[0]}")
        return a.copy()
    if a.size and (not np.issubdtype(a.dtype, np.integer) or a.min() < 0 or a.max() >= D):
        raise ValueError(f"fit DOFs must be DOF indices from 0 to {D - 1}, got {items!r}")
    mask = np.zeros(D, bool)
    mask[a.astype(int)] = True
    return mask


def fit_to_volume(
    body,
    state,
    grid,
    params,
    dofs=None,
    seed: int = 0,
    options: FitOptions = FitOptions(),
    scorer=None,
    observation=None,
) -> Fit:
    """Fit ``state`` to ``grid``'s voxels by a local search around it; the weight never gets worse.

    Parameters
    ----------
    body : Body
    state : (D,) array_like
        The hand-set pose (clipped into the joint limits).
    grid : VoxelGrid
        The frame's voxels.
    params : FilterParams
        The project's parameters (their ``weighting`` weighs the poses; their annealing's
        resampling, diffusion and survival rate drive the search).
    dofs : optional
        The DOFs searched (see :func:`dof_mask`); ``None``: all, down the tree (the hierarchical
        scheme's partitions, trunk first, each weighed on its own parts).
    seed : int
        Seed of the search's random numbers (the same seed gives the same pose).
    options : FitOptions
    scorer, observation : optional
        A :class:`~core.measure.weight.Scorer` of ``body`` at the grid's voxel size and the frame's
        :class:`~core.measure.weight.Observation` to weigh with (default: made from ``params``).

    Returns
    -------
    Fit
        The pose found, else the start pose where nothing weighed more (``weight_after >=
        weight_before`` always, both the whole body's weight).
    """
    from core.measure.weight import Scorer, observe
    from core.tracking.apf import anneal
    from core.tracking.schemes import HierarchicalScheme, Partition
    from core.tracking.search import SearchSpace

    mask = dof_mask(body, dofs)
    if not mask.any():
        raise ValueError("fit DOFs: none chosen")
    q = body.clip(body.check_state(state))
    if scorer is None:
        scorer = Scorer(body, grid.voxel_size, params.weighting)
    obs = observe(grid, params.weighting) if observation is None else observation
    space = SearchSpace(body.lower, body.upper, body.circular)
    sigma = np.where(body.dof_axis < 3, options.spread_position, options.spread_angle)
    a = params.annealing
    annealing = replace(
        a, particles=options.particles, layers=options.layers, elites=min(a.elites, options.particles - 1)
    )
    rng = np.random.default_rng(int(seed))

    def whole(states) -> np.ndarray:
        return scorer.weigh(obs, np.atleast_2d(states))

    before = float(whole(q)[0])
    if dofs is None:
        partitions = HierarchicalScheme(trunk_factor=options.trunk_factor).partitions(body)
    else:
        partitions = [Partition("chosen", mask, None)]  # a joint's DOFs move what hangs from it: the whole body
    best, best_w = q, before
    for part in [p for _ in range(options.passes) for p in partitions]:
        n = annealing.particles
        S = best + rng.normal(size=(n, body.n_dofs)) * np.where(part.dofs, sigma, 0.0)
        S[0] = best
        S = space.limit(S)
        result = anneal(
            lambda X, parts=part.parts: scorer.weigh(obs, X, parts),
            S,
            space.only(part.dofs),
            sigma,
            part.annealing(annealing),
            rng,
        )
        candidates = np.stack([np.where(part.dofs, result.estimate, best), np.where(part.dofs, result.best, best)])
        w = whole(candidates)
        k = int(np.argmax(w))
        if w[k] > best_w:
            best, best_w = candidates[k], float(w[k])
    return Fit(np.array(best, dtype=float), before, best_w)


def interpolate(body, a, b, t: float) -> np.ndarray:
    """The pose ``t`` of the way from ``a`` to ``b`` (``0 <= t <= 1``), per DOF; circular DOFs the
    short way round (:meth:`~core.tracking.search.SearchSpace.difference`), within the joint limits."""
    from core.tracking.search import SearchSpace

    t = float(t)
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"interpolation: t must be from 0 to 1, got {t}")
    a, b = body.check_state(a), body.check_state(b)
    space = SearchSpace(body.lower, body.upper, body.circular)
    return body.clip(space.wrap(a + t * space.difference(b, a)))


def interpolate_gap(body, first: int, a, last: int, b) -> dict[int, np.ndarray]:
    """Poses of the frames strictly between ``first`` (pose ``a``) and ``last`` (pose ``b``), by
    :func:`interpolate` in proportion to the frame; empty when the frames are neighbours."""
    first, last = int(first), int(last)
    if last <= first:
        raise ValueError(f"interpolation: frame {last} does not come after frame {first}")
    return {k: interpolate(body, a, b, (k - first) / (last - first)) for k in range(first + 1, last)}


class PoseJob:
    """Poses computed frame by frame in the calling thread (a worker's), cancellable between frames.

    :meth:`execute` never raises: :attr:`status` becomes ``"finished"``, ``"cancelled"`` or ``"failed"``
    (with :attr:`error`). :meth:`snapshot` (from any thread) gives the poses made so far.

    Parameters
    ----------
    body : Body
    volumes : path
        The volume sequence (opened by the job itself, in its thread).
    params : FilterParams
    threads : int, optional
        Threads of the parallel kernels in the thread that calls :meth:`execute`.
    """

    kind = "poses"

    def __init__(self, body, volumes, params, threads: int | None = None):
        self.body, self.volumes, self.params = body, volumes, params
        self.threads = None if threads is None else max(1, int(threads))
        self.status = "ready"
        self.error: str | None = None
        self.seconds = 0.0
        self._cancel = threading.Event()
        self._lock = threading.Lock()
        self._states: dict[int, np.ndarray] = {}
        self._weights: dict[int, float] = {}

    @property
    def frames(self) -> list[int]:
        """The frames the job makes poses for, in order."""
        raise NotImplementedError

    @property
    def total(self) -> int:
        return len(self.frames)

    @property
    def done(self) -> int:
        with self._lock:
            return len(self._states)

    def cancel(self) -> None:
        """Ask the job to stop after the frame it is on (the poses made so far are kept)."""
        self._cancel.set()

    @property
    def cancel_requested(self) -> bool:
        return self._cancel.is_set()

    def snapshot(self) -> dict[int, np.ndarray]:
        """Frame -> pose made so far (copies)."""
        with self._lock:
            return {k: q.copy() for k, q in self._states.items()}

    def weights(self) -> dict[int, float]:
        """Frame -> weight of its pose."""
        with self._lock:
            return dict(self._weights)

    def _put(self, k: int, state, weight: float) -> None:
        with self._lock:
            self._states[int(k)] = np.array(state, dtype=float)
            self._weights[int(k)] = float(weight)

    def execute(self) -> dict[int, np.ndarray]:
        """Make the poses (blocks); returns :meth:`snapshot`."""
        from core.volume.scene import Frames

        self.status = "running"
        t0 = time.perf_counter()
        try:
            if self.threads is not None:
                import numba

                numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))  # this thread's
            with Frames(self.volumes) as frames:
                self._run(frames)
            self.status = "cancelled" if self._cancel.is_set() and self.done < self.total else "finished"
        except (WombatError, ValueError, OSError) as exc:
            self.status, self.error = "failed", str(exc)
        except Exception as exc:  # noqa: BLE001 - a worker must report, not die silently
            self.status, self.error = "failed", f"{exc.__class__.__name__}: {exc}"
        finally:
            self.seconds = time.perf_counter() - t0
        return self.snapshot()

    def _run(self, frames) -> None:
        raise NotImplementedError


class Propagation(PoseJob):
    """Tracks on from ``state`` at frame ``start`` through the next ``count`` frames (``direction`` -1:
    the previous ones) with the project's filter (:class:`core.tracking.tracker.Tracker`, ``params``).

    ``anchors`` (frame -> pose): frames whose pose is the user's (gold poses, hand edits); they are
    not tracked, get no proposal, and the tracking goes on from their pose.
    """

    kind = "propagation"

    def __init__(
        self, body, volumes, params, start: int, state, count: int, fps: float = 30.0, direction: int = 1,
        anchors: dict | None = None, n_frames: int | None = None, threads: int | None = None,
    ):  # fmt: skip
        super().__init__(body, volumes, params, threads)
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise ValueError(f"propagation: the number of frames must be a whole number from 1, got {count!r}")
        if direction not in (1, -1):
            raise ValueError(f"propagation: the direction must be 1 or -1, got {direction!r}")
        self.start, self.state = int(start), body.clip(body.check_state(state))
        self.fps, self.direction = float(fps), int(direction)
        self.anchors = {int(k): np.asarray(v, dtype=float) for k, v in (anchors or {}).items()}
        ks = [self.start + self.direction * (i + 1) for i in range(int(count))]
        self._frames = [k for k in ks if k >= 0 and (n_frames is None or k < int(n_frames))]
        if not self._frames:
            raise ValueError(f"propagation: no frames {'after' if direction > 0 else 'before'} frame {self.start}")

    @property
    def frames(self) -> list[int]:
        """The frames tracked (anchors included: they are passed through)."""
        return [k for k in self._frames if k not in self.anchors]

    @property
    def anchored(self) -> list[int]:
        """The frames on the way that hold the user's pose (passed through, no proposal)."""
        return [k for k in self._frames if k in self.anchors]

    def _run(self, frames) -> None:
        from core.tracking.tracker import Tracker

        todo = [k for k in self._frames if k < len(frames)]
        tracker = None
        state, before = self.state, None
        for k in todo:
            if self._cancel.is_set():
                break
            if k in self.anchors:
                before, state = state, self.body.clip(self.anchors[k])
                continue
            grid = frames.frame(k)
            if tracker is None:
                tracker = Tracker(self.body, grid.voxel_size, self.params, self.fps)
            obs = tracker.observe(grid)
            for step in tracker.refinements:
                step.prepare(tracker, obs, state)
            r = tracker.track_frame(obs, state, before)
            before, state = state, r.state
            self._put(k, r.state, r.weight)


class FitFrames(PoseJob):
    """:func:`fit_to_volume` of each pose of ``states`` (frame -> pose) on its frame's voxels, all DOFs."""

    kind = "fit"

    def __init__(self, body, volumes, params, states: dict, seed: int = 0, options=FitOptions(), threads=None):
        super().__init__(body, volumes, params, threads)
        self.states = {int(k): np.asarray(v, dtype=float) for k, v in sorted(states.items())}
        self.seed, self.options = int(seed), options
        self.before: dict[int, float] = {}

    @property
    def frames(self) -> list[int]:
        return list(self.states)

    def _run(self, frames) -> None:
        from core.measure.weight import Scorer

        scorer = None
        for k, q in self.states.items():
            if self._cancel.is_set():
                break
            grid = frames.frame(k)
            if scorer is None or abs(scorer.voxel_size - grid.voxel_size) > 1e-12:
                scorer = Scorer(self.body, grid.voxel_size, self.params.weighting)
            fit = fit_to_volume(
                self.body, q, grid, self.params, seed=self.seed + k, options=self.options, scorer=scorer
            )
            self.before[k] = fit.weight_before
            self._put(k, fit.state, fit.weight_after)


class AssistMixin:
    """The assisted annotation's part of :class:`~core.app.document.Document`: fitting the shown pose,
    and proposals — poses offered for frames (by a propagation, an interpolation) as unsaved edits.

    A proposal is an edit of its frame, shown with the source ``"proposed"`` while it is untouched; it
    is accepted (stored as the frame's gold pose), corrected (edited: then an ordinary hand edit) or
    discarded. A proposal never goes over a gold pose or a hand edit (:meth:`propose` keeps those).
    Events: the edits' (``edits_changed``) and the gold poses' (``gold_changed``).
    """

    # -- fitting --------------------------------------------------------------------
    def fit_pose(self, dofs=None, seed: int = 0, options: FitOptions = FitOptions()) -> Fit | None:
        """:func:`fit_to_volume` of the shown pose on the current frame's voxels (weighed as :attr:`weight`
        is); the pose is not changed (the caller shows ``fit.state``). ``None`` without a pose or voxels."""
        if self.body is None or self._state is None or self._grid is None:
            return None
        from core.measure.weight import Scorer, observe

        if self._scorer is None or abs(self._scorer.voxel_size - self._grid.voxel_size) > 1e-12:
            self._scorer = Scorer(self.body, self._grid.voxel_size, self.project.parameters.weighting)
        if getattr(self, "_obs", None) is None:
            self._obs = observe(self._grid, self.project.parameters.weighting)
        return fit_to_volume(
            self.body,
            self._state,
            self._grid,
            self.project.parameters,
            dofs=dofs,
            seed=seed,
            options=options,
            scorer=self._scorer,
            observation=self._obs,
        )

    # -- proposals ------------------------------------------------------------------
    def _proposal_table(self) -> dict[int, np.ndarray]:
        """Frame -> proposed pose, of the open project's copy in memory (as the edits' table)."""
        owner = None if self.project is None else self.project.gold
        if getattr(self, "_proposals_of", None) is not owner or not hasattr(self, "_proposals"):
            self._proposals, self._proposals_of = {}, owner
        return self._proposals

    def is_proposed(self, frame: int) -> bool:
        """Whether ``frame``'s edit is a proposal nobody has changed yet."""
        k = int(frame)
        q, edit = self._proposal_table().get(k), self._edit_table().get(k)
        return q is not None and edit is not None and np.array_equal(q, edit)

    @property
    def proposed_frames(self) -> list[int]:
        """The frames showing an untouched proposal, sorted."""
        return sorted(k for k in self._proposal_table() if self.is_proposed(k))

    def proposal(self, frame: int) -> np.ndarray | None:
        """The untouched proposal of ``frame`` (``None`` if it has none)."""
        return self._proposal_table()[int(frame)].copy() if self.is_proposed(frame) else None

    def user_pose_frames(self) -> dict[int, np.ndarray]:
        """Frame -> pose of the frames whose pose is the user's: gold poses, and hand edits that are not
        untouched proposals (the anchors of a :class:`Propagation`)."""
        out = {} if self.project is None else dict(self.project.gold_states())
        for k, q in self._edit_table().items():
            if not self.is_proposed(k):
                out[k] = q.copy()
        return out

    def propose(self, states: dict) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray], list[int]]:
        """Offer ``states`` (frame -> pose) as proposals.

        A frame with a gold pose or a hand edit keeps it (its proposal is dropped); an untouched
        proposal is replaced. Returns ``(applied, replaced, kept)``: the poses proposed, the
        proposals they replaced (frame -> pose) and the frames that kept the user's pose.
        """
        if self.body is None:
            raise WombatError("no project is open")
        edits, table = self._edit_table(), self._proposal_table()
        applied, replaced, kept = {}, {}, []
        for k, state in sorted((int(k), v) for k, v in states.items()):
            if not 0 <= k < self.n_frames:
                raise WombatError(f"cannot propose a pose for frame {k}: the sequence has {self.n_frames} frames")
            q = self.body.clip(self.body.check_state(state))
            if self.gold_state(k) is not None or (k in edits and not self.is_proposed(k)):
                kept.append(k)
                continue
            if self.is_proposed(k):
                replaced[k] = table[k].copy()
            edits[k], table[k] = q, q.copy()
            applied[k] = q.copy()
        if applied:
            self._set_dirty(True)
            if self._frame in applied:
                self._update_pose()
            self.edits_changed.emit()
        return applied, replaced, kept

    def withdraw(self, states: dict) -> list[int]:
        """Take back proposals (frame -> pose): a frame whose edit is still that pose loses it (a
        changed one is the user's now and stays). Returns the frames withdrawn."""
        edits, table = self._edit_table(), self._proposal_table()
        gone = []
        for k, state in states.items():
            k = int(k)
            if k in edits and np.array_equal(edits[k], np.asarray(state, dtype=float)):
                del edits[k]
                table.pop(k, None)
                gone.append(k)
        if gone:
            if self._frame in gone and self.body is not None:
                self._update_pose()
            self._edits_settled()
        return sorted(gone)

    def accept(self, frames=None) -> list[int]:
        """Store the untouched proposals of ``frames`` (default: all) as their gold poses; the frames
        stored (others, and a failed write, are left: ``error`` says why)."""
        frames = self.proposed_frames if frames is None else [int(k) for k in frames if self.is_proposed(k)]
        done = []
        for k in frames:
            q = self._proposal_table()[k].copy()
            if not self.save_gold(k, q):
                break
            self._proposal_table().pop(k, None)
            done.append(k)
        return done

    def unaccept(self, states: dict) -> list[int]:
        """Undo :meth:`accept`: a frame whose gold pose is still the accepted pose loses it, and the pose
        is proposed again. Returns the frames."""
        back = {}
        for k, q in states.items():
            gold = self.gold_state(int(k))
            if gold is not None and np.array_equal(gold, np.asarray(q, dtype=float)) and self.delete_gold(int(k)):
                back[int(k)] = q
        if back:
            self.propose(back)
        return sorted(back)

    def gold_gap(self, frame: int | None = None) -> tuple[int, int] | None:
        """The gold frames either side of ``frame`` (default: the current one; a gold frame itself opens
        the gap after it, or else before it), or ``None`` without gold poses both sides."""
        k = self._frame if frame is None else int(frame)
        gold = self.gold_frames
        before, after = [f for f in gold if f < k], [f for f in gold if f > k]
        if k in gold:
            if after:
                return k, after[0]
            return (before[-1], k) if before else None
        return (before[-1], after[0]) if before and after else None

    def interpolation(self, frame: int | None = None) -> dict[int, np.ndarray]:
        """:func:`interpolate_gap` between the gold poses either side of ``frame`` (:meth:`gold_gap`);
        empty without such a gap."""
        gap = self.gold_gap(frame)
        if gap is None or self.body is None:
            return {}
        a, b = gap
        return interpolate_gap(self.body, a, self.gold_state(a), b, self.gold_state(b))

    def propagation(self, count: int, direction: int = 1, threads: int | None = None) -> Propagation:
        """A :class:`Propagation` from the shown pose of the current frame through ``count`` frames, with
        the project's parameters; the user's poses on the way (:meth:`user_pose_frames`) are its anchors.
        The caller runs :meth:`Propagation.execute` (a worker thread) and :meth:`propose` s the poses."""
        if self.body is None or self._state is None:
            raise WombatError("no project is open")
        anchors = {k: q for k, q in self.user_pose_frames().items() if k != self._frame}
        return Propagation(
            self.body,
            self.project.resolve(self.project.volumes),
            self.project.parameters,
            self._frame,
            self._state,
            int(count),
            fps=self.fps,
            direction=direction,
            anchors=anchors,
            n_frames=self.n_frames,
            threads=threads,
        )

    def fit_frames(self, states: dict, seed: int = 0, threads: int | None = None) -> FitFrames:
        """A :class:`FitFrames` job of ``states`` (frame -> pose) with the project's parameters."""
        if self.body is None:
            raise WombatError("no project is open")
        return FitFrames(
            self.body, self.project.resolve(self.project.volumes), self.project.parameters, states, seed,
            threads=threads,
        )  # fmt: skip
