"""Line plots as PNG without a plotting library (OpenCV drawing), for benchmarks and reports."""

from __future__ import annotations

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


def line_plot(
    series: dict,
    title: str = "",
    xlabel: str = "frame",
    ylabel: str = "",
    size=(900, 360),
    hlines: dict | None = None,
    ymax: float | None = None,
) -> np.ndarray:
    """BGR image of ``series`` (label -> (x, y) arrays or y array), with optional horizontal lines."""
    import cv2

    W, H = size
    left, right, top, bottom = 60, 170, 34, 40
    img = np.full((H, W, 3), 255, np.uint8)
    items = [
        (
            k,
            (np.arange(len(v)), np.asarray(v, float))
            if not isinstance(v, tuple)
            else (np.asarray(v[0], float), np.asarray(v[1], float)),
        )
        for k, v in series.items()
    ]
    xs = np.concatenate([x for _, (x, _) in items]) if items else np.array([0.0, 1.0])
    ys = np.concatenate([y[np.isfinite(y)] for _, (_, y) in items]) if items else np.array([0.0, 1.0])
    x0, x1 = float(xs.min()), float(max(xs.max(), xs.min() + 1))
    y1 = float(ymax if ymax is not None else max(np.nanmax(ys) * 1.05 if ys.size else 1.0, 1e-9))
    for v in (hlines or {}).values():
        y1 = max(y1, v * 1.1) if ymax is None else y1
    y0 = 0.0
    step = nice_step(y1 / 5)
    y1 = step * np.ceil(y1 / step)

    def px(x, y):
        return (
            int(left + (x - x0) / (x1 - x0) * (W - left - right)),
            int(H - bottom - (min(y, y1) - y0) / (y1 - y0) * (H - top - bottom)),
        )

    # grid and ticks
    for k in range(int(round(y1 / step)) + 1):
        yv = y0 + k * step
        p = px(x0, yv)
        cv2.line(img, (left, p[1]), (W - right, p[1]), (230, 230, 230), 1)
        cv2.putText(
            img,
            f"{yv:.0f}" if y1 > 10 else f"{yv:.1f}",
            (8, p[1] + 4),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            (60, 60, 60),
            1,
            cv2.LINE_AA,
        )
    xstep = nice_step((x1 - x0) / 5)
    xv = np.ceil(x0 / xstep) * xstep
    while xv <= x1 + 1e-9:
        p = px(xv, y0)
        text = f"{xv:.0f}" if xstep >= 1 else f"{xv:.2g}"
        cv2.putText(
            img, text, (p[0] - 10, H - bottom + 16), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (60, 60, 60), 1, cv2.LINE_AA
        )
        xv += xstep
    cv2.rectangle(img, (left, top), (W - right, H - bottom), (120, 120, 120), 1)
    for name, value in (hlines or {}).items():
        p = px(x0, value)
        cv2.line(img, (left, p[1]), (W - right, p[1]), (0, 0, 200), 1, cv2.LINE_AA)
        cv2.putText(img, name, (W - right + 8, p[1] + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 200), 1, cv2.LINE_AA)
    for i, (name, (x, y)) in enumerate(items):
        colour = PALETTE[i % len(PALETTE)][::-1]
        pts = [px(a, b) for a, b in zip(x, y) if np.isfinite(b)]
        if len(pts) > 1:
            cv2.polylines(img, [np.array(pts, np.int32)], False, colour, 2 if i == 0 else 1, cv2.LINE_AA)
        ly = top + 14 + 16 * i
        cv2.line(img, (W - right + 8, ly - 4), (W - right + 28, ly - 4), colour, 2)
        cv2.putText(img, name, (W - right + 32, ly), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (30, 30, 30), 1, cv2.LINE_AA)
    cv2.putText(img, title, (left, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, xlabel, ((W - right) // 2, H - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (30, 30, 30), 1, cv2.LINE_AA)
    if ylabel:
        cv2.putText(img, ylabel, (8, top - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (30, 30, 30), 1, cv2.LINE_AA)
    return img
