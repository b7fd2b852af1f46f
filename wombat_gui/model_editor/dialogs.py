"""The questions the model editor asks, behind one injectable object (as :mod:`wombat_gui.dialogs`).

Tests pass a scripted stand-in with the same methods, so no modal dialog ever
blocks a headless run.
"""

from __future__ import annotations

from PySide6.QtWidgets import QFileDialog, QMessageBox

from wombat_gui.dialogs import ask_unsaved

MODEL_FILTER = "Body models (*.xml);;All files (*)"
#: what Open offers: model files, and runs (the model a run tracked with, adapted to its subject)
OPEN_FILTER = (
    "Body models and runs (*.xml *.npz);;Body models (*.xml);;Runs: the model they tracked with (*.npz);;All files (*)"
)


class EditorDialogs:
    """Real Qt dialogs."""

    def ask_unsaved(self, parent, title: str) -> str:
        """``"save"``, ``"discard"`` or ``"cancel"``."""
        return ask_unsaved(parent, f"The model {title}")

    def open_model(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getOpenFileName(parent, "Open body model or a run's model", folder, OPEN_FILTER)
        return path or None

    def save_model(self, parent, folder: str = "") -> str | None:
        path, _ = QFileDialog.getSaveFileName(parent, "Save body model as", folder, MODEL_FILTER)
        if path and not path.lower().endswith(".xml"):
            path += ".xml"
        return path or None

    def ask_other_dofs(self, parent, message: str) -> str:
        """Saving over the project's model with other DOFs: ``"save_as"`` (the default) or ``"cancel"``."""
        box = QMessageBox(
            QMessageBox.Icon.Warning, "wombat model editor", message, QMessageBox.StandardButton.NoButton, parent
        )
        save_as = box.addButton("Save as another file…", QMessageBox.ButtonRole.AcceptRole)
        box.addButton(QMessageBox.StandardButton.Cancel)
        box.setDefaultButton(save_as)
        box.exec()
        return "save_as" if box.clickedButton() is save_as else "cancel"

    def error(self, parent, message: str) -> None:
        QMessageBox.critical(parent, "wombat model editor", message)
