"""The evaluation protocol of a tracking run against truth: three errors per joint, joint angles, lost seconds.

A model's evaluation points and a marker set's joints are different
definitions (the model's thorax point is not the midpoint of two markers), so
beside the *raw* error this reports two that take definition apart from
tracking:

``raw``
    The distance between the tracked and the true joint, as
    :func:`core.evaluate.joints.error_table` measures it, over every frame.
``corrected``
    After one constant offset per joint, expressed in the frame of the model
    segment that carries the evaluation point (``body.point_segment``). The
    offset is fitted on a calibration window (the run's first
    ``calibration_s`` seconds: frames ``f`` with ``f - f0 < calibration_s *
    fps``) as the mean of ``R_seg^T (truth - estimate)``, ``R_seg`` the
    segment's world rotation by forward kinematics of the tracked states, then
    frozen and applied to the frames after the window (``estimate + R_seg @
    offset``); the window is left out of the score. A definition difference
    moves with its segment and vanishes here; tracking error does not.
``aligned``
    After a rigid alignment (Kabsch: rotation and translation, no scale) of
    the tracked points onto the truth in each frame (frames with at least
    three known joints): the error of the pose's shape, whatever its place.

Each comes as mean, median, p95 and max in centimetres, per joint and overall.
Frames where a truth joint is unknown (NaN) are skipped for that joint.
:func:`evaluate_run` gathers them with the joint angles
(:mod:`core.evaluate.angles`) and the lost joints (:mod:`core.evaluate.lost`)
into one report of stable keys; :func:`format_report` prints it. When the
result carries the tracker's per-joint confidence, ``confidence`` scores it
against the raw error (:func:`core.evaluate.confidence.score_confidence`).
"""

from __future__ import annotations

import numpy as np

from core.evaluate.confidence import format_confidence, score_confidence
from core.evaluate.joints import _stats_cm, joint_errors
from core.evaluate.lost import lost_summary

#: the report's keys, in order
REPORT_KEYS = ("frames", "fps", "calibration", "raw", "corrected", "aligned", "angles", "lost", "confidence", "notes")

CONFIDENCE_NOTE = "the result holds no per-joint confidence (tracked before it was recorded): nothing to score"


def segment_rotations(body, states) -> np.ndarray:
    """``(T, J, 3, 3)``: the world rotation of the segment carrying each evaluation point, per state."""
    from core.model.kinematics import forward_kinematics_numpy

    T, _ = forward_kinematics_numpy(body, np.asarray(states, dtype=float))
    return T[:, body.point_segment, :3, :3]


def calibration_window(frames, fps: float, calibration_s: float) -> np.ndarray:
    """``(T,)`` bool: the run's frames within its first ``calibration_s`` seconds (``f - f0 < s * fps``)."""
    frames = np.asarray(frames)
    if not (np.isfinite(calibration_s) and calibration_s >= 0):
        raise ValueError(f"the calibration window must be a non-negative number of seconds, got {calibration_s}")
    if len(frames) == 0:
        return np.zeros(0, bool)
    return (frames - frames[0]) < calibration_s * fps - 1e-9


def fit_offsets(estimate, truth, rotations, window) -> np.ndarray:
    """``(J, 3)``: the mean of ``R^T (truth - estimate)`` over the window's frames (NaN: no known truth there)."""
    d = np.asarray(truth, float)[window] - np.asarray(estimate, float)[window]
    local = np.einsum("tjki,tjk->tji", np.asarray(rotations)[window], d)  # R^T d
    known = np.isfinite(local).all(axis=2)
    n = known.sum(axis=0)
    total = np.where(known[..., None], local, 0.0).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n[:, None] > 0, total / np.maximum(n, 1)[:, None], np.nan)


def apply_offsets(estimate, rotations, offsets) -> np.ndarray:
    """``estimate + R @ offset`` per frame and joint."""
    return np.asarray(estimate, float) + np.einsum("tjik,jk->tji", np.asarray(rotations), np.asarray(offsets))


def aligned_estimate(estimate, truth) -> np.ndarray:
    """The estimate moved rigidly onto the truth in each frame (Kabsch, no scale; NaN with < 3 known joints)."""
    from core.model.ik import kabsch

    est = np.asarray(estimate, float)
    tru = np.asarray(truth, float)
    out = np.full_like(est, np.nan)
    for k in range(len(est)):
        valid = np.isfinite(tru[k]).all(axis=1) & np.isfinite(est[k]).all(axis=1)
        if valid.sum() < 3:
            continue
        R, t = kabsch(est[k][valid], tru[k][valid])
        out[k] = est[k] @ R.T + t
    return out


def error_summary(errors, names) -> dict:
    """``per_joint`` (name -> mean/median/p95/max cm), ``overall`` (the same over all), ``frames`` scored."""
    err = np.asarray(errors, float)
    return {
        "per_joint": {str(n): _stats_cm(err[:, j]) for j, n in enumerate(names)},
        "overall": _stats_cm(err),
        "frames": int(np.isfinite(err).any(axis=1).sum()) if err.size else 0,
    }


def _check(result, truth, body, source: str):
    truth = np.asarray(truth, dtype=float)
    n_points = result.points.shape[1] if result.points.ndim == 3 else -1
    if truth.ndim != 3 or truth.shape[2] != 3:
        raise ValueError(f"{source}: the truth's joints must be (frames, joints, 3), found {truth.shape}")
    if truth.shape[1] != n_points or n_points != body.n_points:
        raise ValueError(
            f"{source}: the truth has {truth.shape[1]} joints, the result {n_points}, the model {body.n_points}"
        )
    if result.states.shape[1:] != (body.n_dofs,):
        raise ValueError(f"the result's states have {result.states.shape[1]} DOFs, the model {body.n_dofs}")
    if len(result) == 0:
        raise ValueError("the result has no frames to evaluate")
    last = int(result.frames.max())
    if last >= len(truth) or int(result.frames.min()) < 0:
        raise ValueError(f"{source}: the truth has {len(truth)} frames, the result reaches frame {last}")
    return truth[np.asarray(result.frames)]


def evaluate_run(
    result, truth_positions, body, fps: float, calibration_s: float = 1.0, angles: bool = True, source: str = "truth"
) -> dict:
    """The evaluation report of a run: raw, corrected and aligned errors, joint angles, lost joints.

    Parameters
    ----------
    result : TrackResult
        Its ``frames``, ``states`` and ``points``.
    truth_positions : (N, J, 3) array_like
        The truth's joints over the whole sequence (indexed by the result's frame numbers), metres.
    body : Body
        The model the run tracked with (its evaluation points are the truth's joints).
    fps : float
        Frames per second of the sequence.
    calibration_s : float
        Seconds at the run's start on which the offsets are fitted (left out of ``corrected``).
    angles : bool
        Compare joint angles (the truth's IK: tens of milliseconds a frame); ``False``: ``angles`` is ``None``.
    source : str
        What the truth is called in messages (its file).

    Returns
    -------
    dict
        The keys :data:`REPORT_KEYS`: ``frames`` (the run's count), ``fps``,
        ``calibration`` (``seconds``, ``frames`` in the window, ``first``/``last``
        frame numbers of the window), ``raw``/``corrected``/``aligned``
        (:func:`error_summary`; ``corrected`` also ``offsets_cm`` and
        ``offset_length_cm`` per joint, ``segments`` carrying them and
        ``raw_overall``: the raw error over the same frames),
        ``angles`` (:func:`core.evaluate.angles.angle_errors` or ``None``),
        ``lost`` (:func:`core.evaluate.lost.lost_summary` of the raw errors),
        ``confidence`` (:func:`core.evaluate.confidence.score_confidence` of the
        result's ``confidence`` against the raw error; ``None`` when the result
        has none) and ``notes``.
    """
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps}")
    truth = _check(result, truth_positions, body, source)
    names = list(body.point_names)
    est = np.asarray(result.points, float)
    frames = np.asarray(result.frames)
    notes = {}

    raw = joint_errors(est, truth)
    R = segment_rotations(body, result.states)
    window = calibration_window(frames, fps, calibration_s)
    offsets = fit_offsets(est, truth, R, window) if window.any() else np.full((len(names), 3), np.nan)
    after = ~window
    corrected_err = np.full_like(raw, np.nan)
    if after.any():
        corrected_err[after] = joint_errors(apply_offsets(est[after], R[after], np.nan_to_num(offsets)), truth[after])
        corrected_err[:, ~np.isfinite(offsets).all(axis=1)] = np.nan
    if not window.any():
        notes["corrected"] = "no frame in the calibration window: no offsets fitted"
    elif not after.any():
        notes["corrected"] = "the calibration window holds every frame of the run: nothing left to score"
    corrected = error_summary(corrected_err, names)
    raw_same = np.where(np.isfinite(corrected_err), raw, np.nan)
    corrected.update(
        {
            "offsets_cm": {
                n: None if not np.isfinite(o).all() else [round(float(v) * 100.0, 3) for v in o]
                for n, o in zip(names, offsets)
            },
            "offset_length_cm": {
                n: None if not np.isfinite(o).all() else round(float(np.linalg.norm(o)) * 100.0, 3)
                for n, o in zip(names, offsets)
            },
            "segments": {n: body.segments[int(s)].name for n, s in zip(names, body.point_segment)},
            "raw_overall": _stats_cm(raw_same),
        }
    )
    aligned = error_summary(joint_errors(aligned_estimate(est, truth), truth), names)
    conf = getattr(result, "confidence", None)
    confidence = None if conf is None or np.shape(conf) != raw.shape else score_confidence(conf, raw)
    if confidence is None:
        notes["confidence"] = CONFIDENCE_NOTE
    elif confidence["note"] is not None:
        notes["confidence"] = confidence["note"]

    angle_report = None
    if angles:
        from core.evaluate.angles import angle_errors

        angle_report = angle_errors(body, result.states, truth)
    else:
        notes["angles"] = "not compared (angles=False)"

    return {
        "frames": int(len(frames)),
        "fps": fps,
        "calibration": {
            "seconds": float(calibration_s),
            "frames": int(window.sum()),
            "first": int(frames[window][0]) if window.any() else None,
            "last": int(frames[window][-1]) if window.any() else None,
        },
        "raw": error_summary(raw, names),
        "corrected": corrected,
        "aligned": aligned,
        "angles": angle_report,
        "lost": lost_summary(raw, fps, names, frames=frames),
        "confidence": confidence,
        "notes": notes,
    }


def _cm(v) -> str:
    return f"{v:8.2f}" if v is not None else f"{'-':>8}"


def format_report(report: dict, top: int = 8) -> str:
    """A short table: per joint the raw, corrected and aligned mean (cm) and the seconds lost; overall; angles."""
    names = list(report["raw"]["per_joint"])
    cal = report["calibration"]
    lines = [f"{'joint':<12}{'mean raw':>9}{'corr.':>8}{'aligned':>8}{'lost s':>8}   (cm; offset cm)"]
    lost = report["lost"]["per_joint"]
    for n in names:
        off = report["corrected"]["offset_length_cm"].get(n)
        lines.append(
            f"{n:<12} {_cm(report['raw']['per_joint'][n]['mean'])}{_cm(report['corrected']['per_joint'][n]['mean'])}"
            f"{_cm(report['aligned']['per_joint'][n]['mean'])}{lost[n]['seconds']:8.2f}"
            + (f"   {off:.1f}" if off is not None else "")
        )
    total = report["lost"]["seconds_lost"]
    lines.append(
        f"{'all':<12} {_cm(report['raw']['overall']['mean'])}{_cm(report['corrected']['overall']['mean'])}"
        f"{_cm(report['aligned']['overall']['mean'])}{total:8.2f}"
    )
    for key in ("raw", "corrected", "aligned"):
        s = report[key]["overall"]
        if s["mean"] is not None:
            lines.append(
                f"  {key:<10} median {s['median']:.2f}  p95 {s['p95']:.2f}  max {s['max']:.2f} cm"
                f" over {report[key]['frames']} frames"
            )
    lines.append(
        f"calibration: the first {cal['seconds']:g} s ({cal['frames']} frames) fits the offsets and is not scored"
        " in 'corr.'"
    )
    lo = report["lost"]
    lines.append(
        f"lost: {lo['frames_lost']} of {report['frames']} frames ({lo['seconds_lost']:.2f} s; a joint over "
        f"{lo['threshold_cm']:g} cm for more than {lo['seconds']:.3g} s)"
    )
    ang = report["angles"]
    if ang is not None:
        r, t = ang["rotations_deg"], ang["translations_cm"]
        if r["mae"] is not None:
            moved = f"root translation {t['mae']:.1f} cm; " if t["mae"] is not None else ""
            lines.append(
                f"angles over {ang['frames']} frames: {r['mae']:.1f} deg mean absolute, {r['rms']:.1f} RMS; "
                f"{moved}truth IK fit {ang['ik_error_cm']['mean']:.2f} cm"
            )
            dofs = [(k, v) for k, v in ang["per_dof"].items() if v["unit"] == "deg" and v["determined"]]
            for k, v in dofs[:top]:
                lines.append(f"  {k:<14}{v['mae']:7.1f}{v['rms']:7.1f}  deg (mean abs, RMS)")
    if report.get("confidence") is None:
        lines.append(f"confidence: {report['notes'].get('confidence', 'none')}")
    else:
        lines.append(format_confidence(report["confidence"]))
    return "\n".join(lines)


def spread(reports) -> dict:
    """Mean, min and max over runs of each overall figure (cm, s, deg): name -> ``mean``/``min``/``max``/``runs``."""
    figures: dict[str, list[float]] = {}

    def add(name, v):
        if v is not None:
            figures.setdefault(name, []).append(float(v))

    for r in reports:
        for key in ("raw", "corrected", "aligned"):
            for stat, v in r[key]["overall"].items():
                add(f"{key}.{stat}_cm", v)
        add("lost.seconds", r["lost"]["seconds_lost"])
        if r["angles"] is not None:
            add("angles.mae_deg", r["angles"]["rotations_deg"]["mae"])
            add("angles.rms_deg", r["angles"]["rotations_deg"]["rms"])
            add("angles.translation_mae_cm", r["angles"]["translations_cm"]["mae"])
        if r.get("confidence") is not None:
            add("confidence.auc", r["confidence"]["auc"])
    return {
        k: {"mean": round(float(np.mean(v)), 3), "min": round(min(v), 3), "max": round(max(v), 3), "runs": len(v)}
        for k, v in figures.items()
    }


def format_spread(spread_table: dict) -> str:
    """The spread over runs as a table."""
    lines = [f"{'over runs':<26}{'mean':>8}{'min':>8}{'max':>8}{'runs':>6}"]
    for k, v in spread_table.items():
        lines.append(f"{k:<26}{v['mean']:8.2f}{v['min']:8.2f}{v['max']:8.2f}{v['runs']:6d}")
    return "\n".join(lines)
