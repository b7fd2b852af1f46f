"""Diffusion strategies: how particles move between annealing layers (thesis 4.4.5).

Every strategy has one signature, ``noise = strategy(S, pi, M, layer,
spread, rng)``: additive Gaussian noise ``(M, D)`` for ``M`` particles, given
the current layer's particles ``S (N, D)`` and normalised weights ``pi
(N,)``, the layers done so far in this search and the search's
:class:`Spread`. They are registered by name in :data:`DIFFUSIONS`:

* ``constant``: a fixed spread per DOF, multiplied by ``decay`` every layer.
* ``variance``: each DOF's spread follows the weighted spread of the current
  particle set along that DOF (uncorrelated), times ``scale``.
* ``covariance``: noise with the weighted covariance of the particle set,
  times ``scale²`` (Deutscher's choice; the thesis found it best, 5.1.1).

Angular spreads of circular DOFs are taken the shorter way round. A small
floor keeps a collapsed set moving.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.tracking.registry import Registry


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


@dataclass(frozen=True, eq=False)
class Spread:
    """What a diffusion strategy is given besides the particle set; fixed for one search.

    Attributes
    ----------
    base : (D,) ndarray
        The spread of the first layer (``constant``) and the floor's scale;
        zero for DOFs that hold.
    circular : (D,) bool ndarray
    scale : float
        Multiplier of the particle set's spread (``variance``, ``covariance``).
    decay : float
        Per-layer factor of ``constant``.
    floor : (D,) ndarray, optional
        Least spread per DOF (default ``1e-3 · base``).
    """

    base: np.ndarray
    circular: np.ndarray
    scale: float = 0.5
    decay: float = 0.8
    floor: np.ndarray | None = None

    @property
    def least(self) -> np.ndarray:
        """The floor, ``(D,)``."""
        return 1e-3 * np.asarray(self.base, dtype=float) if self.floor is None else np.asarray(self.floor, dtype=float)


def constant(S, pi, M: int, layer: int, spread: Spread, rng: np.random.Generator) -> np.ndarray:
    """``base · decay^layer`` per DOF (at least the floor), whatever the particle set."""
    base = np.asarray(spread.base, dtype=float)
    sigma = np.maximum(base * spread.decay**layer, spread.least)
    return rng.normal(size=(M, base.shape[0])) * sigma


def variance(S, pi, M: int, layer: int, spread: Spread, rng: np.random.Generator) -> np.ndarray:
    """``scale`` times the set's weighted spread along each DOF (at least the floor), uncorrelated."""
    d = deviations(S, weighted_mean(S, pi, spread.circular), spread.circular)
    sigma = np.maximum(spread.scale * np.sqrt(np.asarray(pi) @ (d * d)), spread.least)
    return rng.normal(size=(M, len(spread.base))) * sigma


def covariance(S, pi, M: int, layer: int, spread: Spread, rng: np.random.Generator) -> np.ndarray:
    """Noise with ``scale²`` times the set's weighted covariance, plus the floor squared on the diagonal.

    Over the DOFs the search moves (``spread.base > 0``); the others get no noise. (Taken over every
    DOF, the rows of the DOFs that hold are zero, so the matrix is singular and a partition's search
    would fall back to the diagonal.) Numerically not positive definite: the diagonal.
    """
    base = np.asarray(spread.base, dtype=float)
    moves = np.flatnonzero(base > 0)
    if len(moves) == len(base):  # a global search: every DOF, as the matrix always was
        moves = slice(None)
    lo = spread.least[moves]
    S = np.asarray(S, dtype=float)
    circular = np.asarray(spread.circular, bool)[moves]
    C = spread.scale**2 * weighted_covariance(S[:, moves], pi, circular) + np.diag(lo**2)
    try:
        L = np.linalg.cholesky(C)
    except np.linalg.LinAlgError:
        L = np.diag(np.sqrt(np.maximum(np.diag(C), lo**2)))
    noise = np.zeros((M, len(base)))
    # a draw for every DOF, moving or not: the random stream stays as it was, whatever the partition
    noise[:, moves] = rng.normal(size=(M, len(base)))[:, moves] @ L.T
    return noise


#: every diffusion strategy by name: ``noise = DIFFUSIONS[name](S, pi, M, layer, spread, rng)``
DIFFUSIONS = Registry("diffusion strategy", {"constant": constant, "variance": variance, "covariance": covariance})
#: their names
STRATEGIES = tuple(DIFFUSIONS)
