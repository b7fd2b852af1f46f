"""How long a gold pose takes to make in the Pose tab, with and without Fit to volume.

Drives the workbench's real :class:`wombat_gui.posing.PosePanel` offscreen over a copy of a project
(default: the bundled demo) and simulates a user making the pose of some frames, from the rest pose
until the pose is within a tolerance of the truth (the mean distance of the evaluation points from the
frame's truth joints, default 3 cm). A click is one spin-box entry or one button press.

* ``manual``: the user enters each DOF's value as read off the view, modelled as the truth's pose by
  inverse kinematics rounded to the spin box's step (1°, 1 cm), one DOF after another down the tree
  (the root first), skipping a DOF whose rounded value it already has. ``manual, stopping at the
  tolerance`` stops as soon as the pose is within tolerance (which a user cannot see: a lower bound).
* ``fit``: the user enters the root's position and heading roughly (the truth's, rounded to 5 cm and
  10°) and any joint angle plainly off (more than 30°, a bent knee; rounded to 10°), presses Fit to
  volume, and repeats until within tolerance: what is plainly off, else the angle most off (over
  10°), then Fit to volume again.

Prints a Markdown table (and writes it with ``--out``); seconds are the computation the clicks wait for
(the panel's work, the fits), not the user's time::

    python scripts/annotation_cost.py                       # frames 5 15 25 35 45 of the demo
    python scripts/annotation_cost.py --frames 10 30 --tolerance 0.03 --out /tmp/cost.md
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "projects" / "demo" / "demo.wombat.json"
#: the fit user's rough entries: metres for the root's position, degrees for angles
ROUGH_POSITION, ROUGH_ANGLE = 0.05, 10.0
#: the most clicks a simulated user makes on one frame before giving up
MAX_CLICKS = 40
#: degrees a joint angle must be off to be plain to see in the 3-D view (the fit user sets it by hand)
PLAINLY_OFF = 30.0


def _error(doc) -> float:
    """Mean distance (metres) of the shown pose's evaluation points from the frame's truth joints."""
    return float(np.nanmean(np.linalg.norm(doc.points - doc.truth_joints(), axis=1)))


class User:
    """Counts the clicks and the seconds they take on one panel."""

    def __init__(self, panel):
        self.panel, self.doc = panel, panel.doc
        self.clicks, self.seconds = 0, 0.0

    def enter(self, i: int, shown: float) -> bool:
        """Type ``shown`` (degrees or metres) into DOF ``i``'s field; no click when it already shows it."""
        spin = self.panel.spins[i]
        text = f"{shown:.{spin.decimals()}f}"
        if math.isclose(spin.value(), float(text), abs_tol=0.5 * 10.0 ** -spin.decimals()):
            return False
        t0 = time.perf_counter()
        spin.enter(text)
        self.seconds += time.perf_counter() - t0
        self.clicks += 1
        return True

    def press(self, button) -> None:
        t0 = time.perf_counter()
        button.click()
        self.seconds += time.perf_counter() - t0
        self.clicks += 1


def _rounded(value: float, step: float) -> float:
    return round(value / step) * step


def manual(panel, target, tolerance: float, stop: bool = False) -> User:
    """Every DOF down the tree entered as the target's value rounded to the field's step (with ``stop``:
    only until the pose is within ``tolerance``, which a user cannot see: a lower bound)."""
    user = User(panel)
    body = panel.doc.body
    for i in range(body.n_dofs):
        if stop and _error(panel.doc) <= tolerance:
            break
        spin = panel.spins[i]
        user.enter(i, _rounded(target[i] * panel._scale(i), spin.singleStep()))
    return user


def manual_until(panel, target, tolerance: float) -> User:
    return manual(panel, target, tolerance, stop=True)


def assisted(panel, target, tolerance: float) -> User:
    """What is plainly off set roughly, then Fit to volume, until the pose is within ``tolerance``.

    Plainly off: the root's position and heading (rounded to 5 cm and 10°) and a joint bent more than
    :data:`PLAINLY_OFF` degrees away from the shown pose (a bent knee; rounded to 10°), each entered
    once; when a fit did not do and nothing is plainly off, the angle most off (if over 10°).
    """
    from core.tracking.search import SearchSpace

    user = User(panel)
    doc, body = panel.doc, panel.doc.body
    space = SearchSpace(body.lower, body.upper, body.circular)
    entered: set[int] = set()
    for name in ("root.tx", "root.ty", "root.rz"):
        i = body.dof_names.index(name)
        step = ROUGH_POSITION if body.dof_axis[i] < 3 else ROUGH_ANGLE
        user.enter(i, _rounded(target[i] * panel._scale(i), step))
        entered.add(i)
    fits = 0
    while user.clicks < MAX_CLICKS:
        off = np.degrees(np.abs(space.difference(target, doc.state)))
        off[(body.dof_axis < 3) | np.isin(np.arange(body.n_dofs), list(entered))] = 0.0
        plain = np.flatnonzero(off > PLAINLY_OFF)
        if not len(plain) and fits and off.max() > ROUGH_ANGLE:  # a fit did not do: the angle most off
            plain = [int(np.argmax(off))]
        for i in plain:
            user.enter(int(i), _rounded(target[i] * panel._scale(int(i)), ROUGH_ANGLE))
            entered.add(int(i))
        user.press(panel.fit_button)
        fits += 1
        if _error(doc) <= tolerance:
            break
    return user


#: the simulated users, by name
MODES = (("manual", manual), ("manual, stopping at the tolerance", manual_until), ("fit", assisted))


def measure(project: Path, frames: list[int], tolerance: float, passes: int | None = None) -> list[dict]:
    from PySide6.QtWidgets import QApplication

    from core.app.document import Document
    from wombat_gui.posing import PosePanel

    app = QApplication.instance() or QApplication(sys.argv[:1])
    doc = Document()
    if not doc.open_project(project):
        raise SystemExit(f"cannot open {project}: {doc.last_error}")
    panel = PosePanel(doc)
    if passes is not None:
        from dataclasses import replace

        panel.fit_options = replace(panel.fit_options, passes=passes)
    panel.resize(340, 800)
    panel.show()
    app.processEvents()
    bad = [k for k in frames if not 0 <= k < doc.n_frames]
    if bad:
        raise SystemExit(f"--frames {bad}: {project.name} has frames 0 to {doc.n_frames - 1}")
    if doc.truth is None:
        raise SystemExit(f"{project} has no truth to measure the poses against")
    rows = []
    for k in frames:
        for mode, simulate in MODES:
            doc.set_frame(k)
            doc.discard_edit(k)
            target = doc.truth_state()
            panel.apply_state(doc.body.rest_state(), "rest pose")  # the start: not a click
            start = _error(doc)
            user = simulate(panel, target, tolerance)
            app.processEvents()
            rows.append(
                {
                    "frame": k,
                    "mode": mode,
                    "clicks": user.clicks,
                    "seconds": user.seconds,
                    "start_cm": 100 * start,
                    "error_cm": 100 * _error(doc),
                    "reached": _error(doc) <= tolerance,
                }
            )
            doc.discard_edit(k)
    panel.shutdown()
    panel.close()
    panel.deleteLater()
    doc.discard_changes()
    doc.close_project()  # its background inverse kinematics stops
    return rows


def table(rows: list[dict], tolerance: float) -> str:
    lines = [
        f"| frame | user | clicks | seconds of computation | error at the end (cm) | within {100 * tolerance:g} cm |",
        "|---:|---|---:|---:|---:|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['frame']} | {r['mode']} | {r['clicks']} | {r['seconds']:.2f} | {r['error_cm']:.2f} | "
            f"{'yes' if r['reached'] else 'no'} |"
        )
    for mode, _ in MODES:
        mine = [r for r in rows if r["mode"] == mode]
        if mine:
            lines.append(
                f"| mean | {mode} | {np.mean([r['clicks'] for r in mine]):.1f} | "
                f"{np.mean([r['seconds'] for r in mine]):.2f} | {np.mean([r['error_cm'] for r in mine]):.2f} | "
                f"{sum(r['reached'] for r in mine)} of {len(mine)} |"
            )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--project", type=Path, help="project file (default: a copy of the bundled demo)")
    parser.add_argument("--frames", type=int, nargs="+", default=[5, 15, 25, 35, 45], help="frames to annotate")
    parser.add_argument("--tolerance", type=float, default=0.03, help="metres of mean joint error (default 0.03)")
    parser.add_argument("--passes", type=int, help="Fit to volume's passes down the tree (default: the panel's)")
    parser.add_argument("--out", type=Path, help="also write the table to this Markdown file")
    args = parser.parse_args(argv)
    if not 0 < args.tolerance < 1:
        parser.error(f"--tolerance must be between 0 and 1 m, got {args.tolerance}")
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    with tempfile.TemporaryDirectory() as tmp:
        project = args.project
        if project is None:  # a copy: the simulated users store nothing, but never touch the bundled demo
            shutil.copytree(DEMO.parent, Path(tmp) / "demo")
            project = Path(tmp) / "demo" / DEMO.name
        if not project.is_file():
            parser.error(f"--project {project} is not a file")
        rows = measure(project, args.frames, args.tolerance, args.passes)
    text = table(rows, args.tolerance)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
