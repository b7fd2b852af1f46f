"""BVH reader: hand-computed synthetic files of both dialects, errors, the shared files."""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import MocapFileError
from core.mocap import read_bvh
from core.mocap.bvh import UNITS, guess_unit

#: A leg: root 'hips' (6 channels), 'knee' 40 cm below, its End Site 40 cm further.
#: Rotations in ZXY order.  Frame 0: rest at (10, 100, 20) cm.  Frame 1: hips
#: Zrotation 90 and Xrotation 90; knee Xrotation 90.
CMU_STYLE = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT knee
  {
    OFFSET 0 -40 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -40 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0083333
10 100 20 0 0 0 0 0 0
10 100 20 90 90 0 0 90 0
"""

# Frame 1 by hand (BVH axes, cm), R = Rz(90) @ Rx(90) for the hips:
#   Rx(90) (0,-40,0) = (0,0,-40);  Rz(90) (0,0,-40) = (0,0,-40)  -> knee = (10, 100, -20)
#   knee world rotation Rz90 Rx90 Rx90 = Rz90 Rx180:  Rx180 (0,-40,0) = (0,40,0);
#   Rz90 (0,40,0) = (-40,0,0)  -> knee_end = (-30, 100, -20)
# (an XYZ reading would put the knee at (50, 100, 20) instead).
CMU_STYLE_BVH_CM = [
    [[10, 100, 20], [10, 60, 20], [10, 20, 20]],
    [[10, 100, 20], [10, 100, -20], [-30, 100, -20]],
]

#: The Bandai Namco dialect: every joint has 6 channels (position first, then
#: rotations in YXZ order); the knee's OFFSET (0 7 0) is *replaced* by its
#: position channels (0 -40 0).  Frame 1: hips Yrotation 90, knee Zrotation 90.
SIX_CHANNELS = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT knee
  {
    OFFSET 0 7 0
    CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
    End Site
    {
      OFFSET 0 -40 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
0 90 0 0 0 0 0 -40 0 0 0 0
0 90 0 90 0 0 0 -40 0 0 0 90
"""

# Frame 1 by hand: Ry(90) leaves (0,-40,0) alone -> knee (0, 50, 0); knee world
# rotation Ry90 Rz90: Rz90 (0,-40,0) = (40,0,0), Ry90 (40,0,0) = (0,0,-40) -> end (0, 50, -40).
SIX_CHANNELS_BVH_CM = [
    [[0, 90, 0], [0, 50, 0], [0, 10, 0]],
    [[0, 90, 0], [0, 50, 0], [0, 50, -40]],
]


def _wombat(bvh_cm) -> np.ndarray:
    """BVH (x, y, z) in cm -> wombat (z, x, y) in m."""
    p = np.asarray(bvh_cm, dtype=float) * 0.01
    return p[..., [2, 0, 1]]


def _write(tmp_path, text: str, name: str = "test.bvh"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, expected, fps", [(CMU_STYLE, CMU_STYLE_BVH_CM, 120.0), (SIX_CHANNELS, SIX_CHANNELS_BVH_CM, 25.0)]
)
def test_synthetic_positions_by_hand(tmp_path, text, expected, fps):
    m = read_bvh(_write(tmp_path, text), unit=0.01)
    assert m.names == ("hips", "knee", "knee_end")
    assert m.parents.tolist() == [-1, 0, 1]
    assert m.kind == "skeleton" and m.fps == fps and m.n_frames == 2
    np.testing.assert_allclose(m.positions, _wombat(expected), atol=1e-12)


def test_frame_time_snaps_to_the_rate_it_was_rounded_from(tmp_path):
    def fps(frame_time: str) -> float:
        text = CMU_STYLE.replace("Frame Time: 0.0083333", f"Frame Time: {frame_time}")
        return read_bvh(_write(tmp_path, text), unit=0.01).fps

    assert fps("0.0333333") == 30.0
    assert fps(".0083333") == 120.0
    assert fps("0.0123") == 81.0  # 1/81 = 0.012346 rounds to it
    assert fps("0.01234") == pytest.approx(1 / 0.01234)  # too far from 1/81 for five decimals
    assert fps("8.3333e-3") == pytest.approx(1 / 8.3333e-3)  # no snapping in exponent notation


TWO_ROOTS = """HIERARCHY
ROOT a
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
}
ROOT b
{
  OFFSET 1 2 3
  CHANNELS 1 Yrotation
  End Site
  {
    OFFSET 0 0 10
  }
}
MOTION
Frames: 1
Frame Time: 0.01

5 6 7 90

"""


def test_crlf_blank_lines_and_several_roots(tmp_path):
    m = read_bvh(_write(tmp_path, TWO_ROOTS.replace("\n", "\r\n")), unit=0.01)
    assert m.names == ("a", "b", "b_end") and m.parents.tolist() == [-1, -1, 1] and m.fps == 100.0
    # b: translation (1, 2, 3), Ry(90) turns its End Site (0, 0, 10) into (10, 0, 0)
    np.testing.assert_allclose(m.positions[0], _wombat([[5, 6, 7], [1, 2, 3], [11, 2, 3]]), atol=1e-12)


BVH_ERRORS = [
    (lambda t: t.replace("MOTION", "MOTON"), "no MOTION section"),
    (lambda t: t.replace("Frames: 2", "Frames: 3"), "truncated: 'Frames: 3' but only 2 frame lines"),
    (lambda t: t.replace("Frames: 2", "Frames: 1"), "line 20: more frame lines"),
    (lambda t: t.replace("Frames: 2", "Frames: two"), "line 17: 'Frames:' must be a positive whole number"),
    (lambda t: t.replace("Frame Time: 0.0083333", "Frame Time: 0"), "line 18: Frame Time must be positive"),
    (lambda t: t.replace("10 100 20 90", "10 1OO 20 90"), "line 20: frame 1: '1OO' is not a number"),
    (lambda t: t.replace("10 100 20 90", "10 nan 20 90"), "line 20: frame 1: 'nan' is not a finite number"),
    (lambda t: t.replace("0 0 0 0 0 0\n", "0 0 0 0 0\n"), "line 19: frame 0 has 8 values, the hierarchy has 9"),
    (
        lambda t: t.replace("CHANNELS 3 Zrotation Xrotation", "CHANNELS 3 Zrotation Xrot"),
        "line 9: channel 'Xrot' of knee is unknown",
    ),
    (lambda t: t.replace("CHANNELS 3", "CHANNELS 9"), "line 9: channel count of knee: expected 0 to 6"),
    (
        lambda t: t.replace("CHANNELS 3 Zrotation Xrotation", "CHANNELS 3 Zrotation Zrotation"),
        "line 9: channel 'Zrotation' of knee is listed twice",
    ),
    (lambda t: t.replace("JOINT knee", "JOINT hips"), "joint names used twice: hips"),
    (
        lambda t: t.replace("OFFSET 0 -40 0\n    CHANNELS", "OFFSET 0 -4x0 0\n    CHANNELS"),
        "line 8: OFFSET of knee: '-4x0' is not a number",
    ),
    (lambda t: t.replace("  }\n}\nMOTION", "}\nMOTION"), "the hierarchy ends before the '}' that closes hips"),
    (lambda t: t.replace("End Site", "End Sight"), "line 10: expected 'Site', found 'Sight'"),
    (lambda t: t.replace("HIERARCHY", "HIERARCHIE"), "line 1: expected 'HIERARCHY'"),
    (
        lambda t: t.replace("10 100 20 90 90", "10 100 20 1e308 1e308").replace("OFFSET 0 -40", "OFFSET 1e308 -40"),
        "line 8: OFFSET of knee is 1e+306 m long (at 0.01 m per file unit); at most 10 m is allowed",
    ),
    (
        lambda t: t.replace("10 100 20 90", "1e8 100 20 90"),
        "line 20: frame 1: Xposition of hips is 1e+06 m (at 0.01 m per file unit); at most 1000 m is allowed",
    ),
    (
        lambda t: t.replace("OFFSET 0 0 0", "OFFSET 0 2e5 0"),
        "line 4: OFFSET of hips is 2e+03 m from the origin (at 0.01 m per file unit); at most 1000 m is allowed",
    ),
    (
        lambda t: t.replace("Frame Time: 0.0083333", "Frame Time: 1e300"),
        "line 18: Frame Time 1e+300 s is outside 1e-05 to 10 s (0.1 to 100000 frames per second)",
    ),
    (lambda t: t.replace("Frame Time: 0.0083333", "Frame Time: 1e-6"), "line 18: Frame Time 1e-06 s is outside"),
]


@pytest.mark.parametrize("edit, message", BVH_ERRORS, ids=[m for _, m in BVH_ERRORS])
def test_errors_name_file_line_and_problem(tmp_path, edit, message):
    path = _write(tmp_path, edit(CMU_STYLE))
    with pytest.raises(MocapFileError, match="^" + str(path).replace("\\", "\\\\") + ": ") as info:
        read_bvh(path, unit=0.01)
    assert message in str(info.value)
    assert info.value.path == str(path)


def test_io_and_encoding_errors(tmp_path):
    with pytest.raises(MocapFileError, match="missing.bvh: no such BVH file"):
        read_bvh(tmp_path / "missing.bvh")
    with pytest.raises(MocapFileError, match="is a folder, expected a BVH file"):
        read_bvh(tmp_path)
    path = tmp_path / "utf16.bvh"
    path.write_text(CMU_STYLE, encoding="utf-16")
    with pytest.raises(MocapFileError, match="line 1: binary data"):
        read_bvh(path)
    path.write_bytes(CMU_STYLE.replace("knee", "kn\xe9e").encode("latin-1"))
    with pytest.raises(MocapFileError, match="line 6: byte 0xe9 is not utf-8 text"):
        read_bvh(path)
    with pytest.raises(ValueError, match="unit"):
        read_bvh(_write(tmp_path, CMU_STYLE), unit=-1.0)


# ----------------------------------------------------------------------------- the shared files

BANDAI = [
    "bow_normal_001",
    "dance-short_normal_001",
    "dash_normal_001",
    "kick_normal_001",
    "punch_normal_001",
    "run_normal_001",
    "slash_normal_001",
    "walk-back_normal_001",
    "walk_angry_001",
    "walk_normal_001",
    "walk_normal_002",
    "walk_old_001",
    "walk_tired_001",
]
SHARED = [(f"bandai_namco/dataset-1_{name}.bvh", 30.0, ("UpperLeg_L", "LowerLeg_L"), "cm") for name in BANDAI] + [
    (f"cmu_bvh_131/131_0{k}.bvh", 120.0, ("LeftHip", "LeftKnee"), "CMU/Acclaim (inch / 0.45)") for k in (1, 2, 3)
]


@pytest.mark.parametrize("name, fps, thigh, unit", SHARED, ids=[s[0].split("/")[1] for s in SHARED])
def test_shared_bvh_files(mocap, name, fps, thigh, unit):
    m = read_bvh(mocap / name)
    assert m.fps == fps and m.kind == "skeleton"
    assert np.isfinite(m.positions).all()
    assert guess_unit(m.positions / UNITS[unit], m.parents)[0] == unit
    length = np.linalg.norm(m.joint(thigh[0]) - m.joint(thigh[1]), axis=1)
    assert 0.3 < length.min() and length.max() < 0.55
    extent = m.positions[..., 2].max(axis=1) - m.positions[..., 2].min(axis=1)
    assert 1.1 < np.median(extent) < 2.0  # z is up
    assert np.all(m.positions[..., 2].min(axis=1) > -0.1)  # on the floor, not under it


def test_bandai_position_channels_replace_the_offsets(mocap):
    m = read_bvh(mocap / "bandai_namco" / "dataset-1_walk_normal_002.bvh")
    hips = m.joint("Hips")
    assert 0.8 < np.median(hips[:, 2]) < 1.0  # adding OFFSET and channels would put the hips near 1.9 m
