"""The evaluation report as a picture (matplotlib, no display): ``wombat eval RESULT --plot FILE.png``.

Three panels from one :func:`core.evaluate.protocol.evaluate_run` report: per joint the raw,
offset-corrected and aligned mean errors side by side; per joint the seconds it was lost; and the
reliability of the tracker's confidence (for each confidence bin, the share of joint-frames more than
the threshold off: a confidence that means something falls from left to right), or a note where the
result holds no confidence.
"""

from __future__ import annotations

from pathlib import Path

#: the three errors' colours and labels, in the order drawn
ERRORS = (
    ("raw", "#1f5fa8", "raw"),
    ("corrected", "#e07b00", "offset-corrected"),
    ("aligned", "#2a9d4b", "aligned (rigid, per frame)"),
)


def _number(value) -> float:
    return float("nan") if value is None else float(value)


def _joints(report) -> list[str]:
    return list(report["raw"]["per_joint"])


def report_figure(report: dict, title: str = ""):
    """The report's figure (a :class:`matplotlib.figure.Figure`, drawn without a display)."""
    import numpy as np
    from matplotlib.figure import Figure

    joints = _joints(report)
    x = np.arange(len(joints))
    fig = Figure(figsize=(12, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, height_ratios=(1.3, 1))
    ax = fig.add_subplot(grid[0, :])
    width = 0.27
    for i, (key, colour, label) in enumerate(ERRORS):
        part = report.get(key) or {}
        per_joint = part.get("per_joint") or {}
        values = [_number((per_joint.get(j) or {}).get("mean")) for j in joints]  # None: not scored
        overall = (part.get("overall") or {}).get("mean")
        text = f"{label}: {overall:.2f} cm" if overall is not None else f"{label}: –"
        ax.bar(x + (i - 1) * width, values, width, color=colour, label=text)
    ax.set_xticks(x, joints, rotation=40, ha="right")
    ax.set_ylabel("mean error (cm)")
    top = np.nanmax([b.get_height() for b in ax.patches] + [1.0])
    ax.set_ylim(0, top * 1.3)  # room for the legend above the bars
    calib = report.get("calibration") or {}
    ax.set_title(
        "Joint errors"
        + (f" (offsets fitted on the first {calib['seconds']:g} s, not scored)" if calib.get("seconds") else "")
    )
    ax.legend(loc="upper center", ncols=3, fontsize="small")
    ax.grid(axis="y", alpha=0.3)

    lost = report.get("lost") or {}
    ax = fig.add_subplot(grid[1, 0])
    per_joint = lost.get("per_joint") or {}
    seconds = [float(per_joint.get(j, {}).get("seconds", 0.0)) for j in joints]
    ax.bar(x, seconds, color="#b03030")
    ax.set_xticks(x, joints, rotation=40, ha="right", fontsize="small")
    ax.set_ylabel("seconds lost")
    ax.set_title(
        f"Lost: over {lost.get('threshold_cm', 15):g} cm for more than {lost.get('seconds', 1 / 3):.2g} s"
        f" — {lost.get('seconds_lost', 0.0):.2f} s with a joint lost"
    )
    ax.grid(axis="y", alpha=0.3)
    if not any(seconds):
        ax.set_ylim(0, 1)
        ax.text(0.5, 0.5, "no joint lost", transform=ax.transAxes, ha="center", va="center", color="0.4")

    ax = fig.add_subplot(grid[1, 1])
    conf = report.get("confidence")
    rows = (conf or {}).get("reliability") or []
    if rows:
        centres = [(float(r["confidence_lo"]) + float(r["confidence_hi"])) / 2 for r in rows]
        shares = [np.nan if r.get("share_over_threshold") is None else float(r["share_over_threshold"]) for r in rows]
        counts = [int(r.get("n", 0)) for r in rows]
        ax.bar(centres, shares, width=0.9 / len(rows), color="#6a4fb0")
        for c, s, n in zip(centres, shares, counts):
            if np.isfinite(s):
                ax.text(c, s, f"n={n}", ha="center", va="bottom", fontsize="x-small")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.05)
        auc = conf.get("auc")
        ax.set_title(
            f"Confidence: share over {conf.get('threshold_cm', 10):g} cm per bin"
            + (f" (ROC AUC {auc:.2f})" if auc is not None else "")
        )
    else:
        ax.set_axis_off()
        note = (report.get("notes") or {}).get("confidence") or "no confidence in the result"
        ax.text(0.5, 0.5, f"Confidence: {note}", transform=ax.transAxes, ha="center", va="center", wrap=True)
    ax.set_xlabel("the tracker's confidence")
    ax.set_ylabel("share of joint-frames over the threshold")
    if title:
        fig.suptitle(title)
    return fig


def save_report_figure(report: dict, path, title: str = "") -> Path:
    """Draw the report's figure into ``path`` (PNG, SVG or PDF by its suffix); the path written."""
    path = Path(path)
    if path.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise ValueError(f"--plot {path}: give a .png, .svg or .pdf file")
    path.parent.mkdir(parents=True, exist_ok=True)
    report_figure(report, title).savefig(path, dpi=110)
    return path
