#!/usr/bin/env python
"""Bit-for-bit comparison of tracking runs before and after a change.

    .venv/bin/python scripts/compare_results.py record DIR    # before the change
    .venv/bin/python scripts/compare_results.py check DIR     # after it: exit 1 on any difference

Three scenes made from real motion capture with the scene generator
(``scene from-mocap`` defaults: 8 cameras, 2 cm, 30 fps) — the CMU 131_01 walk,
the Bandai kick and the CMU lambada — are each tracked for their first 60
frames under the presets ``wombat`` and ``thesis`` and the seeds 0, 1 and 2
(18 runs), through :func:`core.tracking.run.track`. ``record`` stores each
run's states, weights, evaluation points, evaluation counts, recovered limbs
and layer diagnostics (all but the seconds) in ``DIR``; ``check`` tracks
again with the settings ``record`` wrote and compares every array with
``np.array_equal``, printing one row per run.

The scenes are made once and kept in ``--scenes`` (default
``$TMPDIR/wombat-compare/scenes``, outside the repository); the mocap is read
from ``$WOMBAT_DATA`` (default ``../shared/data`` next to the checkout).
Comparisons hold on one machine: numba's kernels and the BLAS may round
differently elsewhere.

The code compared is the checkout this script lives in (its folder's parent
comes first on ``sys.path``), so a copy of an older commit with this script
in it records that commit's results.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

#: name -> mocap file under $WOMBAT_DATA/mocap
SCENES = {
    "walk": "cmu_bvh_131/131_01.bvh",
    "kick": "bandai_namco/dataset-1_kick_normal_001.bvh",
    "lambada": "cmu_asfamc/lambada.amc",
}
PRESETS = ("wombat", "thesis")
SEEDS = (0, 1, 2)
FRAMES = 60
#: the arrays of a run that must agree (the diagnostics without their last column, the seconds)
ARRAYS = ("states", "weights", "points", "evaluations", "recovered", "diagnostics", "partition_of_layer")


def data_dir() -> Path:
    return Path(os.environ.get("WOMBAT_DATA", ROOT.parent / "shared" / "data"))


def scene(name: str, cache: Path, frames: int) -> Path:
    """The scene folder of ``name`` (its first ``frames`` frames), made unless it is in ``cache``."""
    from core.volume.scene import scene_from_mocap

    folder = cache / f"{name}-{frames}"
    if not (folder / "scene.json").is_file():
        src = data_dir() / "mocap" / SCENES[name]
        if not src.is_file():
            sys.exit(f"compare_results: {src} not found (set WOMBAT_DATA)")
        print(f"making scene {name} from {src} ({frames} frames) in {folder}", flush=True)
        scene_from_mocap(src, folder, frames=frames)
    return folder


def run_one(folder: Path, preset_name: str, seed: int, frames: int) -> dict:
    """Track ``frames`` frames of a scene; the arrays compared."""
    from core.tracking.params import preset
    from core.tracking.run import track

    params = preset(preset_name).with_annealing(seed=seed)
    with tempfile.TemporaryDirectory(prefix="wombat-compare-") as tmp:
        r = track(folder, Path(tmp) / "run.npz", params, start=0, stop=frames)
    return {
        "states": r.states,
        "weights": r.weights,
        "points": r.points,
        "evaluations": r.evaluations,
        "recovered": r.recovered,
        "diagnostics": r.diagnostics[..., :6],
        "partition_of_layer": r.partition_of_layer,
    }


def runs(settings: dict):
    for name in settings["scenes"]:
        for p in settings["presets"]:
            for s in settings["seeds"]:
                yield name, p, s, f"{name}-{p}-seed{s}.npz"


def git_head() -> str:
    import subprocess

    try:
        return subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):  # a copy without .git
        return "unknown"


def record(out: Path, cache: Path, settings: dict) -> int:
    out.mkdir(parents=True, exist_ok=True)
    (out / "settings.json").write_text(
        json.dumps(
            {**settings, "commit": git_head(), "root": str(ROOT), "created": time.strftime("%Y-%m-%dT%H:%M:%S")},
            indent=2,
        )
    )
    for name, p, s, file in runs(settings):
        t0 = time.perf_counter()
        arrays = run_one(scene(name, cache, settings["frames"]), p, s, settings["frames"])
        np.savez(out / file, **arrays)
        print(f"recorded {file} ({time.perf_counter() - t0:.1f} s)", flush=True)
    return 0


def check(base: Path, cache: Path) -> int:
    settings = json.loads((base / "settings.json").read_text())
    print(f"baseline {base} (commit {settings.get('commit', '?')[:12]}), checking {ROOT} at {git_head()[:12]}")
    head = f"{'scene':8} {'preset':7} {'seed':>4}  " + " ".join(f"{a[:11]:>11}" for a in ARRAYS) + "  result"
    print(head)
    print("-" * len(head))
    bad = 0
    for name, p, s, file in runs(settings):
        with np.load(base / file, allow_pickle=False) as z:
            want = {k: z[k] for k in ARRAYS}
        got = run_one(scene(name, cache, settings["frames"]), p, s, settings["frames"])
        same = {k: bool(np.array_equal(got[k], want[k])) for k in ARRAYS}
        ok = all(same.values())
        bad += not ok
        cells = " ".join(f"{'equal' if same[k] else 'DIFFERS':>11}" for k in ARRAYS)
        extra = ""
        if not same["states"] and got["states"].shape == want["states"].shape:
            diff = np.abs(got["states"] - want["states"]).max(axis=1)
            extra = f" (first frame differing: {int(np.flatnonzero(diff > 0)[0])}, max |Δ| {diff.max():.3g})"
        print(f"{name:8} {p:7} {s:>4}  {cells}  {'SAME' if ok else 'DIFFERENT'}{extra}", flush=True)
    n = sum(1 for _ in runs(settings))
    print(f"{n - bad} of {n} runs bit for bit equal")
    return 1 if bad else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=("record", "check"))
    ap.add_argument("dir", type=Path, help="where record writes the runs and check reads them")
    ap.add_argument(
        "--scenes",
        type=Path,
        default=Path(tempfile.gettempdir()) / "wombat-compare" / "scenes",
        help="cache of the scenes (made when missing)",
    )
    ap.add_argument("--only", help=f"record: a comma-separated subset of the scenes ({', '.join(SCENES)}); default all")
    ap.add_argument("--frames", type=int, default=FRAMES, help=f"record: frames per run (default {FRAMES})")
    a = ap.parse_args(argv)
    if a.mode == "record":
        names = a.only.split(",") if a.only else list(SCENES)
        unknown = [n for n in names if n not in SCENES]
        if unknown:
            ap.error(f"unknown scene(s) {', '.join(unknown)}; the scenes are {', '.join(SCENES)}")
        settings = {"scenes": names, "presets": list(PRESETS), "seeds": list(SEEDS), "frames": a.frames}
        return record(a.dir, a.scenes, settings)
    return check(a.dir, a.scenes)


if __name__ == "__main__":
    sys.exit(main())
