"""The questions the main window asks the user, behind one injectable object.

The main window never calls ``QMessageBox``/``QFileDialog`` itself: it asks its
:class:`Dialogs`. Tests hand it a scripted stand-in with the same methods, so no
modal dialog ever blocks a headless run.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QFileDialog, QMessageBox, QTextBrowser, QVBoxLayout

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
    collected in ``errors``, unsaved changes discarded and other questions answered with no (``None``)."""

    class Quiet(dialogs_class):
        def error(self, parent, message):
            errors.append(message)

        def ask_unsaved(self, parent, title):
            return "discard"

        def ask(self, parent, title, text, choices, default):
            return None  # nothing is done that would need an answer

        def show_text(self, parent, title, text):
            pass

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
        """What the New dialog chose (:meth:`wombat_gui.new_project.NewProjectDialog.values`), or ``None``."""
        from wombat_gui.new_project import NewProjectDialog

        dlg = NewProjectDialog(parent, folder)
        return dlg.values() if dlg.exec() == QDialog.DialogCode.Accepted else None

    def ask(self, parent, title: str, text: str, choices: tuple[str, ...], default: str) -> str | None:
        """Ask a question with the answers ``choices`` (button texts); the one chosen, ``None`` if closed."""
        box = QMessageBox(QMessageBox.Icon.Question, title, text, QMessageBox.StandardButton.NoButton, parent)
        buttons = {}
        for choice in choices:
            role = QMessageBox.ButtonRole.RejectRole if choice == "Cancel" else QMessageBox.ButtonRole.AcceptRole
            buttons[box.addButton(choice, role)] = choice
        for button, choice in buttons.items():
            if choice == default:
                box.setDefaultButton(button)
        box.exec()
        return buttons.get(box.clickedButton())

    def show_text(self, parent, title: str, text: str) -> None:
        """Show a page of rich text (the Help menu's pages), not modal."""
        dlg = QDialog(parent)
        dlg.setWindowTitle(title)
        lay = QVBoxLayout(dlg)
        view = QTextBrowser()
        view.setHtml(text)
        view.setOpenExternalLinks(True)
        lay.addWidget(view)
        close = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        close.rejected.connect(dlg.close)
        lay.addWidget(close)
        dlg.resize(560, 520)
        dlg.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        dlg.show()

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
