"""Starting the workbench: :func:`run_gui`, and ``main(argv)``.

``main(["gui", PROJECT, "--frame", K, "--screenshot", FILE])`` (the leading
``"gui"`` is optional) is ``wombat gui PROJECT --frame K --screenshot FILE``:
it opens the project at frame ``K``; with ``--screenshot`` it renders the
window, writes the PNG and returns without entering the event loop. Without a
project it opens the last project of the previous session, else the bundled
demo. ``WOMBAT_SETTINGS=FILE.ini`` (or ``--settings FILE.ini``) keeps the
settings in that file instead of the user's.
"""

from __future__ import annotations

import os
import sys


def _app():
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance()
    if app is None:
        app = QApplication(["wombat"])
        app.setOrganizationName("wombat")
        app.setApplicationName("workbench")
    return app


def make_settings(path=None):
    """The settings store: the ini file ``path`` (or ``$WOMBAT_SETTINGS``), else the user's."""
    from PySide6.QtCore import QSettings

    from wombat_gui.main_window import default_settings

    path = path or os.environ.get("WOMBAT_SETTINGS")
    return QSettings(str(path), QSettings.Format.IniFormat) if path else default_settings()


def run_gui(project=None, frame=None, screenshot=None, settings=None, dialogs=None, size=None) -> int:
    """Open the workbench on ``project`` at ``frame``.

    With ``screenshot`` the window is rendered offscreen-capable, the PNG written,
    the window closed, and the function returns (0, or 1 when the project or the
    PNG failed) with no event loop left running. Otherwise it runs the event loop
    until the window closes. ``size`` ``(w, h)`` lays the window out as on a screen of that size
    (a screenshot at 1366 x 768 shows what a laptop shows).
    """
    app = _app()
    from wombat_gui.main_window import MainWindow

    window = MainWindow(settings=settings if settings is not None else make_settings(), dialogs=dialogs)
    if size is not None:
        window.fit_screen(*size)
    errors: list[str] = []
    if screenshot is not None:
        from wombat_gui.dialogs import Dialogs, quiet

        window.dialogs = quiet(Dialogs, errors)  # no modal boxes in a batch run: errors go to stderr
    target = project if project is not None else (window.last_project() if screenshot is None else None)
    ok = True
    if target is not None:
        ok = window.open_project(target)
        if ok and frame is not None:
            window.doc.set_frame(int(frame))
    window.show()
    app.processEvents()
    if screenshot is None:
        if target is not None and not ok and project is None:
            window.statusBar().showMessage("could not reopen the last project", 10000)
        return int(app.exec())
    from wombat_gui.dialogs import screenshot_and_close

    return screenshot_and_close(app, window, window.view.reset_view, screenshot, errors, "wombat gui", ok)


def main(argv=None) -> int:
    """``python -m wombat_gui.app [gui] [PROJECT] [options]``: the same as ``wombat gui [PROJECT] [options]``,
    parsed by the one command line (:func:`wombat_gui.launcher.main`)."""
    from wombat_gui.launcher import main as wombat

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["gui"]:
        argv = argv[1:]
    return wombat(["gui", *argv])


if __name__ == "__main__":
    sys.exit(main())
