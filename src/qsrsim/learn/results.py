"""N-Bins results as ASP facts (``RESULTS.lp``) and a JSON twin.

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
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.core.params import AUG_BIN, BIN_MUL, PARAMETERS, UNIT_SCALE, UNITS_ASP, UNITS_SI

WEIGHT_SCALE = 1_000_000
"""``weight/5`` facts carry W_f in millionths."""

STRENGTH_BUDGET = 2 ** 28
"""Bound on |scale * sum_f NB_f * max strength|: 8x margin below 2**31."""

FORMAT_VERSION = 1

_SI_UNIT = dict(zip(UNITS_ASP, UNITS_SI))
_ASP_UNIT = dict(zip(PARAMETERS, UNITS_ASP))
_IDENT = re.compile(r"^_*[a-z][A-Za-z0-9_']*$")


def asp_unit(name: str) -> str:
    """Integer unit of a parameter in ASP facts (``mm``, ``mrad``, ...)."""
    return _ASP_UNIT.get(name, "unit")


def si_unit(name: str) -> str:
    """SI unit of a parameter (``m``, ``rad``, ``m/s``, ``rad/s``)."""
    return _SI_UNIT.get(asp_unit(name), "")


def asp_term(name: str) -> str:
    """``name`` as an ASP constant when it is one, else as a quoted string."""
    if _IDENT.match(name):
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def bin_int_bounds(edges) -> list[tuple[int, int]]:
    """Integer ``(Lo, Hi)`` of every bin (see the module docstring)."""
    edges = [float(e) for e in edges]
    nb = len(edges) - 1
    out = []
    for k in range(nb):
        lo = math.ceil(edges[k])
        hi = math.floor(edges[k + 1]) if k == nb - 1 else math.ceil(edges[k + 1]) - 1
        out.append((lo, hi))
    return out


def _choose_scale(n_bins, strengths) -> int:
    biggest = max((abs(float(s)) for row in strengths for s in row), default=0.0)
    denom = float(sum(n_bins)) * biggest
    if denom == 0.0:
        return 1
    scale = max(1, math.floor(STRENGTH_BUDGET / denom))
    worst_sum = sum(nb * max(abs(round(s * scale)) for s in row)
                    for nb, row in zip(n_bins, strengths))
    if worst_sum > 2 ** 31 - 1 - sum(n_bins):
        raise ValueError("bin strengths too large for clingo's 32-bit integers")
    return scale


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

    # ----------------------------------------------------------- building
    @classmethod
    def from_model(cls, model, names, action: str, object1: str,
                   object2: str, bin_mul=None, aug_bin=None) -> "NBinsResult":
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
        )

    # ---------------------------------------------------- derived numbers
    @property
    def strength_scale(self) -> int:
        """Integer S with StrengthScaled = round(S * strength)."""
        return _choose_scale(self.n_bins, self.strengths)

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

    def cumulative_strength(self, X) -> np.ndarray:
        """CumulativeStrength of states ``X`` (n, n_features) in integer units."""
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        total = np.zeros(X.shape[0])
        for f, (e, s) in enumerate(zip(self.edges, self.strengths)):
            idx = np.searchsorted(np.asarray(e)[1:-1], X[:, f], side="right")
            total += np.asarray(s)[idx] * self.n_bins[f]
        return total / float(sum(self.n_bins))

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
        return "\n".join(lines) + "\n"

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
            "model": asdict(self),
        }
        return json.dumps(doc, indent=1) + "\n"

    @classmethod
    def from_json(cls, text: str) -> "NBinsResult":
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
        return res


# ------------------------------------------------------------------ files
def twin_paths(path) -> tuple[Path, Path]:
    """``(RESULTS.lp, RESULTS.json)`` for a path given with either suffix."""
    path = Path(path)
    if path.suffix == ".json":
        return path.with_suffix(".lp"), path
    return path, path.with_suffix(".json")


def _write_atomic(pairs: list[tuple[Path, str]]) -> None:
    """Write every (path, text); each file replaces its old one only once
    all of them are written."""
    from contextlib import ExitStack

    from qsrsim.core.util import atomic_output
    with ExitStack() as stack:
        tmps = [stack.enter_context(atomic_output(path, "results")) for path, _ in pairs]
        for tmp, (_, text) in zip(tmps, pairs):
            tmp.write_text(text, encoding="utf-8")


def nbins_model(limits_si, bin_mul: float = BIN_MUL, aug_bin: int = AUG_BIN):
    """An unfitted N-Bins for data in integer units (SI x :data:`UNIT_SCALE`).

    Bins divide ``limits_si`` x UNIT_SCALE (exact integer bins for ASP);
    the class moments, and so the weights, are computed in SI units, the
    units of the paper (``moment_scale = 1 / UNIT_SCALE``).
    """
    from qsrsim.learn.nbins import NBinsClassifier
    return NBinsClassifier(bin_mul=bin_mul, aug_bin=aug_bin,
                           limits=np.asarray(limits_si, dtype=float) * UNIT_SCALE,
                           moment_scale=1.0 / UNIT_SCALE)


def fit_training(data, bin_mul: float = BIN_MUL, aug_bin: int = AUG_BIN, source=None):
    """Fit N-Bins on a :class:`qsrsim.sample.dataset.TrainingData` in integer units.

    The bins divide the dataset's step-2 limits.  Raises :class:`InputError`
    naming ``source`` for data N-Bins cannot learn from (no labelled rows,
    one class, degenerate limits).
    """
    where = source if source is not None else "dataset"
    if data.X.shape[0] == 0:
        raise InputError(f"{where}: no labelled instances")
    for name, (lo, hi) in zip(PARAMETERS, data.limits):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"{where}: limits of {name} must satisfy lo < hi, "
                             f"got [{lo!r}, {hi!r}]")
    model = nbins_model(data.limits, bin_mul, aug_bin)
    try:
        return model.fit(data.X * UNIT_SCALE, data.y)
    except ValueError as exc:
        raise InputError(f"{where}: cannot fit N-Bins: {exc}") from None


def write_results(model, names, action, object1, object2, path_lp,
                  bin_mul=None, aug_bin=None) -> NBinsResult:
    """Write ``RESULTS.lp`` and its JSON twin for a model fitted in integer units.

    Parameters
    ----------
    model : NBinsClassifier
        Fitted on values in integer units (SI x 1000).
    names : sequence of str
        Parameter names of the model's columns.
    action, object1, object2 : str
        Key of the facts.
    path_lp : path
        Where the facts go; the JSON twin is the same path with ``.json``.

    Returns
    -------
    NBinsResult

    Raises
    ------
    InputError
        When a file cannot be written (nothing existing is replaced then).
    """
    result = NBinsResult.from_model(model, names, action, object1, object2,
                                    bin_mul=bin_mul, aug_bin=aug_bin)
    lp, js = twin_paths(path_lp)
    _write_atomic([(lp, result.to_asp()), (js, result.to_json())])
    return result


def read_results(path) -> NBinsResult:
    """Read results from ``RESULTS.lp`` or ``RESULTS.json`` (via the JSON twin).

    Raises
    ------
    InputError
        Naming the file when it is missing or not a results file.
    """
    _, js = twin_paths(path)
    try:
        text = js.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{js}: no such results file (the JSON twin of {path})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{js}: cannot read results ({exc})") from None
    try:
        return NBinsResult.from_json(text)
    except (ValueError, TypeError, KeyError) as exc:
        raise InputError(f"{js}: not a qsrsim results file ({exc})") from None
