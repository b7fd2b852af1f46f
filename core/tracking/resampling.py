"""Resampling schemes: ``indices = scheme(W, M, rng)`` for normalised weights ``W (N,)``.

All three are unbiased (each particle is expected ``M·W_i`` times); they differ
in how much randomness they add. Registered by name in :data:`RESAMPLERS`
(an unknown name is a ``ValueError`` listing the known ones).
"""

from __future__ import annotations

import numpy as np

from core.tracking.registry import Registry


def _check(W, M):
    W = np.asarray(W, dtype=float)
    if W.ndim != 1 or len(W) == 0 or np.any(W < 0) or not np.isfinite(W).all():
        raise ValueError("weights must be a non-empty 1-D array of non-negative numbers")
    s = W.sum()
    if s <= 0:
        raise ValueError("weights sum to zero")
    if M < 1:
        raise ValueError(f"must draw at least one particle, got {M}")
    return W / s


def multinomial(W, M: int, rng: np.random.Generator) -> np.ndarray:
    """``M`` independent draws from the categorical distribution ``W``."""
    W = _check(W, M)
    return np.minimum(np.searchsorted(np.cumsum(W), rng.random(M), side="right"), len(W) - 1)


def systematic(W, M: int, rng: np.random.Generator) -> np.ndarray:
    """One uniform offset, ``M`` evenly spaced pointers into the cumulative weights."""
    W = _check(W, M)
    u = (rng.random() + np.arange(M)) / M
    return np.minimum(np.searchsorted(np.cumsum(W), u, side="right"), len(W) - 1)


def residual(W, M: int, rng: np.random.Generator) -> np.ndarray:
    """``floor(M·W_i)`` copies of each particle, the remainder drawn multinomially."""
    W = _check(W, M)
    counts = np.floor(M * W).astype(np.int64)
    rest = M - counts.sum()
    idx = np.repeat(np.arange(len(W)), counts)
    if rest > 0:
        r = M * W - counts
        idx = np.concatenate([idx, multinomial(r, int(rest), rng)])
    return idx


#: every resampling scheme by name: ``indices = RESAMPLERS[name](W, M, rng)``
RESAMPLERS = Registry("resampling scheme", {"multinomial": multinomial, "systematic": systematic, "residual": residual})
