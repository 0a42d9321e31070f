"""Numbers and names as the ASP facts of a result hold them.

Values become clingo integers in *integer units* (SI x
:data:`~qsrsim.core.params.UNIT_SCALE`: mm, mrad, mm/s, mrad/s), bounded
by :data:`ASP_VALUE_BOUND` so that no term of ``logic/allowed.lp`` or
``logic/repair.lp`` leaves 32 bits; a bin's float edges become integer
bounds (:func:`bin_int_bounds`), its strength an integer of a common scale
(:func:`choose_scale`), and names become ASP terms (:func:`asp_term`);
:func:`check_numbers` checks a result read back against these bounds.
:mod:`qsrsim.learn.result_format` writes the facts with these.
"""

from __future__ import annotations

import math
import re

import numpy as np

from qsrsim.core.params import PARAMETERS, UNITS_ASP, UNITS_SI

__all__ = ["WEIGHT_SCALE", "ASP_VALUE_BOUND", "STRENGTH_BUDGET", "asp_unit", "si_unit",
           "asp_term", "bin_int_bounds", "choose_scale", "check_numbers"]

WEIGHT_SCALE = 1_000_000
"""``weight/5`` facts carry W_f in millionths."""

ASP_VALUE_BOUND = 10 ** 6
"""Largest magnitude of a state value, limit, bin bound or constant that
becomes an ASP integer (integer units: 1000 m, rad, m/s or rad/s).  clingo
computes with 32-bit integers (|n| < 2**31 ~ 2.1e9); with every input at most
1e6 in magnitude, a difference of two of them (Condition 1, repair
distances) stays below 2e6 and each weighted repair cost below
``REPAIR_SCALE`` + range, so no term of allowed.lp or repair.lp, nor the
#minimize sum over the twelve parameters, can leave the 32-bit range."""

STRENGTH_BUDGET = 2 ** 28
"""Bound on |scale * sum_f NB_f * max strength|: 8x margin below 2**31."""

_SI_UNIT = dict(zip(UNITS_ASP, UNITS_SI))
_ASP_UNIT = dict(zip(PARAMETERS, UNITS_ASP))
_IDENT = re.compile(r"^_*[a-z][A-Za-z0-9_']*$")
#: a function term of constants: the action of a pair learnt in a plan's world
_WORLD_TERM = re.compile(r"^[a-z][A-Za-z0-9_]*\((?:[a-z][A-Za-z0-9_]*)(?:,[a-z][A-Za-z0-9_]*)*\)$")


def asp_unit(name: str) -> str:
    """Integer unit of a parameter in ASP facts (``mm``, ``mrad``, ...)."""
    return _ASP_UNIT.get(name, "unit")


def si_unit(name: str) -> str:
    """SI unit of a parameter (``m``, ``rad``, ``m/s``, ``rad/s``)."""
    return _SI_UNIT.get(asp_unit(name), "")


def asp_term(name: str) -> str:
    """``name`` as an ASP constant when it is one (or a function term of
    constants, such as the ``release(w_3f2a...)`` of a plan's world), else
    as a quoted string."""
    if _IDENT.match(name) or _WORLD_TERM.match(name):
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def bin_int_bounds(edges) -> list[tuple[int, int]]:
    """Integer ``(Lo, Hi)`` of every bin with float ``edges`` (integer units):
    ``Lo = ceil(e[K-1])``, ``Hi = ceil(e[K]) - 1``, the last bin's
    ``Hi = floor(e[NB])`` (see :mod:`qsrsim.learn.result_format`)."""
    edges = [float(e) for e in edges]
    nb = len(edges) - 1
    out = []
    for k in range(nb):
        lo = math.ceil(edges[k])
        hi = math.floor(edges[k + 1]) if k == nb - 1 else math.ceil(edges[k + 1]) - 1
        out.append((lo, hi))
    return out


def choose_scale(n_bins, strengths) -> int:
    """The largest integer ``S`` with ``S * sum_f NB_f * max |strength|``
    at most :data:`STRENGTH_BUDGET` (at least 1); raises ``ValueError`` when
    the rounded sum could still pass clingo's 32-bit integers."""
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


def check_numbers(result) -> None:
    """Raise ``ValueError`` naming the entry unless every number of ``result``
    (an :class:`~qsrsim.learn.result_format.NBinsResult` read back) is finite,
    of the right type and inside :data:`ASP_VALUE_BOUND`."""
    def real(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    if (not isinstance(result.unit_scale, int) or isinstance(result.unit_scale, bool)
            or result.unit_scale < 1):
        raise ValueError(f"'model.unit_scale' must be a positive integer, "
                         f"got {result.unit_scale!r}")
    if not all(isinstance(p, str) and p for p in result.parameters):
        raise ValueError("'model.parameters' must be names")
    for name in ("n_bins", "ranks"):
        if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1
                   for v in getattr(result, name)):
            raise ValueError(f"'model.{name}' must hold positive integers")
    if not all(real(w) for w in result.weights):
        raise ValueError("'model.weights' must hold finite numbers")
    for f, p in enumerate(result.parameters):
        edges = result.edges[f]
        if not all(real(e) for e in edges):
            raise ValueError(f"'model.edges' of {p!r}: every edge must be a finite number")
        if any(b <= a for a, b in zip(edges, edges[1:])):
            raise ValueError(f"'model.edges' of {p!r} must increase")
        if max(abs(edges[0]), abs(edges[-1])) > ASP_VALUE_BOUND:
            raise ValueError(f"'model.edges' of {p!r} beyond +-{ASP_VALUE_BOUND} "
                             "(clingo's 32-bit integers, see ASP_VALUE_BOUND)")
        if not all(real(v) for v in result.strengths[f]):
            raise ValueError(f"'model.strengths' of {p!r}: every strength must be a "
                             "finite number")
        for name in ("sval", "worst"):
            v = getattr(result, name)[f]
            if not real(v):
                raise ValueError(f"'model.{name}' of {p!r} must be a finite number")
        for name in ("sval_limits", "worst_limits"):
            pair = getattr(result, name)[f]
            if not (isinstance(pair, list) and len(pair) == 2 and all(map(real, pair))):
                raise ValueError(f"'model.{name}' of {p!r} must be two finite numbers")
    for name in ("sval_bins", "worst_bins"):
        bins = getattr(result, name)
        if bins and (len(bins) != len(result.parameters) or not all(
                isinstance(k, int) and not isinstance(k, bool) and 0 <= k < nb
                for k, nb in zip(bins, result.n_bins))):
            raise ValueError(f"'model.{name}' must hold one bin index per parameter")
    if result.safe is not None:
        sb = result.safe_model()
        if np.max(np.abs(np.asarray(sb.limits))) > ASP_VALUE_BOUND:
            raise ValueError(f"'model.safe.limits' beyond +-{ASP_VALUE_BOUND}")
