"""Assisted annotation in the Pose tab: Fit to volume, Propagate, Interpolate and the proposals — each an
undoable step from the Edit menu, and never over a gold pose or a hand edit without the user's say."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QKeySequence  # noqa: E402

from core.measure.weight import Observation, Scorer  # noqa: E402
from core.project.file import load_project  # noqa: E402

#: the window answers every unsaved-changes question with "discard" (see conftest.py)
QUIET_DIALOGS = True


def _rough(doc, seed=1):
    rng = np.random.default_rng(seed)
    body = doc.body
    return body.clip(doc.state + rng.normal(size=body.n_dofs) * np.where(body.dof_axis < 3, 0.04, 0.12))


def _error(doc) -> float:
    """Mean distance of the shown pose's evaluation points from the frame's truth, metres."""
    return float(np.linalg.norm(doc.points - doc.truth_joints(), axis=1).mean())


def test_fit_to_volume_is_one_undoable_step_from_the_edit_menu(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    doc.set_frame(2)
    panel.apply_state(_rough(doc), "rough pose")
    rough, before, rough_error = doc.state, doc.weight, _error(doc)
    assert window.act_fit.shortcut() == QKeySequence("Ctrl+F")
    window.act_fit.trigger()
    assert doc.weight > before and doc.pose_source == "edited"
    assert f"weight {before:.3f} → {doc.weight:.3f}" in panel.message_label.text()
    assert _error(doc) < rough_error
    assert panel.undo_stack.count() == 2 and panel.undo_stack.undoText() == "fit to volume"
    window.act_undo.trigger()  # the hand-set pose back
    assert np.array_equal(doc.state, rough)
    window.act_redo.trigger()
    assert doc.weight > before


def test_fit_of_the_selected_joint_moves_only_it(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    doc.set_frame(3)
    i = panel.dof_index("knee_r.rx")
    panel.set_dof(i, math.degrees(doc.state[i]) + 25.0)
    start = doc.state
    assert not panel.fit_joint_check.isEnabled()
    s = int(doc.body.dof_segment[i])
    assert panel.select_segment(s) is not None
    assert panel.fit_joint_check.isEnabled() and panel.fit_joint_check.text() == "knee_r only"
    panel.fit_joint_check.setChecked(True)
    assert panel.fit_to_volume()
    moved = {doc.body.dof_names[j] for j in np.flatnonzero(doc.state != start)}
    assert moved and all(n.startswith("knee_r.") for n in moved)
    assert "knee_r's DOFs" in panel.message_label.text()


def test_propagate_proposes_poses_to_accept_and_undo(window, project_file, qtbot):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    assert panel.save_gold()  # frame 0
    doc.set_frame(3)
    panel.set_dof(panel.dof_index("elbow_l.rx"), 35.0)  # a hand edit on the way
    hand = doc.state
    doc.set_frame(0)
    panel.propagate_spin.setValue(4)
    panel.propagate_button.click()
    assert panel.job_running and not panel.propagate_button.isEnabled()
    assert panel.assist_progress.isVisible() and panel.assist_cancel_button.isVisible()
    qtbot.waitUntil(lambda: not panel.job_running, timeout=120_000)
    assert doc.proposed_frames == [1, 2, 4]
    assert np.array_equal(doc.edited_state(3), hand)  # the hand edit kept
    assert "Kept your own pose at frame 3" in panel.message_label.text()
    assert window.timeline.marks.proposed == [1, 2, 4] and 3 in window.timeline.marks.edited
    # accept one, at its frame; the Edit menu undoes it there
    doc.set_frame(2)
    assert doc.pose_source == "proposed" and "(proposed)" in panel.weight_label.text()
    assert panel.accept_button.isEnabled()
    proposal = doc.state
    panel.accept_button.click()
    assert doc.gold_frames == [0, 2] and sorted(load_project(project_file).gold_states()) == [0, 2]
    assert doc.pose_source == "gold" and doc.proposed_frames == [1, 4]
    window.act_undo.trigger()
    assert doc.gold_frames == [0] and doc.pose_source == "proposed" and np.array_equal(doc.state, proposal)
    assert sorted(load_project(project_file).gold_states()) == [0]
    window.act_redo.trigger()
    assert doc.gold_frames == [0, 2]
    # accept all the rest; one undo takes them all back
    panel.accept_all_button.click()
    assert doc.gold_frames == [0, 1, 2, 4] and doc.proposed_frames == [] and doc.edited_frames == [3]
    window.act_undo.trigger()
    assert doc.gold_frames == [0, 2] and doc.proposed_frames == [1, 4]
    # the propagation itself is undone at the frame it was started from
    doc.set_frame(0)
    window.act_undo.trigger()
    assert doc.proposed_frames == [] and doc.edited_frames == [3] and doc.gold_frames == [0, 2]


def test_a_proposal_never_overwrites_work_and_a_corrected_one_survives_its_undo(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    for k in (1, 5):
        doc.set_frame(k)
        assert panel.save_gold()
    doc.set_frame(3)
    i = panel.dof_index("shoulder_r.rx")
    panel.set_dof(i, 50.0)
    hand = doc.state
    doc.set_frame(2)
    assert panel.interpolate_button.isEnabled()
    assert panel.interpolate(fit=False)
    assert doc.proposed_frames == [2, 4] and np.array_equal(doc.edited_state(3), hand)
    assert "Kept your own pose" not in panel.message_label.text()  # frame 3 was never offered
    assert sorted(doc.gold_frames) == [1, 5]
    # correct the proposal of frame 4: it is the user's edit now
    doc.set_frame(4)
    panel.set_dof(i, -20.0)
    corrected = doc.state
    assert doc.pose_source == "edited" and doc.proposed_frames == [2]
    # a second interpolation keeps both the hand edit and the correction
    doc.set_frame(2)
    panel.interpolate(fit=False)
    assert np.array_equal(doc.edited_state(4), corrected) and np.array_equal(doc.edited_state(3), hand)
    # undoing the interpolations takes back only the untouched proposal
    window.act_undo.trigger()
    window.act_undo.trigger()
    assert doc.proposed_frames == [] and doc.edited_frames == [3, 4]
    assert np.array_equal(doc.edited_state(4), corrected)
    # discarding proposals leaves hand edits
    panel.interpolate(fit=False)
    assert doc.proposed_frames == [2]
    assert panel.discard_proposals() == [2]
    assert doc.edited_frames == [3, 4]
    window.act_undo.trigger()
    assert doc.proposed_frames == [2]


def test_interpolate_then_fit_runs_in_the_worker_and_is_undone(window, project_file, qtbot):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    for k in (0, 3):
        doc.set_frame(k)
        assert panel.save_gold()
    doc.set_frame(1)
    plain = doc.interpolation()
    panel.interpolate_fit_check.setChecked(True)
    panel.interpolate_button.click()
    qtbot.waitUntil(lambda: not panel.job_running, timeout=120_000)
    assert doc.proposed_frames == [1, 2]
    assert "fitted" in panel.message_label.text()
    for k in (1, 2):
        doc.set_frame(k)
        scorer = Scorer(doc.body, doc.grid.voxel_size, doc.project.parameters.weighting)
        plain_weight = float(scorer.weigh(Observation.from_grid(doc.grid), plain[k][None])[0])
        assert doc.pose_source == "proposed" and doc.weight >= plain_weight
    doc.set_frame(1)  # the step is in the history of the frame it was started from
    window.act_undo.trigger()
    assert doc.proposed_frames == [] and doc.edited_frames == [] and doc.gold_frames == [0, 3]


def test_cancel_keeps_what_was_propagated(window, project_file, qtbot):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    panel.propagate(5)
    panel.cancel_job()
    assert not panel.assist_cancel_button.isEnabled()
    qtbot.waitUntil(lambda: not panel.job_running, timeout=120_000)
    assert len(doc.proposed_frames) < 5
    assert not panel.assist_progress.isVisible()


def test_undo_keys_from_a_focused_field_undo_a_fit(window, project_file, qtbot):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    window.pose_dock.raise_()
    doc.set_frame(2)
    panel.apply_state(_rough(doc), "rough pose")
    rough = doc.state
    assert panel.fit_to_volume()
    spin = panel.spins[panel.dof_index("hip_l.rx")]
    panel.scroll.ensureWidgetVisible(spin)
    spin.setFocus()
    qtbot.waitUntil(spin.hasFocus)
    qtbot.keyClick(spin, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert np.array_equal(doc.state, rough)


def test_accept_all_in_an_untitled_project_offers_save_as_then_accepts(window, walk_scene, tmp_path):
    assert window.doc.new_project(walk_scene[0])  # untitled
    doc, panel = window.doc, window.pose_panel
    panel.propose({k: doc.body.rest_state() for k in (1, 2)}, "test proposals")
    target = tmp_path / "annotated.wombat.json"
    window.dialogs.answers = ["Save As…"]
    window.dialogs.save_paths = [str(target)]
    panel.accept_all_button.click()
    assert target.is_file() and not doc.untitled
    assert doc.gold_frames == [1, 2] and doc.proposed_frames == []
    assert sorted(load_project(target).gold_states()) == [1, 2]


def test_annotation_cost_script_counts_clicks_on_the_real_panel(project_file, qtbot):
    """The script's simulated users on one frame of the walk: both reach a pose nearer the truth than the
    rest pose, and the fit user needs fewer clicks (the figures themselves are in docs/annotation.md)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "scripts" / "annotation_cost.py"
    spec = importlib.util.spec_from_file_location("annotation_cost", path)
    cost = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cost)
    rows = {r["mode"]: r for r in cost.measure(project_file, [2], tolerance=0.05)}
    assert set(rows) == {"manual", "manual, stopping at the tolerance", "fit"}
    for r in rows.values():
        assert r["reached"] and r["error_cm"] < r["start_cm"] and r["clicks"] >= 1
    assert rows["fit"]["clicks"] < rows["manual"]["clicks"]
    assert "| mean | fit |" in cost.table(list(rows.values()), 0.05)
    assert not load_project(project_file).gold_states()  # the simulated users store nothing


def test_refusals_say_why(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    doc.set_frame(doc.n_frames - 1)
    assert not panel.propagate(3) and not panel.job_running
    assert "Cannot propagate: propagation: no frames after frame 5" in panel.message_label.text()
    assert not panel.interpolate_button.isEnabled() and not panel.interpolate(fit=False)
    assert "gold poses either side" in panel.message_label.text()
    assert not panel.fit_to_volume(joint_only=True)  # no joint selected
    assert "Select a joint first" in panel.message_label.text()
    assert not panel.accept() and panel.accept_all() == [] and panel.discard_proposals() == []
    assert panel.undo_stack.count() == 0
