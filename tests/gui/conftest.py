"""Fixtures of the workbench tests: the window, its settings and scripted dialogs (the walk scene
and its projects are the suite's, in tests/conftest.py).

Qt runs offscreen and VTK through OSMesa; the settings go to an ini file in a
temporary folder, never to the user's.
"""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
os.environ.pop("DISPLAY", None)


@pytest.fixture
def settings(tmp_path):
    """The window's settings in an ini file of the test's own (never the user's)."""
    from PySide6.QtCore import QSettings

    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


@pytest.fixture
def dialogs(request):
    """The window's dialogs: scripted (an unexpected question fails), or quiet (every question answered
    *discard*) in a module that sets ``QUIET_DIALOGS = True``."""
    from scripted_dialogs import QuietDialogs, ScriptedDialogs

    return QuietDialogs() if getattr(request.module, "QUIET_DIALOGS", False) else ScriptedDialogs()


@pytest.fixture
def window(qtbot, settings, dialogs):
    """The workbench window, shown offscreen at 1000 x 700; closed without questions afterwards."""
    from wombat_gui.main_window import MainWindow

    w = MainWindow(settings=settings, dialogs=dialogs)

    def quietly(window) -> None:  # pytest-qt closes it before this fixture's teardown: never ask then
        window.filter_panel.shutdown()
        window.doc.discard_changes()

    qtbot.addWidget(w, before_close_func=quietly)
    w.resize(1000, 700)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.filter_panel.shutdown()
    w.doc.discard_changes()  # never ask on teardown
    w.close()
