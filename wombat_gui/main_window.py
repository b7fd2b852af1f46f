"""The workbench window (thesis A.3.1): project, pose and filter docks, layers dock, 3-D view, timeline,
run plots dock, status bar."""

from __future__ import annotations

import math
from pathlib import Path

from PySide6.QtCore import QByteArray, QSettings, Qt
from PySide6.QtGui import QAction, QKeySequence, QPainter
from PySide6.QtWidgets import QDockWidget, QLabel, QMainWindow, QVBoxLayout, QWidget

from core.app.document import Document
from wombat_gui.dialogs import Dialogs
from wombat_gui.docks import LayersPanel, ProjectTree
from wombat_gui.timeline import Timeline
from wombat_gui.filter_panel import FilterPanel
from wombat_gui.posing import PosePanel
from wombat_gui.run_plots import RunPlots
from wombat_gui.view3d import View3D

MAX_RECENT = 8


#: bump when docks are added or removed, so that an older saved layout is not restored
LAYOUT_VERSION = 3


def default_settings() -> QSettings:
    """The user's settings (organisation ``wombat``, application ``workbench``)."""
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, "wombat", "workbench")


class MainWindow(QMainWindow):
    """The workbench window over a :class:`~core.app.document.Document`.

    Parameters
    ----------
    document : Document, optional
    settings : QSettings, optional
        Where geometry, dock layout and recent projects are kept (tests pass an ini file).
    dialogs : Dialogs, optional
        The questions asked of the user (tests pass a scripted stand-in).
    """

    def __init__(
        self, document: Document | None = None, settings: QSettings | None = None, dialogs: Dialogs | None = None
    ):
        super().__init__()
        self.doc = document or Document()
        self.settings = settings if settings is not None else default_settings()
        self.dialogs = dialogs or Dialogs()
        self.setObjectName("wombat-main")
        self.view = View3D(self.doc, self)
        central = QWidget()
        lay = QVBoxLayout(central)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        lay.addWidget(self.view, 1)
        self.timeline = Timeline(self.doc)
        lay.addWidget(self.timeline)
        self.setCentralWidget(central)
        self.project_tree = ProjectTree(self.doc)
        self.layers = LayersPanel(self.doc)
        self.project_dock = self._dock("Project", self.project_tree, Qt.DockWidgetArea.LeftDockWidgetArea)
        self.layers_dock = self._dock("Layers", self.layers, Qt.DockWidgetArea.LeftDockWidgetArea)
        self.pose_panel = PosePanel(self.doc)
        self.pose_dock = self._dock("Pose", self.pose_panel, Qt.DockWidgetArea.LeftDockWidgetArea)
        self.tabifyDockWidget(self.project_dock, self.pose_dock)  # no extra width: a tab beside Project
        self.filter_panel = FilterPanel(self.doc)
        self.filter_dock = self._dock("Filter", self.filter_panel, Qt.DockWidgetArea.LeftDockWidgetArea)
        self.tabifyDockWidget(self.pose_dock, self.filter_dock)
        self.run_plots = RunPlots(self.doc)
        # the plots span the width under the 3-D view; the left docks keep their full height
        self.setCorner(Qt.Corner.BottomLeftCorner, Qt.DockWidgetArea.LeftDockWidgetArea)
        self.plots_dock = self._dock("Run plots", self.run_plots, Qt.DockWidgetArea.BottomDockWidgetArea)
        self.plots_dock.setObjectName("dock-run-plots")
        self.filter_panel.run_started.connect(self._on_run_started)
        self.filter_panel.run_ended.connect(self._on_run_ended)
        self.doc.runs_changed.connect(self._on_runs_changed)
        self.doc.body_changed.connect(self._on_body_changed)
        self.view.part_clicked.connect(self.select_part)
        self.project_dock.raise_()
        self.doc.gold_changed.connect(self.project_tree.refresh)
        self.status_frame, self.status_voxels, self.status_weight = QLabel(), QLabel(), QLabel()
        for w in (self.status_frame, self.status_voxels, self.status_weight):
            self.statusBar().addPermanentWidget(w)
        self._make_actions()
        self.doc.project_changed.connect(self._on_project)
        self.doc.path_changed.connect(self._on_path)
        self.doc.dirty_changed.connect(lambda _d: self._update_title())
        self.doc.frame_changed.connect(lambda _k: self._update_status())
        self.doc.pose_changed.connect(self._update_status)
        self.doc.error.connect(self._on_error)
        self.resize(1400, 900)
        self.resizeDocks([self.project_dock, self.layers_dock], [340, 340], Qt.Orientation.Horizontal)
        self.resizeDocks([self.project_dock, self.layers_dock], [420, 260], Qt.Orientation.Vertical)
        self.resizeDocks([self.plots_dock], [290], Qt.Orientation.Vertical)  # the 3-D view keeps the most
        self._restore()
        self._update_title()
        self._update_status()

    def _dock(self, title, widget, area) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(f"dock-{title.lower()}")
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        return dock

    # -- actions ----------------------------------------------------------------
    def _action(self, menu, text, slot, shortcut=None) -> QAction:
        a = QAction(text, self)
        if shortcut is not None:
            a.setShortcut(QKeySequence(shortcut))
            a.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        a.triggered.connect(lambda _checked=False: slot())
        menu.addAction(a)
        self.addAction(a)
        return a

    def _make_actions(self) -> None:
        bar = self.menuBar()
        f = bar.addMenu("&File")
        self.act_new = self._action(f, "&New project…", self.new_project, QKeySequence.StandardKey.New)
        self.act_open = self._action(f, "&Open project…", self.open_project, QKeySequence.StandardKey.Open)
        self.recent_menu = f.addMenu("Open &recent")
        self.act_save = self._action(f, "&Save", self.save, QKeySequence.StandardKey.Save)
        self.act_save_as = self._action(f, "Save &as…", self.save_as, "Ctrl+Shift+S")
        f.addSeparator()
        self.act_sweep = self._action(f, "Open s&weep summary…", self.open_sweep_dialog)
        f.addSeparator()
        self.act_screenshot = self._action(f, "Save screens&hot…", self.save_screenshot_dialog)
        f.addSeparator()
        self._action(f, "&Quit", self.close, QKeySequence.StandardKey.Quit)
        v = bar.addMenu("&View")
        self.act_reset = self._action(v, "&Reset view", self.view.reset_view, "R")
        for axis, key in (("x", "1"), ("y", "2"), ("z", "3"), ("-x", "Shift+1"), ("-y", "Shift+2"), ("-z", "Shift+3")):
            self._action(
                v,
                f"Look along {axis if axis.startswith('-') else '+' + axis}",
                lambda a=axis: self.view.reset_view(a),
                key,
            )
        v.addSeparator()
        v.addAction(self.project_dock.toggleViewAction())
        v.addAction(self.layers_dock.toggleViewAction())
        v.addAction(self.pose_dock.toggleViewAction())
        v.addAction(self.filter_dock.toggleViewAction())
        v.addAction(self.plots_dock.toggleViewAction())
        p = bar.addMenu("&Playback")
        self.act_play = self._action(p, "&Play / pause", self.timeline.toggle_play, "Space")
        self.act_next = self._action(p, "&Next frame", self.doc.next_frame, "Right")
        self.act_prev = self._action(p, "P&revious frame", self.doc.prev_frame, "Left")
        self._action(p, "&First frame", lambda: self.doc.set_frame(0), "Home")
        self._action(p, "&Last frame", lambda: self.doc.set_frame(self.doc.n_frames - 1), "End")
        r = bar.addMenu("&Run")
        self.act_run = self._action(r, "&Run the filter", self.start_run, "Ctrl+R")
        self.act_cancel = self._action(r, "&Cancel the run", self.cancel_run, "Esc")
        self.act_cancel.setEnabled(False)
        t = bar.addMenu("&Tools")
        self.act_model_editor = self._action(t, "&Model editor…", self.open_model_editor, "Ctrl+E")
        self._fill_recent()

    # -- model editor -----------------------------------------------------------------
    def open_model_editor(self):
        """Open the model editor on the project's model (the default model when it names none);
        a model saved there becomes the project's model at once."""
        from wombat_gui.model_editor import open_model_editor

        proj = self.doc.project
        path = proj.resolve(proj.model) if proj is not None and proj.model else None
        editor = getattr(self, "model_editor", None)
        if editor is None:
            # a window of its own (no Qt parent: it is closed, not destroyed with the workbench, see closeEvent)
            editor = self.model_editor = open_model_editor(None, path, dialogs=getattr(self, "editor_dialogs", None))
            editor.model_saved.connect(self._on_model_saved)
            if path is None:
                editor.new_from_default()
        else:
            editor.show()
        editor.raise_()
        editor.activateWindow()
        return editor

    def _on_model_saved(self, path: str) -> None:
        """The editor saved a model: the open project uses it from now on (refused, with the reason, when its
        gold poses were made for a model with other DOFs)."""
        if self.doc.project is not None and self.doc.set_model(path):
            self.statusBar().showMessage(f"The project now uses the model {path}", 10000)

    # -- filter runs ----------------------------------------------------------------
    def start_run(self) -> bool:
        """Run the filter over the Filter tab's frame range (Ctrl+R)."""
        self.filter_dock.show()
        self.filter_dock.raise_()
        return self.filter_panel.start()

    def cancel_run(self) -> bool:
        """Stop the run going after its current frame (Esc); the frames finished are kept."""
        return self.filter_panel.cancel()

    def _on_run_started(self) -> None:
        self.view.render_delay_ms = 15  # let the event loop breathe between a followed frame and its draw
        self.act_run.setEnabled(False)
        self.act_cancel.setEnabled(True)
        self.plots_dock.show()

    def _on_run_ended(self, status: str) -> None:
        self.view.render_delay_ms = 0
        self.act_run.setEnabled(True)
        self.act_cancel.setEnabled(False)
        self.statusBar().showMessage(self.filter_panel.status.text(), 10000)

    def _on_body_changed(self) -> None:
        """A running run became the shown one, with its own (adapted) model: redraw the scene, keep the camera."""
        self.view.scene.rebuild()
        self.view.render()

    def _on_runs_changed(self) -> None:
        if not self.doc.run_going:  # while a run grows, the tree's run list has not changed
            self.project_tree.refresh()

    def select_part(self, s: int):
        """A part was clicked in the 3-D view: show its DOFs in the Pose tab, the first one focused."""
        self.pose_dock.show()
        self.pose_dock.raise_()
        return self.pose_panel.select_segment(s)

    # -- sweeps -------------------------------------------------------------------
    def open_sweep(self, summary_path):
        """Show a sweep's summary table; double-clicking a run opens it on its volumes."""
        from wombat_gui.sweep_view import SweepSummary

        try:
            view = SweepSummary(summary_path, self)
        except (OSError, KeyError, ValueError) as exc:
            self.dialogs.error(self, f"Cannot read the sweep summary {summary_path}: {exc}")
            return None
        view.run_chosen.connect(self.open_run)
        view.show()
        self._sweep_view = view
        return view

    def open_sweep_dialog(self) -> None:
        path = self.dialogs.sweep_summary(self, self._last_folder())
        if path:
            self.open_sweep(path)

    def open_run(self, path) -> bool:
        if not self.maybe_save():
            return False
        return self.doc.open_run(path)

    # -- projects -----------------------------------------------------------------
    def maybe_save(self) -> bool:
        """Ask about unsaved changes; ``True`` when it is fine to go on (saved or discarded)."""
        if not self.doc.dirty:
            return True
        answer = self.dialogs.ask_unsaved(self, self.doc.title)
        if answer == "save":
            return self.save()
        return answer == "discard"

    def open_project(self, path=None) -> bool:
        if not self.maybe_save():
            return False
        if path is None:
            path = self.dialogs.open_project(self, self._last_folder())
            if path is None:
                return False
        ok = self.doc.open_project(path)
        if ok:
            self._add_recent(path)
        return ok

    def new_project(self) -> bool:
        if not self.maybe_save():
            return False
        choice = self.dialogs.new_project(self, self._last_folder())
        return choice is not None and self.doc.new_project(
            choice["volumes"], model=choice.get("model"), truth=choice.get("truth")
        )

    def save(self) -> bool:
        if self.doc.project is None:
            return False
        if self.doc.untitled:
            return self.save_as()
        return self.doc.save()

    def save_as(self) -> bool:
        if self.doc.project is None:
            return False
        path = self.dialogs.save_project(self, self._last_folder())
        return path is not None and self.doc.save_as(path)

    # -- recent projects ------------------------------------------------------------
    def recent_projects(self) -> list[str]:
        value = self.settings.value("recent", [])
        if isinstance(value, str):
            value = [value]
        return [str(v) for v in (value or [])]

    def _add_recent(self, path) -> None:
        path = str(Path(path).resolve())
        recent = [path] + [p for p in self.recent_projects() if p != path]
        self.settings.setValue("recent", recent[:MAX_RECENT])
        self.settings.setValue("last_project", path)
        self._fill_recent()

    def _fill_recent(self) -> None:
        self.recent_menu.clear()
        for p in self.recent_projects():
            a = self.recent_menu.addAction(p)
            a.triggered.connect(lambda _c=False, p=p: self.open_project(p))
        self.recent_menu.setEnabled(bool(self.recent_projects()))

    def _last_folder(self) -> str:
        last = self.settings.value("last_project", "")
        return str(Path(last).parent) if last else ""

    def last_project(self) -> str | None:
        last = self.settings.value("last_project", "")
        return str(last) if last else None

    # -- window state ------------------------------------------------------------------
    def _restore(self) -> None:
        geometry = self.settings.value("window/geometry")
        if isinstance(geometry, QByteArray):
            self.restoreGeometry(geometry)
        state = self.settings.value("window/state")
        if isinstance(state, QByteArray):
            self.restoreState(state, LAYOUT_VERSION)  # a layout saved before a dock was added is ignored

    def closeEvent(self, event) -> None:
        if not self.maybe_save():
            event.ignore()
            return
        editor = getattr(self, "model_editor", None)
        if editor is not None and editor.isVisible() and not editor.close():  # its own unsaved-changes guard
            event.ignore()
            return
        self.filter_panel.shutdown()  # a run going is cancelled, and what it finished stored
        if self.timeline.playing:
            self.timeline.toggle_play()
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState(LAYOUT_VERSION))
        self.settings.sync()
        self.view.close_vtk()
        event.accept()

    # -- status --------------------------------------------------------------------------
    def _on_project(self) -> None:
        self._update_title()
        self._update_status()
        for w in self.doc.warnings:
            self.statusBar().showMessage(w, 10000)

    def _on_path(self, path: str) -> None:
        self._add_recent(path)
        self._update_title()

    def _on_error(self, message: str) -> None:
        self.statusBar().showMessage(message, 15000)
        self.dialogs.error(self, message)

    def _update_title(self) -> None:
        self.setWindowTitle(f"{self.doc.title}{' *' if self.doc.dirty else ''} — wombat")

    def _update_status(self) -> None:
        doc = self.doc
        if doc.grid is None:
            self.status_frame.setText("no project")
            self.status_voxels.setText("")
            self.status_weight.setText("")
            return
        self.status_frame.setText(f"frame {doc.frame} / {doc.n_frames - 1}  ({doc.frame / doc.fps:.2f} s)")
        self.status_voxels.setText(f"{doc.grid.count} voxels")
        w = doc.weight
        self.status_weight.setText(f"weight {'–' if math.isnan(w) else f'{w:.3f}'}  ({doc.pose_source})")

    # -- screenshots ---------------------------------------------------------------------
    def grab_window(self):
        """The whole window as a QPixmap, the 3-D view composed in from its render window
        (``QWidget.grab`` cannot read a VTK widget)."""
        pixmap = self.grab()
        image = self.view.capture_image()
        painter = QPainter(pixmap)
        top_left = self.view.vtk_widget.mapTo(self, self.view.vtk_widget.rect().topLeft())
        target = self.view.vtk_widget.rect().translated(top_left)
        painter.drawImage(target, image)
        painter.end()
        return pixmap

    def save_screenshot(self, path) -> bool:
        return bool(self.grab_window().save(str(path), "PNG"))

    def save_screenshot_dialog(self) -> None:
        path = self.dialogs.screenshot(self, self._last_folder())
        if path is not None and not self.save_screenshot(path):
            self.dialogs.error(self, f"Cannot write the screenshot {path}")
