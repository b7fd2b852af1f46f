"""The project document: which model, volumes, truth and gold poses belong together,
the filter parameters, and the runs made — one JSON file; runs are stored beside it.

Paths in the file are relative to the file's folder (so a project folder can
be moved or shared). Saving is atomic; a project file that is a symbolic link
is written through the link (its target is replaced, the link kept). A project
whose file is broken opens with :class:`core.errors.ProjectFileError` naming
the field and what was expected: every field is checked on load, with its type.

Example ``walk.wombat.json``::

    {"format": "wombat-project", "version": 1,
     "model": "models/subject.xml",            (optional: the default model)
     "volumes": "scenes/walk",                 (scene folder, .h5 or .npz)
     "truth": "scenes/walk/truth.npz",         (optional)
     "gold": {"0": [0.0, ...]},                 (optional: frame -> state)
     "parameters": {"annealing": {"particles": 100, ...}, ...},
     "parameter_sets": {"fast": {"annealing": {...}, ...}},   (optional: named parameter sets)
     "runs": [{"name": "run-001", "file": "runs/run-001.npz", "parameters": {...},
               "status": "finished", "frames": [0, null], "created": "...", "note": ""}]}

**Runs.** A run is registered when it starts (:meth:`Project.start_run`,
``"status": "running"``) and marked when it ends (:meth:`Project.end_run`:
``"finished"``, or ``"stopped"`` when it ended before its last frame), so a
run whose process was killed is still known to the project and ``wombat track
PROJECT --resume`` continues it. Entries written before runs had a status are
finished runs. Run names are plain names (no folders, no ``..``); a run's file
is written only when it lies inside the project's folder (:meth:`Project.writable_run_file`):
entries may point elsewhere (a project saved to another folder keeps reading
the runs of the old one), but such runs are read, never written.

**Limits.** The file is read only if it is a regular file (not a FIFO, device
or folder) of at most :func:`core.fileio.max_file_bytes` bytes; JSON nested
deeper than :data:`MAX_DEPTH` is refused.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.errors import ProjectFileError
from core.fileio import atomic_write_text, read_regular_bytes
from core.tracking.params import FilterParams, preset

FORMAT = "wombat-project"
VERSION = 1

#: How deep a project file's JSON may nest (the deepest wombat writes is 5: runs, entry, parameters, group,
#: partitions); deeper files are refused before anything else is looked at.
MAX_DEPTH = 32

#: The states of a run's entry: registered as it starts, ended early (cancelled, interrupted, failed), done.
RUN_STATUSES = ("running", "stopped", "finished")

#: The longest run name accepted (it becomes a file name).
MAX_RUN_NAME = 120

#: The top-level keys this version reads; others are kept as they are and written back.
_KNOWN = {"format", "version", "volumes", "model", "truth", "gold", "parameters", "parameter_sets", "runs"}


def check_run_name(name, new: bool = True) -> str:
    """``name`` if it can name a run (a file ``runs/<name>.npz``), else ``ValueError`` saying why.

    A run name is a plain, non-empty name: no path separators, not ``.`` or ``..``, no control
    characters, at most :data:`MAX_RUN_NAME` characters. A ``new`` run's name also does not
    start with a dot (a hidden file) nor start or end with spaces; names already in a project
    file are not held to those two.
    """
    if not isinstance(name, str):
        raise ValueError(f"a run name must be text, got {type(name).__name__}")
    if not name.strip():
        raise ValueError("a run name must not be empty")
    if "/" in name or "\\" in name:
        raise ValueError(
            f"run name {name!r} must not contain a path separator (runs are stored in the project's runs/ folder)"
        )
    if name in (".", ".."):
        raise ValueError(f"run name {name!r} names a folder, not a run")
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        raise ValueError(f"run name {name!r} must not contain control characters")
    if len(name) > MAX_RUN_NAME:
        raise ValueError(f"run name {name[:20]!r}... is {len(name)} characters long, at most {MAX_RUN_NAME}")
    if new and name.startswith("."):
        raise ValueError(f"run name {name!r} must not start with a dot")
    if new and name != name.strip():
        raise ValueError(f"run name {name!r} must not start or end with spaces")
    return name


def run_status(entry: dict) -> str:
    """A runs entry's status; entries written before runs had one are ``"finished"``."""
    return entry.get("status", "finished")


@dataclass
class Project:
    """A project, bound to its file ``path``; relative paths resolve against ``path.parent``."""

    path: Path
    volumes: str
    model: str | None = None
    truth: str | None = None
    gold: dict = field(default_factory=dict)
    parameters: FilterParams = field(default_factory=FilterParams)
    runs: list = field(default_factory=list)
    parameter_sets: dict = field(default_factory=dict)  # name -> FilterParams
    extra: dict = field(default_factory=dict)  # top-level keys of a newer version, written back

    def resolve(self, rel: str | None) -> Path | None:
        if rel is None:
            return None
        p = Path(rel)
        return p if p.is_absolute() else (self.path.parent / p)

    def relative(self, p) -> str:
        p = Path(p).resolve()
        try:
            return str(p.relative_to(self.path.parent.resolve()))
        except ValueError:
            return str(p)

    @property
    def folder(self) -> Path:
        """The project's folder (that of its file as named, a link's own folder for a linked file)."""
        return self.path.parent

    def inside(self, p) -> bool:
        """Whether the path ``p`` (as given: absolute, or relative to the working folder, like the paths
        :meth:`resolve` returns; symbolic links and ``..`` resolved) lies inside the project's folder."""
        root = os.path.realpath(self.folder)
        target = os.path.realpath(p)
        try:
            return os.path.commonpath([root, target]) == root
        except ValueError:  # different drives
            return False

    def body(self):
        """The project's body model (the default model when none is named)."""
        from core.model.default import default_body
        from core.model.xml import load_body

        return default_body() if self.model is None else load_body(self.resolve(self.model))

    # -- gold poses --------------------------------------------------------------------
    def gold_states(self) -> dict[int, np.ndarray]:
        return {int(k): np.asarray(v, dtype=float) for k, v in self.gold.items()}

    def check_gold(self, n_frames: int) -> None:
        """Refuse (:class:`ProjectFileError`) gold poses at frames the volume sequence of ``n_frames`` lacks."""
        beyond = sorted(k for k in self.gold_states() if k >= int(n_frames))
        if beyond:
            frames = ", ".join(str(k) for k in beyond[:5]) + (", ..." if len(beyond) > 5 else "")
            raise ProjectFileError(
                f"gold pose at frame {frames}: the volume sequence has {int(n_frames)} frames "
                f"(0 to {int(n_frames) - 1}); the gold poses belong to other volumes",
                self.path,
            )

    def set_gold(self, frame: int, state) -> None:
        """Store the gold pose of ``frame`` and write it to the file at once (a crash loses nothing).

        Only the file's ``"gold"`` entry changes (:meth:`write_gold`): other changes made to this
        copy and not yet saved stay unsaved, and the rest of the file stays as it is.
        """
        if int(frame) < 0:
            raise ValueError(f"a gold pose needs a frame >= 0, got {frame}")
        values = [float(x) for x in np.asarray(state, dtype=float).ravel()]
        if not values or not all(math.isfinite(x) for x in values):
            raise ValueError("a gold pose must be a non-empty list of finite numbers")
        self.write_gold(int(frame), values)

    def delete_gold(self, frame: int) -> bool:
        """Remove the gold pose of ``frame`` from this copy and the file (as :meth:`set_gold` writes);
        ``False`` if it has none."""
        if str(int(frame)) not in self.gold:
            return False
        self.write_gold(int(frame), None)
        return True

    def write_gold(self, frame: int, values: list[float] | None) -> None:
        """Set (``values``) or remove (``None``) one gold pose in the file on disk, then in this copy.

        The file is read again and only its ``"gold"`` entry is changed (the other gold poses
        there are kept), then written atomically, through a symbolic link as :meth:`save` does.
        :class:`ProjectFileError` naming the file, with nothing changed, when the file cannot be
        read as a project, names other volumes or another model than this copy (an unsaved model
        change: the gold pose would not fit the file's model), or cannot be written.
        """
        key = str(int(frame))
        what = "store" if values is not None else "delete"
        try:
            disk = load_project(self.path)
            raw = json.loads(read_regular_bytes(self.path, ProjectFileError, "project file").decode("utf-8-sig"))
        except ProjectFileError as exc:
            raise ProjectFileError(
                f"cannot {what} the gold pose of frame {key}: the file on disk cannot be read as a project "
                f"({exc}); save the project to write it again",
                self.path,
            ) from None
        for attr in ("volumes", "model"):
            ours, theirs = getattr(self, attr), getattr(disk, attr)
            same = (ours is None) == (theirs is None) and (
                ours is None or Path(os.path.abspath(self.resolve(ours))) == Path(os.path.abspath(disk.resolve(theirs)))
            )
            if not same:
                raise ProjectFileError(
                    f"cannot {what} the gold pose of frame {key}: the file names {attr} {theirs or '(default)'}, "
                    f"this project {ours or '(default)'} (not saved yet); save the project first",
                    self.path,
                )
        gold = dict(disk.gold)
        if values is None:
            gold.pop(key, None)
        else:
            gold[key] = values
        gold = {k: gold[k] for k in sorted(gold, key=int)}
        if gold:
            raw["gold"] = gold
        else:
            raw.pop("gold", None)
        target = Path(os.path.realpath(self.path)) if os.path.islink(self.path) else self.path
        try:
            atomic_write_text(target, json.dumps(raw, indent=2) + "\n")
        except OSError as exc:
            raise ProjectFileError(f"cannot write the project ({exc.strerror or exc})", self.path) from None
        if values is None:
            self.gold.pop(key, None)
        else:
            self.gold[key] = values

    # -- parameter sets ------------------------------------------------------------------
    def set_parameter_set(self, name: str, params: FilterParams) -> None:
        """Store ``params`` as the named parameter set ``name`` (replacing one of that name); saved at once."""
        name = str(name).strip()
        if not name:
            raise ValueError("a parameter set needs a name")
        if not isinstance(params, FilterParams):
            raise TypeError(f"a parameter set holds FilterParams, got {type(params).__name__}")
        self.parameter_sets[name] = params
        self.save()

    def delete_parameter_set(self, name: str) -> bool:
        """Remove the named parameter set (saved at once); ``False`` if there is none of that name."""
        if name not in self.parameter_sets:
            return False
        del self.parameter_sets[name]
        self.save()
        return True

    # -- runs ----------------------------------------------------------------------------
    def run_entry(self, name: str) -> dict | None:
        """The runs entry named ``name`` (``None`` if there is none)."""
        return next((r for r in self.runs if r["name"] == name), None)

    def unfinished_runs(self) -> list[dict]:
        """Runs entries not marked finished (running when their process died, or stopped), oldest first."""
        return [r for r in self.runs if run_status(r) != "finished"]

    def runs_folder(self) -> Path:
        """The project's ``runs/`` folder, created if needed; it must lie inside the project's folder."""
        runs = self.folder / "runs"
        if os.path.lexists(runs) and not runs.is_dir():
            raise ProjectFileError(f"{runs} is not a folder: the project keeps its runs there", self.path)
        try:
            runs.mkdir(exist_ok=True)
        except OSError as exc:
            raise ProjectFileError(f"cannot create the runs folder {runs} ({exc.strerror or exc})", self.path) from None
        if not self.inside(runs):
            raise ProjectFileError(
                f"the runs folder {runs} leads to {os.path.realpath(runs)}, outside the "
                f"project's folder: runs are written only inside it",
                self.path,
            )
        return runs

    def new_run_path(self, name: str | None = None) -> tuple[str, Path]:
        """A name and file for a new run: ``name`` (checked, and refused when taken) or the next free ``run-NNN``."""
        if name is not None:
            check_run_name(name)
        runs = self.runs_folder()
        if name is not None:
            entry = self.run_entry(name)
            if entry is not None:
                raise ValueError(
                    f"{self.path}: a run named {name!r} exists already ({run_status(entry)}); "
                    "give another name" + ("" if run_status(entry) == "finished" else ", or resume it")
                )
            if os.path.lexists(runs / f"{name}.npz"):
                raise ValueError(
                    f"{runs / f'{name}.npz'} exists already (not a run of the project): give the "
                    "run another name, or move that file away"
                )
            return name, runs / f"{name}.npz"
        k = len(self.runs) + 1
        name = f"run-{k:03d}"
        while os.path.lexists(runs / f"{name}.npz") or self.run_entry(name) is not None:
            k += 1
            name = f"run-{k:03d}"
        return name, runs / f"{name}.npz"

    def writable_run_file(self, entry: dict) -> Path:
        """The file of runs ``entry`` if wombat may write it (it lies inside the project's folder), else
        :class:`ProjectFileError` (e.g. ``"file": "../elsewhere/x.npz"``: such runs are read, never written)."""
        p = self.resolve(entry["file"])
        if not self.inside(p):
            raise ProjectFileError(
                f"run {entry['name']!r}: its file {entry['file']} lies outside the project's "
                f"folder ({os.path.realpath(p)}); wombat writes runs only inside "
                f"{self.folder}, so it does not continue this one",
                self.path,
            )
        return p

    def start_run(
        self,
        name: str,
        file,
        params: FilterParams,
        start: int = 0,
        stop: int | None = None,
        init: str | None = None,
        adapt: str | None = None,
        note: str = "",
    ) -> dict:
        """Register a run as it starts (``"status": "running"``) and save the project at once.

        If the process dies, the project still knows the run (its name, file, parameters and
        frame range), and ``wombat track PROJECT --resume`` continues it. A registered entry of
        the same name is replaced (a resumed run keeps its ``created`` time).
        """
        check_run_name(name, new=self.run_entry(name) is None)
        if not self.inside(file):
            raise ProjectFileError(f"run {name!r}: its file {file} lies outside the project's folder", self.path)
        old = self.run_entry(name)
        entry = {
            "name": name,
            "file": self.relative(file),
            "parameters": params.to_dict(),
            "created": (old or {}).get("created") or time.strftime("%Y-%m-%dT%H:%M:%S"),
            "status": "running",
            "frames": [int(start), None if stop is None else int(stop)],
            "note": note or (old or {}).get("note", ""),
        }
        if init is not None:
            entry["init"] = init
        if adapt is not None:
            entry["adapt"] = adapt
        self.runs = [r for r in self.runs if r["name"] != name] + [entry]
        self.save()
        return entry

    def end_run(self, name: str, status: str = "finished", note: str | None = None, **info) -> dict:
        """Mark the registered run ``name`` as ended (``"finished"`` or ``"stopped"``) and save the project.

        ``info`` adds fields to the entry (e.g. ``tracked``: the frames its file holds).
        """
        if status not in RUN_STATUSES:
            raise ValueError(f"run status must be one of {', '.join(RUN_STATUSES)}, got {status!r}")
        entry = self.run_entry(name)
        if entry is None:
            raise ValueError(f"{self.path}: no run named {name!r}")
        entry["status"] = status
        if note is not None:
            entry["note"] = note
        entry.update(info)
        self.save()
        return entry

    def remove_run(self, name: str) -> bool:
        """Forget the runs entry ``name`` (its file is left alone); saved at once. ``False`` if there is none."""
        if self.run_entry(name) is None:
            return False
        self.runs = [r for r in self.runs if r["name"] != name]
        self.save()
        return True

    def add_run(self, name: str, file, params: FilterParams, note: str = "") -> None:
        """Record a finished run (a registered entry of that name is marked finished, keeping its fields)."""
        old = self.run_entry(name) or {}
        entry = {
            **old,
            "name": name,
            "file": self.relative(file),
            "parameters": params.to_dict(),
            "created": old.get("created") or time.strftime("%Y-%m-%dT%H:%M:%S"),
            "note": note,
            "status": "finished",
        }
        self.runs = [r for r in self.runs if r["name"] != name] + [entry]
        self.save()

    def reload(self) -> "Project":
        """Read the file again (what other programs saved since it was opened replaces this copy)."""
        fresh = load_project(self.path)
        self.__dict__.update(fresh.__dict__)
        return self

    # -- the file --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        d = {
            **self.extra,
            "format": FORMAT,
            "version": VERSION,
            "volumes": self.volumes,
            "parameters": self.parameters.to_dict(),
            "runs": self.runs,
        }
        if self.model is not None:
            d["model"] = self.model
        if self.truth is not None:
            d["truth"] = self.truth
        if self.gold:
            d["gold"] = self.gold
        if self.parameter_sets:  # only when there are some: files without sets stay as they were
            d["parameter_sets"] = {name: p.to_dict() for name, p in self.parameter_sets.items()}
        return d

    def save(self, path=None) -> None:
        """Write the project atomically (to ``path``, which becomes its file, if given).

        A file that is a symbolic link is written through it: the link's target is
        replaced atomically and the link stays. :class:`ProjectFileError` when the
        file cannot be written (a folder in its place, a missing or read-only folder).
        """
        if path is not None:
            new = Path(path)
            # keep references valid when saving elsewhere
            for attr in ("volumes", "model", "truth"):
                v = getattr(self, attr)
                if v is not None and not Path(v).is_absolute():
                    setattr(self, attr, _relative_to(self.resolve(v), new.parent))
            for r in self.runs:
                if not Path(r["file"]).is_absolute():
                    r["file"] = _relative_to(self.resolve(r["file"]), new.parent)
            self.path = new
        target = Path(os.path.realpath(self.path)) if os.path.islink(self.path) else self.path
        if target.is_dir():
            raise ProjectFileError("is a folder, expected a project file to write", self.path)
        text = json.dumps(self.to_dict(), indent=2) + "\n"
        try:
            atomic_write_text(target, text)
        except OSError as exc:
            raise ProjectFileError(f"cannot write the project ({exc.strerror or exc})", self.path) from None

    def check(self) -> list[str]:
        """Problems with the files the project names (empty when all is well)."""
        problems = []
        for attr in ("volumes", "model", "truth"):
            p = self.resolve(getattr(self, attr))
            if p is not None and not _exists(p):
                problems.append(f"{attr}: {p} does not exist")
        for r in self.runs:
            p = self.resolve(r["file"])
            if not _exists(p, file=True):
                state = "" if run_status(r) == "finished" else f" (a {run_status(r)} run: no frame saved yet?)"
                problems.append(f"run {r['name']!r}: {p} does not exist{state}")
        return problems


def _exists(p: Path, file: bool = False) -> bool:
    try:
        return p.is_file() if file else p.exists()
    except (OSError, ValueError):  # a name too long for the system, ...
        return False


def _relative_to(p: Path, folder: Path) -> str:
    return os.path.relpath(Path(p).resolve(), Path(folder).resolve())


def find_project_file(path) -> Path:
    """``path`` if it is not a folder; a folder holding exactly one ``*.wombat.json``: that file.

    :class:`ProjectFileError` for a folder with none or several (naming them).
    """
    path = Path(path)
    if not path.is_dir():
        return path
    found = sorted(p for p in path.glob("*.wombat.json") if p.is_file())
    if len(found) == 1:
        return found[0]
    if not found:
        raise ProjectFileError("is a folder without a project file (*.wombat.json) in it; name the project file", path)
    names = ", ".join(p.name for p in found)
    raise ProjectFileError(f"is a folder with {len(found)} project files ({names}); name the one to open", path)


def new_project(path, volumes, model=None, truth=None, parameters: FilterParams | None = None) -> Project:
    """Create and save a project at ``path`` naming existing files (the folder of ``path`` is created)."""
    path = Path(path)
    if path.is_dir():
        raise ProjectFileError(
            f"is a folder, expected the project file to write (e.g. {path / 'study.wombat.json'})", path
        )
    for attr, value in (("volumes", volumes), ("model", model), ("truth", truth)):
        if value is not None and not Path(value).exists():
            raise ProjectFileError(f"{attr} {value} does not exist", path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ProjectFileError(f"cannot create the folder {path.parent} ({exc.strerror or exc})", path) from None
    proj = Project(path, volumes="")
    for attr, value in (("volumes", volumes), ("model", model), ("truth", truth)):
        if value is not None:
            setattr(proj, attr, _relative_to(Path(value), path.parent))
    if truth is None and Path(volumes).is_dir() and (Path(volumes) / "truth.npz").is_file():
        proj.truth = _relative_to(Path(volumes) / "truth.npz", path.parent)
    proj.parameters = parameters or preset("wombat")
    proj.save()
    return proj


# -- reading and checking -----------------------------------------------------------------


def _too_deep(obj, limit: int) -> bool:
    """Whether ``obj`` (parsed JSON) nests containers deeper than ``limit`` (iteratively: no recursion)."""
    stack = [(obj, 1)]
    while stack:
        o, d = stack.pop()
        if isinstance(o, (dict, list)):
            if d > limit:
                return True
            stack.extend((v, d + 1) for v in (o.values() if isinstance(o, dict) else o))
    return False


def _path_field(d: dict, key: str, path, required: bool = False) -> str | None:
    v = d.get(key)
    if v is None and not required:
        return None
    what = "the volume sequence (scene folder, .h5 or .npz)" if key == "volumes" else "a file"
    if not isinstance(v, str) or not v.strip():
        raise ProjectFileError(f'"{key}" must be a path naming {what}, got {_show(v)}', path)
    if "\x00" in v:
        raise ProjectFileError(f'"{key}" must be a path, it holds a NUL character', path)
    return v


def _show(v) -> str:
    """A short text of a (parsed JSON) value for a message."""
    if isinstance(v, (dict, list)) and len(v) > 8:
        return f"a {'list' if isinstance(v, list) else 'mapping'} of {len(v)} items"
    try:
        text = json.dumps(v)
    except (TypeError, ValueError, RecursionError):
        text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _gold(d: dict, path) -> dict:
    gold = d.get("gold", {})
    if gold is None:
        return {}
    if not isinstance(gold, dict):
        raise ProjectFileError(f'"gold" must map frame numbers to state lists, got {_show(gold)}', path)
    out = {}
    for k, v in gold.items():
        if not (k.isascii() and k.isdigit()):
            raise ProjectFileError(f'gold: {k!r} is not a frame number (a whole number >= 0, e.g. "12")', path)
        frame = str(int(k))
        if frame in out:
            raise ProjectFileError(f"gold: frame {frame} is given twice", path)
        if not isinstance(v, list) or not v:
            raise ProjectFileError(
                f"gold: frame {frame} must be a non-empty list of numbers (the state), got {_show(v)}", path
            )
        bad = next((x for x in v if not _number(x) or not math.isfinite(float(x))), _OK)
        if bad is not _OK:
            raise ProjectFileError(f"gold: frame {frame} must be a list of finite numbers, it holds {_show(bad)}", path)
        out[frame] = [float(x) for x in v]
    return out


_OK = object()


def _params(values, path, where: str) -> FilterParams:
    if not isinstance(values, dict):
        raise ProjectFileError(f"{where} must map parameter groups to values, got {_show(values)}", path)
    try:
        return FilterParams.from_dict(values)
    except (ValueError, TypeError, KeyError, AttributeError, ArithmeticError) as exc:
        raise ProjectFileError(f"{where}: {exc}", path) from None


def _runs(d: dict, path) -> list:
    runs = d.get("runs", [])
    if runs is None:
        return []
    if not isinstance(runs, list):
        raise ProjectFileError(f'"runs" must be a list of {{"name", "file", ...}}, got {_show(runs)}', path)
    seen = set()
    for i, r in enumerate(runs):
        where = f"runs[{i}]"
        if not isinstance(r, dict):
            raise ProjectFileError(f'{where} must be an object {{"name", "file", ...}}, got {_show(r)}', path)
        for key in ("name", "file"):
            if key not in r:
                raise ProjectFileError(
                    f'{where} has no "{key}": "runs" must be a list of {{"name", "file", ...}}', path
                )
        try:
            check_run_name(r["name"], new=False)
        except ValueError as exc:
            raise ProjectFileError(f"{where}: {exc}", path) from None
        where = f"run {r['name']!r}"
        if r["name"] in seen:
            raise ProjectFileError(f"{where} is listed twice", path)
        seen.add(r["name"])
        f = r["file"]
        if not isinstance(f, str) or not f.strip() or "\x00" in f:
            raise ProjectFileError(f'{where}: "file" must be the path of its result (.npz), got {_show(f)}', path)
        if "parameters" in r and not isinstance(r["parameters"], dict):
            raise ProjectFileError(
                f'{where}: "parameters" must map parameter groups to values, got {_show(r["parameters"])}', path
            )
        if "status" in r and r["status"] not in RUN_STATUSES:
            raise ProjectFileError(
                f'{where}: "status" must be one of {", ".join(RUN_STATUSES)}, got {_show(r["status"])}', path
            )
        if "frames" in r:
            fr = r["frames"]
            ok = (
                isinstance(fr, list)
                and len(fr) == 2
                and isinstance(fr[0], int)
                and not isinstance(fr[0], bool)
                and fr[0] >= 0
                and (fr[1] is None or (isinstance(fr[1], int) and not isinstance(fr[1], bool) and fr[1] > fr[0]))
            )
            if not ok:
                raise ProjectFileError(
                    f'{where}: "frames" must be [first, stop] (whole numbers, stop after '
                    f"first, or null for the end), got {_show(fr)}",
                    path,
                )
        for key in ("created", "note", "init", "adapt"):
            if key in r and not isinstance(r[key], str):
                raise ProjectFileError(f'{where}: "{key}" must be text, got {_show(r[key])}', path)
    return runs


def load_project(path) -> Project:
    """Open a project file; :class:`ProjectFileError` on a broken file, naming the field and what was expected.

    Only the file is read here: the files it names are checked by :meth:`Project.check`
    and when they are used; gold poses are checked against the sequence's length where
    they are used (:meth:`Project.check_gold`).
    """
    path = Path(path)
    data = read_regular_bytes(path, ProjectFileError, "project file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ProjectFileError(
            f"cannot read the project (not UTF-8 text: {exc.reason} at byte {exc.start})", path
        ) from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProjectFileError(f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})", path) from None
    except RecursionError:
        raise ProjectFileError(f"not a wombat project: the JSON nests deeper than {MAX_DEPTH} levels", path) from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise ProjectFileError(f"not valid JSON ({exc})", path) from None
    if _too_deep(d, MAX_DEPTH):
        raise ProjectFileError(f"not a wombat project: the JSON nests deeper than {MAX_DEPTH} levels", path)
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise ProjectFileError(f'not a wombat project ("format" should be {FORMAT!r})', path)
    version = d.get("version")
    if type(version) is not int or version != VERSION:
        raise ProjectFileError(f"project version {_show(version)} is not supported (expected {VERSION})", path)
    volumes = _path_field(d, "volumes", path, required=True)
    model = _path_field(d, "model", path)
    truth = _path_field(d, "truth", path)
    params = _params(d.get("parameters", {}), path, "parameters")
    gold = _gold(d, path)
    runs = _runs(d, path)
    sets = d.get("parameter_sets", {})
    if sets is None:
        sets = {}
    if not isinstance(sets, dict):
        raise ProjectFileError(f'"parameter_sets" must map names to parameter groups, got {_show(sets)}', path)
    parameter_sets = {}
    for name, values in sets.items():
        if not name.strip():
            raise ProjectFileError("parameter_sets: a parameter set needs a name", path)
        parameter_sets[name] = _params(values, path, f"parameter set {name!r}")
    extra = {k: v for k, v in d.items() if k not in _KNOWN}
    return Project(path, volumes, model, truth, gold, params, runs, parameter_sets, extra)
