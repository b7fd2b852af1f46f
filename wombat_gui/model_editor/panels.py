"""Property panels of the selected segment: name and joint name, anchor, joint axes.

Every panel shows the session's draft and writes through
:meth:`EditorSession.edit`; it keeps no values of its own. Its widgets are
built anew only when what they show changes shape (another segment, a shape
added); otherwise a change of the draft only sets their values, so focus and
the cursor stay where the user is typing. A refused entry marks its field
(:mod:`wombat_gui.model_editor.fields`) and the field shows the draft's value
again.
"""

from __future__ import annotations

import math

from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from core.model.body import ROTATION_AXES, TRANSLATION_AXES, AXES, JointAxis, Placement
from wombat_gui.model_editor.fields import NameField, NumberField


def vector_row(unit: str, tips: tuple[str, str, str]) -> tuple[QWidget, list[NumberField]]:
    """Three number fields in a row."""
    row = QWidget()
    lay = QHBoxLayout(row)
    lay.setContentsMargins(0, 0, 0, 0)
    fields = []
    for tip in tips:
        f = NumberField(unit, tip)
        lay.addWidget(f)
        fields.append(f)
    return row, fields


class Panel(QWidget):
    """Base: a view of the selected segment that rebuilds when its :meth:`structure` changes."""

    def __init__(self, session, parent=None):
        super().__init__(parent)
        self.session = session
        self._structure = object()
        self._refusable: list = []
        self._layout = QVBoxLayout(self)
        self._layout.setContentsMargins(0, 0, 0, 0)
        self._content: QWidget | None = None
        session.draft_changed.connect(self.refresh)
        session.selection_changed.connect(lambda _n: self.refresh())
        session.accepted.connect(self.clear_marks)

    # -- subclass hooks ----------------------------------------------------------------
    def structure(self, seg):
        """A value that changes exactly when the widgets must be built anew."""
        return None if seg is None else seg.name

    def build(self, seg, lay: QVBoxLayout) -> None:
        """Make the widgets for segment ``seg`` (not None)."""

    def show_values(self, seg) -> None:
        """Set the widgets' values from ``seg``."""

    # -- machinery -------------------------------------------------------------------------
    def segment(self):
        name = self.session.selected
        return None if name is None else self.session.draft.segment(name)

    def refresh(self) -> None:
        seg = self.segment()
        key = self.structure(seg)
        if key != self._structure:
            self._structure = key
            if self._content is not None:  # gone at once, deleted when the event loop gets to it
                self._layout.removeWidget(self._content)
                self._content.hide()
                self._content.setParent(None)
                self._content.deleteLater()
            self._content = QWidget()
            lay = QVBoxLayout(self._content)
            lay.setContentsMargins(0, 0, 0, 0)
            self._refusable = []
            if seg is not None:
                self.build(seg, lay)
            self._layout.addWidget(self._content)
            self.setVisible(seg is not None)
        if seg is not None:
            self.show_values(seg)

    def clear_marks(self) -> None:
        for f in self._refusable:
            f.clear_mark()

    def commit(self, field, text: str, method: str, *args, merge: str | None = None, **kwargs) -> bool:
        """Send one edit through the session; on refusal mark ``field`` and show the draft again."""
        ok = self.session.edit(text, method, *args, merge=merge, **kwargs)
        if not ok and field is not None:
            field.mark_refused(self.session.last_refusal)
        if not ok:
            self.refresh()
        return ok

    def watch(self, field):
        self._refusable.append(field)
        return field


class SegmentPanel(Panel):
    """Name, joint name and parent; the anchor placement in the parent; the joint's axes."""

    def structure(self, seg):
        return None if seg is None else (seg.name, seg.parent is None)

    def build(self, seg, lay) -> None:
        name = seg.name
        box = QGroupBox("Segment")
        form = QFormLayout(box)
        self.name_field = self.watch(NameField("the segment's name: unique, no spaces; _l/_r marks the side"))
        self.name_field.committed.connect(lambda text: self._rename(text))
        self.joint_field = self.watch(NameField("the joint's name; its DOFs are called <joint>.rx …"))
        self.joint_field.committed.connect(
            lambda text: self.commit(self.joint_field, f"name joint of {name}", "set_joint_name", name, text)
        )
        self.parent_label = QLabel()
        form.addRow("Name", self.name_field)
        form.addRow("Joint", self.joint_field)
        form.addRow("Parent", self.parent_label)
        lay.addWidget(box)

        box = QGroupBox("Anchor in the parent (joint position and orientation)")
        form = QFormLayout(box)
        row, self.anchor_t = vector_row("m", ("x (m)", "y (m, forward)", "z (m, up)"))
        form.addRow("Translation", row)
        row, self.anchor_r = vector_row("deg", ("rx (deg)", "ry (deg)", "rz (deg)"))
        form.addRow("Rotation", row)
        for k, f in enumerate(self.anchor_t):
            self.watch(f).committed.connect(lambda v, k=k: self._anchor(name, "translation", k, v))
        for k, f in enumerate(self.anchor_r):
            self.watch(f).committed.connect(lambda v, k=k: self._anchor(name, "rotation", k, math.radians(v)))
        lay.addWidget(box)

        box = QGroupBox("Joint axes (root: also translations)")
        grid = QGridLayout(box)
        for c, head in enumerate(("axis", "", "lower", "upper", "locked at", "wraps")):
            grid.addWidget(QLabel(f"<i>{head}</i>"), 0, c)
        self.axis_rows: dict[str, tuple] = {}
        axes = AXES if seg.parent is None else ROTATION_AXES
        for r, axis in enumerate(axes, start=1):
            unit = "m" if axis in TRANSLATION_AXES else "deg"
            mode = QComboBox()
            mode.addItems(["free", "locked"])
            mode.setToolTip("free: a DOF of the state vector, within the limits; locked: fixed at a value")
            lower, upper, value = (
                self.watch(NumberField(unit, f"{axis} {t}")) for t in ("lower limit", "upper limit", "value")
            )
            circular = QCheckBox()
            circular.setToolTip("a wrapping angle: not clipped to its limits (root yaw and roll)")
            circular.setEnabled(axis in ROTATION_AXES)
            scale = 1.0 if unit == "m" else math.pi / 180.0
            mode.activated.connect(lambda i, a=axis: self._axis(None, a, locked=(i == 1)))
            lower.committed.connect(lambda v, a=axis, f=lower, s=scale: self._axis(f, a, lower=v * s))
            upper.committed.connect(lambda v, a=axis, f=upper, s=scale: self._axis(f, a, upper=v * s))
            value.committed.connect(lambda v, a=axis, f=value, s=scale: self._axis(f, a, value=v * s))
            circular.toggled.connect(lambda on, a=axis: self._axis(None, a, circular=on))
            for c, w in enumerate((QLabel(axis), mode, lower, upper, value, circular)):
                grid.addWidget(w, r, c)
            self.axis_rows[axis] = (mode, lower, upper, value, circular, scale)
        lay.addWidget(box)

    def show_values(self, seg) -> None:
        self.name_field.show_text(seg.name)
        self.joint_field.show_text(seg.joint)
        self.parent_label.setText(seg.parent or "— (the root)")
        for k in range(3):
            self.anchor_t[k].show_value(seg.anchor.translation[k])
            self.anchor_r[k].show_value(math.degrees(seg.anchor.rotation[k]))
        for axis, (mode, lower, upper, value, circular, scale) in self.axis_rows.items():
            ax = seg.axis(axis) or JointAxis(axis, locked=True)
            mode.blockSignals(True)
            mode.setCurrentIndex(1 if ax.locked else 0)
            mode.blockSignals(False)
            lower.show_value(ax.lower / scale)
            upper.show_value(ax.upper / scale)
            value.show_value(ax.value / scale)
            lower.setEnabled(ax.free)
            upper.setEnabled(ax.free)
            value.setEnabled(ax.locked)
            circular.blockSignals(True)
            circular.setChecked(ax.circular)
            circular.blockSignals(False)

    # -- edits -------------------------------------------------------------------------
    def _rename(self, text: str) -> None:
        old = self.session.selected
        self.commit(self.name_field, f"rename {old} to {text}", "rename", old, text, select=text)

    def _anchor(self, name: str, part: str, k: int, value: float) -> None:
        a = self.session.draft.segment(name).anchor
        t, r = list(a.translation), list(a.rotation)
        (t if part == "translation" else r)[k] = value
        field = (self.anchor_t if part == "translation" else self.anchor_r)[k]
        try:
            p = Placement(tuple(t), tuple(r))
        except ValueError as exc:
            field.mark_refused(str(exc))
            self.refresh()
            return
        self.commit(field, f"move anchor of {name}", "set_anchor", name, p, merge=f"{name}/anchor/{part}/{k}")

    def _axis(self, field, axis: str, **changes) -> None:
        name = self.session.selected
        what = ", ".join(changes)
        self.commit(
            field, f"{name}.{axis}: {what}", "update_axis", name, axis, merge=f"{name}/axis/{axis}/{what}", **changes
        )
