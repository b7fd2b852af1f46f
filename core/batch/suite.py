"""The robustness suite: every motion of the shared mocap under scene variations, tracked over seeds.

A *cell* is one motion under one variation: a scene made by the scene generator
(:func:`core.volume.scene.scene_from_mocap`, the variation's options, at most
``frames`` frames at the variation's frame rate), tracked once per seed, started
and adapted from the scene's truth at its first frame. The motions are the files
of ``$WOMBAT_DATA/mocap`` (:func:`motions`); the variations change one thing
each against the default scene (:data:`VARIATIONS`): the subject's shape, the
rig, the silhouettes, the calibration, the frame rate.

Scenes and runs go to ``<out>/scenes/<cell>/`` and ``<out>/runs/<cell>-seed<k>.npz``
and are reused when they are there and were made the same way, so a suite
resumes where it stopped. Scenes and runs go to Dask workers (the sweep
machinery: :func:`core.batch.sweep.run_one`); a cell that fails is reported
with its error and does not stop the others.

:func:`summarise` makes the table (one row per cell: raw mean and p95, the
offset-corrected mean, frames with a lost joint, seconds lost, seconds per
frame), the per-variation means, the speed over all frames, and the targets
checked; :func:`suite_markdown` and :func:`suite_figure` write it out.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.errors import WombatError

#: the environment variable naming the folder that holds ``mocap/``
DATA_ENV = "WOMBAT_DATA"

#: (prefix, folder under mocap/, file pattern) of the suite's motions
MOTION_SOURCES = (
    ("bandai", "bandai_namco", "*.bvh"),
    ("cmu131", "cmu_bvh_131", "*.bvh"),
    ("cmu", "cmu_asfamc", "*.amc"),
    ("hdm05", "hdm05_pair", "*.c3d"),
)

#: lost: a joint more than 15 cm off for more than a third of a second (the evaluation protocol's)
LOST_CM = 15.0

#: the targets the suite is checked against: raw mean (cm) per cell, a wider one for the fewest cameras
TARGET_MEAN_CM = 4.5
TARGET_MEAN_CM_FEW_CAMERAS = 6.0
TARGET_MEDIAN_S, TARGET_P99_S, TARGET_MAX_S = 0.3, 1.0, 2.0
#: the confidence's area under the ROC curve for an error over 10 cm, pooled over the suite's joint-frames
TARGET_AUC = 0.85
#: motions reported as measured, not held to the targets
REPORTED_ONLY = ("cmu/backflip",)


class SuiteError(WombatError, ValueError):
    """A suite that cannot be run as asked: an unknown motion or variation, no data, a bad option."""


@dataclass(frozen=True)
class Motion:
    """One motion-capture file of the suite: ``name`` (``bandai/kick_normal_001``) and its ``path``."""

    name: str
    path: Path


@dataclass(frozen=True)
class Variation:
    """A way of making the scene: ``scene`` holds :class:`core.volume.scene.SceneOptions` fields."""

    name: str
    group: str
    about: str
    scene: dict = field(default_factory=dict)
    fps: float = 30.0
    target_cm: float = TARGET_MEAN_CM

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "group": self.group,
            "about": self.about,
            "scene": {k: list(v) if isinstance(v, tuple) else v for k, v in self.scene.items()},
            "fps": self.fps,
            "target_cm": self.target_cm,
        }


def _v(name, group, about, fps=30.0, target_cm=TARGET_MEAN_CM, **scene) -> Variation:
    return Variation(name, group, about, dict(scene), float(fps), float(target_cm))


#: the suite's variations: the default scene, then one change each
VARIATIONS: tuple[Variation, ...] = (
    _v("default", "default", "capsule body of an average adult, 8 cameras on a ring at 0.9 and 2.4 m, 640x480, 30 fps"),
    _v("slim", "subject", "a slim subject: thinner limbs, a shallower trunk", subject="slim"),
    _v("heavy", "subject", "a heavy subject: thicker limbs, a wider and much deeper trunk", subject="heavy"),
    _v("child", "subject", "a child's proportions: shorter limbs and trunk, a larger head", subject="child"),
    _v("tapered", "subject", "another body construction: tapered limbs, ellipsoid trunk and head", body="tapered"),
    _v("cameras-4", "rig", "4 cameras", target_cm=TARGET_MEAN_CM_FEW_CAMERAS, n_cameras=4),
    _v("cameras-6", "rig", "6 cameras", n_cameras=6),
    _v("cameras-12", "rig", "12 cameras", n_cameras=12),
    _v("ring-far", "rig", "the ring 4 m from the capture box instead of 2.5 m", ring_distance=4.0),
    _v("heights", "rig", "cameras at 0.5 and 3.0 m instead of 0.9 and 2.4 m", camera_heights=(0.5, 3.0)),
    _v("hd", "rig", "1280x720 images", image_size=(1280, 720)),
    _v(
        "segmentation",
        "silhouettes",
        "each camera's silhouette eroded or dilated by 1 px, 0.5 % of the pixels flipped",
        erode_dilate_px=1,
        speckle=0.005,
    ),
    _v("holes", "silhouettes", "3 holes a frame punched into each camera's silhouette", holes=3),
    _v("shadows", "silhouettes", "shadow-like blobs on the floor at the feet", shadows=True),
    _v("all-but-one", "silhouettes", "a voxel is kept when all cameras but one see it", min_views=7),
    _v("drop-camera", "silhouettes", "one camera's images lost: carved from 7 views", drop_camera=0),
    _v(
        "calibration",
        "calibration",
        "each camera 0.5 degrees and 5 mm off in the rig used for carving",
        **{"calibration_error_deg": 0.5},
    ),
    _v("desync", "calibration", "one camera a frame late", desync_cameras=1),
    _v("turned-90", "heading", "the subject turned by 90 degrees about the vertical", heading_deg=90.0),
    _v("turned-180", "heading", "the subject turned by 180 degrees: facing the other way", heading_deg=180.0),
    _v("turned-270", "heading", "the subject turned by 270 degrees about the vertical", heading_deg=270.0),
    _v("fps-15", "fps", "15 frames per second", fps=15.0),
    _v("fps-60", "fps", "60 frames per second", fps=60.0),
)

#: what ``--quick`` runs: a few frames of a few cells, one seed
QUICK = {"motions": ("cmu131/131_01", "bandai/kick_normal_001"), "variations": ("default", "segmentation"), "frames": 6}


def data_root() -> Path:
    """The folder holding ``mocap/``: ``$WOMBAT_DATA``, else ``../shared/data`` beside the checkout."""
    env = os.environ.get(DATA_ENV)
    if env:
        return Path(env)
    return (Path(__file__).resolve().parents[2] / ".." / "shared" / "data").resolve()


def _short(prefix: str, stem: str) -> str:
    if prefix == "bandai":
        stem = stem.removeprefix("dataset-1_")
    if prefix == "hdm05":
        stem = stem.removeprefix("HDM_").removesuffix("_120")
    return f"{prefix}/{stem}"


def motions(root=None) -> list[Motion]:
    """Every motion of the suite found under ``root/mocap`` (default :func:`data_root`), sorted by name."""
    base = Path(root if root is not None else data_root()) / "mocap"
    if not base.is_dir():
        raise SuiteError(
            f"{base}: no motion-capture folder (set {DATA_ENV} to the folder that holds mocap/, e.g. ../shared/data)"
        )
    found = []
    for prefix, folder, pattern in MOTION_SOURCES:
        for path in sorted((base / folder).glob(pattern)):
            found.append(Motion(_short(prefix, path.stem), path))
    if not found:
        raise SuiteError(f"{base}: no BVH, AMC or C3D files in {', '.join(f for _, f, _ in MOTION_SOURCES)}")
    return sorted(found, key=lambda m: m.name)


def variation(name: str) -> Variation:
    for v in VARIATIONS:
        if v.name == name:
            return v
    raise SuiteError(f"unknown variation {name!r}; the variations are: {', '.join(v.name for v in VARIATIONS)}")


def _pick(patterns, items, what: str, name=lambda x: x.name):
    """The items whose names match any of the comma-separated glob ``patterns``, in the items' order."""
    if not patterns:
        return list(items)
    if isinstance(patterns, str):
        patterns = [p.strip() for p in patterns.split(",") if p.strip()]
    chosen, missing = [], []
    for p in patterns:
        hit = [x for x in items if fnmatch.fnmatchcase(name(x), p)]
        if not hit:
            missing.append(p)
        chosen.extend(x for x in hit if x not in chosen)
    if missing:
        raise SuiteError(
            f"no {what} matches {', '.join(repr(m) for m in missing)}; the {what}s are: "
            + ", ".join(name(x) for x in items)
        )
    order = {id(x): i for i, x in enumerate(items)}
    return sorted(chosen, key=lambda x: order[id(x)])


def listing(root=None) -> dict:
    """``{"motions": [...], "variations": [...]}``, what ``wombat benchmark suite --list --json`` prints."""
    return {
        "motions": [{"name": m.name, "file": str(m.path)} for m in motions(root)],
        "variations": [v.to_dict() for v in VARIATIONS],
    }


@dataclass
class SuitePlan:
    """The cells and runs of a suite: what goes where."""

    out: Path
    motions: list
    variations: list
    frames: int
    seeds: list
    params: dict
    adapt: str | None = None
    init: str | None = None
    starts: int = 0
    cells: list = field(default_factory=list)
    tasks: list = field(default_factory=list)


def cell_name(motion: str, variation_name: str) -> str:
    return f"{motion.replace('/', '-')}__{variation_name}"


def plan_suite(
    out,
    motions_=None,
    variations_=None,
    frames: int = 300,
    seeds=(0, 1, 2, 3, 4),
    params=None,
    root=None,
    adapt: str | None = None,
    init: str | None = None,
    starts: int = 0,
    scene_frames: int = 300,
) -> SuitePlan:
    """The suite's cells (motion x variation) and runs (cell x seed), checked before anything runs.

    ``motions_`` and ``variations_``: comma-separated glob patterns or lists of them (default: all);
    ``params``: :class:`core.tracking.params.FilterParams` (default: the wombat preset); ``adapt``: how
    the model is fitted to the subject (:data:`core.app.ADAPTATIONS`; default: the runs' default, from truth);
    ``init``: how the runs start (:data:`core.app.START_MODES`; default: the runs' default, from truth).

    ``starts``: 0, every run tracks the scene's first ``frames`` frames; else each seed's run of a cell
    starts at ``starts`` frames drawn at random (from the cell's name and the seed) over a scene of up to
    ``scene_frames`` frames, each run ``frames`` long (:func:`start_frame`).
    """
    from core.app import ADAPTATIONS, START_MODES
    from core.tracking.params import FilterParams, preset

    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1:
        raise SuiteError(f"frames must be a whole number of at least 1, got {frames!r}")
    seeds = [int(s) for s in seeds]
    if not seeds or any(s < 0 for s in seeds):
        raise SuiteError(f"seeds must be one or more whole numbers >= 0, got {seeds}")
    params = preset("wombat") if params is None else params
    if not isinstance(params, FilterParams):
        raise SuiteError(f"params must be FilterParams, got {type(params).__name__}")
    if adapt is not None and adapt not in ADAPTATIONS:
        raise SuiteError(f"unknown adaptation {adapt!r}; the adaptations are: {', '.join(ADAPTATIONS)}")
    if init is not None and init not in START_MODES:
        raise SuiteError(f"unknown start mode {init!r}; the start modes are: {', '.join(START_MODES)}")
    for what, n, lo in (("starts", starts, 0), ("scene frames", scene_frames, 1)):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < lo:
            raise SuiteError(f"{what} must be a whole number of at least {lo}, got {n!r}")
    if starts and scene_frames < frames:
        raise SuiteError(f"scene frames ({scene_frames}) must be at least the frames of a run ({frames})")
    ms = _pick(motions_, motions(root), "motion")
    vs = _pick(variations_, list(VARIATIONS), "variation")
    out = Path(out)
    pdict = params.to_dict()
    plan = SuitePlan(out, ms, vs, int(frames), seeds, pdict, adapt, init, int(starts))
    length = int(scene_frames) if starts else int(frames)
    for m in ms:
        for v in vs:
            name = cell_name(m.name, v.name)
            spec = {"file": str(m.path.resolve()), "fps": v.fps, "frames": length, "scene": v.to_dict()["scene"]}
            key = hashlib.sha1(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:12]
            cell = {
                "name": name,
                "motion": m.name,
                "variation": v.name,
                "group": v.group,
                "target_cm": v.target_cm,
                "spec": spec,
                "key": key,
                "scene": str(out / "scenes" / name),
            }
            plan.cells.append(cell)
            for seed in seeds:
                for k in range(max(1, starts)):
                    p = json.loads(json.dumps(pdict))
                    p.setdefault("annealing", {})["seed"] = seed
                    extra = {"adapt": adapt} if adapt else {}
                    extra |= {"init": init} if init else {}
                    if starts:
                        u = _draw(name, seed, k)
                        extra |= {"start_draw": u, "run_frames": int(frames)}
                    how = {"scene": key, "params": p} | extra
                    rkey = hashlib.sha1(json.dumps(how, sort_keys=True).encode()).hexdigest()[:12]
                    tag = f"-start{k}" if starts else ""
                    plan.tasks.append(
                        {
                            "id": rkey,
                            "cell": name,
                            "scene": cell["scene"],
                            "frames": [0, None],
                            "params": p,
                            "label": {"motion": m.name, "variation": v.name},
                            "seed": seed,
                            "out": str(out / "runs" / f"{name}-seed{seed}{tag}-{rkey}.npz"),
                            **extra,
                        }
                    )
    return plan


def _draw(name: str, seed: int, k: int) -> float:
    """A number in [0, 1) drawn from a cell's name, a seed and a start's index (the same on every machine)."""
    h = hashlib.sha1(f"{name}/{seed}/{k}".encode()).digest()
    return int.from_bytes(h[:8], "big") / 2.0**64


def start_frame(draw: float, scene_frames: int, run_frames: int) -> int:
    """The first frame of a run of ``run_frames`` drawn as ``draw`` in [0, 1) over a scene of ``scene_frames``."""
    last = max(0, int(scene_frames) - int(run_frames))
    return min(last, int(draw * (last + 1)))


SCENE_MARK = "suite-cell.json"


def make_scene(cell: dict) -> dict:
    """Make (or reuse) a cell's scene; never raises: ``{"cell", "error", "seconds"}``."""
    t0 = time.perf_counter()
    folder = Path(cell["scene"])
    mark = folder / SCENE_MARK
    try:
        if (
            mark.is_file()
            and json.loads(mark.read_text()).get("key") == cell["key"]
            and (folder / "scene.json").is_file()
        ):
            return {"cell": cell["name"], "error": "", "seconds": 0.0, "reused": True}
        import shutil

        from core.volume.scene import SceneOptions, scene_from_mocap

        spec = cell["spec"]
        scene_opts = {k: tuple(v) if isinstance(v, list) else v for k, v in spec["scene"].items()}
        options = SceneOptions(**scene_opts)
        if folder.exists():
            shutil.rmtree(folder)  # a scene made another way (or half made): replaced whole
        scene_from_mocap(spec["file"], folder, fps=spec["fps"], frames=spec["frames"], options=options)
        mark.write_text(json.dumps({"key": cell["key"], "spec": spec}, indent=1) + "\n")
        return {"cell": cell["name"], "error": "", "seconds": round(time.perf_counter() - t0, 2), "reused": False}
    except Exception as exc:  # reported per cell; the suite goes on
        return {
            "cell": cell["name"],
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(limit=5),
            "seconds": round(time.perf_counter() - t0, 2),
        }


def run_task(task: dict, threads: int | None = None) -> dict:
    """One run of the suite (on a worker): :func:`core.batch.sweep.run_one`, plus per-frame figures.

    Adds ``frame_seconds`` (each frame's wall time), ``recovered_frames`` (frames where a limb's wide
    search fired), ``evaluations_per_frame``, and the joint-frames' confidence and badness
    (``_confidence``, ``_bad``: error over :data:`core.evaluate.confidence.THRESHOLD_CM`) for the
    suite's pooled score of the confidence.
    """
    from core.batch.sweep import run_one

    task = dict(task)
    if "start_draw" in task:  # a run from a frame drawn at random: where, now that the scene is made
        try:
            from core.mocap import load_truth_npz

            n = load_truth_npz(Path(task["scene"]) / "truth.npz").n_frames
        except (WombatError, ValueError, OSError) as exc:
            return {"id": task["id"], "cell": task["cell"], "seed": task["seed"], **task["label"], "error": str(exc)}
        first = start_frame(task["start_draw"], n, task["run_frames"])
        task["frames"] = [first, min(n, first + task["run_frames"])]
        task["truth"] = str(Path(task["scene"]) / "truth.npz")
    row = run_one(task, threads)
    row["cell"] = task["cell"]
    if row.get("error"):
        return row
    try:
        from core.evaluate.confidence import THRESHOLD_CM, auc_low_confidence
        from core.evaluate.joints import joint_errors
        from core.mocap import load_truth_npz
        from core.tracking.result import TrackResult

        result = TrackResult.load(task["out"])
        row["frame_seconds"] = [round(float(s), 4) for s in result.seconds]
        row["recovered_frames"] = int(np.count_nonzero(result.recovered))
        row["evaluations_per_frame"] = round(float(np.mean(result.evaluations)), 1)
        truth = load_truth_npz(Path(task["scene"]) / "truth.npz")
        err = joint_errors(result.points, truth.positions[result.frames]) * 100.0
        conf = np.asarray(result.confidence, float)
        ok = np.isfinite(conf) & np.isfinite(err)
        row["_confidence"] = conf[ok].round(4).tolist()
        row["_bad"] = (err[ok] > THRESHOLD_CM).tolist()
        auc = auc_low_confidence(conf[ok], err[ok] > THRESHOLD_CM)
        row["confidence_auc"] = None if auc is None else round(float(auc), 4)
        row.update(start_figures(result, truth))
    except (WombatError, ValueError, OSError) as exc:
        row["error"] = f"{type(exc).__name__}: {exc}"
    return row


#: frames after a run's start before a left-right swap counts (a start may keep hypotheses that long)
SWAP_GRACE_FRAMES = 10


def mirrored_names(names) -> list[int]:
    """Each joint's index with left and right exchanged (``*_l`` <-> ``*_r``; others map to themselves)."""
    names = list(names)
    out = []
    for i, n in enumerate(names):
        twin = n[:-2] + ("_r" if n.endswith("_l") else "_l") if n.endswith(("_l", "_r")) else n
        out.append(names.index(twin) if twin in names else i)
    return out


def start_figures(result, truth) -> dict:
    """How a run started: the start frame's raw error, that error with each joint's offset taken out, and
    the frames after :data:`SWAP_GRACE_FRAMES` where the body is the truth's mirror image.

    ``start_cm``: mean over joints at the run's first frame. ``start_corrected_cm``: the same after each
    joint's offset (its mean ``truth - estimate`` over the run's frames after the grace frames, in the world
    frame) is added to the estimate, which takes the model's joint definitions apart from the start's error.
    ``swapped_frames``: frames after the grace frames whose truth with left and right exchanged lies at
    least 5 cm nearer (mean over joints) than the truth itself.
    """
    from core.evaluate.joints import joint_errors

    P = np.asarray(result.points, float)
    Q = np.asarray(truth.positions, float)[np.asarray(result.frames)]
    if len(P) == 0:
        return {}
    err = joint_errors(P, Q) * 100.0
    later = slice(min(SWAP_GRACE_FRAMES, len(P) - 1) if len(P) > 1 else 0, None)
    offset = np.nanmean((Q - P)[later], axis=0)
    corrected = np.linalg.norm(P[0] + offset - Q[0], axis=-1) * 100.0
    mirror = Q[:, mirrored_names(truth.names)]
    swapped = np.nanmean(joint_errors(P, mirror), axis=1) * 100.0 + 5.0 < np.nanmean(err, axis=1)
    return {
        "start_cm": round(float(np.nanmean(err[0])), 3),
        "start_corrected_cm": round(float(np.nanmean(corrected)), 3),
        "swapped_frames": int(np.count_nonzero(swapped[SWAP_GRACE_FRAMES:])),
    }


def run_suite(
    plan: SuitePlan, scheduler: str | None = None, workers: int = 1, threads: int | None = None, progress=None
):
    """Make the scenes, then run every task, on Dask; returns ``(scene_rows, run_rows)``.

    ``progress(done, total, what)`` after each scene and run.
    """
    from dask.distributed import as_completed

    from core.batch.sweep import dask_client

    plan.out.mkdir(parents=True, exist_ok=True)
    (plan.out / "plan.json").write_text(
        json.dumps({"cells": plan.cells, "tasks": plan.tasks, "params": plan.params}, indent=1) + "\n"
    )
    client, cluster, threads = dask_client(scheduler, workers, threads)
    total = len(plan.cells) + len(plan.tasks)
    done = 0
    scene_rows, run_rows = [], []
    try:
        futures = [client.submit(make_scene, c, key=f"scene-{c['key']}-{c['name']}", pure=False) for c in plan.cells]
        for fut in as_completed(futures):
            scene_rows.append(fut.result())
            done += 1
            if progress is not None:
                progress(done, total, "scenes")
        failed = {r["cell"] for r in scene_rows if r.get("error")}
        for r in scene_rows:
            if r.get("error"):
                for t in plan.tasks:
                    if t["cell"] == r["cell"]:
                        run_rows.append(
                            {
                                "id": t["id"],
                                "cell": t["cell"],
                                "seed": t["seed"],
                                **t["label"],
                                "error": f"no scene: {r['error']}",
                            }
                        )
                        done += 1
        tasks = [t for t in plan.tasks if t["cell"] not in failed]
        futures = {client.submit(run_task, t, threads, key=f"run-{t['id']}", retries=2, pure=False): t for t in tasks}
        for fut in as_completed(futures):
            t = futures[fut]
            try:
                run_rows.append(fut.result())
            except Exception as exc:  # the worker died more often than the retries allow
                run_rows.append(
                    {
                        "id": t["id"],
                        "cell": t["cell"],
                        "seed": t["seed"],
                        **t["label"],
                        "error": f"{type(exc).__name__}: {exc}",
                    }
                )
            done += 1
            if progress is not None:
                progress(done, total, "runs")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    order = {t["id"]: i for i, t in enumerate(plan.tasks)}
    run_rows.sort(key=lambda r: order.get(r["id"], 0))
    return scene_rows, run_rows


def _mean(values):
    v = [float(x) for x in values if x is not None and x != "" and np.isfinite(float(x))]
    return round(float(np.mean(v)), 3) if v else None


def _spread(values):
    v = [float(x) for x in values if x is not None and x != "" and np.isfinite(float(x))]
    if not v:
        return None
    return {"mean": round(float(np.mean(v)), 3), "min": round(min(v), 3), "max": round(max(v), 3)}


#: what a run's row keeps out of ``suite.json`` (per frame, or only for debugging)
RUN_ROW_SKIP = ("frame_seconds", "traceback")


def summarise(plan: SuitePlan, scene_rows: list, run_rows: list) -> dict:
    """The suite's table, per-variation means, speed and targets (a JSON-ready dict)."""
    from core.app import DEFAULT_ADAPTATION, DEFAULT_START
    from core.evaluate.confidence import auc_low_confidence

    scenes = {r["cell"]: r for r in scene_rows}
    cells = []
    all_seconds = []
    pooled_conf, pooled_bad = [], []
    for c in plan.cells:
        rows = [r for r in run_rows if r.get("cell") == c["name"]]
        ok = [r for r in rows if not r.get("error")]
        secs = [s for r in ok for s in r.get("frame_seconds", [])]
        all_seconds.extend(secs)
        for r in ok:
            pooled_conf.extend(r.get("_confidence", []))
            pooled_bad.extend(r.get("_bad", []))
        errors = [r["error"] for r in rows if r.get("error")]
        scene_error = (scenes.get(c["name"]) or {}).get("error") or ""
        cell = {
            "cell": c["name"],
            "motion": c["motion"],
            "variation": c["variation"],
            "group": c["group"],
            "runs": len(ok),
            "seeds": [r["seed"] for r in ok],
            "frames": ok[0].get("frames") if ok else None,
            "mean_cm": _mean(r.get("mean_cm") for r in ok),
            "p95_cm": _mean(r.get("p95_cm") for r in ok),
            "corrected_cm": _mean(r.get("corrected_cm") for r in ok),
            "lost_frames": _mean(r.get("lost_frames") for r in ok),
            "lost_s": _mean(r.get("lost_s") for r in ok),
            "s_per_frame": round(float(np.mean(secs)), 4) if secs else None,
            "s_max": round(float(np.max(secs)), 3) if secs else None,
            "recovered_frames": _mean(r.get("recovered_frames") for r in ok),
            "evaluations_per_frame": _mean(r.get("evaluations_per_frame") for r in ok),
            "confidence_auc": _mean(r.get("confidence_auc") for r in ok),
            "start_cm": _mean(r.get("start_cm") for r in ok),
            "start_corrected_cm": _mean(r.get("start_corrected_cm") for r in ok),
            "start_corrected_max_cm": max(
                (r["start_corrected_cm"] for r in ok if r.get("start_corrected_cm") is not None), default=None
            ),
            "swapped_frames": _mean(r.get("swapped_frames") for r in ok),
            "mean_cm_spread": _spread(r.get("mean_cm") for r in ok),
            "target_cm": c["target_cm"],
            "reported_only": c["motion"] in REPORTED_ONLY,
            "error": scene_error or ("; ".join(sorted(set(errors))) if errors else ""),
        }
        if cell["mean_cm"] is not None:
            cell["meets_target"] = bool(cell["mean_cm"] <= c["target_cm"] and (cell["lost_s"] or 0) == 0)
        cells.append(cell)
    per_variation = {}
    for v in plan.variations:
        vc = [c for c in cells if c["variation"] == v.name and c["mean_cm"] is not None]
        held = [c for c in vc if not c["reported_only"]]
        per_variation[v.name] = {
            "cells": len(vc),
            "mean_cm": _mean(c["mean_cm"] for c in held),
            "p95_cm": _mean(c["p95_cm"] for c in held),
            "corrected_cm": _mean(c["corrected_cm"] for c in held),
            "lost_s": round(float(sum(c["lost_s"] or 0 for c in held)), 3),
            "cells_meeting_target": sum(1 for c in held if c.get("meets_target")),
            "cells_held": len(held),
        }
    s = np.asarray(all_seconds, float)
    speed = {
        "frames": int(s.size),
        "median_s": round(float(np.median(s)), 4) if s.size else None,
        "p99_s": round(float(np.percentile(s, 99)), 4) if s.size else None,
        "max_s": round(float(s.max()), 4) if s.size else None,
    }
    pooled = auc_low_confidence(pooled_conf, pooled_bad) if pooled_conf else None
    confidence = {
        "auc": None if pooled is None else round(float(pooled), 4),
        "joint_frames": len(pooled_conf),
        "bad_share": round(float(np.mean(pooled_bad)), 4) if pooled_bad else None,
    }
    held = [c for c in cells if c["mean_cm"] is not None and not c["reported_only"]]
    targets = {
        "cells_held": len(held),
        "cells_meeting_target": sum(1 for c in held if c.get("meets_target")),
        "confidence_auc_ok": confidence["auc"] is not None and confidence["auc"] >= TARGET_AUC,
        "median_s_ok": speed["median_s"] is not None and speed["median_s"] <= TARGET_MEDIAN_S,
        "p99_s_ok": speed["p99_s"] is not None and speed["p99_s"] <= TARGET_P99_S,
        "max_s_ok": speed["max_s"] is not None and speed["max_s"] <= TARGET_MAX_S,
    }
    return {
        "motions": [m.name for m in plan.motions],
        "variations": [v.to_dict() for v in plan.variations],
        "frames": plan.frames,
        "seeds": plan.seeds,
        "params": plan.params,
        "adapt": plan.adapt or DEFAULT_ADAPTATION,
        "init": plan.init or DEFAULT_START,
        "starts": plan.starts,
        "cells": cells,
        "per_variation": per_variation,
        "speed": speed,
        "confidence": confidence,
        "targets": targets,
        "failed": [c["cell"] for c in cells if c["error"]],
        "runs": [{k: v for k, v in r.items() if not k.startswith("_") and k not in RUN_ROW_SKIP} for r in run_rows],
    }


def _f(x, digits=1) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def suite_markdown(summary: dict) -> str:
    """The suite's table as markdown: per variation, then one row per cell."""
    sp = summary["speed"]
    t = summary["targets"]
    lines = [
        f"# Robustness suite: {len(summary['motions'])} motions x {len(summary['variations'])} variations, "
        f"at most {summary['frames']} frames, seeds {', '.join(map(str, summary['seeds']))}",
        "",
        f"Speed over {sp['frames']} frames: median {_f(sp['median_s'], 3)} s, p99 {_f(sp['p99_s'], 3)} s, "
        f"max {_f(sp['max_s'], 3)} s per frame (targets {TARGET_MEDIAN_S:g}, {TARGET_P99_S:g}, {TARGET_MAX_S:g}).",
        f"Confidence: AUC {_f(summary['confidence']['auc'], 3)} for an error over 10 cm, pooled over "
        f"{summary['confidence']['joint_frames']} joint-frames (target {TARGET_AUC:g}).",
        f"Cells meeting their target (raw mean and no joint lost; "
        f"{', '.join(REPORTED_ONLY)} reported only): {t['cells_meeting_target']} of {t['cells_held']}.",
        "",
        "## Per variation (mean over motions)",
        "",
        "| variation | cells | raw mean cm | p95 cm | corrected cm | s lost (sum) | meeting target |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for v in summary["variations"]:
        p = summary["per_variation"][v["name"]]
        lines.append(
            f"| {v['name']} | {p['cells']} | {_f(p['mean_cm'])} | {_f(p['p95_cm'])} | {_f(p['corrected_cm'])} | "
            f"{_f(p['lost_s'], 2)} | {p['cells_meeting_target']}/{p['cells_held']} |"
        )
    lines += [
        "",
        "## Cells (mean over seeds)",
        "",
        "| motion | variation | runs | raw mean cm | p95 cm | corrected cm | frames lost | s lost | s/frame | |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for c in summary["cells"]:
        mark = (
            "error: " + c["error"][:80]
            if c["error"]
            else ("reported" if c["reported_only"] else ("ok" if c.get("meets_target") else "**over**"))
        )
        lines.append(
            f"| {c['motion']} | {c['variation']} | {c['runs']} | {_f(c['mean_cm'])} | {_f(c['p95_cm'])} | "
            f"{_f(c['corrected_cm'])} | {_f(c['lost_frames'], 0)} | {_f(c['lost_s'], 2)} | "
            f"{_f(c['s_per_frame'], 3)} | {mark} |"
        )
    if summary.get("starts"):
        lines += [
            "",
            f"## Starts ({summary['starts']} per seed at frames drawn at random; start mode {summary['init']}, "
            f"adaptation {summary['adapt']})",
            "",
            "| motion | variation | start raw cm | start corrected cm (mean, worst) | frames swapped left-right |",
            "|---|---|---:|---:|---:|",
        ]
        for c in summary["cells"]:
            lines.append(
                f"| {c['motion']} | {c['variation']} | {_f(c.get('start_cm'))} | "
                f"{_f(c.get('start_corrected_cm'))}, {_f(c.get('start_corrected_max_cm'))} | "
                f"{_f(c.get('swapped_frames'), 1)} |"
            )
    return "\n".join(lines) + "\n"


def suite_figure(summary: dict):
    """A heat map of the raw mean error, motions down and variations across (matplotlib, no display)."""
    from matplotlib.figure import Figure

    ms, vs = summary["motions"], [v["name"] for v in summary["variations"]]
    grid = np.full((len(ms), len(vs)), np.nan)
    lost = np.zeros_like(grid, dtype=bool)
    for c in summary["cells"]:
        if c["mean_cm"] is not None:
            i, j = ms.index(c["motion"]), vs.index(c["variation"])
            grid[i, j] = c["mean_cm"]
            lost[i, j] = (c["lost_s"] or 0) > 0
    fig = Figure(figsize=(max(6.5, 0.7 * len(vs) + 3.5), max(3.2, 0.36 * len(ms) + 2.2)), layout="constrained")
    ax = fig.add_subplot()
    top = max(12.0, float(np.nanmax(grid)) if np.isfinite(grid).any() else 12.0)
    im = ax.imshow(grid, cmap="RdYlGn_r", vmin=0.0, vmax=top, aspect="auto")
    for i in range(len(ms)):
        for j in range(len(vs)):
            if np.isfinite(grid[i, j]):
                text = f"{grid[i, j]:.1f}" + ("*" if lost[i, j] else "")
                ax.text(j, i, text, ha="center", va="center", fontsize=7, color="black")
    ax.set_xticks(range(len(vs)), vs, rotation=45, ha="right")
    ax.set_yticks(range(len(ms)), ms)
    ax.set_title("raw mean joint error (cm), mean over seeds\n* a joint lost (> 15 cm for > 1/3 s)", fontsize=10)
    fig.colorbar(im, ax=ax, shrink=0.8, label="cm")
    return fig


def write_outputs(summary: dict, out: Path) -> list[Path]:
    """``suite.json``, ``suite.md`` and ``suite.png`` into ``out``."""
    from core.fileio import atomic_write_text

    out = Path(out)
    paths = [out / "suite.json", out / "suite.md", out / "suite.png"]
    atomic_write_text(paths[0], json.dumps(summary, indent=1) + "\n")
    atomic_write_text(paths[1], suite_markdown(summary))
    suite_figure(summary).savefig(paths[2], dpi=110)
    return paths
