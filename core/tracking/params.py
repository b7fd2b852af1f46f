"""Filter parameters: frozen dataclasses, validated at construction.

Grouped as in the thesis's workbench (A.3.1): rasterisation (the voxel size is
the observation's), weighting (:class:`core.measure.weight.WeightParams`),
partitioning, annealing — plus the transition between frames.

Every field of every group is checked by one table, :data:`SCHEMA` — its type
first (a number is an ``int`` or ``float``, never a ``bool`` or a string; a
flag is a ``bool``, never ``"no"``; a choice is one of its names), then its
range — by the dataclasses' own ``__post_init__`` and by
:meth:`FilterParams.from_dict` before anything is built, so the GUI's
parameter tree, the command line and project files are checked alike. A bad
value raises ``ValueError`` naming the group and the field, e.g.
``transition.root_angular_speed must be a number, got 'fast'``; unknown groups
and fields are errors too. Accepted values are normalised (``1`` for a float
field becomes ``1.0``, lists become tuples), so ``to_dict``/``from_dict``
round trips compare equal.

Each field is declared once, in :data:`PARAMETERS` (a :class:`Param` per field): its check
and how it is shown — label, unit, help and, for a choice, its options. The workbench's
parameter tree, the command line's filter options and the groups' docstrings are made from
it; :data:`SCHEMA` is its table of checks.
"""

from __future__ import annotations

import math
import numbers
import textwrap
from dataclasses import MISSING, asdict, dataclass, field, fields, replace
from typing import Callable

import numpy as np

from core.measure.weighting import FORMS, WeightParams
from core.tracking.diffusion import STRATEGIES
from core.tracking.resampling import RESAMPLERS

ESTIMATES = ("mean", "best")
SCHEMES = ("global", "thesis", "hierarchical", "custom")
#: At most this many partitions, names in a partition, and part weights.
MAX_LIST = 1000


# ----------------------------------------------------------------------------- field checks


def _show(value) -> str:
    """A value as a message shows it (a long one cut short)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


@dataclass(frozen=True)
class _Int:
    """A whole number from ``lo`` to ``hi`` (``hi`` may be the name of another field of the group, less one)."""

    lo: int
    hi: int | str

    def __call__(self, where: str, v, group: dict):
        hi = self.hi if isinstance(self.hi, int) else group[self.hi] - 1
        if not isinstance(v, numbers.Integral) or isinstance(v, (bool, np.bool_)):
            raise ValueError(f"{where} must be a whole number from {self.lo} to {hi}, got {_show(v)}")
        if not self.lo <= int(v) <= hi:
            raise ValueError(f"{where} must be a whole number from {self.lo} to {hi}, got {int(v)}")
        return int(v)


@dataclass(frozen=True)
class _Real:
    """A finite number in the interval ``lo .. hi`` (each end open or closed)."""

    lo: float
    hi: float | None  # None: no upper end
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    label: str = ""  # how a range message calls the field, after ``group.field:``
    note: str = ""  # said after the interval

    def interval(self) -> str:
        hi = "inf)" if self.hi is None else f"{self.hi:g}{')' if self.hi_open else ']'}"
        return f"{'(' if self.lo_open else '['}{self.lo:g}, {hi}" + (f" {self.unit}" if self.unit else "")

    def __call__(self, where: str, v, group: dict):
        if not _is_number(v):
            raise ValueError(f"{where} must be a number, got {_show(v)}")
        try:
            x = float(v)
        except (OverflowError, ValueError, TypeError):
            x = math.inf
        ok = (
            math.isfinite(x)
            and (x > self.lo if self.lo_open else x >= self.lo)
            and (self.hi is None or (x < self.hi if self.hi_open else x <= self.hi))
        )
        if not ok:
            name = f"{where}: {self.label}" if self.label else where
            note = f" {self.note}" if self.note else ""
            raise ValueError(f"{name} must be in {self.interval()}{note}, got {_show(v)}")
        return x


def _bool(where: str, v, group: dict):
    if not isinstance(v, (bool, np.bool_)):
        raise ValueError(f"{where} must be true or false, got {_show(v)}")
    return bool(v)


@dataclass(frozen=True)
class _Choice:
    options: tuple

    def __call__(self, where: str, v, group: dict):
        if not isinstance(v, str) or v not in self.options:
            raise ValueError(f"{where} must be one of {', '.join(self.options)}, got {_show(v)}")
        return str(v)


def _partitions(where: str, v, group: dict):
    """A list of lists of DOF or joint names, as a tuple of tuples of str."""
    usage = "a list of lists of DOF or joint names, e.g. [['root'], ['hip_l']]"
    if isinstance(v, (str, bytes)) or not isinstance(v, (list, tuple)):
        raise ValueError(f"{where} must be {usage}, got {_show(v)}")
    if len(v) > MAX_LIST:
        raise ValueError(f"{where} must hold at most {MAX_LIST} partitions, got {len(v)}")
    out = []
    for p in v:
        if isinstance(p, (str, bytes)) or not isinstance(p, (list, tuple)) or len(p) > MAX_LIST:
            raise ValueError(f"{where} must be {usage}, got the partition {_show(p)}")
        for n in p:
            if not isinstance(n, str) or not n.strip():
                raise ValueError(f"{where}: a DOF or joint name must be non-empty text, got {_show(n)}")
        out.append(tuple(p))
    if group.get("scheme") == "custom" and (not out or any(len(p) == 0 for p in out)):
        raise ValueError(f"{where}: a custom partition scheme needs non-empty partitions of DOF names")
    return tuple(out)


def _part_weights(where: str, v, group: dict):
    """None, or a list of non-negative finite numbers with a positive sum, as a tuple of floats."""
    if v is None:
        return None
    if isinstance(v, (str, bytes)) or not isinstance(v, (list, tuple, np.ndarray)):
        raise ValueError(f"{where} must be a list of numbers (one per segment) or null, got {_show(v)}")
    if len(v) > MAX_LIST:
        raise ValueError(f"{where} must hold at most {MAX_LIST} numbers, got {len(v)}")
    bad = [x for x in v if not _is_number(x)]
    if bad:
        raise ValueError(f"{where}: part weights must be numbers, got {_show(bad[0])}")
    try:
        w = tuple(float(x) for x in v)
    except OverflowError:
        w = (math.inf,)
    if not w or any(not math.isfinite(x) or x < 0 for x in w) or sum(w) <= 0:
        raise ValueError(f"{where}: part weights must be non-negative numbers with a positive sum, got {_show(v)}")
    return w


@dataclass(frozen=True)
class Param:
    """One field of a parameter group, declared once: its check and how views and command lines show it.

    The parameter tree (:func:`core.app.runs.parameter_groups`), the command line's
    filter options (:func:`core.cli.track.add_filter_options`) and the groups'
    docstrings are made from these; the check is the one the dataclasses and
    :meth:`FilterParams.from_dict` run.

    Attributes
    ----------
    check : callable
        ``check(where, value, group) -> value``: type, then range (``ValueError`` naming ``where``).
    label : str
        What a view calls the field (default: its name with spaces for underscores).
    unit : str
        Shown after the label (default: the unit of the check's range, if it has one).
    help : str
        What the field does: the tool tip and the docstring (reST markup).
    summary : str
        One line for a command line's ``--help`` (empty: none).
    type : str
        The docstring's type (default: from the check).
    choice_needs : dict
        Choices that only work with another field set, ``{choice: field}``: a
        front end that cannot set that field does not offer them.
    """

    check: Callable
    label: str = ""
    unit: str = ""
    help: str = ""
    summary: str = ""
    type: str = ""
    choice_needs: dict = field(default_factory=dict)

    @property
    def choices(self) -> tuple:
        """The values a choice field takes (``()`` for any other field)."""
        return self.check.options if isinstance(self.check, _Choice) else ()

    @property
    def value_type(self) -> type | None:
        """The type of the field's value: ``int``, ``float``, ``bool``, ``str`` (a choice); ``None`` for lists."""
        if isinstance(self.check, _Choice):
            return str
        return {_Int: int, _Real: float}.get(type(self.check), bool if self.check is _bool else None)

    def title(self, name: str) -> str:
        """The label with its unit, e.g. ``"ROI margin (m)"``."""
        unit = self.unit or getattr(self.check, "unit", "")
        return (self.label or name.replace("_", " ")) + (f" ({unit})" if unit else "")

    def type_text(self) -> str:
        if self.type:
            return self.type
        if isinstance(self.check, _Choice):
            return "{" + ", ".join(f'"{c}"' for c in self.check.options) + "}"
        return getattr(self.value_type, "__name__", "")


#: Every field of every group, in the order the fields are checked: its check (type, then range),
#: label, unit and help (:class:`Param`).
PARAMETERS = {
    "weighting": {
        "form": Param(_Choice(FORMS)),
        "overlap_detection": Param(_bool, help="Count each observed voxel once, for the part that claims it first."),
        "self_overlap_penalty": Param(
            _Real(0.0, 100.0, label="self-overlap penalty"),
            label="self-overlap penalty λ",
            help="``λ >= 0``: weight lost per unit share of points on which parts overlap.",
        ),
        "part_weights": Param(
            _part_weights,
            type="tuple of float, optional",
            help="The thesis form's per-part mask, one value per segment (normalised to sum 1); default: "
            "proportional to each part's number of points.",
        ),
        "roi_margin": Param(
            _Real(0.0, 10.0, unit="m"),
            label="ROI margin",
            help="Metres of empty space kept around the observed voxels (see module doc).",
        ),
        "part_volumes": Param(
            _bool,
            label="count the parts' own volumes",
            help="Dice form: the model's volume ``|M|`` is the sum of the parts' own volumes (their points) "
            "instead of the volume they cover together, so a part hidden inside another costs its volume "
            "instead of nothing.",
        ),
        "fill_holes": Param(
            _Int(0, 5),
            label="fill holes",
            unit="voxels",
            help="Close the observed voxels before weighting: this many steps of a 3-D closing (a dilation "
            "then an erosion by the six face neighbours), 0 = off. Fills the holes and cracks that one "
            "camera's missing silhouette pixels carve through the hull, without growing its outline.",
        ),
    },
    "partitioning": {
        "scheme": Param(
            _Choice(tuple(SCHEMES)),
            summary="search-space partitioning",
            choice_needs={"custom": "partitions"},
            help="``global``: all DOFs at once; ``thesis``: fig. 4.8, the torso with upper arms and thighs "
            "first, then the rest; ``hierarchical``: down the tree, the trunk first, then each limb (and "
            "the head) on its own parts (thesis outlook 6.2); ``custom``: ``partitions``. Particles and "
            "layers apply to each partition (the trunk's layers: ``trunk_factor``).",
        ),
        "partitions": Param(
            _partitions,
            type="tuple of tuple of str",
            help="DOF names (or joint names, meaning all their DOFs) per partition, searched in order.",
        ),
        "recovery": Param(
            _Real(0.0, 1.0, hi_open=True, note="(0 = off)"),
            label="limb recovery",
            summary="limb recovery threshold in [0, 1): re-search a limb whose share of explained points (or "
            "that of one step of its chain) is below this fraction of its share in the initial pose",
            help="Limb recovery (0 = off): after a limb's search, when the share of the limb's points on "
            "observed voxels — or that of one step of its chain (a forearm with its hand) — is below this "
            "fraction of the share it had in the run's initial pose, the limb is searched again over the "
            "whole joint range from the first collapsed step down its chain while the rest holds, and the "
            "candidate is kept if the whole body weighs more with it. Only partitions without the root's "
            "DOFs (limbs) are recovered.",
        ),
        "trunk_factor": Param(
            _Real(0.0, 10.0, lo_open=True),
            label="trunk layers",
            unit="× layers",
            help="The first partition holding root DOFs (the trunk; with the ``thesis`` scheme the torso with "
            "upper arms and thighs) anneals this many times ``annealing.layers`` (rounded half up; at least "
            "one layer) when the search is partitioned, in (0, 10]. The trunk carries every limb: budget "
            "spent there is spent where a mistake costs most (the body's orientation in a fast spin).",
        ),
        "proposals": Param(
            _bool,
            label="limb proposals from the voxels",
            help="With limb recovery: a collapsed limb's search also starts from poses read off the observed "
            "voxels that the rest of the body leaves unexplained (:mod:`core.tracking.proposals`): the "
            "largest pieces within the limb's reach, its middle and end joints where a piece crosses the "
            "spheres of its segments' lengths.",
        ),
        "restart": Param(
            _Real(0.0, 1.0, hi_open=True, note="(0 = off)"),
            label="whole-body re-start",
            summary="whole-body re-start threshold in [0, 1): search the whole pose afresh from the volume when "
            "a frame's weight falls below this fraction of the recent frames' median",
            help="Whole-body re-start (0 = off): when a frame's whole-body weight falls below this fraction of "
            "the median weight of the recent frames, the pose is searched afresh from the frame's voxels, as "
            "a start from the volume does (:mod:`core.tracking.auto_init`), and the re-started pose is kept if "
            "it weighs more. Re-started frames are recorded in the result.",
        ),
        "recovery_budget": Param(
            _Int(0, 1_000_000_000),
            label="limb recovery budget",
            unit="evaluations",
            summary="most evaluations limb recovery may spend in one frame (0 = no limit)",
            help="The most evaluations limb recovery's wide searches may spend in one frame (0 = no limit): "
            "a search that would take the frame's recovery past it is not run, and the recovery keeps the "
            "best of what it found so far (the checks and the final comparison, a few evaluations a limb, "
            "always run). One frame with every limb collapsed then costs at most the budget more than one "
            "without.",
        ),
    },
    "annealing": {
        "particles": Param(_Int(2, 1_000_000), help="Particles per layer, ``N >= 2``."),
        "layers": Param(_Int(1, 10_000), help="Annealing layers per search, ``M >= 1`` (each one weighing)."),
        "survival": Param(
            _Real(0.0, 1.0, lo_open=True, hi_open=True, label="survival rate alpha"),
            label="survival rate α",
            summary="survival rate alpha in (0, 1)",
            help="Survival rate ``α`` in (0, 1): each layer's β keeps ``D = α·N`` (eq. 4.9).",
        ),
        "resampling": Param(_Choice(tuple(RESAMPLERS))),
        "diffusion": Param(_Choice(STRATEGIES), label="diffusion strategy"),
        "diffusion_scale": Param(
            _Real(0.0, 10.0, lo_open=True),
            help="Multiplier of the particle set's spread (variance/covariance strategies).",
        ),
        "decay": Param(_Real(0.0, 1.0, lo_open=True), help="Per-layer factor of the constant strategy, in (0, 1]."),
        "elites": Param(
            _Int(0, "particles"),
            label="elites (carried over)",
            help="Best particles carried into the next layer unchanged (thesis 5.1.3), ``< N``.",
        ),
        "estimate": Param(_Choice(ESTIMATES), help="Weighted mean of the last layer (eq. 4.5) or its best particle."),
        "seed": Param(_Int(0, 2**63 - 1)),
        "coarse_layers": Param(
            _Int(0, 10_000),
            label="coarse layers",
            summary="early annealing layers of each search weighed on a coarser grid (0 = off)",
            help="Coarse to fine (0 = off): the first this many layers of each annealing search that moves the "
            "whole body (the trunk's, a global one; every search with ``coarse_limbs``), at most all but its "
            "last, weigh the model rasterised at ``coarse_factor`` times the voxel size against the "
            "observed voxels on a grid as much coarser (a block is occupied when at least half its voxels "
            "are), a fraction of the points; the later layers weigh at full resolution, and at the switch "
            "the carried-over elites are weighed again, so every layer compares weights of one scale.",
        ),
        "coarse_factor": Param(
            _Int(2, 4),
            label="coarse voxel factor",
            unit="× voxel",
            summary="how much coarser the coarse layers' voxels are, 2 to 4",
            help="How much coarser the coarse layers' voxels are than the observation's, 2 to 4 (2: an eighth "
            "of the points).",
        ),
        "coarse_limbs": Param(
            _bool,
            label="coarse limbs too",
            summary="the limbs' and the head's searches weigh coarse too (off: only those moving the root)",
            help="With coarse layers: the searches that hold the root (a limb's, the head's, their recoveries) "
            "weigh their early layers coarse too. Off, only the searches that move the whole body (the trunk's, "
            "a global search) do: a thin limb is a few coarse voxels across, the trunk many.",
        ),
    },
    "transition": {
        "angular_speed": Param(
            _Real(0.0, 100.0, lo_open=True, unit="rad/s"), help="Typical joint angular speed, rad/s."
        ),
        "root_angular_speed": Param(
            _Real(0.0, 100.0, lo_open=True, unit="rad/s"),
            label="body turning speed",
            help="Typical angular speed of the whole body's orientation (the root's rotations), rad/s: a spin "
            "turns the body faster than a joint bends.",
        ),
        "linear_speed": Param(_Real(0.0, 50.0, lo_open=True, unit="m/s"), help="Typical root speed, m/s."),
        "wide_fraction": Param(
            _Real(0.0, 1.0, hi_open=True), help="Share of particles seeded with a wider spread, in [0, 1)."
        ),
        "wide_factor": Param(_Real(1.0, 100.0), help="How much wider, >= 1."),
        "velocity": Param(
            _Real(0.0, 1.0, label="velocity (motion prior)"),
            help="Motion prior, in [0, 1]: the particles are seeded around the last estimate moved on by this "
            "share of its change since the frame before (0: around the last estimate, as in the thesis); "
            "the last estimate itself still competes.",
        ),
    },
}

#: Every field of every group: its check (type, then range), in the order the fields are checked.
SCHEMA = {group: {name: p.check for name, p in params.items()} for group, params in PARAMETERS.items()}

#: How views title the groups.
GROUP_TITLES = {
    "weighting": "Weighting",
    "partitioning": "Partitioning",
    "annealing": "Annealing",
    "transition": "Transition between frames",
}


def _document(klass, group: str) -> None:
    """Append the numpydoc ``Attributes`` section of ``klass``'s fields, made from :data:`PARAMETERS`."""
    doc = klass.__doc__ or ""
    lines = doc.splitlines()[1:]
    indent = min((len(s) - len(s.lstrip()) for s in lines if s.strip()), default=0)
    pad = " " * indent
    out = [doc.rstrip(), "", f"{pad}Attributes", f"{pad}----------"]
    for name, p in PARAMETERS[group].items():
        out.append(f"{pad}{name} : {p.type_text()}".rstrip())
        if p.help:
            out += textwrap.wrap(p.help, 100 - indent, initial_indent=pad + "    ", subsequent_indent=pad + "    ")
    klass.__doc__ = "\n".join(out) + "\n" + pad


def check_group(group: str, values: dict) -> dict:
    """``values`` (every field of ``group``) checked and normalised; ValueError naming ``group.field``.

    A field the table does not know is passed through as it is (its dataclass checks it).
    """
    out = {}
    for name, check in SCHEMA[group].items():
        out[name] = check(f"{group}.{name}", values[name], out)
    return {**values, **out}


def _validate(obj, group: str) -> None:
    """A dataclass's ``__post_init__``: check every field, store the normalised values."""
    checked = check_group(group, {f.name: getattr(obj, f.name) for f in fields(obj)})
    for name, value in checked.items():
        object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class AnnealingParams:
    """The annealed particle filter (thesis 4.4).

    Each field's description (the ``Attributes`` section, added on import) is declared in
    :data:`PARAMETERS`.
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
    coarse_layers: int = 0
    coarse_factor: int = 2
    coarse_limbs: bool = False

    def __post_init__(self):
        _validate(self, "annealing")


_document(AnnealingParams, "annealing")


@dataclass(frozen=True)
class TransitionParams:
    """Re-seeding the particles around the last estimate for the next frame (thesis 4.4.4).

    Spreads are sized from the frame rate: ``σ = speed / fps`` per DOF.

    Each field's description (the ``Attributes`` section, added on import) is declared in
    :data:`PARAMETERS`.
    """

    angular_speed: float = 3.0
    root_angular_speed: float = 3.0
    linear_speed: float = 1.5
    wide_fraction: float = 0.2
    wide_factor: float = 3.0
    velocity: float = 0.0

    def __post_init__(self):
        _validate(self, "transition")


_document(TransitionParams, "transition")


@dataclass(frozen=True)
class PartitionParams:
    """Search-space partitioning (thesis 4.5.1).

    Each field's description (the ``Attributes`` section, added on import) is declared in
    :data:`PARAMETERS`.
    """

    scheme: str = "global"
    partitions: tuple = ()
    recovery: float = 0.0
    trunk_factor: float = 1.0
    proposals: bool = False
    restart: float = 0.0
    recovery_budget: int = 0

    def __post_init__(self):
        _validate(self, "partitioning")


_document(PartitionParams, "partitioning")


@dataclass(frozen=True)
class FilterParams:
    """Everything a tracking run is configured by.

    Each group must be its dataclass; the weighting group
    (:class:`core.measure.weight.WeightParams`, whose own checks are about
    ranges) is checked here against :data:`SCHEMA` as well, so a flag given
    as ``"no"`` is refused however the parameters were built.
    """

    weighting: WeightParams = field(default_factory=WeightParams)
    partitioning: PartitionParams = field(default_factory=PartitionParams)
    annealing: AnnealingParams = field(default_factory=AnnealingParams)
    transition: TransitionParams = field(default_factory=TransitionParams)

    def __post_init__(self):
        for name, klass in GROUPS.items():
            value = getattr(self, name)
            if not isinstance(value, klass):
                raise ValueError(f"{name} must be {klass.__name__}, got {_show(value)}")
        w = self.weighting
        current = {f.name: getattr(w, f.name) for f in fields(w)}
        checked = check_group("weighting", current)
        if any(type(checked[k]) is not type(current[k]) or checked[k] != current[k] for k in checked):
            object.__setattr__(self, "weighting", WeightParams(**checked))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["partitioning"]["partitions"] = [list(p) for p in self.partitioning.partitions]
        if d["weighting"]["part_weights"] is not None:
            d["weighting"]["part_weights"] = list(d["weighting"]["part_weights"])
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "FilterParams":
        """Build from a (possibly partial) dict of groups of fields, as ``to_dict`` writes it.

        A missing group or field, or a group given as ``None``, takes its
        default. Unknown groups and fields are errors naming them; every value
        is checked (:data:`SCHEMA`) before any dataclass is built. Raises
        ``ValueError`` only.
        """
        if not isinstance(d, dict):
            raise ValueError(f"filter parameters must be a mapping of groups, got {_show(d)}")
        unknown = [k for k in d if k not in GROUPS]
        if unknown:
            raise ValueError(
                f"unknown parameter group(s): {', '.join(sorted(map(str, unknown)))}; "
                f"the groups are {', '.join(GROUPS)}"
            )
        kwargs = {}
        for name, klass in GROUPS.items():
            values = d.get(name)
            values = {} if values is None else values
            if not isinstance(values, dict):
                raise ValueError(f"parameter group {name!r} must be a mapping of fields, got {_show(values)}")
            bad = [k for k in values if k not in _DEFAULTS[name]]
            if bad:
                raise ValueError(
                    f"unknown {name} parameter(s): {', '.join(sorted(map(str, bad)))}; "
                    f"the {name} parameters are {', '.join(_DEFAULTS[name])}"
                )
            kwargs[name] = klass(**check_group(name, {**_DEFAULTS[name], **values}))
        return cls(**kwargs)

    def with_annealing(self, **changes) -> "FilterParams":
        return replace(self, annealing=replace(self.annealing, **changes))


#: The groups of :class:`FilterParams`, by name, and their dataclasses.
GROUPS = {
    "weighting": WeightParams,
    "partitioning": PartitionParams,
    "annealing": AnnealingParams,
    "transition": TransitionParams,
}


def _defaults(klass) -> dict:
    return {f.name: f.default if f.default is not MISSING else f.default_factory() for f in fields(klass)}


#: Each group's field defaults (what a partial dict is completed with).
_DEFAULTS = {name: _defaults(klass) for name, klass in GROUPS.items()}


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
        initial pose (its wide search also starting from limb poses read off the
        voxels the rest of the body leaves unexplained), a motion prior carrying 70 % of the last change
        forward, and the body's orientation allowed to turn at 10 rad/s. It won on the walk, the kick and the dance
        (docs/accuracy.md); the thesis's setting stays one word away.
    """
    if name == "thesis":
        return FilterParams()
    if name == "wombat":
        return FilterParams(
            partitioning=PartitionParams(scheme="hierarchical", recovery=0.65, trunk_factor=2.0, proposals=True),
            annealing=AnnealingParams(particles=100, layers=7),
            transition=TransitionParams(velocity=0.7, root_angular_speed=10.0),
        )
    raise ValueError(f"unknown parameter preset {name!r}; presets: {', '.join(PRESETS)}")
