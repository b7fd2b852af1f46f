"""The Run plots dock: a run's diagnostics as live pyqtgraph plots, and the runs compared in a table.

For the current frame, per annealing layer (in the order searched): the best and
the mean ± std weight (thesis fig. 5.2), the exponent β (fig. 5.6) and the
survival rate achieved against the one asked for (fig. 5.7). Over the sequence:
the weight per frame and, with truth, the mean joint error per frame in cm, with
a line at the current frame. A second run picked under "Compare with" is drawn
dashed in the same plots. The table lists every run of the project with its
errors (:func:`core.app.runs.comparison_rows`: the raw error of :func:`error_table`, the
corrected and aligned errors and the seconds lost of the evaluation protocol on the run's
own model, each header's tooltip saying what it measures, an empty cell's why), frames,
time and key parameters.

The per-frame plots span the frames of the runs drawn (a run going: the frames
it will track), not the whole sequence. The table sorts by any column (numbers as
numbers), shows each run's state (running, finished, stopped, failed: from the
project's run entries) and renames or deletes the selected run (buttons, or the
context menu) through :meth:`Document.rename_run` and :meth:`Document.delete_run`;
the questions it asks are :attr:`RunPlots.ask_text` and :attr:`RunPlots.ask_choice`,
replaceable (the tests answer them without a modal dialog).

The arrays come from :func:`core.app.runs.layer_series` and
:func:`core.app.runs.sequence_series`; this module only draws them. While a run is
followed the redraw is kept short: only curves whose data changed are set, a
growing run has only its new frames evaluated, the y-ranges are rounded out (the
axes are laid out again only when the data leaves them), and the redraw waits for a
turn of the event loop of its own (:data:`TURNS`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QHBoxLayout,
    QInputDialog,
    QLabel,
    QLineEdit,
    QMenu,
    QMessageBox,
    QPushButton,
    QSizePolicy,
    QTableWidget,
    QTableWidgetItem,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from core.evaluate.plot import nice_step
from core.app.runs import (
    COLUMN_TIPS,
    COMPARISON_COLUMNS,
    PROTOCOL_KEYS,
    comparison_rows,
    layer_series,
    sequence_series,
)
from wombat_gui.turns import TURNS

MAIN, OTHER = "#1f5fa8", "#e07b00"
NONE = "(none)"
REDRAW_DELAY_MS = 25
#: The width of the plots' left axes, px (the tick labels and the axis title).
LEFT_AXIS_WIDTH = 48


def frame_span(frames, n_frames: int) -> tuple[float, float]:
    """The x-range of the per-frame plots: the frames of the runs drawn (``frames``: arrays of frame
    numbers), from the first to the last of any of them; the whole sequence when none is drawn. A
    single frame gets half a frame either side."""
    frames = [np.asarray(f) for f in frames if f is not None and len(f)]
    if not frames:
        return 0.0, float(max(1, n_frames - 1))
    lo = float(min(int(f.min()) for f in frames))
    hi = float(max(int(f.max()) for f in frames))
    return (lo - 0.5, hi + 0.5) if hi == lo else (lo, hi)


#: A run's arrays with one entry per frame (the others, e.g. ``partition_of_layer``, are per layer).
PER_FRAME = ("frames", "states", "points", "weights", "diagnostics", "evaluations", "seconds", "recovered")


def nice_range(values) -> tuple[float, float] | None:
    """The y-range of a plot of ``values`` (arrays): their least and greatest finite value rounded out to
    a step of half a power of ten of their span (weights 0.62-0.81: 0.6-0.85); ``None`` without values."""
    parts = [np.ravel(np.asarray(v, dtype=float)) for v in values if v is not None]
    v = np.concatenate(parts) if parts else np.zeros(0)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    lo, hi = float(v.min()), float(v.max())
    span = hi - lo if hi > lo else max(abs(hi), 1.0) * 0.1
    step = 10.0 ** math.floor(math.log10(span)) / 2
    lo, hi = math.floor(lo / step) * step, math.ceil(hi / step) * step
    return (lo, hi + step) if hi <= lo else (lo, hi)


def _frames_from(result, n: int):
    """``result`` from its ``n``-th frame on, as a result of its own."""
    return replace(result, **{f: getattr(result, f)[n:] for f in PER_FRAME})


def _extends(new, old) -> bool:
    """Whether ``new`` is ``old``, perhaps with frames added at the end (the same frames, points and
    weights as far as ``old`` goes)."""
    n = len(old)
    return (
        0 < n <= len(new)
        and np.array_equal(old.frames, new.frames[:n])
        and np.array_equal(old.points, new.points[:n])
        and np.array_equal(old.weights, new.weights[:n])
    )


def _layer_key(series: dict) -> tuple:
    """What a frame's layer curves are drawn from, to tell whether they changed (a few hundred bytes)."""
    return tuple(np.ascontiguousarray(series[k]).tobytes() for k in ("best", "mean", "std", "beta", "alpha"))


def _same(a: tuple, b: tuple) -> bool:
    """Whether two tuples hold the same things: the same objects (identity: results are never compared by
    value), or equal numbers, bytes, text or ``None``."""
    plain = (int, float, str, bytes, type(None))
    return len(a) == len(b) and all(x is y or (type(x) in plain and type(y) in plain and x == y) for x, y in zip(a, b))


#: A run going has its protocol errors evaluated again in the table once it has grown by this part of the
#: frames they were evaluated over (and when it ends).
PROTOCOL_GROWTH = 0.1


def _grows(hit: tuple, source: tuple) -> bool:
    """Whether a cached row (``(source, row, protocol, frames evaluated)``) may keep its protocol errors for
    ``source``: the same run still going, with the same truth and model, grown by less than
    :data:`PROTOCOL_GROWTH`."""
    old, evaluated = hit[0], hit[3]
    n, status = source[1], source[3]
    if status != "running" or old[3] != "running" or not _same(old[2:], source[2:]):
        return False
    return evaluated <= n < evaluated + max(1, math.ceil(PROTOCOL_GROWTH * evaluated))


def _protocol_of(row: dict) -> tuple[dict, dict]:
    """A row's protocol figures and their notes, as :func:`core.app.runs.run_protocol` gives them."""
    return {k: row[k] for k in PROTOCOL_KEYS}, {k: v for k, v in row["notes"].items() if k in PROTOCOL_KEYS}


def _pen(colour, dashed=False, width=2):
    pen = pg.mkPen(colour, width=width)
    if dashed:
        pen.setStyle(Qt.PenStyle.DashLine)
    return pen


def _survival(result) -> float | None:
    try:
        return float(result.meta["params"]["annealing"]["survival"])
    except (KeyError, TypeError, ValueError):
        return None


class RunPlots(QWidget):
    """Live plots of the shown run (and a second one to compare), and the comparison table."""

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        self.compare_name: str | None = None
        self._cache: dict = {}
        self._table_stale = True
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        row = QHBoxLayout()
        self.run_combo = QComboBox()
        self.run_combo.setToolTip("the run shown in the 3-D view and drawn solid")
        self.compare_combo = QComboBox()
        for combo in (self.run_combo, self.compare_combo):
            combo.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToContents)
            combo.setMinimumContentsLength(6)
        self.compare_combo.setToolTip("a second run, drawn dashed")
        self.info = QLabel()
        self.info.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)  # may be cut, never widens
        row.addWidget(QLabel("Run"))
        row.addWidget(self.run_combo)
        row.addWidget(QLabel("Compare with"))
        row.addWidget(self.compare_combo)
        row.addWidget(self.info, 1)
        lay.addLayout(row)
        self.tabs = QTabWidget()
        lay.addWidget(self.tabs, 1)
        self.graphics = pg.GraphicsLayoutWidget()
        self.graphics.setBackground("w")
        self.graphics.setMinimumHeight(160)
        self.tabs.addTab(self.graphics, "Plots")
        self.table_page = QWidget()
        page = QVBoxLayout(self.table_page)
        page.setContentsMargins(0, 2, 0, 0)
        page.setSpacing(2)
        self.table = QTableWidget(0, len(COMPARISON_COLUMNS))
        self.table.setHorizontalHeaderLabels([h for _k, h in COMPARISON_COLUMNS])
        for j, (key, _h) in enumerate(COMPARISON_COLUMNS):
            if key in COLUMN_TIPS:
                self.table.horizontalHeaderItem(j).setToolTip(COLUMN_TIPS[key])
        self.table.verticalHeader().setVisible(False)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        # in the project's order (oldest first) until a click on a header sorts by it (numbers as numbers)
        self.table.horizontalHeader().setSortIndicator(-1, Qt.SortOrder.AscendingOrder)
        self.table.setSortingEnabled(True)
        self.table.horizontalHeader().setSortIndicatorShown(True)
        self.table.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        self.table.customContextMenuRequested.connect(self._table_menu)
        self.table.itemSelectionChanged.connect(self._update_run_buttons)
        self.table.cellDoubleClicked.connect(lambda row, _c: self._show_row(row))
        self.table.setToolTip("click a header to sort; double-click a run to show it; right-click to rename or delete")
        page.addWidget(self.table, 1)
        row = QHBoxLayout()
        self.rename_button = QPushButton("Rename…")
        self.rename_button.setToolTip("give the selected run another name (its file is renamed with it)")
        self.delete_button = QPushButton("Delete…")
        self.delete_button.setToolTip("remove the selected run from the project, with or without its file")
        self.rename_button.clicked.connect(lambda: self.rename_run(self.selected_run()))
        self.delete_button.clicked.connect(lambda: self.delete_run(self.selected_run()))
        row.addWidget(self.rename_button)
        row.addWidget(self.delete_button)
        row.addStretch(1)
        page.addLayout(row)
        self.tabs.addTab(self.table_page, "Compare runs")
        #: the questions the table asks, replaceable (tests answer them without a modal dialog):
        #: ``ask_text(title, label, text) -> str | None`` (``None``: cancelled) and
        #: ``ask_choice(title, text, choices) -> str | None`` (one of ``choices``, ``None``: cancelled)
        self.ask_text = self._ask_text
        self.ask_choice = self._ask_choice
        self._make_plots()
        self.run_combo.currentTextChanged.connect(self._pick_run)
        self.compare_combo.currentTextChanged.connect(self._pick_compare)
        self.tabs.currentChanged.connect(lambda _i: self._refresh_table_if_shown())
        # the document's events only schedule a redraw, a moment later: the changes of one turn of
        # the event loop (a run's new frame is a runs_changed and a frame_changed) draw once, and
        # not in the same turn as the 3-D view's redraw, so that input is served in between
        self._pending: str | None = None
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(REDRAW_DELAY_MS)
        # the redraw itself waits for a turn of the event loop of its own (:data:`TURNS`): when the window
        # is slow, the 3-D view's render and the Filter panel's taking in of a frame, due at about the same
        # time, and this redraw run in different turns, with input and timers served in between
        self._timer.timeout.connect(lambda: TURNS.call(self, self._redraw))
        self._drawn: dict = {}  # curve -> what it shows (a redraw leaves a curve whose data did not change)
        self._rows: dict = {}  # run name -> (what its row was made from, the row)
        document.project_changed.connect(lambda: self._schedule("all"))
        document.runs_changed.connect(lambda: self._schedule("all"))
        document.frame_changed.connect(lambda _k: self._schedule("frame"))
        self.refresh()

    def _schedule(self, what: str) -> None:
        if not self._timer.isActive():
            self._timer.start()
        if self._pending != "all":
            self._pending = what

    def _redraw(self) -> None:
        what, self._pending = self._pending, None
        if what == "all":
            self.refresh()
        elif what == "frame":
            self.refresh_frame()

    def flush(self) -> None:
        """Draw what is scheduled now (tests, screenshots)."""
        if self._pending is not None:
            self._timer.stop()
            TURNS.cancel(self._redraw)
            self._redraw()

    # -- building -----------------------------------------------------------------------
    def _plot(self, col, title, left, bottom, legend=None):
        p = self.graphics.addPlot(row=0, col=col)
        p.setTitle(title, size="8pt", color="#222")
        p.setLabel("left", left, color="#222")
        p.setLabel("bottom", bottom, color="#222")
        p.showGrid(x=True, y=True, alpha=0.25)
        for ax in ("left", "bottom"):
            axis = p.getAxis(ax)
            axis.setTextPen("#222")
            axis.setPen("#666")
            axis.enableAutoSIPrefix(False)  # weights read 0.7, not 700 "(x0.001)"
        # a fixed width: tick labels of another width ("0.8", "0.75") do not lay the plots out again
        p.getAxis("left").setWidth(LEFT_AXIS_WIDTH)
        # numbers at the major ticks only: on a narrow plot (1366 px wide window) the minor ticks' ran together
        p.getAxis("bottom").setStyle(maxTextLevel=0, hideOverlappingLabels=True)
        if legend is not None:
            p.addLegend(
                offset=legend, labelTextColor="#222", labelTextSize="7pt", verSpacing=-6
            )  # no box: a box would hide the curves under it
        return p

    def _make_plots(self) -> None:
        self.layer_plot = self._plot(0, "Weights per layer", "weight", "layer", legend=(-4, -4))
        self.beta_plot = self._plot(1, "β per layer", "β", "layer")
        self.alpha_plot = self._plot(2, "Survival rate per layer", "α achieved", "layer", legend=(-4, 4))
        self.alpha_plot.setYRange(0.0, 1.0, padding=0.02)  # α is in (0, 1); the solve meets it closely
        self.alpha_plot.enableAutoRange(y=False)
        self.weight_plot = self._plot(3, "Weight per frame", "weight", "frame")
        self.error_plot = self._plot(4, "Joint error per frame", "mean error (cm)", "frame")
        # the other plots' y-ranges are set from their data, rounded out (:func:`nice_range`): a new frame
        # rarely changes them, and the axes (costly to lay out again) stay as they are
        for p in (self.layer_plot, self.beta_plot, self.weight_plot, self.error_plot):
            p.enableAutoRange(y=False)
        self._y_ranges: dict = {}
        c = self.curves = {}
        # the shown run: solid
        c["upper"] = pg.PlotDataItem(pen=pg.mkPen(None))
        c["lower"] = pg.PlotDataItem(pen=pg.mkPen(None))
        self.std_fill = pg.FillBetweenItem(c["upper"], c["lower"], brush=pg.mkBrush(31, 95, 168, 50))
        for item in (c["upper"], c["lower"], self.std_fill):
            self.layer_plot.addItem(item)
        c["mean"] = self.layer_plot.plot(pen=_pen(MAIN), name="mean ± std")
        c["best"] = self.layer_plot.plot(
            pen=_pen("#0b2a55"), symbol="o", symbolSize=5, symbolBrush="#0b2a55", symbolPen=None, name="best"
        )
        c["beta"] = self.beta_plot.plot(pen=_pen(MAIN), symbol="o", symbolSize=5, symbolBrush=MAIN, symbolPen=None)
        c["alpha"] = self.alpha_plot.plot(
            pen=_pen(MAIN), symbol="o", symbolSize=5, symbolBrush=MAIN, symbolPen=None, name="achieved"
        )
        self.alpha_target = pg.InfiniteLine(angle=0, pen=_pen("#888", dashed=True, width=1), movable=False)
        self.alpha_plot.addItem(self.alpha_target)
        self.alpha_plot.legend.addItem(pg.PlotDataItem(pen=_pen("#888", dashed=True, width=1)), "asked (α)")
        c["weight"] = self.weight_plot.plot(pen=_pen(MAIN))
        c["error"] = self.error_plot.plot(pen=_pen(MAIN))
        # the run compared with: dashed, orange (the line above the plots says which run is which)
        c["mean2"] = self.layer_plot.plot(pen=_pen(OTHER, True))
        c["best2"] = self.layer_plot.plot(pen=_pen("#8a4300", True))
        c["beta2"] = self.beta_plot.plot(pen=_pen(OTHER, True))
        c["alpha2"] = self.alpha_plot.plot(pen=_pen(OTHER, True))
        c["weight2"] = self.weight_plot.plot(pen=_pen(OTHER, True))
        c["error2"] = self.error_plot.plot(pen=_pen(OTHER, True))
        self.markers = []
        for p in (self.weight_plot, self.error_plot):
            line = pg.InfiniteLine(angle=90, pen=_pen("#c00", width=1), movable=False)
            p.addItem(line)
            self.markers.append(line)
        for p in (self.layer_plot, self.beta_plot, self.alpha_plot):
            p.getAxis("bottom").setTickSpacing(major=5, minor=1)

    # -- the runs -------------------------------------------------------------------------------
    @property
    def run_name(self) -> str | None:
        return self.doc.run_name

    def set_compare(self, name: str | None) -> None:
        """Overlay run ``name`` (``None``: no second run)."""
        self.compare_combo.setCurrentText(NONE if name is None else name)

    def _pick_run(self, name: str) -> None:
        if name and name != NONE and name in self.doc.runs and name != self.doc.run_name:
            self.doc.set_run(name)

    def _pick_compare(self, name: str) -> None:
        self.compare_name = name if name and name != NONE and name in self.doc.runs else None
        self.refresh_plots()

    def _series(self, name):
        """The sequence series of run ``name``, cached while the run is unchanged; a run that grew (the run
        going, at each frame) has only its new frames evaluated (the errors of a frame are its own)."""
        res = self.doc.runs.get(name) if name else None
        if res is None:
            return None
        truth = self.doc.truth
        hit = self._cache.get(name)
        if hit is not None and hit[0] is res and hit[1] is truth:
            return hit[2]
        series = None
        if hit is not None and hit[1] is truth and hit[2] is not None and _extends(res, hit[0]):
            if len(res) == len(hit[0]):  # the same frames (the run going, stored when it ended)
                series = hit[2]
            else:
                tail = sequence_series(_frames_from(res, len(hit[0])), truth)
                if tail is not None:
                    series = {k: np.concatenate([hit[2][k], tail[k]]) for k in hit[2]}
        if series is None:
            series = sequence_series(res, truth)
        self._cache[name] = (res, truth, series)
        return series

    def refresh(self) -> None:
        """The runs changed (or the project): combos, plots and the table."""
        names = list(self.doc.runs)
        for combo, items, current in (
            (self.run_combo, names, self.doc.run_name or ""),
            (self.compare_combo, [NONE] + names, self.compare_name or NONE),
        ):
            combo.blockSignals(True)
            if [combo.itemText(i) for i in range(combo.count())] != items:
                combo.clear()
                combo.addItems(items)
            combo.setCurrentText(current if current in items else (items[0] if items else ""))
            combo.blockSignals(False)
        if self.compare_name not in self.doc.runs:
            self.compare_name = None
        self._cache = {k: v for k, v in self._cache.items() if k in self.doc.runs}
        self._table_stale = True
        self.refresh_plots()
        self._refresh_table_if_shown()

    def _set_curve(self, key: str, source: tuple, x=None, y=None, **kw) -> None:
        """Give curve ``key`` the data ``x, y`` (none: empty), unless it shows ``source`` already (the
        objects it was drawn from, compared by identity): an unchanged curve is not set again."""
        old = self._drawn.get(key)
        if old is not None and _same(old, source):
            return
        self._drawn[key] = source
        if x is None:
            self.curves[key].setData([], [])
        else:
            self.curves[key].setData(x, y, **kw)

    def _planned(self, names) -> list:
        """The frames the run going will track, if it is one of ``names`` (the plots keep its whole range)."""
        job = self.doc.active_run
        if job is None or job.name not in names:
            return []
        stop = job.stop if job.stop is not None else self.doc.n_frames
        return [np.array([job.start, max(job.start, stop - 1)])]

    def refresh_plots(self) -> None:
        """The per-frame plots of the shown run and the compared one, over their frames; then :meth:`refresh_frame`."""
        n = self.doc.n_frames
        truth = self.doc.truth is not None
        self._set_title(self.error_plot, "Joint error per frame" if truth else "Joint error per frame (no truth)")
        names = (self.doc.run_name, self.compare_name)
        series = [(suffix, self._series(name)) for suffix, name in zip(("", "2"), names)]
        frames = [s["frames"] for _x, s in series if s is not None]
        lo, hi = frame_span(frames + (self._planned(names) if frames else []), n)
        if getattr(self, "x_range", None) != (lo, hi):  # (a new range lays the axes out again)
            for p in (self.weight_plot, self.error_plot):
                p.setXRange(lo, hi, padding=0.02)
            self.x_range = (lo, hi)
        for suffix, s in series:
            for key, col in (("weight", "weights"), ("error", "error_cm")):
                if s is None:
                    self._set_curve(key + suffix, (None,))
                else:
                    self._set_curve(key + suffix, (s,), s["frames"].astype(float), s[col], connect="finite")
        shown = [s for _x, s in series if s is not None]
        self._set_y_range(self.weight_plot, [s["weights"] for s in shown])
        self._set_y_range(self.error_plot, [s["error_cm"] for s in shown])
        self.refresh_frame()

    def _set_title(self, plot, title: str) -> None:
        """Title ``plot`` (unless it has that title: a new one lays the plot out again)."""
        if plot.titleLabel.text != title:
            plot.setTitle(title, size="8pt", color="#222")

    def _set_y_range(self, plot, values) -> None:
        """Give ``plot`` the y-range :func:`nice_range` of ``values`` (kept when they have no finite value)."""
        r = nice_range(values)
        if r is not None and self._y_ranges.get(id(plot)) != r:
            plot.setYRange(*r, padding=0.02)
            self._y_ranges[id(plot)] = r

    def refresh_frame(self) -> None:
        """The current frame changed: the layer plots and the frame markers."""
        k = self.doc.frame
        for line in self.markers:
            line.setValue(k)
        main = self.doc.runs.get(self.doc.run_name) if self.doc.run_name else None
        other = self.doc.runs.get(self.compare_name) if self.compare_name else None
        a = layer_series(main, k)
        b = layer_series(other, k)
        # the number padded with figure spaces (as wide as a digit): the title keeps its width from frame to
        # frame, and the plots are not laid out again at each frame of a followed run
        number = str(k).rjust(len(str(max(0, self.doc.n_frames - 1))), "\u2007")
        self._set_title(self.layer_plot, f"Weights per layer, frame {number}")
        source = (None,) if a is None else _layer_key(a)
        if a is None:
            for key in ("best", "mean", "upper", "lower", "beta", "alpha"):
                self._set_curve(key, source)
        else:
            x = a["layer"].astype(float)
            for key, y in (
                ("best", a["best"]),
                ("mean", a["mean"]),
                ("upper", a["mean"] + a["std"]),
                ("lower", a["mean"] - a["std"]),
                ("beta", a["beta"]),
                ("alpha", a["alpha"]),
            ):
                self._set_curve(key, source, x, y)
        source = (None,) if b is None else _layer_key(b)
        for key in ("best", "mean", "beta", "alpha"):
            if b is None:
                self._set_curve(key + "2", source)
            else:
                self._set_curve(key + "2", source, b["layer"].astype(float), b[key])
        target = None if main is None else _survival(main)
        self.alpha_target.setVisible(target is not None)
        if target is not None:
            self.alpha_target.setValue(target)
        self.std_fill.setVisible(a is not None)
        drawn = []  # what the layer plot draws: both runs' best and mean, the shown one's ± std
        if a is not None:
            drawn += [a["best"], a["mean"] + a["std"], a["mean"] - a["std"]]
        if b is not None:
            drawn += [b["best"], b["mean"]]
        self._set_y_range(self.layer_plot, drawn)
        self._set_y_range(self.beta_plot, [x["beta"] for x in (a, b) if x is not None])
        layers = max((len(x["layer"]) for x in (a, b) if x is not None), default=0)
        if layers != getattr(self, "_tick_layers", None):  # a few numbered layers, however many there are
            self._tick_layers = layers
            major = max(1.0, nice_step(layers / 4))
            for plot in (self.layer_plot, self.beta_plot, self.alpha_plot):
                plot.getAxis("bottom").setTickSpacing(major, max(1.0, major / 5))
        text = []
        if main is not None:
            text.append(
                f"<span style='color:{MAIN}'>━ {self.doc.run_name}</span>: {len(main)} frames"
                + ("" if a is not None else f", none at {k}")
            )
        if other is not None:
            text.append(
                f"<span style='color:{OTHER}'>╍ {self.compare_name}</span>: {len(other)} frames"
                + ("" if b is not None else f", none at {k}")
            )
        self.info.setText(
            "&nbsp;&nbsp;&nbsp;&nbsp;".join(text)
            if text
            else "no runs yet: run the filter from the Filter tab (Ctrl+R)"
        )

    # -- the comparison table ---------------------------------------------------------------------
    def _refresh_table_if_shown(self) -> None:
        if self._table_stale and self.tabs.currentWidget() is self.table_page:
            self.refresh_table()

    def refresh_table(self) -> list[dict]:
        """Fill the table from :func:`comparison_rows` of the document's runs; returns the rows.

        The table keeps the column it is sorted by, and the selected run."""
        rows = self._comparison_rows()
        selected = self.selected_run()
        header = self.table.horizontalHeader()
        column, order = header.sortIndicatorSection(), header.sortIndicatorOrder()
        self.table.setSortingEnabled(False)  # (an item set while sorting is on moves its row)
        self.table.setRowCount(len(rows))
        for i, r in enumerate(rows):
            for j, (key, _h) in enumerate(COMPARISON_COLUMNS):
                v = r[key]
                text = "–" if v is None else (f"{v:.2f}" if isinstance(v, float) else str(v))
                item = _Cell(text)
                item.setData(Qt.ItemDataRole.UserRole, v)
                item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEditable)
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                if key == "status" and v in STATUS_COLOURS:
                    item.setForeground(QColor(STATUS_COLOURS[v]))
                if key in r.get("notes", {}):
                    item.setToolTip(r["notes"][key])  # why the cell is empty
                self.table.setItem(i, j, item)
        self.table.setSortingEnabled(True)
        if 0 <= column < self.table.columnCount():
            self.table.sortItems(column, order)
        self.table.resizeColumnsToContents()
        self._select(selected)
        self._table_stale = False
        self.rows = rows
        self._update_run_buttons()
        return rows

    def _comparison_rows(self) -> list[dict]:
        """:func:`comparison_rows` of the document's runs, each row made again only when its run changed
        (a run going changes at each frame; the others' errors are not evaluated again), its model or the
        truth. The protocol's errors come without joint angles (tenths of a second a frame); a run going has
        them evaluated again only when it has grown by :data:`PROTOCOL_GROWTH` of its frames (its per-frame
        rigid alignments cost about 0.15 ms a frame) or ends, so that a long run costs a few ms a frame."""
        truth, statuses = self.doc.truth, self.doc.run_statuses
        rows, cache = [], {}
        for name, res in self.doc.runs.items():
            body = self.doc._body_for(name)  # the run's own model (the document keeps it), else the project's
            source = (res, len(res), truth, statuses.get(name), body)
            hit = self._rows.get(name)
            if hit is None or not _same(hit[0], source):
                given = None
                if hit is not None and _grows(hit, source):
                    figures, notes = hit[2]
                    later = f"over the first {hit[3]} frames: evaluated again as the run grows, and when it ends"
                    given = {name: (figures, {**{k: later for k in PROTOCOL_KEYS}, **notes})}
                    evaluated = hit[3]
                else:
                    evaluated = len(res)
                row = comparison_rows({name: res}, truth, statuses, bodies={name: body}, protocol=given)[0]
                protocol = hit[2] if given else _protocol_of(row)
                hit = (source, row, protocol, evaluated)
            cache[name] = hit
            rows.append(hit[1])
        self._rows = cache
        return rows

    def sort_by(self, key: str, descending: bool = False) -> None:
        """Sort the table by the column ``key`` of :data:`COMPARISON_COLUMNS` (as a click on its header does)."""
        column = [k for k, _h in COMPARISON_COLUMNS].index(key)
        order = Qt.SortOrder.DescendingOrder if descending else Qt.SortOrder.AscendingOrder
        self.table.sortItems(column, order)

    def table_values(self) -> list[dict]:
        """The table's cells as ``{column key: value}`` per row (the values behind the text), in the rows' order."""
        out = []
        for i in range(self.table.rowCount()):
            out.append(
                {
                    key: self.table.item(i, j).data(Qt.ItemDataRole.UserRole)
                    for j, (key, _h) in enumerate(COMPARISON_COLUMNS)
                }
            )
        return out

    def _row_name(self, row: int) -> str | None:
        item = self.table.item(row, 0) if row >= 0 else None
        return None if item is None else item.data(Qt.ItemDataRole.UserRole)

    def selected_run(self) -> str | None:
        """The run of the table's selected row (``None``: none selected)."""
        rows = {i.row() for i in self.table.selectedItems()}
        return self._row_name(min(rows)) if rows else None

    def select_run(self, name: str) -> bool:
        """Select the row of run ``name`` (the table is filled first if it is stale); ``False`` if it has none."""
        if self._table_stale:
            self.refresh_table()
        return self._select(name)

    def _select(self, name: str | None) -> bool:
        for i in range(self.table.rowCount()):
            if name is not None and self._row_name(i) == name:
                self.table.selectRow(i)
                return True
        self.table.clearSelection()
        return False

    def _show_row(self, row: int) -> None:
        name = self._row_name(row)
        if name is not None and name in self.doc.runs and name != self.doc.run_name:
            self.doc.set_run(name)

    def _update_run_buttons(self) -> None:
        name = self.selected_run()
        going = self.doc.active_run is not None and self.doc.active_run.name == name
        for b in (self.rename_button, self.delete_button):
            b.setEnabled(name is not None and not going)

    def _table_menu(self, pos) -> None:
        row = self.table.rowAt(pos.y())
        name = self._row_name(row)
        if name is None:
            return
        self.table.selectRow(row)
        going = self.doc.active_run is not None and self.doc.active_run.name == name
        menu = QMenu(self.table)
        show = menu.addAction("Show")
        show.setEnabled(name in self.doc.runs and name != self.doc.run_name)
        show.triggered.connect(lambda: self._show_row(row))
        rename = menu.addAction("Rename…")
        rename.triggered.connect(lambda: self.rename_run(name))
        delete = menu.addAction("Delete…")
        delete.triggered.connect(lambda: self.delete_run(name))
        for action in (rename, delete):
            action.setEnabled(not going)
        self.table_menu = menu  # (tests look at it)
        menu.popup(self.table.viewport().mapToGlobal(pos))

    def rename_run(self, name: str | None) -> bool:
        """Ask for a new name of run ``name`` and rename it (:meth:`Document.rename_run`); ``False`` when
        cancelled or refused (the document says why)."""
        if name is None:
            return False
        new = self.ask_text("Rename run", f"New name of the run {name!r}:", name)
        if new is None or new.strip() == name:
            return False
        new = new.strip()
        ok = self.doc.rename_run(name, new)
        if ok:
            if self.compare_name == name:
                self.compare_name = new
            self.flush()
            self.select_run(new)
        return ok

    def delete_run(self, name: str | None) -> bool:
        """Ask whether to delete run ``name`` with its file or keep the file, and do it
        (:meth:`Document.delete_run`); ``False`` when cancelled or refused."""
        if name is None or self.doc.project is None:
            return False
        entry = self.doc.project.run_entry(name)
        file = "" if entry is None else entry["file"]
        answer = self.ask_choice(
            "Delete run",
            f"Delete the run {name!r} from the project?\nIts file: {file}",
            list(DELETE_CHOICES),
        )
        if answer is None or answer == DELETE_CHOICES[2]:
            return False
        return self.doc.delete_run(name, delete_file=answer == DELETE_CHOICES[0])

    def _ask_text(self, title: str, label: str, text: str) -> str | None:
        value, ok = QInputDialog.getText(self, title, label, QLineEdit.EchoMode.Normal, text)
        return value if ok else None

    def _ask_choice(self, title: str, text: str, choices: list[str]) -> str | None:
        box = QMessageBox(QMessageBox.Icon.Question, title, text, QMessageBox.StandardButton.NoButton, self)
        buttons = {}
        roles = QMessageBox.ButtonRole
        for k, choice in enumerate(choices):
            last = k == len(choices) - 1
            role = roles.RejectRole if last else (roles.DestructiveRole if k == 0 else roles.AcceptRole)
            buttons[box.addButton(choice, role)] = choice
        box.exec()
        return buttons.get(box.clickedButton())


#: The answers of the question before a run is deleted: with its file, keeping it, or not at all.
DELETE_CHOICES = ("Delete the run and its file", "Remove from the project, keep the file", "Cancel")

#: The Status column's colours (finished runs in the text's own colour).
STATUS_COLOURS = {"running": "#1f5fa8", "stopped": "#a05a00", "failed": "#b00020"}


class _Cell(QTableWidgetItem):
    """A table cell that sorts by its value: numbers as numbers, text as text, empty cells last."""

    def __lt__(self, other) -> bool:
        a = self.data(Qt.ItemDataRole.UserRole)
        b = other.data(Qt.ItemDataRole.UserRole)
        if a is None or b is None:  # empty cells last, either way round
            return a is not None
        if isinstance(a, (int, float)) and isinstance(b, (int, float)):
            return a < b
        return str(a) < str(b)
