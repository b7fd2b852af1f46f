"""numba kernels of the annealing's per-layer bookkeeping. Arrays and scalars only; called through
:mod:`core.tracking.annealing`, which validates the inputs."""

from __future__ import annotations

import numpy as np
from numba import njit

#: points of each of the two grids on log β (as the search has always used)
GRID = 64


@njit(cache=True, nogil=True)
def survival_rate(logw, beta):
    """``(Σ π)² / Σ π² / N`` for ``π ∝ exp(β (logw - max logw))``: the achieved survival rate."""
    top = logw[0]
    for i in range(1, logw.shape[0]):
        if logw[i] > top:
            top = logw[i]
    s1 = 0.0
    s2 = 0.0
    for i in range(logw.shape[0]):
        p = np.exp(beta * (logw[i] - top))
        s1 += p
        s2 += p * p
    return s1 * s1 / s2 / logw.shape[0]


@njit(cache=True, nogil=True)
def _last_above(logw, alpha, lo, hi):
    """The last index ``k`` of the ``GRID`` values ``lo + k (hi - lo) / (GRID - 1)`` (the last one ``hi``)
    whose survival rate is over ``alpha``, -1 when none is. The rate falls as β grows, so a bisection
    over the grid finds the index a scan of every value would."""
    step = (hi - lo) / (GRID - 1)
    a, b = -1, GRID  # survival(a) > alpha (or a = -1), survival(b) <= alpha (or b = GRID)
    while b - a > 1:
        m = (a + b) // 2
        g = hi if m == GRID - 1 else lo + m * step
        if survival_rate(logw, np.exp(g)) > alpha:
            a = m
        else:
            b = m
    return a


@njit(cache=True, nogil=True)
def choose_beta(logw, alpha, beta_max):
    """β whose survival rate is ``alpha``: a grid of ``GRID`` values of log β over [log 1e-3, log
    beta_max] brackets it, a second grid inside the bracket narrows it, a linear interpolation of the
    rate inside the last bracket pins it (:func:`core.tracking.annealing.choose_beta`)."""
    lo, hi = np.log(1e-3), np.log(beta_max)
    for _ in range(2):
        step = (hi - lo) / (GRID - 1)
        i = _last_above(logw, alpha, lo, hi)
        if i < 0:
            return np.exp(lo)
        if i == GRID - 1:
            return np.exp(hi)
        lo, hi = lo + i * step, (hi if i + 1 == GRID - 1 else lo + (i + 1) * step)
    s_lo = survival_rate(logw, np.exp(lo))
    s_hi = survival_rate(logw, np.exp(hi))
    f = 0.0 if s_lo == s_hi else (s_lo - alpha) / (s_lo - s_hi)
    return np.exp(lo + f * (hi - lo))


@njit(cache=True, nogil=True)
def respect_limits(S, lower, upper, circular):
    """A copy of particles ``S (N, D)`` reflected into ``[lower, upper]`` once and then clipped there,
    circular DOFs wrapped into [-π, π) instead (:func:`core.tracking.search.respect_limits`)."""
    out = np.empty_like(S)
    two_pi = 2 * np.pi
    for n in range(S.shape[0]):
        for d in range(S.shape[1]):
            x = S[n, d]
            if circular[d]:
                x = (x + np.pi) % two_pi - np.pi
            else:
                lo = lower[d]
                hi = upper[d]
                if x < lo:
                    x = 2 * lo - x
                if x > hi:
                    x = 2 * hi - x
                if x < lo:
                    x = lo
                elif x > hi:
                    x = hi
            out[n, d] = x
    return out
