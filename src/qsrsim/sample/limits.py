"""Step 2a: limits of the release parameters, decided in ASP.

``logic/limits.lp`` maps the predicates of S_init (and scene extents) to
``limit(Param, Lo, Hi)`` in integer units; this module runs it and
converts the result to SI units for sampling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qsrsim.core import asp
from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS, UNIT_SCALE
from qsrsim.describe.vocabulary import BOUND_FILES


@dataclass(frozen=True)
class Limits:
    """Per-parameter limits, integer units (mm, mrad, mm/s, mrad/s).

    lo, hi : (12,) int
    why : {parameter: sorted names of the S_init predicates that bound it}
    """

    lo: np.ndarray
    hi: np.ndarray
    why: dict

    @property
    def si(self) -> np.ndarray:
        """(12, 2) float limits in SI units."""
        return np.column_stack([self.lo, self.hi]) / UNIT_SCALE

    def as_dict(self) -> dict:
        """{parameter: [lo, hi]} in SI units (stored with datasets)."""
        return {p: [float(a), float(b)] for p, (a, b) in zip(PARAMETERS, self.si)}

    def asp_facts(self) -> str:
        return "".join(f"limit({p},{a},{b}).\n" for p, a, b in zip(PARAMETERS, self.lo, self.hi))


def compute_limits(description) -> Limits:
    """Derive the limits from a :class:`qsrsim.describe.example.Description`."""
    symbols = asp.solve(asp.encoding_paths(BOUND_FILES, description.scene.logic),
                        description.facts, description.scene.consts)
    errors = sorted(str(s.arguments[0]) for s in asp.atoms(symbols, "limit_error", 1))
    if errors:
        raise InputError(
            f"{description.scene.path}: no sampling limits for {', '.join(errors)} "
            f"(S_init = {description.s_init}); the bounds of its predicates do not meet")
    found = {str(s.arguments[0]): (s.arguments[1].number, s.arguments[2].number)
             for s in asp.atoms(symbols, "limit", 3)}
    missing = [p for p in PARAMETERS if p not in found]
    if missing:
        raise InputError(f"{description.scene.path}: no limit derived for {', '.join(missing)}")
    why: dict[str, set] = {p: set() for p in PARAMETERS}
    for s in asp.atoms(symbols, "bound", 4):
        why[str(s.arguments[0])].add(str(s.arguments[3]))
    return Limits(lo=np.array([found[p][0] for p in PARAMETERS]),
                  hi=np.array([found[p][1] for p in PARAMETERS]),
                  why={p: sorted(v) for p, v in why.items()})


def sample(limits_si: np.ndarray, n: int, seed: int) -> np.ndarray:
    """``n`` release states drawn uniformly inside the limits.

    limits_si : (12, 2) float
    returns : (n, 12) float; row i is the same for any n > i
    """
    rng = np.random.default_rng(seed)
    u = rng.random((n, len(limits_si)))
    return limits_si[:, 0] + u * (limits_si[:, 1] - limits_si[:, 0])
