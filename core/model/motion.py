"""Procedural motion for demos and tests: a simple periodic walk of a body.

Not a gait model — a smooth, plausible, in-limit sequence of states that
exercises every major joint, made without any recorded data.
"""

from __future__ import annotations

import numpy as np

from core.model.body import Body

#: (dof name, amplitude in degrees, phase in cycles, offset in degrees)
_WALK = (
    ("hip_l.rx", 25.0, 0.0, 5.0),
    ("hip_r.rx", 25.0, 0.5, 5.0),
    ("knee_l.rx", 30.0, 0.2, -32.0),
    ("knee_r.rx", 30.0, 0.7, -32.0),
    ("ankle_l.rx", 10.0, 0.1, 0.0),
    ("ankle_r.rx", 10.0, 0.6, 0.0),
    ("shoulder_l.rx", 20.0, 0.5, 0.0),
    ("shoulder_r.rx", 20.0, 0.0, 0.0),
    ("elbow_l.rx", 10.0, 0.5, 20.0),
    ("elbow_r.rx", 10.0, 0.0, 20.0),
    ("thoracic.rz", 5.0, 0.0, 0.0),
    ("lumbar.ry", 3.0, 0.25, 0.0),
)


def synthetic_walk(
    body: Body, n_frames: int, fps: float = 30.0, speed: float = 1.2, cadence: float = 0.9
) -> np.ndarray:
    """States ``(n_frames, D)`` of a walk along +y at ``speed`` m/s, ``cadence`` strides/s.

    DOFs the walk names but the body lacks are skipped; every state is
    clipped into the body's limits.
    """
    if n_frames < 0 or fps <= 0:
        raise ValueError("n_frames must be >= 0 and fps > 0")
    t = np.arange(n_frames) / fps
    Q = np.repeat(body.rest_state()[None], n_frames, axis=0)
    phase = 2 * np.pi * cadence * t
    for name, amp, ph, off in _WALK:
        if name in body.dof_names:
            Q[:, body.dof(name)] = np.radians(off + amp * np.sin(phase - 2 * np.pi * ph))
    if "root.ty" in body.dof_names:
        Q[:, body.dof("root.ty")] = speed * t
    if "root.tz" in body.dof_names:  # the pelvis dips a little with the bent knees
        Q[:, body.dof("root.tz")] = -0.04 + 0.015 * np.cos(2 * phase)
    return body.clip(Q)
