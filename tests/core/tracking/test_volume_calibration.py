"""Calibrating the model to the subject from the volume alone (``--adapt volume``)."""

import sys

import numpy as np
import pytest

from core.errors import ModelError
from core.measure.weight import Observation, WeightParams
from core.model.adapt import scale_segments
from core.tracking import volume_calibration as vc
from core.tracking.params import FilterParams

SMALL = FilterParams.from_dict({"annealing": {"particles": 16, "layers": 3}})


def test_calibration_frames_spread_over_the_first_seconds():
    assert vc.calibration_frames(300, 0, 30.0) == [0, 15, 30, 45, 60]
    assert vc.calibration_frames(300, 10, 30.0, count=3, span=1.0) == [10, 25, 40]
    assert vc.calibration_frames(4, 1, 30.0) == [1, 2, 3]  # a short sequence: fewer frames
    assert vc.calibration_frames(5, 4, 30.0) == [4]
    with pytest.raises(ValueError, match="outside"):
        vc.calibration_frames(5, 5, 30.0)
    with pytest.raises(ValueError, match="at least 1"):
        vc.calibration_frames(5, 0, 30.0, count=0)


def test_hull_height_counts_the_voxels_extent():
    from core.volume.grid import VoxelGrid

    occ = np.zeros((4, 4, 50), np.uint8)
    assert vc.hull_height(VoxelGrid(occ, (0, 0, 0), 0.02)) == 0.0
    occ[1, 2, 3:48] = 1
    g = VoxelGrid(occ, (0, 0, 0), 0.02)
    assert vc.hull_height(g) == pytest.approx(45 * 0.02)
    assert vc.hull_height(Observation.from_grid(g)) == pytest.approx(45 * 0.02)


def _too_tall(walk6, idx):
    """The walk's body, the same 10 % too tall, the observations of frames ``idx`` and the true poses there."""
    from core.model.adapt import scale_body

    body, Q, frames, _ = walk6
    tall = scale_body(body, 1.1)
    obs = [Observation.from_grid(frames.frame(k)) for k in idx]
    return body, tall, obs, np.array([tall.clip(q) for q in Q[idx]])


def _legs_scaled(body, factor):
    k = np.ones(body.n_segments)
    for n in ("thigh_l", "thigh_r", "shank_l", "shank_r"):
        k[body.segment_index(n)] = factor
    return scale_segments(body, k)


def test_lengths_made_too_long_are_fitted_back(walk6):
    """The walk's own body with thighs and shanks 10 % too long, posed in the walk's states: the length
    fit over three frames shortens them (the standing foot kept on the floor) and weighs more."""
    body, Q, frames, J = walk6
    long_legs = _legs_scaled(body, 1.1)
    obs = [Observation.from_grid(frames.frame(k)) for k in (0, 2, 4)]
    fit = vc.fit_lengths(long_legs, Q[[0, 2, 4]], obs, groups=(("thigh_l", "thigh_r"), ("shank_l", "shank_r")))
    assert fit.weight_after > fit.weight_before
    thigh, shank = fit.factors["thigh_l+thigh_r"], fit.factors["shank_l+shank_r"]
    assert thigh < 1 and shank < 1
    assert 1.1 * np.sqrt(thigh * shank) == pytest.approx(1.0, abs=0.06)
    assert vc.weigh_poses(fit.body, fit.states, obs) == pytest.approx(fit.weight_after, abs=1e-9)
    with pytest.raises(ValueError, match="length fit"):
        vc.fit_lengths(body, Q[:2], obs)
    with pytest.raises(ValueError, match="length fit"):
        vc.fit_lengths(body, Q[[0, 2, 4]], obs, low=1.1)


def test_calibrate_raises_the_weight_and_records_every_step(walk6):
    """From a body 10 % too tall in the walk's poses: the calibration's weight rises step by step to above
    the start's, its body weighs what it says in its states, and the joints' lengths come nearer."""
    from core.model.kinematics import forward_kinematics

    body, tall, obs, states = _too_tall(walk6, [0, 2, 5])
    cal = vc.calibrate(tall, obs, states, SMALL, rounds=1)
    assert cal.weight_after > cal.weight_before
    assert [n for n, _ in cal.history] == [
        "start",
        "poses 1",
        "ends 1",
        "sizes 1",
        "lengths 1",
        "poses",
        "trunk shapes",
    ]
    assert cal.states.shape == (3, body.n_dofs)
    assert vc.weigh_poses(cal.body, cal.states, obs, WeightParams()) == pytest.approx(cal.weight_after, abs=1e-9)

    def leg(b):
        P = forward_kinematics(b, b.rest_state())[1]
        i = {n: k for k, n in enumerate(b.point_names)}
        return np.linalg.norm(P[i["hip_l"]] - P[i["ankle_l"]])

    assert abs(leg(cal.body) - leg(body)) < abs(leg(tall) - leg(body))
    with pytest.raises(ValueError, match="one state"):
        vc.calibrate(tall, obs, states[:2], SMALL)


def test_a_calibration_resumed_goes_on_where_the_first_round_stopped(walk6):
    """One round left unfinished, then resumed: the history reads as one calibration of two rounds, the
    factors are the two parts' products, and the body weighs what the calibration says."""
    body, tall, obs, states = _too_tall(walk6, [0, 3])
    first = vc.calibrate(tall, obs, states, SMALL, rounds=1, finish=False)
    assert [n for n, _ in first.history] == ["start", "poses 1", "ends 1", "sizes 1", "lengths 1"]
    assert vc.weigh_poses(first.body, first.states, obs, WeightParams()) == pytest.approx(first.weight_after, abs=1e-9)
    cal = vc.resume(first, obs, SMALL)
    assert [n for n, _ in cal.history] == [
        "start",
        "poses 1",
        "ends 1",
        "sizes 1",
        "lengths 1",
        "poses 2",
        "ends 2",
        "sizes 2",
        "lengths 2",
        "poses",
        "trunk shapes",
    ]
    assert cal.weight_before == first.weight_before and cal.weight_after >= first.weight_after - 0.02
    assert vc.weigh_poses(cal.body, cal.states, obs, WeightParams()) == pytest.approx(cal.weight_after, abs=1e-9)
    assert set(first.length_factors) <= set(
        cal.length_factors
    )  # the first round's factors are kept, times the second's
    assert set(first.size_factors) <= set(cal.size_factors)
    with pytest.raises(ValueError, match="first_round"):
        vc.calibrate(tall, obs, states, SMALL, first_round=0)


class _Start:
    """The fields of core.app.modes.Start an adaptation reads (and a ``state`` it may set)."""

    def __init__(self, body, frames, params):
        self.body, self.start, self.frames, self.params = body, 0, frames, params
        self.joints, self.gold, self.ik, self.state = None, None, None, None


def test_adapt_from_volume_reads_no_truth_and_records_what_it_did(walk6, monkeypatch):
    import dataclasses

    from core.model.adapt import body_height
    from core.model.default import default_body

    body, Q, frames, J = walk6
    monkeypatch.setattr(frames, "fps", 30.0, raising=False)

    @dataclasses.dataclass
    class Start:
        body: object
        start: int
        frames: object
        params: object
        joints: object = None
        gold: object = None
        ik: object = None
        state: object = None

    monkeypatch.setattr(vc, "DEFAULT_FRAMES", 2)
    monkeypatch.setattr(vc, "calibrate", lambda b, o, s, p, **kw: vc.Calibration(b, s, {}, {}, {}, 0.5, 0.6, []))
    info = {"kind": "volume"}
    s = Start(default_body(), 0, frames, SMALL)
    out = vc.adapt_from_volume(s, info)
    assert out.joints is None and out.body is not s.body
    assert out.state is not None and out.state.shape == (body.n_dofs,)
    assert info["frames"] == [0, 5] and info["weight"] == [0.5, 0.6]
    assert info["hull_height_m"] > 1.5
    assert info["scale"] == pytest.approx(info["hull_height_m"] / body_height(default_body()), abs=1e-4)
    # no proportion weighs more than the body's own (every calibration weighs 0.6): it is kept, each tried once
    assert info["proportion"] == {"legs": 1.0, "clavicles": 1.0}
    assert len(info["proportions_tried"]) == 7
    assert info["cpu_seconds"] >= 0


def test_without_poses_from_the_volume_it_says_what_is_missing(walk6, monkeypatch):
    monkeypatch.setitem(sys.modules, "core.tracking.auto_init", None)
    with pytest.raises(ModelError, match="find_pose"):
        vc.adapt_from_volume(_Start(walk6[0], walk6[2], SMALL), {})


def test_a_trade_of_lengths_keeps_the_height():
    from core.model.adapt import body_height
    from core.model.default import default_body

    body = default_body()
    k = vc.trade_factors(body, 1.1)
    assert body_height(scale_segments(body, k)) == pytest.approx(body_height(body), abs=1e-6)
    assert k[body.segment_index("thigh_l")] == k[body.segment_index("shank_r")] == 1.1
    assert k[body.segment_index("abdomen")] == k[body.segment_index("thorax")] < 1
    assert k[body.segment_index("forearm_l")] == 1.0
    with pytest.raises(ModelError):
        vc.trade_factors(body, 2.5)  # no trunk is short enough
    with pytest.raises(ModelError, match="no segment"):
        vc.trade_factors(body, 1.1, trunk=("spine",))
    p = vc.proportion_factors(body, legs=1.1, clavicles=0.7, arms=0.9)
    assert p[body.segment_index("clavicle_r")] == 0.7 and p[body.segment_index("upperarm_l")] == 0.9
    assert np.array_equal(vc.proportion_factors(body), np.ones(body.n_segments))


def test_keep_lowest_stands_a_longer_leg_on_the_same_floor(walk6):
    from core.model.kinematics import forward_kinematics_batch

    body, Q, frames, J = walk6
    long_legs = scale_segments(body, vc.trade_factors(body, 1.1))
    q = vc.keep_lowest(body, long_legs, Q[:3])
    low = forward_kinematics_batch(body, Q[:3])[1][:, :, 2].min(axis=1)
    assert np.allclose(forward_kinematics_batch(long_legs, q)[1][:, :, 2].min(axis=1), low)
    assert np.all(q[:, 3:] == Q[:3, 3:])  # the angles are held


def test_fit_lengths_trade_and_fine_grid_bring_short_legs_back(walk6):
    """The walk's body with its legs 10 % short under a trunk that keeps the height: a group at a time
    cannot lengthen the legs (the body would rise off its trunk's volume); the trade does."""
    body, Q, frames, J = walk6
    short = scale_segments(body, vc.trade_factors(body, 0.9))
    idx = [0, 2, 4]
    obs = [Observation.from_grid(frames.frame(k)) for k in idx]
    q = vc.keep_lowest(body, short, Q[idx])
    legs = (("thigh_l", "thigh_r"), ("shank_l", "shank_r"))
    fit = vc.fit_lengths(short, q, obs, groups=legs, trade=(1.05, 1.1, 1.15), fine=0.0125)
    assert fit.weight_after > fit.weight_before
    assert 0.9 * fit.factors["thigh_l+thigh_r"] == pytest.approx(1.0, abs=0.04)
    assert 0.9 * fit.factors["shank_l+shank_r"] == pytest.approx(1.0, abs=0.04)
    assert fit.factors["abdomen"] < 1  # the trunk made up for the legs: shorter again
    assert vc.weigh_poses(fit.body, fit.states, obs) == pytest.approx(fit.weight_after, abs=1e-9)
    with pytest.raises(ValueError, match="fine"):
        vc.fit_lengths(short, q, obs, groups=legs, fine=0.05)
    with pytest.raises(ValueError, match="trade"):
        vc.fit_lengths(short, q, obs, groups=legs, trade=(0.0,))


def test_search_proportions_picks_the_legs_the_volume_has(walk6):
    """The same short legs: of the proportions tried, the calibration of the legs 10 % longer weighs
    most; its body is that proportion's and its states stand on the floor."""
    body, Q, frames, J = walk6
    short = scale_segments(body, vc.trade_factors(body, 0.9))
    idx = [0, 3]
    obs = [Observation.from_grid(frames.frame(k)) for k in idx]
    q = vc.keep_lowest(body, short, Q[idx])
    found = vc.search_proportions(short, obs, q, SMALL, proportions=(("legs", (1.0, 1.1)),))
    assert found.proportion == {"legs": 1.1}
    assert [p for p, _ in found.tried] == [{"legs": 1.0}, {"legs": 1.1}]
    assert found.tried[1][1] > found.tried[0][1]
    assert found.length_factors["thigh_l+thigh_r"] == 1.1 and found.length_factors["abdomen"] < 1
    assert found.body.segments[short.segment_index("thigh_l")].points[0].position == pytest.approx(
        scale_segments(short, vc.trade_factors(short, 1.1)).segments[short.segment_index("thigh_l")].points[0].position
    )
    assert np.allclose(found.states, vc.keep_lowest(short, found.body, q))
    assert found.calibration.history[-1][0] == "lengths 1"  # the best one's round, to resume
    assert found.calibration.weight_after == pytest.approx(found.tried[1][1], abs=1e-4)
    with pytest.raises(ValueError, match="unknown proportion neck"):
        vc.search_proportions(short, obs, q, SMALL, proportions=(("neck", (1.0, 0.9)),))
    none = vc.search_proportions(short, obs, q, SMALL, proportions=())
    assert none.proportion == {} and none.calibration is None and none.tried == []
    assert np.allclose(none.states, q)
