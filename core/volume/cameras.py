"""Calibrated camera rigs, OpenCV conventions.

A rig holds ``C`` pinhole cameras: intrinsics ``K (C, 3, 3)``, extrinsics
``R (C, 3, 3)``, ``t (C, 3)`` with ``x_cam = R · x_world + t`` (camera looks
along its +z, image x to the right, y down), an image size (width, height) in
pixels — one for all cameras, or one per camera — and optionally OpenCV's lens
distortion coefficients per camera (``k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4
[τx τy]]]]``, 4, 5, 8, 12 or 14 of them; :func:`distort` is the model).
Virtual rigs have one size and no distortion.

Files: ``.npz`` with keys ``K, R, t, size`` (``size`` (2,) or (C, 2)) and
optional ``names`` and ``dist`` (C, n); or OpenCV YAML/XML (``cv2.FileStorage``)
with ``num_cameras``, ``image_width``, ``image_height`` (or per camera
``image_width_<i>``, ``image_height_<i>``) and per camera ``K_<i>``, ``R_<i>``
(or a Rodrigues vector ``rvec_<i>``), ``t_<i>`` and optional ``dist_<i>``.
Calibration files of other tools (OpenCV's calibration keys, Anipose's
``calibration.toml``) are read by :mod:`core.volume.rigs`, through
:func:`load_rig`.

Every rig — read from a file or built in code — is checked camera by camera
(the error names the camera): ``K`` finite, upper triangular with last row
``(0, 0, 1)``, focal lengths from :data:`MIN_FOCAL_PX` to
:data:`MAX_FOCAL_PX` pixels; ``R`` a rotation (orthonormal and ``det R = +1``
within :data:`ROTATION_TOLERANCE`); ``t`` finite; the image size whole
numbers from 1 to :data:`MAX_IMAGE_SIDE` pixels; distortion coefficients
finite and as many as OpenCV's model has; at most :data:`MAX_CAMERAS`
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
from core.fileio import NPZ_ERRORS, atomic_write_bytes, atomic_write_text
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


#: How many lens distortion coefficients OpenCV's model may have.
DIST_COUNTS = (4, 5, 8, 12, 14)


def tilt_matrix(tau_x: float, tau_y: float) -> np.ndarray:
    """OpenCV's tilted-sensor matrix ``(3, 3)`` of the last two distortion coefficients."""
    cx, sx, cy, sy = math.cos(tau_x), math.sin(tau_x), math.cos(tau_y), math.sin(tau_y)
    rot_x = np.array([[1.0, 0.0, 0.0], [0.0, cx, sx], [0.0, -sx, cx]])
    rot_y = np.array([[cy, 0.0, -sy], [0.0, 1.0, 0.0], [sy, 0.0, cy]])
    rxy = rot_y @ rot_x
    proj_z = np.array([[rxy[2, 2], 0.0, -rxy[0, 2]], [0.0, rxy[2, 2], -rxy[1, 2]], [0.0, 0.0, 1.0]])
    return proj_z @ rxy


def distort(x, y, coeffs) -> tuple[np.ndarray, np.ndarray]:
    """OpenCV's lens model on normalised image coordinates ``x = X/Z``, ``y = Y/Z``.

    ``coeffs``: 4 to 14 distortion coefficients ``k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 τx τy``
    (missing ones are 0). Returns the distorted normalised coordinates, to which ``K`` applies.
    """
    d = np.zeros(14)
    c = np.asarray(coeffs, dtype=float).reshape(-1)
    d[: c.size] = c
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4, tx, ty = d
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    r2 = x * x + y * y
    radial = (1 + ((k3 * r2 + k2) * r2 + k1) * r2) / (1 + ((k6 * r2 + k5) * r2 + k4) * r2)
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + s1 * r2 + s2 * r2 * r2
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y + s3 * r2 + s4 * r2 * r2
    if tx or ty:
        T = tilt_matrix(tx, ty)
        w = T[2, 0] * xd + T[2, 1] * yd + T[2, 2]
        xd, yd = (T[0, 0] * xd + T[0, 1] * yd + T[0, 2]) / w, (T[1, 0] * xd + T[1, 1] * yd + T[1, 2]) / w
    return xd, yd


def _sizes_problem(size: np.ndarray, C: int) -> str | None:
    if size.shape not in ((2,), (C, 2)):
        return f"expected (width, height) or one per camera ({C}, 2), got shape {size.shape}"
    if not np.all(np.isfinite(size)) or np.any(size != np.round(size)) or np.any(size < 1):
        return "not whole numbers of pixels from 1"
    if np.any(size > MAX_IMAGE_SIDE):
        return f"more than {MAX_IMAGE_SIDE} pixels"
    return None


def _as_dist(dist, names: tuple) -> np.ndarray:
    """Distortion coefficients ``(C, n)``, each camera's list padded with zeros to the longest."""
    C = len(names)
    rows = list(dist) if not isinstance(dist, np.ndarray) or dist.ndim == 2 else None
    if rows is None or len(rows) != C:
        got = f"{len(rows)} lists" if rows is not None else f"shape {np.shape(dist)}"
        raise ValueError(f"distortion needs one list of coefficients per camera ({C}), got {got}")
    arrays = []
    for i, row in enumerate(rows):
        a = np.asarray(row, dtype=float).reshape(-1)
        if a.size not in DIST_COUNTS:
            raise ValueError(
                f"camera {i} ({names[i]!r}): {a.size} distortion coefficients; OpenCV's model has "
                f"{', '.join(map(str, DIST_COUNTS[:-1]))} or {DIST_COUNTS[-1]}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError(f"camera {i} ({names[i]!r}): distortion coefficients contain NaN or infinite values")
        arrays.append(a)
    n = max(a.size for a in arrays)
    out = np.zeros((C, n))
    for i, a in enumerate(arrays):
        out[i, : a.size] = a
    return out


@dataclass(frozen=True, eq=False)
class CameraRig:
    """``C`` calibrated cameras: pinhole, optionally with OpenCV lens distortion.

    Attributes
    ----------
    K : (C, 3, 3) ndarray
    R : (C, 3, 3) ndarray
    t : (C, 3) ndarray
    size : (2,) or (C, 2) int ndarray
        Image width and height, pixels: one for all cameras (also when given
        per camera but all equal), else one per camera. :attr:`sizes` is
        always per camera.
    names : tuple of str
    dist : (C, n) ndarray or None
        OpenCV distortion coefficients per camera (``n`` of 4, 5, 8, 12, 14;
        a camera with fewer has zeros after its own); None: no distortion.
    """

    K: np.ndarray
    R: np.ndarray
    t: np.ndarray
    size: np.ndarray
    names: tuple = field(default=())
    dist: np.ndarray | None = None

    def __post_init__(self):
        try:
            K = np.asarray(self.K, dtype=float)
            R = np.asarray(self.R, dtype=float)
            t = np.asarray(self.t, dtype=float)
            size = np.asarray(self.size, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"camera rig needs numbers in K, R, t and size ({exc})") from None
        t = t.reshape(-1, 3) if t.size and t.size % 3 == 0 else t
        C = K.shape[0] if K.ndim == 3 else -1
        if K.shape != (C, 3, 3) or R.shape != (C, 3, 3) or t.shape != (C, 3) or C < 1:
            raise ValueError(f"camera rig needs K (C,3,3), R (C,3,3), t (C,3); got {K.shape}, {R.shape}, {t.shape}")
        if C > MAX_CAMERAS:
            raise ValueError(f"a rig has at most {MAX_CAMERAS} cameras, got {C}")
        if size.ndim < 2:
            size = size.reshape(-1)
        problem = _sizes_problem(size, C)
        if problem:
            raise ValueError(
                f"image size must be (width, height), whole numbers from 1 to {MAX_IMAGE_SIDE} "
                f"pixels: {problem}, got {self.size!r}"
            )
        size = size.astype(int)
        if size.ndim == 2 and np.all(size == size[0]):
            size = size[0].copy()
        names = tuple(self.names) if len(self.names) else tuple(f"cam{i}" for i in range(C))
        if len(names) != C:
            raise ValueError(f"{len(names)} camera names for {C} cameras")
        if not all(isinstance(n, str) for n in names):
            raise ValueError("camera names must be strings")
        dist = None
        if self.dist is not None:
            try:
                dist = _as_dist(self.dist, names)
            except TypeError as exc:
                raise ValueError(f"distortion coefficients must be numbers ({exc})") from None
        for i in range(C):
            problem = _camera_problem(K[i], R[i], t[i])
            if problem:
                raise ValueError(f"camera {i} ({names[i]!r}): {problem}")
        for name, value in (("K", K), ("R", R), ("t", t), ("size", size), ("names", names), ("dist", dist)):
            object.__setattr__(self, name, value)

    @property
    def n_cameras(self) -> int:
        return self.K.shape[0]

    @property
    def sizes(self) -> np.ndarray:
        """Image width and height per camera, ``(C, 2)`` int."""
        return self.size if self.size.ndim == 2 else np.repeat(self.size[None], self.n_cameras, axis=0)

    @property
    def one_size(self) -> bool:
        """Whether all cameras have the same image size."""
        return self.size.ndim == 1

    def _common_size(self) -> np.ndarray:
        if self.size.ndim == 2:
            listed = ", ".join(f"{n} {w}x{h}" for n, (w, h) in zip(self.names, self.size))
            raise ValueError(f"the rig's cameras have different image sizes ({listed}); this needs one size")
        return self.size

    @property
    def width(self) -> int:
        """The image width shared by all cameras; ValueError for a rig of several sizes."""
        return int(self._common_size()[0])

    @property
    def height(self) -> int:
        """The image height shared by all cameras; ValueError for a rig of several sizes."""
        return int(self._common_size()[1])

    @property
    def has_distortion(self) -> bool:
        """Whether any camera has a non-zero distortion coefficient."""
        return self.dist is not None and bool(np.any(self.dist != 0))

    def dist14(self) -> np.ndarray:
        """Distortion coefficients ``(C, 14)``, zeros where there are none."""
        out = np.zeros((self.n_cameras, 14))
        if self.dist is not None:
            out[:, : self.dist.shape[1]] = self.dist
        return out

    def centres(self) -> np.ndarray:
        """Camera centres in the world, ``(C, 3)``: ``-Rᵀ t``."""
        return -np.einsum("cji,cj->ci", self.R, self.t)

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Project world points ``(N, 3)``: pixels ``(C, N, 2)`` (u, v) and depths ``(C, N)``.

        Through each camera's lens distortion where it has some.
        """
        X = np.asarray(points, dtype=float).reshape(-1, 3)
        cam = np.einsum("cij,nj->cni", self.R, X) + self.t[:, None, :]
        depth = cam[..., 2]
        if not self.has_distortion:
            with np.errstate(divide="ignore", invalid="ignore"):
                uvw = np.einsum("cij,cnj->cni", self.K, cam)
                uv = uvw[..., :2] / uvw[..., 2:3]
            return uv, depth
        uv = np.empty(cam.shape[:2] + (2,))
        with np.errstate(divide="ignore", invalid="ignore"):
            for c in range(self.n_cameras):
                x, y = distort(cam[c, :, 0] / depth[c], cam[c, :, 1] / depth[c], self.dist[c])
                K = self.K[c]
                uv[c, :, 0] = K[0, 0] * x + K[0, 1] * y + K[0, 2]
                uv[c, :, 1] = K[1, 1] * y + K[1, 2]
        return uv, depth

    def subset(self, cameras) -> "CameraRig":
        """A rig of the cameras with the given indices."""
        idx = np.asarray(cameras, dtype=int)
        size = self.size if self.size.ndim == 1 else self.size[idx]
        dist = None if self.dist is None else self.dist[idx]
        return CameraRig(self.K[idx], self.R[idx], self.t[idx], size, tuple(self.names[i] for i in idx), dist)

    def without_distortion(self) -> "CameraRig":
        """The same cameras as pinholes (distortion dropped)."""
        return CameraRig(self.K, self.R, self.t, self.size, self.names)

    def perturbed(self, rng: np.random.Generator, rotation_deg: float = 0.5, translation_m: float = 0.01):
        """The rig with a small calibration error: each camera rotated and moved at random."""
        R, t = self.R.copy(), self.t.copy()
        for c in range(self.n_cameras):
            dR = euler_zyx(*np.radians(rng.normal(0.0, rotation_deg, 3)))
            R[c] = dR @ R[c]
            t[c] = t[c] + rng.normal(0.0, translation_m, 3)
        return CameraRig(self.K, R, t, self.size, self.names, self.dist)

    def __eq__(self, other):
        if not isinstance(other, CameraRig):
            return NotImplemented
        return (
            self.names == other.names
            and np.array_equal(self.sizes, other.sizes)
            and all(
                np.allclose(a, b, rtol=0, atol=1e-12)
                for a, b in (
                    (self.K, other.K),
                    (self.R, other.R),
                    (self.t, other.t),
                    (self.dist14(), other.dist14()),
                )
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
            extra = {} if self.dist is None else {"dist": self.dist}
            names = np.array(self.names, dtype=str)
            np.savez(buf, K=self.K, R=self.R, t=self.t, size=self.size, names=names, **extra)
            atomic_write_bytes(path, buf.getvalue())
            return
        import cv2

        fs = cv2.FileStorage(ext, cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
        fs.write("num_cameras", self.n_cameras)
        if self.one_size:
            fs.write("image_width", self.width)
            fs.write("image_height", self.height)
        for i in range(self.n_cameras):
            fs.write(f"name_{i}", self.names[i])
            if not self.one_size:
                fs.write(f"image_width_{i}", int(self.size[i, 0]))
                fs.write(f"image_height_{i}", int(self.size[i, 1]))
            fs.write(f"K_{i}", self.K[i])
            fs.write(f"R_{i}", self.R[i])
            fs.write(f"t_{i}", self.t[i].reshape(3, 1))
            if self.dist is not None:
                fs.write(f"dist_{i}", self.dist[i].reshape(1, -1))
        atomic_write_text(path, fs.releaseAndGetString())


def load_rig(path, unit: str | float = "m") -> CameraRig:
    """Read a rig file; :class:`RigFileError` on any problem.

    Any format :func:`core.volume.rigs.read_rig` reads: this project's ``.npz``
    and OpenCV YAML/XML, OpenCV calibration files, Anipose ``calibration.toml``.
    ``unit``: the length unit of the file's translations (m, cm, mm or metres
    per unit). A :class:`CameraRig` is returned as it is.
    """
    if isinstance(path, CameraRig):
        return path
    from core.volume.rigs import read_rig

    return read_rig(path, unit=unit)


#: The most values each array of a rig ``.npz`` may declare (checked on its header before it is read).
_NPZ_MAX_VALUES = {
    "K": 9 * MAX_CAMERAS,
    "R": 9 * MAX_CAMERAS,
    "t": 3 * MAX_CAMERAS,
    "size": 2 * MAX_CAMERAS,
    "names": MAX_CAMERAS,
    "dist": 14 * MAX_CAMERAS,
}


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
            arrays = {k: data[k] for k in ("K", "R", "t", "size") + (("dist",) if "dist" in data.files else ())}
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
    return CameraRig(arrays["K"], arrays["R"], arrays["t"], arrays["size"], names, arrays.get("dist"))


def _project_rig(fields: dict, path: Path, scale: float = 1.0) -> CameraRig:
    """The rig of this project's OpenCV YAML/XML layout, from the file's top-level ``fields``.

    ``scale``: metres per unit of the translations.
    """

    def real(key):
        v = fields.get(key)
        if not isinstance(v, float) or not np.isfinite(v):
            raise RigFileError(f"missing or non-numeric field {key!r}", path)
        return v

    def mat(key, shape=None):
        m = fields.get(key)
        if not isinstance(m, np.ndarray):
            raise RigFileError(f"missing matrix {key!r}", path)
        if shape is not None and m.size != int(np.prod(shape)):
            raise RigFileError(f"{key!r} has shape {m.shape}, expected {shape}", path)
        return m.reshape(shape if shape is not None else -1)

    n = real("num_cameras")
    if n != int(n) or not 1 <= n <= MAX_CAMERAS:
        raise RigFileError(f"num_cameras must be a whole number from 1 to {MAX_CAMERAS}, got {n}", path)
    n = int(n)
    per_camera_size = "image_width" not in fields and "image_width_0" in fields
    size = None if per_camera_size else (real("image_width"), real("image_height"))
    K, R, t, names, sizes, dist = [], [], [], [], [], []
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
        t.append(mat(f"t_{i}", (3,)) * scale)
        if per_camera_size:
            sizes.append((real(f"image_width_{i}"), real(f"image_height_{i}")))
        if f"dist_{i}" in fields:
            dist.append(mat(f"dist_{i}"))
        name = fields.get(f"name_{i}")
        names.append(name if isinstance(name, str) and name else f"cam{i}")
    if dist and len(dist) != n:
        missing = [f"dist_{i}" for i in range(n) if f"dist_{i}" not in fields]
        raise RigFileError(f"distortion given for some cameras only; missing {', '.join(missing)}", path)
    size = np.array(sizes) if per_camera_size else np.array(size)
    return CameraRig(np.array(K), np.array(R), np.array(t), size, tuple(names), dist or None)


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
