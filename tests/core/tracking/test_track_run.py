"""Whole tracking runs on a scene folder: the result file, its meta, resuming, exports, broken files."""

import io
import json
import os

import numpy as np
import pytest

from core.errors import ResultFileError, VolumeFileError
from core.model.default import default_body
from core.model.xml import loads_body
from core.tracking.params import FilterParams
from core.tracking.result import ARRAYS, TrackResult
from core.tracking.run import track

PARAMS = FilterParams().with_annealing(particles=20, layers=3, elites=2, seed=5)


def _same(a: TrackResult, b: TrackResult):
    np.testing.assert_array_equal(a.frames, b.frames)
    for k in ("states", "points", "weights", "evaluations", "partition_of_layer"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    np.testing.assert_array_equal(a.diagnostics[..., :6], b.diagnostics[..., :6])  # not the seconds


@pytest.fixture(scope="module")
def full(scene8, tmp_path_factory):
    """An uninterrupted run over all 8 frames (init from truth, no adaptation)."""
    folder, Q, J = scene8
    out = tmp_path_factory.mktemp("runs") / "full.npz"
    result = track(folder, out, PARAMS, adapt="none")
    return out, result


def test_result_file(scene8, full):
    folder, Q, J = scene8
    out, result = full
    r = TrackResult.load(out)
    body = default_body()
    assert len(r) == 8
    np.testing.assert_array_equal(r.frames, np.arange(8))
    assert r.states.shape == (8, body.n_dofs)
    assert r.points.shape == (8, 15, 3)
    assert r.weights.shape == (8,) and np.all((r.weights > 0) & (r.weights <= 1))
    assert r.diagnostics.shape == (8, 3, 7)
    np.testing.assert_array_equal(r.partition_of_layer, [0, 0, 0])
    np.testing.assert_array_equal(r.evaluations, 20 + 2 * 18 + 1)
    assert r.seconds.shape == (8,) and np.all(r.seconds > 0)
    _same(r, result)
    m = r.meta
    assert m["params"] == PARAMS.to_dict()
    assert FilterParams.from_dict(m["params"]) == PARAMS
    assert m["seed"] == 5
    assert isinstance(m["software"], dict) and "wombat" in m["software"]
    assert loads_body(m["model_xml"].encode("utf-8"), "meta") == body
    assert m["init"]["kind"] == "truth" and m["init"]["frame"] == 0 and m["init"]["ik_max_error_m"] < 1e-3
    assert m["adapt"] == {"kind": "none"}
    assert m["finished"] is True
    assert m["range"] == [0, 8]
    assert m["fps"] == 30.0 and m["voxel_size"] == pytest.approx(0.04)
    assert r.dof_names == list(body.dof_names) and r.point_names == list(body.point_names)
    assert m["truth"] == str((folder / "truth.npz").resolve())
    # the first frame starts at the truth: the estimate stays close to it
    assert np.linalg.norm(r.points[0] - J[0], axis=1).mean() < 0.05


def test_adapt_and_init_recorded(scene8, tmp_path):
    folder, Q, J = scene8
    r = track(folder, tmp_path / "a.npz", PARAMS, init="truth", adapt="truth", start=2, stop=4)
    np.testing.assert_array_equal(r.frames, [2, 3])
    assert r.meta["adapt"]["kind"] == "truth" and r.meta["adapt"]["frame"] == 2
    assert len(r.meta["adapt"]["factors"]) == default_body().n_segments
    assert r.meta["adapt"]["max_error_m"] < 0.01  # the walk is the default body's own: nothing to adapt
    assert r.meta["init"]["frame"] == 2 and r.meta["range"] == [2, 4]

    g = track(folder, tmp_path / "g.npz", PARAMS, init="gold", adapt="none", gold={1: Q[1]}, start=1, stop=2)
    assert g.meta["init"] == {"kind": "gold", "frame": 1}
    rest = track(folder, tmp_path / "r.npz", PARAMS, init="rest", adapt="none", stop=1)
    assert rest.meta["init"] == {"kind": "rest", "frame": 0}
    assert len(rest) == 1


def test_run_argument_errors(scene8, tmp_path):
    folder, Q, J = scene8
    with pytest.raises(ValueError, match="gold pose at frame 0"):
        track(folder, tmp_path / "x.npz", PARAMS, init="gold", adapt="none", gold={3: Q[3]})
    with pytest.raises(ValueError, match="init"):
        track(folder, tmp_path / "x.npz", PARAMS, init="guess")
    with pytest.raises(ValueError, match="adapt"):
        track(folder, tmp_path / "x.npz", PARAMS, adapt="maybe")
    with pytest.raises(ValueError, match="5:3"):
        track(folder, tmp_path / "x.npz", PARAMS, start=5, stop=3)
    with pytest.raises(ValueError, match="8 frames"):
        track(folder, tmp_path / "x.npz", PARAMS, start=8)
    assert not (tmp_path / "x.npz").exists()


def test_interrupted_then_resumed_is_bit_for_bit(scene8, full, tmp_path):
    folder, Q, J = scene8
    _, whole = full
    out = tmp_path / "part.npz"
    polls = []

    def stop():
        polls.append(1)
        return len(polls) > 3  # after 3 frames

    part = track(folder, out, PARAMS, adapt="none", should_stop=stop)
    assert len(part) == 3
    saved = TrackResult.load(out)
    assert len(saved) == 3 and saved.meta["finished"] is False
    progress = []
    resumed = track(folder, out, PARAMS, adapt="none", resume=True, progress=lambda k, n: progress.append((k, n)))
    assert progress == [(k, 8) for k in range(4, 9)]
    assert resumed.meta["finished"] is True
    _same(resumed, whole)
    _same(TrackResult.load(out), whole)


def test_interrupt_keeps_every_finished_frame_and_resumes(scene8, full, tmp_path):
    """A run left by an exception (Ctrl-C, a callback's error) saves every frame it finished on the way out
    (not only those of the last ``save_every`` save) and resumes from there bit for bit."""
    folder, Q, J = scene8
    _, whole = full
    out = tmp_path / "crash.npz"

    def crash(k, r):
        if k == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        track(folder, out, PARAMS, adapt="none", save_every=3, on_frame=crash)
    saved = TrackResult.load(out)
    np.testing.assert_array_equal(saved.frames, [0, 1, 2, 3, 4])
    assert saved.meta["finished"] is False
    resumed = track(folder, out, PARAMS, adapt="none", resume=True)
    _same(resumed, whole)


def test_resume_with_other_params_refused(scene8, tmp_path):
    folder, Q, J = scene8
    out = tmp_path / "r.npz"
    track(folder, out, PARAMS, adapt="none", stop=2)
    before = out.read_bytes()
    with pytest.raises(ResultFileError, match="other parameters") as e:
        track(folder, out, PARAMS.with_annealing(seed=6), adapt="none", resume=True)
    assert str(out) in str(e.value)
    assert out.read_bytes() == before


def test_resume_of_a_run_saved_before_a_parameter_existed(scene8, tmp_path):
    """A run whose stored parameters lack a field added later (saved by an older wombat) carries that
    field's default: it resumes when the defaults are what is asked for, and is refused otherwise."""
    from dataclasses import replace

    folder, Q, J = scene8
    out = tmp_path / "old.npz"
    r = track(folder, out, PARAMS, adapt="none", stop=2)
    del r.meta["params"]["partitioning"]["trunk_factor"]
    del r.meta["params"]["weighting"]["part_volumes"]
    r.meta["finished"] = False
    r.save(out)
    assert len(track(folder, out, PARAMS, adapt="none", stop=3, resume=True)) == 3
    other = replace(PARAMS, partitioning=replace(PARAMS.partitioning, trunk_factor=2.0))
    with pytest.raises(ResultFileError, match="other parameters"):
        track(folder, out, other, adapt="none", stop=4, resume=True)


def test_resume_without_file_starts_afresh(scene8, tmp_path):
    folder, Q, J = scene8
    r = track(folder, tmp_path / "new.npz", PARAMS, adapt="none", stop=2, resume=True)
    assert len(r) == 2 and r.meta["finished"] is True


def test_resume_finished_run_adds_nothing(scene8, full, tmp_path):
    folder, Q, J = scene8
    src, whole = full
    out = tmp_path / "done.npz"
    out.write_bytes(src.read_bytes())
    again = track(folder, out, PARAMS, adapt="none", resume=True)
    _same(again, whole)


# -- exports ------------------------------------------------------------------------------


def test_export_mat(full, tmp_path):
    from scipy.io import loadmat

    _, r = full
    r.export(tmp_path / "r.mat", "mat")
    m = loadmat(tmp_path / "r.mat")
    np.testing.assert_array_equal(m["states"], r.states)
    np.testing.assert_array_equal(m["points"], r.points)
    assert m["diagnostics"].shape == (8, 3, 7)
    assert float(m["fps"].squeeze()) == 30.0
    assert json.loads(str(m["meta_json"].squeeze()))["seed"] == 5
    assert [str(x[0]) for x in np.ravel(m["dof_names"])] == r.dof_names
    assert [str(x[0]) for x in np.ravel(m["point_names"])] == r.point_names
    np.testing.assert_allclose(np.ravel(m["time"]), r.frames / 30.0)  # seconds, frame / fps
    units = m["units"][0, 0]
    assert "radians" in str(units["states"][0]) and "from 0" in str(units["frames"][0])


def test_export_csv(full, tmp_path):
    _, r = full
    r.export(tmp_path / "r.csv", "csv", time_column=False)
    lines = (tmp_path / "r.csv").read_text().splitlines()
    head = lines[0].split(",")
    assert head[:4] == ["frame", "weight", "root.tx (m)", "root.ty (m)"]
    assert "root.rx (deg)" in head and "knee_l.rx (deg)" in head and "pelvis.x" in head and "ankle_r.z" in head
    assert len(head) == 2 + 39 + 45
    assert len(lines) == 1 + 8
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    assert rows.shape == (8, len(head))
    np.testing.assert_array_equal(rows[:, 0], np.arange(8))
    np.testing.assert_allclose(rows[:, 1], r.weights, atol=1e-6)
    k = head.index("knee_l.rx (deg)")
    np.testing.assert_allclose(rows[:, k], np.degrees(r.states[:, r.dof_names.index("knee_l.rx")]), atol=1e-6)
    np.testing.assert_allclose(rows[:, 2], r.states[:, 0], atol=1e-6)
    np.testing.assert_allclose(rows[:, -45:].reshape(8, 15, 3), r.points, atol=1e-6)


def test_export_json(full, tmp_path):
    _, r = full
    r.export(tmp_path / "r.json", "json")
    d = json.loads((tmp_path / "r.json").read_text())
    np.testing.assert_array_equal(np.array(d["states"]), r.states)
    assert d["frames"] == list(range(8))
    assert np.array(d["diagnostics"]).shape == (8, 3, 7)
    assert d["diagnostics_columns"][:5] == ["best", "mean", "std", "beta", "alpha"]
    assert d["meta"]["seed"] == 5


def test_export_npz_is_joint_truth(full, tmp_path):
    from core.mocap import load_truth_npz

    _, r = full
    r.export(tmp_path / "j.npz", "npz")
    t = load_truth_npz(tmp_path / "j.npz")
    assert t.positions.shape == (8, 15, 3)
    np.testing.assert_array_equal(t.positions, r.points)
    assert list(t.names) == r.point_names and t.fps == 30.0
    with np.load(tmp_path / "j.npz", allow_pickle=False) as z:
        assert z["joints"].shape == (8, 15, 3)


def test_export_unknown_format(full, tmp_path):
    _, r = full
    with pytest.raises(ValueError, match="xlsx"):
        r.export(tmp_path / "r.xlsx", "xlsx")


# -- broken result files --------------------------------------------------------------------


def _arrays(result):
    d = {k: getattr(result, k) for k in ARRAYS}
    d["meta"] = np.array(json.dumps({"format": "wombat-result", "version": 1, **result.meta}))
    return d


def _write_npz(path, **arrays):
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())
    return path


def _load_error(path, *words):
    with pytest.raises(ResultFileError) as e:
        TrackResult.load(path)
    msg = str(e.value)
    assert str(path) in msg
    for w in words:
        assert w in msg, msg
    return msg


def test_load_missing_file(tmp_path):
    _load_error(tmp_path / "nope.npz", "no such file")


def test_load_garbage(tmp_path):
    p = tmp_path / "garbage.npz"
    p.write_bytes(b"this is not a result at all\n" * 20)
    msg = _load_error(p)
    assert "pickle" not in msg, "plain garbage is not reported as pickled data"
    p.write_bytes(b"")
    _load_error(p)


def test_load_plain_npy(tmp_path):
    p = tmp_path / "array.npz"
    buf = io.BytesIO()
    np.save(buf, np.zeros(3))
    p.write_bytes(buf.getvalue())
    _load_error(p)


def test_load_truncated(full, tmp_path):
    src, _ = full
    data = src.read_bytes()
    for n in (len(data) // 2, len(data) - 30, 100):
        p = tmp_path / f"cut{n}.npz"
        p.write_bytes(data[:n])
        _load_error(p)


def test_load_corrupted_member(full, tmp_path):
    src, _ = full
    data = bytearray(src.read_bytes())
    mid = len(data) // 2
    data[mid : mid + 64] = bytes(64)
    p = tmp_path / "corrupt.npz"
    p.write_bytes(bytes(data))
    _load_error(p)


def test_load_missing_key(full, tmp_path):
    _, r = full
    a = _arrays(r)
    del a["weights"]
    _load_error(_write_npz(tmp_path / "m.npz", **a), "missing", "weights")
    a = _arrays(r)
    del a["meta"]
    _load_error(_write_npz(tmp_path / "m2.npz", **a), "missing", "meta")


def test_load_pickled(full, tmp_path):
    _, r = full
    a = _arrays(r)
    a["weights"] = np.array([{"evil": 1}] * len(r), dtype=object)
    _load_error(_write_npz(tmp_path / "p.npz", **a), "pickle")


def test_load_wrong_format_version_meta(full, tmp_path):
    _, r = full
    a = _arrays(r)
    a["meta"] = np.array(json.dumps({"format": "something-else", "version": 1}))
    _load_error(_write_npz(tmp_path / "f.npz", **a), "format")
    a["meta"] = np.array(json.dumps({"format": "wombat-result", "version": 99}))
    _load_error(_write_npz(tmp_path / "v.npz", **a), "version", "99")
    a["meta"] = np.array("{not json")
    _load_error(_write_npz(tmp_path / "j.npz", **a))
    a["meta"] = np.array(json.dumps([1, 2]))
    _load_error(_write_npz(tmp_path / "l.npz", **a), "format")


def test_load_inconsistent_shapes(full, tmp_path):
    _, r = full
    a = _arrays(r)
    a["states"] = r.states[:5]
    _load_error(_write_npz(tmp_path / "s.npz", **a), "states")
    a = _arrays(r)
    a["points"] = r.points.reshape(8, -1)
    _load_error(_write_npz(tmp_path / "p.npz", **a), "points")
    a = _arrays(r)
    a["weights"] = np.array(["x"] * 8)
    _load_error(_write_npz(tmp_path / "w.npz", **a), "weights")
    a = _arrays(r)
    a["frames"] = np.array(3)
    _load_error(_write_npz(tmp_path / "fr.npz", **a), "frames")


def test_save_load_round_trip(full, tmp_path):
    _, r = full
    r.save(tmp_path / "copy.npz")
    back = TrackResult.load(tmp_path / "copy.npz")
    _same(back, r)
    np.testing.assert_array_equal(back.seconds, r.seconds)
    assert back.meta["format"] == "wombat-result"
    assert [p.name for p in tmp_path.iterdir()] == ["copy.npz"], "no temporary files left behind"


# -- motion prior ---------------------------------------------------------------------------


def test_motion_prior_resumed_bit_for_bit(scene8, tmp_path):
    """With the motion prior on, a resumed run still equals an uninterrupted one (it needs the
    two last states, which the result keeps)."""
    from dataclasses import replace

    folder, Q, J = scene8
    p = replace(PARAMS, transition=replace(PARAMS.transition, velocity=0.7))
    whole = track(folder, tmp_path / "whole.npz", p, adapt="none")
    polls = []
    part = track(folder, tmp_path / "part.npz", p, adapt="none", should_stop=lambda: polls.append(1) or len(polls) > 4)
    assert len(part) == 4
    resumed = track(folder, tmp_path / "part.npz", p, adapt="none", resume=True)
    _same(resumed, whole)
    plain = track(folder, tmp_path / "plain.npz", PARAMS, adapt="none")
    assert not np.array_equal(plain.states, whole.states)  # the prior changes the search


# -- outputs checked before any work; failed saves ---------------------------------------------


def test_missing_output_folders_are_created(scene8, tmp_path):
    folder, Q, J = scene8
    out = tmp_path / "missing" / "dir" / "r.npz"
    r = track(folder, out, PARAMS, adapt="none", stop=2)
    assert len(TrackResult.load(out)) == 2 == len(r)


@pytest.mark.parametrize("case", ["file in the way", "folder as out", "fifo as out"])
def test_unwritable_output_is_refused_before_any_work(scene8, tmp_path, case):
    folder, Q, J = scene8
    if case == "file in the way":
        (tmp_path / "missing").write_text("a file where a folder should be")
        out, words = tmp_path / "missing" / "dir" / "r.npz", ["cannot create the folder", "in the way"]
    elif case == "folder as out":
        out, words = tmp_path / "adir", ["is a folder"]
        out.mkdir()
    else:
        out, words = tmp_path / "pipe.npz", ["not a regular file"]
        os.mkfifo(out)
    calls = []
    with pytest.raises(ResultFileError) as e:
        track(folder, out, PARAMS, adapt="none", stop=2, progress=lambda k, n: calls.append(k))
    assert str(out) in str(e.value) and calls == [], "refused before the first frame"
    for w in words:
        assert w in str(e.value)


def test_stop_past_the_end_is_refused_without_clamp(scene8, tmp_path):
    folder, Q, J = scene8
    with pytest.raises(ValueError, match=r"5:1000 reaches past the end of the sequence, which has 8 frames"):
        track(folder, tmp_path / "x.npz", PARAMS, adapt="none", start=5, stop=1000, clamp=False)
    assert not (tmp_path / "x.npz").exists()
    assert list(track(folder, tmp_path / "y.npz", PARAMS, adapt="none", start=6, stop=1000).frames) == [6, 7]


def _sabotage_at(k_bad, out):
    """on_frame that, after frame ``k_bad``, puts a file where the result's folder was: saves fail from then on."""
    import shutil

    def on_frame(k, r):
        if k == k_bad:
            shutil.rmtree(out.parent)
            out.parent.write_text("in the way")

    return on_frame


def test_a_failed_save_stops_the_run_and_rescues_the_frames(scene8, full, tmp_path, monkeypatch):
    import tempfile

    folder, Q, J = scene8
    _, whole = full
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    out = tmp_path / "res" / "r.npz"
    with pytest.raises(ResultFileError) as e:
        track(folder, out, PARAMS, adapt="none", save_every=2, on_frame=_sabotage_at(2, out))
    msg = str(e.value)
    (rescue,) = (tmp_path / "tmp").glob("r.rescued-*.npz")
    assert str(out) in msg and "cannot save the result" in msg and str(rescue) in msg and "resume" in msg
    saved = TrackResult.load(rescue)
    np.testing.assert_array_equal(saved.frames, [0, 1, 2, 3])  # every frame tracked before the failed save
    (tmp_path / "res").unlink()
    (tmp_path / "res").mkdir()
    os.replace(rescue, out)  # as the message says: move it, resume
    _same(track(folder, out, PARAMS, adapt="none", resume=True), whole)


def test_a_failed_save_without_a_rescue_says_what_the_file_keeps(scene8, tmp_path, monkeypatch):
    import tempfile

    folder, Q, J = scene8
    (tmp_path / "notafolder").write_text("x")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "notafolder"))
    out = tmp_path / "res" / "r.npz"
    with pytest.raises(ResultFileError, match="no rescue copy") as e:
        track(folder, out, PARAMS, adapt="none", save_every=2, on_frame=_sabotage_at(2, out))
    assert "keeps the 2 frames of its last save" in str(e.value)


def test_export_refuses_a_folder_and_creates_missing_ones(full, tmp_path):
    _, r = full
    (tmp_path / "exists").mkdir()
    with pytest.raises(ResultFileError, match="is a folder") as e:
        r.export(tmp_path / "exists", "csv")
    assert str(tmp_path / "exists") in str(e.value)
    r.export(tmp_path / "new" / "sub" / "r.json", "json")
    assert json.loads((tmp_path / "new" / "sub" / "r.json").read_text())["frames"] == list(range(8))
    with pytest.raises(ResultFileError, match="is a folder"):
        r.save(tmp_path / "exists")


def test_a_sequence_of_empty_frames_is_refused_before_any_output(tmp_path):
    from core.volume.grid import GridSpec
    from core.volume.npz import save_npz_volumes

    spec = GridSpec(origin=(0.0, 0.0, 0.0), shape=(6, 5, 4), voxel_size=0.02)
    p = tmp_path / "empty.npz"
    save_npz_volumes(p, np.zeros((3, 6, 5, 4), bool), spec, 30.0)
    with pytest.raises(VolumeFileError, match="empty.npz: all 3 frames are empty"):
        track(p, tmp_path / "out" / "r.npz", PARAMS, init="rest", adapt="none")
    assert not (tmp_path / "out").exists()
