"""The workbench window (thesis A.3.1): project, pose and filter docks, layers dock, 3-D view, timeline,
run plots dock, status bar."""

from __future__ import annotations

import math
from pathlib import Path

from PySide6.QtCore import QByteArray, QEventLoop, QRect, QSettings, QSize, Qt
from PySide6.QtGui import QAction, QGuiApplication, QKeySequence, QPainter
from PySide6.QtWidgets import (
    QDockWidget,
    QLabel,
    QMainWindow,
    QProgressDialog,
    QVBoxLayout,
    QWidget,
)

from core.app.document import Document
from wombat_gui.dialogs import Dialogs
from wombat_gui.docks import LayersPanel, ProjectTree
from wombat_gui.timeline import Timeline
from wombat_gui.undo_keys import UndoKeysToWindow
from wombat_gui.filter_panel import FilterPanel
from wombat_gui.posing import PosePanel
from wombat_gui.run_plots import RunPlots
from wombat_gui.view3d import View3D

MAX_RECENT = 8

#: The window's size when there is room for it (smaller screens get what fits, see :func:`fit_size`).
DEFAULT_SIZE = QSize(1400, 900)

#: Below this available height the left docks share one column of tabs and the plots start lower.
COMPACT_HEIGHT = 900


#: bump when docks are added or removed, so that an older saved layout is not restored
LAYOUT_VERSION = 3


def fit_size(wanted: QSize, available: QRect | None, margin: int = 24) -> QSize:
    """``wanted``, made smaller where the ``available`` screen area (less ``margin`` each side for the
    window's frame) is smaller; ``wanted`` as it is without a screen."""
    if available is None or available.isEmpty():
        return QSize(wanted)
    return QSize(
        max(320, min(wanted.width(), available.width() - 2 * margin)),
        max(240, min(wanted.height(), available.height() - 2 * margin)),
    )


def available_geometry(widget=None) -> QRect | None:
    """The area of the screen (of ``widget``, else the primary one) that windows may use."""
    screen = (widget.screen() if widget is not None else None) or QGuiApplication.primaryScreen()
    return None if screen is None else screen.availableGeometry()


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
        self.filter_panel.needs_file.connect(lambda what: self.ensure_file(what) and self.filter_panel.start())
        self.pose_panel.needs_file.connect(lambda what: self.ensure_file(what) and self.pose_panel.retry())
        self.timeline.user_moved.connect(self._let_go)
        self.doc.runs_changed.connect(self._on_runs_changed)
        self.doc.body_changed.connect(self._on_body_changed)
        self.view.part_clicked.connect(self.select_part)
        self.project_dock.raise_()
        self.status_frame, self.status_voxels, self.status_weight = QLabel(), QLabel(), QLabel()
        for w in (self.status_frame, self.status_voxels, self.status_weight):
            self.statusBar().addPermanentWidget(w)
        self._make_actions()
        self._undo_keys = UndoKeysToWindow(self)
        self.doc.project_changed.connect(self._on_project)
        self.doc.path_changed.connect(self._on_path)
        self.doc.dirty_changed.connect(lambda _d: self._update_title())
        self.doc.frame_changed.connect(lambda _k: self._update_status())
        self.doc.pose_changed.connect(self._update_status)
        self.doc.error.connect(self._on_error)
        self._default_layout(available_geometry())
        self._restore()
        self._restore_layers()
        self.doc.layer_changed.connect(self._store_layer)
        self._update_title()
        self._update_status()

    def fit_screen(self, width: int, height: int) -> None:
        """Lay the window out as on a screen of ``width`` x ``height`` pixels, filling it."""
        self._default_layout(QRect(0, 0, int(width), int(height)), margin=0)

    def _default_layout(self, available: QRect | None, margin: int = 24) -> None:
        """Size the window and its docks for the screen: 1400 x 900 where it fits, else the screen's
        available area; on a screen under :data:`COMPACT_HEIGHT` high the Layers dock joins the left tabs
        (the Pose and Filter tabs get the column's full height) and the plots start lower."""
        size = fit_size(DEFAULT_SIZE if margin else QSize(16384, 16384), available, margin)
        self.resize(size)
        if available is not None:
            self.move(
                available.x() + (available.width() - size.width()) // 2,
                available.y() + (available.height() - size.height()) // 2,
            )
        left = min(340, max(280, size.width() // 4))
        self.compact = available is not None and available.height() < COMPACT_HEIGHT
        if self.compact:
            self.tabifyDockWidget(self.filter_dock, self.layers_dock)
            self.project_dock.raise_()
            self.resizeDocks([self.project_dock], [left], Qt.Orientation.Horizontal)
        else:
            if self.layers_dock in self.tabifiedDockWidgets(self.project_dock):  # laid out compact before
                self.removeDockWidget(self.layers_dock)
                self.addDockWidget(Qt.DockWidgetArea.LeftDockWidgetArea, self.layers_dock)
                self.layers_dock.show()  # (added again it goes below the tabs; splitDockWidget would tab it)
            self.resizeDocks([self.project_dock, self.layers_dock], [left, left], Qt.Orientation.Horizontal)
            self.resizeDocks([self.project_dock, self.layers_dock], [420, 260], Qt.Orientation.Vertical)
        # the 3-D view keeps the most
        self.resizeDocks([self.plots_dock], [min(290, size.height() * 26 // 100)], Qt.Orientation.Vertical)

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
        self.act_export = self._action(f, "&Export…", self.export_dialog, "Ctrl+Shift+E")
        self.act_import_mocap = self._action(f, "&Import motion capture…", self.import_mocap_dialog)
        f.addSeparator()
        self._action(f, "&Quit", self.close, QKeySequence.StandardKey.Quit)
        e = bar.addMenu("&Edit")
        # the pose edits' undo history (the current frame's); the shortcuts work wherever the focus is
        history = self.pose_panel.undo_group
        self.act_undo = history.createUndoAction(self, "&Undo")
        self.act_redo = history.createRedoAction(self, "&Redo")
        for a, keys in ((self.act_undo, QKeySequence.StandardKey.Undo), (self.act_redo, QKeySequence.StandardKey.Redo)):
            a.setShortcuts(QKeySequence.keyBindings(keys))
            a.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
            e.addAction(a)
            self.addAction(a)
        e.addSeparator()
        self.act_fit = self._action(e, "&Fit pose to volume", self.fit_pose, "Ctrl+F")
        self.act_accept = self._action(e, "&Accept proposed pose", self.pose_panel.accept, "Ctrl+Shift+A")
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
        v.addSeparator()
        self.act_legend = self._toggle(v, "&Legend in the 3-D view", "set_legend_visible")
        self.act_triad = self._toggle(v, "&Axes triad", "set_triad_visible")
        p = bar.addMenu("&Playback")
        self.act_play = self._action(p, "&Play / pause", self.timeline.toggle_play, "Space")
        self.act_next = self._action(p, "&Next frame", lambda: self.user_frame(self.doc.frame + 1), "Right")
        self.act_prev = self._action(p, "P&revious frame", lambda: self.user_frame(self.doc.frame - 1), "Left")
        self._action(p, "&First frame", lambda: self.user_frame(0), "Home")
        self._action(p, "&Last frame", lambda: self.user_frame(self.doc.n_frames - 1), "End")
        r = bar.addMenu("&Run")
        self.act_run = self._action(r, "&Run the filter", self.start_run, "Ctrl+R")
        self.act_cancel = self._action(r, "&Cancel the run", self.cancel_run, "Esc")
        self.act_cancel.setEnabled(False)
        t = bar.addMenu("&Tools")
        self.act_model_editor = self._action(t, "&Model editor…", self.open_model_editor, "Ctrl+E")
        h = bar.addMenu("&Help")
        self.act_shortcuts = self._action(
            h, "&Keyboard shortcuts…", self.show_shortcuts, QKeySequence.StandardKey.HelpContents
        )
        self.act_legend_page = self._action(h, "&Legend…", self.show_legend)
        h.addSeparator()
        self.act_about = self._action(h, "&About wombat…", self.show_about)
        self._fill_recent()

    def _toggle(self, menu, text, setter) -> QAction:
        """A checkable View action over ``View3D.<setter>(bool)``, on by default, remembered."""
        key = f"view/{setter}"
        on = str(self.settings.value(key, "true")).lower() in ("true", "1")
        a = QAction(text, self, checkable=True)
        a.setChecked(on)
        show = getattr(self.view, setter)

        def toggled(checked: bool) -> None:
            self.settings.setValue(key, bool(checked))
            show(bool(checked))

        a.toggled.connect(toggled)
        show(on)
        menu.addAction(a)
        return a

    # -- help ------------------------------------------------------------------------
    #: keys the views handle themselves (not menu actions), for the shortcuts page
    VIEW_KEYS = (
        ("left drag", "3-D view: rotate"),
        ("right drag / wheel", "3-D view: zoom"),
        ("middle drag / Shift+left drag", "3-D view: pan"),
        ("click on a part", "3-D view: select it and show its DOFs in the Pose tab"),
        ("Up / Down in a DOF field", "Pose tab: nudge the value by one step"),
    )

    def show_shortcuts(self) -> str:
        from wombat_gui.help import shortcuts_html

        text = shortcuts_html(self.menuBar(), self.VIEW_KEYS)
        self.dialogs.show_text(self, "Keyboard shortcuts — wombat", text)
        return text

    def show_legend(self) -> str:
        from wombat_gui.help import legend_html

        text = legend_html(self.view.legend_entries(shown_only=False))  # every part by name
        self.dialogs.show_text(self, "Legend — wombat", text)
        return text

    def show_about(self) -> str:
        from wombat_gui.help import about_html

        text = about_html()
        self.dialogs.show_text(self, "About wombat", text)
        return text

    def user_frame(self, k: int) -> None:
        """The user asked for frame ``k`` (keys, timeline): a followed run lets go, and the frame is shown."""
        self._let_go()
        self.doc.set_frame(k)

    def _let_go(self, *_args) -> None:
        if self.filter_panel.running:
            self.filter_panel.let_go()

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
        self._tell_editor()
        editor.raise_()
        editor.activateWindow()
        return editor

    def _project_model_path(self) -> str | None:
        proj = self.doc.project
        return str(proj.resolve(proj.model)) if proj is not None and proj.model else None

    def _tell_editor(self) -> None:
        """Tell an open model editor which file is the project's model and which DOFs its gold poses and runs
        need, so that it never overwrites that file with a model of other DOFs."""
        editor = getattr(self, "model_editor", None)
        if editor is None:
            return
        proj = self.doc.project
        needs = proj is not None and bool(proj.gold or proj.runs) and self.doc.project_body is not None
        editor.set_project_model(
            self._project_model_path(),
            list(self.doc.project_body.dof_names) if needs else None,
            self.doc.title if proj is not None else "",
        )

    def _on_model_saved(self, path: str) -> None:
        """The editor saved a model. Saved over the project's own model file, the project reloads it; saved
        elsewhere, the user is asked whether the project should use it from now on (refused, with the reason,
        when its gold poses were made for a model with other DOFs)."""
        if self.doc.project is None:
            return
        own = self._project_model_path()
        if own is None or Path(own).resolve() != Path(path).resolve():
            answer = self.dialogs.ask(
                self,
                "Use the model?",
                f"The model was saved as {path}.\n\nShould the project {self.doc.title} use it from now on? "
                f"(It uses {own or 'the default model'} now; that file is left as it is.)",
                ("Use it for the project", "Keep the project's model"),
                "Use it for the project",
            )
            if answer != "Use it for the project":
                self.statusBar().showMessage(f"The project keeps its model; saved {path}", 10000)
                return
        if self.doc.set_model(path):
            self.statusBar().showMessage(f"The project now uses the model {path} (unsaved until File > Save)", 10000)
        self._tell_editor()

    # -- filter runs ----------------------------------------------------------------
    def start_run(self) -> bool:
        """Run the filter over the Filter tab's frame range (Ctrl+R); an untitled project is offered Save As
        first (a run is stored beside the project file)."""
        self.filter_dock.show()
        self.filter_dock.raise_()
        if self.doc.project is None or not self.ensure_file("run the filter"):
            return False
        return self.filter_panel.start()

    def ensure_file(self, what: str) -> bool:
        """``True`` when the project has a file; an untitled one is offered Save As first (to do ``what``,
        e.g. "run the filter")."""
        if self.doc.project is None:
            return False
        if not self.doc.untitled:
            return True
        answer = self.dialogs.ask(
            self,
            "Save the project first",
            f"The project has no file yet: save it to {what}? (Runs and gold poses are stored with it.)",
            ("Save As…", "Cancel"),
            "Save As…",
        )
        return answer == "Save As…" and self.save_as() and not self.doc.untitled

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

    def fit_pose(self) -> bool:
        """Fit the shown pose to the frame's voxels (Ctrl+F; the Pose tab's Fit to volume), one undoable step."""
        self.pose_dock.show()
        self.pose_dock.raise_()
        return self.pose_panel.fit_to_volume()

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
        """Ask about unsaved changes; ``True`` when it is fine to go on (saved or discarded). Hand edits of
        poses not stored as gold poses are asked about first (saving the project does not store them)."""
        edits = self.doc.edited_frames
        if edits:
            shown = ", ".join(str(k) for k in edits[:8]) + (", …" if len(edits) > 8 else "")
            answer = self.dialogs.ask(
                self,
                "Unsaved pose edits",
                f"{'Frames' if len(edits) > 1 else 'Frame'} {shown}: pose edits not stored as gold poses "
                "(Save as gold pose stores the shown frame's). Discard them?",
                ("Discard the edits", "Cancel"),
                "Cancel",
            )
            if answer != "Discard the edits":
                return False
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
        """File > New: ask what the project is (name, folder, preset, volumes or a scene made from motion
        capture), make the scene if asked, write the project file and open it."""
        from core.errors import WombatError
        from core.project.file import new_project
        from core.tracking.params import preset
        from wombat_gui.new_project import check_choice, project_file

        if self.doc.run_going:
            self.dialogs.error(self, "A filter run is going: cancel it before creating a project.")
            return False
        if not self.maybe_save():
            return False
        choice = self.dialogs.new_project(self, self._last_folder())
        if choice is None:
            return False
        problems = check_choice(choice)
        if problems:
            self.dialogs.error(self, "Cannot create the project:\n" + "\n".join(problems))
            return False
        volumes, truth = choice.get("volumes"), choice.get("truth")
        if choice.get("mocap"):
            volumes = self.make_scene(choice["mocap"])
            if volumes is None:
                return False
        path = project_file(choice["folder"], choice["name"])
        try:
            new_project(path, volumes, model=choice.get("model"), truth=truth, parameters=preset(choice["preset"]))
        except (WombatError, OSError, ValueError) as exc:
            self.dialogs.error(self, f"Cannot create the project: {exc}")
            return False
        return self.open_project_file(path)

    def open_project_file(self, path) -> bool:
        """Open ``path`` without asking about unsaved changes (the caller has)."""
        ok = self.doc.open_project(path)
        if ok:
            self._add_recent(path)
        return ok

    def make_scene(self, mocap: dict) -> str | None:
        """Make a scene folder from motion capture (:class:`wombat_gui.new_project.SceneBuilder`), with a
        progress dialog and Cancel; the folder, or ``None`` when it failed (the reason shown) or was cancelled."""
        from wombat_gui.new_project import SceneBuilder

        builder = SceneBuilder(mocap, self)
        dialog = QProgressDialog(f"Making the scene from {Path(mocap['file']).name}…", "Cancel", 0, 0, self)
        dialog.setWindowTitle("New project")
        dialog.setWindowModality(Qt.WindowModality.WindowModal)
        dialog.setMinimumDuration(0)
        dialog.canceled.connect(builder.cancel)
        self.scene_progress = dialog  # for tests: cancel it as a user would

        def step(done: int, total: int) -> None:
            if dialog.wasCanceled():
                builder.cancel()
                return
            dialog.setMaximum(total + 1)  # full only when the scene is written: no auto-reset before
            dialog.setValue(done)
            dialog.setLabelText(f"Making the scene from {Path(mocap['file']).name}: frame {done} of {total}")

        builder.progress.connect(step)
        loop = QEventLoop()
        builder.finished.connect(loop.quit)
        dialog.show()
        builder.start()
        if not builder.isFinished():
            loop.exec()
        builder.wait()
        dialog.close()
        self.scene_progress = None
        builder.deleteLater()
        scene = Path(mocap["scene"])
        if builder.cancelled or builder.error:
            if scene.is_dir() and not any(scene.iterdir()):
                scene.rmdir()  # nothing half made is left behind
            if builder.error:
                self.dialogs.error(self, builder.error)
            else:
                self.statusBar().showMessage("Cancelled: no scene and no project made", 10000)
            return None
        return str(scene)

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
        available = available_geometry(self)
        if available is not None and not self.isMaximized():  # saved on a larger screen: fit this one
            size = fit_size(self.size(), available, margin=0)
            if size != self.size():
                self.resize(size)
                self.move(available.topLeft())

    # -- layer settings (remembered between sessions) ----------------------------------------
    def _restore_layers(self) -> None:
        """Show the layers as the user left them (visibility, opacity, voxel style, model colours)."""
        from core.app.document import LAYERS, MODEL_COLOURINGS, VOXEL_STYLES

        def flag(value):
            return value if isinstance(value, bool) else str(value).lower() in ("true", "1", "yes")

        for name in LAYERS:
            visible = self.settings.value(f"layers/{name}/visible")
            opacity = self.settings.value(f"layers/{name}/opacity")
            try:
                if visible is not None:
                    self.doc.set_visible(name, flag(visible))
                if opacity is not None:
                    self.doc.set_opacity(name, min(1.0, max(0.0, float(opacity))))
            except (TypeError, ValueError):
                continue  # a hand-edited settings file: keep the default
        style = self.settings.value("layers/voxel_style")
        if style in VOXEL_STYLES:
            self.doc.set_voxel_style(style)
        colouring = self.settings.value("layers/model_colouring")
        if colouring in MODEL_COLOURINGS:
            self.doc.set_model_colouring(colouring)

    def _store_layer(self, name: str) -> None:
        from core.app.document import LAYERS

        if name in LAYERS:
            state = self.doc.layer(name)
            self.settings.setValue(f"layers/{name}/visible", bool(state.visible))
            self.settings.setValue(f"layers/{name}/opacity", float(state.opacity))
        self.settings.setValue("layers/voxel_style", self.doc.voxel_style)
        self.settings.setValue("layers/model_colouring", self.doc.model_colouring)

    def closeEvent(self, event) -> None:
        if not self.maybe_save():
            event.ignore()
            return
        editor = getattr(self, "model_editor", None)
        if editor is not None and editor.isVisible() and not editor.close():  # its own unsaved-changes guard
            event.ignore()
            return
        self.filter_panel.shutdown()  # a run going is cancelled, and what it finished stored
        self.pose_panel.shutdown()  # a propagation going is cancelled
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

    def export_dialog(self):
        """File > Export…: a run or the gold poses in C3D, TRC, BVH, CSV, MATLAB, JSON or a joints .npz."""
        from wombat_gui.export_dialog import export_from_window

        return export_from_window(self)

    def import_mocap_dialog(self):
        """File > Import motion capture…: a scene and a project made from a BVH, ASF/AMC or C3D file."""
        from wombat_gui.import_mocap import import_from_window

        return import_from_window(self)

    def save_screenshot_dialog(self) -> None:
        path = self.dialogs.screenshot(self, self._last_folder())
        if path is not None and not self.save_screenshot(path):
            self.dialogs.error(self, f"Cannot write the screenshot {path}")
