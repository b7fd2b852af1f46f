"""Other subjects and another body construction for synthesis.

Scenes drive a synthesis body with real motion capture (:mod:`core.volume.scene`).
Real labs record other people than the average adult, and their bodies are
not capsules; this module gives the scene generator that variety.

**Subjects** (:data:`SUBJECTS`): radius factors per group of segments
(:data:`core.volume.surface.FACTOR_GROUPS`), applied on top of the body's own
scaling by thigh length. Heavy people gain most front to back (trunk depth
x1.4 against width x1.15), then in the thighs and upper arms (x1.2), less in
the calves (x1.12) and hardly in hands, feet and head; slim people lose the
other way (depth x0.8, width x0.88, limbs x0.85). The factors are round
numbers chosen to be plausible for adults of a body-mass index about 19
(slim), 23 (average) and 32 (heavy) against the spread of waist depth and
breadth and of thigh, arm and calf girths in anthropometric surveys; they are
not fitted to a survey. A **child** (about 1.2-1.3 m) also changes the skeleton:
:func:`child_joints` rebuilds the joints with shorter bones (:data:`CHILD_BONES`:
limbs x0.65, trunk, shoulders and hips x0.75, neck-to-head x0.85, so the head
is relatively larger), and its radii are those of the smallest adult (the
thigh clamp of 0.8) times the child's factors (head x1.15, limbs x0.85-0.9).

**Tapered body** (:func:`tapered_from_joints`): neither capsules of one radius
nor the tracker's elliptic cylinders. Limbs and the neck are *round cones*
(the convex hull of two spheres of different radii: a thigh thick at the hip,
thin at the knee); trunk, pelvis, shoulder girdle, head and feet are
ellipsoids (the trunk wider than deep, the feet elongated). Every part is
convex, the convex hull of one or two ellipsoids, so a camera sees each as the
convex hull of the outlines of its ellipsoids
(:func:`core.volume.render.render_parts_silhouettes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.volume.surface import _J, _unit, check_factors, joint_dict, radius_scale

#: subject -> radius factors per group (missing groups: 1)
SUBJECTS = {
    "average": {},
    "slim": {
        "arms": 0.85,
        "hands": 0.95,
        "thighs": 0.85,
        "shanks": 0.9,
        "pelvis": 0.88,
        "trunk_width": 0.88,
        "trunk_depth": 0.8,
        "chest": 0.88,
        "neck": 0.92,
    },
    "heavy": {
        "arms": 1.2,
        "hands": 1.05,
        "thighs": 1.2,
        "shanks": 1.12,
        "feet": 1.05,
        "pelvis": 1.2,
        "trunk_width": 1.15,
        "trunk_depth": 1.4,
        "chest": 1.2,
        "neck": 1.15,
    },
    "child": {
        "arms": 0.85,
        "hands": 0.9,
        "thighs": 0.9,
        "shanks": 0.9,
        "feet": 0.85,
        "pelvis": 0.85,
        "trunk_width": 0.85,
        "trunk_depth": 0.95,
        "chest": 0.85,
        "neck": 0.8,
        "head": 1.15,
    },
}

#: the bodies a scene can be made of
BODIES = ("capsules", "tapered")

#: the skeleton of the 15 evaluation joints: (parent, child, bone group), parents first
SKELETON = (
    ("pelvis", "thorax", "trunk"),
    ("thorax", "head", "head"),
    ("thorax", "shoulder_l", "shoulders"),
    ("shoulder_l", "elbow_l", "arms"),
    ("elbow_l", "wrist_l", "arms"),
    ("thorax", "shoulder_r", "shoulders"),
    ("shoulder_r", "elbow_r", "arms"),
    ("elbow_r", "wrist_r", "arms"),
    ("pelvis", "hip_l", "hips"),
    ("hip_l", "knee_l", "legs"),
    ("knee_l", "ankle_l", "legs"),
    ("pelvis", "hip_r", "hips"),
    ("hip_r", "knee_r", "legs"),
    ("knee_r", "ankle_r", "legs"),
)

#: a child's bone lengths relative to the recorded adult's, per bone group
CHILD_BONES = {"trunk": 0.75, "head": 0.85, "shoulders": 0.75, "arms": 0.65, "hips": 0.75, "legs": 0.65}


def check_subject(subject: str) -> str:
    if subject not in SUBJECTS:
        raise ValueError(f"subject must be one of {', '.join(SUBJECTS)}, got {subject!r}")
    return subject


def check_body(body: str) -> str:
    if body not in BODIES:
        raise ValueError(f"body must be one of {', '.join(BODIES)}, got {body!r}")
    return body


def rescale_skeleton(joints, bones: dict) -> np.ndarray:
    """The joints ``(T, 15, 3)`` of a subject with other bone lengths, moving as the recorded one.

    Each bone of :data:`SKELETON` keeps its direction in every frame (so every
    angle between bones is unchanged) and its length is scaled by
    ``bones[group]`` (missing groups: 1). The skeleton is rebuilt from the
    pelvis down the tree. The pelvis trajectory is scaled about its first frame
    by the legs' factor (shorter legs take shorter steps, so the feet do not
    slide), and then all is shifted in z so that the lowest joint of the
    sequence is as high as before (it stays on the floor).
    """
    J = np.asarray(joints, dtype=float)
    if J.ndim != 3 or J.shape[1:] != (15, 3) or len(J) == 0 or not np.all(np.isfinite(J)):
        raise ValueError(f"rescale_skeleton needs joints (T, 15, 3), all finite, got shape {J.shape}")
    groups = {g for _, _, g in SKELETON}
    for g, s in bones.items():
        if g not in groups:
            raise ValueError(f"unknown bone group {g!r}; groups are {', '.join(sorted(groups))}")
        if not (np.isfinite(s) and 0.1 <= s <= 3.0):
            raise ValueError(f"bone factor {g!r} must be from 0.1 to 3, got {s!r}")
    out = np.empty_like(J)
    root = _J["pelvis"]
    travel = float(bones.get("legs", 1.0))
    out[:, root] = J[0, root] + travel * (J[:, root] - J[0, root])
    for parent, child, group in SKELETON:
        p, c = _J[parent], _J[child]
        out[:, c] = out[:, p] + float(bones.get(group, 1.0)) * (J[:, c] - J[:, p])
    out[..., 2] += J[..., 2].min() - out[..., 2].min()
    return out


def child_joints(joints) -> np.ndarray:
    """A child's joints ``(T, 15, 3)`` moving as the recorded adult's (:func:`rescale_skeleton` with
    :data:`CHILD_BONES`)."""
    return rescale_skeleton(joints, CHILD_BONES)


def subject_joints(joints, subject: str) -> np.ndarray:
    """The truth joints of a scene of ``subject``: the recorded ones, or a child's (:func:`child_joints`)."""
    check_subject(subject)
    return child_joints(joints) if subject == "child" else np.asarray(joints, dtype=float)


@dataclass(frozen=True)
class TaperedBody:
    """Convex parts: round cones and ellipsoids, metres.

    Attributes
    ----------
    a, b : (M, 3) ndarray
        The cones' end centres.
    ra, rb : (M,) ndarray
        Their radii at ``a`` and ``b``.
    centre : (E, 3) ndarray
        The ellipsoids' centres.
    axes : (E, 3, 3) ndarray
        Their semi-axes as columns: the surface is ``centre + axes @ u`` for unit ``u``.
    names : tuple
        The cones' names, then the ellipsoids'.
    """

    a: np.ndarray
    b: np.ndarray
    ra: np.ndarray
    rb: np.ndarray
    centre: np.ndarray
    axes: np.ndarray
    names: tuple

    def contains(self, points) -> np.ndarray:
        """(N,) bool: which world points lie inside some part."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        inside = np.zeros(len(p), dtype=bool)
        for m in range(len(self.a)):
            inside |= _in_round_cone(p, self.a[m], self.b[m], self.ra[m], self.rb[m])
        for e in range(len(self.centre)):
            local = np.linalg.solve(self.axes[e], (p - self.centre[e]).T)
            inside |= np.sum(local * local, axis=0) <= 1.0
        return inside

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """A world box ``(lo, hi)`` around every part, metres."""
        r = np.maximum(self.ra, self.rb)[:, None]
        ext = np.sqrt(np.sum(self.axes**2, axis=2))  # an ellipsoid's half extent along each world axis
        lo = np.concatenate([np.minimum(self.a, self.b) - r, self.centre - ext]).reshape(-1, 3)
        hi = np.concatenate([np.maximum(self.a, self.b) + r, self.centre + ext]).reshape(-1, 3)
        if len(lo) == 0:
            raise ValueError("a body without parts has no bounds")
        return lo.min(axis=0), hi.max(axis=0)

    def hull_ellipsoids(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each part as the convex hull of ellipsoids (a cone: of its two spheres).

        Returns ``part (Q,)`` (an index into :attr:`names`), ``centre (Q, 3)`` and
        ``axes (Q, 3, 3)`` (semi-axes as columns) of the ``Q`` ellipsoids.
        """
        M = len(self.a)
        eye = np.eye(3)
        part = np.concatenate([np.repeat(np.arange(M), 2), M + np.arange(len(self.centre))])
        cones = np.stack([self.a, self.b], axis=1).reshape(-1, 3)
        radii = np.stack([self.ra, self.rb], axis=1).reshape(-1)
        centre = np.concatenate([cones, self.centre.reshape(-1, 3)])
        axes = np.concatenate([radii[:, None, None] * eye, self.axes.reshape(-1, 3, 3)])
        return part, centre, axes


def _in_round_cone(p, a, b, ra, rb) -> np.ndarray:
    """Which points ``p (N, 3)`` lie in the convex hull of the spheres ``(a, ra)`` and ``(b, rb)``.

    That hull is the union of the spheres centred on the segment with radii
    interpolated linearly; its exact signed distance (I. Quilez's round cone)
    is tested, or that of the larger sphere where it swallows the other.
    """
    e = b - a
    l2 = float(e @ e)
    rr = ra - rb
    if l2 <= rr * rr:  # one sphere holds the other
        c, r = (a, ra) if ra >= rb else (b, rb)
        return np.sum((p - c) ** 2, axis=1) <= r * r
    a2 = l2 - rr * rr
    pa = p - a
    y = pa @ e
    z = y - l2
    q = pa * l2 - y[:, None] * e
    x2 = np.sum(q * q, axis=1)
    y2 = y * y * l2
    z2 = z * z * l2
    k = np.sign(rr) * rr * rr * x2
    d = (np.sqrt(x2 * a2 / l2) + y * rr) / l2 - ra
    d = np.where(np.sign(y) * a2 * y2 < k, np.sqrt(x2 + y2) / l2 - ra, d)
    d = np.where(np.sign(z) * a2 * z2 > k, np.sqrt(x2 + z2) / l2 - rb, d)
    return d <= 0.0


def _frame(x, y) -> np.ndarray:
    """An orthonormal frame (3, 3), columns ``x``, ``y'`` (``y`` made normal to ``x``), ``x × y'``."""
    x = _unit(np.asarray(x, float))
    y = np.asarray(y, float) - np.dot(y, x) * x
    y = _unit(y)
    if np.linalg.norm(y) < 0.5:  # y along x: any normal will do
        y = _unit(np.cross(x, (1.0, 0.0, 0.0) if abs(x[0]) < 0.9 else (0.0, 1.0, 0.0)))
    return np.stack([x, y, np.cross(x, y)], axis=1)


def tapered_from_joints(joints, factors: dict | None = None) -> TaperedBody:
    """The tapered synthesis body for one frame of the 15 evaluation joints ``(15, 3)``.

    An average adult's sizes, scaled by thigh length as the capsule body's
    (:func:`core.volume.surface.radius_scale`) and by ``factors`` (a subject's,
    :data:`SUBJECTS`).
    """
    j = joint_dict(joints, "tapered_from_joints")
    f = check_factors(factors)
    k = radius_scale(j)

    def g(name):
        return k * f.get(name, 1.0)

    up = _unit(j["thorax"] - j["pelvis"])
    body = _frame(up, j["hip_l"] - j["hip_r"])  # columns: up, left, forward
    left, forward = body[:, 1], -body[:, 2]  # up x left = -forward
    cones, ells = [], []

    def cone(name, a, b, ra, rb):
        cones.append((name, np.asarray(a, float), np.asarray(b, float), float(ra), float(rb)))

    def ellipsoid(name, c, frame, half):
        ells.append((name, np.asarray(c, float), frame * np.asarray(half, float)[None, :]))

    trunk_len = float(np.linalg.norm(j["thorax"] - j["pelvis"]))
    trunk_frame = np.stack([up, left, forward], axis=1)
    # trunk: waist to shoulders, about 33 cm wide and 21 cm deep
    ellipsoid(
        "trunk",
        j["pelvis"] + 0.55 * trunk_len * up,
        trunk_frame,
        (0.5 * trunk_len + 0.05 * k, 0.165 * g("trunk_width"), 0.105 * g("trunk_depth")),
    )
    hip_mid = 0.5 * (j["hip_l"] + j["hip_r"])
    hip_half = 0.5 * float(np.linalg.norm(j["hip_l"] - j["hip_r"]))
    ellipsoid(
        "pelvis",
        hip_mid + 0.04 * k * up,
        trunk_frame,
        (0.12 * g("pelvis"), hip_half + 0.085 * g("pelvis"), 0.11 * g("pelvis")),
    )
    sh_l, sh_r = j["shoulder_l"], j["shoulder_r"]
    sh_half = 0.5 * float(np.linalg.norm(sh_l - sh_r))
    ellipsoid(
        "shoulders",
        0.5 * (sh_l + sh_r) - 0.04 * k * up,
        _frame(sh_l - sh_r, up),
        (sh_half + 0.03 * k, 0.075 * g("chest"), 0.07 * g("chest")),
    )
    head_dir = _unit(j["head"] - j["thorax"])
    cone("neck", j["thorax"], j["head"] - 0.06 * head_dir, 0.055 * g("neck"), 0.05 * g("neck"))
    # head: 15.5 cm broad, 19 cm long, 23 cm high (an adult's), its axis along the neck
    ellipsoid(
        "head",
        j["head"] + 0.01 * head_dir,
        _frame(head_dir, left),
        (0.115 * g("head"), 0.078 * g("head"), 0.095 * g("head")),
    )
    for s in ("l", "r"):
        sh, el, wr = j[f"shoulder_{s}"], j[f"elbow_{s}"], j[f"wrist_{s}"]
        cone(f"upperarm_{s}", sh, el, 0.05 * g("arms"), 0.04 * g("arms"))
        cone(f"forearm_{s}", el, wr, 0.04 * g("arms"), 0.028 * g("arms"))
        hand = _unit(wr - el)
        cone(f"hand_{s}", wr + 0.02 * hand, wr + 0.15 * hand, 0.033 * g("hands"), 0.024 * g("hands"))
        hip, kn, an = j[f"hip_{s}"], j[f"knee_{s}"], j[f"ankle_{s}"]
        cone(f"thigh_{s}", hip, kn, 0.085 * g("thighs"), 0.055 * g("thighs"))
        cone(f"shank_{s}", kn, an, 0.055 * g("shanks"), 0.035 * g("shanks"))
        shank = _unit(an - kn)
        toe = forward - np.dot(forward, shank) * shank  # perpendicular to the shank, forwards
        toe = _unit(toe) if np.linalg.norm(toe) > 1e-6 else forward
        # foot: 26 cm long heel to toe, 9 cm wide, its sole about 8 cm below the ankle
        ellipsoid(
            f"foot_{s}",
            an + 0.05 * k * toe + 0.035 * k * shank,
            _frame(toe, shank),
            (0.13 * g("feet"), 0.045 * g("feet"), 0.045 * g("feet")),
        )
    return TaperedBody(
        a=np.array([c[1] for c in cones]),
        b=np.array([c[2] for c in cones]),
        ra=np.array([c[3] for c in cones]),
        rb=np.array([c[4] for c in cones]),
        centre=np.array([e[1] for e in ells]),
        axes=np.array([e[2] for e in ells]),
        names=tuple(c[0] for c in cones) + tuple(e[0] for e in ells),
    )


def body_from_joints(joints, body: str = "capsules", subject: str = "average"):
    """The synthesis body of one frame (``(15, 3)`` joints): :class:`~core.volume.surface.Capsules`
    or :class:`TaperedBody`, with the subject's radius factors.

    The joints are taken as they are: a child's are made first (:func:`subject_joints`).
    """
    from core.volume.surface import capsules_from_joints

    check_body(body)
    factors = SUBJECTS[check_subject(subject)] or None
    if body == "tapered":
        return tapered_from_joints(joints, factors)
    return capsules_from_joints(joints, factors)
