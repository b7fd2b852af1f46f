"""``wombat bench``: throughput of the core kernels, measured after warm-up.

New kernels add their figures here; every figure is a real timed run. The
workbench's responsiveness (Qt and VTK, which core never imports) is timed by
``wombat bench --gui`` in :mod:`wombat_gui.bench`; docs/performance.md lists
the figures measured and the commands that gave them.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import replace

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


def run_bench(n_poses: int = 10_000, repeats: int = 5, seed: int = 0, scene=None, frames: int = 20) -> dict:
    """Benchmark batched forward kinematics of the default model (and its numpy twin), carving and
    tracking (:func:`bench_tracking`, over ``frames`` frames)."""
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
    tracking = bench_tracking(repeats=repeats, frames=frames, scene=scene)
    return {
        "fk_poses_per_s": round(fk),
        "fk_numpy_poses_per_s": round(fk_np),
        "fk_batch": n_poses,
        "model": body.name,
        "segments": body.n_segments,
        "dofs": body.n_dofs,
        **carve,
        **tracking,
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
    return {
        "carve_frames_per_s": round(rate, 1),
        "carve_grid": list(spec.shape),
        "carve_occupied_voxels": int(out.sum()),
        "render_frames_per_s": round(render, 1),
    }


def _walk_scene(frames: int):
    """Frames of a scene made from the project's own walk (no shared data needed)."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.cameras import ring_rig
    from core.volume.carve import carve
    from core.volume.grid import GridSpec, VoxelGrid
    from core.volume.render import render_silhouettes
    from core.volume.scene import scene_bounds
    from core.volume.surface import capsules_from_joints

    body = default_body()
    Q = synthetic_walk(body, frames)
    _, J = forward_kinematics_batch(body, Q)
    spec = GridSpec.from_bounds(*scene_bounds(J, 0.02, 0.3), 0.02)
    rig = ring_rig(*spec.bounds())
    grids = [
        VoxelGrid(
            carve(render_silhouettes(rig, capsules_from_joints(j)), rig, spec).astype(bool),
            spec.origin,
            spec.voxel_size,
        )
        for j in J
    ]
    return body, Q, grids


#: The early annealing layers the fast wombat run of :func:`bench_tracking` weighs coarse when the preset
#: does not: 12 of the trunk's 14 (the limbs' searches weigh fine, ``annealing.coarse_limbs`` off), as
#: measured on the robustness suite (docs/accuracy.md).
BENCH_COARSE_LAYERS = 12


def _coarse(params, layers: int):
    """``params`` with its first ``layers`` annealing layers of each search weighed coarse."""
    return replace(params, annealing=replace(params.annealing, coarse_layers=layers))


def bench_tracking(repeats: int = 3, frames: int = 20, scene=None) -> dict:
    """Particle evaluations per second (FK + weighting, all cores) and frames per second of
    whole tracking runs, on the same frames from the same seed:

    ``wombat_fps``, ``wombat_error_cm``
        the wombat preset with the faster evaluation: each search's particles weighed walking
        only the parts it moves (as always) and its early layers on a grid twice as coarse (the
        preset's ``annealing.coarse_layers``, or :data:`BENCH_COARSE_LAYERS` where it has none);
    ``wombat_full_fps``, ``wombat_full_error_cm``
        the same at full resolution everywhere (``coarse_layers=0``);
    ``wombat_every_part_fps``, ``wombat_every_part_error_cm``
        at full resolution, every part of every particle walked: the evaluation before
        either saving (the same result as ``wombat_full``);
    ``track_fps``, ``track_error_cm``
        the thesis's setting (100 particles x 20 layers, global search), as it is;
    ``track_fast_fps``, ``track_fast_error_cm``
        the thesis's setting with all its layers but the last weighed coarse.

    Each with its CPU seconds a frame (``*_cpu_s_per_frame``, all threads: the figure to
    compare on a machine other jobs load) and evaluations a frame; ``*_speedup`` keys give
    the fast runs' frames per second over the full ones'.

    The errors are the mean distance of the evaluation points to the truth's joints, in cm
    (the frames' mean). ``scene`` may name a scene folder (e.g. one made from real mocap);
    by default a scene from the project's own walk is built on the fly.
    """
    from core.measure.weight import Observation, Scorer
    from core.model.kinematics import forward_kinematics_batch
    from core.tracking.params import FilterParams, preset
    from core.tracking.tracker import Tracker

    if scene is None:
        body, Q, grids = _walk_scene(frames)
        init = Q[0]
        truth = forward_kinematics_batch(body, Q)[1]
        source = "synthetic walk"
    else:
        from core.mocap import load_truth_npz
        from core.model.adapt import fit_to_joints
        from core.model.default import default_body
        from core.volume.scene import open_volumes

        with open_volumes(scene) as seq:
            grids = [seq.frame(k) for k in range(min(frames, len(seq)))]
        truth = load_truth_npz(f"{scene}/truth.npz").positions[: len(grids)]
        fit = fit_to_joints(default_body(), truth[0])
        body, init, source = fit.body, fit.state, str(scene)

    class Frames:
        def __init__(self, n=len(grids)):
            self.n = n

        def frame(self, k):
            return grids[k]

        def __len__(self):
            return self.n

    scorer = Scorer(body, 0.02)
    obs = Observation.from_grid(grids[0])
    rng = np.random.default_rng(0)
    states = body.clip(init + rng.normal(0.0, 0.05, (100, body.n_dofs)))
    scorer.weigh(obs, states)
    evals = _best_rate(lambda: scorer.weigh(obs, states), len(states), repeats)

    def once(params, moving_only=True):
        """Seconds, CPU seconds, the mean joint error (cm) and evaluations a frame of one run."""
        tracker = Tracker(body, grids[0].voxel_size, params, fps=30.0)
        tracker.weigh_moving_only = moving_only
        c0, t0 = time.process_time(), time.perf_counter()
        out = tracker.run(Frames(), init)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        err = np.nanmean(np.linalg.norm(np.stack([r.points for r in out]) - truth, axis=2))
        return wall, cpu, round(100 * float(err), 2), round(float(np.mean([r.evaluations for r in out])))

    wombat = preset("wombat")
    fast_layers = wombat.annealing.coarse_layers or BENCH_COARSE_LAYERS
    thesis = FilterParams()
    configs = {
        "track": (thesis, True),
        "track_fast": (_coarse(thesis, thesis.annealing.layers - 1), True),
        "wombat": (_coarse(wombat, fast_layers), True),
        "wombat_full": (_coarse(wombat, 0), True),
        "wombat_every_part": (_coarse(wombat, 0), False),
    }
    for params, moving_only in configs.values():  # warm-up: every kernel compiled or loaded from the cache
        tracker = Tracker(body, grids[0].voxel_size, params, fps=30.0)
        tracker.weigh_moving_only = moving_only
        tracker.run(Frames(min(2, len(grids))), init)
    # rounds interleave the runs, so a load that comes and goes falls on each alike; the best round counts
    rounds = [{name: once(*c) for name, c in configs.items()} for _ in range(max(1, repeats // 2))]
    runs = {}
    for name in configs:
        wall = min(r[name][0] for r in rounds)
        cpu = min(r[name][1] for r in rounds)
        runs[name] = (round(len(grids) / wall, 2), round(cpu / len(grids), 3), *rounds[-1][name][2:])
    out = {"evals_per_s": round(evals)}
    for name, (fps, cpu, err, n) in runs.items():
        out |= {f"{name}_fps": fps, f"{name}_cpu_s_per_frame": cpu, f"{name}_error_cm": err}
        out |= {f"{name}_evals_per_frame": n}

    def ratio(a, b):
        """Frames a second of run ``a`` over run ``b``'s, and the same from their CPU seconds."""
        return {"": round(runs[a][0] / runs[b][0], 2), "_cpu": round(runs[b][1] / max(runs[a][1], 1e-9), 2)}

    for key, (a, b) in {
        "wombat_speedup_over_full": ("wombat", "wombat_full"),
        "wombat_speedup_over_every_part": ("wombat", "wombat_every_part"),
        "track_fast_speedup": ("track_fast", "track"),
    }.items():
        out |= {key + tag: v for tag, v in ratio(a, b).items()}
    return out | {
        "wombat_coarse_layers": fast_layers,
        "track_fast_coarse_layers": thesis.annealing.layers - 1,
        "track_frames": len(grids),
        "track_scene": source,
    }
