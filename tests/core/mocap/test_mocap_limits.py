"""Motion-capture inputs that used to end in a traceback, a hang or unbounded memory.

Not regular files (a FIFO, /dev/zero), files over the size limit, values no person can have
(a root 10 km away, a 1e300 offset, a frame time of 1e300 s), frame counts and archives that
promise more than they hold, motions and resamplings over the memory cap; and ``scene
from-mocap`` refusing such a motion before it makes a grid.
"""

from __future__ import annotations

import io
import os
import re
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from core.errors import MocapFileError
from core.mocap import EVAL_JOINTS, MotionData, load_motion, load_truth_npz, read_amc, read_asf, read_bvh, read_c3d
from core.mocap._common import MAX_JOINTS

#: Hips 95 cm up, a leg hanging 84 cm with a foot, a spine and head 90 cm up (centimetres: the unit
#: guess says cm).
BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT LeftUpLeg
  {
    OFFSET 10 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT LeftLeg
    {
      OFFSET 0 -42 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT LeftFoot
      {
        OFFSET 0 -42 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        End Site
        {
          OFFSET 0 0 15
        }
      }
    }
  }
  JOINT Spine
  {
    OFFSET 0 50 0
    End Site
    {
      OFFSET 0 40 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 95 0 0 0 0 0 0 0 0 0 0 0 0 0
5 95 0 0 0 0 10 0 0 -10 0 0 0 0 0
10 95 0 0 0 0 20 0 0 -20 0 0 0 0 0
"""


def _line(needle: str) -> int:
    """The line of BVH on which ``needle`` first appears."""
    return BVH[: BVH.index(needle)].count("\n") + 1


FIRST_FRAME_LINE = _line("0 95 0 0")


def _write(tmp_path: Path, text: str, name: str = "take.bvh") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _error(path: Path, text: str) -> str:
    return f"^{re.escape(str(path))}: {text}"


class _Unblocker:
    """A hang guard for FIFO tests: if a reader blocks opening the FIFO, a writer opens and closes it
    after a while, so a regression fails the test (the reader sees an empty file) instead of hanging it."""

    def __init__(self, fifo: Path, after: float = 5.0):
        self.fifo, self.after, self.done = fifo, after, threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        if self.done.wait(self.after):
            return
        while not self.done.is_set():
            try:
                os.close(os.open(self.fifo, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:  # no reader yet
                time.sleep(0.05)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.done.set()
        self.thread.join()


def test_bvh_sample_is_valid(tmp_path):
    m = read_bvh(_write(tmp_path, BVH))
    assert m.n_frames == 3 and m.fps == 30.0 and m.names[-1] == "Spine_end"
    assert m.positions[0, 0].tolist() == pytest.approx([0.0, 0.0, 0.95])  # cm guessed, z up


# ----------------------------------------------------------------------------- not a regular file

READERS = [
    ("take.bvh", "BVH file", read_bvh),
    ("take.c3d", "C3D file", read_c3d),
    ("truth.npz", "truth file", load_truth_npz),
    ("skeleton.asf", "ASF file", read_asf),
]


@pytest.mark.parametrize("name, what, reader", READERS, ids=[r[0] for r in READERS])
def test_a_fifo_is_refused_without_hanging(tmp_path, name, what, reader):
    fifo = tmp_path / name
    os.mkfifo(fifo)
    with (
        _Unblocker(fifo),
        pytest.raises(
            MocapFileError,
            match=_error(
                fifo,
                rf"is a named pipe \(FIFO\), "
                rf"expected a regular {what}",
            ),
        ),
    ):
        reader(fifo)
    if name != "skeleton.asf":
        with _Unblocker(fifo), pytest.raises(MocapFileError, match="named pipe"):
            load_motion(fifo)


ASF = """:units
  length 0.45
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   orientation 0 0 0
:bonedata
  begin
     name lfemur
     direction 0 -1 0
     length 7
     axis 0 0 0 XYZ
     dof rx
  end
:hierarchy
  begin
    root lfemur
  end
"""


def test_a_fifo_amc_is_refused_without_hanging(tmp_path):
    asf = _write(tmp_path, ASF, "s.asf")
    assert read_amc(_write(tmp_path, "1\nroot 0 0 0 0 0 0\nlfemur 5\n", "ok.amc"), read_asf(asf)).n_frames == 1
    fifo = tmp_path / "s.amc"
    os.mkfifo(fifo)
    with (
        _Unblocker(fifo),
        pytest.raises(
            MocapFileError,
            match=r"is a named pipe \(FIFO\), expected a regular "
            r"AMC file",
        ),
    ):
        read_amc(fifo, read_asf(asf))


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero here")
@pytest.mark.parametrize("name, what, reader", READERS, ids=[r[0] for r in READERS])
def test_dev_zero_is_refused_unread(name, what, reader):
    with pytest.raises(MocapFileError, match=f"^/dev/zero: is a device, expected a regular {what}"):
        reader("/dev/zero")


def test_files_over_the_size_limit_are_refused(tmp_path, monkeypatch):
    path = _write(tmp_path, BVH + "\n" * 3000)
    monkeypatch.setenv("WOMBAT_MAX_FILE_MB", "0.001")
    with pytest.raises(
        MocapFileError,
        match=_error(
            path,
            r"the BVH file is .* MiB, over the limit of .* \(set "
            r"WOMBAT_MAX_FILE_MB to raise it\)",
        ),
    ):
        read_bvh(path)


# ----------------------------------------------------------------------------- values beyond a person

BVH_RANGES = [
    # one root value of 1e6 (cm): 10 km away; once, this made scene from-mocap allocate 10.5 GiB
    (
        lambda t: t.replace("5 95 0 0", "1e6 95 0 0"),
        f"line {FIRST_FRAME_LINE + 1}: frame 1: Xposition of Hips is 1e+04 m (at 0.01 m per file unit); "
        "at most 1000 m is allowed",
    ),
    (lambda t: t.replace("10 95 0 0", "10 -2e5 0 0"), f"line {FIRST_FRAME_LINE + 2}: frame 2: Yposition of Hips"),
    (
        lambda t: t.replace("Frame Time: 0.0333333", "Frame Time: 1e300"),
        f"line {_line('Frame Time')}: Frame Time 1e+300 s is outside 1e-05 to 10 s (0.1 to 100000 frames per second)",
    ),
    (
        lambda t: t.replace("Frame Time: 0.0333333", "Frame Time: 1e-300"),
        f"line {_line('Frame Time')}: Frame Time 1e-300 s is outside",
    ),
    (lambda t: t.replace("Frame Time: 0.0333333", "Frame Time: 11"), f"line {_line('Frame Time')}: Frame Time 11 s"),
    # the body overflows, so no unit can be guessed from its size: metres
    (
        lambda t: t.replace("OFFSET 10 0 0", "OFFSET 1e300 0 0"),
        f"line {_line('OFFSET 10')}: OFFSET of LeftUpLeg is 1e+300 m long (at 1 m per file unit); at most 10 m "
        "is allowed",
    ),
    # a 1 km foot makes the body look like millimetres: still 100 m
    (
        lambda t: t.replace("OFFSET 0 0 15", "OFFSET 0 0 1e5"),
        f"line {_line('OFFSET 0 0 15')}: OFFSET of LeftFoot_end is 100 m long (at 0.001 m per file unit)",
    ),
    (lambda t: t.replace("Frames: 3", "Frames: 1000000000000"), "truncated: 'Frames: 1000000000000' but only 3"),
]


@pytest.mark.parametrize("edit, message", BVH_RANGES, ids=[m[:40] for _, m in BVH_RANGES])
def test_bvh_values_beyond_a_person_are_refused_with_the_line(tmp_path, edit, message):
    path = _write(tmp_path, edit(BVH))
    with pytest.raises(MocapFileError, match=_error(path, re.escape(message))) as info:
        read_bvh(path)
    assert info.value.path == str(path)


def test_offset_bound_applies_after_an_explicit_unit(tmp_path):
    path = _write(tmp_path, BVH)
    assert read_bvh(path, unit=0.01).n_frames == 3
    with pytest.raises(
        MocapFileError,
        match=rf"line {_line('OFFSET 0 -42')}: OFFSET of LeftLeg is 42 m long "
        r"\(at 1 m per file unit\)",
    ):
        read_bvh(path, unit=1.0)


def test_scene_from_mocap_refuses_the_motion_before_making_a_grid(tmp_path):
    from core.volume.scene import scene_from_mocap

    path = _write(tmp_path, BVH.replace("5 95 0 0", "1e6 95 0 0"))
    out = tmp_path / "scene"
    with pytest.raises(MocapFileError, match=_error(path, f"line {FIRST_FRAME_LINE + 1}: frame 1: Xposition")):
        scene_from_mocap(path, out, frames=2)
    assert not out.exists() or not any(out.iterdir())


def test_too_many_joints_are_refused(tmp_path):
    joints = "".join(f"JOINT j{i}\n{{\nOFFSET 0 1 0\n}}\n" for i in range(MAX_JOINTS))
    text = BVH.replace("  JOINT LeftUpLeg", joints + "  JOINT LeftUpLeg", 1)
    path = _write(tmp_path, text)
    with pytest.raises(MocapFileError, match=f"the hierarchy has more than {MAX_JOINTS} joints and End Sites"):
        read_bvh(path)


def test_motions_over_the_memory_cap_are_refused_before_they_are_made(tmp_path, monkeypatch):
    monkeypatch.setenv("WOMBAT_MAX_MOTION_MB", "0.0001")  # about 100 bytes
    path = _write(tmp_path, BVH)
    with pytest.raises(
        MocapFileError,
        match=_error(
            path,
            r"3 frames of 7 points would take .* MiB, over the limit "
            r"of .* MiB \(set WOMBAT_MAX_MOTION_MB to raise it\)",
        ),
    ):
        read_bvh(path)


def test_a_bad_memory_cap_setting_is_an_error_naming_the_variable(monkeypatch):
    from core.mocap._common import max_motion_bytes

    monkeypatch.setenv("WOMBAT_MAX_MOTION_MB", "")
    assert max_motion_bytes() == 1024 * 2**20
    for text in ("lots", "0", "-1", "inf"):
        monkeypatch.setenv("WOMBAT_MAX_MOTION_MB", text)
        with pytest.raises(ValueError, match="WOMBAT_MAX_MOTION_MB must be a positive number"):
            max_motion_bytes()


def test_resampling_over_the_memory_cap_is_refused():
    slow = MotionData(np.zeros((1000, 15, 3)), EVAL_JOINTS, 0.1, source="slow.bvh")
    assert slow.resample(0.2).n_frames == 1999
    with pytest.raises(
        MocapFileError,
        match=r"^slow.bvh: resampling 1000 frames from 0.1 to 100000 fps would make "
        r"9.99e\+08 frames of 15 points, over the limit",
    ):
        slow.resample(1e5)
    tiny = MotionData(np.zeros((2, 1, 3)), ("a",), 1e-300)
    with pytest.raises(MocapFileError, match="resampling 2 frames"):
        tiny.resample(30.0)


# ----------------------------------------------------------------------------- truth archives


def _archive(**members: bytes) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(f"{name}.npy", data)
    return buffer.getvalue()


def _npy(array) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def test_truth_entries_are_checked_before_they_are_unpacked(tmp_path, monkeypatch):
    """A zip entry of 4 MiB of zeros compresses to a few KiB; over a 1 MiB limit it is refused unread."""
    path = tmp_path / "truth.npz"
    path.write_bytes(
        _archive(
            joints=_npy(np.zeros((100_000, 15, 3), np.float32)),
            names=_npy(np.array(EVAL_JOINTS)),
            fps=_npy(np.float64(30.0)),
        )
    )
    assert path.stat().st_size < 100_000
    monkeypatch.setenv("WOMBAT_MAX_FILE_MB", "1")
    with pytest.raises(
        MocapFileError,
        match=_error(
            path,
            r"'joints' would unpack to 17.2 MiB, over the limit of "
            r"1 MiB \(set WOMBAT_MAX_FILE_MB to raise it\)",
        ),
    ):
        load_truth_npz(path)
    monkeypatch.delenv("WOMBAT_MAX_FILE_MB")
    assert load_truth_npz(path).n_frames == 100_000


@pytest.mark.parametrize(
    "joints, fps, message",
    [
        (np.full((2, 15, 3), 2000.0), 30.0, "joints: frame 0, joint 0 is at x = 2e+03 m; at most 1000 m"),
        (np.zeros((2, 15, 3)), 1e6, "fps must be from 0.1 to 100000, found 1e+06"),
        (np.zeros((2, 15, 3)), 0.01, "fps must be from 0.1 to 100000, found 0.01"),
    ],
)
def test_truth_values_beyond_a_person_are_refused(tmp_path, joints, fps, message):
    path = tmp_path / "truth.npz"
    path.write_bytes(_archive(joints=_npy(joints), names=_npy(np.array(EVAL_JOINTS)), fps=_npy(np.float64(fps))))
    with pytest.raises(MocapFileError, match=_error(path, re.escape(message))):
        load_truth_npz(path)


def test_asf_with_too_many_bones_is_refused(tmp_path):
    bones = "".join(
        f"  begin\n     name b{i}\n     direction 0 1 0\n     length 1\n     axis 0 0 0 XYZ\n  end\n"
        for i in range(MAX_JOINTS + 1)
    )
    path = _write(tmp_path, ASF.replace(":bonedata\n", ":bonedata\n" + bones), "many.asf")
    with pytest.raises(MocapFileError, match=f"many.asf: line .*: :bonedata has more than {MAX_JOINTS} bones"):
        read_asf(path)


def test_amc_over_the_memory_cap_is_refused_before_it_is_made(tmp_path, monkeypatch):
    skeleton = read_asf(_write(tmp_path, ASF, "s.asf"))
    amc = _write(tmp_path, "".join(f"{k}\nroot 0 0 0 0 0 0\nlfemur 5\n" for k in range(1, 101)), "long.amc")
    assert read_amc(amc, skeleton).n_frames == 100
    monkeypatch.setenv("WOMBAT_MAX_MOTION_MB", "0.001")
    with pytest.raises(MocapFileError, match=_error(amc, "100 frames of 2 points would take .* over the limit")):
        read_amc(amc, skeleton)


def test_a_text_motion_of_too_many_lines_is_refused_before_it_is_split(tmp_path, monkeypatch):
    import core.mocap._common as common
    from core.mocap.asfamc import read_asf

    path = tmp_path / "many.asf"
    path.write_text("#\n" * 50)
    monkeypatch.setattr(common, "MAX_LINES", 20)
    with pytest.raises(MocapFileError, match=_error(path, "the ASF file has 51 lines, more than the 20")):
        read_asf(path)
