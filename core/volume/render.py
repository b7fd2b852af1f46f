"""Silhouettes of the synthesis body in calibrated cameras (ray casting).

Every pixel centre casts a ray; a pixel belongs to the silhouette when its ray
passes within a capsule's radius of the capsule's segment, which is exact for
capsules. The numba kernel only tests the pixels inside each capsule's
projected bounding box; :func:`render_labels_numpy` is its plain twin.
"""

from __future__ import annotations

import numpy as np

from core.volume import _kernels
from core.volume.cameras import CameraRig
from core.volume.surface import Capsules


def render_labels(rig: CameraRig, capsules: Capsules) -> tuple[np.ndarray, np.ndarray]:
    """Per camera and pixel, the nearest capsule's index (-1: background) and the ray depth.

    Returns
    -------
    label : (C, H, W) int16 ndarray
    depth : (C, H, W) float64 ndarray
        Distance along the pixel's ray to its closest approach to that capsule, metres.
    """
    C, W, H = rig.n_cameras, rig.width, rig.height
    label = np.empty((C, H, W), dtype=np.int16)
    depth = np.empty((C, H, W))
    A = np.ascontiguousarray(capsules.a, dtype=np.float64)
    B = np.ascontiguousarray(capsules.b, dtype=np.float64)
    r = np.ascontiguousarray(capsules.radius, dtype=np.float64)
    _kernels.render_capsules(rig.K, rig.R, rig.t, W, H, A, B, r, label, depth)
    return label, depth


def render_silhouettes(rig: CameraRig, capsules: Capsules) -> np.ndarray:
    """Binary silhouettes ``(C, H, W)`` uint8 (1 = body)."""
    return (render_labels(rig, capsules)[0] >= 0).astype(np.uint8)


def render_labels_numpy(rig: CameraRig, capsules: Capsules) -> np.ndarray:
    """Plain-numpy twin of :func:`render_labels` (labels only; every pixel, every capsule)."""
    W, H = rig.width, rig.height
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    out = np.full((rig.n_cameras, H, W), -1, dtype=np.int16)
    for c in range(rig.n_cameras):
        K = rig.K[c]
        d = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], axis=-1)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        best = np.full((H, W), np.inf)
        a = capsules.a @ rig.R[c].T + rig.t[c]
        b = capsules.b @ rig.R[c].T + rig.t[c]
        for m in range(len(a)):
            e = b[m] - a[m]
            C_ = e @ e
            B_ = d @ e
            Da = d @ a[m]
            Ea = e @ a[m]
            if C_ < 1e-18:
                s = np.maximum(Da, 0.0)
                w = np.zeros_like(s)
            else:
                den = C_ - B_ * B_
                with np.errstate(divide="ignore", invalid="ignore"):
                    s = np.where(den > 1e-12, (C_ * Da - B_ * Ea) / den, 0.0)
                s = np.maximum(s, 0.0)
                w = (B_ * s - Ea) / C_
                s = np.where(w < 0, np.maximum(Da, 0.0), np.where(w > 1, np.maximum(Da + B_, 0.0), s))
                w = np.clip(w, 0.0, 1.0)
            q = s[..., None] * d - a[m] - w[..., None] * e
            hit = (np.sum(q * q, axis=-1) <= capsules.radius[m] ** 2) & (s < best)
            best = np.where(hit, s, best)
            out[c][hit] = m
    return out


def noisy_silhouettes(sil: np.ndarray, rng: np.random.Generator, level: float) -> np.ndarray:
    """Silhouettes with the errors of real segmentation, ``level`` in [0, 1].

    Boundary pixels flip with probability ``level`` (ragged edges), and
    specks seeded at ``level / 1000`` of all pixels flip anywhere (sensor noise
    and shadows), each grown to a 3x3 blob. ``level = 0`` returns a copy.
    """
    import cv2

    if not 0.0 <= level <= 1.0:
        raise ValueError(f"silhouette noise level must be in [0, 1], got {level}")
    out = sil.copy()
    if level == 0.0:
        return out
    kernel = np.ones((3, 3), np.uint8)
    for c in range(sil.shape[0]):
        s = sil[c]
        edge = cv2.dilate(s, kernel) != cv2.erode(s, kernel)
        flip = edge & (rng.random(s.shape) < level)
        specks = (rng.random(s.shape) < level / 1000.0).astype(np.uint8)
        flip |= cv2.dilate(specks, kernel).astype(bool)
        out[c] = np.where(flip, 1 - s, s)
    return out
