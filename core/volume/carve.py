"""Shape from silhouette (thesis 2.2.2): carve an occupancy grid from silhouettes.

A voxel is occupied when its centre projects inside the silhouette in at
least ``min_views`` of the ``C`` cameras (default: all of them). The result
is the visual hull, which is solid but for rare enclosed cavities (where no
camera sees a gap between limbs); those are filled (thesis 4.1 needs filled
volumes, not shells), within the occupied bounding box only, to stay fast. The kernel stops testing a
voxel as soon as too many cameras have rejected it, so empty space is cheap.
"""

from __future__ import annotations

import numpy as np

from core.volume import _kernels
from core.volume.cameras import CameraRig
from core.volume.grid import max_voxels, voxel_limit_message


def projection_matrices(rig: CameraRig) -> np.ndarray:
    """``P = K [R | t]`` per camera, ``(C, 3, 4)``."""
    Rt = np.concatenate([rig.R, rig.t[:, :, None]], axis=2)
    return np.einsum("cij,cjk->cik", rig.K, Rt)


def _check(silhouettes, rig, spec, min_views):
    if not isinstance(rig, CameraRig):  # a CameraRig has validated every camera (K, R, t, size)
        raise TypeError(f"rig must be a CameraRig, got {type(rig).__name__}")
    problem = voxel_limit_message(spec.shape, max_voxels())
    if problem:
        raise ValueError(f"the grid has {problem}")
    sil = np.ascontiguousarray(silhouettes, dtype=np.uint8)
    if sil.shape != (rig.n_cameras, rig.height, rig.width):
        raise ValueError(
            f"silhouettes have shape {sil.shape}, expected ({rig.n_cameras}, {rig.height}, {rig.width}) for this rig"
        )
    k = rig.n_cameras if min_views is None else int(min_views)
    if not 1 <= k <= rig.n_cameras:
        raise ValueError(f"min_views must be from 1 to {rig.n_cameras}, got {min_views}")
    return sil, k


def fill_cavities(occ: np.ndarray) -> np.ndarray:
    """Fill enclosed cavities of a uint8 grid in place (within its occupied bounding box)."""
    import scipy.ndimage as ndi

    nz = [np.flatnonzero(occ.any(axis=tuple(a for a in range(3) if a != k))) for k in range(3)]
    if any(len(n) == 0 for n in nz):
        return occ
    box = tuple(slice(n[0], n[-1] + 1) for n in nz)
    occ[box] = ndi.binary_fill_holes(occ[box])
    return occ


def carve(silhouettes, rig: CameraRig, spec, min_views: int | None = None, out=None, fill: bool = True) -> np.ndarray:
    """Carve silhouettes ``(C, H, W)`` into an occupancy grid ``spec.shape`` (uint8 0/1).

    ``spec`` has ``shape (X, Y, Z)``, ``origin`` (centre of voxel 0, metres) and
    ``voxel_size``. With ``fill``, enclosed cavities are filled (:func:`fill_cavities`).
    """
    sil, k = _check(silhouettes, rig, spec, min_views)
    shape = tuple(int(n) for n in spec.shape)
    if out is None:
        out = np.empty(shape, dtype=np.uint8)
    elif out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise ValueError(f"out must be a C-contiguous uint8 array of shape {shape}")
    origin = np.asarray(spec.origin, dtype=np.float64)
    _kernels.carve(sil, projection_matrices(rig), origin, float(spec.voxel_size), *shape, k, out)
    return fill_cavities(out) if fill else out


def carve_numpy(silhouettes, rig: CameraRig, spec, min_views: int | None = None, fill: bool = True) -> np.ndarray:
    """Plain-numpy twin of :func:`carve`."""
    sil, k = _check(silhouettes, rig, spec, min_views)
    shape = tuple(int(n) for n in spec.shape)
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in shape], indexing="ij"), axis=-1).reshape(-1, 3)
    pts = np.asarray(spec.origin, float) + float(spec.voxel_size) * idx
    votes = np.zeros(len(pts), dtype=np.int64)
    P = projection_matrices(rig)
    for c in range(rig.n_cameras):
        x = pts @ P[c, :, :3].T + P[c, :, 3]
        w = x[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.floor(x[:, 0] / w + 0.5)
            v = np.floor(x[:, 1] / w + 0.5)
        ok = (w > 0) & (u >= 0) & (u < rig.width) & (v >= 0) & (v < rig.height)
        hit = np.zeros(len(pts), bool)
        hit[ok] = sil[c, v[ok].astype(int), u[ok].astype(int)] != 0
        votes += hit
    occ = (votes >= k).astype(np.uint8).reshape(shape)
    return fill_cavities(occ) if fill else occ
