"""Starting the workbench: ``main(argv)`` and :func:`run_gui`.

``main(["gui", PROJECT, "--frame", K, "--screenshot", FILE])`` (the leading
``"gui"`` is optional) opens the project at frame ``K``; with ``--screenshot``
it renders the window, writes the PNG and returns without entering the event
loop. Without a project it opens the last project of the previous session.
``WOMBAT_SETTINGS=FILE.ini`` keeps the settings in that file instead of the
user's.
"""

from __future__ import annotations

import argparse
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


def run_gui(project=None, frame=None, screenshot=None, settings=None, dialogs=None) -> int:
    """Open the workbench on ``project`` at ``frame``.

    With ``screenshot`` the window is rendered offscreen-capable, the PNG written,
    the window closed, and the function returns (0, or 1 when the project or the
    PNG failed) with no event loop left running. Otherwise it runs the event loop
    until the window closes.
    """
    app = _app()
    from wombat_gui.main_window import MainWindow

    window = MainWindow(settings=settings if settings is not None else make_settings(), dialogs=dialogs)
    errors: list[str] = []
    if screenshot is not None:
        from wombat_gui.dialogs import Dialogs, quiet

        window.dialogs = quiet(Dialogs, errors)     # no modal boxes in a batch run: errors go to stderr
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


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="wombat gui", description="The wombat workbench.")
    parser.add_argument("project", nargs="?",
                        help="project file (.wombat.json) to open, or a folder holding one")
    parser.add_argument("--frame", type=int, help="frame to show")
    parser.add_argument("--screenshot", metavar="FILE.png", help="write a screenshot of the window and exit")
    parser.add_argument("--settings", metavar="FILE.ini", help="keep the settings in this file")
    argv = list(argv)
    if argv and argv[0] == "gui":
        argv = argv[1:]
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.project is not None:
        from core.errors import WombatError
        from core.project import find_project_file

        try:
            args.project = str(find_project_file(args.project))
        except WombatError as exc:
            print(f"wombat gui: {exc}", file=sys.stderr)
            return 1
    settings = make_settings(args.settings) if args.settings else None
    return run_gui(args.project, args.frame, args.screenshot, settings=settings)


if __name__ == "__main__":
    sys.exit(main())
