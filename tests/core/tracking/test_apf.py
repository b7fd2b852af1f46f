"""The annealing search on toy problems: convergence, diagnostics, elites, inactive DOFs, reproducibility."""

import numpy as np
import pytest

from dataclasses import replace

from core.tracking.apf import DIAGNOSTICS, anneal, search_evaluations
from core.tracking.diffusion import STRATEGIES
from core.tracking.params import AnnealingParams
from core.tracking.resampling import RESAMPLERS
from core.tracking.search import SearchSpace

X_STAR = np.array([0.3, -0.2, 0.5, 0.1])
SIGMA = 0.2
LOWER, UPPER = -np.ones(4), np.ones(4)
CIRC = np.zeros(4, bool)


class Gauss:
    """``exp(-|x - x*|² / 2σ²)``, recording every set it weighs."""

    def __init__(self, centre=X_STAR, sigma=SIGMA, circular=CIRC):
        self.centre, self.sigma, self.circular = np.asarray(centre), sigma, np.asarray(circular)
        self.calls = []

    def __call__(self, X):
        self.calls.append(np.array(X, copy=True))
        d = X - self.centre
        d[:, self.circular] = (d[:, self.circular] + np.pi) % (2 * np.pi) - np.pi
        return np.exp(-np.sum(d * d, axis=1) / (2 * self.sigma**2))


def _run(params, seed=1, active=np.ones(4, bool), weigh=None, S0=None):
    weigh = Gauss() if weigh is None else weigh
    if S0 is None:
        S0 = np.random.default_rng(100).uniform(-1, 1, (params.particles, 4))
    r = anneal(weigh, S0, SearchSpace(LOWER, UPPER, CIRC, active), np.full(4, 0.3), params, np.random.default_rng(seed))
    return r, weigh


@pytest.mark.parametrize("estimate", ["mean", "best"])
@pytest.mark.parametrize("diffusion", STRATEGIES)
def test_converges_on_gaussian(estimate, diffusion):
    p = AnnealingParams(particles=200, layers=10, estimate=estimate, diffusion=diffusion, survival=0.5)
    r, _ = _run(p)
    assert np.linalg.norm(r.estimate - X_STAR) < 0.06, r.estimate
    assert np.linalg.norm(r.best - X_STAR) < 0.06
    assert r.weight > 0.95
    if estimate == "best":
        np.testing.assert_array_equal(r.estimate, r.best)
    else:
        np.testing.assert_allclose(r.estimate, r.pi @ r.particles)


@pytest.mark.parametrize("resampling", sorted(RESAMPLERS))
def test_every_resampler_converges(resampling):
    r, _ = _run(AnnealingParams(particles=100, layers=8, resampling=resampling))
    assert np.linalg.norm(r.estimate - X_STAR) < 0.08


def test_diagnostics():
    p = AnnealingParams(particles=200, layers=10, survival=0.3, elites=4)
    r, weigh = _run(p)
    d = r.diagnostics
    assert d.shape == (10, 7) and len(DIAGNOSTICS) == 7
    assert np.all(np.isfinite(d))
    best, mean, std, beta, alpha, evals, secs = d.T
    np.testing.assert_allclose(alpha, 0.3, atol=1e-3)  # achieved survival rate ≈ requested
    assert np.all(beta > 0)
    assert np.all(np.diff(best) >= 0), "elites carry the best particle: the best weight never decreases"
    assert np.all(mean <= best) and np.all(std >= 0)
    np.testing.assert_array_equal(evals, [200] + [196] * 9)  # elites are not weighed again
    assert np.all(secs >= 0)
    assert [len(c) for c in weigh.calls] == [200] + [196] * 9
    # the last layer's record is the returned set's
    assert best[-1] == r.weight == r.weights.max()
    assert mean[-1] == pytest.approx(r.weights.mean())
    assert r.particles.shape == (200, 4) and r.weights.shape == (200,) and r.pi.shape == (200,)
    assert r.pi.sum() == pytest.approx(1.0)


def test_elites_carried_unchanged():
    """Every particle of the last layer was weighed as it is (elites are copied, not moved), with that weight."""
    p = AnnealingParams(particles=50, layers=6, elites=5)
    r, weigh = _run(p)
    calls = list(weigh.calls)
    seen = np.concatenate(calls)
    w_seen = weigh(seen)
    for x, w in zip(r.particles, r.weights):
        k = np.flatnonzero(np.all(seen == x, axis=1))
        assert len(k) >= 1
        assert w == w_seen[k[0]]
    # the last set is the elites (weighed in an earlier layer) followed by the newly diffused particles
    np.testing.assert_array_equal(r.particles[5:], calls[-1])
    earlier = np.concatenate(calls[:-1])
    assert all(np.any(np.all(earlier == x, axis=1)) for x in r.particles[:5])


def test_without_elites_runs():
    r, weigh = _run(AnnealingParams(particles=100, layers=8, elites=0))
    assert [len(c) for c in weigh.calls] == [100] * 8
    assert np.linalg.norm(r.estimate - X_STAR) < 0.1


def test_inactive_dofs_never_change():
    active = np.array([True, False, True, False])
    S0 = np.random.default_rng(3).uniform(-1, 1, (60, 4))
    S0[:, 1], S0[:, 3] = 0.7, -0.4
    r, weigh = _run(AnnealingParams(particles=60, layers=6), active=active, S0=S0)
    for X in weigh.calls:
        assert np.all(X[:, 1] == 0.7) and np.all(X[:, 3] == -0.4)
    assert r.estimate[1] == pytest.approx(0.7) and r.estimate[3] == pytest.approx(-0.4)
    assert abs(r.estimate[0] - X_STAR[0]) < 0.1 and abs(r.estimate[2] - X_STAR[2]) < 0.1


def test_stays_within_limits():
    far = Gauss(centre=np.array([1.5, 0.0, 0.0, 0.0]))  # optimum outside the box
    r, weigh = _run(AnnealingParams(particles=80, layers=6), weigh=far)
    for X in weigh.calls[1:]:
        assert np.all(X >= LOWER) and np.all(X <= UPPER)
    assert r.estimate[0] > 0.8


def test_circular_dof_across_the_seam():
    circ = np.array([True, False])
    target = np.array([3.1, 0.0])
    weigh = Gauss(centre=target, sigma=0.2, circular=circ)
    S0 = np.column_stack([np.random.default_rng(4).uniform(-np.pi, np.pi, 200), np.zeros(200)])
    p = AnnealingParams(particles=200, layers=10)
    r = anneal(weigh, S0, SearchSpace([-np.pi, -1.0], [np.pi, 1.0], circ), [0.3, 0.3], p, np.random.default_rng(0))
    d = (r.estimate[0] - 3.1 + np.pi) % (2 * np.pi) - np.pi
    assert abs(d) < 0.06 and -np.pi <= r.estimate[0] < np.pi
    for X in weigh.calls:
        assert np.all(X[:, 0] >= -np.pi) and np.all(X[:, 0] < np.pi)


@pytest.mark.parametrize("diffusion", STRATEGIES)
def test_same_seed_bit_for_bit(diffusion):
    p = AnnealingParams(particles=60, layers=5, diffusion=diffusion)
    a, _ = _run(p, seed=7)
    b, _ = _run(p, seed=7)
    for k in ("estimate", "best", "particles", "weights", "pi"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    np.testing.assert_array_equal(a.diagnostics[:, :6], b.diagnostics[:, :6])  # not the seconds
    c, _ = _run(p, seed=8)
    assert not np.array_equal(a.particles, c.particles)


def test_one_layer_only_weighs():
    S0 = np.random.default_rng(5).uniform(-1, 1, (30, 4))
    r, weigh = _run(AnnealingParams(particles=30, layers=1, elites=0, estimate="best"), S0=S0)
    assert len(weigh.calls) == 1 and r.diagnostics.shape == (1, 7)
    np.testing.assert_array_equal(r.particles, S0)
    np.testing.assert_array_equal(r.best, S0[np.argmax(weigh(S0))])


def test_coarse_layers_weigh_coarse_then_fine_with_the_elites_weighed_again():
    p = AnnealingParams(particles=30, layers=6, elites=4, coarse_layers=2)
    fine, coarse = Gauss(), Gauss(sigma=0.4)  # the coarse weighing is another scale
    S0 = np.random.default_rng(100).uniform(-1, 1, (30, 4))
    r = anneal(fine, S0, SearchSpace(LOWER, UPPER, CIRC), np.full(4, 0.3), p, np.random.default_rng(1), coarse=coarse)
    assert [len(X) for X in coarse.calls] == [30, 26]  # layers 0 and 1
    assert [len(X) for X in fine.calls] == [30, 26, 26, 26]  # the switch weighs the elites again
    seen = np.vstack(coarse.calls)  # the elites weighed again are particles the coarse layers weighed
    assert all((seen == e).all(axis=1).any() for e in fine.calls[0][:4])
    assert r.diagnostics[:, DIAGNOSTICS.index("evaluations")].tolist() == [30, 26, 30, 26, 26, 26]
    assert r.weight == pytest.approx(float(Gauss()(r.best[None])[0]))  # the result is weighed fine
    assert np.linalg.norm(r.estimate - X_STAR) < 0.3  # from particles spread over [-1, 1]^4
    # without a coarse weighing, coarse_layers changes nothing
    a, _ = _run(p)
    b, _ = _run(AnnealingParams(particles=30, layers=6, elites=4))
    np.testing.assert_array_equal(a.estimate, b.estimate)


def test_coarse_layers_leave_the_last_layer_fine():
    p = AnnealingParams(particles=10, layers=3, elites=2, coarse_layers=50)
    fine, coarse = Gauss(), Gauss()
    S0 = np.random.default_rng(100).uniform(-1, 1, (10, 4))
    anneal(fine, S0, SearchSpace(LOWER, UPPER, CIRC), np.full(4, 0.3), p, np.random.default_rng(1), coarse=coarse)
    assert [len(X) for X in coarse.calls] == [10, 8] and [len(X) for X in fine.calls] == [10]
    assert search_evaluations(p, coarse=True) == 10 + 2 * 8 + 2
    assert search_evaluations(p) == search_evaluations(replace(p, coarse_layers=0), coarse=True) == 26
