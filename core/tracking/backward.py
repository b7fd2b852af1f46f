"""Going back over the unsure frames of a finished run: tracked backwards from where the body is sure again.

A forward run that loses a limb in a fast strike finds it again, if at all, some
frames later; the frames between keep the lost pose. An offline run knows the
future: from the first frame after an unsure span where every joint is sure
again (the tracker's per-joint confidence, :meth:`core.tracking.tracker.Tracker.confidence`,
at least ``threshold``), the same filter tracks the span backwards, frame by
frame towards its start, and each frame keeps whichever estimate — forward or
backward — weighs more against that frame's voxels. Nothing else of the run
changes: the frames outside the spans, and the diagnostics of every frame, are
the forward run's.

:func:`unsure_spans` finds the spans, :func:`track_backwards` goes back over
them and returns the refined result with what it did in ``meta["backward"]``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

#: the confidence below which a frame is unsure (the workbench's timeline marks the same frames)
UNSURE_BELOW = 0.3
#: at most this many seconds before a sure frame are tracked back (a longer span: its last part only)
MAX_SPAN_S = 3.0


def unsure_spans(confidence, threshold: float = UNSURE_BELOW, max_frames: int | None = None) -> list[tuple[int, int]]:
    """``[(a, b), ...]``: the runs of frames (positions ``a`` to ``b - 1``) where some joint's confidence is
    below ``threshold``, each followed by a sure frame ``b`` (a span running to the run's end has no frame to
    start back from and is left out). ``max_frames``: a longer span keeps its last ``max_frames`` frames.
    Frames whose confidence is unknown (NaN) count as sure.
    """
    c = np.asarray(confidence, dtype=float)
    if c.ndim != 2:
        raise ValueError(f"confidence must be (T, J), got shape {c.shape}")
    unsure = np.any(c < threshold, axis=1)  # NaN compares False: unknown counts as sure
    spans, a = [], None
    for t, u in enumerate(unsure):
        if u and a is None:
            a = t
        elif not u and a is not None:
            spans.append((a if max_frames is None else max(a, t - int(max_frames)), t))
            a = None
    return spans


@dataclass(frozen=True)
class BackwardReport:
    """What :func:`track_backwards` did: the spans gone back over (positions in the run), the frames (frame
    numbers) whose estimate the backward pass replaced, its evaluations and seconds."""

    spans: list
    replaced: list
    evaluations: int
    seconds: float

    def to_dict(self) -> dict:
        return {
            "spans": [[int(a), int(b)] for a, b in self.spans],
            "replaced": [int(f) for f in self.replaced],
            "evaluations": int(self.evaluations),
            "seconds": round(float(self.seconds), 3),
        }


def track_backwards(
    result,
    frames,
    body,
    params,
    threshold: float = UNSURE_BELOW,
    max_span_s: float = MAX_SPAN_S,
):
    """The run ``result`` with its unsure spans tracked backwards: ``(refined TrackResult, BackwardReport)``.

    ``frames``: the run's volume sequence (``frame(k)``; its ``voxel_size`` and ``fps`` if it has them, else
    the first frame's voxel size and the run's frame rate); ``body`` and
    ``params``: the run's own model and :class:`~core.tracking.params.FilterParams`. Each span is tracked by
    a fresh :class:`~core.tracking.tracker.Tracker` from the sure frame after it (its state, with the frame
    after that as the motion prior's previous state), with the run's limb-recovery and confidence references
    and a random stream of its own (the run's seed and the span's first frame), so the pass is repeatable.
    Replaced frames get the backward estimate's state, points, weight and confidence; their evaluations and
    seconds add the backward pass's.
    """
    import time

    from core.tracking.tracker import CONFIDENCE_WINDOW, Tracker

    if not 0.0 < threshold <= 1.0:
        raise ValueError(f"threshold must be in (0, 1], got {threshold!r}")
    if not (np.isfinite(max_span_s) and max_span_s > 0):
        raise ValueError(f"max_span_s must be a positive number of seconds, got {max_span_s!r}")
    t0 = time.perf_counter()
    fps = float(getattr(frames, "fps", result.fps))
    voxel = getattr(frames, "voxel_size", None)
    voxel = float(frames.frame(int(result.frames[0])).voxel_size if voxel is None else voxel) if len(result) else 0.0
    spans = unsure_spans(result.confidence, threshold, max(1, int(round(max_span_s * fps))))
    states, points = np.array(result.states, float), np.array(result.points, float)
    weights, confidence = np.array(result.weights, float), np.array(result.confidence, float)
    evaluations, seconds = np.array(result.evaluations), np.array(result.seconds, float)
    replaced, total_evals = [], 0
    ref_conf = result.meta.get("confidence_reference")
    seed = int(params.annealing.seed)
    for a, b in spans:
        tracker = Tracker(body, voxel, params, fps=fps)
        tracker.rng = np.random.default_rng([seed, int(result.frames[a]), 1])
        tracker.reference_shares = dict(result.meta.get("recovery_reference", {}))
        tracker.confidence_reference = None if ref_conf is None else np.asarray(ref_conf, float)
        tracker.recent_weights = [float(w) for w in weights[b : b + CONFIDENCE_WINDOW]]
        back = tracker.run(
            frames,
            states[b],
            indices=[int(result.frames[t]) for t in range(b - 1, a - 1, -1)],
            before=states[b + 1] if b + 1 < len(states) else None,
        )
        for t, r in zip(range(b - 1, a - 1, -1), back):
            total_evals += int(r.evaluations)
            evaluations[t] += int(r.evaluations)
            seconds[t] += float(r.seconds)
            if r.weight > weights[t]:
                states[t], points[t], weights[t] = r.state, r.points, r.weight
                if r.confidence is not None:
                    confidence[t] = r.confidence
                replaced.append(int(result.frames[t]))
    report = BackwardReport(spans, sorted(replaced), total_evals, time.perf_counter() - t0)
    meta = dict(result.meta)
    meta["backward"] = report.to_dict() | {"threshold": float(threshold), "max_span_s": float(max_span_s)}
    refined = replace(
        result,
        states=states,
        points=points,
        weights=weights,
        confidence=confidence,
        evaluations=evaluations,
        seconds=seconds,
        meta=meta,
    )
    return refined, report
