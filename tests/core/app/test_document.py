"""The headless workbench document (no Qt imported)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from core.app.document import LAYERS, Document


def test_document_imports_no_qt():
    import subprocess

    code = (
        "import sys, core.app.document; bad = [m for m in sys.modules if m.split('.')[0] in "
        "('PySide6', 'vtk', 'vtkmodules', 'pyqtgraph', 'wombat_gui')]; assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_open_project_shows_frame_0_with_truth_pose(project_file, walk_scene):
    _, Q, J = walk_scene
    doc = Document()
    events = []
    doc.project_changed.connect(lambda: events.append("project"))
    assert doc.open_project(project_file)
    assert events == ["project"]
    assert doc.n_frames == 6 and doc.fps == 30.0 and doc.frame == 0
    assert doc.grid.count > 1000
    assert doc.pose_source == "truth (IK)"
    assert np.allclose(doc.points, J[0], atol=0.01)
    assert doc.transforms.shape == (doc.body.n_segments, 4, 4)
    assert 0.3 < doc.weight <= 1.0
    assert doc.rig is not None and doc.rig.n_cameras == 4
    assert not doc.dirty and doc.title == "walk.wombat.json"


def test_frames_step_and_clamp(project_file, walk_scene):
    _, _, J = walk_scene
    doc = Document()
    doc.open_project(project_file)
    frames, poses = [], []
    doc.frame_changed.connect(frames.append)
    doc.pose_changed.connect(lambda: poses.append(doc.frame))
    doc.next_frame()
    doc.next_frame()
    doc.prev_frame()
    doc.set_frame(99)
    doc.next_frame()  # at the end: stays
    doc.next_frame(wrap=True)  # wraps
    doc.set_frame(-3)
    assert frames == [1, 2, 1, 5, 0]
    assert poses == frames
    doc.set_frame(4)
    assert np.allclose(doc.points, J[4], atol=0.01)
    assert np.array_equal(doc.truth_joints(), J[4])


def test_latest_run_gives_the_pose_where_it_has_frames(project_with_run, walk_scene):
    path, name = project_with_run
    _, Q, _ = walk_scene
    doc = Document()
    assert doc.open_project(path)
    assert doc.run_name == name and doc.pose_source == f"run {name}"
    assert doc.state[0] == pytest.approx(Q[0, 0] + 0.1)
    doc.set_frame(4)  # past the run's frames: truth
    assert doc.pose_source == "truth (IK)"
    doc.set_frame(1)
    doc.set_run(None)
    assert doc.pose_source == "truth (IK)"


def test_layers_emit_and_validate(project_file):
    doc = Document()
    seen = []
    doc.layer_changed.connect(seen.append)
    doc.set_visible("voxels", False)
    doc.set_visible("voxels", False)  # no change, no event
    doc.set_opacity("model", 0.5)
    doc.set_voxel_style("surface")
    assert seen == ["voxels", "model", "voxel_style"]
    assert not doc.layer("voxels").visible and doc.layer("model").opacity == 0.5
    assert set(LAYERS) == {"voxels", "model", "points", "truth", "cameras", "floor"}
    with pytest.raises(ValueError, match="opacity"):
        doc.set_opacity("model", 2.0)
    with pytest.raises(ValueError, match="no layer"):
        doc.set_visible("nope", True)
    with pytest.raises(ValueError, match="voxel style"):
        doc.set_voxel_style("glyphs")


def test_save_as_and_reopen(project_file, tmp_path):
    from core.tracking.params import FilterParams

    doc = Document()
    doc.open_project(project_file)
    dirty = []
    doc.dirty_changed.connect(dirty.append)
    p = doc.project.parameters
    doc.set_parameters(FilterParams(annealing=type(p.annealing)(particles=50)))
    assert doc.dirty
    other = tmp_path / "elsewhere" / "copy.wombat.json"
    other.parent.mkdir()
    assert doc.save_as(other)
    assert not doc.dirty and dirty == [True, False]
    again = Document()
    assert again.open_project(other)
    assert again.project.parameters.annealing.particles == 50
    assert again.n_frames == 6


def test_untitled_project_is_dirty_until_saved_as(walk_scene, tmp_path):
    folder, _, _ = walk_scene
    doc = Document()
    assert doc.new_project(folder)
    assert doc.untitled and doc.dirty and doc.n_frames == 6 and doc.truth is not None
    assert not doc.save()
    assert "Save As" in doc.last_error
    assert doc.save_as(tmp_path / "new.wombat.json")
    assert not doc.dirty and not doc.untitled
    d = json.loads((tmp_path / "new.wombat.json").read_text())
    assert not d["volumes"].startswith("/")
    assert Document().open_project(tmp_path / "new.wombat.json")


def test_a_new_project_gets_the_wombat_preset_titled_or_not(walk_scene, tmp_path):
    """As `wombat project new` gives it: File > New, untitled or saved at once, is not the thesis setting."""
    from core.tracking.params import FilterParams, preset

    folder, _, _ = walk_scene
    for path in (None, tmp_path / "titled.wombat.json"):
        doc = Document()
        assert doc.new_project(folder, path)
        assert doc.project.parameters == preset("wombat") != FilterParams()
    doc.save_as(tmp_path / "untitled-saved.wombat.json")
    assert Document().open_project(tmp_path / "untitled-saved.wombat.json")


@pytest.mark.parametrize(
    "content, match",
    [
        ("{not json", "not valid JSON"),
        ('{"format": "wombat-project", "version": 1, "volumes": "missing"}', "does not exist"),
        ('{"format": "other"}', "not a wombat project"),
    ],
)
def test_broken_project_reports_and_keeps_the_open_one(project_file, tmp_path, content, match):
    bad = tmp_path / "bad.wombat.json"
    bad.write_text(content)
    doc = Document()
    assert doc.open_project(project_file)
    errors = []
    doc.error.connect(errors.append)
    assert not doc.open_project(bad)
    assert len(errors) == 1 and match in errors[0] and str(bad) in errors[0]
    assert doc.project.path == project_file and doc.n_frames == 6
    assert not Document().open_project(tmp_path / "absent.wombat.json")


def test_close_and_edit_pose(project_file):
    doc = Document()
    doc.open_project(project_file)
    q = doc.state
    q[0] += 1.0
    doc.set_state(q)
    assert doc.pose_source == "edited" and doc.weight < 0.2
    doc.close_project()
    assert doc.project is None and doc.grid is None and doc.n_frames == 0
    doc.set_frame(3)  # nothing open: a no-op


def test_a_tracked_run_is_shown_with_its_adapted_model(walk_scene, tmp_path):
    """A real tracking run (adapted to the subject) shows its points where the run put them."""
    from core.project.file import new_project
    from core.tracking.params import FilterParams
    from core.tracking.run import track

    folder = walk_scene[0]
    proj = new_project(tmp_path / "p.wombat.json", folder)
    params = FilterParams.from_dict({"annealing": {"particles": 10, "layers": 2}})
    out = tmp_path / "runs" / "r.npz"
    out.parent.mkdir()
    result = track(folder, out, params, stop=3)
    proj.add_run("r", out, params)
    doc = Document()
    assert doc.open_project(proj.path)
    assert doc.run_name == "r" and doc.body is not doc.project_body
    for k in range(3):
        doc.set_frame(k)
        np.testing.assert_allclose(doc.points, result.points[k], atol=1e-9)
    doc.set_run(None)
    assert doc.body is doc.project_body


def test_storing_a_gold_pose_writes_only_its_entry_and_keeps_other_changes_unsaved(project_file):
    from core.project.file import load_project
    from core.tracking.params import FilterParams

    doc = Document()
    assert doc.open_project(project_file)
    before = json.loads(project_file.read_text())
    doc.set_parameters(FilterParams().with_annealing(particles=42))
    assert doc.dirty
    doc.set_frame(2)
    gold = doc.state
    gold[doc.body.dof("elbow_l.rx")] = 0.5
    doc.set_state(gold)
    assert doc.save_gold()
    assert doc.dirty  # the parameters are still unsaved ...
    after = json.loads(project_file.read_text())
    assert after.pop("gold") == {"2": pytest.approx(list(gold))}
    assert after == before  # ... and the file changed in its gold entry only
    assert doc.pose_source == "gold" and doc.edited_frames == []
    again = load_project(project_file)
    assert again.parameters.annealing.particles != 42
    assert doc.delete_gold(2) and doc.dirty
    assert json.loads(project_file.read_text()) == before
    assert doc.pose_source == "truth (IK)"


def test_gold_pose_is_shown_at_its_frame_before_a_run(project_with_run):
    path, name = project_with_run
    doc = Document()
    assert doc.open_project(path)
    assert doc.pose_source == f"run {name}"
    gold = doc.state
    gold[doc.body.dof("knee_r.rx")] = -1.0
    doc.set_state(gold)
    assert doc.save_gold()
    doc.set_frame(3)
    doc.set_frame(0)
    assert doc.pose_source == "gold" and np.array_equal(doc.state, gold)
    other = Document()  # as it opens again
    assert other.open_project(path)
    assert other.frame == 0 and other.pose_source == "gold"


def test_hand_edits_are_kept_per_frame_and_count_as_unsaved(project_file):
    doc = Document()
    assert doc.open_project(project_file)
    changed = []
    doc.edits_changed.connect(lambda: changed.append(doc.edited_frames))
    doc.set_frame(1)
    truth = doc.state
    q = truth.copy()
    q[doc.body.dof("shoulder_l.rx")] = 1.0
    doc.set_state(q)
    assert doc.dirty and doc.edited_frames == [1] and changed == [[1]]
    doc.set_frame(4)
    assert doc.pose_source == "truth (IK)"
    doc.set_frame(1)
    assert doc.pose_source == "edited" and np.array_equal(doc.state, q)
    assert np.array_equal(doc.edited_state(1), q) and doc.edited_state(4) is None
    doc.set_state(truth)  # back to the frame's own pose: no edit, nothing unsaved
    assert doc.pose_source == "truth (IK)" and doc.edited_frames == [] and not doc.dirty
    doc.set_state(q)
    assert doc.discard_edit(1) and not doc.discard_edit(1)
    assert np.array_equal(doc.state, truth) and not doc.dirty
    doc.set_state(q)
    assert doc.open_project(project_file)  # another copy of the project: its edits start afresh
    assert doc.edited_frames == [] and not doc.dirty


def test_gold_poses_need_a_file_and_a_readable_one(walk_scene, project_file, tmp_path):
    doc = Document()
    assert doc.new_project(walk_scene[0])
    assert not doc.save_gold() and "Save As" in doc.last_error
    assert doc.open_project(project_file)
    project_file.write_text("{broken")
    assert not doc.save_gold()
    assert str(project_file) in doc.last_error and "cannot be read as a project" in doc.last_error
    assert doc.gold_frames == []


def test_show_gold_goes_to_the_frame_and_replaces_its_edits(project_file):
    doc = Document()
    assert doc.open_project(project_file)
    doc.set_frame(3)
    gold = doc.state
    gold[0] += 0.05
    assert doc.save_gold(state=gold)
    doc.set_state(gold * 0.5)
    doc.set_frame(0)
    assert doc.show_gold(3)
    assert doc.frame == 3 and doc.pose_source == "gold" and np.array_equal(doc.state, gold)
    assert not doc.show_gold(4)


def test_the_shown_weight_sees_the_voxels_as_the_tracker_does(project_file):
    """The weight of the shown pose uses the weighting's region and closing, and follows their change."""
    from dataclasses import replace

    from core.measure.weight import Scorer, observe

    doc = Document()
    assert doc.open_project(project_file)

    def tracker_weight():
        w = doc.project.parameters.weighting
        return float(Scorer(doc.body, doc.grid.voxel_size, w).weigh(observe(doc.grid, w), doc.state[None])[0])

    assert doc.weight == pytest.approx(tracker_weight(), abs=1e-12)
    params = doc.project.parameters
    closed = replace(params, weighting=replace(params.weighting, fill_holes=2, roi_margin=0.02))
    doc.set_parameters(closed)
    assert doc.weight == pytest.approx(tracker_weight(), abs=1e-12)
    assert doc.weight != pytest.approx(
        float(Scorer(doc.body, doc.grid.voxel_size).weigh(observe(doc.grid, params.weighting), doc.state[None])[0]),
        abs=1e-9,
    )
