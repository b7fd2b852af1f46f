"""How well each adaptation calibrates the model to a scene's subject, and what that does to tracking.

For each scene folder (``wombat scene from-mocap ... --subject S --body B``) and each adaptation
(``--adapt``: truth, truth+shapes, truth+sizes, volume), the run's start is prepared as ``wombat
track`` prepares it (:func:`core.app.prepare`, the start from truth) and the adapted model is
compared with the body the scene was made of:

* segment lengths: the distances between the model's evaluation points (upper arm shoulder-elbow,
  forearm elbow-wrist, thigh hip-knee, shank knee-ankle, left and right averaged; the shoulder and hip
  widths, shoulder to shoulder and hip to hip) against the truth joints' (their mean over the scene's
  frames: the generator's bones);
* limb radii: each limb's elliptic cylinder, the mean of its two radii, against the generator's
  (:func:`core.volume.bodies.body_from_joints` at the first frame: a capsule's radius, a tapered
  limb's mean of its two end radii).

With ``--track N`` each adaptation also tracks frames ``0:N`` (the wombat preset) and the table gains
the raw and the offset-corrected mean error (cm, :func:`core.evaluate.protocol.evaluate_run`, offsets
fitted on the first second). Each adaptation's seconds: wall, and CPU (``time.process_time``: the
adaptation's own record where it keeps one, ``--adapt volume``, else the whole preparation's), the
figure to compare on a shared machine. Prints a Markdown table; ``--json`` writes every figure.

    .venv/bin/python scripts/calibration_check.py SCENE [SCENE ...] [--adapt truth,volume] [--track 60]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

ADAPTATIONS = ("truth", "truth+shapes", "truth+sizes", "volume")
#: (name, point a, point b): the lengths compared, each with its right side's twin where it has one
LENGTHS = (
    ("upper arm", "shoulder_l", "elbow_l"),
    ("forearm", "elbow_l", "wrist_l"),
    ("thigh", "hip_l", "knee_l"),
    ("shank", "knee_l", "ankle_l"),
    ("shoulders", "shoulder_l", "shoulder_r"),
    ("hips", "hip_l", "hip_r"),
)
#: limb -> (the model's segment, the generator's part), left side (the right one's twin is averaged in)
LIMBS = {
    "upper arm": ("upperarm_l", "upperarm_l"),
    "forearm": ("forearm_l", "forearm_l"),
    "thigh": ("thigh_l", "thigh_l"),
    "shank": ("shank_l", "shank_l"),
}


def _twin(name: str) -> str:
    return name[:-2] + "_r" if name.endswith("_l") else name


def _pairs(a: str, b: str) -> set:
    """The point pairs of a length: its left side's and its right side's twin, or one pair for a width
    (shoulder to shoulder), whose twin would be the right shoulder to itself."""
    return {(a, b)} if _twin(a) == b else {(a, b), (_twin(a), _twin(b))}


def model_lengths(body) -> dict:
    from core.model.kinematics import forward_kinematics

    _, P = forward_kinematics(body, body.rest_state())
    i = {n: k for k, n in enumerate(body.point_names)}
    out = {}
    for name, a, b in LENGTHS:
        pairs = _pairs(a, b)
        out[name] = float(np.mean([np.linalg.norm(P[i[x]] - P[i[y]]) for x, y in pairs]))
    return out


def truth_lengths(joints, names) -> dict:
    i = {n: k for k, n in enumerate(names)}
    out = {}
    for name, a, b in LENGTHS:
        pairs = _pairs(a, b)
        d = [np.nanmean(np.linalg.norm(joints[:, i[x]] - joints[:, i[y]], axis=1)) for x, y in pairs]
        out[name] = float(np.mean(d))
    return out


def model_radii(body) -> dict:
    out = {}
    for limb, (seg, _) in LIMBS.items():
        r = []
        for s in (seg, _twin(seg)):
            sh = [x for x in body.segments[body.segment_index(s)].shapes if x.kind == "elliptic_cylinder"][0]
            r.append(0.5 * (sh.r1 + sh.r2))
        out[limb] = float(np.mean(r))
    return out


def generator_radii(joints0, body_kind: str, subject: str) -> dict:
    from core.volume.bodies import body_from_joints

    gen = body_from_joints(joints0, body_kind, subject)
    names = list(gen.names)
    out = {}
    for limb, (_, part) in LIMBS.items():
        r = []
        for p in (part, _twin(part)):
            k = names.index(p)
            r.append(float(gen.radius[k]) if hasattr(gen, "radius") else 0.5 * float(gen.ra[k] + gen.rb[k]))
        out[limb] = float(np.mean(r))
    return out


def prepare_body(scene: Path, adapt: str, params, stop: int):
    """The adapted model of a run of ``scene`` (its start prepared as ``wombat track`` does), the
    adaptation's record, its wall seconds and this process's CPU seconds (``time.process_time``)."""
    from core.app import RunSpec, prepare

    t0, c0 = time.perf_counter(), time.process_time()
    with prepare(RunSpec(scene, None, params, adapt=adapt, init="truth", start=0, stop=stop)) as p:
        body, info = p.body, dict(p.meta["adapt"])
    return body, info, time.perf_counter() - t0, time.process_time() - c0


def tracked(scene: Path, adapt: str, params, frames: int, out: Path) -> dict:
    from core.evaluate.protocol import evaluate_run
    from core.mocap import load_truth_npz
    from core.tracking.run import track

    t0 = time.perf_counter()
    r = track(scene, out, params, adapt=adapt, init="truth", stop=frames)
    seconds = time.perf_counter() - t0
    from core.cli import model_of_run

    truth = load_truth_npz(scene / "truth.npz")
    rep = evaluate_run(r, truth.positions, model_of_run(out), truth.fps, calibration_s=1.0)
    return {
        "raw_cm": rep["raw"]["overall"]["mean"],
        "corrected_cm": rep["corrected"]["overall"]["mean"],
        "track_s": round(seconds, 1),
    }


def check(scene: Path, adapts, track_frames: int, workdir: Path, params) -> list[dict]:
    from core.mocap import load_truth_npz

    meta = json.loads((scene / "scene.json").read_text())
    opts = meta.get("options", {})
    subject, body_kind = opts.get("subject", "average"), opts.get("body", "capsules")
    truth = load_truth_npz(scene / "truth.npz")
    lengths_true = truth_lengths(truth.positions, list(truth.names))
    radii_true = generator_radii(truth.positions[0], body_kind, subject)
    rows = []
    for adapt in adapts:
        body, info, seconds, cpu = prepare_body(scene, adapt, params, track_frames or 10)
        lengths = model_lengths(body)
        radii = model_radii(body)
        dl = {k: 100 * (lengths[k] - lengths_true[k]) for k in lengths}
        dr = {k: 100 * (radii[k] - radii_true[k]) for k in radii}
        row = {
            "scene": scene.name,
            "subject": subject,
            "body": body_kind,
            "adapt": adapt,
            "length_err_cm": {k: round(v, 2) for k, v in dl.items()},
            "radius_err_cm": {k: round(v, 2) for k, v in dr.items()},
            "max_length_err_cm": round(max(abs(v) for v in dl.values()), 2),
            "max_radius_err_cm": round(max(abs(v) for v in dr.values()), 2),
            "adapt_s": round(seconds, 1),
            # the adaptation's own CPU seconds where it records them (--adapt volume), else the preparation's
            "adapt_cpu_s": round(info.get("cpu_seconds", cpu), 1),
            "adapt_info": info,
        }
        if track_frames:
            row.update(tracked(scene, adapt, params, track_frames, workdir / f"{scene.name}-{adapt}.npz"))
        rows.append(row)
        print(json.dumps({k: row[k] for k in row if k != "adapt_info"}), file=sys.stderr, flush=True)
    return rows


def table(rows) -> str:
    lengths = [n for n, _, _ in LENGTHS]
    head = (
        ["scene", "adapt"]
        + [f"{n} cm" for n in lengths]
        + ["max len cm"]
        + [f"r {n} cm" for n in LIMBS]
        + ["max r cm", "adapt s", "adapt cpu s"]
    )
    tracked_ = any("raw_cm" in r for r in rows)
    if tracked_:
        head += ["raw cm", "corrected cm"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["scene"], r["adapt"]]
        cells += [f"{r['length_err_cm'][n]:+.1f}" for n in lengths] + [f"{r['max_length_err_cm']:.1f}"]
        cells += [f"{r['radius_err_cm'][n]:+.1f}" for n in LIMBS] + [f"{r['max_radius_err_cm']:.1f}"]
        cells += [f"{r['adapt_s']:.0f}", f"{r['adapt_cpu_s']:.0f}"]
        if tracked_:
            cells += [f"{r.get('raw_cm', float('nan')):.2f}", f"{r.get('corrected_cm', float('nan')):.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="+", type=Path, help="scene folders (wombat scene from-mocap)")
    ap.add_argument("--adapt", default=",".join(ADAPTATIONS), help="adaptations, comma-separated")
    ap.add_argument("--track", type=int, default=0, metavar="N", help="also track frames 0:N with each")
    ap.add_argument("--preset", default="wombat", help="filter parameter preset (default wombat)")
    ap.add_argument("--work", type=Path, default=Path("calibration-runs"), help="folder for the runs (--track)")
    ap.add_argument("--json", type=Path, help="write every figure to this file")
    args = ap.parse_args(argv)
    from core.app.modes import ADAPTATIONS as KNOWN
    from core.tracking.params import preset

    adapts = [a for a in args.adapt.split(",") if a]
    unknown = [a for a in adapts if a not in KNOWN]
    if unknown:
        ap.error(f"unknown adaptation(s) {', '.join(unknown)}; known: {', '.join(KNOWN)}")
    for s in args.scenes:
        if not (s / "scene.json").is_file() or not (s / "truth.npz").is_file():
            ap.error(f"{s}: not a scene folder with truth (scene.json, truth.npz)")
    if args.track:
        args.work.mkdir(parents=True, exist_ok=True)
    params = preset(args.preset)
    rows = [r for s in args.scenes for r in check(s, adapts, args.track, args.work, params)]
    print(table(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
