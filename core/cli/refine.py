"""``wombat refine``: go back over a finished run's unsure frames (:mod:`core.tracking.backward`).

    wombat refine RUN.npz [--out NEW.npz] [--threshold 0.3] [--max-span 3]

The run's own model, parameters and volumes (its ``meta``) are used; the refined run is written to
``--out`` (default: ``RUN.back.npz`` beside it), never over the run itself.
"""

from __future__ import annotations

import sys
from pathlib import Path


def cmd_refine(args) -> int:
    from core.app.runs import run_body
    from core.errors import ResultFileError
    from core.tracking.backward import track_backwards
    from core.tracking.params import FilterParams
    from core.tracking.result import TrackResult
    from core.volume.scene import Frames

    path = Path(args.run)
    out = Path(args.out) if args.out else path.with_name(path.stem + ".back.npz")
    if out.resolve() == path.resolve():
        raise ValueError(f"{out}: --out must not be the run itself (the forward run is kept)")
    result = TrackResult.load(path)
    if len(result) == 0:
        raise ResultFileError("the run has no frames to go back over", path)
    for key in ("params", "volumes"):
        if key not in result.meta:
            raise ResultFileError(f"the run does not record its {key}: it cannot be tracked again", path)
    body = run_body(result)
    if body is None:
        raise ResultFileError("the run's model is not known (no model_xml): it cannot be tracked again", path)
    params = FilterParams.from_dict(result.meta["params"])
    frames = Frames(result.meta["volumes"])
    try:
        refined, report = track_backwards(result, frames, body, params, args.threshold, args.max_span)
    finally:
        frames.close()
    refined.save(out)
    print(
        f"{len(report.spans)} unsure spans gone back over, {len(report.replaced)} of {len(result)} frames replaced "
        f"by the backward estimate ({report.evaluations} evaluations, {report.seconds:.1f} s) -> {out}",
        file=sys.stderr,
    )
    return 0


def add_parser(sub) -> None:
    from core.tracking.backward import MAX_SPAN_S, UNSURE_BELOW

    p = sub.add_parser(
        "refine",
        help="go back over a finished run's unsure frames: tracked backwards from the sure frame after each span",
        description="Track each span of a finished run where some joint's confidence is below --threshold "
        "backwards from the first sure frame after it, keeping per frame the estimate that weighs more. The "
        "run's own model, parameters and volumes are used; the run itself is not changed.",
    )
    p.add_argument("run", help="a finished run (.npz) that recorded its confidence")
    p.add_argument("--out", help="the refined run (default: RUN.back.npz beside the run)")
    p.add_argument(
        "--threshold",
        type=float,
        default=UNSURE_BELOW,
        help=f"a frame is unsure when some joint's confidence is below this (default {UNSURE_BELOW:g})",
    )
    p.add_argument(
        "--max-span",
        type=float,
        default=MAX_SPAN_S,
        metavar="S",
        help=f"at most this many seconds before a sure frame are tracked back (default {MAX_SPAN_S:g})",
    )
    p.set_defaults(func=cmd_refine)
