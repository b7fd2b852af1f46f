"""Readers of the camera calibrations labs have, into a :class:`~core.volume.cameras.CameraRig`.

Formats (by suffix; ``docs/formats.md`` describes each):

- ``.npz`` and this project's OpenCV YAML/XML (``num_cameras``, ``K_<i>``, ...);
- OpenCV ``cv2.FileStorage`` YAML/XML with the usual calibration keys:
  ``camera_matrix``/``cameraMatrix``/``K``, ``distortion_coefficients``/
  ``dist_coeffs``/``D``, ``image_width`` and ``image_height`` or ``image_size``,
  ``R`` (3x3) or ``rvec`` (Rodrigues), ``T``/``tvec``; one camera at the top of
  the file, or one map per camera (``cam_0: {...}``, the map's key its name);
- Anipose/aniposelib ``calibration.toml``: ``[cam_N]`` tables with ``name``,
  ``size``, ``matrix``, ``distortions``, Rodrigues ``rotation`` and ``translation``.

A file is read whole or refused: a fisheye or omnidirectional lens model, a
camera without its image size or pose, a rotation that is not one, a wrong
number of distortion coefficients — each a :class:`~core.errors.RigFileError`
naming the file and the camera. Translations are scaled to metres by ``unit``
(Anipose writes the calibration board's unit, often millimetres).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from core.errors import RigFileError
from core.fileio import read_regular_bytes
from core.volume.cameras import MAX_CAMERAS, CameraRig, _load_npz, _project_rig

#: Rig file suffixes :func:`read_rig` reads.
SUFFIXES = (".npz", ".yaml", ".yml", ".xml", ".toml")
#: Length units of translations, metres per unit.
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}

#: Keys of a camera's fields in OpenCV calibration files, in order of preference.
_K_KEYS = ("camera_matrix", "cameraMatrix", "K", "intrinsic_matrix", "intrinsics")
_DIST_KEYS = ("distortion_coefficients", "dist_coeffs", "distCoeffs", "D", "dist")
_R_KEYS = ("R", "rotation_matrix")
_RVEC_KEYS = ("rvec", "rvecs")
_T_KEYS = ("T", "tvec", "t", "translation")
_MODEL_KEYS = ("distortion_model", "model", "camera_model", "lens_model")
_PINHOLE_MODELS = ("plumb_bob", "rational_polynomial", "pinhole", "radtan", "opencv", "brown", "brown_conrady")
_MAX_DEPTH = 16


def unit_scale(unit) -> float:
    """Metres per unit of ``unit``: ``m``, ``cm``, ``mm`` or a positive number of metres."""
    if isinstance(unit, str) and unit.strip().lower() in UNITS:
        return UNITS[unit.strip().lower()]
    try:
        v = float(unit)
    except (TypeError, ValueError):
        raise ValueError(f"unit must be m, cm, mm or metres per unit, got {unit!r}") from None
    if not (math.isfinite(v) and 0 < v <= 1e3):
        raise ValueError(f"unit must be m, cm, mm or a positive number of metres up to 1000, got {unit!r}")
    return v


def read_rig(path, unit="m") -> CameraRig:
    """Read a rig from any file :data:`SUFFIXES` names; :class:`RigFileError` on any problem.

    Parameters
    ----------
    path : path
    unit : str or float
        Length unit of the file's translations (:func:`unit_scale`); default metres.
    """
    path = Path(path)
    try:
        scale = unit_scale(unit)
    except ValueError as exc:
        raise RigFileError(str(exc), path) from None
    ext = path.suffix.lower()
    if ext not in SUFFIXES:
        if not path.exists():
            raise RigFileError("no such file", path)
        raise RigFileError(f"unknown rig file type; expected {', '.join(SUFFIXES)}", path)
    data = read_regular_bytes(path, RigFileError, "file")  # regular files only, bounded
    try:
        if ext == ".npz":
            rig = _load_npz(data, path)
            if scale != 1.0:
                rig = CameraRig(rig.K, rig.R, rig.t * scale, rig.size, rig.names, rig.dist)
            return rig
        if ext == ".toml":
            return _read_anipose(data, path, scale)
        if not data.strip():
            raise RigFileError("the file is empty", path)
        tree = _parse_xml(data, path) if ext == ".xml" else _parse_yaml(_text(data, path), path)
        if "num_cameras" in tree:
            return _project_rig(tree, path, scale)
        return _read_opencv_calibration(tree, path, scale)
    except RigFileError:
        raise
    except (ValueError, TypeError, OverflowError) as exc:  # CameraRig's own checks
        raise RigFileError(str(exc), path) from None


def read_rigs(paths, unit="m") -> CameraRig:
    """One rig of the cameras of several files (e.g. one camera per file), in order."""
    rigs = [read_rig(p, unit) for p in paths]
    if len(rigs) == 1:
        return rigs[0]
    if not rigs:
        raise ValueError("no rig files given")
    names = [n for r in rigs for n in r.names]
    if len(set(names)) != len(names):  # cam0 in every file: name them by file and camera
        names = [
            f"{Path(p).stem}:{n}" if r.n_cameras > 1 else Path(p).stem for p, r in zip(paths, rigs) for n in r.names
        ]
    dist = None
    if any(r.dist is not None for r in rigs):
        dist = [row for r in rigs for row in (r.dist if r.dist is not None else np.zeros((r.n_cameras, 5)))]
    try:
        return CameraRig(
            np.concatenate([r.K for r in rigs]),
            np.concatenate([r.R for r in rigs]),
            np.concatenate([r.t for r in rigs]),
            np.concatenate([r.sizes for r in rigs]),
            tuple(names),
            dist,
        )
    except ValueError as exc:
        raise RigFileError(str(exc), Path(paths[0])) from None


def describe(rig: CameraRig) -> dict:
    """The rig as plain JSON data: ``{"cameras": [{"name", "size", "K", "dist", "R", "t"}]}``."""
    dist = rig.dist
    return {
        "cameras": [
            {
                "name": rig.names[c],
                "size": [int(v) for v in rig.sizes[c]],
                "K": rig.K[c].tolist(),
                "dist": [] if dist is None else dist[c].tolist(),
                "R": rig.R[c].tolist(),
                "t": rig.t[c].tolist(),
            }
            for c in range(rig.n_cameras)
        ]
    }


# ----------------------------------------------------------------------------- text formats


def _text(data: bytes, path: Path) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise RigFileError("not UTF-8 text", path) from None


def _scalar(text: str):
    text = text.strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "\"'":
        return text[1:-1]
    try:
        return float(text)
    except ValueError:
        low = text.lower()
        if low in ("true", "false"):
            return low == "true"
        return text


def _flow_list(text: str, where: str, path: Path) -> list:
    inner = text.strip()
    if not (inner.startswith("[") and inner.endswith("]")) or "[" in inner[1:-1] or "{" in inner:
        raise RigFileError(f"{where}: expected a flat [ ... ] list", path)
    return [_scalar(x) for x in inner[1:-1].replace(",", " ").split()]


def _matrix(node: dict, where: str, path: Path) -> np.ndarray:
    if "sizes" in node:  # !!opencv-nd-matrix: sizes [n, ...]
        sizes = node["sizes"] if isinstance(node["sizes"], list) else [node["sizes"]]
        if not sizes or len(sizes) > 2 or not all(isinstance(v, float) for v in sizes):
            raise RigFileError(f"matrix {where!r}: sizes must be one or two whole numbers", path)
        node = {"rows": sizes[0], "cols": sizes[1] if len(sizes) == 2 else 1.0, "data": node.get("data")}
    try:
        rows, cols = int(float(node["rows"])), int(float(node["cols"]))
    except (KeyError, TypeError, ValueError):
        raise RigFileError(f"matrix {where!r} needs whole-number rows and cols", path) from None
    data = node.get("data")
    if not isinstance(data, list):
        raise RigFileError(f"matrix {where!r}: data must be a [ ... ] list", path)
    if not all(isinstance(v, float) for v in data):
        raise RigFileError(f"matrix {where!r}: data holds a non-number", path)
    if rows < 0 or cols < 0 or len(data) != rows * cols:
        raise RigFileError(f"matrix {where!r}: {len(data)} values for {rows}x{cols}", path)
    return np.array(data, dtype=float).reshape(rows, cols)


def _parse_yaml(text: str, path: Path) -> dict:
    """OpenCV's YAML (``cv2.FileStorage``): nested maps, ``!!opencv-matrix`` blocks, flat lists, scalars.

    OpenCV's own parser aborts the whole process on some malformed files, so
    rig files are read here instead.
    """
    raw = text.splitlines()
    if not raw or not raw[0].startswith("%YAML"):
        raise RigFileError("not an OpenCV YAML file (the first line should be %YAML:1.0)", path)
    lines = []  # (line number, indent, content)
    for n, line in enumerate(raw[1:], start=2):
        stripped = line.strip()
        if not stripped or stripped == "---" or stripped.startswith("#") or stripped == "...":
            continue
        if "\t" in line[: len(line) - len(line.lstrip())]:
            raise RigFileError(f"line {n}: tabs are not allowed in indentation", path)
        lines.append((n, len(line) - len(line.lstrip()), stripped))
    pos = 0

    def value_of(n, indent, value, where, depth):
        nonlocal pos
        tag = None
        if value.startswith("!!"):
            tag, _, value = value.partition(" ")
            value = value.strip()
        if value.startswith("["):
            while value.count("[") > value.count("]") and pos < len(lines):
                value += " " + lines[pos][2]
                pos += 1
            return _flow_list(value, f"line {n}", path)
        if value.startswith("{"):
            raise RigFileError(f"line {n}: {{ ... }} maps are not supported; write the map as a block", path)
        if value:
            if tag is not None:
                raise RigFileError(f"line {n}: unexpected {tag}", path)
            return _scalar(value.split(" #", 1)[0])
        if pos < len(lines) and lines[pos][1] > indent:
            node = block(lines[pos][1], depth + 1)
            if tag in ("!!opencv-matrix", "!!opencv-nd-matrix"):
                if not isinstance(node, dict):
                    raise RigFileError(f"line {n}: a matrix must be a map of rows, cols, dt, data", path)
                return _matrix(node, where, path)
            if tag is not None and tag not in ("!!map", "!!seq"):
                raise RigFileError(f"line {n}: {tag} is not supported", path)
            return node
        return ""

    def block(indent, depth):
        nonlocal pos
        if depth > _MAX_DEPTH:
            raise RigFileError(f"nested more than {_MAX_DEPTH} levels deep", path)
        out = None
        while pos < len(lines):
            n, ind, content = lines[pos]
            if ind < indent:
                break
            if ind > indent:
                raise RigFileError(f"line {n}: unexpected indentation", path)
            pos += 1
            if content == "-" or content.startswith("- "):
                if out is None:
                    out = []
                if not isinstance(out, list):
                    raise RigFileError(f"line {n}: a list item among map keys", path)
                item = content[1:].strip()
                if ":" in item and not item.startswith(("[", '"', "'")):
                    raise RigFileError(f"line {n}: write a list's maps as '-' and the map below it", path)
                out.append(value_of(n, ind, item, f"item {len(out)}", depth))
                continue
            if out is None:
                out = {}
            if not isinstance(out, dict) or ":" not in content:
                raise RigFileError(f"line {n}: expected 'key: value'", path)
            key, _, value = content.partition(":")
            key = key.strip().strip("\"'")
            if not key:
                raise RigFileError(f"line {n}: expected 'key: value'", path)
            out[key] = value_of(n, ind, value.strip(), key, depth)
        return {} if out is None else out

    tree = block(lines[0][1] if lines else 0, 0)
    if pos < len(lines):
        raise RigFileError(f"line {lines[pos][0]}: unexpected indentation", path)
    if not isinstance(tree, dict):
        raise RigFileError("the file is a list, expected a map of keys", path)
    return tree


def _parse_xml(data: bytes, path: Path) -> dict:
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

    def node(el, depth):
        if depth > _MAX_DEPTH:
            raise RigFileError(f"nested more than {_MAX_DEPTH} levels deep", path)
        children = [c for c in el if isinstance(c.tag, str)]
        if el.get("type_id") in ("opencv-matrix", "opencv-nd-matrix"):
            fields = {c.tag: (c.text or "").strip() for c in children}
            m = {k: [_scalar(x) for x in fields.get(k, "").split()] for k in ("data", "sizes")}
            if el.get("type_id") == "opencv-matrix":
                m = {"rows": fields.get("rows"), "cols": fields.get("cols"), "data": m["data"]}
            return _matrix(m, el.tag, path)
        if children:
            if all(c.tag == "_" for c in children):
                return [node(c, depth + 1) for c in children]
            return {c.tag: node(c, depth + 1) for c in children}
        text = (el.text or "").strip()
        parts = text.split()
        if len(parts) > 1 and all(isinstance(_scalar(p), float) for p in parts):
            return [float(p) for p in parts]
        return _scalar(text)

    tree = node(root, 0)
    return tree if isinstance(tree, dict) else {}


# ----------------------------------------------------------------------------- cameras


def _values(v, count, what: str, where: str, path: Path) -> np.ndarray:
    """``v`` (matrix or list) as ``count`` finite floats."""
    a = v if isinstance(v, np.ndarray) else None
    if isinstance(v, list) and all(isinstance(x, float) and not isinstance(x, bool) for x in v):
        a = np.array(v, dtype=float)
    if isinstance(v, list) and a is None and all(isinstance(x, list) for x in v):  # TOML rows of a matrix
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError):
            a = None
    if a is None:
        raise RigFileError(f"{where}: {what} must be numbers", path)
    a = a.astype(float).reshape(-1)
    if count is not None and a.size not in ((count,) if isinstance(count, int) else count):
        raise RigFileError(f"{where}: {what} has {a.size} values, expected {count}", path)
    if not np.all(np.isfinite(a)):
        raise RigFileError(f"{where}: {what} holds NaN or infinite values", path)
    return a


def _first(node: dict, keys):
    for k in keys:
        if k in node:
            return k, node[k]
    return None, None


def _refuse_model(node: dict, where: str, path: Path) -> None:
    key, model = _first(node, _MODEL_KEYS)
    if isinstance(model, str) and model.strip() and model.strip().lower() not in _PINHOLE_MODELS:
        raise RigFileError(
            f"{where}: the lens model {key} = {model!r} is not supported; only OpenCV's pinhole model "
            f"with 4, 5, 8, 12 or 14 distortion coefficients is",
            path,
        )
    if node.get("fisheye") is True or "xi" in node:
        raise RigFileError(f"{where}: a fisheye or omnidirectional camera is not supported (pinhole only)", path)


def _camera(node: dict, where: str, path: Path, scale: float, defaults: dict) -> tuple:
    """``K, dist, size, R, t`` of one camera's fields; RigFileError naming ``where`` for anything missing."""
    import cv2

    _refuse_model({**defaults, **node}, where, path)
    k_key, K = _first(node, _K_KEYS)
    if K is None:
        raise RigFileError(f"{where}: no camera matrix ({', '.join(_K_KEYS[:3])})", path)
    K = _values(K, 9, k_key, where, path).reshape(3, 3)
    d_key, dist = _first(node, _DIST_KEYS)
    dist = None if dist is None else _values(dist, (4, 5, 8, 12, 14), d_key, where, path)
    size = None
    for src in (node, defaults):
        if "image_width" in src or "image_height" in src:
            try:
                size = (float(src["image_width"]), float(src["image_height"]))
            except (KeyError, TypeError, ValueError):
                raise RigFileError(f"{where}: image_width and image_height must both be numbers", path) from None
        elif _first(src, ("image_size", "imageSize", "size"))[1] is not None:
            s_key, s = _first(src, ("image_size", "imageSize", "size"))
            size = tuple(_values(s, 2, s_key, where, path))
        if size is not None:
            break
    if size is None:
        raise RigFileError(f"{where}: the image size is missing (image_width and image_height, or image_size)", path)
    r_key, R = _first(node, _R_KEYS)
    v_key, rvec = _first(node, _RVEC_KEYS)
    if R is not None:
        R = _values(R, (9, 3), r_key, where, path)
        R = R.reshape(3, 3) if R.size == 9 else cv2.Rodrigues(R.reshape(3, 1))[0]
    elif rvec is not None:
        R = cv2.Rodrigues(_values(rvec, 3, v_key, where, path).reshape(3, 1))[0]
    t_key, t = _first(node, _T_KEYS)
    if R is None or t is None:
        raise RigFileError(
            f"{where}: the camera's pose is missing (R or rvec, and T or tvec); a rig needs every camera's pose", path
        )
    t = _values(t, 3, t_key, where, path) * scale
    return K, dist, size, R, t


def _rig(cameras: list, path: Path) -> CameraRig:
    """A rig of ``(name, (K, dist, size, R, t))``; a camera's own check names it."""
    if len(cameras) > MAX_CAMERAS:
        raise RigFileError(f"a rig has at most {MAX_CAMERAS} cameras, got {len(cameras)}", path)
    names = tuple(n for n, _ in cameras)
    K, dist, size, R, t = zip(*(c for _, c in cameras))
    if any(d is not None for d in dist):
        dist = [np.zeros(5) if d is None else d for d in dist]
    else:
        dist = None
    try:
        return CameraRig(np.array(K), np.array(R), np.array(t), np.array(size), names, dist)
    except ValueError as exc:
        raise RigFileError(str(exc), path) from None


def _read_opencv_calibration(tree: dict, path: Path, scale: float) -> CameraRig:
    """One camera at the top of the file, or one map (or list item) per camera."""
    if _first(tree, _K_KEYS)[1] is not None:
        name = tree.get("name", tree.get("camera_name", "cam0"))
        name = name if isinstance(name, str) and name else "cam0"
        return _rig([(name, _camera(tree, f"camera {name!r}", path, scale, {}))], path)
    camera_keys = _K_KEYS + _DIST_KEYS + _R_KEYS + _RVEC_KEYS + ("T", "tvec")
    nodes = []
    for key, value in tree.items():
        if isinstance(value, dict) and any(k in value for k in camera_keys):
            nodes.append((key, value))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            nodes.extend((f"{key}[{i}]", v) for i, v in enumerate(value))
    if not nodes:
        raise RigFileError(
            f"no camera found: expected a camera matrix ({', '.join(_K_KEYS[:3])}) at the top of the file "
            f"or in one map per camera (cam_0: ...)",
            path,
        )
    defaults = {k: v for k, v in tree.items() if not isinstance(v, (dict, list)) or k in ("image_size", "size")}
    cameras = [(key, _camera(node, f"camera {key!r}", path, scale, defaults)) for key, node in nodes]
    return _rig(cameras, path)


def _read_anipose(data: bytes, path: Path, scale: float) -> CameraRig:
    """Anipose's ``calibration.toml``: ``[cam_N]`` tables; others (``[metadata]``) are skipped."""
    import tomllib

    try:
        tree = tomllib.loads(_text(data, path))
    except tomllib.TOMLDecodeError as exc:
        raise RigFileError(f"not a valid TOML file ({exc})", path) from None
    except RecursionError:
        raise RigFileError("not a valid TOML file (nested too deep)", path) from None
    cameras = []
    for key, node in tree.items():
        if key == "metadata" or not isinstance(node, dict):
            continue
        where = f"camera {key!r}"
        missing = [k for k in ("size", "matrix", "distortions", "rotation", "translation") if k not in node]
        if missing:
            raise RigFileError(f"{where}: missing {', '.join(missing)}", path)
        name = node.get("name", key)
        name = str(name) if isinstance(name, (str, int)) and str(name) else key
        fields = {
            "fisheye": node.get("fisheye", False),
            "K": node["matrix"],
            "D": node["distortions"],
            "size": node["size"],
            "rvec": node["rotation"],
            "T": node["translation"],
        }
        for k in ("size", "D", "rvec", "T"):  # TOML integers are numbers too
            if isinstance(fields[k], list):
                fields[k] = [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in fields[k]]
        if isinstance(fields["K"], list):
            fields["K"] = [
                [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in row]
                if isinstance(row, list)
                else row
                for row in fields["K"]
            ]
        rot = fields["rvec"]
        if isinstance(rot, list) and rot and all(isinstance(r, list) for r in rot):
            fields["R"] = fields.pop("rvec")  # a 3x3 matrix instead of a Rodrigues vector
        cameras.append((name, _camera(fields, where, path, scale, {})))
    if not cameras:
        raise RigFileError("no [cam_N] tables: not an Anipose calibration", path)
    return _rig(cameras, path)
