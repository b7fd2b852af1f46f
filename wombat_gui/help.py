"""The Help menu's pages: the keyboard shortcuts (read from the window's own menus), the legend of the 3-D
view's colours and marks, and About (versions, licence, where the method comes from)."""

from __future__ import annotations

import html

#: What the 3-D view draws, for the legend page when the view does not list its own entries.
DRAWN = (
    ("Voxels", "the occupied voxels of the frame (the visual hull), grey cubes or a surface"),
    ("Model", "the body model in the shown pose; colours: one per part, or by fit (Layers > Model colours)"),
    ("Evaluation points", "the model's 15 evaluation points (joints and end points) in the shown pose"),
    ("Truth joints", "the 15 joints of the truth (motion capture), where the project has truth"),
    ("Cameras", "the rig's cameras, each a small pyramid looking along its axis"),
    ("Floor", "the ground plane z = 0"),
)

#: Where the shown pose comes from, as the status bar says it.
SOURCES = (
    ("run NAME", "the frame's pose as the shown run tracked it"),
    ("gold", "the frame's gold pose, made by hand"),
    ("edited", "edited by hand and not saved as a gold pose yet"),
    ("truth (IK)", "fitted to the truth joints by inverse kinematics"),
    ("rest", "the model's rest pose (no run, gold pose or truth at this frame)"),
)


def _rows(rows) -> str:
    return "".join(f"<tr><td><b>{html.escape(a)}</b>&nbsp;&nbsp;</td><td>{html.escape(b)}</td></tr>" for a, b in rows)


def shortcut_rows(menubar) -> list[tuple[str, str, str]]:
    """``(menu, action, shortcut)`` for every action of ``menubar``'s menus that has a shortcut."""
    rows = []
    for menu_action in menubar.actions():
        menu = menu_action.menu()
        if menu is None:
            continue
        title = menu.title().replace("&", "")
        stack = [(title, a) for a in menu.actions()]
        while stack:
            where, action = stack.pop(0)
            sub = action.menu()
            if sub is not None:
                stack.extend((f"{where} > {sub.title().replace('&', '')}", a) for a in sub.actions())
                continue
            keys = action.shortcut().toString()
            if keys and action.text():
                rows.append((where, action.text().replace("&", ""), keys))
    return rows


def shortcuts_html(menubar, extra=()) -> str:
    """The shortcuts page: the menus' shortcuts, then ``extra`` ``(keys, what)`` rows (keys of widgets)."""
    body = "".join(
        f"<tr><td>{html.escape(m)}</td><td>{html.escape(a)}</td><td><b>{html.escape(k)}</b></td></tr>"
        for m, a, k in shortcut_rows(menubar)
    )
    more = _rows(extra)
    return (
        "<h3>Keyboard shortcuts</h3><table cellspacing='4'><tr><th align='left'>Menu</th>"
        f"<th align='left'>Action</th><th align='left'>Keys</th></tr>{body}</table>"
        + (f"<h4>In the views</h4><table cellspacing='4'>{more}</table>" if more else "")
    )


def legend_html(entries=()) -> str:
    """The legend page: the colours in use (``(label, (r, g, b))`` rows, 0..1), what each layer draws, and
    what the pose sources mean."""
    swatches = "".join(
        "<tr><td><span style='background-color: rgb({}, {}, {});'>&nbsp;&nbsp;&nbsp;&nbsp;</span></td>"
        "<td>{}</td></tr>".format(*(round(255 * float(c)) for c in rgb), html.escape(label))
        for label, rgb in entries
    )
    return (
        "<h3>Legend</h3>"
        + (f"<h4>Colours in the 3-D view now</h4><table cellspacing='4'>{swatches}</table>" if swatches else "")
        + f"<h4>Layers</h4><table cellspacing='4'>{_rows(DRAWN)}</table>"
        + f"<h4>Where the shown pose comes from (status bar)</h4><table cellspacing='4'>{_rows(SOURCES)}</table>"
        + "<p>The axes triad in the corner of the 3-D view: x red, y green, z blue (z up).</p>"
    )


#: The libraries the About page names: (name shown, module whose ``__version__`` it reads).
LIBRARIES = (
    ("numpy", "numpy"),
    ("numba", "numba"),
    ("scipy", "scipy"),
    ("h5py", "h5py"),
    ("OpenCV", "cv2"),
    ("PySide6", "PySide6"),
    ("Qt", None),
    ("VTK", None),
    ("pyqtgraph", "pyqtgraph"),
)


def _module_version(module: str) -> str:
    import importlib

    try:
        return str(getattr(importlib.import_module(module), "__version__", "unknown"))
    except ImportError:
        return "not installed"


def library_versions() -> list[tuple[str, str]]:
    """``(library, version)`` for Python and each of :data:`LIBRARIES`, as the running program has them."""
    import platform

    rows = [("Python", platform.python_version())]
    for name, module in LIBRARIES:
        if name == "Qt":
            from PySide6.QtCore import qVersion

            version = qVersion()
        elif name == "VTK":
            try:
                from vtkmodules.vtkCommonCore import vtkVersion

                version = vtkVersion.GetVTKVersion()
            except ImportError:  # pragma: no cover - the gui extra installs it
                version = "not installed"
        else:
            version = _module_version(module)
        rows.append((name, version))
    return rows


def about_html() -> str:
    """The About page: wombat's version, the libraries it runs on (:func:`library_versions`), its licence and
    its origin."""
    from core.cli import _version

    versions = "".join(
        f"<tr><td>{html.escape(name)}&nbsp;&nbsp;</td><td>{html.escape(version)}</td></tr>"
        for name, version in library_versions()
    )
    return (
        f"<h3>wombat {html.escape(_version())}</h3>"
        "<p><i>working environment for model based tracking</i>: human pose estimation from voxel volumes with "
        "a body model of elliptic cylinders fitted by an annealed particle filter, compared with motion capture.</p>"
        f"<h4>Running on</h4><table cellspacing='2'>{versions}</table>"
        "<p>The method follows a thesis on model-based human pose estimation from dense volumetric data "
        "(docs/architecture.md says which parts and where wombat differs). Licence: MIT (the LICENSE file).</p>"
    )
