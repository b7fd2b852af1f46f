"""Joint angles against the truth's inverse kinematics on the same model.

The truth's joint positions are posed on the tracker's own body by
:func:`core.model.ik.solve_ik`, frame after frame, each warm-started from the
frame before (as the workbench's background IK does: a warm fit further than
:data:`core.model.ik.WARM_ACCEPT` from the truth is solved again cold,
:func:`core.model.ik.solve_ik_warm`). The tracked states are
then compared with those states per DOF: rotations in degrees (circular DOFs
the shorter way round, :meth:`Body.difference`), translations in centimetres.

A DOF that moves no evaluation point is not determined by the truth's joints:
its IK value is whatever the solver left. In each frame, a rotation DOF whose
step of one degree moves no evaluation point by :data:`DETERMINED_MM` or more
at the truth's pose (a translation: a step of one centimetre), is left out of
that frame's comparison: in the default model the wrists' and ankles'
rotations always, and e.g. the neck's twist while the head point sits on its
axis. ``frames`` per DOF says how many frames were compared; a DOF compared in
none is marked ``determined: False``. The IK fit's own residual is reported
too: an angle error is no smaller than what the truth's joints allow the model.
"""

from __future__ import annotations

import time

import numpy as np


#: millimetres a step of one degree (one centimetre) must move some evaluation point for the DOF to count
DETERMINED_MM = 1.0

#: DOFs listed first (the flexions of knees, hips and elbows in the default model)
FLEXION = ("knee_l.rx", "knee_r.rx", "hip_l.rx", "hip_r.rx", "elbow_l.rx", "elbow_r.rx")


def truth_states(body, joints):
    """The IK states of the truth's joints, frame by frame, warm-started from the frame before.

    Parameters
    ----------
    body : Body
    joints : (T, J, 3) array_like
        The truth's joints; a frame with an unknown joint is skipped (NaN state).

    Returns
    -------
    states : (T, D) ndarray
        NaN rows for skipped frames.
    errors : (T, J) ndarray
        The fit's distance from each truth joint, metres (NaN for skipped frames).
    """
    from core.model.ik import solve_ik_warm

    joints = np.asarray(joints, dtype=float)
    states = np.full((len(joints), body.n_dofs), np.nan)
    errors = np.full(joints.shape[:2], np.nan)
    previous = None
    for k, target in enumerate(joints):
        if not np.isfinite(target).all():
            previous = None
            continue
        fit = solve_ik_warm(body, target, previous)
        states[k], errors[k] = fit.state, fit.errors
        previous = fit.state
    return states, errors


def determined(body, states) -> np.ndarray:
    """``(T, D)`` bool: the DOFs a step of one degree (one centimetre) moves some evaluation point
    by :data:`DETERMINED_MM` or more, at each of ``states (T, D)`` (False for NaN states)."""
    from core.model.kinematics import forward_kinematics_batch

    states = np.asarray(states, dtype=float)
    out = np.zeros(states.shape, bool)
    step = np.where(body.is_rotation(), np.radians(1.0), 0.01)
    D = body.n_dofs
    for k, q in enumerate(states):
        if not np.isfinite(q).all():
            continue
        batch = np.repeat(q[None], D + 1, axis=0)
        batch[np.arange(1, D + 1), np.arange(D)] += step
        _, P = forward_kinematics_batch(body, batch)
        out[k] = np.linalg.norm(P[1:] - P[0], axis=2).max(axis=1) >= DETERMINED_MM / 1000.0
    return out


def dof_order(body) -> list[int]:
    """DOF indices: :data:`FLEXION` first (those the body has), then the others in the body's order."""
    first = [body.dof_names.index(n) for n in FLEXION if n in body.dof_names]
    return first + [i for i in range(body.n_dofs) if i not in first]


def _abs_stats(x, scale: float) -> dict:
    x = np.abs(np.asarray(x, dtype=float))
    x = x[np.isfinite(x)] * scale
    if x.size == 0:
        return {"mae": None, "rms": None, "max": None}
    return {
        "mae": round(float(x.mean()), 3),
        "rms": round(float(np.sqrt(np.mean(x**2))), 3),
        "max": round(float(x.max()), 3),
    }


def angle_errors(body, states, joints) -> dict:
    """The tracked ``states (T, D)`` against the IK of the truth's ``joints (T, J, 3)``.

    Returns
    -------
    dict
        ``per_dof``: name -> ``mae``, ``rms``, ``max`` (degrees for rotations,
        centimetres for translations), ``unit`` and ``determined``, in
        :func:`dof_order`; ``rotations_deg``: ``mae``/``rms``/``max`` over the
        determined rotations; ``translations_cm``: the same over the
        translations (the root's); ``frames`` per DOF: the frames it was
        compared in (determined there); ``ik_error_cm``: ``mean``/``max`` of the
        truth fit's point error; ``frames``: frames compared; ``seconds``: the
        time the IK took.
    """
    states = np.asarray(states, dtype=float)
    joints = np.asarray(joints, dtype=float)
    if states.shape != (len(joints), body.n_dofs):
        raise ValueError(f"states {states.shape} and joints {joints.shape} must cover the same frames")
    start = time.perf_counter()
    ik, ik_err = truth_states(body, joints)
    seconds = time.perf_counter() - start
    ok = np.isfinite(ik).all(axis=1)
    diff = np.full_like(states, np.nan)
    if ok.any():
        diff[ok] = body.difference(states[ok], ik[ok])
    rot = body.is_rotation()
    det = determined(body, ik)
    diff[~det] = np.nan
    per_dof = {}
    for i in dof_order(body):
        scale, unit = (np.degrees(1.0), "deg") if rot[i] else (100.0, "cm")
        per_dof[body.dof_names[i]] = {
            **_abs_stats(diff[:, i], scale),
            "unit": unit,
            "frames": int(det[:, i].sum()),
            "determined": bool(det[:, i].any()),
        }
    finite_err = ik_err[np.isfinite(ik_err)] * 100.0
    return {
        "per_dof": per_dof,
        "rotations_deg": _abs_stats(diff[:, rot], np.degrees(1.0)),
        "translations_cm": _abs_stats(diff[:, ~rot], 100.0),
        "ik_error_cm": {
            "mean": round(float(finite_err.mean()), 3) if finite_err.size else None,
            "max": round(float(finite_err.max()), 3) if finite_err.size else None,
        },
        "frames": int(ok.sum()),
        "seconds": round(seconds, 3),
    }
