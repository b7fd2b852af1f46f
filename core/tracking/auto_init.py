"""The pose at a frame from its voxels alone: a start without truth (``--init auto``) and a re-start.

:func:`find_pose` searches the whole pose of a body in one observed frame, facing any direction, the
way a person would read it from the volume:

1. **Where and which way.** The root is put over the centre of the voxels of the torso's height band,
   at the height at which the model's top meets the volume's top (and one between that and a standing
   pelvis over the floor), facing each of :attr:`AutoParams.headings` headings round the vertical and
   the two of the horizontal spread's principal axis (PCA of the band's voxels: the shoulders' line).
   Each is weighed on the trunk alone, the limbs left out of the weighting.
2. **The trunk per heading.** The best few headings at least 40° apart, and each one's opposite
   (the trunk is nearly the same from the front and the back), are kept; the trunk (root, lumbar and
   thoracic DOFs) is annealed from each.
3. **The legs.** From every kept trunk, each leg is searched over its whole joint range down its chain
   (:func:`core.tracking.recovery.limb_steps`), and from poses read off the voxels the trunk leaves
   unexplained (:class:`core.tracking.proposals.LimbProposer`); the limbs not yet placed are left out
   of the weighting. The legs tell the front from the back (knees and feet bend one way) when they are
   bent: the best hypothesis by whole-body weight goes on, and the best facing the other way (more
   than 90° away), up to :attr:`AutoParams.keep`.
4. **The arms and the head** the same way, then :attr:`AutoParams.passes` passes of the hierarchical
   search over the whole body (the trunk, then each limb, each on its own parts).

The hypothesis that weighs most is the pose; :attr:`AutoPose.hypotheses` lists all that were finished
(heading, weight, state), best first. Known states (``hints``: a pose an adaptation found, the last
estimate of a re-started frame) join the finished ones and are refined the same way. The body is
assumed upright to within the trunk's search (about ±30° of lean): a person lying down or upside
down is not found.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from core.measure.weight import Observation, Scorer, combine
from core.model.body import Body
from core.model.kinematics import forward_kinematics
from core.tracking.apf import anneal
from core.tracking.params import FilterParams
from core.tracking.proposals import LimbProposer, unexplained_voxels
from core.tracking.recovery import limb_steps
from core.tracking.schemes import Partition, parts_of, tree_partitions
from core.tracking.search import SearchSpace, wrap_angles

#: The torso's height band, as fractions of the volume's height above its lowest voxel: its voxels
#: place the root in x and y and give the principal axis of the horizontal spread.
TORSO_BAND = (0.5, 0.8)
#: Least angle between two kept headings (radians): closer ones are the same hypothesis.
MIN_HEADING_GAP = np.radians(40.0)


@dataclass(frozen=True)
class AutoParams:
    """How wide :func:`find_pose` searches (its budget: about ``8000`` weighings with the defaults).

    Attributes
    ----------
    headings : int
        Headings tried round the vertical, evenly spaced (plus the two of the principal axis).
    trunks : int
        Distinct headings kept after the trunk-only scan; each is also tried facing the other way.
    keep : int
        Hypotheses kept after the legs for the arms, the head and the passes: the best by whole-body weight,
        the best facing the other way, then by weight.
    particles, layers : int
        Each annealing search of the trunk and of a limb's chain step.
    passes : int
        Hierarchical passes over the whole body at the end.
    """

    headings: int = 12
    trunks: int = 2
    keep: int = 2
    particles: int = 30
    layers: int = 4
    passes: int = 2

    def __post_init__(self):
        for name, lo in (("headings", 1), ("trunks", 1), ("keep", 1), ("particles", 2), ("layers", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"auto start: {name} must be a whole number >= {lo}, got {v!r}")
        if isinstance(self.passes, bool) or not isinstance(self.passes, (int, np.integer)) or self.passes < 0:
            raise ValueError(f"auto start: passes must be a whole number >= 0, got {self.passes!r}")


@dataclass(frozen=True)
class Hypothesis:
    """One finished hypothesis of :func:`find_pose`: the root's heading (degrees, the root's ``rz``
    for an upright body; the body faces ``(-sin, cos, 0)`` of it), its whole-body weight, its state and
    where it came from (``"scan"``, ``"pca"``, ``"opposite"``, ``"hint"``)."""

    heading_deg: float
    weight: float
    state: np.ndarray
    origin: str


@dataclass(frozen=True)
class AutoPose:
    """What :func:`find_pose` found.

    Attributes
    ----------
    state : (D,) ndarray
        The pose that weighs most (within the joint limits).
    weight : float
        Its whole-body weight (:meth:`core.measure.weight.Scorer.weigh`).
    hypotheses : tuple of Hypothesis
        Every finished hypothesis, best first (``hypotheses[0]`` is the pose).
    info : dict
        ``heading_deg``, ``origin``, ``weights`` (the finished hypotheses', best first),
        ``headings_deg`` (theirs), ``evaluations`` and ``seconds``: what ``meta["init"]`` records.
    """

    state: np.ndarray
    weight: float
    hypotheses: tuple
    info: dict = field(default_factory=dict)


class _Search:
    """One frame's search: the body's partitions, the scorer, the random stream, a count of weighings."""

    def __init__(self, body: Body, obs: Observation, params: FilterParams, scorer: Scorer, rng, auto: AutoParams):
        self.body, self.obs, self.params, self.scorer, self.rng, self.auto = body, obs, params, scorer, rng, auto
        self.space = SearchSpace(body.lower, body.upper, body.circular)
        groups = tree_partitions(body)
        self.trunk = Partition(groups[0][0], groups[0][1], parts_of(body, groups[0][1]))
        self.limbs = [Partition(n, m, parts_of(body, m)) for n, m in groups[1:]]
        n_points = np.diff(scorer.offsets)
        self.steps = {p.name: limb_steps(body, p, n_points) for p in self.limbs}
        self.proposer = _Proposer(body, scorer.raster.points, scorer.raster.segment)
        span = np.where(body.circular, 2 * np.pi, body.upper - body.lower)
        self.wide = np.minimum(0.25 * span, 0.6)  # a wide search's first spread per DOF
        self.local = np.where(body.dof_axis < 3, 0.03, 0.12)  # a refinement's first spread
        a = params.annealing
        n = auto.particles
        self.annealing = replace(a, particles=n, layers=auto.layers, elites=min(a.elites, n - 1), estimate="best")
        self.polish = replace(self.annealing, layers=max(1, auto.layers - 1))

    def weigh(self, X, parts=None, ignore=None) -> np.ndarray:
        """Weights of states ``X (N, D)`` on ``parts``; the segments in ``ignore`` claim no voxels."""
        c = self.scorer.state_counts(self.obs, X)
        if ignore is not None and ignore.any():
            c = replace(c, hits_first=np.where(ignore, 0, c.hits_first), hits_any=np.where(ignore, 0, c.hits_any))
        return combine(c, self.scorer.params, parts)

    def anneal(self, S, dofs, parts, ignore, sigma, annealing):
        return anneal(lambda X: self.weigh(X, parts, ignore), S, self.space.only(dofs), sigma, annealing, self.rng).best

    def around(self, q, dofs, sigma, n) -> np.ndarray:
        """``n`` particles about ``q`` moving ``dofs`` (the first is ``q``)."""
        S = q + self.rng.normal(size=(n, len(q))) * np.where(dofs, sigma, 0.0)
        S[0] = q
        return self.space.limit(S)

    # -- the steps ------------------------------------------------------------------------------------
    def placed(self, q, heading: float, height: float, centre) -> np.ndarray:
        """``q`` turned to ``heading`` (its other root rotations upright) and moved so that its top is at
        ``height`` and its root over ``centre`` (x, y)."""
        b = self.body
        q = q.copy()
        for k, v in ((3, 0.0), (4, 0.0), (5, heading)):
            if b.dof_index[0, k] >= 0:
                q[b.dof_index[0, k]] = v
        T, _ = forward_kinematics(b, q)
        top = _top(self.scorer, T)
        shift = np.array([centre[0] - T[0, 0, 3], centre[1] - T[0, 1, 3], height - top])
        local = b.anchor_R[0].T @ shift
        for k in range(3):
            if b.dof_index[0, k] >= 0:
                q[b.dof_index[0, k]] += local[k]
        return self.space.clip(q)

    def trunk_scan(self) -> list[tuple[float, np.ndarray, str]]:
        """The scan over headings: the best :attr:`AutoParams.trunks` distinct headings' annealed trunks
        and their opposites, as ``(heading, state, origin)``."""
        b, obs = self.body, self.obs
        X = obs.origin + obs.voxel_size * np.argwhere(obs.occupancy)
        z0, z1 = X[:, 2].min(), X[:, 2].max()
        band = (X[:, 2] >= z0 + TORSO_BAND[0] * (z1 - z0)) & (X[:, 2] <= z0 + TORSO_BAND[1] * (z1 - z0))
        B = X[band] if band.sum() >= 3 else X
        centre = B[:, :2].mean(axis=0)
        rest = b.rest_state()
        T, _ = forward_kinematics(b, rest)
        standing = z0 + (_top(self.scorer, T) - (_bottom(self.scorer, T)))  # the model standing on the floor
        heights = (z1, standing, 0.5 * (z1 + standing))  # its top at the volume's; its feet on the floor
        headings = [(2 * np.pi * k / self.auto.headings, "scan") for k in range(self.auto.headings)]
        if len(B) >= 3:
            w, v = np.linalg.eigh(np.cov((B[:, :2] - centre).T))
            axis = v[:, int(np.argmax(w))]  # the shoulders' line: the body faces across it
            facing = np.arctan2(axis[1], axis[0])  # the heading whose x axis (the left-right) is ``axis``
            headings += [(facing, "pca"), (facing + np.pi, "pca")]
        ignore = ~self.trunk.parts
        S = np.array([self.placed(rest, h, z, centre) for h, _ in headings for z in heights])
        w = self.weigh(S, self.trunk.parts, ignore).reshape(len(headings), len(heights))
        order = np.argsort(-w.max(axis=1), kind="stable")
        chosen = []
        for i in order:
            h = headings[i][0]
            if all(abs(wrap_angles(h - headings[j][0])) >= MIN_HEADING_GAP for j in chosen):
                chosen.append(int(i))
            if len(chosen) == self.auto.trunks:
                break
        out = []
        for i in chosen:
            q = S[i * len(heights) + int(np.argmax(w[i]))]
            for turn, origin in ((0.0, headings[i][1]), (np.pi, "opposite")):
                r = q.copy()
                rz = b.dof_index[0, 5]
                if rz >= 0:
                    r[rz] = wrap_angles(r[rz] + turn)
                sigma = np.where(b.dof_segment == 0, np.where(b.dof_axis < 3, 0.06, 0.25), 0.15)
                best = self.anneal(
                    self.around(r, self.trunk.dofs, sigma, self.annealing.particles),
                    self.trunk.dofs,
                    self.trunk.parts,
                    ignore,
                    sigma,
                    self.annealing,
                )
                out.append((float(wrap_angles(headings[i][0] + turn)), best, origin))
        return out

    def limb(self, q, limb: Partition, ignore) -> np.ndarray:
        """``q`` with ``limb`` searched over its whole range down its chain, and from the voxel proposals,
        each polished; the segments in ``ignore`` left out of the weighting."""
        a = self.annealing
        ignore = ignore & ~limb.parts
        cand = q.copy()
        for step in self.steps[limb.name]:
            S = np.repeat(cand[None], a.particles, axis=0)
            S[1:, step.dofs] = self.space.random(self.rng, a.particles - 1)[:, step.dofs]
            cand = np.where(step.dofs, self.anneal(S, step.dofs, step.parts, ignore, self.wide, a), cand)
        self.proposer.skip = ignore
        # the wide search's own start (``q``) competed in it already
        candidates = [cand] + [self.space.clip(p) for p in self.proposer.propose(self.obs, q, limb.parts, limb.dofs)]
        polished = [
            self.anneal(
                self.around(c, limb.dofs, self.local, a.particles),
                limb.dofs,
                limb.parts,
                ignore,
                self.local,
                self.polish,
            )
            for c in candidates
        ]
        if len(polished) == 1:
            return polished[0]
        w = self.weigh(np.stack(polished), limb.parts, ignore)
        return polished[int(np.argmax(w))]

    def hierarchical_pass(self, q) -> np.ndarray:
        """One pass of local searches down the tree: the trunk, then each limb, on its own parts."""
        for part in [self.trunk] + self.limbs:
            S = self.around(q, part.dofs, self.local, self.annealing.particles)
            q = np.where(part.dofs, self.anneal(S, part.dofs, part.parts, None, self.local, self.polish), q)
        return q


class _Proposer(LimbProposer):
    """:class:`LimbProposer` whose unexplained voxels leave out the limbs not yet placed too (``skip``)."""

    skip = None

    def unexplained(self, obs, T, parts):
        skip = parts if self.skip is None else (np.asarray(parts, bool) | self.skip)
        return unexplained_voxels(obs, self.points, self.segment, T, skip)


def _world(scorer: Scorer, T) -> np.ndarray:
    seg = scorer.raster.segment
    Ts = T[seg]
    return np.einsum("pij,pj->pi", Ts[:, :3, :3], scorer.raster.points) + Ts[:, :3, 3]


def _top(scorer: Scorer, T) -> float:
    return float(_world(scorer, T)[:, 2].max())


def _bottom(scorer: Scorer, T) -> float:
    return float(_world(scorer, T)[:, 2].min())


def _heading(body: Body, q) -> float:
    i = body.dof_index[0, 5]
    return float(np.degrees(wrap_angles(q[i]))) if i >= 0 else 0.0


def find_pose(
    body: Body,
    obs: Observation,
    params: FilterParams,
    seed: int = 0,
    hints=(),
    scorer: Scorer | None = None,
    auto: AutoParams = AutoParams(),
    search: bool = True,
) -> AutoPose:
    """The pose of ``body`` in the observed frame ``obs``, from its voxels alone (see the module's text).

    Parameters
    ----------
    body : Body
    obs : Observation
        The frame (:func:`core.measure.weight.observe`); at least one occupied voxel.
    params : FilterParams
        Its ``weighting`` weighs the poses, its ``annealing`` the searches' resampling and diffusion
        (particles and layers: ``auto``'s).
    seed : int
        Seed of the search's random stream (results are reproducible).
    hints : sequence of (D,) arrays
        Known poses that compete too (refined by the same final passes).
    scorer : Scorer, optional
        The scorer of ``body`` at ``obs`` 's voxel size (default: a new one of ``params.weighting``).
    auto : AutoParams
        How wide it searches.
    search : bool
        Search afresh (steps 1-4); ``False``: only refine the ``hints`` (at least one) by the passes.
    """
    t0 = time.perf_counter()
    if obs.n_occupied == 0:
        raise ValueError("auto start: the frame has no occupied voxels to find the body in")
    if not search and not len(hints):
        raise ValueError("auto start: without a search it needs a known pose (hints) to refine")
    scorer = Scorer(body, obs.voxel_size, params.weighting) if scorer is None else scorer
    evals0 = scorer.evaluations
    s = _Search(body, obs, params, scorer, np.random.default_rng(seed), auto)
    finished = _search_afresh(s) if search else []
    finished += [(body.clip(np.asarray(h, dtype=float)), "hint") for h in hints]
    for _ in range(auto.passes):
        finished = [(s.hierarchical_pass(q), o) for q, o in finished]
    w = s.weigh(np.stack([q for q, _ in finished]))
    ranked = np.argsort(-w, kind="stable")
    hyps = tuple(
        Hypothesis(_heading(body, finished[k][0]), float(w[k]), finished[k][0], finished[k][1]) for k in ranked
    )
    best = hyps[0]
    info = {
        "heading_deg": round(best.heading_deg, 1),
        "origin": best.origin,
        "weights": [round(h.weight, 4) for h in hyps],
        "headings_deg": [round(h.heading_deg, 1) for h in hyps],
        "evaluations": int(scorer.evaluations - evals0),
        "seconds": round(time.perf_counter() - t0, 3),
    }
    return AutoPose(best.state.copy(), best.weight, hyps, info)


def _search_afresh(s: _Search) -> list:
    """Steps 1-4 of the module's text but the passes: ``[(state, origin)]`` of the kept hypotheses."""
    body = s.body
    legs = [p for p in s.limbs if len(s.steps[p.name]) > 1 and _hangs_below(body, p)]
    others = [p for p in s.limbs if not any(p is q for q in legs)]
    limb_segments = np.zeros(body.n_segments, bool)
    for p in s.limbs:
        limb_segments |= p.parts
    found = []  # 1-2: headings, trunks; 3: the legs on every trunk
    for _h, q, origin in s.trunk_scan():
        ignore = limb_segments.copy()
        for p in legs:
            q = s.limb(q, p, ignore)
            ignore &= ~p.parts
        found.append((q, origin))
    w = s.weigh(np.stack([q for q, _ in found]))
    finished = []  # 4: the arms and the head on the best, and on the best facing the other way
    for i in _distinct(w, [_heading(body, q) for q, _ in found], s.auto.keep):
        q, origin = found[int(i)]
        ignore = np.zeros(body.n_segments, bool)
        for p in others:
            ignore |= p.parts
        for p in others:
            q = s.limb(q, p, ignore)
            ignore &= ~p.parts
        finished.append((q, origin))
    return finished


def _distinct(weights, headings_deg, keep: int) -> list[int]:
    """``keep`` indices by weight, the second the best facing more than 90° away from the first (the legs
    may fit both ways: the arms and the head decide), then the rest by weight."""
    order = [int(i) for i in np.argsort(-np.asarray(weights), kind="stable")]
    chosen = order[:1]
    away = [i for i in order[1:] if abs((headings_deg[i] - headings_deg[order[0]] + 180.0) % 360.0 - 180.0) > 90.0]
    if away and keep > 1:
        chosen.append(away[0])
    chosen += [i for i in order if i not in chosen]
    return chosen[:keep]


def _hangs_below(body: Body, limb: Partition) -> bool:
    """Whether ``limb`` hangs downwards from the trunk in the rest pose (a leg, not an arm or the head)."""
    T, P = forward_kinematics(body, body.rest_state())
    segs = np.flatnonzero(limb.parts)
    pts = [j for j in range(body.n_points) if body.point_segment[j] in segs]
    return bool(pts) and float(np.mean(P[pts, 2])) < float(T[0, 2, 3])


__all__ = ["AutoParams", "AutoPose", "Hypothesis", "find_pose"]
