"""A quick look at one frame without the GUI: orthographic views of the voxels with joints.

Two panels, front (world x–z, looking along +y) and side (y–z, looking along
-x); each voxel column shows its nearest occupied voxel, shaded by depth;
truth joints (or any 15 evaluation points) are drawn as dots joined into a
skeleton. Written with OpenCV, so it works headless on any machine.
"""

from __future__ import annotations

import numpy as np

from core.fileio import atomic_write_bytes

#: bones between the 15 evaluation joints (DESIGN.md order) for drawing
BONES = (
    (0, 1),
    (1, 2),
    (1, 3),
    (3, 4),
    (4, 5),
    (1, 6),
    (6, 7),
    (7, 8),
    (0, 9),
    (9, 10),
    (10, 11),
    (0, 12),
    (12, 13),
    (13, 14),
)


def _panel(occ, axis_h, axis_depth, origin, v, scale, joints, colours, flip_depth):
    """One orthographic view: horizontal world axis ``axis_h``, vertical z, depth ``axis_depth``."""
    import cv2

    o = np.moveaxis(occ != 0, (axis_h, axis_depth, 2), (0, 1, 2))  # (H, Dp, Z)
    if flip_depth:
        o = o[:, ::-1, :]
    any_ = o.any(axis=1)
    first = np.argmax(o, axis=1)
    depth = np.where(any_, first / max(o.shape[1] - 1, 1), 1.0)
    shade = np.where(any_, 230 - 150 * depth, 255).astype(np.uint8)  # near: light, far: dark
    img = shade.T[::-1]  # rows: z from the top
    img = cv2.resize(img, (img.shape[1] * scale, img.shape[0] * scale), interpolation=cv2.INTER_NEAREST)
    img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    img[np.all(img == 255, axis=-1)] = (250, 250, 250)
    if joints is not None:
        Z = o.shape[2]

        def px(p):
            u = (p[axis_h] - origin[axis_h]) / v
            w = (p[2] - origin[2]) / v
            return int(round((u + 0.5) * scale)), int(round((Z - 0.5 - w) * scale))

        for group in joints:
            pts, colour = group
            for a, b in BONES:
                if np.all(np.isfinite(pts[[a, b]])):
                    cv2.line(img, px(pts[a]), px(pts[b]), colour, 2, cv2.LINE_AA)
            for p in pts:
                if np.all(np.isfinite(p)):
                    cv2.circle(img, px(p), max(3, scale), colour, -1, cv2.LINE_AA)
    return img


def _crop(occ, origin, v, groups, margin: int = 8):
    """Crop x and y to the occupied voxels and joints, plus ``margin`` voxels (z is kept whole)."""
    keep = [np.flatnonzero(occ.any(axis=tuple(a for a in range(3) if a != k))) for k in range(2)]
    lo, hi = [], []
    for k in range(2):
        cand = list(keep[k][[0, -1]]) if len(keep[k]) else []
        for pts, _ in groups:
            f = pts[np.all(np.isfinite(pts), axis=1)]
            if len(f):
                cand += list(np.round((f[:, k] - origin[k]) / v).astype(int)[[f[:, k].argmin(), f[:, k].argmax()]])
        if not cand:
            lo.append(0)
            hi.append(occ.shape[k] - 1)
            continue
        lo.append(max(0, min(cand) - margin))
        hi.append(min(occ.shape[k] - 1, max(cand) + margin))
    occ = occ[lo[0] : hi[0] + 1, lo[1] : hi[1] + 1]
    return occ, origin + v * np.array([lo[0], lo[1], 0])


def snapshot(occupancy, origin, voxel_size, joints=None, estimate=None, scale: int = 3, title: str = "") -> np.ndarray:
    """BGR image ``(H, W, 3)`` of one frame: front and side views, truth in red, estimate in blue."""
    import cv2

    origin = np.asarray(origin, dtype=float)
    groups = []
    if joints is not None:
        groups.append((np.asarray(joints, dtype=float), (40, 40, 220)))
    if estimate is not None:
        groups.append((np.asarray(estimate, dtype=float), (200, 110, 20)))
    occupancy, origin = _crop(np.asarray(occupancy), origin, voxel_size, groups)
    front = _panel(occupancy, 0, 1, origin, voxel_size, scale, groups, None, False)
    side = _panel(occupancy, 1, 0, origin, voxel_size, scale, groups, None, True)
    gap = np.full((front.shape[0], 8, 3), 255, np.uint8)
    img = np.concatenate([front, gap, side], axis=1)
    if title:
        bar = np.full((28, img.shape[1], 3), 255, np.uint8)
        cv2.putText(bar, title, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
        img = np.concatenate([bar, img], axis=0)
    return img


def save_png(path, image: np.ndarray) -> None:
    import cv2

    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError("could not encode the image as PNG")
    atomic_write_bytes(path, buf.tobytes())
