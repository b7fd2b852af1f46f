"""ASF/AMC reader: a hand-computed synthetic skeleton, errors, the shared files."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from core.errors import MocapFileError
from core.mocap import read_amc, read_asf

#: Root, a femur pointing down and a tibia pointing forward (+z), 9 units each
#: (9 × 0.0254 / 0.45 = 0.508 m).  The femur's dofs are listed "rz rx" (rz is
#: applied first); the tibia's local frame is turned 90° about z, so its rx
#: turns about the parent's y axis.
ASF = """# a test skeleton
:version 1.10
:name test
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
   free text : with a colon
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0 -2 0
     length 9
     axis 0 0 0 XYZ
     dof rz rx
     limits (-60.0 70.0)
            (-160.0 20.0)
  end
  begin
     id 2
     name ltibia
     direction 0 0 1
     length 9
     axis 0 0 90 XYZ
     dof rx
  end
:hierarchy
  begin
    root lfemur
    lfemur ltibia
  end
"""

#: Frame 1 at rest, 18 units (1.016 m) up; frame 2: root rz 90, femur rz 90 then rx 90, tibia rx 90.
AMC = """#!OML:ASF test.asf
:FULLY-SPECIFIED
:DEGREES
1
root 0 18 0 0 0 0
lfemur 0 0
ltibia 0
2
root 0 18 0 0 0 90
lfemur 90 90
ltibia 90
"""

# By hand (ASF y-up axes, metres; u = 0.508):
#   frame 1: root (0, 1.016, 0); femur end = root + u (0,-1,0); tibia end = femur end + u (0,0,1).
#   frame 2: femur G = Rz90 @ (Rx90 @ Rz90): Rz90 (0,-1,0) = (1,0,0), Rx90 -> (1,0,0), Rz90 -> (0,1,0),
#            so the femur end is root + u (0,1,0) = (0, 1.524, 0);
#            tibia local C Rx90 C^T = Ry90 (C = Rz90): Ry90 (0,0,1) = (1,0,0), then the femur's
#            G: Rz90 -> (0,1,0), Rx90 -> (0,0,1), Rz90 -> (0,0,1): tibia end = (0, 1.524, 0.508).
U = 9 * 0.0254 / 0.45
ASF_Y_UP = np.array(
    [
        [[0, 2 * U, 0], [0, U, 0], [0, U, U]],
        [[0, 2 * U, 0], [0, 3 * U, 0], [0, 3 * U, U]],
    ]
)


@pytest.fixture
def skeleton(tmp_path):
    path = tmp_path / "test.asf"
    path.write_text(ASF)
    return read_asf(path)


def _write(tmp_path, text: str, name: str = "test.amc", encoding: str = "latin-1"):
    path = tmp_path / name
    path.write_text(text, encoding=encoding)
    return path


def test_skeleton_fields(skeleton):
    assert skeleton.names == ("root", "lfemur", "ltibia")
    assert skeleton.length_unit == pytest.approx(0.0254 / 0.45)
    assert skeleton.angle_unit == pytest.approx(math.pi / 180)
    assert skeleton.root_order == ("tx", "ty", "tz", "rx", "ry", "rz")
    femur, tibia = skeleton.bones
    assert femur.parent == "root" and tibia.parent == "lfemur" and femur.dofs == ("rz", "rx")
    np.testing.assert_allclose(femur.direction, [0, -1, 0])  # normalised
    assert femur.length == pytest.approx(U)


def test_synthetic_positions_by_hand(tmp_path, skeleton):
    m = read_amc(_write(tmp_path, AMC), skeleton, fps=60.0)
    assert m.names == ("root", "lfemur", "ltibia") and m.parents.tolist() == [-1, 0, 1]
    assert m.fps == 60.0 and m.kind == "skeleton"
    np.testing.assert_allclose(m.positions, ASF_Y_UP[..., [2, 0, 1]], atol=1e-12)  # (z, x, y): z up


def test_radians_and_latin1(tmp_path, skeleton):
    text = AMC.replace(":DEGREES", ":RADIANS").replace("90", repr(math.pi / 2))
    text = text.replace("#!OML:ASF test.asf", "#!OML:ASF f\xfcr Bonn.asf")
    m = read_amc(_write(tmp_path, text), skeleton)
    np.testing.assert_allclose(m.positions, ASF_Y_UP[..., [2, 0, 1]], atol=1e-12)


AMC_ERRORS = [
    (lambda t: t.replace("ltibia 90", "lknee 90"), "line 11: unknown bone 'lknee'"),
    (lambda t: t.replace("ltibia 90\n", ""), "line 8: frame 2 lacks ltibia (truncated file?)"),
    (lambda t: t.replace("ltibia 0\n", ""), "line 4: frame 1 lacks ltibia"),
    (lambda t: t.replace("lfemur 90 90", "lfemur 90"), "line 10: 'lfemur' needs 2 values, found 1"),
    (lambda t: t.replace("lfemur 90 90", "lfemur 90 9O"), "line 10: lfemur: '9O' is not a number"),
    (lambda t: t.replace("lfemur 90 90", "lfemur 90 inf"), "line 10: lfemur: 'inf' is not a finite number"),
    (lambda t: t.replace("\n2\n", "\n3\n"), "line 8: frame 3 does not follow frame 1"),
    (lambda t: t.replace("ltibia 90", "ltibia 90\nlfemur 1 2"), "line 12: bone 'lfemur' appears twice in frame 2"),
    (lambda t: t.replace("ltibia 90", "ltibia 90\n:DEGREES"), "line 12: header keyword ':DEGREES' after"),
    (lambda t: t.split("1\nroot")[0], "no frames"),
    (lambda t: t.replace("\n1\n", "\n"), "line 4: expected a frame number before 'root'"),
]


@pytest.mark.parametrize("edit, message", AMC_ERRORS, ids=[m for _, m in AMC_ERRORS])
def test_amc_errors(tmp_path, skeleton, edit, message):
    path = _write(tmp_path, edit(AMC))
    with pytest.raises(MocapFileError) as info:
        read_amc(path, skeleton)
    assert str(info.value).startswith(f"{path}: ")
    assert message in str(info.value)


ASF_ERRORS = [
    (lambda t: t.replace(":hierarchy", ":hierarchie"), "no :hierarchy section"),
    (lambda t: t.replace(":bonedata", ":bones"), "no :bonedata section"),
    (lambda t: t.replace("    lfemur ltibia\n", ""), "does not connect these bones to the root: ltibia"),
    (
        lambda t: t.replace("    lfemur ltibia\n", "    lfemur ltibia\n    root ltibia\n"),
        "more than one parent: ltibia",
    ),
    (lambda t: t.replace("root lfemur", "root lfemur lhand"), "line 36: unknown bone 'lhand' in :hierarchy"),
    (lambda t: t.replace("direction 0 -2 0", "direction 0 -2"), "line 19: direction of lfemur: expected 3 numbers"),
    (lambda t: t.replace("direction 0 -2 0", "direction 0 0 0"), "line 19: direction of lfemur is not a direction"),
    (
        lambda t: t.replace("length 9\n     axis 0 0 0", "length -9\n     axis 0 0 0"),
        "line 20: length of lfemur is negative or too large",
    ),
    (lambda t: t.replace("axis 0 0 90 XYZ", "axis 0 0 90 XYW"), "line 31: axis of ltibia: expected three angles"),
    (lambda t: t.replace("dof rx\n", "dof rx tx\n"), "line 32: dof of ltibia: expected some of rx ry rz"),
    (lambda t: t.replace("     name ltibia\n", ""), "line 26: the bone that begins here has no 'name'"),
    (lambda t: t.replace("name ltibia", "name lfemur"), "line 28: bone name 'lfemur' used twice"),
    (lambda t: t.replace("  end\n:hierarchy", ":hierarchy"), "truncated: the last bone has no 'end'"),
    (lambda t: t.replace("length 0.45", "length 0"), "line 6: length unit must be a positive number"),
    (lambda t: t.replace("angle deg", "angle grad"), "line 7: angle unit must be 'deg' or 'rad'"),
    (lambda t: t.replace("order TX TY TZ RX RY RZ", "order TX TY TZ RX RX RZ"), "line 11: root order must list"),
    (lambda t: t.replace("   orientation 0 0 0\n", ""), ":root has no 'orientation' line"),
    (lambda t: "junk\n" + t, "line 1: expected a ':keyword' section line"),
    (lambda t: t + ":units\n", "section :units appears twice"),
]


@pytest.mark.parametrize("edit, message", ASF_ERRORS, ids=[m for _, m in ASF_ERRORS])
def test_asf_errors(tmp_path, edit, message):
    path = _write(tmp_path, edit(ASF), "bad.asf", "utf-8")
    with pytest.raises(MocapFileError) as info:
        read_asf(path)
    assert str(info.value).startswith(f"{path}: ")
    assert message in str(info.value)


def test_sizes_beyond_a_person_are_refused_at_their_line(tmp_path, skeleton):
    path = _write(tmp_path, ASF.replace("length 0.45", "length 1e-300"), "huge.asf", "utf-8")
    with pytest.raises(MocapFileError, match=r"huge.asf: line 20: length of lfemur is 2.29e\+299 m .*at most 10 m"):
        read_asf(path)
    path = _write(
        tmp_path, ASF.replace("length 9\n     axis 0 0 0", "length 200\n     axis 0 0 0"), "long.asf", "utf-8"
    )
    with pytest.raises(MocapFileError, match="line 20: length of lfemur is 11.3 m"):
        read_asf(path)
    amc = _write(tmp_path, AMC.replace("root 0 18", "root 0 1e10"))
    with pytest.raises(
        MocapFileError,
        match=rf"^{re.escape(str(amc))}: line 5: root ty is 5.64e\+08 m .*"
        r"at most 1000 m is allowed",
    ):
        read_amc(amc, skeleton)
    for fps in (0.0, 1e-3, 1e6, math.inf):
        with pytest.raises(ValueError, match="fps must be from 0.1 to 100000"):
            read_amc(_write(tmp_path, AMC), skeleton, fps=fps)


def test_asf_encoding_and_io_errors(tmp_path):
    path = tmp_path / "bad.asf"
    path.write_bytes(ASF.replace("test", "t\xe9st").encode("latin-1"))
    with pytest.raises(MocapFileError, match="line 1: byte 0xe9 is not utf-8 text"):
        read_asf(path)
    with pytest.raises(MocapFileError, match="missing.asf: no such ASF file"):
        read_asf(tmp_path / "missing.asf")


# ----------------------------------------------------------------------------- the shared files

SHARED = [
    ("cmu_asfamc", "backflip", "backflip"),
    ("cmu_asfamc", "charleston", "charleston1"),
    ("cmu_asfamc", "charleston", "charleston2"),
    ("cmu_asfamc", "lambada", "lambada"),
    ("cmu_asfamc", "pirouette", "pirouette"),
    ("cmu_asfamc", "zombie", "zombie"),
    ("hdm05_pair", "HDM_dg", "HDM_dg_06-03_03_120"),
]


@pytest.mark.parametrize("folder, asf, amc", SHARED, ids=[s[2] for s in SHARED])
def test_shared_asf_amc_files(mocap, folder, asf, amc):
    skeleton = read_asf(mocap / folder / f"{asf}.asf")
    assert skeleton.length_unit == pytest.approx(0.0254 / 0.45)  # ":units length 0.45"
    assert len(skeleton.bones) == 30
    m = read_amc(mocap / folder / f"{amc}.amc", skeleton)
    assert m.fps == 120.0 and m.n_frames > 200 and len(m.names) == 31
    assert np.isfinite(m.positions).all()
    for side in "lr":
        thigh = np.linalg.norm(m.joint(f"{side}femur") - m.joint(f"{side}hipjoint"), axis=1)
        assert 0.3 < thigh.min() and thigh.max() < 0.55
    head_up = m.joint("head")[:, 2] > m.joint("root")[:, 2]
    feet_down = m.joint("root")[:, 2] > np.maximum(m.joint("ltibia")[:, 2], m.joint("rtibia")[:, 2])
    assert np.mean(head_up & feet_down) > 0.8  # z up (the backflip spends some frames upside down)
    assert np.all(m.positions[..., 2].min(axis=1) > -0.1)
