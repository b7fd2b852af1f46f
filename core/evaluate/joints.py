"""Joint position errors against truth (thesis 5.3.2) and volumetric comparison with gold poses (5.3.1).

Errors are Euclidean distances per frame and joint. A joint is *lost* where
its error exceeds 15 cm for more than 10 frames in a row (given the frame rate:
for more than 1/3 s, :mod:`core.evaluate.lost`, which is the same at 30 fps);
``lost_frames`` lists every frame in which some joint is lost. The evaluation
protocol (raw, offset-corrected and aligned errors, joint angles, lost seconds)
is :mod:`core.evaluate.protocol`.
"""

from __future__ import annotations

import warnings

import numpy as np

LOST_THRESHOLD = 0.15  # metres
LOST_MIN_FRAMES = 10  # more than this many frames in a row


def joint_errors(estimate, truth) -> np.ndarray:
    """Distances ``(T, J)`` in metres between estimated and true joints ``(T, J, 3)`` (NaN where unknown)."""
    e = np.asarray(estimate, dtype=float)
    t = np.asarray(truth, dtype=float)
    if e.shape != t.shape or e.ndim != 3 or e.shape[2] != 3:
        raise ValueError(f"estimate {e.shape} and truth {t.shape} must both be (T, J, 3)")
    return np.linalg.norm(e - t, axis=2)


def lost_mask(
    errors, threshold: float = LOST_THRESHOLD, min_frames: int = LOST_MIN_FRAMES, *, fps: float | None = None
) -> np.ndarray:
    """``(T, J)`` bool: frames of runs of more than ``min_frames`` frames with error above ``threshold``.

    With ``fps``, ``min_frames`` is the frame rate's (:func:`core.evaluate.lost.lost_min_frames`:
    a run longer than 1/3 s is lost).
    """
    if fps is not None:
        from core.evaluate.lost import lost_min_frames

        min_frames = lost_min_frames(fps)
    err = np.asarray(errors, dtype=float)
    above = np.nan_to_num(err, nan=0.0) > threshold
    out = np.zeros_like(above)
    T = above.shape[0]
    for j in range(above.shape[1]):
        k = 0
        while k < T:
            if not above[k, j]:
                k += 1
                continue
            end = k
            while end < T and above[end, j]:
                end += 1
            if end - k > min_frames:
                out[k:end, j] = True
            k = end
    return out


def _stats_cm(x) -> dict:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)] * 100.0
    if x.size == 0:
        return {"mean": None, "median": None, "p95": None, "max": None}
    return {
        "mean": round(float(x.mean()), 3),
        "median": round(float(np.median(x)), 3),
        "p95": round(float(np.percentile(x, 95)), 3),
        "max": round(float(x.max()), 3),
    }


def error_table(estimate, truth, names, frames=None, fps: float | None = None) -> dict:
    """The evaluation of a run: overall, per joint and per frame, in centimetres.

    With ``fps``, a joint is lost after 1/3 s rather than after 10 frames (the same at 30 fps).

    Keys: ``mean_cm``, ``median_cm``, ``p95_cm``, ``max_cm``, ``per_joint_cm``
    (name -> mean/median/p95/max), ``per_frame_cm`` (mean over joints),
    ``lost_frames`` (frame numbers with a lost joint), ``lost_joints``
    (name -> number of lost frames), ``frames``.
    """
    err = joint_errors(estimate, truth)
    frames = np.arange(len(err)) if frames is None else np.asarray(frames)
    overall = _stats_cm(err)
    lost = lost_mask(err, fps=fps)
    with warnings.catch_warnings():  # a frame without any known joint is NaN, not a "Mean of empty slice" warning
        warnings.simplefilter("ignore", RuntimeWarning)
        per_frame = np.nanmean(err, axis=1) * 100.0
    return {
        "mean_cm": overall["mean"],
        "median_cm": overall["median"],
        "p95_cm": overall["p95"],
        "max_cm": overall["max"],
        "per_joint_cm": {str(n): _stats_cm(err[:, j]) for j, n in enumerate(names)},
        "per_frame_cm": [None if not np.isfinite(v) else round(float(v), 3) for v in per_frame],
        "lost_frames": [int(f) for f in frames[lost.any(axis=1)]],
        "lost_joints": {str(n): int(lost[:, j].sum()) for j, n in enumerate(names) if lost[:, j].any()},
        "frames": int(len(err)),
    }


def gold_comparison(scorer, observation, state, gold_state) -> dict:
    """Volumetric comparison with a hand-made gold pose (thesis fig. 5.8).

    The weight of ``state`` relative to the gold pose's weight on the same
    frame: 1 means as good a fit as the gold standard, above 1 a better one.
    """
    w = scorer.weigh(observation, np.stack([np.asarray(state, float), np.asarray(gold_state, float)]))
    return {"weight": float(w[0]), "gold_weight": float(w[1]), "relative": float(w[0] / w[1]) if w[1] > 0 else None}


def format_table(table: dict, names) -> str:
    """A plain-text error table for the terminal."""
    lines = [f"{'joint':<12}{'mean':>8}{'median':>8}{'p95':>8}{'max':>8}   (cm)"]
    for n in names:
        s = table["per_joint_cm"][n]
        if s["mean"] is None:
            lines.append(f"{n:<12}{'-':>8}")
            continue
        lines.append(f"{n:<12}{s['mean']:8.2f}{s['median']:8.2f}{s['p95']:8.2f}{s['max']:8.2f}")
    lines.append(
        f"{'all':<12}{table['mean_cm']:8.2f}{table['median_cm']:8.2f}{table['p95_cm']:8.2f}{table['max_cm']:8.2f}"
    )
    lost = table["lost_frames"]
    lines.append(
        f"lost: {len(lost)} of {table['frames']} frames"
        + (f" ({', '.join(f'{k} {v}' for k, v in table['lost_joints'].items())})" if lost else "")
    )
    return "\n".join(lines)
