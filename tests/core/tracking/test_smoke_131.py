"""A short tracking run on real motion capture: the CI guard of the tracker's accuracy.

The thesis's setting (global search, 100 particles x 20 layers), initialised and
adapted from truth at frame 0, on the first 30 frames of the CMU 131_01 walk
scene (8 cameras, 2 cm, 30 fps). The bound is a regression guard with some
margin over what the tracker reaches today (mean 2.5-5 cm over these frames,
depending on the seed), not the target for the whole sequence (docs/accuracy.md).
"""

import numpy as np
import pytest

from core.evaluate.joints import error_table
from core.mocap import load_truth_npz
from core.tracking.params import FilterParams
from core.tracking.run import track
from core.volume.scene import scene_from_mocap


@pytest.fixture(scope="module")
def walk(mocap, tmp_path_factory):
    out = tmp_path_factory.mktemp("smoke") / "walk"
    scene_from_mocap(mocap / "cmu_bvh_131" / "131_01.bvh", out, frames=30)
    return out


def test_thirty_frames_of_the_walk(walk, tmp_path):
    result = track(walk, tmp_path / "run.npz", FilterParams())
    assert len(result) == 30 and result.meta["finished"]
    assert result.meta["adapt"]["max_error_m"] < 0.01  # adaptation fits the truth at frame 0
    truth = load_truth_npz(walk / "truth.npz")
    table = error_table(result.points, truth.positions[result.frames], result.point_names)
    assert table["mean_cm"] < 6.0, table["mean_cm"]
    # the trunk and legs hold
    for joint in ("pelvis", "thorax", "hip_l", "hip_r", "knee_l", "knee_r"):
        assert table["per_joint_cm"][joint]["max"] < 10.0, (joint, table["per_joint_cm"][joint])
    assert np.all(result.weights > 0.6)
    assert np.all(result.evaluations == result.evaluations[0])  # a fixed budget per frame
