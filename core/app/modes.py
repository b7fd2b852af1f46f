"""How a run starts and what it adapts: the registries of start modes and adaptations.

A **start mode** places the model at the first frame (recorded in the result
as ``meta["init"]``): from truth joints by inverse kinematics, from a gold
pose, the rest pose on the volume's centre, or the pose found in the first
frame's volume alone (``auto``, :mod:`core.tracking.auto_init`). An
**adaptation** changes the model to fit the subject before tracking
(``meta["adapt"]``): the segment lengths to the first frame's truth joints
(thesis 3.1.2), optionally the shapes' sizes and the trunk's shapes too (fitted to
the first two seconds' volumes, each frame posed from its truth), the lengths and sizes from
the volume alone (``volume``), or nothing. :func:`best_available_start` is the
start a run that names none takes in the workbench: the first available by
priority (a gold pose, else the truth, else the rest pose).

Each is one entry of :data:`START_MODES` or :data:`ADAPTATIONS`: its name, how
the workbench and the command line show it, what it needs (truth joints, a
gold pose), and the function that does it. The run specification
(:class:`core.app.spec.RunSpec`) checks names against them, :func:`core.app.prepare`
calls them, the command line's ``--init``/``--adapt`` and the workbench's Start
choice list them: a new mode is one entry here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from core.model.body import Body


@dataclass
class Start:
    """What a start mode or an adaptation may use: the model, the first frame and its sources.

    ``joints`` are the truth joints of frame ``start`` (``None`` without truth),
    ``gold`` the gold poses ``{frame: state}``; :meth:`grid` reads the first
    frame's volume. ``ik`` is an inverse-kinematics solution of ``joints`` for
    ``body`` that an adaptation made already (a start from truth reuses it);
    ``state`` a pose of ``body`` at frame ``start`` that an adaptation found
    (the start from the volume refines it instead of searching afresh).
    """

    body: Body
    start: int
    frames: object  # core.volume.scene.Frames
    params: object  # core.tracking.params.FilterParams
    joints: np.ndarray | None = None
    gold: Mapping | None = None
    ik: object | None = None
    state: np.ndarray | None = None

    def grid(self):
        """The first frame's occupancy grid."""
        return self.frames.frame(self.start)


# -- start modes ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StartMode:
    """One way to place the model at the first frame.

    Attributes
    ----------
    name : str
        The key (``--init NAME``, ``meta["init"]["kind"]``).
    label : str
        What the workbench's Start choice shows.
    needs_truth : bool
        It needs truth joints at the first frame.
    priority : int
        The order in which :func:`best_available_start` tries the modes (lower first).
    available : callable
        ``available(start, truth, gold) -> bool``: whether :func:`best_available_start` may pick it for
        frame ``start``
        (``truth`` a :class:`~core.mocap.MotionData` or ``None``, ``gold`` ``{frame: state}``).
    place : callable
        ``place(s: Start) -> (state, info)``: the first frame's state and what ``meta["init"]`` records.
    check : callable, optional
        ``check(spec)``: refuse (``ValueError``) a run specification it cannot start, before any work.
    help : str
        Added to the command line's ``--init`` help (empty: nothing).
    """

    name: str
    label: str
    needs_truth: bool
    priority: int
    available: Callable
    place: Callable
    check: Callable | None = None
    help: str = ""


def _place_from_truth(s: Start):
    from core.model.ik import solve_ik

    r = s.ik if s.ik is not None else solve_ik(s.body, s.joints[s.start])
    return r.state, {"kind": "truth", "frame": s.start, "ik_max_error_m": r.max_error}


def _truth_available(start, truth, gold) -> bool:
    return truth is not None and start < truth.n_frames and bool(np.isfinite(truth.positions[start]).any())


def _check_gold(spec) -> None:
    if not spec.gold or spec.start not in spec.gold:
        raise ValueError(f"init from gold needs a gold pose at frame {spec.start}")


def _place_from_gold(s: Start):
    return s.body.check_state(s.gold[s.start]), {"kind": "gold", "frame": s.start}


def rest_on_volume(body: Body, grid) -> np.ndarray:
    """The rest pose moved (in x and y) onto the centre of the voxels of ``grid``, within the limits."""
    q = body.rest_state()
    pts = grid.occupied_points()
    if len(pts):
        from core.model.kinematics import forward_kinematics

        _, P = forward_kinematics(body, q)
        shift = pts.mean(axis=0) - P.mean(axis=0)
        for k, _ax in enumerate(("tx", "ty")):
            i = body.dof_index[0, k]
            if i >= 0:
                q[i] += shift[k]
    return body.clip(q)


def _place_at_rest(s: Start):
    return rest_on_volume(s.body, s.grid()), {"kind": "rest", "frame": s.start}


def _place_from_volume(s: Start):
    """The pose found in the first frame's voxels alone (:func:`core.tracking.auto_init.find_pose`); a pose
    the adaptation found (``s.state``) is refined instead of searched afresh."""
    from core.measure.weight import observe
    from core.tracking.auto_init import find_pose

    obs = observe(s.grid(), s.params.weighting)
    if obs.n_occupied == 0:
        raise ValueError(f"init from the volume: frame {s.start} has no occupied voxels to find the body in")
    hints = () if s.state is None else (s.body.check_state(s.state),)
    found = find_pose(s.body, obs, s.params, seed=s.params.annealing.seed, hints=hints, search=not hints)
    return found.state, {"kind": "auto", "frame": s.start, "weight": round(found.weight, 4), **found.info}


#: The start modes by name, in the order the command line lists them.
START_MODES = {
    m.name: m
    for m in (
        StartMode(
            "truth", "truth (IK)", needs_truth=True, priority=1, available=_truth_available, place=_place_from_truth
        ),
        StartMode(
            "gold",
            "gold pose",
            needs_truth=False,
            priority=0,
            available=lambda start, truth, gold: gold is not None and start in gold,
            place=_place_from_gold,
            check=_check_gold,
        ),
        StartMode(
            "rest",
            "rest pose",
            needs_truth=False,
            priority=2,
            available=lambda start, truth, gold: True,
            place=_place_at_rest,
        ),
        StartMode(
            "auto",
            "from the volume",
            needs_truth=False,
            priority=3,  # after the rest pose, which is always available: the best available never takes it
            available=lambda start, truth, gold: True,
            place=_place_from_volume,
            help="auto finds the first frame's pose in its voxels alone (any heading; no truth read)",
        ),
    )
}

#: The start mode of a run that names none.
DEFAULT_START = "truth"


def by_priority() -> list[StartMode]:
    """The start modes in the order :func:`best_available_start` tries them (and the workbench lists them)."""
    return sorted(START_MODES.values(), key=lambda m: m.priority)


def best_available_start(start: int, truth=None, gold: Mapping | None = None) -> str:
    """The best available start mode for frame ``start``: the first available by priority
    (a gold pose there, else the truth by inverse kinematics, else the rest pose)."""
    for mode in by_priority():
        if mode.available(int(start), truth, gold):
            return mode.name
    return DEFAULT_START


# -- adaptations ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Adaptation:
    """One way to change the model to fit the subject before the run.

    Attributes
    ----------
    name : str
        The key (``--adapt NAME``, ``meta["adapt"]["kind"]``).
    label : str
        How a view names it.
    needs_truth : bool
        It needs truth joints at the first frame.
    apply : callable
        ``apply(s: Start, info: dict) -> Start``: the start with the adapted model (and
        an IK solution it made, if any); records what it did in ``info``
        (``meta["adapt"]``, which holds ``kind`` already).
    help : str
        Added to the command line's ``--adapt`` help (empty: nothing).
    """

    name: str
    label: str
    needs_truth: bool
    apply: Callable
    help: str = ""


def _adapt_lengths(s: Start, info: dict) -> Start:
    from core.model.adapt import fit_to_joints

    fit = fit_to_joints(s.body, s.joints[s.start])
    info.update(
        frame=s.start, max_error_m=float(np.nanmax(fit.errors)), factors=[round(float(f), 4) for f in fit.factors]
    )
    return Start(fit.body, s.start, s.frames, s.params, s.joints, s.gold)


def _truth_frames(s: Start, ik) -> tuple[list, np.ndarray, list]:
    """``(frames, states (K, D), observations)`` a shape fit from truth uses: the volume calibration's
    frames (:func:`core.tracking.volume_calibration.calibration_frames`, five over the first two seconds,
    the start first), each posed from its truth joints (the start by ``ik``, the others by inverse
    kinematics warm from the frame before; a frame other than the start with an unknown joint is left
    out), with their observations. A single frame's volume is where the subject's arms happen to be:
    arms held before the chest look like a deeper trunk, hands on the belly like a thicker abdomen."""
    from core.measure.weight import observe
    from core.model.ik import solve_ik_warm
    from core.tracking.volume_calibration import calibration_frames

    n = min(len(s.frames), len(s.joints))
    idx = [s.start] + [
        i for i in calibration_frames(n, s.start, s.frames.fps) if i != s.start and np.isfinite(s.joints[i]).all()
    ]
    states = [ik.state]
    for i in idx[1:]:
        states.append(solve_ik_warm(s.body, s.joints[i], x0=states[-1]).state)
    w = s.params.weighting
    return idx, np.stack(states), [observe(s.frames.frame(i), w) for i in idx]


def _fit_trunk_shapes(s: Start, info: dict, ik, frames) -> Start:
    """The trunk's shapes moved to where the ``frames`` (:func:`_truth_frames`) have them; ``ik`` the start
    frame's pose (shapes move no joint: the start from truth uses it as it is)."""
    from core.tracking.shape_fit import fit_shapes
    from core.tracking.tracker import tree_partitions

    body = s.body
    trunk = np.unique(body.dof_segment[tree_partitions(body)[0][1]])
    idx, states, observations = frames
    sf = fit_shapes(body, states, observations, [body.segment_names[i] for i in trunk], params=s.params.weighting)
    info.update(
        shape_frames=idx, shape_shifts_m=sf.shifts, shape_weight=[round(sf.weight_before, 4), round(sf.weight_after, 4)]
    )
    return Start(sf.body, s.start, s.frames, s.params, s.joints, s.gold, ik=ik)


def _adapt_lengths_and_shapes(s: Start, info: dict) -> Start:
    """Lengths from the truth, then the trunk's shapes from the first frames."""
    from core.model.ik import solve_ik

    s = _adapt_lengths(s, info)
    ik = solve_ik(s.body, s.joints[s.start])
    return _fit_trunk_shapes(s, info, ik, _truth_frames(s, ik))


def _adapt_lengths_and_sizes(s: Start, info: dict) -> Start:
    """Lengths from the truth, then the shapes' cross-sections and the trunk's shapes from the first frames
    (the same frames and poses for both: sizes move no joint)."""
    from core.model.ik import solve_ik
    from core.tracking.shape_fit import fit_sizes

    s = _adapt_lengths(s, info)
    ik = solve_ik(s.body, s.joints[s.start])
    frames = _truth_frames(s, ik)
    idx, states, observations = frames
    fit = fit_sizes(s.body, states, observations, params=s.params.weighting)
    info.update(
        size_frames=idx, size_factors=fit.factors, size_weight=[round(fit.weight_before, 4), round(fit.weight_after, 4)]
    )
    sized = Start(fit.body, s.start, s.frames, s.params, s.joints, s.gold)
    return _fit_trunk_shapes(sized, info, ik, frames)


def _adapt_from_volume(s: Start, info: dict) -> Start:
    """Lengths and sizes from the first frames' volumes (:func:`core.tracking.volume_calibration.adapt_from_volume`)."""
    from core.tracking.volume_calibration import adapt_from_volume

    return adapt_from_volume(s, info)


#: The adaptations by name, in the order the command line lists them.
ADAPTATIONS = {
    a.name: a
    for a in (
        Adaptation("truth", "segment lengths", needs_truth=True, apply=_adapt_lengths),
        Adaptation(
            "truth+shapes",
            "segment lengths and the trunk's shapes",
            needs_truth=True,
            apply=_adapt_lengths_and_shapes,
            help="truth+shapes also moves the trunk's shapes to where the first two seconds' volumes (five "
            "frames, each posed from its truth) have them",
        ),
        Adaptation(
            "truth+sizes",
            "segment lengths, the shapes' sizes and the trunk's shapes",
            needs_truth=True,
            apply=_adapt_lengths_and_sizes,
            help="truth+sizes also scales the trunk's and limbs' cross-sections (each radius apart) to fill the "
            "first two seconds' volumes (five frames, each posed from its truth), then moves the trunk's shapes",
        ),
        Adaptation(
            "volume",
            "segment lengths and shapes' sizes from the volume",
            needs_truth=False,
            apply=_adapt_from_volume,
            help="volume fits the lengths (legs, trunk and shoulders' proportions first) and the shapes' sizes to "
            "the first frames' volumes alone (no truth read)",
        ),
        Adaptation("none", "none", needs_truth=False, apply=lambda s, info: s),
    )
}

#: The adaptation of a run that names none.
DEFAULT_ADAPTATION = "truth+sizes"
