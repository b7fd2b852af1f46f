"""A whole tracking run: open the volumes, initialise, adapt, track, save as it goes, resume.

Initialisation at the first frame (recorded in the result): from a gold pose,
from truth joints by inverse kinematics, or the rest pose placed on the
volume's centre. Adaptation of the segment lengths to the subject from the
truth joints of the first frame (thesis 3.1.2) is optional and recorded too.

**Saving.** The result file's folder is created and checked writable before any
work (:func:`core.tracking.result.prepare_output`). The result is saved
atomically every ``save_every`` frames, at the end, and when the run is left
by an exception (Ctrl-C, an error in a callback): the file always holds every
frame finished, except after a hard kill, which loses at most the frames since
the last save. A save that fails stops the run with
:class:`~core.errors.ResultFileError` naming the file: the frames tracked are
then written to a rescue file in the system's temporary folder (named in the
message; move it to the result's name and resume), and the result file keeps
what its last save wrote.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np

from core.errors import ResultFileError, VolumeFileError
from core.model.body import Body
from core.tracking.params import FilterParams
from core.tracking.result import TrackResult, prepare_output
from core.tracking.tracker import Tracker

INITS = ("truth", "gold", "rest")
ADAPTS = ("truth", "truth+shapes", "none")


def default_truth_path(volumes) -> Path | None:
    """``truth.npz`` of a scene folder, if there is one."""
    p = Path(volumes)
    t = p / "truth.npz" if p.is_dir() else p.parent / "truth.npz"
    return t if t.is_file() else None


def _rest_on_volume(body: Body, grid) -> np.ndarray:
    q = body.rest_state()
    pts = grid.occupied_points()
    if len(pts):
        from core.model.kinematics import forward_kinematics

        _, P = forward_kinematics(body, q)
        shift = pts.mean(axis=0) - P.mean(axis=0)
        for k, ax in enumerate(("tx", "ty")):
            i = body.dof_index[0, k]
            if i >= 0:
                q[i] += shift[k]
    return body.clip(q)


def frame_range(start: int, stop: int | None, n: int, clamp: bool = True) -> tuple[int, int]:
    """The frames ``start:stop`` of a sequence of ``n`` frames (``stop`` ``None``: to the end), checked.

    ``ValueError`` for an empty range or one outside the sequence; a ``stop`` past the end
    is cut to ``n`` with ``clamp``, refused without.
    """
    start = int(start)
    if stop is not None and int(stop) > n and not clamp and start < int(stop):
        raise ValueError(f"frame range {start}:{stop} reaches past the end of the sequence, which has {n} "
                         f"frames (0 to {n - 1}): give a range within it, e.g. {min(max(start, 0), n - 1)}:{n}")
    stop = n if stop is None else min(int(stop), n)
    if not 0 <= start < stop:
        raise ValueError(f"frame range {start}:{stop} is empty or outside the sequence's {n} frames")
    return start, stop


class _SaveFailed(ResultFileError):
    """A save during a run failed (the message says where the frames went)."""


def rescue_path(out) -> Path:
    """Where the frames of a run whose result ``out`` cannot be saved go: the system's temporary folder."""
    out = Path(out)
    return Path(tempfile.gettempdir()) / f"{out.stem}.rescued-{time.strftime('%Y%m%d-%H%M%S')}{out.suffix or '.npz'}"


def _save_failed(result: TrackResult, out: Path, exc: ResultFileError, saved: int) -> _SaveFailed:
    """The error of a failed save, after writing ``result`` to a rescue file (if that can be written)."""
    kept = (f"{out} keeps the {saved} frames of its last save" if saved else f"{out} was not written")
    try:
        rescue = rescue_path(out)
        result.save(rescue)
    except (ResultFileError, OSError):
        return _SaveFailed(f"cannot save the result ({exc.reason}); {kept}, and no rescue copy could be "
                           f"written either", out)
    return _SaveFailed(f"cannot save the result ({exc.reason}); the {len(result)} frames tracked so far were "
                       f"written to {rescue} instead ({kept}): move it to {out.name} and resume the run", out)


def track(volumes, out, params: FilterParams = FilterParams(), body: Body | None = None, truth=None,
          init: str = "truth", adapt: str = "truth", gold: dict | None = None, start: int = 0,
          stop: int | None = None, resume: bool = False, save_every: int = 10,
          progress: Callable[[int, int], None] | None = None,
          should_stop: Callable[[], bool] | None = None, on_frame=None, clamp: bool = True) -> TrackResult:
    """Track frames ``start:stop`` of ``volumes`` and save the result to ``out`` as it goes.

    Parameters
    ----------
    volumes : path
        A scene folder, an ``.h5`` sequence or a plain volumes ``.npz``.
    out : path
        The result file (``.npz``); with ``resume`` an unfinished one is continued.
    truth : path, optional
        Joint truth ``.npz`` (default: the scene's ``truth.npz``), for ``init``/``adapt``.
    init : {"truth", "gold", "rest"}
    adapt : {"truth", "truth+shapes", "none"}
        ``truth+shapes`` also shifts the trunk's shapes to the start frame's volume
        (:func:`core.tracking.shape_fit.fit_shapes`).
    gold : dict, optional
        Gold poses ``{frame: state}`` (for ``init="gold"``).
    start, stop : int
        The frames ``start:stop`` (``stop`` exclusive; ``None``: to the end).
    clamp : bool
        A ``stop`` past the sequence's end is cut to it (a sweep over scenes of different
        lengths); ``False``: refused with ``ValueError`` (a command line's explicit range).
    """
    from core.mocap import load_truth_npz
    from core.model.adapt import fit_to_joints
    from core.model.default import default_body
    from core.model.ik import solve_ik
    from core.model.xml import dumps_body, loads_body
    from core.volume.scene import software_version

    if init not in INITS:
        raise ValueError(f"init must be one of {', '.join(INITS)}, got {init!r}")
    if adapt not in ADAPTS:
        raise ValueError(f"adapt must be one of {', '.join(ADAPTS)}, got {adapt!r}")
    from core.volume.scene import Frames

    frames = Frames(volumes)
    try:
        n = len(frames)
        start, stop = frame_range(start, stop, n, clamp)
        frames.check_not_empty(start, stop)
        out = prepare_output(out)
        previous = None
        if resume and out.is_file():
            previous = TrackResult.load(out)
            try:   # runs saved before a field existed carry its default
                saved = FilterParams.from_dict(previous.meta.get("params") or {}).to_dict()
            except ValueError:
                saved = None
            if saved != params.to_dict():
                raise ResultFileError("cannot resume: the run was made with other parameters", out)
        if previous is not None and len(previous):
            body = loads_body(previous.meta["model_xml"].encode("utf-8"), str(out))
            state = previous.states[-1]
            before = previous.states[-2] if len(previous) >= 2 else None
            result = previous
            todo = [k for k in range(start, stop) if k > int(previous.frames[-1])]
        else:
            body = default_body() if body is None else body
            truth_path = default_truth_path(volumes) if truth is None else Path(truth)
            joints = None
            if init == "truth" or adapt != "none":
                if truth_path is None:
                    raise VolumeFileError("init/adapt from truth needs truth joints (--truth), and the "
                                          "volumes have none next to them", volumes)
                t = load_truth_npz(truth_path)
                if t.n_frames < stop:
                    raise VolumeFileError(f"the truth has {t.n_frames} frames, the volumes {n}", truth_path)
                if tuple(t.names) != tuple(body.point_names):
                    raise VolumeFileError(f"the truth's joints {list(t.names)} are not the model's "
                                          f"evaluation points {list(body.point_names)}", truth_path)
                joints = t.positions
            info_adapt = {"kind": adapt}
            if adapt != "none":
                fit = fit_to_joints(body, joints[start])
                body = fit.body
                info_adapt.update(frame=start, max_error_m=float(np.nanmax(fit.errors)),
                                  factors=[round(float(f), 4) for f in fit.factors])
            if adapt == "truth+shapes":
                from core.measure.weight import Observation
                from core.tracking.shape_fit import fit_shapes
                from core.tracking.tracker import tree_partitions

                trunk = np.unique(body.dof_segment[tree_partitions(body)[0][1]])
                ik = solve_ik(body, joints[start])      # shapes do not move joints: the initial state too
                sf = fit_shapes(body, ik.state,
                                Observation.from_grid(frames.frame(start), params.weighting.roi_margin),
                                [body.segment_names[i] for i in trunk], params=params.weighting)
                body = sf.body
                info_adapt.update(shape_shifts_m=sf.shifts, shape_weight=[round(sf.weight_before, 4),
                                                                          round(sf.weight_after, 4)])
            if init == "truth":
                r = ik if adapt == "truth+shapes" else solve_ik(body, joints[start])
                state = r.state
                info_init = {"kind": "truth", "frame": start, "ik_max_error_m": r.max_error}
            elif init == "gold":
                if not gold or start not in gold:
                    raise ValueError(f"init from gold needs a gold pose at frame {start}")
                state = body.check_state(gold[start])
                info_init = {"kind": "gold", "frame": start}
            else:
                state = _rest_on_volume(body, frames.frame(start))
                info_init = {"kind": "rest", "frame": start}
            meta = {
                "dof_names": list(body.dof_names), "point_names": list(body.point_names),
                "fps": frames.fps, "voxel_size": frames.voxel_size, "params": params.to_dict(),
                "seed": params.annealing.seed, "software": {"wombat": software_version()},
                "model_xml": dumps_body(body).decode("utf-8"), "init": info_init, "adapt": info_adapt,
                "volumes": str(Path(volumes).resolve()),
                "truth": None if truth_path is None else str(Path(truth_path).resolve()),
                "range": [start, stop], "created": time.strftime("%Y-%m-%dT%H:%M:%S"), "finished": False,
            }
            result = TrackResult.empty(body.n_dofs, body.n_points, 0, meta)
            before = None
            todo = list(range(start, stop))
        tracker = Tracker(body, frames.voxel_size, params, fps=frames.fps)
        if previous is not None and len(previous):
            # continue the random stream where the interrupted run left it: bit for bit the same result
            tracker.rng.bit_generator.state = previous.meta["rng_state"]
            tracker.reference_shares = dict(previous.meta.get("recovery_reference", {}))
        total = len(result) + len(todo)
        done = 0
        saved = len(result) if previous is not None else 0     # frames the file holds

        def save():
            nonlocal saved
            try:
                try:
                    result.save(out)
                except ResultFileError:
                    out.parent.mkdir(parents=True, exist_ok=True)     # the folder was removed: once more
                    result.save(out)
            except (ResultFileError, OSError) as exc:
                if not isinstance(exc, ResultFileError):
                    exc = ResultFileError(exc.strerror or str(exc), out)
                raise _save_failed(result, out, exc, saved) from None
            saved = len(result)

        def keep(k, r):
            nonlocal done
            if len(result) == 0:
                result.diagnostics = np.zeros((0,) + r.diagnostics.shape)
            result.append(k, r)
            result.meta["rng_state"] = tracker.rng.bit_generator.state
            if tracker.reference_shares:
                result.meta["recovery_reference"] = dict(tracker.reference_shares)
            done += 1
            if done % save_every == 0:
                save()
            if progress is not None:
                progress(len(result), total)
            if on_frame is not None:
                on_frame(k, r)

        try:
            tracker.run(frames, state, indices=todo, on_frame=keep, should_stop=should_stop, before=before)
        except _SaveFailed:
            raise
        except BaseException:
            # left by Ctrl-C or a callback's error: keep every frame finished (each one is whole,
            # with the random state after it, so the run resumes bit for bit)
            if len(result) > saved:
                try:
                    result.save(out)
                except (ResultFileError, OSError):
                    pass                # the error that ended the run is the one to report
            raise
        result.meta["finished"] = len(result) == stop - start
        save()
        return result
    finally:
        frames.close()
