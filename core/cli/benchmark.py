"""``wombat benchmark accuracy``: reproduce a tracking accuracy figure on a scene from real mocap.

Builds the scene (``scene from-mocap`` defaults: 8 cameras, 2 cm, 30 fps) unless it exists, tracks it
initialised and adapted from truth at frame 0, and writes ``errors.json``, ``table.md`` (per joint)
and ``errors.png`` (error over frames) into ``--out``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np


from core.cli.progress import ProgressBar


def markdown_table(tab: dict, names, title: str) -> str:
    rows = [
        f"**{title}**",
        "",
        "| joint | mean cm | median cm | p95 cm | max cm | lost frames |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for n in names:
        s = tab["per_joint_cm"][n]
        rows.append(
            f"| {n} | {s['mean']:.1f} | {s['median']:.1f} | {s['p95']:.1f} | {s['max']:.1f} | "
            f"{tab['lost_joints'].get(n, 0)} |"
        )
    rows.append(
        f"| **all** | **{tab['mean_cm']:.1f}** | {tab['median_cm']:.1f} | {tab['p95_cm']:.1f} | "
        f"{tab['max_cm']:.1f} | {len(tab['lost_frames'])} |"
    )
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


def _mean(summary: dict) -> str:
    v = summary["overall"]["mean"]
    return "-" if v is None else f"{v:.2f}"


def protocol_line(report: dict) -> str:
    """One line of the report: the raw, corrected and aligned mean errors (cm) and the seconds lost."""
    return (
        f"mean error (cm): raw {_mean(report['raw'])}, corrected {_mean(report['corrected'])}, "
        f"aligned {_mean(report['aligned'])}; lost {report['lost']['seconds_lost']:.2f} s "
        f"(calibration: the first {report['calibration']['seconds']:g} s, not in 'corrected')"
    )


def cmd_accuracy(args) -> int:
    from core.app import RunSpec, run
    from core.cli.track import _params, _result_body
    from core.evaluate.protocol import evaluate_run
    from core.evaluate.joints import error_table
    from core.mocap import load_truth_npz
    from core.tracking.params import preset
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
    result = run(RunSpec(scene, out / "run.npz", params), progress=bar)
    bar.close()
    truth = load_truth_npz(scene / "truth.npz")
    names = result.point_names
    tab = error_table(result.points, truth.positions[result.frames], names, result.frames)
    fps = len(result) / result.seconds.sum()
    tab["frames_per_s"] = round(float(fps), 2)
    tab["params"] = params.to_dict()
    tab["source"] = str(Path(args.file).resolve())
    (out / "errors.json").write_text(json.dumps(tab, indent=2) + "\n")
    report = evaluate_run(
        result,
        truth.positions,
        _result_body(result, out / "run.npz"),
        truth.fps,
        angles=args.angles,
        source=str(scene / "truth.npz"),
    )
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    rec = f", recovery {params.partitioning.recovery:g}" if params.partitioning.recovery else ""
    layers = np.bincount(np.asarray(result.partition_of_layer, np.int64))  # as the run searched
    first = "the trunk" if params.partitioning.scheme == "hierarchical" else "the first partition"
    trunk = f" ({layers[0]} for {first})" if len(layers) > 1 and layers[0] != layers[-1] else ""
    title = (
        f"{Path(args.file).name}, {len(result)} frames, {params.annealing.particles} particles x "
        f"{params.annealing.layers} layers{trunk}, {params.partitioning.scheme} search{rec}, {fps:.1f} frames/s"
    )
    (out / "table.md").write_text(markdown_table(tab, names, title))
    save_png(out / "errors.png", error_plot(result, truth, f"joint error (cm) over frames: {Path(args.file).name}"))
    print(open(out / "table.md").read())
    print(protocol_line(report))
    print(f"wrote {out}/errors.json, report.json, table.md, errors.png")
    return 0


def cmd_studies(args) -> int:
    """Run the component studies (sweep presets) on one scene over seeds; write the table and plots."""
    from core.batch.studies import STUDIES, grid_image, study, study_table
    from core.volume.snapshot import save_png

    if not Path(args.scene).exists():
        raise ValueError(f"{args.scene}: no such scene (make one with `wombat scene from-mocap FILE --out DIR`)")
    chosen = [study(k) for k in args.only.split(",")] if args.only else list(STUDIES)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = [int(s) for s in args.seeds.split(",")]
    frames = {"study": args.frames, "budget": args.budget_frames}
    results, images = [], []
    cluster, threads = None, None
    scheduler = args.scheduler
    if scheduler is None:  # one local cluster for all the studies
        from dask.distributed import LocalCluster

        cluster = LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        )
        scheduler = cluster.scheduler_address
        threads = max(1, (os.cpu_count() or 1) // args.workers)
    try:
        failed = _run_studies(args, chosen, seeds, frames, scheduler, threads, out, results, images)
    finally:
        if cluster is not None:
            cluster.close()
    table = study_table(results, str(args.scene), frames)
    (out / "studies.md").write_text(table)
    save_png(out / "studies.png", grid_image(images))
    print(table)
    print(f"wrote {out}/studies.md, studies.png and study_<name>.png")
    if failed:
        print(f"{failed} runs failed (see above); the table leaves them out")
    return 1 if failed else 0


def _run_studies(args, chosen, seeds, frames, scheduler, threads, out, results, images) -> int:
    """Run the chosen studies, filling ``results`` and ``images``; returns the number of failed runs."""
    from core.batch.studies import study_plot, summarise
    from core.batch.sweep import load_spec, run_sweep
    from core.volume.snapshot import save_png

    failed = 0
    for s in chosen:
        sweep = load_spec(
            preset=s.preset,
            overrides={"scenes": [args.scene], "seeds": seeds, "frames": frames[s.frames], "out": str(out / s.key)},
        )
        print(f"study {s.key} (thesis fig. {s.figure}): {len(sweep.tasks)} runs -> {sweep.out}")
        bar = ProgressBar(len(sweep.tasks), s.key, unit="runs")
        rows = run_sweep(sweep, scheduler=scheduler, progress=bar, threads=threads)
        bar.close()
        for r in rows:
            if r.get("error"):
                failed += 1
                print(f"  run {r['id']} failed: {r['error']}")
        choices = summarise(s, rows)
        results.append((s, choices))
        img = study_plot(s, choices)
        save_png(out / f"study_{s.key}.png", img)
        images.append(img)
    return failed


def add_parser(sub) -> None:
    from core.cli.track import add_filter_options

    b = sub.add_parser("benchmark", help="reproducible accuracy benchmarks on real mocap")
    bsub = b.add_subparsers(dest="benchmark_command", required=True)
    a = bsub.add_parser("accuracy", help="scene from a mocap file, track from truth at frame 0, error table")
    a.add_argument("file", help="mocap file (e.g. ../shared/data/mocap/cmu_bvh_131/131_01.bvh)")
    a.add_argument("--frames", type=int, help="frames at 30 fps (default: all)")
    a.add_argument("--out", required=True, help="folder for the scene, run, table and plot")
    a.add_argument(
        "--angles",
        action="store_true",
        help="also compare joint angles in report.json (the truth's IK: about 0.2 s a frame)",
    )
    add_filter_options(a)
    a.set_defaults(func=cmd_accuracy)
    st = bsub.add_parser("studies", help="the thesis's component studies (fig. 5.2-5.7) over seeds, table and plots")
    st.add_argument("--scene", required=True, help="scene folder (e.g. made by benchmark accuracy or scene from-mocap)")
    st.add_argument("--out", required=True, help="folder for the studies' runs, table and plots")
    st.add_argument("--seeds", default="0,1,2", help="comma-separated seeds (default 0,1,2)")
    st.add_argument("--frames", default="0:90", help="frame range of the studies (default 0:90)")
    st.add_argument(
        "--budget-frames",
        default="0:30",
        help="frame range of the particles x layers study at 10,000 evaluations (default 0:30)",
    )
    st.add_argument("--only", help="comma-separated studies: diffusion,overlap,elites,partitions,survival,layers")
    st.add_argument("--workers", type=int, default=1, help="Dask workers of the local cluster (default 1)")
    st.add_argument("--scheduler", help="address of a running Dask scheduler")
    st.set_defaults(func=cmd_studies)
