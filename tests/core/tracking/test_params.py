"""Filter parameters: every validation error names its field; dict round trips."""

import json

import numpy as np
import pytest

from core.measure.weight import WeightParams
from core.tracking.params import AnnealingParams, FilterParams, PartitionParams, TransitionParams


@pytest.mark.parametrize("kwargs, field", [
    ({"particles": 1}, "particles"),
    ({"particles": 0}, "particles"),
    ({"particles": 10.0}, "particles"),
    ({"particles": True}, "particles"),
    ({"layers": 0}, "layers"),
    ({"layers": -1}, "layers"),
    ({"survival": 0.0}, "survival"),
    ({"survival": 1.0}, "survival"),
    ({"survival": float("nan")}, "survival"),
    ({"resampling": "stratified"}, "resampling"),
    ({"diffusion": "brownian"}, "diffusion"),
    ({"estimate": "median"}, "estimate"),
    ({"particles": 10, "elites": 10}, "elites"),
    ({"particles": 10, "elites": 11}, "elites"),
    ({"elites": -1}, "elites"),
    ({"diffusion_scale": 0.0}, "diffusion_scale"),
    ({"diffusion_scale": 11.0}, "diffusion_scale"),
    ({"decay": 0.0}, "decay"),
    ({"decay": 1.5}, "decay"),
    ({"seed": -1}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"survival": "half"}, "survival"),       # wrong types name the field too (not a bare TypeError)
    ({"survival": None}, "survival"),
    ({"decay": [0.5]}, "decay"),
    ({"diffusion_scale": True}, "diffusion_scale"),
])
def test_annealing_errors_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        AnnealingParams(**kwargs)


def test_annealing_edges_accepted():
    AnnealingParams(particles=2, layers=1, elites=1, survival=1e-6, decay=1.0, diffusion_scale=10.0)
    AnnealingParams(particles=10, elites=9)
    AnnealingParams(survival=np.float32(0.4), decay=1, diffusion_scale=np.float64(0.5))   # any real number
    TransitionParams(angular_speed=np.float32(2.0), wide_factor=2)


@pytest.mark.parametrize("kwargs, field", [
    ({"angular_speed": 0.0}, "angular_speed"),
    ({"angular_speed": -1.0}, "angular_speed"),
    ({"angular_speed": 101.0}, "angular_speed"),
    ({"linear_speed": 0.0}, "linear_speed"),
    ({"linear_speed": 51.0}, "linear_speed"),
    ({"wide_fraction": 1.0}, "wide_fraction"),
    ({"wide_fraction": -0.1}, "wide_fraction"),
    ({"wide_factor": 0.5}, "wide_factor"),
    ({"wide_factor": 101.0}, "wide_factor"),
    ({"linear_speed": float("nan")}, "linear_speed"),
    ({"angular_speed": "3"}, "angular_speed"),
    ({"wide_fraction": None}, "wide_fraction"),
])
def test_transition_errors_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        TransitionParams(**kwargs)


def test_partition_errors():
    with pytest.raises(ValueError, match="scheme"):
        PartitionParams(scheme="random")
    with pytest.raises(ValueError, match="partitions"):
        PartitionParams(scheme="custom")
    with pytest.raises(ValueError, match="partitions"):
        PartitionParams(scheme="custom", partitions=(("root",), ()))
    p = PartitionParams(scheme="custom", partitions=[["root", "hip_l.rx"], ["knee_l"]])
    assert p.partitions == (("root", "hip_l.rx"), ("knee_l",))


def test_from_dict_unknown_group_or_field():
    with pytest.raises(ValueError, match="annealling"):
        FilterParams.from_dict({"annealling": {"particles": 10}})
    with pytest.raises(ValueError, match="particle"):
        FilterParams.from_dict({"annealing": {"particle": 10}})
    with pytest.raises(ValueError, match="speed"):
        FilterParams.from_dict({"transition": {"speed": 1.0}})
    with pytest.raises(ValueError, match="annealing"):
        FilterParams.from_dict({"annealing": [1, 2]})
    with pytest.raises(ValueError, match="mapping"):
        FilterParams.from_dict([("annealing", {})])


def test_from_dict_validates_values():
    with pytest.raises(ValueError, match="particles"):
        FilterParams.from_dict({"annealing": {"particles": 1}})
    with pytest.raises(ValueError, match="wide_factor"):
        FilterParams.from_dict({"transition": {"wide_factor": 0.0}})
    with pytest.raises(ValueError, match="partitions"):
        FilterParams.from_dict({"partitioning": {"scheme": "custom"}})
    with pytest.raises(ValueError, match="survival"):
        FilterParams.from_dict({"annealing": {"survival": "0.5"}})


def test_from_dict_partial_uses_defaults():
    p = FilterParams.from_dict({"annealing": {"particles": 30}, "transition": None})
    assert p.annealing.particles == 30
    assert p.annealing.layers == AnnealingParams().layers
    assert p.transition == TransitionParams() and p.weighting == WeightParams()
    assert FilterParams.from_dict({}) == FilterParams()


def test_round_trip():
    p = FilterParams(
        weighting=WeightParams(form="thesis", self_overlap_penalty=0.5, part_weights=tuple(range(1, 19))),
        partitioning=PartitionParams(scheme="custom", partitions=(("root",), ("hip_l", "knee_l.rx"))),
        annealing=AnnealingParams(particles=30, layers=4, survival=0.3, resampling="residual",
                                  diffusion="variance", elites=2, estimate="best", seed=12345),
        transition=TransitionParams(angular_speed=2.0, wide_fraction=0.0))
    d = p.to_dict()
    assert FilterParams.from_dict(d) == p
    assert FilterParams.from_dict(json.loads(json.dumps(d))) == p      # through a JSON file
    assert d["partitioning"]["partitions"] == [["root"], ["hip_l", "knee_l.rx"]]
    assert set(d) == {"weighting", "partitioning", "annealing", "transition"}
    assert FilterParams.from_dict(FilterParams().to_dict()) == FilterParams()


def test_with_annealing():
    p = FilterParams().with_annealing(particles=20, seed=3)
    assert p.annealing.particles == 20 and p.annealing.seed == 3
    assert p.annealing.layers == FilterParams().annealing.layers
    with pytest.raises(ValueError, match="elites"):
        FilterParams().with_annealing(particles=3)   # the default 5 elites no longer fit


def test_presets():
    from core.cli_track import PRESET_NAMES
    from core.tracking.params import PRESETS, preset

    assert PRESET_NAMES == PRESETS
    assert preset("thesis") == FilterParams()
    w = preset()
    assert w == preset("wombat")
    assert w.partitioning.scheme == "hierarchical" and w.partitioning.recovery > 0
    assert w.transition.velocity > 0 and w.transition.root_angular_speed > w.transition.angular_speed
    assert FilterParams.from_dict(w.to_dict()) == w
    with pytest.raises(ValueError, match="unknown parameter preset 'fast'"):
        preset("fast")
