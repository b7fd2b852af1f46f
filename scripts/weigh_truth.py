#!/usr/bin/env python
"""Does the weight know better? A run's tracked pose against the best pose near the truth, frame by frame.

    .venv/bin/python scripts/weigh_truth.py RUN.npz FRAME [FRAME ...] [--forms]

For each position FRAME of the run (0 = its first frame), the truth joints are solved into a state of the
run's own model by inverse kinematics, then an annealing search of every DOF from there (200 particles x 15
layers, small spreads) finds the best-weighing pose near the truth. It prints the worst joint of the tracked
pose, the tracked pose's weight and the near-truth pose's weight (and its error): when the tracked pose
weighs more, a lost limb is the weighting's doing, not the search's. ``--forms``: the two poses' weights
under the other weighting forms too (parts' own volumes, self-overlap penalties 1 and 3, the thesis's form).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402


def main(argv=None) -> int:
    from core.app.runs import run_body
    from core.evaluate.joints import joint_errors
    from core.measure.weight import Scorer, combine, observe
    from core.mocap import load_truth_npz
    from core.model.ik import solve_ik
    from core.model.kinematics import forward_kinematics
    from core.tracking.apf import anneal
    from core.tracking.params import AnnealingParams, FilterParams
    from core.tracking.result import TrackResult
    from core.tracking.search import SearchSpace
    from core.volume.scene import Frames

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("frames", type=int, nargs="+")
    ap.add_argument("--forms", action="store_true")
    args = ap.parse_args(argv)
    r = TrackResult.load(args.run)
    truth, body = load_truth_npz(r.meta["truth"]), run_body(r)
    params = FilterParams.from_dict(r.meta["params"])
    frames = Frames(r.meta["volumes"])
    scorer = Scorer(body, frames.voxel_size, params.weighting)
    space = SearchSpace(body.lower, body.upper, body.circular)
    sigma = np.where(body.dof_axis < 3, 0.01, 0.05)
    rng = np.random.default_rng(0)
    forms = {
        "parts' volumes": replace(params.weighting, part_volumes=True),
        "penalty 1": replace(params.weighting, self_overlap_penalty=1.0),
        "penalty 3": replace(params.weighting, self_overlap_penalty=3.0),
        "thesis form": replace(params.weighting, form="thesis"),
    }
    for k in args.frames:
        f = int(r.frames[k])
        true = truth.positions[f]
        obs = observe(frames.frame(f), params.weighting)
        ik = solve_ik(body, true)
        S = space.limit(ik.state + rng.normal(size=(200, body.n_dofs)) * sigma)
        S[0] = ik.state
        best = anneal(
            lambda X, obs=obs: scorer.weigh(obs, X), S, space, sigma, AnnealingParams(particles=200, layers=15), rng
        )
        err = joint_errors(r.points[k][None], true[None])[0] * 100
        _, P = forward_kinematics(body, best.best)
        near = np.linalg.norm(P - true, axis=1).mean() * 100
        j = int(np.nanargmax(err))
        w = scorer.weigh(obs, np.stack([r.states[k], best.best]))
        print(
            f"position {k} (frame {f}): worst joint {r.point_names[j]} {err[j]:.0f} cm; weight tracked {w[0]:.4f}, "
            f"near truth {w[1]:.4f} (that pose {near:.1f} cm from the truth)"
            + (" -> the weight prefers the tracked pose" if w[0] > w[1] else "")
        )
        if args.forms:
            counts = scorer.state_counts(obs, np.stack([r.states[k], best.best]))
            print(
                "   "
                + " | ".join(
                    f"{n} {a:.4f} / {b:.4f}" for n, (a, b) in ((n, combine(counts, p)) for n, p in forms.items())
                )
            )
    frames.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
