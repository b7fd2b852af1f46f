"""Property: whatever bytes a reader is handed, only MocapFileError comes out.

Random bytes, and small valid files mutated (truncated, lines deleted, duplicated
or swapped, characters and numbers replaced), for the BVH, ASF, AMC, C3D and
truth-npz readers.  Numeric warnings count as failures too: a reader must catch
overflow itself.
"""

from __future__ import annotations

import io
import warnings
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.errors import MocapFileError
from core.mocap import EVAL_JOINTS, MotionData, load_truth_npz, read_amc, read_asf, read_bvh, read_c3d

FUZZ = settings(
    max_examples=150,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LeftHip
  {
    OFFSET 8 -5 0
    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
    JOINT LeftKnee
    {
      OFFSET 0 -40 0
      CHANNELS 3 Xrotation Zrotation Yrotation
      End Site
      {
        OFFSET 0 -40 0
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 90 0 0 0 0 8 -5 0 0 0 0 10 0 0
1 91 0 5 -5 5 8 -5 0 10 0 0 20 0 0
2 92 0 10 -10 10 8 -5 0 20 0 0 30 5 0
"""

ASF = """:version 1.10
:name fuzz
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
   a skeleton to mutate
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0.34 -0.94 0
     length 7
     axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 2
     name ltibia
     direction 0.34 -0.94 0
     length 7
     axis 0 0 20 XYZ
    dof rx
  end
:hierarchy
  begin
    root lfemur
    lfemur ltibia
  end
"""

AMC = """#!OML:ASF fuzz.asf
:FULLY-SPECIFIED
:DEGREES
1
root 1 17 2 -174 -44 172
lfemur -31.9 1.9 -26.5
ltibia 76.3
2
root 1.1 17.1 2.1 -170 -40 170
lfemur -30 2 -25
ltibia 70
"""

#: Replacements that probe number parsing and overflow.
TOKENS = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "1e-320",
    "99999999999999999999",
    "1_0",
    "0x10",
    "{",
    "}",
    "",
    " ",
    ":",
    "#",
    "(",
    "end",
    "begin",
    "root",
    "JOINT",
    "End Site",
    "CHANNELS 0",
    "\x00",
    "\xe9",
    "\u2028",
]


@st.composite
def mutated_text(draw, valid: str) -> bytes:
    """``valid`` with one to four random edits, encoded in a random codec."""
    text = valid
    for _ in range(draw(st.integers(1, 4))):
        lines = text.split("\n")
        i = draw(st.integers(0, max(len(lines) - 1, 0)))
        op = draw(
            st.sampled_from(
                [
                    "truncate",
                    "delete",
                    "delete",
                    "duplicate",
                    "duplicate",
                    "swap",
                    "char",
                    "char",
                    "token",
                    "token",
                    "token",
                ]
            )
        )
        if op == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
            continue
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        else:
            words = lines[i].split(" ")
            k = draw(st.integers(0, len(words) - 1))
            if op == "char" and words[k]:
                c = draw(st.integers(0, len(words[k]) - 1))
                words[k] = words[k][:c] + draw(st.characters(codec="utf-8")) + words[k][c + 1 :]
            else:
                words[k] = draw(st.sampled_from(TOKENS))
            lines[i] = " ".join(words)
        text = "\n".join(lines)
    return text.encode(draw(st.sampled_from(["utf-8"] * 8 + ["latin-1", "utf-16"])), errors="replace")


@st.composite
def mutated_bytes(draw, valid: bytes) -> bytes:
    """``valid`` with one to four byte-level edits (truncation, new bytes or words, deleted or repeated ranges)."""
    data = bytearray(valid)
    for _ in range(draw(st.integers(1, 4))):
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        op = draw(st.sampled_from(["truncate", "byte", "byte", "word", "word", "delete", "repeat"]))
        if op == "truncate":
            del data[i:]
        elif op == "byte":
            data[i] = draw(st.sampled_from([0, 1, 0x7F, 0x80, 0xFF, draw(st.integers(0, 255))]))
        elif op == "word":  # a count, offset or scale of a header
            data[i : i + 4] = draw(
                st.sampled_from([0, 1, 2, 255, 0x7FFF, 0xFFFF, 0x7FFFFFFF, 0xFFFFFFFF, draw(st.integers(0, 2**32 - 1))])
            ).to_bytes(4, "little")
        elif op == "delete":
            del data[i : i + draw(st.integers(1, 64))]
        else:
            data[i:i] = data[i : i + draw(st.integers(1, 64))]
    return bytes(data)


def _only_mocap_errors(read, path, data: bytes) -> None:
    """``read(path)`` returns a consistent MotionData or raises MocapFileError naming the file."""
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            motion = read(path)
        except MocapFileError as exc:
            assert exc.path == str(path) and str(exc).startswith(f"{path}: ")
            return
    assert isinstance(motion, MotionData) and motion.n_frames >= 1
    assert not np.isinf(motion.positions).any()
    if motion.parents is not None:  # a skeleton the reader posed: every joint is known
        assert np.isfinite(motion.positions).all()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def skeleton(folder):
    path = folder / "valid.asf"
    path.write_text(ASF)
    return read_asf(path)


def test_valid_samples_are_valid(folder, skeleton):
    path = folder / "valid.bvh"
    path.write_text(BVH)
    assert read_bvh(path).n_frames == 3
    path = folder / "valid.amc"
    path.write_text(AMC)
    assert read_amc(path, skeleton).n_frames == 2


@FUZZ
@given(data=st.one_of(st.binary(max_size=2000), mutated_text(BVH)))
def test_bvh(folder, data):
    _only_mocap_errors(read_bvh, folder / "fuzz.bvh", data)


@FUZZ
@given(data=st.one_of(st.binary(max_size=2000), mutated_text(ASF)))
def test_asf(folder, data):
    def read(path):
        read_asf(path)
        return MotionData(np.zeros((1, 1, 3)), ("root",), 1.0)

    _only_mocap_errors(read, folder / "fuzz.asf", data)


@FUZZ
@given(data=st.one_of(st.binary(max_size=2000), mutated_text(AMC)))
def test_amc(folder, skeleton, data):
    _only_mocap_errors(lambda path: read_amc(path, skeleton), folder / "fuzz.amc", data)


@FUZZ
@given(data=st.data())
def test_c3d(folder, c3d_bytes, data):
    frames = [np.array([[10.0 * k, 20, 30, 1], [0, 0, 0, -1], [1, 2, 3, 0]]) for k in range(5)]
    valid = c3d_bytes(frames, ["s:A", "B", "C"])
    blob = data.draw(st.one_of(st.binary(max_size=3000), mutated_bytes(valid)))
    _only_mocap_errors(read_c3d, folder / "fuzz.c3d", blob)


def _npy(array) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


#: The members of a valid truth file.
MEMBERS = {
    "joints": _npy(np.arange(2 * 15 * 3, dtype=float).reshape(2, 15, 3)),
    "names": _npy(np.array(EVAL_JOINTS)),
    "fps": _npy(np.float64(30.0)),
}


def _zip(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in members.items():
            archive.writestr(f"{name}.npy", data)
    return buffer.getvalue()


@st.composite
def npz_with_a_mutated_member(draw) -> bytes:
    """A sound zip archive whose members are valid but for one mutated, swapped or missing ``.npy``."""
    members = dict(MEMBERS)
    key = draw(st.sampled_from(sorted(members)))
    op = draw(st.sampled_from(["mutate", "mutate", "swap", "drop"]))
    if op == "mutate":
        members[key] = draw(mutated_bytes(members[key]))
    elif op == "swap":
        members[key] = members[draw(st.sampled_from(sorted(members)))]
    else:
        del members[key]
    return _zip(members)


@FUZZ
@given(data=st.one_of(st.binary(max_size=3000), mutated_bytes(_zip(MEMBERS)), npz_with_a_mutated_member()))
def test_truth_npz(folder, data):
    _only_mocap_errors(load_truth_npz, folder / "fuzz.npz", data)


def test_truth_npz_sample_is_valid(folder):
    (folder / "valid.npz").write_bytes(_zip(MEMBERS))
    assert load_truth_npz(folder / "valid.npz").names == EVAL_JOINTS
