"""Property: whatever a project file holds, loading it gives a consistent project or ProjectFileError.

Random JSON structures, a valid project with one to four of its values replaced, deleted or added,
and its text mutated (truncated, characters and tokens replaced). A project that loads saves and
loads again to the same content, and its files check without an exception.
"""

from __future__ import annotations

import copy
import json
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.errors import ProjectFileError
from core.project.file import FORMAT, VERSION, Project, load_project
from core.tracking.params import FilterParams, preset

FUZZ = settings(
    max_examples=200,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
)

VALID = {  # (format and version last: the mutations' first choices, which hypothesis favours, go elsewhere)
    "volumes": "scenes/walk",
    "model": "models/m.xml",
    "truth": "scenes/walk/truth.npz",
    "gold": {"0": [0.0, 0.1, 1.0], "12": [1.5, -2.0, 3.25]},
    "parameters": preset("wombat").to_dict(),
    "parameter_sets": {"fast": FilterParams().with_annealing(particles=30).to_dict()},
    "runs": [
        {
            "name": "run-001",
            "file": "runs/run-001.npz",
            "parameters": FilterParams().to_dict(),
            "created": "2024-01-01T00:00:00",
            "note": "",
            "status": "finished",
            "frames": [0, None],
        },
        {
            "name": "run-002",
            "file": "runs/run-002.npz",
            "parameters": {},
            "status": "running",
            "frames": [3, 9],
            "init": "truth",
            "adapt": "none",
        },
    ],
    "format": FORMAT,
    "version": VERSION,
}

#: Values that probe types, ranges and paths.
ODD = [
    None,
    True,
    False,
    0,
    -1,
    1.5,
    float("nan"),
    float("inf"),
    10**30,
    "",
    " ",
    "-1",
    "+1",
    "01",
    "\x00",
    "../outside/x.npz",
    "/abs/x",
    "a/b",
    "..",
    ".",
    "x" * 300,
    "\u0663",
    [],
    [None],
    [[]],
    {},
    {"": {}},
    {"0": []},
    {"-1": [0.0]},
    {"a": 1},
    [{"file": 5}],
    [{"name": "x", "file": 5}],
    [{"name": "x"}],
    ["run-001"],
    {"annealing": {"particles": "many"}},
    {"annealing": {"particles": 1}},
    {"annealing": []},
    {"weighting": {"form": 3}},
    {"partitioning": {"partitions": [[1, 2]]}},
    {"partitioning": {"partitions": 5}},
    {"transition": {"velocity": None}},
]

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=12)
    | st.sampled_from(ODD).map(copy.deepcopy),  # a copy: a later mutation must not change ODD itself
    lambda children: (
        st.lists(children, max_size=5)
        | st.dictionaries(
            st.text(max_size=8)
            | st.sampled_from(list(VALID) + ["name", "file", "status", "frames", "0", "-1", "annealing", "particles"]),
            children,
            max_size=5,
        )
    ),
    max_leaves=30,
)


def _paths(obj, prefix=()):
    """Every (container, key) in ``obj`` (dict keys and list indices), depth first."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.append(prefix + (k,))
            out += _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out.append(prefix + (i,))
            out += _paths(v, prefix + (i,))
    return out


@st.composite
def mutated_project(draw) -> dict:
    """The valid project with one to four values replaced, deleted, or keys added."""
    d = copy.deepcopy(VALID)
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(d)
        if not paths:
            break
        path = paths[draw(st.integers(0, len(paths) - 1))]
        parent = d
        for k in path[:-1]:
            parent = parent[k]
        op = draw(st.sampled_from(["replace", "replace", "odd", "odd", "delete", "add"]))
        if op == "replace":
            parent[path[-1]] = draw(json_values)
        elif op == "odd":
            parent[path[-1]] = copy.deepcopy(draw(st.sampled_from(ODD)))
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(max_size=6))] = draw(json_values)
        else:
            parent.append(draw(json_values))
    return d


TOKENS = [
    "0",
    "-1",
    "1e400",
    "NaN",
    "Infinity",
    "null",
    "true",
    '""',
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    '"',
    "\\",
    "\x00",
    "\u2028",
    "9" * 40,
]


@st.composite
def mutated_text(draw) -> bytes:
    """The valid project's JSON text with one to four character or token edits, or truncated."""
    text = json.dumps(VALID, indent=2)
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, max(len(text) - 1, 0)))
        op = draw(st.sampled_from(["truncate", "char", "token", "token", "delete"]))
        if op == "truncate":
            text = text[:i]
        elif op == "char":
            text = text[:i] + draw(st.characters()) + text[i + 1 :]
        elif op == "token":
            text = text[:i] + draw(st.sampled_from(TOKENS)) + text[i:]
        else:
            text = text[:i] + text[i + draw(st.integers(1, 40)) :]
    return text.encode(draw(st.sampled_from(["utf-8"] * 6 + ["latin-1", "utf-16"])), errors="replace")


def _loads_or_project_error(path, data: bytes) -> None:
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            proj = load_project(path)
        except ProjectFileError as exc:
            assert exc.path == str(path) and str(exc).startswith(f"{path}: ")
            return
    assert isinstance(proj, Project) and isinstance(proj.parameters, FilterParams)
    assert isinstance(proj.check(), list)
    before = json.loads(json.dumps(proj.to_dict()))
    proj.save()
    again = load_project(path)
    assert json.loads(json.dumps(again.to_dict())) == before
    for k, state in again.gold_states().items():
        assert k >= 0 and state.ndim == 1 and len(state) >= 1
    assert len({r["name"] for r in again.runs}) == len(again.runs)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def test_the_valid_project_loads(folder):
    path = folder / "valid.wombat.json"
    path.write_text(json.dumps(VALID))
    proj = load_project(path)
    assert sorted(proj.gold_states()) == [0, 12] and [r["name"] for r in proj.unfinished_runs()] == ["run-002"]


@FUZZ
@given(value=json_values)
def test_random_json(folder, value):
    _loads_or_project_error(folder / "random.wombat.json", json.dumps(value).encode())


@FUZZ
@given(value=json_values)
def test_random_json_with_the_right_header(folder, value):
    d = {"format": FORMAT, "version": VERSION, "volumes": "v"}
    if isinstance(value, dict):
        d.update(value)
    else:
        d["runs" if isinstance(value, list) else "gold"] = value
    _loads_or_project_error(folder / "header.wombat.json", json.dumps(d).encode())


@FUZZ
@given(d=mutated_project())
def test_mutated_values(folder, d):
    _loads_or_project_error(folder / "mutated.wombat.json", json.dumps(d).encode())


@FUZZ
@given(data=mutated_text())
def test_mutated_text(folder, data):
    _loads_or_project_error(folder / "text.wombat.json", data)
