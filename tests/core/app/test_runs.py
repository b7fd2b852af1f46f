"""Filter runs from the workbench, headless: parameter schema, run bookkeeping, cancel, comparison, parameter sets."""

from __future__ import annotations

import json
import threading
import time
from dataclasses import fields

import numpy as np
import pytest

from core.app.document import Document
from core.evaluate.joints import error_table
from core.mocap import load_truth_npz
from core.project.file import load_project, new_project
from core.app.runs import (
    COMPARISON_COLUMNS,
    FilterRun,
    comparison_rows,
    default_init,
    layer_series,
    parameter_groups,
    run_errors,
    sequence_series,
    text_value,
    with_value,
)
from core.tracking.params import FilterParams
from core.tracking.result import TrackResult

#: small enough for a few seconds a run
SMALL = FilterParams().with_annealing(particles=16, layers=3, elites=2)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """Six frames of the synthetic walk at 2 cm (as the workbench tests use), with truth."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    Q = synthetic_walk(body, 6)
    _, J = forward_kinematics_batch(body, Q)
    folder = tmp_path_factory.mktemp("scene") / "walk"
    scene_from_joints(J, 30.0, folder, SceneOptions(voxel_size=0.02, n_cameras=4, image_size=(320, 240)))
    return folder


@pytest.fixture
def project(scene, tmp_path):
    p = new_project(tmp_path / "walk.wombat.json", scene, parameters=SMALL)
    return p


# -- the parameter schema ----------------------------------------------------------------


def test_groups_are_generated_from_the_dataclasses():
    p = FilterParams()
    groups = parameter_groups(p, voxel_size=0.02)
    keys = [k for k, _t, _f in groups]
    assert keys == ["rasterisation", "weighting", "partitioning", "annealing", "transition"]
    by = {k: items for k, _t, items in groups}
    assert by["rasterisation"][0].value == "2 cm" and by["rasterisation"][0].kind == "info"
    for k in ("weighting", "partitioning", "annealing", "transition"):  # every field, none twice
        assert [f.name for f in by[k]] == [f.name for f in fields(getattr(p, k))]
        for f in by[k]:
            assert f.kind in ("int", "float", "bool", "choice", "text")
    ann = {f.name: f for f in by["annealing"]}
    assert ann["particles"].kind == "int" and ann["particles"].value == 100
    assert ann["diffusion"].kind == "choice" and "covariance" in ann["diffusion"].choices
    assert ann["survival"].kind == "float" and "(0, 1)" in ann["survival"].tip  # from the docstring
    w = {f.name: f for f in by["weighting"]}
    assert w["overlap_detection"].kind == "bool"


def test_labels_tips_and_choices_are_the_fields_declarations():
    from core.tracking.params import PARAMETERS

    groups = {k: items for k, _t, items in parameter_groups(FilterParams())}
    for group, declared in PARAMETERS.items():
        assert [f.name for f in groups[group]] == list(declared)
        for f in groups[group]:
            param = declared[f.name]
            assert f.label == param.title(f.name) and f.tip == param.help.replace("``", "")
            assert f.choices == param.choices and (f.kind == "choice") == bool(param.choices)
    by = {f.name: f for f in groups["weighting"] + groups["transition"] + groups["partitioning"]}
    assert by["roi_margin"].label == "ROI margin (m)"  # the label and the range's unit
    assert by["root_angular_speed"].label == "body turning speed (rad/s)"
    assert by["trunk_factor"].label == "trunk layers (× layers)"
    assert "custom" in by["scheme"].choices  # the tree sets partitions too


def test_with_value_validates_and_keeps_the_old_params():
    p = FilterParams()
    q = with_value(p, "annealing", "particles", 40)
    assert q.annealing.particles == 40 and p.annealing.particles == 100
    decay = with_value(p, "annealing", "decay", 1).annealing.decay  # a whole number for a float field
    assert decay == 1.0 and isinstance(decay, float)
    with pytest.raises(ValueError, match="survival rate alpha must be in"):
        with_value(p, "annealing", "survival", 1.5)
    with pytest.raises(ValueError, match="elites must be"):
        with_value(p, "annealing", "particles", 3)  # fewer particles than elites (5)
    with pytest.raises(ValueError, match="self-overlap penalty"):
        with_value(p, "weighting", "self_overlap_penalty", -1.0)
    with pytest.raises(ValueError, match="no parameter"):
        with_value(p, "annealing", "nonsense", 1)
    q = with_value(p, "partitioning", "partitions", "root; hip_l knee_l")
    assert q.partitioning.partitions == (("root",), ("hip_l", "knee_l"))
    assert text_value("weighting", "part_weights", "") is None


# -- runs ------------------------------------------------------------------------------------


def test_a_run_is_recorded_with_its_parameters(project, scene):
    truth = load_truth_npz(scene / "truth.npz")
    assert default_init(project, truth, 0) == "truth"
    job = FilterRun(project, SMALL, 1, 4, truth=truth)
    seen = []
    result = job.execute(on_frame=seen.append)
    assert job.status == "finished" and job.error is None
    assert seen == [1, 2, 3] and job.done == 3
    assert list(result.frames) == [1, 2, 3]
    live = job.snapshot()
    np.testing.assert_array_equal(live.states, result.states)  # the live copy is the run
    np.testing.assert_array_equal(live.diagnostics, result.diagnostics)
    assert live.meta["model_xml"] == result.meta["model_xml"]  # shown with the model tracked with
    job.finish()
    back = load_project(project.path)
    assert [r["name"] for r in back.runs] == [job.name]
    assert back.runs[0]["parameters"] == SMALL.to_dict()
    stored = TrackResult.load(back.resolve(back.runs[0]["file"]))
    np.testing.assert_array_equal(stored.states, result.states)
    assert job.frames_per_second() > 0


def test_cancel_keeps_the_frames_finished(project, scene):
    truth = load_truth_npz(scene / "truth.npz")
    job = FilterRun(project, SMALL, 0, None, truth=truth)
    first = threading.Event()

    def on_frame(k):
        first.set()

    t = threading.Thread(target=job.execute, kwargs={"on_frame": on_frame})
    t.start()
    assert first.wait(120)
    job.cancel()
    t.join(120)
    assert not t.is_alive()
    assert job.status == "cancelled"
    assert 1 <= job.done < 6
    result = job.finish()
    assert len(result) == job.done
    back = load_project(project.path)
    assert back.runs and back.runs[-1]["name"] == job.name
    assert len(TrackResult.load(back.resolve(back.runs[-1]["file"]))) == job.done


def test_a_run_cancelled_before_its_first_frame_is_not_recorded(project, scene):
    job = FilterRun(project, SMALL, 0, 3, truth=load_truth_npz(scene / "truth.npz"))
    job.cancel()
    job.execute()
    assert job.done == 0
    assert job.finish() is None
    assert load_project(project.path).runs == []
    assert not job.path.exists()


def test_bad_runs_are_refused_or_reported(project, scene):
    with pytest.raises(ValueError, match="no truth"):
        FilterRun(project, SMALL, 0, 3, init="truth", truth=None)
    with pytest.raises(ValueError, match="gold pose at frame 2"):
        FilterRun(project, SMALL, 2, 3, init="gold")
    with pytest.raises(ValueError, match="empty"):
        FilterRun(project, SMALL, 3, 3)
    job = FilterRun(project, SMALL, 0, 3, truth=load_truth_npz(scene / "truth.npz"))
    job.volumes = scene / "missing"
    assert job.execute() is None
    assert job.status == "failed" and "missing" in job.error
    assert job.finish() is None


# -- comparison -------------------------------------------------------------------------------


def _fake_run(Q_like, J, shift, frames, seconds=0.1, params=SMALL):
    import types

    res = TrackResult.empty(
        Q_like.shape[1], J.shape[1], 2, {"fps": 30.0, "params": params.to_dict(), "point_names": []}
    )
    for k in frames:
        P = J[k] + shift
        d = np.arange(14, dtype=float).reshape(2, 7) + k
        res.append(
            k,
            types.SimpleNamespace(
                state=Q_like[k],
                points=P,
                weight=0.5 + 0.01 * k,
                diagnostics=d,
                partition_of_layer=[0, 0],
                evaluations=1,
                seconds=seconds,
            ),
        )
    return res


def test_comparison_rows_are_error_table(scene):
    truth = load_truth_npz(scene / "truth.npz")
    J = truth.positions
    Q = np.zeros((6, 4))
    a = _fake_run(Q, J, np.array([0.03, 0.0, 0.0]), range(6))
    b = _fake_run(Q, J, np.array([0.0, 0.0, 0.08]), range(2, 5), seconds=0.5, params=SMALL.with_annealing(particles=40))
    rows = comparison_rows({"a": a, "b": b}, truth)
    assert [r["name"] for r in rows] == ["a", "b"]
    assert set(rows[0]) == {k for k, _h in COMPARISON_COLUMNS} | {"notes"}
    for r, res in zip(rows, (a, b)):
        t = error_table(res.points, J[res.frames], list(truth.names), frames=res.frames)
        assert (r["mean_cm"], r["p95_cm"], r["max_cm"]) == (t["mean_cm"], t["p95_cm"], t["max_cm"])
        assert r["frames"] == len(res)
    assert rows[0]["mean_cm"] == pytest.approx(3.0) and rows[1]["max_cm"] == pytest.approx(8.0)
    assert rows[1]["particles"] == 40 and rows[1]["seconds"] == pytest.approx(1.5)
    assert rows[1]["fps"] == pytest.approx(2.0)
    no_truth = comparison_rows({"a": a}, None)
    assert no_truth[0]["mean_cm"] is None and no_truth[0]["frames"] == 6
    for key in ("mean_cm", "corrected_cm", "aligned_cm", "lost_s"):  # empty, and the tooltip says why
        assert no_truth[0][key] is None and "no truth" in no_truth[0]["notes"][key]
    # these 4-DOF states fit no model: the protocol's cells are empty and say so
    assert rows[0]["corrected_cm"] is None and "fit no model" in rows[0]["notes"]["corrected_cm"]
    assert rows[0]["layers"] == SMALL.annealing.layers
    a.partition_of_layer = np.array([0, 0, 0, 0, 1, 1])  # a trunk that annealed longer
    assert comparison_rows({"a": a}, None)[0]["layers"] == f"{SMALL.annealing.layers} (trunk 4)"


def test_plot_series_are_the_result_arrays(scene):
    truth = load_truth_npz(scene / "truth.npz")
    res = _fake_run(np.zeros((6, 4)), truth.positions, np.array([0.0, 0.05, 0.0]), range(1, 5))
    s = layer_series(res, 3)
    np.testing.assert_array_equal(s["best"], res.diagnostics[2, :, 0])
    np.testing.assert_array_equal(s["beta"], res.diagnostics[2, :, 3])
    np.testing.assert_array_equal(s["layer"], [1, 2])
    assert layer_series(res, 0) is None and layer_series(None, 1) is None
    q = sequence_series(res, truth)
    np.testing.assert_array_equal(q["frames"], [1, 2, 3, 4])
    np.testing.assert_array_equal(q["weights"], res.weights)
    np.testing.assert_allclose(q["error_cm"], run_errors(res, truth)["per_frame_cm"])
    np.testing.assert_allclose(q["error_cm"], 5.0)
    assert np.isnan(sequence_series(res, None)["error_cm"]).all()


# -- parameter sets in the project and the document ----------------------------------------------


def test_parameter_sets_round_trip_and_old_files_load(project):
    fast = FilterParams().with_annealing(particles=30, layers=4)
    project.set_parameter_set("fast", fast)
    d = json.loads(project.path.read_text())
    assert d["parameter_sets"]["fast"]["annealing"]["particles"] == 30
    back = load_project(project.path)
    assert back.parameter_sets == {"fast": fast}
    assert back.delete_parameter_set("fast") and not back.delete_parameter_set("fast")
    assert "parameter_sets" not in json.loads(project.path.read_text())  # as an old file
    assert load_project(project.path).parameter_sets == {}
    d["parameter_sets"] = {"bad": {"annealing": {"particles": 1}}}
    project.path.write_text(json.dumps(d))
    from core.errors import ProjectFileError

    with pytest.raises(ProjectFileError, match="parameter set 'bad'.*particles"):
        load_project(project.path)


def test_document_runs_and_parameter_sets(project, scene):
    doc = Document()
    assert doc.open_project(project.path)
    events = []
    doc.runs_changed.connect(lambda: events.append("runs"))
    doc.parameters_changed.connect(lambda: events.append("params"))
    doc.set_parameters(SMALL.with_annealing(layers=2))
    assert doc.save_parameter_set("two layers") and not doc.dirty
    doc.set_parameters(SMALL)
    assert doc.load_parameter_set("two layers") and doc.project.parameters.annealing.layers == 2
    assert not doc.load_parameter_set("nothing")
    job = doc.start_run(0, 3)
    assert job is not None and doc.run_going
    assert doc.start_run(0, 3) is None and "going already" in doc.last_error
    assert not doc.open_project(project.path)  # not while a run is going
    t = threading.Thread(target=job.execute)
    t.start()
    while job.done == 0 and t.is_alive():
        time.sleep(0.01)
    doc.follow_run()
    assert doc.run_name == job.name and doc.frame == int(doc.runs[job.name].frames[-1])
    t.join()
    doc.finish_run()
    assert not doc.run_going and not doc.dirty
    assert len(doc.runs[job.name]) == 3 and doc.frame == 2
    assert doc.pose_source == f"run {job.name}"
    np.testing.assert_allclose(doc.state, doc.runs[job.name].states[-1])
    assert "runs" in events and "params" in events
    doc2 = Document()
    assert doc2.open_project(project.path)
    assert job.name in doc2.runs and doc2.parameter_sets == ["two layers", "wombat (preset)", "thesis (preset)"]
    assert doc2.project.runs[-1]["parameters"]["annealing"]["layers"] == 2


def test_built_in_presets_load_but_are_not_overwritten(project):
    from core.tracking.params import FilterParams, preset

    doc = Document()
    assert doc.open_project(project.path)
    assert doc.load_parameter_set("thesis (preset)") and doc.project.parameters == FilterParams()
    assert doc.load_parameter_set("wombat (preset)") and doc.project.parameters == preset("wombat")
    assert not doc.save_parameter_set("thesis (preset)") and "built-in preset" in doc.last_error
    assert not doc.delete_parameter_set("wombat (preset)")
    assert "thesis (preset)" not in doc.project.parameter_sets
    doc.discard_changes()


# -- runs entered in the project as they start -------------------------------------------------


def test_a_registered_run_is_in_the_project_while_it_goes(project, scene):
    truth = load_truth_npz(scene / "truth.npz")
    job = FilterRun(project, SMALL, 1, 3, truth=truth)
    job.register()
    (entry,) = load_project(project.path).runs  # on disk before the first frame
    assert entry["name"] == job.name and entry["status"] == "running" and entry["frames"] == [1, 3]
    assert entry["init"] == "truth" and entry["adapt"] == "truth+sizes"
    job.execute()
    job.finish()
    (entry,) = load_project(project.path).runs
    assert entry["status"] == "finished" and entry["tracked"] == 2


def test_a_registered_run_cancelled_before_its_first_frame_leaves_nothing(project, scene):
    job = FilterRun(project, SMALL, 0, 3, truth=load_truth_npz(scene / "truth.npz"))
    job.register()
    job.cancel()
    job.execute()
    assert job.finish() is None
    assert load_project(project.path).runs == [] and not job.path.exists()


def test_a_cancelled_registered_run_is_stopped_and_resumable_from_the_command_line(project, scene, capsys):
    from core.cli import main

    truth = load_truth_npz(scene / "truth.npz")
    job = FilterRun(project, SMALL, 0, 4, truth=truth, adapt=False)
    job.register()
    job.execute(on_frame=lambda k: job.cancel() if k == 1 else None)
    assert job.status == "cancelled" and job.done == 2
    job.finish()
    (entry,) = load_project(project.path).runs
    assert entry["status"] == "stopped" and entry["tracked"] == 2 and "cancelled" in entry["note"]
    assert main(["track", str(project.path), "--resume"]) == 0
    assert f"resuming run {job.name}" in capsys.readouterr().out
    (entry,) = load_project(project.path).runs
    assert entry["status"] == "finished" and entry["tracked"] == 4
    whole = FilterRun(project, SMALL, 0, 4, truth=truth, adapt=False)
    whole.execute()
    np.testing.assert_array_equal(TrackResult.load(job.path).states, whole.result.states)  # bit for bit


def test_the_document_registers_a_run_as_it_starts(project, scene):
    doc = Document()
    assert doc.open_project(project.path)
    doc.set_parameters(SMALL.with_annealing(layers=2))  # unsaved: written with the run's entry
    job = doc.start_run(0, 2)
    assert job is not None and not doc.dirty
    (entry,) = load_project(project.path).runs
    assert entry["name"] == job.name and entry["status"] == "running"
    assert load_project(project.path).parameters.annealing.layers == 2
    job.execute()
    doc.finish_run()
    (entry,) = load_project(project.path).runs
    assert entry["status"] == "finished"
    assert doc.start_run(0, 2, name=job.name) is None and "exists already" in doc.last_error


# -- which set the parameters are ----------------------------------------------------------------


def test_the_active_parameter_set_is_the_set_the_parameters_equal(project):
    from core.tracking.params import preset

    doc = Document()
    assert doc.open_project(project.path)
    assert doc.project.parameters == SMALL  # no set
    assert doc.active_parameter_set is None and doc.modified_from is None
    assert doc.parameter_set_text == "not a stored set"
    assert doc.load_parameter_set("wombat (preset)")
    assert doc.active_parameter_set == "wombat (preset)" == doc.parameter_set_text
    doc.set_parameters(preset("wombat").with_annealing(particles=30))
    assert doc.active_parameter_set is None and doc.modified_from == "wombat (preset)"
    assert doc.parameter_set_text == "modified from wombat (preset)"
    assert doc.save_parameter_set("thirty")
    assert doc.active_parameter_set == "thirty" and doc.modified_from is None
    doc.set_parameters(preset("wombat"))  # edited back to the preset's values: that set again
    assert doc.active_parameter_set == "wombat (preset)"
    doc.set_parameters(preset("thesis"))
    assert doc.active_parameter_set == "thesis (preset)"
    assert doc.save_parameter_set("same as thesis")  # two sets of the same values: the one stored
    assert doc.active_parameter_set == "same as thesis"
    assert doc.load_parameter_set("thesis (preset)") and doc.active_parameter_set == "thesis (preset)"
    doc.set_parameters(SMALL)
    assert doc.modified_from == "thesis (preset)"
    assert doc.load_parameter_set("thirty")
    doc.set_parameters(SMALL)
    assert doc.delete_parameter_set("thirty")  # the set changed from is gone
    assert doc.modified_from is None and doc.parameter_set_text == "not a stored set"
    again = Document()  # a project opened on a stored set's values names it
    assert again.open_project(project.path)
    again.set_parameters(preset("thesis"))
    assert again.active_parameter_set == "same as thesis"  # the stored sets come first
    doc.discard_changes()
    again.discard_changes()
    assert Document().active_parameter_set is None


# -- how fast a run is, and its state ----------------------------------------------------------------


def test_frames_per_second_is_frames_over_tracking_time(project, scene):
    from core.app.runs import frames_per_second

    truth = load_truth_npz(scene / "truth.npz")
    res = _fake_run(np.zeros((6, 4)), truth.positions, np.zeros(3), range(4), seconds=0.25)
    assert frames_per_second(res) == pytest.approx(4.0)
    assert frames_per_second(None) is None
    assert frames_per_second(TrackResult.empty(4, 15, 2, {})) is None
    assert comparison_rows({"a": res}, truth)[0]["fps"] == frames_per_second(res)
    job = FilterRun(project, SMALL, 0, 3, truth=truth)
    assert job.frames_per_second() == 0.0 and job.elapsed() == 0.0
    job.execute()
    # the run's own figure is its result's (preparation not counted), as the table shows it
    assert job.frames_per_second() == pytest.approx(frames_per_second(job.result))
    assert job.frames_per_second() == comparison_rows({job.name: job.result}, truth)[0]["fps"]
    assert job.elapsed() > float(np.sum(job.result.seconds))  # the wall time includes preparing


def test_the_status_column_comes_from_the_project_entries(scene):
    from core.app.runs import run_status

    truth = load_truth_npz(scene / "truth.npz")
    res = _fake_run(np.zeros((6, 4)), truth.positions, np.zeros(3), range(2))
    assert run_status({"name": "a"}) == "finished"  # entries older than run states
    assert run_status({"name": "a", "status": "stopped", "note": "cancelled: frames 0-1"}) == "stopped"
    assert run_status({"name": "a", "status": "stopped", "note": "failed: frames 0-1"}) == "failed"
    assert run_status({"name": "a", "status": "stopped"}, running=True) == "running"
    assert run_status(None) is None
    rows = comparison_rows({"a": res, "b": res}, None, {"a": "stopped"})
    assert [r["status"] for r in rows] == ["stopped", None]


def test_comparison_rows_hold_the_protocols_figures():
    """A 45-frame run (1.5 s at 30 fps) whose joints sit 4 cm off the truth, fixed in each joint's segment:
    raw about 4 cm, corrected about 0 after the 1 s calibration window, aligned the rigid fit's rest."""
    from core.evaluate.protocol import evaluate_run, segment_rotations
    from core.mocap.motion import MotionData
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk

    body = default_body()
    Q = synthetic_walk(body, 60)
    _, J = forward_kinematics_batch(body, Q)
    truth = MotionData(np.asarray(J), tuple(body.point_names), 30.0)
    offset = np.array([0.0, 0.04, 0.0])  # in each point's segment frame
    moved = J - np.einsum("tjik,k->tji", segment_rotations(body, Q), offset)  # truth - estimate = R @ offset
    res = TrackResult.empty(Q.shape[1], J.shape[1], 1, {"fps": 30.0})
    for k in range(5, 50):
        res.append(k, _frame(Q[k], moved[k]))
    (row,) = comparison_rows({"walk": res}, truth, bodies={"walk": body})
    report = evaluate_run(res, J, body, 30.0, angles=False)
    assert row["mean_cm"] == pytest.approx(4.0, abs=1e-6)
    assert row["corrected_cm"] == report["corrected"]["overall"]["mean"]
    assert row["aligned_cm"] == report["aligned"]["overall"]["mean"]
    assert row["lost_s"] == report["lost"]["seconds_lost"] == 0.0
    assert row["corrected_cm"] == pytest.approx(0.0, abs=1e-3)  # the segment-fixed offset is taken out exactly
    assert 0.0 < row["aligned_cm"] < 4.0  # a rigid move takes part of it out, not all: the segments turn apart
    assert row["notes"] == {}
    # without a model given, the run is evaluated on its own (here the default) model: the same figures
    assert comparison_rows({"walk": res}, truth)[0]["corrected_cm"] == row["corrected_cm"]
    # frames past the truth's end count as unknown
    short = MotionData(np.asarray(J[:40]), tuple(body.point_names), 30.0)
    (cut,) = comparison_rows({"walk": res}, short, bodies={"walk": body})
    assert cut["corrected_cm"] == pytest.approx(0.0, abs=1e-3) and cut["aligned_cm"] is not None
    # a run within the calibration window: corrected empty, with the reason
    first = TrackResult.empty(Q.shape[1], J.shape[1], 1, {"fps": 30.0})
    for k in range(10):
        first.append(k, _frame(Q[k], moved[k]))
    (row,) = comparison_rows({"first": first}, truth, bodies={"first": body})
    assert row["corrected_cm"] is None and "calibration window" in row["notes"]["corrected_cm"]
    assert row["aligned_cm"] is not None and row["mean_cm"] == pytest.approx(4.0, abs=1e-6)
    # lost: a joint 30 cm off for 15 frames (0.5 s > 1/3 s) of the 45
    far = TrackResult.empty(Q.shape[1], J.shape[1], 1, {"fps": 30.0})
    for k in range(5, 50):
        p = J[k].copy()
        if 20 <= k < 35:
            p[3] += [0.3, 0.0, 0.0]
        far.append(k, _frame(Q[k], p))
    (row,) = comparison_rows({"far": far}, truth, bodies={"far": body})
    assert row["lost_s"] == pytest.approx(15 / 30.0)


def _frame(q, points):
    import types

    return types.SimpleNamespace(
        state=q,
        points=points,
        weight=0.5,
        diagnostics=np.zeros((1, 7)),
        partition_of_layer=[0],
        evaluations=1,
        seconds=0.01,
    )
