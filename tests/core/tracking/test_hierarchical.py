"""The hierarchical (tree) partition scheme and limb recovery."""

import numpy as np
import pytest

from core.measure.weight import Observation
from core.model.default import default_body
from core.tracking.params import FilterParams, PartitionParams
from core.tracking.recovery import shares
from core.tracking.schemes import resolve_partitions, tree_partitions
from core.tracking.tracker import Tracker


def test_tree_partitions_of_the_default_model():
    body = default_body()
    parts = tree_partitions(body)
    names = [n for n, _ in parts]
    assert names == ["trunk", "thigh_l", "thigh_r", "head", "clavicle_l", "clavicle_r"]
    masks = np.array([m for _, m in parts])
    assert np.all(masks.sum(axis=0) == 1)  # every DOF in exactly one partition
    trunk = [d for d, m in zip(body.dof_names, masks[0]) if m]
    assert trunk == [
        "root.tx",
        "root.ty",
        "root.tz",
        "root.rx",
        "root.ry",
        "root.rz",
        "lumbar.rx",
        "lumbar.ry",
        "thoracic.rz",
    ]
    arm = {d.split(".")[0] for d, m in zip(body.dof_names, masks[4]) if m}
    assert arm == {"clavicle_l", "shoulder_l", "elbow_l", "wrist_l"}
    resolved = resolve_partitions(body, FilterParams(partitioning=PartitionParams(scheme="hierarchical")))
    assert len(resolved) == 6
    # each limb is weighed on its own segments only
    arm_parts = {body.segment_names[i] for i in np.flatnonzero(resolved[4].parts)}
    assert arm_parts == {"clavicle_l", "upperarm_l", "forearm_l", "hand_l"}


def test_recovery_parameter_validation():
    with pytest.raises(ValueError, match="recovery"):
        PartitionParams(recovery=1.0)
    with pytest.raises(ValueError, match="recovery must be a number"):
        PartitionParams(recovery="a lot")


def test_hierarchical_tracking_and_recovery(walk6):
    body, Q, frames, J = walk6
    params = FilterParams.from_dict(
        {"partitioning": {"scheme": "hierarchical", "recovery": 0.55}, "annealing": {"particles": 30, "layers": 5}}
    )
    tracker = Tracker(body, 0.02, params, fps=30.0)
    res = tracker.run(frames, Q[0])
    err = np.linalg.norm(np.array([r.points for r in res]) - J, axis=2)
    assert err.mean() < 0.06
    assert all(r.diagnostics.shape == (6 * 5, 7) for r in res)  # six partitions of five layers each


def test_recovery_brings_back_a_lost_arm(walk6):
    """An arm thrown far off its place is found again by the wide search."""
    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(0))
    params = FilterParams.from_dict(
        {
            "partitioning": {"scheme": "hierarchical", "recovery": 0.55},
            "annealing": {"particles": 40, "layers": 6, "seed": 3},
        }
    )
    tracker = Tracker(body, 0.02, params, fps=30.0)
    arm = [p for p in tracker.partitions if p.name == "clavicle_r"][0]
    lost = Q[0].copy()
    lost[body.dof("shoulder_r.rx")] = np.radians(100)  # arm raised forward: nowhere near the voxels
    lost[body.dof("shoulder_r.ry")] = np.radians(-90)
    assert shares(tracker.scorer, obs, lost, [arm.parts])[0] < 0.3
    back, did = tracker.recovery.recover(tracker, obs, lost, arm)
    assert did == 1
    assert shares(tracker.scorer, obs, back, [arm.parts])[0] > 0.55
    wrist = body.point("wrist_r")
    from core.model.kinematics import forward_kinematics

    assert np.linalg.norm(forward_kinematics(body, back)[1][wrist] - J[0][wrist]) < 0.08
    # a limb in place is left alone
    same, did = tracker.recovery.recover(tracker, obs, Q[0], arm)
    assert did == 0 and np.array_equal(same, Q[0])


def test_recovery_threshold_is_relative_to_the_initial_pose(walk6):
    """A limb that explains few points even in the initial pose (thin forearms at coarse voxels) is not
    'lost': the threshold is a fraction of each limb's own share at the first frame."""
    body, Q, frames, J = walk6
    params = FilterParams.from_dict(
        {"partitioning": {"scheme": "hierarchical", "recovery": 0.55}, "annealing": {"particles": 20, "layers": 3}}
    )
    tracker = Tracker(body, 0.02, params, fps=30.0)
    tracker.run(frames, Q[0], indices=[0])
    obs = Observation.from_grid(frames.frame(0))
    limbs = {p.name: p for p in tracker.recovery.limbs}
    whole = {k for k in tracker.reference_shares if "/" not in k}
    assert whole == set(limbs) == {"thigh_l", "thigh_r", "head", "clavicle_l", "clavicle_r"}
    for name, share in tracker.reference_shares.items():
        limb, _, step = name.partition("/")
        parts = limbs[limb].parts if not step else {q.name: q for q in tracker.recovery.steps[limb]}[step].parts
        assert share == pytest.approx(shares(tracker.scorer, obs, Q[0], [parts])[0])
    # every step of a chain has its own reference (the head is a chain of one step)
    assert {k for k in tracker.reference_shares if "/" in k} == {
        "thigh_l/thigh_l",
        "thigh_l/shank_l+foot_l",
        "thigh_r/thigh_r",
        "thigh_r/shank_r+foot_r",
        "clavicle_l/clavicle_l+upperarm_l",
        "clavicle_l/forearm_l+hand_l",
        "clavicle_r/clavicle_r+upperarm_r",
        "clavicle_r/forearm_r+hand_r",
    }
    arm = limbs["clavicle_r"]
    # just under 55 % of its own reference: recovered; above: left alone
    share = shares(tracker.scorer, obs, Q[0], [arm.parts])[0]
    tracker.reference_shares["clavicle_r"] = share / 0.5  # now well under 55 % of its reference
    before = tracker.scorer.evaluations
    tracker.recovery.recover(tracker, obs, Q[0], arm)
    assert tracker.scorer.evaluations - before > 3 * 20  # the chain search ran (2 steps + the limb)
    tracker.reference_shares["clavicle_r"] = share  # at its reference: left alone
    before = tracker.scorer.evaluations
    same, did = tracker.recovery.recover(tracker, obs, Q[0], arm)
    assert did == 0 and np.array_equal(same, Q[0]) and tracker.scorer.evaluations - before == 1


def test_recovery_reference_survives_resume(scene8, tmp_path):
    from core.tracking.result import TrackResult
    from core.tracking.run import track

    folder, Q, J = scene8
    p = FilterParams.from_dict(
        {
            "partitioning": {"scheme": "hierarchical", "recovery": 0.9},
            "annealing": {"particles": 12, "layers": 2, "seed": 4},
            "transition": {"velocity": 0.5},
        }
    )
    whole = track(folder, tmp_path / "w.npz", p, adapt="none")
    assert set(whole.meta["recovery_reference"]) >= {"clavicle_l", "clavicle_r"}
    polls = []
    track(folder, tmp_path / "p.npz", p, adapt="none", should_stop=lambda: polls.append(1) or len(polls) > 3)
    resumed = track(folder, tmp_path / "p.npz", p, adapt="none", resume=True)
    np.testing.assert_array_equal(resumed.states, whole.states)
    np.testing.assert_array_equal(resumed.recovered, whole.recovered)
    assert TrackResult.load(tmp_path / "p.npz").meta["recovery_reference"] == whole.meta["recovery_reference"]


def test_limb_steps_merge_small_ends_of_a_chain(walk6):
    """A clavicle is searched with its upper arm, a hand with its forearm, a foot with its shank."""
    body = walk6[0]
    tracker = Tracker(body, 0.02, FilterParams.from_dict({"partitioning": {"scheme": "hierarchical", "recovery": 0.5}}))
    steps = {p.name: [q.name for q in tracker.recovery.steps[p.name]] for p in tracker.recovery.limbs}
    assert steps == {
        "thigh_l": ["thigh_l", "shank_l+foot_l"],
        "thigh_r": ["thigh_r", "shank_r+foot_r"],
        "head": ["head"],
        "clavicle_l": ["clavicle_l+upperarm_l", "forearm_l+hand_l"],
        "clavicle_r": ["clavicle_r+upperarm_r", "forearm_r+hand_r"],
    }
    for p in tracker.recovery.limbs:  # the steps split the limb's DOFs
        masks = np.array([q.dofs for q in tracker.recovery.steps[p.name]])
        np.testing.assert_array_equal(masks.sum(axis=0), p.dofs.astype(int))


def test_recovery_of_a_forearm_turned_away_inside_an_arm_that_fits(walk6):
    """The arm as a whole still explains most of its points, but its forearm has folded away: recovery
    starts at the forearm, the upper arm holds, and the wrist comes back."""
    from core.model.kinematics import forward_kinematics

    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(0))
    params = FilterParams.from_dict(
        {
            "partitioning": {"scheme": "hierarchical", "recovery": 0.6},
            "annealing": {"particles": 40, "layers": 6, "seed": 5},
        }
    )
    tracker = Tracker(body, 0.02, params, fps=30.0)
    tracker.recovery.set_reference(tracker, obs, Q[0])
    arm = [p for p in tracker.partitions if p.name == "clavicle_r"][0]
    folded = Q[0].copy()
    folded[body.dof("elbow_r.rx")] = np.radians(150)  # forearm folded onto the upper arm
    ref = tracker.reference_shares
    assert shares(tracker.scorer, obs, folded, [arm.parts])[0] > 0.6 * ref["clavicle_r"]  # the arm "fits"
    assert tracker.recovery.collapsed(tracker, obs, folded, arm) == 1  # its forearm does not
    assert tracker.recovery.collapsed(tracker, obs, Q[0], arm) is None
    back, did = tracker.recovery.recover(tracker, obs, folded, arm)
    assert did == 1
    wrist = body.point("wrist_r")
    assert np.linalg.norm(forward_kinematics(body, folded)[1][wrist] - J[0][wrist]) > 0.15
    assert np.linalg.norm(forward_kinematics(body, back)[1][wrist] - J[0][wrist]) < 0.06
    # accepted only because the whole body weighs more with it
    w = tracker.scorer.weigh(obs, np.stack([folded, back]))
    assert w[1] > w[0]


def test_trunk_factor(walk6):
    """The trunk (the partition with the root's DOFs) may anneal longer than the limbs; a global search
    has one partition and keeps ``annealing.layers``."""
    body, Q, frames, J = walk6
    obs = Observation.from_grid(frames.frame(1))
    p = FilterParams.from_dict(
        {"partitioning": {"scheme": "hierarchical", "trunk_factor": 8 / 3}, "annealing": {"particles": 10, "layers": 3}}
    )
    r = Tracker(body, 0.02, p).track_frame(obs, Q[0])
    assert r.diagnostics.shape == (8 + 5 * 3, 7)
    assert np.count_nonzero(r.partition_of_layer == 0) == 8
    assert r.evaluations == (10 + 7 * 5) + 5 * (10 + 2 * 5) + 1  # 5 elites reused after the first layer
    g = FilterParams.from_dict({"partitioning": {"trunk_factor": 8 / 3}, "annealing": {"particles": 10, "layers": 3}})
    assert Tracker(body, 0.02, g).track_frame(obs, Q[0]).diagnostics.shape == (3, 7)
    for bad in (0.0, -1.0, 11.0):
        with pytest.raises(ValueError, match="trunk_factor"):
            PartitionParams(trunk_factor=bad)
