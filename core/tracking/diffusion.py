"""Diffusion strategies: how particles move between annealing layers (thesis 4.4.5).

Each returns additive Gaussian noise ``(M, D)`` for ``M`` particles:

* ``constant``: a fixed spread per DOF, multiplied by ``decay`` every layer.
* ``variance``: each DOF's spread follows the weighted spread of the current
  particle set along that DOF (uncorrelated), times ``scale``.
* ``covariance``: noise with the weighted covariance of the particle set,
  times ``scale²`` (Deutscher's choice; the thesis found it best, 5.1.1).

Angular spreads of circular DOFs are taken the shorter way round. A small
floor keeps a collapsed set moving.
"""

from __future__ import annotations

import numpy as np

STRATEGIES = ("constant", "variance", "covariance")


def weighted_mean(S, pi, circular) -> np.ndarray:
    """Weighted mean ``(D,)`` of particles ``S (N, D)`` (circular DOFs: mean direction), eq. 4.5."""
    S = np.asarray(S, dtype=float)
    pi = np.asarray(pi, dtype=float)
    m = pi @ S
    if np.any(circular):
        c = np.asarray(circular, bool)
        m[c] = np.arctan2(pi @ np.sin(S[:, c]), pi @ np.cos(S[:, c]))
    return m


def deviations(S, centre, circular) -> np.ndarray:
    """``S - centre`` per DOF, circular DOFs the shorter way round."""
    d = np.asarray(S, dtype=float) - centre
    c = np.asarray(circular, bool)
    if c.any():
        d[:, c] = (d[:, c] + np.pi) % (2 * np.pi) - np.pi
    return d


def weighted_covariance(S, pi, circular) -> np.ndarray:
    """Weighted covariance ``(D, D)`` of the particle set."""
    d = deviations(S, weighted_mean(S, pi, circular), circular)
    return (d * np.asarray(pi)[:, None]).T @ d


def diffuse(strategy: str, rng: np.random.Generator, M: int, S, pi, circular, base_sigma, layer: int,
            scale: float = 0.5, decay: float = 0.8, floor=None) -> np.ndarray:
    """Noise ``(M, D)`` for the next layer.

    Parameters
    ----------
    strategy : {"constant", "variance", "covariance"}
    S, pi : (N, D), (N,)
        The current layer's particles and normalised weights.
    base_sigma : (D,)
        The spread of the first layer (``constant``) and the floor's scale.
    layer : int
        Layers done so far in this search (0 for the first).
    scale, decay : float
        Multiplier of the particle set's spread; per-layer decay of ``constant``.
    floor : (D,) optional
        Least spread per DOF (default ``1e-3 · base_sigma``).
    """
    base = np.asarray(base_sigma, dtype=float)
    lo = 1e-3 * base if floor is None else np.asarray(floor, dtype=float)
    D = base.shape[0]
    if strategy == "constant":
        sigma = np.maximum(base * decay**layer, lo)
        return rng.normal(size=(M, D)) * sigma
    if strategy == "variance":
        d = deviations(S, weighted_mean(S, pi, circular), circular)
        sigma = np.maximum(scale * np.sqrt(np.asarray(pi) @ (d * d)), lo)
        return rng.normal(size=(M, D)) * sigma
    if strategy == "covariance":
        C = scale**2 * weighted_covariance(S, pi, circular) + np.diag(lo**2)
        try:
            L = np.linalg.cholesky(C)
        except np.linalg.LinAlgError:  # numerically not positive definite: fall back to the diagonal
            L = np.diag(np.sqrt(np.maximum(np.diag(C), lo**2)))
        return rng.normal(size=(M, D)) @ L.T
    raise ValueError(f"unknown diffusion strategy {strategy!r}; use one of {', '.join(STRATEGIES)}")


def respect_limits(S, lower, upper, circular) -> np.ndarray:
    """Reflect particles back into their limits (then clip); wrap circular DOFs."""
    S = np.array(S, dtype=float, copy=True)
    c = np.asarray(circular, bool)
    nc = ~c
    lo, hi = np.asarray(lower)[nc], np.asarray(upper)[nc]
    x = S[:, nc]
    x = np.where(x < lo, 2 * lo - x, x)
    x = np.where(x > hi, 2 * hi - x, x)
    S[:, nc] = np.clip(x, lo, hi)
    if c.any():
        S[:, c] = (S[:, c] + np.pi) % (2 * np.pi) - np.pi
    return S
