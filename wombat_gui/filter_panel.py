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
"""

from __future__ import annotations

import os
import sys

from PySide6.QtCore import QThread, QTimer, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFrame,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QScrollArea,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)
from pyqtgraph.parametertree import Parameter, ParameterTree

from core.app.modes import by_priority
from core.app.runs import parameter_groups, with_value

#: pyqtgraph parameter types of the schema's field kinds
PG_TYPES = {"int": "int", "float": "float", "bool": "bool", "choice": "list", "text": "str", "info": "str"}

#: Python's thread switch interval while a run is going, seconds (the default is 0.005). The worker
#: holds the GIL most of the time; every call into Qt from the GUI thread gives the GIL up and must
#: wait up to one interval to get it back, so a redraw of a few hundred calls would take seconds
#: at the default. The worker loses a few per cent of its speed to the extra switches.
RUN_SWITCH_INTERVAL = 0.0005

#: The Start choice: "auto", then the start modes in the order "auto" tries them.
INIT_CHOICES = (("auto", "auto"), *((m.name, m.label) for m in by_priority()))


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
    }
    if field.kind == "choice":
        opts["limits"] = list(field.choices)
    elif field.kind == "info":
        opts["readonly"] = True
    elif field.kind == "float":
        opts["step"] = 0.01 if abs(float(field.value)) < 1 else 0.1
        opts["decimals"] = 4
    return opts


class FilterPanel(QWidget):
    """Parameter tree, parameter sets, frame range, Run / Cancel and the run's progress."""

    run_started = Signal()
    run_ended = Signal(str)  # the run's status: finished, cancelled, failed

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        self.worker: RunWorker | None = None
        self._syncing = False
        self._project = None
        self.last_job = None  # the last run that ended (for its figures)
        top = QVBoxLayout(self)
        top.setContentsMargins(0, 0, 0, 0)
        # everything scrolls, so the dock's minimum size (and the window's) stays small
        self.scroll = QScrollArea()
        self.scroll.setWidgetResizable(True)
        self.scroll.setFrameShape(QFrame.Shape.NoFrame)
        top.addWidget(self.scroll)
        content = QWidget()
        outer = QVBoxLayout(content)
        outer.setContentsMargins(4, 4, 4, 4)

        self.params = Parameter.create(name="filter", type="group", children=[])
        self.tree = ParameterTree(showHeader=False)
        self.tree.setMinimumHeight(160)
        self.tree.setParameters(self.params, showTop=False)
        outer.addWidget(self.tree, 1)
        self.message = QLabel()
        self.message.setWordWrap(True)
        self.message.setStyleSheet("color: #b00020;")
        outer.addWidget(self.message)

        sets = QGroupBox("Parameter sets (stored in the project)")
        grid = QGridLayout(sets)
        grid.setContentsMargins(4, 2, 4, 2)
        self.set_combo = QComboBox()
        self.set_combo.setEditable(True)
        self.set_combo.setToolTip("pick a set to load, or type a new name to store the current parameters")
        self.save_set_button = QPushButton("Store")
        self.load_set_button = QPushButton("Load")
        self.delete_set_button = QPushButton("Delete")
        grid.addWidget(self.set_combo, 0, 0)
        grid.addWidget(self.save_set_button, 0, 1)
        grid.addWidget(self.load_set_button, 0, 2)
        grid.addWidget(self.delete_set_button, 0, 3)
        grid.setColumnStretch(0, 1)
        for b in (self.save_set_button, self.load_set_button, self.delete_set_button):
            b.setMaximumWidth(64)
        self.save_set_button.clicked.connect(lambda: self.save_set(self.set_combo.currentText()))
        self.load_set_button.clicked.connect(lambda: self.load_set(self.set_combo.currentText()))
        self.delete_set_button.clicked.connect(lambda: self.delete_set(self.set_combo.currentText()))
        self.set_combo.currentTextChanged.connect(lambda _t: self._update_buttons())
        outer.addWidget(sets)

        run = QGroupBox("Run")
        grid = QGridLayout(run)
        grid.setContentsMargins(4, 2, 4, 2)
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
            "the pose the run starts from at its first frame (auto: a gold pose there, "
            "else the truth by inverse kinematics, else the rest pose)"
        )
        self.adapt_check = QCheckBox("Adapt model")
        self.adapt_check.setToolTip(
            "adapt the model to the subject: scale the segment lengths to the truth joints of the first frame"
        )
        self.follow_check = QCheckBox("Follow")
        self.follow_check.setChecked(True)
        self.follow_check.setToolTip("show each frame in the 3-D view as it is finished")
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
        self.progress.setFormat("%v / %m frames")
        grid.addWidget(self.progress, 3, 0, 1, 2)
        self.status = QLabel("")
        self.status.setWordWrap(True)
        grid.addWidget(self.status, 4, 0, 1, 2)
        outer.addWidget(run)
        self.scroll.setWidget(content)

        # a finished frame is taken in from a timer, not straight from the worker's queued signal:
        # frames that finish while the window is busy are taken in together, and the redraws they
        # cause run in later turns of the event loop, with input and timers served in between
        self._follow = QTimer(self)
        self._follow.setSingleShot(True)
        self._follow.setInterval(1)
        self._follow.timeout.connect(self._take_frames)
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
        """Rebuild the tree from the document's parameters (signals blocked: no feedback)."""
        doc = self.doc
        self._syncing = True
        try:
            self.params.clearChildren()
            if doc.project is not None:
                vs = None if doc.grid is None else doc.grid.voxel_size
                for key, title, items in parameter_groups(doc.project.parameters, vs):
                    self.params.addChild(
                        {"name": key, "title": title, "type": "group", "children": [_tree_options(f) for f in items]}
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
                self.message.setText(f"Refused: {exc}")
                self.message.setToolTip(str(exc))
                QTimer.singleShot(0, self, self._revert)  # not inside pyqtgraph's own change handling; never once gone
                return
            self.message.setText("")
            if new != self.doc.project.parameters:
                self.doc.set_parameters(new)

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
        self._update_buttons()

    def save_set(self, name: str) -> bool:
        name = name.strip()
        if not name:
            self.message.setText("Type a name for the parameter set first.")
            return False
        ok = self.doc.save_parameter_set(name)
        if ok:
            self.set_combo.setEditText(name)
            self.status.setText(f"stored the parameter set {name!r} in the project")
        return ok

    def load_set(self, name: str) -> bool:
        ok = self.doc.load_parameter_set(name.strip())
        if ok:
            self.message.setText("")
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
            self.message.setText("")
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
        first, last = self.from_spin.value(), self.to_spin.value()
        if last < first:
            self.doc.error.emit(f"The frame range {first} to {last} is empty.")
            return False
        init = self.init_combo.currentData()
        job = self.doc.start_run(
            first,
            last + 1,
            init=None if init == "auto" else init,
            adapt=self.adapt_check.isChecked() and self.doc.truth is not None,
            threads=run_threads(),
        )
        if job is None:
            return False
        self.worker = RunWorker(job, self)
        self.worker.frame_done.connect(self._on_frame_done)
        self.worker.finished.connect(self._on_worker_finished)
        self.progress.setRange(0, last - first + 1)
        self.progress.setValue(0)
        self.status.setText(f"{job.name}: preparing (model, first pose, rasterising)…")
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
        if self.worker is not None and not self._follow.isActive():
            self._follow.start()

    def _take_frames(self) -> None:
        if self.worker is None:
            return
        self.doc.follow_run(show=self.follow_check.isChecked())
        self._show_progress()

    def _show_progress(self) -> None:
        if self.worker is None:
            return
        job = self.worker.job
        done = job.done
        self.progress.setValue(done)
        if done == 0:
            return
        snap = self.doc.runs.get(job.name)
        last = "" if snap is None or len(snap) == 0 else f", at frame {int(snap.frames[-1])}"
        state = "cancelling after this frame" if job.cancel_requested else "running"
        self.status.setText(f"{job.name}: {state}{last}, {job.frames_per_second():.2f} frames/s")

    def _on_worker_finished(self) -> None:
        worker, self.worker = self.worker, None
        if worker is None:
            return
        self._clock.stop()
        self._follow.stop()
        self.last_job = worker.job
        sys.setswitchinterval(getattr(self, "_switch_interval", sys.getswitchinterval()))
        job = worker.job
        self.doc.finish_run(show=self.follow_check.isChecked())
        worker.deleteLater()
        done, fps = job.done, job.frames_per_second()
        self.progress.setValue(done)
        if job.status == "failed":
            self.status.setText(f"{job.name}: failed — {job.error}")
        elif done == 0:
            self.status.setText(f"{job.name}: {job.status} before the first frame (nothing stored)")
        else:
            self.status.setText(
                f"{job.name}: {job.status}, {done} of {job.total} frames, {fps:.2f} frames/s — stored in the project"
            )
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
