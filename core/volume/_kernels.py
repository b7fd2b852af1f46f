"""numba kernels of volume synthesis and carving. Arrays and scalars only;
called through :mod:`core.volume.render` and :mod:`core.volume.carve`, which
validate the inputs; their numpy twins live there too."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _ray_capsule(dx, dy, dz, ax, ay, az, ex, ey, ez):
    """Closest approach of the ray s·d (s >= 0, |d| = 1) to the segment a + w·e.

    Returns (squared distance, s).
    """
    B = dx * ex + dy * ey + dz * ez
    C = ex * ex + ey * ey + ez * ez
    Da = dx * ax + dy * ay + dz * az  # ray parameter closest to a
    Ea = ex * ax + ey * ay + ez * az
    if C < 1e-18:
        s = max(Da, 0.0)
        w = 0.0
    else:
        den = C - B * B
        s = (C * Da - B * Ea) / den if den > 1e-12 else 0.0
        if s < 0.0:
            s = 0.0
        w = (B * s - Ea) / C
        if w < 0.0:
            w = 0.0
            s = max(Da, 0.0)
        elif w > 1.0:
            w = 1.0
            s = max(Da + B, 0.0)
    qx = s * dx - ax - w * ex
    qy = s * dy - ay - w * ey
    qz = s * dz - az - w * ez
    return qx * qx + qy * qy + qz * qz, s


@njit(parallel=True, cache=True)
def render_capsules(K, R, t, width, height, A, Bp, radius, label, depth):
    """Ray-cast capsules (segments A->B with radius) into every camera.

    label (C, H, W) int16 receives the nearest capsule's index (-1: none),
    depth (C, H, W) float64 the ray parameter of the closest approach (inf: none).
    """
    Ccount = K.shape[0]
    M = A.shape[0]
    for c in prange(Ccount):
        fx = K[c, 0, 0]
        fy = K[c, 1, 1]
        cx = K[c, 0, 2]
        cy = K[c, 1, 2]
        for v in range(height):
            for u in range(width):
                label[c, v, u] = -1
                depth[c, v, u] = np.inf
        for m in range(M):
            a = np.empty(3)
            b = np.empty(3)
            for i in range(3):
                a[i] = R[c, i, 0] * A[m, 0] + R[c, i, 1] * A[m, 1] + R[c, i, 2] * A[m, 2] + t[c, i]
                b[i] = R[c, i, 0] * Bp[m, 0] + R[c, i, 1] * Bp[m, 1] + R[c, i, 2] * Bp[m, 2] + t[c, i]
            r = radius[m]
            zmin = min(a[2], b[2]) - r
            if zmin <= 1e-3:
                u0, u1, v0, v1 = 0, width - 1, 0, height - 1
            else:
                ua, va = fx * a[0] / a[2] + cx, fy * a[1] / a[2] + cy
                ub, vb = fx * b[0] / b[2] + cx, fy * b[1] / b[2] + cy
                pad = max(fx, fy) * r / zmin + 2.0
                u0 = max(int(np.floor(min(ua, ub) - pad)), 0)
                u1 = min(int(np.ceil(max(ua, ub) + pad)), width - 1)
                v0 = max(int(np.floor(min(va, vb) - pad)), 0)
                v1 = min(int(np.ceil(max(va, vb) + pad)), height - 1)
            ex, ey, ez = b[0] - a[0], b[1] - a[1], b[2] - a[2]
            r2 = r * r
            for v in range(v0, v1 + 1):
                for u in range(u0, u1 + 1):
                    dx = (u - cx) / fx
                    dy = (v - cy) / fy
                    n = np.sqrt(dx * dx + dy * dy + 1.0)
                    d2, s = _ray_capsule(dx / n, dy / n, 1.0 / n, a[0], a[1], a[2], ex, ey, ez)
                    if d2 <= r2 and s < depth[c, v, u]:
                        depth[c, v, u] = s
                        label[c, v, u] = m


@njit(parallel=True, cache=True)
def carve(sil, P, origin, voxel, nx, ny, nz, min_views, out):
    """Shape from silhouette: out[x, y, z] = 1 where >= min_views cameras see the voxel centre
    inside their silhouette. sil (C, H, W) uint8, P (C, 3, 4) projection matrices K[R|t]."""
    C = sil.shape[0]
    H = sil.shape[1]
    W = sil.shape[2]
    allowed_misses = C - min_views
    for ix in prange(nx):
        px = origin[0] + voxel * ix
        for iy in range(ny):
            py = origin[1] + voxel * iy
            for iz in range(nz):
                pz = origin[2] + voxel * iz
                votes = 0
                misses = 0
                for c in range(C):
                    w = P[c, 2, 0] * px + P[c, 2, 1] * py + P[c, 2, 2] * pz + P[c, 2, 3]
                    hit = False
                    if w > 0.0:
                        u = (P[c, 0, 0] * px + P[c, 0, 1] * py + P[c, 0, 2] * pz + P[c, 0, 3]) / w
                        v = (P[c, 1, 0] * px + P[c, 1, 1] * py + P[c, 1, 2] * pz + P[c, 1, 3]) / w
                        ui = int(np.floor(u + 0.5))
                        vi = int(np.floor(v + 0.5))
                        if 0 <= ui < W and 0 <= vi < H and sil[c, vi, ui] != 0:
                            hit = True
                    if hit:
                        votes += 1
                    else:
                        misses += 1
                        if misses > allowed_misses:
                            break
                out[ix, iy, iz] = 1 if votes >= min_views else 0


@njit(parallel=True, cache=True)
def carve_lens(sil, K, R, t, D, T, wh, lim, origin, voxel, nx, ny, nz, min_views, out):
    """Shape from silhouette through OpenCV's lens model, each camera its own image size.

    sil (C, Hmax, Wmax) uint8, camera c's image in sil[c, :h, :w] with (w, h) = wh[c];
    K, R (C, 3, 3), t (C, 3); D (C, 14) distortion coefficients k1 k2 p1 p2 k3 k4 k5 k6
    s1 s2 s3 s4 (the last two, the tilt, enter as T (C, 3, 3)); lim (C, 4) the box
    x0 x1 y0 y1 of normalised coordinates the model holds in (outside: not in the image).
    """
    C = sil.shape[0]
    allowed_misses = C - min_views
    rational = np.zeros(C, np.bool_)
    prism = np.zeros(C, np.bool_)
    tilted = np.zeros(C, np.bool_)
    umax = np.empty(C)
    vmax = np.empty(C)
    for c in range(C):
        umax[c] = wh[c, 0] - 0.5
        vmax[c] = wh[c, 1] - 0.5
        rational[c] = D[c, 5] != 0.0 or D[c, 6] != 0.0 or D[c, 7] != 0.0
        prism[c] = D[c, 8] != 0.0 or D[c, 9] != 0.0 or D[c, 10] != 0.0 or D[c, 11] != 0.0
        tilted[c] = T[c, 0, 1] != 0.0 or T[c, 1, 0] != 0.0 or T[c, 2, 0] != 0.0 or T[c, 2, 1] != 0.0
        tilted[c] = tilted[c] or T[c, 0, 0] != 1.0 or T[c, 1, 1] != 1.0 or T[c, 0, 2] != 0.0 or T[c, 1, 2] != 0.0
    for ix in prange(nx):
        px = origin[0] + voxel * ix
        for iy in range(ny):
            py = origin[1] + voxel * iy
            for iz in range(nz):
                pz = origin[2] + voxel * iz
                votes = 0
                misses = 0
                for c in range(C):
                    z = R[c, 2, 0] * px + R[c, 2, 1] * py + R[c, 2, 2] * pz + t[c, 2]
                    hit = False
                    if z > 0.0:
                        inv = 1.0 / z
                        x = (R[c, 0, 0] * px + R[c, 0, 1] * py + R[c, 0, 2] * pz + t[c, 0]) * inv
                        y = (R[c, 1, 0] * px + R[c, 1, 1] * py + R[c, 1, 2] * pz + t[c, 1]) * inv
                        if lim[c, 0] <= x and x <= lim[c, 1] and lim[c, 2] <= y and y <= lim[c, 3]:
                            r2 = x * x + y * y
                            radial = 1.0 + ((D[c, 4] * r2 + D[c, 1]) * r2 + D[c, 0]) * r2
                            if rational[c]:
                                radial /= 1.0 + ((D[c, 7] * r2 + D[c, 6]) * r2 + D[c, 5]) * r2
                            xy = x * y
                            xd = x * radial + 2.0 * D[c, 2] * xy + D[c, 3] * (r2 + 2.0 * x * x)
                            yd = y * radial + D[c, 2] * (r2 + 2.0 * y * y) + 2.0 * D[c, 3] * xy
                            if prism[c]:
                                xd += (D[c, 8] + D[c, 9] * r2) * r2
                                yd += (D[c, 10] + D[c, 11] * r2) * r2
                            if tilted[c]:
                                w = 1.0 / (T[c, 2, 0] * xd + T[c, 2, 1] * yd + T[c, 2, 2])
                                xt = (T[c, 0, 0] * xd + T[c, 0, 1] * yd + T[c, 0, 2]) * w
                                yd = (T[c, 1, 0] * xd + T[c, 1, 1] * yd + T[c, 1, 2]) * w
                                xd = xt
                            u = K[c, 0, 0] * xd + K[c, 0, 1] * yd + K[c, 0, 2]
                            v = K[c, 1, 1] * yd + K[c, 1, 2]
                            if -0.5 <= u and u < umax[c] and -0.5 <= v and v < vmax[c]:
                                ui = int(np.floor(u + 0.5))
                                vi = int(np.floor(v + 0.5))
                                if ui < wh[c, 0] and vi < wh[c, 1] and sil[c, vi, ui] != 0:
                                    hit = True
                    if hit:
                        votes += 1
                    else:
                        misses += 1
                        if misses > allowed_misses:
                            break
                out[ix, iy, iz] = 1 if votes >= min_views else 0
