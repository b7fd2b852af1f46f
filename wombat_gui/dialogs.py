"""The questions the main window asks the user, behind one injectable object.

The main window never calls ``QMessageBox``/``QFileDialog`` itself: it asks its
:class:`Dialogs`. Tests hand it a scripted stand-in with the same methods, so no
modal dialog ever blocks a headless run.
"""

from __future__ import annotations

from PySide6.QtWidgets import QFileDialog, QMessageBox

PROJECT_FILTER = "wombat projects (*.wombat.json *.json);;All files (*)"


class Dialogs:
    """Real Qt dialogs."""

    def ask_unsaved(self, parent, title: str) -> str:
        """``"save"``, ``"discard"`` or ``"cancel"``."""
        box = QMessageBox(QMessageBox.Icon.Warning, "Unsaved changes",
                          f"The project {title} has unsaved changes. Save them?",
                          QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
                          | QMessageBox.StandardButton.Cancel, parent)
        box.setDefaultButton(QMessageBox.StandardButton.Save)
        answer = box.exec()
        return {QMessageBox.StandardButton.Save: "save",
                QMessageBox.StandardButton.Discard: "discard"}.get(QMessageBox.StandardButton(answer), "cancel")

    def open_project(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getOpenFileName(parent, "Open project", folder, PROJECT_FILTER)
        return path or None

    def save_project(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getSaveFileName(parent, "Save project as", folder, PROJECT_FILTER)
        if path and not path.endswith(".json"):
            path += ".wombat.json"
        return path or None

    def volumes(self, parent, folder: str = "") -> str | None:
        """A scene folder (or cancel)."""
        path = QFileDialog.getExistingDirectory(parent, "Scene folder of the new project", folder)
        return path or None

    def screenshot(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getSaveFileName(parent, "Save screenshot", folder, "PNG images (*.png)")
        if path and not path.lower().endswith(".png"):
            path += ".png"
        return path or None

    def error(self, parent, message: str) -> None:
        QMessageBox.critical(parent, "wombat", message)
