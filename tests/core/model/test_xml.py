"""Tests of the body model file format (core.model.xml)."""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree

from core.errors import ModelError, ModelFileError
from core.model import xml as model_xml
from core.model.body import (
    AXES,
    SHAPE_TYPES,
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
from core.model.xml import SCHEMA_PATH, dumps_body, load_body, loads_body, save_body

# line numbers matter: the error tests below refer to them
VALID = """\
<?xml version='1.0' encoding='UTF-8'?>
<body name="test" format="wombat-body" version="1">
  <segment name="pelvis" joint="root">
    <anchor translation="0 0 0.95" rotation="0 0 0"/>
    <axis name="tx" lower="-10" upper="10"/>
    <axis name="rz" lower="-180" upper="180" circular="true"/>
    <axis name="ry" locked="true" value="5"/>
    <shape type="elliptic_cylinder" r1="0.16" r2="0.11" h="0.2">
      <placement translation="0 0 -0.1" rotation="0 0 0"/>
    </shape>
    <point name="pelvis" position="0 0 0"/>
  </segment>
  <segment name="abdomen" parent="pelvis" joint="lumbar">
    <anchor translation="0 0 0.1"/>
    <axis name="rx" lower="-60" upper="30"/>
    <shape type="box" sx="0.3" sy="0.2" sz="0.25"/>
    <point name="thorax" position="0 0 0.25"/>
  </segment>
  <segment name="head" parent="abdomen">
    <anchor translation="0 0 0.3" rotation="10 0 -5"/>
    <axis name="rz" lower="-80" upper="80"/>
    <shape type="sphere" r="0.1"/>
    <shape type="ellipsoid" a="0.08" b="0.09" c="0.11"/>
    <point name="head" position="0 0 0.1"/>
  </segment>
</body>
"""


def hand_built_body() -> Body:
    """Three segments, every shape type, locked and circular axes, points, rotated placements."""
    rad = math.radians
    pelvis = Segment(
        "pelvis",
        joint="root",
        anchor=Placement((0.0, 0.0, 0.95), (rad(5), 0.0, 0.0)),
        axes=(
            JointAxis("tx", -2.0, 2.0),
            JointAxis("ty", locked=True, value=0.1),
            JointAxis("tz", -0.5, 1.5),
            JointAxis("rx", rad(-30), rad(45)),
            JointAxis("rz", circular=True),
        ),
        shapes=(EllipticCylinder(0.16, 0.11, 0.2, Placement((0.0, 0.0, -0.1), (0.0, 0.0, rad(90)))),),
        points=(EvalPoint("pelvis", (0.0, 0.0, 0.0)),),
    )
    trunk = Segment(
        "trunk",
        parent="pelvis",
        anchor=Placement((0.0, 0.0, 0.1)),
        axes=(JointAxis("rx", rad(-60), rad(30)), JointAxis("ry", rad(-35.5), rad(35.25))),
        shapes=(Ellipsoid(0.15, 0.1, 0.25, Placement((0.0, 0.0, 0.25))), Box(0.3, 0.2, 0.05)),
        points=(EvalPoint("thorax", (0.0, 0.0, 0.5)), EvalPoint("sternum", (0.0, 0.09, 0.35))),
    )
    head = Segment(
        "head",
        parent="trunk",
        joint="neck",
        anchor=Placement((0.0, 0.0, 0.55), (rad(-10), rad(2.5), rad(170))),
        axes=(JointAxis("ry", locked=True, value=rad(5)), JointAxis("rz", rad(-80), rad(80))),
        shapes=(Sphere(0.1, Placement((0.0, 0.0, 0.12))),),
        points=(EvalPoint("head", (0.0, 0.0, 0.2)),),
    )
    return Body([pelvis, trunk, head], name="three")


def write(tmp_path: Path, text: str | bytes, name: str = "model.xml") -> Path:
    path = tmp_path / name
    if isinstance(text, str):
        path.write_text(text, encoding="utf-8")
    else:
        path.write_bytes(text)
    return path


def at(path: Path, line: int | None, reason: str) -> str:
    """The regular expression of a ModelFileError message at ``path`` (and ``line``)."""
    where = re.escape(str(path)) + (f", line {line}" if line is not None else "")
    return f"^{where}: .*{reason}"


# ----------------------------------------------------------------------------- round trips


def test_round_trip_hand_built_body():
    body = hand_built_body()
    data = dumps_body(body)
    again = loads_body(data)
    assert again == body
    assert dumps_body(again) == data


def test_save_and_load_file(tmp_path):
    body = hand_built_body()
    path = tmp_path / "three.xml"
    save_body(body, path)
    assert load_body(path) == body
    assert load_body(str(path)) == body
    assert sorted(p.name for p in tmp_path.iterdir()) == ["three.xml"]


def test_file_round_trip_is_exact_and_byte_stable(tmp_path):
    path = write(tmp_path, VALID)
    first = load_body(path)
    out = tmp_path / "out.xml"
    save_body(first, out)
    second = load_body(out)
    assert second == first
    data = out.read_bytes()
    save_body(second, out)
    assert out.read_bytes() == data
    assert dumps_body(loads_body(data)) == data


def test_values_are_converted_from_degrees():
    body = loads_body(VALID)
    pelvis = body.segment("pelvis")
    assert pelvis.joint == "root" and pelvis.parent is None
    assert pelvis.anchor == Placement((0.0, 0.0, 0.95))
    assert pelvis.axis("tx") == JointAxis("tx", -10.0, 10.0)  # metres, not converted
    assert pelvis.axis("rz") == JointAxis("rz", -math.pi, math.pi, circular=True)
    assert pelvis.axis("ry") == JointAxis("ry", locked=True, value=math.radians(5))
    assert pelvis.shapes == (EllipticCylinder(0.16, 0.11, 0.2, Placement((0.0, 0.0, -0.1))),)
    head = body.segment("head")
    assert head.joint == "head" and head.parent == "abdomen"
    assert head.anchor.rotation == (math.radians(10), 0.0, math.radians(-5))
    assert [s.kind for s in head.shapes] == ["sphere", "ellipsoid"]
    assert body.dof_names == ("root.tx", "root.rz", "lumbar.rx", "head.rz")
    assert body.point_names == ("pelvis", "thorax", "head")


def test_written_format():
    text = dumps_body(loads_body(VALID)).decode("utf-8")
    assert text.startswith(
        "<?xml version='1.0' encoding='UTF-8'?>\n<body name=\"test\" format=\"wombat-body\" "
        'version="1">\n  <segment name="pelvis" joint="root">\n    <anchor '
    )
    lines = text.splitlines()
    assert '    <anchor translation="0 0 0.95"/>' in lines  # zero rotation omitted
    assert '    <axis name="ry" locked="true" value="5"/>' in lines
    assert '    <axis name="rz" lower="-180" upper="180" circular="true"/>' in lines  # limits always on free axes
    assert '    <axis name="tx" lower="-10" upper="10"/>' in lines
    assert '  <segment name="head" parent="abdomen">' in lines  # joint equal to the name omitted
    assert '    <anchor translation="0 0 0.3" rotation="10 0 -5"/>' in lines
    assert '      <placement translation="0 0 -0.1"/>' in lines
    assert '    <shape type="box" sx="0.3" sy="0.2" sz="0.25"/>' in lines
    assert text.endswith("</body>\n")
    # axes are written in the canonical order tx ty tz rx ry rz
    assert text.index('name="tx"') < text.index('name="ry"') < text.index('name="rz"')


@pytest.mark.parametrize(
    "degrees",
    [
        "12.3456789012345",
        "0.1",
        "-179.999999999",
        "1e-7",
        "359.5",
        "7.25e+3",
        "33.33333333333333",
        "-0",
        "0.0000000001234",
    ],
)
def test_angles_with_many_digits_round_trip_exactly(degrees):
    text = VALID.replace('value="5"', f'value="{degrees}"')
    first = loads_body(text)
    assert first.segment("pelvis").axis("ry").value == math.radians(float(degrees))
    data = dumps_body(first)
    assert loads_body(data) == first
    assert dumps_body(loads_body(data)) == data


def test_arbitrary_radians_become_stable_after_one_save():
    rng_values = [0.1234567890123456, 1e-13, -3.0000000000000004, 2.718281828459045, 1.0 / 3.0]
    axes = tuple(
        JointAxis(a, -abs(v) - 1.0, abs(v) + 1.0, locked=True, value=v) for a, v in zip(("rx", "ry", "rz"), rng_values)
    )
    body = Body([Segment("root", anchor=Placement(rotation=tuple(rng_values[2:])), axes=axes)], name="r")
    once = loads_body(dumps_body(body))
    for a, b in zip(once.segments[0].axes, body.segments[0].axes):
        assert a.value == pytest.approx(b.value, abs=1e-10)
    data = dumps_body(once)
    assert loads_body(data) == once
    assert dumps_body(loads_body(data)) == data


def test_string_input_and_comments_are_accepted():
    trunk = '  <segment name="abdomen"'
    commented = VALID.replace(trunk, "  <!-- the trunk -->\n  <?pi data?>\n" + trunk)
    assert loads_body(commented) == loads_body(VALID.encode("utf-8"))
    assert loads_body(VALID.replace("<?xml version='1.0' encoding='UTF-8'?>\n", "")) == loads_body(VALID)


def test_default_model_round_trips():
    from core.model.default import build_default_body

    body = build_default_body()
    data = dumps_body(body)
    again = loads_body(data)
    assert again == body
    assert dumps_body(again) == data


def test_schema_enumerations_match_the_body_module():
    schema = etree.parse(str(SCHEMA_PATH))
    ns = {"xs": "http://www.w3.org/2001/XMLSchema"}

    def enumeration(type_name):
        return tuple(schema.xpath(f"//xs:simpleType[@name='{type_name}']//xs:enumeration/@value", namespaces=ns))

    assert enumeration("axisName") == AXES
    assert enumeration("shapeType") == tuple(SHAPE_TYPES)


# ----------------------------------------------------------------------------- errors

ERRORS = [
    # (replace this, with that, line, reason)
    ('lower="-60" upper="30"', 'lower="30" upper="-60"', 15, "lower limit 30 deg is above upper limit -60 deg"),
    ('lower="-10" upper="10"', 'lower="10" upper="-10"', 5, "lower limit 10 m is above upper limit -10 m"),
    ('type="sphere"', 'type="cone"', 22, "'cone' is not an element of the set"),
    ('r="0.1"', 'r="-0.1"', 22, "attribute 'r': The value '-0.1' must be greater than '0'"),
    ('sx="0.3"', 'sx="0"', 16, "attribute 'sx': The value '0' must be greater than '0'"),
    ('r="0.1"', 'r="1e-400"', 22, "The value '1e-400' must be greater than '0'"),
    ('r="0.1"', 'r="nan"', 22, "The value 'nan' is not a positive number"),
    ('r="0.1"', 'r="INF"', 22, "The value 'INF' is not a positive number"),
    ('value="5"', 'value="1e999"', 7, "attribute 'value': The value '1e999' is out of range"),
    ('lower="-80"', 'lower="-1e999"', 21, "attribute 'lower': The value '-1e999' is out of range"),
    (
        'translation="0 0 0.1"',
        'translation="0 0 1E400"',
        14,
        "attribute 'translation': The value '0 0 1E400' is out of range",
    ),
    ('translation="0 0 0.1"', 'translation="0 0"', 14, "The value '0 0' is not three numbers"),
    ('translation="0 0 0.1"', 'translation="0 0 x"', 14, "The value '0 0 x' is not three numbers"),
    ('translation="0 0 0.1"', 'translation="0,0,0.1"', 14, "is not three numbers"),
    ('rotation="10 0 -5"', 'rotation="10 0 -5 1"', 20, "is not three numbers 'rx ry rz' in degrees"),
    ('position="0 0 0.1"', 'position="0 0 0.1 0"', 24, "is not three numbers"),
    ('lower="-60"', 'lower="-6O"', 15, "The value '-6O' is not a finite number"),
    ('locked="true"', 'locked="yes"', 7, "attribute 'locked': The value 'yes' is not 'true' or 'false'"),
    (
        'name="head" parent="abdomen"',
        'name="pelvis" parent="abdomen"',
        19,
        r"duplicate segment name 'pelvis' \(first on line 3\)",
    ),
    (
        'name="head" position',
        'name="thorax" position',
        24,
        r"duplicate evaluation point name 'thorax' \(first on line 17\)",
    ),
    ('parent="abdomen"', 'parent="neck"', 19, "segment 'head': parent 'neck' does not exist"),
    (
        'name="pelvis" joint="root"',
        'name="pelvis" parent="head" joint="root"',
        5,
        r"segment 'pelvis': only the root may translate \(axis tx\)",
    ),
    (
        'parent="pelvis" joint="lumbar"',
        'parent="head" joint="lumbar"',
        13,
        r"segment 'abdomen' is part of a parent cycle \(abdomen -> head -> abdomen\)",
    ),
    ('name="head" parent="abdomen"', 'name="head" parent="head"', 19, "segment 'head' is its own parent"),
    (' parent="abdomen"', "", 19, "segment 'head' is a second root"),
    ('joint="lumbar"', 'joint="root"', 13, "joint name 'root' is already used on line 3"),
    ('r1="0.16" ', "", 8, r"shape type 'elliptic_cylinder' needs the attribute\(s\) r1"),
    ('r="0.1"', 'r="0.1" a="0.2"', 22, r"attribute 'a' does not belong to shape type 'sphere' \(it takes r\)"),
    (
        '<axis name="rz" lower="-80" upper="80"/>',
        '<axis name="rz"/>\n    <axis name="rz" lower="-80" upper="80"/>',
        22,
        "segment 'head': axis rz given twice",
    ),
    ('<axis name="rz" lower="-80" upper="80"/>', '<axis name="tz"/>', 21, "only the root may translate"),
    (
        '<axis name="tx" lower="-10" upper="10"/>',
        '<axis name="tx" circular="true"/>',
        5,
        "a translation cannot be circular",
    ),
    ('<axis name="rz" lower="-80"', '<axis name="rw" lower="-80"', 21, "'rw' is not an element of the set"),
    ('version="1"', 'version="2"', 2, "'2' does not match the fixed value constraint '1'"),
    ('format="wombat-body"', 'format="other"', 2, "does not match the fixed value constraint 'wombat-body'"),
    ('<point name="head" position="0 0 0.1"/>', '<point name="head"/>', 24, "'position' is required but missing"),
    ('<segment name="head" parent="abdomen">', '<segment parent="abdomen">', 19, "'name' is required but missing"),
    (
        '<segment name="head" parent="abdomen">',
        '<segment name="he ad" parent="abdomen">',
        19,
        "The value 'he ad' is not a name without white space",
    ),
    (
        '<anchor translation="0 0 0.1"/>\n    <axis name="rx" lower="-60" upper="30"/>',
        '<axis name="rx" lower="-60" upper="30"/>\n    <anchor translation="0 0 0.1"/>',
        14,
        "'axis': This element is not expected",
    ),
    ('<point name="head"', '<marker name="head"', 24, "'marker': This element is not expected"),
    (
        '<anchor translation="0 0 0.3" rotation="10 0 -5"/>',
        "",
        21,
        r"'axis': This element is not expected. Expected is \( anchor \)",
    ),
    (
        '</segment>\n  <segment name="head"',
        '</segmnt>\n  <segment name="head"',
        18,
        "not well-formed XML: Opening and ending tag mismatch",
    ),
    (
        '<shape type="sphere" r="0.1"/>',
        '<shape type="sphere" r="0.1" r="0.2"/>',
        22,
        "not well-formed XML: Attribute r redefined",
    ),
    ('<point name="head"', '<point name="&head;"', 24, "not well-formed XML: Entity 'head' not defined"),
]


@pytest.mark.parametrize("old, new, line, reason", ERRORS, ids=[e[3][:40] for e in ERRORS])
def test_error_names_file_line_and_reason(tmp_path, old, new, line, reason):
    assert VALID.count(old) == 1
    path = write(tmp_path, VALID.replace(old, new), "bad model.xml")
    with pytest.raises(ModelFileError, match=at(path, line, reason)) as info:
        load_body(path)
    assert info.value.path == str(path) and info.value.line == line
    with pytest.raises(ModelFileError, match=at(Path("<string>"), line, reason)):
        loads_body(VALID.replace(old, new))


def test_a_body_without_root_is_a_cycle():
    text = VALID.replace('name="pelvis" joint="root"', 'name="pelvis" parent="head" joint="root"').replace(
        '    <axis name="tx" lower="-10" upper="10"/>\n', ""
    )
    with pytest.raises(
        ModelFileError,
        match=at(
            Path("<string>"),
            3,
            r"segment 'pelvis' is part of a parent cycle "
            r"\(pelvis -> head -> abdomen -> pelvis\)",
        ),
    ):
        loads_body(text)


@pytest.mark.parametrize(
    "data, line, reason",
    [
        (b"", 1, "not well-formed XML: Document is empty"),
        (b"   \n\n", 3, "not well-formed XML"),
        (VALID[: len(VALID) // 2].encode(), 13, "not well-formed XML"),
        (VALID.replace('name="test"', 'name="t\u00e9st"').encode("latin-1"), 2, "not well-formed XML: .*encoding"),
        (VALID.replace("encoding='UTF-8'", "encoding='no-such-code'").encode(), 1, "Unsupported encoding"),
        (b"\xff\xfe\x00\x00garbage", 1, "not well-formed XML"),
        (b"<model/>", 1, "No matching global declaration available for the validation root"),
        (b'<body xmlns="urn:x" name="x" format="wombat-body" version="1"/>', 1, "No matching global declaration"),
        (b'<body name="x" format="wombat-body" version="1"/>', 1, "Missing child element"),
    ],
)
def test_unreadable_documents(tmp_path, data, line, reason):
    path = write(tmp_path, data)
    with pytest.raises(ModelFileError, match=at(path, line, reason)):
        load_body(path)


def test_declared_encodings_are_honoured():
    latin = VALID.replace("encoding='UTF-8'", "encoding='ISO-8859-1'").replace('name="test"', 'name="t\u00e9st"')
    assert loads_body(latin.encode("latin-1")).name == "t\u00e9st"
    assert loads_body(VALID.replace("encoding='UTF-8'", "encoding='UTF-16'").encode("utf-16")) == loads_body(VALID)


def test_string_that_is_not_unicode_text():
    with pytest.raises(ModelFileError, match=r"^<string>: the text cannot be encoded as UTF-8"):
        loads_body(VALID.replace("test", "\ud800"))


def test_missing_file_and_directory(tmp_path):
    missing = tmp_path / "nothing.xml"
    with pytest.raises(ModelFileError, match=at(missing, None, "no such model file")):
        load_body(missing)
    with pytest.raises(ModelFileError, match=at(tmp_path, None, "is a folder, expected a model file")) as info:
        load_body(tmp_path)
    assert info.value.path == str(tmp_path)


DOCTYPES = [
    # internal entity expansion (billion laughs)
    '<?xml version="1.0"?>\n<!DOCTYPE body [\n <!ENTITY a "aaaaaaaaaa">\n <!ENTITY b "&a;&a;&a;&a;&a;&a;&a;">\n]>\n'
    '<body name="&b;" format="wombat-body" version="1"><segment name="s"><anchor/></segment></body>',
    # external entity in an attribute and in content
    '<?xml version="1.0"?>\n<!DOCTYPE body [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>\n'
    '<body name="&xxe;" format="wombat-body" version="1"><segment name="s"><anchor/></segment></body>',
    '<?xml version="1.0"?>\n<!DOCTYPE body [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>\n'
    '<body name="x" format="wombat-body" version="1">&xxe;<segment name="s"><anchor/></segment></body>',
    # external parameter entity, external DTD
    '<?xml version="1.0"?>\n<!DOCTYPE body [<!ENTITY % p SYSTEM "file:///etc/passwd"> %p;]>\n<body/>',
    '<?xml version="1.0"?>\n<!DOCTYPE body SYSTEM "file:///etc/passwd">\n<body/>',
]


@pytest.mark.parametrize("encoding", ["utf-8", "utf-16", "utf-32"])
@pytest.mark.parametrize("document", DOCTYPES)
def test_doctype_and_entities_are_refused(tmp_path, document, encoding):
    path = write(tmp_path, document.encode(encoding))
    with pytest.raises(ModelFileError, match=at(path, 2, "DOCTYPE and entities are not allowed$")) as info:
        load_body(path)
    assert_no_passwd_in(str(info.value))


@pytest.mark.parametrize("document", DOCTYPES)
def test_doctype_that_reaches_the_parser_is_refused_unresolved(monkeypatch, document):
    # as if the document were in an encoding the byte check does not know (EBCDIC, ...)
    monkeypatch.setattr(model_xml, "_DOCTYPE_ENCODINGS", ())
    with pytest.raises(
        ModelFileError,
        match=r"^<string>(, line \d+)?: (DOCTYPE and entities are not allowed$|"
        r"not well-formed XML: Attribute references external entity)",
    ) as info:
        loads_body(document.encode("utf-8"))
    assert_no_passwd_in(str(info.value))


def assert_no_passwd_in(message: str) -> None:
    passwd = Path("/etc/passwd")
    lines = passwd.read_text(errors="replace").splitlines() if passwd.is_file() else ["root:x:0:0"]
    for line in filter(None, (l.strip() for l in lines)):
        assert line not in message
    assert "root:" not in message


# ----------------------------------------------------------------------------- writing


def test_save_leaves_no_temporary_files(tmp_path):
    body = loads_body(VALID)
    for name in ("a.xml", "b.xml", "a.xml"):
        save_body(body, tmp_path / name)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.xml", "b.xml"]


@pytest.mark.parametrize("broken", ["replace", "fsync", "write"])
def test_failed_save_keeps_the_previous_file(tmp_path, monkeypatch, broken):
    path = tmp_path / "model.xml"
    save_body(hand_built_body(), path)
    before = path.read_bytes()

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    if broken == "write":
        real_fdopen = os.fdopen

        class Failing:
            def __init__(self, fd, mode):
                self.file = real_fdopen(fd, mode)

            def __enter__(self):
                return self

            def __exit__(self, *exc):
                self.file.close()

            def write(self, data):
                self.file.write(data[: len(data) // 2])
                fail()

        monkeypatch.setattr(model_xml.os, "fdopen", Failing)
    else:
        monkeypatch.setattr(model_xml.os, broken, fail)
    with pytest.raises(ModelFileError, match=at(path, None, "cannot write the file: No space left on device")):
        save_body(loads_body(VALID), path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["model.xml"]
    assert load_body(path) == hand_built_body()


def test_save_into_a_missing_folder_or_onto_a_folder(tmp_path):
    with pytest.raises(ModelFileError, match="cannot write the file"):
        save_body(hand_built_body(), tmp_path / "no" / "such.xml")
    (tmp_path / "taken").mkdir()
    with pytest.raises(ModelFileError, match="cannot write the file"):
        save_body(hand_built_body(), tmp_path / "taken")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


@pytest.mark.skipif(os.name != "posix", reason="file modes are POSIX")
def test_save_keeps_the_file_mode(tmp_path):
    path = tmp_path / "model.xml"
    save_body(hand_built_body(), path)
    os.chmod(path, 0o640)
    save_body(loads_body(VALID), path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


@pytest.mark.parametrize(
    "body",
    [
        Body([Segment("with space")], name="b"),
        Body([Segment("ctrl\x01")], name="b"),
        Body([Segment("s", anchor=Placement(rotation=(1e307, 0.0, 0.0)))], name="b"),
    ],
    ids=["space", "control", "huge angle"],
)
def test_bodies_that_cannot_be_written(tmp_path, body):
    with pytest.raises(ModelError, match="cannot be written"):
        dumps_body(body)
    with pytest.raises(ModelError, match="cannot be written"):
        save_body(body, tmp_path / "x.xml")
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- properties

FUZZ = settings(
    max_examples=200, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)


def load_or_refuse(data: bytes | str) -> None:
    """Only ModelFileError may come out; what loads must round-trip exactly."""
    try:
        body = loads_body(data)
    except ModelFileError as exc:
        assert str(exc).startswith("<string>")
        return
    data = dumps_body(body)
    again = loads_body(data)
    assert again == body
    assert dumps_body(again) == data


@FUZZ
@given(st.binary(max_size=600))
def test_random_bytes_are_refused_cleanly(data):
    load_or_refuse(data)


@FUZZ
@given(st.text(max_size=300))
def test_random_text_is_refused_cleanly(text):
    load_or_refuse(text)


_NOISE = st.sampled_from(
    list("<>&;\"'=/!?- .0123456789eE+x\n\t\x00\u00e9") + ["nan", "inf", "1e999", "]]>", "<!--", "&#0;", "\ud800"]
)


@st.composite
def mutations(draw):
    text = VALID
    for _ in range(draw(st.integers(1, 4))):
        operation = draw(st.sampled_from(["delete", "duplicate", "replace", "insert", "swap", "truncate"]))
        if not text:
            break
        i = draw(st.integers(0, len(text) - 1))
        if operation == "delete":
            j = draw(st.integers(i, min(len(text), i + 20)))
            text = text[:i] + text[j:]
        elif operation == "duplicate":
            j = draw(st.integers(i, min(len(text), i + 60)))
            text = text[:j] + text[i:j] + text[j:]
        elif operation == "replace":
            text = text[:i] + draw(_NOISE) + text[i + 1 :]
        elif operation == "insert":
            text = text[:i] + draw(st.one_of(_NOISE, st.characters())) + text[i:]
        elif operation == "swap":
            values = list(re.finditer(r'="([^"]*)"', text))
            if len(values) >= 2:
                a, b = (
                    values[k]
                    for k in sorted(
                        draw(st.lists(st.integers(0, len(values) - 1), min_size=2, max_size=2, unique=True))
                    )
                )
                text = text[: a.start(1)] + b.group(1) + text[a.end(1) : b.start(1)] + a.group(1) + text[b.end(1) :]
        else:
            text = text[:i]
    return text


@FUZZ
@given(mutations(), st.sampled_from(["str", "utf-8", "utf-16"]))
def test_mutated_files_are_refused_cleanly(text, form):
    if form == "str":
        load_or_refuse(text)
    else:
        load_or_refuse(text.encode(form, errors="surrogatepass"))
