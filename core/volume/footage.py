"""Silhouettes from real footage: background model, foreground segmentation.

For users with their own multi-camera recordings (thesis 2.2.1): per camera an
image sequence (a folder of images, sorted by name) or a video file, plus a
rig file. A background model per camera — the per-pixel **median** over
frames spread through the recording (the body moves, the background does
not), or OpenCV's **MOG2** mixture model — gives a foreground mask per frame;
the mask is cleaned (opening, closing, holes filled, specks below a minimum
area dropped) and becomes the silhouette that :mod:`core.volume.carve` carves.

:func:`render_footage` makes test footage: a textured background per camera
and the synthesis body in flat colours with a little shading and sensor noise.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from core.errors import VolumeFileError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm")


# ----------------------------------------------------------------------------- test footage


def textured_backgrounds(rng: np.random.Generator, n_cameras: int, width: int, height: int) -> np.ndarray:
    """Smooth random colour textures ``(C, H, W, 3)`` uint8, one per camera (a cluttered lab)."""
    import cv2

    out = np.empty((n_cameras, height, width, 3), dtype=np.uint8)
    for c in range(n_cameras):
        img = np.zeros((height, width, 3))
        for scale in (4, 16, 64):
            small = rng.uniform(0, 255, size=(max(2, height // scale), max(2, width // scale), 3))
            img += cv2.resize(small, (width, height), interpolation=cv2.INTER_CUBIC) / 3.0
        out[c] = np.clip(img, 0, 255).astype(np.uint8)
    return out


def render_footage(
    labels: np.ndarray, backgrounds: np.ndarray, colours: np.ndarray, rng: np.random.Generator, noise: float = 3.0
) -> np.ndarray:
    """Camera images ``(C, H, W, 3)`` uint8: ``backgrounds`` with the body painted over.

    ``labels (C, H, W)`` are the capsule indices of :func:`core.volume.render.render_labels`
    (-1: background); capsule ``m`` is painted in ``colours[m]`` (RGB) with a
    vertical shading gradient; Gaussian sensor noise of ``noise`` grey levels.
    """
    img = backgrounds.astype(np.float64).copy()
    body = labels >= 0
    H = labels.shape[1]
    shade = (0.75 + 0.35 * np.linspace(1.0, 0.0, H))[None, :, None, None]
    painted = colours[np.maximum(labels, 0)].astype(np.float64) * shade
    img = np.where(body[..., None], painted, img)
    img += rng.normal(0.0, noise, size=img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


# ----------------------------------------------------------------------------- segmentation


def median_background(frames: np.ndarray) -> np.ndarray:
    """Per-pixel median ``(H, W, 3)`` of frames ``(T, H, W, 3)`` of one camera."""
    return np.median(np.asarray(frames), axis=0).astype(np.uint8)


def clean_mask(mask: np.ndarray, min_area: int = 30) -> np.ndarray:
    """Open and close a binary mask, fill its holes, drop components below ``min_area`` pixels."""
    import cv2

    m = (np.asarray(mask) != 0).astype(np.uint8)
    k3 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
    m = cv2.morphologyEx(m, cv2.MORPH_OPEN, k3)
    m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5)))
    n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    keep = np.zeros(n, bool)
    keep[1:] = stats[1:, cv2.CC_STAT_AREA] >= min_area
    m = keep[lab].astype(np.uint8)
    # fill holes: background not connected to the border is inside the body
    inv = (1 - m).astype(np.uint8)
    n, lab = cv2.connectedComponents(inv, connectivity=4)
    border = np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))
    holes = ~np.isin(lab, border) & (inv == 1)
    m[holes] = 1
    return m


def segment(frame: np.ndarray, background: np.ndarray, threshold: float = 30.0, min_area: int = 30) -> np.ndarray:
    """Silhouette ``(H, W)`` uint8 of ``frame`` against a ``background`` image (colour distance)."""
    d = np.linalg.norm(frame.astype(np.float32) - background.astype(np.float32), axis=-1)
    return clean_mask(d > threshold, min_area)


class BackgroundModel:
    """Per-camera background subtraction.

    Parameters
    ----------
    method : {"median", "mog2"}
        ``median``: a fixed background, the per-pixel median of ``fit`` frames.
        ``mog2``: OpenCV's adaptive Gaussian mixture, trained on the ``fit``
        frames and updated as it segments.
    threshold : float
        Colour distance (``median``) or squared Mahalanobis distance (``mog2``)
        above which a pixel is foreground.
    """

    def __init__(self, method: str = "median", threshold: float = 30.0, min_area: int = 30):
        if method not in ("median", "mog2"):
            raise ValueError(f"unknown background method {method!r}; use 'median' or 'mog2'")
        self.method, self.threshold, self.min_area = method, float(threshold), int(min_area)
        self._models: list = []

    def fit(self, frames_per_camera: Sequence[np.ndarray]) -> "BackgroundModel":
        """Learn one background per camera from frames ``(T, H, W, 3)`` each."""
        import cv2

        self._models = []
        for frames in frames_per_camera:
            if self.method == "median":
                self._models.append(median_background(frames))
            else:
                mog = cv2.createBackgroundSubtractorMOG2(
                    history=max(len(frames), 10), varThreshold=self.threshold, detectShadows=False
                )
                for f in frames:
                    mog.apply(f, learningRate=-1)
                self._models.append(mog)
        return self

    def silhouettes(self, frames) -> np.ndarray | list:
        """Silhouettes ``(C, H, W)`` uint8 of one multi-camera frame ``(C, H, W, 3)``.

        ``frames`` may be a list of each camera's image; of cameras of different
        image sizes, the silhouettes are a list of ``(H_c, W_c)`` too (as
        :func:`core.volume.carve.carve` takes them).
        """
        if len(frames) != len(self._models):
            raise ValueError(f"{len(frames)} camera images for {len(self._models)} background models")
        out = []
        for f, model in zip(frames, self._models):
            if self.method == "median":
                out.append(segment(f, model, self.threshold, self.min_area))
            else:
                out.append(clean_mask(model.apply(f, learningRate=0) > 0, self.min_area))
        if len({m.shape for m in out}) > 1:
            return out
        return np.stack(out)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two binary masks."""
    a, b = np.asarray(a) != 0, np.asarray(b) != 0
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


# ----------------------------------------------------------------------------- reading footage


class CameraSource:
    """Frames of one camera: a folder of images (sorted by name) or a video file."""

    def __init__(self, path):
        self.path = Path(path)
        if self.path.is_dir():
            # regular files only: OpenCV would wait for ever on a named pipe called frame0001.png
            self.files = sorted(p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
            if not self.files:
                raise VolumeFileError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in the folder", self.path)
            self._n = len(self.files)
        elif self.path.is_file() and self.path.suffix.lower() in VIDEO_SUFFIXES:
            import cv2

            cap = cv2.VideoCapture(str(self.path))
            if not cap.isOpened():
                raise VolumeFileError("cannot open the video", self.path)
            self._n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
            cap.release()
            self.files = None
        else:
            raise VolumeFileError("expected a folder of images or a video file", self.path)

    def __len__(self) -> int:
        return self._n

    def frames(self, indices: Sequence[int] | None = None) -> Iterator[np.ndarray]:
        """Yield RGB frames ``(H, W, 3)`` uint8 (all, or those at ``indices``, ascending)."""
        import cv2

        wanted = range(self._n) if indices is None else sorted(set(int(i) for i in indices))
        if self.files is not None:
            for i in wanted:
                img = cv2.imread(str(self.files[i]), cv2.IMREAD_COLOR)
                if img is None:
                    raise VolumeFileError("cannot read the image", self.files[i])
                yield img[..., ::-1]
            return
        cap = cv2.VideoCapture(str(self.path))
        try:
            want = set(wanted)
            for i in range(max(want) + 1 if want else 0):
                ok, img = cap.read()
                if not ok:
                    raise VolumeFileError(f"the video ends at frame {i}, expected {self._n}", self.path)
                if i in want:
                    yield img[..., ::-1]
        finally:
            cap.release()
