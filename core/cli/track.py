"""``wombat track``, ``wombat eval``, ``wombat export``, ``wombat project new``."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from core.cli.progress import ProgressBar
from core.tracking.params import PRESETS

#: the parameter presets of :func:`core.tracking.params.preset`
PRESET_NAMES = PRESETS

#: The filter parameters the command line sets, ``group.name`` each (the option ``--name``), in the
#: order ``--help`` lists them. Their type, choices and help are their declarations',
#: :data:`core.tracking.params.PARAMETERS`.
FILTER_OPTIONS = (
    "annealing.particles",
    "annealing.layers",
    "annealing.survival",
    "annealing.seed",
    "annealing.diffusion",
    "annealing.resampling",
    "annealing.elites",
    "annealing.estimate",
    "annealing.coarse_layers",
    "annealing.coarse_factor",
    "annealing.coarse_limbs",
    "partitioning.scheme",
    "partitioning.recovery",
    "partitioning.recovery_budget",
    "partitioning.restart",
    "weighting.fill_holes",
)


def _frame_range(text: str | None):
    if not text:
        return 0, None
    try:
        a, _, b = text.partition(":")
        return int(a or 0), (int(b) if b else None)
    except ValueError:
        raise ValueError(f"--frames must look like a:b (e.g. 0:30), got {text!r}") from None


def _params(base, args):
    """``base`` with the filter options given on the command line (:data:`FILTER_OPTIONS`), group by group."""
    from dataclasses import replace

    changes: dict[str, dict] = {}
    for option in FILTER_OPTIONS:
        group, name = option.split(".")
        value = getattr(args, name, None)
        if value is not None:
            changes.setdefault(group, {})[name] = value
    p = base
    for group, values in changes.items():
        p = replace(p, **{group: replace(getattr(p, group), **values)})
    return p


def cmd_track(args) -> int:
    from core.app import DEFAULT_ADAPTATION, DEFAULT_START, RunSpec, run
    from core.tracking.params import preset

    start, stop = _frame_range(args.frames)
    bar = ProgressBar(0, "tracking")
    if args.project:
        for option in ("out", "volumes", "truth"):
            if getattr(args, option) is not None:
                raise ValueError(
                    f"--{option} is for runs without a project: a project names its volumes and "
                    "truth, and keeps its runs in its runs/ folder"
                )
        result, out = _track_project(args, start, stop, bar)
    else:
        if not args.volumes or not args.out:
            raise ValueError("give a PROJECT, or --volumes and --out")
        if args.name is not None:
            raise ValueError("--name names a run of a project; without a project the run is its --out file")
        params = _params(preset(args.preset or "wombat"), args)
        out = Path(args.out)
        if args.resume and not out.is_file():
            print(f"no result at {out} yet: starting the run")
        spec = RunSpec(
            args.volumes,
            out,
            params,
            truth=args.truth,
            init=args.init or DEFAULT_START,
            adapt=args.adapt or DEFAULT_ADAPTATION,
            start=start,
            stop=stop,
            resume=args.resume,
            clamp=False,
        )
        result = run(spec, progress=bar)
    bar.close()
    _report(result, out)
    return 0


def _report(result, out) -> None:
    fps = len(result) / max(result.seconds.sum(), 1e-9)
    print(f"tracked {len(result)} frames ({fps:.1f} frames/s, {int(result.evaluations.sum())} evaluations) -> {out}")
    truth = result.meta.get("truth")
    if truth and len(result):
        from core.app.runs import run_errors
        from core.errors import MocapFileError
        from core.mocap import load_truth_npz

        try:  # a run that needed no truth never read it: one beside the volumes may be broken
            joints = load_truth_npz(truth)
        except MocapFileError as exc:
            print(f"not evaluated: {exc}")
            return
        tab = run_errors(result, joints)  # None: a truth of other joints; frames past it unknown
        if tab is None:
            print(f"not evaluated: {truth} holds other joints than the model's evaluation points")
            return
        print(
            f"mean joint error {tab['mean_cm']:.2f} cm, p95 {tab['p95_cm']:.2f} cm, max {tab['max_cm']:.1f} cm, "
            f"{len(tab['lost_frames'])} frames with a lost joint"
        )


def _differences(run: dict, asked: dict, prefix: str = "") -> list[str]:
    """The parameters that differ between a run's (``run``) and those asked for, as ``group.name``."""
    out = []
    for k in sorted(set(run) | set(asked)):
        a, b = run.get(k), asked.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, f"{prefix}{k}.")
        elif a != b:
            out.append(f"{prefix}{k} {b!r} (the run's: {a!r})")
    return out


def _run_to_resume(proj, name):
    """The runs entry ``--resume`` continues: the one named, else the newest unfinished one."""
    from core.project.file import check_run_name, run_status

    if name is not None:
        check_run_name(name, new=False)
        entry = proj.run_entry(name)
        if entry is None:
            names = ", ".join(r["name"] for r in proj.runs) or "none"
            raise ValueError(
                f"{proj.path}: there is no run named {name!r} to resume (the project's runs: {names}); "
                "leave out --resume to start it"
            )
        if run_status(entry) == "finished":
            raise ValueError(
                f"{proj.path}: run {name!r} is finished: there is nothing to resume (a finished run "
                "is never continued); leave out --resume to start a new run"
            )
        return entry
    unfinished = proj.unfinished_runs()
    if not unfinished:
        held = f"the project's {len(proj.runs)} runs are all finished" if proj.runs else "the project has no runs"
        raise ValueError(f"{proj.path}: no unfinished run to resume ({held}); leave out --resume to start a new run")
    return unfinished[-1]


def _resume_settings(proj, entry, args, start, stop):
    """The parameters, frames, init and adapt a resumed run goes on with: its own; options given must agree."""
    from core.app import DEFAULT_ADAPTATION, DEFAULT_START
    from core.errors import ProjectFileError
    from core.tracking.params import FilterParams, preset

    name = entry["name"]
    try:
        stored = FilterParams.from_dict(entry.get("parameters") or {})
    except (ValueError, TypeError) as exc:
        raise ProjectFileError(f"run {name!r}: its parameters cannot be read ({exc})", proj.path) from None
    params = _params(preset(args.preset) if args.preset else stored, args)
    diff = _differences(stored.to_dict(), params.to_dict())
    if diff:
        raise ValueError(
            f"{proj.path}: cannot resume run {name!r} with other parameters: "
            + "; ".join(diff[:6])
            + ("; ..." if len(diff) > 6 else "")
            + ". Leave the options out to go on with the run's "
            "own, or leave out --resume for a new run"
        )
    frames = entry.get("frames")
    if frames is not None:
        if args.frames is not None and [start, stop] != list(frames):
            raise ValueError(
                f"{proj.path}: run {name!r} tracks frames {_range_text(frames)}: resume it without "
                f"--frames (or with the same), not {args.frames}"
            )
        start, stop = frames
    settings = {}
    for key, default in (("init", DEFAULT_START), ("adapt", DEFAULT_ADAPTATION)):
        given, recorded = getattr(args, key), entry.get(key)
        if given is not None and recorded is not None and given != recorded:
            raise ValueError(
                f"{proj.path}: run {name!r} was started with --{key} {recorded}: resume it with the "
                f"same (or without --{key}), not {given}"
            )
        settings[key] = given or recorded or default
    return params, start, stop, settings["init"], settings["adapt"]


def _range_text(frames) -> str:
    return f"{frames[0]}:{'' if frames[1] is None else frames[1]}"


def _track_project(args, start, stop, bar):
    """``wombat track PROJECT``: a new run registered in the project as it starts, or ``--resume``."""
    from core.app import DEFAULT_ADAPTATION, DEFAULT_START, RunSpec, frame_range, run
    from core.errors import WombatError
    from core.project.file import load_project
    from core.tracking.params import preset
    from core.tracking.result import TrackResult
    from core.volume.scene import Frames

    proj = load_project(args.project)
    problems = [p for p in proj.check() if not p.startswith("run ")]
    if problems:
        raise ValueError(f"{args.project}: " + "; ".join(problems))
    volumes = proj.resolve(proj.volumes)
    with Frames(volumes) as f:
        n = len(f)
    saved = 0
    if args.resume:
        entry = _run_to_resume(proj, args.name)
        name = entry["name"]
        out = proj.writable_run_file(entry)
        params, start, stop, init, adapt = _resume_settings(proj, entry, args, start, stop)
        frame_range(start, stop, n, clamp=False)
        if out.is_file():
            saved = len(TrackResult.load(out))
        todo = frame_range(start, stop, n)[1] - start
        print(
            f"resuming run {name} ({proj.relative(out)}, frames {_range_text([start, stop])}): "
            + (f"{saved} of {todo} frames saved" if saved else "no frame was saved, starting it again")
        )
    else:
        frame_range(start, stop, n, clamp=False)
        params = _params(proj.parameters if args.preset is None else preset(args.preset), args)
        init, adapt = args.init or DEFAULT_START, args.adapt or DEFAULT_ADAPTATION
        name, out = proj.new_run_path(args.name)
        unfinished = [r["name"] for r in proj.unfinished_runs()]
        if unfinished:
            print(f"starting run {name}; unfinished: {', '.join(unfinished)} (--resume --name NAME continues one)")
    if init == "gold":
        proj.check_gold(n)
    proj.start_run(
        name,
        out,
        params,
        start,
        stop,
        init=init,
        adapt=adapt,
        note=f"resumed after {saved} frames" if args.resume else "",
    )
    try:
        spec = RunSpec(
            volumes,
            out,
            params,
            body=proj.body(),
            truth=proj.resolve(proj.truth),
            init=init,
            adapt=adapt,
            gold=proj.gold_states(),
            start=start,
            stop=stop,
            resume=args.resume,
            clamp=False,
        )
        result = run(spec, progress=bar)
    except BaseException as exc:
        bar.close()
        kept = _record_stop(proj, name, out, exc, new=not args.resume)
        if isinstance(exc, KeyboardInterrupt):
            raise WombatError(
                f"interrupted: run {name} keeps {kept} frames in {out}; `wombat track "
                f"{args.project} --resume --name {name}` continues it"
            ) from None
        raise
    status = "finished" if result.meta.get("finished") else "stopped"
    if saved and saved == len(result):
        print(f"run {name} was complete already ({saved} frames): marked finished")
    proj.reload()
    if proj.run_entry(name) is None:  # removed while it ran: recorded again
        proj.add_run(name, out, params)
    proj.end_run(name, status, tracked=len(result))
    return result, out


def _record_stop(proj, name, out, exc, new: bool) -> int:
    """Mark a project's run that ended with ``exc`` as stopped (or forget a ``new`` one that saved no frame);
    returns the frames its file keeps. Bookkeeping errors are reported, not raised."""
    import sys

    from core.errors import WombatError
    from core.tracking.result import TrackResult

    kept = 0
    try:
        if out.is_file():
            kept = len(TrackResult.load(out))
        proj.reload()
        if proj.run_entry(name) is None:
            return kept
        if new and not out.is_file():
            proj.remove_run(name)
        else:
            reason = "interrupted" if isinstance(exc, KeyboardInterrupt) else f"stopped: {exc}"
            proj.end_run(name, "stopped", note=reason[:300], tracked=kept)
    except (WombatError, OSError, ValueError) as err:
        print(f"wombat: the project could not record how run {name} ended ({err})", file=sys.stderr)
    return kept


def cmd_eval(args) -> int:
    """``wombat eval R1.npz [R2.npz ...]``: each run's evaluation report and, for several, the spread over them."""
    from core.evaluate.protocol import format_report, format_spread, spread

    json_out = args.json
    if json_out not in (None, "-") and Path(json_out).suffix.lower() == ".npz":
        raise ValueError(
            f"--json {json_out}: writes a JSON report, and {json_out} looks like a tracking result; "
            "put --json after the results, or give it a .json file"
        )
    if args.calibration is not None and not (np.isfinite(args.calibration) and args.calibration >= 0):
        raise ValueError(f"--calibration must be a non-negative number of seconds, got {args.calibration}")
    plot = getattr(args, "plot", None)
    if plot is not None and Path(plot).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise ValueError(f"--plot {plot}: give a .png, .svg or .pdf file")
    docs = [_eval_one(path, args) for path in args.result]
    several = len(docs) > 1
    doc = docs[0] if not several else {"runs": docs, "spread": spread([d for d in docs if "raw" in d])}
    if json_out not in (None, "-"):
        from core.fileio import atomic_write_text

        Path(json_out).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(Path(json_out), json.dumps(doc, indent=2) + "\n")
    plots = []
    if plot is not None:
        from core.evaluate.figures import save_report_figure

        for k, d in enumerate(x for x in docs if "raw" in x):
            target = (
                Path(plot) if not several else Path(plot).with_name(f"{Path(plot).stem}-{k + 1}{Path(plot).suffix}")
            )
            plots.append(save_report_figure(d, target, title=Path(d["result"]).name))
    if json_out == "-":
        print(json.dumps(doc, indent=2))
        return 0
    for d in docs:
        if several:
            print(f"== {d['result']}")
        if "raw" in d:
            print(format_report(d))
        if "gold" in d:
            print(_format_gold(d["gold"]))
    if several and doc["spread"]:
        print(format_spread(doc["spread"]))
    if json_out not in (None, "-"):
        print(f"wrote {json_out}")
    for written in plots:
        print(f"wrote {written}")
    return 0


def _eval_one(path, args) -> dict:
    """One result's report: :func:`core.evaluate.protocol.evaluate_run` with the old table's keys beside it."""
    from core.evaluate.joints import error_table
    from core.evaluate.protocol import evaluate_run
    from core.mocap import load_truth_npz
    from core.tracking.result import TrackResult

    result = TrackResult.load(path)
    gold = _gold_table(result, args.project) if args.project else None
    truth_path = args.truth or result.meta.get("truth")
    if not truth_path:
        if gold is not None:
            return {"result": str(path), "gold": gold}
        raise ValueError(f"{path}: the result names no truth; give --truth T.npz")
    t = load_truth_npz(truth_path)
    if int(result.frames.max(initial=-1)) >= t.n_frames:
        raise ValueError(
            f"{truth_path}: the truth has {t.n_frames} frames, the result {path} reaches frame "
            f"{int(result.frames.max())}"
        )
    body = _result_body(result, path)
    names = result.point_names or list(body.point_names)
    if list(t.names) != names:
        raise ValueError(
            f"{truth_path}: the truth's joints ({', '.join(t.names)}) are not the evaluation points of {path} "
            f"({', '.join(names)})"
        )
    tab = error_table(result.points, t.positions[result.frames], names, result.frames, fps=t.fps)
    report = evaluate_run(
        result,
        t.positions,
        body,
        t.fps,
        calibration_s=1.0 if args.calibration is None else args.calibration,
        angles=not args.no_angles,
        source=str(truth_path),
    )
    doc = {**tab, **report, "result": str(path), "truth": str(truth_path)}
    if gold is not None:
        doc["gold"] = gold
    return doc


def _result_body(result, path):
    """The model a result was tracked with: its own (``model_xml``), else the default one if it fits."""
    from core.model.default import default_body
    from core.model.xml import loads_body

    xml = result.meta.get("model_xml")
    if xml:
        return loads_body(xml.encode("utf-8"), f"the model of {path}")
    body = default_body()
    if result.states.shape[1] != body.n_dofs or (result.dof_names and result.dof_names != list(body.dof_names)):
        raise ValueError(f"{path}: the result holds no model and its DOFs are not the default model's")
    return body


def _gold_table(result, project_path) -> list[dict]:
    """Volumetric comparison with the project's gold poses (thesis fig. 5.8), frame by frame."""
    from core.evaluate.joints import gold_comparison
    from core.measure.weight import Observation, Scorer
    from core.model.xml import loads_body
    from core.project.file import load_project
    from core.volume.scene import Frames

    proj = load_project(project_path)
    gold = proj.gold_states()
    body = loads_body(result.meta["model_xml"].encode("utf-8"), "result model")
    frames = Frames(proj.resolve(proj.volumes))
    scorer = Scorer(body, frames.voxel_size)
    rows = []
    try:
        proj.check_gold(len(frames))
        for k, state in sorted(gold.items()):
            hit = np.flatnonzero(result.frames == k)
            if len(hit) == 0 or len(state) != body.n_dofs:
                continue
            obs = Observation.from_grid(frames.frame(k))
            rows.append({"frame": k, **gold_comparison(scorer, obs, result.states[hit[0]], state)})
    finally:
        frames.close()
    return rows


def _format_gold(rows) -> str:
    if not rows:
        return "gold poses: none on the tracked frames"
    lines = ["gold poses: frame, weight of the estimate, of the gold pose, relative"]
    lines += [f"  {r['frame']:>5} {r['weight']:.4f} {r['gold_weight']:.4f} {r['relative']:.3f}" for r in rows]
    return "\n".join(lines)


def _export_target(args) -> tuple[str, str]:
    """The file and format of ``export``/``export-gold``: OUT or ``--out`` (one of them), ``--format`` or OUT's
    suffix (:func:`core.tracking.result.export_format`)."""
    from core.tracking.result import export_format

    if args.out_file and args.out and args.out_file != args.out:
        raise ValueError(f"two files to write: {args.out_file} and --out {args.out}; give one")
    out = args.out_file or args.out
    if not out:
        raise ValueError("give the file to write (OUT, or --out FILE)")
    return out, export_format(out, args.format)


def cmd_export(args) -> int:
    from core.tracking.result import TrackResult

    out, fmt = _export_target(args)
    TrackResult.load(args.result).export(out, fmt, time_column=args.time)
    print(f"wrote {out}")
    return 0


def cmd_export_gold(args) -> int:
    from core.app import gold_result
    from core.project.file import load_project

    out, fmt = _export_target(args)
    gold_result(load_project(args.project)).export(out, fmt, time_column=args.time)
    print(f"wrote {out}")
    return 0


def cmd_project_new(args) -> int:
    from core.project.file import new_project
    from core.tracking.params import preset

    from core.errors import ProjectFileError

    if Path(args.file).is_file() and not args.force:
        raise ProjectFileError(
            "exists already (its gold poses and runs would be lost): give --force to replace it, or another file name",
            args.file,
        )
    proj = new_project(args.file, args.volumes, model=args.model, truth=args.truth, parameters=preset(args.preset))
    print(f"wrote project {proj.path}: volumes {proj.volumes}" + (f", truth {proj.truth}" if proj.truth else ""))
    return 0


def cmd_sweep(args) -> int:
    from core.batch.sweep import format_rows, load_spec, run_sweep

    overrides = {"scenes": args.scene or None, "out": args.out, "frames": args.frames}
    if args.seeds:
        overrides["seeds"] = [int(s) for s in args.seeds.split(",")]
    sweep = load_spec(args.spec, preset=args.preset, overrides=overrides)
    todo = len(sweep.tasks)
    print(
        f"sweep {sweep.name!r}: {todo} runs ({len(sweep.scenes)} scenes x {len(sweep.sets)} parameter sets x "
        f"{len(sweep.seeds)} seeds) -> {sweep.out}"
    )
    bar = ProgressBar(todo, "runs", unit="runs")
    t0 = time.perf_counter()
    rows = run_sweep(sweep, scheduler=args.scheduler, workers=args.workers, progress=bar)
    bar.close()
    swept = list(dict.fromkeys(k for label, _ in sweep.sets for k in label))
    print(format_rows(rows, swept))
    failed = [r for r in rows if r.get("error")]
    print(
        f"{len(rows) - len(failed)} runs finished, {len(failed)} failed, {time.perf_counter() - t0:.1f} s; "
        f"summary: {sweep.out / 'summary.csv'}"
    )
    return 1 if failed else 0


def add_filter_options(parser) -> None:
    """The filter parameters a command line may override (read back by :func:`_params`)."""
    parser.add_argument(
        "--preset",
        choices=PRESET_NAMES,
        help="parameter set to start from: wombat (hierarchical search; the default without a "
        "project) or thesis (the thesis's global search, 100 x 20); a project's own parameters "
        "otherwise; the options below change it",
    )
    for option in FILTER_OPTIONS:
        _add_parameter_option(parser, *option.split("."))


def _add_parameter_option(parser, group: str, name: str) -> None:
    """``--name`` for the filter parameter ``group.name``, as its declaration says (type, choices, help)."""
    from core.tracking.params import PARAMETERS

    param = PARAMETERS[group][name]
    given = {o.split(".")[1] for o in FILTER_OPTIONS if o.startswith(f"{group}.")}
    kwargs = {"help": param.summary or None}
    if param.choices:  # less those that need a field the command line does not set
        kwargs["choices"] = tuple(c for c in param.choices if param.choice_needs.get(c, name) in given)
    elif param.value_type in (int, float):
        kwargs["type"] = param.value_type
    elif param.value_type is bool:
        import argparse

        kwargs["action"] = argparse.BooleanOptionalAction
    else:
        raise ValueError(f"{group}.{name} has no command-line form")
    parser.add_argument(f"--{name.replace('_', '-')}", dest=name, **kwargs)


def _with_entries(text: str, registry: dict) -> str:
    """An option's help: ``text`` and the help of each entry of ``registry`` that has one."""
    return "; ".join([text, *(e.help for e in registry.values() if e.help)])


def _add_export_options(parser) -> None:
    """OUT, ``--format``, ``--out`` and ``--time`` of ``export`` and ``export-gold``."""
    from core.tracking.result import EXPORT_FORMATS

    parser.add_argument("out_file", nargs="?", metavar="OUT", help="file to write (missing folders are created)")
    parser.add_argument(
        "--format", choices=tuple(EXPORT_FORMATS), help="the format (default: from OUT's suffix, e.g. walk.c3d)"
    )
    parser.add_argument("--out", help="file to write, as OUT")
    parser.add_argument(
        "--no-time",
        dest="time",
        action="store_false",
        help="csv: leave out the time column (seconds, frame / fps) that follows the frame",
    )


def add_parsers(sub) -> None:
    from core.app import ADAPTATIONS, DEFAULT_ADAPTATION, DEFAULT_START, START_MODES

    sw = sub.add_parser("sweep", help="batch runs and parameter sweeps on Dask")
    sw.add_argument("spec", nargs="?", help="sweep spec (.toml or .yaml)")
    sw.add_argument("--preset", help="thesis-layers (fig. 5.7) or thesis-survival (fig. 5.6)")
    sw.add_argument("--scene", action="append", help="scene folder / volumes / project (repeatable)")
    sw.add_argument("--seeds", help="comma-separated seeds, e.g. 0,1,2")
    sw.add_argument("--frames", help="frame range a:b")
    sw.add_argument("--out", help="sweep folder (default: sweep-<name> next to the spec)")
    sw.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    sw.add_argument("--workers", type=int, default=1, help="workers of the local cluster (default 1)")
    sw.set_defaults(func=cmd_sweep)

    t = sub.add_parser(
        "track",
        help="track a project or a volume sequence with the annealed particle filter",
        description="Track a project's volumes (a new run, registered in the project as it starts, stored in its "
        "runs/ folder) or a volume sequence without a project (--volumes, --out). The result is saved "
        "every 10 frames and when the run is interrupted (Ctrl-C); a killed run keeps the frames of "
        "its last save, and --resume continues it bit for bit. The output folder is created and "
        "checked writable before any work. If a save fails during the run, the run stops: the "
        "frames tracked so far are written to a rescue file in the temporary folder, named in the "
        "message, and the result file keeps what its last save wrote.",
    )
    t.add_argument("project", nargs="?", help="project file (or use --volumes/--out)")
    t.add_argument("--volumes", help="scene folder, .h5 sequence or plain .npz (project-less)")
    t.add_argument("--truth", help="truth joints .npz (project-less; default: the scene's)")
    t.add_argument("--out", help="result file .npz (project-less); missing folders are created")
    t.add_argument(
        "--frames", help="frame range a:b, b exclusive (default: all); a range past the sequence's end is refused"
    )
    t.add_argument(
        "--init",
        choices=tuple(START_MODES),
        help=_with_entries(f"the first frame's pose (default {DEFAULT_START})", START_MODES),
    )
    t.add_argument(
        "--adapt",
        choices=tuple(ADAPTATIONS),
        help=_with_entries(
            f"how the model is fitted to the subject before the run (default {DEFAULT_ADAPTATION}); truth fits "
            "the segment lengths to the truth at the first frame",
            ADAPTATIONS,
        ),
    )
    add_filter_options(t)
    t.add_argument(
        "--name",
        help="name of a project's run: a plain name (no folders), not one the project has "
        "(default: the next run-NNN); with --resume, the run to continue",
    )
    t.add_argument(
        "--resume",
        action="store_true",
        help="continue an interrupted run. With a project: the run --name names, else the newest "
        "unfinished one; a finished run is never continued. The run goes on with its own "
        "parameters, frames, --init and --adapt: options that differ are refused. Without a "
        "project: the --out file, started afresh if it does not exist yet; it must have been "
        "made with the same parameters",
    )
    t.set_defaults(func=cmd_track)

    e = sub.add_parser(
        "eval",
        help="joint errors of tracking results against truth: raw, offset-corrected, aligned, joint angles, lost",
        description="The evaluation report of each result: per joint the raw error, the error after one constant "
        "offset per joint in its segment's frame (fitted on the calibration window, which is then not scored) and "
        "after a rigid alignment per frame; the joint angles against the truth's inverse kinematics; the seconds "
        "each joint is lost (over 15 cm for more than 1/3 s). With several results (e.g. a run per seed), also "
        "the spread of each overall figure over them.",
    )
    e.add_argument("result", nargs="+", help="tracking results (.npz)")
    e.add_argument("--truth", help="truth joints .npz (default: the one each run used)")
    e.add_argument(
        "--json",
        nargs="?",
        const="-",
        metavar="FILE",
        help="the report as JSON: alone, printed instead of the table; with FILE, written there (after the results)",
    )
    e.add_argument(
        "--calibration",
        type=float,
        metavar="SECONDS",
        help="seconds at each run's start on which the per-joint offsets are fitted (default: 1)",
    )
    e.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw the report (errors per joint, seconds lost, the confidence's reliability) into this picture; "
        "with several results FILE-1.png, FILE-2.png, ...",
    )
    e.add_argument(
        "--no-angles",
        action="store_true",
        help="skip the joint angles (the truth's inverse kinematics takes tens of milliseconds a frame)",
    )
    e.add_argument("--project", help="project whose gold poses to compare with (weight relative to the gold pose's)")
    e.set_defaults(func=cmd_eval)

    x = sub.add_parser(
        "export",
        help="export a tracking result (mat, csv, json, npz; c3d, trc, bvh for motion-analysis tools)",
        description="export a tracking result; docs/formats.md describes each format (units, frames, time)",
    )
    x.add_argument("result")
    _add_export_options(x)
    x.set_defaults(func=cmd_export)

    g = sub.add_parser(
        "export-gold",
        help="export a project's gold poses (states and evaluation points), in the formats of export",
    )
    g.add_argument("project")
    _add_export_options(g)
    g.set_defaults(func=cmd_export_gold)

    pr = sub.add_parser("project", help="projects")
    psub = pr.add_subparsers(dest="project_command", required=True)
    n = psub.add_parser("new", help="create a project file")
    n.add_argument("file", help="the project file to write (e.g. study/walk.wombat.json); missing folders are created")
    n.add_argument("--volumes", required=True)
    n.add_argument("--model")
    n.add_argument("--truth")
    n.add_argument("--preset", choices=PRESET_NAMES, default="wombat", help="filter parameters (default: wombat)")
    n.add_argument("--force", action="store_true", help="replace an existing project file")
    n.set_defaults(func=cmd_project_new)
