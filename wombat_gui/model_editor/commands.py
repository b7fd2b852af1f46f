"""The model editor's undo command: one step from one draft to another.

Drafts are immutable values, so a step just keeps the draft before and after
(and the selection before and after); undo shows the first, redo the second.
Consecutive steps that edit the same field (same ``merge`` key) merge into one.
"""

from __future__ import annotations

from PySide6.QtGui import QUndoCommand

_MERGE_IDS: dict[str, int] = {}


def _merge_id(key: str | None) -> int:
    if key is None:
        return -1
    return _MERGE_IDS.setdefault(key, 1000 + len(_MERGE_IDS))


class EditCommand(QUndoCommand):
    """``session`` goes from draft ``before`` to ``after`` (selection ``sel_before`` -> ``sel_after``)."""

    def __init__(self, session, text: str, before, after, sel_before, sel_after, merge: str | None = None):
        super().__init__(text)
        self.session = session
        self.before, self.after = before, after
        self.sel_before, self.sel_after = sel_before, sel_after
        self._id = _merge_id(merge)

    def id(self) -> int:
        return self._id

    def mergeWith(self, other) -> bool:
        if other.id() != self._id or self._id < 0:
            return False
        self.after, self.sel_after = other.after, other.sel_after
        if self.after == self.before:  # stepped back to where it started: no step at all
            self.setObsolete(True)
        return True

    def redo(self) -> None:
        self.session.apply(self.after, self.sel_after)

    def undo(self) -> None:
        self.session.apply(self.before, self.sel_before)
