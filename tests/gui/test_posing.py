"""The pose dock: manual gold-standard posing (thesis 5.3.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from core.measure.weight import Observation, Scorer  # noqa: E402
from core.project.file import load_project  # noqa: E402

#: the window answers every unsaved-changes question with "discard" (see conftest.py)
QUIET_DIALOGS = True


def core_weight(doc, state) -> float:
    scorer = Scorer(doc.body, doc.grid.voxel_size, doc.project.parameters.weighting)
    return float(scorer.weigh(Observation.from_grid(doc.grid), np.asarray(state)[None])[0])


def test_panel_has_a_row_per_dof_in_units(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    assert len(panel.spins) == len(panel.sliders) == doc.body.n_dofs
    i = panel.dof_index("knee_l.rx")
    assert panel.spins[i].lower == pytest.approx(math.degrees(doc.body.lower[i]), abs=0.05)
    assert panel.spins[i].upper == pytest.approx(math.degrees(doc.body.upper[i]), abs=0.05)
    assert panel.sliders[i].minimum() == round(math.degrees(doc.body.lower[i]) * 10)
    t = panel.dof_index("root.tz")
    assert panel.spins[t].suffix() == " m"
    assert panel.spins[t].value() == pytest.approx(doc.state[t], abs=1e-3)


def test_editing_a_dof_sets_the_state_within_limits(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    i = panel.dof_index("elbow_l.rx")
    before = doc.state
    panel.spins[i].setValue(30.0)
    q = doc.state
    assert q[i] == pytest.approx(math.radians(30.0))
    assert np.allclose(np.delete(q, i), np.delete(before, i))
    assert doc.pose_source == "edited"
    assert panel.sliders[i].value() == 300  # the slider followed, 0.1° steps
    panel.spins[i].setValue(400.0)  # beyond the limit: refused, the value kept
    assert doc.state[i] == pytest.approx(math.radians(30.0))
    assert not panel.set_dof(i, -400.0)
    assert doc.state[i] == pytest.approx(math.radians(30.0))
    assert panel.spins[i].value() == pytest.approx(30.0)
    panel.spins[i].setValue(math.degrees(doc.body.upper[i]))  # the limit itself is fine
    assert doc.state[i] == pytest.approx(doc.body.upper[i], abs=1e-3)
    assert doc.body.within_limits(doc.state)
    panel.sliders[i].setValue(450)  # the slider writes through too
    assert doc.state[i] == pytest.approx(math.radians(45.0))
    # the weight shown is core's weight of that state
    w = core_weight(doc, doc.state)
    assert doc.weight == pytest.approx(w)
    assert f"weight {w:.3f}" in panel.weight_label.text()
    assert f"weight {w:.3f}" in window.status_weight.text()


def test_widgets_follow_the_document_and_undo(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    i = panel.dof_index("hip_r.rx")
    doc.set_frame(3)
    assert panel.spins[i].value() == pytest.approx(math.degrees(doc.state[i]), abs=0.05)
    start = doc.state
    panel.sliders[i].setValue(200)
    panel.sliders[i].setValue(250)  # one drag: merged into one step
    assert doc.state[i] == pytest.approx(math.radians(25.0))
    panel.undo_stack.undo()
    assert np.allclose(doc.state, start)
    assert panel.sliders[i].value() == round(math.degrees(start[i]) * 10)
    panel.undo_stack.redo()
    assert doc.state[i] == pytest.approx(math.radians(25.0))
    doc.set_frame(4)
    assert panel.undo_stack.count() == 0  # edits belong to their frame
    assert doc.pose_source == "truth (IK)"
    doc.set_frame(3)  # ... and come back with it, with their history
    assert doc.pose_source == "edited" and doc.state[i] == pytest.approx(math.radians(25.0))
    assert panel.undo_stack.count() == 1 and panel.undo_group.activeStack() is panel.undo_stack
    panel.undo_group.undo()
    assert np.allclose(doc.state, start) and doc.pose_source == "truth (IK)" and doc.edited_frames == []


def test_gold_pose_is_saved_and_copied(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    doc.set_frame(1)
    i = panel.dof_index("shoulder_l.rx")
    panel.set_dof(i, 60.0)
    gold = doc.state
    assert not panel.prev_button.isEnabled()
    panel.save_button.click()
    assert doc.gold_frames == [1]
    assert "gold poses: 1" in panel.gold_label.text()
    reopened = load_project(project_file)  # saved at once
    assert np.allclose(reopened.gold_states()[1], gold)
    doc.set_frame(4)
    assert not np.allclose(doc.state, gold)
    assert panel.prev_button.isEnabled() and not panel.next_button.isEnabled()
    panel.prev_button.click()
    assert np.allclose(doc.state, gold)
    assert panel.spins[i].value() == pytest.approx(60.0)
    doc.set_frame(0)
    panel.next_button.click()
    assert np.allclose(doc.state, gold)
    panel.truth_button.click()  # back to the IK pose of the truth
    assert doc.state[i] != pytest.approx(gold[i])
    assert doc.delete_gold(1) and doc.gold_frames == []
    assert load_project(project_file).gold_states() == {}


def test_a_slider_drag_sets_the_weight_at_once_and_redraws_once_per_turn(window, project_file, qtbot):
    """Each step of a slider drag sets the state and its weight at once; the 3-D view draws the latest
    pose in the next turn of the event loop, once however many steps came in that turn. How long a step
    takes is measured by `wombat bench --gui` (docs/performance.md), not asserted."""
    window.open_project(project_file)
    doc, panel, view = window.doc, window.pose_panel, window.view
    i = panel.dof_index("knee_r.rx")
    panel.sliders[i].setValue(-100)
    qtbot.waitUntil(lambda: not view.render_pending)
    drawn = []
    render_now = view.render_now

    def counted():
        drawn.append(doc.state[i])
        render_now()

    view.render_now = counted  # View3D.render() looks it up when it asks for a redraw
    for k in range(5):
        panel.sliders[i].setValue(-200 - 20 * k)  # set_state -> weight -> widgets
        assert doc.state[i] == pytest.approx(math.radians(-20.0 - 2.0 * k))
        assert doc.weight == pytest.approx(core_weight(doc, doc.state))
    assert drawn == []
    qtbot.waitUntil(lambda: len(drawn) == 1)
    qtbot.wait(50)
    assert drawn == [pytest.approx(math.radians(-28.0))]
    del view.render_now
