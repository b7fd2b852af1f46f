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

    carve = bench_carve(repeats=repeats)
    return {
        "fk_poses_per_s": round(fk),
        "fk_numpy_poses_per_s": round(fk_np),
        "fk_batch": n_poses,
        "model": body.name,
        "segments": body.n_segments,
        "dofs": body.n_dofs,
        **carve,
        "threads": get_num_threads(),
        "cpus": os.cpu_count(),
        "machine": platform.machine(),
        "python": platform.python_version(),
    }


def bench_carve(repeats: int = 5) -> dict:
    """Shape from silhouette of one frame: 8 cameras of 640x480, 2 cm voxels, 2.5 x 2.5 x 2.2 m."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics
    from core.model.motion import synthetic_walk
    from core.volume.cameras import ring_rig
    from core.volume.carve import carve
    from core.volume.grid import GridSpec
    from core.volume.render import render_silhouettes
    from core.volume.surface import capsules_from_joints

    body = default_body()
    spec = GridSpec.from_bounds((-1.25, -1.25, 0.0), (1.25, 1.25, 2.2), 0.02)
    rig = ring_rig(*spec.bounds(), n_cameras=8, size=(640, 480))
    q = synthetic_walk(body, 8)[7]
    q[body.dof("root.ty")] = 0.0
    _, joints = forward_kinematics(body, q)
    caps = capsules_from_joints(joints)
    sil = render_silhouettes(rig, caps)
    out = np.empty(spec.shape, np.uint8)
    carve(sil, rig, spec, out=out)  # warm-up
    rate = _best_rate(lambda: carve(sil, rig, spec, out=out), 1, repeats)
    render = _best_rate(lambda: render_silhouettes(rig, caps), 1, repeats)
    return {"carve_frames_per_s": round(rate, 1), "carve_grid": list(spec.shape),
            "carve_occupied_voxels": int(out.sum()), "render_frames_per_s": round(render, 1)}
