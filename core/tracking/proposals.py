"""Limb poses proposed where observed voxels are left unexplained: seeds for a lost limb's search.

A limb thrown off by a fast strike leaves its voxels behind: occupied, and
explained by no other part of the posed model. :class:`LimbProposer` finds
them and reads a pose from their shape, the way a person would: from the
limb's first joint (a shoulder, a hip), which the trunk holds, the unexplained
voxels within the limb's reach are split into connected pieces; in each of
the largest, the middle joint (elbow, knee) is where the piece crosses the
sphere of the upper segment's length around the first joint, and the end
joint (wrist, ankle) where it crosses the sphere of the lower segment's length
around the middle one, farther out. Inverse kinematics of the limb's DOFs
alone (:func:`core.model.ik.solve_ik`, warm from the current estimate) turns
the two points into a state. The limb recovery anneals the limb from each
proposal and keeps whichever candidate the whole body weighs most with.
"""

from __future__ import annotations

import numpy as np

from core.model.body import Body
from core.model.kinematics import forward_kinematics

#: pieces of unexplained voxels smaller than this are noise, not a limb (voxels)
MIN_PIECE_VOXELS = 12
#: the most proposals made for one limb in one frame
MAX_PROPOSALS = 2


class LimbProposer:
    """Proposes states for a limb from the observed voxels the rest of the posed body leaves unexplained.

    Parameters
    ----------
    body : Body
    raster_segment : (P,) int array
        The segment of each of the scorer's model points (:attr:`core.measure.weight.Scorer.raster`).
    """

    def __init__(self, body: Body, raster_points: np.ndarray, raster_segment: np.ndarray):
        self.body = body
        self.points = np.asarray(raster_points, float)
        self.segment = np.asarray(raster_segment, np.int64)

    def chain(self, parts: np.ndarray) -> list[int] | None:
        """The limb's evaluation points from its first joint down (shoulder, elbow, wrist), or ``None``
        for a limb with fewer than three (the head: nothing to read from a blob)."""
        b = self.body
        segs = set(np.flatnonzero(parts).tolist())
        pts = [j for j in range(b.n_points) if int(b.point_segment[j]) in segs]
        depth = {j: _depth(b, int(b.point_segment[j])) for j in pts}
        pts.sort(key=lambda j: (depth[j], j))
        return pts[:3] if len(pts) >= 3 else None

    def unexplained(self, obs, T: np.ndarray, parts: np.ndarray) -> np.ndarray:
        """:func:`unexplained_voxels` of the body posed by ``T``, the parts in ``parts`` left out."""
        return unexplained_voxels(obs, self.points, self.segment, T, parts)

    def propose(self, obs, state: np.ndarray, parts: np.ndarray, dofs: np.ndarray) -> list[np.ndarray]:
        """Up to :data:`MAX_PROPOSALS` states that move only ``dofs`` (the limb's) so that its middle and end
        joints lie in the largest pieces of unexplained voxels within its reach; ``[]`` when there are none."""
        from scipy import ndimage

        from core.model.ik import solve_ik

        chain = self.chain(parts)
        if chain is None:
            return []
        T, P = forward_kinematics(self.body, state)
        a, m, e = (P[j] for j in chain)
        l1, l2 = float(np.linalg.norm(m - a)), float(np.linalg.norm(e - m))
        if l1 < 1e-3 or l2 < 1e-3:
            return []
        free = self.unexplained(obs, T, parts)
        v = obs.voxel_size
        ijk = np.argwhere(free)
        if len(ijk) < MIN_PIECE_VOXELS:
            return []
        centres = obs.origin + v * ijk
        near = np.linalg.norm(centres - a, axis=1) <= l1 + l2 + 2 * v
        if near.sum() < MIN_PIECE_VOXELS:
            return []
        mask = np.zeros_like(free)
        mask[tuple(ijk[near].T)] = True
        labels, n = ndimage.label(mask, ndimage.generate_binary_structure(3, 3))
        sizes = np.bincount(labels[mask], minlength=n + 1)
        sizes[0] = 0
        out = []
        for lab in np.argsort(sizes)[::-1][:MAX_PROPOSALS]:
            if sizes[lab] < MIN_PIECE_VOXELS:
                break
            X = obs.origin + v * np.argwhere(labels == lab)
            target = _joints_in_piece(X, a, l1, l2, v)
            if target is None:
                continue
            goal = P.copy()
            goal[chain[1]], goal[chain[2]] = target
            w = np.zeros(self.body.n_points)
            w[chain] = 1.0
            fit = solve_ik(self.body, goal, weights=w, x0=state, active=dofs, restarts=0)
            out.append(fit.state)
        return out


def unexplained_voxels(obs, points: np.ndarray, segment: np.ndarray, T: np.ndarray, skip=None) -> np.ndarray:
    """``(X, Y, Z)`` bool in ``obs`` 's box: the occupied voxels that no model point lands on or next to
    (six neighbours), for the model ``points (P, 3)`` of segments ``segment (P,)`` posed by ``T (S, 4, 4)``;
    the points of the segments in ``skip (S,) bool`` left out."""
    from scipy import ndimage

    keep = np.ones(len(segment), bool) if skip is None else ~np.asarray(skip, bool)[segment]
    Ts = T[segment[keep]]
    world = np.einsum("pij,pj->pi", Ts[:, :3, :3], points[keep]) + Ts[:, :3, 3]
    ijk = np.rint((world - obs.origin) / obs.voxel_size).astype(np.int64)
    shape = np.array(obs.occupancy.shape)
    ok = np.all((ijk >= 0) & (ijk < shape), axis=1)
    visited = np.zeros(obs.occupancy.shape, bool)
    visited[tuple(ijk[ok].T)] = True
    visited = ndimage.binary_dilation(visited, ndimage.generate_binary_structure(3, 1))
    return (obs.occupancy != 0) & ~visited


def _depth(body: Body, s: int) -> int:
    d = 0
    while body.parents[s] >= 0:
        s = int(body.parents[s])
        d += 1
    return d


def _joints_in_piece(X: np.ndarray, a: np.ndarray, l1: float, l2: float, v: float):
    """The middle and end joints read from a piece's voxel centres ``X (K, 3)`` hanging from joint ``a``:
    the middle one where the piece crosses the sphere of radius ``l1`` about ``a`` (or its voxel nearest
    to that sphere), the end one where it crosses the sphere of radius ``l2`` about the middle one, away
    from ``a`` (or its voxel farthest out within ``l2``); ``None`` when the piece gives no middle joint."""
    da = np.linalg.norm(X - a, axis=1)
    shell = np.abs(da - l1) <= 1.5 * v
    if shell.any():
        mid = X[shell].mean(axis=0)
    else:
        k = int(np.argmin(np.abs(da - l1)))
        if abs(da[k] - l1) > 0.5 * l1:
            return None
        mid = X[k]
    dm = np.linalg.norm(X - mid, axis=1)
    beyond = da > np.linalg.norm(mid - a) * 0.6
    shell = (np.abs(dm - l2) <= 1.5 * v) & beyond
    if shell.any():
        end = X[shell].mean(axis=0)
    else:
        reach = beyond & (dm <= l2 + 1.5 * v)
        if not reach.any():
            return None
        end = X[reach][int(np.argmax(dm[reach]))]
    return mid, end


__all__ = ["LimbProposer", "MAX_PROPOSALS", "MIN_PIECE_VOXELS", "unexplained_voxels"]
