"""The model editor: build a body model's scene graph and save it as XML.

``wombat model-editor [FILE]`` opens it as its own window; the workbench opens
it with :func:`open_model_editor` and listens to
:attr:`ModelEditorWindow.model_saved`; it tells the editor which file is the
project's model and which DOFs the project needs
(:meth:`ModelEditorWindow.set_project_model`), and the editor never writes
that file with a model of other DOFs.

Modules: :mod:`.session` (the draft, selection, file and undo stack; no
widgets), :mod:`.commands` (the undo step), :mod:`.tree` (scene graph),
:mod:`.panels` and :mod:`.shape_panel` (properties), :mod:`.fields` (input
fields that show refusals), :mod:`.preview` and :mod:`.preview_scene` (3-D
preview), :mod:`.dialogs` (the injectable questions), :mod:`.window`.
The editing itself is headless: :mod:`core.model.edit`.
"""

from __future__ import annotations


from wombat_gui.model_editor.dialogs import EditorDialogs
from wombat_gui.model_editor.window import ModelEditorWindow

__all__ = ["ModelEditorWindow", "EditorDialogs", "open_model_editor", "run_model_editor"]


def open_model_editor(parent=None, path=None, dialogs: EditorDialogs | None = None) -> ModelEditorWindow:
    """Open (and show) a model editor window, on the model file ``path`` if given.

    Parameters
    ----------
    parent : QWidget, optional
        The window stays above ``parent`` but is a window of its own.
    path : str or path-like, optional
        A model file to open; an invalid one is reported (file and line) and
        the editor starts with an empty model.
    dialogs : EditorDialogs, optional
        The questions asked of the user (tests pass a scripted stand-in).

    Returns
    -------
    ModelEditorWindow
        Connect to its ``model_saved(str)`` signal to pick up a saved model.
        The caller keeps the window (it is not deleted when closed).
    """
    window = ModelEditorWindow(parent, dialogs=dialogs)
    if path is not None:
        window.open_model(str(path))
    window.show()
    return window


def run_model_editor(path=None, screenshot=None, dialogs: EditorDialogs | None = None) -> int:
    """``wombat model-editor [FILE] [--screenshot PNG]``: the editor as an application.

    With ``screenshot`` the window is drawn, the PNG written and the window
    closed, with no event loop left running; returns 0, or 1 when the file or
    the PNG failed. Otherwise runs the event loop until the window closes.
    """
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance()
    if app is None:
        app = QApplication(["wombat model-editor"])
        app.setOrganizationName("wombat")
        app.setApplicationName("model-editor")
    errors: list[str] = []
    if screenshot is not None and dialogs is None:
        from wombat_gui.dialogs import quiet

        dialogs = quiet(EditorDialogs, errors)  # no modal boxes in a batch run: errors go to stderr
    window = ModelEditorWindow(dialogs=dialogs)
    ok = True
    if path is not None:
        ok = window.open_model(str(path))
        if ok and window.session.draft.root is not None:
            window.session.select(window.session.draft.root.name)
    window.show()
    app.processEvents()
    if screenshot is None:
        return int(app.exec())
    from wombat_gui.dialogs import screenshot_and_close

    return screenshot_and_close(app, window, window.preview.reset_view, screenshot, errors, "wombat model-editor", ok)
