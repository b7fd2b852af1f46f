"""The model editor opened for a project: a save never leaves the project's model with other DOFs;
closing with Discard; the window's size on a small screen."""

from __future__ import annotations

import shutil

import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import QCoreApplication, QEvent, QRect, QSize  # noqa: E402
from PySide6.QtGui import QGuiApplication  # noqa: E402

from core.model.default import DEFAULT_MODEL_PATH  # noqa: E402
from core.model.xml import load_body  # noqa: E402
from wombat_gui.model_editor import EditorDialogs, ModelEditorWindow  # noqa: E402
from wombat_gui.model_editor.window import DEFAULT_SIZE, dof_difference, fit_to_screen  # noqa: E402


class Answers(EditorDialogs):
    """Scripted answers, in order; a question nobody scripted fails the test. Errors are recorded."""

    def __init__(self):
        self.unsaved, self.save_paths, self.dofs_answers = [], [], []
        self.dofs_questions, self.save_asked, self.errors = [], 0, []

    def ask_unsaved(self, parent, title):
        return self.unsaved.pop(0)

    def save_model(self, parent, folder=""):
        self.save_asked += 1
        return self.save_paths.pop(0)

    def ask_other_dofs(self, parent, message):
        self.dofs_questions.append(message)
        return self.dofs_answers.pop(0)

    def error(self, parent, message):
        self.errors.append(message)


@pytest.fixture
def project_model(tmp_path):
    """A project's model file (a copy of the default model) and its DOF names."""
    path = tmp_path / "project" / "model.xml"
    path.parent.mkdir()
    shutil.copyfile(DEFAULT_MODEL_PATH, path)
    return path, list(load_body(path).dof_names)


@pytest.fixture
def editor(qtbot, project_model):
    """The editor on the project's model, as the workbench opens it."""
    path, dofs = project_model
    w = ModelEditorWindow(dialogs=Answers())
    qtbot.addWidget(w)
    assert w.open_model(str(path))
    w.set_project_model(str(path), dofs, "walk")
    assert "model.xml (the model of the project walk)" in w.windowTitle()
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.session.undo_stack.setClean()  # no unsaved-changes question at teardown


def lock_hip_rz(w: ModelEditorWindow) -> None:
    """Lock thigh_l's rz axis: the model loses the DOF hip_l.rz."""
    w.session.select("thigh_l")
    w.segment_panel.axis_rows["rz"][0].activated.emit(1)
    assert "hip_l.rz" not in w.session.draft.to_body().dof_names


def test_save_with_other_dofs_never_overwrites_the_projects_model(editor, project_model, qtbot, tmp_path):
    w, d = editor, editor.dialogs
    path, dofs = project_model
    original = path.read_bytes()
    lock_hip_rz(w)
    saved = []
    w.model_saved.connect(saved.append)
    # Save, answered Cancel: nothing written, nothing emitted, the edit kept and still unsaved
    d.dofs_answers.append("cancel")
    assert not w.save()
    assert path.read_bytes() == original and saved == [] and w.session.dirty
    message = d.dofs_questions[0]
    assert "walk" in message and "removed 1: hip_l.rz" in message
    assert f"{len(dofs)} DOFs" in message and f"{len(dofs) - 1} DOFs" in message
    assert "Not saved" in w.statusBar().currentMessage()
    # Save As, choosing the project's file: asked again; then another file is written instead
    other = tmp_path / "fewer.xml"
    d.save_paths += [str(path), str(other)]
    d.dofs_answers.append("save_as")
    assert w.save_as()
    assert len(d.dofs_questions) == 2 and d.save_asked == 2
    assert path.read_bytes() == original
    assert load_body(path).dof_names == tuple(dofs)  # the project's model still loads, with its DOFs
    assert load_body(other) == w.session.draft.to_body()
    assert saved == [str(other)] and w.session.path == str(other) and not w.session.dirty
    assert d.errors == []


def test_save_as_another_file_offered_from_save(editor, project_model, tmp_path):
    """Save (Ctrl+S) on the project's file with other DOFs: the default answer writes another file."""
    w, d = editor, editor.dialogs
    path, _dofs = project_model
    original = path.read_bytes()
    w.session.select("hand_l")
    w.act_add.trigger()  # a child with its own DOFs
    added = [n for n in w.session.draft.to_body().dof_names if n not in _dofs]
    assert added
    other = tmp_path / "more.xml"
    d.dofs_answers.append("save_as")
    d.save_paths.append(str(other))
    w.act_save.trigger()
    assert f"added {len(added)}: {added[0]}" in d.dofs_questions[0]
    assert path.read_bytes() == original and load_body(other) == w.session.draft.to_body()
    assert w.session.path == str(other)


def test_save_with_the_same_dofs_writes_the_projects_model(editor, project_model, qtbot):
    w, d = editor, editor.dialogs
    path, dofs = project_model
    w.session.select("shank_l")
    w.segment_panel.anchor_t[2].enter(-0.47)
    with qtbot.waitSignal(w.model_saved, timeout=2000) as saved:
        assert w.save()
    assert saved.args == [str(path)] and d.dofs_questions == []
    body = load_body(path)
    assert body.dof_names == tuple(dofs) and body.anchor_t[body.segment_index("shank_l")][2] == pytest.approx(-0.47)


def test_without_a_constraint_or_to_another_file_no_question(editor, project_model, tmp_path):
    w, d = editor, editor.dialogs
    path, _dofs = project_model
    lock_hip_rz(w)
    other = tmp_path / "elsewhere.xml"
    d.save_paths.append(str(other))
    assert w.save_as() and d.dofs_questions == []  # not the project's file: the workbench decides
    w.set_project_model(str(path), None)  # no DOFs to keep
    w.session.select("shank_l")
    w.segment_panel.anchor_t[2].enter(-0.45)
    d.save_paths.append(str(path))
    assert w.save_as() and d.dofs_questions == []
    with pytest.raises(TypeError, match="DOF names"):
        w.set_project_model(str(path), [1, 2])


def test_dof_difference_in_words():
    assert dof_difference(["a", "b"], ["a", "b"]) == ""
    assert dof_difference(["a", "b"], ["b", "a"]) == "the same DOFs in another order"
    text = dof_difference(list("abcdefg"), ["a", "x"])
    assert text == "removed 6: b, c, d, e and 2 more; added 1: x"


def test_close_with_discard_leaves_no_error(qtbot, capfd):
    """An edited editor closed with Discard and then destroyed prints nothing (no signal into a deleted source)."""
    d = Answers()
    w = ModelEditorWindow(dialogs=d)
    w.show()
    qtbot.waitExposed(w)
    assert w.open_model(str(DEFAULT_MODEL_PATH))
    opened = w.session.draft
    w.session.select("shank_l")
    w.segment_panel.anchor_t[2].enter(-0.47)
    assert w.session.dirty
    d.unsaved.append("discard")
    assert w.close()
    assert d.unsaved == []
    # discarded: shown again (the workbench keeps the window), it has the file's model, unchanged
    assert w.session.draft == opened and not w.session.dirty
    # a window destroyed with unsaved changes (the workbench quitting) is quiet too
    w.segment_panel.anchor_t[2].enter(-0.45)
    assert w.session.dirty
    w.deleteLater()
    QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)
    QCoreApplication.processEvents()
    err = capfd.readouterr().err
    assert "RuntimeError" not in err and "Traceback" not in err, err


def test_default_size_fits_a_small_screen(qtbot):
    small = QRect(0, 0, 1366, 768)
    rect = fit_to_screen(DEFAULT_SIZE, small)
    assert small.contains(rect) and rect.width() <= 1366 - 2 * 32 and rect.height() <= 768 - 2 * 32
    assert fit_to_screen(DEFAULT_SIZE, QRect(0, 0, 1920, 1080)).size() == QSize(1500, 940)
    offset = QRect(1920, 24, 1366, 744)  # a second screen, with a panel at its top
    assert offset.contains(fit_to_screen(DEFAULT_SIZE, offset))
    # the window starts at that size on its screen, and its layout fits 1366x768 whatever is selected
    w = ModelEditorWindow(dialogs=Answers())
    qtbot.addWidget(w)
    assert w.geometry() == fit_to_screen(DEFAULT_SIZE, QGuiApplication.primaryScreen().availableGeometry())
    assert w.new_from_default()
    w.show()
    for name in ("pelvis", "thigh_l", "hand_r", None):
        w.session.select(name)
        QCoreApplication.processEvents()
        hint = w.minimumSizeHint()
        assert hint.width() <= rect.width() and hint.height() <= rect.height(), (name, hint)
