"""The pose dock: manual gold-standard posing (thesis 5.3.1).

One slider and one spin box per DOF of the shown body, grouped by joint, bounded
by the joint limits: degrees for rotations, metres for the root translation.
Editing writes through :meth:`Document.set_state` (the 3-D view and the weight
follow from the document's events); when the document's pose changes the widgets
follow with their signals blocked, so there are no feedback loops.

Hand edits belong to their frame: the document keeps each frame's unsaved edits
(:attr:`Document.edited_frames`) and this panel keeps each frame's undo history, one
:class:`QUndoStack` per frame in :attr:`PosePanel.undo_group`, whose active stack is
the current frame's. The window's Edit menu makes its Undo/Redo actions from the group
(with a window-wide shortcut), so the panel has no shortcuts of its own; the window lets
the Undo/Redo keys through its spin boxes (:mod:`wombat_gui.undo_keys`).

A typed value outside a DOF's limits is refused with the reason, under the buttons, and
the old value stays; the mouse wheel changes a field or slider only when it has the
focus, so scrolling the DOF list changes nothing in passing. The weight, the messages
and the gold-pose buttons stay above the scrolling list.

Gold poses are written to the project file alone (:meth:`Document.save_gold`); an
untitled project has no file to hold them, so :meth:`PosePanel.save_gold` emits
:attr:`PosePanel.needs_file` instead, for the window to offer Save As and try again.
Deleting a gold pose is an undoable step of its frame's history.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QUndoCommand, QUndoGroup, QUndoStack
from PySide6.QtWidgets import (
    QDoubleSpinBox,
    QGridLayout,
    QGroupBox,
    QLabel,
    QPushButton,
    QScrollArea,
    QSizePolicy,
    QSlider,
    QVBoxLayout,
    QWidget,
)

#: slider steps per unit: 0.1 degree for rotations, 1 mm for translations
ROT_STEPS, TRANS_STEPS = 10, 1000

#: how far past its limits a DOF's field takes a typed value (so that it can be refused, not clamped)
TYPED_REACH = 1.0e6

REFUSED_STYLE = "color: #f66;"


def _is_translation(axis: int) -> bool:
    return int(axis) < 3


class DofSlider(QSlider):
    """A DOF's slider: takes the focus by click or Tab, and the wheel only when focused."""

    def __init__(self, parent=None):
        super().__init__(Qt.Orientation.Horizontal, parent)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)

    def wheelEvent(self, event) -> None:  # scrolling the panel must not change values in passing
        if self.hasFocus():
            super().wheelEvent(event)
        else:
            event.ignore()


class DofSpinBox(QDoubleSpinBox):
    """A DOF's field in shown units that refuses typed values outside the limits instead of clamping.

    The field's own range reaches far past the limits, so what is typed arrives whole;
    the arrow keys and the wheel (only when focused) step within the limits.
    """

    def __init__(
        self, lower: float, upper: float, circular: bool = False, decimals: int = 1, suffix: str = "°", parent=None
    ):
        super().__init__(parent)
        self.lower, self.upper, self.circular = float(lower), float(upper), bool(circular)
        self.setDecimals(decimals)
        self.setSuffix(suffix)
        # sized for the limits' numbers, not for the wide range below
        sizing = QDoubleSpinBox()
        sizing.setDecimals(decimals)
        sizing.setSuffix(suffix)
        sizing.setRange(self.lower, self.upper)
        self._hint, self._min_hint = sizing.sizeHint(), sizing.minimumSizeHint()
        sizing.deleteLater()
        self.setRange(self.lower - TYPED_REACH, self.upper + TYPED_REACH)
        self.setKeyboardTracking(False)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.setAccelerated(True)

    def sizeHint(self):
        return self._hint

    def minimumSizeHint(self):
        return self._min_hint

    def within(self, value: float) -> bool:
        """Whether ``value`` (shown units) lies within the limits (always, for a DOF that wraps)."""
        tol = 0.5 * 10.0 ** -self.decimals()
        return self.circular or self.lower - tol <= value <= self.upper + tol

    def stepBy(self, steps: int) -> None:
        value = self.value() + steps * self.singleStep()
        if not self.circular:
            value = min(max(value, self.lower), self.upper)
        self.setValue(value)

    def stepEnabled(self):
        flags = QDoubleSpinBox.StepEnabledFlag
        if self.circular:
            return flags.StepUpEnabled | flags.StepDownEnabled
        out = flags.StepNone
        if self.value() < self.upper:
            out |= flags.StepUpEnabled
        if self.value() > self.lower:
            out |= flags.StepDownEnabled
        return out

    def show_value(self, value: float) -> None:
        """Show ``value`` without emitting ``valueChanged``."""
        self.blockSignals(True)
        self.setValue(value)
        self.blockSignals(False)

    def enter(self, text: str) -> None:
        """Type ``text`` as a user would and press Enter (scripts and tests)."""
        self.lineEdit().setText(text)
        self.interpretText()

    def wheelEvent(self, event) -> None:  # scrolling the panel must not change values in passing
        if self.hasFocus():
            super().wheelEvent(event)
        else:
            event.ignore()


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


class _DeleteGold(QUndoCommand):
    """Deleting a frame's gold pose; undoing it stores the pose again (both written to the file at once)."""

    def __init__(self, panel, frame: int, state):
        super().__init__(f"delete gold pose of frame {frame}")
        self.panel, self.frame, self.state = panel, int(frame), np.array(state)

    def redo(self) -> None:
        if not self.panel.doc.delete_gold(self.frame):
            self.setObsolete(True)  # nothing was deleted: no step to undo

    def undo(self) -> None:
        self.panel.doc.save_gold(self.frame, self.state)


class PosePanel(QWidget):
    """Sliders and spin boxes over the DOFs of the shown pose, and the gold-pose buttons.

    Signals
    -------
    needs_file(str)     the project has no file yet, which the named action needs (say, to
                        store gold poses): the window offers Save As, then calls the action again
                        (:meth:`save_gold`)
    """

    needs_file = Signal(str)

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        self.sliders: list[DofSlider] = []
        self.spins: list[DofSpinBox] = []
        self.selected: int | None = None
        self._body = None
        self._project = None
        self.undo_group = QUndoGroup(self)
        self._stacks: dict[int, QUndoStack] = {}
        outer = QVBoxLayout(self)
        outer.setContentsMargins(4, 4, 4, 0)
        # the weight, the messages and the buttons are pinned; only the DOF list scrolls
        self.weight_label = QLabel()
        self.gold_label = QLabel()
        self.message_label = QLabel()
        for label in (self.weight_label, self.gold_label, self.message_label):
            label.setWordWrap(True)
            label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
            outer.addWidget(label)
        self.message_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.message_label.hide()
        buttons = QGridLayout()
        buttons.setSpacing(3)
        self.save_button = self._button(
            "Save as gold",
            "Store the shown pose as this frame's gold pose (written to the file at once, alone)",
        )
        self.load_button = self._button("Load gold", "Show this frame's gold pose again (undoable)")
        self.delete_button = self._button("Delete gold", "Delete this frame's gold pose (undoable: Edit → Undo)")
        self.truth_button = self._button("From truth (IK)", "Pose from the truth joints by inverse kinematics")
        self.prev_button = self._button("From previous gold", "Copy the nearest gold pose before this frame")
        self.next_button = self._button("From next gold", "Copy the nearest gold pose after this frame")
        order = (
            self.save_button,
            self.load_button,
            self.delete_button,
            self.truth_button,
            self.prev_button,
            self.next_button,
        )
        for i, b in enumerate(order):
            buttons.addWidget(b, i // 2, i % 2)
        self.save_button.clicked.connect(lambda: self.save_gold())
        self.load_button.clicked.connect(lambda: self.load_gold())
        self.delete_button.clicked.connect(lambda: self.delete_gold())
        self.prev_button.clicked.connect(lambda: self.copy_gold(-1))
        self.next_button.clicked.connect(lambda: self.copy_gold(+1))
        self.truth_button.clicked.connect(lambda: self.from_truth())
        outer.addLayout(buttons)
        self.scroll = QScrollArea()
        self.scroll.setWidgetResizable(True)
        outer.addWidget(self.scroll, 1)
        document.project_changed.connect(self._on_project_changed)
        document.frame_changed.connect(self._on_frame)
        document.pose_changed.connect(self.refresh)
        document.gold_changed.connect(self._refresh_gold)
        document.edits_changed.connect(self._refresh_gold)
        self.rebuild()

    def _button(self, text: str, tip: str) -> QPushButton:
        b = QPushButton(text)
        b.setToolTip(tip)
        b.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)  # the dock may be narrow
        return b

    # -- undo history: one stack per frame -------------------------------------------
    @property
    def undo_stack(self) -> QUndoStack:
        """The current frame's undo history (the group's active stack)."""
        return self._stack(self.doc.frame)

    def _stack(self, frame: int) -> QUndoStack:
        stack = self._stacks.get(int(frame))
        if stack is None:
            stack = self._stacks[int(frame)] = QUndoStack(self)
            self.undo_group.addStack(stack)
        return stack

    def _activate(self, frame: int) -> None:
        """Make ``frame``'s stack the active one; stacks of other frames with no steps go."""
        for k in [k for k, s in self._stacks.items() if k != frame and s.count() == 0]:
            stack = self._stacks.pop(k)
            self.undo_group.removeStack(stack)
            stack.deleteLater()
        self.undo_group.setActiveStack(self._stack(frame))

    def _clear_history(self) -> None:
        for stack in self._stacks.values():
            self.undo_group.removeStack(stack)
            stack.deleteLater()
        self._stacks = {}
        self._activate(self.doc.frame)

    # -- units -------------------------------------------------------------------
    def _scale(self, i: int) -> float:
        """Shown units per state unit of DOF ``i`` (degrees per radian, or 1 for metres)."""
        return 1.0 if _is_translation(self._body.dof_axis[i]) else 180.0 / math.pi

    def _steps(self, i: int) -> int:
        return TRANS_STEPS if _is_translation(self._body.dof_axis[i]) else ROT_STEPS

    def _unit(self, i: int) -> str:
        return " m" if _is_translation(self._body.dof_axis[i]) else "°"

    # -- building ------------------------------------------------------------------
    def rebuild(self) -> None:
        """Make the widgets for the document's body (a project was opened or the model changed).

        The undo histories are kept while the project is the same and its DOFs fit (a run shown
        with its own adapted model), and start afresh otherwise.
        """
        body = self.doc.body
        # the document keeps a project's edits while its copy in memory is the same (told by the gold
        # poses' dict, which a model change keeps): the histories follow the same rule
        gold = None if self.doc.project is None else self.doc.project.gold
        same = (
            gold is not None
            and gold is self._project
            and body is not None
            and self._body is not None
            and body.dof_names == self._body.dof_names
        )
        self._project = gold
        if not same:
            self._clear_history()
        self._body = body
        self.sliders, self.spins = [], []
        self.selected = None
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
                slider = DofSlider()
                slider.setRange(round(lo * steps), round(hi * steps))
                spin = DofSpinBox(lo, hi, bool(body.circular[i]), 3 if steps == TRANS_STEPS else 1, self._unit(i))
                spin.setSingleStep(0.01 if steps == TRANS_STEPS else 1.0)
                tip = f"{name}: {lo:.4g} … {hi:.4g}{self._unit(i).strip()}{' (wraps)' if body.circular[i] else ''}"
                spin.setToolTip(tip)
                slider.setToolTip(tip)
                slider.valueChanged.connect(lambda v, i=i: self._edit(i, v / self._steps(i)))
                spin.valueChanged.connect(lambda v, i=i: self._typed(i, v))
                row = grid.rowCount()
                grid.addWidget(QLabel(axis), row, 0)
                grid.addWidget(slider, row, 1)
                grid.addWidget(spin, row, 2)
                self.sliders.append(slider)
                self.spins.append(spin)
        lay.addStretch(1)
        old = self.scroll.takeWidget()
        if old is not None:
            old.deleteLater()
        self.scroll.setWidget(content)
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

    # -- messages --------------------------------------------------------------------
    def show_message(self, text: str, refused: bool = False) -> None:
        """Say ``text`` under the weight (in red for a refusal); an empty text hides the line."""
        self.message_label.setText(text)
        self.message_label.setStyleSheet(REFUSED_STYLE if refused else "")
        self.message_label.setVisible(bool(text))

    # -- editing -----------------------------------------------------------------------
    def dof_index(self, name: str) -> int:
        return self._body.dof_names.index(name)

    def set_dof(self, i: int, value: float) -> bool:
        """Set DOF ``i`` to ``value`` in shown units (degrees or metres), as typing it does: a value
        outside the limits is refused (``False``, the reason shown)."""
        return self._typed(i, value)

    def _typed(self, i: int, shown: float) -> bool:
        spin = self.spins[i]
        if not spin.within(shown):
            name, unit = self._body.dof_names[i], self._unit(i).strip()
            self.show_message(
                f"{name}: {shown:.4g}{unit} is outside {spin.lower:.4g}…{spin.upper:.4g}{unit}", refused=True
            )
            state = self.doc.state
            if state is not None:
                spin.show_value(state[i] * self._scale(i))
            return False
        self._edit(i, shown)
        return True

    def _edit(self, i: int, shown: float) -> None:
        state = self.doc.state
        if state is None or self._body is not self.doc.body:
            return
        if self.message_label.isVisible():
            self.show_message("")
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
        new = self.doc.body.clip(np.asarray(state, dtype=float))
        if np.array_equal(new, old):
            return
        cmd = _EditPose(self, old, new, -1)
        cmd.setText(text)
        self.undo_stack.push(cmd)

    def neighbour_gold(self, direction: int, frames: list[int] | None = None) -> int | None:
        """The nearest gold frame before (``-1``) or after (``+1``) the current frame (among ``frames``)."""
        k = self.doc.frame
        frames = [
            f for f in (self.doc.gold_frames if frames is None else frames) if (f < k if direction < 0 else f > k)
        ]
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
        """Show the truth's pose by inverse kinematics, as one undoable step."""
        state = self.doc.truth_state() if self.doc.state is not None else None
        if state is None:
            return False
        self.apply_state(state, "pose from truth")
        return True

    # -- gold poses ----------------------------------------------------------------------
    def save_gold(self) -> bool:
        """Store the shown pose as this frame's gold pose (written to the project file alone).

        An untitled project emits :attr:`needs_file` instead (call again after Save As).
        """
        doc = self.doc
        if doc.project is None or doc.state is None:
            return False
        if doc.untitled:
            self.needs_file.emit("store gold poses")
            self.show_message("The project has no file yet: save it to store gold poses.", refused=True)
            return False
        if not doc.save_gold():
            self.show_message(doc.last_error or "The gold pose was not stored.", refused=True)
            return False
        self.show_message(f"Stored the gold pose of frame {doc.frame} in {doc.path.name}.")
        return True

    def load_gold(self) -> bool:
        """Show this frame's gold pose (an undoable step over unsaved edits); ``False`` if it has none."""
        state = self.doc.gold_state(self.doc.frame)
        if state is None or self.doc.body is None or state.shape != (self.doc.body.n_dofs,):
            return False
        self.apply_state(state, f"load gold pose of frame {self.doc.frame}")
        return True

    def show_gold(self, frame: int) -> bool:
        """Go to ``frame`` and show its gold pose (see :meth:`load_gold`)."""
        if self.doc.gold_state(frame) is None:
            return False
        self.doc.set_frame(frame)
        return self.load_gold()

    def delete_gold(self, frame: int | None = None) -> bool:
        """Delete the gold pose of ``frame`` (default: this one) as an undoable step of that frame's history."""
        k = self.doc.frame if frame is None else int(frame)
        state = self.doc.gold_state(k)
        if state is None:
            return False
        self._stack(k).push(_DeleteGold(self, k, state))
        if k in self.doc.gold_frames:  # refused: the error says why
            self.show_message(self.doc.last_error or "The gold pose was not deleted.", refused=True)
            return False
        where = "" if k == self.doc.frame else f" (at frame {k})"
        self.show_message(f"Deleted the gold pose of frame {k}; Edit → Undo{where} brings it back.")
        return True

    # -- following the document --------------------------------------------------------
    def _on_frame(self, k: int) -> None:
        self._activate(k)
        if self.message_label.isVisible():
            self.show_message("")
        self._refresh_gold()

    def refresh(self) -> None:
        """Show the document's pose in the widgets (signals blocked: no feedback)."""
        if self.doc.body is not self._body:
            if not self._same_dofs(self.doc.body):
                self.rebuild()
                return
            self._body = self.doc.body  # e.g. a run's adapted model: the same DOFs and limits, the widgets fit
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
        if (state is None) == self.save_button.isEnabled():  # a pose came or went
            self._refresh_gold()

    def _on_project_changed(self) -> None:
        """Another project, or the same project's model changed (a run shown with its adapted model):
        the widgets are made again only when the DOFs differ."""
        if self.doc.body is not self._body and self._same_dofs(self.doc.body):
            self._body = self.doc.body
            self.refresh()
            self._refresh_gold()
            return
        self.rebuild()

    def _same_dofs(self, body) -> bool:
        """Whether ``body`` has the shown widgets' DOFs, limits and wrapping (of the same project): then
        the widgets stay and only their values change (a rebuild takes a few hundred ms)."""
        old = self._body
        project_gold = None if self.doc.project is None else self.doc.project.gold
        return (
            body is not None
            and old is not None
            and project_gold is self._project
            and body.dof_names == old.dof_names
            and np.array_equal(body.lower, old.lower)
            and np.array_equal(body.upper, old.upper)
            and np.array_equal(body.circular, old.circular)
            and np.array_equal(body.dof_axis, old.dof_axis)
        )

    def _refresh_gold(self) -> None:
        doc = self.doc
        has = doc.project is not None and doc.state is not None
        frames = doc.gold_frames
        here = has and doc.frame in frames
        edited = doc.edited_frames if has else []
        text = "" if not has else f"gold poses: {len(frames)}" + ("  (this frame has one)" if here else "")
        if edited:
            text += f"; unsaved edits at frame{'s' if len(edited) > 1 else ''} " + ", ".join(map(str, edited[:8]))
            text += ", …" if len(edited) > 8 else ""
        self.gold_label.setText(text)
        self.save_button.setEnabled(has)
        self.load_button.setEnabled(here)
        self.delete_button.setEnabled(here)
        self.prev_button.setEnabled(has and self.neighbour_gold(-1, frames) is not None)
        self.next_button.setEnabled(has and self.neighbour_gold(+1, frames) is not None)
        self.truth_button.setEnabled(has and doc.truth_joints() is not None)
