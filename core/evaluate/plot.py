"""Line plots for benchmarks and reports, drawn with matplotlib (Agg: no display needed).

:func:`line_plot` gives an image array (BGR, as OpenCV writes it, for
:func:`core.volume.snapshot.save_png`); :func:`line_figure` the matplotlib
figure itself, which :func:`save_figure` writes as PNG, SVG or PDF by suffix.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

PALETTE = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
]


def nice_step(raw: float) -> float:
    """1, 2 or 5 times a power of ten, at least ``raw``."""
    if raw <= 0:
        return 1.0
    mag = 10 ** np.floor(np.log10(raw))
    for m in (1, 2, 5, 10):
        if m * mag >= raw:
            return float(m * mag)
    return float(10 * mag)


#: Suffixes :func:`save_figure` writes.
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")
#: Dots per inch of the figures: a figure of ``size`` pixels is ``size / DPI`` inches.
DPI = 100


def _items(series: dict) -> list:
    return [
        (
            str(k),
            (np.arange(len(v)), np.asarray(v, float))
            if not isinstance(v, tuple)
            else (np.asarray(v[0], float), np.asarray(v[1], float)),
        )
        for k, v in series.items()
    ]


def line_figure(
    series: dict,
    title: str = "",
    xlabel: str = "frame",
    ylabel: str = "",
    size=(900, 360),
    hlines: dict | None = None,
    ymax: float | None = None,
):
    """A matplotlib figure of ``series`` (label -> (x, y) arrays or y array), with optional horizontal lines.

    ``size``: width and height in pixels at :data:`DPI`. The y axis runs from 0 to
    ``ymax`` (default: a round number above the data and the lines); values above
    it are cut off. The legend stands right of the axes; ``hlines`` (label -> y)
    are red lines named there too.
    """
    from matplotlib.figure import Figure

    W, H = (int(v) for v in size)
    if W < 100 or H < 80:
        raise ValueError(f"a plot needs at least 100 x 80 pixels, got {W} x {H}")
    items = _items(series)
    xs = np.concatenate([x for _, (x, _) in items]) if items else np.array([0.0, 1.0])
    ys = np.concatenate([y[np.isfinite(y)] for _, (_, y) in items]) if items else np.array([0.0, 1.0])
    x0, x1 = float(xs.min()), float(max(xs.max(), xs.min() + 1))
    y1 = float(ymax if ymax is not None else max(np.nanmax(ys) * 1.05 if ys.size else 1.0, 1e-9))
    for v in (hlines or {}).values():
        y1 = max(y1, v * 1.1) if ymax is None else y1
    step = nice_step(y1 / 5)
    y1 = step * np.ceil(y1 / step)

    fig = Figure(figsize=(W / DPI, H / DPI), dpi=DPI)
    left, right, top, bottom = 60 / W, 1 - 170 / W, 1 - 34 / H, 40 / H
    ax = fig.add_axes((left, bottom, right - left, top - bottom))
    for i, (name, (x, y)) in enumerate(items):
        colour = np.array(PALETTE[i % len(PALETTE)]) / 255.0
        ax.plot(x, np.minimum(y, y1), color=colour, linewidth=1.6 if i == 0 else 1.0, label=name)
    for name, value in (hlines or {}).items():
        ax.axhline(value, color=(0.8, 0.0, 0.0), linewidth=1.0, label=str(name))
    ax.set_xlim(x0, x1)
    ax.set_ylim(0.0, y1)
    ax.set_yticks(np.arange(0.0, y1 + step / 2, step))
    ax.grid(True, axis="y", color=(0.9, 0.9, 0.9), linewidth=0.8)
    ax.set_axisbelow(True)
    ax.tick_params(labelsize=7)
    ax.set_xlabel(xlabel, fontsize=8)
    if ylabel:
        ax.set_ylabel(ylabel, fontsize=8)
    if title:
        ax.set_title(title, fontsize=9, loc="left")
    if items or hlines:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False, borderaxespad=0.0)
    return fig


def figure_image(fig) -> np.ndarray:
    """A figure drawn into an image array ``(H, W, 3)`` uint8, BGR (OpenCV's channel order)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.ascontiguousarray(rgba[..., 2::-1])


def save_figure(fig, path) -> Path:
    """Write a figure as PNG, SVG or PDF, by the suffix of ``path`` (atomically); returns the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from core.fileio import atomic_write_bytes

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FIGURE_SUFFIXES:
        raise ValueError(
            f"{path}: a figure is written as {', '.join(FIGURE_SUFFIXES)}, not {path.suffix or 'no suffix'!r}"
        )
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format=suffix[1:], dpi=fig.dpi, metadata={"Software": None} if suffix == ".png" else None)
    atomic_write_bytes(path, buf.getvalue())
    return path


def line_plot(
    series: dict,
    title: str = "",
    xlabel: str = "frame",
    ylabel: str = "",
    size=(900, 360),
    hlines: dict | None = None,
    ymax: float | None = None,
) -> np.ndarray:
    """BGR image ``(H, W, 3)`` uint8 of ``series`` (label -> (x, y) arrays or y array); see :func:`line_figure`."""
    return figure_image(line_figure(series, title, xlabel, ylabel, size, hlines, ymax))
