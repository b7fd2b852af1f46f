"""The default human model: 18 segments, 39 DOFs, the 15 HumanEva evaluation joints.

Frame and rest pose: world z up; the subject stands upright facing **+y**, arms
hanging at the sides, so the subject's right is **+x** and left is **-x**. In
the rest pose every segment frame is parallel to the world frame, so the same
axis means the same movement everywhere:

* ``rx`` (about the lateral axis): flexion/extension. Positive rx swings a limb
  that hangs down forward (hip and shoulder flexion, elbow flexion), lifts the
  toes (dorsiflexion), bends the knee *backwards* when negative, bends the trunk
  and head *backwards* when positive.
* ``ry`` (about the forward axis): ab-/adduction and lateral bending; the sign
  is mirrored between the sides so that the limits read the same.
* ``rz`` (about the vertical axis): axial rotation.

DOFs (39): root 6 (tx ty tz, rx ry rz); lumbar 2 (flexion, lateral bend);
thoracic 1 (twist); neck 2 (nod, turn); per side: clavicle 2 (elevation,
protraction), shoulder 3, elbow 1, wrist 2, hip 3, knee 1, ankle 2.

Joint ranges follow the total ranges of thesis table 2.1 ([Ste09]); how each
total splits into the two directions follows common clinical ranges:

=============  =======================  ==========================  =====================
joint          1st axis (table)         2nd axis                    3rd axis
=============  =======================  ==========================  =====================
hip            rx -20..125 (145)        ry -45..25 abd/add (70)     rz -40..45 (85)
knee           rx -125..5 (130)
ankle          rx -45..25 (70)          ry -25..20 (45)
clavicle       ry -30..10 elev. (40)    rz -20..20 protr. (40)
shoulder       rx -45..110 (155)        ry -110..20 abd. (130)      rz -45..45 (90)
elbow          rx -5..155 (160)         (pronation not modelled: the forearm is a cylinder)
wrist          ry -60..60 flex. (120)   rx -30..20 deviation (50)
=============  =======================  ==========================  =====================

(ry/rz limits given for the right side; the left side mirrors them.) Trunk and
neck, not in the table: lumbar rx -60..30, ry -35..35; thoracic rz -45..45;
neck rx -60..50, rz -80..80. The root's yaw and roll (rz, rx) are circular; its
pitch ry spans -90..90.

Sizes are those of an average adult of 1.75 m (segment lengths as fractions of
height after Winter's anthropometric tables, rounded to centimetres).
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

from core.model.body import Body, Box, EllipticCylinder, Ellipsoid, EvalPoint, JointAxis, Placement, Segment

DEFAULT_MODEL_PATH = Path(__file__).resolve().parents[2] / "resources" / "models" / "human39.xml"

#: the evaluation joints of the default model, in DESIGN.md order
EVAL_JOINTS = (
    "pelvis",
    "thorax",
    "head",
    "shoulder_l",
    "elbow_l",
    "wrist_l",
    "shoulder_r",
    "elbow_r",
    "wrist_r",
    "hip_l",
    "knee_l",
    "ankle_l",
    "hip_r",
    "knee_r",
    "ankle_r",
)

_DOWN = (math.pi, 0.0, 0.0)  # shape placement: the shape's +z points down


def _deg(lo, hi, axis, circular=False):
    return JointAxis(axis, math.radians(lo), math.radians(hi), circular=circular)


def _side(name: str, side: str, parent: str, joint: str, anchor, axes, shapes, point):
    """A segment of the right side (x > 0) given in right-side numbers, mirrored for the left."""
    s = 1.0 if side == "r" else -1.0

    def mirror_axis(axis, lo, hi):
        if side == "l" and axis in ("ry", "rz"):
            lo, hi = -hi, -lo
        return _deg(lo, hi, axis)

    def mirror_placement(t, r=(0.0, 0.0, 0.0)):
        return Placement((s * t[0], t[1], t[2]), (r[0], s * r[1], s * r[2]))

    mirrored_shapes = [
        replace(sh, placement=mirror_placement(sh.placement.translation, sh.placement.rotation)) for sh in shapes
    ]
    return Segment(
        name=f"{name}_{side}",
        parent=parent if parent in ("pelvis", "thorax") else f"{parent}_{side}",
        joint=f"{joint}_{side}",
        anchor=mirror_placement(anchor),
        axes=tuple(mirror_axis(*a) for a in axes),
        shapes=tuple(mirrored_shapes),
        points=(EvalPoint(f"{point}_{side}", (0.0, 0.0, 0.0)),) if point else (),
    )


def build_default_body() -> Body:
    """Build the default 39-DOF human (the generator of ``resources/models/human39.xml``)."""
    segs = [
        Segment(
            "pelvis",
            None,
            "root",
            Placement((0.0, 0.0, 0.92)),
            axes=(
                JointAxis("tx", -10.0, 10.0),
                JointAxis("ty", -10.0, 10.0),
                JointAxis("tz", -2.0, 3.0),
                _deg(-180, 180, "rx", circular=True),
                _deg(-90, 90, "ry"),
                _deg(-180, 180, "rz", circular=True),
            ),
            shapes=(EllipticCylinder(0.155, 0.105, 0.20, Placement((0.0, 0.0, -0.08))),),
            points=(EvalPoint("pelvis"),),
        ),
        Segment(
            "abdomen",
            "pelvis",
            "lumbar",
            Placement((0.0, 0.0, 0.10)),
            axes=(_deg(-60, 30, "rx"), _deg(-35, 35, "ry")),
            shapes=(EllipticCylinder(0.14, 0.10, 0.20),),
        ),
        Segment(
            "thorax",
            "abdomen",
            "thoracic",
            Placement((0.0, 0.0, 0.20)),
            axes=(_deg(-45, 45, "rz"),),
            shapes=(EllipticCylinder(0.155, 0.11, 0.26),),
            points=(EvalPoint("thorax", (0.0, 0.0, 0.26)),),
        ),
        Segment(
            "head",
            "thorax",
            "neck",
            Placement((0.0, 0.0, 0.28)),
            axes=(_deg(-60, 50, "rx"), _deg(-80, 80, "rz")),
            shapes=(EllipticCylinder(0.055, 0.055, 0.08), Ellipsoid(0.08, 0.095, 0.115, Placement((0.0, 0.01, 0.135)))),
            points=(EvalPoint("head", (0.0, 0.0, 0.135)),),
        ),
    ]
    for side in ("l", "r"):
        segs += [
            _side(
                "clavicle",
                side,
                "thorax",
                "clavicle",
                (0.03, 0.0, 0.21),
                [("ry", -30, 10), ("rz", -20, 20)],
                [EllipticCylinder(0.03, 0.03, 0.14, Placement(rotation=(0.0, math.pi / 2, 0.0)))],
                None,
            ),
            _side(
                "upperarm",
                side,
                "clavicle",
                "shoulder",
                (0.16, 0.0, 0.0),
                [("rx", -45, 110), ("ry", -110, 20), ("rz", -45, 45)],
                [EllipticCylinder(0.05, 0.05, 0.28, Placement(rotation=_DOWN))],
                "shoulder",
            ),
            _side(
                "forearm",
                side,
                "upperarm",
                "elbow",
                (0.0, 0.0, -0.30),
                [("rx", -5, 155)],
                [EllipticCylinder(0.04, 0.04, 0.24, Placement(rotation=_DOWN))],
                "elbow",
            ),
            _side(
                "hand",
                side,
                "forearm",
                "wrist",
                (0.0, 0.0, -0.26),
                [("rx", -30, 20), ("ry", -60, 60)],
                [Box(0.03, 0.08, 0.18, Placement((0.0, 0.0, -0.09)))],
                "wrist",
            ),
        ]
    for side in ("l", "r"):
        segs += [
            _side(
                "thigh",
                side,
                "pelvis",
                "hip",
                (0.085, 0.0, 0.0),
                [("rx", -20, 125), ("ry", -45, 25), ("rz", -40, 45)],
                [EllipticCylinder(0.075, 0.08, 0.40, Placement(rotation=_DOWN))],
                "hip",
            ),
            _side(
                "shank",
                side,
                "thigh",
                "knee",
                (0.0, 0.0, -0.42),
                [("rx", -125, 5)],
                [EllipticCylinder(0.05, 0.055, 0.40, Placement(rotation=_DOWN))],
                "knee",
            ),
            _side(
                "foot",
                side,
                "shank",
                "ankle",
                (0.0, 0.0, -0.42),
                [("rx", -45, 25), ("ry", -25, 20)],
                [Box(0.09, 0.25, 0.07, Placement((0.0, 0.06, -0.045)))],
                "ankle",
            ),
        ]
    body = Body(segs, name="human39")
    # points are enumerated segment by segment; the segment order above yields DESIGN.md's order
    assert body.point_names == EVAL_JOINTS, body.point_names
    return body


@lru_cache(maxsize=1)
def default_body() -> Body:
    """The default model, loaded from ``resources/models/human39.xml``."""
    from core.model.xml import load_body

    return load_body(DEFAULT_MODEL_PATH)
