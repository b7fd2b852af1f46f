"""Rasterisation of shapes into voxel-centre points (thesis 4.3.2).

Each shape is sampled once per voxel size on a lattice of spacing ``v`` in its
own frame; the points that fall inside become the shape's voxels. The lattice
is centred on the shape and, for curved shapes, shifted by half a voxel along
those axes where that brings the count of points closer to the analytic
volume (the choice is deterministic), a shift that leaves no point inside being
taken only when every shift does. Boxes and the height of a cylinder use
``round(extent / v)`` points. The points are then moved into the segment frame
by the shape's placement. A pose moves them further with the segment's world
transform (see :mod:`core.measure`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from core.errors import ModelError
from core.model.body import Body, Shape


def _axis_positions(lo: float, hi: float, v: float, phase: float) -> np.ndarray:
    """Lattice positions of spacing v covering [lo, hi], centred, shifted by ``phase`` voxels."""
    c = 0.5 * (lo + hi)
    n = int(np.ceil((hi - lo) / (2 * v))) + 1
    return c + (np.arange(-n, n + 1) + phase) * v


def _count_positions(lo: float, hi: float, v: float) -> np.ndarray:
    """``round(extent / v)`` positions of spacing v, centred on [lo, hi] (at least one)."""
    n = max(1, int(round((hi - lo) / v)))
    return 0.5 * (lo + hi) + (np.arange(n) - (n - 1) / 2.0) * v


#: the axes of each shape kind whose lattice may be shifted by half a voxel: those its surface curves
#: along; along the others (a box's three, a cylinder's height) it has ``round(extent / v)`` points
CURVED_AXES: dict[str, tuple[int, ...]] = {
    "elliptic_cylinder": (0, 1),
    "ellipsoid": (0, 1, 2),
    "box": (),
    "sphere": (0, 1, 2),
}


def rasterise_shape_local(shape: Shape, voxel_size: float) -> np.ndarray:
    """Voxel-centre points ``(K, 3)`` of ``shape`` in the shape's own frame."""
    v = float(voxel_size)
    if not np.isfinite(v) or v <= 0:
        raise ModelError(f"voxel size must be a positive length in metres, got {voxel_size!r}")
    lo, hi = shape.bounds()
    curved = CURVED_AXES[shape.kind]
    best = None
    for phases in itertools.product((0.0, 0.5), repeat=len(curved)):
        axes = [
            _axis_positions(lo[k], hi[k], v, phases[curved.index(k)])
            if k in curved
            else _count_positions(lo[k], hi[k], v)
            for k in range(3)
        ]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        pts = pts[shape.contains(pts)]  # (the count positions are all inside: the centre, or v/4 in)
        # an empty point set is never preferred to a non-empty one: a shape thinner than a voxel
        # (a 3 mm disc at 1 cm) would otherwise vanish because "no points" is nearer its volume
        err = (len(pts) == 0, abs(len(pts) * v**3 - shape.volume))
        if best is None or err < best[0]:
            best = (err, pts)
    return best[1]


def rasterise_shape(shape: Shape, voxel_size: float) -> np.ndarray:
    """Voxel-centre points ``(K, 3)`` of ``shape`` in its segment's frame."""
    pts = rasterise_shape_local(shape, voxel_size)
    M = shape.placement.matrix()
    return pts @ M[:3, :3].T + M[:3, 3]


@dataclass(frozen=True)
class RasterisedBody:
    """All shapes of a body as points in their segments' frames, at one voxel size.

    Attributes
    ----------
    voxel_size : float
    points : (P, 3) ndarray
        Voxel centres, metres, each in its segment's frame; grouped by segment.
    segment : (P,) int ndarray
        The segment each point belongs to.
    offsets : (S + 1,) int ndarray
        Points of segment ``s`` are ``points[offsets[s]:offsets[s + 1]]``.
    """

    voxel_size: float
    points: np.ndarray
    segment: np.ndarray
    offsets: np.ndarray

    def counts(self) -> np.ndarray:
        return np.diff(self.offsets)

    def posed(self, T: np.ndarray) -> np.ndarray:
        """World positions ``(P, 3)`` of the points for segment transforms ``T (S, 4, 4)``."""
        Ts = T[self.segment]
        return np.einsum("pij,pj->pi", Ts[:, :3, :3], self.points) + Ts[:, :3, 3]


@lru_cache(maxsize=16)
def rasterise_body(body: Body, voxel_size: float) -> RasterisedBody:
    """Rasterise every shape of ``body`` (cached per body and voxel size)."""
    chunks, seg = [], []
    offsets = [0]
    for s, segment in enumerate(body.segments):
        n = 0
        for shape in segment.shapes:
            p = rasterise_shape(shape, voxel_size)
            chunks.append(p)
            n += len(p)
        seg.append(np.full(n, s, dtype=np.int64))
        offsets.append(offsets[-1] + n)
    points = np.concatenate(chunks) if chunks else np.zeros((0, 3))
    out = RasterisedBody(float(voxel_size), points, np.concatenate(seg), np.array(offsets, dtype=np.int64))
    for a in (out.points, out.segment, out.offsets):
        a.setflags(write=False)
    return out
