"""Reading options of motion-capture files: a BVH's unit, an AMC's skeleton and frame rate."""

import json

import numpy as np
import pytest

from core.cli import main
from core.errors import MocapFileError
from core.mocap.load import load_eval_joints, load_motion, parse_unit, read_eval_joints, read_motion

BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Knee
  {
    OFFSET 0 -5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -170 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.01
0 180 0 0 0 0 0 0 0
10 180 0 0 0 0 0 0 0
"""

ASF = """:version 1.10
:name leg
:units
  mass 1.0
  length 0.45
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0 -1 0
     length 9
     axis 0 0 0 XYZ
     dof rx
  end
:hierarchy
  begin
    root lfemur
  end
"""

AMC = """:FULLY-SPECIFIED
:DEGREES
1
root 0 18 0 0 0 0
lfemur 0
2
root 1 18 0 0 0 0
lfemur 10
3
root 2 18 0 0 0 0
lfemur 20
"""


def test_parse_unit():
    assert parse_unit("m") == 1.0 and parse_unit("CM") == 0.01 and parse_unit("mm") == 0.001
    assert parse_unit("in") == 0.0254 and parse_unit("0.056444") == 0.056444 and parse_unit(0.5) == 0.5
    for bad in ("furlong", "0", "-1", "nan", "1e9"):
        with pytest.raises(ValueError, match="unit must be m, cm, mm, in or a number of metres per unit"):
            parse_unit(bad)


def test_bvh_unit_given_or_guessed(tmp_path):
    p = tmp_path / "leg.bvh"
    p.write_text(BVH)
    guessed, how = read_motion(p)
    assert how == {"format": "bvh", "unit": "cm", "metres_per_unit": 0.01, "unit_from": "guessed"}
    mm, how = read_motion(p, unit="mm")
    assert how["unit"] == "mm" and how["unit_from"] == "given"
    np.testing.assert_allclose(mm.positions * 10, guessed.positions)
    odd, how = read_motion(p, unit=0.02)
    assert how["unit"] == "0.02 m" and how["metres_per_unit"] == 0.02
    np.testing.assert_allclose(odd.positions, 2 * guessed.positions)
    np.testing.assert_allclose(load_motion(p, unit="in").positions, guessed.positions * 2.54)
    with pytest.raises(ValueError, match="unit must be"):
        read_motion(p, unit="yard")
    with pytest.raises(ValueError, match="asf and amc_fps are for AMC files; leg.bvh is not one"):
        read_motion(p, amc_fps=60)


def test_amc_with_its_skeleton_elsewhere_and_its_rate(tmp_path):
    (tmp_path / "skeletons").mkdir()
    (tmp_path / "motions").mkdir()
    asf = tmp_path / "skeletons" / "leg.asf"
    asf.write_text(ASF)
    amc = tmp_path / "motions" / "walk_01.amc"
    amc.write_text(AMC)
    with pytest.raises(MocapFileError, match="cannot tell which .asf skeleton belongs to this AMC"):
        read_motion(amc)
    motion, how = read_motion(amc, asf=asf, amc_fps=60)
    assert motion.fps == 60 and len(motion.positions) == 3
    assert how["asf"] == str(asf.resolve()) and how["fps"] == 60 and how["fps_from"] == "given"
    assert how["unit_from"] == "file" and how["metres_per_unit"] == pytest.approx(0.0254 / 0.45)
    assert read_motion(amc, asf=asf)[0].fps == 120 and read_motion(amc, asf=asf)[1]["fps_from"] == "default"
    # the root's x moves 1 unit a frame: 0.0564 m
    np.testing.assert_allclose(np.linalg.norm(np.diff(motion.positions[:, 0], axis=0), axis=1), 0.0254 / 0.45)
    with pytest.raises(ValueError, match="only BVH files need one"):
        read_motion(amc, asf=asf, unit="cm")
    with pytest.raises(ValueError, match="fps must be from"):
        read_motion(amc, asf=asf, amc_fps=0)


def test_defaults_unchanged(mocap):
    bvh = mocap / "cmu_bvh_131" / "131_01.bvh"
    joints, names, fps = load_eval_joints(bvh, fps=30.0)
    j2, n2, f2, how = read_eval_joints(bvh, fps=30.0)
    np.testing.assert_array_equal(joints, j2)
    assert (names, fps) == (n2, f2)
    assert how["unit"] == "CMU/Acclaim (inch / 0.45)" and how["unit_from"] == "guessed"


def _scene_json(folder):
    return json.loads((folder / "scene.json").read_text())["source"]


def test_scene_from_mocap_options_go_into_scene_json(mocap, tmp_path):
    bvh = mocap / "cmu_bvh_131" / "131_01.bvh"
    small = ["--frames", "2", "--voxel", "0.05", "--cameras", "4"]
    assert main(["scene", "from-mocap", str(bvh), "--out", str(tmp_path / "a"), *small]) == 0
    source = _scene_json(tmp_path / "a")
    assert source["unit"] == "CMU/Acclaim (inch / 0.45)" and source["unit_from"] == "guessed"
    given = ["--unit", str(0.0254 / 0.45)]
    assert main(["scene", "from-mocap", str(bvh), "--out", str(tmp_path / "b"), *small, *given]) == 0
    source = _scene_json(tmp_path / "b")
    assert source["unit_from"] == "given" and source["metres_per_unit"] == pytest.approx(0.0254 / 0.45)
    a = np.load(tmp_path / "a" / "truth.npz")["joints"]
    b = np.load(tmp_path / "b" / "truth.npz")["joints"]
    np.testing.assert_allclose(a, b)
    amc = mocap / "cmu_asfamc" / "charleston1.amc"
    asf = mocap / "cmu_asfamc" / "charleston.asf"
    opts = ["--asf", str(asf), "--amc-fps", "60"]
    assert main(["scene", "from-mocap", str(amc), "--out", str(tmp_path / "c"), *small, *opts]) == 0
    source = _scene_json(tmp_path / "c")
    assert source["asf"] == str(asf.resolve()) and source["amc_fps"] == 60 and source["amc_fps_from"] == "given"
    assert main(["scene", "from-mocap", str(amc), "--out", str(tmp_path / "d"), *small, "--unit", "cm"]) == 1


def test_scene_from_mocap_refuses_a_bad_unit(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["scene", "from-mocap", "x.bvh", "--out", str(tmp_path / "s"), "--unit", "parsec"])
    assert "unit must be m, cm, mm, in" in capsys.readouterr().err
