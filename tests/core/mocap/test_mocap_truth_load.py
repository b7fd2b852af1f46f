"""Joint ground-truth .npz files, load_motion, load_eval_joints and find_asf."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from core.errors import MocapFileError
from core.mocap import EVAL_JOINTS, find_asf, load_eval_joints, load_motion, load_truth_npz, save_truth_npz


def _truth(n_frames: int = 5) -> np.ndarray:
    joints = np.random.default_rng(2).normal(size=(n_frames, 15, 3))
    joints[1, 3] = np.nan
    return joints


def test_round_trip_is_exact_and_atomic(tmp_path):
    path = tmp_path / "truth.npz"
    joints = _truth()
    save_truth_npz(path, joints, EVAL_JOINTS, 30.0)
    save_truth_npz(path, joints, EVAL_JOINTS, 30.0)  # replaces the file
    assert [p.name for p in tmp_path.iterdir()] == ["truth.npz"]  # no temporary left behind
    m = load_truth_npz(path)
    np.testing.assert_array_equal(m.positions, joints)
    assert m.names == EVAL_JOINTS and m.fps == 30.0 and m.kind == "skeleton" and m.parents is None
    with np.load(path, allow_pickle=False) as npz:
        assert npz["names"].dtype.kind == "U" and npz["joints"].shape == (5, 15, 3)


def test_save_checks_its_input(tmp_path):
    for joints, names, fps, message in [
        (np.zeros((5, 15)), EVAL_JOINTS, 30.0, "shape"),
        (_truth(), EVAL_JOINTS[:14], 30.0, "names must have shape"),
        (_truth(), ("a",) * 15, 30.0, "unique"),
        (_truth(), EVAL_JOINTS, 0.0, "fps"),
        (np.full((1, 15, 3), np.inf), EVAL_JOINTS, 30.0, "infinite"),
    ]:
        with pytest.raises(ValueError, match=message):
            save_truth_npz(tmp_path / "t.npz", joints, names, fps)
    with pytest.raises(MocapFileError, match="cannot write the file"):
        save_truth_npz(tmp_path / "no" / "such" / "t.npz", _truth(), EVAL_JOINTS, 30.0)
    assert list(tmp_path.iterdir()) == []


def _npz(path, **arrays) -> None:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.write_bytes(buffer.getvalue())


@pytest.mark.parametrize(
    "arrays, message",
    [
        (dict(joints=_truth(), names=np.array(EVAL_JOINTS)), "no 'fps' array"),
        (dict(joints=_truth(), names=np.array(EVAL_JOINTS, dtype=object), fps=30.0), "'names' holds Python objects"),
        (dict(joints=_truth(), names=np.array(EVAL_JOINTS, dtype="S"), fps=30.0), "names must be unicode"),
        (dict(joints=_truth().astype(str), names=np.array(EVAL_JOINTS), fps=30.0), "joints must be numbers"),
        (dict(joints=_truth()[..., :2], names=np.array(EVAL_JOINTS), fps=30.0), "joints must have shape (T, J, 3)"),
        (dict(joints=_truth(), names=np.array(EVAL_JOINTS[:3]), fps=30.0), "names must have shape (15,)"),
        (dict(joints=_truth(), names=np.array(EVAL_JOINTS), fps=np.array([30.0, 60.0])), "fps must be one number"),
        (dict(joints=_truth(), names=np.array(EVAL_JOINTS), fps=-1.0), "fps must be a positive number"),
    ],
)
def test_load_rejects_bad_contents(tmp_path, arrays, message):
    path = tmp_path / "bad.npz"
    _npz(path, **arrays)
    with pytest.raises(MocapFileError) as info:
        load_truth_npz(path)
    assert str(info.value).startswith(f"{path}: ") and message in str(info.value)


def test_load_rejects_bad_files(tmp_path):
    path = tmp_path / "bad.npz"
    path.write_bytes(b"not a zip at all")
    with pytest.raises(MocapFileError, match="not an .npz \\(zip\\) archive"):
        load_truth_npz(path)
    with pytest.raises(MocapFileError, match="missing.npz: no such truth file"):
        load_truth_npz(tmp_path / "missing.npz")
    header = io.BytesIO()
    np.save(header, np.zeros((1, 15, 3)))
    small = header.getvalue()
    huge = small.replace(b"(1, 15, 3), }", b"(10000000000, 15, 3), }").replace(b"          \n", b"\n", 1)
    assert len(huge) == len(small)  # same header length: only the promised shape grew
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("joints.npy", huge)
        archive.writestr("names.npy", b"")
        archive.writestr("fps.npy", b"")
    with pytest.raises(MocapFileError, match="'joints': the header promises more data than the archive holds"):
        load_truth_npz(path)


# ----------------------------------------------------------------------------- load_motion & co.


def test_find_asf(tmp_path, mocap):
    assert find_asf(mocap / "cmu_asfamc" / "lambada.amc").name == "lambada.asf"
    assert find_asf(mocap / "cmu_asfamc" / "charleston2.amc").name == "charleston.asf"
    assert find_asf(mocap / "hdm05_pair" / "HDM_dg_06-03_03_120.amc").name == "HDM_dg.asf"
    (tmp_path / "only.asf").write_text("")
    assert find_asf(tmp_path / "walk.amc").name == "only.asf"
    (tmp_path / "other.asf").write_text("")
    with pytest.raises(MocapFileError, match=r"cannot tell which \.asf .*\(found: only\.asf, other\.asf\)"):
        find_asf(tmp_path / "walk.amc")
    with pytest.raises(MocapFileError, match="cannot list the folder"):
        find_asf(tmp_path / "no" / "walk.amc")


def test_load_motion_dispatches_on_the_suffix(tmp_path, mocap):
    assert load_motion(mocap / "cmu_bvh_131" / "131_03.bvh").n_frames == 1102
    assert load_motion(mocap / "hdm05_pair" / "HDM_dg_06-03_03_120.c3d").kind == "markers"
    amc = mocap / "cmu_asfamc" / "zombie.amc"
    explicit = load_motion(amc, asf=mocap / "cmu_asfamc" / "zombie.asf", amc_fps=60.0)
    assert explicit.fps == 60.0
    np.testing.assert_array_equal(explicit.positions, load_motion(amc).positions)
    with pytest.raises(MocapFileError, match="unknown kind of file '.fbx'; expected one of .bvh, .amc, .c3d, .npz"):
        load_motion(tmp_path / "walk.fbx")


def test_load_eval_joints(tmp_path, mocap):
    path = mocap / "cmu_bvh_131" / "131_01.bvh"
    joints, names, fps = load_eval_joints(path, start=100, frames=400)
    assert joints.shape == (400, 15, 3) and names == EVAL_JOINTS and fps == 120.0
    slow, _, slow_fps = load_eval_joints(path, fps=30.0, start=100, frames=400)
    assert slow_fps == 30.0
    np.testing.assert_array_equal(slow, joints[::4])
    truth = tmp_path / "truth.npz"
    save_truth_npz(truth, joints, names, fps)
    again, again_names, _ = load_eval_joints(truth)
    np.testing.assert_array_equal(again, joints)
    assert again_names == EVAL_JOINTS
    with pytest.raises(ValueError, match="not inside"):
        load_eval_joints(path, start=990, frames=10)
