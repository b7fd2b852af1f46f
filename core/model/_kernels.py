"""numba kernels of the body model. Arrays and scalars only; called through
:mod:`core.model.kinematics`, which validates the inputs. Each kernel has a
plain-numpy twin there, and a test compares the two."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _pose_segment(qn, s, dof_index, dof_fixed, anchor_R, anchor_t, Rl, tl):
    """Local transform of segment ``s`` (anchor, then joint) into Rl (3,3), tl (3,)."""
    v = np.empty(6)
    for k in range(6):
        i = dof_index[s, k]
        v[k] = qn[i] if i >= 0 else dof_fixed[s, k]
    cx, sx = np.cos(v[3]), np.sin(v[3])
    cy, sy = np.cos(v[4]), np.sin(v[4])
    cz, sz = np.cos(v[5]), np.sin(v[5])
    # joint rotation Rz Ry Rx
    j00 = cz * cy
    j01 = cz * sy * sx - sz * cx
    j02 = cz * sy * cx + sz * sx
    j10 = sz * cy
    j11 = sz * sy * sx + cz * cx
    j12 = sz * sy * cx - cz * sx
    j20 = -sy
    j21 = cy * sx
    j22 = cy * cx
    for r in range(3):
        a0 = anchor_R[s, r, 0]
        a1 = anchor_R[s, r, 1]
        a2 = anchor_R[s, r, 2]
        Rl[r, 0] = a0 * j00 + a1 * j10 + a2 * j20
        Rl[r, 1] = a0 * j01 + a1 * j11 + a2 * j21
        Rl[r, 2] = a0 * j02 + a1 * j12 + a2 * j22
        tl[r] = anchor_t[s, r] + a0 * v[0] + a1 * v[1] + a2 * v[2]


@njit(cache=True, inline="always")
def _fk_row(n, q, parents, anchor_R, anchor_t, dof_index, dof_fixed, point_segment, point_local, out_T, out_P):
    """Forward kinematics of row ``n`` of ``q`` into ``out_T[n]``, ``out_P[n]``."""
    S = parents.shape[0]
    J = point_segment.shape[0]
    Rl = np.empty((3, 3))
    tl = np.empty(3)
    for s in range(S):
        _pose_segment(q[n], s, dof_index, dof_fixed, anchor_R, anchor_t, Rl, tl)
        p = parents[s]
        T = out_T[n, s]
        if p < 0:
            for r in range(3):
                for c in range(3):
                    T[r, c] = Rl[r, c]
                T[r, 3] = tl[r]
        else:
            P = out_T[n, p]
            for r in range(3):
                p0 = P[r, 0]
                p1 = P[r, 1]
                p2 = P[r, 2]
                for c in range(3):
                    T[r, c] = p0 * Rl[0, c] + p1 * Rl[1, c] + p2 * Rl[2, c]
                T[r, 3] = p0 * tl[0] + p1 * tl[1] + p2 * tl[2] + P[r, 3]
        T[3, 0] = 0.0
        T[3, 1] = 0.0
        T[3, 2] = 0.0
        T[3, 3] = 1.0
    for j in range(J):
        T = out_T[n, point_segment[j]]
        x = point_local[j, 0]
        y = point_local[j, 1]
        z = point_local[j, 2]
        for r in range(3):
            out_P[n, j, r] = T[r, 0] * x + T[r, 1] * y + T[r, 2] * z + T[r, 3]


@njit(parallel=True, cache=True, nogil=True)
def fk_batch(q, parents, anchor_R, anchor_t, dof_index, dof_fixed, point_segment, point_local, out_T, out_P):
    """Batched forward kinematics, parallel over the rows.

    q (N, D); writes segment world transforms out_T (N, S, 4, 4) and
    evaluation points out_P (N, J, 3).
    """
    for n in prange(q.shape[0]):
        _fk_row(n, q, parents, anchor_R, anchor_t, dof_index, dof_fixed, point_segment, point_local, out_T, out_P)


@njit(cache=True, nogil=True)
def fk_serial(q, parents, anchor_R, anchor_t, dof_index, dof_fixed, point_segment, point_local, out_T, out_P):
    """:func:`fk_batch` on the calling thread: for small batches (inverse kinematics' Jacobians),
    where waking the worker threads costs more than the work, above all on a busy machine."""
    for n in range(q.shape[0]):
        _fk_row(n, q, parents, anchor_R, anchor_t, dof_index, dof_fixed, point_segment, point_local, out_T, out_P)
