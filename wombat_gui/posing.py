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

The *Assist* box proposes poses (:mod:`core.app.document.assist`, docs/annotation.md): *Fit to
volume* searches around the shown pose on the frame's voxels (one undoable step); *Propagate* tracks
on from it and *Interpolate* fills the frames between two gold poses, in a :class:`PoseWorker` thread
where it takes time (progress and Cancel), their poses one undoable step of proposals; *Accept*,
*Accept all* and *Discard* settle them. A proposal never goes over a gold pose or a hand edit.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import Qt, QThread, QTimer, Signal
from PySide6.QtGui import QUndoCommand, QUndoGroup, QUndoStack
from PySide6.QtWidgets import (
    QApplication,
    QCheckBox,
    QDoubleSpinBox,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QScrollArea,
    QSizePolicy,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from core.app.document.assist import FitOptions
from core.errors import WombatError

#: slider steps per unit: 0.1 degree for rotations, 1 mm for translations
ROT_STEPS, TRANS_STEPS = 10, 1000

#: how far past its limits a DOF's field takes a typed value (so that it can be refused, not clamped)
TYPED_REACH = 1.0e6

REFUSED_STYLE = "color: #f66;"


def _job_threads() -> int:
    """Threads for a propagation's kernels: all cores but one, which is left to the window."""
    import os

    return max(1, (os.cpu_count() or 2) - 1)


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


def _frames_text(frames) -> str:
    """``3-7, 9`` for frames 3, 4, 5, 6, 7 and 9."""
    frames, out, i = sorted(int(k) for k in frames), [], 0
    while i < len(frames):
        j = i
        while j + 1 < len(frames) and frames[j + 1] == frames[j] + 1:
            j += 1
        out.append(str(frames[i]) if i == j else f"{frames[i]}-{frames[j]}")
        i = j + 1
    return ", ".join(out)


class _Propose(QUndoCommand):
    """Poses offered for frames as proposals (:meth:`Document.propose`); undoing takes back those
    still untouched and puts back the proposals they replaced."""

    def __init__(self, panel, states: dict, text: str):
        super().__init__(text)
        self.panel, self.states = panel, {int(k): np.array(v) for k, v in states.items()}
        self.applied, self.replaced, self.kept = {}, {}, []

    def redo(self) -> None:
        self.applied, self.replaced, self.kept = self.panel.doc.propose(self.states)
        if not self.applied:
            self.setObsolete(True)  # every frame kept the user's pose: no step to undo

    def undo(self) -> None:
        self.panel.doc.withdraw(self.applied)
        if self.replaced:
            self.panel.doc.propose(self.replaced)


class _Accept(QUndoCommand):
    """Proposals stored as gold poses (:meth:`Document.accept`); undoing deletes those gold poses and
    proposes the poses again."""

    def __init__(self, panel, frames: list[int] | None, text: str):
        super().__init__(text)
        self.panel, self.frames, self.states = panel, frames, {}

    def redo(self) -> None:
        doc = self.panel.doc
        frames = doc.proposed_frames if self.frames is None else self.frames
        states = {k: doc.proposal(k) for k in frames if doc.is_proposed(k)}
        done = doc.accept(list(states))
        self.states = {k: states[k] for k in done}
        if not done:
            self.setObsolete(True)

    def undo(self) -> None:
        self.panel.doc.unaccept(self.states)


class _Discard(QUndoCommand):
    """Untouched proposals discarded; undoing proposes them again."""

    def __init__(self, panel, frames: list[int], text: str):
        super().__init__(text)
        self.panel, self.frames, self.states = panel, frames, {}

    def redo(self) -> None:
        doc = self.panel.doc
        self.states = {k: doc.proposal(k) for k in self.frames if doc.is_proposed(k)}
        if not doc.withdraw(self.states):
            self.setObsolete(True)

    def undo(self) -> None:
        self.panel.doc.propose(self.states)


class PoseWorker(QThread):
    """Runs one :class:`core.app.document.assist.PoseJob` (a propagation, fits of frames); touches no widget."""

    def __init__(self, job, parent=None):
        super().__init__(parent)
        self.job = job

    def run(self) -> None:
        self.job.execute()


class PosePanel(QWidget):
    """Sliders and spin boxes over the DOFs of the shown pose, and the gold-pose buttons.

    Signals
    -------
    needs_file(str)     the project has no file yet, which the named action needs (say, to
                        store gold poses): the window offers Save As, then calls :meth:`retry`
                        (which stores the gold pose, or accepts the proposals, again)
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
        outer.addWidget(self._make_assist())
        self.scroll = QScrollArea()
        self.scroll.setWidgetResizable(True)
        outer.addWidget(self.scroll, 1)
        document.project_changed.connect(self._on_project_changed)
        document.frame_changed.connect(self._on_frame)
        document.pose_changed.connect(self.refresh)
        document.gold_changed.connect(self._refresh_gold)
        document.edits_changed.connect(self._refresh_gold)
        document.project_changed.connect(self._project_went)
        self.rebuild()

    def _make_assist(self) -> QGroupBox:
        """The assisted annotation's controls: fit to the voxels, propagate, interpolate, the proposals."""
        box = QGroupBox("Assist")
        grid = QGridLayout(box)
        grid.setContentsMargins(4, 2, 4, 2)
        grid.setSpacing(3)
        self.fit_button = self._button(
            "Fit to volume", "Search around the shown pose for one that fits this frame's voxels better (Ctrl+F)"
        )
        self.fit_joint_check = QCheckBox("selected joint only")
        self.fit_joint_check.setToolTip(
            "Fit only the DOFs of the joint selected in the 3-D view (else all, trunk first)"
        )
        self.fit_joint_check.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)
        self.propagate_button = self._button(
            "Propagate", "Track on from the shown pose with the project's filter; the poses come as proposals"
        )
        self.propagate_spin = QSpinBox()
        self.propagate_spin.setRange(1, 10000)
        self.propagate_spin.setValue(10)
        self.propagate_spin.setSuffix(" frames")
        self.propagate_spin.setToolTip("How many frames Propagate tracks on (gold poses and hand edits are kept)")
        self.interpolate_button = self._button(
            "Interpolate", "Propose poses between the gold poses either side of this frame, per DOF"
        )
        self.interpolate_fit_check = QCheckBox("then fit each")
        self.interpolate_fit_check.setToolTip("Fit each interpolated pose to its frame's voxels")
        self.interpolate_fit_check.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)
        self.accept_button = self._button("Accept", "Store this frame's proposed pose as its gold pose (undoable)")
        self.accept_all_button = self._button("Accept all", "Store every proposed pose as its frame's gold pose")
        self.discard_button = self._button("Discard", "Forget the proposed poses not changed by hand")
        self.assist_cancel_button = self._button("Cancel", "Stop after the frame being worked on (its poses are kept)")
        self.assist_progress = QProgressBar()
        self.assist_progress.setTextVisible(True)
        self.assist_progress.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)
        self.assist_progress.hide()
        self.assist_cancel_button.hide()
        grid.addWidget(self.fit_button, 0, 0)
        grid.addWidget(self.fit_joint_check, 0, 1)
        grid.addWidget(self.propagate_button, 1, 0)
        grid.addWidget(self.propagate_spin, 1, 1)
        grid.addWidget(self.interpolate_button, 2, 0)
        grid.addWidget(self.interpolate_fit_check, 2, 1)
        row = QHBoxLayout()
        row.setSpacing(3)
        for b in (self.accept_button, self.accept_all_button, self.discard_button):
            row.addWidget(b)
        grid.addLayout(row, 3, 0, 1, 2)
        grid.addWidget(self.assist_progress, 4, 0)
        grid.addWidget(self.assist_cancel_button, 4, 1)
        self.fit_button.clicked.connect(lambda: self.fit_to_volume())
        self.propagate_button.clicked.connect(lambda: self.propagate())
        self.interpolate_button.clicked.connect(lambda: self.interpolate())
        self.accept_button.clicked.connect(lambda: self.accept())
        self.accept_all_button.clicked.connect(lambda: self.accept_all())
        self.discard_button.clicked.connect(lambda: self.discard_proposals())
        self.assist_cancel_button.clicked.connect(lambda: self.cancel_job())
        #: how Fit to volume searches (:class:`core.app.document.assist.FitOptions`)
        self.fit_options = FitOptions()
        self.worker: PoseWorker | None = None
        self._job_of = None  # the project copy (its gold dict) the job's poses are for
        self._poll = QTimer(self)
        self._poll.setInterval(100)
        self._poll.timeout.connect(self._show_progress)
        return box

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
        self._refresh_assist()
        return self.selected

    def selected_joint(self) -> str | None:
        """The joint of the selected DOF (:meth:`select_segment`), ``None`` without a selection."""
        if self.selected is None or self._body is None or self.selected >= self._body.n_dofs:
            return None
        return self._body.dof_names[self.selected].rsplit(".", 1)[0]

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

    # -- assisted annotation ------------------------------------------------------------
    @property
    def job_running(self) -> bool:
        """Whether a propagation (or fits of interpolated poses) is going."""
        return self.worker is not None

    def fit_to_volume(self, joint_only: bool | None = None, seed: int = 0) -> bool:
        """Fit the shown pose to this frame's voxels (:meth:`Document.fit_pose`) as one undoable step;
        ``joint_only`` (default: the check box) fits only the selected joint's DOFs. The message says the
        weight before and after; ``False`` when there is nothing to fit or nothing weighs more."""
        doc = self.doc
        if doc.state is None or doc.grid is None:
            return False
        joint = (
            self.selected_joint() if (self.fit_joint_check.isChecked() if joint_only is None else joint_only) else None
        )
        if joint_only and joint is None:
            self.show_message("Select a joint first (click a part in the 3-D view).", refused=True)
            return False
        QApplication.setOverrideCursor(Qt.CursorShape.WaitCursor)
        try:
            old = doc.state
            fit = doc.fit_pose(dofs=None if joint is None else [joint], seed=seed, options=self.fit_options)
        finally:
            QApplication.restoreOverrideCursor()
        if fit is None:
            return False
        what = f"{joint}'s DOFs" if joint is not None else "all DOFs"
        if fit.weight_after <= fit.weight_before:
            self.show_message(f"Fit to volume ({what}): nothing near weighs more than {fit.weight_before:.3f}.")
            return False
        cmd = _EditPose(self, old, fit.state, -1)
        cmd.setText("fit to volume")
        self.undo_stack.push(cmd)
        self.show_message(f"Fit to volume ({what}): weight {fit.weight_before:.3f} → {fit.weight_after:.3f}.")
        return True

    def propose(self, states: dict, text: str, kept=()) -> list[int]:
        """Offer ``states`` (frame -> pose) as proposals, one undoable step of this frame's history; says
        which frames kept the user's pose (and the frames ``kept`` already). Returns the frames proposed."""
        if not states:
            return []
        cmd = _Propose(self, states, text)
        self.undo_stack.push(cmd)
        frames, kept = sorted(cmd.applied), sorted({*cmd.kept, *kept})
        parts = []
        if frames:
            where = f"frame{'s' if len(frames) > 1 else ''} {_frames_text(frames)}"
            parts.append(f"{text[0].upper() + text[1:]}: proposed poses at {where} (Accept stores them).")
        if kept:
            parts.append(f"Kept your own pose at frame{'s' if len(kept) > 1 else ''} {_frames_text(kept)}.")
        self.show_message(" ".join(parts))
        return frames

    def propagate(self, count: int | None = None, direction: int = 1) -> bool:
        """Track on from the shown pose for ``count`` frames (default: the spin box) in a worker thread; the
        poses are proposed when it ends (:meth:`wait_job` in scripts and tests)."""
        doc = self.doc
        if self.job_running or doc.state is None:
            return False
        count = self.propagate_spin.value() if count is None else int(count)
        try:
            job = doc.propagation(count, direction, threads=_job_threads())
        except (WombatError, ValueError) as exc:  # refused: say why
            self.show_message(f"Cannot propagate: {exc}", refused=True)
            return False
        self._start_job(job, f"propagation from frame {doc.frame}")
        return True

    def interpolate(self, fit: bool | None = None) -> bool:
        """Propose poses between the gold poses either side of this frame (:meth:`Document.interpolation`),
        then, with ``fit`` (default: the check box), fitted to their frames in a worker thread."""
        doc = self.doc
        if self.job_running or doc.state is None:
            return False
        gap = doc.gold_gap()
        states = doc.interpolation()
        if gap is None or not states:
            self.show_message("Interpolate needs gold poses either side of this frame, frames between.", refused=True)
            return False
        text = f"interpolation of frames {gap[0]}-{gap[1]}"
        keep = doc.user_pose_frames()
        states = {k: q for k, q in states.items() if k not in keep}  # the user's poses need no fitting
        if not states:
            self.show_message(f"Every frame between {gap[0]} and {gap[1]} has a pose of yours already.")
            return False
        if self.interpolate_fit_check.isChecked() if fit is None else fit:
            self._start_job(doc.fit_frames(states, threads=_job_threads()), text + ", fitted")
            return True
        return bool(self.propose(states, text))

    def accept(self) -> bool:
        """Store this frame's proposed pose as its gold pose, one undoable step."""
        doc = self.doc
        if not doc.is_proposed(doc.frame):
            return False
        if doc.untitled:
            self._needs_file(self.accept)
            return False
        self.undo_stack.push(_Accept(self, [doc.frame], f"accept the proposed pose of frame {doc.frame}"))
        ok = doc.frame in doc.gold_frames
        stored = f"Stored the proposed pose of frame {doc.frame} as its gold pose."
        self.show_message(stored if ok else (doc.last_error or "The pose was not stored."), refused=not ok)
        return ok

    def accept_all(self) -> list[int]:
        """Store every proposed pose as its frame's gold pose, one undoable step of this frame's history."""
        doc = self.doc
        frames = doc.proposed_frames
        if not frames:
            return []
        if doc.untitled:
            self._needs_file(self.accept_all)
            return []
        self.undo_stack.push(_Accept(self, None, f"accept {len(frames)} proposed poses"))
        done = [k for k in frames if k in doc.gold_frames]
        self.show_message(f"Stored the proposed poses of frames {_frames_text(done)} as gold poses.")
        return done

    def discard_proposals(self) -> list[int]:
        """Forget every untouched proposal, one undoable step; hand edits stay."""
        frames = self.doc.proposed_frames
        if not frames:
            return []
        self.undo_stack.push(_Discard(self, frames, f"discard {len(frames)} proposed poses"))
        self.show_message(f"Discarded the proposed poses of frames {_frames_text(frames)}.")
        return frames

    def cancel_job(self) -> bool:
        """Stop the propagation (or the fits) after the frame it is on; the poses made are proposed."""
        if self.worker is None:
            return False
        self.worker.job.cancel()
        self.assist_cancel_button.setEnabled(False)
        return True

    def wait_job(self, ms: int = 600_000) -> bool:
        """Block until the job ends and its poses are proposed (scripts); ``True`` when it has."""
        if self.worker is None:
            return True
        if not self.worker.wait(ms):
            return False
        self._job_ended()
        return True

    def shutdown(self) -> None:
        """Cancel a job going and wait for it (closing the window); its poses are dropped."""
        if self.worker is not None:
            self.worker.job.cancel()
            self.worker.wait()
            self._job_of = None
            self._job_ended()

    def _start_job(self, job, text: str) -> None:
        self._job_text = text
        self._job_of = None if self.doc.project is None else self.doc.project.gold
        self.worker = PoseWorker(job, self)
        self.worker.finished.connect(self._job_ended)
        self.assist_progress.setRange(0, max(1, job.total))
        self.assist_progress.setValue(0)
        self.assist_progress.setFormat(f"{job.kind} %v/%m")
        self.assist_progress.show()
        self.assist_cancel_button.show()
        self.assist_cancel_button.setEnabled(True)
        self._refresh_assist()
        self.worker.start()
        self._poll.start()

    def _show_progress(self) -> None:
        if self.worker is not None:
            self.assist_progress.setValue(self.worker.job.done)

    def _job_ended(self) -> None:
        """The worker ended (its signal, or :meth:`wait_job`): propose what it made, once."""
        worker = self.worker
        if worker is None or worker.isRunning():
            return
        self.worker = None
        self._poll.stop()
        self.assist_progress.hide()
        self.assist_cancel_button.hide()
        job = worker.job
        worker.deleteLater()
        poses = job.snapshot()
        same = self.doc.project is not None and self.doc.project.gold is self._job_of
        if job.status == "failed":
            self.show_message(f"The {job.kind} failed: {job.error}", refused=True)
        elif same and poses:
            text = self._job_text + (" (cancelled)" if job.status == "cancelled" else "")
            self.propose(poses, text, kept=getattr(job, "anchored", ()))
        elif same:
            self.show_message(f"The {job.kind} made no poses.")
        self._refresh_assist()

    def _project_went(self) -> None:
        """Another project (or the same one's model): a job going is for the old one."""
        if self.worker is not None and (self.doc.project is None or self.doc.project.gold is not self._job_of):
            self.worker.job.cancel()

    def _refresh_assist(self) -> None:
        doc = self.doc
        has = doc.project is not None and doc.state is not None
        idle = has and self.worker is None
        proposed = doc.proposed_frames if has else []
        joint = self.selected_joint()
        self.fit_button.setEnabled(has and doc.grid is not None)
        self.fit_joint_check.setEnabled(joint is not None)
        self.fit_joint_check.setText(f"{joint} only" if joint is not None else "selected joint only")
        self.propagate_button.setEnabled(idle)
        self.interpolate_button.setEnabled(idle and doc.gold_gap() is not None)
        self.accept_button.setEnabled(has and doc.frame in proposed)
        self.accept_all_button.setEnabled(bool(proposed))
        self.discard_button.setEnabled(bool(proposed))

    def _needs_file(self, action) -> None:
        """The project has no file to store gold poses in: ask the window (:attr:`needs_file`), which
        calls :meth:`retry` after Save As to do ``action`` then."""
        self._retry = action
        self.show_message("The project has no file yet: save it to store gold poses.", refused=True)
        self.needs_file.emit("store gold poses")

    def retry(self):
        """Do again what waited for the project's file (:attr:`needs_file`): storing the gold pose, or
        accepting the proposals."""
        action, self._retry = getattr(self, "_retry", None) or self.save_gold, None
        return action()

    # -- gold poses ----------------------------------------------------------------------
    def save_gold(self) -> bool:
        """Store the shown pose as this frame's gold pose (written to the project file alone).

        An untitled project emits :attr:`needs_file` instead (call again after Save As).
        """
        doc = self.doc
        if doc.project is None or doc.state is None:
            return False
        if doc.untitled:
            self._needs_file(self.save_gold)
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
        proposed = doc.proposed_frames if has else []
        edited = [k for k in doc.edited_frames if k not in set(proposed)] if has else []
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
        if proposed:
            text += f"; proposed poses at frame{'s' if len(proposed) > 1 else ''} {_frames_text(proposed)}"
            self.gold_label.setText(text)
        self._refresh_assist()
