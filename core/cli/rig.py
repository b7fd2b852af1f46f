"""``wombat rig ...``: look at camera calibration files as wombat reads them."""

from __future__ import annotations

import json

import numpy as np


def _table(rig) -> str:
    """A short table: one row per camera (size, focal lengths, principal point, distortion, centre)."""
    rows = [("camera", "size", "fx", "fy", "cx", "cy", "distortion", "centre (m)")]
    centres = rig.centres()
    dist = rig.dist
    for c in range(rig.n_cameras):
        K = rig.K[c]
        d = "none" if dist is None or not np.any(dist[c]) else " ".join(f"{v:.4g}" for v in np.trim_zeros(dist[c], "b"))
        rows.append(
            (
                rig.names[c],
                f"{rig.sizes[c, 0]}x{rig.sizes[c, 1]}",
                f"{K[0, 0]:.1f}",
                f"{K[1, 1]:.1f}",
                f"{K[0, 2]:.1f}",
                f"{K[1, 2]:.1f}",
                d,
                " ".join(f"{round(float(v), 3) + 0.0:.3f}" for v in centres[c]),
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip() for r in rows)


def cmd_check(args) -> int:
    from core.volume.rigs import describe, read_rigs

    rig = read_rigs(args.file, unit=args.unit)
    if args.json:
        print(json.dumps(describe(rig), indent=1))
    else:
        files = ", ".join(args.file)
        print(f"{files}: {rig.n_cameras} camera{'s' * (rig.n_cameras != 1)}")
        print(_table(rig))
    return 0


def add_parser(sub) -> None:
    r = sub.add_parser("rig", help="camera rig files: check how wombat reads a calibration")
    rsub = r.add_subparsers(dest="rig_command", required=True)
    check = rsub.add_parser(
        "check",
        help="print the cameras of a rig file as read (sizes, K, distortion, pose)",
        description="Read a rig: this project's .npz/.yaml/.xml, an OpenCV calibration (cv2.FileStorage "
        "YAML/XML) or an Anipose calibration.toml. Several files (one camera each) make one rig.",
    )
    check.add_argument("file", nargs="+", help="rig file(s); several are one rig, cameras in file order")
    check.add_argument(
        "--unit",
        default="m",
        help="length unit of the file's translations: m, cm, mm or metres per unit (default m; "
        "Anipose writes the calibration board's unit, often mm)",
    )
    check.add_argument("--json", action="store_true", help='print {"cameras": [{name, size, K, dist, R, t}]}')
    check.set_defaults(func=cmd_check)
