"""The model editor window: scene graph, properties of the selected segment, live preview.

Layout: the segment tree with its buttons on the left, the selected segment's
properties (name, anchor, joint axes, shapes, points) in the middle, the 3-D
preview with the test pose on the right. Every edit is one step on the
session's undo stack; the title shows ``*`` while there are unsaved changes,
and New, Open and closing the window ask first. ``model_saved(path)`` is
emitted after every successful save, so that the workbench can pick the model up.

Opened for a project (:meth:`ModelEditorWindow.set_project_model`), the editor
never writes the project's model file with a model whose DOFs differ from
those the project's gold poses and runs were made for: such a save asks, and
offers another file instead. The default size fits the screen
(:func:`fit_to_screen`).
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QRect, QSize, Qt, Signal
from PySide6.QtGui import QAction, QGuiApplication, QKeySequence, QPainter
from PySide6.QtWidgets import (
    QFormLayout,
    QGridLayout,
    QLabel,
    QMainWindow,
    QPushButton,
    QScrollArea,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from core.errors import ModelError
from core.model.default import DEFAULT_MODEL_PATH
from core.model.edit import Draft
from core.model.xml import load_body
from wombat_gui.model_editor.dialogs import EditorDialogs
from wombat_gui.model_editor.fields import REDO_KEYS, UNDO_KEYS, NameField, message_label
from wombat_gui.model_editor.panels import SegmentPanel
from wombat_gui.model_editor.preview import PreviewPanel
from wombat_gui.model_editor.session import EditorSession
from wombat_gui.model_editor.shape_panel import PointsPanel, ShapesPanel
from wombat_gui.model_editor.tree import SegmentTree

#: the size the editor asks for on a screen large enough
DEFAULT_SIZE = QSize(1500, 940)
#: kept free around the window on a smaller screen (window frame, title bar)
SCREEN_MARGIN = 32


def fit_to_screen(wanted: QSize, available: QRect, margin: int = SCREEN_MARGIN) -> QRect:
    """The window's geometry: ``wanted`` shrunk to ``available`` less ``margin`` on each side, centred there."""
    w = max(1, min(wanted.width(), available.width() - 2 * margin))
    h = max(1, min(wanted.height(), available.height() - 2 * margin))
    rect = QRect(0, 0, w, h)
    rect.moveCenter(available.center())
    return rect


def dof_difference(wanted, have, shown: int = 4) -> str:
    """How the DOF names ``have`` differ from ``wanted``, in words ("" when they are the same list)."""
    wanted, have = list(wanted), list(have)
    if wanted == have:
        return ""

    def names(items):
        more = f" and {len(items) - shown} more" if len(items) > shown else ""
        return ", ".join(items[:shown]) + more

    removed = [n for n in wanted if n not in have]
    added = [n for n in have if n not in wanted]
    parts = []
    if removed:
        parts.append(f"removed {len(removed)}: {names(removed)}")
    if added:
        parts.append(f"added {len(added)}: {names(added)}")
    if not parts:
        parts.append("the same DOFs in another order")
    return "; ".join(parts)


class ModelEditorWindow(QMainWindow):
    """Build body models and save them as XML (thesis: the model builder).

    Parameters
    ----------
    dialogs : EditorDialogs, optional
        The questions asked of the user (tests pass a scripted stand-in).
    """

    #: a model file was written (its path)
    model_saved = Signal(str)

    def __init__(self, parent=None, dialogs: EditorDialogs | None = None):
        super().__init__(parent)
        self.setObjectName("wombat-model-editor")
        self.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose, False)
        self.dialogs = dialogs or EditorDialogs()
        self.project_model: str | None = None
        self.project_dofs: tuple[str, ...] | None = None
        self.project_name = ""
        self.session = s = EditorSession(self)
        self.tree = SegmentTree(s)
        self.segment_panel = SegmentPanel(s)
        self.shapes_panel = ShapesPanel(s)
        self.points_panel = PointsPanel(s)
        self.preview = PreviewPanel(s)
        self.message = message_label()

        left = QWidget()
        ll = QVBoxLayout(left)
        ll.setContentsMargins(4, 4, 0, 4)
        ll.addWidget(QLabel("<b>Scene graph</b> (drag to reparent)"))
        ll.addWidget(self.tree, 1)
        buttons = QGridLayout()
        ll.addLayout(buttons)

        props = QWidget()
        pl = QVBoxLayout(props)
        pl.setContentsMargins(4, 4, 4, 4)
        top = QFormLayout()
        self.model_name = NameField("the model's name, kept in the file")
        self.model_name.committed.connect(self._rename_model)
        top.addRow("Model name", self.model_name)
        pl.addLayout(top)
        self.selection_label = QLabel()
        pl.addWidget(self.selection_label)
        pl.addWidget(self.message)
        for panel in (self.segment_panel, self.shapes_panel, self.points_panel):
            pl.addWidget(panel)
        pl.addStretch(1)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setWidget(props)
        scroll.setMinimumWidth(400)
        self.properties = scroll

        split = QSplitter(Qt.Orientation.Horizontal)
        split.addWidget(left)
        split.addWidget(scroll)
        split.addWidget(self.preview)
        split.setStretchFactor(0, 0)
        split.setStretchFactor(1, 0)
        split.setStretchFactor(2, 1)
        split.setSizes([330, 540, 630])  # on a smaller screen the preview gives up the width (its stretch)
        self.setCentralWidget(split)
        self._make_actions(buttons)

        s.draft_changed.connect(self._update)
        s.selection_changed.connect(lambda _n: self._update())
        s.dirty_changed.connect(lambda _d: self._update_title())
        s.path_changed.connect(lambda _p: self._update_title())
        s.refused.connect(self._on_refused)
        s.accepted.connect(lambda: self.message.setText(""))
        s.accepted.connect(self.model_name.clear_mark)
        screen = QGuiApplication.primaryScreen()
        if screen is not None:
            self.setGeometry(fit_to_screen(DEFAULT_SIZE, screen.availableGeometry()))
        else:
            self.resize(DEFAULT_SIZE)
        self._update()
        self._update_title()

    # -- actions ----------------------------------------------------------------------
    def _action(self, menu, text, slot, shortcut=None, tip: str = "") -> QAction:
        a = QAction(text, self)
        if shortcut is not None:
            keys = []
            for k in shortcut if isinstance(shortcut, list) else [shortcut]:
                # a standard key: every binding the platform has for it (Close: Ctrl+W and Ctrl+F4)
                keys += QKeySequence.keyBindings(k) if isinstance(k, QKeySequence.StandardKey) else [QKeySequence(k)]
            a.setShortcuts(keys)
            a.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        if tip:
            a.setStatusTip(tip)
            a.setToolTip(tip)
        a.triggered.connect(lambda _checked=False: slot())
        menu.addAction(a)
        self.addAction(a)
        return a

    def _make_actions(self, buttons: QGridLayout) -> None:
        bar = self.menuBar()
        f = bar.addMenu("&File")
        self.act_new = self._action(f, "&New model", self.new_model, QKeySequence.StandardKey.New)
        self.act_new_default = self._action(
            f, "New from the &default model", self.new_from_default, tip="start from a copy of the default 39-DOF human"
        )
        self.act_open = self._action(f, "&Open…", self.open_model, QKeySequence.StandardKey.Open)
        self.act_save = self._action(f, "&Save", self.save, QKeySequence.StandardKey.Save)
        self.act_save_as = self._action(f, "Save &as…", self.save_as, "Ctrl+Shift+S")
        f.addSeparator()
        self._action(f, "&Close", self.close, QKeySequence.StandardKey.Close)
        e = bar.addMenu("&Edit")
        self.act_undo = self.session.undo_stack.createUndoAction(self, "&Undo")
        self.act_undo.setShortcuts([QKeySequence(k) for k in UNDO_KEYS])
        self.act_redo = self.session.undo_stack.createRedoAction(self, "&Redo")
        self.act_redo.setShortcuts([QKeySequence(k) for k in REDO_KEYS])
        for a in (self.act_undo, self.act_redo):  # the fields leave these keys to the window (fields.py)
            a.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
            e.addAction(a)
            self.addAction(a)
        e.addSeparator()
        self.act_add = self._action(
            e,
            "&Add segment",
            self.add_segment,
            ["Ins", "Ctrl+Shift+N"],
            "a child of the selected segment (the root, in an empty model)",
        )
        self.act_delete = self._action(
            e, "&Delete segment", self.delete_segment, "Del", "the selected segment and everything below it"
        )
        self.act_rename = self._action(e, "Re&name segment", self.tree.rename_selected, "F2")
        self.act_duplicate = self._action(
            e, "D&uplicate limb", self.duplicate, "Ctrl+D", "a copy of the selected segment and its children"
        )
        self.act_mirror = self._action(
            e,
            "&Mirror limb to the other side",
            self.mirror,
            "Ctrl+M",
            "copy the limb to the other side (x -> -x, _l <-> _r, limits mirrored)",
        )
        v = bar.addMenu("&View")
        self._action(v, "&Reset view", self.preview.reset_view, "R")
        self._action(v, "Test pose: &rest", self.preview.rest_pose)
        for i, (a, text) in enumerate(
            (
                (self.act_add, "Add child"),
                (self.act_delete, "Delete"),
                (self.act_duplicate, "Duplicate"),
                (self.act_mirror, "Mirror L↔R"),
            )
        ):
            b = QPushButton(text)
            b.setToolTip(f"{a.toolTip()} ({a.shortcut().toString(QKeySequence.SequenceFormat.NativeText)})")
            b.clicked.connect(a.trigger)
            buttons.addWidget(b, i // 2, i % 2)
            a.changed.connect(lambda a=a, b=b: b.setEnabled(a.isEnabled()))
            setattr(self, f"button_{text.split()[0].lower()}", b)

    def _rename_model(self, text: str) -> None:
        if not self.session.edit(f"rename model to {text}", "rename_model", text):
            self.model_name.mark_refused(self.session.last_refusal)
        self.model_name.show_text(self.session.draft.name)

    # -- tree edits ----------------------------------------------------------------------
    def add_segment(self) -> bool:
        d, sel = self.session.draft, self.session.selected
        if d.is_empty:
            name = "pelvis"
            return self.session.edit(f"add root {name}", "add_child", None, name, select=name)
        parent = sel or d.root.name
        name = d.unique_name(f"{parent}_child")
        return self.session.edit(f"add {name}", "add_child", parent, name, select=name)

    def delete_segment(self) -> bool:
        sel = self.session.selected
        if sel is None:
            return False
        parent = self.session.draft.segment(sel).parent
        return self.session.edit(f"delete {sel}", "delete", sel, select=parent)

    def duplicate(self) -> bool:
        sel = self.session.selected
        if sel is None:
            return False
        before = set(self.session.draft.names)
        ok = self.session.edit(f"duplicate {sel}", "duplicate", sel)
        new = [n for n in self.session.draft.names if n not in before]
        if ok and new:
            self.session.select(new[0])
        return ok

    def mirror(self) -> bool:
        sel = self.session.selected
        if sel is None:
            return False
        try:
            target = self.session.draft.mirrored_name(sel)
        except ModelError as exc:
            self.session.last_refusal = str(exc)
            self.session.refused.emit(str(exc))
            return False
        return self.session.edit(f"mirror {sel} to {target}", "duplicate_mirrored", sel, select=target)

    # -- files ---------------------------------------------------------------------------
    def maybe_save(self) -> bool:
        """Ask about unsaved changes; True when it is fine to go on (saved or discarded)."""
        if not self.session.dirty:
            return True
        answer = self.dialogs.ask_unsaved(self, self.session.title)
        if answer == "save":
            return self.save()
        return answer == "discard"

    def new_model(self) -> bool:
        if not self.maybe_save():
            return False
        self.session.new()
        self.preview._fresh = True
        return True

    def new_from_default(self) -> bool:
        if not self.maybe_save():
            return False
        body = load_body(DEFAULT_MODEL_PATH)
        self.session.new(Draft.from_body(body))
        self.preview._fresh = True
        self.preview.update_view()
        return True

    def open_model(self, path=None) -> bool:
        """Open a model file, or a run's model (a result ``.npz``: the model it tracked with, adapted to its
        subject; saved, it goes to a new model file); an invalid one is reported (file, line) and the
        editor keeps what it had."""
        if not self.maybe_save():
            return False
        if path is None:
            path = self.dialogs.open_model(self, self._folder())
            if path is None:
                return False
        try:
            self.session.open(path)
        except ModelError as exc:
            self.statusBar().showMessage(f"Not opened: {exc}", 20000)
            self.dialogs.error(self, f"The model file cannot be opened:\n\n{exc}")
            return False
        self.preview._fresh = True
        self.preview.update_view()
        self.statusBar().showMessage(f"opened {path}", 5000)
        return True

    def save(self) -> bool:
        if self.session.path is None:
            return self.save_as()
        return self._write(self.session.path)

    def save_as(self) -> bool:
        if self.session.draft.is_empty:
            return self._write(None)
        path = self.dialogs.save_model(self, self._folder())
        return path is not None and self._write(path)

    def _write(self, path) -> bool:
        path = self._check_project_model(path)
        if path is False:
            return False
        try:
            if path is None:
                self.session.draft.to_body()  # says why an empty model cannot be saved
            written = self.session.save(path)
        except ModelError as exc:
            self.statusBar().showMessage(f"Not saved: {exc}", 20000)
            self.dialogs.error(self, f"The model cannot be saved:\n\n{exc}")
            return False
        self.statusBar().showMessage(f"saved {written}", 5000)
        self.model_saved.emit(str(written))
        return True

    # -- the project's model -------------------------------------------------------------
    def set_project_model(self, path: str | None, dof_names: list[str] | None, project_name: str = "") -> None:
        """The project's model file and the DOF names its gold poses and runs need (None: no constraint).

        A save (Save or Save as) to that file with a model whose DOF names
        differ is never done: the editor says which DOFs differ and offers to
        save as another file instead (:meth:`EditorDialogs.ask_other_dofs`).
        """
        if dof_names is not None and not all(isinstance(n, str) for n in dof_names):
            raise TypeError(f"dof_names must be a list of DOF names (str), got {dof_names!r}")
        self.project_model = None if path is None else str(path)
        self.project_dofs = None if dof_names is None else tuple(dof_names)
        self.project_name = project_name
        self._update_title()

    def is_project_model(self, path) -> bool:
        """True when ``path`` is the project's model file (the same file, however it is spelt)."""
        if path is None or self.project_model is None:
            return False
        try:
            return Path(path).resolve() == Path(self.project_model).resolve()
        except OSError:
            return False

    def _other_dofs(self, path) -> str:
        """Why the draft must not be written to ``path`` (the project's model, with other DOFs), or ""."""
        if self.project_dofs is None or not self.is_project_model(path) or self.session.draft.is_empty:
            return ""
        try:
            have = self.session.draft.to_body().dof_names
        except ModelError:
            return ""  # an invalid draft is refused by the save itself, with its reason
        return dof_difference(self.project_dofs, have)

    def _check_project_model(self, path):
        """The file to write: ``path``, or another one the user chose when ``path`` is the project's model and the
        draft's DOFs differ from the project's; False when the user cancelled."""
        while True:
            diff = self._other_dofs(path)
            if not diff:
                return path
            n = len(self.session.draft.to_body().dof_names)
            project = f"the project {self.project_name}" if self.project_name else "the open project"
            message = (
                f"{Path(path).name} is the model of {project}: its gold poses and runs were made for "
                f"its {len(self.project_dofs)} DOFs. This model has {n} DOFs ({diff}).\n\n"
                "Saving it over the project's model would leave the project unable to use its gold poses and runs, "
                "so it is not saved there. Save it as another file?"
            )
            if self.dialogs.ask_other_dofs(self, message) != "save_as":
                self.statusBar().showMessage(f"Not saved: the project's model keeps its DOFs ({diff})", 20000)
                return False
            path = self.dialogs.save_model(self, str(Path(path).parent))
            if path is None:
                return False

    def _folder(self) -> str:
        where = self.session.path or self.session.origin
        return str(Path(where).parent) if where else ""

    def closeEvent(self, event) -> None:
        if not self.maybe_save():
            event.ignore()
            return
        if self.session.dirty:  # discarded: a later show (the workbench keeps the window) starts from the file
            self.session.revert()
        self.preview.close_vtk()
        event.accept()

    # -- showing ---------------------------------------------------------------------------
    def _update(self) -> None:
        d, sel = self.session.draft, self.session.selected
        self.model_name.show_text(d.name)
        self._update_title()
        has = sel is not None
        self.act_delete.setEnabled(has)
        self.act_rename.setEnabled(has)
        root = has and d.segment(sel).parent is None
        self.act_duplicate.setEnabled(has and not root)
        self.act_mirror.setEnabled(has and not root)
        self.act_add.setText("&Add root segment" if d.is_empty else "&Add child segment")
        self.button_add.setText("Add root" if d.is_empty else "Add child")
        if d.is_empty:
            self.selection_label.setText("<i>The model is empty: add a root segment.</i>")
        elif not has:
            self.selection_label.setText("<i>Select a segment in the tree or the preview.</i>")
        else:
            self.selection_label.setText(f"<b>{sel}</b> — {len(d.subtree(sel)) - 1} segment(s) below")

    def _update_title(self) -> None:
        own = ""
        if self.is_project_model(self.session.path):
            own = f" (the model of the project {self.project_name})" if self.project_name else " (the project's model)"
        self.setWindowTitle(
            f"{self.session.draft.name} — {self.session.title}{own}{' *' if self.session.dirty else ''}"
            " — wombat model editor"
        )

    def _on_refused(self, reason: str) -> None:
        self.message.setText(f"Refused: {reason}")
        self.statusBar().showMessage(f"Refused: {reason}", 15000)

    # -- screenshots ------------------------------------------------------------------------
    def grab_window(self):
        """The whole window as a QPixmap, the preview composed in from its render window."""
        pixmap = self.grab()
        image = self.preview.capture_image()
        painter = QPainter(pixmap)
        vtk = self.preview.vtk_widget
        target = vtk.rect().translated(vtk.mapTo(self, vtk.rect().topLeft()))
        painter.drawImage(target, image)
        painter.end()
        return pixmap

    def save_screenshot(self, path) -> bool:
        return bool(self.grab_window().save(str(path), "PNG"))
