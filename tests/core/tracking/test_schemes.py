"""Partition schemes as objects: the registry, the trunk's longer annealing, and their partitions."""

import numpy as np
import pytest

from core.model.default import default_body
from core.tracking.params import SCHEMES as SCHEME_NAMES
from core.tracking.params import AnnealingParams, PartitionParams
from core.tracking.schemes import (
    SCHEMES,
    CustomScheme,
    GlobalScheme,
    HierarchicalScheme,
    Partition,
    ThesisScheme,
    scheme_of,
)


@pytest.fixture(scope="module")
def body():
    return default_body()


def test_every_scheme_of_the_parameters_is_registered():
    assert tuple(SCHEMES) == SCHEME_NAMES
    with pytest.raises(
        ValueError, match="unknown partition scheme 'spiral'; use one of global, thesis, hierarchical, custom"
    ):
        SCHEMES["spiral"]


def test_scheme_of_the_parameters():
    assert scheme_of(PartitionParams(scheme="hierarchical", trunk_factor=2.0)) == HierarchicalScheme(2.0)
    assert scheme_of(PartitionParams()) == GlobalScheme(1.0)
    custom = scheme_of(PartitionParams(scheme="custom", partitions=(("root",), ("hip_l",))))
    assert custom == CustomScheme(1.0, (("root",), ("hip_l",)))


@pytest.mark.parametrize(
    "scheme, n", [(ThesisScheme(2.0), 2), (HierarchicalScheme(2.0), 6), (CustomScheme(2.0, (("hip_l",), ("root",))), 3)]
)
def test_the_trunk_anneals_longer(body, scheme, n):
    """The first partition holding the root's DOFs gets the trunk factor, the others none."""
    parts = scheme.partitions(body)
    assert len(parts) == n
    root = body.dof_segment == 0
    trunk = next(k for k, p in enumerate(parts) if p.dofs[root].any())
    assert [p.layer_factor for p in parts] == [2.0 if k == trunk else 1.0 for k in range(n)]
    assert np.all(np.sum([p.dofs for p in parts], axis=0) == 1)


def test_a_global_search_has_no_trunk(body):
    (p,) = GlobalScheme(3.0).partitions(body)
    assert p.layer_factor == 1.0 and p.parts is None and p.dofs.all()


@pytest.mark.parametrize("factor, layers", [(1.0, 7), (2.0, 14), (8 / 3, 19), (0.05, 1), (0.5, 4)])
def test_partition_annealing(factor, layers):
    a = AnnealingParams(layers=7)
    got = Partition("p", np.ones(2, bool), None, factor).annealing(a)
    assert got.layers == layers and got.particles == a.particles
    if factor == 1.0:
        assert got is a
