"""Resampling schemes: indices in range, unbiased counts, residual's deterministic copies, variance, bad input."""

import numpy as np
import pytest

from core.tracking.resampling import RESAMPLERS, multinomial, residual, systematic

W = np.array([0.05, 0.3, 0.0, 0.15, 0.42, 0.08])


def _counts(scheme, W, M, seeds):
    return np.stack([np.bincount(scheme(W, M, np.random.default_rng(s)), minlength=len(W)) for s in seeds])


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_indices_in_range_and_count(name):
    scheme = RESAMPLERS[name]
    rng = np.random.default_rng(0)
    for M in (1, 2, 7, 50):
        idx = scheme(W, M, rng)
        assert idx.shape == (M,)
        assert np.issubdtype(idx.dtype, np.integer)
        assert idx.min() >= 0 and idx.max() < len(W)
        assert not np.any(idx == 2), "a particle of weight 0 is never drawn"


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_unnormalised_weights_are_normalised(name):
    scheme = RESAMPLERS[name]
    a = scheme(W * 37.0, 40, np.random.default_rng(5))
    b = scheme(W, 40, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_counts_unbiased(name):
    M, R = 20, 2000
    c = _counts(RESAMPLERS[name], W, M, range(R))
    assert np.all(c.sum(axis=1) == M)
    mean = c.mean(axis=0)
    # standard error of a mean count is at most sqrt(M W (1-W) / R) (multinomial; the others less)
    se = np.sqrt(M * W * (1 - W) / R)
    assert np.all(np.abs(mean - M * W) <= 5 * se + 1e-12), (mean, M * W)


def test_residual_keeps_floor_copies():
    M = 20
    floor = np.floor(M * W).astype(int)
    for s in range(50):
        c = np.bincount(residual(W, M, np.random.default_rng(s)), minlength=len(W))
        assert np.all(c >= floor)
        assert c.sum() == M
    # the deterministic part comes first, in order
    idx = residual(W, M, np.random.default_rng(0))
    np.testing.assert_array_equal(idx[: floor.sum()], np.repeat(np.arange(len(W)), floor))


def test_residual_exact_multiples_need_no_randomness():
    W2 = np.array([0.25, 0.5, 0.25])
    for s in range(5):
        np.testing.assert_array_equal(np.sort(residual(W2, 8, np.random.default_rng(s))), [0, 0, 1, 1, 1, 1, 2, 2])


def test_systematic_counts_within_one_of_expectation():
    M = 20
    c = _counts(systematic, W, M, range(200))
    assert np.all(np.abs(c - M * W) < 1 + 1e-9)


def test_systematic_and_residual_vary_less_than_multinomial():
    M, R = 20, 1000
    var = {n: _counts(RESAMPLERS[n], W, M, range(R)).var(axis=0).sum() for n in RESAMPLERS}
    assert var["systematic"] < 0.5 * var["multinomial"]
    assert var["residual"] < var["multinomial"]


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_same_seed_same_indices(name):
    scheme = RESAMPLERS[name]
    np.testing.assert_array_equal(scheme(W, 33, np.random.default_rng(9)), scheme(W, 33, np.random.default_rng(9)))


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
@pytest.mark.parametrize(
    "bad, M, match",
    [
        ([0.5, -0.1, 0.6], 5, "non-negative"),
        ([0.0, 0.0], 5, "zero"),
        ([], 5, "non-empty"),
        ([0.5, np.nan], 5, "non-negative"),
        ([0.5, np.inf], 5, "non-negative"),
        ([[0.5, 0.5]], 5, "1-D"),
        ([0.5, 0.5], 0, "at least one"),
        ([0.5, 0.5], -3, "at least one"),
    ],
)
def test_bad_weights_raise(name, bad, M, match):
    with pytest.raises(ValueError, match=match):
        RESAMPLERS[name](bad, M, np.random.default_rng(0))


def test_single_particle():
    for scheme in (multinomial, systematic, residual):
        np.testing.assert_array_equal(scheme([3.0], 4, np.random.default_rng(0)), [0, 0, 0, 0])


def test_unknown_scheme_lists_the_known_ones():
    assert tuple(RESAMPLERS) == ("multinomial", "systematic", "residual")
    with pytest.raises(
        ValueError, match="unknown resampling scheme 'stratified'; use one of multinomial, systematic, residual"
    ):
        RESAMPLERS["stratified"]
    assert "stratified" not in RESAMPLERS
