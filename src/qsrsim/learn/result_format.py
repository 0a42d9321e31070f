"""The result format: an N-Bins model as ASP facts (``RESULTS.lp``) and a JSON twin.

The pipeline fits :class:`qsrsim.learn.nbins.NBinsClassifier` in *integer units*:
every parameter of :data:`qsrsim.PARAMETERS` times :data:`UNIT_SCALE`
(1000: m -> mm, rad -> mrad, m/s -> mm/s, rad/s -> mrad/s), the limits
likewise.  A candidate release state is an integer vector in the same
units, so that ASP decides bin membership exactly: for an integer value
``v`` and a float edge ``e``, ``v >= e`` iff ``v >= ceil(e)``.

ASP facts written by :meth:`NBinsResult.to_asp` (A, O1, O2 = action,
object1, object2; P = parameter name; all numbers integers)::

    nbins_model(A,O1,O2).              a model for this action and objects
    strength_scale(A,O1,O2,S).         StrengthScaled = round(S * strength)
    weight_scale(A,O1,O2,1000000).     Wscaled = round(1000000 * W_f)
    nbins(A,O1,O2,P,NB).               NB_f
    rank(A,O1,O2,P,R).                 R_f
    weight(A,O1,O2,P,Wscaled).         W_f in millionths
    sval(A,O1,O2,P,V).                 sVal_f (bin centre, rounded, kept in the bin)
    svallim(A,O1,O2,P,Lo,Hi).          integers of the sVal bin (see below)
    worst(A,O1,O2,P,V).                worst value, likewise
    worstlim(A,O1,O2,P,Lo,Hi).         integers of the worst bin
    bin(A,O1,O2,P,K,Lo,Hi,Sscaled).    bin K (1..NB) of P

Integer bounds of bin ``K`` with float edges ``e[K-1] .. e[K]``:
``Lo = ceil(e[K-1])`` and ``Hi = ceil(e[K]) - 1`` (the largest integer
below the upper edge), except the last bin, ``Hi = floor(e[NB])`` (it holds
the top of the range).  The integers of a bin are ``Lo .. Hi`` (possibly
none when a bin is narrower than one unit).  For classification the first
bin is open below and the last open above: a value out of the range falls in
the nearest edge bin, as in Python.  ``svallim``/``worstlim`` are the
``Lo, Hi`` of the chosen bin, *not* extended: Condition 2 of
``logic/allowed.lp`` asks ``Lo <= V <= Hi``.

The scale ``S`` is the largest integer with
``S * sum_f NB_f * max |strength| <= 2**28`` (at least 1), so the ASP sum of
Condition 3 stays below 2**28 + sum_f NB_f, far inside clingo's 32-bit
integers.  Rounding each strength moves the ASP sum by at most
``sum_f NB_f / 2``, i.e. the cumulative strength by at most ``1 / (2 S)``:
ASP and Python agree on every state whose cumulative strength is not within
that distance of 0 (or is exactly 0 with all its bins empty).

The JSON twin holds the SI values for Python users (keys ``action``,
``object1``, ``object2``, ``parameters``, ``sval``, ``sval_limits``,
``worst``, ``worst_limits``, ``weights``, ``ranks``, ``n_bins``, ``edges``,
``strengths``, ``strength_scale``, ``units``) and under ``model`` the exact
integer-unit data the facts were made from (float edges in integer units,
so no SI round trip perturbs a ``ceil``).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

import numpy as np

from qsrsim.core.params import AUG_BIN, BIN_MUL, UNIT_SCALE
from qsrsim.learn.asp_numbers import (
    WEIGHT_SCALE,
    asp_term,
    bin_int_bounds,
    check_numbers,
    choose_scale,
    si_unit,
)

__all__ = ["FORMAT_VERSION", "NBinsResult", "nbins_model"]

FORMAT_VERSION = 1
"""``format_version`` of the JSON twin."""


def nbins_model(limits_si, bin_mul: float = BIN_MUL, aug_bin: int = AUG_BIN):
    """An unfitted N-Bins for data in integer units (SI x :data:`UNIT_SCALE`).

    Bins divide ``limits_si`` x UNIT_SCALE (exact integer bins for ASP);
    the class moments, and so the weights, are computed in SI units, the
    units of the paper (``moment_scale = 1 / UNIT_SCALE``).
    """
    from qsrsim.learn.nbins import NBinsClassifier  # deferred: sklearn, start-up time
    return NBinsClassifier(bin_mul=bin_mul, aug_bin=aug_bin,
                           limits=np.asarray(limits_si, dtype=float) * UNIT_SCALE,
                           moment_scale=1.0 / UNIT_SCALE)


@dataclass
class NBinsResult:
    """An N-Bins model for one action, in integer units (see module doc).

    Attributes
    ----------
    action, object1, object2 : str
        The operator and its objects, e.g. ``release``, ``die``, ``table``.
    parameters : list of str
        Feature names, in the model's column order.
    weights : list of float
        W_f.
    ranks, n_bins : list of int
        R_f and NB_f.
    edges, strengths : list of list of float
        Per feature, the NB_f + 1 bin edges (integer units) and NB_f
        strengths.
    sval, worst : list of float
        Centre of the strongest / weakest bin (integer units).
    sval_limits, worst_limits : list of [float, float]
        Edges of those bins (integer units).
    """

    action: str
    object1: str
    object2: str
    parameters: list
    weights: list
    ranks: list
    n_bins: list
    edges: list
    strengths: list
    sval: list
    sval_limits: list
    worst: list
    worst_limits: list
    sval_bins: list = field(default_factory=list)
    worst_bins: list = field(default_factory=list)
    class_counts: list = field(default_factory=list)
    bin_mul: float | None = None
    aug_bin: int | None = None
    unit_scale: int = UNIT_SCALE
    safe: dict | None = None
    """The box model of the default Allowed/3 (:meth:`SafeBoxes.to_dict`), or None."""
    safety: dict | None = None
    """Measured precision and coverage on fresh releases (``qsrsim run``), or None."""

    # ----------------------------------------------------------- building
    @classmethod
    def from_model(cls, model, names, action: str, object1: str,
                   object2: str, bin_mul=None, aug_bin=None, safe=None) -> NBinsResult:
        """Collect the data of a fitted :class:`~qsrsim.learn.nbins.NBinsClassifier`.

        The model must have been fitted in integer units (values x 1000).
        """
        names = [str(n) for n in names]
        if len(names) != model.n_features_in_:
            raise ValueError(f"{len(names)} names for {model.n_features_in_} features")
        sug = model.suggest()
        return cls(
            action=str(action), object1=str(object1), object2=str(object2),
            parameters=names,
            weights=[float(w) for w in model.weights_],
            ranks=[int(r) for r in model.ranks_],
            n_bins=[int(b) for b in model.n_bins_],
            edges=[[float(e) for e in row] for row in model.bin_edges_],
            strengths=[[float(s) for s in row] for row in model.bin_strengths_],
            sval=[float(v) for v in sug.sval],
            sval_limits=[[float(a), float(b)] for a, b in sug.sval_limits],
            worst=[float(v) for v in sug.worst],
            worst_limits=[[float(a), float(b)] for a, b in sug.worst_limits],
            sval_bins=[int(k) for k in sug.sval_bins],
            worst_bins=[int(k) for k in sug.worst_bins],
            class_counts=[int(c) for c in getattr(model, "class_counts_", [])],
            bin_mul=float(model.bin_mul) if bin_mul is None else float(bin_mul),
            aug_bin=int(model.aug_bin) if aug_bin is None else int(aug_bin),
            safe=None if safe is None else safe.to_dict(),
        )

    # ---------------------------------------------------- derived numbers
    @property
    def strength_scale(self) -> int:
        """Integer S with StrengthScaled = round(S * strength)."""
        return choose_scale(self.n_bins, self.strengths)

    def scaled_strengths(self) -> list[list[int]]:
        """Bin strengths as the integers of the ``bin/8`` facts."""
        s = self.strength_scale
        return [[int(round(v * s)) for v in row] for row in self.strengths]

    def _int_value(self, f: int, centre: float, k: int) -> int:
        lo, hi = bin_int_bounds(self.edges[f])[k]
        v = int(round(centre))
        return min(max(v, lo), hi) if lo <= hi else v

    def int_sval(self) -> list[int]:
        """sVal as integers (centre rounded, kept inside its bin)."""
        return [self._int_value(f, c, k)
                for f, (c, k) in enumerate(zip(self.sval, self._bins("sval")))]

    def int_worst(self) -> list[int]:
        """The worst state as integers (centre rounded, kept in its bin)."""
        return [self._int_value(f, c, k)
                for f, (c, k) in enumerate(zip(self.worst, self._bins("worst")))]

    def int_svallim(self) -> list[tuple[int, int]]:
        """Integer (Lo, Hi) of each sVal bin."""
        return [bin_int_bounds(e)[k] for e, k in zip(self.edges, self._bins("sval"))]

    def int_worstlim(self) -> list[tuple[int, int]]:
        """Integer (Lo, Hi) of each worst bin."""
        return [bin_int_bounds(e)[k] for e, k in zip(self.edges, self._bins("worst"))]

    def _bins(self, which: str) -> list[int]:
        stored = self.sval_bins if which == "sval" else self.worst_bins
        if stored:
            return list(stored)
        pick = np.argmax if which == "sval" else np.argmin
        return [int(pick(np.asarray(s))) for s in self.strengths]

    def classifier(self):
        """The fitted :class:`~qsrsim.learn.nbins.NBinsClassifier` these results hold.

        Rebuilt from the stored weights, bins and strengths (no refit), so
        that Python's ``predict`` / ``decision_function`` / ``suggest`` of
        loaded results are the classifier's own (one implementation).
        """
        from qsrsim.learn.nbins import NBinsClassifier  # deferred: sklearn, start-up time
        clf = NBinsClassifier(bin_mul=self.bin_mul if self.bin_mul is not None else BIN_MUL,
                              aug_bin=self.aug_bin if self.aug_bin is not None else AUG_BIN)
        n = len(self.parameters)
        clf.n_features_in_ = n
        clf.classes_ = np.array([0, 1])
        clf.class_counts_ = np.asarray(self.class_counts or [0, 0], dtype=np.int64)
        clf.weights_ = np.asarray(self.weights, dtype=np.float64)
        clf.importances_ = clf.weights_.copy()
        clf.ranks_ = np.asarray(self.ranks, dtype=np.int64)
        clf.n_bins_ = np.asarray(self.n_bins, dtype=np.int64)
        clf.bin_edges_ = [np.asarray(e, dtype=np.float64) for e in self.edges]
        clf.bin_strengths_ = [np.asarray(st, dtype=np.float64) for st in self.strengths]
        clf.limits_ = np.array([[e[0], e[-1]] for e in clf.bin_edges_])
        return clf

    def safe_model(self):
        """The :class:`~qsrsim.learn.safe.SafeBoxes` of the default rule, or None."""
        from qsrsim.learn.boxes import SafeBoxes  # deferred: scipy, start-up time
        if self.safe is None:
            return None
        return SafeBoxes.from_dict(self.safe, len(self.parameters))

    def cumulative_strength(self, X) -> np.ndarray:
        """CumulativeStrength of states ``X`` (n, n_features) in integer units."""
        return self.classifier().decision_function(np.atleast_2d(np.asarray(X, dtype=float)))

    def predict_paper(self, X) -> np.ndarray:
        """1 where the paper's Conditions 1-3 allow integer states ``X`` (as allowed.lp)."""
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        tol = np.array([1.0] * len(self.parameters))
        c1 = np.all(np.abs(X - np.asarray(self.int_sval(), dtype=float)) <= tol, axis=1)
        lim = np.asarray(self.int_svallim(), dtype=float)
        c2 = np.all((X >= lim[:, 0]) & (X <= lim[:, 1]), axis=1)
        c3 = self.scaled_sum(X) > 0
        return (c1 | c2 | c3).astype(int)

    def scaled_sum(self, X) -> np.ndarray:
        """The integer Condition-3 sum of ``allowed.lp`` (bins of the classifier)."""
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        bins = self.classifier().apply(X)
        strengths = self.scaled_strengths()
        total = np.zeros(X.shape[0], dtype=np.int64)
        for f in range(X.shape[1]):
            total += np.asarray(strengths[f], dtype=np.int64)[bins[:, f]] * self.n_bins[f]
        return total

    def predict_safe(self, X) -> np.ndarray:
        """1 where the default (safe) rule allows integer states ``X``."""
        sb = self.safe_model()
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        if sb is None:
            return np.zeros(X.shape[0], dtype=int)
        return sb.predict(X)

    # ---------------------------------------------------------------- ASP
    def to_asp(self) -> str:
        """The model as ASP facts (integer units; see the module docstring)."""
        key = ",".join(asp_term(t) for t in (self.action, self.object1, self.object2))
        scale = self.strength_scale
        strengths = self.scaled_strengths()
        sval, worst = self.int_sval(), self.int_worst()
        svallim, worstlim = self.int_svallim(), self.int_worstlim()
        lines = [
            "% N-Bins results written by qsrsim (integer units: mm, mrad, mm/s, mrad/s).",
            "% bin(A,O1,O2,P,K,Lo,Hi,S): integers Lo..Hi of bin K (Lo = ceil(lower edge),",
            "% Hi = ceil(upper edge)-1, last bin Hi = floor(top)); bin 1 is open below and",
            "% bin NB open above. S = round(strength * strength_scale).",
            f"nbins_model({key}).",
            f"strength_scale({key},{scale}).",
            f"weight_scale({key},{WEIGHT_SCALE}).",
        ]
        for f, name in enumerate(self.parameters):
            p = asp_term(name)
            lines.append(f"% {name}: weight {self.weights[f]:.6g}, rank {self.ranks[f]}, "
                         f"{self.n_bins[f]} bins")
            lines.append(f"nbins({key},{p},{self.n_bins[f]}). "
                         f"rank({key},{p},{self.ranks[f]}). "
                         f"weight({key},{p},{int(round(self.weights[f] * WEIGHT_SCALE))}).")
            lines.append(f"sval({key},{p},{sval[f]}). "
                         f"svallim({key},{p},{svallim[f][0]},{svallim[f][1]}).")
            lines.append(f"worst({key},{p},{worst[f]}). "
                         f"worstlim({key},{p},{worstlim[f][0]},{worstlim[f][1]}).")
            for k, ((lo, hi), s) in enumerate(zip(bin_int_bounds(self.edges[f]),
                                                  strengths[f]), start=1):
                lines.append(f"bin({key},{p},{k},{lo},{hi},{s}).")
        text = "\n".join(lines) + "\n"
        sb = self.safe_model()
        if sb is not None:
            text += sb.to_asp(key, [asp_term(n) for n in self.parameters])
        return text

    # --------------------------------------------------------------- JSON
    def to_json(self) -> str:
        """The JSON twin: SI values on top, integer-unit model under ``model``."""
        u = float(self.unit_scale)

        def si(v):
            return float(v) / u

        doc = {
            "format": "qsrsim-nbins-results",
            "format_version": FORMAT_VERSION,
            "action": self.action, "object1": self.object1, "object2": self.object2,
            "parameters": list(self.parameters),
            "units": {n: si_unit(n) for n in self.parameters},
            "sval": [si(v) for v in self.sval],
            "sval_limits": [[si(a), si(b)] for a, b in self.sval_limits],
            "worst": [si(v) for v in self.worst],
            "worst_limits": [[si(a), si(b)] for a, b in self.worst_limits],
            "weights": list(self.weights),
            "ranks": list(self.ranks),
            "n_bins": list(self.n_bins),
            "edges": [[si(e) for e in row] for row in self.edges],
            "strengths": [list(row) for row in self.strengths],
            "strength_scale": self.strength_scale,
            "safety": self.safety,
            "model": asdict(self),
        }
        return json.dumps(doc, indent=1) + "\n"

    @classmethod
    def from_json(cls, text: str) -> NBinsResult:
        """Rebuild from :meth:`to_json` output (raises ``ValueError``)."""
        doc = json.loads(text)
        if not isinstance(doc, dict) or doc.get("format") != "qsrsim-nbins-results":
            raise ValueError("not a qsrsim N-Bins results file")
        data = doc.get("model")
        if not isinstance(data, dict):
            raise ValueError("no 'model' section")
        try:
            res = cls(**data)
        except TypeError as exc:
            raise ValueError(f"bad 'model' section ({exc})") from None
        n = len(res.parameters)
        for name in ("weights", "ranks", "n_bins", "edges", "strengths", "sval",
                     "sval_limits", "worst", "worst_limits"):
            if len(getattr(res, name)) != n:
                raise ValueError(f"'model.{name}' does not have {n} entries")
        for f in range(n):
            if (len(res.edges[f]) != res.n_bins[f] + 1
                    or len(res.strengths[f]) != res.n_bins[f]):
                raise ValueError(f"bins of {res.parameters[f]!r} inconsistent with n_bins")
        check_numbers(res)
        return res
