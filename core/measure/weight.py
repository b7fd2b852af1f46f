"""The weighting function (thesis 4.6): how well a posed model fills the observed voxels.

The body's shapes are rasterised once (:func:`core.model.shapes.rasterise_body`)
at the observation's voxel size; a pose moves each part's points with its
segment's world transform into the observed grid, and every point lands in
the voxel whose centre is nearest. Per particle and part the kernel counts:

``hits_first``  observed voxels the part claims first (parts in segment order,
                so the trunk claims before the limbs: *overlap detection*,
                thesis 5.1.2 — an observed voxel counts once however many
                parts land on it);
``hits_any``    the part's points on observed voxels, claimed or not;
``model``       voxels the part visits first (the posed model's volume ``|M|``),
                plus its points outside the grid;
``overlap``     the part's points on voxels another part visited first
                (self-overlap, thesis 6.2).

Two forms combine them into a weight in [0, 1], 1 for a perfect match:

* ``"dice"`` (default): ``2 |M ∩ O| / (|M| + |O|)`` — symmetric: an observed
  voxel nobody explains costs as much as a model voxel in empty space.
* ``"thesis"``: the thesis implementation, ``Σ_s m_s · h_s / n_s``: each part's
  fraction of points on observed voxels (not yet claimed, with overlap
  detection) under a normalised per-part weight mask ``m`` (default: each
  part's share of the model's points). It does not see observed voxels the
  model leaves unexplained.

With overlap detection, ``|M|`` is the volume the parts cover together, so a
part hidden inside another (a hand inside the belly) costs nothing but the
voxels it leaves unexplained, and a thin part whose share of points on
observed voxels is below half the body's weight weighs better hidden; ``part_volumes`` counts each part's own
volume instead, so hiding costs the part's volume. An optional penalty
``λ · overlap / n`` subtracts the share of points on which parts overlap
each other. Without overlap detection the Dice form uses
``hits_any`` and the point count for ``|M|`` (and is clipped to 1).

The observed grid is cropped to the occupied voxels' bounding box plus a
margin (default 5 cm) before weighting; that keeps the scratch grids in
cache. Points outside the crop cannot land on observed voxels and count as
model voxels in empty space (each point one voxel: the only approximation,
and only for poses already far off).

Evaluating less: a partition's search moves only some parts, so
:meth:`Scorer.fixed` finds the other parts' cells once and walks only the
moving parts' points per particle, with the same counts (:class:`FixedParts`);
:meth:`Scorer.coarse` weighs the body rasterised at a multiple of the voxel
size against the observation on a grid as much coarser (:func:`coarsen`), for
the early layers of an annealing search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.measure import _kernels
from core.measure.weighting import FORMS, WeightParams  # noqa: F401  (re-exported)
from core.model.body import Body
from core.model.kinematics import forward_kinematics_batch
from core.model.shapes import RasterisedBody, rasterise_body


class Observation:
    """One observed frame, prepared for weighting: the occupied region of the grid.

    Parameters
    ----------
    occupancy : (X, Y, Z) array_like
        The observed grid (non-zero = occupied).
    origin : (3,) array_like
        World position of the centre of voxel (0, 0, 0), metres.
    voxel_size : float
        Metres.
    margin : float
        Metres of empty space kept around the occupied voxels.
    fill_holes : int
        Steps of a 3-D closing of the occupied voxels (:func:`close_voxels`), 0 = none.
    """

    def __init__(self, occupancy, origin, voxel_size: float, margin: float = 0.05, fill_holes: int = 0):
        occ = np.asarray(occupancy)
        if occ.ndim != 3:
            raise ValueError(f"occupancy must be (X, Y, Z), got shape {occ.shape}")
        if fill_holes:
            occ = close_voxels(occ, fill_holes)
        self.voxel_size = float(voxel_size)
        if not (np.isfinite(self.voxel_size) and self.voxel_size > 0):
            raise ValueError(f"voxel size must be positive, got {voxel_size!r}")
        origin = np.asarray(origin, dtype=np.float64)
        occupied = occ if occ.dtype == np.bool_ else occ != 0
        self.n_occupied = int(np.count_nonzero(occupied))
        m = int(np.ceil(margin / self.voxel_size))
        if self.n_occupied:
            columns = occupied.any(axis=2)  # two passes over the grid give the three axes' extents
            along = [columns.any(axis=1), columns.any(axis=0), occupied.any(axis=(0, 1))]
            lo = [int(np.flatnonzero(a)[0]) for a in along]
            hi = [int(np.flatnonzero(a)[-1]) for a in along]
            lo = [max(0, x - m) for x in lo]
            hi = [min(occ.shape[k] - 1, x + m) for k, x in enumerate(hi)]
        else:
            lo, hi = [0, 0, 0], [0, 0, 0]
        box = tuple(slice(a, b + 1) for a, b in zip(lo, hi))
        self.occupancy = np.ascontiguousarray(occupied[box], dtype=np.uint8)
        self.origin = origin + self.voxel_size * np.asarray(lo, dtype=np.float64)
        self.offset = np.asarray(lo)

    @classmethod
    def from_grid(cls, grid, margin: float = 0.05, fill_holes: int = 0) -> "Observation":
        """From a :class:`core.volume.grid.VoxelGrid`."""
        return cls(grid.occupancy, grid.origin, grid.voxel_size, margin, fill_holes)


def observe(grid, params: WeightParams) -> Observation:
    """A frame's voxel grid as the weighting sees it under ``params`` (its region, its holes filled)."""
    return Observation.from_grid(grid, params.roi_margin, params.fill_holes)


def close_voxels(occupancy, steps: int) -> np.ndarray:
    """``occupancy != 0`` closed by ``steps`` steps of the six-neighbour cross: dilated, then eroded.

    Computed on the occupied box padded by ``steps + 1`` voxels, so the grid's border erodes nothing
    that the dilation did not add. Returns a bool array of the grid's shape.
    """
    from scipy import ndimage

    occ = np.asarray(occupancy) != 0
    steps = int(steps)
    if steps <= 0 or not occ.any():
        return occ
    idx = np.nonzero(occ)
    lo = [int(i.min()) for i in idx]
    hi = [int(i.max()) + 1 for i in idx]
    pad = steps + 1
    box = np.pad(occ[tuple(slice(a, b) for a, b in zip(lo, hi))], pad)
    cross = ndimage.generate_binary_structure(3, 1)
    closed = ndimage.binary_erosion(ndimage.binary_dilation(box, cross, steps), cross, steps)[
        pad:-pad, pad:-pad, pad:-pad
    ]
    out = occ.copy()
    out[tuple(slice(a, b) for a, b in zip(lo, hi))] |= closed
    return out


@dataclass(frozen=True)
class PartCounts:
    """Per particle and part counts of one weighting call, all ``(N, S)`` int arrays,
    plus ``n_points (S,)`` and the frame's ``n_occupied``."""

    hits_first: np.ndarray
    hits_any: np.ndarray
    model: np.ndarray
    overlap: np.ndarray
    n_points: np.ndarray
    n_occupied: int

    def part_scores(self, overlap_detection: bool = True) -> np.ndarray:
        """``(N, S)`` share of each part's points on observed voxels (NaN for parts without points)."""
        h = self.hits_first if overlap_detection else self.hits_any
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.n_points > 0, h / np.maximum(self.n_points, 1), np.nan)


def combine(counts: PartCounts, params: WeightParams, parts=None) -> np.ndarray:
    """Weights ``(N,)`` in [0, 1] from part counts; ``parts`` (S,) bool restricts to some parts.

    Restricted to parts (for partitioned search), the Dice form compares the
    parts' model volume with the observed voxels they claim plus those nobody
    claims, so a partition is still penalised for leaving voxels unexplained.
    """
    S = counts.n_points.shape[0]
    sel = np.ones(S, bool) if parts is None else np.asarray(parts, bool)
    plain_dice = params.form == "dice" and params.overlap_detection and not params.part_volumes
    if plain_dice and params.self_overlap_penalty == 0 and sel.shape == (S,):  # the tracker's case: a kernel
        out = np.empty(counts.hits_first.shape[0])
        _kernels.dice(counts.hits_first, counts.model, sel, parts is None, int(counts.n_occupied), out)
        return out
    n = counts.n_points[sel].sum()
    if params.overlap_detection:
        hits = counts.hits_first
        model = np.broadcast_to(counts.n_points, hits.shape) if params.part_volumes else counts.model
    else:
        hits = counts.hits_any
        model = np.broadcast_to(counts.n_points, counts.hits_any.shape)
    if params.form == "dice":
        h = hits[:, sel].sum(axis=1).astype(np.float64)
        if parts is None:
            denom = model.sum(axis=1) + counts.n_occupied
        else:  # observed voxels claimed by the other parts are not this subset's to explain
            claimed_elsewhere = hits[:, ~sel].sum(axis=1)
            denom = model[:, sel].sum(axis=1) + np.maximum(counts.n_occupied - claimed_elsewhere, 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.where(denom > 0, 2.0 * h / denom, 0.0)
    else:
        m = counts.n_points.astype(float) if params.part_weights is None else np.asarray(params.part_weights)
        if m.shape != (S,):
            raise ValueError(f"part weights give {m.shape[0]} values for {S} parts")
        m = np.where(sel, m, 0.0)
        m = m / m.sum() if m.sum() > 0 else m
        frac = hits / np.maximum(counts.n_points, 1)
        w = frac @ m
    if params.self_overlap_penalty > 0 and n > 0:
        w = w - params.self_overlap_penalty * counts.overlap[:, sel].sum(axis=1) / n
    return np.clip(w, 0.0, 1.0)


class Scorer:
    """Weighs poses of one body against observed frames (keeps its scratch grids).

    >>> scorer = Scorer(body, voxel_size=0.02)                      # doctest: +SKIP
    >>> w = scorer.weigh(Observation.from_grid(frame), states)      # doctest: +SKIP
    """

    def __init__(
        self, body: Body, voxel_size: float, params: WeightParams = WeightParams(), workers: int | None = None
    ):
        if body.n_segments > _kernels.MAX_PARTS:
            raise ValueError(f"the weighting kernel supports at most {_kernels.MAX_PARTS} segments")
        from numba import get_num_threads

        self.body = body
        self.params = params
        self.raster: RasterisedBody = rasterise_body(body, float(voxel_size))
        # float32 points halve the memory the kernel streams (the lattice points lose nothing)
        self.points = np.ascontiguousarray(self.raster.points, dtype=np.float32)
        self.offsets = np.ascontiguousarray(self.raster.offsets)
        self.workers = int(workers or get_num_threads())
        self._scratch_grid = np.zeros((self.workers, 0), np.uint16)
        self._marks = np.zeros(self.workers, np.int64)
        self._scratch_for = None  # the Observation the scratch grids hold
        self.evaluations = 0
        self._parent: Scorer | None = None  # the scorer that made this one (Scorer.coarse)
        self._coarse: dict[int, Scorer] = {}
        self._coarse_of = self._coarse_obs = None

    @property
    def voxel_size(self) -> float:
        return self.raster.voxel_size

    def _scratch(self, obs: Observation) -> None:
        """Point the workers' scratch grids at a new observation (loaded lazily by the kernel)."""
        if self._scratch_for is obs:
            return
        size = obs.occupancy.size
        if self._scratch_grid.shape[1] != size:
            self._scratch_grid = np.empty((self.workers, size), np.uint16)
        self._marks[:] = 0
        self._scratch_for = obs

    def counts(self, obs: Observation, T) -> PartCounts:
        """Part counts for segment transforms ``T (N, S, 4, 4)``."""
        T = np.ascontiguousarray(T, dtype=np.float64)
        if T.ndim != 4 or T.shape[1:] != (self.body.n_segments, 4, 4):
            raise ValueError(f"transforms must be (N, {self.body.n_segments}, 4, 4), got {T.shape}")
        if abs(obs.voxel_size - self.voxel_size) > 1e-12:
            raise ValueError(f"observation has {obs.voxel_size} m voxels, the scorer {self.voxel_size} m")
        N, S = T.shape[0], self.body.n_segments
        out = [np.empty((N, S), np.int32) for _ in range(4)]
        self._scratch(obs)
        _kernels.count_batch(
            T,
            self.points,
            self.offsets,
            obs.occupancy.reshape(-1),
            np.array(obs.occupancy.shape, np.int64),
            self._scratch_grid,
            self._marks,
            obs.origin,
            1.0 / self.voxel_size,
            *out,
        )
        self._counted(N)
        return PartCounts(*out, n_points=np.diff(self.offsets), n_occupied=obs.n_occupied)

    def state_counts(self, obs: Observation, states) -> PartCounts:
        """Part counts for states ``(N, D)``."""
        T, _ = forward_kinematics_batch(self.body, states)
        return self.counts(obs, T)

    def weigh(self, obs: Observation, states, parts=None) -> np.ndarray:
        """Weights ``(N,)`` of states ``(N, D)`` (see :func:`combine`)."""
        return combine(self.state_counts(obs, states), self.params, parts)

    def fixed(self, obs: Observation, base_state, dofs) -> "FixedParts":
        """Prepared for a search that moves only ``dofs (D,) bool`` away from ``base_state (D,)``
        (:class:`FixedParts`: the same counts and weights, walking only the moving parts' points)."""
        return FixedParts(self, obs, base_state, dofs)

    def weighing(self, obs: Observation, parts, dofs, base_state, moving_only: bool = True, coarse=None):
        """The weighings of one search that moves ``dofs (D,) bool`` away from ``base_state``, on ``parts``:
        ``(weigh, coarse)``, each ``states (N, D) -> (N,)``.

        ``weigh`` is :meth:`weigh` (by :meth:`fixed` when ``moving_only``: the same weights); ``coarse``
        the same at ``coarse`` times the voxel size (:meth:`coarse`, :meth:`coarse_observation`), or
        ``None`` when ``coarse`` is ``None``.
        """

        def one(scorer: Scorer, o: Observation):
            if moving_only:
                fixed = scorer.fixed(o, base_state, dofs)
                return lambda X: fixed.weigh(X, parts)
            return lambda X: scorer.weigh(o, X, parts)

        if coarse is None:
            return one(self, obs), None
        small = self.coarse(coarse)
        return one(self, obs), one(small, small.coarse_observation(obs))

    def coarse(self, factor: int) -> "Scorer":
        """This body rasterised at ``factor`` times the voxel size (built once per factor), with the same
        parameters; what it weighs is counted in this scorer's :attr:`evaluations` too. It weighs the
        observations :meth:`coarse_observation` makes."""
        factor = _check_factor(factor)
        child = self._coarse.get(factor)
        if child is None:
            child = Scorer(self.body, factor * self.voxel_size, self.params, self.workers)
            child._parent = self
            self._coarse[factor] = child
        return child

    def coarse_observation(self, obs: Observation) -> Observation:
        """``obs`` at this scorer's voxel size (:func:`coarsen`; the last one is kept), for a scorer that
        :meth:`coarse` made."""
        if self._parent is None:
            raise ValueError("coarse_observation is for a scorer made by Scorer.coarse")
        if self._coarse_of is not obs:
            factor = int(round(self.voxel_size / obs.voxel_size))
            self._coarse_obs = coarsen(obs, factor, self.params.roi_margin)
            self._coarse_of = obs
        return self._coarse_obs

    def _counted(self, n: int) -> None:
        self.evaluations += n
        if self._parent is not None:
            self._parent._counted(n)


#: the coarse voxel sizes :meth:`Scorer.coarse` makes, as multiples of the observation's
COARSE_FACTORS = (2, 3, 4)


def _check_factor(factor) -> int:
    whole = isinstance(factor, (int, np.integer)) and not isinstance(factor, (bool, np.bool_))
    if not whole or factor not in COARSE_FACTORS:
        raise ValueError(f"coarse factor must be one of {', '.join(map(str, COARSE_FACTORS))}, got {factor!r}")
    return int(factor)


def coarsen(obs: Observation, factor: int, margin: float = 0.05) -> Observation:
    """``obs`` on a grid ``factor`` times coarser: a block of ``factor³`` voxels is occupied when at least
    half of its voxels are.

    Half, not any: the coarse model (its shapes rasterised at the coarse voxel size, one point per coarse
    voxel whose centre is inside) has about the body's volume, and so has a block grid by majority, so
    the Dice form compares like with like; "any" would fatten the observed hull by up to a coarse voxel
    all round, and thin limbs with it. The grid is padded with empty voxels to whole blocks; a block's
    centre is the centre of its voxels.
    """
    factor = _check_factor(factor)
    occ = obs.occupancy
    pad = [(0, -n % factor) for n in occ.shape]
    occ = np.pad(occ, pad)
    X, Y, Z = (n // factor for n in occ.shape)
    blocks = occ.reshape(X, factor, Y, factor, Z, factor).sum(axis=(1, 3, 5), dtype=np.int64)
    origin = obs.origin + 0.5 * (factor - 1) * obs.voxel_size
    return Observation(2 * blocks >= factor**3, origin, factor * obs.voxel_size, margin)


def moved_parts(body: Body, dofs) -> np.ndarray:
    """``(S,) bool``: the segments whose pose changes with ``dofs (D,) bool``: those carrying one of them and
    every segment below those."""
    dofs = np.asarray(dofs, bool)
    if dofs.shape != (body.n_dofs,):
        raise ValueError(f"DOF mask must be ({body.n_dofs},) for body {body.name!r}, got shape {dofs.shape}")
    moving = np.zeros(body.n_segments, bool)
    for s in np.unique(body.dof_segment[dofs]):
        moving[body.subtree(int(s))] = True
    return moving


class FixedParts:
    """Weighs states that differ from a base state only in some DOFs, walking only the parts they move.

    Made by :meth:`Scorer.fixed` for one search of a partition: the parts its DOFs do not move
    (:func:`moved_parts`) land on the same cells for every particle, so their cells and counts among
    themselves are found once, here, and each particle walks only the moving parts' points
    (:func:`core.measure._kernels.count_moving`). Overlap detection stays exact: where a moving part
    and a fixed one land on the same voxel, the one first in segment order claims it, and the other's
    counts (claimed voxels, model volume, overlap) change as :meth:`Scorer.counts` would change them.
    The counts are those of :meth:`Scorer.counts`, integer for integer, and so are the weights of
    :meth:`weigh`. When every state of a call holds other values, they become the base; a state whose
    held DOFs are not exactly the base's among others that are is counted the full way.

    Parameters
    ----------
    scorer : Scorer
    obs : Observation
    base_state : (D,) array_like
        The values of the DOFs that hold.
    dofs : (D,) bool array_like
        The DOFs that may differ from ``base_state``.
    """

    def __init__(self, scorer: Scorer, obs: Observation, base_state, dofs):
        body = scorer.body
        base = np.asarray(base_state, dtype=np.float64)
        if base.shape != (body.n_dofs,):
            raise ValueError(f"base state must be ({body.n_dofs},) for body {body.name!r}, got shape {base.shape}")
        if abs(obs.voxel_size - scorer.voxel_size) > 1e-12:
            raise ValueError(f"observation has {obs.voxel_size} m voxels, the scorer {scorer.voxel_size} m")
        self.scorer, self.obs = scorer, obs
        #: (S,) bool: the parts whose cells are found per particle
        self.moving = moved_parts(body, dofs)
        self._held = ~self.moving[body.dof_segment]
        self._segments = np.flatnonzero(self.moving).astype(np.int64)
        self._base = [np.zeros(body.n_segments, np.int32) for _ in range(4)]
        self._owner = np.empty(obs.occupancy.size, np.int32)
        self._prepare(base)

    def _prepare(self, base: np.ndarray) -> None:
        """Find the fixed parts' cells and counts in ``base``."""
        scorer, obs = self.scorer, self.obs
        self.base = base.copy()
        if self.moving.all():
            return  # nothing holds: every particle is counted the full way
        self._owner.fill(-1)
        T0, _ = forward_kinematics_batch(scorer.body, base[None])
        _kernels.fixed_cells(
            T0[0],
            scorer.points,
            scorer.offsets,
            self.moving,
            obs.occupancy.reshape(-1),
            np.array(obs.occupancy.shape, np.int64),
            obs.origin,
            1.0 / scorer.voxel_size,
            self._owner,
            *self._base,
        )

    def counts(self, states) -> PartCounts:
        """Part counts for states ``(N, D)``, as :meth:`Scorer.state_counts` gives them."""
        scorer, obs = self.scorer, self.obs
        states = np.asarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != scorer.body.n_dofs:
            raise ValueError(f"states must be (N, {scorer.body.n_dofs}), got shape {states.shape}")
        if self.moving.all():
            return scorer.state_counts(obs, states)
        T, _ = forward_kinematics_batch(scorer.body, states)
        same = np.all(states[:, self._held] == self.base[self._held], axis=1)
        if not same.any() and (states[:, self._held] == states[0, self._held]).all():
            self._prepare(states[0])  # all hold other values (one rounding away, say): count from those
            same[:] = True
        N, S = T.shape[0], scorer.body.n_segments
        n_points = np.diff(scorer.offsets)
        if not same.any():
            return scorer.counts(obs, T)
        out = [np.empty((N, S), np.int32) for _ in range(4)]
        fast = out if same.all() else [np.empty((int(same.sum()), S), np.int32) for _ in range(4)]
        scorer._scratch(obs)
        _kernels.count_moving(
            np.ascontiguousarray(T if same.all() else T[same]),
            scorer.points,
            scorer.offsets,
            self._segments,
            obs.occupancy.reshape(-1),
            np.array(obs.occupancy.shape, np.int64),
            scorer._scratch_grid,
            scorer._marks,
            obs.origin,
            1.0 / scorer.voxel_size,
            self._owner,
            *self._base,
            *fast,
        )
        scorer._counted(int(same.sum()))
        if not same.all():
            full = scorer.counts(obs, T[~same])
            for a, f, name in zip(out, fast, ("hits_first", "hits_any", "model", "overlap")):
                a[same] = f
                a[~same] = getattr(full, name)
        return PartCounts(*out, n_points=n_points, n_occupied=obs.n_occupied)

    def weigh(self, states, parts=None) -> np.ndarray:
        """Weights ``(N,)`` of states ``(N, D)``, as :meth:`Scorer.weigh` gives them (see :func:`combine`)."""
        return combine(self.counts(states), self.scorer.params, parts)


def count_numpy(T, raster: RasterisedBody, obs: Observation) -> PartCounts:
    """Plain-numpy twin of the kernel behind :meth:`Scorer.counts`."""
    T = np.asarray(T, dtype=np.float64)
    N, S = T.shape[0], raster.offsets.shape[0] - 1
    shape = np.array(obs.occupancy.shape)
    res = [np.zeros((N, S), np.int64) for _ in range(4)]
    hits_first, hits_any, model, overlap = res
    seg = raster.segment
    points = raster.points.astype(np.float32).astype(np.float64)  # as the kernel sees them
    for n in range(N):
        Ts = T[n, seg]
        world = np.einsum("pij,pj->pi", Ts[:, :3, :3], points) + Ts[:, :3, 3]
        f = (world - obs.origin) / obs.voxel_size + 0.5
        inside = np.all(f >= 0, axis=1)
        idx = np.floor(np.where(inside[:, None], f, 0)).astype(np.int64)
        inside &= np.all(idx < shape, axis=1)
        np.add.at(model[n], seg[~inside], 1)
        pi = np.flatnonzero(inside)
        flat = np.ravel_multi_index(tuple(idx[pi].T), tuple(shape))
        o = obs.occupancy.reshape(-1)[flat].astype(np.int64)
        np.add.at(hits_any[n], seg[pi], o)
        _, first = np.unique(flat, return_index=True)  # first visit in point (segment) order
        is_first = np.zeros(len(pi), bool)
        is_first[first] = True
        np.add.at(model[n], seg[pi[is_first]], 1)
        np.add.at(hits_first[n], seg[pi[is_first]], o[is_first])
        first_owner = np.empty(len(pi), np.int64)
        order = np.argsort(flat, kind="stable")
        sorted_flat = flat[order]
        starts = np.r_[0, np.flatnonzero(np.diff(sorted_flat)) + 1]
        owner_of_group = seg[pi[order[starts]]]
        group = np.cumsum(np.r_[0, (np.diff(sorted_flat) != 0).astype(np.int64)])
        first_owner[order] = owner_of_group[group]
        rev = ~is_first & (first_owner != seg[pi])
        np.add.at(overlap[n], seg[pi[rev]], 1)
    return PartCounts(*res, n_points=np.diff(raster.offsets), n_occupied=obs.n_occupied)
