"""Partition schemes: which DOFs are searched together, in which order (thesis 4.5.1).

A scheme turns a body into its :class:`Partition` s, each a set of DOFs and
the parts they are weighed on, searched in order; every DOF is in exactly
one. The schemes are objects registered by name in :data:`SCHEMES` (the
names of ``partitioning.scheme``): :class:`GlobalScheme` (all DOFs at once),
:class:`ThesisScheme` (fig. 4.8), :class:`HierarchicalScheme` (down the tree)
and :class:`CustomScheme` (lists of DOF names). When the search is
partitioned, the trunk — the first partition holding the root's DOFs —
anneals ``trunk_factor`` times as many layers (:meth:`Partition.annealing`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from core.model.body import Body
from core.tracking.params import AnnealingParams, FilterParams, PartitionParams
from core.tracking.registry import Registry

#: thesis fig. 4.8: the torso with upper arms and thighs first, then the rest
THESIS_FIRST_PARTITION = ("root", "lumbar", "thoracic", "shoulder_l", "shoulder_r", "hip_l", "hip_r")


@dataclass(frozen=True)
class Partition:
    """DOFs searched together (``dofs (D,) bool``), the parts they are weighed on (``parts (S,) bool``;
    ``None``: the whole body) and the factor on the annealing layers of its search."""

    name: str
    dofs: np.ndarray
    parts: np.ndarray | None
    layer_factor: float = 1.0

    def annealing(self, a: AnnealingParams) -> AnnealingParams:
        """The annealing of this partition's search: ``a`` with its layers times :attr:`layer_factor`
        (rounded half up, at least one)."""
        return replace(a, layers=max(1, int(self.layer_factor * a.layers + 0.5))) if self.layer_factor != 1.0 else a


def names_to_mask(body: Body, names: Sequence[str], what: str) -> np.ndarray:
    """``(D,) bool`` of the DOFs named (a joint's name means all its DOFs); ``ValueError`` naming ``what``."""
    mask = np.zeros(body.n_dofs, bool)
    joints = {n.split(".", 1)[0] for n in body.dof_names}
    for n in names:
        if n in body.dof_names:
            mask[body.dof(n)] = True
        elif n in joints:
            mask |= np.array([d.split(".", 1)[0] == n for d in body.dof_names])
        else:
            raise ValueError(f"{what}: {n!r} is neither a DOF nor a joint of body {body.name!r}")
    return mask


def parts_of(body: Body, dofs: np.ndarray) -> np.ndarray:
    """Segments a partition is weighed on: those carrying one of its DOFs, and the DOF-less
    segments hanging from them."""
    own = np.zeros(body.n_segments, bool)
    own[np.unique(body.dof_segment[dofs])] = True
    has_dofs = np.zeros(body.n_segments, bool)
    has_dofs[np.unique(body.dof_segment)] = True
    for s in range(body.n_segments):
        p = body.parents[s]
        if not has_dofs[s] and p >= 0 and own[p]:
            own[s] = True
    return own


def tree_partitions(body: Body) -> list[tuple[str, np.ndarray]]:
    """The hierarchical scheme's DOF groups: the trunk, then every limb hanging from it, in tree order.

    The trunk is every segment that branches (two or more children) and
    everything above one; each remaining subtree hanging from the trunk is a
    limb (for the default model: the head, both arms with their clavicles,
    both legs).
    """
    children = [body.children(i) for i in range(body.n_segments)]
    branching = {i for i in range(body.n_segments) if len(children[i]) >= 2} or {0}
    trunk = set()
    for b in branching:
        t = b
        while t >= 0:
            trunk.add(t)
            t = int(body.parents[t])
    out = [("trunk", np.isin(body.dof_segment, sorted(trunk)))]
    for s in sorted(trunk):
        for c in children[s]:
            if c in trunk:
                continue
            limb = body.subtree(c)
            out.append((body.segment_names[c], np.isin(body.dof_segment, limb)))
    return [(n, m) for n, m in out if m.any()]


@dataclass(frozen=True)
class Scheme:
    """A partition scheme: :meth:`groups` names the DOF groups, :meth:`partitions` makes them partitions.

    ``trunk_factor``: the layers factor of the trunk (the first partition holding the
    root's DOFs) when there are two partitions or more.
    """

    trunk_factor: float = 1.0

    @classmethod
    def from_params(cls, p: PartitionParams) -> "Scheme":
        return cls(trunk_factor=p.trunk_factor)

    def groups(self, body: Body) -> list[tuple[str, np.ndarray]]:
        """``(name, dofs (D,) bool)`` per partition, in search order."""
        raise NotImplementedError

    def partitions(self, body: Body) -> list[Partition]:
        """The partitions of ``body`` (empty groups dropped), each weighed on its own parts."""
        out = [Partition(n, m, parts_of(body, m)) for n, m in self.groups(body) if m.any()]
        root = body.dof_segment == 0
        trunk = next((k for k, p in enumerate(out) if p.dofs[root].any()), None)
        if len(out) > 1 and trunk is not None:
            out[trunk] = replace(out[trunk], layer_factor=self.trunk_factor)
        return out


@dataclass(frozen=True)
class GlobalScheme(Scheme):
    """All DOFs at once, weighed on the whole body (the thesis's global search)."""

    def groups(self, body: Body) -> list[tuple[str, np.ndarray]]:
        return [("global", np.ones(body.n_dofs, bool))]

    def partitions(self, body: Body) -> list[Partition]:
        return [Partition(n, m, None) for n, m in self.groups(body)]


@dataclass(frozen=True)
class ThesisScheme(Scheme):
    """Thesis fig. 4.8: the torso with upper arms and thighs (:data:`THESIS_FIRST_PARTITION`), then the rest."""

    def groups(self, body: Body) -> list[tuple[str, np.ndarray]]:
        first = names_to_mask(body, THESIS_FIRST_PARTITION, "thesis partition")
        return [("torso+upper limbs", first), ("rest", ~first)]


@dataclass(frozen=True)
class HierarchicalScheme(Scheme):
    """Down the tree: the trunk, then each limb (and the head) on its own parts (:func:`tree_partitions`)."""

    def groups(self, body: Body) -> list[tuple[str, np.ndarray]]:
        return tree_partitions(body)


@dataclass(frozen=True)
class CustomScheme(Scheme):
    """Lists of DOF (or joint) names, searched in order; the DOFs none names form a last partition."""

    names: tuple = ()

    @classmethod
    def from_params(cls, p: PartitionParams) -> "CustomScheme":
        return cls(trunk_factor=p.trunk_factor, names=p.partitions)

    def groups(self, body: Body) -> list[tuple[str, np.ndarray]]:
        masks = [names_to_mask(body, g, f"partition {i + 1}") for i, g in enumerate(self.names)]
        names = [f"partition {i + 1}" for i in range(len(masks))]
        overlap = np.sum(masks, axis=0)
        if np.any(overlap > 1):
            dup = [body.dof_names[i] for i in np.flatnonzero(overlap > 1)]
            raise ValueError(f"DOFs in more than one partition: {', '.join(dup)}")
        if np.any(overlap == 0):  # the rest forms a last partition
            masks.append(overlap == 0)
            names.append("rest")
        return list(zip(names, masks))


#: every partition scheme by name (``partitioning.scheme``): ``SCHEMES[name].from_params(p)``
SCHEMES = Registry(
    "partition scheme",
    {"global": GlobalScheme, "thesis": ThesisScheme, "hierarchical": HierarchicalScheme, "custom": CustomScheme},
)


def scheme_of(p: PartitionParams) -> Scheme:
    """The scheme ``p`` names, with its trunk factor (and, for ``custom``, its partitions)."""
    return SCHEMES[p.scheme].from_params(p)


def resolve_partitions(body: Body, params: FilterParams) -> list[Partition]:
    """The partitions of ``params.partitioning`` for ``body`` (every DOF in exactly one)."""
    return scheme_of(params.partitioning).partitions(body)
