"""Adapting a body to a subject (thesis 3.1.2).

Two ways, as the thesis names them:

* :func:`scale_to_height` scales the whole body uniformly to a standing height.
* :func:`fit_to_joints` sets segment lengths (and with them the widths of
  shoulders and hips) from the joint positions of one frame: the segment
  length factors are fitted together with the pose, by the same bounded
  least squares as the inverse kinematics, with a weak prior that keeps
  factors no joint position decides (hands, feet) at 1.

A segment's *length factor* ``k`` scales everything placed in its frame: the
anchors of its children, its evaluation points, its shapes' placements and
the heights of its cylinders. Radii are kept: joint positions say nothing
about them. The hip width is the pelvis's factor (the thighs hang from it),
the shoulder width the clavicles'.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from core.errors import ModelError, StateError
from core.model.body import Body, EllipticCylinder, EvalPoint, Placement
from core.model.ik import _bounds, least_squares_bounded, solve_ik
from core.model.kinematics import forward_kinematics, forward_kinematics_batch


def _scale_placement(p: Placement, k: float) -> Placement:
    return Placement(tuple(k * x for x in p.translation), p.rotation)


def scale_segments(body: Body, factors) -> Body:
    """A new body with each segment's length scaled by ``factors`` (S,) (see module doc)."""
    k = np.asarray(factors, dtype=float)
    if k.shape != (body.n_segments,) or not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise ModelError(f"length factors must be {body.n_segments} positive numbers")
    segs = []
    for i, s in enumerate(body.segments):
        kp = 1.0 if s.parent is None else k[body.parents[i]]
        shapes = []
        for sh in s.shapes:
            sh = replace(sh, placement=_scale_placement(sh.placement, k[i]))
            if isinstance(sh, EllipticCylinder):
                sh = replace(sh, h=sh.h * k[i])
            shapes.append(sh)
        segs.append(
            replace(
                s,
                anchor=s.anchor if s.parent is None else _scale_placement(s.anchor, kp),
                shapes=tuple(shapes),
                points=tuple(EvalPoint(p.name, tuple(k[i] * x for x in p.position)) for p in s.points),
            )
        )
    return Body(segs, name=body.name)


def scale_body(body: Body, factor: float) -> Body:
    """Scale every length of the body by ``factor`` (radii and root anchor height included)."""
    factor = float(factor)
    if not np.isfinite(factor) or factor <= 0:
        raise ModelError(f"scale factor must be positive, got {factor!r}")
    segs = []
    for s in body.segments:
        shapes = []
        for sh in s.shapes:
            dims = {f: getattr(sh, f) * factor for f in sh.__dataclass_fields__ if f != "placement"}
            shapes.append(replace(sh, placement=_scale_placement(sh.placement, factor), **dims))
        segs.append(
            replace(
                s,
                anchor=_scale_placement(s.anchor, factor),
                shapes=tuple(shapes),
                points=tuple(EvalPoint(p.name, tuple(factor * x for x in p.position)) for p in s.points),
            )
        )
    return Body(segs, name=body.name)


def body_extent(body: Body, state=None) -> tuple[np.ndarray, np.ndarray]:
    """World bounds (min, max) of all shapes' bounding boxes in ``state`` (default: rest)."""
    q = body.rest_state() if state is None else state
    T, _ = forward_kinematics(body, q)
    corners = []
    for i, s in enumerate(body.segments):
        for sh in s.shapes:
            lo, hi = sh.bounds()
            c = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            M = T[i] @ sh.placement.matrix()
            corners.append(c @ M[:3, :3].T + M[:3, 3])
    if not corners:
        raise ModelError(f"body {body.name!r} has no shapes, so it has no height")
    allc = np.concatenate(corners)
    return allc.min(axis=0), allc.max(axis=0)


def body_height(body: Body) -> float:
    """Standing height: vertical extent of the shapes in the rest pose, metres."""
    lo, hi = body_extent(body)
    return float(hi[2] - lo[2])


def scale_to_height(body: Body, height: float) -> Body:
    """Scale the body uniformly so that it stands ``height`` metres tall."""
    height = float(height)
    if not np.isfinite(height) or height <= 0:
        raise ModelError(f"height must be a positive length in metres, got {height!r}")
    try:
        return scale_body(body, height / body_height(body))
    except ModelError as exc:  # a size or offset left the human-scale bounds of core.model.body
        raise ModelError(f"body {body.name!r} cannot be scaled to {height:g} m: {exc}") from exc


def _mirror_groups(body: Body, symmetric: bool) -> np.ndarray:
    """Group index per segment: ``x_l`` and ``x_r`` share one when ``symmetric``."""
    keys = []
    for name in body.segment_names:
        if symmetric and (name.endswith("_l") or name.endswith("_r")):
            other = name[:-1] + ("r" if name.endswith("_l") else "l")
            if other in body.segment_names:
                name = name[:-2]
        keys.append(name)
    uniq = list(dict.fromkeys(keys))
    return np.array([uniq.index(k) for k in keys])


@dataclass(frozen=True)
class AdaptResult:
    """Result of :func:`fit_to_joints`.

    Attributes
    ----------
    body : Body
        The adapted body.
    state : (D,) ndarray
        Its pose in the frame the joints came from.
    factors : (S,) ndarray
        Length factor applied to each segment.
    errors : (J,) ndarray
        Remaining distance of each evaluation point from its target, metres.
    """

    body: Body
    state: np.ndarray
    factors: np.ndarray
    errors: np.ndarray


#: evaluation points whose definition differs between mocap conventions (where exactly the
#: "pelvis", "thorax" and "head" points sit): fit_to_joints may move them within their segment
CONVENTION_POINTS = ("pelvis", "thorax", "head")


def with_point_positions(body: Body, positions) -> Body:
    """The body with its evaluation points moved to ``positions (J, 3)`` (segment frames)."""
    P = np.asarray(positions, dtype=float)
    segs, j = [], 0
    for s in body.segments:
        pts = []
        for p in s.points:
            pts.append(EvalPoint(p.name, tuple(P[j])))
            j += 1
        segs.append(replace(s, points=tuple(pts)))
    return Body(segs, name=body.name)


def fit_to_joints(
    body: Body,
    joints,
    symmetric: bool = True,
    prior: float = 0.01,
    max_factor: float = 2.5,
    seed: int = 0,
    height: float | None = None,
    free_points=CONVENTION_POINTS,
    point_prior: float = 0.05,
) -> AdaptResult:
    """Fit segment lengths and the pose to the joint positions of one frame.

    Parameters
    ----------
    body : Body
        The body to adapt (e.g. the default model, perhaps scaled to height first).
    joints : (J, 3) array_like
        Positions of the body's evaluation points, metres; NaN rows are ignored.
    symmetric : bool
        Give left and right segments (``*_l``/``*_r``) one common factor.
    prior : float
        Weight (metres per unit of log factor) pulling factors towards 1.
    max_factor : float
        Factors are kept within ``[1/max_factor, max_factor]``.
    seed : int
        Seed of the inverse kinematics' restarts.
    height : float, optional
        The subject's standing height: the body is first scaled to it
        uniformly (which also sizes what joints cannot: head, feet, radii).
    free_points : tuple of str
        Evaluation points that may also move within their segment (a 3-D
        offset, weighed by ``point_prior`` per metre): points whose place is a
        convention of the mocap rather than a joint centre — e.g. CMU's root
        sits 10 cm above the hips, the model's pelvis point between them.
    """
    if height is not None:
        body = scale_to_height(body, height)
    joints = np.asarray(joints, dtype=float)
    if joints.shape != (body.n_points, 3):
        raise StateError(f"joints have shape {joints.shape}, expected ({body.n_points}, 3)")
    valid = np.all(np.isfinite(joints), axis=1)
    tgt = np.where(valid[:, None], joints, 0.0)
    w = valid.astype(float)
    groups = _mirror_groups(body, symmetric)
    G, D = groups.max() + 1, body.n_dofs
    free = [body.point(n) for n in free_points if n in body.point_names]
    F = 3 * len(free)
    nonroot = body.parents >= 0

    def arrays(logk, offsets=None):
        k = np.exp(logk)[groups]
        at = body.anchor_t.copy()
        at[nonroot] *= k[body.parents[nonroot]][:, None]
        pl = body.point_local * k[body.point_segment][:, None]
        if offsets is not None and free:
            pl[free] += offsets.reshape(-1, 3)
        return at, pl

    h = 1e-6

    def fun(x):
        q, logk, off = x[:D], x[D : D + G], x[D + G :]
        at, pl = arrays(logk, off)
        Q = np.repeat(q[None], D + 1, axis=0)
        Q[np.arange(1, D + 1), np.arange(D)] += h
        _, P = forward_kinematics_batch(body, Q, anchor_t=at, point_local=pl)
        R = ((P - tgt[None]) * w[None, :, None]).reshape(D + 1, -1)
        cols = [(R[1:] - R[0]) / h]
        for g in range(G + F):
            lk, of = logk.copy(), off.copy()
            if g < G:
                lk[g] += h
            else:
                of[g - G] += h
            at_g, pl_g = arrays(lk, of)
            _, Pg = forward_kinematics_batch(body, q[None], anchor_t=at_g, point_local=pl_g)
            cols.append((((Pg[0] - tgt) * w[:, None]).ravel() - R[0])[None] / h)
        Jp = np.concatenate(cols, axis=0).T  # (3J, D + G + F)
        Jprior = np.hstack([np.zeros((G + F, D)), np.diag(np.r_[np.full(G, prior), np.full(F, point_prior)])])
        r_prior = np.r_[prior * logk, point_prior * off]
        return np.concatenate([R[0], r_prior]), np.vstack([Jp, Jprior])

    q0 = solve_ik(body, joints, seed=seed).state
    lo_q, hi_q = _bounds(body)
    lim = np.log(max_factor)
    lo = np.concatenate([lo_q, np.full(G, -lim), np.full(F, -0.3)])
    hi = np.concatenate([hi_q, np.full(G, lim), np.full(F, 0.3)])
    x = least_squares_bounded(fun, np.concatenate([q0, np.zeros(G + F)]), lo, hi, max_iter=200)
    factors = np.exp(x[D : D + G])[groups]
    adapted = scale_segments(body, factors)
    if free:
        _, pl = arrays(x[D : D + G], x[D + G :])
        adapted = with_point_positions(adapted, pl)
    # polish the pose on the adapted body (the factors are fixed now)
    state = solve_ik(adapted, joints, x0=body.clip(x[:D]), seed=seed).state
    _, P = forward_kinematics(adapted, state)
    errors = np.where(valid, np.linalg.norm(P - joints, axis=1), np.nan)
    return AdaptResult(adapted, state, factors, errors)
