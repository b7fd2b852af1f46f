#!/usr/bin/env python
"""CPU seconds a frame of whole tracking runs on the synthetic walk, for comparing two versions of the code.

    NUMBA_NUM_THREADS=1 .venv/bin/python scripts/tracker_cpu.py wombat thesis wombat-c12

Each name is a setting: ``wombat`` (the preset), ``thesis`` (the thesis's setting, 100 x 20), ``wombat-cN``
(the preset with ``annealing.coarse_layers=N``). Each is run once on two frames (warm-up), then twice on 20
frames of the walk ``wombat bench`` builds; printed: the least CPU time a frame (``time.process_time``, all
threads), the mean joint error against the walk's truth and the evaluations a frame. Run it in a worktree of
each commit to compare them (docs/performance.md).
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402


def _setting(name: str):
    from core.tracking.params import FilterParams, preset

    if name == "thesis":
        return FilterParams()
    if name == "wombat":
        return preset("wombat")
    if name.startswith("wombat-c") and name[8:].isdigit():
        p = preset("wombat")
        return replace(p, annealing=replace(p.annealing, coarse_layers=int(name[8:])))
    raise SystemExit(f"tracker_cpu.py: unknown setting {name!r} (wombat, thesis, wombat-cN)")


def main(argv=None) -> int:
    from core.cli.bench import _walk_scene
    from core.model.kinematics import forward_kinematics_batch
    from core.tracking.tracker import Tracker

    names = list(sys.argv[1:] if argv is None else argv) or ["wombat"]
    settings = {n: _setting(n) for n in names}
    body, Q, grids = _walk_scene(20)
    J = forward_kinematics_batch(body, Q)[1]

    class Frames:
        def __init__(self, n):
            self.n = n

        def frame(self, k):
            return grids[k]

        def __len__(self):
            return self.n

    for name, params in settings.items():
        Tracker(body, 0.02, params, fps=30.0).run(Frames(2), Q[0])
        best = np.inf
        for _ in range(2):
            c0 = time.process_time()
            out = Tracker(body, 0.02, params, fps=30.0).run(Frames(len(grids)), Q[0])
            best = min(best, (time.process_time() - c0) / len(grids))
        err = 100 * np.mean([np.linalg.norm(r.points - j, axis=1).mean() for r, j in zip(out, J)])
        evals = np.mean([r.evaluations for r in out])
        print(f"{name}: {best * 1000:.1f} ms CPU/frame, {err:.2f} cm, {evals:.0f} evals", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
