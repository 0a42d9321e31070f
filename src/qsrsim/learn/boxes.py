"""The box model of the default ``allowed/3``: integer boxes of release
states, each with its measured success, some of them safe.

A :class:`SafeBoxes` holds per box an integer interval ``Lo .. Hi`` of each
feature (the twelve parameters, clipped to the step-2 limits, then the
derived touchdown features of :mod:`qsrsim.world.touchdown` when it uses
them), the training releases in it and its *score*: the Wilson 95 % lower
bound of its desired share, in permille (:func:`score_permille`).  Which
boxes are safe is decided by a calibrated score threshold or, for a
certified model, by the prefix of ranked boxes that the test certified.
The default ``allowed/3`` of ``logic/allowed.lp`` holds exactly when a
state lies in a safe box (``logic/safe_boxes.lp``); :meth:`SafeBoxes.predict`
is the same rule in Python, on the same integers (inputs are integers, the
states of ``allowed``; boxes compare ``Lo <= v <= Hi`` like ASP).  The model
is grown and calibrated by :mod:`qsrsim.learn.box_fit`; its ASP facts and
JSON section are written by :mod:`qsrsim.learn.box_records`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from qsrsim.core.stats import wilson_interval
from qsrsim.learn.box_records import boxes_asp, boxes_dict, check_boxes
from qsrsim.world.touchdown import (
    CLEAR_FEATURE,
    MARGIN_FEATURE,
    TOUCHDOWN_FEATURES,
    touchdown,
    touchdown_clearance,
    touchdown_margin,
)

__all__ = ["SafeBoxes", "score_permille", "box_mask", "DEFAULT_MIN_LEAF"]

DEFAULT_MIN_LEAF = 25
"""``min_samples_leaf`` of a single tree (:func:`qsrsim.learn.box_fit.fit_safe_boxes`)."""


def score_permille(k, n) -> list[int]:
    """Each box's score: the Wilson 95 % lower bound of its desired share
    ``k / n`` in permille, rounded down (0 for a box without rows)."""
    lower, _ = wilson_interval(k, n)
    return np.floor(np.where(np.asarray(n) > 0, lower, 0.0) * 1000 + 1e-9).astype(int).tolist()


def box_mask(box, flags) -> np.ndarray:
    """(n,) bool: the states whose box (``box``, -1 for none, as
    :meth:`SafeBoxes.box_of` gives) is one that ``flags`` marks."""
    box = np.asarray(box)
    return (box >= 0) & np.asarray(flags, dtype=bool)[np.maximum(box, 0)]


@dataclass
class SafeBoxes:
    """The box model of the default ``allowed/3`` (integer units).

    Attributes
    ----------
    limits : list of [int, int]
        Integer step-2 limits per parameter (``ceil(lo)``, ``floor(hi)``).
    boxes : list of list of [int, int]
        Per box, per feature, ``Lo .. Hi`` (inside ``limits``; then, with
        ``touchdown``, the ``td_x``, ``td_y`` (and ``td_margin``) bounds
        inside its ranges).
    train_n, train_desired : list of int
        Training instances in each box, and how many were desired.
    score_permille : list of int
        ``floor(1000 * Wilson lower bound)`` of each box's training share.
    threshold_permille : int or None
        Boxes with ``score >= threshold`` are safe; ``None``: none is.
    target : float
        Target precision (a Wilson lower bound on the calibration data).
    calibration : dict
        ``n`` (calibration instances), ``allowed``, ``desired``, ``lower``
        (Wilson lower bound of their precision), ``source``.
    min_samples_leaf : int
    touchdown : dict or None
        ``height`` (mm), ``gravity`` (mm/s²) and ``limits`` (the ranges of
        ``td_x``, ``td_y`` over the limits) when the boxes also bound the
        touchdown point (:func:`~qsrsim.world.touchdown.touchdown`); with
        ``edges`` (the outline's half-planes,
        :func:`~qsrsim.world.touchdown.outline_edges`) also ``td_margin``,
        its range the third row of ``limits``; with ``clutter`` too (per
        clutter body the half-planes of its footprint) also ``td_clear``,
        the fourth row.
        None: the twelve parameters only.
    """

    limits: list
    boxes: list
    train_n: list
    train_desired: list
    score_permille: list
    threshold_permille: int | None
    target: float
    calibration: dict = field(default_factory=dict)
    min_samples_leaf: int = DEFAULT_MIN_LEAF
    touchdown: dict | None = None
    failure_weight: float = 1.0
    rank: list | None = None
    """Per box its place in the certification's candidate region (1 first,
    0 outside it); None for a box model calibrated by a score threshold."""
    certification: dict | None = None
    """The test of the candidate region (:func:`qsrsim.learn.certify.
    certify_boxes`): ``prefix`` (how many ranked boxes are certified; 0:
    none), ``draws``, ``desired``, ``lower``, ``alpha``, ``attempts``,
    per box ``box_draws`` / ``box_desired``, ``region`` (its digest)...
    When present it decides which boxes are safe, not the threshold."""

    # ------------------------------------------------------------ derived
    @property
    def safe(self) -> np.ndarray:
        """Boolean mask of the safe boxes."""
        s = np.asarray(self.score_permille, dtype=np.int64)
        if self.certification is not None:
            r = np.asarray(self.rank, dtype=np.int64)
            k = int(self.certification.get("prefix", 0))
            return (r >= 1) & (r <= k)
        if self.threshold_permille is None:
            return np.zeros(s.shape, dtype=bool)
        return s >= self.threshold_permille

    @property
    def derived(self) -> list[str]:
        """Names of the features after the twelve parameters (maybe none)."""
        if not self.touchdown:
            return []
        out = list(TOUCHDOWN_FEATURES)
        if self.touchdown.get("edges"):
            out.append(MARGIN_FEATURE)
            if self.touchdown.get("clutter"):
                out.append(CLEAR_FEATURE)
        return out

    @property
    def feature_key(self) -> str:
        """Models with equal keys compute equal :meth:`features`."""
        return json.dumps(self.touchdown, sort_keys=True)

    @property
    def n_features(self) -> int:
        """Features the boxes bound: 12, 14 with the touchdown point, 15 with its
        margin, 16 with the clearance from the clutter."""
        return len(self.limits) + len(self.derived)

    def features(self, X) -> np.ndarray:
        """(n, n_features) int64: the states, then their touchdown point
        its margin and its clearance from the clutter if used (the same for
        every model of one :attr:`feature_key`)."""
        X = np.atleast_2d(np.asarray(X))
        Xi = np.rint(X).astype(np.int64)
        if not self.touchdown:
            return Xi
        td = touchdown(Xi, self.touchdown["height"], self.touchdown["gravity"])
        if not self.touchdown.get("edges"):
            return np.column_stack([Xi, td])
        cols = [Xi, td, touchdown_margin(td, self.touchdown["edges"])]
        if self.touchdown.get("clutter"):
            cols.append(touchdown_clearance(td, self.touchdown["clutter"]))
        return np.column_stack(cols)

    def box_of(self, X, features=None) -> np.ndarray:
        """Index of the box holding each integer state (``-1``: none).

        ``features``: ``self.features(X)`` when the caller has it already
        (models of one feature set share it).

        A model just fitted keeps its tree: inside the root box (the limits
        and the derived features' ranges) the box of a state is its leaf
        (``tree.apply``, the same integers: a split ``v <= t`` holds for an
        integer v exactly when ``v <= floor(t)``).  Otherwise every box is
        compared."""
        F = self.features(X) if features is None else features
        tree = getattr(self, "_tree", None)
        if not F.shape[0]:
            return np.zeros(0, dtype=np.int64)
        if tree is not None:
            root = np.asarray(self._root, dtype=np.float64)
            inside = np.all((F >= root[:, 0]) & (F <= root[:, 1]), axis=1)
            G = F if inside.all() else np.where(inside[:, None], F, 0)
            # float32 and C order, as the tree reads its input: its checks
            # would only copy it again
            G = np.ascontiguousarray(G, dtype=np.float32)
            leaf = self._leaf_index[tree.apply(G, check_input=False)]
            out = np.where(inside, leaf, -1)
            # a leaf split into pieces (qsrsim.learn.certify.peel_region)
            for first, pieces in getattr(self, "_pieces", {}).items():
                rows = np.flatnonzero(out == first)
                if rows.size:
                    B = np.asarray([self.boxes[i] for i in pieces], dtype=np.float64)
                    hit = np.all((F[rows, None, :] >= B[None, :, :, 0])
                                 & (F[rows, None, :] <= B[None, :, :, 1]), axis=2)
                    out[rows] = np.asarray(pieces)[hit.argmax(axis=1)]
            return out
        B = np.asarray(self.boxes, dtype=np.float64)          # (L, F, 2)
        if B.size == 0:
            return np.full(F.shape[0], -1)
        out = np.full(F.shape[0], -1)
        for start in range(0, F.shape[0], 2048):            # bounded memory
            Xc = F[start:start + 2048]
            inside = np.all((Xc[:, None, :] >= B[None, :, :, 0])
                            & (Xc[:, None, :] <= B[None, :, :, 1]), axis=2)
            out[start:start + 2048] = np.where(inside.any(axis=1), inside.argmax(axis=1), -1)
        return out

    def counts(self, X, y, features=None) -> tuple[np.ndarray, np.ndarray]:
        """Per box, the integer states ``X`` in it and how many of them are
        labelled desired in ``y``: two (n_boxes,) int64 arrays
        (``features`` as for :meth:`box_of`)."""
        box = self.box_of(X, features)
        ok = box >= 0
        L = len(self.boxes)
        n = np.bincount(box[ok], minlength=L)
        k = np.bincount(box[ok], weights=(np.asarray(y)[ok] == 1), minlength=L)
        return n.astype(np.int64), k.astype(np.int64)

    def predict(self, X) -> np.ndarray:
        """1 where the integer state lies in a safe box, else 0."""
        return box_mask(self.box_of(X), self.safe).astype(int)


    # ----------------------------------------------------------- storage
    def to_dict(self) -> dict:
        """The JSON section (:func:`qsrsim.learn.box_records.boxes_dict`)."""
        return boxes_dict(self)

    @classmethod
    def from_dict(cls, data: dict, n_features: int) -> SafeBoxes:
        """Rebuild and check (raises ``ValueError`` naming the bad entry)."""
        if not isinstance(data, dict):
            raise ValueError("'safe' is not an object")
        try:
            sb = cls(**data)
        except TypeError as exc:
            raise ValueError(f"bad 'safe' section ({exc})") from None
        check_boxes(sb, n_features)
        return sb

    def to_asp(self, key: str, names) -> str:
        """Facts of ``logic/safe_boxes.lp`` (:func:`qsrsim.learn.box_records.boxes_asp`)."""
        return boxes_asp(self, key, names)
