"""prepare(): the model, the first pose and the metadata of a run, without tracking or writing anything."""

import numpy as np
import pytest

from core.app import Prepared, RunSpec, open_volumes, prepare
from core.app.modes import rest_on_volume
from core.errors import ResultFileError, VolumeFileError
from core.model.default import default_body
from core.model.ik import solve_ik
from core.model.xml import loads_body
from core.tracking.params import FilterParams
from core.tracking.result import TrackResult

PARAMS = FilterParams().with_annealing(particles=16, layers=2, elites=2, seed=3)


def _spec(folder, tmp_path, **kw):
    return RunSpec(folder, tmp_path / "not" / "made" / "r.npz", PARAMS, **kw)


def test_from_truth_with_adaptation(scene6, tmp_path):
    folder, Q, J = scene6
    with prepare(_spec(folder, tmp_path, start=2, stop=5)) as p:
        assert isinstance(p, Prepared) and not p.resumed
        assert (p.start, p.stop, p.todo, p.total) == (2, 5, [2, 3, 4], 3)
        assert p.before is None and len(p.result) == 0
        np.testing.assert_array_equal(p.state, solve_ik(p.body, J[2]).state)  # IK on the adapted model
        m = p.meta
        assert m["init"]["kind"] == "truth" and m["init"]["frame"] == 2 and m["init"]["ik_max_error_m"] < 1e-3
        assert m["adapt"]["kind"] == "truth+sizes" and m["adapt"]["frame"] == 2
        assert len(m["adapt"]["factors"]) == p.body.n_segments
        assert loads_body(m["model_xml"].encode(), "meta") == p.body
        assert m["params"] == PARAMS.to_dict() and m["seed"] == 3 and m["range"] == [2, 5]
        assert m["truth"] == str((folder / "truth.npz").resolve()) and m["finished"] is False
    assert not (tmp_path / "not").exists()  # nothing written


def test_from_gold_and_from_rest_without_adaptation(scene6, tmp_path):
    folder, Q, J = scene6
    body = default_body()
    with prepare(_spec(folder, tmp_path, init="gold", adapt="none", gold={1: Q[1]}, start=1)) as p:
        np.testing.assert_array_equal(p.state, body.check_state(Q[1]))
        assert p.meta["init"] == {"kind": "gold", "frame": 1} and p.meta["adapt"] == {"kind": "none"}
        assert p.body == body and p.todo == [1, 2, 3, 4, 5]
    with prepare(_spec(folder, tmp_path, init="rest", adapt="none", stop=2)) as p:
        np.testing.assert_array_equal(p.state, rest_on_volume(body, p.volumes.frames.frame(0)))
        assert p.meta["init"] == {"kind": "rest", "frame": 0}


def test_shapes_adaptation_is_recorded(scene6, tmp_path):
    folder, Q, J = scene6
    with prepare(_spec(folder, tmp_path, adapt="truth+shapes", stop=1)) as p:
        a = p.meta["adapt"]
        assert a["kind"] == "truth+shapes" and "shape_shifts_m" in a and len(a["shape_weight"]) == 2
        np.testing.assert_array_equal(p.state, solve_ik(p.body, J[0]).state)  # shapes do not move joints


def test_what_needs_the_volumes_or_the_truth_is_checked_here(scene6, tmp_path):
    import shutil

    folder, Q, J = scene6
    with pytest.raises(ValueError, match="frame range 4:2 is empty"):
        prepare(_spec(folder, tmp_path, start=4, stop=2))
    with pytest.raises(ValueError, match="reaches past the end"):
        prepare(_spec(folder, tmp_path, stop=9, clamp=False))
    with prepare(_spec(folder, tmp_path, init="rest", adapt="none", stop=9)) as p:
        assert p.stop == 6  # clamped
    with pytest.raises(VolumeFileError, match="the truth has 3 frames, the volumes 6"):
        prepare(_spec(folder, tmp_path, truth=_short_truth(folder, tmp_path)))
    lone = tmp_path / "lone"
    shutil.copytree(folder, lone)
    (lone / "truth.npz").unlink()
    with pytest.raises(VolumeFileError, match="needs truth joints"):
        prepare(RunSpec(lone, None, PARAMS))
    with pytest.raises(VolumeFileError, match="needs truth joints"):
        prepare(RunSpec(lone, None, PARAMS, init="rest"))  # the adaptation needs it too
    with prepare(RunSpec(lone, None, PARAMS, init="rest", adapt="none")) as p:
        assert p.meta["truth"] is None


def _short_truth(folder, tmp_path):
    from core.mocap import load_truth_npz, save_truth_npz

    t = load_truth_npz(folder / "truth.npz")
    path = tmp_path / "short.npz"
    save_truth_npz(path, t.positions[:3], list(t.names), 30.0)
    return path


def test_a_previous_result_is_continued_with_its_own_model_and_random_state(scene6, tmp_path):
    from dataclasses import replace

    from core.app import execute

    folder, Q, J = scene6
    spec = _spec(folder, tmp_path, stop=4)
    calls = []
    with prepare(spec) as p:
        done = execute(p, should_stop=lambda: len(calls) >= 2, on_frame=lambda k, r: calls.append(k))
    assert list(done.frames) == [0, 1]
    with prepare(spec, previous=done) as q:
        assert q.resumed and q.todo == [2, 3] and q.total == 4 and q.result is done
        assert q.body == loads_body(done.meta["model_xml"].encode(), "x")
        np.testing.assert_array_equal(q.state, done.states[-1])
        np.testing.assert_array_equal(q.before, done.states[-2])
        assert q.rng_state == done.meta["rng_state"]
    with pytest.raises(ResultFileError, match="cannot resume: the run was made with other parameters"):
        prepare(replace(spec, params=PARAMS.with_annealing(seed=4)), previous=done)
    empty = TrackResult.empty(1, 1, 0, {"params": PARAMS.to_dict()})
    with prepare(spec, previous=empty) as q:  # nothing saved yet: a fresh start
        assert not q.resumed and q.todo == [0, 1, 2, 3]


def test_open_volumes_gives_the_checked_range(scene6):
    folder, Q, J = scene6
    with open_volumes(RunSpec(folder, start=1, stop=None)) as v:
        assert (v.start, v.stop) == (1, 6) and len(v.frames) == 6
    spec = RunSpec(folder, None, PARAMS, start=1, stop=3)
    with open_volumes(spec) as v:
        p = prepare(spec, volumes=v)  # the caller's volumes
        assert p.todo == [1, 2] and not p.owns_volumes
        p.close()
        assert len(v.frames.frame(2).occupied_points()) > 0  # still open
        with pytest.raises(ValueError, match="opened for frames 1:3"):
            prepare(RunSpec(folder, None, PARAMS, start=1), volumes=v)


def _truth_unreadable(folder, tmp_path, monkeypatch):
    """A copy of the scene whose truth file is garbage, and every truth reader made to fail loudly."""
    import shutil

    import core.mocap
    import core.mocap.truth

    copy = tmp_path / "scene"
    shutil.copytree(folder, copy)
    (copy / "truth.npz").write_bytes(b"not a truth file")

    def refuse(*args, **kwargs):
        raise AssertionError("the truth was read")

    monkeypatch.setattr(core.mocap, "load_truth_npz", refuse)
    monkeypatch.setattr(core.mocap.truth, "load_truth_npz", refuse)
    return copy


def test_a_start_from_the_volume_reads_no_truth(scene6, tmp_path, monkeypatch):
    """``init="auto"`` with ``adapt="none"``: the first pose from the voxels alone, the truth beside the volumes
    never opened (it is garbage here, and the readers refuse)."""
    folder, Q, J = scene6
    copy = _truth_unreadable(folder, tmp_path, monkeypatch)
    spec = RunSpec(copy, tmp_path / "r.npz", PARAMS, init="auto", adapt="none", start=1, stop=3)
    assert not spec.needs_truth
    with prepare(spec) as p:
        init = p.meta["init"]
        assert init["kind"] == "auto" and init["frame"] == 1 and init["evaluations"] > 0
        assert init["weights"][0] == init["weight"] and len(init["headings_deg"]) == len(init["weights"])
        assert p.meta["adapt"] == {"kind": "none"} and p.todo == [1, 2]
        assert np.all(p.body.within_limits(p.state))
        from core.model.kinematics import forward_kinematics

        _, P = forward_kinematics(p.body, p.state)
        assert np.linalg.norm(P - J[1], axis=1).mean() < 0.15  # 4 cm voxels of 4 small cameras: a coarse hull


def test_a_start_from_the_volume_refines_the_pose_an_adaptation_found(scene6, tmp_path, monkeypatch):
    """An adaptation that found the first pose (``Start.state``) hands it on: the start refines it, no search."""
    from dataclasses import replace

    import core.app.modes as modes

    folder, Q, J = scene6
    seen = {}

    def adapt(s, info):
        seen["state"] = Q[0].copy()
        return replace(s, state=Q[0].copy())

    monkeypatch.setitem(modes.ADAPTATIONS, "none", replace(modes.ADAPTATIONS["none"], apply=adapt))
    with prepare(RunSpec(folder, tmp_path / "r.npz", PARAMS, init="auto", adapt="none", stop=2)) as p:
        assert p.meta["init"]["origin"] == "hint" and p.meta["init"]["headings_deg"] == [p.meta["init"]["heading_deg"]]
        assert p.meta["init"]["evaluations"] < 2000
        assert np.abs(p.state - seen["state"]).max() < 0.5


def test_the_volume_adaptation_with_the_start_from_the_volume_reads_no_truth(scene6, tmp_path, monkeypatch):
    """``adapt="volume"``: the model calibrated from the first frames' voxels, the start refining the pose the
    calibration found there; the truth beside the volumes (garbage, and the readers refuse) never opened."""
    import functools

    import core.tracking.auto_init as auto_init

    folder, Q, J = scene6
    copy = _truth_unreadable(folder, tmp_path, monkeypatch)
    small = auto_init.AutoParams(headings=4, trunks=1, keep=1, particles=10, layers=2, passes=1)
    monkeypatch.setattr(auto_init, "find_pose", functools.partial(auto_init.find_pose, auto=small))  # quick
    spec = RunSpec(copy, tmp_path / "r.npz", PARAMS, init="auto", adapt="volume", stop=2)
    assert not spec.needs_truth
    with prepare(spec) as p:
        assert p.meta["adapt"]["kind"] == "volume" and p.meta["init"]["kind"] == "auto"
        assert p.meta["init"]["origin"] == "hint"  # the calibration's pose, refined
        assert p.body != default_body() and np.all(p.body.within_limits(p.state))
