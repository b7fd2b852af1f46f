"""``wombat eval RESULT --plot FILE.png``: the report drawn (errors per joint, seconds lost, confidence)."""

import pytest

from core.cli import main

TINY = ["--particles", "20", "--layers", "3"]


@pytest.fixture(scope="module")
def run(make_walk_scene, tmp_path_factory):
    scene = make_walk_scene(6, 0.04, (160, 120))[0]
    path = tmp_path_factory.mktemp("eval-plot") / "r.npz"
    argv = ["track", "--volumes", str(scene), "--out", str(path), "--frames", "0:6", "--seed", "1", "--adapt", "none"]
    assert main([*argv, *TINY]) == 0
    return path


def test_the_report_is_drawn(run, tmp_path, capsys):
    import cv2

    out = tmp_path / "plots" / "report.png"
    capsys.readouterr()
    assert main(["eval", str(run), "--no-angles", "--calibration", "0.1", "--plot", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    image = cv2.imread(str(out))  # a reader that is not matplotlib's
    assert image is not None and image.shape[1] > 800 and image.shape[0] > 500
    colours = {tuple(p) for p in image[::7, ::7].reshape(-1, 3)}
    assert len(colours) > 20  # drawn, not blank


def test_several_results_get_one_picture_each(run, tmp_path, capsys):
    out = tmp_path / "r.svg"
    assert (
        main(["eval", str(run), str(run), "--no-angles", "--plot", str(out), "--json", str(tmp_path / "r.json")]) == 0
    )
    assert (tmp_path / "r-1.svg").read_text().lstrip().startswith("<?xml")
    assert (tmp_path / "r-2.svg").is_file()


def test_a_plot_of_another_kind_is_refused_before_any_work(run, tmp_path, capsys):
    capsys.readouterr()
    assert main(["eval", str(run), "--plot", str(tmp_path / "r.txt")]) == 1
    err = capsys.readouterr().err
    assert "--plot" in err and ".png" in err and "Traceback" not in err


def test_the_confidence_panel_draws_the_reliability(tmp_path):
    from core.evaluate.figures import report_figure

    joints = ["pelvis", "knee_l"]
    part = {"per_joint": {j: {"mean": 2.0} for j in joints}, "overall": {"mean": 2.0}}
    report = {
        "raw": part,
        "corrected": {"per_joint": {j: {"mean": None} for j in joints}, "overall": {"mean": None}},
        "aligned": part,
        "lost": {"per_joint": {"pelvis": {"seconds": 0.5}}, "seconds_lost": 0.5},
        "confidence": {
            "auc": 0.9,
            "threshold_cm": 10.0,
            "reliability": [
                {"confidence_lo": 0.0, "confidence_hi": 0.5, "n": 10, "share_over_threshold": 0.8},
                {"confidence_lo": 0.5, "confidence_hi": 1.0, "n": 90, "share_over_threshold": 0.05},
            ],
        },
    }
    fig = report_figure(report)
    reliability = fig.axes[-1]
    assert [round(b.get_height(), 2) for b in reliability.patches] == [0.8, 0.05]
    assert "ROC AUC 0.90" in reliability.get_title()
    fig.savefig(tmp_path / "r.png")
