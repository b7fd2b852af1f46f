"""Lost joints measured in seconds, the same at any frame rate.

A joint is *lost* while its error stays above :data:`LOST_THRESHOLD` (15 cm)
for more than :data:`LOST_SECONDS` (1/3 s). The rule, exactly: a run of ``n``
consecutive frames above the threshold spans ``n / fps`` seconds, and it is
lost when ``n / fps > 1/3``, i.e. when it spans more than ``fps / 3`` frames.
:func:`lost_min_frames` gives the largest run that is *not* lost,
``floor(fps / 3)`` (10 at 30 fps, 40 at 120 fps), the ``min_frames`` of
:func:`core.evaluate.joints.lost_mask`, whose runs of *more than*
``min_frames`` frames are lost. At 30 fps this is the frame rule used before
(more than 10 frames).

A frame whose truth is unknown (NaN error) is not above the threshold: it ends
a run.
"""

from __future__ import annotations

import math

import numpy as np

from core.evaluate.joints import LOST_THRESHOLD, lost_mask

#: seconds: a joint further than the threshold for longer than this is lost
LOST_SECONDS = 1.0 / 3.0


def lost_min_frames(fps: float, seconds: float = LOST_SECONDS) -> int:
    """The longest run of frames above the threshold that is not lost: ``floor(fps * seconds)``.

    A run of ``n`` frames is lost when ``n > fps * seconds``; for a whole
    number ``n`` that is ``n > floor(fps * seconds)`` (a rounding tolerance of
    1e-9 frames keeps 30 fps × 1/3 s at 10).
    """
    fps = float(fps)
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps}")
    if not (math.isfinite(seconds) and seconds >= 0):
        raise ValueError(f"the lost duration must be a non-negative number of seconds, got {seconds}")
    return int(math.floor(fps * seconds + 1e-9))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(start, end)`` of each run of True in a 1-D bool array (end exclusive)."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])]


def lost_summary(
    errors, fps: float, names, threshold: float = LOST_THRESHOLD, seconds: float = LOST_SECONDS, frames=None
) -> dict:
    """Lost joints of a run, per joint and overall, in frames and seconds.

    Parameters
    ----------
    errors : (T, J) array_like
        Joint errors in metres (NaN: unknown truth), one row per frame of the run.
    fps : float
        Frames per second of the sequence.
    names : sequence of str
        The joints' names.
    threshold : float
        Metres: an error above this counts (15 cm).
    seconds : float
        A run above the threshold longer than this is lost (1/3 s).
    frames : (T,) array_like, optional
        The frame numbers of the rows (default 0, 1, ...).

    Returns
    -------
    dict
        ``threshold_cm``, ``seconds``, ``min_frames`` (the longest run not lost),
        ``fps``; ``per_joint``: name -> ``frames`` (frames lost), ``seconds``,
        ``longest_frames``, ``longest_seconds``, ``episodes`` (separate losses);
        ``frames`` (frame numbers with some joint lost), ``frames_lost``,
        ``seconds_lost`` (of those frames).
    """
    err = np.asarray(errors, dtype=float)
    if err.ndim != 2 or err.shape[1] != len(names):
        raise ValueError(f"errors {err.shape} must be (T, {len(names)}), one column per joint")
    frames = np.arange(len(err)) if frames is None else np.asarray(frames)
    n_min = lost_min_frames(fps, seconds)
    mask = lost_mask(err, threshold, n_min)
    per_joint = {}
    for j, name in enumerate(names):
        runs = _runs(mask[:, j])
        longest = max((b - a for a, b in runs), default=0)
        n = int(mask[:, j].sum())
        per_joint[str(name)] = {
            "frames": n,
            "seconds": round(n / fps, 4),
            "longest_frames": int(longest),
            "longest_seconds": round(longest / fps, 4),
            "episodes": len(runs),
        }
    any_lost = mask.any(axis=1)
    return {
        "threshold_cm": round(threshold * 100.0, 3),
        "seconds": round(seconds, 6),
        "min_frames": n_min,
        "fps": float(fps),
        "per_joint": per_joint,
        "frames": [int(f) for f in frames[any_lost]],
        "frames_lost": int(any_lost.sum()),
        "seconds_lost": round(int(any_lost.sum()) / fps, 4),
    }
