"""Batch runs and parameter sweeps on Dask (thesis chapter 5's studies, at scale).

A sweep is many tracking runs: scenes × parameter sets × seeds. Tracking is
sequential in time, so the unit of work is one run; runs go to a Dask
``distributed`` cluster — a ``LocalCluster`` on this machine by default, or a
running cluster by address. Each run is stored like any tracking run
(``<out>/runs/<id>.npz``, its id a hash of scene, frames, parameters and
seed), so a sweep resumes where it stopped: finished runs are not repeated.
A run that fails is reported with its error and does not stop the others;
a task whose worker dies is retried.

The spec (TOML or YAML)::

    name = "survival"
    scenes = ["scenes/walk", "scenes/dance"]     # scene folders, .h5/.npz volumes, or project files
    frames = "0:60"                              # optional
    seeds = [0, 1, 2]
    [base]                                       # parameters for every run (FilterParams groups)
    annealing = {particles = 100, layers = 20}
    [grid]                                       # cartesian product of dotted parameter names
    "annealing.survival" = [0.2, 0.5, 0.8]
    # or instead of grid:  [[sets]]  annealing = {particles = 200, layers = 10}  ...

Paths are relative to the spec file. Presets reproduce the thesis's studies:
``thesis-layers`` (particles × layers at a fixed budget of 10,000 evaluations,
fig. 5.7), ``thesis-survival`` (survival rates, fig. 5.6), and the component
studies ``thesis-diffusion`` (fig. 5.2), ``thesis-overlap`` (5.3),
``thesis-elites`` (5.4) and ``thesis-partitions`` (5.5).
"""

from __future__ import annotations

import copy
import csv
import hashlib
import io
import itertools
import json
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.errors import WombatError
from core.fileio import atomic_write_text

PRESETS = {
    "thesis-layers": {"grid": {"annealing.particles,annealing.layers": [[100, 100], [200, 50], [500, 20], [1000, 10]]}},
    "thesis-survival": {"grid": {"annealing.survival": [0.1, 0.2, 0.3, 0.5, 0.7, 0.9]}},
    "thesis-diffusion": {"grid": {"annealing.diffusion": ["constant", "variance", "covariance"]}},
    "thesis-overlap": {"grid": {"weighting.overlap_detection": [False, True]}},
    "thesis-elites": {"grid": {"annealing.elites": [0, 5]}},
    # hierarchical at about the global search's evaluations: 6 partitions x 50 x 7 (+ recoveries) vs 100 x 20
    "thesis-partitions": {
        "grid": {
            "partitioning.scheme,annealing.particles,annealing.layers,partitioning.recovery": [
                ["global", 100, 20, 0.0],
                ["thesis", 100, 20, 0.0],
                ["hierarchical", 50, 7, 0.0],
                ["hierarchical", 50, 7, 0.55],
            ]
        }
    },
}


class SweepSpecError(WombatError, ValueError):
    """A sweep spec that cannot be used: names the file and the problem."""


@dataclass
class Sweep:
    """A resolved sweep: the runs to make and where they go."""

    name: str
    out: Path
    scenes: list
    frames: tuple
    seeds: list
    sets: list  # list of (label dict of swept values, FilterParams dict)
    spec_path: Path | None = None
    tasks: list = field(default_factory=list)


def _set_dotted(d: dict, dotted: str, value) -> None:
    group, _, key = dotted.partition(".")
    if not key:
        raise SweepSpecError(f"parameter {dotted!r} must be written group.name (e.g. annealing.survival)")
    d.setdefault(group, {})[key] = value


def _expand_grid(base: dict, grid: dict) -> list:
    keys = list(grid)
    axes = [list(grid[k]) for k in keys]
    out = []
    for combo in itertools.product(*axes):
        params = copy.deepcopy(base)
        label = {}
        for k, v in zip(keys, combo):
            names = [n.strip() for n in k.split(",")]
            values = v if len(names) > 1 else [v]
            if len(values) != len(names):
                raise SweepSpecError(f"grid entry {k!r}: {v!r} does not give {len(names)} values")
            for n, x in zip(names, values):
                _set_dotted(params, n, x)
                label[n] = x
        out.append((label, params))
    return out


def load_spec(path=None, preset: str | None = None, overrides: dict | None = None) -> Sweep:
    """Read and validate a sweep spec (TOML or YAML), optionally merged with a preset."""
    from core.tracking.params import FilterParams

    spec: dict = {}
    base_dir = Path.cwd()
    if path is not None:
        path = Path(path)
        base_dir = path.parent
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise SweepSpecError(f"{path}: cannot read the spec ({exc})") from None
        try:
            if path.suffix.lower() == ".toml":
                import tomllib

                spec = tomllib.loads(text)
            elif path.suffix.lower() in (".yaml", ".yml"):
                import yaml

                spec = yaml.safe_load(text) or {}
            else:
                raise SweepSpecError(f"{path}: a sweep spec is .toml, .yaml or .yml")
        except SweepSpecError:
            raise
        except Exception as exc:  # tomllib.TOMLDecodeError, yaml.YAMLError
            raise SweepSpecError(f"{path}: not valid {path.suffix[1:].upper()} ({exc})") from None
        if not isinstance(spec, dict):
            raise SweepSpecError(f"{path}: the spec must be a mapping")
    if preset is not None:
        if preset not in PRESETS:
            raise SweepSpecError(f"unknown preset {preset!r}; presets: {', '.join(PRESETS)}")
        for k, v in PRESETS[preset].items():
            spec.setdefault(k, v)
        spec.setdefault("name", preset)
    spec.update({k: v for k, v in (overrides or {}).items() if v is not None})
    where = str(path) if path is not None else "the sweep"
    known = {"name", "out", "scenes", "frames", "seeds", "base", "grid", "sets"}
    unknown = set(spec) - known
    if unknown:
        raise SweepSpecError(
            f"{where}: unknown key(s) {', '.join(sorted(unknown))}; expected {', '.join(sorted(known))}"
        )
    scenes = spec.get("scenes")
    if not scenes or not isinstance(scenes, list):
        raise SweepSpecError(f"{where}: 'scenes' must list at least one scene folder, volume file or project")
    scenes = [str(p if Path(p).is_absolute() else (base_dir / p)) for p in scenes]
    seeds = spec.get("seeds", [0])
    if not isinstance(seeds, list) or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise SweepSpecError(f"{where}: 'seeds' must be a list of non-negative whole numbers")
    frames = spec.get("frames")
    if frames is None:
        fr = (0, None)
    else:
        try:
            a, _, b = str(frames).partition(":")
            fr = (int(a or 0), int(b) if b else None)
        except ValueError:
            raise SweepSpecError(f"{where}: 'frames' must look like a:b, got {frames!r}") from None
    base = spec.get("base", {}) or {}
    if "grid" in spec and "sets" in spec:
        raise SweepSpecError(f"{where}: give either 'grid' or 'sets', not both")
    if "sets" in spec:
        sets = []
        for i, s in enumerate(spec["sets"]):
            params = copy.deepcopy(base)
            for g, vals in s.items():
                params.setdefault(g, {}).update(vals)
            sets.append(({"set": i}, params))
    else:
        sets = _expand_grid(base, spec.get("grid", {}) or {}) or [({}, copy.deepcopy(base))]
    for label, params in sets:
        try:
            FilterParams.from_dict(params)
        except (ValueError, TypeError) as exc:
            raise SweepSpecError(f"{where}: parameters {label or 'base'}: {exc}") from None
    name = str(spec.get("name") or (path.stem if path is not None else "sweep"))
    out = spec.get("out")
    out = Path(out) if out and Path(out).is_absolute() else base_dir / (out or f"sweep-{name}")
    sweep = Sweep(name, out, scenes, fr, seeds, sets, path)
    sweep.tasks = _tasks(sweep)
    return sweep


def _tasks(sweep: Sweep) -> list[dict]:
    tasks = []
    for scene in sweep.scenes:
        for label, params in sweep.sets:
            for seed in sweep.seeds:
                p = copy.deepcopy(params)
                p.setdefault("annealing", {})["seed"] = seed
                key = json.dumps(
                    {"scene": str(Path(scene).resolve()), "frames": sweep.frames, "params": p}, sort_keys=True
                )
                rid = hashlib.sha1(key.encode()).hexdigest()[:12]
                tasks.append(
                    {
                        "id": rid,
                        "scene": scene,
                        "frames": list(sweep.frames),
                        "params": p,
                        "label": label,
                        "seed": seed,
                        "out": str(sweep.out / "runs" / f"{rid}.npz"),
                    }
                )
    return tasks


def _scene_inputs(scene: str):
    """(volumes, truth, body) of a scene folder, a volume file or a project file."""
    p = Path(scene)
    if p.suffix == ".json":
        from core.project.file import load_project

        proj = load_project(p)
        return proj.resolve(proj.volumes), proj.resolve(proj.truth), proj.body()
    return p, None, None


def run_one(task: dict, threads: int | None = None) -> dict:
    """One tracking run of a sweep (runs on a worker). Never raises: failures come back as ``error``.

    A task may name its ``init`` and ``adapt`` (:class:`core.app.RunSpec`'s; default: its defaults), and
    a ``truth`` file to evaluate the run against when the run itself records none.
    A task may carry ``fault = "exit-once:<marker file>"``: the worker process then
    exits the first time (used by the tests to show that a dead worker's run is retried).
    """
    t0 = time.perf_counter()
    fault = task.get("fault")
    if fault and fault.startswith("exit-once:"):  # fault injection for tests: kill this worker once
        marker = Path(fault.split(":", 1)[1])
        if not marker.exists():
            marker.write_text("killed")
            import os

            os._exit(1)
    try:
        if threads:
            import numba

            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        from core.app import RunSpec, run
        from core.app.runs import run_body, run_errors, run_protocol
        from core.mocap import load_truth_npz
        from core.tracking.params import FilterParams
        from core.tracking.result import TrackResult

        out = Path(task["out"])
        out.parent.mkdir(parents=True, exist_ok=True)
        params = FilterParams.from_dict(task["params"])
        result = TrackResult.load(out) if out.is_file() else None
        if result is None or not result.meta.get("finished"):
            volumes, truth, body = _scene_inputs(task["scene"])
            start, stop = task["frames"]
            how = {k: task[k] for k in ("init", "adapt") if task.get(k)}  # default: the run's own defaults
            result = run(
                RunSpec(
                    volumes, out, params, body=body, truth=truth, start=start, stop=stop, resume=out.is_file(), **how
                )
            )
        row = {
            "id": task["id"],
            "scene": task["scene"],
            "seed": task["seed"],
            **task["label"],
            "frames": len(result),
            "evaluations": int(result.evaluations.sum()),
            "seconds": round(float(result.seconds.sum()), 3),
            "error": "",
        }
        truth_file = result.meta.get("truth") or task.get("truth")  # a run given no truth: the task's, to evaluate
        truth = load_truth_npz(truth_file) if truth_file else None
        tab = run_errors(result, truth) if truth is not None else None
        if tab is not None:
            row.update(
                mean_cm=tab["mean_cm"], p95_cm=tab["p95_cm"], max_cm=tab["max_cm"], lost_frames=len(tab["lost_frames"])
            )
            figures, _notes = run_protocol(result, truth, run_body(result))  # the evaluation protocol's errors
            row.update({k: ("" if v is None else v) for k, v in figures.items()})
        return row
    except Exception as exc:  # reported per run; the sweep goes on
        return {
            "id": task["id"],
            "scene": task["scene"],
            "seed": task["seed"],
            **task["label"],
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(limit=5),
            "seconds": round(time.perf_counter() - t0, 3),
        }


def done(task: dict) -> bool:
    """Whether a task's run is already finished on disk."""
    out = Path(task["out"])
    if not out.is_file():
        return False
    try:
        from core.tracking.result import TrackResult

        return bool(TrackResult.load(out).meta.get("finished"))
    except WombatError:
        return False


def dask_client(scheduler: str | None, workers: int, threads: int | None):
    """``(client, cluster, threads)``: a client of the running scheduler at ``scheduler`` (``cluster`` None,
    ``threads`` as given), or of a new local cluster of ``workers`` processes, each run's numba threads
    then the cores shared out among them unless ``threads`` says. Close the client, then the cluster."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None, threads
    import os

    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    )
    return Client(cluster), cluster, threads or max(1, (os.cpu_count() or 1) // workers)


def run_sweep(
    sweep: Sweep,
    scheduler: str | None = None,
    workers: int = 1,
    progress=None,
    retries: int = 2,
    threads: int | None = None,
) -> list[dict]:
    """Run every task of the sweep on Dask; returns one row per run (finished earlier or now).

    ``threads``: numba threads per run (default: all of a remote worker's; the
    cores shared out among a local cluster's workers).
    """
    from dask.distributed import as_completed

    sweep.out.mkdir(parents=True, exist_ok=True)
    (sweep.out / "spec.json").write_text(json.dumps({"name": sweep.name, "tasks": sweep.tasks}, indent=1))
    client, cluster, threads = dask_client(scheduler, workers, threads)
    rows = []
    try:
        futures = {
            client.submit(run_one, t, threads, key=f"run-{t['id']}", retries=retries, pure=False): t
            for t in sweep.tasks
        }
        for k, fut in enumerate(as_completed(futures), 1):
            task = futures[fut]
            try:
                rows.append(fut.result())
            except Exception as exc:  # the worker died more often than the retries allow
                rows.append(
                    {
                        "id": task["id"],
                        "scene": task["scene"],
                        "seed": task["seed"],
                        **task["label"],
                        "error": f"{type(exc).__name__}: {exc}",
                    }
                )
            if progress is not None:
                progress(k, len(futures))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    order = {t["id"]: i for i, t in enumerate(sweep.tasks)}
    rows.sort(key=lambda r: order.get(r["id"], 0))
    write_summary(sweep, rows)
    return rows


#: the summary's columns after the swept parameters: the raw error (``mean_cm`` ...), the evaluation
#: protocol's offset-corrected and aligned means and seconds lost (:func:`core.app.runs.run_protocol`)
COLUMNS_TAIL = (
    "mean_cm",
    "p95_cm",
    "max_cm",
    "lost_frames",
    "corrected_cm",
    "aligned_cm",
    "lost_s",
    "frames",
    "evaluations",
    "seconds",
    "error",
)


def write_summary(sweep: Sweep, rows: list[dict]) -> Path:
    """``summary.csv`` (one row per run) and ``errors_<param>.png`` plots into the sweep folder."""
    swept = list(dict.fromkeys(k for label, _ in sweep.sets for k in label))
    cols = ["id", "scene", "seed", *swept, *COLUMNS_TAIL]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({c: r.get(c, "") for c in cols})
    path = sweep.out / "summary.csv"
    atomic_write_text(path, buf.getvalue())
    _plots(sweep, rows, swept)
    return path


def _plots(sweep: Sweep, rows, swept) -> None:
    from core.evaluate.plot import line_plot
    from core.volume.snapshot import save_png

    ok = [r for r in rows if not r.get("error") and r.get("mean_cm") is not None]
    for p in swept:
        values = list(dict.fromkeys(r[p] for r in ok if p in r))
        if len(values) < 2:
            continue
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        values = sorted(values) if numeric else values
        x = np.array(values, float) if numeric else np.arange(len(values), dtype=float)
        series = {}
        for stat in ("mean_cm", "p95_cm"):
            ys = [np.mean([r[stat] for r in ok if r.get(p) == v]) for v in values]
            series[stat.replace("_cm", " (cm)")] = (x, np.array(ys))
        xlabel = p if numeric else f"{p}: " + ", ".join(f"{i} = {v}" for i, v in enumerate(values))
        img = line_plot(
            series, title=f"{sweep.name}: joint error against {p} (mean over scenes and seeds)", xlabel=xlabel
        )
        save_png(sweep.out / f"errors_{p.replace('.', '_')}.png", img)


def format_rows(rows: list[dict], swept) -> str:
    head = [
        "scene",
        "seed",
        *swept,
        "mean cm",
        "p95 cm",
        "max cm",
        "lost",
        "corr. cm",
        "align. cm",
        "evals",
        "s",
        "error",
    ]
    lines = ["  ".join(f"{h:>10}" for h in head)]
    for r in rows:
        vals = [
            Path(str(r.get("scene", ""))).name[:10],
            r.get("seed", ""),
            *[r.get(p, "") for p in swept],
            r.get("mean_cm", ""),
            r.get("p95_cm", ""),
            r.get("max_cm", ""),
            r.get("lost_frames", ""),
            r.get("corrected_cm", ""),
            r.get("aligned_cm", ""),
            r.get("evaluations", ""),
            r.get("seconds", ""),
            (r.get("error") or "")[:40],
        ]
        lines.append("  ".join(f"{v:>10}" if not isinstance(v, float) else f"{v:10.2f}" for v in vals))
    return "\n".join(lines)
