"""``wombat bench --gui`` (wombat_gui.bench): it runs every section and reports what it measured.

The figures themselves depend on the machine and its load; they are not asserted here
(docs/performance.md lists what was measured).
"""

from __future__ import annotations

import json
import math

import pytest

pytest.importorskip("pytestqt")

from wombat_gui import launcher  # noqa: E402
from wombat_gui.bench import format_result, run_gui_bench  # noqa: E402


def _is_stat(s: dict, n: int) -> bool:
    return s["n"] == n and 0 < s["median_ms"] <= s["max_ms"] and math.isfinite(s["max_ms"])


def test_every_section_measures_on_a_project(qtbot, project_file):
    r = run_gui_bench(
        project=project_file,
        pose_moves=3,
        playback_seconds=1.0,
        run_frames=(1, 2),
        run_adapt=False,
        editor_moves=2,
        editor_edits=2,
        editor_voxel_moves=1,
    )
    assert "errors" not in r and r["project"] == str(project_file)
    f = r["frame"]
    assert f["frames"] == 6 and f["voxels_mean"] > 1000 and f["voxel_size_m"] == pytest.approx(0.02)
    for key in ("frame_change", "take_in", "render", "uncached_pose"):
        assert _is_stat(f[key], 5), key
    for key in ("ik_not_cached", "ik_cached"):
        c = f["frame_change_ms"][key]
        assert _is_stat(c["total"], 5) and _is_stat(c["render"], 5) and c["ik_solved_before"] == (key == "ik_cached")
        assert c["volume_read"]["median_ms"] > 0 and c["scene_voxels"]["median_ms"] > 0
    assert f["background_ik"]["frames"] == 6 and f["background_ik"]["ticks"] > 0
    b = r["playback"]
    assert b["fps"] == 30.0 and b["frames_shown"] > 0 and b["frames_skipped"] >= 0 and b["playback_fps"] > 0
    assert b["label"].startswith("playing")
    assert all(_is_stat(r["pose"][key], 3) for key in ("slider_step", "document", "render"))
    run = r["run"]
    assert run["particles"] == 40 and run["layers"] == 6 and run["adapt"] is False
    for mode in ("followed", "not_followed"):
        assert run[mode]["frames"] == 2 and run[mode]["ticks"] > 0 and run[mode]["longest_stall_ms"] > 0
    assert run["followed"]["renders"] >= 1
    e = r["editor"]
    assert e["dof"] == "knee_r.rx" and _is_stat(e["slider_step"], 2) and _is_stat(e["field_edit"], 2)
    assert e["voxels_at_2cm"] > 1000 and _is_stat(e["slider_step_with_voxels"], 1)
    text = format_result(r)
    assert "frame change" in text and "playback" in text and "filter run" in text and "model editor" in text
    assert r["qt_platform"] == "offscreen" and r["render_window"] == "vtkOSOpenGLRenderWindow"


def test_wombat_bench_gui_on_the_demo(qtbot, capsys):
    """`wombat bench --gui` goes to wombat_gui.bench, on a copy of the bundled demo (left unchanged)."""
    demo = launcher.DEMO_PROJECT.parent
    before = sorted(p.name for p in demo.rglob("*"))
    assert launcher.main(["bench", "--gui", "--json", "--sections", "pose"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["project"] == "the bundled demo (a copy)" and set(r) >= {"pose", "cpus", "qt_platform"}
    assert "frame" not in r and _is_stat(r["pose"]["slider_step"], 30)
    assert sorted(p.name for p in demo.rglob("*")) == before
    assert launcher.main(["bench", "--gui", "--sections", "nothing"]) == 1
    assert "unknown section" in capsys.readouterr().err
