"""Help > About (wombat_gui.help.about_html): wombat's version and the versions of the libraries it runs on."""

from __future__ import annotations

import html
import platform
from importlib import metadata

import cv2
import h5py
import numba
import numpy as np
import pyqtgraph
import PySide6
import scipy
from PySide6.QtCore import qVersion
from vtkmodules.vtkCommonCore import vtkVersion

from wombat_gui.help import about_html, library_versions


def test_library_versions_are_the_running_ones():
    assert library_versions() == [
        ("Python", platform.python_version()),
        ("numpy", np.__version__),
        ("numba", numba.__version__),
        ("scipy", scipy.__version__),
        ("h5py", h5py.__version__),
        ("OpenCV", cv2.__version__),
        ("PySide6", PySide6.__version__),
        ("Qt", qVersion()),
        ("VTK", vtkVersion.GetVTKVersion()),
        ("pyqtgraph", pyqtgraph.__version__),
    ]


def test_about_names_wombat_and_every_library():
    page = about_html()
    assert f"<h3>wombat {metadata.version('wombat')}</h3>" in page
    for name, version in library_versions():
        assert f"<td>{html.escape(name)}&nbsp;&nbsp;</td><td>{html.escape(version)}</td>" in page
    assert "MIT" in page
