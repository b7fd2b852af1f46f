"""``wombat scene import-npz`` into a folder that holds a scene: refused, or (``--force``) replaced as a whole."""

import json

import numpy as np
import pytest

from core.cli import main
from core.mocap import load_truth_npz


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """Two scenes of different lengths (the old one with truth), and the new one as plain volumes .npz."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, 6))
    root = tmp_path_factory.mktemp("replace")
    opts = SceneOptions(voxel_size=0.04, n_cameras=4, image_size=(160, 120))
    scene_from_joints(J, 30.0, root / "old", opts)
    scene_from_joints(J[:4] + np.array([1.0, 0.0, 0.0]), 30.0, root / "new", opts)
    assert main(["scene", "export-npz", str(root / "new"), str(root / "new.npz")]) == 0
    return root


def _copy(src, dst):
    import shutil

    shutil.copytree(src, dst)
    return dst


def test_import_into_a_scene_folder_is_refused_without_force(scenes, tmp_path, capsys):
    target = _copy(scenes / "old", tmp_path / "scene")
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    capsys.readouterr()
    assert main(["scene", "import-npz", str(scenes / "new.npz"), "--out", str(target)]) == 1
    err = capsys.readouterr().err
    assert str(target) in err and "holds files already" in err and "--force" in err and "Traceback" not in err
    assert {p.name: p.read_bytes() for p in target.iterdir()} == before


def test_force_replaces_the_whole_scene_and_drops_the_old_truth(scenes, tmp_path, capsys):
    target = _copy(scenes / "old", tmp_path / "scene")
    (target / "notes.txt").write_text("mine")
    assert main(["scene", "import-npz", str(scenes / "new.npz"), "--out", str(target), "--force"]) == 0
    assert sorted(p.name for p in target.iterdir()) == ["notes.txt", "scene.json", "volumes.h5"]
    desc = json.loads((target / "scene.json").read_text())
    assert desc["frames"] == 4 and "truth" not in desc["files"]
    # tracking the new volumes finds no truth to start from (not the old one, 6 frames of another place)
    capsys.readouterr()
    assert main(["track", "--volumes", str(target), "--out", str(tmp_path / "r.npz"), "--particles", "20"]) == 1
    assert "truth" in capsys.readouterr().err


def test_force_with_truth_writes_the_new_truth(scenes, tmp_path):
    target = _copy(scenes / "old", tmp_path / "scene")
    assert (
        main(
            [
                "scene",
                "import-npz",
                str(scenes / "new.npz"),
                "--truth",
                str(scenes / "new" / "truth.npz"),
                "--out",
                str(target),
                "--force",
            ]
        )
        == 0
    )
    np.testing.assert_array_equal(
        load_truth_npz(target / "truth.npz").positions, load_truth_npz(scenes / "new" / "truth.npz").positions
    )
    assert not (target / "rig.yaml").exists()  # the old scene's cameras are not the new one's


def test_a_failed_import_leaves_the_old_scene(scenes, tmp_path, capsys):
    target = _copy(scenes / "old", tmp_path / "scene")
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    # the old truth has 6 frames, the new volumes 4: refused, after the volumes were imported
    assert (
        main(
            [
                "scene",
                "import-npz",
                str(scenes / "new.npz"),
                "--truth",
                str(scenes / "old" / "truth.npz"),
                "--out",
                str(target),
                "--force",
            ]
        )
        == 1
    )
    assert "6 frames" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in target.iterdir()} == before


def test_import_into_a_missing_or_empty_folder(scenes, tmp_path):
    assert main(["scene", "import-npz", str(scenes / "new.npz"), "--out", str(tmp_path / "a" / "b")]) == 0
    (tmp_path / "empty").mkdir()
    assert main(["scene", "import-npz", str(scenes / "new.npz"), "--out", str(tmp_path / "empty")]) == 0
    assert (tmp_path / "empty" / "volumes.h5").is_file()
