"""The project tree and the layers dock: thin views that write through to the document."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QGridLayout,
    QLabel,
    QMenu,
    QSlider,
    QTreeWidget,
    QTreeWidgetItem,
    QWidget,
)

from core.app.document import LAYERS

LAYER_LABELS = {
    "voxels": "Voxels",
    "model": "Model",
    "points": "Evaluation points",
    "truth": "Truth joints",
    "cameras": "Cameras",
    "floor": "Floor",
}


class ProjectTree(QTreeWidget):
    """Model, volumes, truth, gold poses and runs of the open project.

    Double-clicking a gold pose jumps to its frame and shows the pose there; its
    context menu shows or deletes it (through the window's Pose tab when there is
    one, so that both are undoable steps of the frame's history). A run item makes
    it the source of the shown poses.
    """

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        self.setHeaderLabels(["Item", "Details"])
        self.setColumnWidth(0, 130)
        self.itemDoubleClicked.connect(self._activate)
        self.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        self.customContextMenuRequested.connect(self._context_menu)
        document.project_changed.connect(self.refresh)
        document.gold_changed.connect(self.refresh)
        document.path_changed.connect(lambda _p: self.refresh())
        self.refresh()

    def refresh(self) -> None:
        self.clear()
        doc, p = self.doc, self.doc.project
        if p is None:
            QTreeWidgetItem(self, ["(no project)", "File > Open or New"])
            return
        QTreeWidgetItem(self, ["Project", doc.title])
        QTreeWidgetItem(
            self, ["Model", f"{p.model or 'default body'} ({doc.body.n_segments} parts, {doc.body.n_dofs} DOFs)"]
        )
        g = doc.grid
        QTreeWidgetItem(
            self,
            [
                "Volumes",
                f"{p.volumes}: {doc.n_frames} frames at {doc.fps:g} fps, "
                f"{'x'.join(map(str, g.shape))} voxels of {g.voxel_size * 100:g} cm",
            ],
        )
        QTreeWidgetItem(self, ["Truth", "none" if doc.truth is None else f"{p.truth}: {doc.truth.n_frames} frames"])
        gold = QTreeWidgetItem(self, ["Gold poses", str(len(p.gold))])
        gold.setToolTip(0, "Hand-made poses, one per frame; double-click one to show it")
        for k in sorted(p.gold_states()):
            item = QTreeWidgetItem(gold, [f"frame {k}", ""])
            item.setData(0, Qt.ItemDataRole.UserRole, ("frame", k))
            item.setToolTip(0, f"Gold pose of frame {k}: double-click to show it; right-click to show or delete it")
        runs = QTreeWidgetItem(self, ["Runs", str(len(p.runs))])
        for r in p.runs:
            res = doc.runs.get(r["name"])
            detail = "unreadable" if res is None else f"{len(res)} frames"
            if r["name"] == doc.run_name:
                detail += " (shown)"
            item = QTreeWidgetItem(runs, [r["name"], detail])
            item.setData(0, Qt.ItemDataRole.UserRole, ("run", r["name"]))
        for w in doc.warnings:
            QTreeWidgetItem(self, ["Warning", w])
        self.expandAll()
        it = self.invisibleRootItem()
        stack = [it.child(i) for i in range(it.childCount())]
        while stack:
            item = stack.pop()
            item.setToolTip(1, item.text(1))
            stack.extend(item.child(i) for i in range(item.childCount()))

    def _activate(self, item, _column) -> None:
        data = item.data(0, Qt.ItemDataRole.UserRole)
        if not data:
            return
        kind, value = data
        if kind == "frame":
            self.show_gold(value)
        elif kind == "run" and value in self.doc.runs:
            self.doc.set_run(None if self.doc.run_name == value else value)
            self.refresh()

    def item_for_gold(self, frame: int) -> QTreeWidgetItem | None:
        """The item of the gold pose of ``frame`` (``None`` if it has none)."""
        stack = [self.invisibleRootItem()]
        while stack:
            item = stack.pop()
            if item.data(0, Qt.ItemDataRole.UserRole) == ("frame", int(frame)):
                return item
            stack.extend(item.child(i) for i in range(item.childCount()))
        return None

    def _pose_panel(self):
        from wombat_gui.posing import PosePanel

        return self.window().findChild(PosePanel)

    def show_gold(self, frame: int) -> bool:
        """Go to ``frame`` and show its gold pose."""
        panel = self._pose_panel()
        return panel.show_gold(frame) if panel is not None else self.doc.show_gold(frame)

    def delete_gold(self, frame: int) -> bool:
        """Delete the gold pose of ``frame`` (undoable in the Pose tab's history of that frame)."""
        panel = self._pose_panel()
        return panel.delete_gold(frame) if panel is not None else self.doc.delete_gold(frame)

    def gold_menu(self, frame: int) -> QMenu:
        """The context menu of a gold pose's item: *Show*, *Delete*."""
        menu = QMenu(self)
        show = menu.addAction("Show", lambda: self.show_gold(frame))
        show.setToolTip(f"Go to frame {frame} and show its gold pose")
        delete = menu.addAction("Delete", lambda: self.delete_gold(frame))
        delete.setToolTip(f"Delete the gold pose of frame {frame} (Edit → Undo at that frame brings it back)")
        menu.setToolTipsVisible(True)
        return menu

    def _context_menu(self, pos) -> None:
        item = self.itemAt(pos)
        data = None if item is None else item.data(0, Qt.ItemDataRole.UserRole)
        if data and data[0] == "frame":
            self.gold_menu(data[1]).exec(self.viewport().mapToGlobal(pos))


class LayersPanel(QWidget):
    """A checkbox and an opacity slider per layer, and the voxel style."""

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        grid = QGridLayout(self)
        self.checks: dict[str, QCheckBox] = {}
        self.sliders: dict[str, QSlider] = {}
        for row, name in enumerate(LAYERS):
            check = QCheckBox(LAYER_LABELS[name])
            slider = QSlider(Qt.Orientation.Horizontal)
            slider.setRange(0, 100)
            slider.setToolTip("opacity")
            check.toggled.connect(lambda on, n=name: self.doc.set_visible(n, on))
            slider.valueChanged.connect(lambda v, n=name: self.doc.set_opacity(n, v / 100.0))
            grid.addWidget(check, row, 0)
            grid.addWidget(slider, row, 1)
            self.checks[name], self.sliders[name] = check, slider
        self.style = QComboBox()
        self.style.addItems(["cubes", "surface"])
        self.style.currentTextChanged.connect(self.doc.set_voxel_style)
        grid.addWidget(QLabel("Voxel style"), len(LAYERS), 0)
        grid.addWidget(self.style, len(LAYERS), 1)
        self.colouring = QComboBox()
        self.colouring.addItems(["parts", "fit"])
        self.colouring.setToolTip("fit: each part from red (no overlap with the voxels) to green (all inside)")
        self.colouring.currentTextChanged.connect(self.doc.set_model_colouring)
        grid.addWidget(QLabel("Model colours"), len(LAYERS) + 1, 0)
        grid.addWidget(self.colouring, len(LAYERS) + 1, 1)
        grid.setRowStretch(len(LAYERS) + 2, 1)
        document.layer_changed.connect(lambda _n: self.refresh())
        self.refresh()

    def refresh(self) -> None:
        for name in LAYERS:
            state = self.doc.layer(name)
            for w, setter, value in (
                (self.checks[name], "setChecked", state.visible),
                (self.sliders[name], "setValue", round(state.opacity * 100)),
            ):
                w.blockSignals(True)
                getattr(w, setter)(value)
                w.blockSignals(False)
        for combo, value in ((self.style, self.doc.voxel_style), (self.colouring, self.doc.model_colouring)):
            combo.blockSignals(True)
            combo.setCurrentText(value)
            combo.blockSignals(False)
