"""Tests of the headless model editing layer (core.model.edit)."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from core.errors import ModelError
from core.model import edit
from core.model.body import Body, Box, EllipticCylinder, EvalPoint, JointAxis, Placement, Sphere
from core.model.default import default_body
from core.model.edit import Draft, mirror_name
from core.model.kinematics import forward_kinematics
from core.model.xml import dumps_body, loads_body


def three_segments() -> Draft:
    d = Draft("three").add_child(None, "pelvis").add_child("pelvis", "thigh_l").add_child("thigh_l", "shank_l")
    d = d.set_anchor("thigh_l", Placement((-0.09, 0.0, 0.0), (0.0, 0.1, 0.2)))
    d = d.set_anchor("shank_l", Placement((0.0, 0.0, -0.42)))
    d = d.update_axis("thigh_l", "ry", lower=math.radians(-25), upper=math.radians(45))
    d = d.update_axis("thigh_l", "rz", lower=math.radians(-45), upper=math.radians(40))
    d = d.set_shape("thigh_l", 0, EllipticCylinder(0.075, 0.08, 0.4, Placement((-0.01, 0.0, 0.0), (math.pi, 0, 0.3))))
    d = d.add_point("thigh_l", EvalPoint("hip_l", (-0.005, 0.0, 0.0)))
    return d


def test_doctests():
    assert doctest.testmod(edit).failed == 0


def test_empty_draft_converts_only_when_it_has_segments():
    d = Draft()
    assert d.is_empty and d.root is None
    with pytest.raises(ModelError, match="no segments"):
        d.to_body()
    d1 = d.add_child(None, "root")
    assert isinstance(d1.to_body(), Body) and d.is_empty  # the old draft is unchanged
    assert d1.delete("root") == Draft()


def test_round_trip_through_body_and_xml():
    d = three_segments()
    body = d.to_body()
    assert Draft.from_body(body) == d
    assert loads_body(dumps_body(body)) == body
    default = default_body()
    assert Draft.from_body(default).to_body() == default


def test_add_child_defaults_and_refusals():
    d = Draft().add_child(None, "pelvis")
    assert [a.axis for a in d.segment("pelvis").free_axes] == ["tx", "ty", "tz", "rx", "ry", "rz"]
    d = d.add_child("pelvis")
    child = d.names[1]
    assert d.segment(child).parent == "pelvis" and len(d.segment(child).shapes) == 1
    for bad, match in [
        ((None, "x"), "root already"),
        (("nope", "x"), "no segment"),
        (("pelvis", "pelvis"), "exists"),
        (("pelvis", "a b"), "white space"),
        (("pelvis", ""), "empty"),
    ]:
        with pytest.raises(ModelError, match=match):
            d.add_child(*bad)


def test_delete_removes_the_subtree():
    d = three_segments()
    assert d.delete("thigh_l").names == ("pelvis",)
    assert d.delete("pelvis").is_empty


def test_rename_follows_children_and_default_joint_names():
    d = three_segments().set_joint_name("thigh_l", "hip_l_joint")
    d2 = d.rename("thigh_l", "upperleg_l")
    assert d2.segment("shank_l").parent == "upperleg_l"
    assert d2.segment("upperleg_l").joint == "hip_l_joint"  # an own joint name stays
    d3 = d2.rename("shank_l", "lowerleg_l")
    assert d3.segment("lowerleg_l").joint == "lowerleg_l"  # a default one follows
    assert "lowerleg_l.rx" in d3.to_body().dof_names
    with pytest.raises(ModelError, match="exists"):
        d.rename("shank_l", "pelvis")


def test_reparent_and_sibling_order():
    d = three_segments().add_child("pelvis", "thigh_r")
    d2 = d.reparent("shank_l", "pelvis")
    assert d2.children("pelvis") == ["thigh_l", "thigh_r", "shank_l"]
    d3 = d.reparent("shank_l", "pelvis", position=0)
    assert d3.children("pelvis") == ["shank_l", "thigh_l", "thigh_r"]
    d4 = d.reparent("thigh_r", "pelvis", position=0)
    assert d4.children("pelvis") == ["thigh_r", "thigh_l"]
    assert Draft.from_body(d4.to_body()) == d4
    with pytest.raises(ModelError, match="own limb"):
        d.reparent("thigh_l", "shank_l")
    with pytest.raises(ModelError, match="root"):
        d.reparent("pelvis", "thigh_l")


def test_mirror_of_the_default_left_side_is_the_right_side():
    body = default_body()
    d = Draft.from_body(body)
    for side_root in ("clavicle_r", "thigh_r"):
        d = d.delete(side_root)
    d = d.duplicate_mirrored("clavicle_l").duplicate_mirrored("thigh_l")
    for name in body.segment_names:
        a, b = d.segment(name), body.segment(name)
        assert (a.name, a.parent, a.joint, a.points) == (b.name, b.parent, b.joint, b.points), name
        np.testing.assert_allclose(a.anchor.translation, b.anchor.translation, atol=1e-15)
        np.testing.assert_allclose(a.anchor.rotation, b.anchor.rotation, atol=1e-15)
        for x, y in zip(a.axes, b.axes):
            assert (x.axis, x.locked, x.circular) == (y.axis, y.locked, y.circular)
            assert x.lower == pytest.approx(y.lower) and x.upper == pytest.approx(y.upper)
        for x, y in zip(a.shapes, b.shapes):
            assert type(x) is type(y)
            np.testing.assert_allclose(x.placement.matrix(), y.placement.matrix(), atol=1e-12)
    assert d.to_body().dof_names == body.dof_names


def test_mirror_limits_shapes_and_pose():
    d = three_segments()
    m = d.duplicate_mirrored("thigh_l")
    assert m.names == ("pelvis", "thigh_l", "shank_l", "thigh_r", "shank_r")
    left, right = m.segment("thigh_l"), m.segment("thigh_r")
    assert right.parent == "pelvis" and m.segment("shank_r").parent == "thigh_r"
    assert right.anchor == Placement((0.09, 0.0, 0.0), (0.0, -0.1, -0.2))
    assert right.axis("rx") == left.axis("rx")  # flexion keeps its limits
    assert (right.axis("ry").lower, right.axis("ry").upper) == (math.radians(-45), math.radians(25))
    assert (right.axis("rz").lower, right.axis("rz").upper) == (math.radians(-40), math.radians(45))
    assert right.shapes[0].placement == Placement((0.01, 0.0, 0.0), (math.pi, 0.0, -0.3))
    assert (right.shapes[0].r1, right.shapes[0].r2, right.shapes[0].h) == (0.075, 0.08, 0.4)
    assert right.points == (EvalPoint("hip_r", (0.005, 0.0, 0.0)),)
    # geometry: a pose and its mirror pose (rx, -ry, -rz) put the two limbs in mirror positions
    body = m.to_body()
    q = body.rest_state()
    for side, sign in (("l", 1.0), ("r", -1.0)):
        q[body.dof(f"thigh_{side}.rx")] = 0.4
        q[body.dof(f"thigh_{side}.ry")] = sign * 0.2
        q[body.dof(f"thigh_{side}.rz")] = sign * -0.3
        q[body.dof(f"shank_{side}.rx")] = -0.5
    T, P = forward_kinematics(body, q)
    M = np.diag([-1.0, 1.0, 1.0, 1.0])
    root = T[0]
    for name in ("thigh", "shank"):
        Tl = np.linalg.inv(root) @ T[body.segment_index(f"{name}_l")]
        Tr = np.linalg.inv(root) @ T[body.segment_index(f"{name}_r")]
        np.testing.assert_allclose(M @ Tl @ M, Tr, atol=1e-12)


def test_mirror_refusals():
    d = three_segments()
    with pytest.raises(ModelError, match="root"):
        d.duplicate_mirrored("pelvis")
    m = d.duplicate_mirrored("thigh_l")
    with pytest.raises(ModelError, match="exists already"):
        m.duplicate_mirrored("thigh_l")
    plain = d.add_child("pelvis", "tail")
    with pytest.raises(ModelError, match="side marker"):
        plain.duplicate_mirrored("tail")


def test_duplicate_makes_unique_names():
    d = three_segments().duplicate("thigh_l")
    assert d.names == ("pelvis", "thigh_l", "shank_l", "thigh_l_copy", "shank_l_copy")
    assert d.segment("thigh_l_copy").points[0].name == "hip_l_copy"
    d2 = d.duplicate("thigh_l")
    assert "thigh_l_copy2" in d2.names
    d2.to_body()


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda d: d.update_axis("thigh_l", "rx", lower=math.radians(100), upper=math.radians(50)), "above upper"),
        (lambda d: d.update_axis("thigh_l", "rx", lower=math.radians(100)), "above upper"),
        (lambda d: d.update_axis("thigh_l", "tx", lower=-1.0), "only the root"),
        (lambda d: d.update_axis("pelvis", "tx", circular=True), "circular"),
        (lambda d: d.update_shape("thigh_l", 0, r1=-0.1), "positive"),
        (lambda d: d.update_shape("thigh_l", 0, r1=0.0), "positive"),
        (lambda d: d.update_shape("thigh_l", 0, a=0.1), "no field"),
        (lambda d: d.update_shape("thigh_l", 3, r1=0.1), "no shape number"),
        (lambda d: d.rename("thigh_l", "shank_l"), "exists"),
        (lambda d: d.add_point("shank_l", EvalPoint("hip_l")), "exists"),
        (lambda d: d.set_point("thigh_l", 0, EvalPoint("bad name")), "white space"),
        (lambda d: d.set_joint_name("shank_l", "thigh_l"), "already used"),
        (lambda d: d.set_anchor("thigh_l", Placement((math.nan, 0, 0))), "finite"),
        (lambda d: d.update_shape("thigh_l", 0, r1=50.0), r"elliptic cylinder r1 must be from 0.001 to 1 m, got 50.0"),
        (lambda d: d.update_shape("thigh_l", 0, r2=1e-300), r"elliptic cylinder r2 must be from 0.001 to 1 m"),
        (lambda d: d.update_shape("thigh_l", 0, h=2.5), r"elliptic cylinder h must be from 0.001 to 2 m"),
        (
            lambda d: d.update_shape("thigh_l", 0, placement=Placement((0, 0, 3.5))),
            r"elliptic cylinder placement translation \(0, 0, 3.5\) is 3.5 m from its frame's origin; at most 3 m",
        ),
        (lambda d: d.set_shape_kind("thigh_l", 0, "sphere").update_shape("thigh_l", 0, r=1.5), "sphere r must be from"),
        (
            lambda d: d.set_anchor("shank_l", Placement((0.0, 0.0, -4.0))),
            r"segment 'shank_l': anchor translation \(0, 0, -4\) is 4 m from its frame's origin; at most 3 m",
        ),
        (lambda d: d.set_anchor("pelvis", Placement((2000.0, 0.0, 0.0))), "at most 1000 m is allowed"),
        (lambda d: d.update_axis("pelvis", "tx", lower=-1e6), "lower -1e\\+06 m is more than 1000 m"),
        (lambda d: d.set_point("thigh_l", 0, EvalPoint("hip_l", (0, 5, 0))), "point 'hip_l' position .* 5 m"),
        (lambda d: d.rename_model(""), "empty"),
    ],
)
def test_refused_edits_leave_the_draft_unchanged(change, match):
    d = three_segments()
    before = d
    with pytest.raises(ModelError, match=match):
        change(d)
    assert d == before and d.to_body() == before.to_body()


def test_axis_updates():
    d = three_segments()
    d2 = d.update_axis("shank_l", "rx", locked=True, value=0.3)
    assert d2.segment("shank_l").axis("rx").locked and "shank_l.rx" not in d2.to_body().dof_names
    d3 = d.update_axis("shank_l", "rx", lower=-math.pi, upper=math.pi, locked=True)  # = absent
    assert d3.segment("shank_l").axis("rx") is None
    d4 = d3.update_axis("shank_l", "rx", locked=False, lower=-1.0, upper=0.5)
    assert d4.segment("shank_l").axis("rx") == JointAxis("rx", -1.0, 0.5)


def test_shapes_and_points():
    d = three_segments()
    d = d.add_shape("shank_l", Sphere(0.05, Placement((0, 0, -0.4))))
    assert [s.kind for s in d.segment("shank_l").shapes] == ["elliptic_cylinder", "sphere"]
    d = d.set_shape_kind("shank_l", 0, "box")
    assert isinstance(d.segment("shank_l").shapes[0], Box)
    assert d.segment("shank_l").shapes[0].placement == Placement(rotation=(math.pi, 0.0, 0.0))
    d = d.update_shape("shank_l", 1, r=0.06, placement=Placement((0, 0.01, -0.4)))
    assert d.segment("shank_l").shapes[1] == Sphere(0.06, Placement((0, 0.01, -0.4)))
    d = d.remove_shape("shank_l", 0)
    assert len(d.segment("shank_l").shapes) == 1
    d = d.add_point("shank_l")
    pname = d.segment("shank_l").points[0].name
    d = d.set_point("shank_l", 0, EvalPoint("knee_l", (0, 0, 0.01)))
    assert d.to_body().point_names == ("hip_l", "knee_l") and pname != "knee_l"
    d = d.remove_point("shank_l", 0)
    assert d.to_body().point_names == ("hip_l",)


def test_mirror_name_rules():
    assert mirror_name("foot_r") == "foot_l"
    assert mirror_name("Thigh.L") == "Thigh.R"
    assert mirror_name("l_hand") == "r_hand"
    assert mirror_name("RightUpLeg") == "LeftUpLeg"
    assert mirror_name("upright") is None and mirror_name("head") is None
