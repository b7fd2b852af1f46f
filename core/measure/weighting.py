"""The weighting function's parameters (the thesis's "weighting" group), apart from the kernels.

Kept in a module of its own so that the parameter tables (:mod:`core.tracking.params`) and the
command line can read them without loading the numba kernels of :mod:`core.measure.weight`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FORMS = ("dice", "thesis")
#: the most closing steps ``fill_holes`` may ask for (voxels)
MAX_FILL_HOLES = 5


@dataclass(frozen=True)
class WeightParams:
    """Parameters of the weighting function (the thesis's "weighting" group).

    Attributes
    ----------
    form : {"dice", "thesis"}
    overlap_detection : bool
        Count each observed voxel once, for the part that claims it first.
    self_overlap_penalty : float
        ``λ >= 0``: weight lost per unit share of points on which parts overlap.
    part_weights : tuple of float, optional
        The thesis form's per-part mask, one value per segment (normalised to
        sum 1); default: proportional to each part's number of points.
    roi_margin : float
        Metres of empty space kept around the observed voxels (see module doc).
    part_volumes : bool
        Dice form: the model's volume ``|M|`` is the sum of the parts' own
        volumes (their points) instead of the volume they cover together, so
        a part hidden inside another costs its volume instead of nothing.
    fill_holes : int
        Close the observed voxels before weighting: this many steps of a 3-D closing (a dilation
        then an erosion by the six face neighbours), 0 = off. Fills the holes and cracks that one
        camera's missing silhouette pixels carve through the hull, without growing its outline.
    """

    form: str = "dice"
    overlap_detection: bool = True
    self_overlap_penalty: float = 0.0
    part_weights: tuple | None = None
    roi_margin: float = 0.05
    part_volumes: bool = False
    fill_holes: int = 0

    def __post_init__(self):
        for name in ("overlap_detection", "part_volumes"):
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"weighting.{name} must be true or false, got {value!r}")
            object.__setattr__(self, name, bool(value))
        for name in ("self_overlap_penalty", "roi_margin"):
            value = getattr(self, name)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ValueError(f"weighting.{name} must be a number, got {value!r}")
        if isinstance(self.fill_holes, (bool, np.bool_)) or not isinstance(self.fill_holes, (int, np.integer)):
            raise ValueError(f"weighting.fill_holes must be a whole number of voxels, got {self.fill_holes!r}")
        if not 0 <= self.fill_holes <= MAX_FILL_HOLES:
            raise ValueError(f"weighting.fill_holes must be from 0 to {MAX_FILL_HOLES} voxels, got {self.fill_holes}")
        object.__setattr__(self, "fill_holes", int(self.fill_holes))
        if not isinstance(self.form, str) or self.form not in FORMS:
            raise ValueError(f"weighting form must be one of {', '.join(FORMS)}, got {self.form!r}")
        if not (np.isfinite(self.self_overlap_penalty) and self.self_overlap_penalty >= 0):
            raise ValueError(f"self-overlap penalty must be >= 0, got {self.self_overlap_penalty}")
        if not (np.isfinite(self.roi_margin) and self.roi_margin >= 0):
            raise ValueError(f"ROI margin must be >= 0 m, got {self.roi_margin}")
        if self.part_weights is not None:
            w = np.asarray(self.part_weights, dtype=float)
            if w.ndim != 1 or np.any(w < 0) or not np.all(np.isfinite(w)) or w.sum() <= 0:
                raise ValueError("part weights must be non-negative numbers with a positive sum")
            object.__setattr__(self, "part_weights", tuple(float(x) for x in w))
