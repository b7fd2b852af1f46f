"""Calibrated camera rigs, OpenCV conventions.

A rig holds ``C`` pinhole cameras: intrinsics ``K (C, 3, 3)``, extrinsics
``R (C, 3, 3)``, ``t (C, 3)`` with ``x_cam = R · x_world + t`` (camera looks
along its +z, image x to the right, y down), and one image ``size`` (width,
height) in pixels. Lens distortion is not modelled (virtual rigs have none;
undistort real footage first).

Files: ``.npz`` with keys ``K, R, t, size`` (and optional ``names``), or
OpenCV YAML (``cv2.FileStorage``) with ``num_cameras``, ``image_width``,
``image_height`` and per camera ``K_<i>``, ``R_<i>`` (or a Rodrigues vector
``rvec_<i>``) and ``t_<i>``.

Every rig — read from a file or built in code — is checked camera by camera
(the error names the camera): ``K`` finite, upper triangular with last row
``(0, 0, 1)``, focal lengths from :data:`MIN_FOCAL_PX` to
:data:`MAX_FOCAL_PX` pixels; ``R`` a rotation (orthonormal and ``det R = +1``
within :data:`ROTATION_TOLERANCE`); ``t`` finite; the image size whole
numbers from 1 to :data:`MAX_IMAGE_SIDE` pixels; at most :data:`MAX_CAMERAS`
cameras. A zero camera matrix or a focal length of 0 would carve nothing, or
everything, without a word. Rig files are read through
:func:`core.fileio.read_regular_bytes` (regular files only, at most
``WOMBAT_MAX_FILE_MB``), and an ``.npz``'s array sizes are checked on their
headers before any array is read.
"""

from __future__ import annotations

import io
import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.errors import RigFileError
from core.fileio import NPZ_ERRORS, atomic_write_bytes, atomic_write_text, read_regular_bytes
from core.model.rotations import euler_zyx

#: At most this many cameras in a rig.
MAX_CAMERAS = 1000
#: Image width and height, pixels: from 1 to this.
MAX_IMAGE_SIDE = 100_000
#: Focal lengths ``fx, fy`` (pixels) a camera may have: a focal length below a pixel is a field of
#: view over 179 degrees, one over a million pixels a telescope.
MIN_FOCAL_PX = 1.0
MAX_FOCAL_PX = 1e6
#: How far ``R Rᵀ`` may be from the identity and ``det R`` from +1 (and ``K``'s last row from (0, 0, 1)).
ROTATION_TOLERANCE = 1e-6


def _camera_problem(K: np.ndarray, R: np.ndarray, t: np.ndarray) -> str | None:
    """What is wrong with one camera's ``K (3, 3)``, ``R (3, 3)``, ``t (3,)``, or None."""
    for a, what in ((K, "K"), (R, "R"), (t, "t")):
        if not np.all(np.isfinite(a)):
            return f"{what} contains NaN or infinite values"
    if np.any(np.abs(K[2] - (0.0, 0.0, 1.0)) > ROTATION_TOLERANCE) or abs(K[1, 0]) > ROTATION_TOLERANCE:
        return (
            f"K must be a camera matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]], got "
            f"{np.array2string(K, precision=6, separator=', ')}"
        )
    fx, fy = float(K[0, 0]), float(K[1, 1])
    if not (MIN_FOCAL_PX <= fx <= MAX_FOCAL_PX and MIN_FOCAL_PX <= fy <= MAX_FOCAL_PX):
        return f"focal lengths must be from {MIN_FOCAL_PX:g} to {MAX_FOCAL_PX:g} pixels, got fx={fx:g}, fy={fy:g}"
    if not np.allclose(R @ R.T, np.eye(3), rtol=0, atol=ROTATION_TOLERANCE):
        return "R must be a rotation (orthonormal)"
    det = float(np.linalg.det(R))
    if abs(det - 1.0) > ROTATION_TOLERANCE:
        return f"R must be a rotation, but its determinant is {det:g} (a reflection)"
    return None


@dataclass(frozen=True, eq=False)
class CameraRig:
    """``C`` calibrated pinhole cameras sharing one image size.

    Attributes
    ----------
    K : (C, 3, 3) ndarray
    R : (C, 3, 3) ndarray
    t : (C, 3) ndarray
    size : (2,) int ndarray
        Image width and height, pixels.
    names : tuple of str
    """

    K: np.ndarray
    R: np.ndarray
    t: np.ndarray
    size: np.ndarray
    names: tuple = field(default=())

    def __post_init__(self):
        try:
            K = np.asarray(self.K, dtype=float)
            R = np.asarray(self.R, dtype=float)
            t = np.asarray(self.t, dtype=float)
            size = np.asarray(self.size, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"camera rig needs numbers in K, R, t and size ({exc})") from None
        t = t.reshape(-1, 3) if t.size and t.size % 3 == 0 else t
        C = K.shape[0] if K.ndim == 3 else -1
        if K.shape != (C, 3, 3) or R.shape != (C, 3, 3) or t.shape != (C, 3) or C < 1:
            raise ValueError(f"camera rig needs K (C,3,3), R (C,3,3), t (C,3); got {K.shape}, {R.shape}, {t.shape}")
        if C > MAX_CAMERAS:
            raise ValueError(f"a rig has at most {MAX_CAMERAS} cameras, got {C}")
        if (
            size.shape != (2,)
            or not np.all(np.isfinite(size))
            or np.any(size != np.round(size))
            or np.any(size < 1)
            or np.any(size > MAX_IMAGE_SIDE)
        ):
            raise ValueError(
                f"image size must be (width, height), whole numbers from 1 to {MAX_IMAGE_SIDE} "
                f"pixels, got {self.size!r}"
            )
        size = size.astype(int)
        names = tuple(self.names) if len(self.names) else tuple(f"cam{i}" for i in range(C))
        if len(names) != C:
            raise ValueError(f"{len(names)} camera names for {C} cameras")
        if not all(isinstance(n, str) for n in names):
            raise ValueError("camera names must be strings")
        for i in range(C):
            problem = _camera_problem(K[i], R[i], t[i])
            if problem:
                raise ValueError(f"camera {i} ({names[i]!r}): {problem}")
        for name, value in (("K", K), ("R", R), ("t", t), ("size", size), ("names", names)):
            object.__setattr__(self, name, value)

    @property
    def n_cameras(self) -> int:
        return self.K.shape[0]

    @property
    def width(self) -> int:
        return int(self.size[0])

    @property
    def height(self) -> int:
        return int(self.size[1])

    def centres(self) -> np.ndarray:
        """Camera centres in the world, ``(C, 3)``: ``-Rᵀ t``."""
        return -np.einsum("cji,cj->ci", self.R, self.t)

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Project world points ``(N, 3)``: pixels ``(C, N, 2)`` (u, v) and depths ``(C, N)``."""
        X = np.asarray(points, dtype=float).reshape(-1, 3)
        cam = np.einsum("cij,nj->cni", self.R, X) + self.t[:, None, :]
        depth = cam[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uvw = np.einsum("cij,cnj->cni", self.K, cam)
            uv = uvw[..., :2] / uvw[..., 2:3]
        return uv, depth

    def subset(self, cameras) -> "CameraRig":
        """A rig of the cameras with the given indices."""
        idx = np.asarray(cameras, dtype=int)
        return CameraRig(self.K[idx], self.R[idx], self.t[idx], self.size, tuple(self.names[i] for i in idx))

    def perturbed(self, rng: np.random.Generator, rotation_deg: float = 0.5, translation_m: float = 0.01):
        """The rig with a small calibration error: each camera rotated and moved at random."""
        R, t = self.R.copy(), self.t.copy()
        for c in range(self.n_cameras):
            dR = euler_zyx(*np.radians(rng.normal(0.0, rotation_deg, 3)))
            R[c] = dR @ R[c]
            t[c] = t[c] + rng.normal(0.0, translation_m, 3)
        return CameraRig(self.K, R, t, self.size, self.names)

    def __eq__(self, other):
        if not isinstance(other, CameraRig):
            return NotImplemented
        return (
            self.names == other.names
            and np.array_equal(self.size, other.size)
            and all(
                np.allclose(a, b, rtol=0, atol=1e-12)
                for a, b in ((self.K, other.K), (self.R, other.R), (self.t, other.t))
            )
        )

    # -- files ---------------------------------------------------------------
    def save(self, path) -> None:
        """Write ``.npz`` or OpenCV ``.yaml``/``.yml``/``.xml`` (by extension), atomically."""
        path = Path(path)
        ext = path.suffix.lower()
        if ext not in (".npz", ".yaml", ".yml", ".xml"):
            raise RigFileError("unknown rig file type; use .npz, .yaml, .yml or .xml", path)
        if ext == ".npz":
            buf = io.BytesIO()
            np.savez(buf, K=self.K, R=self.R, t=self.t, size=self.size, names=np.array(self.names, dtype=str))
            atomic_write_bytes(path, buf.getvalue())
            return
        import cv2

        fs = cv2.FileStorage(ext, cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
        fs.write("num_cameras", self.n_cameras)
        fs.write("image_width", self.width)
        fs.write("image_height", self.height)
        for i in range(self.n_cameras):
            fs.write(f"name_{i}", self.names[i])
            fs.write(f"K_{i}", self.K[i])
            fs.write(f"R_{i}", self.R[i])
            fs.write(f"t_{i}", self.t[i].reshape(3, 1))
        atomic_write_text(path, fs.releaseAndGetString())


def load_rig(path) -> CameraRig:
    """Read a rig from ``.npz`` or OpenCV YAML/XML; :class:`RigFileError` on any problem."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in (".npz", ".yaml", ".yml", ".xml"):
        if not path.exists():
            raise RigFileError("no such file", path)
        raise RigFileError("unknown rig file type; expected .npz, .yaml, .yml or .xml", path)
    data = read_regular_bytes(path, RigFileError, "file")  # regular files only, bounded
    try:
        if ext == ".npz":
            return _load_npz(data, path)
        return _load_opencv(data, path)
    except RigFileError:
        raise
    except (ValueError, TypeError, OverflowError) as exc:  # CameraRig's own checks
        raise RigFileError(str(exc), path) from None


#: The most values each array of a rig ``.npz`` may declare (checked on its header before it is read).
_NPZ_MAX_VALUES = {"K": 9 * MAX_CAMERAS, "R": 9 * MAX_CAMERAS, "t": 3 * MAX_CAMERAS, "size": 2, "names": MAX_CAMERAS}


def _check_npz_headers(data: bytes, path: Path) -> None:
    """Refuse a rig ``.npz`` whose arrays declare more values than a rig can have, before numpy reads them."""
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        for info in zf.infolist():
            key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
            if key not in _NPZ_MAX_VALUES:
                continue
            with zf.open(info) as fh:
                version = np.lib.format.read_magic(fh)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
                elif version == (2, 0):
                    shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
                else:
                    raise RigFileError(f"{key} is a .npy of version {version}, expected 1.0 or 2.0", path)
            if dtype.hasobject:
                raise RigFileError("holds pickled objects, which are not allowed", path)
            n = math.prod(shape)
            if n > _NPZ_MAX_VALUES[key] or dtype.itemsize > 4 * 256:
                raise RigFileError(
                    f"{key} declares shape {shape} of {dtype}: more than a rig of at most "
                    f"{MAX_CAMERAS} cameras can hold",
                    path,
                )


def _load_npz(raw: bytes, path: Path) -> CameraRig:
    try:
        _check_npz_headers(raw, path)
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            missing = [k for k in ("K", "R", "t", "size") if k not in data.files]
            if missing:
                raise RigFileError(f"missing key(s) {', '.join(missing)}; expected K, R, t, size", path)
            arrays = {k: data[k] for k in ("K", "R", "t", "size")}
            names = tuple(str(n) for n in data["names"]) if "names" in data.files else ()
    except RigFileError:
        raise
    except NPZ_ERRORS as exc:
        if "pickle" in str(exc).lower():
            raise RigFileError("holds pickled objects, which are not allowed", path) from None
        raise RigFileError(f"not a valid .npz file ({exc.__class__.__name__}: {exc})", path) from None
    for k, a in arrays.items():
        if a.dtype.kind not in "fiu":
            raise RigFileError(f"{k} must be numeric, got dtype {a.dtype}", path)
    return CameraRig(arrays["K"], arrays["R"], arrays["t"], arrays["size"], names)


def _parse_opencv_yaml(text: str, path: Path) -> dict:
    """The subset of OpenCV's YAML that rig files use: ``key: scalar`` and ``!!opencv-matrix`` blocks.

    OpenCV's own parser (``cv2.FileStorage``) aborts the whole process on some
    malformed files, so untrusted rig files are read here instead.
    """
    lines = text.splitlines()
    if not lines or not lines[0].startswith("%YAML"):
        raise RigFileError("not an OpenCV YAML file (the first line should be %YAML:1.0)", path)
    out, i = {}, 1
    while i < len(lines):
        line = lines[i].split("#", 1)[0].rstrip() if not lines[i].lstrip().startswith(('"', "'")) else lines[i]
        i += 1
        if not line.strip() or line.strip() == "---":
            continue
        if line[0].isspace() or ":" not in line:
            raise RigFileError(f"line {i}: expected 'key: value'", path)
        key, _, value = line.partition(":")
        key, value = key.strip(), value.strip()
        if value.startswith("!!opencv-matrix"):
            fields, data = {}, None
            while i < len(lines) and (lines[i].startswith((" ", "\t")) or not lines[i].strip()):
                sub = lines[i].strip()
                i += 1
                if not sub:
                    continue
                k, _, v = sub.partition(":")
                k, v = k.strip(), v.strip()
                if k == "data":
                    while "]" not in v and i < len(lines):
                        v += " " + lines[i].strip()
                        i += 1
                    if not (v.startswith("[") and v.endswith("]")):
                        raise RigFileError(f"matrix {key!r}: data must be a [ ... ] list", path)
                    try:
                        data = np.array([float(x) for x in v[1:-1].replace(",", " ").split()])
                    except ValueError:
                        raise RigFileError(f"matrix {key!r}: data holds a non-number", path) from None
                else:
                    fields[k] = v
            try:
                rows, cols = int(fields["rows"]), int(fields["cols"])
            except (KeyError, ValueError):
                raise RigFileError(f"matrix {key!r} needs whole-number rows and cols", path) from None
            if data is None or rows < 0 or cols < 0 or data.size != rows * cols:
                raise RigFileError(f"matrix {key!r}: {0 if data is None else data.size} values for {rows}x{cols}", path)
            out[key] = data.reshape(rows, cols)
        else:
            if value.startswith(('"', "'")) and len(value) >= 2 and value[-1] == value[0]:
                out[key] = value[1:-1]
                continue
            try:
                out[key] = float(value)
            except ValueError:
                out[key] = value
    return out


def _parse_opencv_xml(data: bytes, path: Path) -> dict:
    """OpenCV's XML storage (``<opencv_storage>``), parsed safely (no entities, no network)."""
    from lxml import etree

    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise RigFileError("DOCTYPE and entities are not allowed", path)
    try:
        root = etree.fromstring(data, etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False))
    except etree.XMLSyntaxError as exc:
        raise RigFileError(f"not well-formed XML ({exc})", path) from None
    if root.tag != "opencv_storage":
        raise RigFileError("not an OpenCV XML file (root element should be <opencv_storage>)", path)
    out = {}
    for el in root:
        if not isinstance(el.tag, str):
            continue
        if el.get("type_id") == "opencv-matrix":
            try:
                rows, cols = int(el.findtext("rows")), int(el.findtext("cols"))
                values = np.array([float(x) for x in (el.findtext("data") or "").split()])
            except (TypeError, ValueError):
                raise RigFileError(f"matrix {el.tag!r}: bad rows, cols or data", path) from None
            if rows < 0 or cols < 0 or values.size != rows * cols:
                raise RigFileError(f"matrix {el.tag!r}: {values.size} values for {rows}x{cols}", path)
            out[el.tag] = values.reshape(rows, cols)
        else:
            text = (el.text or "").strip()
            try:
                out[el.tag] = float(text)
            except ValueError:
                out[el.tag] = text.strip('"')
    return out


def _load_opencv(data: bytes, path: Path) -> CameraRig:
    if not data.strip():
        raise RigFileError("the file is empty", path)
    if path.suffix.lower() == ".xml":
        fields = _parse_opencv_xml(data, path)
    else:
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise RigFileError("not UTF-8 text", path) from None
        fields = _parse_opencv_yaml(text, path)

    def real(key):
        v = fields.get(key)
        if not isinstance(v, float) or not np.isfinite(v):
            raise RigFileError(f"missing or non-numeric field {key!r}", path)
        return v

    def mat(key, shape):
        m = fields.get(key)
        if not isinstance(m, np.ndarray):
            raise RigFileError(f"missing matrix {key!r}", path)
        if m.size != int(np.prod(shape)):
            raise RigFileError(f"{key!r} has shape {m.shape}, expected {shape}", path)
        return m.reshape(shape)

    n = real("num_cameras")
    if n != int(n) or not 1 <= n <= MAX_CAMERAS:
        raise RigFileError(f"num_cameras must be a whole number from 1 to {MAX_CAMERAS}, got {n}", path)
    n = int(n)
    size = (real("image_width"), real("image_height"))
    K, R, t, names = [], [], [], []
    for i in range(n):
        K.append(mat(f"K_{i}", (3, 3)))
        if f"R_{i}" in fields:
            R.append(mat(f"R_{i}", (3, 3)))
        else:
            import cv2

            rvec = mat(f"rvec_{i}", (3, 1))
            if not np.all(np.isfinite(rvec)):
                raise RigFileError(f"'rvec_{i}' holds NaN or infinite values", path)
            R.append(cv2.Rodrigues(rvec)[0])
        t.append(mat(f"t_{i}", (3,)))
        name = fields.get(f"name_{i}")
        names.append(name if isinstance(name, str) and name else f"cam{i}")
    return CameraRig(np.array(K), np.array(R), np.array(t), np.array(size), tuple(names))


def look_at(centre, target, up=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """``R, t`` of a camera at ``centre`` looking at ``target`` with world ``up`` up in the image."""
    c = np.asarray(centre, dtype=float)
    z = np.asarray(target, dtype=float) - c
    if c.shape != (3,) or z.shape != (3,) or not np.all(np.isfinite(z)) or np.linalg.norm(z) < 1e-9:
        raise ValueError(f"a camera needs a finite centre and a target apart from it, got {centre!r}, {target!r}")
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("camera looks straight along the up direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ c


def ring_rig(
    lo, hi, n_cameras: int = 8, size=(640, 480), distance: float = 2.5, heights=(0.9, 2.4), margin: float = 0.97
) -> CameraRig:
    """A virtual rig: ``n_cameras`` on a ring around the box ``lo..hi`` (metres), at alternating heights.

    The ring's radius is the box's half diagonal in xy plus ``distance``; all
    cameras look at the box centre and share one focal length, the largest
    for which every corner of the box lies inside every image (times ``margin``).
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo) & np.isfinite(hi)) or np.any(hi < lo):
        raise ValueError(f"the capture box must be two finite corners lo <= hi, got {lo}, {hi}")
    if isinstance(n_cameras, bool) or not isinstance(n_cameras, (int, np.integer)) or not 1 <= n_cameras <= MAX_CAMERAS:
        raise ValueError(f"a rig needs from 1 to {MAX_CAMERAS} cameras, got {n_cameras!r}")
    if not (np.isfinite(distance) and distance > 0):
        raise ValueError(f"the cameras' distance from the box must be positive metres, got {distance!r}")
    centre = 0.5 * (lo + hi)
    radius = 0.5 * np.hypot(*(hi - lo)[:2]) + distance
    Rs, ts = [], []
    for i in range(n_cameras):
        a = 2 * np.pi * i / n_cameras
        z = lo[2] + heights[i % len(heights)]
        R, t = look_at((centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), z), centre)
        Rs.append(R)
        ts.append(t)
    R, t = np.array(Rs), np.array(ts)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    cam = np.einsum("cij,nj->cni", R, corners) + t[:, None]
    if np.any(cam[..., 2] <= 0.1):
        raise ValueError("the capture box reaches behind a camera; increase the distance")
    w, h = size
    f = margin * min(
        (w / 2) / np.max(np.abs(cam[..., 0] / cam[..., 2])), (h / 2) / np.max(np.abs(cam[..., 1] / cam[..., 2]))
    )
    K = np.array([[f, 0.0, (w - 1) / 2.0], [0.0, f, (h - 1) / 2.0], [0.0, 0.0, 1.0]])
    return CameraRig(np.repeat(K[None], n_cameras, axis=0), R, t, np.array(size))
