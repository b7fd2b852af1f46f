"""C3D marker files named the Plug-in Gait way read as truth: the HDM05 take (the CMU/Vicon set) renamed to
Plug-in Gait names in a copy written with the ``c3d`` package, with a Nexus ``Subject:`` prefix, must give
the truth of the original; Vicon's modelled joint centres, where a file has them, are the joints."""

from __future__ import annotations

import warnings

import c3d
import numpy as np
import pytest

from core.mocap import EVAL_JOINTS, detect_family, load_eval_joints, read_c3d
from core.mocap.mapping import JOINT_CENTRES, PLUGIN_GAIT_MARKERS

#: CMU/Vicon name -> Plug-in Gait name, for the markers the two sets name differently (the rest alike:
#: LFHD RFHD LBHD RBHD C7 T10 CLAV STRN LSHO LUPA LELB LFRM LWRA LWRB LFIN LTHI LKNE LANK LHEE LTOE ...)
CMU_TO_PLUGIN_GAIT = {
    "LFWT": "LASI",  # front waist: the anterior superior iliac spines
    "RFWT": "RASI",
    "LBWT": "LPSI",  # back waist: the posterior superior iliac spines
    "RBWT": "RPSI",
    "RBAC": "RBAK",  # the asymmetry marker on the right scapula
    "LSHN": "LTIB",  # the shank (tibia) wand
    "RSHN": "RTIB",
}
HIPS = ("hip_l", "hip_r")


def _markers(path):
    """Labels (prefix-free) and points ``(T, N, 5)`` in millimetres of a C3D file, as the ``c3d`` package reads
    them, and its rate."""
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = c3d.Reader(f)
        labels = [label.strip().rsplit(":", 1)[-1] for label in reader.point_labels]
        points = np.array([p[:, :5] for _, p, _ in reader.read_frames()])
        return labels, points, float(reader.point_rate)


def _write(path, labels, points, rate) -> None:
    writer = c3d.Writer(point_rate=rate, point_units="mm  ")
    writer.set_point_labels(labels)
    writer.add_frames([(frame.astype(np.float32), np.zeros((0, 0), np.float32)) for frame in points])
    with open(path, "wb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        writer.write(f)


@pytest.fixture(scope="module")
def take(mocap):
    """The HDM05 C3D: its path, labels, points and rate, and its truth."""
    path = mocap / "hdm05_pair" / "HDM_dg_06-03_03_120.c3d"
    labels, points, rate = _markers(path)
    joints, names, fps = load_eval_joints(path)
    assert names == EVAL_JOINTS and fps == 120.0
    return path, labels, points, rate, joints


def _renamed(take, tmp_path, name="pig.c3d", extra=(), drop=()):
    """The take with Plug-in Gait labels (``Subject:`` prefix), without the markers ``drop``, with ``extra``
    ``(label, (T, 3) mm)`` points added; its path."""
    _, labels, points, rate, _ = take
    keep = [i for i, label in enumerate(labels) if label not in drop]
    names = [f"Subject:{CMU_TO_PLUGIN_GAIT.get(labels[i], labels[i])}" for i in keep]
    columns = [points[:, keep]]
    for label, xyz in extra:
        five = np.zeros((len(points), 1, 5))
        five[:, 0, :3] = np.nan_to_num(xyz)
        five[:, 0, 3] = np.where(np.isfinite(xyz).all(axis=1), 0.0, -1.0)
        names.append(f"Subject:{label}")
        columns.append(five)
    path = tmp_path / name
    _write(path, names, np.concatenate(columns, axis=1), rate)
    return path


def _difference_cm(a, b) -> np.ndarray:
    """Largest distance per joint (cm) over the frames where both are known."""
    d = np.linalg.norm(a - b, axis=2) * 100.0
    return np.nanmax(d, axis=0)


def test_plugin_gait_names_give_the_same_truth(take, tmp_path):
    path = _renamed(take, tmp_path)
    motion = read_c3d(path)
    assert "LASI" in motion.names and "Subject:LASI" not in motion.names  # the Nexus prefix removed
    assert detect_family(motion) == "plugin_gait"
    joints, names, fps = load_eval_joints(path)
    assert names == EVAL_JOINTS and fps == 120.0
    original = take[4]
    assert np.array_equal(np.isnan(joints), np.isnan(original))  # the same frames known
    diff = _difference_cm(joints, original)
    same = [k for k, name in enumerate(EVAL_JOINTS) if name not in HIPS]
    assert diff[same].max() < 1.0, dict(zip(EVAL_JOINTS, diff.round(3)))
    assert diff[[EVAL_JOINTS.index(h) for h in HIPS]].max() < 3.0


def test_a_sacrum_marker_stands_for_both_psis_markers(take, tmp_path):
    _, labels, points, _, original = take
    lpsi, rpsi = points[:, labels.index("LBWT")], points[:, labels.index("RBWT")]
    seen = (lpsi[:, 3] >= 0) & (rpsi[:, 3] >= 0)
    sacrum = np.where(seen[:, None], 0.5 * (lpsi[:, :3] + rpsi[:, :3]), np.nan)
    path = _renamed(take, tmp_path, "sacr.c3d", extra=[("SACR", sacrum)], drop=("LBWT", "RBWT"))
    assert detect_family(read_c3d(path)) == "plugin_gait_sacrum"
    joints = load_eval_joints(path)[0]
    diff = _difference_cm(joints, original)
    pelvis = [EVAL_JOINTS.index(n) for n in ("pelvis", "knee_l", "ankle_r")]
    assert diff[pelvis].max() < 1.0 and diff[[EVAL_JOINTS.index(h) for h in HIPS]].max() < 3.0


def test_vicon_joint_centres_are_the_joints(take, tmp_path):
    original = take[4]
    shift = np.array([15.0, -10.0, 5.0])  # mm: modelled centres a little off the marker rules
    centres = [(JOINT_CENTRES[j], original[:, EVAL_JOINTS.index(j)] * 1000.0 + shift) for j in ("hip_l", "knee_r")]
    path = _renamed(take, tmp_path, "centres.c3d", extra=centres)
    joints = load_eval_joints(path)[0]
    for joint, (_, xyz) in zip(("hip_l", "knee_r"), centres):
        np.testing.assert_allclose(joints[:, EVAL_JOINTS.index(joint)], xyz / 1000.0, atol=1e-5)
    diff = _difference_cm(joints, original)
    assert diff[EVAL_JOINTS.index("hip_l")] < 3.0
    others = [k for k, name in enumerate(EVAL_JOINTS) if name not in ("hip_l", "knee_r")]
    assert diff[others].max() < 1.0


def test_a_plugin_gait_file_without_a_needed_marker_names_the_sets(take, tmp_path):
    from core.errors import MocapFileError

    path = _renamed(take, tmp_path, "short.c3d", drop=("LFWT",))
    with pytest.raises(MocapFileError, match="plugin_gait \\(markers\\): LFHD") as info:
        load_eval_joints(path)
    assert str(path) in str(info.value) and "LASI" in str(info.value)
    assert "LASI" in PLUGIN_GAIT_MARKERS and "LFWT" not in PLUGIN_GAIT_MARKERS


def test_modelled_outputs_beside_the_markers_are_not_markers(take, tmp_path):
    """Nexus stores Plug-in Gait's angles and moments as points, listed in POINT:ANGLES and POINT:MOMENTS: they
    are left out (a moment of 2e6 N·mm read as millimetres would be a marker 2 km away)."""
    _, labels, points, rate, original = take
    names = [f"Subject:{CMU_TO_PLUGIN_GAIT.get(label, label)}" for label in labels]
    outputs = np.zeros((len(points), 2, 5))
    outputs[:, 0, :3] = [12.0, -3.0, 40.0]  # degrees
    outputs[:, 1, :3] = [2.0e6, 1.0e5, -3.0e4]  # N·mm
    writer = c3d.Writer(point_rate=rate, point_units="mm  ")
    writer.set_point_labels(names + ["Subject:LKneeAngles", "Subject:LKneeMoment"])
    for param, label in (("ANGLES", "Subject:LKneeAngles"), ("MOMENTS", "Subject:LKneeMoment")):
        writer.point_group.add_str(param, "modelled outputs", label, len(label), 1)
    frames = np.concatenate([points, outputs], axis=1).astype(np.float32)
    writer.add_frames([(frame, np.zeros((0, 0), np.float32)) for frame in frames])
    path = tmp_path / "outputs.c3d"
    with open(path, "wb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        writer.write(f)
    motion = read_c3d(path)
    assert "LKneeAngles" not in motion.names and "LKneeMoment" not in motion.names
    assert len(motion.names) == len(labels)
    diff = _difference_cm(load_eval_joints(path)[0], original)
    assert diff[[k for k, n in enumerate(EVAL_JOINTS) if n not in HIPS]].max() < 1.0
