"""Scoring the tracker's confidence against the error: does a low confidence mark a bad joint?

Each joint-frame of a run has a confidence in [0, 1] (the result's
``confidence``, :meth:`core.tracking.tracker.Tracker.confidence`) and a raw
error against the truth. A joint-frame is *bad* when its error is over
``threshold_cm`` (10 cm). :func:`auc_low_confidence` is the area under the ROC
curve of predicting "bad" by a low confidence: the probability that a bad
joint-frame's confidence is below a good one's, ties counted half (1: every bad
one is less sure than every good one; 0.5: chance). :func:`score_confidence`
adds a reliability table: the share of bad joint-frames in five equal bins of
confidence.
"""

from __future__ import annotations

import numpy as np

#: error over which a joint-frame counts as bad (cm)
THRESHOLD_CM = 10.0
#: equal-width bins of confidence in the reliability table
BINS = 5


def average_ranks(x) -> np.ndarray:
    """Ranks 1..n of ``x`` (1-D), tied values getting the mean of their ranks."""
    x = np.asarray(x, dtype=float)
    order = np.argsort(x, kind="mergesort")
    _, first, counts = np.unique(x[order], return_index=True, return_counts=True)
    ranks = np.empty(len(x))
    ranks[order] = np.repeat(first + (counts + 1) / 2.0, counts)
    return ranks


def auc_low_confidence(confidence, bad) -> float | None:
    """P(confidence of a bad sample < that of a good one), ties half; ``None`` without both kinds.

    The Mann-Whitney statistic of the good samples' confidence ranks, divided by
    (good x bad) pairs.
    """
    c = np.asarray(confidence, dtype=float).ravel()
    bad = np.asarray(bad, dtype=bool).ravel()
    n_bad, n_good = int(bad.sum()), int((~bad).sum())
    if n_bad == 0 or n_good == 0:
        return None
    r_good = average_ranks(c)[~bad].sum()
    return float((r_good - n_good * (n_good + 1) / 2.0) / (n_good * n_bad))


def reliability(confidence, bad, bins: int = BINS) -> list[dict]:
    """Per equal-width bin of confidence on [0, 1]: its bounds, ``n``, the share of bad samples (``None``: empty)."""
    c = np.asarray(confidence, dtype=float).ravel()
    bad = np.asarray(bad, dtype=bool).ravel()
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.searchsorted(edges, c, side="right") - 1, 0, bins - 1)
    table = []
    for b in range(bins):
        sel = which == b
        n = int(sel.sum())
        table.append(
            {
                "confidence_lo": round(float(edges[b]), 6),
                "confidence_hi": round(float(edges[b + 1]), 6),
                "n": n,
                "share_over_threshold": round(float(bad[sel].mean()), 6) if n else None,
            }
        )
    return table


def score_confidence(confidence, errors, threshold_cm: float = THRESHOLD_CM) -> dict | None:
    """The confidence of a run ``(T, J)`` scored against its errors ``(T, J)`` (metres).

    Joint-frames where either is NaN are left out; ``None`` when no confidence is
    known at all (a result without it). Otherwise ``auc``
    (:func:`auc_low_confidence`; ``None`` when no joint-frame is bad, or none is
    good, and ``note`` says so), ``threshold_cm``, ``reliability``
    (:func:`reliability`), ``n`` (joint-frames scored), ``n_over`` (bad ones) and
    ``note`` (``None`` when the AUC is given).
    """
    c = np.asarray(confidence, dtype=float)
    e = np.asarray(errors, dtype=float)
    if c.shape != e.shape:
        raise ValueError(f"confidence has shape {c.shape}, the errors {e.shape}")
    if not np.isfinite(c).any():
        return None
    ok = np.isfinite(c) & np.isfinite(e)
    c, bad = c[ok], e[ok] * 100.0 > threshold_cm
    auc = auc_low_confidence(c, bad)
    note = None
    if auc is None:
        note = (
            f"no joint-frame over {threshold_cm:g} cm: no bad joint to tell apart"
            if not bad.any()
            else f"every joint-frame is over {threshold_cm:g} cm: no good joint to tell apart"
        )
    return {
        "auc": None if auc is None else round(auc, 6),
        "threshold_cm": float(threshold_cm),
        "reliability": reliability(c, bad),
        "n": int(ok.sum()),
        "n_over": int(bad.sum()),
        "note": note,
    }


def format_confidence(score: dict) -> str:
    """One line: the AUC (or why there is none) and the share of bad joint-frames per bin."""
    head = f"confidence: AUC {score['auc']:.3f}" if score["auc"] is not None else f"confidence: AUC - ({score['note']})"
    bins = "  ".join(
        f"{b['confidence_lo']:.1f}-{b['confidence_hi']:.1f}: "
        + ("-" if b["share_over_threshold"] is None else f"{100 * b['share_over_threshold']:.0f}%")
        + f" of {b['n']}"
        for b in score["reliability"]
    )
    return (
        f"{head} for error > {score['threshold_cm']:g} cm by low confidence, over {score['n']} joint-frames "
        f"({score['n_over']} over); bad share per confidence bin: {bins}"
    )


#: a frame is worth checking by hand where some joint's confidence is below this (the workbench marks it).
#: On the robustness suite's runs with the truth's model it marks 4 to 21 % of the frames, among them 18 to
#: 72 % of those with a joint more than 10 cm off (docs/accuracy.md, "Confidence"); 0.5 marks 24 to 57 %.
UNSURE_BELOW = 0.3


def unsure_frames(result, below: float = UNSURE_BELOW) -> np.ndarray:
    """The frames of ``result`` where some joint's confidence is below ``below`` (none without confidence)."""
    conf = getattr(result, "confidence", None)
    if conf is None or len(result) == 0:
        return np.zeros(0, int)
    conf = np.asarray(conf, dtype=float).reshape(len(result), -1)
    with np.errstate(invalid="ignore"):
        low = np.nanmin(np.where(np.isfinite(conf), conf, np.inf), axis=1) < below
    return np.unique(np.asarray(result.frames, int)[low])
