"""The thesis's component studies (chapter 5), reproduced as sweeps over seeds, with a table and plots.

Each study is one of the sweep presets of :mod:`core.batch.sweep` on one scene: the
diffusion strategies (thesis fig. 5.2), overlap detection on and off (5.3),
elite transfer (5.4), partitioned vs global vs hierarchical search (5.5),
survival rates (5.6) and particles × layers at a fixed budget of 10,000
evaluations per frame (5.7). Runs are stored as in any sweep (a study started
again skips what is done); :func:`summarise` turns the rows into one line per
choice (mean, min and max over seeds, and in how many seeds the choice was
the best), :func:`study_table` into markdown and :func:`study_plot` into a
picture of every seed's error per choice.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np


def _partition_label(r: dict) -> str:
    s = f"{r['partitioning.scheme']} {r['annealing.particles']}x{r['annealing.layers']}"
    return s + (" + recovery" if float(r.get("partitioning.recovery") or 0) > 0 else "")


@dataclass(frozen=True)
class Study:
    """One component study: the sweep preset it runs and how a run's choice is named."""

    key: str
    title: str
    figure: str
    preset: str
    label: Callable[[dict], str]
    frames: str = "study"  # "study" or "budget": which frame range it runs on


STUDIES = (
    Study("diffusion", "diffusion strategy", "5.2", "thesis-diffusion", lambda r: str(r["annealing.diffusion"])),
    Study(
        "overlap",
        "overlap detection",
        "5.3",
        "thesis-overlap",
        lambda r: "on" if r["weighting.overlap_detection"] in (True, "True", "true") else "off",
    ),
    Study("elites", "elite transfer", "5.4", "thesis-elites", lambda r: f"{r['annealing.elites']} elites"),
    Study("partitions", "search-space partitioning", "5.5", "thesis-partitions", _partition_label),
    Study("survival", "survival rate alpha", "5.6", "thesis-survival", lambda r: f"{float(r['annealing.survival']):g}"),
    Study(
        "layers",
        "particles x layers at 10,000 evaluations",
        "5.7",
        "thesis-layers",
        lambda r: f"{r['annealing.particles']}x{r['annealing.layers']}",
        frames="budget",
    ),
)


def study(key: str) -> Study:
    for s in STUDIES:
        if s.key == key:
            return s
    raise ValueError(f"unknown study {key!r}; studies: {', '.join(s.key for s in STUDIES)}")


@dataclass(frozen=True)
class Choice:
    """One choice of a study over its seeds."""

    label: str
    errors: dict  # seed -> mean joint error (cm), raw
    lost: dict  # seed -> frames with a lost joint
    wins: int  # seeds in which this choice had the lowest error
    corrected: dict = field(default_factory=dict)  # seed -> the protocol's offset-corrected mean (cm)
    aligned: dict = field(default_factory=dict)  # seed -> the protocol's aligned mean (cm)

    @staticmethod
    def _mean(values: dict) -> float | None:
        return float(np.mean(list(values.values()))) if values else None

    @property
    def corrected_mean(self) -> float | None:
        return self._mean(self.corrected)

    @property
    def aligned_mean(self) -> float | None:
        return self._mean(self.aligned)

    @property
    def mean(self) -> float:
        return float(np.mean(list(self.errors.values())))

    @property
    def low(self) -> float:
        return float(min(self.errors.values()))

    @property
    def high(self) -> float:
        return float(max(self.errors.values()))


def summarise(s: Study, rows: list[dict]) -> list[Choice]:
    """The choices of study ``s`` in the order they were swept, from a sweep's rows (failed runs left out)."""
    ok = [r for r in rows if not r.get("error") and r.get("mean_cm") is not None]
    by: dict[str, dict] = {}
    lost: dict[str, dict] = {}
    extra: dict[str, dict] = {"corrected_cm": {}, "aligned_cm": {}}
    for r in ok:
        lab = s.label(r)
        by.setdefault(lab, {})[int(r["seed"])] = float(r["mean_cm"])
        lost.setdefault(lab, {})[int(r["seed"])] = int(r.get("lost_frames") or 0)
        for key, per in extra.items():
            if r.get(key) not in (None, ""):
                per.setdefault(lab, {})[int(r["seed"])] = float(r[key])
    seeds = sorted({seed for errs in by.values() for seed in errs})
    wins = dict.fromkeys(by, 0)
    for seed in seeds:
        have = {lab: errs[seed] for lab, errs in by.items() if seed in errs}
        if have:
            wins[min(have, key=have.get)] += 1
    return [
        Choice(lab, by[lab], lost[lab], wins[lab], extra["corrected_cm"].get(lab, {}), extra["aligned_cm"].get(lab, {}))
        for lab in by
    ]


def _cm(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}"


def verdict(choices: list[Choice]) -> str:
    """Which choice wins and by how much: the margin of its mean over the runner-up's."""
    if not choices:
        return "no finished runs"
    ranked = sorted(choices, key=lambda c: c.mean)
    best = ranked[0]
    n = len(best.errors)
    if len(ranked) == 1:
        return f"{best.label} (only choice)"
    return (
        f"{best.label}, by {ranked[1].mean - best.mean:.2f} cm over {ranked[1].label}; best in {best.wins} of {n} seeds"
    )


def study_table(results: list[tuple[Study, list[Choice]]], scene: str, frames: dict) -> str:
    """Markdown: one row per study, every choice's mean (min-max) over seeds, and the winner."""
    lines = [
        f"Scene `{scene}`; frames {frames['study']} ({frames['budget']} for the budget study); "
        "mean joint error in cm, raw, mean over seeds (min-max); in brackets the evaluation protocol's "
        "offset-corrected / aligned means.",
        "",
        "| study (thesis fig.) | choices | wins |",
        "|---|---|---|",
    ]
    for s, choices in results:
        best = min(choices, key=lambda c: c.mean).label if choices else None
        cells = []
        for c in choices:
            txt = f"{c.label}: {c.mean:.2f} ({c.low:.2f}-{c.high:.2f})"
            if c.corrected_mean is not None or c.aligned_mean is not None:
                txt += f" [{_cm(c.corrected_mean)} / {_cm(c.aligned_mean)}]"
            cells.append(f"**{txt}**" if c.label == best else txt)
        lines.append(f"| {s.title} ({s.figure}) | {', '.join(cells)} | {verdict(choices)} |")
    return "\n".join(lines) + "\n"


def study_plot(s: Study, choices: list[Choice], size=(460, 300)) -> np.ndarray:
    """BGR image: per choice, every seed's error as a dot and the mean over seeds as a bar."""
    import cv2

    from core.evaluate.plot import PALETTE, nice_step

    W, H = size
    left, right, top, bottom = 48, 12, 30, 56
    img = np.full((H, W, 3), 255, np.uint8)
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(img, f"fig. {s.figure}: {s.title}"[:60], (8, 18), font, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
    if not choices:
        return img
    ymax = max(c.high for c in choices) * 1.15
    step = nice_step(ymax / 5)
    ymax = step * np.ceil(ymax / step)
    x0, x1, y0, y1 = left, W - right, top, H - bottom

    def ypix(v):
        return int(round(y1 - (y1 - y0) * v / ymax))

    for k in range(int(ymax / step) + 1):
        v = k * step
        cv2.line(img, (x0, ypix(v)), (x1, ypix(v)), (225, 225, 225), 1)
        cv2.putText(img, f"{v:g}", (4, ypix(v) + 4), font, 0.38, (60, 60, 60), 1, cv2.LINE_AA)
    cv2.putText(img, "cm", (4, y0 - 6), font, 0.38, (60, 60, 60), 1, cv2.LINE_AA)
    best = min(choices, key=lambda c: c.mean)
    slot = (x1 - x0) / len(choices)
    for i, c in enumerate(choices):
        cx = int(x0 + slot * (i + 0.5))
        colour = PALETTE[i % len(PALETTE)][::-1]
        half = int(slot * 0.3)
        cv2.rectangle(
            img, (cx - half, ypix(c.mean)), (cx + half, y1), tuple(int(v * 0.35 + 255 * 0.65) for v in colour), -1
        )
        cv2.line(img, (cx - half, ypix(c.mean)), (cx + half, ypix(c.mean)), colour, 2)
        for j, (_seed, e) in enumerate(sorted(c.errors.items())):
            dx = int((j - (len(c.errors) - 1) / 2) * 7)
            cv2.circle(img, (cx + dx, ypix(e)), 3, colour, -1, cv2.LINE_AA)
        cv2.putText(img, f"{c.mean:.2f}", (cx - 14, ypix(c.mean) - 6), font, 0.36, (0, 0, 0), 1, cv2.LINE_AA)
        lab = c.label if c is not best else c.label + " *"
        for li, part in enumerate(_wrap(lab, max(6, int(slot / 7)))):
            cv2.putText(
                img, part, (cx - int(len(part) * 3.3), y1 + 16 + 13 * li), font, 0.36, (0, 0, 0), 1, cv2.LINE_AA
            )
    cv2.line(img, (x0, y1), (x1, y1), (0, 0, 0), 1)
    return img


def _wrap(text: str, width: int) -> list[str]:
    out, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            out.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return (out + [line])[:3]


def grid_image(images: list[np.ndarray], columns: int = 3) -> np.ndarray:
    """Tile equally sized images, ``columns`` per row (blank tiles fill the last row)."""
    if not images:
        raise ValueError("no images to tile")
    h, w = images[0].shape[:2]
    rows = -(-len(images) // columns)
    out = np.full((rows * h, columns * w, 3), 255, np.uint8)
    for i, im in enumerate(images):
        r, c = divmod(i, columns)
        out[r * h : (r + 1) * h, c * w : (c + 1) * w] = im
    return out
