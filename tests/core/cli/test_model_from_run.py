"""``wombat model from-run``: the model a run tracked with, written as a model file."""

import zipfile

import numpy as np
import pytest

from core.cli import main, model_of_run
from core.model.xml import dumps_body, load_body


@pytest.fixture(scope="module")
def adapted_run(make_walk_scene, tmp_path_factory):
    """A two-frame run of the small walk scene whose model was adapted to the truth's lengths."""
    from core.tracking.params import FilterParams
    from core.tracking.run import track

    folder, Q, J = make_walk_scene(8, 0.04, (160, 120))
    out = tmp_path_factory.mktemp("run") / "r.npz"
    p = FilterParams.from_dict(
        {"partitioning": {"scheme": "hierarchical"}, "annealing": {"particles": 10, "layers": 2}}
    )
    track(folder, out, p, adapt="truth", stop=2)
    return out


def test_the_run_s_adapted_model_is_written_as_it_was_recorded(adapted_run, tmp_path, capsys):
    from core.tracking.result import TrackResult

    out = tmp_path / "subject.xml"
    assert main(["model", "from-run", str(adapted_run), "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    recorded = TrackResult.load(adapted_run).meta["model_xml"]
    body = load_body(out)
    assert dumps_body(body).decode("utf-8") == recorded
    assert main(["model", "check", str(out)]) == 0  # a valid model file
    capsys.readouterr()
    assert main(["model", "from-run", str(adapted_run)]) == 0  # no --out: the XML on standard output
    assert capsys.readouterr().out == recorded


def test_a_file_that_is_no_run_with_a_model_is_refused_naming_it(adapted_run, tmp_path, capsys):
    from core.errors import ModelFileError

    plain = tmp_path / "plain.npz"
    np.savez(plain, x=np.zeros(3))
    junk = tmp_path / "junk.npz"
    junk.write_text("not a zip")
    for bad, why in ((plain, "not a run"), (junk, "not a run"), (tmp_path / "none.npz", "no such file")):
        assert main(["model", "from-run", str(bad), "--out", str(tmp_path / "m.xml")]) == 1
        err = capsys.readouterr().err
        assert str(bad) in err and why in err
    assert not (tmp_path / "m.xml").exists()
    # a run whose meta lost its model
    stripped = tmp_path / "stripped.npz"
    import json

    with zipfile.ZipFile(adapted_run) as z, np.load(adapted_run, allow_pickle=False) as data:
        arrays = {k[:-4]: data[k[:-4]] for k in z.namelist()}
    meta = json.loads(str(arrays["meta"]))
    del meta["model_xml"]
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(stripped, **arrays)
    with pytest.raises(ModelFileError, match="holds no model"):
        model_of_run(stripped)
