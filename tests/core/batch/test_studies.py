"""The component studies: choices summarised over seeds, the table, the plots, and a tiny run end to end."""

import pytest

from core.batch.studies import STUDIES, grid_image, study, study_plot, study_table, summarise, verdict


def _rows():
    # diffusion study rows as run_sweep returns them: two seeds, three strategies, one failed run
    errs = {
        ("constant", 0): 7.0,
        ("constant", 1): 8.0,
        ("variance", 0): 5.0,
        ("variance", 1): 6.5,
        ("covariance", 0): 6.0,
        ("covariance", 1): 6.0,
    }
    rows = [
        {"id": f"{d}{s}", "seed": s, "annealing.diffusion": d, "mean_cm": e, "lost_frames": 0, "error": ""}
        for (d, s), e in errs.items()
    ]
    rows.append({"id": "x", "seed": 2, "annealing.diffusion": "constant", "error": "ValueError: boom"})
    return rows


def test_summarise_and_verdict():
    choices = summarise(study("diffusion"), _rows())
    assert [c.label for c in choices] == ["constant", "variance", "covariance"]
    var = choices[1]
    assert var.mean == pytest.approx(5.75) and (var.low, var.high) == (5.0, 6.5)
    assert [c.wins for c in choices] == [0, 1, 1]  # seed 0: variance, seed 1: covariance
    assert verdict(choices) == "variance, by 0.25 cm over covariance; best in 1 of 2 seeds"
    assert verdict([]) == "no finished runs"


def test_table_and_plot():
    s = study("diffusion")
    choices = summarise(s, _rows())
    md = study_table([(s, choices)], "scenes/walk", {"study": "0:90", "budget": "0:30"})
    assert "| diffusion strategy (5.2) |" in md and "**variance: 5.75 (5.00-6.50)**" in md
    img = study_plot(s, choices)
    assert img.shape == (300, 460, 3) and (img < 200).any()
    tiles = grid_image([img] * 4, columns=3)
    assert tiles.shape == (600, 1380, 3)
    with pytest.raises(ValueError):
        grid_image([])


def test_every_study_names_a_sweep_preset():
    from core.batch.sweep import PRESETS

    assert {s.preset for s in STUDIES} <= set(PRESETS)
    with pytest.raises(ValueError, match="unknown study"):
        study("nope")


def test_partition_labels():
    s = study("partitions")
    r = {
        "partitioning.scheme": "hierarchical",
        "annealing.particles": 50,
        "annealing.layers": 7,
        "partitioning.recovery": 0.55,
    }
    assert s.label(r) == "hierarchical 50x7 + recovery"
    assert s.label({**r, "partitioning.recovery": 0.0}) == "hierarchical 50x7"


def test_studies_command_end_to_end(tmp_path, capsys):
    """Two small studies on a tiny scene through the command line (a one-worker local cluster)."""
    from core.cli import main
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, 2))
    scene = tmp_path / "walk"
    scene_from_joints(J, 30.0, scene, SceneOptions(voxel_size=0.04, n_cameras=4, image_size=(160, 120)))
    out = tmp_path / "studies"
    assert (
        main(
            [
                "benchmark",
                "studies",
                "--scene",
                str(scene),
                "--out",
                str(out),
                "--seeds",
                "0,1",
                "--frames",
                "0:1",
                "--only",
                "elites,overlap",
            ]
        )
        == 0
    )
    md = (out / "studies.md").read_text()
    assert "elite transfer (5.4)" in md and "overlap detection (5.3)" in md
    assert (out / "studies.png").is_file() and (out / "study_elites.png").is_file()
    assert len(list((out / "elites" / "runs").glob("*.npz"))) == 4  # 2 choices x 2 seeds


def test_studies_command_refuses_bad_input(tmp_path, capsys):
    from core.cli import main

    assert main(["benchmark", "studies", "--scene", str(tmp_path / "gone"), "--out", str(tmp_path / "o")]) != 0
    assert "no such scene" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # nothing written
    (tmp_path / "scene").mkdir()
    assert (
        main(
            ["benchmark", "studies", "--scene", str(tmp_path / "scene"), "--out", str(tmp_path / "o"), "--only", "nope"]
        )
        != 0
    )
    assert "unknown study 'nope'" in capsys.readouterr().err


def test_the_table_shows_the_protocols_corrected_and_aligned_errors():
    rows = _rows()
    for r in rows[:6]:
        r["corrected_cm"], r["aligned_cm"] = r["mean_cm"] - 1.0, r["mean_cm"] - 2.0
    rows[0]["corrected_cm"] = ""  # a run too short for the calibration window: left out of the mean
    s = study("diffusion")
    choices = summarise(s, rows)
    constant = choices[0]
    assert constant.corrected_mean == pytest.approx(7.0) and constant.aligned_mean == pytest.approx(5.5)
    md = study_table([(s, choices)], "scenes/walk", {"study": "0:90", "budget": "0:30"})
    assert "**variance: 5.75 (5.00-6.50) [4.75 / 3.75]**" in md and "offset-corrected / aligned" in md
    assert summarise(s, _rows())[0].corrected_mean is None  # rows without the protocol's figures
