"""The scene graph: the draft's segments as a tree.

Selecting an item selects the segment; double-click or F2 renames it in place;
dragging a segment onto another makes it that segment's last child, dropping it
between two siblings puts it there. The tree never moves its own items: a drop
becomes :meth:`Draft.reparent` through the session, and the tree is rebuilt
from the draft (a refused move, e.g. under its own child, leaves it as it was).
"""

from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import QAbstractItemView, QHeaderView, QTreeWidget, QTreeWidgetItem

NAME_ROLE = Qt.ItemDataRole.UserRole


class SegmentTree(QTreeWidget):
    """The segments of the session's draft, parent above child."""

    def __init__(self, session, parent=None):
        super().__init__(parent)
        self.session = session
        self.setHeaderLabels(["Segment", "Joint", "DOFs"])
        header = self.header()
        header.setStretchLastSection(True)
        header.setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(1, QHeaderView.ResizeMode.ResizeToContents)
        self.setIndentation(14)
        self.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.setDragDropMode(QAbstractItemView.DragDropMode.InternalMove)
        self.setDefaultDropAction(Qt.DropAction.MoveAction)
        self.setEditTriggers(QAbstractItemView.EditTrigger.DoubleClicked | QAbstractItemView.EditTrigger.EditKeyPressed)
        self.setUniformRowHeights(True)
        self._items: dict[str, QTreeWidgetItem] = {}
        self._building = False
        self.itemSelectionChanged.connect(self._on_selection)
        self.itemChanged.connect(self._on_renamed)
        session.draft_changed.connect(self.rebuild)
        session.selection_changed.connect(self._show_selection)
        self.rebuild()

    def item(self, name: str) -> QTreeWidgetItem:
        return self._items[name]

    # -- building ------------------------------------------------------------------------
    def rebuild(self) -> None:
        collapsed = {n for n, it in self._items.items() if not it.isExpanded()}
        self._building = True
        self.blockSignals(True)
        self.clear()
        self._items = {}
        for seg in self.session.draft.segments:
            parent = self._items.get(seg.parent) if seg.parent is not None else None
            item = QTreeWidgetItem(
                [seg.name, seg.joint if seg.joint != seg.name else "", " ".join(a.axis for a in seg.free_axes)]
            )
            item.setData(0, NAME_ROLE, seg.name)
            item.setFlags(
                item.flags()
                | Qt.ItemFlag.ItemIsEditable
                | Qt.ItemFlag.ItemIsDragEnabled
                | Qt.ItemFlag.ItemIsDropEnabled
            )
            item.setToolTip(0, f"{seg.name}: {len(seg.shapes)} shape(s), {len(seg.points)} point(s)")
            if parent is None:
                self.addTopLevelItem(item)
            else:
                parent.addChild(item)
            self._items[seg.name] = item
        for name, item in self._items.items():
            item.setExpanded(name not in collapsed)
        self.blockSignals(False)
        self._building = False
        self._show_selection(self.session.selected or "")

    def _show_selection(self, name: str) -> None:
        self.blockSignals(True)
        self.clearSelection()
        item = self._items.get(name)
        if item is not None:
            item.setSelected(True)
            self.setCurrentItem(item)
            self.scrollToItem(item)
        self.blockSignals(False)

    # -- user actions ----------------------------------------------------------------------
    def _on_selection(self) -> None:
        items = self.selectedItems()
        self.session.select(items[0].data(0, NAME_ROLE) if items else None)

    def _on_renamed(self, item: QTreeWidgetItem, column: int) -> None:
        if self._building or column != 0:
            return
        old, new = item.data(0, NAME_ROLE), item.text(0).strip()
        if new == old:
            return
        QTimer.singleShot(0, self, lambda: self.rename(old, new))  # later, not while the editor writes; never once gone

    def rename(self, old: str, new: str) -> bool:
        ok = self.session.edit(f"rename {old} to {new}", "rename", old, new, select=new)
        if not ok:
            self.rebuild()  # show the old name again (the reason is in the status bar)
        return ok

    def rename_selected(self) -> None:
        item = self._items.get(self.session.selected or "")
        if item is not None:
            self.editItem(item, 0)

    def drop(self, name: str, target: str, where: str = "on") -> bool:
        """Move ``name`` onto (``"on"``: last child of) or ``"above"``/``"below"`` segment ``target``."""
        draft = self.session.draft
        if where == "on":
            parent, position = target, None
        else:
            parent = draft.segment(target).parent
            if parent is None:  # beside the root: there is no beside; make it a child
                parent, position = target, None
            else:
                siblings = [s for s in draft.children(parent) if s != name]
                position = siblings.index(target) + (1 if where == "below" else 0)
        return self.session.edit(f"move {name} under {parent}", "reparent", name, parent, position, select=name)

    def dropEvent(self, event) -> None:
        items = self.selectedItems()
        target = self.itemAt(event.position().toPoint())
        event.setDropAction(Qt.DropAction.IgnoreAction)  # the tree is rebuilt from the draft instead
        event.accept()
        if not items or target is None or target is items[0]:
            return
        where = {
            QAbstractItemView.DropIndicatorPosition.OnItem: "on",
            QAbstractItemView.DropIndicatorPosition.AboveItem: "above",
            QAbstractItemView.DropIndicatorPosition.BelowItem: "below",
        }.get(self.dropIndicatorPosition(), "on")
        name, target_name = items[0].data(0, NAME_ROLE), target.data(0, NAME_ROLE)
        self.drop(name, target_name, where)
        self.rebuild()
