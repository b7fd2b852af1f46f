"""The questions the main window asks the user, behind one injectable object.

The main window never calls ``QMessageBox``/``QFileDialog`` itself: it asks its
:class:`Dialogs`. Tests hand it a scripted stand-in with the same methods, so no
modal dialog ever blocks a headless run.
"""

from __future__ import annotations

from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLineEdit,
    QMessageBox,
    QPushButton,
    QWidget,
)

PROJECT_FILTER = "wombat projects (*.wombat.json *.json);;All files (*)"


def ask_unsaved(parent, what: str) -> str:
    """Ask whether to save ``what`` ("The project x"): ``"save"``, ``"discard"`` or ``"cancel"``."""
    box = QMessageBox(
        QMessageBox.Icon.Warning,
        "Unsaved changes",
        f"{what} has unsaved changes. Save them?",
        QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard | QMessageBox.StandardButton.Cancel,
        parent,
    )
    box.setDefaultButton(QMessageBox.StandardButton.Save)
    answer = box.exec()
    return {QMessageBox.StandardButton.Save: "save", QMessageBox.StandardButton.Discard: "discard"}.get(
        QMessageBox.StandardButton(answer), "cancel"
    )


def quiet(dialogs_class, errors: list):
    """An instance of ``dialogs_class`` for batch runs (``--screenshot``): no modal boxes; errors are
    collected in ``errors`` and unsaved changes discarded."""

    class Quiet(dialogs_class):
        def error(self, parent, message):
            errors.append(message)

        def ask_unsaved(self, parent, title):
            return "discard"

    return Quiet()


def screenshot_and_close(app, window, reset_view, path, errors: list, prog: str, ok: bool) -> int:
    """The end of a batch ``--screenshot`` run: reset the view, write the PNG, report ``errors`` on stderr
    as ``prog: ...``, close the window with no event loop left running; 0, or 1 when ``ok`` is false or
    the PNG failed."""
    import sys

    reset_view()
    app.processEvents()
    written = window.save_screenshot(path)
    if not written:
        errors.append(f"cannot write the screenshot {path}")
    for e in errors:
        print(f"{prog}: {e}", file=sys.stderr)
    window.close()
    window.deleteLater()
    app.processEvents()
    return 0 if (ok and written) else 1


class Dialogs:
    """Real Qt dialogs."""

    def ask_unsaved(self, parent, title: str) -> str:
        """``"save"``, ``"discard"`` or ``"cancel"``."""
        return ask_unsaved(parent, f"The project {title}")

    def open_project(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getOpenFileName(parent, "Open project", folder, PROJECT_FILTER)
        return path or None

    def save_project(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getSaveFileName(parent, "Save project as", folder, PROJECT_FILTER)
        if path and not path.endswith(".json"):
            path += ".wombat.json"
        return path or None

    def new_project(self, parent, folder: str = "") -> dict | None:
        """``{"volumes", "model", "truth"}`` for a new project (model and truth may be None), or cancel."""
        dlg = NewProjectDialog(parent, folder)
        return dlg.values() if dlg.exec() == QDialog.DialogCode.Accepted else None

    def sweep_summary(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getOpenFileName(parent, "Open sweep summary", folder, "Sweep summaries (summary.csv)")
        return path or None

    def screenshot(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getSaveFileName(parent, "Save screenshot", folder, "PNG images (*.png)")
        if path and not path.lower().endswith(".png"):
            path += ".png"
        return path or None

    def error(self, parent, message: str) -> None:
        QMessageBox.critical(parent, "wombat", message)


class NewProjectDialog(QDialog):
    """Choose the volumes (scene folder, .h5 sequence or plain .npz), and optionally a model and truth."""

    def __init__(self, parent=None, folder: str = ""):
        super().__init__(parent)
        self.setWindowTitle("New project")
        self.folder = folder
        form = QFormLayout(self)
        self.volumes = self._row(
            form,
            "Volumes",
            "scene folder, .h5 or .npz (required)",
            [("Folder…", self._pick_folder), ("File…", self._pick_volume_file)],
        )
        self.model = self._row(form, "Model", "default model", [("File…", self._pick_model)])
        self.truth = self._row(form, "Truth joints", "the scene's truth.npz, if any", [("File…", self._pick_truth)])
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self._accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)
        self.ok_button = buttons.button(QDialogButtonBox.StandardButton.Ok)

    def _row(self, form, label, placeholder, pickers):
        edit = QLineEdit()
        edit.setPlaceholderText(placeholder)
        row = QWidget()
        lay = QHBoxLayout(row)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(edit, 1)
        for text, slot in pickers:
            b = QPushButton(text)
            b.clicked.connect(slot)
            lay.addWidget(b)
        form.addRow(label, row)
        return edit

    def _pick_folder(self):
        p = QFileDialog.getExistingDirectory(self, "Scene folder", self.folder)
        if p:
            self.volumes.setText(p)

    def _pick_volume_file(self):
        p, _ = QFileDialog.getOpenFileName(self, "Volume sequence", self.folder, "Volumes (*.h5 *.npz);;All files (*)")
        if p:
            self.volumes.setText(p)

    def _pick_model(self):
        p, _ = QFileDialog.getOpenFileName(self, "Body model", self.folder, "Models (*.xml);;All files (*)")
        if p:
            self.model.setText(p)

    def _pick_truth(self):
        p, _ = QFileDialog.getOpenFileName(self, "Truth joints", self.folder, "Joints (*.npz);;All files (*)")
        if p:
            self.truth.setText(p)

    def _accept(self):
        if not self.volumes.text().strip():
            self.volumes.setFocus()
            self.volumes.setStyleSheet("border: 1px solid #c33;")
            return
        self.accept()

    def values(self) -> dict:
        return {
            "volumes": self.volumes.text().strip(),
            "model": self.model.text().strip() or None,
            "truth": self.truth.text().strip() or None,
        }
