"""``wombat scene ...``: make scenes from motion capture, footage, or plain .npz files."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path

from core.cli.progress import ProgressBar


def _bounds(text):
    try:
        v = [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError("bounds are six numbers: x0 y0 z0 x1 y1 z1 (metres)") from None
    if len(v) != 6:
        raise argparse.ArgumentTypeError("bounds are six numbers: x0 y0 z0 x1 y1 z1 (metres)")
    return v[:3], v[3:]


def _image_size(text):
    from core.volume.scene import RANGES

    lo, hi = RANGES["image_size"]
    parts = text.lower().replace("×", "x").split("x")
    try:
        w, h = (int(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"the image size is WIDTHxHEIGHT in pixels, e.g. 1280x720, got {text!r}"
        ) from None
    if not (lo <= w <= hi and lo <= h <= hi):
        raise argparse.ArgumentTypeError(f"width and height must be from {lo} to {hi} pixels, got {text!r}")
    return w, h


def _heights(text):
    from core.volume.scene import RANGES

    lo, hi = RANGES["camera_heights"]
    try:
        v = tuple(float(x) for x in text.replace(",", " ").split())
    except ValueError:
        raise argparse.ArgumentTypeError(f"camera heights are metres, e.g. 0.9,2.4, got {text!r}") from None
    if not v or not all(lo <= h <= hi for h in v):
        raise argparse.ArgumentTypeError(f"camera heights must be from {lo:g} to {hi:g} m, e.g. 0.9,2.4, got {text!r}")
    return v


def _ranged(kind, name):
    """An argparse type: a number of ``kind`` within :data:`core.volume.scene.RANGES` ``[name]``."""

    def parse(text):
        from core.volume.scene import RANGES

        lo, hi = RANGES[name]
        try:
            v = kind(text)
        except ValueError:
            what = "a whole number" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"must be {what} from {lo:g} to {hi:g}, got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be from {lo:g} to {hi:g}, got {text!r}")
        return v

    return parse


def _count(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of cameras, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def _print_summary(desc: dict, out) -> None:
    st = desc.get("stats", {})
    line = f"wrote scene {out}: {desc['frames']} frames at {desc['fps']:g} fps, grid {desc['grid']['shape']}"
    if "occupied_voxels_mean" in st:
        line += f", {st['occupied_voxels_mean']:.0f} occupied voxels per frame"
    if st.get("hull_inflation"):
        line += f" ({st['hull_inflation']:.2f} x the body's volume)"
    print(line)


def mocap_scene(
    path,
    out,
    fps=30.0,
    start=0,
    frames=None,
    options=None,
    progress=None,
    *,
    unit=None,
    asf=None,
    amc_fps=None,
    markers=None,
) -> dict:
    """:func:`core.volume.scene.scene_from_mocap` with the reading options of :func:`core.mocap.load.read_motion`.

    The unit the file was read in (given, guessed or the file's own) and, for an
    AMC, its skeleton and frame rate, and a marker mapping file (``markers``) go
    into the scene's ``source`` in ``scene.json``.
    """
    import sys

    from core.mocap.load import read_eval_joints
    from core.volume.scene import SceneOptions, scene_from_joints

    joints, _names, fps, how = read_eval_joints(path, fps=fps, unit=unit, asf=asf, amc_fps=amc_fps, markers=markers)
    if not 0 <= start < len(joints):
        raise ValueError(f"start frame {start} is outside the {len(joints)} frames at {fps:g} fps")
    if frames is not None and frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    joints = joints[start : None if frames is None else start + frames]
    source = {"file": str(Path(path).resolve()), "start": int(start), "frames": int(len(joints)), "fps": float(fps)}
    for key in ("unit", "metres_per_unit", "unit_from", "asf", "markers"):
        if key in how:
            source[key] = how[key]
    if "fps_from" in how:
        source["amc_fps"], source["amc_fps_from"] = how["fps"], how["fps_from"]
    description = {"source": source, "command": " ".join(sys.argv)}
    return scene_from_joints(joints, fps, out, options or SceneOptions(), description, progress)


def _mocap_unit(text):
    from core.mocap.load import parse_unit

    try:
        parse_unit(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def cmd_from_mocap(args) -> int:
    from core.volume.scene import SceneOptions

    used = args.cameras - (args.drop_camera is not None)
    if args.desync > used:
        raise ValueError(f"--desync {args.desync}: at most the {used} cameras used for carving can be late")
    opts = SceneOptions(
        voxel_size=args.voxel,
        n_cameras=args.cameras,
        noise=args.noise,
        drop_camera=args.drop_camera,
        calibration_error_deg=args.calibration_error,
        min_views=args.min_views,
        seed=args.seed,
        subject=args.subject,
        body=args.body,
        ring_distance=args.ring_distance,
        camera_heights=args.camera_heights,
        image_size=args.image_size,
        speckle=args.speckle,
        erode_dilate_px=args.erode_dilate,
        holes=args.holes,
        shadows=args.shadows,
        desync_cameras=args.desync,
        heading_deg=args.heading,
    )
    bar = ProgressBar(0, "scene")
    desc = mocap_scene(
        args.file,
        args.out,
        fps=args.fps,
        start=args.start,
        frames=args.frames,
        options=opts,
        progress=bar,
        unit=args.unit,
        asf=args.asf,
        amc_fps=args.amc_fps,
        markers=args.markers,
    )
    bar.close()
    _print_summary(desc, args.out)
    return 0


def write_scene(out, force: bool, build):
    """Write a scene folder ``out`` with ``build(folder) -> description`` without mixing two scenes.

    A missing or empty ``out`` is written directly. A folder holding files is refused
    (``VolumeFileError``) unless ``force``; then the new scene is built in a temporary
    folder inside ``out`` and replaces the old one's files (:data:`SCENE_FILES`): files
    of the old scene the new one does not have (a ``truth.npz``, a ``rig.yaml``) are
    removed, so nothing of the old scene is taken for the new one's. Other files in the
    folder are left alone. If the build fails, the old scene stays as it was.
    """
    from core.errors import VolumeFileError
    from core.volume.scene import SCENE_FILES

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise VolumeFileError("exists and is not a folder", out)
    try:
        held = sorted(p.name for p in out.iterdir()) if out.is_dir() else []
    except OSError as exc:
        raise VolumeFileError(f"cannot read the folder ({exc.strerror or exc})", out) from None
    if not held:
        return build(out)
    if not force:
        shown = ", ".join(held[:5]) + (", ..." if len(held) > 5 else "")
        raise VolumeFileError(
            f"the folder holds files already ({shown}): give --force to replace the scene in it "
            "(its volumes, truth, rig and description), or another --out",
            out,
        )
    try:
        tmp = Path(tempfile.mkdtemp(prefix=".new-scene-", dir=out))
    except OSError as exc:
        raise VolumeFileError(f"cannot write in the folder ({exc.strerror or exc})", out) from None
    try:
        desc = build(tmp)
        names = list(SCENE_FILES.values())
        description = SCENE_FILES["description"]
        for name in names:  # the old scene's description first: a half-replaced folder is no scene
            if name not in {description} and not (tmp / name).exists() and os.path.lexists(out / name):
                (out / name).unlink()
        if os.path.lexists(out / description):
            (out / description).unlink()
        for name in names:
            if name != description and (tmp / name).exists():
                os.replace(tmp / name, out / name)
        os.replace(tmp / description, out / description)
    except OSError as exc:
        raise VolumeFileError(f"cannot replace the scene ({exc.strerror or exc})", out) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return desc


def cmd_from_video(args) -> int:
    from core.errors import RigFileError
    from core.volume.rigs import read_rigs
    from core.volume.scene import scene_from_footage

    rig = read_rigs(args.rig, unit=args.rig_unit)
    if len(args.camera) != rig.n_cameras:
        raise RigFileError(f"{len(args.camera)} --camera given for a rig of {rig.n_cameras} cameras", args.rig[0])
    bar = ProgressBar(0, "carving")
    desc = write_scene(
        args.out,
        args.force,
        lambda folder: scene_from_footage(
            rig,
            args.camera,
            folder,
            args.bounds,
            voxel_size=args.voxel,
            fps=args.fps,
            background_paths=args.background or None,
            method=args.method,
            threshold=args.threshold,
            min_views=args.min_views,
            progress=bar,
        ),
    )
    bar.close()
    _print_summary(desc, args.out)
    return 0


def cmd_export_npz(args) -> int:
    from core.volume.npz import export_sequence_to_npz
    from core.volume.scene import SCENE_FILES, load_scene
    from pathlib import Path

    src = Path(args.scene)
    if src.is_dir():
        load_scene(src)
        src = src / SCENE_FILES["volumes"]
    n = export_sequence_to_npz(src, args.out)
    print(f"wrote {args.out}: {n} frames")
    return 0


def cmd_import_npz(args) -> int:
    from core.volume.scene import scene_from_npz

    desc = write_scene(args.out, args.force, lambda folder: scene_from_npz(args.file, folder, args.truth))
    print(
        f"wrote scene {args.out}: {desc['frames']} frames at {desc['fps']:g} fps, grid {desc['grid']['shape']}"
        + (", with truth" if "truth" in desc["files"] else "")
    )
    return 0


def cmd_info(args) -> int:
    from core.volume.scene import load_scene

    print(json.dumps(load_scene(args.scene), indent=2))
    return 0


def cmd_snapshot(args) -> int:
    from core.mocap import load_truth_npz
    from core.volume.scene import SCENE_FILES, load_scene, open_volumes
    from core.volume.snapshot import save_png, snapshot
    from pathlib import Path

    desc = load_scene(args.scene)
    with open_volumes(args.scene) as seq:
        if not 0 <= args.frame < len(seq):
            raise ValueError(f"frame {args.frame} is outside the scene's {len(seq)} frames")
        grid = seq.frame(args.frame)
    truth = Path(args.scene) / SCENE_FILES["truth"]
    joints = load_truth_npz(truth).positions[args.frame] if truth.is_file() else None
    src = desc.get("source", {}).get("file", "")
    title = f"{Path(src).name or Path(args.scene).name}  frame {args.frame}  {int(grid.occupancy.sum())} voxels"
    save_png(args.out, snapshot(grid.occupancy, grid.origin, grid.voxel_size, joints, scale=args.scale, title=title))
    print(f"wrote {args.out}")
    return 0


FORCE_HELP = (
    "write into a folder that holds files already: the scene in it (volumes, truth, rig, description) "
    "is replaced as a whole, and an old truth or rig the new scene lacks is removed; without it such "
    "a folder is refused"
)


def add_parser(sub) -> None:
    scene = sub.add_parser("scene", help="volume scenes: from mocap, from footage, plain .npz")
    ssub = scene.add_subparsers(dest="scene_command", required=True)

    m = ssub.add_parser("from-mocap", help="synthesise a scene from a motion-capture file")
    m.add_argument("file", help="BVH, AMC (its ASF next to it, or --asf), C3D, or truth .npz")
    m.add_argument(
        "--unit",
        type=_mocap_unit,
        help="length unit of a BVH file, which does not store it: m, cm, mm, in or metres per unit "
        "(default: guessed from the skeleton's size); written into scene.json",
    )
    m.add_argument("--asf", help="the AMC's ASF skeleton (default: the .asf beside it named like it)")
    m.add_argument("--amc-fps", type=float, help="frame rate of an AMC file, which does not store it (default 120)")
    m.add_argument(
        "--markers",
        metavar="MAP.toml",
        help="a marker mapping file naming the lab's markers of each evaluation joint (docs/formats.md), "
        "instead of the built-in marker sets; written into scene.json",
    )
    m.add_argument("--out", required=True, help="scene folder to write")
    m.add_argument("--fps", type=float, default=30.0, help="scene frame rate (default 30)")
    m.add_argument("--start", type=int, default=0, help="first frame, at the scene's fps (default 0)")
    m.add_argument("--frames", type=int, help="number of frames (default: all)")
    m.add_argument("--voxel", type=float, default=0.02, help="voxel size in metres (default 0.02)")
    m.add_argument("--cameras", type=int, default=8, help="cameras on the ring (default 8)")
    m.add_argument("--noise", type=float, default=0.0, help="silhouette noise level 0..1 (default 0)")
    m.add_argument("--drop-camera", type=int, help="index of a camera left out of the carving")
    m.add_argument(
        "--calibration-error",
        type=float,
        default=0.0,
        help="std. dev. of each camera's rotation error in degrees (also moves it that many cm)",
    )
    m.add_argument("--min-views", type=int, help="cameras that must see a voxel (default: all used)")
    m.add_argument("--seed", type=int, default=0, help="seed of noise, calibration error and every random choice")
    m.add_argument(
        "--subject",
        choices=("average", "slim", "heavy", "child"),
        default="average",
        help="whose body: slim and heavy change the segments' thickness (a heavy trunk is much deeper), "
        "child also the skeleton (shorter limbs and trunk, a larger head; the truth is the child's) "
        "(default average)",
    )
    m.add_argument(
        "--body",
        choices=("capsules", "tapered"),
        default="capsules",
        help="the synthesis body: capsules (ray cast) or tapered (round cones and ellipsoids, "
        "rendered as convex hulls) (default capsules)",
    )
    m.add_argument(
        "--ring-distance",
        type=_ranged(float, "ring_distance"),
        default=2.5,
        help="metres from the capture box to the ring of cameras (default 2.5)",
    )
    m.add_argument(
        "--camera-heights",
        type=_heights,
        default=(0.9, 2.4),
        metavar="H1,H2",
        help="heights above the floor the cameras take in turn, metres (default 0.9,2.4)",
    )
    m.add_argument(
        "--image-size", type=_image_size, default=(640, 480), metavar="WxH", help="image size (default 640x480)"
    )
    m.add_argument(
        "--speckle",
        type=_ranged(float, "speckle"),
        default=0.0,
        help="fraction of all pixels flipped at random per camera and frame, e.g. 0.005 (default 0)",
    )
    m.add_argument(
        "--erode-dilate",
        type=_ranged(int, "erode_dilate_px"),
        default=0,
        metavar="PX",
        help="erode or dilate (at random per camera, once per scene) each silhouette by PX pixels (default 0)",
    )
    m.add_argument(
        "--holes",
        type=_ranged(int, "holes"),
        default=0,
        help="holes punched into each camera's silhouette per frame, 3 px to 1.5 %% of the image width (default 0)",
    )
    m.add_argument(
        "--shadows", action="store_true", help="add shadow-like blobs on the floor at the feet to the silhouettes"
    )
    m.add_argument(
        "--desync",
        type=_count,
        default=0,
        metavar="N",
        help="N cameras (chosen with the seed) see the previous frame's body: one frame late (default 0)",
    )
    m.add_argument(
        "--heading",
        type=float,
        default=0.0,
        metavar="DEG",
        help="turn the whole motion by DEG degrees about the vertical through the first frame's centre: the "
        "subject faces another way in the same rig, the truth turns with it (default 0)",
    )
    m.set_defaults(func=cmd_from_mocap)

    v = ssub.add_parser("from-video", help="carve real footage into a scene")
    v.add_argument(
        "--rig",
        required=True,
        nargs="+",
        help="rig file(s), cameras in --camera order: .npz, .yaml/.yml/.xml (this project's or an OpenCV "
        "calibration) or an Anipose calibration.toml; several files (one camera each) make one rig; "
        "lens distortion is honoured (see `wombat rig check`)",
    )
    v.add_argument(
        "--rig-unit",
        default="m",
        help="length unit of the rig's translations: m, cm, mm or metres per unit (default m)",
    )
    v.add_argument(
        "--camera",
        action="append",
        required=True,
        help="one per camera, in rig order: a folder of images or a video file",
    )
    v.add_argument(
        "--background",
        action="append",
        help="per camera, footage of the empty scene (default: median over the recording)",
    )
    v.add_argument("--bounds", type=_bounds, required=True, help="capture volume 'x0 y0 z0 x1 y1 z1' in metres")
    v.add_argument("--out", required=True)
    v.add_argument("--voxel", type=float, default=0.02)
    v.add_argument("--fps", type=float, default=30.0)
    v.add_argument("--method", choices=("median", "mog2"), default="median")
    v.add_argument("--threshold", type=float, default=30.0)
    v.add_argument("--min-views", type=int)
    v.add_argument("--force", action="store_true", help=FORCE_HELP)
    v.set_defaults(func=cmd_from_video)

    e = ssub.add_parser("export-npz", help="write a scene's volumes as a plain .npz")
    e.add_argument("scene", help="scene folder or .h5 sequence")
    e.add_argument("out")
    e.set_defaults(func=cmd_export_npz)

    i = ssub.add_parser("import-npz", help="make a scene folder from a plain volumes .npz")
    i.add_argument("file")
    i.add_argument("--truth", help="joint truth .npz (DESIGN.md format)")
    i.add_argument("--out", required=True, help="scene folder to write (missing or empty; see --force)")
    i.add_argument("--force", action="store_true", help=FORCE_HELP)
    i.set_defaults(func=cmd_import_npz)

    snap = ssub.add_parser("snapshot", help="PNG of one frame: front and side views with the truth joints")
    snap.add_argument("scene")
    snap.add_argument("--frame", type=int, default=0)
    snap.add_argument("--out", required=True)
    snap.add_argument("--scale", type=int, default=3, help="pixels per voxel (default 3)")
    snap.set_defaults(func=cmd_snapshot)

    info = ssub.add_parser("info", help="print a scene's description")
    info.add_argument("scene")
    info.set_defaults(func=cmd_info)
