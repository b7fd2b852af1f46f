"""The model editor's state: the current draft, the selection, the file, the undo stack.

:class:`EditorSession` holds the one :class:`~core.model.edit.Draft` being edited;
widgets hold none. An edit is a call of a :class:`Draft` method through
:meth:`EditorSession.edit`: if the method refuses (``ModelError``) the draft stays
as it was and :attr:`EditorSession.refused` carries the reason; otherwise the old
and the new draft go onto the :class:`QUndoStack` as one command (successive
edits of one field merge into one step, so a spin box's arrow steps undo at once).
Every change of the draft is announced by ``draft_changed``; widgets refresh from it.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoStack

from core.errors import ModelError
from core.model.body import Body
from core.model.edit import Draft
from core.model.xml import load_body, save_body
from wombat_gui.model_editor.commands import EditCommand


#: the suffix of the files :meth:`EditorSession.open` reads as runs (tracking results) rather than models
RUN_SUFFIX = ".npz"


def is_run_file(path) -> bool:
    """Whether ``path`` names a run (a tracking result, ``.npz``) rather than a model file."""
    return str(path).lower().endswith(RUN_SUFFIX)


class EditorSession(QObject):
    """The draft being edited and everything about it that is not a widget.

    Signals
    -------
    draft_changed()
        The draft is another one (an edit, undo/redo, new or open).
    selection_changed(str)
        The selected segment's name ("" for none).
    refused(str)
        An edit was refused; the reason. The draft is unchanged.
    accepted()
        An edit went through (fields clear their refusal marks).
    dirty_changed(bool), path_changed(str)
    """

    draft_changed = Signal()
    selection_changed = Signal(str)
    refused = Signal(str)
    accepted = Signal()
    dirty_changed = Signal(bool)
    path_changed = Signal(str)

    def __init__(self, parent=None):
        super().__init__(parent)
        self._draft = Draft()
        self._selected: str | None = None
        self.path: str | None = None
        #: the run (a result ``.npz``) whose model is shown, while it has no model file of its own
        self.origin: str | None = None
        self.last_refusal = ""
        self.undo_stack = QUndoStack(self)
        # a method of this object, not a lambda: Qt drops the connection when the session is destroyed, before
        # its undo stack (a child) is, whose clearing would otherwise emit into a deleted signal source
        self.undo_stack.cleanChanged.connect(self._on_clean_changed)

    def _on_clean_changed(self, clean: bool) -> None:
        self.dirty_changed.emit(not clean)

    # -- reading -------------------------------------------------------------------
    @property
    def draft(self) -> Draft:
        return self._draft

    @property
    def selected(self) -> str | None:
        """The selected segment's name, or None."""
        return self._selected

    @property
    def dirty(self) -> bool:
        return not self.undo_stack.isClean()

    @property
    def title(self) -> str:
        if self.path:
            return Path(self.path).name
        return f"untitled (the model of the run {Path(self.origin).name})" if self.origin else "untitled"

    def body(self) -> Body | None:
        """The draft as a body, or None while it is empty."""
        return None if self._draft.is_empty else self._draft.to_body()

    # -- selection -----------------------------------------------------------------
    def select(self, name: str | None) -> None:
        if name is not None and name not in self._draft:
            name = None
        if name != self._selected:
            self._selected = name
            self.selection_changed.emit(name or "")

    # -- editing -------------------------------------------------------------------
    def edit(
        self, text: str, method: str, *args, merge: str | None = None, select: str | None = None, **kwargs
    ) -> bool:
        """Apply ``Draft.<method>(*args, **kwargs)`` as one undoable step.

        Parameters
        ----------
        text : str
            The step's name in the undo history ("rename thigh_l").
        method : str
            A :class:`Draft` method that returns the edited draft.
        merge : str, optional
            A key of the field edited; consecutive steps with the same key merge.
        select : str, optional
            The segment to select after the step (default: keep the selection).

        Returns
        -------
        bool
            False when the edit was refused (then ``refused`` was emitted and
            nothing changed).
        """
        try:
            new = getattr(self._draft, method)(*args, **kwargs)
        except ModelError as exc:
            self.last_refusal = str(exc)
            self.refused.emit(self.last_refusal)
            return False
        self.accepted.emit()
        if new == self._draft:
            return True
        after = select if select is not None else self._selected
        self.undo_stack.push(EditCommand(self, text, self._draft, new, self._selected, after, merge))
        return True

    def apply(self, draft: Draft, selected: str | None) -> None:
        """Show ``draft`` (used by the undo commands; no step of its own)."""
        if selected is None or selected not in draft:
            selected = self._selected if self._selected in draft else (draft.root.name if draft.root else None)
        old = self._selected
        self._draft, self._selected = draft, selected  # both at once: listeners never see a stale name
        self.draft_changed.emit()
        if selected != old:
            self.selection_changed.emit(selected or "")

    # -- files ---------------------------------------------------------------------
    def new(self, draft: Draft | None = None) -> None:
        """Start over with ``draft`` (default: an empty model), no file, no history."""
        self.undo_stack.clear()
        self.origin = None
        self._set_path(None)
        self._selected = None
        self.apply(draft or Draft(), None)
        self.undo_stack.setClean()

    def open(self, path) -> None:
        """Load a model file, or a run's model; on any problem ModelFileError (file, line) and nothing changes.

        A run (a result ``.npz``, :func:`is_run_file`) gives the model it tracked with (its
        ``meta["model_xml"]``: after an adaptation, the model calibrated to its subject), as a model
        without a file of its own (:attr:`origin` names the run): saving asks for one, the run is
        never written.
        """
        run = is_run_file(path)
        if run:
            from core.cli import model_of_run

            body = model_of_run(path)  # raises before anything is touched
        else:
            body = load_body(path)
        self.undo_stack.clear()
        self._selected = None
        self.origin = str(path) if run else None
        self._set_path(None if run else str(path))
        self.apply(Draft.from_body(body), None)
        self.undo_stack.setClean()

    def revert(self) -> None:
        """Back to the model as last saved or opened (the steps after it stay redoable), or to an empty model."""
        clean = self.undo_stack.cleanIndex()
        if clean >= 0:
            self.undo_stack.setIndex(clean)
            return
        if self.path is not None or self.origin is not None:
            try:
                self.open(self.path or self.origin)
                return
            except ModelError:
                pass
        self.new()

    def save(self, path=None) -> str:
        """Write the draft to ``path`` (default: its file); ModelError if it cannot be."""
        path = str(path or self.path or "")
        if not path:
            raise ModelError("the model has no file yet; choose one with Save as")
        if is_run_file(path):
            raise ModelError(f"{path}: a model is saved as a model file (.xml), never into a run")
        save_body(self._draft.to_body(), path)
        self.origin = None
        self._set_path(path)
        self.undo_stack.setClean()
        return path

    def _set_path(self, path: str | None) -> None:
        if path != self.path:
            self.path = path
            self.path_changed.emit(path or "")
