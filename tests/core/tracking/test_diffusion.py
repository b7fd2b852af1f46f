"""Diffusion strategies, weighted statistics on circular DOFs, limits."""

import numpy as np
import pytest

from core.tracking.diffusion import DIFFUSIONS, STRATEGIES, Spread, deviations, weighted_covariance, weighted_mean
from core.tracking.search import respect_limits


def diffuse(strategy, rng, M, S, pi, circular, base, layer, scale=0.5, decay=0.8, floor=None):
    """One strategy's noise, by name."""
    return DIFFUSIONS[strategy](
        S, pi, M, layer, Spread(np.asarray(base, float), np.asarray(circular, bool), scale, decay, floor), rng
    )


def _set(rng, N=400, D=3):
    S = rng.normal(size=(N, D)) @ np.array([[0.3, 0.0, 0.0], [0.1, 0.2, 0.0], [0.0, -0.05, 0.1]])[:D, :D]
    pi = rng.random(N)
    return S, pi / pi.sum()


def test_weighted_mean_plain():
    S = np.array([[0.0, 1.0], [2.0, 3.0]])
    np.testing.assert_allclose(weighted_mean(S, [0.25, 0.75], [False, False]), [1.5, 2.5])


def test_weighted_mean_circular_wraps():
    S = np.radians([[179.0, 179.0], [-179.0, -179.0]])
    m = weighted_mean(S, [0.5, 0.5], [True, False])
    assert abs(abs(m[0]) - np.pi) < 1e-9, "mean direction of 179° and -179° is ±180°"
    assert m[1] == pytest.approx(0.0, abs=1e-12), "a non-circular DOF averages plainly"
    # weighted: closer to the heavier one, the short way round
    m = weighted_mean(np.radians([[170.0], [-170.0]]), [0.75, 0.25], [True])
    assert 170.0 < np.degrees(m[0]) < 180.0


def test_deviations_short_way_round():
    d = deviations(np.radians([[179.0, 179.0]]), np.radians([-179.0, -179.0]), [True, False])
    np.testing.assert_allclose(np.degrees(d[0]), [-2.0, 358.0], atol=1e-9)


def test_weighted_covariance_matches_numpy():
    rng = np.random.default_rng(0)
    S, pi = _set(rng)
    C = weighted_covariance(S, pi, np.zeros(3, bool))
    np.testing.assert_allclose(C, np.cov(S.T, aweights=pi, bias=True), rtol=1e-10, atol=1e-14)


def test_weighted_covariance_circular_across_the_seam():
    rng = np.random.default_rng(1)
    a = np.pi + rng.normal(0.0, 0.05, 500)  # around ±180°
    S = ((a + np.pi) % (2 * np.pi) - np.pi)[:, None]
    pi = np.full(500, 1 / 500)
    C = weighted_covariance(S, pi, [True])
    assert C[0, 0] == pytest.approx(np.var(a), rel=1e-3), "the spread of the unwrapped angles, not that of ±π"
    assert weighted_covariance(S, pi, [False])[0, 0] > 1.0


def test_constant_spread():
    rng = np.random.default_rng(2)
    base = np.array([0.1, 0.02, 0.5])
    for layer in (0, 3):
        n = diffuse("constant", rng, 20000, None, None, np.zeros(3, bool), base, layer, decay=0.7)
        assert n.shape == (20000, 3)
        np.testing.assert_allclose(n.std(axis=0), base * 0.7**layer, rtol=0.03)
        np.testing.assert_allclose(n.mean(axis=0), 0.0, atol=0.03 * base.max())


def test_constant_floor():
    rng = np.random.default_rng(3)
    base = np.array([0.1, 0.1])
    n = diffuse("constant", rng, 20000, None, None, [False, False], base, 50, decay=0.5, floor=[0.01, 0.0])
    assert n[:, 0].std() == pytest.approx(0.01, rel=0.03)
    assert n[:, 1].std() == pytest.approx(0.1 * 0.5**50, rel=0.03)


def test_variance_spread():
    rng = np.random.default_rng(4)
    S, pi = _set(rng)
    circ = np.zeros(3, bool)
    want = 0.7 * np.sqrt(np.diag(weighted_covariance(S, pi, circ)))
    n = diffuse("variance", rng, 20000, S, pi, circ, np.full(3, 1.0), 0, scale=0.7, floor=np.zeros(3))
    np.testing.assert_allclose(n.std(axis=0), want, rtol=0.03)
    assert abs(np.corrcoef(n.T)[0, 1]) < 0.05, "variance noise is uncorrelated"


def test_variance_floor_keeps_collapsed_set_moving():
    rng = np.random.default_rng(5)
    S = np.zeros((10, 2))
    pi = np.full(10, 0.1)
    n = diffuse("variance", rng, 20000, S, pi, [False, False], np.array([0.2, 0.4]), 0)
    np.testing.assert_allclose(n.std(axis=0), 1e-3 * np.array([0.2, 0.4]), rtol=0.03)


def test_covariance_spread():
    rng = np.random.default_rng(6)
    S, pi = _set(rng)
    circ = np.zeros(3, bool)
    floor = np.array([0.01, 0.02, 0.0])
    want = 0.5**2 * weighted_covariance(S, pi, circ) + np.diag(floor**2)
    n = diffuse("covariance", rng, 50000, S, pi, circ, np.ones(3), 0, scale=0.5, floor=floor)
    got = np.cov(n.T)
    np.testing.assert_allclose(got, want, atol=0.04 * np.abs(want).max())
    assert got[1, 0] > 0.5 * want[1, 0] > 0, "covariance noise keeps the correlation"


def test_covariance_of_a_partition_keeps_the_correlation_of_the_dofs_it_moves():
    rng = np.random.default_rng(9)
    S3, pi = _set(rng)
    S = np.zeros((len(S3), 5))
    S[:, [0, 2, 4]] = S3
    S[:, [1, 3]] = [0.4, -1.2]  # the DOFs this search holds: one value for every particle
    base = np.array([1.0, 0.0, 1.0, 0.0, 1.0])
    floor = 1e-3 * base
    n = diffuse("covariance", rng, 50000, S, pi, np.zeros(5, bool), base, 0, scale=0.5, floor=floor)
    assert np.all(n[:, [1, 3]] == 0.0), "the held DOFs get no noise"
    want = 0.5**2 * weighted_covariance(S3, pi, np.zeros(3, bool)) + np.diag(floor[[0, 2, 4]] ** 2)
    got = np.cov(n[:, [0, 2, 4]].T)
    np.testing.assert_allclose(got, want, atol=0.04 * np.abs(want).max())
    assert got[1, 0] > 0.5 * want[1, 0] > 0, "not the diagonal: the moving DOFs stay correlated"


def test_covariance_degenerate_falls_back():
    rng = np.random.default_rng(7)
    S = np.zeros((5, 2))
    n = diffuse("covariance", rng, 1000, S, np.full(5, 0.2), [False, False], np.array([0.1, 0.1]), 0, floor=np.zeros(2))
    assert np.all(np.isfinite(n))
    assert np.all(n == 0.0), "no spread and no floor: no noise"


def test_same_seed_same_noise():
    S, pi = _set(np.random.default_rng(0))
    for strategy in STRATEGIES:
        a = diffuse(strategy, np.random.default_rng(8), 50, S, pi, np.zeros(3, bool), np.ones(3), 1)
        b = diffuse(strategy, np.random.default_rng(8), 50, S, pi, np.zeros(3, bool), np.ones(3), 1)
        np.testing.assert_array_equal(a, b)


def test_unknown_strategy():
    with pytest.raises(
        ValueError, match="unknown diffusion strategy 'wiggle'; use one of constant, variance, covariance"
    ):
        diffuse("wiggle", np.random.default_rng(0), 5, np.zeros((2, 1)), [0.5, 0.5], [False], [1.0], 0)


def test_registry():
    assert STRATEGIES == tuple(DIFFUSIONS) == ("constant", "variance", "covariance")
    assert "wiggle" not in DIFFUSIONS and DIFFUSIONS.get("wiggle") is None
    with pytest.raises(KeyError):  # a KeyError too: a mapping lookup
        DIFFUSIONS["wiggle"]


def test_respect_limits_reflects_and_wraps():
    lower = np.array([-1.0, 0.0, -np.pi])
    upper = np.array([1.0, 0.5, np.pi])
    circ = np.array([False, False, True])
    S = np.array(
        [
            [1.2, 0.1, 0.0],  # 0.2 over the top -> 0.8
            [-1.5, -0.1, 3.5],  # 0.5 under -> -0.5;  -0.1 under 0 -> 0.1;  3.5 wraps to 3.5 - 2π
            [0.3, 1.4, -4.0],  # reflected past the other side (0.5 - 0.9 = -0.4) -> clipped to 0; -4 wraps
            [5.0, 0.25, np.pi],  # far beyond: reflect -3 -> clipped to -1;  π wraps to -π
        ]
    )
    out = respect_limits(S, lower, upper, circ)
    np.testing.assert_allclose(out[:, 0], [0.8, -0.5, 0.3, -1.0])
    np.testing.assert_allclose(out[:, 1], [0.1, 0.1, 0.0, 0.25])
    np.testing.assert_allclose(out[:, 2], [0.0, 3.5 - 2 * np.pi, -4.0 + 2 * np.pi, -np.pi])
    assert np.all(out[:, :2] >= lower[:2]) and np.all(out[:, :2] <= upper[:2])
    assert np.all(out[:, 2] >= -np.pi) and np.all(out[:, 2] < np.pi)
    np.testing.assert_array_equal(S[0], [1.2, 0.1, 0.0]), "the input is not changed"


def test_respect_limits_keeps_inside_points():
    rng = np.random.default_rng(9)
    S = rng.uniform(-0.9, 0.9, (100, 3))
    np.testing.assert_array_equal(respect_limits(S, -np.ones(3), np.ones(3), np.zeros(3, bool)), S)


def test_respect_limits_kernel_matches_numpy_bit_for_bit():
    from core.tracking.search import respect_limits_numpy

    rng = np.random.default_rng(10)
    lower = rng.uniform(-2.0, 0.0, 7)
    upper = lower + rng.uniform(0.1, 3.0, 7)
    circ = np.array([False, True, False, False, True, False, False])
    S = rng.normal(0.0, 4.0, (500, 7))
    S[3, 2] = np.nan
    S[4, :] = [lower[0], np.pi, upper[2], -np.pi, 7 * np.pi, 1e9, -1e9]
    got = respect_limits(S, lower, upper, circ)
    want = respect_limits_numpy(S, lower, upper, circ)
    np.testing.assert_array_equal(got, want)
    assert got.tobytes() == want.tobytes(), "bit for bit, signed zeros and NaNs included"
