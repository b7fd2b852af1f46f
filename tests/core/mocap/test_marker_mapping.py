"""A lab's own marker set named in a marker mapping file (TOML): the HDM05 take read through a mapping that
uses its own marker names gives the built-in truth where the same formula is used, and the built-in truth
less the built-in offsets elsewhere; a renamed copy reads with a mapping of the new names; bad mapping files
are refused naming the file and the problem; ``scene from-mocap --markers`` uses one and records it."""

from __future__ import annotations

import json
import warnings

import c3d
import numpy as np
import pytest

from core.cli import main
from core.errors import MocapFileError
from core.mocap import EVAL_JOINTS, load_eval_joints
from core.mocap.load import read_eval_joints
from core.mocap.mapping import (
    ANKLE_WIDTH_HALF,
    ELBOW_IN,
    KNEE_WIDTH_HALF,
    SHOULDER_DOWN,
    SHOULDER_OUT,
    WRIST_DISTAL,
    WRIST_PALMAR,
    MarkerMapping,
    load_marker_mapping,
)

#: The built-in CMU/HDM05 rules as a mapping file: the means are exact, the hips by the same regression.
HDM05_MAPPING = """\
# the CMU / HDM05 marker set
[joints]
pelvis = ["LFWT", "RFWT", "LBWT", "RBWT"]
thorax = ["C7", "CLAV"]
head = ["LFHD", "RFHD", "LBHD", "RBHD"]
shoulder_l = "LSHO"
elbow_l = "LELB"
wrist_l = ["LWRA", "LWRB"]
shoulder_r = "RSHO"
elbow_r = "RELB"
wrist_r = ["RWRA", "RWRB"]
knee_l = "LKNE"
ankle_l = "LANK"
knee_r = "RKNE"
ankle_r = "RANK"

[hips]
asis = ["LFWT", "RFWT"]
psis = ["LBWT", "RBWT"]
"""
#: Joints where the mapping uses the built-in formula.
SAME = ("pelvis", "thorax", "head", "hip_l", "hip_r")
#: The others: the built-in joint's distance from the marker (mean) the mapping names, metres.
OFFSETS = {
    "shoulder": float(np.hypot(SHOULDER_DOWN, SHOULDER_OUT)),
    "elbow": ELBOW_IN,
    "wrist": float(np.hypot(WRIST_DISTAL, WRIST_PALMAR)),
    "knee": KNEE_WIDTH_HALF,
    "ankle": ANKLE_WIDTH_HALF,
}
#: A lab's names for the HDM05 markers (the rest as they are).
RENAMED = {"LFWT": "L_ASIS", "RFWT": "R_ASIS", "LBWT": "L_PSIS", "RBWT": "R_PSIS", "C7": "C7_spine", "LKNE": "KneeL"}


def _markers(path):
    """Labels (prefix-free), points ``(T, N, 5)`` in millimetres and rate of a C3D file, as ``c3d`` reads them."""
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = c3d.Reader(f)
        labels = [label.strip().rsplit(":", 1)[-1] for label in reader.point_labels]
        points = np.array([p[:, :5] for _, p, _ in reader.read_frames()])
        return labels, points, float(reader.point_rate)


def _write_c3d(path, labels, points, rate) -> None:
    writer = c3d.Writer(point_rate=rate, point_units="mm  ")
    writer.set_point_labels(labels)
    writer.add_frames([(frame.astype(np.float32), np.zeros((0, 0), np.float32)) for frame in points])
    with open(path, "wb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        writer.write(f)


def _write(tmp_path, text, name="map.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def take(mocap):
    path = mocap / "hdm05_pair" / "HDM_dg_06-03_03_120.c3d"
    return path, load_eval_joints(path)[0]


def _index(*names):
    return [EVAL_JOINTS.index(n) for n in names]


def test_a_mapping_of_the_hdm05_names_gives_the_built_in_truth(take, tmp_path):
    path, builtin = take
    mapping = _write(tmp_path, HDM05_MAPPING)
    joints, names, fps = load_eval_joints(path, markers=mapping)
    assert names == EVAL_JOINTS and fps == 120.0 and joints.shape == builtin.shape
    same = _index(*SAME)
    assert np.array_equal(np.isnan(joints[:, same]), np.isnan(builtin[:, same]))
    np.testing.assert_allclose(joints[:, same], builtin[:, same], rtol=0, atol=1e-12)
    # the other joints are the markers themselves: the built-in joint lies its rule's offset away
    for joint in EVAL_JOINTS:
        if joint in SAME:
            continue
        k = EVAL_JOINTS.index(joint)
        d = np.linalg.norm(joints[:, k] - builtin[:, k], axis=1)
        np.testing.assert_allclose(d[np.isfinite(d)], OFFSETS[joint[:-2]], rtol=1e-9, err_msg=joint)
    # read_eval_joints and load_eval_joints agree, and the how names the mapping file
    j2, _, _, how = read_eval_joints(path, markers=mapping)
    np.testing.assert_array_equal(joints, j2)
    assert how["markers"] == str(mapping.resolve())
    # an already read mapping is used as is
    np.testing.assert_array_equal(load_eval_joints(path, markers=load_marker_mapping(mapping))[0], joints)


def test_the_default_reading_is_unchanged(take):
    path, builtin = take
    _, _, _, how = read_eval_joints(path)
    assert "markers" not in how
    np.testing.assert_array_equal(read_eval_joints(path)[0], builtin)


def test_hips_in_joints_and_a_sacrum_marker(take, tmp_path):
    path, builtin = take
    # hips named directly: the markers' means (here the pelvis markers of one side)
    text = HDM05_MAPPING.split("[hips]")[0] + 'hip_l = ["LFWT", "LBWT"]\nhip_r = ["RFWT", "RBWT"]\n'
    joints = load_eval_joints(path, markers=_write(tmp_path, text))[0]
    lf_lb = joints[:, EVAL_JOINTS.index("hip_l")]
    rf_rb = joints[:, EVAL_JOINTS.index("hip_r")]
    np.testing.assert_allclose(0.5 * (lf_lb + rf_rb), joints[:, EVAL_JOINTS.index("pelvis")], atol=1e-12)
    # a single sacrum marker standing for both PSIS markers: the back midpoint moves to it
    text = HDM05_MAPPING.replace('psis = ["LBWT", "RBWT"]', 'sacrum = "LBWT"')
    sacrum = load_eval_joints(path, markers=_write(tmp_path, text, "sacr.toml"))[0]
    hips = _index("hip_l", "hip_r")
    d = np.nanmax(np.linalg.norm(sacrum[:, hips] - builtin[:, hips], axis=2))
    assert 0.0 < d < 0.05  # a different pelvis frame, the same regression


def test_renamed_markers_read_with_a_mapping_of_the_new_names(take, tmp_path):
    path, builtin = take
    labels, points, rate = _markers(path)
    renamed = tmp_path / "lab.c3d"
    _write_c3d(renamed, [f"Subject:{RENAMED.get(label, label)}" for label in labels], points, rate)
    with pytest.raises(MocapFileError):
        load_eval_joints(renamed)  # no built-in set any more
    text = HDM05_MAPPING
    for old, new in RENAMED.items():
        text = text.replace(f'"{old}"', f'"{new}"')
    lab = load_eval_joints(renamed, markers=_write(tmp_path, text, "lab.toml"))[0]
    original = load_eval_joints(path, markers=_write(tmp_path, HDM05_MAPPING))[0]
    assert np.array_equal(np.isnan(lab), np.isnan(original))
    d_cm = np.nanmax(np.linalg.norm(lab - original, axis=2)) * 100.0
    assert d_cm < 0.01, d_cm  # float32 millimetres in the copy
    same = _index(*SAME)
    assert np.nanmax(np.linalg.norm(lab[:, same] - builtin[:, same], axis=2)) < 0.01


def test_a_marker_the_file_lacks_names_the_marker_and_both_files(take, tmp_path):
    path, _ = take
    mapping = _write(tmp_path, HDM05_MAPPING.replace('"LSHO"', '"LSHOULDER"').replace('"RELB"', '"relb"'))
    with pytest.raises(MocapFileError) as info:
        load_eval_joints(path, markers=mapping)
    message = str(info.value)
    assert message.startswith(f"{mapping}: ")
    assert "LSHOULDER relb" in message and str(path) in message
    assert "relb (the file has RELB)" in message  # names match exactly, case included


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda t: t.replace('elbow_l = "LELB"', 'elbow_x = "LELB"'), "unknown joint(s) 'elbow_x'"),
        (lambda t: t.replace('elbow_l = "LELB"\n', ""), "missing joint(s) elbow_l"),
        (lambda t: t.split("[hips]")[0], "missing joint(s) hip_l hip_r (or give the hips by a [hips] table)"),
        (lambda t: t.replace('"LKNE"', "[]"), "knee_l: the list of markers is empty"),
        (lambda t: t.replace('"LKNE"', "3"), "knee_l: expected a marker name or a list of them, got int 3"),
        (lambda t: t.replace('"LKNE"', '["LKNE", 2]'), "knee_l: marker names must be non-empty strings"),
        (lambda t: t.replace('"LKNE"', '""'), "knee_l: marker names must be non-empty strings"),
        (lambda t: t + 'hip_l = "LFWT"\n', "[hips]: unknown key(s) 'hip_l'"),  # a joint under [hips]
        (lambda t: t.replace("[joints]\n", "[joints]\nhip_l = 'LFWT'\n"), "the hips are given twice"),
        (lambda t: t.replace('psis = ["LBWT", "RBWT"]', ""), "exactly one of psis = [left, right] or sacrum"),
        (lambda t: t + 'sacrum = "SACR"\n', "exactly one of psis = [left, right] or sacrum"),
        (lambda t: t.replace('asis = ["LFWT", "RFWT"]', 'asis = ["LFWT"]'), "asis: expected two marker names"),
        (lambda t: t.replace('asis = ["LFWT", "RFWT"]', ""), "missing asis"),
        (lambda t: t + "depth = 3\n", "[hips]: unknown key(s) 'depth'"),
        (lambda t: t + "[offsets]\nknee_l = 1\n", "unknown table or key(s) 'offsets'"),
        (lambda t: "joints = 1\n", "expected a [joints] table"),
        (lambda t: t.replace("[joints]", "[joints"), "not a valid TOML file"),
    ],
)
def test_bad_mapping_files_are_refused_naming_the_file(tmp_path, edit, expected):
    text = edit(HDM05_MAPPING)
    path = _write(tmp_path, text)
    with pytest.raises(MocapFileError) as info:
        load_marker_mapping(path)
    assert str(info.value).startswith(f"{path}: ") and info.value.path == str(path)
    assert expected in str(info.value), str(info.value)


def test_a_missing_mapping_file_and_a_bad_mapping_in_code(tmp_path):
    with pytest.raises(MocapFileError, match="cannot read the marker mapping"):
        load_marker_mapping(tmp_path / "none.toml")
    with pytest.raises(MocapFileError, match="missing joint"):
        MarkerMapping({"pelvis": ("A",)})
    with pytest.raises(MocapFileError, match="expected a marker name or a non-empty list"):
        MarkerMapping({j: () for j in EVAL_JOINTS})
    with pytest.raises(MocapFileError, match="expected a dict"):
        MarkerMapping([("pelvis", ("A",))])


def test_scene_from_mocap_takes_a_marker_mapping(take, tmp_path):
    path, _ = take
    mapping = _write(tmp_path, HDM05_MAPPING)
    small = ["--frames", "2", "--voxel", "0.05", "--cameras", "4"]
    out = tmp_path / "scene"
    assert main(["scene", "from-mocap", str(path), "--out", str(out), *small, "--markers", str(mapping)]) == 0
    source = json.loads((out / "scene.json").read_text())["source"]
    assert source["markers"] == str(mapping.resolve())
    truth = np.load(out / "truth.npz")["joints"]
    expected = load_eval_joints(path, fps=30.0, markers=mapping)[0][:2]
    np.testing.assert_allclose(truth, expected, atol=1e-6)
    bad = _write(tmp_path, HDM05_MAPPING.replace('"LSHO"', '"NOPE"'), "bad.toml")
    assert main(["scene", "from-mocap", str(path), "--out", str(tmp_path / "b"), *small, "--markers", str(bad)]) == 1
