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


def study_figure(s: Study, choices: list[Choice], size=(460, 300)):
    """A matplotlib figure (no display): per choice, every seed's error as a dot and the mean over seeds as a
    bar, the best choice starred; ``size`` in pixels at 100 dpi."""
    from matplotlib.figure import Figure

    from core.evaluate.plot import PALETTE

    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    ax.set_title(f"fig. {s.figure}: {s.title}"[:60], fontsize=8, loc="left")
    ax.set_ylabel("cm", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.grid(axis="y", alpha=0.3)
    if not choices:
        return fig
    best = min(choices, key=lambda c: c.mean)
    for i, c in enumerate(choices):
        colour = tuple(v / 255 for v in PALETTE[i % len(PALETTE)])
        ax.bar(i, c.mean, 0.6, color=colour, alpha=0.35, edgecolor=colour, linewidth=1.5)
        errs = [e for _seed, e in sorted(c.errors.items())]
        dx = (np.arange(len(errs)) - (len(errs) - 1) / 2) * 0.07
        ax.plot(i + dx, errs, "o", color=colour, markersize=3)
        ax.annotate(f"{c.mean:.2f}", (i, c.mean), textcoords="offset points", xytext=(0, 3), ha="center", fontsize=6)
    labels = ["\n".join(_wrap(c.label + (" *" if c is best else ""), 14)) for c in choices]
    ax.set_xticks(range(len(choices)), labels, fontsize=6)
    ax.set_ylim(0, max(c.high for c in choices) * 1.15)
    return fig


def study_plot(s: Study, choices: list[Choice], size=(460, 300)) -> np.ndarray:
    """:func:`study_figure` drawn into a BGR image of ``size`` (width, height) pixels."""
    import cv2

    from core.evaluate.plot import figure_image

    img = figure_image(study_figure(s, choices, size))
    if img.shape[:2] != (size[1], size[0]):  # constrained layout keeps the size; be sure for the tiling
        img = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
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
