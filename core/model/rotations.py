"""Rotations and rigid transforms, plain numpy.

Every rotation in wombat is composed yaw-pitch-roll (DIN 9300, thesis 4.3.1)::

    R = Rz(rz) @ Ry(ry) @ Rx(rx)

Angles are radians; the argument order is always ``(rx, ry, rz)``.
"""

from __future__ import annotations

import numpy as np


def euler_zyx(rx: float, ry: float, rz: float) -> np.ndarray:
    """Rotation matrix ``Rz(rz) @ Ry(ry) @ Rx(rx)``, shape (3, 3)."""
    cx, sx = np.cos(rx), np.sin(rx)
    cy, sy = np.cos(ry), np.sin(ry)
    cz, sz = np.cos(rz), np.sin(rz)
    return np.array(
        [
            [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [-sy, cy * sx, cy * cx],
        ]
    )


def euler_zyx_batch(angles: np.ndarray) -> np.ndarray:
    """Batched :func:`euler_zyx`: ``angles (..., 3)`` as (rx, ry, rz) -> ``(..., 3, 3)``."""
    angles = np.asarray(angles, dtype=float)
    rx, ry, rz = angles[..., 0], angles[..., 1], angles[..., 2]
    cx, sx = np.cos(rx), np.sin(rx)
    cy, sy = np.cos(ry), np.sin(ry)
    cz, sz = np.cos(rz), np.sin(rz)
    out = np.empty(angles.shape[:-1] + (3, 3))
    out[..., 0, 0] = cz * cy
    out[..., 0, 1] = cz * sy * sx - sz * cx
    out[..., 0, 2] = cz * sy * cx + sz * sx
    out[..., 1, 0] = sz * cy
    out[..., 1, 1] = sz * sy * sx + cz * cx
    out[..., 1, 2] = sz * sy * cx - cz * sx
    out[..., 2, 0] = -sy
    out[..., 2, 1] = cy * sx
    out[..., 2, 2] = cy * cx
    return out


def matrix_to_euler_zyx(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`euler_zyx`: (rx, ry, rz) with ry in [-pi/2, pi/2]."""
    R = np.asarray(R, dtype=float)
    ry = -np.arcsin(np.clip(R[2, 0], -1.0, 1.0))
    if abs(R[2, 0]) < 1.0 - 1e-12:
        rx = np.arctan2(R[2, 1], R[2, 2])
        rz = np.arctan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything into rz
        rx = 0.0
        rz = np.arctan2(-R[0, 1], R[1, 1])
    return np.array([rx, ry, rz])


def transform(translation, rotation) -> np.ndarray:
    """4x4 rigid transform: translate by ``translation``, rotate by (rx, ry, rz)."""
    T = np.eye(4)
    T[:3, :3] = euler_zyx(*rotation)
    T[:3, 3] = translation
    return T


def wrap_angle(a):
    """Map angles (radians) into [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def angle_difference(a, b):
    """Signed shortest difference ``a - b`` of two angles, in [-pi, pi) (thesis 4.3.3)."""
    return wrap_angle(np.asarray(a) - np.asarray(b))
