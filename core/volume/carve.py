"""Shape from silhouette (thesis 2.2.2): carve an occupancy grid from silhouettes.

A voxel is occupied when its centre projects inside the silhouette in at
least ``min_views`` of the ``C`` cameras (default: all of them). The result
is the visual hull, which is solid but for rare enclosed cavities (where no
camera sees a gap between limbs); those are filled (thesis 4.1 needs filled
volumes, not shells), within the occupied bounding box only, to stay fast. The kernel stops testing a
voxel as soon as too many cameras have rejected it, so empty space is cheap.

Lens distortion: a rig with distortion coefficients is carved by projecting each
voxel centre through OpenCV's lens model (:func:`core.volume.cameras.distort`,
the same polynomial in the kernel) into the silhouettes as recorded. This was
chosen over undistorting the silhouettes first: it tests the exact point of the
distorted image, with no resampling of a binary mask (which moves its edges by
up to half a pixel and fills or drops thin parts) and no loss of the image's
edges (undistorting crops, or leaves empty borders that would carve away what
only they see); it also costs no more than a dozen multiplications per voxel
and camera. The model is trusted only inside the box of normalised coordinates
the image's own border undistorts to (a little wider), beyond which its
polynomial may fold back into the image. Cameras of a rig may have different
image sizes; their silhouettes are then a list of ``(H_c, W_c)`` arrays.
"""

from __future__ import annotations

import numpy as np

from core.volume import _kernels
from core.volume.cameras import CameraRig, distort, tilt_matrix
from core.volume.grid import max_voxels, voxel_limit_message


def projection_matrices(rig: CameraRig) -> np.ndarray:
    """``P = K [R | t]`` per camera, ``(C, 3, 4)``."""
    Rt = np.concatenate([rig.R, rig.t[:, :, None]], axis=2)
    return np.einsum("cij,cjk->cik", rig.K, Rt)


#: How much wider than the image's undistorted border the lens model is trusted, as a fraction of its span.
LENS_MARGIN = 0.05


def _silhouette_stack(silhouettes, rig) -> np.ndarray:
    """Silhouettes as one uint8 array ``(C, H, W)``; of several sizes, padded to the largest."""
    sizes = rig.sizes
    if isinstance(silhouettes, np.ndarray) and silhouettes.ndim == 3:
        if not rig.one_size:
            raise ValueError("the rig's cameras have different image sizes: give the silhouettes as a list")
        sil = np.ascontiguousarray(silhouettes, dtype=np.uint8)
        if sil.shape != (rig.n_cameras, rig.height, rig.width):
            raise ValueError(
                f"silhouettes have shape {sil.shape}, expected "
                f"({rig.n_cameras}, {rig.height}, {rig.width}) for this rig"
            )
        return sil
    sils = [np.asarray(s) for s in silhouettes]
    if len(sils) != rig.n_cameras:
        raise ValueError(f"{len(sils)} silhouettes for a rig of {rig.n_cameras} cameras")
    for c, s in enumerate(sils):
        w, h = (int(v) for v in sizes[c])
        if s.shape != (h, w):
            raise ValueError(f"silhouette {c} ({rig.names[c]!r}) has shape {s.shape}, expected ({h}, {w})")
    if rig.one_size:
        return np.ascontiguousarray(np.stack(sils), dtype=np.uint8)
    out = np.zeros((rig.n_cameras, int(sizes[:, 1].max()), int(sizes[:, 0].max())), dtype=np.uint8)
    for c, s in enumerate(sils):
        out[c, : s.shape[0], : s.shape[1]] = s != 0
    return out


def _check(silhouettes, rig, spec, min_views):
    if not isinstance(rig, CameraRig):  # a CameraRig has validated every camera (K, R, t, size)
        raise TypeError(f"rig must be a CameraRig, got {type(rig).__name__}")
    problem = voxel_limit_message(spec.shape, max_voxels())
    if problem:
        raise ValueError(f"the grid has {problem}")
    sil = _silhouette_stack(silhouettes, rig)
    k = rig.n_cameras if min_views is None else int(min_views)
    if not 1 <= k <= rig.n_cameras:
        raise ValueError(f"min_views must be from 1 to {rig.n_cameras}, got {min_views}")
    return sil, k


def lens_limits(rig: CameraRig) -> np.ndarray:
    """Per camera the box ``x0 x1 y0 y1`` ``(C, 4)`` of normalised coordinates its lens model holds in.

    The image border undistorted (``cv2.undistortPoints``, iterated to convergence), widened by
    :data:`LENS_MARGIN` of its span; infinite for a camera without distortion.
    """
    import cv2

    out = np.tile(np.array([-np.inf, np.inf, -np.inf, np.inf]), (rig.n_cameras, 1))
    dist = rig.dist14()
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-12)
    for c in range(rig.n_cameras):
        if not np.any(dist[c]):
            continue
        w, h = (float(v) for v in rig.sizes[c])
        s = np.linspace(0.0, 1.0, 65)
        border = np.concatenate(
            [
                np.stack([s * (w - 1), np.zeros_like(s)], 1),
                np.stack([s * (w - 1), np.full_like(s, h - 1)], 1),
                np.stack([np.zeros_like(s), s * (h - 1)], 1),
                np.stack([np.full_like(s, w - 1), s * (h - 1)], 1),
            ]
        )
        xy = cv2.undistortPoints(border.reshape(-1, 1, 2), rig.K[c], dist[c], criteria=criteria).reshape(-1, 2)
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if not len(xy):
            raise ValueError(
                f"camera {c} ({rig.names[c]!r}): its lens distortion cannot be inverted at the image border"
            )
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        pad = LENS_MARGIN * (hi - lo)
        out[c] = (lo[0] - pad[0], hi[0] + pad[0], lo[1] - pad[1], hi[1] + pad[1])
    return out


def _lens_arrays(rig: CameraRig):
    """``D (C, 14)``, tilt matrices ``(C, 3, 3)``, sizes ``(C, 2)`` and :func:`lens_limits` for the kernel."""
    D = rig.dist14()
    T = np.array([tilt_matrix(d[12], d[13]) if d[12] or d[13] else np.eye(3) for d in D])
    return D, T, np.ascontiguousarray(rig.sizes, dtype=np.int64), lens_limits(rig)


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
    if rig.has_distortion or not rig.one_size:
        D, T, wh, lim = _lens_arrays(rig)
        _kernels.carve_lens(sil, rig.K, rig.R, rig.t, D, T, wh, lim, origin, float(spec.voxel_size), *shape, k, out)
    else:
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
    lens = rig.has_distortion or not rig.one_size
    if lens:
        lim = lens_limits(rig)
    for c in range(rig.n_cameras):
        W, H = (int(v) for v in rig.sizes[c])
        if lens:
            cam = pts @ rig.R[c].T + rig.t[c]
            w = cam[:, 2]
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                x, y = cam[:, 0] / w, cam[:, 1] / w
                inside = (x >= lim[c, 0]) & (x <= lim[c, 1]) & (y >= lim[c, 2]) & (y <= lim[c, 3])
                xd, yd = distort(np.where(inside, x, 0.0), np.where(inside, y, 0.0), rig.dist14()[c])
                uf = rig.K[c, 0, 0] * xd + rig.K[c, 0, 1] * yd + rig.K[c, 0, 2]
                vf = rig.K[c, 1, 1] * yd + rig.K[c, 1, 2]
            ok = (w > 0) & inside & (uf >= -0.5) & (uf < W - 0.5) & (vf >= -0.5) & (vf < H - 0.5)
            u = np.where(ok, np.floor(uf + 0.5), 0)
            v = np.where(ok, np.floor(vf + 0.5), 0)
            ok &= (u < W) & (v < H)
        else:
            x = pts @ P[c, :, :3].T + P[c, :, 3]
            w = x[:, 2]
            with np.errstate(divide="ignore", invalid="ignore"):
                u = np.floor(x[:, 0] / w + 0.5)
                v = np.floor(x[:, 1] / w + 0.5)
            ok = (w > 0) & (u >= 0) & (u < W) & (v >= 0) & (v < H)
        hit = np.zeros(len(pts), bool)
        hit[ok] = sil[c, v[ok].astype(int), u[ok].astype(int)] != 0
        votes += hit
    occ = (votes >= k).astype(np.uint8).reshape(shape)
    return fill_cavities(occ) if fill else occ
