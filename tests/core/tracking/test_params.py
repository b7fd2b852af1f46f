"""Filter parameters: every validation error names its field; dict round trips."""

import json
from dataclasses import fields as _fields
from dataclasses import replace as _replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.measure.weight import WeightParams
from core.tracking.params import GROUPS, SCHEMA, AnnealingParams, FilterParams, PartitionParams, TransitionParams


@pytest.mark.parametrize(
    "kwargs, field",
    [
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
        ({"coarse_layers": -1}, "coarse_layers"),
        ({"coarse_layers": 1.0}, "coarse_layers"),
        ({"coarse_factor": 1}, "coarse_factor"),
        ({"coarse_factor": 5}, "coarse_factor"),
        ({"coarse_factor": True}, "coarse_factor"),
        ({"coarse_limbs": 1}, "coarse_limbs"),
        ({"survival": "half"}, "survival"),  # wrong types name the field too (not a bare TypeError)
        ({"survival": None}, "survival"),
        ({"decay": [0.5]}, "decay"),
        ({"diffusion_scale": True}, "diffusion_scale"),
    ],
)
def test_annealing_errors_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        AnnealingParams(**kwargs)


def test_annealing_edges_accepted():
    AnnealingParams(particles=2, layers=1, elites=1, survival=1e-6, decay=1.0, diffusion_scale=10.0)
    AnnealingParams(particles=10, elites=9)
    AnnealingParams(survival=np.float32(0.4), decay=1, diffusion_scale=np.float64(0.5))  # any real number
    TransitionParams(angular_speed=np.float32(2.0), wide_factor=2)


@pytest.mark.parametrize(
    "kwargs, field",
    [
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
    ],
)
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
    with pytest.raises(ValueError, match="partitioning.recovery_budget must be a whole number from 0"):
        PartitionParams(recovery_budget=-5)
    with pytest.raises(ValueError, match="partitioning.recovery_budget"):
        PartitionParams(recovery_budget=2.5)
    assert PartitionParams(recovery_budget=np.int64(3000)).recovery_budget == 3000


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
        annealing=AnnealingParams(
            particles=30,
            layers=4,
            survival=0.3,
            resampling="residual",
            diffusion="variance",
            elites=2,
            estimate="best",
            seed=12345,
        ),
        transition=TransitionParams(angular_speed=2.0, wide_fraction=0.0),
    )
    d = p.to_dict()
    assert FilterParams.from_dict(d) == p
    assert FilterParams.from_dict(json.loads(json.dumps(d))) == p  # through a JSON file
    assert d["partitioning"]["partitions"] == [["root"], ["hip_l", "knee_l.rx"]]
    assert set(d) == {"weighting", "partitioning", "annealing", "transition"}
    assert FilterParams.from_dict(FilterParams().to_dict()) == FilterParams()


def test_with_annealing():
    p = FilterParams().with_annealing(particles=20, seed=3)
    assert p.annealing.particles == 20 and p.annealing.seed == 3
    assert p.annealing.layers == FilterParams().annealing.layers
    with pytest.raises(ValueError, match="elites"):
        FilterParams().with_annealing(particles=3)  # the default 5 elites no longer fit


def test_presets():
    from core.cli.track import PRESET_NAMES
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


# ----------------------------------------------------------------------------- types, every field, every road in


def test_the_schema_covers_every_field_of_every_group():
    assert set(SCHEMA) == set(GROUPS) == {f.name for f in _fields(FilterParams)}
    for name, klass in GROUPS.items():
        assert list(SCHEMA[name]) == [f.name for f in _fields(klass)], name


@pytest.mark.parametrize(
    "d, message",
    [
        ({"transition": {"root_angular_speed": "fast"}}, "transition.root_angular_speed must be a number, got 'fast'"),
        ({"weighting": {"overlap_detection": "no"}}, "weighting.overlap_detection must be true or false, got 'no'"),
        ({"weighting": {"overlap_detection": 0}}, "weighting.overlap_detection must be true or false, got 0"),
        ({"weighting": {"part_volumes": "yes"}}, "weighting.part_volumes must be true or false"),
        ({"weighting": {"form": ["dice"]}}, r"weighting.form must be one of dice, thesis, got \['dice'\]"),
        ({"weighting": {"self_overlap_penalty": "0.5"}}, "weighting.self_overlap_penalty must be a number"),
        (
            {"weighting": {"self_overlap_penalty": -1}},
            r"weighting.self_overlap_penalty: self-overlap penalty must be in",
        ),
        ({"weighting": {"roi_margin": None}}, "weighting.roi_margin must be a number, got None"),
        ({"weighting": {"roi_margin": 50.0}}, r"weighting.roi_margin must be in \[0, 10\] m, got 50.0"),
        ({"weighting": {"part_weights": "1, 2"}}, "weighting.part_weights must be a list of numbers"),
        ({"weighting": {"part_weights": [1, "2"]}}, "weighting.part_weights: part weights must be numbers, got '2'"),
        ({"weighting": {"part_weights": [1, None]}}, "weighting.part_weights: part weights must be numbers, got None"),
        ({"weighting": {"part_weights": [True, 1]}}, "part weights must be numbers, got True"),
        ({"weighting": {"part_weights": [0, 0]}}, "positive sum"),
        ({"weighting": {"part_weights": [[1, 2]]}}, "part weights must be numbers"),
        ({"annealing": {"particles": True}}, "annealing.particles must be a whole number from 2 to 1000000, got True"),
        ({"annealing": {"particles": "100"}}, "annealing.particles must be a whole number"),
        ({"annealing": {"layers": 2.0}}, "annealing.layers must be a whole number"),
        ({"annealing": {"seed": 2**64}}, "annealing.seed must be a whole number"),
        ({"annealing": {"survival": 1.5}}, r"annealing.survival: survival rate alpha must be in \(0, 1\), got 1.5"),
        ({"annealing": {"resampling": 1}}, "annealing.resampling must be one of"),
        ({"annealing": {"elites": 200}}, "annealing.elites must be a whole number from 0 to 99, got 200"),
        ({"transition": {"angular_speed": 10**400}}, r"transition.angular_speed must be in \(0, 100\] rad/s"),
        ({"transition": {"root_angular_speed": 0.0}}, r"transition.root_angular_speed must be in \(0, 100\] rad/s"),
        ({"transition": {"root_angular_speed": 1000.0}}, "transition.root_angular_speed must be in"),
        ({"transition": {"root_angular_speed": float("inf")}}, "transition.root_angular_speed must be in"),
        ({"transition": {"velocity": False}}, "transition.velocity must be a number, got False"),
        ({"partitioning": {"scheme": None}}, "partitioning.scheme must be one of"),
        ({"partitioning": {"partitions": "root"}}, "partitioning.partitions must be a list of lists"),
        ({"partitioning": {"partitions": [["root", 3]]}}, "a DOF or joint name must be non-empty text, got 3"),
        ({"partitioning": {"partitions": [[""]]}}, "a DOF or joint name must be non-empty text"),
        ({"partitioning": {"recovery": "0.5"}}, "partitioning.recovery must be a number"),
        ({"partitioning": {"trunk_factor": []}}, "partitioning.trunk_factor must be a number"),
        ({"annealing": 5}, "parameter group 'annealing' must be a mapping of fields, got 5"),
        ({"annealing": []}, "parameter group 'annealing' must be a mapping"),
        ({1: {}}, "unknown parameter group"),
        ({"annealing": {"particles": 10, 7: 1}}, "unknown annealing parameter"),
    ],
)
def test_from_dict_checks_types_and_names_group_and_field(d, message):
    with pytest.raises(ValueError, match=message):
        FilterParams.from_dict(d)


def test_unknown_keys_list_what_is_known():
    with pytest.raises(ValueError, match="the groups are weighting, partitioning, annealing, transition"):
        FilterParams.from_dict({"anealing": {}})
    with pytest.raises(
        ValueError,
        match="unknown transition parameter.*root_angular_sped; the transition "
        "parameters are angular_speed, root_angular_speed",
    ):
        FilterParams.from_dict({"transition": {"root_angular_sped": 3.0}})


def test_the_dataclasses_check_what_from_dict_checks():
    """The GUI's tree and code build the dataclasses directly: the same checks, the same messages."""
    with pytest.raises(ValueError, match="transition.root_angular_speed must be a number, got 'fast'"):
        TransitionParams(root_angular_speed="fast")
    with pytest.raises(ValueError, match="annealing.particles must be a whole number"):
        _replace(AnnealingParams(), particles=True)
    with pytest.raises(ValueError, match="weighting.overlap_detection must be true or false, got 'no'"):
        FilterParams(weighting=WeightParams(overlap_detection="no"))
    with pytest.raises(ValueError, match="weighting.part_volumes must be true or false"):
        _replace(FilterParams(), weighting=WeightParams(part_volumes=1))
    with pytest.raises(ValueError, match="annealing must be AnnealingParams"):
        FilterParams(annealing={"particles": 10})
    with pytest.raises(ValueError, match="partitioning.partitions: a DOF or joint name"):
        PartitionParams(scheme="custom", partitions=[["root", 1]])


def test_accepted_values_are_normalised():
    a = AnnealingParams(particles=np.int64(50), decay=1, survival=np.float32(0.25), elites=np.int32(3))
    assert type(a.particles) is int and type(a.elites) is int
    assert type(a.decay) is float and a.decay == 1.0 and type(a.survival) is float
    p = FilterParams(weighting=WeightParams(overlap_detection=np.bool_(False)))
    assert p.weighting.overlap_detection is False
    p = FilterParams.from_dict({"weighting": {"part_weights": [1, 2, 3]}, "transition": {"velocity": 0}})
    assert p.weighting.part_weights == (1.0, 2.0, 3.0) and type(p.transition.velocity) is float
    assert FilterParams.from_dict(p.to_dict()) == p


# -- the fuzz: random dicts through from_dict give FilterParams or ValueError, never anything else

_VALID = {  # a few values each field can take, so that the fuzz builds real parameters too
    "form": ["dice", "thesis"],
    "overlap_detection": [True, False],
    "self_overlap_penalty": [0.0, 0.5, 3],
    "part_weights": [None, [1.0] * 18, list(range(1, 19))],
    "roi_margin": [0.0, 0.05, 1],
    "part_volumes": [True, False],
    "fill_holes": [0, 1, 5],
    "proposals": [True, False],
    "restart": [0.0, 0.5],
    "recovery_budget": [0, 1000],
    "coarse_layers": [0, 3],
    "coarse_factor": [2, 4],
    "coarse_limbs": [True, False],
    "scheme": ["global", "thesis", "hierarchical", "custom"],
    "partitions": [[], [["root"], ["hip_l", "knee_l.rx"]]],
    "recovery": [0.0, 0.65],
    "trunk_factor": [1.0, 2, 8 / 3],
    "particles": [2, 10, 100],
    "layers": [1, 7, 20],
    "survival": [0.5, 1e-6, 0.999],
    "resampling": ["multinomial", "systematic", "residual"],
    "diffusion": ["constant", "variance", "covariance"],
    "diffusion_scale": [0.5, 10.0],
    "decay": [0.8, 1.0],
    "elites": [0, 1, 5],
    "estimate": ["mean", "best"],
    "seed": [0, 12345, 2**63 - 1],
    "angular_speed": [3.0, 100.0],
    "root_angular_speed": [10.0, 0.1],
    "linear_speed": [1.5, 50.0],
    "wide_fraction": [0.0, 0.2],
    "wide_factor": [1.0, 3.0],
    "velocity": [0.0, 0.7, 1],
}
_atoms = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.integers(-10, 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["no", "yes", "true", "fast", "0.5", "1", "nan", "dice", "global", "root"]),
)
_values = st.recursive(
    _atoms,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=10,
)


@st.composite
def _group(draw, name):
    known = list(SCHEMA[name])
    name_or_junk = st.integers(0, 7).flatmap(lambda i: st.text(max_size=8) if i == 0 else st.sampled_from(known))
    keys = draw(st.lists(name_or_junk, max_size=len(known) + 1, unique=True))
    out = {}
    for k in keys:  # mostly a value the field can take, now and then anything at all
        valid = _VALID.get(k, [])
        out[k] = draw(st.sampled_from(valid) if valid and draw(st.integers(0, 5)) else _values)
    return out


@st.composite
def _params_dicts(draw):
    group_or_junk = st.integers(0, 7).flatmap(
        lambda i: st.text(max_size=8) if i == 0 else st.sampled_from(list(SCHEMA))
    )
    names = draw(st.lists(group_or_junk, max_size=5, unique=True))
    return {n: (draw(_group(n)) if n in SCHEMA and draw(st.integers(0, 9)) else draw(_values)) for n in names}


@settings(max_examples=600, deadline=None, derandomize=True, database=None)
@given(d=_params_dicts())
def test_fuzz_from_dict_gives_params_or_a_value_error(d):
    try:
        p = FilterParams.from_dict(d)
    except ValueError as exc:  # (the project loader turns it into a ProjectFileError naming the file)
        assert str(exc), "an error must say what is wrong"
        return
    assert isinstance(p, FilterParams)
    for group, klass in GROUPS.items():  # every field has the type of its default: "no" is no flag
        for k in SCHEMA[group]:
            got, default = getattr(getattr(p, group), k), getattr(klass(), k)
            assert type(got) is type(default) or (default is None and type(got) is tuple), (group, k, got)
    q = FilterParams.from_dict(p.to_dict())
    assert q == p and q.to_dict() == p.to_dict()
    assert FilterParams.from_dict(json.loads(json.dumps(p.to_dict(), allow_nan=False))) == p


@st.composite
def _valid_dicts(draw):
    return {g: {k: draw(st.sampled_from(_VALID[k])) for k in SCHEMA[g] if draw(st.booleans())} for g in SCHEMA}


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(d=_valid_dicts())
def test_fuzz_valid_values_round_trip(d):
    try:
        p = FilterParams.from_dict(d)
    except ValueError as exc:  # only the cross-field rules may refuse a mix of valid values
        assert "elites" in str(exc) or "custom partition scheme" in str(exc), exc
        return
    assert FilterParams.from_dict(p.to_dict()) == p
    for group, values in d.items():
        for k, v in values.items():
            got = getattr(getattr(p, group), k)
            if isinstance(v, list):
                assert list(map(lambda x: list(x) if isinstance(x, tuple) else x, got)) == v
            else:  # a number for a float field comes back a float
                real = type(SCHEMA[group][k]).__name__ == "_Real"
                assert got == v and type(got) is (float if real else type(v))
