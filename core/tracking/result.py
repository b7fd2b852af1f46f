"""Tracking results: per frame the state, the evaluation points, the weight and the
layer diagnostics; plus the parameters, seed, model and software version.

Stored as ``.npz`` (arrays; loaded with ``allow_pickle=False``) whose
``meta`` entry is a JSON string. ``confidence`` (:data:`OPTIONAL`) may be
missing from a file written before it existed: it loads as NaN. A run saves after every few frames
(atomically), so an interrupted run keeps the frames it finished and
:func:`core.tracking.run.track` can resume it. Files are written only where
:func:`prepare_output` allows: the folder is created (with its parents) and
must take a new file; a folder or a FIFO in the file's place is refused. A
save that fails raises :class:`~core.errors.ResultFileError` naming the file.

Exports (:data:`EXPORT_FORMATS`): ``.mat`` (thesis A.3.1, scipy.io), CSV (one row per frame: frame,
optionally the time, weight, the DOFs in degrees/metres, the points in metres), JSON, the
evaluation points as the plain joints ``.npz`` of DESIGN.md, and for motion-analysis tools the
points as C3D and TRC and the poses as BVH (:mod:`core.mocap.writers`).
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.errors import ResultFileError
from core.fileio import NPZ_ERRORS, atomic_write_bytes, atomic_write_text

FORMAT = "wombat-result"
VERSION = 1
ARRAYS = (
    "frames",
    "states",
    "points",
    "weights",
    "diagnostics",
    "partition_of_layer",
    "evaluations",
    "seconds",
    "recovered",
)
#: Arrays a result file may lack (written by older versions): ``confidence`` loads as NaN of its shape,
#: ``restarted`` as no frame re-started.
OPTIONAL = ("confidence", "restarted")
#: What :meth:`TrackResult.export` writes: format -> the file suffix that names it.
EXPORT_FORMATS = {
    "mat": ".mat",
    "csv": ".csv",
    "json": ".json",
    "npz": ".npz",
    "c3d": ".c3d",
    "trc": ".trc",
    "bvh": ".bvh",
}


#: What the numbers of a ``.mat`` and a JSON export mean (written into both).
EXPORT_UNITS = {
    "frames": "frame numbers of the volume sequence, counted from 0",
    "time": "seconds, frame / fps",
    "states": "radians for the rotations (dof names .rx .ry .rz), metres for the translations (.tx .ty .tz)",
    "points": "metres, world frame, z up",
    "seconds": "wall-clock seconds the tracker spent on each frame",
}


def export_format(path, fmt: str | None = None) -> str:
    """The export format: ``fmt`` if given, else the one :data:`EXPORT_FORMATS` names by ``path``'s suffix.

    Raises
    ------
    ValueError
        For an unknown ``fmt``, or no ``fmt`` and a suffix that names none (the message lists the formats).
    """
    known = ", ".join(EXPORT_FORMATS)
    if fmt is not None:
        if fmt not in EXPORT_FORMATS:
            raise ValueError(f"unknown export format {fmt!r}; use {known}")
        return fmt
    suffix = Path(path).suffix.lower()
    for name, ending in EXPORT_FORMATS.items():
        if suffix == ending:
            return name
    raise ValueError(f"{path}: cannot tell the export format from the suffix {suffix or '(none)'!r}; use {known}")


def prepare_output(path, what: str = "result file") -> Path:
    """Make sure ``path`` can be written before any work: :class:`ResultFileError` naming it if not.

    The folder of ``path`` is created (with its parents) when missing and must take a
    new file (a temporary file is made and removed there: atomic saving needs exactly
    that); ``path`` itself must not be a folder or anything but a regular file.
    """
    path = Path(path)
    if path.is_dir():
        raise ResultFileError(f"is a folder, expected the {what} to write (give a file name in it)", path)
    if path.exists() and not path.is_file():
        raise ResultFileError(f"is not a regular file (a FIFO or device?), expected the {what} to write", path)
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ResultFileError(f"cannot create the folder {folder}: a file is in the way", path) from None
    except OSError as exc:
        raise ResultFileError(f"cannot create the folder {folder} ({exc.strerror or exc})", path) from None
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ResultFileError(f"cannot write in the folder {folder} ({exc.strerror or exc})", path) from None
    return path


def _write(path, write) -> None:
    """``write()`` (which writes ``path``), its ``OSError`` as :class:`ResultFileError` naming ``path``."""
    try:
        write()
    except OSError as exc:
        raise ResultFileError(f"cannot write the file ({exc.strerror or exc})", path) from None


@dataclass
class TrackResult:
    """A tracking run (possibly unfinished).

    Attributes
    ----------
    frames : (T,) int          frame numbers in the volume sequence
    states : (T, D)            estimated states (radians, metres)
    points : (T, J, 3)         evaluation points, metres
    weights : (T,)             weight of each estimate
    diagnostics : (T, L, 7)    per layer: best, mean, std, beta, alpha, evaluations, seconds
    partition_of_layer : (L,)  which partition each layer searched
    evaluations : (T,) int     weight evaluations per frame
    seconds : (T,)             wall time per frame
    recovered : (T,) int       limbs recovered by a wide search in each frame
    restarted : (T,) bool      whether the frame's pose was searched afresh from its voxels and kept
                               (``partitioning.restart``)
    confidence : (T, J)        per evaluation point, in [0, 1] (:meth:`core.tracking.tracker.Tracker.confidence`);
                               NaN where unknown (a file or poses without it)
    meta : dict                dof_names, point_names, fps, params, seed, software, model_xml, init, adapt, ...
    """

    frames: np.ndarray
    states: np.ndarray
    points: np.ndarray
    weights: np.ndarray
    diagnostics: np.ndarray
    partition_of_layer: np.ndarray
    evaluations: np.ndarray
    seconds: np.ndarray
    recovered: np.ndarray
    meta: dict = field(default_factory=dict)
    confidence: np.ndarray | None = None
    restarted: np.ndarray | None = None

    def __post_init__(self):
        if self.confidence is None:  # not given (poses that were not tracked, an older file): unknown
            self.confidence = np.full(np.shape(self.points)[:2], np.nan)
        if self.restarted is None:  # not given (poses, an older file): none re-started
            self.restarted = np.zeros(len(self.frames), bool)
        self.restarted = np.asarray(self.restarted, bool)

    @classmethod
    def empty(cls, n_dofs: int, n_points: int, n_layers: int, meta: dict) -> "TrackResult":
        return cls(
            np.zeros(0, np.int64),
            np.zeros((0, n_dofs)),
            np.zeros((0, n_points, 3)),
            np.zeros(0),
            np.zeros((0, n_layers, 7)),
            np.zeros(n_layers, np.int64),
            np.zeros(0, np.int64),
            np.zeros(0),
            np.zeros(0, np.int64),
            meta,
            np.zeros((0, n_points)),
            np.zeros(0, bool),
        )

    def __len__(self) -> int:
        return int(len(self.frames))

    def append(self, frame: int, r) -> None:
        """Add one :class:`core.tracking.tracker.FrameResult`."""
        self.frames = np.append(self.frames, int(frame))
        self.states = np.vstack([self.states, r.state[None]])
        self.points = np.concatenate([self.points, r.points[None]])
        self.weights = np.append(self.weights, r.weight)
        self.diagnostics = np.concatenate([self.diagnostics, r.diagnostics[None]])
        self.partition_of_layer = np.asarray(r.partition_of_layer, np.int64)
        self.evaluations = np.append(self.evaluations, int(r.evaluations))
        self.seconds = np.append(self.seconds, float(r.seconds))
        self.recovered = np.append(self.recovered, int(getattr(r, "recovered", 0)))
        self.restarted = np.append(self.restarted, bool(getattr(r, "restarted", False)))
        conf = getattr(r, "confidence", None)
        conf = np.full(len(r.points), np.nan) if conf is None else np.asarray(conf, float)
        self.confidence = np.concatenate([self.confidence.reshape(-1, len(conf)), conf[None]])

    @property
    def point_names(self) -> list[str]:
        return list(self.meta.get("point_names", []))

    @property
    def dof_names(self) -> list[str]:
        return list(self.meta.get("dof_names", []))

    @property
    def fps(self) -> float:
        return float(self.meta.get("fps", 30.0))

    # -- files ------------------------------------------------------------------------
    def save(self, path) -> None:
        """Write the result atomically (``.npz``); :class:`ResultFileError` naming ``path`` if it cannot be."""
        buf = io.BytesIO()
        arrays = {k: getattr(self, k) for k in ARRAYS + OPTIONAL}
        meta = {"format": FORMAT, "version": VERSION, **self.meta}
        np.savez_compressed(buf, meta=np.array(json.dumps(meta)), **arrays)
        if Path(path).is_dir():
            raise ResultFileError("is a folder, cannot save the result there", path)
        _write(path, lambda: atomic_write_bytes(path, buf.getvalue()))

    @classmethod
    def load(cls, path) -> "TrackResult":
        """Read a result; :class:`ResultFileError` naming the file on any problem."""
        path = Path(path)
        if not path.is_file():
            raise ResultFileError("no such file", path)
        # np.load takes anything that is not a zip archive for a pickle (and reports garbage as
        # "pickled data"), and returns a bare array for a .npy: neither is a result
        if not zipfile.is_zipfile(path):
            raise ResultFileError("not a wombat result (not an .npz archive)", path)
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in ARRAYS + ("meta",) if k not in data.files]
                if missing:
                    raise ResultFileError(f"not a wombat result: missing {', '.join(missing)}", path)
                arrays = {k: np.asarray(data[k]) for k in ARRAYS + OPTIONAL if k in data.files}
                meta = json.loads(str(data["meta"]))
        except ResultFileError:
            raise
        except NPZ_ERRORS as exc:  # (json.JSONDecodeError is a ValueError)
            text = (
                "holds pickled objects, which are not allowed"
                if "pickle" in str(exc).lower()
                else f"not a readable result file ({exc})"
            )
            raise ResultFileError(text, path) from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise ResultFileError(f"not a wombat result (format should be {FORMAT!r})", path)
        if meta.get("version") != VERSION:
            raise ResultFileError(f"result version {meta.get('version')!r} is not supported (expected {VERSION})", path)
        frames = arrays["frames"]
        if frames.ndim != 1 or frames.dtype.kind not in "iu":
            raise ResultFileError(
                f"frames has shape {frames.shape} / dtype {frames.dtype}, expected frame numbers (T,)", path
            )
        T = len(frames)
        shapes = {
            "states": 2,
            "points": 3,
            "weights": 1,
            "diagnostics": 3,
            "evaluations": 1,
            "seconds": 1,
            "recovered": 1,
        }
        for k, nd in shapes.items():
            a = arrays[k]
            if a.ndim != nd or a.shape[0] != T or a.dtype.kind not in "fiu":
                raise ResultFileError(f"{k} has shape {a.shape} / dtype {a.dtype}, inconsistent with {T} frames", path)
        conf = arrays.get("confidence")
        if conf is not None and (conf.shape != arrays["points"].shape[:2] or conf.dtype.kind != "f"):
            raise ResultFileError(
                f"confidence has shape {conf.shape} / dtype {conf.dtype}, expected {arrays['points'].shape[:2]}",
                path,
            )
        restarted = arrays.get("restarted")
        if restarted is not None and (restarted.shape != (T,) or restarted.dtype.kind not in "biu"):
            raise ResultFileError(
                f"restarted has shape {restarted.shape} / dtype {restarted.dtype}, expected ({T},) flags", path
            )
        return cls(**arrays, meta=meta)

    # -- exports ----------------------------------------------------------------------
    def export(self, path, fmt: str, *, body=None, time_column: bool = True) -> None:
        """Export as one of :data:`EXPORT_FORMATS`: ``mat``, ``csv``, ``json``, ``npz`` (the joints,
        DESIGN.md format), ``c3d`` and ``trc`` (the evaluation points), ``bvh`` (the poses).

        ``body`` is the model the states belong to, for ``bvh`` (default: the run's own,
        :func:`core.app.runs.run_body`); ``time_column`` adds ``time (s)`` (``frame / fps``)
        after ``frame`` in the CSV. The folder of ``path`` is created if missing; a folder in
        ``path``'s place, or one that cannot be written, is refused (:class:`ResultFileError`)
        before anything is written, and so is a ``bvh`` of a result without a model that fits.
        """
        path = Path(path)
        if fmt not in EXPORT_FORMATS:
            raise ValueError(f"unknown export format {fmt!r}; use {', '.join(EXPORT_FORMATS)}")
        if fmt == "bvh" and body is None:
            from core.app.runs import run_body

            body = run_body(self)
            if body is None:
                raise ResultFileError("cannot write a BVH: the result holds no model that fits its states", path)
        if body is not None and self.states.shape[1:] != (body.n_dofs,):
            raise ResultFileError(
                f"the model has {body.n_dofs} DOFs, the result's states {self.states.shape[1]}: not its model", path
            )
        prepare_output(path, "export file")
        _write(path, lambda: self._export(path, fmt, body, time_column))

    def _export(self, path: Path, fmt: str, body=None, time_column: bool = True) -> None:
        time = np.asarray(self.frames, float) / self.fps
        if fmt == "mat":
            from scipy.io import savemat

            buf = io.BytesIO()
            savemat(
                buf,
                {
                    "frames": self.frames,
                    "states": self.states,
                    "points": self.points,
                    "weights": self.weights,
                    "diagnostics": self.diagnostics,
                    "evaluations": self.evaluations,
                    "seconds": self.seconds,
                    "recovered": self.recovered,
                    "restarted": self.restarted,
                    "confidence": self.confidence,
                    "dof_names": np.array(self.dof_names, dtype=object),
                    "point_names": np.array(self.point_names, dtype=object),
                    "fps": self.fps,
                    "time": time,
                    "units": EXPORT_UNITS,
                    "meta_json": json.dumps(self.meta),
                },
                do_compression=True,
            )
            atomic_write_bytes(path, buf.getvalue())
        elif fmt == "csv":
            rot = np.array([n.split(".")[-1].startswith("r") for n in self.dof_names], bool)
            values = np.where(rot, np.degrees(self.states), self.states) if len(self.states) else self.states
            head = ["frame"] + (["time (s)"] if time_column else []) + ["weight"]
            head += [f"{n}{' (deg)' if r else ' (m)'}" for n, r in zip(self.dof_names, rot)]
            head += [f"{p}.{a}" for p in self.point_names for a in "xyz"]
            lines = [",".join(head)]
            for k in range(len(self)):
                row = [str(int(self.frames[k]))] + ([f"{self.frames[k] / self.fps:.6f}"] if time_column else [])
                row += [f"{self.weights[k]:.6f}"]
                row += [f"{v:.6f}" for v in values[k]] + [f"{v:.6f}" for v in self.points[k].ravel()]
                lines.append(",".join(row))
            atomic_write_text(path, "\n".join(lines) + "\n")
        elif fmt == "json":
            obj = {
                "meta": self.meta,
                "units": EXPORT_UNITS,
                "frames": self.frames.tolist(),
                "time": time.tolist(),
                "states": self.states.tolist(),
                "points": self.points.tolist(),
                "weights": self.weights.tolist(),
                "evaluations": self.evaluations.tolist(),
                "seconds": self.seconds.tolist(),
                "recovered": self.recovered.tolist(),
                "restarted": self.restarted.tolist(),
                "confidence": [[None if not np.isfinite(v) else float(v) for v in row] for row in self.confidence],
                "diagnostics_columns": ["best", "mean", "std", "beta", "alpha", "evaluations", "seconds"],
                "diagnostics": self.diagnostics.tolist(),
            }
            atomic_write_text(path, json.dumps(obj) + "\n")
        elif fmt == "npz":
            from core.mocap import save_truth_npz

            save_truth_npz(path, self.points, self.point_names, self.fps)
        elif fmt in ("c3d", "trc"):
            from core.mocap.writers import write_c3d, write_trc

            write = write_c3d if fmt == "c3d" else write_trc
            write(path, self.points, self._export_point_names(body), self.fps, self.frames)
        elif fmt == "bvh":
            from core.mocap.writers import write_bvh

            write_bvh(path, body, self.states, self.fps, self.frames)

    def _export_point_names(self, body=None) -> list[str]:
        """The evaluation points' names: the result's, else ``body``'s, else ``point_1 ...``."""
        if self.point_names:
            return self.point_names
        if body is not None and body.n_points == self.points.shape[1]:
            return list(body.point_names)
        return [f"point_{j + 1}" for j in range(self.points.shape[1])]
