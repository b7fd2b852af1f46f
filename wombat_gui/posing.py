"""The pose dock: manual gold-standard posing (thesis 5.3.1).

One slider and one spin box per DOF of the shown body, grouped by joint, bounded
by the joint limits: degrees for rotations, metres for the root translation.
Editing writes through :meth:`Document.set_state` (the 3-D view and the weight
follow from the document's events); when the document's pose changes the widgets
follow with their signals blocked, so there are no feedback loops. Edits go on a
:class:`QUndoStack` (Ctrl+Z / Ctrl+Shift+Z while the dock has focus), cleared when
the frame or the project changes.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence, QUndoCommand, QUndoStack
from PySide6.QtWidgets import (
    QDoubleSpinBox,
    QGridLayout,
    QGroupBox,
    QLabel,
    QPushButton,
    QScrollArea,
    QSlider,
    QVBoxLayout,
    QWidget,
)

#: slider steps per unit: 0.1 degree for rotations, 1 mm for translations
ROT_STEPS, TRANS_STEPS = 10, 1000


def _is_translation(axis: int) -> bool:
    return int(axis) < 3


class _EditPose(QUndoCommand):
    """One edit of the shown pose; successive edits of one DOF merge (a slider drag is one step)."""

    def __init__(self, panel, old, new, dof: int):
        super().__init__(f"edit {panel.doc.body.dof_names[dof] if dof >= 0 else 'pose'}")
        self.panel, self.old, self.new, self.dof = panel, np.array(old), np.array(new), dof

    def id(self) -> int:
        return 7000 + self.dof if self.dof >= 0 else -1

    def mergeWith(self, other) -> bool:
        if other.id() != self.id():
            return False
        self.new = other.new
        return True

    def redo(self) -> None:
        self.panel.doc.set_state(self.new)

    def undo(self) -> None:
        self.panel.doc.set_state(self.old)


class PosePanel(QWidget):
    """Sliders and spin boxes over the DOFs of the shown pose, and the gold-pose buttons."""

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        self.sliders: list[QSlider] = []
        self.spins: list[QDoubleSpinBox] = []
        self._body = None
        self.undo_stack = QUndoStack(self)
        outer = QVBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        # everything scrolls, so the dock's minimum width stays small
        self.scroll = QScrollArea()
        self.scroll.setWidgetResizable(True)
        outer.addWidget(self.scroll)
        content = QWidget()
        self._content = QVBoxLayout(content)
        self._content.setContentsMargins(4, 4, 4, 4)
        self._dofs = None
        self.weight_label = QLabel()
        self.gold_label = QLabel()
        self._content.addWidget(self.weight_label)
        self._content.addWidget(self.gold_label)
        buttons = QGridLayout()
        self.save_button = QPushButton("Save as gold pose")
        self.prev_button = QPushButton("From previous gold")
        self.next_button = QPushButton("From next gold")
        self.truth_button = QPushButton("From truth (IK)")
        for i, b in enumerate((self.save_button, self.truth_button, self.prev_button, self.next_button)):
            buttons.addWidget(b, i // 2, i % 2)
        self.save_button.clicked.connect(lambda: self.doc.save_gold())
        self.prev_button.clicked.connect(lambda: self.copy_gold(-1))
        self.next_button.clicked.connect(lambda: self.copy_gold(+1))
        self.truth_button.clicked.connect(self.from_truth)
        self._content.addLayout(buttons)
        self.scroll.setWidget(content)
        for text, keys, slot in (
            ("Undo pose edit", QKeySequence.StandardKey.Undo, self.undo_stack.undo),
            ("Redo pose edit", QKeySequence.StandardKey.Redo, self.undo_stack.redo),
        ):
            a = QAction(text, self)
            a.setShortcut(QKeySequence(keys))
            a.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
            a.triggered.connect(lambda _c=False, s=slot: s())
            self.addAction(a)
        document.project_changed.connect(self.rebuild)
        document.frame_changed.connect(self._on_frame)
        document.pose_changed.connect(self.refresh)
        document.gold_changed.connect(self._refresh_gold)
        self.rebuild()

    # -- units -------------------------------------------------------------------
    def _scale(self, i: int) -> float:
        """Shown units per state unit of DOF ``i`` (degrees per radian, or 1 for metres)."""
        return 1.0 if _is_translation(self._body.dof_axis[i]) else 180.0 / math.pi

    def _steps(self, i: int) -> int:
        return TRANS_STEPS if _is_translation(self._body.dof_axis[i]) else ROT_STEPS

    # -- building ------------------------------------------------------------------
    def rebuild(self) -> None:
        """Make the widgets for the document's body (a project was opened or the model changed)."""
        self.undo_stack.clear()
        self._body = body = self.doc.body
        self.sliders, self.spins = [], []
        content = QWidget()
        lay = QVBoxLayout(content)
        lay.setContentsMargins(0, 0, 0, 0)
        if body is not None:
            groups: dict[str, QGridLayout] = {}
            for i, name in enumerate(body.dof_names):
                joint, axis = name.rsplit(".", 1)
                grid = groups.get(joint)
                if grid is None:
                    box = QGroupBox(joint)
                    grid = groups[joint] = QGridLayout(box)
                    grid.setContentsMargins(4, 2, 4, 2)
                    lay.addWidget(box)
                scale, steps = self._scale(i), self._steps(i)
                lo, hi = body.lower[i] * scale, body.upper[i] * scale
                slider = QSlider(Qt.Orientation.Horizontal)
                slider.setRange(round(lo * steps), round(hi * steps))
                spin = QDoubleSpinBox()
                spin.setDecimals(3 if steps == TRANS_STEPS else 1)
                spin.setSingleStep(0.01 if steps == TRANS_STEPS else 1.0)
                spin.setRange(lo, hi)
                spin.setSuffix(" m" if steps == TRANS_STEPS else "°")
                spin.setKeyboardTracking(False)
                spin.setToolTip(f"{name}: {lo:.3g} … {hi:.3g}{' (wraps)' if body.circular[i] else ''}")
                slider.valueChanged.connect(lambda v, i=i: self._edit(i, v / self._steps(i)))
                spin.valueChanged.connect(lambda v, i=i: self._edit(i, v))
                row = grid.rowCount()
                grid.addWidget(QLabel(axis), row, 0)
                grid.addWidget(slider, row, 1)
                grid.addWidget(spin, row, 2)
                self.sliders.append(slider)
                self.spins.append(spin)
        lay.addStretch(1)
        if self._dofs is not None:
            self._content.removeWidget(self._dofs)
            self._dofs.deleteLater()
        self._dofs = content
        self._content.addWidget(content, 1)
        self.refresh()
        self._refresh_gold()

    # -- selection -------------------------------------------------------------------
    def select_segment(self, s: int) -> int | None:
        """Bring the DOFs of segment ``s`` into view and focus the first (arrow keys then nudge it)."""
        if self._body is None:
            return None
        dofs = np.flatnonzero(self._body.dof_segment == s)
        if len(dofs) == 0:
            return None
        spin = self.spins[int(dofs[0])]
        self.scroll.ensureWidgetVisible(spin)
        spin.setFocus()
        spin.selectAll()
        self.selected = int(dofs[0])
        return self.selected

    # -- editing -----------------------------------------------------------------------
    def dof_index(self, name: str) -> int:
        return self._body.dof_names.index(name)

    def set_dof(self, i: int, value: float) -> None:
        """Set DOF ``i`` to ``value`` in shown units (degrees or metres), as the widgets do."""
        self._edit(i, value)

    def _edit(self, i: int, shown: float) -> None:
        state = self.doc.state
        if state is None or self._body is not self.doc.body:
            return
        body = self._body
        new = state.copy()
        new[i] = shown / self._scale(i)
        if not body.circular[i]:
            new[i] = min(max(new[i], body.lower[i]), body.upper[i])
        if np.array_equal(new, state):
            return
        self.undo_stack.push(_EditPose(self, state, new, i))

    def apply_state(self, state, text: str = "set pose") -> None:
        """Show ``state`` as one undoable step."""
        old = self.doc.state
        if old is None:
            return
        cmd = _EditPose(self, old, self.doc.body.clip(np.asarray(state, dtype=float)), -1)
        cmd.setText(text)
        self.undo_stack.push(cmd)

    def neighbour_gold(self, direction: int) -> int | None:
        """The nearest gold frame before (``-1``) or after (``+1``) the current frame."""
        k = self.doc.frame
        frames = [f for f in self.doc.gold_frames if (f < k if direction < 0 else f > k)]
        if not frames:
            return None
        return max(frames) if direction < 0 else min(frames)

    def copy_gold(self, direction: int) -> bool:
        """Show the nearest gold pose before/after this frame; ``False`` if there is none."""
        f = self.neighbour_gold(direction)
        if f is None:
            return False
        state = self.doc.gold_state(f)
        if state is None or state.shape != (self.doc.body.n_dofs,):
            return False
        self.apply_state(state, f"gold pose of frame {f}")
        return True

    def from_truth(self) -> bool:
        if self.doc.state is None:
            return False
        old = self.doc.state
        if not self.doc.pose_from_truth():
            return False
        new = self.doc.state
        self.doc.set_state(old)  # keep the step undoable: replay it through the stack
        self.apply_state(new, "pose from truth")
        return True

    # -- following the document --------------------------------------------------------
    def _on_frame(self, _k: int) -> None:
        self.undo_stack.clear()
        self._refresh_gold()

    def refresh(self) -> None:
        """Show the document's pose in the widgets (signals blocked: no feedback)."""
        if self.doc.body is not self._body:
            self.rebuild()
            return
        state = self.doc.state
        for i, (slider, spin) in enumerate(zip(self.sliders, self.spins)):
            slider.blockSignals(True)
            spin.blockSignals(True)
            if state is not None:
                v = state[i] * self._scale(i)
                spin.setValue(v)
                slider.setValue(round(v * self._steps(i)))
            slider.setEnabled(state is not None)
            spin.setEnabled(state is not None)
            slider.blockSignals(False)
            spin.blockSignals(False)
        w = self.doc.weight
        self.weight_label.setText(
            "no pose" if state is None else f"weight {'–' if math.isnan(w) else f'{w:.3f}'}  ({self.doc.pose_source})"
        )

    def _refresh_gold(self) -> None:
        doc = self.doc
        has = doc.project is not None
        frames = doc.gold_frames
        here = has and doc.frame in frames
        self.gold_label.setText(
            "" if not has else f"gold poses: {len(frames)}" + ("  (this frame has one)" if here else "")
        )
        self.save_button.setEnabled(has)
        self.prev_button.setEnabled(has and self.neighbour_gold(-1) is not None)
        self.next_button.setEnabled(has and self.neighbour_gold(+1) is not None)
        self.truth_button.setEnabled(has and doc.truth_joints() is not None)
