"""The model editor window: build, save, reload, undo, mirror, refusals, files, preview."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QKeySequence  # noqa: E402
from vtkmodules.vtkRenderingCore import vtkCoordinate  # noqa: E402

from core.model.default import DEFAULT_MODEL_PATH  # noqa: E402
from core.model.edit import Draft  # noqa: E402
from core.model.shapes import rasterise_body  # noqa: E402
from core.model.xml import load_body  # noqa: E402
from wombat_gui import launcher  # noqa: E402
from wombat_gui.model_editor import EditorDialogs, ModelEditorWindow, open_model_editor  # noqa: E402
from wombat_gui.scene3d import BACKGROUND  # noqa: E402


class ScriptedDialogs(EditorDialogs):
    """Answers from lists; records errors."""

    def __init__(self):
        self.unsaved = []  # answers to "save changes?", in order (default: discard)
        self.open_paths = []
        self.save_paths = []
        self.errors = []
        self.asked = 0

    def ask_unsaved(self, parent, title):
        self.asked += 1
        return self.unsaved.pop(0) if self.unsaved else "discard"

    def open_model(self, parent, folder=""):
        return self.open_paths.pop(0) if self.open_paths else None

    def save_model(self, parent, folder=""):
        return self.save_paths.pop(0) if self.save_paths else None

    def error(self, parent, message):
        self.errors.append(message)


@pytest.fixture
def editor(qtbot):
    w = ModelEditorWindow(dialogs=ScriptedDialogs())
    qtbot.addWidget(w)  # qtbot closes it once at teardown
    w.resize(1400, 900)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.session.undo_stack.setClean()  # no unsaved-changes question at teardown


def build_three(w: ModelEditorWindow) -> None:
    """pelvis > thigh_l > shank_l, through the window's actions and fields, as a user would."""
    s = w.session
    w.act_add.trigger()
    assert s.selected == "pelvis"
    w.act_add.trigger()
    w.segment_panel.name_field.enter("thigh_l")
    assert s.selected == "thigh_l"
    w.act_add.trigger()
    w.segment_panel.name_field.enter("shank_l")
    p = w.segment_panel
    p.anchor_t[2].enter(-0.42)
    s.select("thigh_l")
    p.anchor_t[0].enter(-0.09)
    p.anchor_r[2].enter(10.0)
    p.axis_rows["ry"][1].enter(-25.0)  # lower
    p.axis_rows["ry"][2].enter(45.0)  # upper
    p.axis_rows["rz"][2].enter(40.0)
    dims, t_fields, r_fields = w.shapes_panel.shape_rows[0]
    dims["r1"].enter(0.075)
    dims["r2"].enter(0.08)
    dims["h"].enter(0.4)
    t_fields[0].enter(-0.01)
    r_fields[2].enter(15.0)
    w.points_panel.add_button.click()
    w.points_panel.point_rows[0][0].enter("hip_l")
    w.points_panel.point_rows[0][1][0].enter(-0.005)


def test_build_three_segments_save_and_reload(editor, qtbot, tmp_path):
    w, s = editor, editor.session
    assert s.draft.is_empty and w.tree.topLevelItemCount() == 0
    build_three(w)
    d = s.draft
    assert d.names == ("pelvis", "thigh_l", "shank_l")
    thigh = d.segment("thigh_l")
    assert thigh.anchor.translation == (-0.09, 0.0, 0.0)
    assert thigh.anchor.rotation[2] == pytest.approx(math.radians(10))
    assert thigh.axis("ry").lower == pytest.approx(math.radians(-25))
    assert (thigh.shapes[0].r1, thigh.shapes[0].r2, thigh.shapes[0].h) == (0.075, 0.08, 0.4)
    assert thigh.points[0].name == "hip_l"
    assert w.tree.item("shank_l").parent() is w.tree.item("thigh_l")
    assert s.dirty and w.windowTitle().endswith("* — wombat model editor")
    path = tmp_path / "three.xml"
    w.dialogs.save_paths.append(str(path))
    with qtbot.waitSignal(w.model_saved, timeout=2000) as saved:
        w.act_save.trigger()  # no file yet: Save asks where (Save as)
    assert saved.args == [str(path)]
    assert not s.dirty and "*" not in w.windowTitle()
    assert load_body(path) == d.to_body()
    # reload into a fresh editor
    w2 = open_model_editor(path=path, dialogs=ScriptedDialogs())
    qtbot.addWidget(w2)
    assert w2.session.draft == d and w2.session.path == str(path) and not w2.session.dirty


def test_undo_back_to_empty_and_redo(editor):
    w, s = editor, editor.session
    build_three(w)
    built = s.draft
    n = s.undo_stack.count()
    assert n >= 10
    while s.undo_stack.canUndo():
        w.act_undo.trigger()
    assert s.draft == Draft() and s.selected is None
    assert w.tree.topLevelItemCount() == 0 and w.preview.body is None
    assert not s.dirty  # back where the new model started
    while s.undo_stack.canRedo():
        w.act_redo.trigger()
    assert s.draft == built
    assert w.tree.item("shank_l") is not None and w.preview.body == built.to_body()


def test_shortcuts(editor, qtbot):
    w = editor
    keys = {a.text().replace("&", ""): [k.toString() for k in a.shortcuts()] for a in w.actions()}
    assert "Ctrl+Z" in keys["Undo"] and "Ctrl+Shift+Z" in keys["Redo"]
    assert keys["Delete segment"] == ["Del"] and "Ctrl+D" in keys["Duplicate limb"]
    assert w.act_save.shortcut() == QKeySequence(QKeySequence.StandardKey.Save)
    assert w.act_open.shortcut() == QKeySequence(QKeySequence.StandardKey.Open)
    assert w.act_new.shortcut() == QKeySequence(QKeySequence.StandardKey.New)
    # a real key press: Del in the tree deletes the selected segment, Ctrl+Z brings it back
    build_three(w)
    w.session.select("shank_l")
    w.activateWindow()
    w.tree.setFocus()
    qtbot.waitUntil(lambda: w.tree.hasFocus(), timeout=2000)
    qtbot.keyClick(w.tree, Qt.Key.Key_Delete)
    assert "shank_l" not in w.session.draft
    qtbot.keyClick(w.tree, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert "shank_l" in w.session.draft


def test_mirror_a_limb(editor):
    w, s = editor, editor.session
    build_three(w)
    s.select("thigh_l")
    w.act_mirror.trigger()
    d = s.draft
    assert d.names == ("pelvis", "thigh_l", "shank_l", "thigh_r", "shank_r") and s.selected == "thigh_r"
    left, right = d.segment("thigh_l"), d.segment("thigh_r")
    assert right.anchor.translation == (0.09, 0.0, 0.0)
    assert right.anchor.rotation[2] == pytest.approx(-math.radians(10))
    assert right.axis("rx") == left.axis("rx")
    assert (right.axis("ry").lower, right.axis("ry").upper) == (-left.axis("ry").upper, -left.axis("ry").lower)
    assert (right.axis("rz").lower, right.axis("rz").upper) == (-left.axis("rz").upper, -left.axis("rz").lower)
    assert right.shapes[0].r1 == left.shapes[0].r1
    assert right.shapes[0].placement.translation[0] == -left.shapes[0].placement.translation[0]
    assert right.shapes[0].placement.rotation[2] == -left.shapes[0].placement.rotation[2]
    assert right.points[0].name == "hip_r" and right.points[0].position[0] == 0.005
    assert w.tree.item("shank_r").parent() is w.tree.item("thigh_r")
    # the panels show the mirrored limits (degrees)
    assert w.segment_panel.axis_rows["ry"][1].value() == pytest.approx(-45.0)
    w.act_undo.trigger()
    assert "thigh_r" not in s.draft
    # a limb without a side marker is refused with the reason
    s.select("pelvis")
    w.act_add.trigger()
    before = s.draft
    w.act_mirror.trigger()
    assert s.draft == before and "side marker" in w.message.text()


def test_refused_edits_leave_the_model_unchanged_and_say_why(editor):
    w, s = editor, editor.session
    build_three(w)
    s.select("thigh_l")
    before, steps = s.draft, s.undo_stack.count()
    r1 = w.shapes_panel.shape_rows[0][0]["r1"]
    r1.enter(-0.1)
    assert s.draft == before and s.undo_stack.count() == steps
    assert "positive" in r1.refused_reason and "positive" in w.message.text()
    assert "positive" in w.statusBar().currentMessage()
    assert r1.value() == pytest.approx(0.075)  # the field shows the model again
    lower = w.segment_panel.axis_rows["rx"][1]
    lower.enter(100.0)  # upper is 90
    assert s.draft == before and "above upper" in lower.refused_reason
    w.segment_panel.name_field.enter("shank_l")
    assert s.draft == before and "exists" in w.segment_panel.name_field.refused_reason
    assert w.segment_panel.name_field.text() == "thigh_l"
    w.points_panel.point_rows[0][0].enter("bad name")
    assert s.draft == before and "white space" in w.message.text()
    assert not w.tree.rename("thigh_l", "pelvis")
    assert s.draft == before and s.undo_stack.count() == steps
    # the next accepted edit clears the marks
    r1.enter(0.07)
    assert r1.refused_reason is None and lower.refused_reason is None and w.message.text() == ""


def test_invalid_file_is_reported_with_file_and_line_and_nothing_changes(editor, tmp_path):
    w, s = editor, editor.session
    build_three(w)
    before, path_before = s.draft, s.path
    bad = tmp_path / "bad.xml"
    bad.write_text(
        "<?xml version='1.0' encoding='UTF-8'?>\n"
        '<body name="x" format="wombat-body" version="1">\n'
        '  <segment name="pelvis">\n'
        '    <anchor translation="0 0 1"/>\n'
        '    <shape type="sphere" r="-0.1"/>\n'
        "  </segment>\n"
        "</body>\n"
    )
    w.dialogs.unsaved.append("discard")
    assert not w.open_model(str(bad))
    assert len(w.dialogs.errors) == 1
    assert str(bad) in w.dialogs.errors[0] and "line 5" in w.dialogs.errors[0]
    assert s.draft == before and s.path == path_before and s.dirty  # kept what it had, still unsaved
    assert w.tree.item("shank_l") is not None


def test_unsaved_changes_guard(editor, tmp_path):
    w, s = editor, editor.session
    build_three(w)
    before = s.draft
    w.dialogs.unsaved.append("cancel")
    assert not w.new_model() and s.draft == before
    w.dialogs.unsaved.append("cancel")
    w.dialogs.open_paths.append(str(DEFAULT_MODEL_PATH))
    assert not w.open_model() and s.draft == before
    w.dialogs.unsaved.append("cancel")
    w.close()
    assert w.isVisible() and s.draft == before  # closing was refused
    path = tmp_path / "kept.xml"
    w.dialogs.unsaved.append("save")
    w.dialogs.save_paths.append(str(path))
    assert w.new_model() and s.draft.is_empty and load_body(path) == before.to_body()
    assert w.dialogs.asked == 4
    assert w.new_from_default() and len(s.draft.names) == 18 and not s.dirty


def test_reparent_by_drop(editor):
    w, s = editor, editor.session
    build_three(w)
    s.select("pelvis")
    w.act_add.trigger()
    w.segment_panel.name_field.enter("thigh_r")
    assert w.tree.drop("shank_l", "pelvis", "on")
    assert s.draft.segment("shank_l").parent == "pelvis"
    assert w.tree.item("shank_l").parent() is w.tree.item("pelvis")
    assert w.tree.drop("shank_l", "thigh_l", "below")
    assert s.draft.children("pelvis") == ["thigh_l", "shank_l", "thigh_r"]
    before = s.draft
    assert not w.tree.drop("thigh_l", "thigh_l", "on")  # under itself: refused
    assert s.draft == before and "own limb" in w.message.text()
    w.act_undo.trigger()
    w.act_undo.trigger()
    assert s.draft.segment("shank_l").parent == "thigh_l"
    # a drop event as Qt delivers it: shank_l dropped onto pelvis; the tree does not move items itself
    from PySide6.QtCore import QMimeData, QPointF
    from PySide6.QtGui import QDropEvent

    s.select("shank_l")
    rect = w.tree.visualItemRect(w.tree.item("pelvis"))
    event = QDropEvent(
        QPointF(rect.center()),
        Qt.DropAction.MoveAction,
        QMimeData(),
        Qt.MouseButton.LeftButton,
        Qt.KeyboardModifier.NoModifier,
    )
    w.tree.dropEvent(event)
    assert s.draft.segment("shank_l").parent == "pelvis" and event.dropAction() == Qt.DropAction.IgnoreAction
    assert w.tree.item("shank_l").parent() is w.tree.item("pelvis")


def test_joint_modes_and_shape_buttons(editor):
    w, s = editor, editor.session
    build_three(w)
    s.select("shank_l")
    mode = w.segment_panel.axis_rows["rz"][0]
    mode.activated.emit(1)  # locked
    assert s.draft.segment("shank_l").axis("rz").locked
    assert not w.segment_panel.axis_rows["rz"][1].isEnabled() and w.segment_panel.axis_rows["rz"][3].isEnabled()
    assert "shank_l.rz" not in s.draft.to_body().dof_names
    mode.activated.emit(0)  # free again
    w.segment_panel.axis_rows["rz"][2].enter(30.0)
    assert s.draft.segment("shank_l").axis("rz").upper == pytest.approx(math.radians(30))
    s.select("pelvis")
    w.segment_panel.axis_rows["ry"][4].setChecked(True)  # wraps
    assert s.draft.segment("pelvis").axis("ry").circular
    w.segment_panel.axis_rows["tz"][1].enter(-1.5)
    assert s.draft.segment("pelvis").axis("tz").lower == -1.5
    w.shapes_panel.add_button.click()
    assert len(s.draft.segment("pelvis").shapes) == 2 and len(w.shapes_panel.shape_rows) == 2
    w.shapes_panel.kind_boxes[1].activated.emit(3)  # sphere
    assert s.draft.segment("pelvis").shapes[1].kind == "sphere"
    w.shapes_panel.shape_rows[1][0]["r"].enter(0.12)
    assert s.draft.segment("pelvis").shapes[1].r == 0.12
    w.act_undo.trigger()
    w.act_undo.trigger()
    w.act_undo.trigger()
    assert len(s.draft.segment("pelvis").shapes) == 1


def test_delete_duplicate_and_rename_in_the_tree(editor, qtbot):
    w, s = editor, editor.session
    build_three(w)
    s.select("thigh_l")
    w.act_duplicate.trigger()
    assert "thigh_l_copy" in s.draft and s.selected == "thigh_l_copy"
    w.act_delete.trigger()
    assert s.draft.names == ("pelvis", "thigh_l", "shank_l") and s.selected == "pelvis"
    item = w.tree.item("shank_l")
    item.setText(0, "calf_l")  # as the tree's in-place editor does
    qtbot.waitUntil(lambda: "calf_l" in s.draft, timeout=2000)
    assert s.draft.segment("calf_l").parent == "thigh_l"


def _non_background(img: np.ndarray) -> int:
    bg = np.round(np.array(BACKGROUND) * 255)
    return int(np.count_nonzero(np.abs(img.astype(int) - bg).sum(axis=2) > 30))


def _display_position(preview, world) -> tuple[int, int]:
    c = vtkCoordinate()
    c.SetCoordinateSystemToWorld()
    c.SetValue(*world)
    x, y = c.GetComputedDisplayValue(preview.scene.renderer)
    return int(x), int(y)


def test_preview_draws_highlights_picks_and_rasterises(editor):
    w, s, pv = editor, editor.session, editor.preview
    assert w.new_from_default()
    pv.render_now()
    img = pv.capture()
    assert _non_background(img) > 0.05 * img.shape[0] * img.shape[1]  # the model is drawn
    # the selected segment is highlighted
    s.select("thigh_l")
    t = pv.body.segment_index("thigh_l")
    assert all(a.GetProperty().GetColor() == pytest.approx((0.3, 1.0, 0.55)) for a in pv.scene.part_actors(t))
    # clicking a part selects its segment (also after a screenshot was read back), the background nothing
    T = pv.scene._T
    centre = (T[pv.body.segment_index("shank_r")] @ np.array([0, 0, -0.2, 1.0]))[:3]
    assert pv.click(*_display_position(pv, centre)) == "shank_r"
    assert s.selected == "shank_r" and w.tree.item("shank_r").isSelected()
    assert pv.click(2, 2) is None and s.selected == "shank_r"
    # a test pose moves the part, but is no edit of the model
    before = pv.scene.part_actors(pv.body.segment_index("shank_r"))[0].GetUserMatrix().GetElement(1, 3)
    pv.set_pose("knee_r.rx", -1.2)
    after = pv.scene.part_actors(pv.body.segment_index("shank_r"))[0].GetUserMatrix().GetElement(1, 3)
    assert after != before and not s.dirty and "knee_r.rx" in pv.sliders
    # voxels at a chosen size
    pv.show_box.setCurrentText("model + voxels")
    pv.voxel_size.setValue(0.03)
    assert pv.scene.n_voxels == len(rasterise_body(pv.body, 0.03).points) > 1000
    pv.show_box.setCurrentText("voxels")
    pv.render_now()
    vox = pv.capture()
    assert _non_background(vox) > 0.03 * vox.shape[0] * vox.shape[1]
    assert not pv.scene._parts[0][2].GetVisibility()
    # the update's time is measured and shown (how long it is: `wombat bench --gui`, docs/performance.md)
    assert math.isfinite(pv.last_update_ms) and f"updated in {pv.last_update_ms:.0f} ms" in pv.info.text()


def test_window_screenshot_composes_the_preview(editor, tmp_path):
    w = editor
    assert w.new_from_default()
    out = tmp_path / "editor.png"
    assert w.save_screenshot(out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_launcher_opens_the_editor(tmp_path, capsys):
    out = tmp_path / "editor.png"
    assert launcher.main(["model-editor", str(DEFAULT_MODEL_PATH), "--screenshot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from PySide6.QtGui import QImage

    img = QImage(str(out))
    assert img.width() > 800 and img.height() > 500
    bad = tmp_path / "bad.xml"
    bad.write_text("<body name='x' format='wombat-body' version='1'>\n<segment/>\n</body>\n")
    assert launcher.main(["model-editor", str(bad), "--screenshot", str(tmp_path / "bad.png")]) == 1
    err = capsys.readouterr().err
    assert str(bad) in err and "line 2" in err


def test_keys_typed_into_fields_stay_in_the_fields(editor, qtbot):
    """Del and R in a text field edit the text; they do not delete the segment or reset the view (Ctrl+Z goes to
    the window's Undo: test_model_editor_keys.py)."""
    w, s = editor, editor.session
    build_three(w)
    s.select("shank_l")
    w.activateWindow()
    spin = w.segment_panel.anchor_t[2]
    spin.setFocus()
    qtbot.waitUntil(spin.hasFocus, timeout=2000)
    spin.selectAll()
    qtbot.keyClick(spin, Qt.Key.Key_Delete)
    assert "shank_l" in s.draft and spin.cleanText() == ""
    spin.show_value(-0.42)
    name = w.segment_panel.name_field
    name.setFocus()
    qtbot.waitUntil(name.hasFocus, timeout=2000)
    name.setCursorPosition(0)
    qtbot.keyClick(name, Qt.Key.Key_Delete)
    qtbot.keyClick(name, Qt.Key.Key_R)
    assert name.text() == "rhank_l" and "shank_l" in s.draft
    qtbot.keyClick(name, Qt.Key.Key_Return)  # Enter commits the rename
    assert s.draft.names == ("pelvis", "thigh_l", "rhank_l")


def test_open_model_editor_for_the_workbench(qtbot, tmp_path):
    """The workbench's entry: a window of its own above its parent; model_saved on every save."""
    from PySide6.QtWidgets import QWidget

    parent = QWidget()
    qtbot.addWidget(parent)
    dialogs = ScriptedDialogs()
    bad = tmp_path / "bad.xml"
    bad.write_text("not xml")
    w = open_model_editor(parent, bad, dialogs=dialogs)  # the parent owns it: closed here, not by qtbot
    assert w.isWindow() and w.parent() is parent and w.isVisible()
    assert w.session.draft.is_empty and str(bad) in dialogs.errors[0]
    assert w.new_from_default()
    path = tmp_path / "human.xml"
    dialogs.save_paths.append(str(path))
    with qtbot.waitSignal(w.model_saved, timeout=2000) as first:
        assert w.save_as()
    w.session.select("head")
    w.segment_panel.anchor_t[2].enter(0.3)
    with qtbot.waitSignal(w.model_saved, timeout=2000) as second:
        assert w.save()  # to the same file, no question
    assert first.args == second.args == [str(path)]
    assert load_body(path).segment("head").anchor.translation[2] == 0.3
    assert not w.session.dirty
    w.close()


def test_launcher_without_a_display_says_so(monkeypatch, capsys):
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"):
        monkeypatch.delenv(var, raising=False)
    assert launcher.main(["model-editor"]) == 2
    assert "no display" in capsys.readouterr().err
