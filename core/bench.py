"""``wombat bench``: throughput of the core kernels, measured after warm-up.

Later issues add their kernels here; every figure is a real timed run.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np


def _best_rate(fn, items: int, repeats: int, min_time: float = 0.2) -> float:
    """Items per second of the best of ``repeats`` timed rounds (each >= min_time)."""
    best = 0.0
    for _ in range(repeats):
        n, t0 = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            dt = time.perf_counter() - t0
            if dt >= min_time:
                break
        best = max(best, n * items / dt)
    return best


def run_bench(n_poses: int = 10_000, repeats: int = 5, seed: int = 0) -> dict:
    """Benchmark batched forward kinematics of the default model (and its numpy twin)."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch, forward_kinematics_numpy

    body = default_body()
    rng = np.random.default_rng(seed)
    Q = body.random_states(rng, n_poses, translation_spread=1.0)
    T = np.empty((n_poses, body.n_segments, 4, 4))
    P = np.empty((n_poses, body.n_points, 3))
    forward_kinematics_batch(body, Q[:2], T[:2], P[:2])  # warm-up: compile / load the cache
    fk = _best_rate(lambda: forward_kinematics_batch(body, Q, T, P), n_poses, repeats)
    Qn = Q[:1000]
    fk_np = _best_rate(lambda: forward_kinematics_numpy(body, Qn), len(Qn), 2)
    from numba import get_num_threads

    return {
        "fk_poses_per_s": round(fk),
        "fk_numpy_poses_per_s": round(fk_np),
        "fk_batch": n_poses,
        "model": body.name,
        "segments": body.n_segments,
        "dofs": body.n_dofs,
        "threads": get_num_threads(),
        "cpus": os.cpu_count(),
        "machine": platform.machine(),
        "python": platform.python_version(),
    }
