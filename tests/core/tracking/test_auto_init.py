"""The pose from the volume alone (core.tracking.auto_init.find_pose): any heading, left from right."""

from __future__ import annotations

import numpy as np
import pytest

from core.measure.weight import Observation, Scorer, observe
from core.model.default import default_body
from core.model.kinematics import forward_kinematics
from core.tracking.auto_init import AutoParams, AutoPose, find_pose
from core.tracking.params import preset

#: the walk's frame the scenes show (mid-stride: one knee bent, the arms swinging)
FRAME = 3


def _heading_of(J) -> float:
    """Degrees the body of joints ``J`` faces (the root's ``rz`` of an upright model): across hips and shoulders."""
    right = (J[12] - J[9]) + (J[6] - J[3])
    right[2] = 0.0
    forward = np.cross([0.0, 0.0, 1.0], right / np.linalg.norm(right))
    return float(np.degrees(np.arctan2(-forward[0], forward[1])))


@pytest.fixture(scope="module")
def turned(tmp_path_factory):
    """``turned(deg)``: the walk's frame :data:`FRAME` turned ``deg`` about the vertical, as a 2 cm scene of
    8 cameras: its grid and its truth joints (15, 3)."""
    from core.model.motion import synthetic_walk
    from core.volume.scene import Frames, SceneOptions, scene_from_joints

    body = default_body()
    from core.model.kinematics import forward_kinematics_batch

    _, J = forward_kinematics_batch(body, synthetic_walk(body, FRAME + 1))
    made = {}

    def make(deg: float):
        if deg not in made:
            folder = tmp_path_factory.mktemp("turned") / f"h{int(deg)}"
            options = SceneOptions(voxel_size=0.02, n_cameras=8, image_size=(320, 240), heading_deg=deg)
            scene_from_joints(J[FRAME : FRAME + 1], 30.0, folder, options)
            from core.mocap import load_truth_npz

            with Frames(folder) as frames:
                made[deg] = frames.frame(0), load_truth_npz(folder / "truth.npz").positions[0]
        return made[deg]

    return make


@pytest.mark.parametrize("deg", [0.0, 135.0, 250.0])
def test_the_pose_is_found_facing_any_way(turned, deg):
    """Measured (seed 0): 1.9, 2.6 and 4.4 cm mean joint error, the heading within 18 degrees of the hips and
    shoulders' line, about 8200 weighings."""
    body, params = default_body(), preset("wombat")
    grid, truth = turned(deg)
    obs = observe(grid, params.weighting)
    found = find_pose(body, obs, params, seed=0)
    assert isinstance(found, AutoPose) and found.state.shape == (body.n_dofs,)
    assert np.all(body.within_limits(found.state))
    _, P = forward_kinematics(body, found.state)
    err = np.linalg.norm(P - truth, axis=1)
    assert err.mean() < 0.06, err
    turn = (found.info["heading_deg"] - _heading_of(truth) + 180.0) % 360.0 - 180.0
    assert abs(turn) < 30.0, (found.info, _heading_of(truth))
    left, right = [3, 4, 5, 9, 10, 11], [6, 7, 8, 12, 13, 14]
    mirrored = P.copy()
    mirrored[left + right] = P[right + left]
    assert err[left + right].mean() < np.linalg.norm(mirrored - truth, axis=1)[left + right].mean()  # not swapped
    # the hypotheses: best first, the pose the first; each with its heading, weight and origin
    h = found.hypotheses
    assert len(h) >= 2 and h[0].weight == found.weight and np.array_equal(h[0].state, found.state)
    assert [x.weight for x in h] == sorted((x.weight for x in h), reverse=True)
    assert {x.origin for x in h} <= {"scan", "pca", "opposite", "hint"}
    assert found.info["weights"] == [round(x.weight, 4) for x in h] and found.info["evaluations"] > 0
    assert found.weight == pytest.approx(
        Scorer(body, obs.voxel_size, params.weighting).weigh(obs, found.state[None])[0]
    )


def test_the_same_seed_finds_the_same_pose(turned):
    body, params = default_body(), preset("wombat")
    grid, _ = turned(135.0)
    obs = observe(grid, params.weighting)
    small = AutoParams(headings=4, trunks=1, keep=1, particles=10, layers=2, passes=1)
    a = find_pose(body, obs, params, seed=5, auto=small)
    b = find_pose(body, obs, params, seed=5, auto=small)
    np.testing.assert_array_equal(a.state, b.state)
    assert a.weight == b.weight and a.info["evaluations"] == b.info["evaluations"]


def test_a_hint_is_refined_without_a_search(turned):
    """Without a search only the known poses are refined: far fewer weighings, and the hint's heading kept."""
    body, params = default_body(), preset("wombat")
    grid, truth = turned(0.0)
    obs = observe(grid, params.weighting)
    from core.model.ik import solve_ik

    hint = solve_ik(body, truth).state
    found = find_pose(body, obs, params, hints=[hint], search=False, auto=AutoParams(passes=1))
    assert [h.origin for h in found.hypotheses] == ["hint"]
    _, P = forward_kinematics(body, found.state)
    assert np.linalg.norm(P - truth, axis=1).mean() < 0.03
    assert found.info["evaluations"] < 1000


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"headings": 0}, "headings must be a whole number >= 1, got 0"),
        ({"particles": 1}, "particles must be a whole number >= 2"),
        ({"passes": -1}, "passes must be a whole number >= 0"),
        ({"keep": 1.5}, "keep must be a whole number"),
        ({"layers": True}, "layers must be a whole number"),
    ],
)
def test_bad_search_sizes_are_refused(kwargs, words):
    with pytest.raises(ValueError, match=words):
        AutoParams(**kwargs)


def test_an_empty_frame_or_a_refine_without_hints_is_refused():
    body, params = default_body(), preset("wombat")
    empty = Observation(np.zeros((4, 4, 4), np.uint8), np.zeros(3), 0.02)
    with pytest.raises(ValueError, match="no occupied voxels"):
        find_pose(body, empty, params)
    some = np.zeros((4, 4, 4), np.uint8)
    some[1, 1, 1] = 1
    with pytest.raises(ValueError, match="needs a known pose"):
        find_pose(body, Observation(some, np.zeros(3), 0.02), params, search=False)
