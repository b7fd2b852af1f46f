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

#: fixed-point bits of the hole ellipses handed to OpenCV (1/16 pixel)
_SHIFT = 4


def render_labels(rig: CameraRig, capsules: Capsules) -> tuple[np.ndarray, np.ndarray]:
    """Per camera and pixel, the nearest capsule's index (-1: background) and the ray depth.

    Returns
    -------
    label : (C, H, W) int16 ndarray
    depth : (C, H, W) float64 ndarray
        Distance along the pixel's ray to its closest approach to that capsule, metres.
    """
    if rig.has_distortion:
        raise ValueError("rendering a synthetic body through lens distortion is not supported: give a pinhole rig")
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


#: points on each ellipsoid's outline: the polygon through them is within 0.03 % of its radius
RIM_POINTS = 128


def ellipsoid_rims(centre_cam, centre, axes, n: int = RIM_POINTS) -> np.ndarray:
    """The outlines, seen from the camera centre ``centre_cam (3,)``, of ellipsoids ``centre + axes @ u``
    (``|u| = 1``; ``centre (Q, 3)``, ``axes (Q, 3, 3)``): ``n`` world points on each, ``(Q, n, 3)``.

    The outline (where the lines of sight touch the surface) is found on the unit
    sphere of ``u`` seen from the camera's ``u``, at distance ``D``: the circle of
    radius ``sqrt(1 - 1/D²)`` about ``u_cam / D²``, mapped back by ``axes``.
    """
    cam = np.linalg.solve(axes, (np.asarray(centre_cam, dtype=float) - centre)[..., None])[..., 0]  # (Q, 3)
    D = np.linalg.norm(cam, axis=1)
    if np.any(D <= 1.0 + 1e-9):
        raise ValueError("a camera lies inside the body; it cannot be rendered there")
    nrm = cam / D[:, None]
    # two unit vectors normal to each viewing direction
    helper = np.where(np.abs(nrm[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(nrm, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(nrm, e1)
    ang = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    rho = np.sqrt(1.0 - 1.0 / D**2)[:, None, None]
    u = (nrm / D[:, None])[:, None, :] + rho * (
        np.cos(ang)[None, :, None] * e1[:, None, :] + np.sin(ang)[None, :, None] * e2[:, None, :]
    )
    return centre[:, None, :] + np.einsum("qij,qnj->qni", axes, u)


def render_parts_silhouettes(rig: CameraRig, body) -> np.ndarray:
    """Binary silhouettes ``(C, H, W)`` uint8 of a body of convex parts, each the convex hull of
    ellipsoids (``body.hull_ellipsoids()``: a round cone of two spheres, or one ellipsoid).

    A convex part's image is the convex hull of its ellipsoids' images: per
    camera, the points of each ellipsoid's outline (:func:`ellipsoid_rims`) are
    projected with the rig's ``K, R, t``, their convex hull per part is taken
    (``cv2.convexHull``) and filled (:func:`fill_convex`: the pixels whose
    centres lie inside, as the ray cast of :func:`render_labels` decides).
    """
    import cv2

    part, centre, axes = body.hull_ellipsoids()
    order = np.argsort(part, kind="stable")
    part, centre, axes = part[order], centre[order], axes[order]
    starts = np.flatnonzero(np.r_[True, part[1:] != part[:-1]])
    stops = np.r_[starts[1:], len(part)]
    out = np.zeros((rig.n_cameras, rig.height, rig.width), dtype=np.uint8)
    for c, eye in enumerate(rig.centres()):
        rims = ellipsoid_rims(eye, centre, axes)
        cam = rims.reshape(-1, 3) @ rig.R[c].T + rig.t[c]
        if np.any(cam[:, 2] <= 1e-3):
            raise ValueError(f"the body reaches behind camera {c}; it cannot be rendered there")
        uvw = cam @ rig.K[c].T
        uv = (uvw[:, :2] / uvw[:, 2:3]).astype(np.float32).reshape(len(part), -1, 2)
        for start, stop in zip(starts, stops):
            fill_convex(out[c], cv2.convexHull(uv[start:stop].reshape(-1, 2))[:, 0])
    return out


def fill_convex(img: np.ndarray, polygon) -> None:
    """Set to 1, in place, the pixels of ``img (H, W)`` whose centres lie in a convex polygon.

    ``polygon (n, 2)``: its corners ``(u, v)`` in order (either way round), pixel
    centres on whole coordinates. Row by row, the polygon's span at the row's
    centre is filled (edges included), so a pixel is in exactly when its centre is.
    """
    P = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    H, W = img.shape
    r0, r1 = max(int(np.ceil(P[:, 1].min())), 0), min(int(np.floor(P[:, 1].max())), H - 1)
    if len(P) < 2 or r1 < r0:
        return
    a, b = P, np.roll(P, -1, axis=0)
    dy = b[:, 1] - a[:, 1]
    rows = np.arange(r0, r1 + 1, dtype=np.float64)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (rows - a[:, 1]) / dy
    on = (t >= 0.0) & (t <= 1.0) & (dy != 0.0)
    x = a[:, 0] + t * (b[:, 0] - a[:, 0])
    left = np.where(on, x, np.inf).min(axis=1)
    right = np.where(on, x, -np.inf).max(axis=1)
    c0, c1 = max(int(np.ceil(left.min())), 0), min(int(np.floor(right.max())), W - 1)
    if c1 < c0:
        return
    cols = np.arange(c0, c1 + 1, dtype=np.float64)
    inside = (cols >= left[:, None]) & (cols <= right[:, None])
    img[r0 : r1 + 1, c0 : c1 + 1] |= inside.astype(img.dtype)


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
            fill_convex(out[c], cv2.convexHull(uv[c].astype(np.float32))[:, 0])
    return out
