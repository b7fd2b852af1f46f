"""C3D marker files -> marker positions.

Parsing is left to the ``c3d`` library; this module checks what it finds and
turns every failure into :class:`~core.errors.MocapFileError`.

Conventions:

* **Units** from ``POINT:UNITS`` (``mm``, ``cm`` or ``m``; ``mm``, the C3D
  default, when the parameter is missing); positions come out in metres.
* **Axes**: the lab frame of the file is kept as it is.  C3D labs are z up and
  right-handed, and so is wombat's world; checked on HDM05, whose markers are z
  up with the subject's left, up and forward axes right-handed, and whose AMC
  skeleton (mapped with :data:`~core.mocap._common.Y_UP_TO_Z_UP`) lands on these
  markers: C3D ``(X, Y, Z) = AMC (Z, X, Y)``, the root 2 cm from the centre of
  the waist markers, the left knee 6 cm from ``LKNE``.  (The mapping
  ``C3D (X, Y, Z) = AMC (X, Z, Y)`` that the data README suggests also brings the
  root near the waist markers, 8 cm, as the take walks roughly along ``X = Y``;
  but it is a mirror image, and puts the AMC's left knee 32 cm from ``LKNE``.)
* **Gaps**: a marker whose residual is negative (not seen), or whose
  coordinates are all exactly zero, or not finite, is NaN in that frame.
* **Limits**: the frame rate from 0.1 to 100 000, markers within 1 km of the
  origin (a farther one is refused, naming its frame and label), and the
  frames within the memory cap (``WOMBAT_MAX_MOTION_MB``), checked before they
  are read.
* **Names**: labels with surrounding blanks and any subject prefix (``"dg:"``,
  ``"Daniel:"``, Nexus's ``"Subject:"``: everything up to the last colon)
  removed.  A label that is empty, missing or used twice after that becomes
  ``"<label or point>_<index>"``.
* **Modelled outputs are not markers**: the points a modelling step (Vicon's
  Plug-in Gait) stored beside the markers and listed in ``POINT:ANGLES``,
  ``FORCES``, ``MOMENTS``, ``POWERS``, ``SCALARS`` or ``REACTIONS`` (angles in
  degrees, moments in N·mm, ...) are left out.  Modelled joint centres
  (``LHJC`` ...) are points like the markers, and kept.
"""

from __future__ import annotations

import io
import math
import warnings
from collections import Counter
from contextlib import contextmanager
from pathlib import Path

import c3d
import numpy as np

from core.errors import MocapFileError
from core.fileio import read_regular_bytes
from core.mocap._common import MAX_FRAME_TIME, MAX_POSITION, MIN_FRAME_TIME, check_motion_size
from core.mocap.motion import MotionData

#: ``POINT:UNITS`` value -> metres per unit.
UNITS = {"mm": 0.001, "cm": 0.01, "m": 1.0}
#: ``POINT`` parameters that list the labels of modelled outputs, which are not positions (module docstring).
NOT_MARKERS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")


def _label(label: str) -> str:
    """A label without surrounding blanks and subject prefix."""
    return label.strip().rsplit(":", 1)[-1].strip()


def _marker_names(labels: list[str], count: int) -> tuple[str, ...]:
    """Stripped, prefix-free, unique names for ``count`` markers (module docstring)."""
    names = [_label(label) for label in labels[:count]]
    names += [""] * (count - len(names))
    uses = Counter(names)
    return tuple(n if n and uses[n] == 1 else f"{n or 'point'}_{i}" for i, n in enumerate(names))


@contextmanager
def _library_errors(path: Path):
    """Turn whatever the ``c3d`` library raises on bad bytes into :class:`MocapFileError`.

    The library does not validate its input: struct, index, value, assertion and
    even unbound-local errors come out of it, hence the broad ``except``.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # it warns about missing parameters and early ends
        try:
            yield
        except MocapFileError:
            raise
        except Exception as exc:
            raise MocapFileError(f"not a valid C3D file ({type(exc).__name__}: {exc})", path) from exc


def _read(path: Path) -> tuple[np.ndarray, list[str], str | None, float, int, set[str]]:
    """Raw points ``(T, N, 4)`` (x, y, z, residual), labels, ``POINT:UNITS``, frame rate, number of points,
    and the labels (prefix-free) that :data:`NOT_MARKERS` lists.

    Raises
    ------
    MocapFileError
        When the file cannot be read, the ``c3d`` library cannot parse it, or it
        holds fewer frames than it promises.
    """
    data = read_regular_bytes(path, MocapFileError, "C3D file")
    with _library_errors(path):
        reader = c3d.Reader(io.BytesIO(data))
        n_points, n_frames = int(reader.point_used), int(reader.frame_count)
        rate = float(reader.header.frame_rate)
        units = reader.get("POINT:UNITS")
        units = None if units is None else units.string_value
        labels = [str(label) for label in reader.point_labels] if reader.get("POINT:LABELS") is not None else []
        modelled = set()
        for name in NOT_MARKERS:
            listed = reader.get(f"POINT:{name}")
            if listed is not None and listed.bytes_per_element == -1 and listed.bytes:  # a list of labels
                modelled.update(_label(str(label)) for label in np.ravel(listed.string_array))
        modelled.discard("")
        word = 4 if reader.point_scale < 0 else 2  # float or int16 data, points and analog alike
        frame_bytes = word * (4 * n_points + max(int(reader.analog_used) * int(reader.analog_per_frame), 0))
        available = len(data) - (reader.header.data_block - 1) * 512
    if n_points < 1 or n_frames < 1:
        raise MocapFileError(f"no marker data ({n_points} markers, {n_frames} frames)", path)
    if n_frames * frame_bytes > available:  # checked first: a damaged count must not make the reader loop
        raise MocapFileError(
            f"truncated: {n_frames} frames of {n_points} markers need {n_frames * frame_bytes} "
            f"bytes of data, the file has {max(available, 0)}",
            path,
        )
    check_motion_size(n_frames, n_points, path, values_per_frame=4 * n_points)
    raw = np.empty((n_frames, n_points, 4))
    held = 0
    with _library_errors(path):
        for _, points, _ in reader.read_frames(copy=False):
            if held == n_frames:
                raise MocapFileError(f"the file holds more frames than the {n_frames} its header promises", path)
            raw[held] = points[:, :4]
            held += 1
    if held != n_frames:
        raise MocapFileError(f"truncated: the header promises {n_frames} frames, the file holds {held}", path)
    return raw, labels, units, rate, n_points, modelled


def read_c3d(path: str | Path) -> MotionData:
    """Read the markers of a C3D file (module docstring: conventions).

    Parameters
    ----------
    path : str or Path
        The ``.c3d`` file.

    Returns
    -------
    MotionData
        ``kind="markers"``, ``parents=None``; metres, z up, NaN where a marker
        was not seen; fps from the header.

    Raises
    ------
    MocapFileError
        For any file that cannot be read as C3D (missing, not a regular file or
        over the size limit, not C3D, truncated, unknown units, no markers, a
        frame rate outside 0.1 to 100 000, a marker more than 1 km from the
        origin, a motion over the memory cap); the message names the file and
        the problem.
    """
    path = Path(path)
    raw, labels, units, rate, n_points, modelled = _read(path)
    if modelled:
        labels = labels + [""] * (n_points - len(labels))
        keep = [i for i in range(n_points) if _label(labels[i]) not in modelled]
        if not keep:
            raise MocapFileError(f"no marker data: all {n_points} points are modelled outputs", path)
        raw, labels, n_points = raw[:, keep], [labels[i] for i in keep], len(keep)
    unit_name = "mm" if units is None else units.strip().lower()
    if unit_name not in UNITS:
        raise MocapFileError(f"POINT:UNITS is {units!r}; expected one of {', '.join(UNITS)}", path)
    if not (math.isfinite(rate) and 1.0 / MAX_FRAME_TIME <= rate <= 1.0 / MIN_FRAME_TIME):
        raise MocapFileError(
            f"frame rate in the header is {rate:g}, expected {1.0 / MAX_FRAME_TIME:g} to "
            f"{1.0 / MIN_FRAME_TIME:g} frames per second",
            path,
        )
    with np.errstate(all="ignore"):
        positions = raw[:, :, :3] * UNITS[unit_name]
    missing = (raw[:, :, 3] < 0) | np.all(raw[:, :, :3] == 0, axis=2) | ~np.isfinite(positions).all(axis=2)
    positions[missing] = np.nan
    names = _marker_names(labels, n_points)
    with np.errstate(invalid="ignore"):
        far = np.argwhere(np.abs(positions) > MAX_POSITION)
    if len(far):
        frame, marker, axis = (int(v) for v in far[0])
        raise MocapFileError(
            f"frame {frame}: marker {names[marker]} is at {'xyz'[axis]} = "
            f"{positions[frame, marker, axis]:.3g} m; at most {MAX_POSITION:g} m from the origin "
            f"is allowed",
            path,
        )
    return MotionData(positions, names, rate, None, str(path), "markers")
