"""The 15 evaluation joints: family detection, plausibility on every shared file, the HDM05 pair."""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import MocapFileError
from core.mocap import EVAL_JOINTS, MotionData, detect_family, load_motion, to_eval_joints
from core.mocap.mapping import MARKERS

#: Every shared motion file, its family and the toe points that say where "forward" is.
SHARED = (
    [
        (f"bandai_namco/dataset-1_{n}.bvh", "bandai_bvh", ("Toes_L_end", "Toes_R_end"))
        for n in (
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
        )
    ]
    + [(f"cmu_bvh_131/131_0{k}.bvh", "cmu_bvh", ("LeftToe_end", "RightToe_end")) for k in (1, 2, 3)]
    + [
        (f"cmu_asfamc/{n}.amc", "acclaim", ("ltoes", "rtoes"))
        for n in ("backflip", "charleston1", "charleston2", "lambada", "pirouette", "zombie")
    ]
    + [
        ("hdm05_pair/HDM_dg_06-03_03_120.amc", "acclaim", ("ltoes", "rtoes")),
        ("hdm05_pair/HDM_dg_06-03_03_120.c3d", "vicon_markers", ("LTOE", "RTOE")),
    ]
)

J = {name: i for i, name in enumerate(EVAL_JOINTS)}


@pytest.fixture(scope="module")
def cache():
    return {}


def _load(cache, mocap, name) -> MotionData:
    if name not in cache:
        cache[name] = load_motion(mocap / name)
    return cache[name]


@pytest.mark.parametrize("name, family, toes", SHARED, ids=[s[0].split("/")[1] for s in SHARED])
def test_eval_joints_of_every_shared_file_are_plausible(mocap, cache, name, family, toes):
    motion = _load(cache, mocap, name)
    assert detect_family(motion) == family
    joints = to_eval_joints(motion)
    assert joints.names == EVAL_JOINTS and joints.fps == motion.fps and joints.n_frames == motion.n_frames
    p = joints.positions
    assert np.isfinite(p).all()
    # stature: head centre to the farther ankle, plus ankle height and head centre to vertex (~0.2 m)
    head_to_ankle = np.linalg.norm(p[:, [J["head"]]] - p[:, [J["ankle_l"], J["ankle_r"]]], axis=2).max()
    assert 1.4 < head_to_ankle + 0.2 < 2.0
    z = p[..., 2]
    upright = (z[:, J["head"]] > z[:, J["pelvis"]]) & (z[:, J["pelvis"]] > z[:, [J["ankle_l"], J["ankle_r"]]].max(1))
    assert upright.mean() > 0.8
    for side in "lr":
        thigh = np.linalg.norm(p[:, J[f"hip_{side}"]] - p[:, J[f"knee_{side}"]], axis=1)
        assert 0.3 < thigh.min() and thigh.max() < 0.55
    # the subject's left is on the left: left x up points where the toes point (forward)
    left = p[:, J["hip_l"]] - p[:, J["hip_r"]]
    forward = motion.joint(toes[0]) - p[:, J["ankle_l"]] + motion.joint(toes[1]) - p[:, J["ankle_r"]]
    assert np.mean(np.sum(np.cross(left, [0.0, 0.0, 1.0]) * forward, axis=1) > 0) > 0.85


def test_hdm05_skeleton_and_markers_agree(mocap, cache):
    """The AMC (Vicon's skeleton fitted to the markers) and the C3D give the same joints within 5 cm."""
    amc = to_eval_joints(_load(cache, mocap, "hdm05_pair/HDM_dg_06-03_03_120.amc"))
    c3d = to_eval_joints(_load(cache, mocap, "hdm05_pair/HDM_dg_06-03_03_120.c3d"))
    error = np.linalg.norm(amc.positions - c3d.positions, axis=2).mean(axis=0)
    table = ", ".join(f"{name} {100 * e:.1f}" for name, e in zip(EVAL_JOINTS, error))
    assert np.all(error < 0.05), f"mean distance per joint, cm: {table}"
    assert error.mean() < 0.03, f"mean distance per joint, cm: {table}"


def test_hdm05_axes_are_a_rotation_not_the_mirror_image(mocap, cache):
    """C3D (X, Y, Z) = AMC (Z, X, Y) holds; the README's AMC (X, Z, Y) is a reflection and fails on the knees."""
    amc = _load(cache, mocap, "hdm05_pair/HDM_dg_06-03_03_120.amc")
    c3d = _load(cache, mocap, "hdm05_pair/HDM_dg_06-03_03_120.c3d")
    waist = np.mean([c3d.joint(n) for n in ("LFWT", "RFWT", "LBWT", "RBWT")], axis=0)
    readme = amc.positions[..., [1, 0, 2]]  # AMC (X, Z, Y) instead of our (Z, X, Y): x and y swapped
    for positions, root_cm, knee_cm in ((amc.positions, (0, 3), (0, 8)), (readme, (5, 10), (25, 40))):
        root = np.linalg.norm(positions[:, amc.index("root")] - waist, axis=1).mean()
        knee = np.linalg.norm(positions[:, amc.index("lfemur")] - c3d.joint("LKNE"), axis=1).mean()
        assert root_cm[0] < 100 * root < root_cm[1] and knee_cm[0] < 100 * knee < knee_cm[1]


def test_eval_family_is_the_identity():
    positions = np.random.default_rng(0).normal(size=(4, 16, 3))
    motion = MotionData(positions, ("extra",) + EVAL_JOINTS, 50.0, None, "truth.npz")
    assert detect_family(motion) == "eval"
    np.testing.assert_array_equal(to_eval_joints(motion).positions, positions[:, 1:])


def test_missing_markers_give_nan_joints_only_where_used():
    positions = np.random.default_rng(1).normal(size=(3, len(MARKERS), 3))
    positions[1, MARKERS.index("LANK")] = np.nan
    joints = to_eval_joints(MotionData(positions, MARKERS, 100.0, None, "x.c3d", "markers")).positions
    assert np.isnan(joints).any(axis=2).tolist() == [[False] * 15, [n == "ankle_l" for n in EVAL_JOINTS], [False] * 15]


def test_unknown_skeleton_names_what_is_expected():
    motion = MotionData(np.zeros((2, 2, 3)), ("Spine", "LeftHip"), 30.0, np.array([-1, 0]), "odd.bvh")
    with pytest.raises(
        MocapFileError, match=r"^odd.bvh: unknown skeleton \(2 points: Spine LeftHip\); expected"
    ) as info:
        to_eval_joints(motion)
    for expected in (
        "cmu_bvh (skeleton): Hips Neck LeftShoulder",
        "bandai_bvh (skeleton)",
        "acclaim (skeleton)",
        "vicon_markers (markers): LFHD",
    ):
        assert expected in str(info.value)
    markers = MotionData(np.zeros((2, 1, 3)), ("Hips",), 30.0, None, "", "markers")
    with pytest.raises(MocapFileError, match="^unknown markers"):
        to_eval_joints(markers)
