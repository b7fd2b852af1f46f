"""Score the start from the volume (``--init auto``) on real motions turned to several headings.

For each motion and heading it makes (or reuses) a one-frame scene of the suite's default variation
(``SceneOptions(heading_deg=...)``, the frame ``--start`` of the motion at 30 fps), finds the pose with
:func:`core.tracking.auto_init.find_pose` (the default model, the ``wombat`` preset) and prints the
start frame's errors against the truth: raw (the model's points against the truth's joints) and
aligned (after one rigid move: the pose's shape), the model's own floor (its best fit to the truth by
inverse kinematics), the body's heading found and true, whether the limbs came out left for right, the
time and the weighings; ``--scaled`` scales the model to the frame's hull height first (as the
``volume`` adaptation begins). docs/auto-start.md has the figures.

    python scripts/auto_start_eval.py --out /tmp/auto-scenes --start 20 --headings 0,100,200,290
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

MOTIONS = (
    "cmu131/131_01",
    "bandai/kick_normal_001",
    "bandai/punch_normal_001",
    "bandai/dance-short_normal_001",
    "bandai/slash_normal_001",
    "cmu/zombie",
)
#: left and right joints of the 15 (shoulder, elbow, wrist, hip, knee, ankle), swapped to test for a mirror
LEFT = (3, 4, 5, 9, 10, 11)
RIGHT = (6, 7, 8, 12, 13, 14)


def heading_of(J: np.ndarray) -> float:
    """Degrees: the heading a body with joints ``J (15, 3)`` faces (the root's ``rz`` of an upright model)."""
    right = (J[12] - J[9]) + (J[6] - J[3])
    right[2] = 0.0
    forward = np.cross([0.0, 0.0, 1.0], right / np.linalg.norm(right))
    return float(np.degrees(np.arctan2(-forward[0], forward[1])))


def make_scene(motion, heading: float, start: int, out: Path) -> Path:
    from core.batch.suite import motions
    from core.volume.scene import SceneOptions, scene_from_mocap

    folder = out / f"{motion.replace('/', '_')}_s{start}_h{int(heading)}"
    if not (folder / "scene.json").is_file():
        files = {m.name: m.path for m in motions()}
        scene_from_mocap(
            files[motion], folder, fps=30.0, start=start, frames=1, options=SceneOptions(heading_deg=heading)
        )
    return folder


def score(folder: Path, seed: int = 0, scaled: bool = False) -> dict:
    from core.evaluate.protocol import aligned_estimate
    from core.measure.weight import Scorer, observe
    from core.mocap import load_truth_npz
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics
    from core.tracking.auto_init import find_pose
    from core.tracking.params import preset
    from core.volume.scene import Frames

    body, params = default_body(), preset("wombat")
    with Frames(folder) as frames:
        grid = frames.frame(0)
    if scaled:  # the model scaled to the hull's height, as the volume adaptation begins
        from core.model.adapt import scale_to_height

        z = np.flatnonzero(np.asarray(grid.occupancy).any(axis=(0, 1)))
        body = scale_to_height(body, (z[-1] - z[0] + 1) * grid.voxel_size)
    truth = load_truth_npz(folder / "truth.npz").positions[0]
    obs = observe(grid, params.weighting)
    scorer = Scorer(body, grid.voxel_size, params.weighting)
    t0 = time.perf_counter()
    found = find_pose(body, obs, params, seed=seed, scorer=scorer)
    seconds = time.perf_counter() - t0
    _, P = forward_kinematics(body, found.state)
    raw = np.linalg.norm(P - truth, axis=1)
    aligned = np.linalg.norm(aligned_estimate(P[None], truth[None])[0] - truth, axis=1)
    mirrored = P.copy()
    mirrored[list(LEFT + RIGHT)] = P[list(RIGHT + LEFT)]
    limbs = list(LEFT + RIGHT)
    swapped = np.linalg.norm(mirrored - truth, axis=1)[limbs].mean() < raw[limbs].mean()
    from core.model.ik import solve_ik

    _, Q = forward_kinematics(body, solve_ik(body, truth).state)  # the model's best fit: its definitions' floor
    turn = (found.info["heading_deg"] - heading_of(truth) + 180.0) % 360.0 - 180.0
    return {
        "scene": folder.name,
        "raw_cm": round(100 * float(raw.mean()), 1),
        "aligned_cm": round(100 * float(aligned.mean()), 1),
        "ik_raw_cm": round(100 * float(np.linalg.norm(Q - truth, axis=1).mean()), 1),
        "heading_error_deg": round(float(turn), 1),
        "left_right_swapped": bool(swapped),
        "seconds": round(seconds, 1),
        "evaluations": found.info["evaluations"],
        "weights": found.info["weights"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="folder of the scenes (made once, then reused)")
    ap.add_argument("--motions", default=",".join(MOTIONS), help="suite motions, comma separated")
    ap.add_argument("--headings", default="0,100,200,290", help="degrees the subject is turned, comma separated")
    ap.add_argument("--start", type=int, default=20, help="the motion's frame at 30 fps (default 20)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scaled", action="store_true", help="the model scaled to the frame's hull height first")
    ap.add_argument("--json", type=Path, help="also write the rows here")
    args = ap.parse_args(argv)
    rows = []
    for motion in args.motions.split(","):
        for h in (float(x) for x in args.headings.split(",")):
            row = score(make_scene(motion, h, args.start, args.out), args.seed, args.scaled)
            rows.append(row)
            print(json.dumps(row), flush=True)
    raw = [r["raw_cm"] for r in rows]
    print(
        f"{len(rows)} starts: raw mean {np.mean(raw):.1f} cm (median {np.median(raw):.1f}), aligned "
        f"{np.mean([r['aligned_cm'] for r in rows]):.1f} cm, heading off by > 45 deg in "
        f"{sum(abs(r['heading_error_deg']) > 45 for r in rows)}, left/right swapped in "
        f"{sum(r['left_right_swapped'] for r in rows)}, {np.mean([r['seconds'] for r in rows]):.1f} s each"
    )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
