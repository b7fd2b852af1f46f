"""Filter parameters: frozen dataclasses, validated at construction.

Grouped as in the thesis's workbench (A.3.1): rasterisation (the voxel size is
the observation's), weighting (:class:`core.measure.weight.WeightParams`),
partitioning, annealing — plus the transition between frames. An out-of-range
value raises ``ValueError`` naming the field before anything runs.
"""

from __future__ import annotations

import numbers
from dataclasses import asdict, dataclass, field, fields, replace

from core.measure.weight import WeightParams
from core.tracking.diffusion import STRATEGIES
from core.tracking.resampling import RESAMPLERS

ESTIMATES = ("mean", "best")
SCHEMES = ("global", "thesis", "hierarchical", "custom")


@dataclass(frozen=True)
class AnnealingParams:
    """The annealed particle filter (thesis 4.4).

    Attributes
    ----------
    particles : int
        Particles per layer, ``N >= 2``.
    layers : int
        Annealing layers per search, ``M >= 1`` (each one weighing).
    survival : float
        Survival rate ``α`` in (0, 1): each layer's β keeps ``D = α·N`` (eq. 4.9).
    resampling : {"multinomial", "systematic", "residual"}
    diffusion : {"constant", "variance", "covariance"}
    diffusion_scale : float
        Multiplier of the particle set's spread (variance/covariance strategies).
    decay : float
        Per-layer factor of the constant strategy, in (0, 1].
    elites : int
        Best particles carried into the next layer unchanged (thesis 5.1.3), ``< N``.
    estimate : {"mean", "best"}
        Weighted mean of the last layer (eq. 4.5) or its best particle.
    seed : int
    """

    particles: int = 100
    layers: int = 20
    survival: float = 0.5
    resampling: str = "multinomial"
    diffusion: str = "covariance"
    diffusion_scale: float = 0.5
    decay: float = 0.8
    elites: int = 5
    estimate: str = "mean"
    seed: int = 0

    def __post_init__(self):
        _int(self, "particles", 2, 1_000_000)
        _int(self, "layers", 1, 10_000)
        _int(self, "elites", 0, self.particles - 1)
        _int(self, "seed", 0, 2**63 - 1)
        _real(self, "survival", "diffusion_scale", "decay")
        if not 0.0 < self.survival < 1.0:
            raise ValueError(f"survival rate alpha must be in (0, 1), got {self.survival}")
        _choice(self, "resampling", tuple(RESAMPLERS))
        _choice(self, "diffusion", STRATEGIES)
        _choice(self, "estimate", ESTIMATES)
        if not 0.0 < self.diffusion_scale <= 10.0:
            raise ValueError(f"diffusion_scale must be in (0, 10], got {self.diffusion_scale}")
        if not 0.0 < self.decay <= 1.0:
            raise ValueError(f"decay must be in (0, 1], got {self.decay}")


@dataclass(frozen=True)
class TransitionParams:
    """Re-seeding the particles around the last estimate for the next frame (thesis 4.4.4).

    Spreads are sized from the frame rate: ``σ = speed / fps`` per DOF.

    Attributes
    ----------
    angular_speed : float
        Typical joint angular speed, rad/s.
    root_angular_speed : float
        Typical angular speed of the whole body's orientation (the root's
        rotations), rad/s: a spin turns the body faster than a joint bends.
    linear_speed : float
        Typical root speed, m/s.
    wide_fraction : float
        Share of particles seeded with a wider spread, in [0, 1).
    wide_factor : float
        How much wider, >= 1.
    velocity : float
        Motion prior, in [0, 1]: the particles are seeded around the last
        estimate moved on by this share of its change since the frame before
        (0: around the last estimate, as in the thesis); the last estimate
        itself still competes.
    """

    angular_speed: float = 3.0
    root_angular_speed: float = 3.0
    linear_speed: float = 1.5
    wide_fraction: float = 0.2
    wide_factor: float = 3.0
    velocity: float = 0.0

    def __post_init__(self):
        _real(self, "angular_speed", "linear_speed", "wide_fraction", "wide_factor", "velocity")
        if not 0.0 <= self.velocity <= 1.0:
            raise ValueError(f"velocity (motion prior) must be in [0, 1], got {self.velocity}")
        if not 0.0 < self.angular_speed <= 100.0:
            raise ValueError(f"angular_speed must be in (0, 100] rad/s, got {self.angular_speed}")
        if not 0.0 < self.linear_speed <= 50.0:
            raise ValueError(f"linear_speed must be in (0, 50] m/s, got {self.linear_speed}")
        if not 0.0 <= self.wide_fraction < 1.0:
            raise ValueError(f"wide_fraction must be in [0, 1), got {self.wide_fraction}")
        if not 1.0 <= self.wide_factor <= 100.0:
            raise ValueError(f"wide_factor must be in [1, 100], got {self.wide_factor}")


@dataclass(frozen=True)
class PartitionParams:
    """Search-space partitioning (thesis 4.5.1).

    Attributes
    ----------
    scheme : {"global", "thesis", "hierarchical", "custom"}
        ``global``: all DOFs at once; ``thesis``: fig. 4.8, the torso with upper
        arms and thighs first, then the rest; ``hierarchical``: down the tree,
        the trunk first, then each limb (and the head) on its own parts
        (thesis outlook 6.2); ``custom``: ``partitions``. Particles and layers
        apply to each partition (the trunk's layers: ``trunk_factor``).
    partitions : tuple of tuple of str
        DOF names (or joint names, meaning all their DOFs) per partition, searched in order.
    recovery : float
        Limb recovery (0 = off): after a limb's search, when the share of the
        limb's points on observed voxels — or that of one step of its chain
        (a forearm with its hand) — is below this fraction of the share it had
        in the run's initial pose, the limb is searched again over the whole
        joint range from the first collapsed step down its chain while the
        rest holds, and the candidate is kept if the whole body weighs more
        with it. Only partitions without the root's DOFs (limbs) are
        recovered.
    trunk_factor : float
        The first partition holding root DOFs (the trunk; with the
        ``thesis`` scheme the torso with upper arms and thighs) anneals this
        many times ``annealing.layers`` (rounded half up; at least one layer)
        when the search is partitioned, in (0, 10]. The trunk carries every limb:
        budget spent there is spent where a mistake costs most (the body's
        orientation in a fast spin).
    """

    scheme: str = "global"
    partitions: tuple = ()
    recovery: float = 0.0
    trunk_factor: float = 1.0

    def __post_init__(self):
        _choice(self, "scheme", SCHEMES)
        _real(self, "recovery", "trunk_factor")
        if not 0.0 < self.trunk_factor <= 10.0:
            raise ValueError(f"trunk_factor must be in (0, 10], got {self.trunk_factor}")
        if not 0.0 <= self.recovery < 1.0:
            raise ValueError(f"recovery must be in [0, 1) (0 = off), got {self.recovery}")
        if isinstance(self.partitions, str) or any(isinstance(p, str) for p in self.partitions):
            raise ValueError("partitions must be a list of lists of DOF or joint names, e.g. [['root'], ['hip_l']]")
        parts = tuple(tuple(str(n) for n in p) for p in self.partitions)
        object.__setattr__(self, "partitions", parts)
        if self.scheme == "custom" and (not parts or any(len(p) == 0 for p in parts)):
            raise ValueError("a custom partition scheme needs non-empty partitions of DOF names")


@dataclass(frozen=True)
class FilterParams:
    """Everything a tracking run is configured by."""

    weighting: WeightParams = field(default_factory=WeightParams)
    partitioning: PartitionParams = field(default_factory=PartitionParams)
    annealing: AnnealingParams = field(default_factory=AnnealingParams)
    transition: TransitionParams = field(default_factory=TransitionParams)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["partitioning"]["partitions"] = [list(p) for p in self.partitioning.partitions]
        if d["weighting"]["part_weights"] is not None:
            d["weighting"]["part_weights"] = list(d["weighting"]["part_weights"])
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "FilterParams":
        """Build from a (possibly partial) dict; unknown keys are an error naming them."""
        if not isinstance(d, dict):
            raise ValueError("filter parameters must be a mapping of groups")
        groups = {"weighting": WeightParams, "partitioning": PartitionParams,
                  "annealing": AnnealingParams, "transition": TransitionParams}
        unknown = set(d) - set(groups)
        if unknown:
            raise ValueError(f"unknown parameter group(s): {', '.join(sorted(unknown))}")
        kwargs = {}
        for name, klass in groups.items():
            values = d.get(name, {}) or {}
            if not isinstance(values, dict):
                raise ValueError(f"parameter group {name!r} must be a mapping")
            known = {f.name for f in fields(klass)}
            bad = set(values) - known
            if bad:
                raise ValueError(f"unknown {name} parameter(s): {', '.join(sorted(bad))}")
            values = dict(values)
            for k in ("partitions", "part_weights"):
                if k in values and values[k] is not None:
                    values[k] = tuple(tuple(p) if isinstance(p, (list, tuple)) else p for p in values[k])
            kwargs[name] = klass(**values)
        return cls(**kwargs)

    def with_annealing(self, **changes) -> "FilterParams":
        return replace(self, annealing=replace(self.annealing, **changes))


def _int(obj, name, lo, hi):
    v = getattr(obj, name)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ValueError(f"{name} must be a whole number from {lo} to {hi}, got {v!r}")


def _real(obj, *names):
    """A number (not a string, None or a bool) in each of ``names``: else a ValueError naming the field,
    not the bare TypeError a comparison would raise."""
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise ValueError(f"{name} must be a number, got {v!r}")


def _choice(obj, name, options):
    v = getattr(obj, name)
    if v not in options:
        raise ValueError(f"{name} must be one of {', '.join(options)}, got {v!r}")


#: the named parameter sets (:func:`preset`)
PRESETS = ("wombat", "thesis")


def preset(name: str = "wombat") -> FilterParams:
    """A named parameter set.

    ``thesis``
        The thesis's own setting (chapter 5): global search, 100 particles ×
        20 layers, α = 0.5, covariance diffusion, 5 elites — the field defaults
        of these dataclasses and the base of the component studies.
    ``wombat``
        What new projects and the command line use: the hierarchical search
        down the tree (100 particles × 7 layers per partition, 14 for the
        trunk) with limb recovery when a limb, or a step of its chain,
        explains less than 65 % of the share of points it explained in the
        initial pose, a motion prior carrying 70 % of the last change
        forward, and the body's orientation allowed to turn at 10 rad/s. It won on the walk, the kick and the dance (README,
        "Tracking"); the thesis's setting stays one word away.
    """
    if name == "thesis":
        return FilterParams()
    if name == "wombat":
        return FilterParams(
            partitioning=PartitionParams(scheme="hierarchical", recovery=0.65, trunk_factor=2.0),
            annealing=AnnealingParams(particles=100, layers=7),
            transition=TransitionParams(velocity=0.7, root_angular_speed=10.0))
    raise ValueError(f"unknown parameter preset {name!r}; presets: {', '.join(PRESETS)}")
