#!/usr/bin/env python
"""Go back over the unsure frames of a robustness suite's stored runs and score them before and after.

    .venv/bin/python scripts/backward_check.py SUITE_OUT [--summary suite.json] [--threshold 0.3] [--out DIR]

For every run listed in the summary (default ``SUITE_OUT/suite.json``, made by ``wombat benchmark suite --out
SUITE_OUT``), :func:`core.tracking.backward.track_backwards` tracks its unsure spans backwards; this prints
per run and pooled the raw mean, the offset-corrected mean and the seconds with a lost joint, forward and
with the backward pass, and the frames the pass replaced and its share of the run's evaluations.
``--out``: write the refined runs there.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402


def main(argv=None) -> int:
    from core.app.runs import run_body, run_errors, run_protocol
    from core.mocap import load_truth_npz
    from core.tracking.backward import UNSURE_BELOW, track_backwards
    from core.tracking.params import FilterParams
    from core.tracking.result import TrackResult
    from core.volume.scene import Frames

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("suite", type=Path)
    ap.add_argument("--summary", type=Path)
    ap.add_argument("--threshold", type=float, default=UNSURE_BELOW)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    summary = json.loads((args.summary or args.suite / "suite.json").read_text())
    rows = []
    for row in summary["runs"]:
        if row.get("error"):
            continue
        path = next((args.suite / "runs").glob(f"*-{row['id']}.npz"), None)
        if path is None:
            continue
        result = TrackResult.load(path)
        body = run_body(result)
        params = FilterParams.from_dict(result.meta["params"])
        truth = load_truth_npz(result.meta["truth"])
        frames = Frames(result.meta["volumes"])
        try:
            refined, report = track_backwards(result, frames, body, params, args.threshold)
        finally:
            frames.close()
        figures = []
        for r in (result, refined):
            tab = run_errors(r, truth)
            prot, _ = run_protocol(r, truth, body)
            figures.append((tab["mean_cm"], prot["corrected_cm"], prot["lost_s"]))
        share = report.evaluations / max(1, int(result.evaluations.sum()))
        rows.append(
            (row["motion"], row["variation"], row["seed"], *figures[0], *figures[1], len(report.replaced), share)
        )
        print(
            f"{row['motion']:32s} {row['variation']:12s} s{row['seed']} "
            f"raw {figures[0][0]:5.2f} -> {figures[1][0]:5.2f}  "
            f"corr {figures[0][1] or float('nan'):5.2f} -> {figures[1][1] or float('nan'):5.2f}  "
            f"lost {figures[0][2]:4.2f} -> {figures[1][2]:4.2f} s  replaced {len(report.replaced):3d} frames  "
            f"+{100 * share:4.1f} % evaluations",
            flush=True,
        )
        if args.out:
            args.out.mkdir(parents=True, exist_ok=True)
            refined.save(args.out / path.name)
    if rows:
        a = np.array([r[3:] for r in rows], dtype=float)
        m = np.nanmean(a, axis=0)
        print(
            f"\n{len(rows)} runs: raw {m[0]:.2f} -> {m[3]:.2f} cm, corrected {m[1]:.2f} -> {m[4]:.2f} cm, "
            f"lost {a[:, 2].sum():.2f} -> {a[:, 5].sum():.2f} s (sum), {a[:, 6].sum():.0f} frames replaced, "
            f"+{100 * m[7]:.1f} % evaluations"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
