"""Motion capture: BVH, ASF/AMC and C3D readers, joint ground truth, the 15 evaluation joints.

Every reader returns a :class:`MotionData` (metres, wombat's right-handed z-up
world) and raises :class:`~core.errors.MocapFileError` for a file it cannot
read: one that is not a regular file (a FIFO, a device, a folder) or is over
the size limit (:func:`core.fileio.max_file_bytes`), or whose values no person
can have (the bounds of :mod:`core.mocap._common`), naming the file and the line.
:func:`load_eval_joints` goes from any supported file to the evaluation joints of
DESIGN.md in one call.
"""

from core.mocap.asfamc import AsfBone, AsfSkeleton, read_amc, read_asf
from core.mocap.bvh import read_bvh
from core.mocap.c3d_reader import read_c3d
from core.mocap.load import find_asf, load_eval_joints, load_motion
from core.mocap.mapping import EVAL_JOINTS, MarkerMapping, detect_family, load_marker_mapping, to_eval_joints
from core.mocap.motion import MotionData
from core.mocap.truth import load_truth_npz, save_truth_npz

__all__ = [
    "EVAL_JOINTS",
    "AsfBone",
    "AsfSkeleton",
    "MarkerMapping",
    "MotionData",
    "detect_family",
    "find_asf",
    "load_eval_joints",
    "load_marker_mapping",
    "load_motion",
    "load_truth_npz",
    "read_amc",
    "read_asf",
    "read_bvh",
    "read_c3d",
    "save_truth_npz",
    "to_eval_joints",
]
