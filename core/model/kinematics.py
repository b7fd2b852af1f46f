"""Forward kinematics: states -> segment world transforms and evaluation points.

``T_world[s] = T_world[parent[s]] · Anchor[s] · Trans(tx, ty, tz) · Rz(rz)·Ry(ry)·Rx(rx)``

Verbs over ``(body, state)``; results go into arrays the caller may own:

>>> from core.model.default import default_body
>>> body = default_body()
>>> T, P = forward_kinematics(body, body.rest_state())
>>> T.shape, P.shape
((18, 4, 4), (15, 3))
"""

from __future__ import annotations

import numpy as np

from core.errors import StateError
from core.model import _kernels
from core.model.body import Body
from core.model.rotations import euler_zyx_batch


def _out(arr, shape, what):
    if arr is None:
        return np.empty(shape)
    if arr.shape != shape or arr.dtype != np.float64 or not arr.flags.c_contiguous or not arr.flags.writeable:
        raise StateError(
            f"{what} must be a writeable C-contiguous float64 array of shape {shape}, got {arr.dtype} {arr.shape}"
        )
    return arr


#: batches smaller than this are posed on the calling thread (no thread wake-ups)
SERIAL_BELOW = 64


def forward_kinematics_batch(body: Body, states, out_T=None, out_P=None, *, anchor_t=None, point_local=None):
    """Pose a batch of states.

    Parameters
    ----------
    body : Body
    states : (N, D) array_like
        One state vector per row.
    out_T : (N, S, 4, 4) float64 ndarray, optional
        Receives the segment world transforms.
    out_P : (N, J, 3) float64 ndarray, optional
        Receives the evaluation points, metres.
    anchor_t, point_local : ndarray, optional
        Replace the body's anchor translations (S, 3) / point positions (J, 3)
        — used when fitting segment lengths (:mod:`core.model.adapt`).

    Returns
    -------
    T : (N, S, 4, 4) ndarray
    P : (N, J, 3) ndarray
    """
    q = np.ascontiguousarray(body.check_state(states, batch=True))
    N = q.shape[0]
    T = _out(out_T, (N, body.n_segments, 4, 4), "out_T")
    P = _out(out_P, (N, body.n_points, 3), "out_P")
    at = body.anchor_t if anchor_t is None else np.ascontiguousarray(anchor_t, dtype=np.float64)
    pl = body.point_local if point_local is None else np.ascontiguousarray(point_local, dtype=np.float64)
    if at.shape != body.anchor_t.shape or pl.shape != body.point_local.shape:
        raise StateError("anchor_t / point_local do not match the body's shapes")
    kernel = _kernels.fk_serial if N < SERIAL_BELOW else _kernels.fk_batch
    kernel(q, body.parents, body.anchor_R, at, body.dof_index, body.dof_fixed, body.point_segment, pl, T, P)
    return T, P


def forward_kinematics(body: Body, state):
    """Pose one state: ``T (S, 4, 4)``, ``P (J, 3)``."""
    q = body.check_state(state)
    T, P = forward_kinematics_batch(body, q[None, :])
    return T[0], P[0]


def eval_points(body: Body, state) -> np.ndarray:
    """World positions ``(J, 3)`` of the evaluation points for one state."""
    return forward_kinematics(body, state)[1]


def forward_kinematics_numpy(body: Body, states, anchor_t=None, point_local=None):
    """Plain-numpy twin of :func:`forward_kinematics_batch` (the reference)."""
    q = body.check_state(states, batch=True)
    N, S = q.shape[0], body.n_segments
    at = body.anchor_t if anchor_t is None else np.asarray(anchor_t, dtype=float)
    pl = body.point_local if point_local is None else np.asarray(point_local, dtype=float)
    values = np.broadcast_to(body.dof_fixed, (N, S, 6)).copy()
    free = body.dof_index >= 0
    seg, ax = np.nonzero(free)
    values[:, seg, ax] = q[:, body.dof_index[seg, ax]]
    Rj = euler_zyx_batch(values[..., 3:])  # (N, S, 3, 3)
    Rl = np.einsum("sij,nsjk->nsik", body.anchor_R, Rj)
    tl = at[None] + np.einsum("sij,nsj->nsi", body.anchor_R, values[..., :3])
    T = np.zeros((N, S, 4, 4))
    T[..., 3, 3] = 1.0
    for s in range(S):
        p = body.parents[s]
        if p < 0:
            T[:, s, :3, :3] = Rl[:, s]
            T[:, s, :3, 3] = tl[:, s]
        else:
            T[:, s, :3, :3] = T[:, p, :3, :3] @ Rl[:, s]
            T[:, s, :3, 3] = np.einsum("nij,nj->ni", T[:, p, :3, :3], tl[:, s]) + T[:, p, :3, 3]
    Ts = T[:, body.point_segment]  # (N, J, 4, 4)
    P = np.einsum("njik,jk->nji", Ts[..., :3, :3], pl) + Ts[..., :3, 3]
    return T, P
