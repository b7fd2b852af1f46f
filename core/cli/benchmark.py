"""``wombat benchmark accuracy``: reproduce a tracking accuracy figure on a scene from real mocap.

Builds the scene (``scene from-mocap`` defaults: 8 cameras, 2 cm, 30 fps) unless it exists, tracks it
initialised and adapted from truth at frame 0 once per seed (``--seeds``, ``--seed-base``), optionally
from several start frames drawn at random (``--starts``), and writes each run (``run-seedK.npz``,
``run-startF-seedK.npz``; ``run.npz`` is the first), ``report.json`` (the first run's report, every
run's and their spread), and ``errors.json``, ``table.md`` (per joint) and ``errors.png`` (error over
frames) of the first run into ``--out``.
"""

from __future__ import annotations

import json
import os
import sys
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


#: Without ``--frames``, the frames a drawn start leaves after it at least, in seconds: the calibration
#: window (1 s) and one scored second.
START_MIN_SECONDS = 2.0


def check_runs(seeds: int, starts: int) -> None:
    """Refuse a number of seeds or of start frames that names no run (``ValueError``)."""
    if seeds < 1:
        raise ValueError(f"--seeds must be at least 1 (one tracking run per seed), got {seeds}")
    if starts < 0:
        raise ValueError(f"--starts must be 0 (start at the first frame) or more, got {starts}")


def draw_starts(n_frames: int, count: int, length: int, seed: int) -> list[int]:
    """``count`` distinct start frames, drawn at random (seeded) from those with ``length`` frames from them on.

    The candidates are ``0 .. n_frames - length``; the starts come back sorted. ``ValueError`` when the
    sequence is too short for ``count`` of them.
    """
    if length > n_frames:
        raise ValueError(
            f"--starts needs {length} frames from each start frame, but the scene has {n_frames} frames: "
            "give a smaller --frames"
        )
    candidates = n_frames - length + 1
    if count > candidates:
        raise ValueError(
            f"--starts {count}: the scene's {n_frames} frames leave only {candidates} start frames with "
            f"{length} frames after them; ask for at most {candidates} starts or a smaller --frames"
        )
    rng = np.random.default_rng(seed)
    return sorted(int(f) for f in rng.choice(candidates, size=count, replace=False))


def _run_name(start: int | None, seed: int) -> str:
    return f"run-seed{seed}.npz" if start is None else f"run-start{start}-seed{seed}.npz"


def cmd_accuracy(args) -> int:
    import shutil
    from dataclasses import replace

    from core.app import RunSpec, run
    from core.cli.track import _params, _result_body
    from core.evaluate.protocol import evaluate_run, format_spread, spread
    from core.evaluate.joints import error_table
    from core.mocap import load_truth_npz
    from core.tracking.params import preset
    from core.volume.scene import scene_from_mocap
    from core.volume.snapshot import save_png

    n_seeds, n_starts = int(args.seeds), int(args.starts)
    check_runs(n_seeds, n_starts)
    if args.frames is not None and args.frames < 1:
        raise ValueError(f"--frames must be at least 1, got {args.frames}")
    params = _params(preset(args.preset or "wombat"), args)
    if args.seed_base is not None and args.seed is not None and args.seed_base != args.seed:
        raise ValueError("--seed and --seed-base both name the first seed: give one of them")
    seed_base = int(args.seed_base if args.seed_base is not None else params.annealing.seed)
    if seed_base < 0:
        raise ValueError(f"--seed-base must be 0 or more, got {seed_base}")
    seeds = list(range(seed_base, seed_base + n_seeds))

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scene = out / "scene"
    if not (scene / "scene.json").is_file():
        bar = ProgressBar(0, "scene")
        # drawn starts need room: the whole file, each run then tracks --frames of it
        scene_from_mocap(args.file, scene, frames=None if n_starts else args.frames, progress=bar)
        bar.close()
    truth = load_truth_npz(scene / "truth.npz")
    n_frames = len(truth.positions)
    if n_starts:
        length = args.frames if args.frames is not None else int(round(START_MIN_SECONDS * truth.fps))
        try:
            starts = draw_starts(n_frames, n_starts, length, seed_base)
        except ValueError as exc:
            raise ValueError(f"{exc} (the scene in {scene}; another --out makes one from the whole file)") from None
        plan = [(s, s + args.frames if args.frames is not None else None) for s in starts]
    else:
        plan = [(None, args.frames)]

    runs, reports, first = [], [], None
    total = len(plan) * len(seeds)
    for start, stop in plan:
        for seed in seeds:
            k = len(runs) + 1
            where = f"start {start}, " if start is not None else ""
            bar = ProgressBar(0, f"run {k}/{total} ({where}seed {seed})")
            path = out / _run_name(start, seed)
            p = replace(params, annealing=replace(params.annealing, seed=seed))
            result = run(RunSpec(scene, path, p, start=start or 0, stop=stop), progress=bar)
            bar.close()
            report = evaluate_run(
                result,
                truth.positions,
                _result_body(result, path),
                truth.fps,
                angles=args.angles,
                source=str(scene / "truth.npz"),
            )
            reports.append(report)
            first_frame = int(result.frames[0])
            runs.append({"seed": seed, "start": first_frame, "result": path.name, **report})
            if first is None:
                first = (result, path)
                shutil.copyfile(path, out / "run.npz")  # the first run, where readers of one run look

    result, path = first
    names = result.point_names
    tab = error_table(result.points, truth.positions[result.frames], names, result.frames)
    fps = len(result) / result.seconds.sum()
    tab["frames_per_s"] = round(float(fps), 2)
    tab["params"] = replace(params, annealing=replace(params.annealing, seed=seeds[0])).to_dict()
    tab["source"] = str(Path(args.file).resolve())
    (out / "errors.json").write_text(json.dumps(tab, indent=2) + "\n")
    report = dict(reports[0])
    report["runs"] = runs
    report["spread"] = spread(reports)
    if n_starts:
        report["per_start"] = {
            str(s): spread([r for r, run_ in zip(reports, runs) if run_["start"] == s]) for s in starts
        }
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    rec = f", recovery {params.partitioning.recovery:g}" if params.partitioning.recovery else ""
    layers = np.bincount(np.asarray(result.partition_of_layer, np.int64))  # as the run searched
    part = "the trunk" if params.partitioning.scheme == "hierarchical" else "the first partition"
    trunk = f" ({layers[0]} for {part})" if len(layers) > 1 and layers[0] != layers[-1] else ""
    title = (
        f"{Path(args.file).name}, {len(result)} frames, {params.annealing.particles} particles x "
        f"{params.annealing.layers} layers{trunk}, {params.partitioning.scheme} search{rec}, {fps:.1f} frames/s"
    )
    (out / "table.md").write_text(markdown_table(tab, names, title))
    save_png(out / "errors.png", error_plot(result, truth, f"joint error (cm) over frames: {Path(args.file).name}"))
    print(open(out / "table.md").read())
    print(f"first run ({runs[0]['result']}): " + protocol_line(reports[0]))
    if len(runs) > 1:
        at = f" x {len(plan)} start frames ({', '.join(str(s) for s in starts)})" if n_starts else ""
        print(f"\nspread over {len(runs)} runs: seeds {seeds[0]}..{seeds[-1]}{at}")
        print(format_spread(report["spread"]))
        if n_starts:
            for s in starts:
                sp = report["per_start"][str(s)].get("raw.mean_cm")
                if sp is not None:
                    print(f"  start {s}: raw mean {sp['mean']:.2f} cm (min {sp['min']:.2f}, max {sp['max']:.2f})")
    print(f"wrote {out}/errors.json, report.json, table.md, errors.png, " + ", ".join(r["result"] for r in runs))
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


def with_settings(params, settings):
    """``params`` with ``GROUP.NAME=VALUE`` settings (values in JSON: ``true``, ``1``, ``"mean"``), checked as
    a parameter file is (:meth:`FilterParams.from_dict`): ``ValueError`` naming the setting."""
    from core.tracking.params import FilterParams

    d = params.to_dict()
    for text in settings or ():
        key, eq, raw = text.partition("=")
        group, dot, name = key.strip().partition(".")
        if not eq or not dot or not name:
            raise ValueError(f"--set {text!r}: write GROUP.NAME=VALUE, e.g. partitioning.proposals=true")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw.strip()  # a bare word: a choice's name
        if group not in d:
            raise ValueError(f"--set {text!r}: no parameter group {group!r} (groups: {', '.join(d)})")
        d[group][name] = value
    return FilterParams.from_dict(d)


def cmd_suite(args) -> int:
    """``wombat benchmark suite``: the robustness suite (``--list``: its motions and variations)."""
    from dataclasses import replace

    from core.batch import suite as S
    from core.cli.track import _params
    from core.tracking.params import preset

    if args.list:
        listing = S.listing()
        if args.json:
            print(json.dumps(listing, indent=1))
        else:
            print("motions:")
            for m in listing["motions"]:
                print(f"  {m['name']:32s} {m['file']}")
            print("variations:")
            for v in listing["variations"]:
                print(f"  {v['name']:14s} {v['group']:12s} {v['about']}")
        return 0
    if not args.out:
        raise ValueError("--out is required: the folder for the suite's scenes, runs and table (or give --list)")
    motions, variations, frames, n_seeds = args.motions, args.variations, args.frames, args.seeds
    if args.quick:
        motions = motions or ",".join(S.QUICK["motions"])
        variations = variations or ",".join(S.QUICK["variations"])
        frames = frames or S.QUICK["frames"]
        n_seeds = n_seeds or 1
    frames = frames or 300
    n_seeds = 5 if n_seeds is None else n_seeds
    if n_seeds < 1:
        raise ValueError(f"--seeds must be at least 1, got {n_seeds}")
    params = with_settings(_params(preset(args.preset or "wombat"), args), args.set)
    base = int(args.seed_base if args.seed_base is not None else params.annealing.seed)
    params = replace(params, annealing=replace(params.annealing, seed=base))
    plan = S.plan_suite(
        args.out,
        motions,
        variations,
        frames,
        range(base, base + n_seeds),
        params,
        adapt=args.adapt,
        init=args.init,
        starts=args.starts,
        scene_frames=args.scene_frames,
    )
    print(
        f"suite: {len(plan.motions)} motions x {len(plan.variations)} variations = {len(plan.cells)} cells, "
        f"{len(plan.tasks)} runs of at most {plan.frames} frames -> {plan.out}",
        file=sys.stderr,
    )
    bar = ProgressBar(len(plan.cells) + len(plan.tasks), "suite", unit="scenes+runs")
    scene_rows, run_rows = S.run_suite(
        plan, scheduler=args.scheduler, workers=args.workers, progress=lambda k, n, what: bar(k, n, what)
    )
    bar.close()
    summary = S.summarise(plan, scene_rows, run_rows)
    paths = S.write_outputs(summary, plan.out)
    print(S.suite_markdown(summary))
    for c in summary["cells"]:
        if c["error"]:
            print(f"cell {c['cell']} failed: {c['error']}", file=sys.stderr)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 1 if summary["failed"] else 0


def add_parser(sub) -> None:
    from core.cli.track import add_filter_options

    b = sub.add_parser("benchmark", help="reproducible accuracy benchmarks on real mocap")
    bsub = b.add_subparsers(dest="benchmark_command", required=True)
    a = bsub.add_parser("accuracy", help="scene from a mocap file, track from truth at frame 0, error table")
    a.add_argument("file", help="mocap file (e.g. ../shared/data/mocap/cmu_bvh_131/131_01.bvh)")
    a.add_argument("--frames", type=int, help="frames at 30 fps (default: all); with --starts, the frames of each run")
    a.add_argument("--out", required=True, help="folder for the scene, run, table and plot")
    a.add_argument(
        "--seeds",
        type=int,
        default=5,
        help="tracking runs, one per seed, over the same scene and frames (default 5; 1: one run); "
        "report.json gives each run and the spread (mean, min, max) of each overall figure",
    )
    a.add_argument(
        "--seed-base",
        type=int,
        help="the first seed (default: --seed, else the preset's); the runs take seeds S..S+N-1, and "
        "it also seeds the draw of --starts",
    )
    a.add_argument(
        "--starts",
        type=int,
        default=0,
        help="start frames drawn at random (reproducibly, by --seed-base) from those that leave --frames "
        "frames after them (without --frames: 2 s, each run then goes to the end); every start is "
        "tracked for every seed, started and adapted from truth at its frame, and the scene is made "
        "from the whole file (default 0: start at the first frame)",
    )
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
    su = bsub.add_parser(
        "suite",
        help="the robustness suite: every motion of $WOMBAT_DATA/mocap under scene variations, over seeds",
    )
    su.add_argument("--out", help="folder for the scenes, runs, suite.json, suite.md and suite.png")
    su.add_argument("--list", action="store_true", help="print the motions and variations, run nothing")
    su.add_argument("--json", action="store_true", help='with --list: as JSON {"motions": [...], "variations": [...]}')
    su.add_argument(
        "--quick", action="store_true", help="a few frames of a few cells, one seed (a check that it all works)"
    )
    su.add_argument(
        "--motions", help="comma-separated motion names or globs (e.g. 'cmu131/*,bandai/kick*'; default all)"
    )
    su.add_argument("--variations", help="comma-separated variation names or globs (default all)")
    su.add_argument("--frames", type=int, help="frames per cell, cut from the start (default 300)")
    su.add_argument("--seeds", type=int, help="tracking runs per cell, seeds S..S+N-1 (default 5)")
    su.add_argument("--seed-base", type=int, help="the first seed (default: the preset's)")
    from core.app.modes import ADAPTATIONS, START_MODES

    su.add_argument(
        "--adapt",
        choices=tuple(ADAPTATIONS),
        help="how the model is fitted to the subject at each run's first frame (default: the runs' default, "
        "truth+sizes)",
    )
    su.add_argument(
        "--init", choices=tuple(START_MODES), help="how each run's first pose is found (default truth: by IK)"
    )
    su.add_argument(
        "--starts",
        type=int,
        default=0,
        metavar="K",
        help="K runs per cell and seed, each --frames long, from frames drawn at random over a scene of "
        "--scene-frames frames (default 0: one run from the first frame); adds the start frame's errors and "
        "left-right swaps to the table",
    )
    su.add_argument(
        "--scene-frames", type=int, default=300, help="with --starts: frames of each cell's scene (default 300)"
    )
    su.add_argument(
        "--set",
        action="append",
        metavar="GROUP.NAME=VALUE",
        help="any filter parameter, e.g. partitioning.proposals=true or weighting.fill_holes=1 (repeatable)",
    )
    su.add_argument("--workers", type=int, default=1, help="Dask workers of the local cluster (default 1)")
    su.add_argument("--scheduler", help="address of a running Dask scheduler")
    add_filter_options(su)
    su.set_defaults(func=cmd_suite)
