"""Annotating in the Pose tab never loses or hides work: gold poses shown and loadable, hand edits kept
per frame with their undo, the Undo keys from a focused field, no wheel edits in passing, refused
out-of-range values, gold poses written alone, and the project tree's gold items."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import QPoint, QPointF, Qt  # noqa: E402
from PySide6.QtGui import QKeySequence, QWheelEvent  # noqa: E402
from PySide6.QtWidgets import QApplication, QMainWindow  # noqa: E402

from core.app.document import Document  # noqa: E402

#: the window answers every unsaved-changes question with "discard" (see conftest.py)
QUIET_DIALOGS = True


@pytest.fixture
def host(qtbot, project_file):
    """A bare window holding only a Pose panel over its document, with the Edit menu's Undo/Redo as the
    workbench makes them (from the panel's undo group, window-wide shortcuts, the number fields letting
    the keys through)."""
    from wombat_gui.posing import PosePanel
    from wombat_gui.undo_keys import UndoKeysToWindow

    doc = Document()
    assert doc.open_project(project_file)
    w = QMainWindow()
    panel = PosePanel(doc)
    w.setCentralWidget(panel)
    for make, keys in ((panel.undo_group.createUndoAction, "Undo"), (panel.undo_group.createRedoAction, "Redo")):
        a = make(w, keys)
        a.setShortcuts(QKeySequence.keyBindings(getattr(QKeySequence.StandardKey, keys)))
        a.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        w.addAction(a)
    w.undo_keys = UndoKeysToWindow(w)
    qtbot.addWidget(w)
    w.resize(420, 483)
    w.show()
    w.activateWindow()
    qtbot.waitExposed(w)
    return w, doc, panel


def _wheel(widget, up: bool = True) -> None:
    pos = QPointF(widget.width() / 2, widget.height() / 2)
    delta = QPoint(0, 120 if up else -120)
    event = QWheelEvent(
        pos,
        widget.mapToGlobal(pos),
        QPoint(0, 0),
        delta,
        Qt.MouseButton.NoButton,
        Qt.KeyboardModifier.NoModifier,
        Qt.ScrollPhase.NoScrollPhase,
        False,
    )
    QApplication.sendEvent(widget, event)


def test_a_gold_pose_is_shown_when_one_comes_back_to_its_frame(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    doc.set_frame(2)
    i = panel.dof_index("elbow_r.rx")
    panel.set_dof(i, 40.0)
    assert panel.save_gold()
    gold = doc.state
    assert doc.pose_source == "gold" and "(gold)" in window.status_weight.text()
    doc.set_frame(3)
    assert doc.pose_source == "truth (IK)"
    doc.set_frame(2)
    assert doc.pose_source == "gold" and np.array_equal(doc.state, gold)
    assert "(gold)" in panel.weight_label.text() and "(gold)" in window.status_weight.text()
    assert panel.spins[i].value() == pytest.approx(40.0)


def test_hand_edits_are_kept_per_frame_with_their_undo(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    i = panel.dof_index("shoulder_l.rx")
    doc.set_frame(1)
    one = doc.state
    panel.set_dof(i, 50.0)
    panel.set_dof(panel.dof_index("knee_l.rx"), -60.0)
    doc.set_frame(4)
    four = doc.state
    panel.set_dof(i, -30.0)
    assert doc.edited_frames == [1, 4] and doc.dirty
    assert "unsaved edits at frames 1, 4" in panel.gold_label.text()
    doc.set_frame(1)
    assert doc.pose_source == "edited" and doc.state[i] == pytest.approx(math.radians(50.0))
    assert panel.undo_stack.count() == 2
    panel.undo_group.undo()
    panel.undo_group.undo()
    assert np.allclose(doc.state, one) and doc.pose_source == "truth (IK)" and doc.edited_frames == [4]
    doc.set_frame(4)
    assert doc.state[i] == pytest.approx(math.radians(-30.0)) and panel.undo_stack.count() == 1
    panel.undo_group.undo()
    assert np.allclose(doc.state, four) and doc.edited_frames == []
    assert not doc.dirty  # nothing else changed: no unsaved changes left
    panel.undo_group.redo()
    assert doc.edited_frames == [4] and doc.dirty


def test_ctrl_z_in_a_focused_dof_field_undoes_the_pose_edit(host, qtbot):
    w, doc, panel = host
    i = panel.dof_index("hip_l.rx")
    start = doc.state
    spin = panel.spins[i]
    panel.scroll.ensureWidgetVisible(spin)
    spin.setFocus()
    qtbot.waitUntil(spin.hasFocus)
    spin.enter("20")
    assert doc.state[i] == pytest.approx(math.radians(20.0))
    qtbot.keyClick(spin, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert np.allclose(doc.state, start)
    assert spin.value() == pytest.approx(math.degrees(start[i]), abs=0.05)
    qtbot.keyClick(spin, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier)
    assert doc.state[i] == pytest.approx(math.radians(20.0))


def test_the_wheel_changes_a_field_or_slider_only_when_focused(host, qtbot):
    w, doc, panel = host
    i = panel.dof_index("ankle_r.rx")
    spin, slider = panel.spins[i], panel.sliders[i]
    panel.scroll.ensureWidgetVisible(spin)
    panel.save_button.setFocus()
    before = doc.state
    _wheel(spin)
    _wheel(slider, up=False)
    assert np.array_equal(doc.state, before) and panel.undo_stack.count() == 0
    spin.setFocus()
    qtbot.waitUntil(spin.hasFocus)
    _wheel(spin)
    assert doc.state[i] == pytest.approx(before[i] + math.radians(1.0))


def test_a_typed_value_out_of_range_is_refused_with_the_reason(host):
    w, doc, panel = host
    i = panel.dof_index("knee_r.rx")
    spin = panel.spins[i]
    lo, hi = math.degrees(doc.body.lower[i]), math.degrees(doc.body.upper[i])
    before = doc.state
    spin.enter("45")
    assert np.array_equal(doc.state, before)
    assert spin.value() == pytest.approx(math.degrees(before[i]), abs=0.05)
    assert panel.message_label.isVisible()
    assert panel.message_label.text() == f"knee_r.rx: 45° is outside {lo:.4g}…{hi:.4g}°"
    assert "#f66" in panel.message_label.styleSheet()
    spin.enter("-20")  # a good value clears the message
    assert doc.state[i] == pytest.approx(math.radians(-20.0)) and not panel.message_label.isVisible()


def test_save_gold_writes_only_the_gold_entry_and_keeps_other_changes_unsaved(window, project_file):
    from core.tracking.params import FilterParams

    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    before = json.loads(project_file.read_text())
    doc.set_parameters(FilterParams().with_annealing(particles=33))
    panel.set_dof(panel.dof_index("elbow_l.rx"), 25.0)
    panel.save_button.click()
    after = json.loads(project_file.read_text())
    assert set(after.pop("gold")) == {"0"}
    assert after == before
    assert doc.dirty and doc.project.parameters.annealing.particles == 33
    assert "Stored the gold pose of frame 0" in panel.message_label.text()


def test_an_untitled_project_asks_for_a_file_before_storing_gold(host, walk_scene, tmp_path):
    _w, doc, panel = host  # (the workbench answers needs_file with Save As: its own tests)
    assert doc.new_project(walk_scene[0])
    asked = []
    panel.needs_file.connect(asked.append)
    assert not panel.save_gold()
    assert asked == ["store gold poses"] and doc.gold_frames == []
    assert doc.save_as(tmp_path / "now.wombat.json")
    assert panel.save_gold() and doc.gold_frames == [0]


def test_load_and_delete_gold_from_the_panel(window, project_file):
    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    assert not panel.load_button.isEnabled() and not panel.delete_button.isEnabled()
    for b in (panel.save_button, panel.load_button, panel.delete_button, panel.truth_button):
        assert b.toolTip()
    i = panel.dof_index("shoulder_r.rx")
    panel.set_dof(i, 30.0)
    assert panel.save_gold()
    gold = doc.state
    assert panel.load_button.isEnabled() and panel.delete_button.isEnabled()
    panel.set_dof(i, 70.0)  # an unsaved edit over the gold pose
    assert doc.pose_source == "edited"
    panel.load_button.click()
    assert doc.pose_source == "gold" and np.array_equal(doc.state, gold)
    panel.undo_group.undo()  # loading was a step: the edit comes back
    assert doc.state[i] == pytest.approx(math.radians(70.0))
    panel.undo_group.redo()
    panel.delete_button.click()
    assert doc.gold_frames == [] and "gold" not in json.loads(project_file.read_text())
    assert "Deleted the gold pose of frame 0" in panel.message_label.text()
    assert doc.pose_source == "truth (IK)" and not panel.delete_button.isEnabled()
    panel.undo_group.undo()  # ... and is undoable
    assert doc.gold_frames == [0] and np.array_equal(doc.state, gold) and doc.pose_source == "gold"
    assert json.loads(project_file.read_text())["gold"]["0"] == pytest.approx(list(gold))


def test_gold_items_in_the_project_tree_show_and_delete(window, project_file):
    window.open_project(project_file)
    doc, panel, tree = window.doc, window.pose_panel, window.project_tree
    doc.set_frame(3)
    panel.set_dof(panel.dof_index("elbow_l.rx"), 45.0)
    assert panel.save_gold()
    gold = doc.state
    doc.set_frame(0)
    item = tree.item_for_gold(3)
    assert item is not None and "double-click" in item.toolTip(0)
    tree.itemDoubleClicked.emit(item, 0)
    assert doc.frame == 3 and doc.pose_source == "gold" and np.array_equal(doc.state, gold)
    panel.set_dof(panel.dof_index("elbow_l.rx"), 10.0)
    doc.set_frame(5)
    menu = tree.gold_menu(3)
    assert [a.text() for a in menu.actions()] == ["Show", "Delete"]
    menu.actions()[0].trigger()  # Show: over the frame's unsaved edit, as an undoable step
    assert doc.frame == 3 and doc.pose_source == "gold"
    panel.undo_group.undo()
    assert doc.pose_source == "edited"
    doc.set_frame(1)
    tree.gold_menu(3).actions()[1].trigger()  # Delete, from another frame
    assert doc.gold_frames == [] and tree.item_for_gold(3) is None
    assert "frame 3" in panel.message_label.text()
    doc.set_frame(3)
    panel.undo_group.undo()
    assert doc.gold_frames == [3] and tree.item_for_gold(3) is not None


def test_the_weight_and_gold_buttons_stay_out_of_the_scrolling_list(window, project_file):
    window.open_project(project_file)
    panel = window.pose_panel
    for w in (panel.weight_label, panel.gold_label, panel.save_button, panel.load_button, panel.delete_button):
        assert not panel.scroll.isAncestorOf(w)
    assert all(panel.scroll.isAncestorOf(s) for s in panel.spins)
    panel.scroll.verticalScrollBar().setValue(panel.scroll.verticalScrollBar().maximum())
    assert panel.save_button.isVisible() and panel.weight_label.isVisible()
    assert panel.minimumSizeHint().width() <= 200


def test_edits_and_their_history_outlive_a_model_change_but_not_a_reopen(window, project_file, tmp_path):
    from core.model.xml import save_body

    window.open_project(project_file)
    doc, panel = window.doc, window.pose_panel
    doc.set_frame(2)
    i = panel.dof_index("hip_r.rx")
    panel.set_dof(i, 15.0)
    save_body(doc.body, tmp_path / "same.xml")  # the same DOFs
    assert doc.set_model(tmp_path / "same.xml")
    assert doc.frame == 2 and doc.pose_source == "edited" and doc.edited_frames == [2]
    assert panel.undo_stack.count() == 1
    doc.discard_changes()
    assert doc.open_project(project_file)  # opened again (after discarding): edits and history go
    doc.set_frame(2)
    assert doc.edited_frames == [] and doc.pose_source == "truth (IK)" and panel.undo_stack.count() == 0
