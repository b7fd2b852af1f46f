"""One call from a motion-capture file to points or to evaluation joints."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.errors import MocapFileError
from core.mocap.asfamc import read_amc, read_asf
from core.mocap.bvh import read_bvh
from core.mocap.c3d_reader import read_c3d
from core.mocap.mapping import to_eval_joints
from core.mocap.motion import MotionData
from core.mocap.truth import load_truth_npz

#: File suffixes :func:`load_motion` reads.
SUFFIXES = (".bvh", ".amc", ".c3d", ".npz")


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


def load_motion(path: str | Path, *, asf: str | Path | None = None, amc_fps: float = 120.0) -> MotionData:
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

    Raises
    ------
    MocapFileError
        For an unknown suffix, or anything the reader rejects.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        return read_bvh(path)
    if suffix == ".amc":
        return read_amc(path, read_asf(find_asf(path) if asf is None else asf), amc_fps)
    if suffix == ".c3d":
        return read_c3d(path)
    if suffix == ".npz":
        return load_truth_npz(path)
    raise MocapFileError(f"unknown kind of file '{path.suffix}'; expected one of {', '.join(SUFFIXES)}", path)


def load_eval_joints(
    path: str | Path, fps: float | None = None, start: int = 0, frames: int | None = None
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
        When the file cannot be read or its skeleton is not one the mapping knows.
    ValueError
        When the frame range lies outside the file or ``fps`` is not positive.
    """
    joints = to_eval_joints(load_motion(path).select(start, frames))
    if fps is not None and fps != joints.fps:
        joints = joints.resample(fps)
    return np.array(joints.positions), joints.names, joints.fps
