"""The candidate region from exploration data alone: which proposer
proposes it (:data:`PROPOSERS`, :func:`propose`)."""

from __future__ import annotations

import numpy as np

from qsrsim.core.stats import ALPHA
from qsrsim.learn.box_fit import LEAF_SIZES
from qsrsim.learn.boxes import SafeBoxes
from qsrsim.learn.certify.boosted import propose_boosted
from qsrsim.learn.certify.trees import propose_trees

PROPOSERS = ("auto", "boosted", "trees")
"""What may propose the candidate region (:func:`propose`)."""


def propose(X, y, limits_int, mc_X, n_cert: int, target: float,
            alpha: float = ALPHA, touchdown_at=None, leaf_sizes=LEAF_SIZES,
            source: str = "", peel: float | None = None,
            honest: bool = True, extend: bool = True,
            prior: bool = True, proposer: str = "auto",
            tail_floor: float | None = None) -> tuple[SafeBoxes, np.ndarray, dict]:
    """The candidate region from exploration data alone.

    ``proposer``:

    * ``"auto"`` (the default): :func:`propose_boosted`'s region when its
      own scoring rows predict that some prefix passes (``planned_boxes``
      > 0), else the trees' (their ``candidates`` then start with the
      boosted one's figures).  On smooth success functions (the scenes of
      ``scenes/``) the boosted score's level sets certify more; on a
      success that steps along one or two parameters, among ten that do
      not matter, the boosted score is noisier than one tree and often
      predicts no pass, and the trees take over.
    * ``"boosted"``: :func:`propose_boosted` alone.
    * ``"trees"``: the family of trees of :func:`propose_trees` (``leaf_sizes``,
      ``peel``, ``extend`` and ``prior`` are theirs).

    X : (n, 12) int, y : (n,) 0/1
        Exploration releases (every round).
    mc_X : (m, 12) int
        Releases drawn by the sampler, not simulated: they measure each
        box's mass under the sampler.
    n_cert : int
        Certification draws to come (they decide how large a region can
        pass).
    tail_floor : float, optional
        :func:`propose_boosted`'s floor for the boxes past the prefix
        predicted to pass (default: the target).

    Returns ``(model, rank, prediction)``: the winner, the rank of each of
    its boxes (0: not in the region) and what the exploration predicts
    (``start``: the first prefix length to test).
    """
    if proposer not in PROPOSERS:
        raise ValueError(f"proposer must be one of {PROPOSERS}, got {proposer!r}")
    boosted = []
    if proposer in ("auto", "boosted"):
        out = propose_boosted(X, y, limits_int, mc_X, n_cert, target, alpha, touchdown_at,
                              source=source, honest=honest, tail_floor=tail_floor)
        if proposer == "boosted" or out[2]["planned_boxes"] > 0:
            return out
        boosted = out[2]["candidates"]
    return propose_trees(X, y, limits_int, mc_X, n_cert, target, alpha, touchdown_at,
                         leaf_sizes, source=source, peel=peel, honest=honest, extend=extend,
                         prior=prior, candidates=boosted)
