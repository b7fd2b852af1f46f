"""File > Export…: a run of the open project, or its gold poses, written in one of the export formats
(:data:`core.tracking.result.EXPORT_FORMATS`: C3D, TRC and BVH for motion-analysis tools, CSV, MATLAB, JSON,
a joints ``.npz``), as ``wombat export`` and ``wombat export-gold`` write them (docs/formats.md).

The window calls :func:`export_from_window`; what to export is asked by :class:`ExportDialog` (or a stand-in
handed as ``ask``, so tests never open a modal dialog), the file is written by :func:`export`, which needs no
dialog at all.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLineEdit,
    QPushButton,
    QWidget,
)

from core.errors import WombatError
from core.tracking.result import EXPORT_FORMATS

#: What the dialog offers beside the runs: the project's gold poses.
GOLD = "gold poses"

#: Each format as the dialog names it, in the order it lists them.
FORMAT_LABELS = {
    "c3d": "C3D: evaluation points as markers (mm)",
    "trc": "TRC: evaluation points for OpenSim (mm, y up)",
    "bvh": "BVH: the model's motion (m, y up)",
    "csv": "CSV: one row per frame",
    "mat": "MATLAB .mat",
    "json": "JSON",
    "npz": "joints .npz (a truth file)",
}


def choices(doc) -> list[str]:
    """What ``doc`` can export: its runs by name, then :data:`GOLD` when the project has gold poses."""
    names = list(doc.runs)
    project = doc.project
    if project is not None and project.gold_states():
        names.append(GOLD)
    return names


def _body_of_run(doc, name: str):
    """The model a run's states belong to: its own (``model_xml``), else the project's."""
    from core.app.runs import run_body

    result = doc.runs[name]
    if result.meta.get("model_xml"):
        body = run_body(result)
        if body is not None:
            return body
    return doc.project_body or doc.body


def export(doc, what: str, path, fmt: str) -> Path:
    """Write ``what`` (a run's name or :data:`GOLD`) of ``doc`` to ``path`` in ``fmt``; the path written.

    Raises
    ------
    WombatError, ValueError, OSError
        As :meth:`core.tracking.result.TrackResult.export` and :func:`core.app.gold_result` do (the message names
        the file and the problem); a name that is not one of :func:`choices`.
    """
    path = Path(path)
    if what == GOLD:
        from core.app import gold_result

        if doc.project is None or doc.project.path is None:
            raise ValueError("the gold poses are exported from a saved project: save it first")
        result = gold_result(doc.project)
        body = doc.project_body or doc.body
    elif what in doc.runs:
        result = doc.runs[what]
        body = _body_of_run(doc, what)
    else:
        raise ValueError(f"nothing named {what!r} to export; there are: {', '.join(choices(doc)) or 'none'}")
    result.export(path, fmt, body=body)
    return path


def _suffixed(path: str, fmt: str) -> str:
    """``path`` with the format's suffix added when it has none of its own."""
    return path if not path or Path(path).suffix else path + EXPORT_FORMATS[fmt]


class ExportDialog(QDialog):
    """What to export (a run or the gold poses), the format and the file; :meth:`values` after OK."""

    def __init__(self, parent=None, names=(), shown: str | None = None, folder: str = ""):
        super().__init__(parent)
        self.setWindowTitle("Export")
        self.folder = folder
        form = QFormLayout(self)
        self.what = QComboBox()
        self.what.addItems(list(names))
        if shown in names:
            self.what.setCurrentText(shown)
        form.addRow("Export", self.what)
        self.format = QComboBox()
        for fmt, label in FORMAT_LABELS.items():
            self.format.addItem(label, fmt)
        form.addRow("Format", self.format)
        row = QWidget()
        line = QHBoxLayout(row)
        line.setContentsMargins(0, 0, 0, 0)
        self.path = QLineEdit()
        self.path.setPlaceholderText("the file to write")
        browse = QPushButton("Browse…")
        browse.clicked.connect(self.browse)
        line.addWidget(self.path)
        line.addWidget(browse)
        form.addRow("File", row)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        form.addRow(self.buttons)
        self.format.currentIndexChanged.connect(self._format_changed)
        self.path.textChanged.connect(self._path_changed)
        self._path_changed(self.path.text())

    def fmt(self) -> str:
        return str(self.format.currentData())

    def _format_changed(self) -> None:
        """A new format gives the file its suffix."""
        text = self.path.text().strip()
        if text and Path(text).suffix.lower() in EXPORT_FORMATS.values():
            self.path.setText(str(Path(text).with_suffix(EXPORT_FORMATS[self.fmt()])))

    def _path_changed(self, text: str) -> None:
        """A file whose suffix names a format chooses it; OK only with a file."""
        suffix = Path(text.strip()).suffix.lower()
        for fmt, ending in EXPORT_FORMATS.items():
            if suffix == ending and fmt != self.fmt():
                self.format.setCurrentIndex(self.format.findData(fmt))
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(bool(text.strip()))

    def browse(self) -> None:
        fmt = self.fmt()
        start = self.path.text().strip() or str(Path(self.folder or ".") / (self.what.currentText() or "export"))
        path, _ = QFileDialog.getSaveFileName(
            self, "Export to", _suffixed(start, fmt), f"{FORMAT_LABELS[fmt]} (*{EXPORT_FORMATS[fmt]})"
        )
        if path:
            self.path.setText(_suffixed(path, fmt))

    def values(self) -> tuple[str, str, str]:
        """``(what, path, format)``."""
        return self.what.currentText(), _suffixed(self.path.text().strip(), self.fmt()), self.fmt()


def ask_export(parent, names, shown: str | None, folder: str = "") -> tuple[str, str, str] | None:
    """The real question: :class:`ExportDialog`, modal; its values, or ``None`` when cancelled."""
    dlg = ExportDialog(parent, names, shown, folder)
    return dlg.values() if dlg.exec() == QDialog.DialogCode.Accepted else None


def export_from_window(window, ask=ask_export) -> Path | None:
    """File > Export… of ``window`` (its ``doc``, ``dialogs`` and status bar): ask what to export with ``ask``
    (``ask(parent, names, shown, folder)`` -> ``(what, path, format)`` or ``None``), write it, say so in the
    status bar; errors through ``window.dialogs.error``. The path written, or ``None``."""
    doc = window.doc
    names = choices(doc)
    if not names:
        window.dialogs.error(window, "Nothing to export: the project has no runs and no gold poses")
        return None
    project = doc.project
    folder = str(project.path.parent) if project is not None and project.path is not None else ""
    answer = ask(window, names, doc.run_name, folder)
    if answer is None:
        return None
    what, path, fmt = answer
    try:
        written = export(doc, what, path, fmt)
    except (WombatError, ValueError, OSError) as exc:
        window.dialogs.error(window, f"Cannot export {what}: {exc}")
        return None
    window.statusBar().showMessage(f"Exported {what} to {written}", 10000)
    return written
