"""Scenes from real motion capture, footage and plain .npz files."""

import json

import numpy as np
import pytest

from core.cli import main
from core.errors import VolumeFileError
from core.mocap import load_truth_npz
from core.volume.scene import SCENE_FILES, SceneOptions, load_scene, open_volumes, scene_from_mocap


@pytest.fixture(scope="module")
def walk_scene(mocap, tmp_path_factory):
    out = tmp_path_factory.mktemp("scene") / "walk"
    scene_from_mocap(mocap / "cmu_bvh_131" / "131_01.bvh", out, frames=24, start=30)
    return out


def test_truth_joints_lie_in_the_volume_in_every_frame(walk_scene):
    truth = load_truth_npz(walk_scene / SCENE_FILES["truth"])
    with open_volumes(walk_scene) as seq:
        assert len(seq) == truth.n_frames == 24
        for k in range(len(seq)):
            grid = seq.frame(k)
            d = grid.distance_to_occupied(truth.positions[k])  # in voxels, 0 inside
            assert np.all(d <= 1.0), (k, np.round(d, 2))


def test_scene_folder_contents(walk_scene):
    desc = load_scene(walk_scene)
    assert desc["frames"] == 24 and desc["fps"] == 30.0
    assert desc["source"]["file"].endswith("131_01.bvh")
    assert desc["options"]["voxel_size"] == 0.02 and desc["cameras"]["n"] == 8
    st = desc["stats"]
    assert 4000 < st["occupied_voxels_mean"] < 15000
    assert 1.0 < st["hull_inflation"] < 1.6  # the visual hull inflates the body, not grossly
    for f in SCENE_FILES.values():
        assert (walk_scene / f).is_file()
    from core.volume.cameras import load_rig

    assert load_rig(walk_scene / SCENE_FILES["rig"]).n_cameras == 8


@pytest.mark.parametrize(
    "rel",
    [
        "bandai_namco/dataset-1_kick_normal_001.bvh",
        "cmu_asfamc/lambada.amc",
        "hdm05_pair/HDM_dg_06-03_03_120.amc",
        "hdm05_pair/HDM_dg_06-03_03_120.c3d",
    ],
)
def test_every_family_turns_into_a_scene(mocap, tmp_path, rel):
    desc = scene_from_mocap(mocap / rel, tmp_path / "s", frames=3)
    assert desc["frames"] == 3
    truth = load_truth_npz(tmp_path / "s" / SCENE_FILES["truth"])
    with open_volumes(tmp_path / "s") as seq:
        d = seq.frame(1).distance_to_occupied(truth.positions[1])
    assert np.all(d <= 1.0), np.round(d, 2)


def test_harder_scenes(mocap, tmp_path):
    src = mocap / "cmu_bvh_131" / "131_01.bvh"
    clean = scene_from_mocap(src, tmp_path / "clean", frames=4)
    noisy = scene_from_mocap(src, tmp_path / "noisy", frames=4, options=SceneOptions(noise=0.3, seed=1))
    dropped = scene_from_mocap(src, tmp_path / "drop", frames=4, options=SceneOptions(drop_camera=2))
    calib = scene_from_mocap(src, tmp_path / "calib", frames=4, options=SceneOptions(calibration_error_deg=0.5))
    c = clean["stats"]["occupied_voxels_mean"]
    assert noisy["stats"]["occupied_voxels_mean"] < c  # holes in any view carve voxels away
    assert dropped["stats"]["occupied_voxels_mean"] > c  # fewer views: a fatter hull
    assert calib["stats"]["occupied_voxels_mean"] < c  # views disagree: the hull shrinks
    assert dropped["cameras"]["used_for_carving"] == [0, 1, 3, 4, 5, 6, 7]


def test_options_validation():
    with pytest.raises(ValueError, match="noise"):
        SceneOptions(noise=2)
    with pytest.raises(ValueError, match="drop_camera"):
        SceneOptions(drop_camera=8)
    with pytest.raises(ValueError, match="voxel size"):
        SceneOptions(voxel_size=0)
    with pytest.raises(ValueError, match="min_views"):
        SceneOptions(drop_camera=0, min_views=8)


def test_cli_from_mocap_export_import(mocap, tmp_path, capsys):
    out = tmp_path / "cli"
    assert (
        main(
            [
                "scene",
                "from-mocap",
                str(mocap / "cmu_bvh_131" / "131_02.bvh"),
                "--out",
                str(out),
                "--frames",
                "3",
                "--voxel",
                "0.03",
                "--cameras",
                "6",
            ]
        )
        == 0
    )
    assert "3 frames" in capsys.readouterr().out
    assert json.loads((out / "scene.json").read_text())["options"]["n_cameras"] == 6
    npz = tmp_path / "v.npz"
    assert main(["scene", "export-npz", str(out), str(npz)]) == 0
    back = tmp_path / "back"
    assert main(["scene", "import-npz", str(npz), "--truth", str(out / "truth.npz"), "--out", str(back)]) == 0
    with open_volumes(out) as a, open_volumes(back) as b:
        assert a.spec == b.spec and len(a) == len(b)
        for k in range(len(a)):
            np.testing.assert_array_equal(a.frame(k).occupancy, b.frame(k).occupancy)
    png = tmp_path / "f.png"
    assert main(["scene", "snapshot", str(back), "--frame", "1", "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_bad_input(tmp_path, capsys):
    assert main(["scene", "from-mocap", str(tmp_path / "missing.bvh"), "--out", str(tmp_path / "x")]) == 1
    assert "missing.bvh" in capsys.readouterr().err
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n")
    assert main(["scene", "from-mocap", str(bad), "--out", str(tmp_path / "y")]) == 1
    assert "bad.bvh" in capsys.readouterr().err
    assert not (tmp_path / "y" / "volumes.h5").exists()
    with pytest.raises(VolumeFileError, match="not a scene folder"):
        load_scene(tmp_path)


def test_scene_from_footage(tmp_path):
    """Real-footage road: image folders + rig -> background model -> silhouettes -> carving."""
    import cv2

    from core.model.default import build_default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.cameras import ring_rig
    from core.volume.carve import carve
    from core.volume.footage import render_footage, textured_backgrounds
    from core.volume.grid import GridSpec
    from core.volume.render import render_labels
    from core.volume.scene import scene_from_footage
    from core.volume.surface import capsules_from_joints

    body = build_default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, 6, fps=10.0))
    lo, hi = (-1.0, -1.0, 0.0), (1.0, 2.0, 2.0)
    spec = GridSpec.from_bounds(lo, hi, 0.03)
    rig = ring_rig(*spec.bounds(), n_cameras=4, size=(320, 240))
    rig.save(tmp_path / "rig.yaml")
    rng = np.random.default_rng(0)
    bg = textured_backgrounds(rng, 4, 320, 240)
    colours = rng.uniform(40, 220, size=(18, 3))
    cams = [tmp_path / f"cam{c}" for c in range(4)]
    plates = [tmp_path / f"empty{c}" for c in range(4)]
    for d in cams + plates:
        d.mkdir()
    empty = np.full((4, 240, 320), -1, np.int16)
    for k in range(3):
        img = render_footage(empty, bg, colours, rng)
        for c in range(4):
            cv2.imwrite(str(plates[c] / f"{k:03d}.png"), img[c][..., ::-1])
    truth_occ = []
    for k in range(len(J)):
        lab, _ = render_labels(rig, capsules_from_joints(J[k]))
        img = render_footage(lab, bg, colours, rng)
        for c in range(4):
            cv2.imwrite(str(cams[c] / f"{k:03d}.png"), img[c][..., ::-1])
        truth_occ.append(carve((lab >= 0).astype(np.uint8), rig, spec))
    desc = scene_from_footage(
        tmp_path / "rig.yaml", cams, tmp_path / "scene", (lo, hi), voxel_size=0.03, fps=10.0, background_paths=plates
    )
    assert desc["frames"] == len(J) and desc["kind"] == "footage"
    with open_volumes(tmp_path / "scene") as seq:
        for k in range(len(J)):
            got = seq.frame(k).occupancy
            inter = np.count_nonzero(got & (truth_occ[k] != 0))
            union = np.count_nonzero(got | (truth_occ[k] != 0))
            assert inter / union > 0.8
