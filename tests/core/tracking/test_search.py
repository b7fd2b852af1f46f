"""The search space: bounds, circular flags and active DOFs in one value; the same numbers as the body's."""

import numpy as np
import pytest

from core.model.default import default_body
from core.tracking.search import SearchSpace


@pytest.fixture(scope="module")
def body():
    return default_body()


def test_the_body_and_its_space_agree_bit_for_bit(body):
    space = SearchSpace(body.lower, body.upper, body.circular)
    rng = np.random.default_rng(0)
    a = body.rest_state() + rng.normal(0.0, 2.0, (50, body.n_dofs))
    b = body.rest_state() + rng.normal(0.0, 2.0, (50, body.n_dofs))
    np.testing.assert_array_equal(space.wrap(a), body.wrap(a))
    np.testing.assert_array_equal(space.clip(a), body.clip(a))
    np.testing.assert_array_equal(space.difference(a, b), body.difference(a, b))
    np.testing.assert_array_equal(
        space.random(np.random.default_rng(3), 20), body.random_states(np.random.default_rng(3), 20)
    )
    assert space.active.all() and space.n_dofs == body.n_dofs


def test_only_restricts_the_active_dofs():
    space = SearchSpace([-1.0, -1.0], [1.0, 1.0], [False, True])
    part = space.only([True, False])
    assert part.active.tolist() == [True, False] and space.active.tolist() == [True, True]
    assert part.lower is space.lower and part.circular is space.circular


def test_limit_reflects_and_wraps():
    space = SearchSpace([-1.0, -np.pi], [1.0, np.pi], [False, True])
    out = space.limit(np.array([[1.2, 3.5], [-1.5, -4.0]]))
    np.testing.assert_allclose(out, [[0.8, 3.5 - 2 * np.pi], [-0.5, -4.0 + 2 * np.pi]])


def test_shapes_must_agree():
    with pytest.raises(ValueError, match="one length"):
        SearchSpace([0.0, 0.0], [1.0], [False, False])
    with pytest.raises(ValueError, match="one length"):
        SearchSpace([0.0], [1.0], [False], active=[True, True])
