"""Scenes: volume sequences with known truth, made from real motion capture.

A *scene folder* holds everything the tracker and the evaluation need::

    scene.json     what it is: source, frames, fps, voxel size, cameras, noise, seed,
                   software version, statistics
    volumes.h5     the occupancy grids (core.volume.sequence)
    truth.npz      the truth joints, DESIGN.md format: joints (T, 15, 3), names, fps
    rig.yaml       the camera rig (OpenCV YAML)

:func:`scene_from_joints` is the road of thesis 2.2 with a virtual studio:
the joints of each frame drive the capsule body of :mod:`core.volume.surface`,
the rig's cameras see its silhouettes (ray cast), the silhouettes are carved
into the grid. Options make the scene as varied and as hard as real data:
other subjects and another body construction (:mod:`core.volume.bodies`),
other rigs, the errors of background subtraction (:mod:`core.volume.render`),
a dropped camera, cameras out of sync, a calibration error of the rig used for
carving.
:func:`scene_from_footage` takes real footage the same road from its images.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from core.errors import VolumeFileError
from core.fileio import atomic_write_text, read_regular_bytes
from core.volume.cameras import CameraRig, load_rig, ring_rig
from core.volume.carve import carve
from core.volume.grid import GridSpec, max_voxels, sane_fps, sane_voxel_size, voxel_limit_message
from core.volume.bodies import BODIES, SUBJECTS, body_from_joints, subject_joints
from core.volume.render import (
    add_shadows,
    erode_dilate,
    noisy_silhouettes,
    punch_holes,
    render_body_silhouettes,
    speckle,
)
from core.volume.npz import import_npz_to_sequence
from core.volume.sequence import VolumeSequence, VolumeSequenceWriter
from core.volume.surface import EVAL_JOINTS

SCENE_FILES = {"description": "scene.json", "volumes": "volumes.h5", "truth": "truth.npz", "rig": "rig.yaml"}


def software_version() -> str:
    try:
        from importlib.metadata import version

        return version("wombat")
    except Exception:  # not installed (running from a checkout)
        return "unknown"


#: the ranges of :class:`SceneOptions`' numbers (inclusive)
RANGES = {
    "image_size": (16, 16384),
    "ring_distance": (0.3, 100.0),
    "camera_heights": (0.0, 20.0),
    "speckle": (0.0, 0.5),
    "erode_dilate_px": (0, 20),
    "holes": (0, 1000),
}


@dataclass(frozen=True)
class SceneOptions:
    """How a scene is synthesised.

    Attributes
    ----------
    voxel_size : float
        Metres (default 2 cm).
    n_cameras : int
        Cameras on the ring (default 8).
    image_size : (int, int)
        Width, height in pixels.
    noise : float
        Silhouette noise level in [0, 1] (:func:`core.volume.render.noisy_silhouettes`).
    drop_camera : int or None
        Index of a camera whose images are lost: it is left out of the carving.
    calibration_error_deg : float
        Std. dev. of a rotation error (degrees) of each camera of the rig used
        for carving; the cameras also move by ``calibration_error_deg`` cm.
    min_views : int or None
        Cameras that must see a voxel inside their silhouette (default: all used).
    margin : float
        Space around the motion's extent, metres.
    seed : int
        Seed of the noise, calibration error and of every random choice below.
    subject : str
        Whose body (:data:`core.volume.bodies.SUBJECTS`): ``"average"``, ``"slim"``,
        ``"heavy"`` (radius factors per segment group) or ``"child"`` (a child's
        skeleton and radii: the truth joints themselves change,
        :func:`core.volume.bodies.child_joints`).
    body : str
        ``"capsules"`` (ray cast) or ``"tapered"`` (round cones and ellipsoids,
        rendered as convex hulls of their projected surfaces).
    ring_distance : float
        Metres from the capture box to the ring of cameras (:func:`core.volume.cameras.ring_rig`).
    camera_heights : tuple of float
        Heights above the box's floor, metres, the cameras take in turn.
    speckle : float
        Fraction of all pixels flipped at random, per camera and frame (0.005 = 0.5 %).
    erode_dilate_px : int
        Each camera's silhouettes eroded or dilated (chosen at random per camera,
        once per scene) by that many pixels.
    holes : int
        Holes punched per camera and frame into the silhouette (:func:`core.volume.render.punch_holes`).
    shadows : bool
        Shadow-like blobs on the floor at the feet added to every silhouette
        (:func:`core.volume.render.add_shadows`).
    desync_cameras : int
        That many cameras (chosen at random) see the previous frame's body: one
        frame late (frame 0 sees frame 0).
    heading_deg : float
        The whole motion turned by this many degrees about the vertical axis
        through the first frame's centre (:func:`turn_joints`): the subject
        faces another way in the same rig, and the truth turns with it.
    """

    voxel_size: float = 0.02
    n_cameras: int = 8
    image_size: tuple = (640, 480)
    noise: float = 0.0
    drop_camera: int | None = None
    calibration_error_deg: float = 0.0
    min_views: int | None = None
    margin: float = 0.3
    seed: int = 0
    subject: str = "average"
    body: str = "capsules"
    ring_distance: float = 2.5
    camera_heights: tuple = (0.9, 2.4)
    speckle: float = 0.0
    erode_dilate_px: int = 0
    holes: int = 0
    shadows: bool = False
    desync_cameras: int = 0
    heading_deg: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.voxel_size) and 0.002 <= self.voxel_size <= 0.5):
            raise ValueError(f"voxel size must be from 0.002 to 0.5 m, got {self.voxel_size}")
        if not 2 <= self.n_cameras <= 64:
            raise ValueError(f"cameras must be from 2 to 64, got {self.n_cameras}")
        if not 0.0 <= self.noise <= 1.0:
            raise ValueError(f"silhouette noise must be in [0, 1], got {self.noise}")
        if self.drop_camera is not None and not 0 <= self.drop_camera < self.n_cameras:
            raise ValueError(f"drop_camera must be a camera index from 0 to {self.n_cameras - 1}")
        if self.calibration_error_deg < 0:
            raise ValueError("calibration error must be >= 0")
        used = self.n_cameras - (self.drop_camera is not None)
        if self.min_views is not None and not 1 <= self.min_views <= used:
            raise ValueError(f"min_views must be from 1 to {used} (cameras used for carving)")
        if self.subject not in SUBJECTS:
            raise ValueError(f"subject must be one of {', '.join(SUBJECTS)}, got {self.subject!r}")
        if self.body not in BODIES:
            raise ValueError(f"body must be one of {', '.join(BODIES)}, got {self.body!r}")
        lo, hi = RANGES["image_size"]
        size = _numbers("image_size", self.image_size, 2, 2)
        if not all(float(n).is_integer() and lo <= n <= hi for n in size):
            raise ValueError(
                f"image_size must be two whole numbers of pixels (width, height) from {lo} to {hi}, "
                f"got {self.image_size!r}"
            )
        object.__setattr__(self, "image_size", tuple(int(n) for n in size))
        lo, hi = RANGES["ring_distance"]
        if not (_is_number(self.ring_distance) and lo <= self.ring_distance <= hi):
            raise ValueError(
                f"ring_distance must be from {lo:g} to {hi:g} m (from the capture box), got {self.ring_distance!r}"
            )
        lo, hi = RANGES["camera_heights"]
        heights = _numbers("camera_heights", self.camera_heights, 1, 64)
        if not all(lo <= h <= hi for h in heights):
            raise ValueError(
                f"camera_heights must be from {lo:g} to {hi:g} m above the floor, got {self.camera_heights!r}"
            )
        object.__setattr__(self, "camera_heights", tuple(float(h) for h in heights))
        lo, hi = RANGES["speckle"]
        if not (_is_number(self.speckle) and lo <= self.speckle <= hi):
            raise ValueError(f"speckle must be a fraction of pixels from {lo:g} to {hi:g}, got {self.speckle!r}")
        _whole("erode_dilate_px", self.erode_dilate_px, *RANGES["erode_dilate_px"])
        _whole("holes", self.holes, *RANGES["holes"])
        if not isinstance(self.shadows, (bool, np.bool_)):
            raise ValueError(f"shadows must be true or false, got {self.shadows!r}")
        object.__setattr__(self, "shadows", bool(self.shadows))
        _whole("desync_cameras", self.desync_cameras, 0, used, "(cameras used for carving)")
        if not _is_number(self.heading_deg):
            raise ValueError(f"heading_deg must be a finite number of degrees, got {self.heading_deg!r}")
        object.__setattr__(self, "heading_deg", float(self.heading_deg))


def turn_joints(joints, degrees: float) -> np.ndarray:
    """Joints ``(T, J, 3)`` turned by ``degrees`` about the vertical axis through the first frame's centre."""
    joints = np.asarray(joints, dtype=float)
    if not degrees:
        return joints
    a = np.deg2rad(degrees)
    c, s = np.cos(a), np.sin(a)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = np.array([*np.nanmean(joints[0], axis=0)[:2], 0.0])
    return (joints - centre) @ R.T + centre


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and bool(np.isfinite(v))


def _numbers(name: str, v, lo: int, hi: int) -> list:
    """``v`` as a list of finite numbers, ``lo`` to ``hi`` of them, or a ValueError naming ``name``."""
    if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or not lo <= len(v) <= hi:
        count = f"{lo}" if lo == hi else f"{lo} to {hi}"
        raise ValueError(f"{name} must be {count} numbers, got {v!r}")
    if not all(_is_number(x) for x in v):
        raise ValueError(f"{name} must be finite numbers, got {v!r}")
    return [float(x) for x in v]


def _whole(name: str, v, lo: int, hi: int, why: str = "") -> None:
    if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and lo <= v <= hi):
        raise ValueError(f"{name} must be a whole number from {lo} to {hi}{' ' + why if why else ''}, got {v!r}")


def scene_bounds(joints: np.ndarray, voxel_size: float, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """A world box around all joints of all frames (floor included), snapped to the voxel size."""
    J = np.asarray(joints, dtype=float).reshape(-1, 3)
    J = J[np.all(np.isfinite(J), axis=1)]
    lo = J.min(axis=0) - margin
    hi = J.max(axis=0) + margin
    lo[2] = min(J[:, 2].min() - 0.15, 0.0)  # feet reach below the ankles
    hi[2] = J[:, 2].max() + 0.25  # the head reaches above its centre
    lo = np.floor(lo / voxel_size) * voxel_size
    hi = np.ceil(hi / voxel_size) * voxel_size
    return lo, hi


def _check_grid(spec: GridSpec, fps: float) -> None:
    """Refuse, before any work, a scene grid over the voxel cap or a frame rate that cannot be right."""
    problem = voxel_limit_message(spec.shape, max_voxels())
    if problem:
        raise ValueError(f"the scene's grid has {problem}")
    problem = sane_fps(fps)
    if problem:
        raise ValueError(problem)


def _no_voxels(T: int, counts) -> str | None:
    """Why a carved scene is useless (not one occupied voxel in any frame), or None."""
    if T and int(np.max(counts)) == 0:
        return (
            f"carving gave not one occupied voxel in any of the {T} frames: the cameras do not see the "
            f"capture volume (check the rig's K, R and t against the bounds) or the silhouettes are empty"
        )
    return None


def _write_json_atomic(path: Path, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2) + "\n")


def _prepare_folder(out: Path) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise VolumeFileError("exists and is not a folder", out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def scene_from_joints(
    joints,
    fps: float,
    out,
    options: SceneOptions = SceneOptions(),
    description: dict | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Synthesise a scene folder from truth joints ``(T, 15, 3)`` (metres, z up).

    Frames are rendered, carved and written one at a time (memory stays flat
    however long the sequence). Returns the scene description (also written
    to ``scene.json``). With ``options.subject == "child"`` the scene's truth
    (``truth.npz``) is the child's joints made from these
    (:func:`core.volume.bodies.child_joints`), not these.
    """
    from core.mocap import save_truth_npz

    joints = np.asarray(joints, dtype=float)
    if joints.ndim != 3 or joints.shape[1:] != (15, 3) or len(joints) == 0:
        raise ValueError(f"joints must be (T, 15, 3) with T >= 1, got {joints.shape}")
    if not np.all(np.isfinite(joints)):
        raise ValueError("truth joints contain NaN (gaps); fill or cut them before making a scene")
    o = options
    joints = subject_joints(joints, o.subject)  # a child's skeleton replaces the recorded one, truth included
    joints = turn_joints(joints, o.heading_deg)
    lo, hi = scene_bounds(joints, o.voxel_size, o.margin)
    spec = GridSpec.from_bounds(lo, hi, o.voxel_size)
    _check_grid(spec, fps)
    out = _prepare_folder(out)
    rng = np.random.default_rng(o.seed)
    rig = ring_rig(
        spec.bounds()[0],
        spec.bounds()[1],
        n_cameras=o.n_cameras,
        size=o.image_size,
        distance=o.ring_distance,
        heights=o.camera_heights,
    )
    used = [c for c in range(rig.n_cameras) if c != o.drop_camera]
    carve_rig = rig.subset(used)
    if o.calibration_error_deg > 0:
        carve_rig = carve_rig.perturbed(rng, o.calibration_error_deg, o.calibration_error_deg * 0.01)
    errors = _SilhouetteErrors(o, rig, used, joints)
    T = len(joints)
    counts = np.empty(T, dtype=np.int64)
    occ = np.empty(spec.shape, dtype=np.uint8)
    t0 = time.perf_counter()
    meta = {
        "kind": "synthetic scene",
        "options": {**asdict(o), "image_size": list(o.image_size), "camera_heights": list(o.camera_heights)},
        "cameras": {"n": rig.n_cameras, "used_for_carving": used, "file": SCENE_FILES["rig"], **errors.description()},
        "software": {"wombat": software_version()},
        **(description or {}),
    }
    late = np.zeros(rig.n_cameras, dtype=bool)
    late[errors.desync] = True
    with VolumeSequenceWriter(out / SCENE_FILES["volumes"], spec, fps, meta) as writer:
        previous = None
        for k in range(T):
            clean = errors.shadowed(render_body_silhouettes(rig, body_from_joints(joints[k], o.body, o.subject)), k)
            if late.any():  # the late cameras see the previous frame's body (frame 0: its own)
                current = clean
                clean = np.where(late[:, None, None], current if previous is None else previous, current)
                previous = current
            sil = clean[used]
            if o.noise > 0:
                sil = noisy_silhouettes(sil, rng, o.noise)
            sil = errors.corrupt(sil)
            carve(sil, carve_rig, spec, min_views=o.min_views, out=occ)
            counts[k] = int(occ.sum())
            writer.append(occ)
            if progress is not None:
                progress(k + 1, T)
        problem = _no_voxels(T, counts)
        if problem:  # raised inside the with block: no volumes.h5 is left behind
            raise VolumeFileError(problem, out / SCENE_FILES["volumes"])
    elapsed = time.perf_counter() - t0
    save_truth_npz(out / SCENE_FILES["truth"], joints, list(EVAL_JOINTS), fps)
    rig.save(out / SCENE_FILES["rig"])
    body_voxels = _body_voxels(joints, spec, every=max(1, T // 10), body=o.body, subject=o.subject)
    desc = {
        **meta,
        "frames": T,
        "fps": float(fps),
        "grid": {
            "shape": list(spec.shape),
            "origin": list(map(float, spec.origin)),
            "voxel_size": float(spec.voxel_size),
        },
        "files": SCENE_FILES,
        "stats": {
            "occupied_voxels_mean": float(counts.mean()),
            "occupied_voxels_min": int(counts.min()),
            "occupied_voxels_max": int(counts.max()),
            "body_voxels_mean": float(body_voxels),
            "hull_inflation": float(counts.mean() / body_voxels) if body_voxels else None,
            "seconds": round(elapsed, 2),
            "frames_per_s": round(T / elapsed, 2) if elapsed > 0 else None,
        },
    }
    _write_json_atomic(out / SCENE_FILES["description"], desc)
    return desc


class _SilhouetteErrors:
    """The scene's silhouette errors beyond ``noise``: their random choices, made once per scene from the
    seed (each from its own stream, so that a scene without them is the scene it always was)."""

    def __init__(self, o: SceneOptions, rig: CameraRig, used: list, joints: np.ndarray):
        self.o = o
        self.rig_used = rig.subset(used)
        ss = np.random.SeedSequence(o.seed).spawn(4)
        self.rng = np.random.default_rng(ss[0])  # per frame: holes, speckle
        n = rig.n_cameras
        self.erode_dilate = np.zeros(n, dtype=int)  # per camera of the rig: + dilated, - eroded
        if o.erode_dilate_px:
            self.erode_dilate = o.erode_dilate_px * np.random.default_rng(ss[1]).choice((-1, 1), size=n)
        self.desync = []
        if o.desync_cameras:
            self.desync = sorted(
                int(c) for c in np.random.default_rng(ss[2]).choice(used, o.desync_cameras, replace=False)
            )
        self.rig = rig
        self.used = used
        self.light = None
        if o.shadows:
            a = np.random.default_rng(ss[3]).uniform(0.0, 2 * np.pi)
            self.light = np.array([np.cos(a), np.sin(a)])
            ankles = joints[:, [EVAL_JOINTS.index("ankle_l"), EVAL_JOINTS.index("ankle_r")]]
            # the floor: z = 0 in motion capture, or below the lowest ankle where a file's floor is off
            self.floor = float(min(0.0, ankles[..., 2].min() - 0.05))
            self.ankles = ankles

    def description(self) -> dict:
        """What scene.json's ``cameras`` records of the random choices."""
        out = {}
        if self.o.erode_dilate_px:
            out["erode_dilate_px"] = [int(p) for p in self.erode_dilate]
        if self.o.desync_cameras:
            out["desync"] = self.desync
        if self.o.shadows:
            out["shadows"] = {"floor": self.floor, "light_direction": [float(x) for x in self.light]}
        return out

    def shadowed(self, sil: np.ndarray, k: int) -> np.ndarray:
        """Frame ``k``'s silhouettes of every camera, with the shadows at the feet where asked."""
        if self.light is None:
            return sil
        return add_shadows(sil, self.rig, self.ankles[k], self.floor, self.light)

    def corrupt(self, sil: np.ndarray) -> np.ndarray:
        """The used cameras' silhouettes eroded or dilated, holed and speckled, where asked."""
        o = self.o
        if o.erode_dilate_px:
            sil = erode_dilate(sil, self.erode_dilate[self.used])
        if o.holes:
            sil = punch_holes(sil, self.rng, o.holes)
        if o.speckle > 0:
            sil = speckle(sil, self.rng, o.speckle)
        return sil


def _body_voxels(
    joints: np.ndarray, spec: GridSpec, every: int, body: str = "capsules", subject: str = "average"
) -> float:
    """Mean number of voxel centres inside the synthesis body (sampled every ``every`` frames)."""
    n = []
    v = spec.voxel_size
    for k in range(0, len(joints), every):
        caps = body_from_joints(joints[k], body, subject)
        lo, hi = caps.bounds()
        i0 = np.maximum(np.floor((lo - spec.origin) / v).astype(int), 0)
        i1 = np.minimum(np.ceil((hi - spec.origin) / v).astype(int) + 1, spec.shape)
        axes = [spec.origin[d] + v * np.arange(i0[d], i1[d]) for d in range(3)]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        n.append(int(caps.contains(pts).sum()))
    return float(np.mean(n)) if n else 0.0


def scene_from_mocap(
    path,
    out,
    fps: float = 30.0,
    start: int = 0,
    frames: int | None = None,
    options: SceneOptions = SceneOptions(),
    progress=None,
) -> dict:
    """Make a scene folder from a motion-capture file (BVH, ASF/AMC, C3D or truth .npz).

    ``start`` and ``frames`` count frames at the scene's ``fps`` (after resampling).
    """
    from core.mocap import load_eval_joints

    joints, _names, fps = load_eval_joints(path, fps=fps)
    if not 0 <= start < len(joints):
        raise ValueError(f"start frame {start} is outside the {len(joints)} frames at {fps:g} fps")
    if frames is not None and frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    joints = joints[start : None if frames is None else start + frames]
    description = {
        "source": {
            "file": str(Path(path).resolve()),
            "start": int(start),
            "frames": int(len(joints)),
            "fps": float(fps),
        },
        "command": " ".join(sys.argv),
    }
    return scene_from_joints(joints, fps, out, options, description, progress)


def load_scene(folder) -> dict:
    """Read a scene's description, checking that its files are there."""
    folder = Path(folder)
    desc_path = folder / SCENE_FILES["description"]
    if not desc_path.exists():
        raise VolumeFileError(f"not a scene folder: {SCENE_FILES['description']} is missing", folder)
    data = read_regular_bytes(desc_path, VolumeFileError, "scene description")
    try:
        desc = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise VolumeFileError(f"unreadable scene description ({exc})", desc_path) from None
    if not isinstance(desc, dict):
        raise VolumeFileError("the scene description is not a JSON object", desc_path)
    missing = [SCENE_FILES[k] for k in ("volumes",) if not (folder / SCENE_FILES[k]).is_file()]
    if missing:
        raise VolumeFileError(f"scene files missing: {', '.join(missing)}", folder)
    return desc


def scene_from_footage(
    rig_path,
    camera_paths: Sequence,
    out,
    bounds,
    voxel_size: float = 0.02,
    fps: float = 30.0,
    background_paths: Sequence | None = None,
    method: str = "median",
    threshold: float = 30.0,
    min_views: int | None = None,
    background_samples: int = 50,
    progress=None,
) -> dict:
    """Carve real footage into a scene folder (no truth).

    Parameters
    ----------
    rig_path : path
        The calibrated rig (``.yaml`` or ``.npz``); cameras in the same order as ``camera_paths``.
    camera_paths : sequence of paths
        Per camera, a folder of images or a video file; all with the same number of frames.
    out : path
        The scene folder to write.
    bounds : (lo, hi)
        The capture volume, world metres.
    background_paths : sequence of paths, optional
        Per camera, footage of the empty scene (clean plates). Without them the
        background is the median over ``background_samples`` frames spread
        through the recording, which fails where the person stands still.
    method, threshold : see :class:`core.volume.footage.BackgroundModel`.
    """
    from core.volume.footage import BackgroundModel, CameraSource

    problem = sane_voxel_size(voxel_size)
    if problem:
        raise ValueError(problem)
    spec = GridSpec.from_bounds(np.asarray(bounds[0], float), np.asarray(bounds[1], float), voxel_size)
    _check_grid(spec, fps)
    rig: CameraRig = load_rig(rig_path)
    sources = [CameraSource(p) for p in camera_paths]
    if len(sources) != rig.n_cameras:
        raise VolumeFileError(f"{len(sources)} cameras of footage for a rig of {rig.n_cameras}", rig_path)
    T = min(len(s) for s in sources)
    if T == 0:
        raise VolumeFileError("the footage has no frames", camera_paths[0])
    if background_paths:
        plates = [np.array(list(CameraSource(p).frames())) for p in background_paths]
    else:
        pick = np.unique(np.linspace(0, T - 1, min(background_samples, T)).astype(int))
        plates = [np.array(list(s.frames(pick))) for s in sources]
    model = BackgroundModel(method, threshold).fit(plates)
    for c, p in enumerate(plates):
        w, h = (int(x) for x in rig.sizes[c])
        if p.shape[1:3] != (h, w):
            raise VolumeFileError(f"images are {p.shape[2]}x{p.shape[1]}, the rig says {w}x{h}", camera_paths[c])
    out = _prepare_folder(out)
    meta = {
        "kind": "footage",
        "cameras": {"n": rig.n_cameras, "file": SCENE_FILES["rig"]},
        "source": {
            "cameras": [str(Path(p).resolve()) for p in camera_paths],
            "background": [str(Path(p).resolve()) for p in background_paths or []],
            "method": method,
            "threshold": threshold,
        },
        "software": {"wombat": software_version()},
        "command": " ".join(sys.argv),
    }
    counts = []
    occ = np.empty(spec.shape, dtype=np.uint8)
    streams = [s.frames() for s in sources]
    with VolumeSequenceWriter(out / SCENE_FILES["volumes"], spec, fps, meta) as writer:
        for k in range(T):
            images = [next(s) for s in streams]  # cameras may differ in image size
            carve(model.silhouettes(images), rig, spec, min_views=min_views, out=occ)
            counts.append(int(occ.sum()))
            writer.append(occ)
            if progress is not None:
                progress(k + 1, T)
        problem = _no_voxels(T, counts)
        if problem:  # raised inside the with block: no volumes.h5 is left behind
            raise VolumeFileError(problem, out / SCENE_FILES["volumes"])
    rig.save(out / SCENE_FILES["rig"])
    desc = {
        **meta,
        "frames": T,
        "fps": float(fps),
        "files": {k: v for k, v in SCENE_FILES.items() if k != "truth"},
        "grid": {
            "shape": list(spec.shape),
            "origin": list(map(float, spec.origin)),
            "voxel_size": float(spec.voxel_size),
        },
        "stats": {"occupied_voxels_mean": float(np.mean(counts))},
    }
    _write_json_atomic(out / SCENE_FILES["description"], desc)
    return desc


def scene_from_npz(npz_path, out, truth_path=None) -> dict:
    """A scene folder from plain interchange files: volumes ``.npz`` and optional truth ``.npz``."""
    from core.mocap import load_truth_npz, save_truth_npz

    truth = load_truth_npz(truth_path) if truth_path is not None else None
    out = _prepare_folder(out)
    meta = {
        "kind": "imported",
        "source": {
            "volumes": str(Path(npz_path).resolve()),
            "truth": None if truth_path is None else str(Path(truth_path).resolve()),
        },
        "software": {"wombat": software_version()},
        "command": " ".join(sys.argv),
    }
    n = import_npz_to_sequence(npz_path, out / SCENE_FILES["volumes"], meta)
    with VolumeSequence(out / SCENE_FILES["volumes"]) as seq:
        spec, fps = seq.spec, seq.fps
    files = {"description": SCENE_FILES["description"], "volumes": SCENE_FILES["volumes"]}
    if truth is not None:
        if truth.n_frames != n:
            raise VolumeFileError(f"the truth has {truth.n_frames} frames, the volumes {n}", truth_path)
        save_truth_npz(out / SCENE_FILES["truth"], truth.positions, list(truth.names), truth.fps)
        files["truth"] = SCENE_FILES["truth"]
    desc = {
        **meta,
        "frames": n,
        "fps": float(fps),
        "files": files,
        "grid": {"shape": list(spec.shape), "origin": list(spec.origin), "voxel_size": spec.voxel_size},
    }
    _write_json_atomic(out / SCENE_FILES["description"], desc)
    return desc


class Frames:
    """Frames of any volume source — a scene folder, an ``.h5`` sequence or a plain ``.npz`` —
    with ``len``, ``frame(k) -> VoxelGrid``, ``fps``, ``spec``, ``voxel_size`` and ``close``.

    An ``.h5`` sequence is read a frame at a time; a plain ``.npz`` is read once
    and held packed (:class:`core.volume.npz.NpzFrames`), never as one array.
    ``max_voxels`` caps the voxels of a frame (default
    :func:`core.volume.grid.max_voxels`: ``WOMBAT_MAX_VOXELS``, else 64 million).
    """

    def __init__(self, path, max_voxels: int | None = None):
        self.path = Path(path)
        if self.path.suffix.lower() == ".npz":
            from core.volume.npz import NpzFrames

            self._src = NpzFrames(self.path, max_voxels=max_voxels)
        else:
            self._src = open_volumes(self.path, max_voxels=max_voxels)
        self.fps = float(self._src.fps)
        self.spec = self._src.spec
        self.voxel_size = float(self._src.spec.voxel_size)

    def __len__(self) -> int:
        return len(self._src)

    def frame(self, k: int):
        return self._src.frame(k)

    def first_occupied(self, start: int = 0, stop: int | None = None) -> int | None:
        """The first frame in ``start .. stop - 1`` with an occupied voxel, or None when all are empty.

        Cheap for a normal recording (an ``.h5`` is read until the first such frame, usually one).
        """
        return self._src.first_occupied(start, stop)

    def check_not_empty(self, start: int = 0, stop: int | None = None) -> None:
        """Refuse (:class:`VolumeFileError` naming the file) a range of frames none of which holds a voxel.

        A single empty frame can be real (the subject out of view); every frame of the range empty
        means there is nothing to track: the carving failed (cameras that do not see the capture
        volume, a wrong calibration, empty silhouettes) or the file is not what it claims.
        """
        n = len(self)
        stop = n if stop is None else min(int(stop), n)
        start = max(0, int(start))
        if start >= stop or self.first_occupied(start, stop) is not None:
            return
        which = f"all {n} frames" if (start, stop) == (0, n) else f"frames {start} to {stop - 1} (of {n})"
        raise VolumeFileError(
            f"{which} are empty: not one occupied voxel in a grid of "
            f"{' x '.join(map(str, self.spec.shape))}; nothing to track (was the scene "
            f"carved with cameras that see the capture volume?)",
            self.path,
        )

    def close(self) -> None:
        self._src.close()

    def __enter__(self) -> "Frames":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_volumes(path, max_voxels: int | None = None) -> VolumeSequence:
    """The volume sequence of a scene folder, or of a ``.h5`` sequence file (``max_voxels``: see VolumeSequence)."""
    path = Path(path)
    if path.is_dir():
        load_scene(path)
        path = path / SCENE_FILES["volumes"]
    return VolumeSequence(path, max_voxels=max_voxels)
