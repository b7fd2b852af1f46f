#!/usr/bin/env python
"""Score candidate per-joint confidences on the stored runs of a robustness suite, without tracking again.

    .venv/bin/python scripts/confidence_replay.py SUITE_OUT [SUITE_OUT|SUMMARY.json ...] [--every N]
        [--leave-out POINT,...]

The confidence does not change the tracking, so a candidate can be computed afterwards from each run's
states, weights, its scene's volumes and its model. For every run listed in ``SUITE_OUT/suite.json`` (made
by ``wombat benchmark suite --out SUITE_OUT``; ``--summary``: another summary naming runs there, such as
a copy kept before the folder was run again) this prints, pooled over the runs' joint-frames, the area under
the ROC curve of "error > 10 cm" predicted by a low confidence, and the median confidence of the good
joint-frames, for: the confidence the runs stored; the former default (the mean of the unclaimed shares of
a joint's two parts against the run's first frame, times the unexplained voxels near the joint, times the
weight fall); the share of the two parts' points together on unclaimed voxels, alone, against the run's
first frame and against its highest so far in the run; the unexplained voxels alone; the share against the
best so far chained down the body's tree (the least over the joint and the joints above it), alone, times
the unexplained voxels and times a jump term (a joint moving more than three times its typical step so
far); the share against the joint's fellow on the other side; the least of that and the share against the
best so far, chained, alone and times the weight fall (also with the mean of the two parts' shares); and the
default, :meth:`core.tracking.tracker.Tracker.confidence` itself (that product over 0.9, at most 1,
squared), run over the stored frames in order. Then the share of
frames the workbench would mark at a few thresholds, the share of those with a joint over 10 cm off, the
share of the frames with a joint over 10 cm off that are marked, and the AUC of such a frame predicted by
the frame's least confidence. Given several suites (a folder, or a summary ``.json`` in one), each is
scored and then all their joint-frames pooled. ``--every N``: every N-th run of a summary only (a quick
look); ``--leave-out``: evaluation points not scored.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

#: the former default's unexplained-voxel term: metres around the joint, and the volume lowering it by 1/e
LEFT_OVER_RADIUS, LEFT_OVER_VOLUME = 0.35, 0.0008
DEFAULT = "default: that over 0.9, ^2 (Tracker.confidence)"


def replay_run(row: dict, suite: Path) -> tuple[dict[str, np.ndarray], np.ndarray, list[str]] | None:
    """The candidates' confidences ``{name: (T, J)}``, the bad joint-frames ``(T, J)`` and the evaluation
    points' names of one run (``None`` when its file is missing)."""
    from scipy import ndimage

    from core.app.runs import run_body
    from core.evaluate.confidence import THRESHOLD_CM
    from core.evaluate.joints import joint_errors
    from core.mocap import load_truth_npz
    from core.model.kinematics import forward_kinematics
    from core.tracking.params import FilterParams
    from core.tracking.proposals import unexplained_voxels
    from core.tracking.result import TrackResult
    from core.tracking.tracker import CONFIDENCE_WINDOW, Tracker, chain_down, mirror_points
    from core.volume.scene import Frames

    path = next((suite / "runs").glob(f"*-{row['id']}.npz"), None)
    if path is None:
        return None
    r = TrackResult.load(path)
    scene = suite / "scenes" / row["cell"]
    truth = load_truth_npz(scene / "truth.npz")
    bad = joint_errors(r.points, truth.positions[r.frames]) * 100.0 > THRESHOLD_CM
    body = run_body(r)
    try:
        params = FilterParams.from_dict(r.meta.get("params", {}))
    except Exception:  # a run from before some parameter: the defaults
        params = FilterParams()
    seg = body.point_segment
    parent = body.parents[seg]
    up = np.maximum(parent, 0)
    other = mirror_points(body.point_names)
    cross = ndimage.generate_binary_structure(3, 1)
    out: dict[str, list] = {}
    first = best = last = first_mean = best_mean = None
    steps = []
    w = np.asarray(r.weights, float)
    with Frames(scene) as frames:
        tracker = Tracker(body, frames.voxel_size, params, fps=frames.fps)
        for k, f in enumerate(r.frames):
            obs = tracker.observe(frames.frame(int(f)))
            c = tracker.scorer.state_counts(obs, r.states[k][None])
            n = np.maximum(c.n_points, 1)
            share = np.where(c.n_points > 0, c.hits_first[0] / n, 1.0)
            mean_of_two = np.where(parent >= 0, 0.5 * (share[seg] + share[up]), share[seg])  # the former's
            first_mean = np.maximum(mean_of_two, 1e-3) if first_mean is None else first_mean
            hits = np.where(parent >= 0, c.hits_first[0][seg] + c.hits_first[0][up], c.hits_first[0][seg])
            count = np.where(parent >= 0, c.n_points[seg] + c.n_points[up], c.n_points[seg])
            unclaimed = np.where(count > 0, hits / np.maximum(count, 1), 1.0)  # the two parts' points together
            first = np.maximum(unclaimed, 1e-3) if first is None else first
            best = np.maximum(unclaimed, 1e-3) if best is None else np.maximum(best, unclaimed)
            best_mean = np.maximum(mean_of_two, 1e-3) if best_mean is None else np.maximum(best_mean, mean_of_two)
            vs_first = np.minimum(1.0, unclaimed / first)
            vs_best = np.minimum(1.0, unclaimed / best)
            vs_other = np.minimum(1.0, unclaimed / np.maximum(unclaimed[other], 1e-3))
            chained = chain_down(vs_best, seg, body.parents)
            both = chain_down(np.minimum(vs_best, vs_other), seg, body.parents)
            both_mean = chain_down(
                np.minimum(
                    np.minimum(1.0, mean_of_two / best_mean),
                    np.minimum(1.0, mean_of_two / np.maximum(mean_of_two[other], 1e-3)),
                ),
                seg,
                body.parents,
            )
            T, P = forward_kinematics(body, r.states[k])
            free = unexplained_voxels(obs, tracker.scorer.raster.points, tracker.scorer.raster.segment, T)
            idx = np.argwhere(ndimage.binary_opening(free, cross))
            if len(idx):
                X = obs.origin + obs.voxel_size * idx
                close = (np.linalg.norm(X[None] - P[:, None], axis=2) < LEFT_OVER_RADIUS).sum(axis=1)
            else:
                close = np.zeros(len(P))
            left_over = np.exp(-close * obs.voxel_size**3 / LEFT_OVER_VOLUME)
            step = np.zeros(len(P)) if k == 0 else np.linalg.norm(P - last, axis=1)
            steps.append(step)
            typical = np.median(steps[1:], axis=0) + 0.005 if k > 1 else np.full(len(P), np.inf)
            jump = np.minimum(1.0, np.exp(-(step - 3 * typical).clip(0) / (3 * typical)) ** 0.3)
            last = P
            recent = w[max(0, k - CONFIDENCE_WINDOW) : k]
            fall = min(1.0, w[k] / float(np.median(recent))) if len(recent) and np.median(recent) > 0 else 1.0
            for name, value in (
                ("stored in the runs", r.confidence[k]),
                (
                    "former: share / first frame's x left over x fall",
                    np.minimum(1.0, mean_of_two / first_mean) * left_over * fall,
                ),
                ("share on unclaimed voxels", unclaimed),
                ("unclaimed share / first frame's", vs_first),
                ("unexplained voxels near", left_over),
                ("unclaimed share / best so far", vs_best),
                ("that, chained down the tree", chained),
                ("chained x left over", chained * left_over),
                ("chained x jump", chained * jump),
                ("unclaimed share / the other side's", vs_other),
                ("least of the two, chained", both),
                ("the same, the two parts' shares' mean, x fall", both_mean * fall),
                ("least of the two, chained, x fall", both * fall),
                (DEFAULT, tracker.confidence(obs, r.states[k], w[k])),
            ):
                out.setdefault(name, []).append(np.asarray(value, float))
    return {k: np.array(v) for k, v in out.items()}, bad, list(body.point_names)


def print_scores(title: str, scores: dict[str, list], bad: list) -> None:
    """The pooled AUC and median good confidence per candidate, and the frames the default marks."""
    from core.evaluate.confidence import THRESHOLD_CM, auc_low_confidence

    B = np.concatenate(bad)
    print(
        f"{title}: {len(bad)} runs, {len(B)} frames, {B.size} joint-frames, "
        f"{100 * B.mean():.1f} % over {THRESHOLD_CM:g} cm"
    )
    for name, values in scores.items():
        V = np.concatenate(values)
        auc = auc_low_confidence(V, B)
        shown = "–" if auc is None else f"{auc:.3f}"
        print(f"  {name:50s} AUC {shown}   median good {np.median(V[~B]):.2f}")
    Bf = B.any(axis=1)
    for name in ("stored in the runs", DEFAULT):
        V = np.concatenate(scores[name])
        frame_auc = auc_low_confidence(V.min(axis=1), Bf)
        shown = "–" if frame_auc is None else f"{frame_auc:.3f}"
        print(f"  {name}: frames by their least confidence, AUC of a joint over {THRESHOLD_CM:g} cm: {shown}")
        for below in (0.2, 0.3, 0.5):
            marked = (V < below).any(axis=1)
            with_bad = f"{100 * marked[Bf].mean():.0f} %" if Bf.any() else "–"
            bad_of_marked = f"{100 * Bf[marked].mean():.0f} %" if marked.any() else "–"
            print(
                f"  {name}: frames marked below {below}: {100 * marked.mean():.0f} % "
                f"(of them with a bad joint {bad_of_marked}); of the frames with a bad joint {with_bad}"
            )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "suite",
        type=Path,
        nargs="+",
        help="a suite's --out folder (suite.json, runs/, scenes/), or a summary .json in one (the runs it names); "
        "with several, each is scored and then all pooled",
    )
    ap.add_argument("--summary", type=Path, help="the suite.json naming the runs of a single SUITE_OUT")
    ap.add_argument("--every", type=int, default=1, help="score every N-th run only (default 1: all)")
    ap.add_argument("--leave-out", default="", help="evaluation points not scored, comma-separated (e.g. pelvis)")
    args = ap.parse_args(argv)
    if args.every < 1:
        ap.error(f"--every must be at least 1, got {args.every}")
    if args.summary is not None and len(args.suite) > 1:
        ap.error("--summary names the runs of one suite: give each suite's summary .json instead")
    leave_out = {n.strip() for n in args.leave_out.split(",") if n.strip()}
    pooled: dict[str, list] = {}
    pooled_bad = []
    for given in args.suite:
        folder, summary_path = (given.parent, given) if given.suffix == ".json" else (given, given / "suite.json")
        summary_path = args.summary or summary_path
        try:
            summary = json.loads(summary_path.read_text())
        except (OSError, ValueError) as e:
            print(f"{summary_path}: cannot read the suite's summary ({e})", file=sys.stderr)
            return 1
        scores: dict[str, list] = {}
        bad = []
        for row in [r for r in summary.get("runs", []) if not r.get("error")][:: args.every]:
            got = replay_run(row, folder)
            if got is None:
                continue
            values, b, names = got
            unknown = leave_out - set(names)
            if unknown:
                print(f"--leave-out: no evaluation point {sorted(unknown)} in {row['id']}", file=sys.stderr)
                return 1
            keep = [j for j, n in enumerate(names) if n not in leave_out]
            for name, value in values.items():
                scores.setdefault(name, []).append(value[:, keep])
            bad.append(b[:, keep])
        if not bad:
            print(f"{given}: no finished runs to score", file=sys.stderr)
            return 1
        print_scores(str(given), scores, bad)
        for name, value in scores.items():
            pooled.setdefault(name, []).extend(value)
        pooled_bad.extend(bad)
    if len(args.suite) > 1:
        print_scores("all pooled", pooled, pooled_bad)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
