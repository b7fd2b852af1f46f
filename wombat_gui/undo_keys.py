"""Undo and Redo keys that reach a window's Edit menu from any of its number fields.

A spin box takes Ctrl+Z for undoing its own typing, so a window's Undo shortcut never fired while one
had the focus. :class:`UndoKeysToWindow` fixes that for every spin box of one window at once (the
workbench's DOF fields, the timeline's and the Filter tab's boxes), without a subclass per field.
"""

from __future__ import annotations

from PySide6.QtCore import QEvent, QObject
from PySide6.QtGui import QKeySequence
from PySide6.QtWidgets import QAbstractSpinBox, QApplication


class UndoKeysToWindow(QObject):
    """Lets Undo and Redo reach a window's Edit menu while a number field of that window has the focus.

    A spin box takes Ctrl+Z for undoing its own typing (it accepts the shortcut-override event), so
    the window's Undo never fired from one. Filtering that event out for number fields — whose typing
    is one value, put back by the Edit menu's Undo as well — lets the window's shortcut fire. Text
    fields keep their own text undo.
    """

    KEYS = (QKeySequence.StandardKey.Undo, QKeySequence.StandardKey.Redo)

    def __init__(self, window):
        super().__init__(window)
        self._window = window
        QApplication.instance().installEventFilter(self)

    def eventFilter(self, obj, event) -> bool:
        if (
            event.type() == QEvent.Type.ShortcutOverride
            and isinstance(obj, QAbstractSpinBox)
            and obj.window() is self._window
            and any(event.matches(k) for k in self.KEYS)
        ):
            return True  # not accepted by the field: the window's shortcut fires
        return False
