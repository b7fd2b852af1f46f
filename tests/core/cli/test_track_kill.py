"""A project run killed with ``kill -9`` in the middle is still in the project, and ``--resume`` continues it
(not a new run, not an older finished one) to the result an uninterrupted run gives, bit for bit."""

import json
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from core.cli import main
from core.project.file import load_project
from core.tracking.result import TrackResult

TINY = ["--particles", "20", "--layers", "3", "--seed", "3"]
FRAMES = 14
STUCK_AT = 12  # the child stops (and is killed) after this many frames; it saved 10


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, FRAMES))
    root = tmp_path_factory.mktemp("kill")
    scene_from_joints(J, 30.0, root / "walk", SceneOptions(voxel_size=0.04, n_cameras=4, image_size=(160, 120)))
    pfile = root / "p.wombat.json"
    assert main(["project", "new", str(pfile), "--volumes", str(root / "walk")]) == 0
    return pfile


CHILD = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    import core.cli.track as ct

    marker = Path(sys.argv[1])

    class Bar:                       # the progress bar: after STUCK frames the process hangs, to be killed
        def __init__(self, *a, **k):
            pass
        def __call__(self, done, total):
            if done >= {stuck}:
                marker.write_text(str(done))
                time.sleep(600)
        def close(self):
            pass

    ct.ProgressBar = Bar
    from core.cli import main
    sys.exit(main(sys.argv[2:]))
""").format(stuck=STUCK_AT)


def test_kill_9_then_resume(project, tmp_path, capsys):
    # an older finished run with the same parameters: --resume must not pick it
    assert main(["track", str(project), "--frames", "0:2", *TINY]) == 0
    marker = tmp_path / "stuck"
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(marker), "track", str(project), *TINY],
        cwd=Path(__file__).resolve().parents[3],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        t0 = time.monotonic()
        while not marker.exists():
            assert child.poll() is None, child.stderr.read().decode()
            assert time.monotonic() - t0 < 300, "the child run did not get going"
            time.sleep(0.05)
    finally:
        child.kill()  # SIGKILL: no handler runs, nothing is saved on the way out
        child.wait()
        child.stderr.close()
    proj = load_project(project)
    assert [(r["name"], r["status"]) for r in proj.runs] == [("run-001", "finished"), ("run-002", "running")]
    out = proj.resolve(proj.runs[1]["file"])
    assert len(TrackResult.load(out)) == 10  # the frames of its last save
    capsys.readouterr()
    assert main(["track", str(project), "--resume"]) == 0
    assert "resuming run run-002" in capsys.readouterr().out
    proj = load_project(project)
    assert [(r["name"], r["status"]) for r in proj.runs] == [("run-001", "finished"), ("run-002", "finished")]
    resumed = TrackResult.load(out)
    np.testing.assert_array_equal(resumed.frames, np.arange(FRAMES))
    assert main(["track", str(project), "--name", "whole", *TINY]) == 0
    whole = TrackResult.load(load_project(project).resolve(load_project(project).run_entry("whole")["file"]))
    for k in ("states", "points", "weights", "evaluations"):
        np.testing.assert_array_equal(getattr(resumed, k), getattr(whole, k), err_msg=k)
    assert sorted(p.name for p in out.parent.iterdir()) == ["run-001.npz", "run-002.npz", "whole.npz"]
    assert json.loads(project.read_text())["runs"][1]["tracked"] == FRAMES
