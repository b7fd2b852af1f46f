"""The search space: where particles may go (thesis 4.3.3, 4.4.5).

A :class:`SearchSpace` is one value for what the filter needs to know about
the states it moves: each DOF's bounds, which DOFs are circular (angles that
wrap into [-π, π)), and which are active (searched now; the others hold).
It knows nothing about bodies: a body's limits make one
(``SearchSpace(body.lower, body.upper, body.circular)``), a partition
restricts it (:meth:`SearchSpace.only`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from core.tracking import _kernels


def wrap_angles(a) -> np.ndarray:
    """Angles (radians) mapped into [-π, π)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def respect_limits(S, lower, upper, circular) -> np.ndarray:
    """Reflect particles back into their limits (then clip); wrap circular DOFs (a copy, in a numba kernel)."""
    S = np.ascontiguousarray(S, dtype=np.float64)
    if S.ndim != 2:
        return respect_limits_numpy(S, lower, upper, circular)
    return _kernels.respect_limits(
        S,
        np.ascontiguousarray(lower, dtype=np.float64),
        np.ascontiguousarray(upper, dtype=np.float64),
        np.ascontiguousarray(circular, dtype=np.bool_),
    )


def respect_limits_numpy(S, lower, upper, circular) -> np.ndarray:
    """Plain-numpy twin of :func:`respect_limits` (any leading shape)."""
    S = np.array(S, dtype=float, copy=True)
    c = np.asarray(circular, bool)
    nc = ~c
    lo, hi = np.asarray(lower)[nc], np.asarray(upper)[nc]
    x = S[..., nc]
    x = np.where(x < lo, 2 * lo - x, x)
    x = np.where(x > hi, 2 * hi - x, x)
    S[..., nc] = np.clip(x, lo, hi)
    if c.any():
        S[..., c] = (S[..., c] + np.pi) % (2 * np.pi) - np.pi
    return S


@dataclass(frozen=True, eq=False)
class SearchSpace:
    """Bounds, circular flags and active DOFs of ``(D,)`` states.

    Attributes
    ----------
    lower, upper : (D,) ndarray
        Each DOF's limits (circular DOFs: ignored, they wrap).
    circular : (D,) bool ndarray
    active : (D,) bool ndarray
        The DOFs a search moves (default: all).
    """

    lower: np.ndarray
    upper: np.ndarray
    circular: np.ndarray
    active: np.ndarray | None = None

    def __post_init__(self):
        lower, upper = np.asarray(self.lower, dtype=float), np.asarray(self.upper, dtype=float)
        circular = np.asarray(self.circular, bool)
        active = np.ones(lower.shape, bool) if self.active is None else np.asarray(self.active, bool)
        if lower.ndim != 1 or not lower.shape == upper.shape == circular.shape == active.shape:
            raise ValueError(
                f"lower, upper, circular and active must be (D,) arrays of one length, got shapes "
                f"{lower.shape}, {upper.shape}, {circular.shape}, {active.shape}"
            )
        for name, value in (("lower", lower), ("upper", upper), ("circular", circular), ("active", active)):
            object.__setattr__(self, name, value)

    @property
    def n_dofs(self) -> int:
        return len(self.lower)

    def only(self, active) -> "SearchSpace":
        """The same space with only ``active (D,) bool`` searched."""
        return replace(self, active=np.asarray(active, bool))

    def limit(self, S) -> np.ndarray:
        """Particles ``(N, D)`` reflected into the limits, circular DOFs wrapped (:func:`respect_limits`)."""
        return respect_limits(S, self.lower, self.upper, self.circular)

    def wrap(self, q) -> np.ndarray:
        """Circular DOFs of ``q (..., D)`` mapped into [-π, π); others unchanged (a copy)."""
        q = np.array(q, dtype=float, copy=True)
        q[..., self.circular] = wrap_angles(q[..., self.circular])
        return q

    def clip(self, q) -> np.ndarray:
        """Circular DOFs wrapped, the others clipped into their limits (a copy)."""
        q = self.wrap(q)
        nc = ~self.circular
        q[..., nc] = np.clip(q[..., nc], self.lower[nc], self.upper[nc])
        return q

    def difference(self, a, b) -> np.ndarray:
        """``a - b`` per DOF, the shorter way round for circular angles (thesis 4.3.3)."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        d = np.array(a - b, copy=True)
        d[..., self.circular] = wrap_angles(a[..., self.circular] - b[..., self.circular])
        return d

    def random(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``(n, D)`` states uniform within the limits (every DOF, active or not)."""
        return rng.uniform(self.lower, self.upper, size=(n, self.n_dofs))
