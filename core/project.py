"""The project document: which model, volumes, truth and gold poses belong together,
the filter parameters, and the runs made — one JSON file; runs are stored beside it.

Paths in the file are relative to the file's folder (so a project folder can
be moved or shared). Saving is atomic. A project whose files are missing or
broken opens with :class:`core.errors.ProjectFileError` naming what is wrong.

Example ``walk.wombat.json``::

    {"format": "wombat-project", "version": 1,
     "model": "models/subject.xml",            (optional: the default model)
     "volumes": "scenes/walk",                 (scene folder, .h5 or .npz)
     "truth": "scenes/walk/truth.npz",         (optional)
     "gold": {"0": [0.0, ...]},                 (optional: frame -> state)
     "parameters": {"annealing": {"particles": 100, ...}, ...},
     "parameter_sets": {"fast": {"annealing": {...}, ...}},   (optional: named parameter sets)
     "runs": [{"name": "run-001", "file": "runs/run-001.npz", "parameters": {...}}]}
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.errors import ProjectFileError
from core.fileio import atomic_write_text
from core.tracking.params import FilterParams, preset

FORMAT = "wombat-project"
VERSION = 1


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
    parameter_sets: dict = field(default_factory=dict)   # name -> FilterParams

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

    def body(self):
        """The project's body model (the default model when none is named)."""
        from core.model.default import default_body
        from core.model.xml import load_body

        return default_body() if self.model is None else load_body(self.resolve(self.model))

    def gold_states(self) -> dict[int, np.ndarray]:
        return {int(k): np.asarray(v, dtype=float) for k, v in self.gold.items()}

    def set_gold(self, frame: int, state) -> None:
        """Store a gold pose and save the project at once (a crash loses nothing)."""
        self.gold[str(int(frame))] = [float(x) for x in np.asarray(state, dtype=float)]
        self.save()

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

    def new_run_path(self, name: str | None = None) -> tuple[str, Path]:
        runs = self.path.parent / "runs"
        runs.mkdir(exist_ok=True)
        k = len(self.runs) + 1
        name = name or f"run-{k:03d}"
        while (runs / f"{name}.npz").exists() or any(r["name"] == name for r in self.runs):
            k += 1
            name = f"run-{k:03d}"
        return name, runs / f"{name}.npz"

    def add_run(self, name: str, file, params: FilterParams, note: str = "") -> None:
        self.runs = [r for r in self.runs if r["name"] != name]
        self.runs.append({"name": name, "file": self.relative(file), "parameters": params.to_dict(),
                          "created": time.strftime("%Y-%m-%dT%H:%M:%S"), "note": note})
        self.save()

    def to_dict(self) -> dict:
        d = {"format": FORMAT, "version": VERSION, "volumes": self.volumes, "parameters": self.parameters.to_dict(),
             "runs": self.runs}
        if self.model is not None:
            d["model"] = self.model
        if self.truth is not None:
            d["truth"] = self.truth
        if self.gold:
            d["gold"] = self.gold
        if self.parameter_sets:     # only when there are some: files without sets stay as they were
            d["parameter_sets"] = {name: p.to_dict() for name, p in self.parameter_sets.items()}
        return d

    def save(self, path=None) -> None:
        """Write the project atomically (to ``path``, which becomes its file, if given)."""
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
        atomic_write_text(self.path, json.dumps(self.to_dict(), indent=2) + "\n")

    def check(self) -> list[str]:
        """Problems with the files the project names (empty when all is well)."""
        problems = []
        for attr in ("volumes", "model", "truth"):
            p = self.resolve(getattr(self, attr))
            if p is not None and not p.exists():
                problems.append(f"{attr}: {p} does not exist")
        for r in self.runs:
            if not self.resolve(r["file"]).is_file():
                problems.append(f"run {r['name']!r}: {self.resolve(r['file'])} does not exist")
        return problems


def _relative_to(p: Path, folder: Path) -> str:
    import os

    return os.path.relpath(Path(p).resolve(), Path(folder).resolve())


def new_project(path, volumes, model=None, truth=None, parameters: FilterParams | None = None) -> Project:
    """Create and save a project at ``path`` naming existing files."""
    path = Path(path)
    proj = Project(path, volumes="")
    for attr, value in (("volumes", volumes), ("model", model), ("truth", truth)):
        if value is not None:
            if not Path(value).exists():
                raise ProjectFileError(f"{attr} {value} does not exist", path)
            setattr(proj, attr, _relative_to(Path(value), path.parent))
    if truth is None and Path(volumes).is_dir() and (Path(volumes) / "truth.npz").is_file():
        proj.truth = _relative_to(Path(volumes) / "truth.npz", path.parent)
    proj.parameters = parameters or preset("wombat")
    proj.save()
    return proj


def load_project(path) -> Project:
    """Open a project file; :class:`ProjectFileError` on a broken file or broken references."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ProjectFileError(f"cannot read the project ({exc.__class__.__name__}: {exc})", path) from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProjectFileError(f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})", path) from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise ProjectFileError(f"not a wombat project (\"format\" should be {FORMAT!r})", path)
    if d.get("version") != VERSION:
        raise ProjectFileError(f"project version {d.get('version')!r} is not supported (expected {VERSION})", path)
    if not isinstance(d.get("volumes"), str) or not d["volumes"]:
        raise ProjectFileError("\"volumes\" must name the volume sequence (scene folder, .h5 or .npz)", path)
    for key in ("model", "truth"):
        if key in d and not isinstance(d[key], str):
            raise ProjectFileError(f"\"{key}\" must be a path", path)
    try:
        params = FilterParams.from_dict(d.get("parameters", {}))
    except (ValueError, TypeError) as exc:
        raise ProjectFileError(f"parameters: {exc}", path) from None
    gold = d.get("gold", {})
    if not isinstance(gold, dict) or not all(isinstance(v, list) for v in gold.values()):
        raise ProjectFileError("\"gold\" must map frame numbers to state lists", path)
    try:
        gold = {str(int(k)): [float(x) for x in v] for k, v in gold.items()}
    except (TypeError, ValueError):
        raise ProjectFileError("\"gold\" must map frame numbers to lists of numbers", path) from None
    runs = d.get("runs", [])
    if not isinstance(runs, list) or not all(isinstance(r, dict) and "name" in r and "file" in r for r in runs):
        raise ProjectFileError("\"runs\" must be a list of {\"name\", \"file\", ...}", path)
    sets = d.get("parameter_sets", {})
    if not isinstance(sets, dict):
        raise ProjectFileError("\"parameter_sets\" must map names to parameter groups", path)
    parameter_sets = {}
    for name, values in sets.items():
        try:
            parameter_sets[str(name)] = FilterParams.from_dict(values)
        except (ValueError, TypeError) as exc:
            raise ProjectFileError(f"parameter set {name!r}: {exc}", path) from None
    return Project(path, d["volumes"], d.get("model"), d.get("truth"), gold, params, runs, parameter_sets)
