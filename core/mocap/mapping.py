"""From the points of a reader to the 15 evaluation joints of DESIGN.md.

:func:`to_eval_joints` recognises the skeleton or marker set by its names
(:func:`detect_family`) and computes, frame by frame, the joints of
:data:`EVAL_JOINTS` (the HumanEva set; ``_l`` is the subject's left).

Skeletons (the point names are those of :mod:`~core.mocap.bvh` and
:mod:`~core.mocap.asfamc`)
----------------------------------------------------------------------------------

============  ==================  =====================  ========================
joint         ASF/AMC (bone end)  CMU BVH (joint)        Bandai Namco BVH
============  ==================  =====================  ========================
pelvis        root                Hips                   Hips
thorax        lowerneck           Neck                   Neck
head          see below           see below              see below
shoulder      lclavicle           LeftShoulder           UpperArm_L
elbow         lhumerus            LeftElbow              LowerArm_L
wrist         lwrist              LeftWrist              Hand_L
hip           lhipjoint           LeftHip                UpperLeg_L
knee          lfemur              LeftKnee               LowerLeg_L
ankle         ltibia              LeftAnkle              Foot_L
============  ==================  =====================  ========================

(right side alike).  An ASF bone is named by its end, a BVH joint sits at its
bone's start; the CMU BVH is a conversion of CMU's ASF skeleton, so ``Neck`` is
the end of ``lowerneck`` (the base of the neck: the thorax point), ``Head`` the
end of ``upperneck``, ``Head_end`` the end of ``head``.  The wrist is the end of
``lwrist``, not of ``lradius``: Acclaim splits the forearm into ``radius`` and
``wrist`` (the bone that carries forearm twist; on HDM05 the end of ``lradius``
lies 8 cm proximal of the wrist markers).  The CMU BVH conversion keeps only the
``radius`` length (``lhand`` sits at ``LeftWrist``), so its wrist is ``LeftWrist``.

The Acclaim head bone runs along the back of the neck and skull: on HDM05 its
end lies 6.4 cm behind the centre of the four head markers (std 0.4 cm over the
take), at the same height.  The head of the Acclaim families is therefore the
head bone's end moved forward by :data:`ACCLAIM_HEAD_FORWARD`, "forward" being
``(shoulder_l - shoulder_r) × (head end - head start)``.  The Bandai Namco head
is ``Head`` (the skull base) moved :data:`BANDAI_HEAD_UP` along ``Neck -> Head``:
the middle of its 10 cm head End Site, which 8 of the 13 files set to zero
length.  Pelvis is the root: 10 to 12 cm above the hip midpoint in the CMU and
HDM05 skeletons, as the centre of the pelvis markers is (the hip midpoint would
lie 11 cm from it on HDM05).  The Bandai Namco ``Hips`` sits only 2 cm above
its hip joints, so, relative to the hips, its pelvis point is some 8 cm lower
than in the other families; the files carry nothing to correct it by.

Vicon / CMU markers (C3D)
-------------------------
Joint centres from skin markers, with the local frames

* pelvis: origin the front waist (ASIS) midpoint, y left from the right to the
  left waist markers, x forward from the back (PSIS) to the front pair, z up;
  width ``PW = |LFWT - RFWT|``, depth ``PD`` = front to back midpoint;
* thorax (after ISB): z up from ``mid(T10, STRN)`` to ``mid(C7, CLAV)``, x forward
  from ``mid(C7, T10)`` to ``mid(CLAV, STRN)``, y left;
* forearm: x along the forearm from ``LELB`` to the wrist-bar midpoint
  ``W = mid(LWRA, LWRB)``, y towards the thumb-side marker, z palmar
  (``x × y`` on the left, ``y × x`` on the right);

and these rules (right side mirrored):

* **pelvis** = mean of ``LFWT RFWT LBWT RBWT``; **thorax** = ``mid(C7, CLAV)``,
  the base of the neck; **head** = mean of ``LFHD RFHD LBHD RBHD``;
* **hip**: Harrington et al. (J Biomech 40, 2007) regression in the pelvis
  frame: x = -0.24 PD - 9.9 mm, y = 0.33 PW + 7.3 mm, z = -0.30 PW - 10.9 mm;
* **knee** = ``LKNE`` moved medially (-y of the pelvis) by :data:`KNEE_WIDTH_HALF`,
  half a knee width plus the marker radius (Plug-in-Gait's rule with a default
  width; the pelvis axis stands in for the knee axis, good for upright motion);
* **ankle** = ``LANK`` moved medially the same way by :data:`ANKLE_WIDTH_HALF`;
* **shoulder** = ``LSHO`` moved down the thorax by :data:`SHOULDER_DOWN` and out
  by :data:`SHOULDER_OUT`;
* **elbow** = ``LELB`` moved along forearm z by :data:`ELBOW_IN` (the lateral
  epicondyle marker to the joint centre, half an elbow width; with the forearm in
  neutral, palmar is medial at the elbow);
* **wrist** = ``W`` moved :data:`WRIST_DISTAL` along x and :data:`WRIST_PALMAR`
  along z: the CMU wrist bar sits on the back of the forearm, just proximal of
  the joint.

The constants are round values of anatomical size; where a choice was needed
(shoulder, wrist, head) they were set so that the Vicon skeleton of the HDM05
pair (its AMC, fitted to these very markers) agrees, see ``tests/core/mocap``.
A missing marker makes the joints that use it NaN in that frame.

Plug-in Gait markers (C3D)
--------------------------
Vicon's clinical set names the markers the rules use as the CMU set does, but
for the pelvis: the front waist markers are the ASIS markers ``LASI RASI``, the
back ones the PSIS markers ``LPSI RPSI`` or a single sacrum marker ``SACR``
(which then stands for both; :data:`PLUGIN_GAIT_NAMES`,
:data:`PLUGIN_GAIT_SACRUM_NAMES`).  The rules above apply unchanged, the hip
centres with the same Harrington regression (Plug-in Gait's own, Davis et al.
1991, needs the subject's leg length and ASIS-trochanter distance, which a
marker file need not hold).  Other Plug-in Gait markers (``LTHI LTIB LHEE LTOE
LUPA LFRM LFIN RBAK`` ...) are not needed.

Vicon's modelled joint centres (:data:`JOINT_CENTRES`: ``LHJC RHJC LKJC RKJC
LAJC RAJC LSJC RSJC LEJC REJC LWJC RWJC``), in a file of any of these marker
sets, are the joints themselves: each one present replaces its joint's rule
(NaN where the centre is missing in a frame).

A lab's own marker set
----------------------
A :class:`MarkerMapping`, read from a small TOML file by
:func:`load_marker_mapping` (``docs/formats.md``, "Marker mapping files"),
names for each joint one marker or a list whose mean is the joint, the hips
there or by their pelvis markers (the Harrington regression above); given to
:func:`to_eval_joints`, it replaces the sets above.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.errors import MocapFileError
from core.model.default import EVAL_JOINTS  # the 15 evaluation joints, defined once
from core.mocap.motion import MotionData


#: Acclaim (CMU, HDM05) head: head centre in front of the head bone's end, metres.
ACCLAIM_HEAD_FORWARD = 0.065
#: Bandai Namco head: head centre above the ``Head`` joint along the neck, metres.
BANDAI_HEAD_UP = 0.05
#: Knee centre medial of the knee marker, metres.
KNEE_WIDTH_HALF = 0.06
#: Ankle centre medial of the ankle marker, metres.
ANKLE_WIDTH_HALF = 0.045
#: Shoulder centre below the acromion marker, metres.
SHOULDER_DOWN = 0.08
#: Shoulder centre lateral of the acromion marker, metres.
SHOULDER_OUT = 0.03
#: Elbow centre from the lateral epicondyle marker, metres.
ELBOW_IN = 0.04
#: Wrist centre distal of the wrist-bar midpoint, metres.
WRIST_DISTAL = 0.02
#: Wrist centre palmar of the wrist-bar midpoint, metres.
WRIST_PALMAR = 0.04

_Points = Callable[[str], np.ndarray]

#: Skeleton families: evaluation joint -> point name (head: computed, see _HEAD).
_SKELETONS = {
    "acclaim": {
        "pelvis": "root",
        "thorax": "lowerneck",
        "shoulder_l": "lclavicle",
        "elbow_l": "lhumerus",
        "wrist_l": "lwrist",
        "shoulder_r": "rclavicle",
        "elbow_r": "rhumerus",
        "wrist_r": "rwrist",
        "hip_l": "lhipjoint",
        "knee_l": "lfemur",
        "ankle_l": "ltibia",
        "hip_r": "rhipjoint",
        "knee_r": "rfemur",
        "ankle_r": "rtibia",
    },
    "cmu_bvh": {
        "pelvis": "Hips",
        "thorax": "Neck",
        "shoulder_l": "LeftShoulder",
        "elbow_l": "LeftElbow",
        "wrist_l": "LeftWrist",
        "shoulder_r": "RightShoulder",
        "elbow_r": "RightElbow",
        "wrist_r": "RightWrist",
        "hip_l": "LeftHip",
        "knee_l": "LeftKnee",
        "ankle_l": "LeftAnkle",
        "hip_r": "RightHip",
        "knee_r": "RightKnee",
        "ankle_r": "RightAnkle",
    },
    "bandai_bvh": {
        "pelvis": "Hips",
        "thorax": "Neck",
        "shoulder_l": "UpperArm_L",
        "elbow_l": "LowerArm_L",
        "wrist_l": "Hand_L",
        "shoulder_r": "UpperArm_R",
        "elbow_r": "LowerArm_R",
        "wrist_r": "Hand_R",
        "hip_l": "UpperLeg_L",
        "knee_l": "LowerLeg_L",
        "ankle_l": "Foot_L",
        "hip_r": "UpperLeg_R",
        "knee_r": "LowerLeg_R",
        "ankle_r": "Foot_R",
    },
}

#: Head rule and points per skeleton family: (rule, head start, head end or top of the neck).
_HEAD = {
    "acclaim": ("acclaim", "upperneck", "head"),
    "cmu_bvh": ("acclaim", "Head", "Head_end"),
    "bandai_bvh": ("neck", "Neck", "Head"),
}

#: Markers of the Vicon / CMU set that :func:`to_eval_joints` uses.
MARKERS = (
    "LFHD",
    "RFHD",
    "LBHD",
    "RBHD",
    "C7",
    "T10",
    "CLAV",
    "STRN",
    "LSHO",
    "LELB",
    "LWRA",
    "LWRB",
    "RSHO",
    "RELB",
    "RWRA",
    "RWRB",
    "LFWT",
    "RFWT",
    "LBWT",
    "RBWT",
    "LKNE",
    "LANK",
    "RKNE",
    "RANK",
)


#: Plug-in Gait's names of the markers of :data:`MARKERS` it names differently (ASIS and PSIS markers).
PLUGIN_GAIT_NAMES = {"LFWT": "LASI", "RFWT": "RASI", "LBWT": "LPSI", "RBWT": "RPSI"}
#: The same with one sacrum marker for both PSIS markers.
PLUGIN_GAIT_SACRUM_NAMES = {"LFWT": "LASI", "RFWT": "RASI", "LBWT": "SACR", "RBWT": "SACR"}
#: Markers of the Plug-in Gait set that :func:`to_eval_joints` uses (with ``LPSI RPSI``, or ``SACR``).
PLUGIN_GAIT_MARKERS = tuple(dict.fromkeys(PLUGIN_GAIT_NAMES.get(m, m) for m in MARKERS))
PLUGIN_GAIT_SACRUM_MARKERS = tuple(dict.fromkeys(PLUGIN_GAIT_SACRUM_NAMES.get(m, m) for m in MARKERS))
#: Vicon's modelled joint centres: evaluation joint -> point name, used as the joint where a file has it.
JOINT_CENTRES = {
    "shoulder_l": "LSJC",
    "elbow_l": "LEJC",
    "wrist_l": "LWJC",
    "shoulder_r": "RSJC",
    "elbow_r": "REJC",
    "wrist_r": "RWJC",
    "hip_l": "LHJC",
    "knee_l": "LKJC",
    "ankle_l": "LAJC",
    "hip_r": "RHJC",
    "knee_r": "RKJC",
    "ankle_r": "RAJC",
}
#: Marker families: name -> the names they give the markers of :data:`MARKERS` (the others as there).
_MARKER_SETS = {"vicon_markers": {}, "plugin_gait": PLUGIN_GAIT_NAMES, "plugin_gait_sacrum": PLUGIN_GAIT_SACRUM_NAMES}


def _unit(v: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _frame(forward: np.ndarray, left: np.ndarray | None = None, up: np.ndarray | None = None) -> np.ndarray:
    """Orthonormal right-handed axes ``(T, 3, 3)`` (columns x forward, y left, z up).

    From ``forward`` and exactly one of ``left`` (kept exactly) or ``up`` (kept
    exactly); ``forward`` is made orthogonal to it.
    """
    kept = left if left is not None else up
    k = _unit(kept)
    x = _unit(forward - np.sum(forward * k, axis=-1, keepdims=True) * k)
    if left is not None:
        y, z = k, np.cross(x, k)
    else:
        y, z = np.cross(k, x), k
    return np.stack([x, y, z], axis=-1)


def _in_frame(axes: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World vector ``(T, 3)`` of ``local`` coordinates ``(T, 3)`` or ``(3,)`` in ``axes``."""
    return np.einsum("tij,tj->ti", axes, np.broadcast_to(local, (axes.shape[0], 3)))


def _acclaim_head(p: _Points, start: str, end: str, shoulder_l: str, shoulder_r: str) -> np.ndarray:
    forward = _unit(np.cross(p(shoulder_l) - p(shoulder_r), p(end) - p(start)))
    return p(end) + ACCLAIM_HEAD_FORWARD * forward


def _skeleton_joints(family: str, p: _Points) -> dict[str, np.ndarray]:
    table = _SKELETONS[family]
    joints = {joint: p(name) for joint, name in table.items()}
    rule, a, b = _HEAD[family]
    if rule == "acclaim":
        joints["head"] = _acclaim_head(p, a, b, table["shoulder_l"], table["shoulder_r"])
    else:
        joints["head"] = p(b) + BANDAI_HEAD_UP * _unit(p(b) - p(a))
    return joints


def _pelvis(lf: np.ndarray, rf: np.ndarray, lb: np.ndarray, rb: np.ndarray):
    """Front and back midpoints, axes, width and depth of the pelvis from its four markers (module docstring)."""
    front, back = 0.5 * (lf + rf), 0.5 * (lb + rb)
    pelvis = _frame(front - back, left=0.5 * (lf + lb) - 0.5 * (rf + rb))
    width = np.linalg.norm(lf - rf, axis=-1)
    depth = np.linalg.norm(front - back, axis=-1)
    return front, back, pelvis, width, depth


def _hip(front: np.ndarray, pelvis: np.ndarray, width: np.ndarray, depth: np.ndarray, sign: float) -> np.ndarray:
    """Hip centre by the Harrington et al. 2007 regression in the pelvis frame (``sign`` +1 left, -1 right)."""
    hip_local = np.stack([-0.24 * depth - 0.0099, sign * (0.33 * width + 0.0073), -0.30 * width - 0.0109], -1)
    return front + _in_frame(pelvis, hip_local)


def _marker_joints(p: _Points) -> dict[str, np.ndarray]:
    def mid(a: str, b: str) -> np.ndarray:
        return 0.5 * (p(a) + p(b))

    front, back, pelvis, width, depth = _pelvis(p("LFWT"), p("RFWT"), p("LBWT"), p("RBWT"))
    thorax = _frame(mid("CLAV", "STRN") - mid("C7", "T10"), up=mid("C7", "CLAV") - mid("T10", "STRN"))
    joints = {
        "pelvis": 0.5 * (front + back),
        "thorax": mid("C7", "CLAV"),
        "head": 0.5 * (mid("LFHD", "RFHD") + mid("LBHD", "RBHD")),
    }
    for side, sign in (("l", 1.0), ("r", -1.0)):
        s = side.upper()
        joints[f"hip_{side}"] = _hip(front, pelvis, width, depth, sign)
        medial = -sign * pelvis[..., 1]
        joints[f"knee_{side}"] = p(f"{s}KNE") + KNEE_WIDTH_HALF * medial
        joints[f"ankle_{side}"] = p(f"{s}ANK") + ANKLE_WIDTH_HALF * medial
        joints[f"shoulder_{side}"] = (
            p(f"{s}SHO") - SHOULDER_DOWN * thorax[..., 2] + SHOULDER_OUT * sign * thorax[..., 1]
        )
        wrist_bar = mid(f"{s}WRA", f"{s}WRB")
        along = _unit(wrist_bar - p(f"{s}ELB"))
        palmar = sign * _unit(np.cross(along, p(f"{s}WRA") - p(f"{s}WRB")))
        joints[f"elbow_{side}"] = p(f"{s}ELB") + ELBOW_IN * palmar
        joints[f"wrist_{side}"] = wrist_bar + WRIST_DISTAL * along + WRIST_PALMAR * palmar
    return joints


#: The hip joints, which a mapping may give by ``[hips]``.
HIPS = ("hip_l", "hip_r")


#: The ``[hips]`` keys of a marker mapping file: the two pairs of pelvis markers, left first.
HIP_KEYS = ("asis", "psis", "sacrum")


@dataclass(frozen=True)
class MarkerMapping:
    """A lab's own marker set: evaluation joint -> the markers whose mean is the joint.

    Read from a TOML file by :func:`load_marker_mapping` (``docs/formats.md``,
    "Marker mapping files"), applied by :func:`to_eval_joints`.

    Attributes
    ----------
    joints : dict
        Evaluation joint -> tuple of marker names (one or more); every joint of
        :data:`EVAL_JOINTS`, the hips unless ``hips`` is given.
    hips : tuple of str, optional
        ``(left ASIS, right ASIS, left PSIS, right PSIS)``: the hips by the
        regression the built-in sets use (one sacrum marker given twice).
    path : str, optional
        The file it was read from, named in errors.
    """

    joints: dict
    hips: tuple | None = None
    path: str | None = None

    def __post_init__(self):
        def fail(message):
            raise MocapFileError(message, self.path)

        if not isinstance(self.joints, dict):
            fail(f"joints: expected a dict of evaluation joint -> marker names, got {type(self.joints).__name__}")
        unknown = [j for j in self.joints if j not in EVAL_JOINTS]
        if unknown:
            fail(f"[joints]: unknown joint(s) {', '.join(map(repr, unknown))}; the joints are {' '.join(EVAL_JOINTS)}")
        for joint, names in self.joints.items():
            if not isinstance(names, tuple) or not names:
                fail(f"[joints] {joint}: expected a marker name or a non-empty list of them, got {names!r}")
            for name in names:
                if not isinstance(name, str) or not name.strip():
                    fail(f"[joints] {joint}: marker names must be non-empty strings, got {name!r}")
        hip_joints = [j for j in HIPS if j in self.joints]
        if self.hips is not None:
            if hip_joints:
                fail(f"the hips are given twice: in [joints] ({' '.join(hip_joints)}) and by [hips]; keep one")
            if len(self.hips) != 4 or not all(isinstance(n, str) and n.strip() for n in self.hips):
                fail(f"[hips]: expected four marker names (left, right ASIS; left, right PSIS), got {self.hips!r}")
        missing = [j for j in EVAL_JOINTS if j not in self.joints and not (self.hips is not None and j in HIPS)]
        if missing:
            hint = " (or give the hips by a [hips] table)" if set(missing) & set(HIPS) else ""
            fail(f"[joints]: missing joint(s) {' '.join(missing)}{hint}")

    @property
    def markers(self) -> tuple[str, ...]:
        """Every marker the mapping uses, each once, in the order of the file."""
        names = [n for joint in EVAL_JOINTS for n in self.joints.get(joint, ())] + list(self.hips or ())
        return tuple(dict.fromkeys(names))


def load_marker_mapping(path: str | Path) -> MarkerMapping:
    """Read a marker mapping file (TOML; ``docs/formats.md``, "Marker mapping files").

    ::

        [joints]            # each evaluation joint: one marker, or a list whose mean is the joint
        head = ["LFHD", "RFHD", "LBHD", "RBHD"]
        shoulder_l = "LSHO"
        # ... all 15 of EVAL_JOINTS (hip_l, hip_r here or by [hips])
        [hips]              # optional: hip centres by the regression of the built-in sets
        asis = ["LASI", "RASI"]
        psis = ["LPSI", "RPSI"]   # or: sacrum = "SACR"

    Raises
    ------
    MocapFileError
        Naming the file and the problem: unreadable, not TOML, an unknown table,
        key or joint, a missing joint, an empty list or a value of the wrong type.
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as exc:
        raise MocapFileError(f"cannot read the marker mapping ({exc.strerror or exc})", path) from exc
    except tomllib.TOMLDecodeError as exc:
        raise MocapFileError(f"not a valid TOML file ({exc})", path) from exc

    def fail(message):
        raise MocapFileError(message, path)

    extra = [key for key in data if key not in ("joints", "hips")]
    if extra:
        fail(f"unknown table or key(s) {', '.join(map(repr, extra))}; expected [joints] and optionally [hips]")
    table = data.get("joints")
    if not isinstance(table, dict):
        fail("expected a [joints] table (evaluation joint = marker name or list of marker names)")
    joints = {}
    for joint, value in table.items():
        names = (value,) if isinstance(value, str) else tuple(value) if isinstance(value, list) else None
        if names is None:
            fail(f"[joints] {joint}: expected a marker name or a list of them, got {type(value).__name__} {value!r}")
        if not names:
            fail(f"[joints] {joint}: the list of markers is empty")
        joints[joint] = names
    hips = None
    if "hips" in data:
        hips = _read_hips(data["hips"], fail)
    return MarkerMapping(joints, hips, str(path))


def _read_hips(table, fail) -> tuple[str, str, str, str]:
    if not isinstance(table, dict):
        fail("[hips] must be a table: asis = [left, right] and psis = [left, right] or sacrum = name")
    extra = [key for key in table if key not in HIP_KEYS]
    if extra:
        fail(f"[hips]: unknown key(s) {', '.join(map(repr, extra))}; expected asis and psis or sacrum")

    def pair(key):
        value = table[key]
        if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, str) and v for v in value)):
            fail(f"[hips] {key}: expected two marker names [left, right], got {value!r}")
        return tuple(value)

    if "asis" not in table:
        fail("[hips]: missing asis = [left, right] (the front pelvis markers)")
    if ("psis" in table) == ("sacrum" in table):
        fail("[hips]: give exactly one of psis = [left, right] or sacrum = name (the back pelvis markers)")
    if "psis" in table:
        back = pair("psis")
    else:
        sacrum = table["sacrum"]
        if not (isinstance(sacrum, str) and sacrum):
            fail(f"[hips] sacrum: expected one marker name, got {sacrum!r}")
        back = (sacrum, sacrum)
    return pair("asis") + back


def _mapped_joints(mapping: MarkerMapping, motion: MotionData, p: _Points) -> dict[str, np.ndarray]:
    present = set(motion.names)
    missing = [name for name in mapping.markers if name not in present]
    if missing:
        lower = {name.lower(): name for name in motion.names}
        near = [f"{name} (the file has {lower[name.lower()]})" for name in missing if name.lower() in lower]
        hint = f"; names match exactly, case included: {', '.join(near)}" if near else ""
        raise MocapFileError(
            f"marker(s) {' '.join(missing)} of the mapping are not in {motion.source or 'the motion'} "
            f"({len(present)} points: {' '.join(motion.names[:40])}{' ...' if len(present) > 40 else ''}){hint}",
            mapping.path,
        )
    joints = {}
    for joint, names in mapping.joints.items():
        joints[joint] = p(names[0]) if len(names) == 1 else np.mean([p(n) for n in names], axis=0)
    if mapping.hips is not None:
        front, _back, pelvis, width, depth = _pelvis(*(p(n) for n in mapping.hips))
        joints["hip_l"] = _hip(front, pelvis, width, depth, 1.0)
        joints["hip_r"] = _hip(front, pelvis, width, depth, -1.0)
    return joints


#: Families in the order :func:`detect_family` tries them: name -> (kind, names required).
FAMILIES = {
    "eval": ("skeleton", EVAL_JOINTS),
    **{name: ("skeleton", tuple(table.values()) + _HEAD[name][1:]) for name, table in _SKELETONS.items()},
    "vicon_markers": ("markers", MARKERS),
    "plugin_gait": ("markers", PLUGIN_GAIT_MARKERS),
    "plugin_gait_sacrum": ("markers", PLUGIN_GAIT_SACRUM_MARKERS),
}


def detect_family(motion: MotionData) -> str:
    """Which skeleton or marker set ``motion`` is.

    Returns
    -------
    str
        A key of :data:`FAMILIES`: ``"eval"`` (already the evaluation joints, e.g.
        a truth ``.npz``), ``"acclaim"`` (ASF/AMC), ``"cmu_bvh"``, ``"bandai_bvh"``,
        ``"vicon_markers"`` (C3D, the CMU set), ``"plugin_gait"`` or
        ``"plugin_gait_sacrum"`` (C3D, Vicon's Plug-in Gait set with PSIS or sacrum markers).

    Raises
    ------
    MocapFileError
        For any other set of names; the message lists what each family needs.
    """
    names = set(motion.names)
    for name, (kind, required) in FAMILIES.items():
        if kind == motion.kind and names.issuperset(required):
            return name
    expected = "; ".join(f"{name} ({kind}): {' '.join(required)}" for name, (kind, required) in FAMILIES.items())
    raise MocapFileError(
        f"unknown {motion.kind} ({len(names)} points: {' '.join(motion.names[:40])}"
        f"{' ...' if len(names) > 40 else ''}); expected the names of one of: {expected}",
        motion.source or None,
    )


def to_eval_joints(motion: MotionData, mapping: MarkerMapping | None = None) -> MotionData:
    """The 15 evaluation joints of a motion (module docstring: the rules).

    Parameters
    ----------
    motion : MotionData
        From any reader of :mod:`core.mocap`.
    mapping : MarkerMapping, optional
        A lab's own marker set (:func:`load_marker_mapping`), used instead of
        :func:`detect_family`'s sets; its marker names match the points' names exactly.

    Returns
    -------
    MotionData
        ``kind="skeleton"``, ``names`` = :data:`EVAL_JOINTS`, ``parents=None``,
        same frames, fps and source.

    Raises
    ------
    MocapFileError
        When the skeleton or marker set is not one :func:`detect_family` knows, or
        ``motion`` lacks a marker of ``mapping`` (naming the mapping file and the markers).
    """
    index = {name: i for i, name in enumerate(motion.names)}

    def p(name: str) -> np.ndarray:
        return motion.positions[:, index[name]]

    family = None if mapping is not None else detect_family(motion)
    if mapping is not None:
        joints = _mapped_joints(mapping, motion, p)
    elif family == "eval":
        joints = {name: p(name) for name in EVAL_JOINTS}
    elif family in _MARKER_SETS:
        rename = _MARKER_SETS[family]
        joints = _marker_joints(lambda name: p(rename.get(name, name)))
        joints.update({joint: p(centre) for joint, centre in JOINT_CENTRES.items() if centre in index})
    else:
        joints = _skeleton_joints(family, p)
    positions = np.stack([joints[name] for name in EVAL_JOINTS], axis=1)
    return MotionData(positions, EVAL_JOINTS, motion.fps, None, motion.source, "skeleton")
