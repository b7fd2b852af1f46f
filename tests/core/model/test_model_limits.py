"""Model inputs that used to end in a traceback, a hang or unbounded memory, and the bounds that refuse them.

Files that are not regular files (a FIFO, /dev/zero, a folder) and files over the size limit;
geometry no person can have (a 50 m radius, a 1e-300 m one, joints metres apart), from a file
(ModelFileError with the line) and from code (ModelError); deep and long models through
``wombat model check``.
"""

from __future__ import annotations

import math
import os
import re
import threading
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.cli import TREE_INDENT_LEVELS, main
from core.errors import ModelError, ModelFileError
from core.model.body import (
    MAX_LENGTH,
    MAX_OFFSET,
    MAX_RADIUS,
    MAX_ROOT_DISTANCE,
    MIN_SIZE,
    Body,
    Box,
    EllipticCylinder,
    Ellipsoid,
    EvalPoint,
    JointAxis,
    Placement,
    Segment,
    Sphere,
)
from core.model.default import DEFAULT_MODEL_PATH, default_body
from core.model.xml import dumps_body, load_body, loads_body

# line numbers matter: the tests below refer to them
MODEL = """\
<?xml version='1.0' encoding='UTF-8'?>
<body name="limits" format="wombat-body" version="1">
  <segment name="pelvis">
    <anchor translation="0 0 0.95"/>
    <axis name="tx" lower="-10" upper="10"/>
    <shape type="sphere" r="0.12"/>
    <point name="pelvis" position="0 0 0"/>
  </segment>
  <segment name="thigh" parent="pelvis">
    <anchor translation="0.09 0 0"/>
    <axis name="rx" lower="-20" upper="120"/>
    <shape type="elliptic_cylinder" r1="0.07" r2="0.08" h="0.4">
      <placement translation="0 0 -0.4"/>
    </shape>
    <shape type="box" sx="0.1" sy="0.1" sz="0.1"/>
    <shape type="ellipsoid" a="0.05" b="0.06" c="0.2"/>
    <point name="knee" position="0 0 -0.42"/>
  </segment>
</body>
"""


def _where(path, line: int) -> str:
    return f"^{re.escape(str(path))}, line {line}: "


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


# ----------------------------------------------------------------------------- not a regular file


def test_a_fifo_is_refused_without_hanging(tmp_path):
    fifo = tmp_path / "model.xml"
    os.mkfifo(fifo)
    with (
        _Unblocker(fifo),
        pytest.raises(
            ModelFileError,
            match=r"is a named pipe \(FIFO\), expected a regular "
            r"model file",
        ) as info,
    ):
        load_body(fifo)
    assert info.value.path == str(fifo)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero here")
def test_dev_zero_is_refused_unread():
    with pytest.raises(ModelFileError, match=r"^/dev/zero: is a device, expected a regular model file"):
        load_body("/dev/zero")


def test_a_file_over_the_size_limit_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "big.xml"
    path.write_text(MODEL.replace("</body>", "<!--" + "x" * 4000 + "-->\n</body>"), encoding="utf-8")
    monkeypatch.setenv("WOMBAT_MAX_FILE_MB", "0.001")  # 1 KiB
    with pytest.raises(
        ModelFileError,
        match=r"big.xml: the model file is .* MiB, over the limit of .* \(set "
        r"WOMBAT_MAX_FILE_MB to raise it\)",
    ):
        load_body(path)
    monkeypatch.delenv("WOMBAT_MAX_FILE_MB")
    assert load_body(path).n_segments == 2


# ----------------------------------------------------------------------------- geometry bounds, from a file

GEOMETRY = [
    ('r="0.12"', 'r="50"', 6, "sphere r must be from 0.001 to 1 m, got 50.0"),
    ('r="0.12"', 'r="1e-300"', 6, "sphere r must be from 0.001 to 1 m, got 1e-300"),
    ('r="0.12"', 'r="0.0009"', 6, "sphere r must be from 0.001 to 1 m"),
    ('r1="0.07"', 'r1="1.5"', 12, "elliptic cylinder r1 must be from 0.001 to 1 m, got 1.5"),
    ('h="0.4"', 'h="2.5"', 12, "elliptic cylinder h must be from 0.001 to 2 m, got 2.5"),
    ('sx="0.1"', 'sx="3"', 15, "box sx must be from 0.001 to 2 m, got 3.0"),
    ('c="0.2"', 'c="1e300"', 16, "ellipsoid c must be from 0.001 to 1 m"),
    (
        '<placement translation="0 0 -0.4"/>',
        '<placement translation="0 0 -40"/>',
        13,
        r"elliptic cylinder placement translation \(0, 0, -40\) is 40 m from its frame's origin; at most 3 m",
    ),
    (
        '<anchor translation="0.09 0 0"/>',
        '<anchor translation="1e300 0 0"/>',
        10,
        r"segment 'thigh': anchor translation \(1e\+300, 0, 0\) is 1e\+300 m from its frame's origin; at most 3 m",
    ),
    ('<anchor translation="0.09 0 0"/>', '<anchor translation="3 1 0"/>', 10, ".* is 3.16228 m from"),
    (
        '<anchor translation="0 0 0.95"/>',
        '<anchor translation="0 1500 0"/>',
        4,
        "segment 'pelvis': anchor translation .* is 1500 m from its frame's origin; at most 1000 m",
    ),
    ('position="0 0 -0.42"', 'position="0 0 -4.2"', 17, r"point 'knee' position \(0, 0, -4.2\) is 4.2 m"),
    ('lower="-10" upper="10"', 'lower="-1e6" upper="10"', 5, r"axis tx: lower -1e\+06 m is more than 1000 m"),
]


@pytest.mark.parametrize("old, new, line, reason", GEOMETRY, ids=[g[1] for g in GEOMETRY])
def test_geometry_beyond_a_person_is_refused_with_the_line(tmp_path, old, new, line, reason):
    assert MODEL.count(old) == 1
    path = tmp_path / "model.xml"
    path.write_text(MODEL.replace(old, new), encoding="utf-8")
    with pytest.raises(ModelFileError, match=_where(path, line) + reason) as info:
        load_body(path)
    assert info.value.line == line and info.value.path == str(path)


def test_the_bounds_themselves_are_accepted():
    text = (
        MODEL.replace('r="0.12"', f'r="{MAX_RADIUS!r}"')
        .replace('h="0.4"', f'h="{MAX_LENGTH!r}"')
        .replace('sx="0.1"', f'sx="{MIN_SIZE!r}"')
        .replace('position="0 0 -0.42"', f'position="0 0 {-MAX_OFFSET!r}"')
        .replace('<anchor translation="0 0 0.95"/>', f'<anchor translation="0 0 {MAX_ROOT_DISTANCE!r}"/>')
    )
    body = loads_body(text)
    assert body.segment("pelvis").shapes[0].r == MAX_RADIUS and body.point_local[1, 2] == -MAX_OFFSET
    assert loads_body(dumps_body(body)) == body


# ----------------------------------------------------------------------------- geometry bounds, in code


@pytest.mark.parametrize(
    "make, reason",
    [
        (lambda: Sphere(50.0), "sphere r must be from 0.001 to 1 m, got 50.0"),
        (lambda: Sphere(1e-300), "sphere r must be from 0.001 to 1 m, got 1e-300"),
        (lambda: EllipticCylinder(0.05, 0.05, 2.01), "elliptic cylinder h must be from 0.001 to 2 m"),
        (lambda: Box(0.1, 0.1, math.inf), "box sz must be a positive length"),
        (lambda: Ellipsoid(0.1, 1.01, 0.1), "ellipsoid b must be from 0.001 to 1 m"),
        (lambda: Sphere(0.1, Placement((0.0, 3.01, 0.0))), r"sphere placement translation \(0, 3.01, 0\) is 3.01 m"),
        (lambda: Sphere(0.1, "not a placement"), "sphere placement must be a Placement"),
        (lambda: EvalPoint("p", (1e300, 1e300, 0.0)), r"point 'p' position .* is 1.41421e\+300 m"),
        (lambda: Segment("child", "root", anchor=Placement((0.0, 0.0, -3.5))), "anchor translation .* at most 3 m"),
        (lambda: Segment("root", anchor=Placement((0.0, 0.0, 1e4))), "at most 1000 m"),
        (lambda: JointAxis("tz", -1.0, 2e3), "axis tz: upper 2000 m is more than 1000 m"),
        (lambda: JointAxis("ty", locked=True, value=-1e9), "axis ty: value -1e\\+09 m"),
    ],
)
def test_bodies_built_in_code_are_held_to_the_same_bounds(make, reason):
    with pytest.raises(ModelError, match=reason):
        make()


def test_the_shipped_models_are_within_the_bounds():
    body = load_body(DEFAULT_MODEL_PATH)
    assert body == default_body() and body.n_segments == 18
    for seg in body.segments:
        for shape in seg.shapes:
            assert MIN_SIZE <= min(getattr(shape, f) for f in shape.__dataclass_fields__ if f != "placement")


_LENGTHS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=1e-4, max_value=5.0),
    st.sampled_from([MIN_SIZE, MAX_RADIUS, MAX_LENGTH]),
)
_FUZZ = settings(max_examples=200, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_FUZZ
@given(kind=st.sampled_from(["r", "r1", "h", "sx", "c", "anchor", "placement", "point", "tx"]), value=_LENGTHS)
def test_any_number_is_built_within_the_bounds_or_refused(kind, value):
    """Property: in code and in a file, a number is either kept (and within the bounds) or refused with a
    ModelError (ModelFileError with the line for a file); nothing else comes out."""
    text = {
        "r": ('r="0.12"', f'r="{value!r}"'),
        "r1": ('r1="0.07"', f'r1="{value!r}"'),
        "h": ('h="0.4"', f'h="{value!r}"'),
        "sx": ('sx="0.1"', f'sx="{value!r}"'),
        "c": ('c="0.2"', f'c="{value!r}"'),
        "anchor": ('<anchor translation="0.09 0 0"/>', f'<anchor translation="{value!r} 0 0"/>'),
        "placement": ('<placement translation="0 0 -0.4"/>', f'<placement translation="0 {value!r} 0"/>'),
        "point": ('position="0 0 -0.42"', f'position="0 0 {value!r}"'),
        "tx": ('lower="-10" upper="10"', f'lower="-10" upper="{value!r}"'),
    }[kind]
    document = MODEL.replace(*text)
    try:
        body = loads_body(document)
    except ModelFileError as exc:
        assert exc.path == "<string>" and exc.line is not None
        return
    thigh = body.segment("thigh")
    kept = {
        "r": body.segment("pelvis").shapes[0].r,
        "r1": thigh.shapes[0].r1,
        "h": thigh.shapes[0].h,
        "sx": thigh.shapes[1].sx,
        "c": thigh.shapes[2].c,
        "anchor": thigh.anchor.translation[0],
        "placement": thigh.shapes[0].placement.translation[1],
        "point": thigh.points[0].position[2],
        "tx": body.upper[0],
    }[kind]
    assert kept == value
    bound = {
        "r": MAX_RADIUS,
        "r1": MAX_RADIUS,
        "c": MAX_RADIUS,
        "h": MAX_LENGTH,
        "sx": MAX_LENGTH,
        "anchor": MAX_OFFSET,
        "placement": MAX_OFFSET,
        "point": MAX_OFFSET,
        "tx": MAX_ROOT_DISTANCE,
    }[kind]
    assert abs(value) <= bound and (kind in ("anchor", "placement", "point", "tx") or value >= MIN_SIZE)
    # the same number in code: the same verdict
    assert body == Body(body.segments, name=body.name)


# ----------------------------------------------------------------------------- deep and long models


def _chain(n: int, reverse: bool = False, cycle: bool = False) -> str:
    """A model that is one chain of ``n`` segments (s0 the root), written root first or leaf first."""
    segments = []
    for i in range(n):
        parent = f' parent="s{i - 1}"' if i else (f' parent="s{n - 1}"' if cycle else "")
        axis = '<axis name="tx" lower="-1" upper="1"/>' if i == 0 else '<axis name="rx" lower="-10" upper="10"/>'
        segments.append(
            f'  <segment name="s{i}"{parent}>\n    <anchor translation="0 0 0.01"/>\n    {axis}\n'
            f'    <shape type="sphere" r="0.01"/>\n  </segment>\n'
        )
    if reverse:
        segments.reverse()
    return (
        '<?xml version=\'1.0\' encoding=\'UTF-8\'?>\n<body name="chain" format="wombat-body" version="1">\n'
        + "".join(segments)
        + "</body>\n"
    )


def test_model_check_prints_a_deep_tree(tmp_path, capsys):
    path = tmp_path / "deep.xml"
    path.write_text(_chain(14), encoding="utf-8")
    assert main(["model", "check", str(path)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0] == f"{path}: model 'chain' is valid" and "14 segments, 14 DOFs" in lines[1]
    tree = lines[2:16]
    for depth, line in enumerate(tree):
        indent = len(line) - len(line.lstrip(" "))
        assert indent == 2 + 2 * min(depth, TREE_INDENT_LEVELS)
        name = line.split()[0] if depth <= TREE_INDENT_LEVELS else " ".join(line.split()[:2])
        assert name == (f"s{depth}" if depth <= TREE_INDENT_LEVELS else f"[{depth}] s{depth}")
        assert f"joint s{depth} " in line and "shapes sphere" in line
    assert lines[16] == "  evaluation points: -"


def test_a_long_chain_in_reverse_order_loads_and_prints(tmp_path, capsys):
    """Leaf first, 20 000 segments: a parent search that rescans the list per segment (quadratic) takes
    minutes here, a linear one seconds."""
    n = 20_000
    path = tmp_path / "chain.xml"
    path.write_text(_chain(n, reverse=True), encoding="utf-8")
    assert main(["model", "check", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == n + 3 and max(map(len, lines)) < 120
    tree = lines[2:-1]  # parents first: the root, then each segment below the one before
    assert [line.split()[0] for line in tree[: TREE_INDENT_LEVELS + 1]] == [
        f"s{i}" for i in range(TREE_INDENT_LEVELS + 1)
    ]
    assert [line.split()[:2] for line in tree[TREE_INDENT_LEVELS + 1 :]] == [
        [f"[{i}]", f"s{i}"] for i in range(TREE_INDENT_LEVELS + 1, n)
    ]


def test_a_long_body_in_code_and_its_subtrees():
    """10 000 segments and points: the duplicate-point check and subtree were quadratic (seconds to
    minutes); linear, they take a fraction of a second."""
    n = 10_000
    segments = [
        Segment(f"s{i}", f"s{i - 1}" if i else None, shapes=(Sphere(0.01),), points=(EvalPoint(f"p{i}"),))
        for i in range(n)
    ]
    body = Body(reversed(segments))
    assert body.segment_names == tuple(f"s{i}" for i in range(n))
    assert body.parents.tolist() == list(range(-1, n - 1)) and body.n_points == n
    assert body.subtree(0) == list(range(n)) and body.subtree(n - 3) == [n - 3, n - 2, n - 1]
    with pytest.raises(ModelError, match="duplicate evaluation point name.*: p7"):
        Body(segments[:-1] + [Segment(f"s{n - 1}", f"s{n - 2}", points=(EvalPoint("p7"),))])


def test_a_long_cycle_is_reported_briefly():
    n = 2000
    text = _chain(n, cycle=True).replace('<axis name="tx" lower="-1" upper="1"/>', "")
    with pytest.raises(
        ModelFileError,
        match=r"^<string>, line 3: segment 's0' is part of a parent cycle "
        r"\(s0 -> s1999 -> s1998 -> s1997 -> s1996 -> \.\.\. 1991 more "
        r"\.\.\. -> s4 -> s3 -> s2 -> s1 -> s0\)",
    ):
        loads_body(text)


@pytest.mark.parametrize("height", [100.0, 0.01])
def test_scaling_beyond_a_person_is_refused_with_the_reason(height):
    from core.model.adapt import body_height, scale_to_height

    with pytest.raises(
        ModelError,
        match=rf"body 'human39' cannot be scaled to {height:g} m: elliptic cylinder r1 "
        r"must be from 0.001 to 1 m",
    ):
        scale_to_height(default_body(), height)
    assert body_height(scale_to_height(default_body(), 2.2)) == pytest.approx(2.2)


def test_xinclude_is_not_followed(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("do-not-read", encoding="utf-8")
    include = f'<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="{secret}" parse="text"/>'
    for where in ('<point name="knee" position="0 0 -0.42"/>', "</segment>\n</body>"):
        text = MODEL.replace(where, include + where, 1)
        with pytest.raises(ModelFileError) as info:
            loads_body(text)
        assert "This element is not expected" in str(info.value) and "do-not-read" not in str(info.value)
