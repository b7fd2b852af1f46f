"""A body surface for synthesis, made from a recorded skeleton.

Scenes are made from real motion capture: the 15 evaluation joints of each
frame drive a body of **capsules** (segments with a radius: limbs, a pelvis
across the hips, a trunk, a shoulder girdle, neck, head and feet). It is
deliberately not the tracker's model of elliptic cylinders, so that the
tracker is never tested against its own shapes. The trunk is two capsules
side by side (an adult's trunk is wider than deep; one round capsule would
be a child's).

Radii are those of an average adult, scaled by the subject's thigh length
(relative to 0.42 m, clamped to 0.8–1.25), and optionally by a subject's
factors per group of segments (:data:`FACTOR_GROUPS`; the presets are in
:mod:`core.volume.bodies`, with a second construction, the tapered body).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.model.default import EVAL_JOINTS  # the 15 evaluation joints, defined once

_J = {n: i for i, n in enumerate(EVAL_JOINTS)}

#: capsule name -> radius (metres) for an average adult
RADII = {
    "pelvis": 0.10,
    "trunk": 0.095,
    "chest": 0.085,
    "neck": 0.05,
    "head": 0.10,
    "upperarm": 0.048,
    "forearm": 0.038,
    "hand": 0.035,
    "thigh": 0.075,
    "shank": 0.05,
    "foot": 0.04,
}

#: groups of segments a subject's radius factors apply to (missing groups: 1)
FACTOR_GROUPS = (
    "arms",
    "hands",
    "thighs",
    "shanks",
    "feet",
    "pelvis",
    "trunk_width",
    "trunk_depth",
    "chest",
    "neck",
    "head",
)
#: capsule kind -> the factor group that scales its radius (the trunk's is ``trunk_depth``)
_GROUP_OF = {
    "pelvis": "pelvis",
    "trunk": "trunk_depth",
    "chest": "chest",
    "neck": "neck",
    "head": "head",
    "upperarm": "arms",
    "forearm": "arms",
    "hand": "hands",
    "thigh": "thighs",
    "shank": "shanks",
    "foot": "feet",
}


def check_factors(factors) -> dict:
    """A subject's radius factors, checked: ``{group: factor}`` with known groups and factors in (0.2, 3)."""
    out = {}
    for name, f in dict(factors or {}).items():
        if name not in FACTOR_GROUPS:
            raise ValueError(f"unknown body factor group {name!r}; groups are {', '.join(FACTOR_GROUPS)}")
        if not (isinstance(f, (int, float)) and np.isfinite(f) and 0.2 < f < 3.0):
            raise ValueError(f"body factor {name!r} must be a number in (0.2, 3), got {f!r}")
        out[name] = float(f)
    return out


@dataclass(frozen=True)
class Capsules:
    """``M`` capsules: segments ``a (M, 3)`` -> ``b (M, 3)`` with ``radius (M,)``, metres."""

    a: np.ndarray
    b: np.ndarray
    radius: np.ndarray
    names: tuple

    def volume(self) -> float:
        """Sum of the capsules' volumes (overlaps counted twice), cubic metres."""
        L = np.linalg.norm(self.b - self.a, axis=1)
        r = self.radius
        return float(np.sum(np.pi * r**2 * L + 4.0 / 3.0 * np.pi * r**3))

    def contains(self, points) -> np.ndarray:
        """(N,) bool: which world points lie inside some capsule."""
        p = np.asarray(points, dtype=float).reshape(-1, 1, 3)
        e = self.b - self.a
        ee = np.maximum(np.sum(e * e, axis=1), 1e-18)
        w = np.clip(np.sum((p - self.a) * e, axis=2) / ee, 0.0, 1.0)
        d = p - (self.a + w[..., None] * e)
        return np.any(np.sum(d * d, axis=2) <= self.radius**2, axis=1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """A world box ``(lo, hi)`` around every capsule, metres."""
        lo = np.minimum(self.a, self.b).min(axis=0) - self.radius.max()
        hi = np.maximum(self.a, self.b).max(axis=0) + self.radius.max()
        return lo, hi


def _unit(v):
    n = np.linalg.norm(v)
    return v / n if n > 1e-9 else v * 0.0


def joint_dict(joints, who: str) -> dict:
    """The 15 evaluation joints ``(15, 3)`` by name, checked (``who`` names the caller in the error)."""
    P = np.asarray(joints, dtype=float)
    if P.shape != (15, 3) or not np.all(np.isfinite(P)):
        raise ValueError(f"{who} needs the 15 evaluation joints (15, 3), all finite")
    return {n: P[i] for n, i in _J.items()}


def radius_scale(j: dict) -> float:
    """The subject's size: thigh length relative to 0.42 m, clamped to 0.8–1.25."""
    thigh = 0.5 * (np.linalg.norm(j["hip_l"] - j["knee_l"]) + np.linalg.norm(j["hip_r"] - j["knee_r"]))
    return float(np.clip(thigh / 0.42, 0.8, 1.25))


def capsules_from_joints(joints, factors: dict | None = None) -> Capsules:
    """The synthesis body for one frame of the 15 evaluation joints ``(15, 3)``.

    ``factors`` (``{group: factor}``, groups of :data:`FACTOR_GROUPS`) scale the
    radii of a group of segments; ``trunk_width`` and ``trunk_depth`` scale the
    trunk's width and depth separately. None: the average adult.
    """
    j = joint_dict(joints, "capsules_from_joints")
    f = check_factors(factors)
    k = radius_scale(j)
    up = _unit(j["thorax"] - j["pelvis"])
    left = _unit(j["hip_l"] - j["hip_r"])
    forward = _unit(np.cross(left, up))  # subject faces forward: left x up
    caps = []

    def add(name, a, b, kind=None):
        kind = kind or name
        r = RADII[kind] * k
        if _GROUP_OF[kind] in f:
            r = r * f[_GROUP_OF[kind]]
        caps.append((name, np.asarray(a, float), np.asarray(b, float), r))

    add("pelvis", j["hip_l"] + 0.02 * up, j["hip_r"] + 0.02 * up)
    # the trunk as two side-by-side capsules: about 33 cm wide and 19 cm deep, as an adult's
    half = 0.055
    if "trunk_width" in f or "trunk_depth" in f:  # the width 2 (w + r) scales by trunk_width, r by trunk_depth
        r = RADII["trunk"] * k
        half = max(f.get("trunk_width", 1.0) * (half + r) - f.get("trunk_depth", 1.0) * r, 0.0)
    for side, w in (("l", half), ("r", -half)):
        add(f"trunk_{side}", j["pelvis"] + 0.06 * up + w * left, j["thorax"] - 0.10 * up + 1.3 * w * left, "trunk")
    mid_sh = 0.5 * (j["shoulder_l"] + j["shoulder_r"])
    add(
        "chest",
        j["shoulder_l"] + 0.3 * (mid_sh - j["shoulder_l"]) - 0.05 * up,
        j["shoulder_r"] + 0.3 * (mid_sh - j["shoulder_r"]) - 0.05 * up,
    )
    head_dir = _unit(j["head"] - j["thorax"])
    add("neck", j["thorax"], j["head"] - 0.06 * head_dir)
    add("head", j["head"] - 0.01 * head_dir, j["head"] + 0.02 * head_dir)
    for s in ("l", "r"):
        sh, el, wr = j[f"shoulder_{s}"], j[f"elbow_{s}"], j[f"wrist_{s}"]
        add(f"upperarm_{s}", sh, el, "upperarm")
        add(f"forearm_{s}", el, wr, "forearm")
        add(f"hand_{s}", wr + 0.02 * _unit(wr - el), wr + 0.14 * _unit(wr - el), "hand")  # ~18 cm long
        hip, kn, an = j[f"hip_{s}"], j[f"knee_{s}"], j[f"ankle_{s}"]
        add(f"thigh_{s}", hip, kn, "thigh")
        add(f"shank_{s}", kn, an, "shank")
        shank = _unit(an - kn)
        toe = forward - np.dot(forward, shank) * shank  # perpendicular to the shank, forwards
        toe = _unit(toe) if np.linalg.norm(toe) > 1e-6 else forward
        add(f"foot_{s}", an - 0.04 * toe, an + 0.14 * toe, "foot")
    names = tuple(c[0] for c in caps)
    return Capsules(
        np.array([c[1] for c in caps]), np.array([c[2] for c in caps]), np.array([c[3] for c in caps]), names
    )
