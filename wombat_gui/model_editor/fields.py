"""Input fields of the model editor that commit one value and can show a refusal.

A field never keeps a value of its own: it emits ``committed(value)`` when the
user finishes an entry (Enter, leaving the field, an arrow step), the panel
sends it through the session, and the panel then sets the field back from the
draft. A refused entry marks the field red with the reason as its tooltip,
until the next accepted edit clears every mark.

Undo and redo belong to the window, not to a field: the fields leave the
window's Undo/Redo keys (:data:`UNDO_KEYS`, :data:`REDO_KEYS`) to its Edit
menu, so Ctrl+Z undoes the last edit of the model wherever the focus is. One
exception: a field with an unfinished entry (typed, not yet committed with
Enter or by leaving the field) takes the first Ctrl+Z itself and drops that
entry, showing the model's value again; the next Ctrl+Z undoes the model's
last step. A redo key drops an unfinished entry and redoes the model's next step.
"""

from __future__ import annotations

import math

from PySide6.QtCore import QEvent, Qt, Signal
from PySide6.QtGui import QKeySequence
from PySide6.QtWidgets import QDoubleSpinBox, QLabel, QLineEdit

REFUSED_STYLE = "border: 1px solid #d33; background: #4a2020;"

#: the editor window's Undo and Redo keys (its Edit menu binds them; the fields leave them to it)
UNDO_KEYS = ("Ctrl+Z",)
REDO_KEYS = ("Ctrl+Shift+Z", "Ctrl+Y")


def _key_of(event) -> str:
    """``"undo"``, ``"redo"`` or ``""``: what the window's keys make of a key event."""
    combo = QKeySequence(event.keyCombination())
    if any(combo == QKeySequence(k) for k in UNDO_KEYS):
        return "undo"
    if any(combo == QKeySequence(k) for k in REDO_KEYS):
        return "redo"
    return ""


class _Refusable:
    """Mixin: ``mark_refused(reason)`` and ``clear_mark()``; the window's Undo/Redo keys (see the module)."""

    refused_reason: str | None = None

    def has_unfinished_entry(self) -> bool:
        """True while the field shows typed text that is not the model's value."""
        return False

    def drop_entry(self) -> None:
        """Show the model's value again, forgetting what was typed."""

    def event(self, event) -> bool:
        if event.type() == QEvent.Type.ShortcutOverride:
            key = _key_of(event)
            if key == "undo" and self.has_unfinished_entry():
                event.accept()  # the key press comes to the field: it drops the entry (keyPressEvent)
                return True
            if key:
                if self.has_unfinished_entry():
                    self.drop_entry()
                event.ignore()  # not the field's key: the window's shortcut fires
                return False
        return super().event(event)

    def keyPressEvent(self, event) -> None:
        if _key_of(event) == "undo":
            self.drop_entry()
            event.accept()
            return
        super().keyPressEvent(event)

    def mark_refused(self, reason: str) -> None:
        self.refused_reason = reason
        self.setStyleSheet(REFUSED_STYLE)
        self.setToolTip(f"Refused: {reason}")

    def clear_mark(self) -> None:
        if self.refused_reason is not None:
            self.refused_reason = None
            self.setStyleSheet("")
            self.setToolTip(self._tip)


class NumberField(_Refusable, QDoubleSpinBox):
    """A number in shown units (metres or degrees); ``committed(float)`` on a finished entry.

    The range is wide on purpose (a negative radius can be typed): the edit
    layer, not the widget, decides what is valid, and says why.
    """

    committed = Signal(float)

    def __init__(self, unit: str = "m", tip: str = "", parent=None):
        super().__init__(parent)
        self._tip = tip
        self.setToolTip(tip)
        degrees = unit == "deg"
        self.setDecimals(3 if degrees else 4)
        self.setRange(-100000.0, 100000.0)
        self.setSingleStep(1.0 if degrees else 0.005)
        self.setSuffix("°" if degrees else " m")
        self.setKeyboardTracking(False)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.setAccelerated(True)
        self.setMinimumWidth(86)
        self.valueChanged.connect(self.committed.emit)

    def show_value(self, value: float) -> None:
        """Show ``value`` without committing it."""
        self.blockSignals(True)
        self.setValue(float(value) if math.isfinite(value) else 0.0)
        self.blockSignals(False)

    def has_unfinished_entry(self) -> bool:
        return self.cleanText() != self.textFromValue(self.value())

    def drop_entry(self) -> None:
        self.show_value(self.value())

    def enter(self, value: float) -> None:
        """Type ``value`` as a user would and press Enter (scripts and tests)."""
        self.blockSignals(True)
        self.lineEdit().setText(self.textFromValue(value))
        self.interpretText()
        self.blockSignals(False)
        self.committed.emit(self.value())

    def wheelEvent(self, event) -> None:  # scrolling the panel must not change values in passing
        if self.hasFocus():
            super().wheelEvent(event)
        else:
            event.ignore()


class NameField(_Refusable, QLineEdit):
    """A name; ``committed(str)`` when editing finished with a changed text."""

    committed = Signal(str)

    def __init__(self, tip: str = "", parent=None):
        super().__init__(parent)
        self._tip = tip
        self.setToolTip(tip)
        self._shown = ""
        self.editingFinished.connect(self._finish)

    def show_text(self, text: str) -> None:
        self._shown = text
        self.blockSignals(True)
        self.setText(text)
        self.blockSignals(False)

    def has_unfinished_entry(self) -> bool:
        return self.text() != self._shown

    def drop_entry(self) -> None:
        self.show_text(self._shown)

    def _finish(self) -> None:
        if self.text() != self._shown:
            self.committed.emit(self.text())

    def enter(self, text: str) -> None:
        """Type ``text`` and press Enter (scripts and tests)."""
        self.setText(text)
        self._finish()


def message_label() -> QLabel:
    """The panel's line that says why the last edit was refused."""
    label = QLabel()
    label.setWordWrap(True)
    label.setStyleSheet("color: #f66;")
    label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
    return label
