"""Property panels of the selected segment: its shapes and its evaluation points."""

from __future__ import annotations

import math

from PySide6.QtWidgets import QComboBox, QFormLayout, QGridLayout, QGroupBox, QHBoxLayout, QLabel, QPushButton, QWidget

from core.model.body import SHAPE_FIELDS, EvalPoint, Placement
from wombat_gui.model_editor.fields import NameField, NumberField
from wombat_gui.model_editor.panels import Panel, vector_row

#: what the user sees for each shape kind, and what its dimensions mean
SHAPE_LABELS = {"elliptic_cylinder": "elliptic cylinder", "ellipsoid": "ellipsoid", "box": "box", "sphere": "sphere"}
FIELD_TIPS = {
    "r1": "radius along x (m)",
    "r2": "radius along y (m)",
    "h": "height along +z from the base (m)",
    "a": "semi-axis along x (m)",
    "b": "semi-axis along y (m)",
    "c": "semi-axis along z (m)",
    "sx": "edge along x (m)",
    "sy": "edge along y (m)",
    "sz": "edge along z (m)",
    "r": "radius (m)",
}


class ShapesPanel(Panel):
    """One box per shape of the segment: type, dimensions, placement; add and remove."""

    def structure(self, seg):
        return None if seg is None else (seg.name, tuple(s.kind for s in seg.shapes))

    def build(self, seg, lay) -> None:
        name = seg.name
        self.shape_rows = []
        self.kind_boxes: list[QComboBox] = []
        for i, shape in enumerate(seg.shapes):
            box = QGroupBox(f"Shape {i + 1}")
            form = QFormLayout(box)
            head = QWidget()
            hl = QHBoxLayout(head)
            hl.setContentsMargins(0, 0, 0, 0)
            kind = QComboBox()
            for k, label in SHAPE_LABELS.items():
                kind.addItem(label, k)
            kind.setCurrentIndex(list(SHAPE_LABELS).index(shape.kind))
            self.kind_boxes.append(kind)
            kind.activated.connect(
                lambda j, i=i, c=kind: self.commit(
                    None, f"shape {i + 1} of {name}: {c.itemData(j)}", "set_shape_kind", name, i, c.itemData(j)
                )
            )
            remove = QPushButton("Remove")
            remove.setToolTip("remove this shape from the segment")
            remove.clicked.connect(
                lambda _c=False, i=i: self.commit(None, f"remove shape {i + 1} of {name}", "remove_shape", name, i)
            )
            hl.addWidget(kind, 1)
            hl.addWidget(remove)
            form.addRow("Type", head)
            dims = QWidget()
            dl = QHBoxLayout(dims)
            dl.setContentsMargins(0, 0, 0, 0)
            dim_fields = {}
            for f in SHAPE_FIELDS[shape.kind]:
                field = self.watch(NumberField("m", FIELD_TIPS[f]))
                field.committed.connect(
                    lambda v, i=i, f=f, w=field: self.commit(
                        w,
                        f"{name} shape {i + 1}: {f}",
                        "update_shape",
                        name,
                        i,
                        merge=f"{name}/shape/{i}/{f}",
                        **{f: v},
                    )
                )
                dl.addWidget(QLabel(f))
                dl.addWidget(field)
                dim_fields[f] = field
            dl.addStretch(1)
            form.addRow("Size", dims)
            row, t_fields = vector_row("m", ("x (m)", "y (m)", "z (m)"))
            form.addRow("Position", row)
            row, r_fields = vector_row("deg", ("rx (deg)", "ry (deg)", "rz (deg)"))
            form.addRow("Rotation", row)
            for k in range(3):
                self.watch(t_fields[k]).committed.connect(
                    lambda v, i=i, k=k, w=t_fields[k]: self._placement(w, name, i, "translation", k, v)
                )
                self.watch(r_fields[k]).committed.connect(
                    lambda v, i=i, k=k, w=r_fields[k]: self._placement(w, name, i, "rotation", k, math.radians(v))
                )
            lay.addWidget(box)
            self.shape_rows.append((dim_fields, t_fields, r_fields))
        add = QPushButton("Add shape")
        add.setToolTip("add an elliptic cylinder to this segment (change its type above)")
        add.clicked.connect(lambda: self.commit(None, f"add shape to {name}", "add_shape", name))
        self.add_button = add
        lay.addWidget(add)

    def show_values(self, seg) -> None:
        for shape, (dims, t_fields, r_fields) in zip(seg.shapes, self.shape_rows):
            for f, field in dims.items():
                field.show_value(getattr(shape, f))
            for k in range(3):
                t_fields[k].show_value(shape.placement.translation[k])
                r_fields[k].show_value(math.degrees(shape.placement.rotation[k]))

    def _placement(self, field, name: str, i: int, part: str, k: int, value: float) -> None:
        p = self.session.draft.segment(name).shapes[i].placement
        t, r = list(p.translation), list(p.rotation)
        (t if part == "translation" else r)[k] = value
        try:
            new = Placement(tuple(t), tuple(r))
        except ValueError as exc:
            field.mark_refused(str(exc))
            self.refresh()
            return
        self.commit(
            field,
            f"{name} shape {i + 1}: placement",
            "update_shape",
            name,
            i,
            merge=f"{name}/shape/{i}/{part}/{k}",
            placement=new,
        )


class PointsPanel(Panel):
    """The segment's evaluation points (joint centres, markers): name and position; add and remove."""

    def structure(self, seg):
        return None if seg is None else (seg.name, len(seg.points))

    def build(self, seg, lay) -> None:
        name = seg.name
        box = QGroupBox("Evaluation points (in the segment's frame)")
        grid = QGridLayout(box)
        self.point_rows = []
        for i, _p in enumerate(seg.points):
            pname = self.watch(NameField("the point's name, unique in the model (e.g. knee_l)"))
            pname.committed.connect(lambda text, i=i, w=pname: self._set(w, name, i, name=text))
            grid.addWidget(pname, i, 0)
            pos = []
            for k in range(3):
                f = self.watch(NumberField("m", "xyz"[k] + " (m)"))
                f.committed.connect(lambda v, i=i, k=k, w=f: self._set(w, name, i, k=k, v=v))
                grid.addWidget(f, i, 1 + k)
                pos.append(f)
            remove = QPushButton("×")
            remove.setToolTip("remove this point")
            remove.setFixedWidth(28)
            remove.clicked.connect(
                lambda _c=False, i=i: self.commit(None, f"remove point {i + 1} of {name}", "remove_point", name, i)
            )
            grid.addWidget(remove, i, 4)
            self.point_rows.append((pname, pos))
        add = QPushButton("Add point")
        add.clicked.connect(lambda: self.commit(None, f"add point to {name}", "add_point", name))
        self.add_button = add
        grid.addWidget(add, len(seg.points), 0, 1, 5)
        lay.addWidget(box)

    def show_values(self, seg) -> None:
        for p, (pname, pos) in zip(seg.points, self.point_rows):
            pname.show_text(p.name)
            for k in range(3):
                pos[k].show_value(p.position[k])

    def _set(
        self, field, seg_name: str, i: int, name: str | None = None, k: int | None = None, v: float | None = None
    ) -> None:
        old = self.session.draft.segment(seg_name).points[i]
        position = list(old.position)
        if k is not None:
            position[k] = v
        try:
            new = EvalPoint(old.name if name is None else name, tuple(position))
        except ValueError as exc:
            field.mark_refused(str(exc))
            self.refresh()
            return
        self.commit(
            field,
            f"point {new.name}",
            "set_point",
            seg_name,
            i,
            new,
            merge=None if name is not None else f"{seg_name}/point/{i}/{k}",
        )
