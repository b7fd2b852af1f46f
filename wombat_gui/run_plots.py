"""The Run plots dock: a run's diagnostics as live pyqtgraph plots, and the runs compared in a table.

For the current frame, per annealing layer (in the order searched): the best and
the mean ± std weight (thesis fig. 5.2), the exponent β (fig. 5.6) and the
survival rate achieved against the one asked for (fig. 5.7). Over the sequence:
the weight per frame and, with truth, the mean joint error per frame in cm, with
a line at the current frame. A second run picked under "Compare with" is drawn
dashed in the same plots. The table lists every run of the project with its
errors (:func:`core.app.runs.comparison_rows`, i.e. :func:`error_table`), frames,
time and key parameters.

The arrays come from :func:`core.app.runs.layer_series` and
:func:`core.app.runs.sequence_series`; this module only draws them.
"""

from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QSizePolicy,
    QTableWidget,
    QTableWidgetItem,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from core.app.runs import COMPARISON_COLUMNS, comparison_rows, layer_series, sequence_series

MAIN, OTHER = "#1f5fa8", "#e07b00"
NONE = "(none)"
REDRAW_DELAY_MS = 25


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
        self.table = QTableWidget(0, len(COMPARISON_COLUMNS))
        self.table.setHorizontalHeaderLabels([h for _k, h in COMPARISON_COLUMNS])
        self.table.verticalHeader().setVisible(False)
        self.tabs.addTab(self.table, "Compare runs")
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
        self._timer.timeout.connect(self._redraw)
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
        """The sequence series of run ``name``, cached while the run is unchanged."""
        res = self.doc.runs.get(name) if name else None
        if res is None:
            return None
        key = (name, id(res), len(res), id(self.doc.truth))
        hit = self._cache.get(name)
        if hit is None or hit[0] != key:
            hit = (key, sequence_series(res, self.doc.truth))
            self._cache[name] = hit
        return hit[1]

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

    def refresh_plots(self) -> None:
        n = self.doc.n_frames
        truth = self.doc.truth is not None
        self.error_plot.setTitle(
            "Joint error per frame" if truth else "Joint error per frame (no truth)", size="8pt", color="#222"
        )
        for p in (self.weight_plot, self.error_plot):
            p.setXRange(0, max(1, n - 1), padding=0.02)
        for suffix, name in (("", self.doc.run_name), ("2", self.compare_name)):
            s = self._series(name)
            for key, col in (("weight", "weights"), ("error", "error_cm")):
                curve = self.curves[key + suffix]
                if s is None:
                    curve.setData([], [])
                else:
                    curve.setData(s["frames"].astype(float), s[col], connect="finite")
        self.refresh_frame()

    def refresh_frame(self) -> None:
        """The current frame changed: the layer plots and the frame markers."""
        k = self.doc.frame
        for line in self.markers:
            line.setValue(k)
        c = self.curves
        main = self.doc.runs.get(self.doc.run_name) if self.doc.run_name else None
        other = self.doc.runs.get(self.compare_name) if self.compare_name else None
        a = layer_series(main, k)
        b = layer_series(other, k)
        self.layer_plot.setTitle(f"Weights per layer, frame {k}", size="8pt", color="#222")
        if a is None:
            for key in ("best", "mean", "upper", "lower", "beta", "alpha"):
                c[key].setData([], [])
        else:
            x = a["layer"].astype(float)
            c["best"].setData(x, a["best"])
            c["mean"].setData(x, a["mean"])
            c["upper"].setData(x, a["mean"] + a["std"])
            c["lower"].setData(x, a["mean"] - a["std"])
            c["beta"].setData(x, a["beta"])
            c["alpha"].setData(x, a["alpha"])
        for key in ("best", "mean", "beta", "alpha"):
            if b is None:
                c[key + "2"].setData([], [])
            else:
                c[key + "2"].setData(b["layer"].astype(float), b[key])
        target = None if main is None else _survival(main)
        self.alpha_target.setVisible(target is not None)
        if target is not None:
            self.alpha_target.setValue(target)
        self.std_fill.setVisible(a is not None)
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
        if self._table_stale and self.tabs.currentWidget() is self.table:
            self.refresh_table()

    def refresh_table(self) -> list[dict]:
        """Fill the table from :func:`comparison_rows` of the document's runs; returns the rows."""
        rows = comparison_rows(self.doc.runs, self.doc.truth)
        self.table.setSortingEnabled(False)
        self.table.setRowCount(len(rows))
        for i, r in enumerate(rows):
            for j, (key, _h) in enumerate(COMPARISON_COLUMNS):
                v = r[key]
                text = "–" if v is None else (f"{v:.2f}" if isinstance(v, float) else str(v))
                item = QTableWidgetItem(text)
                item.setData(Qt.ItemDataRole.UserRole, v)
                item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEditable)
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                self.table.setItem(i, j, item)
        self.table.resizeColumnsToContents()
        self._table_stale = False
        self.rows = rows
        return rows

    def table_values(self) -> list[dict]:
        """The table's cells as ``{column key: value}`` per row (the values behind the text)."""
        out = []
        for i in range(self.table.rowCount()):
            out.append(
                {
                    key: self.table.item(i, j).data(Qt.ItemDataRole.UserRole)
                    for j, (key, _h) in enumerate(COMPARISON_COLUMNS)
                }
            )
        return out
