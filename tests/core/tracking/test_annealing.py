"""The survival diagnostic and the choice of β (log domain, thesis eq. 4.7–4.10)."""

import numpy as np
import pytest

from core.tracking.annealing import TINY, choose_beta, log_weights, normalised, survival


def _distributions():
    rng = np.random.default_rng(42)
    N = 200
    return {
        "uniform": rng.random(N),
        "exponential": np.exp(-rng.exponential(5.0, N)),
        "gaussian peak": np.exp(-5.0 * rng.normal(size=N) ** 2),
        "tiny": 10.0 ** (-200.0 - 50.0 * rng.random(N)),  # 1e-250 .. 1e-200: underflow in the linear domain
        "dice-like": 0.6 + 0.2 * rng.random(N),  # a narrow band, as the weighting function gives
        "small set": rng.random(5) + 0.1,
    }


def test_survival_at_zero_is_one():
    for w in _distributions().values():
        assert survival(log_weights(w), 0.0) == pytest.approx(1.0, abs=1e-12)


def test_survival_decreasing_in_beta():
    betas = np.geomspace(1e-3, 1e4, 60)
    for name, w in _distributions().items():
        s = np.array([survival(log_weights(w), b) for b in betas])
        assert np.all(np.isfinite(s)), name
        assert np.all(np.diff(s) <= 1e-12), name
        assert s[0] <= 1.0 + 1e-12 and s[-1] >= 1.0 / len(w) - 1e-12, name


def test_survival_formula():
    w = np.array([0.1, 0.2, 0.3, 0.4])
    p = w**2 / np.sum(w**2)
    assert survival(np.log(w), 2.0) == pytest.approx(1.0 / np.sum(p * p) / 4, rel=1e-12)
    np.testing.assert_allclose(normalised(np.log(w), 2.0), p, rtol=1e-12)


@pytest.mark.parametrize("alpha", [0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99])
def test_choose_beta_hits_alpha(alpha):
    for name, w in _distributions().items():
        lw = log_weights(w)
        beta = choose_beta(lw, alpha)
        assert np.isfinite(beta) and beta > 0, name
        s = survival(lw, beta)
        if alpha <= 1.0 / len(w):  # below what any beta reaches (one survivor): the largest beta
            assert beta == pytest.approx(1e6) and s == pytest.approx(1.0 / len(w), abs=1e-6), name
            continue
        assert abs(s - alpha) < 1e-3, (name, beta, s)


def test_tiny_weights_no_underflow():
    w = 10.0 ** (-200.0 - 50.0 * np.random.default_rng(1).random(100))
    lw = log_weights(w)
    assert np.all(np.isfinite(lw))
    beta = choose_beta(lw, 0.5)
    p = normalised(lw, beta)
    assert np.all(np.isfinite(p)) and p.sum() == pytest.approx(1.0)
    assert survival(lw, beta) == pytest.approx(0.5, abs=1e-3)
    # the same distribution scaled by 1e200 gives the same beta (only ratios matter)
    assert choose_beta(lw + np.log(1e200), 0.5) == pytest.approx(beta, rel=1e-9)


def test_zero_weights_are_floored():
    lw = log_weights([0.0, 0.5, 1.0])
    assert lw[0] == pytest.approx(np.log(TINY))
    assert np.all(np.isfinite(lw))
    assert np.isfinite(choose_beta(lw, 0.5))


def test_equal_weights_return_beta_max():
    assert choose_beta(np.full(10, np.log(0.3)), 0.5) == 1e6
    assert choose_beta(np.full(10, np.log(0.3)), 0.5, beta_max=50.0) == 50.0
    assert choose_beta([np.log(0.3)], 0.5) == 1e6  # a single particle


def test_unreachable_alpha_returns_beta_max():
    # half the particles tie at the top: survival never drops below 0.5
    w = np.r_[np.ones(10), 0.5 * np.ones(10)]
    assert choose_beta(log_weights(w), 0.2) == pytest.approx(1e6)


@pytest.mark.parametrize("alpha", [0.0, 1.0, -0.1, 1.5, np.nan])
def test_alpha_outside_open_interval_raises(alpha):
    with pytest.raises(ValueError, match="alpha"):
        choose_beta(np.log([0.1, 0.5, 0.9]), alpha)


def test_beta_rules():
    from core.tracking.annealing import BETA_RULES

    assert tuple(BETA_RULES) == ("survival",) and BETA_RULES["survival"] is choose_beta
    with pytest.raises(ValueError, match="unknown β rule 'linear'; use one of survival"):
        BETA_RULES["linear"]


def _choose_beta_by_scan(logw, alpha, beta_max=1e6):
    """The search as two full scans of 64 values of log β (what the bisections must find)."""
    logw = np.asarray(logw, dtype=float)
    lo, hi = np.log(1e-3), np.log(beta_max)
    for _ in range(2):
        grid = np.linspace(lo, hi, 64)
        s = np.array([survival(logw, b) for b in np.exp(grid)])
        above = np.flatnonzero(s > alpha)
        if len(above) == 0:
            return float(np.exp(grid[0]))
        i = above[-1]
        if i == len(grid) - 1:
            return float(np.exp(grid[-1]))
        lo, hi = grid[i], grid[i + 1]
    s_lo, s_hi = survival(logw, np.exp(lo)), survival(logw, np.exp(hi))
    f = 0.0 if s_lo == s_hi else (s_lo - alpha) / (s_lo - s_hi)
    return float(np.exp(lo + f * (hi - lo)))


@pytest.mark.parametrize("alpha", [0.05, 0.2, 0.5, 0.8, 0.95])
def test_choose_beta_bisection_finds_what_a_scan_finds(alpha):
    for name, w in _distributions().items():
        lw = log_weights(w)
        assert choose_beta(lw, alpha) == pytest.approx(_choose_beta_by_scan(lw, alpha), rel=1e-12), name


def test_survival_kernel_matches_numpy():
    from core.tracking.annealing import survival_numpy

    for name, w in _distributions().items():
        for b in (0.0, 0.5, 7.0, 300.0):
            assert survival(log_weights(w), b) == pytest.approx(survival_numpy(log_weights(w), b), rel=1e-12), name
