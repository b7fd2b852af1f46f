"""One call from a motion-capture file to points or to evaluation joints."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.errors import MocapFileError
from core.mocap.asfamc import read_amc, read_asf
from core.mocap.bvh import UNITS as BVH_UNITS
from core.mocap.bvh import read_bvh_with_unit
from core.mocap.c3d_reader import read_c3d
from core.mocap.mapping import MarkerMapping, load_marker_mapping, to_eval_joints
from core.mocap.motion import MotionData
from core.mocap.truth import load_truth_npz

#: File suffixes :func:`load_motion` reads.
SUFFIXES = (".bvh", ".amc", ".c3d", ".npz")
#: Length units by name (:func:`parse_unit`): metres per unit.
LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}
#: The frame rate of an AMC file when none is given (it stores none; CMU and HDM05 capture at 120).
AMC_FPS = 120.0


def parse_unit(text) -> float:
    """Metres per unit of a length unit: ``m``, ``cm``, ``mm``, ``in`` or a positive number of metres.

    Raises
    ------
    ValueError
        For anything else (the message lists what is accepted).
    """
    if isinstance(text, str) and text.strip().lower() in LENGTH_UNITS:
        return LENGTH_UNITS[text.strip().lower()]
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = float("nan")
    if not (np.isfinite(value) and 1e-6 <= value <= 1e3):
        raise ValueError(f"unit must be m, cm, mm, in or a number of metres per unit (1e-6 to 1000), got {text!r}")
    return value


def _unit_name(metres: float) -> str:
    for table in (LENGTH_UNITS, BVH_UNITS):
        for name, value in table.items():
            if abs(value - metres) <= 1e-12 * value:
                return name
    return f"{metres:g} m"


def find_asf(amc: str | Path) -> Path:
    """The ASF skeleton of an AMC file, found in the AMC's folder.

    The ``.asf`` whose stem is the longest prefix of the AMC's stem: the same
    stem, else e.g. ``charleston.asf`` for ``charleston1.amc`` or ``HDM_dg.asf``
    for ``HDM_dg_06-03_03_120.amc``; failing that, the only ``.asf`` there is.

    Raises
    ------
    MocapFileError
        When none of the rules finds exactly one file.
    """
    amc = Path(amc)
    try:
        candidates = sorted(p for p in amc.parent.iterdir() if p.suffix.lower() == ".asf")
    except OSError as exc:
        raise MocapFileError(f"cannot list the folder to find its ASF skeleton ({exc.strerror or exc})", amc) from exc
    stem = amc.stem.lower()
    prefixes = [p for p in candidates if stem.startswith(p.stem.lower())]
    if prefixes:
        return max(prefixes, key=lambda p: len(p.stem))
    if len(candidates) == 1:
        return candidates[0]
    found = ", ".join(p.name for p in candidates) or "none"
    raise MocapFileError(
        f"cannot tell which .asf skeleton belongs to this AMC (found: {found}); "
        f"name it like the AMC or pass it explicitly",
        amc,
    )


def read_motion(
    path: str | Path,
    *,
    unit: str | float | None = None,
    asf: str | Path | None = None,
    amc_fps: float | None = None,
) -> tuple[MotionData, dict]:
    """Read a motion-capture file, with the options a file that lacks them needs, and say how.

    Parameters
    ----------
    path : str or Path
        As for :func:`load_motion`.
    unit : str or float, optional
        The length unit of a BVH file (:func:`parse_unit`), which does not store it;
        default: guessed from the skeleton's size (:func:`core.mocap.bvh.guess_unit`).
        Other formats state theirs (ASF ``:units``, C3D ``POINT:UNITS``, truth in metres).
    asf : str or Path, optional
        An AMC's skeleton; default: :func:`find_asf`.
    amc_fps : float, optional
        An AMC's frame rate; default :data:`AMC_FPS`.

    Returns
    -------
    motion : MotionData
    how : dict
        ``format``; ``unit`` (a name, or metres as ``"0.0564 m"``), ``metres_per_unit``
        and ``unit_from`` (``given``, ``guessed`` or ``file``) where known; for an
        AMC ``asf`` (the path used), ``fps`` and ``fps_from`` (``given`` or ``default``).

    Raises
    ------
    MocapFileError
        For an unknown suffix, or anything the reader rejects.
    ValueError
        For an option the file's format does not take, or a bad value.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise MocapFileError(f"unknown kind of file '{path.suffix}'; expected one of {', '.join(SUFFIXES)}", path)
    if unit is not None and suffix != ".bvh":
        raise ValueError(f"unit: only BVH files need one (they do not store it); {path.name} states its own")
    if suffix != ".amc" and (asf is not None or amc_fps is not None):
        raise ValueError(f"asf and amc_fps are for AMC files; {path.name} is not one")
    how: dict = {"format": suffix[1:]}
    if suffix == ".bvh":
        motion, metres, guessed = read_bvh_with_unit(path, None if unit is None else parse_unit(unit))
        how.update(unit=_unit_name(metres), metres_per_unit=metres, unit_from="guessed" if guessed else "given")
    elif suffix == ".amc":
        fps = AMC_FPS if amc_fps is None else float(amc_fps)
        skeleton_path = find_asf(path) if asf is None else Path(asf)
        skeleton = read_asf(skeleton_path)
        motion = read_amc(path, skeleton, fps)
        how.update(
            unit=_unit_name(skeleton.length_unit),
            metres_per_unit=skeleton.length_unit,
            unit_from="file",
            asf=str(skeleton_path.resolve()),
            fps=fps,
            fps_from="default" if amc_fps is None else "given",
        )
    elif suffix == ".c3d":
        motion = read_c3d(path)
        how.update(unit_from="file")
    else:
        motion = load_truth_npz(path)
        how.update(unit="m", metres_per_unit=1.0, unit_from="file")
    return motion, how


def load_motion(
    path: str | Path, *, asf: str | Path | None = None, amc_fps: float = AMC_FPS, unit: str | float | None = None
) -> MotionData:
    """Read any supported motion-capture file, by its suffix.

    Parameters
    ----------
    path : str or Path
        ``.bvh`` (:func:`~core.mocap.bvh.read_bvh`), ``.amc``
        (:func:`~core.mocap.asfamc.read_amc`), ``.c3d``
        (:func:`~core.mocap.c3d_reader.read_c3d`) or a truth ``.npz``
        (:func:`~core.mocap.truth.load_truth_npz`).
    asf : str or Path, optional
        The skeleton of an AMC; default: :func:`find_asf`.
    amc_fps : float
        Frame rate of an AMC, which does not store it.
    unit : str or float, optional
        A BVH file's length unit (:func:`read_motion`); default: guessed.

    Raises
    ------
    MocapFileError
        For an unknown suffix, or anything the reader rejects.
    """
    amc = Path(path).suffix.lower() == ".amc"
    return read_motion(path, unit=unit, asf=asf if amc else None, amc_fps=amc_fps if amc else None)[0]


def read_eval_joints(
    path: str | Path,
    fps: float | None = None,
    *,
    unit: str | float | None = None,
    asf: str | Path | None = None,
    amc_fps: float | None = None,
    markers: str | Path | MarkerMapping | None = None,
) -> tuple[np.ndarray, tuple[str, ...], float, dict]:
    """:func:`load_eval_joints` of a whole file with :func:`read_motion`'s options, and its ``how``.

    With ``markers`` (a marker mapping file, :func:`~core.mocap.mapping.load_marker_mapping`),
    ``how["markers"]`` is the mapping file's absolute path.
    """
    mapping = _mapping(markers)
    motion, how = read_motion(path, unit=unit, asf=asf, amc_fps=amc_fps)
    joints = to_eval_joints(motion, mapping)
    if mapping is not None and mapping.path is not None:
        how["markers"] = str(Path(mapping.path).resolve())
    if fps is not None and fps != joints.fps:
        joints = joints.resample(fps)
    return np.array(joints.positions), joints.names, joints.fps, how


def _mapping(markers: str | Path | MarkerMapping | None) -> MarkerMapping | None:
    if markers is None or isinstance(markers, MarkerMapping):
        return markers
    return load_marker_mapping(markers)


def load_eval_joints(
    path: str | Path,
    fps: float | None = None,
    start: int = 0,
    frames: int | None = None,
    *,
    markers: str | Path | MarkerMapping | None = None,
) -> tuple[np.ndarray, tuple[str, ...], float]:
    """The 15 evaluation joints of a motion-capture file.

    Parameters
    ----------
    path : str or Path
        Any file :func:`load_motion` reads (an AMC with its ASF found by :func:`find_asf`).
    fps : float, optional
        Resample to this rate (:meth:`MotionData.resample`); default: the file's.
    start, frames : int
        First frame and number of frames, counted in the file's own frames
        (before resampling); default: all.
    markers : str, Path or MarkerMapping, optional
        A lab's own marker set: a marker mapping file (TOML,
        :func:`~core.mocap.mapping.load_marker_mapping`) used instead of the built-in sets.

    Returns
    -------
    joints : ndarray, shape (T, 15, 3)
        Metres, z up; NaN where a marker was missing.
    names : tuple of str
        :data:`~core.mocap.mapping.EVAL_JOINTS`.
    fps : float

    Raises
    ------
    MocapFileError
        When the file cannot be read or its skeleton is not one the mapping knows;
        when the marker mapping file is bad or names a marker the file lacks.
    ValueError
        When the frame range lies outside the file or ``fps`` is not positive.
    """
    mapping = _mapping(markers)
    joints = to_eval_joints(load_motion(path).select(start, frames), mapping)
    if fps is not None and fps != joints.fps:
        joints = joints.resample(fps)
    return np.array(joints.positions), joints.names, joints.fps
