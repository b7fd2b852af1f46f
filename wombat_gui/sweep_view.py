"""A sweep's summary as a table; double-clicking a run shows it in the workbench."""

from __future__ import annotations

import csv
from pathlib import Path

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QDialog, QLabel, QTableWidget, QTableWidgetItem, QVBoxLayout


def read_summary(path) -> tuple[list[str], list[dict]]:
    """Columns and rows of a sweep's ``summary.csv`` (the file, or the sweep folder holding it)."""
    path = Path(path)
    if path.is_dir():
        path = path / "summary.csv"
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        return list(reader.fieldnames or []), rows


class SweepSummary(QDialog):
    """The runs of a sweep, one row each; ``run_chosen(path)`` on double-click."""

    run_chosen = Signal(str)

    def __init__(self, summary_path, parent=None):
        super().__init__(parent)
        self.folder = Path(summary_path) if Path(summary_path).is_dir() else Path(summary_path).parent
        self.columns, self.rows = read_summary(summary_path)
        self.setWindowTitle(f"Sweep {self.folder.name}")
        lay = QVBoxLayout(self)
        lay.addWidget(QLabel(f"{len(self.rows)} runs — double-click one to show it"))
        self.table = QTableWidget(len(self.rows), len(self.columns))
        self.table.setHorizontalHeaderLabels(self.columns)
        for i, row in enumerate(self.rows):
            for j, c in enumerate(self.columns):
                item = QTableWidgetItem(row.get(c, ""))
                item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEditable)
                self.table.setItem(i, j, item)
        self.table.setSortingEnabled(True)
        self.table.cellDoubleClicked.connect(self._chosen)
        lay.addWidget(self.table)
        self.resize(900, 400)

    def run_path(self, row: int) -> Path:
        rid = self.table.item(row, self.columns.index("id")).text()
        return self.folder / "runs" / f"{rid}.npz"

    def _chosen(self, row: int, _col: int) -> None:
        self.run_chosen.emit(str(self.run_path(row)))
