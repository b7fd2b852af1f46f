"""The annealed particle filter's search within one frame (thesis 4.4.2, algorithm 2).

:func:`anneal` knows nothing about bodies: it moves ``(N, D)`` particles
through ``M`` layers against any ``weigh(states) -> (N,)`` function within a
:class:`~core.tracking.search.SearchSpace`, perturbing only its active DOFs
(one partition). Per layer it weighs, picks β for the survival rate α
(:data:`~core.tracking.annealing.BETA_RULES`), records the diagnostics,
carries the elites over unchanged (thesis 5.1.3; their weights are reused,
not recomputed), resamples the rest (:data:`~core.tracking.resampling.RESAMPLERS`)
and diffuses them (:data:`~core.tracking.diffusion.DIFFUSIONS`).

Coarse to fine (``params.coarse_layers``): given a second, cheaper ``coarse``
weighing (the model and the voxels at a coarser voxel size), the first layers
weigh with it and the rest with ``weigh``; at the switch the elites are
weighed again, so β and the survivors are always picked among weights of one
scale.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from core.tracking.annealing import BETA_RULES, log_weights, normalised, survival
from core.tracking.diffusion import DIFFUSIONS, Spread, weighted_mean
from core.tracking.params import AnnealingParams
from core.tracking.resampling import RESAMPLERS
from core.tracking.search import SearchSpace

#: the per-layer diagnostics, in column order
DIAGNOSTICS = ("best", "mean", "std", "beta", "alpha", "evaluations", "seconds")


@dataclass(frozen=True)
class SearchResult:
    """Outcome of one annealing search.

    Attributes
    ----------
    estimate : (D,) ndarray
    weight : float
        The weight of the best particle of the last layer.
    best : (D,) ndarray
        That particle.
    particles, weights, pi : the last layer's set, raw weights and normalised π.
    diagnostics : (M, 7) ndarray
        Per layer: best, mean and std of the raw weights, β, achieved survival
        rate, evaluations, seconds (columns :data:`DIAGNOSTICS`).
    """

    estimate: np.ndarray
    weight: float
    best: np.ndarray
    particles: np.ndarray
    weights: np.ndarray
    pi: np.ndarray
    diagnostics: np.ndarray


def anneal(
    weigh: Callable[[np.ndarray], np.ndarray],
    particles,
    space: SearchSpace,
    sigma,
    params: AnnealingParams,
    rng: np.random.Generator,
    beta_rule: str = "survival",
    coarse: Callable[[np.ndarray], np.ndarray] | None = None,
) -> SearchResult:
    """Run ``params.layers`` annealing layers from an initial set ``particles (N, D)``.

    ``sigma (D,)`` is the first layer's spread (constant strategy) and the
    floor's scale; only ``space.active`` DOFs move. Circular DOFs wrap, the
    others are reflected into their limits. ``coarse``: the weighing of the
    first :func:`coarse_layers` layers (none: every layer weighs with ``weigh``).
    """
    S = np.array(particles, dtype=float)
    N, D = S.shape
    active = space.active
    base = np.where(active, np.asarray(sigma, dtype=float), 0.0)
    spread = Spread(base, space.circular, params.diffusion_scale, params.decay, np.where(active, 1e-3 * base, 0.0))
    choose_beta, resample, diffuse = BETA_RULES[beta_rule], RESAMPLERS[params.resampling], DIFFUSIONS[params.diffusion]
    t0 = time.perf_counter()
    n_coarse = coarse_layers(params) if coarse is not None else 0
    w = np.asarray((coarse if n_coarse else weigh)(S), dtype=float)
    evals = N
    diags = []
    n_elite = min(params.elites, N - 1)
    for layer in range(params.layers):
        logw = log_weights(w)
        beta = choose_beta(logw, params.survival)
        pi = normalised(logw, beta)
        diags.append((w.max(), w.mean(), w.std(), beta, survival(logw, beta), evals, time.perf_counter() - t0))
        if layer == params.layers - 1:
            break
        t0 = time.perf_counter()
        elite = np.argsort(-w, kind="stable")[:n_elite]
        idx = resample(pi, N - n_elite, rng)
        noise = diffuse(S, pi, N - n_elite, layer, spread, rng)
        noise[:, ~active] = 0.0
        new = space.limit(S[idx] + noise)
        S = np.concatenate([S[elite], new])
        if n_coarse and layer + 1 == n_coarse:  # the switch to full resolution: the elites weighed again
            w = np.asarray(weigh(S), dtype=float)
            evals = N
        else:
            w = np.concatenate([w[elite], np.asarray((coarse if layer + 1 < n_coarse else weigh)(new), dtype=float)])
            evals = N - n_elite
    k = int(np.argmax(w))
    estimate = weighted_mean(S, pi, space.circular) if params.estimate == "mean" else S[k].copy()
    estimate = space.limit(estimate[None])[0]
    return SearchResult(estimate, float(w[k]), S[k].copy(), S, w, pi, np.array(diags, dtype=float))


def coarse_layers(params: AnnealingParams) -> int:
    """How many early layers of a search under ``params`` weigh coarse: ``coarse_layers``, at most all but
    the last (the estimate and its weight are always at full resolution)."""
    return min(params.coarse_layers, params.layers - 1)


def coarse_factor(params: AnnealingParams, moves_root: bool) -> int | None:
    """The voxel factor of a search's coarse weighing under ``params``, ``None`` where it weighs fine
    throughout: coarse layers on and more than one layer, and the search moves the root (the trunk's, a
    global one) or ``coarse_limbs`` is on."""
    if params.coarse_layers <= 0 or params.layers <= 1 or not (moves_root or params.coarse_limbs):
        return None
    return params.coarse_factor


def search_evaluations(params: AnnealingParams, n: int | None = None, coarse: bool = False) -> int:
    """The evaluations one :func:`anneal` search under ``params`` costs with ``n`` particles (default
    ``params.particles``), ``coarse`` when it is given a coarse weighing."""
    n = params.particles if n is None else int(n)
    evals = n + (params.layers - 1) * (n - min(params.elites, n - 1))
    return evals + (min(params.elites, n - 1) if coarse and coarse_layers(params) > 0 else 0)
