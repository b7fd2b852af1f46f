"""Annealing exponents and the survival diagnostic (thesis 4.4.3, eq. 4.7–4.10).

The particles of layer ``m`` are weighted ``π_i ∝ w_i^β``. The survival
diagnostic ``D = (Σ π_i²)⁻¹`` (the effective sample size) says how many
particles the weighting keeps alive; the thesis chooses ``β_m`` so that
``D = α·N``. Worked in the log domain, ``log π = β log w - logsumexp``, no
weight underflows, so the numerical cap on β the thesis needed is not needed.

The rules that pick a layer's β share one signature, ``beta = rule(logw,
alpha)`` for the layer's log-weights and the survival rate asked for, and are
registered by name in :data:`BETA_RULES`; the thesis's rule, eq. 4.9, is
``"survival"`` (:func:`choose_beta`).
"""

from __future__ import annotations

import numpy as np

from core.tracking import _kernels
from core.tracking.registry import Registry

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
    return float(_kernels.survival_rate(np.ascontiguousarray(logw, dtype=np.float64), float(beta)))


def survival_numpy(logw, beta: float) -> float:
    """Plain-numpy twin of :func:`survival`."""
    p = normalised(logw, beta)
    return float(1.0 / np.sum(p * p) / len(p))


def choose_beta(logw, alpha: float, beta_max: float = 1e6) -> float:
    """The exponent ``β >= 0`` whose survival rate is ``alpha``.

    The survival rate falls monotonically from 1 at ``β = 0``. It is searched
    on log β: a coarse grid of 64 values over [1e-3, beta_max] brackets the
    answer, a fine grid of 64 values inside the bracket pins it to 0.5 %, and
    a linear interpolation inside the last bracket gives β. Each grid is
    searched by bisection (the rate is monotone), so a layer's β costs about
    16 survival rates (:mod:`core.tracking._kernels`). When even ``beta_max``
    keeps more than ``alpha`` alive (all weights nearly equal), ``beta_max`` is
    returned.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"survival rate alpha must be in (0, 1), got {alpha}")
    logw = np.ascontiguousarray(logw, dtype=np.float64)
    if len(logw) < 2 or np.ptp(logw) == 0.0:
        return float(beta_max)
    return float(_kernels.choose_beta(logw, float(alpha), float(beta_max)))


#: every rule choosing a layer's exponent by name: ``beta = BETA_RULES[name](logw, alpha)``
BETA_RULES = Registry("β rule", {"survival": choose_beta})
