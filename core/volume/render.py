"""Silhouettes of the synthesis body in calibrated cameras, and the errors of real segmentation.

Capsules are ray cast: every pixel centre casts a ray; a pixel belongs to the
silhouette when its ray passes within a capsule's radius of the capsule's
segment, which is exact for capsules. The numba kernel only tests the pixels
inside each capsule's projected bounding box; :func:`render_labels_numpy` is
its plain twin. The tapered body (:mod:`core.volume.bodies`) is made of convex
parts, each seen as the filled convex hull of its projected surface samples
(:func:`render_parts_silhouettes`), a different method on purpose.

The errors background subtraction leaves, each per camera and frame:
:func:`noisy_silhouettes` (ragged edges and specks), :func:`speckle` (pixels
flipped anywhere), :func:`erode_dilate` (a silhouette a few pixels too thin or
too fat), :func:`punch_holes` (holes where the clothes look like the
background) and :func:`add_shadows` (the floor's shadow at the feet).
"""

from __future__ import annotations

import numpy as np

from core.volume import _kernels
from core.volume.cameras import CameraRig
from core.volume.surface import Capsules

#: fixed-point bits of the polygon corners handed to OpenCV (1/16 pixel)
_SHIFT = 4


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


def render_parts_silhouettes(rig: CameraRig, body) -> np.ndarray:
    """Binary silhouettes ``(C, H, W)`` uint8 of a body of convex parts (``body.surface_samples()``).

    A convex part's image is the convex hull of its projected surface: each
    part's samples are projected with the rig's ``K, R, t``, and their convex
    hull is filled (``cv2.convexHull``, ``cv2.fillConvexPoly`` at 1/16 pixel).
    Pixel centres lie on whole coordinates, as in :func:`render_labels`.
    """
    import cv2

    parts = body.surface_samples()
    sizes = [len(p) for p in parts]
    uv, depth = rig.project(np.concatenate(parts))
    bad = np.flatnonzero(np.any(depth <= 1e-3, axis=1))
    if len(bad):
        raise ValueError(f"the body reaches behind camera {int(bad[0])}; it cannot be rendered there")
    fixed = np.round(uv * (1 << _SHIFT))
    fixed = np.clip(fixed, -(1 << 24), 1 << 24).astype(np.int32)  # far outside the image: clipped, still convex
    out = np.zeros((rig.n_cameras, rig.height, rig.width), dtype=np.uint8)
    stops = np.cumsum(sizes)
    for c in range(rig.n_cameras):
        img = out[c]
        for start, stop in zip(stops - sizes, stops):
            hull = cv2.convexHull(fixed[c, start:stop])
            cv2.fillConvexPoly(img, hull, 1, lineType=cv2.LINE_8, shift=_SHIFT)
    return out


def render_body_silhouettes(rig: CameraRig, body) -> np.ndarray:
    """Binary silhouettes ``(C, H, W)`` uint8 of a synthesis body: capsules ray cast, convex parts filled."""
    if isinstance(body, Capsules):
        return render_silhouettes(rig, body)
    return render_parts_silhouettes(rig, body)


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


def _check_stack(sil: np.ndarray, what: str) -> np.ndarray:
    sil = np.asarray(sil)
    if sil.ndim != 3 or sil.dtype != np.uint8:
        raise ValueError(f"{what} needs silhouettes (C, H, W) uint8, got {sil.shape} {sil.dtype}")
    return sil


def speckle(sil: np.ndarray, rng: np.random.Generator, fraction: float) -> np.ndarray:
    """Silhouettes with each pixel flipped with probability ``fraction`` in [0, 0.5] (sensor noise)."""
    sil = _check_stack(sil, "speckle")
    if not 0.0 <= fraction <= 0.5:
        raise ValueError(f"speckle must be a fraction of pixels in [0, 0.5], got {fraction}")
    if fraction == 0.0:
        return sil.copy()
    return sil ^ (rng.random(sil.shape) < fraction).astype(np.uint8)


def disk(radius: int) -> np.ndarray:
    """A structuring element: the pixels within ``radius`` of the centre, ``(2r+1, 2r+1)`` uint8."""
    y, x = np.mgrid[-radius : radius + 1, -radius : radius + 1]
    return (x * x + y * y <= radius * radius).astype(np.uint8)


def erode_dilate(sil: np.ndarray, pixels) -> np.ndarray:
    """Each camera's silhouette dilated by ``pixels[c]`` pixels (> 0), eroded (< 0) or left (0).

    By a disk of that radius: eroding by 1 removes the pixels with a
    background 4-neighbour (the boundary), dilating by 1 adds the background
    pixels with a silhouette 4-neighbour.
    """
    import cv2

    sil = _check_stack(sil, "erode_dilate")
    px = np.asarray(pixels, dtype=int).reshape(-1)
    if len(px) != len(sil):
        raise ValueError(f"erode_dilate needs one number of pixels per camera ({len(sil)}), got {len(px)}")
    out = sil.copy()
    for c, n in enumerate(px):
        if n > 0:
            out[c] = cv2.dilate(sil[c], disk(int(n)))
        elif n < 0:  # outside the image counts as background
            out[c] = cv2.erode(sil[c], disk(int(-n)), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return out


#: the largest hole of :func:`punch_holes`, as a fraction of the image's width; the smallest is 3 pixels
HOLE_MAX_FRACTION = 0.015


def punch_holes(sil: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    """Silhouettes with ``n`` holes per camera: blobs (random ellipses) from 3 pixels across to
    :data:`HOLE_MAX_FRACTION` of the image's width, centred on random silhouette pixels."""
    import cv2

    sil = _check_stack(sil, "punch_holes")
    if n < 0:
        raise ValueError(f"holes must be >= 0, got {n}")
    out = sil.copy()
    if n == 0:
        return out
    big = max(3.0, HOLE_MAX_FRACTION * sil.shape[2])
    for c in range(len(sil)):
        v, u = np.nonzero(sil[c])
        if len(u) == 0:
            continue
        pick = rng.integers(0, len(u), n)
        across = rng.uniform(3.0, big, n)
        ratio = rng.uniform(0.5, 1.0, n)
        angle = rng.uniform(0.0, 180.0, n)
        img = out[c]
        for i in range(n):
            half = 0.5 * across[i] * (1 << _SHIFT)
            centre = (int(u[pick[i]]) << _SHIFT, int(v[pick[i]]) << _SHIFT)
            axes = (max(int(round(half)), 1 << _SHIFT), max(int(round(half * ratio[i])), 1 << _SHIFT))
            cv2.ellipse(img, centre, axes, float(angle[i]), 0.0, 360.0, 0, -1, cv2.LINE_8, _SHIFT)
    return out


#: a shadow at a foot: half length along the light, half width across it, thickness (metres) and how
#: far its centre lies from below the ankle, along the light
SHADOW_SIZE = {"half_length": 0.2, "half_width": 0.12, "thickness": 0.03, "offset": 0.06}


def shadow_outline(ankle, floor: float, light) -> np.ndarray:
    """The world outline ``(128, 3)`` of the shadow region at one ankle: a flat slab on the floor
    (:data:`SHADOW_SIZE`) below the ankle, reaching out along the light's direction ``light (2,)``."""
    d = np.asarray(light, dtype=float)[:2]
    d = d / np.linalg.norm(d)
    n = np.array([-d[1], d[0]])
    s = SHADOW_SIZE
    centre = np.asarray(ankle, dtype=float)[:2] + s["offset"] * d
    a = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    xy = centre + np.outer(s["half_length"] * np.cos(a), d) + np.outer(s["half_width"] * np.sin(a), n)
    return np.concatenate(
        [np.column_stack([xy, np.full(64, floor)]), np.column_stack([xy, np.full(64, floor + s["thickness"])])]
    )


def add_shadows(sil: np.ndarray, rig: CameraRig, ankles, floor: float, light) -> np.ndarray:
    """Silhouettes with the shadow region of each ankle (:func:`shadow_outline`) projected and added.

    ``ankles (N, 3)`` world points, ``floor`` the floor's height, ``light (2,)`` the horizontal
    direction the shadows reach out to. Parts of a shadow behind a camera are left out.
    """
    import cv2

    sil = _check_stack(sil, "add_shadows")
    if sil.shape != (rig.n_cameras, rig.height, rig.width):
        raise ValueError(f"silhouettes have shape {sil.shape}, the rig {rig.n_cameras} x {rig.height} x {rig.width}")
    out = sil.copy()
    for ankle in np.asarray(ankles, dtype=float).reshape(-1, 3):
        uv, depth = rig.project(shadow_outline(ankle, floor, light))
        for c in range(rig.n_cameras):
            if np.any(depth[c] <= 1e-3):
                continue
            pts = np.clip(np.round(uv[c] * (1 << _SHIFT)), -(1 << 24), 1 << 24).astype(np.int32)
            cv2.fillConvexPoly(out[c], cv2.convexHull(pts), 1, lineType=cv2.LINE_8, shift=_SHIFT)
    return out
