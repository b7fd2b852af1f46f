"""The model editor's Edit menu: Undo and Redo from the keyboard wherever the focus is, one binding per key."""

from __future__ import annotations

from collections import Counter

import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QAction  # noqa: E402

from wombat_gui.model_editor import EditorDialogs, ModelEditorWindow  # noqa: E402

CTRL, SHIFT = Qt.KeyboardModifier.ControlModifier, Qt.KeyboardModifier.ShiftModifier


class Answers(EditorDialogs):
    def ask_unsaved(self, parent, title):
        return "discard"

    def error(self, parent, message):
        raise AssertionError(message)


@pytest.fixture
def editor(qtbot):
    w = ModelEditorWindow(dialogs=Answers())
    qtbot.addWidget(w)
    w.resize(1300, 700)
    assert w.new_from_default()
    w.show()
    w.activateWindow()
    qtbot.waitExposed(w)
    yield w
    w.session.undo_stack.setClean()  # no unsaved-changes question at teardown


def focus(qtbot, widget) -> None:
    widget.setFocus()
    qtbot.waitUntil(widget.hasFocus, timeout=2000)


def test_edit_menu_has_undo_and_redo_with_the_steps_text(editor):
    w = editor
    edit = next(a.menu() for a in w.menuBar().actions() if a.text() == "&Edit")
    assert edit.actions()[:2] == [w.act_undo, w.act_redo]
    assert not w.act_undo.isEnabled()
    w.session.select("shank_l")
    w.segment_panel.anchor_t[2].enter(-0.47)
    assert w.act_undo.isEnabled() and w.act_undo.text() == "&Undo move anchor of shank_l"
    w.act_undo.trigger()
    assert w.act_redo.text() == "&Redo move anchor of shank_l"
    for a in (w.act_undo, w.act_redo):
        assert a.shortcutContext() == Qt.ShortcutContext.WindowShortcut


def test_no_key_is_bound_twice(editor):
    """Two actions with one key in a window make Qt fire neither."""
    keys = Counter(k.toString() for a in editor.findChildren(QAction) for k in a.shortcuts())
    assert keys and all(n == 1 for n in keys.values()), [k for k, n in keys.items() if n > 1]
    assert {"Ctrl+Z", "Ctrl+Shift+Z", "Ctrl+Y"} <= set(keys)


def test_undo_and_redo_from_a_focused_number_field(editor, qtbot):
    w, s = editor, editor.session
    s.select("shank_l")
    field = w.segment_panel.anchor_t[2]
    before = s.draft
    field.enter(-0.47)
    after = s.draft
    assert after != before
    focus(qtbot, field)
    qtbot.keyClick(field, Qt.Key.Key_Z, CTRL)
    assert s.draft == before and field.value() == pytest.approx(-0.42)
    qtbot.keyClick(field, Qt.Key.Key_Z, CTRL | SHIFT)
    assert s.draft == after and field.value() == pytest.approx(-0.47)
    qtbot.keyClick(field, Qt.Key.Key_Z, CTRL)
    qtbot.keyClick(field, Qt.Key.Key_Y, CTRL)
    assert s.draft == after and field.hasFocus()


def test_undo_first_drops_an_unfinished_entry(editor, qtbot):
    """Typed and not yet committed: the first Ctrl+Z drops the typing, the next undoes the model's last step."""
    w, s = editor, editor.session
    s.select("shank_l")
    field = w.segment_panel.anchor_t[2]
    before = s.draft
    field.enter(-0.47)
    after = s.draft
    focus(qtbot, field)
    field.selectAll()
    qtbot.keyClicks(field, "-0.6")
    assert field.has_unfinished_entry() and s.draft == after
    qtbot.keyClick(field, Qt.Key.Key_Z, CTRL)
    assert not field.has_unfinished_entry() and field.value() == pytest.approx(-0.47) and s.draft == after
    qtbot.keyClick(field, Qt.Key.Key_Z, CTRL)
    assert s.draft == before
    # Enter still commits a typed entry
    field.selectAll()
    qtbot.keyClicks(field, "-0.5")
    qtbot.keyClick(field, Qt.Key.Key_Return)
    assert s.draft.segment("shank_l").anchor.translation[2] == pytest.approx(-0.5)


def test_undo_from_a_focused_name_field(editor, qtbot):
    w, s = editor, editor.session
    name = w.model_name
    name.enter("walker")
    assert s.draft.name == "walker"
    focus(qtbot, name)
    qtbot.keyClick(name, Qt.Key.Key_Z, CTRL)
    assert s.draft.name == "human39" and name.text() == "human39"
    qtbot.keyClick(name, Qt.Key.Key_Z, CTRL | SHIFT)
    assert s.draft.name == "walker" and name.text() == "walker"
    # typing in the field, then Ctrl+Z: the typing goes, the model keeps its name
    qtbot.keyClicks(name, "_x")
    qtbot.keyClick(name, Qt.Key.Key_Z, CTRL)
    assert name.text() == "walker" and s.draft.name == "walker"
    # the segment's name field too
    s.select("thigh_l")
    w.segment_panel.name_field.enter("thigh_left")
    assert "thigh_left" in s.draft
    seg = w.segment_panel.name_field  # another segment name: the panel's fields were made anew
    focus(qtbot, seg)
    qtbot.keyClick(seg, Qt.Key.Key_Z, CTRL)
    assert "thigh_l" in s.draft and "thigh_left" not in s.draft
