#!/usr/bin/env python
"""Score candidate per-joint confidences on the stored runs of a robustness suite, without tracking again.

    .venv/bin/python scripts/confidence_replay.py SUITE_OUT [--fill-holes N]

The confidence does not change the tracking, so a candidate can be computed afterwards from each run's
states, its scene's volumes and its model. For every run listed in ``SUITE_OUT/suite.json`` (made by
``wombat benchmark suite --out SUITE_OUT``) this prints, pooled over the runs' joint-frames, the area
under the ROC curve of "error > 10 cm" predicted by a low confidence, and the median confidence of the
good joint-frames, for: the confidence the runs stored; the share of a joint's parts' points on any
observed voxel (the former default, without its weight fall); that share on unclaimed voxels; the
unclaimed share against the run's first frame; the unexplained voxels near the joint; and their product
(the default, :meth:`core.tracking.tracker.Tracker.confidence`, here without the weight fall). Then the
share of frames the workbench would mark at a few thresholds. ``--fill-holes``: the closing the runs'
weighting used (their ``weighting.fill_holes``).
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
    from scipy import ndimage

    from core.app.runs import run_body
    from core.evaluate.confidence import THRESHOLD_CM, auc_low_confidence
    from core.evaluate.joints import joint_errors
    from core.measure.weight import Scorer, observe
    from core.measure.weighting import WeightParams
    from core.mocap import load_truth_npz
    from core.model.kinematics import forward_kinematics
    from core.tracking.proposals import unexplained_voxels
    from core.tracking.result import TrackResult
    from core.tracking.tracker import UNEXPLAINED_RADIUS, UNEXPLAINED_VOLUME
    from core.volume.scene import Frames

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("suite", type=Path, help="a suite's --out folder (suite.json, runs/, scenes/)")
    ap.add_argument("--fill-holes", type=int, default=0, help="the runs' weighting.fill_holes (default 0)")
    ap.add_argument("--summary", type=Path, help="the suite.json naming the runs (default: SUITE_OUT/suite.json)")
    args = ap.parse_args(argv)
    summary = json.loads((args.summary or args.suite / "suite.json").read_text())
    cross = ndimage.generate_binary_structure(3, 1)
    weighting = WeightParams(fill_holes=args.fill_holes)
    scores: dict[str, list] = {}
    bad = []
    for row in summary["runs"]:
        if row.get("error"):
            continue
        path = next((args.suite / "runs").glob(f"*-{row['id']}.npz"), None)
        if path is None:
            continue
        r = TrackResult.load(path)
        scene = args.suite / "scenes" / row["cell"]
        truth = load_truth_npz(scene / "truth.npz")
        err = joint_errors(r.points, truth.positions[r.frames]) * 100.0
        body = run_body(r)
        seg = body.point_segment
        parent = body.parents[seg]
        up = np.maximum(parent, 0)
        ref = None
        with Frames(scene) as frames:
            scorer = Scorer(body, frames.voxel_size, weighting)
            for k, f in enumerate(r.frames):
                obs = observe(frames.frame(int(f)), weighting)
                c = scorer.state_counts(obs, r.states[k][None])
                n = np.maximum(c.n_points, 1)

                def near(share, seg=seg, up=up, parent=parent):
                    return np.where(parent >= 0, 0.5 * (share[seg] + share[up]), share[seg])

                on_any = near(np.where(c.n_points > 0, c.hits_any[0] / n, 1.0))
                unclaimed = near(np.where(c.n_points > 0, c.hits_first[0] / n, 1.0))
                ref = np.maximum(unclaimed, 1e-3) if ref is None else ref
                fit = np.minimum(1.0, unclaimed / ref)
                T, P = forward_kinematics(body, r.states[k])
                free = unexplained_voxels(obs, scorer.raster.points, scorer.raster.segment, T)
                idx = np.argwhere(ndimage.binary_opening(free, cross))
                if len(idx):
                    X = obs.origin + obs.voxel_size * idx
                    close = (np.linalg.norm(X[None] - P[:, None], axis=2) < UNEXPLAINED_RADIUS).sum(axis=1)
                else:
                    close = np.zeros(len(P))
                left_over = np.exp(-close * obs.voxel_size**3 / UNEXPLAINED_VOLUME)
                for name, value in (
                    ("stored in the runs", r.confidence[k]),
                    ("share on any voxel", on_any),
                    ("share on unclaimed voxels", unclaimed),
                    ("unclaimed share / first frame's", fit),
                    ("unexplained voxels near", left_over),
                    ("fit x left over (default, no fall)", fit * left_over),
                ):
                    scores.setdefault(name, []).append(np.asarray(value, float))
                bad.append(err[k] > THRESHOLD_CM)
    if not bad:
        print(f"{args.suite}: no finished runs to score", file=sys.stderr)
        return 1
    B = np.concatenate(bad)
    print(f"{len(bad)} frames, {B.size} joint-frames, {100 * B.mean():.1f} % over {THRESHOLD_CM:g} cm")
    for name, values in scores.items():
        V = np.concatenate(values)
        auc = auc_low_confidence(V, B)
        shown = "–" if auc is None else f"{auc:.3f}"
        print(f"  {name:38s} AUC {shown}   median good {np.median(V[~B]):.2f}")
    V = np.concatenate(scores["fit x left over (default, no fall)"]).reshape(len(bad), -1)
    Bf = B.reshape(len(bad), -1).any(axis=1)
    for below in (0.2, 0.3, 0.5):
        marked = (V < below).any(axis=1)
        with_bad = marked[Bf].mean() if Bf.any() else float("nan")
        print(
            f"  frames marked below {below}: {100 * marked.mean():.0f} %, "
            f"of those with a bad joint {100 * with_bad:.0f} %"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
