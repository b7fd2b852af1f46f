"""``wombat benchmark accuracy``: reproduce a tracking accuracy figure on a scene from real mocap.

Builds the scene (``scene from-mocap`` defaults: 8 cameras, 2 cm, 30 fps) unless it exists, tracks it
initialised and adapted from truth at frame 0, and writes ``errors.json``, ``table.md`` (per joint)
and ``errors.png`` (error over frames) into ``--out``.
"""

from __future__ import annotations

import json
from pathlib import Path


from core.progress import ProgressBar


def markdown_table(tab: dict, names, title: str) -> str:
    rows = [f"**{title}**", "", "| joint | mean cm | median cm | p95 cm | max cm | lost frames |",
            "|---|---:|---:|---:|---:|---:|"]
    for n in names:
        s = tab["per_joint_cm"][n]
        rows.append(f"| {n} | {s['mean']:.1f} | {s['median']:.1f} | {s['p95']:.1f} | {s['max']:.1f} | "
                    f"{tab['lost_joints'].get(n, 0)} |")
    rows.append(f"| **all** | **{tab['mean_cm']:.1f}** | {tab['median_cm']:.1f} | {tab['p95_cm']:.1f} | "
                f"{tab['max_cm']:.1f} | {len(tab['lost_frames'])} |")
    return "\n".join(rows) + "\n"


def error_plot(result, truth, title: str):
    """Error over frames: the mean of the 15 joints and the joints that get lost most often."""
    from core.evaluate.joints import joint_errors
    from core.evaluate.plot import line_plot

    names = result.point_names
    err = joint_errors(result.points, truth.positions[result.frames]) * 100
    series = {"mean of 15 joints": (result.frames, err.mean(axis=1))}
    for n in ("wrist_l", "wrist_r", "elbow_r", "ankle_l", "ankle_r", "knee_r"):
        series[n] = (result.frames, err[:, names.index(n)])
    return line_plot(series, title=title, hlines={"15 cm (lost)": 15.0})


def cmd_accuracy(args) -> int:
    from core.cli_track import _params
    from core.evaluate.joints import error_table
    from core.mocap import load_truth_npz
    from core.tracking.params import preset
    from core.tracking.run import track
    from core.volume.scene import scene_from_mocap
    from core.volume.snapshot import save_png

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scene = out / "scene"
    if not (scene / "scene.json").is_file():
        bar = ProgressBar(0, "scene")
        scene_from_mocap(args.file, scene, frames=args.frames, progress=bar)
        bar.close()
    params = _params(preset(args.preset or "wombat"), args)
    bar = ProgressBar(0, "tracking")
    result = track(scene, out / "run.npz", params, progress=bar)
    bar.close()
    truth = load_truth_npz(scene / "truth.npz")
    names = result.point_names
    tab = error_table(result.points, truth.positions[result.frames], names, result.frames)
    fps = len(result) / result.seconds.sum()
    tab["frames_per_s"] = round(float(fps), 2)
    tab["params"] = params.to_dict()
    tab["source"] = str(Path(args.file).resolve())
    (out / "errors.json").write_text(json.dumps(tab, indent=2) + "\n")
    rec = f", recovery {params.partitioning.recovery:g}" if params.partitioning.recovery else ""
    title = (f"{Path(args.file).name}, {len(result)} frames, {params.annealing.particles} particles x "
             f"{params.annealing.layers} layers, {params.partitioning.scheme} search{rec}, {fps:.1f} frames/s")
    (out / "table.md").write_text(markdown_table(tab, names, title))
    save_png(out / "errors.png", error_plot(result, truth, f"joint error (cm) over frames: {Path(args.file).name}"))
    print(open(out / "table.md").read())
    print(f"wrote {out}/errors.json, table.md, errors.png")
    return 0


def add_parser(sub) -> None:
    from core.cli_track import add_filter_options

    b = sub.add_parser("benchmark", help="reproducible accuracy benchmarks on real mocap")
    bsub = b.add_subparsers(dest="benchmark_command", required=True)
    a = bsub.add_parser("accuracy", help="scene from a mocap file, track from truth at frame 0, error table")
    a.add_argument("file", help="mocap file (e.g. ../shared/data/mocap/cmu_bvh_131/131_01.bvh)")
    a.add_argument("--frames", type=int, help="frames at 30 fps (default: all)")
    a.add_argument("--out", required=True, help="folder for the scene, run, table and plot")
    add_filter_options(a)
    a.set_defaults(func=cmd_accuracy)
