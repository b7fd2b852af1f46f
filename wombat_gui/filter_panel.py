"""The Filter dock: the filter's parameters, named parameter sets, and runs in the background.

The parameters are a pyqtgraph :class:`ParameterTree` generated from
:func:`core.app.runs.parameter_groups` (the fields of the frozen parameter
dataclasses, in the thesis's groups, titled and explained as
:data:`core.tracking.params.PARAMETERS` declares them). An edit is validated by core
(:func:`core.app.runs.with_value`): a valid one goes to
:meth:`Document.set_parameters`; an invalid one is refused, its message shown,
and the tree put back to the last valid parameters.

A run (Run, Ctrl+R) is a :class:`core.app.runs.FilterRun` whose ``execute`` runs in
a :class:`RunWorker` thread. The worker only emits signals; everything that
touches the document or a widget happens here, in the GUI thread: after each
finished frame :meth:`Document.follow_run` shows it (so the 3-D view and the
plots follow the run), and when the thread ends :meth:`Document.finish_run`
stores the run in the project. Cancel (Esc) stops the run after the frame it is
tracking; the frames finished are kept.

The layout fits a laptop's screen (a dock of about 340 x 400 px): the tree takes
the height left and scrolls by itself, with the annealing group open and the
others folded (:data:`EXPANDED_GROUPS`), so particles, layers, α and the seed are
in view; the parameter sets and the Run box keep their small height below it, so
Run and Cancel are always in view. A label says which set the parameters are
(:attr:`Document.parameter_set_text`: a preset, a stored set, or "modified from"
one). Until a run's first frame the progress bar is busy and the status line
says "preparing…"; the frames/s shown is :func:`core.app.runs.frames_per_second`,
the figure the Run plots' table shows. The window calls :meth:`FilterPanel.let_go`
when the user moves the frame during a run: *Follow* is unticked for that run.
"""

from __future__ import annotations

import html
import os
import sys

from PySide6.QtCore import Qt, QThread, QTimer, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QProgressBar,
    QPushButton,
    QSizePolicy,
    QSpinBox,
    QToolButton,
    QVBoxLayout,
    QWidget,
)
from pyqtgraph.parametertree import Parameter, ParameterTree

from core.app.modes import by_priority
from core.app.runs import parameter_groups, with_value
from wombat_gui.turns import TURNS

#: pyqtgraph parameter types of the schema's field kinds
PG_TYPES = {"int": "int", "float": "float", "bool": "bool", "choice": "list", "text": "str", "info": "str"}

#: Python's thread switch interval while a run is going, seconds (the default is 0.005). The worker
#: holds the GIL most of the time; every call into Qt from the GUI thread gives the GIL up and must
#: wait up to one interval to get it back, so a redraw of a few hundred calls would take seconds
#: at the default. The worker loses a few per cent of its speed to the extra switches.
RUN_SWITCH_INTERVAL = 0.0005

#: The groups of the tree shown open; the others start folded (a click opens them, and they stay as the
#: user leaves them): the annealing's particles, layers, survival rate and seed are what a user changes
#: most, and with the others folded they are in view without scrolling in a dock of 340 x 400 px.
EXPANDED_GROUPS = ("annealing",)

#: The tree's least height (px) and the width of its value column (px; the titles take the rest).
TREE_MIN_HEIGHT = 120
VALUE_COLUMN_WIDTH = 120

#: The progress bar's text while frames are tracked, and while the run prepares (busy, no range).
PROGRESS_FORMAT = "%v / %m frames"
PREPARING_FORMAT = "preparing…"

#: The Start choice: the best available start ("default": a gold pose, else the truth, else the rest pose),
#: then the start modes in the order it tries them (and the start from the volume, "auto", which it never takes).
DEFAULT_CHOICE = "default"
INIT_CHOICES = ((DEFAULT_CHOICE, "best available"), *((m.name, m.label) for m in by_priority()))


def run_threads() -> int:
    """Threads for a run's kernels: all cores but one, which is left to the window (redraws, input)."""
    return max(1, (os.cpu_count() or 2) - 1)


class RunWorker(QThread):
    """Runs one :class:`core.app.runs.FilterRun` and reports each finished frame; touches no widget."""

    frame_done = Signal(int)

    def __init__(self, job, parent=None):
        super().__init__(parent)
        self.job = job

    def run(self) -> None:
        self.job.execute(on_frame=self.frame_done.emit)


def _tree_options(field) -> dict:
    opts = {
        "name": field.name,
        "title": field.label,
        "type": PG_TYPES[field.kind],
        "value": field.value,
        "tip": field.tip,
        "default": None,  # no reset button per row: it would reset to the value the tree was built with
    }
    if field.kind == "choice":
        opts["limits"] = list(field.choices)
    elif field.kind == "info":
        opts["readonly"] = True
    elif field.kind == "float":
        opts["step"] = 0.01 if abs(float(field.value)) < 1 else 0.1
        opts["decimals"] = 4
    return opts


#: The status line's note once *Follow* let go of the run.
LET_GO_NOTE = "Follow off: you moved the frame"


def _rate(job) -> str:
    """A run's speed for the status line: :func:`core.app.runs.frames_per_second` (as the table of runs
    shows it), and the wall time since it began, preparation included."""
    return f"{job.frames_per_second():.2f} frames/s (tracking; {job.elapsed():.1f} s in all)"


def _group_title(key: str, title: str, items) -> str:
    """A group's title; the rasterisation's says the voxel size, so it is read with the group folded."""
    if key == "rasterisation" and items and items[0].value != "–":
        return f"{title} ({items[0].value} voxels)"
    return title


class FilterPanel(QWidget):
    """Parameter tree, parameter sets, frame range, Run / Cancel and the run's progress."""

    run_started = Signal()
    run_ended = Signal(str)  # the run's status: finished, cancelled, failed
    needs_file = Signal(str)  # the project has no file yet, which the named action needs: the window offers Save As

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        self.worker: RunWorker | None = None
        self._syncing = False
        self._project = None
        self._let_go = False  # Follow was unticked because the user moved the frame during the run
        self.last_job = None  # the last run that ended (for its figures)
        # no scroll area around the panel: the tree takes the height left and scrolls by itself, the
        # sets and the Run box below it keep their (small) height, so Run is always in view
        outer = QVBoxLayout(self)
        outer.setContentsMargins(4, 4, 4, 4)
        outer.setSpacing(4)

        self.params = Parameter.create(name="filter", type="group", children=[])
        self.tree = ParameterTree(showHeader=False)
        self.tree.setMinimumHeight(TREE_MIN_HEIGHT)
        self.tree.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        header = self.tree.header()
        header.setStretchLastSection(False)
        header.setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)  # long titles elide; the tip says all
        header.setSectionResizeMode(1, QHeaderView.ResizeMode.Fixed)
        header.resizeSection(1, VALUE_COLUMN_WIDTH)
        self.tree.setParameters(self.params, showTop=False)
        outer.addWidget(self.tree, 1)
        self.message = QLabel()
        self.message.setWordWrap(True)
        self.message.setStyleSheet("color: #b00020;")
        self.message.setVisible(False)
        outer.addWidget(self.message)

        sets = QGroupBox("Parameter sets (stored in the project)")
        grid = QGridLayout(sets)
        grid.setContentsMargins(4, 2, 4, 2)
        grid.setVerticalSpacing(2)
        self.active_label = QLabel()
        self.active_label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)  # never widens
        self.active_label.setToolTip("the parameter set the current parameters equal")
        grid.addWidget(self.active_label, 0, 0, 1, 4)
        self.set_combo = QComboBox()
        self.set_combo.setEditable(True)
        # as wide as the dock allows, never wider: a long name is cut, and the tooltip shows it whole
        self.set_combo.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.set_combo.setMinimumContentsLength(8)
        self.set_combo.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        # tool buttons: narrower than push buttons, so the combo box keeps the room for a set's name
        self.save_set_button, self.load_set_button, self.delete_set_button = (
            QToolButton(text=t) for t in ("Store", "Load", "Delete")
        )
        self.save_set_button.setToolTip("store the current parameters under the name typed (in the project file)")
        self.load_set_button.setToolTip("make the set picked the current parameters")
        self.delete_set_button.setToolTip("remove the set picked from the project (the presets stay)")
        grid.addWidget(self.set_combo, 1, 0)
        grid.addWidget(self.load_set_button, 1, 1)
        grid.addWidget(self.save_set_button, 1, 2)
        grid.addWidget(self.delete_set_button, 1, 3)
        grid.setColumnStretch(0, 1)
        self.save_set_button.clicked.connect(lambda: self.save_set(self.set_combo.currentText()))
        self.load_set_button.clicked.connect(lambda: self.load_set(self.set_combo.currentText()))
        self.delete_set_button.clicked.connect(lambda: self.delete_set(self.set_combo.currentText()))
        self.set_combo.currentTextChanged.connect(self._on_set_text)
        outer.addWidget(sets)

        run = QGroupBox("Run")
        grid = QGridLayout(run)
        grid.setContentsMargins(4, 2, 4, 2)
        grid.setVerticalSpacing(2)
        self.from_spin, self.to_spin = QSpinBox(), QSpinBox()
        self.from_spin.setToolTip("first frame of the run")
        self.to_spin.setToolTip("last frame of the run (included)")
        self.from_current_button = QPushButton("From current")
        self.from_current_button.setToolTip("run from the current frame to the end")
        self.from_current_button.clicked.connect(self.range_from_current)
        row = QHBoxLayout()
        row.addWidget(QLabel("Frames"))
        row.addWidget(self.from_spin)
        row.addWidget(QLabel("to"))
        row.addWidget(self.to_spin)
        row.addWidget(self.from_current_button)
        grid.addLayout(row, 0, 0, 1, 2)
        self.init_combo = QComboBox()
        for key, text in INIT_CHOICES:
            self.init_combo.addItem(text, key)
        self.init_combo.setToolTip(
            "the pose the run starts from at its first frame (best available: a gold pose there, "
            "else the truth by inverse kinematics, else the rest pose; from the volume: the pose found in "
            "the first frame's voxels alone, facing any way)"
        )
        self.adapt_check = QCheckBox("Adapt model")
        self.adapt_check.setToolTip(
            "adapt the model to the subject: scale the segment lengths to the truth joints of the first frame"
        )
        self.follow_check = QCheckBox("Follow")
        self.follow_check.setChecked(True)
        self.follow_check.setToolTip(
            "show each frame in the 3-D view as it is finished (moving the frame yourself during a run turns it off)"
        )
        self.follow_check.toggled.connect(self._on_follow_toggled)
        row = QHBoxLayout()
        row.addWidget(QLabel("Start"))
        row.addWidget(self.init_combo, 1)
        row.addWidget(self.adapt_check)
        grid.addLayout(row, 1, 0, 1, 2)
        self.run_button = QPushButton("Run")
        self.run_button.setToolTip("run the filter over the frames (Ctrl+R)")
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setToolTip("stop after the frame being tracked; the frames finished are kept (Esc)")
        self.run_button.clicked.connect(self.start)
        self.cancel_button.clicked.connect(self.cancel)
        row = QHBoxLayout()
        row.addWidget(self.follow_check)
        row.addWidget(self.run_button, 1)
        row.addWidget(self.cancel_button, 1)
        grid.addLayout(row, 2, 0, 1, 2)
        self.progress = QProgressBar()
        self.progress.setFormat(PROGRESS_FORMAT)
        self.progress.setMaximumHeight(18)
        self.progress.setVisible(False)  # shown from the first run on
        grid.addWidget(self.progress, 3, 0, 1, 2)
        self.status = QLabel("")
        self.status.setWordWrap(True)
        self.status.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        grid.addWidget(self.status, 4, 0, 1, 2)
        outer.addWidget(run)

        # a finished frame is taken in from a timer, not straight from the worker's queued signal:
        # frames that finish while the window is busy are taken in together, and the redraws they
        # cause run in later turns of the event loop, with input and timers served in between
        self._follow = QTimer(self)
        self._follow.setSingleShot(True)
        self._follow.setInterval(1)
        # and in a turn of the event loop of its own (:data:`wombat_gui.run_plots.TURNS`): not in the same
        # turn as the 3-D view's render or the plots' redraw, so that input is served in between
        self._follow.timeout.connect(lambda: TURNS.call(self, self._take_frames))
        self._clock = QTimer(self)  # the elapsed time and rate while a run is going
        self._clock.setInterval(500)
        self._clock.timeout.connect(self._show_progress)
        self.params.sigTreeStateChanged.connect(self._on_tree_change)
        document.project_changed.connect(self._on_project)
        document.parameters_changed.connect(self.refresh_parameters)
        document.frame_changed.connect(lambda _k: self._update_buttons())
        self._on_project()

    # -- parameters --------------------------------------------------------------------
    def refresh_parameters(self) -> None:
        """Show the document's parameters (signals blocked: no feedback).

        When the groups and fields are those shown, the values are set in place, so
        the groups stay open or folded as the user left them and the tree keeps its
        scroll position; otherwise the tree is built again (:data:`EXPANDED_GROUPS`
        open, the rest folded, a group the user opened or folded kept so).
        """
        doc = self.doc
        groups = []
        if doc.project is not None:
            vs = None if doc.grid is None else doc.grid.voxel_size
            groups = parameter_groups(doc.project.parameters, vs)
        shape = [(key, [f.name for f in items]) for key, _t, items in groups]
        shown = [(g.name(), [c.name() for c in g.children()]) for g in self.params.children()]
        self._syncing = True
        try:
            if shape == shown and groups:
                for key, title, items in groups:
                    group = self.params.child(key)
                    group.setOpts(title=_group_title(key, title, items))
                    for f in items:
                        item = group.child(f.name)
                        if item.value() != f.value:
                            item.setValue(f.value)
            else:
                expanded = {g.name(): g.opts.get("expanded", True) for g in self.params.children()}
                self.params.clearChildren()
                for key, title, items in groups:
                    self.params.addChild(
                        {
                            "name": key,
                            "title": _group_title(key, title, items),
                            "type": "group",
                            "expanded": expanded.get(key, key in EXPANDED_GROUPS),
                            "syncExpanded": True,  # the user's folding is kept in the parameter's opts
                            "children": [_tree_options(f) for f in items],
                        }
                    )
        finally:
            self._syncing = False
        self._refresh_sets()

    def parameter(self, group: str, name: str) -> Parameter:
        """The tree item of ``group.name`` (e.g. ``("annealing", "particles")``)."""
        return self.params.child(group, name)

    def set_parameter(self, group: str, name: str, value) -> bool:
        """Edit one parameter as the tree does; ``False`` when refused (the message is shown)."""
        self.parameter(group, name).setValue(value)
        return not self.message.text()

    def _on_tree_change(self, _root, changes) -> None:
        if self._syncing or self.doc.project is None:
            return
        for param, change, value in changes:
            if change != "value":
                continue
            parent = param.parent()
            if parent is None or parent is self.params or parent.name() == "rasterisation":
                continue
            try:
                new = with_value(self.doc.project.parameters, parent.name(), param.name(), value)
            except ValueError as exc:
                self._say(f"Refused: {exc}")
                self.message.setToolTip(str(exc))
                QTimer.singleShot(0, self, self._revert)  # not inside pyqtgraph's own change handling; never once gone
                return
            self._say("")
            if new != self.doc.project.parameters:
                self.doc.set_parameters(new)

    def _say(self, text: str) -> None:
        """Show ``text`` under the tree in red (``""``: nothing, and the line takes no room)."""
        self.message.setText(text)
        self.message.setVisible(bool(text))

    def _revert(self) -> None:
        """Put the tree back to the document's (last valid) parameters, keeping the message."""
        if self.doc.project is None:
            return
        groups = {key: items for key, _t, items in parameter_groups(self.doc.project.parameters)}
        self._syncing = True
        try:
            for key, items in groups.items():
                for f in items:
                    item = self.parameter(key, f.name)
                    if item.value() != f.value:
                        item.setValue(f.value)
        finally:
            self._syncing = False

    # -- parameter sets ------------------------------------------------------------------
    def _refresh_sets(self) -> None:
        text = self.set_combo.currentText()
        self.set_combo.blockSignals(True)
        self.set_combo.clear()
        self.set_combo.addItems(self.doc.parameter_sets)
        self.set_combo.setEditText(text if text else "")
        self.set_combo.blockSignals(False)
        self._on_set_text(self.set_combo.currentText())
        self._show_active_set()

    def _show_active_set(self) -> None:
        """The label over the sets: which set the current parameters equal, or the one they were changed from."""
        doc = self.doc
        text = doc.parameter_set_text
        if not text:
            self.active_label.setText("")
            self.active_label.setToolTip("")
            return
        if doc.active_parameter_set is not None:
            tip = f"the current parameters are the set {text!r}"
        elif doc.modified_from is not None:
            tip = f"the current parameters are the set {doc.modified_from!r} with changes (Store keeps them)"
        else:
            tip = "the current parameters equal no stored set and no preset (Store keeps them)"
        self.active_label.setText(f"Current: <b>{html.escape(text)}</b>")
        self.active_label.setToolTip(tip)

    def _on_set_text(self, text: str) -> None:
        self.set_combo.setToolTip(
            (f"{text}\n" if text else "") + "pick a set to load, or type a new name to store the current parameters"
        )
        self._update_buttons()

    def save_set(self, name: str) -> bool:
        name = name.strip()
        if not name:
            self._say("Type a name for the parameter set first.")
            return False
        ok = self.doc.save_parameter_set(name)
        if ok:
            self.set_combo.setEditText(name)
            self.status.setText(f"stored the parameter set {name!r} in the project")
        return ok

    def load_set(self, name: str) -> bool:
        ok = self.doc.load_parameter_set(name.strip())
        if ok:
            self._say("")
            self.status.setText(f"loaded the parameter set {name.strip()!r} (unsaved until File > Save)")
        return ok

    def delete_set(self, name: str) -> bool:
        ok = self.doc.delete_parameter_set(name.strip())
        if ok:
            self.set_combo.setEditText("")
        return ok

    # -- frame range -----------------------------------------------------------------------
    def _on_project(self) -> None:
        if self.doc.project is not None and self.doc.project is self._project:
            return  # the same project (e.g. the shown run's model changed): nothing to rebuild
        self._project = self.doc.project
        if not self.running:
            n = self.doc.n_frames
            for spin in (self.from_spin, self.to_spin):
                spin.setRange(0, max(0, n - 1))
            self.from_spin.setValue(0)
            self.to_spin.setValue(max(0, n - 1))
            self.adapt_check.setChecked(self.doc.truth is not None)
            self.adapt_check.setEnabled(self.doc.truth is not None)
            self._say("")
        self.refresh_parameters()

    def range_from_current(self) -> None:
        self.from_spin.setValue(self.doc.frame)
        self.to_spin.setValue(max(0, self.doc.n_frames - 1))

    def set_range(self, first: int, last: int) -> None:
        """Run frames ``first`` to ``last`` (both included)."""
        self.from_spin.setValue(int(first))
        self.to_spin.setValue(int(last))

    # -- running ---------------------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self.worker is not None

    def start(self) -> bool:
        """Start a run over the frame range with the current parameters; ``False`` if it cannot start."""
        if self.running or self.doc.project is None:
            return False
        if self.doc.untitled:  # a run is stored beside the project file: the window offers Save As
            self.needs_file.emit("run the filter")
            return False
        first, last = self.from_spin.value(), self.to_spin.value()
        if last < first:
            self.doc.error.emit(f"The frame range {first} to {last} is empty.")
            return False
        init = self.init_combo.currentData()
        job = self.doc.start_run(
            first,
            last + 1,
            init=None if init == DEFAULT_CHOICE else init,
            adapt=self.adapt_check.isChecked() and self.doc.truth is not None,
            threads=run_threads(),
        )
        if job is None:
            return False
        self.worker = RunWorker(job, self)
        self.worker.frame_done.connect(self._on_frame_done)
        self.worker.finished.connect(self._worker_ended)
        self._frames = last - first + 1
        self._let_go = False
        self.progress.setVisible(True)
        self._set_busy(True)  # until the first frame: preparing takes seconds and shows no count
        self.status.setText(f"{job.name}: preparing… (the model, the first pose, rasterising)")
        self._update_buttons()
        self._clock.start()
        self._switch_interval = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch_interval, RUN_SWITCH_INTERVAL))
        self.worker.start()
        self.run_started.emit()
        return True

    def cancel(self) -> bool:
        """Ask the run to stop after its current frame; ``False`` when no run is going."""
        if not self.running:
            return False
        self.worker.job.cancel()
        self.status.setText(f"{self.worker.job.name}: cancelling after this frame…")
        self._update_buttons()
        return True

    def wait(self, ms: int | None = None) -> bool:
        """Block until the worker thread ends (for closing the window); ``True`` when it has."""
        if self.worker is None:
            return True
        return self.worker.wait() if ms is None else self.worker.wait(int(ms))

    def shutdown(self) -> None:
        """Cancel a run, wait for it and record what it finished (the window is closing)."""
        if self.worker is not None:
            self.worker.job.cancel()
            self.worker.wait()
            self._on_worker_finished()

    def _on_frame_done(self, _k: int) -> None:
        if self.worker is not None and not self._follow.isActive() and not TURNS.pending(self._take_frames):
            self._follow.start()

    def _take_frames(self) -> None:
        if self.worker is None:
            return
        self.doc.follow_run(show=self.follow_check.isChecked())
        self._show_progress()

    def _set_busy(self, busy: bool) -> None:
        """The progress bar busy (no range: it moves to and fro) while the run prepares, else counting frames."""
        if busy:
            self.progress.setRange(0, 0)
            self.progress.setFormat(PREPARING_FORMAT)
        else:
            self.progress.setRange(0, getattr(self, "_frames", 0))
            self.progress.setFormat(PROGRESS_FORMAT)

    @property
    def preparing(self) -> bool:
        """A run is going and has not finished its first frame yet (the progress bar is busy)."""
        return self.worker is not None and self.worker.job.done == 0

    def _show_progress(self) -> None:
        if self.worker is None:
            return
        job = self.worker.job
        done = job.done
        if done == 0:
            secs = job.elapsed()
            if secs >= 1 and not job.cancel_requested:
                self.status.setText(f"{job.name}: preparing… ({secs:.0f} s; the model, the first pose, rasterising)")
            return
        if self.progress.maximum() == 0:
            self._set_busy(False)
        self.progress.setValue(done)
        snap = self.doc.runs.get(job.name)
        last = "" if snap is None or len(snap) == 0 else f", at frame {int(snap.frames[-1])}"
        state = "cancelling after this frame" if job.cancel_requested else "running"
        note = f" — {LET_GO_NOTE}" if self._let_go else ""
        self.status.setText(f"{job.name}: {state}{last}, {_rate(job)}{note}")

    def let_go(self) -> bool:
        """The user moved the frame during a run: untick *Follow* (for this run), so that the next
        finished frame does not take the view back; ``False`` when there is nothing to let go of.

        The window calls this when the user moves the timeline or steps the frame.
        *Follow* comes back ticked for the next run.
        """
        if self.worker is None or not self.follow_check.isChecked():
            return False
        self._let_go = True
        self.follow_check.setChecked(False)
        self.status.setText(f"{self.worker.job.name}: {LET_GO_NOTE}")
        return True

    def _on_follow_toggled(self, on: bool) -> None:
        if on:
            self._let_go = False

    def _worker_ended(self) -> None:
        """The worker's thread ended: record the run in a turn of the event loop of its own, after the
        frames taken in last and their redraws, with input served in between."""
        TURNS.call(self, self._on_worker_finished)

    def _on_worker_finished(self) -> None:
        worker, self.worker = self.worker, None
        if worker is None:
            return
        self._clock.stop()
        self._follow.stop()
        TURNS.cancel(self._take_frames)
        self.last_job = worker.job
        sys.setswitchinterval(getattr(self, "_switch_interval", sys.getswitchinterval()))
        job = worker.job
        self.doc.finish_run(show=self.follow_check.isChecked())
        worker.deleteLater()
        done = job.done
        self._set_busy(False)
        self.progress.setValue(done)
        if self._let_go:  # unticked by a move of the frame during this run only
            self._let_go = False
            self.follow_check.setChecked(True)
        if job.status == "failed":
            self.status.setText(f"{job.name}: failed — {job.error}")
        elif done == 0:
            self.status.setText(f"{job.name}: {job.status} before the first frame (nothing stored)")
        else:
            self.status.setText(f"{job.name}: {job.status}, {done} of {job.total} frames, {_rate(job)} — stored")
        self._update_buttons()
        self.run_ended.emit(job.status)

    def _update_buttons(self) -> None:
        has = self.doc.project is not None
        going = self.running
        self.run_button.setEnabled(has and not going)
        self.cancel_button.setEnabled(going and not self.worker.job.cancel_requested)
        for w in (self.from_spin, self.to_spin, self.from_current_button, self.init_combo, self.adapt_check, self.tree):
            w.setEnabled(has and not going)
        name = self.set_combo.currentText().strip() if has else ""
        self.save_set_button.setEnabled(has and not going)
        self.load_set_button.setEnabled(has and not going and name in self.doc.parameter_sets)
        self.delete_set_button.setEnabled(has and name in self.doc.project.parameter_sets)
