"""``wombat rig check``: a rig file's cameras as read, as a table or JSON; refusals are one line."""

import json

import numpy as np

from core.cli import main

ANIPOSE = """\
[cam_0]
name = "left"
size = [ 1280, 1024,]
matrix = [ [ 1500.0, 0.0, 639.5,], [ 0.0, 1500.0, 511.5,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.2, 0.04, 0.0, 0.0, 0.0,]
rotation = [ 0.0, 0.0, 0.0,]
translation = [ 0.0, 0.0, 3000.0,]

[cam_1]
name = "right"
size = [ 1920, 1080,]
matrix = [ [ 1400.0, 0.0, 959.5,], [ 0.0, 1400.0, 539.5,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.1, 0.01, 0.0, 0.0, 0.0,]
rotation = [ 0.0, 1.5707963267948966, 0.0,]
translation = [ 0.0, 0.0, 3000.0,]

[metadata]
adjusted = false
"""


def test_rig_check_json(tmp_path, capsys):
    p = tmp_path / "calibration.toml"
    p.write_text(ANIPOSE)
    assert main(["rig", "check", str(p), "--unit", "mm", "--json"]) == 0
    cameras = json.loads(capsys.readouterr().out)["cameras"]
    assert [c["name"] for c in cameras] == ["left", "right"]
    assert cameras[0]["size"] == [1280, 1024] and cameras[1]["size"] == [1920, 1080]
    assert cameras[0]["dist"] == [-0.2, 0.04, 0.0, 0.0, 0.0]
    assert np.allclose(cameras[1]["t"], [0, 0, 3.0]) and np.allclose(cameras[0]["K"][0], [1500, 0, 639.5])
    assert np.allclose(cameras[1]["R"], [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-12)


def test_rig_check_table(tmp_path, capsys):
    p = tmp_path / "calibration.toml"
    p.write_text(ANIPOSE)
    assert main(["rig", "check", str(p), "--unit", "mm"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"{p}: 2 cameras"
    assert lines[1].split()[:3] == ["camera", "size", "fx"]
    assert lines[2].split()[:2] == ["left", "1280x1024"] and "-0.2 0.04" in lines[2]
    assert lines[3].split()[:2] == ["right", "1920x1080"]
    assert lines[2].endswith("0.000 0.000 -3.000")  # the camera's centre, metres


def test_rig_check_of_the_projects_own_rig_and_several_files(tmp_path, capsys):
    from core.volume.cameras import ring_rig

    rig = ring_rig((-1, -1, 0), (1, 1, 2), n_cameras=2)
    rig.save(tmp_path / "a.yaml")
    rig.subset([0]).save(tmp_path / "b.npz")
    assert main(["rig", "check", str(tmp_path / "a.yaml"), str(tmp_path / "b.npz"), "--json"]) == 0
    cameras = json.loads(capsys.readouterr().out)["cameras"]
    assert len(cameras) == 3 and all(c["dist"] == [] and c["size"] == [640, 480] for c in cameras)
    assert [c["name"] for c in cameras] == ["a:cam0", "a:cam1", "b"]


def test_rig_check_refuses_with_the_reason(tmp_path, capsys):
    p = tmp_path / "calibration.toml"
    p.write_text(ANIPOSE.replace('name = "right"', 'name = "right"\nfisheye = true'))
    assert main(["rig", "check", str(p)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"wombat: {p}: camera 'cam_1': a fisheye") and "Traceback" not in err
    assert main(["rig", "check", str(tmp_path / "missing.yaml")]) == 1
    assert "no such file" in capsys.readouterr().err
    assert main(["rig", "check", str(p), "--unit", "league"]) == 1
    assert "unit must be m, cm, mm" in capsys.readouterr().err
