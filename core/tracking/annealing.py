"""Annealing exponents and the survival diagnostic (thesis 4.4.3, eq. 4.7–4.10).

The particles of layer ``m`` are weighted ``π_i ∝ w_i^β``. The survival
diagnostic ``D = (Σ π_i²)⁻¹`` (the effective sample size) says how many
particles the weighting keeps alive; the thesis chooses ``β_m`` so that
``D = α·N``. Worked in the log domain, ``log π = β log w - logsumexp``, no
weight underflows, so the numerical cap on β the thesis needed is not needed.
"""

from __future__ import annotations

import numpy as np

#: weights below this count as this (log 0 is -inf)
TINY = 1e-300


def log_weights(w) -> np.ndarray:
    return np.log(np.maximum(np.asarray(w, dtype=float), TINY))


def normalised(logw, beta: float) -> np.ndarray:
    """``π ∝ exp(β · logw)``, summing to 1."""
    a = beta * np.asarray(logw, dtype=float)
    a -= a.max()
    p = np.exp(a)
    return p / p.sum()


def survival(logw, beta: float) -> float:
    """The survival diagnostic ``D = (Σ π²)⁻¹`` divided by ``N``: the achieved survival rate."""
    p = normalised(logw, beta)
    return float(1.0 / np.sum(p * p) / len(p))


def choose_beta(logw, alpha: float, beta_max: float = 1e6, tol: float = 1e-6) -> float:
    """The exponent ``β >= 0`` whose survival rate is ``alpha`` (bisection on log β).

    The survival rate falls monotonically from 1 at ``β = 0``; when even
    ``beta_max`` keeps more than ``alpha`` alive (all weights nearly equal),
    ``beta_max`` is returned.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"survival rate alpha must be in (0, 1), got {alpha}")
    logw = np.asarray(logw, dtype=float)
    if len(logw) < 2 or np.ptp(logw) == 0.0:
        return float(beta_max)
    if survival(logw, beta_max) >= alpha:
        return float(beta_max)
    lo, hi = -12.0, np.log(beta_max)       # search in log β
    if survival(logw, np.exp(lo)) <= alpha:
        return float(np.exp(lo))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if survival(logw, np.exp(mid)) > alpha:
            lo = mid
        else:
            hi = mid
        if hi - lo < tol:
            break
    return float(np.exp(0.5 * (lo + hi)))
