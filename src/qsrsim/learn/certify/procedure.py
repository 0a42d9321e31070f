"""The certification procedure on any sampler and labeller: round 1 over
the limits, round 2 inside the straddle region, the proposal, and the
test on releases drawn inside the candidate region
(:func:`explore_and_certify`).

``qsrsim run`` runs it with a labeller of datasets on disk
(:func:`qsrsim.pipeline.stages.certified_safe`), the guarantee test with
a synthetic one; both over the stages of
:func:`~qsrsim.learn.certify.budget.plan_stages`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from qsrsim.core.params import UNIT_SCALE
from qsrsim.core.stats import ALPHA
from qsrsim.learn.box_fit import LEAF_SIZES
from qsrsim.learn.boxes import SafeBoxes, box_mask
from qsrsim.learn.certify.exploration import straddle_region
from qsrsim.learn.certify.proposal import propose
from qsrsim.learn.certify.region import MC_DRAWS, Region, block_seed, draw_in_region
from qsrsim.learn.certify.verdict import certify_boxes

STREAM_EXPLORE, STREAM_CERTIFY, STREAM_MASS = 2, 3, 4
"""Stream ids of the draws: round 2 and the certification inside their
regions (the ``salt`` of :func:`draw_in_region`), and the mass draws
(block 0 of stream 4)."""


@dataclass(frozen=True)
class StageSeeds:
    """The seed of each stage's draws: ``explore1`` (the sampler's own
    seed of round 1), ``explore2``, ``certify`` and ``mass`` (the streams
    :data:`STREAM_EXPLORE`, :data:`STREAM_CERTIFY`, :data:`STREAM_MASS`
    of their seeds)."""

    explore1: int
    explore2: int
    certify: int
    mass: int


@dataclass(frozen=True)
class Batch:
    """Releases the procedure asks its ``label`` step for.

    ``kind`` is ``"explore1"`` (over the limits), ``"explore2"`` (inside
    the straddle region) or ``"certify"`` (inside the candidate region);
    ``draw(k, seed)`` gives ``(k, 12)`` SI states, row i the same for any
    k > i (the sampler, or the sampler conditioned on ``region``); ``n``
    usable releases of ``seed`` are asked for.
    """

    kind: str
    n: int
    seed: int
    draw: Callable[[int, int], np.ndarray]
    region: Region | None = None


@dataclass
class Releases:
    """What the ``label`` step gives back: ``X`` (k, 12) SI states, ``y``
    (k,) 1 desired, 0 undesired, nan unusable; ``source``: how the
    records name these releases (empty: unnamed); ``data``: whatever the
    step keeps of them (a run's :class:`~qsrsim.sample.dataset.TrainingData`)."""

    X: np.ndarray
    y: np.ndarray
    source: str = ""
    data: object = None


class OneOutcome(ValueError):
    """Round 1 found a single outcome: no box model can be fitted."""


def in_memory(label_states: Callable[[np.ndarray], np.ndarray]) -> Callable[[Batch], Releases]:
    """A ``label`` step from a labeller of states: ``label_states`` maps
    (k, 12) SI states to (k,) labels (nan for unusable)."""
    def label(batch: Batch) -> Releases:
        X = np.asarray(batch.draw(batch.n, batch.seed))
        return Releases(X, np.asarray(label_states(X), dtype=float))
    return label


def region_sampler(sample, region: Region, stream: int, unit_scale: int = UNIT_SCALE):
    """``(k, seed) -> states`` of ``sample`` conditioned on ``region``
    (:func:`draw_in_region` on ``stream``)."""
    def draw(k: int, seed: int) -> np.ndarray:
        states, _ = draw_in_region(sample, region.contains, k, seed, stream,
                                   unit_scale=unit_scale)
        return states
    return draw


def usable_ints(rounds, unit_scale: int = UNIT_SCALE) -> tuple[np.ndarray, np.ndarray]:
    """The usable releases of ``rounds`` (:class:`Releases` or anything with
    ``X`` and ``y``), stacked: integer states and 0/1 labels."""
    Xs, ys = [], []
    for r in rounds:
        y = np.asarray(r.y, dtype=float)
        ok = ~np.isnan(y)
        if ok.any():
            Xs.append(np.rint(np.asarray(r.X, dtype=np.float64)[ok] * unit_scale)
                      .astype(np.int64))
            ys.append(y[ok].astype(int))
    if not Xs:
        return np.zeros((0, 12), dtype=np.int64), np.zeros(0, dtype=int)
    return np.vstack(Xs), np.concatenate(ys)


@dataclass
class Outcome:
    """What :func:`explore_and_certify` found: the model (its ``rank`` and
    ``certification`` set), the proposal's prediction, the draws spent and
    the :class:`Releases` of each labelled stage, in order."""

    model: SafeBoxes
    rank: np.ndarray
    prediction: dict
    certification: dict
    spent: dict = field(default_factory=dict)
    rounds: list = field(default_factory=list)

    @property
    def certified(self) -> np.ndarray:
        """Mask of the boxes certified safe."""
        r = np.asarray(self.rank)
        k = self.certification["prefix"]
        return (r > 0) & (r <= k)

    def allows(self, X, features=None) -> np.ndarray:
        """(n,) bool: the integer states ``X`` that the certified boxes hold
        (``features`` as for :meth:`SafeBoxes.box_of`)."""
        return box_mask(self.model.box_of(X, features), self.certified)


def explore_and_certify(sample, label, limits_int, stages, seeds: StageSeeds, target: float,
                        alpha: float = ALPHA, touchdown_at=None, leaf_sizes=LEAF_SIZES,
                        mc_draws: int = MC_DRAWS, certify_on_exploration: bool = False,
                        proposer: str = "auto", unit_scale: int = UNIT_SCALE) -> Outcome:
    """The whole procedure over the ``stages`` of a budget.

    sample : (k, seed) -> (k, 12) SI states
        The sampler over the limits.
    label : (Batch) -> Releases
        Draws and labels a :class:`Batch` (e.g. :func:`in_memory`).
    stages
        Sizes ``explore1``, ``explore2`` and ``certify``
        (:func:`~qsrsim.learn.certify.budget.plan_stages`).
    seeds : StageSeeds

    Round 1 draws ``stages.explore1`` releases over the limits; round 2
    ``stages.explore2`` inside the straddle region of round 1
    (:func:`straddle_region`; none when it has no box); ``mc_draws``
    unsimulated draws measure each box's mass; :func:`propose` proposes the
    candidate region from the exploration rows alone; ``stages.certify``
    releases drawn inside it are tested (:func:`certify_boxes`).
    ``certify_on_exploration`` is the deliberately wrong variant, for the
    guarantee test: the proposal is fitted and scored on all exploration
    rows, and the region is tested on the same rows that chose it.
    ``proposer``: see :func:`propose`.  Raises :class:`OneOutcome` when
    round 1 holds one outcome only.
    """
    explored = [label(Batch("explore1", stages.explore1, seeds.explore1, sample))]
    Xe, ye = usable_ints(explored, unit_scale)
    if len(set(ye.tolist())) < 2:
        raise OneOutcome("exploration found a single outcome")
    if stages.explore2:
        reg = straddle_region(Xe, ye, limits_int, target, touchdown_at, leaf_sizes)
        if reg is not None:
            draw = region_sampler(sample, reg, STREAM_EXPLORE, unit_scale)
            explored.append(label(Batch("explore2", stages.explore2, seeds.explore2, draw, reg)))
            Xe, ye = usable_ints(explored, unit_scale)
    mc = np.rint(np.asarray(sample(mc_draws, block_seed(seeds.mass, STREAM_MASS, 0)),
                            dtype=np.float64) * unit_scale).astype(np.int64)
    sb, rank, pred = propose(Xe, ye, limits_int, mc, stages.certify, target, alpha,
                             touchdown_at, leaf_sizes,
                             source=", ".join(r.source for r in explored if r.source),
                             honest=not certify_on_exploration, proposer=proposer)
    region = Region(sb, rank)
    rounds = list(explored)
    if certify_on_exploration:
        inside = region.contains(Xe)
        Xc, yc, source = Xe[inside], ye[inside], ""
    else:
        draw = region_sampler(sample, region, STREAM_CERTIFY, unit_scale)
        rounds.append(label(Batch("certify", stages.certify, seeds.certify, draw, region)))
        Xc, yc = usable_ints(rounds[-1:], unit_scale)
        source = rounds[-1].source
    cert = certify_boxes(sb, rank, Xc, yc, pred["start"], target, alpha, source=source)
    sb.rank, sb.certification = [int(v) for v in rank], cert
    return Outcome(sb, rank, pred, cert, {"explore": int(len(ye)), "certify": int(len(yc))},
                   rounds)
