"""Inverse kinematics (thesis 2.1.2): the state whose evaluation points best match
given positions, within the joint limits.

Bounded non-linear least squares on ``w_j · (P_j(q) - target_j)``: a
projected Levenberg-Marquardt (:func:`least_squares_bounded`) with a
finite-difference Jacobian computed in one batched forward-kinematics call.
(scipy's bounded ``trf`` solver was tried first: with the many DOFs that move
no point — wrists, ankles — its Jacobian is rank deficient and it needed
hundreds of evaluations to reach a millimetre where this takes ten.) The start is the rest pose moved rigidly
onto the targets (Kabsch); if the fit stays above ``tol`` it restarts from
random in-limit poses and keeps the best.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.errors import StateError
from core.model.body import Body
from core.model.kinematics import forward_kinematics_batch
from core.model.rotations import euler_zyx, matrix_to_euler_zyx


@dataclass(frozen=True)
class IKResult:
    """Result of :func:`solve_ik`.

    Attributes
    ----------
    state : (D,) ndarray
        Within the joint limits; circular DOFs wrapped.
    errors : (J,) ndarray
        Distance of each evaluation point from its target, metres (NaN where
        the target was missing).
    restarts : int
        How many random restarts were needed.
    """

    state: np.ndarray
    errors: np.ndarray
    restarts: int

    @property
    def max_error(self) -> float:
        return float(np.nanmax(self.errors))

    @property
    def rms_error(self) -> float:
        return float(np.sqrt(np.nanmean(self.errors**2)))


def kabsch(src: np.ndarray, dst: np.ndarray):
    """Rotation ``R`` and translation ``t`` minimising ``|R·src + t - dst|`` over rows."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    H = (src - cs).T @ (dst - cd)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, cd - R @ cs


def _depth(body: Body, s: int) -> int:
    d = 0
    while s > 0:
        s = int(body.parents[s])
        d += 1
    return d


def root_from_points(body: Body, state, targets, valid) -> np.ndarray:
    """``state`` with the root DOFs set so that its points align rigidly with ``targets``.

    Only points decided within three segments of the root take part (for the
    default model: pelvis, hips, thorax, head and shoulders — the trunk), so
    that limbs far from their rest pose do not tilt the alignment; all valid
    points are used when fewer than three trunk points are valid.
    """
    q = np.array(state, dtype=float)
    root = body.dof_segment == 0
    _, P = forward_kinematics_batch(body, q[None])
    trunk = (
        np.array([0 <= (d := deepest_segment(body, j)) and _depth(body, d) <= 3 for j in range(body.n_points)]) & valid
    )
    if trunk.sum() >= 3:
        valid = trunk
    if valid.sum() < 3:
        return q
    Rk, tk = kabsch(P[0][valid], targets[valid])
    # current root world transform: A · Trans(t) · R(q); the new one is Kabsch · current
    values = body.dof_fixed[0].copy()
    values[body.dof_axis[root]] = q[root]
    A_R, A_t = body.anchor_R[0], body.anchor_t[0]
    R_cur = A_R @ euler_zyx(*values[3:])
    t_cur = A_t + A_R @ values[:3]
    R_new = Rk @ R_cur
    t_new = Rk @ t_cur + tk
    rot = matrix_to_euler_zyx(A_R.T @ R_new)
    trans = A_R.T @ (t_new - A_t)
    new = np.concatenate([trans, rot])
    for k in range(6):
        i = body.dof_index[0, k]
        if i >= 0:
            q[i] = new[k]
    return body.clip(q)


def _bounds(body: Body):
    lo = np.where(body.circular, -np.inf, body.lower)
    hi = np.where(body.circular, np.inf, body.upper)
    return lo, hi


def deepest_segment(body: Body, point: int) -> int:
    """The deepest segment whose DOFs move evaluation point ``point`` (-1 if none).

    A point at the origin of a segment's joint is not moved by that joint's
    rotations, so e.g. the elbow point (origin of the forearm) is decided by the
    shoulder and the segments above it.
    """
    t = int(body.point_segment[point])
    x = body.point_local[point]
    while t >= 0:
        free = body.dof_index[t] >= 0
        if free[:3].any() or (free[3:].any() and np.any(np.abs(x) > 1e-12)):
            return t
        x = body.anchor_t[t]
        t = int(body.parents[t])
    return -1


def ik_stages(body: Body) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Stages of the hierarchical fit: ``(dofs, points, own)`` masks per stage.

    For every segment that is the deepest mover of some point, one stage fits
    all DOFs on the chain from the root to that segment (``dofs``) against all
    points decided on that chain (``points``). ``own`` marks the DOFs that this
    stage decides first: the segment's own, and those of ancestors that
    decide no point themselves. Walking the tree this way, each stage starts
    close to its answer, and only ``own`` needs trying from several starts.
    """
    deepest = np.array([deepest_segment(body, j) for j in range(body.n_points)])
    stages = []
    decided = np.zeros(body.n_dofs, bool)
    for s in range(body.n_segments):
        if not np.any(deepest == s):
            continue
        chain = []
        t = s
        while t >= 0:
            chain.append(t)
            t = int(body.parents[t])
        dofs = np.isin(body.dof_segment, chain) | decided
        points = np.isin(deepest, chain) | (stages[-1][1] if stages else False)
        # the segment's own DOFs, its parent's (a point at the segment's origin
        # leaves e.g. the upper arm's twist open until the next point), and any
        # ancestors' not decided yet
        own = (dofs & ~decided) | np.isin(body.dof_segment, chain[:2])
        decided |= dofs
        if dofs.any():
            stages.append((dofs, points, own))
    return stages


def least_squares_bounded(fun, x0, lo, hi, max_iter: int = 100, xtol: float = 1e-10):
    """Minimise ``|r(x)|²`` within ``lo <= x <= hi`` by projected Levenberg-Marquardt.

    ``fun(x)`` returns ``(r, J)``: residuals ``(M,)`` and Jacobian ``(M, K)``.
    Variables sitting on a bound whose gradient pushes outwards are held for
    that step; every step is clipped into the bounds. Returns the best ``x``.
    """
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    r, J = fun(x)
    cost = r @ r
    lam = 1e-3
    for _ in range(max_iter):
        g = J.T @ r
        A = J.T @ J
        held = ((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0))
        free = ~held
        Af = A[np.ix_(free, free)]
        damp = lam * (np.diag(Af) + 1e-9)
        try:
            dx_f = -np.linalg.solve(Af + np.diag(damp), g[free])
        except np.linalg.LinAlgError:
            lam *= 10.0
            continue
        dx = np.zeros_like(x)
        dx[free] = dx_f
        x_new = np.clip(x + dx, lo, hi)
        r_new, J_new = fun(x_new)
        cost_new = r_new @ r_new
        if cost_new < cost:
            step = np.max(np.abs(x_new - x))
            x, r, J, cost = x_new, r_new, J_new, cost_new
            lam = max(lam / 3.0, 1e-9)
            if step < xtol or cost < 1e-24:
                break
        else:
            lam *= 4.0
            if lam > 1e9:
                break
    return x


class _Problem:
    """Least-squares residuals and Jacobians of point positions over a DOF subset."""

    def __init__(self, body, targets, w):
        self.body, self.tgt, self.w = body, targets, w
        self.lo, self.hi = _bounds(body)

    def fit(self, q, dofs, points, max_iter=100):
        idx = np.nonzero(dofs)[0]
        body, h = self.body, 1e-6
        w = self.w * points

        def full(x):
            out = q.copy()
            out[idx] = x
            return out

        def fun(x):
            Q = np.repeat(full(x)[None], len(idx) + 1, axis=0)
            Q[np.arange(1, len(idx) + 1), idx] += h
            _, P = forward_kinematics_batch(body, Q)
            R = (P - self.tgt[None]) * w[None, :, None]
            R = R.reshape(len(idx) + 1, -1)
            return R[0], ((R[1:] - R[0]) / h).T

        x = least_squares_bounded(fun, q[idx], self.lo[idx], self.hi[idx], max_iter=max_iter)
        q = body.clip(full(x))
        r, _ = fun(q[idx]) if len(idx) else (np.zeros(1), None)
        return q, float(r @ r)


def solve_ik(
    body: Body,
    targets,
    weights=None,
    x0=None,
    tol: float = 1e-3,
    restarts: int = 10,
    seed: int = 0,
    active=None,
    stage_starts: int = 3,
) -> IKResult:
    """Fit a state to target positions of the evaluation points.

    The fit runs hierarchically down the tree (:func:`ik_stages`), then over
    all DOFs at once. While the largest error stays above ``tol`` it restarts
    from random in-limit poses (root aligned to the targets) and keeps the best.

    Parameters
    ----------
    body : Body
    targets : (J, 3) array_like
        Target positions, metres; rows of NaN are ignored.
    weights : (J,) array_like, optional
        Per-point weights (default 1).
    x0 : (D,) array_like, optional
        Start state; default: the rest pose aligned rigidly to the targets.
    tol : float
        Largest point error (metres) accepted without restarting.
    restarts : int
        Random restarts tried while the error stays above ``tol``.
    stage_starts : int
        Extra random starts of each stage's own DOFs on a cold start.
    seed : int
        Seed of the restarts' random generator (results are reproducible).
    active : (D,) bool array_like, optional
        DOFs that may change; the others stay at ``x0``.
    """
    targets = np.asarray(targets, dtype=float)
    if targets.shape != (body.n_points, 3):
        raise StateError(f"targets have shape {targets.shape}, expected ({body.n_points}, 3)")
    valid = np.all(np.isfinite(targets), axis=1)
    if not valid.any():
        raise StateError("no valid target positions (all NaN)")
    w = np.ones(body.n_points) if weights is None else np.asarray(weights, dtype=float)
    w = np.where(valid, w, 0.0)
    problem = _Problem(body, np.where(valid[:, None], targets, 0.0), w)
    start = body.rest_state() if x0 is None else body.check_state(x0).copy()
    act = np.ones(body.n_dofs, bool) if active is None else np.asarray(active, bool)
    stages = [(d & act, p, o & act) for d, p, o in ik_stages(body)]
    everything = (act, np.ones(body.n_points, bool))
    rng = np.random.default_rng(seed)

    def run(q):
        if x0 is None:  # a cold start: walk down the tree first, trying a few starts per stage
            for dofs, points, own in stages:
                if not dofs.any():
                    continue
                best = problem.fit(q, dofs, points, max_iter=20)
                for _ in range(stage_starts if own.any() else 0):
                    q0 = q.copy()
                    q0[own] = body.random_states(rng, 1)[0][own]
                    cand = problem.fit(body.clip(q0), dofs, points, max_iter=20)
                    if cand[1] < best[1]:
                        best = cand
                q = best[0]
        q, _ = problem.fit(q, *everything, max_iter=100)
        _, P = forward_kinematics_batch(body, q[None])
        return q, np.where(valid, np.linalg.norm(P[0] - targets, axis=1), np.nan)

    aligned = root_from_points(body, start, targets, valid) if act[body.dof_segment == 0].all() else start
    best_q, best_err = run(aligned)
    tries = 0
    while np.nanmax(best_err) > tol and tries < restarts:
        tries += 1
        q0 = body.clip(0.5 * body.random_states(rng, 1)[0] + 0.5 * body.rest_state())
        q0[~act] = start[~act]
        q0 = root_from_points(body, q0, targets, valid) if act[body.dof_segment == 0].all() else q0
        q, err = run(q0)
        if np.nanmax(err) < np.nanmax(best_err):
            best_q, best_err = q, err
    return IKResult(best_q, best_err, tries)


#: metres: a warm-started fit (:func:`solve_ik_warm`) with a larger point error is solved again from cold
WARM_ACCEPT = 0.02


def solve_ik_warm(body: Body, targets, x0=None, accept: float = WARM_ACCEPT) -> IKResult:
    """:func:`solve_ik` started from ``x0`` (a neighbouring frame's state) without restarts, solved again
    cold (with restarts) when there is no ``x0`` or the warm fit ends more than ``accept`` metres off:
    a sequence posed frame after frame costs a few ms a frame instead of a cold solve's ~0.3 s."""
    if x0 is not None:
        fit = solve_ik(body, targets, x0=x0, restarts=0)
        if fit.max_error <= accept:
            return fit
    return solve_ik(body, targets)
