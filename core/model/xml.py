"""Body model files: XML <-> :class:`~core.model.body.Body`.

The format (``format="wombat-body" version="1"``) is a flat list of segments,
each naming its parent; it is described by ``resources/schema/body.xsd``::

    <?xml version='1.0' encoding='UTF-8'?>
    <body name="human39" format="wombat-body" version="1">
      <segment name="pelvis" joint="root">
        <anchor translation="0 0 0.95"/>
        <axis name="tx" lower="-10" upper="10"/>
        <axis name="ry" locked="true" value="5"/>
        <axis name="rz" circular="true"/>
        <shape type="elliptic_cylinder" r1="0.16" r2="0.11" h="0.2">
          <placement translation="0 0 -0.1"/>
        </shape>
        <point name="pelvis" position="0 0 0"/>
      </segment>
      <segment name="abdomen" parent="pelvis" joint="lumbar">...</segment>
    </body>

Lengths are metres and angles **degrees** in the file (radians in the code).
Rotations are ``"rx ry rz"``; limits and values of ``tx ty tz`` are metres,
those of ``rx ry rz`` degrees. A segment holds, in this order, one ``anchor``,
then ``axis``, ``shape`` and ``point`` elements.

Writing is deterministic and exact: every optional attribute is omitted when it
has its default value (``parent`` of the root, ``joint`` equal to the name,
``rotation`` of zero, an identity shape ``placement``, axis limits equal to the
:class:`~core.model.body.JointAxis` defaults, ``value="0"``, ``locked`` and
``circular`` when false); lengths are written as the shortest ``repr`` of the
float and angles as a decimal that converts back to the very same radians, so
that load -> save -> load gives an equal body and saving again identical bytes.

Reading is defensive: any problem -- unreadable file (missing, a FIFO, a
device, a folder, larger than :func:`core.fileio.max_file_bytes`), malformed
XML, a DOCTYPE or entity declaration (refused outright, never resolved), a
schema violation, an inconsistent model or geometry outside the human-scale
bounds of :mod:`core.model.body` -- raises :class:`~core.errors.ModelFileError`
naming the file and, where known, the line.  (Past line 65 535 libxml2 takes an
element's line from the text after its start tag: one line late in a pretty-printed
file.)  The tree checks are linear in the number of segments, in any order.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import re
import secrets
import stat
import threading
from functools import lru_cache
from pathlib import Path
from typing import NoReturn

from lxml import etree

from core.errors import ModelError, ModelFileError
from core.fileio import read_regular_bytes
from core.model.body import (
    ROTATION_AXES,
    SHAPE_FIELDS,
    SHAPE_TYPES,
    TRANSLATION_AXES,
    Body,
    EvalPoint,
    JointAxis,
    Placement,
    Segment,
    Shape,
    check_anchor,
    check_offset,
)

__all__ = ["FORMAT", "VERSION", "SCHEMA_PATH", "load_body", "loads_body", "save_body", "dumps_body"]

#: value of the root element's ``format`` attribute
FORMAT = "wombat-body"
#: the format version this module reads and writes
VERSION = "1"
#: the XML schema every model file is validated against
SCHEMA_PATH = Path(__file__).resolve().parents[2] / "resources" / "schema" / "body.xsd"

#: encodings in which a DOCTYPE is refused before the parser sees it
_DOCTYPE_ENCODINGS = ("utf-8", "utf-16-le", "utf-16-be", "utf-32-le", "utf-32-be")
#: one validation at a time: an lxml validator keeps its error log on itself
_SCHEMA_LOCK = threading.Lock()
_AXIS_DEFAULTS = {f.name: f.default for f in dataclasses.fields(JointAxis)}
_SHAPE_ATTRIBUTES = tuple(dict.fromkeys(a for fields in SHAPE_FIELDS.values() for a in fields))

#: what each attribute expects, to make schema messages readable
_EXPECTED = {
    "translation": "three numbers 'x y z'",
    "rotation": "three numbers 'rx ry rz' in degrees",
    "position": "three numbers 'x y z'",
    "name": "a name without white space",
    "parent": "a name without white space",
    "joint": "a name without white space",
    "lower": "a finite number",
    "upper": "a finite number",
    "value": "a finite number",
    "locked": "'true' or 'false'",
    "circular": "'true' or 'false'",
    **{a: "a positive number in metres" for a in _SHAPE_ATTRIBUTES},
}


# ----------------------------------------------------------------------------- reading


def load_body(path: str | os.PathLike) -> Body:
    """Read a body model file.

    Parameters
    ----------
    path : str or path-like
        The model file.

    Returns
    -------
    Body

    Raises
    ------
    ModelFileError
        If the file cannot be read (missing, not a regular file -- a FIFO, a
        device, a folder -- or larger than :func:`core.fileio.max_file_bytes`),
        is not a valid model file, or describes an inconsistent body or one
        outside the human-scale bounds of :mod:`core.model.body`; the message
        names the file and, where known, the line.
    """
    data = read_regular_bytes(path, lambda message, where: ModelFileError(message, str(where)), "model file")
    return loads_body(data, path=str(path))


def loads_body(data: bytes | str, path: str = "<string>") -> Body:
    """Parse a body model from the contents of a model file.

    Parameters
    ----------
    data : bytes or str
        The document. Bytes are decoded as the XML declaration says (UTF-8 by
        default); a str is taken as already decoded text.
    path : str
        Name of the source, used in error messages.

    Returns
    -------
    Body

    Raises
    ------
    ModelFileError
        On any problem, see :func:`load_body`.
    """
    root = _parse(data, path)
    _validate(root, path)
    return _Reader(path).body(root)


def _parse(data: bytes | str, path: str) -> etree._Element:
    """Parse ``data`` safely into an element tree; refuse DTDs and entities."""
    if isinstance(data, str):
        try:
            raw = data.encode("utf-8")
        except UnicodeEncodeError as exc:
            raise ModelFileError(f"the text cannot be encoded as UTF-8: {exc.reason}", path) from exc
        encoding = "utf-8"
    else:
        raw = bytes(data)
        encoding = None
    for encoding_guess in _DOCTYPE_ENCODINGS:
        doctype = raw.find("<!DOCTYPE".encode(encoding_guess))
        if doctype >= 0:
            line = raw.count("\n".encode(encoding_guess), 0, doctype) + 1
            raise ModelFileError("DOCTYPE and entities are not allowed", path, line)
    parser = etree.XMLParser(
        resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False, encoding=encoding
    )
    try:
        root = etree.fromstring(raw, parser)
    except etree.XMLSyntaxError as exc:
        # the parser's own log holds this parse's errors only, the first one is the cause
        entry = parser.error_log[0] if len(parser.error_log) else None
        message = (entry.message if entry is not None else exc.msg).strip()
        line = entry.line if entry is not None else exc.lineno
        raise ModelFileError(f"not well-formed XML: {message}", path, line or None) from None
    except etree.LxmlError as exc:
        raise ModelFileError(f"cannot parse the file: {exc}", path) from None
    info = root.getroottree().docinfo
    # a DOCTYPE in yet another encoding (EBCDIC where libxml2 has iconv, ...) escapes the check above;
    # the parser has read it but resolved nothing
    if info.doctype or info.internalDTD is not None or info.externalDTD is not None:
        raise ModelFileError("DOCTYPE and entities are not allowed", path)
    return root


@lru_cache(maxsize=1)
def _schema() -> etree.XMLSchema:
    """The model schema, loaded once."""
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False)
    try:
        return etree.XMLSchema(etree.parse(str(SCHEMA_PATH), parser))
    except (OSError, etree.LxmlError) as exc:
        raise ModelFileError(f"cannot load the model schema: {exc}", str(SCHEMA_PATH)) from None


def _schema_problem(root: etree._Element) -> tuple[str, int | None] | None:
    """The first schema violation of ``root`` as ``(reason, line)``, or None if it is valid."""
    try:
        with _SCHEMA_LOCK:
            _schema().assertValid(root)
    except etree.DocumentInvalid as exc:
        entry = exc.error_log[0] if len(exc.error_log) else None
        if entry is None:
            return str(exc), None
        return _readable(entry.message.strip()), entry.line or None
    return None


def _readable(message: str) -> str:
    """Make a libxml2 schema message readable: no facet tags, no regular expressions."""
    message = re.sub(r"\[facet '\w+'\] ", "", message)
    attribute = re.search(r"attribute '(\w+)'", message)
    expected = _EXPECTED.get(attribute.group(1)) if attribute else None
    if expected:
        message = re.sub(
            r"The value ('.*') is not accepted by the pattern '.*'", rf"The value \1 is not {expected}", message
        )
        message = re.sub(
            r"^(.*: )('.*') is not a valid value of the atomic type '[\w:]+'",
            rf"\1The value \2 is not {expected}",
            message,
        )
    return message


def _validate(root: etree._Element, path: str) -> None:
    problem = _schema_problem(root)
    if problem is not None:
        raise ModelFileError(problem[0], path, problem[1])


class _located:
    """Turn a :class:`ModelError` raised inside into a ModelFileError at ``element``'s line.

    A class rather than a generator-based context manager: it is entered several times per segment,
    and a model may have tens of thousands of them.
    """

    __slots__ = ("path", "element")

    def __init__(self, path: str, element: etree._Element):
        self.path, self.element = path, element

    def __enter__(self) -> None:
        return None

    def __exit__(self, kind, exc, traceback) -> bool:
        if exc is not None and isinstance(exc, ModelError) and not isinstance(exc, ModelFileError):
            raise ModelFileError(str(exc), self.path, self.element.sourceline) from exc
        return False


class _Reader:
    """Builds a Body from a schema-valid tree, checking what the schema cannot.

    Parameters
    ----------
    path : str
        Name of the source, for error messages.
    """

    def __init__(self, path: str):
        self.path = path
        self.point_lines: dict[str, int] = {}

    def fail(self, element: etree._Element, message: str) -> NoReturn:
        raise ModelFileError(message, self.path, element.sourceline)

    # -- numbers (their lexical form is guaranteed by the schema) -------------
    def number(self, element: etree._Element, attribute: str, degrees: bool = False) -> float:
        value = float(element.get(attribute))
        if not math.isfinite(value):
            self.fail(
                element,
                f"Element {element.tag!r}, attribute {attribute!r}: The value "
                f"{element.get(attribute)!r} is out of range.",
            )
        return math.radians(value) if degrees else value

    def vector(self, element: etree._Element, attribute: str, degrees: bool = False) -> tuple[float, ...]:
        text = element.get(attribute)
        if text is None:
            return (0.0, 0.0, 0.0)
        values = tuple(float(v) for v in text.split())
        if not all(math.isfinite(v) for v in values):
            self.fail(element, f"Element {element.tag!r}, attribute {attribute!r}: The value {text!r} is out of range.")
        return tuple(math.radians(v) for v in values) if degrees else values

    def placement(self, element: etree._Element | None) -> Placement:
        if element is None:
            return Placement()
        with _located(self.path, element):
            return Placement(self.vector(element, "translation"), self.vector(element, "rotation", degrees=True))

    # -- elements -------------------------------------------------------------
    def axis(self, element: etree._Element) -> JointAxis:
        name = element.get("name")
        kwargs: dict = {}
        for attribute in ("lower", "upper", "value"):
            if element.get(attribute) is not None:
                kwargs[attribute] = self.number(element, attribute, degrees=name in ROTATION_AXES)
        for attribute in ("locked", "circular"):
            if element.get(attribute) is not None:
                kwargs[attribute] = element.get(attribute).strip() in ("true", "1")
        with _located(self.path, element):
            return JointAxis(name, **kwargs)

    def shape(self, element: etree._Element) -> Shape:
        kind = element.get("type")
        fields = SHAPE_FIELDS[kind]
        for attribute in _SHAPE_ATTRIBUTES:
            if attribute not in fields and element.get(attribute) is not None:
                self.fail(
                    element,
                    f"attribute {attribute!r} does not belong to shape type {kind!r} (it takes {', '.join(fields)})",
                )
        missing = [f for f in fields if element.get(f) is None]
        if missing:
            self.fail(element, f"shape type {kind!r} needs the attribute(s) {', '.join(missing)}")
        dimensions = [self.number(element, f) for f in fields]
        placement_element = element.find("placement")
        placement = self.placement(placement_element)
        if placement_element is not None:
            with _located(self.path, placement_element):
                check_offset(placement.translation, f"{kind.replace('_', ' ')} placement translation")
        with _located(self.path, element):
            return SHAPE_TYPES[kind](*dimensions, placement=placement)

    def point(self, element: etree._Element) -> EvalPoint:
        name = element.get("name")
        if name in self.point_lines:
            self.fail(element, f"duplicate evaluation point name {name!r} (first on line {self.point_lines[name]})")
        self.point_lines[name] = element.sourceline
        with _located(self.path, element):
            return EvalPoint(name, self.vector(element, "position"))

    def segment(self, element: etree._Element) -> Segment:
        name, parent = element.get("name"), element.get("parent")
        axes = []
        for axis_element in element.iterchildren("axis"):
            axis = self.axis(axis_element)
            if any(a.axis == axis.axis for a in axes):
                self.fail(axis_element, f"segment {name!r}: axis {axis.axis} given twice")
            if parent is not None and axis.axis in TRANSLATION_AXES:
                self.fail(axis_element, f"segment {name!r}: only the root may translate (axis {axis.axis})")
            axes.append(axis)
        anchor_element = element.find("anchor")
        anchor = self.placement(anchor_element)
        if anchor_element is not None:
            with _located(self.path, anchor_element):
                check_anchor(anchor, parent is None, f"segment {name!r}: anchor translation")
        shapes = [self.shape(e) for e in element.iterchildren("shape")]
        points = [self.point(e) for e in element.iterchildren("point")]
        with _located(self.path, element):
            return Segment(
                name,
                parent=parent,
                joint=element.get("joint") or "",
                anchor=anchor,
                axes=tuple(axes),
                shapes=tuple(shapes),
                points=tuple(points),
            )

    def body(self, root: etree._Element) -> Body:
        elements = list(root.iterchildren("segment"))
        segments = [self.segment(e) for e in elements]
        self.check_tree(segments, elements)
        with _located(self.path, root):
            return Body(segments, name=root.get("name"))

    def check_tree(self, segments: list[Segment], elements: list[etree._Element]) -> None:
        """Unique names, existing parents, one root, no cycle; errors at the offending segment."""
        first: dict[str, etree._Element] = {}
        joints: dict[str, etree._Element] = {}
        for seg, element in zip(segments, elements):
            if seg.name in first:
                self.fail(element, f"duplicate segment name {seg.name!r} (first on line {first[seg.name].sourceline})")
            first[seg.name] = element
        for seg, element in zip(segments, elements):
            if seg.joint in joints:
                self.fail(
                    element,
                    f"segment {seg.name!r}: joint name {seg.joint!r} is already used on line "
                    f"{joints[seg.joint].sourceline}",
                )
            joints[seg.joint] = element
            if seg.parent is not None and seg.parent not in first:
                self.fail(element, f"segment {seg.name!r}: parent {seg.parent!r} does not exist")
        roots = [(s, e) for s, e in zip(segments, elements) if s.parent is None]
        if len(roots) > 1:
            self.fail(
                roots[1][1],
                f"segment {roots[1][0].name!r} is a second root (the first is "
                f"{roots[0][0].name!r}); every segment but one needs a parent",
            )
        # linear: walk down from the root through a children map (a file may hold tens of thousands of
        # segments in any order)
        by_name = {s.name: s for s in segments}
        children: dict[str, list[str]] = {}
        for seg in segments:
            if seg.parent is not None:
                children.setdefault(seg.parent, []).append(seg.name)
        reachable = {s.name for s, _ in roots}
        stack = list(reachable)
        while stack:
            for child in children.get(stack.pop(), ()):
                if child not in reachable:
                    reachable.add(child)
                    stack.append(child)
        for seg, _element in zip(segments, elements):
            if seg.name in reachable:
                continue
            chain = [seg.name]  # follow the parents until a name repeats: that is the cycle
            position = {seg.name: 0}
            while by_name[chain[-1]].parent not in position:
                position[by_name[chain[-1]].parent] = len(chain)
                chain.append(by_name[chain[-1]].parent)
            cycle = chain[position[by_name[chain[-1]].parent] :]
            start = min(cycle, key=lambda n: first[n].sourceline)
            if len(cycle) == 1:
                self.fail(first[start], f"segment {start!r} is its own parent")
            at = cycle.index(start)
            loop = cycle[at:] + cycle[:at] + [start]
            if len(loop) > 12:
                loop = loop[:5] + [f"... {len(cycle) - 9} more ..."] + loop[-5:]
            self.fail(
                first[start],
                f"segment {start!r} is part of a parent cycle ({' -> '.join(loop)}); the body needs a single root",
            )


# ----------------------------------------------------------------------------- writing


def dumps_body(body: Body) -> bytes:
    """Serialise a body to the bytes of a model file (UTF-8, pretty printed).

    Parameters
    ----------
    body : Body

    Returns
    -------
    bytes
        The document, with XML declaration; deterministic for a given body.

    Raises
    ------
    ModelError
        If the body cannot be represented in a model file (e.g. a name with
        white space or control characters, an angle too large for degrees).
    """
    try:
        root = etree.Element("body", name=body.name, format=FORMAT, version=VERSION)
        for seg in body.segments:
            _write_segment(etree.SubElement(root, "segment"), seg)
    except ValueError as exc:  # lxml refuses strings XML cannot hold; ModelError: an angle overflows degrees
        raise ModelError(f"body {body.name!r} cannot be written: {exc}") from exc
    problem = _schema_problem(root)
    if problem is not None:
        raise ModelError(f"body {body.name!r} cannot be written: {problem[0]}")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def save_body(body: Body, path: str | os.PathLike) -> None:
    """Write a body to a model file, atomically.

    The document goes to a temporary file in the same folder, which then
    replaces ``path``: a crash or error never leaves half a file, and on failure
    the previous file is untouched. An existing file's permissions are kept.

    Parameters
    ----------
    body : Body
    path : str or path-like

    Raises
    ------
    ModelError
        If the body cannot be represented (see :func:`dumps_body`).
    ModelFileError
        If the file cannot be written.
    """
    data = dumps_body(body)
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    created = False
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
        created = True
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        if path.is_file():
            os.chmod(tmp, stat.S_IMODE(path.stat().st_mode))
        os.replace(tmp, path)
    except BaseException as exc:
        if created:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if isinstance(exc, OSError):
            raise ModelFileError(f"cannot write the file: {exc.strerror or exc}", str(path)) from exc
        raise


def _format_length(value: float) -> str:
    """Shortest repr of a float, without a trailing ``.0``."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def _format_angle(radians: float) -> str:
    """Degrees as a short decimal that converts back to exactly ``radians``.

    Tries the value rounded to 9 decimals, then the floats nearest to
    ``degrees(radians)``; if none maps back exactly (possible only for radians
    that no decimal degree produces), the 9-decimal rounding is used, which is
    stable from then on.
    """
    degrees = math.degrees(radians)
    if not math.isfinite(degrees):
        raise ModelError(f"angle {radians!r} rad is too large to be written in degrees")
    rounded = float(f"{degrees:.9f}")
    candidates = [rounded, degrees]
    up = down = degrees
    for _ in range(2):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    exact = next((c for c in candidates if math.radians(c) == radians), rounded)
    return _format_length(exact)


def _format_vector(values, degrees: bool = False) -> str:
    return " ".join(_format_angle(v) if degrees else _format_length(v) for v in values)


def _write_placement(element: etree._Element, placement: Placement) -> None:
    element.set("translation", _format_vector(placement.translation))
    if any(placement.rotation):
        element.set("rotation", _format_vector(placement.rotation, degrees=True))


def _write_segment(element: etree._Element, seg: Segment) -> None:
    element.set("name", seg.name)
    if seg.parent is not None:
        element.set("parent", seg.parent)
    if seg.joint != seg.name:
        element.set("joint", seg.joint)
    _write_placement(etree.SubElement(element, "anchor"), seg.anchor)
    for ax in seg.axes:
        a = etree.SubElement(element, "axis", name=ax.axis)
        fmt = _format_angle if ax.axis in ROTATION_AXES else _format_length
        for attribute in ("lower", "upper"):  # always written on free axes: a file should read plainly
            if ax.free or getattr(ax, attribute) != _AXIS_DEFAULTS[attribute]:
                a.set(attribute, fmt(getattr(ax, attribute)))
        if ax.locked:
            a.set("locked", "true")
        if ax.value != 0.0:
            a.set("value", fmt(ax.value))
        if ax.circular:
            a.set("circular", "true")
    for shape in seg.shapes:
        s = etree.SubElement(element, "shape", type=shape.kind)
        for attribute in SHAPE_FIELDS[shape.kind]:
            s.set(attribute, _format_length(getattr(shape, attribute)))
        if shape.placement != Placement():
            _write_placement(etree.SubElement(s, "placement"), shape.placement)
    for point in seg.points:
        etree.SubElement(element, "point", name=point.name, position=_format_vector(point.position))
