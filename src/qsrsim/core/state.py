"""Release states written by users: ``x=0.1,z=0.8,yaw=0.3`` (SI units)."""

from __future__ import annotations

from decimal import ROUND_HALF_EVEN, Decimal, InvalidOperation

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS


def parse_items(text: str, names=PARAMETERS, what: str = "--state",
                allow_empty: bool = False) -> dict[str, Decimal]:
    """Parse ``NAME=VALUE`` pairs separated by commas into exact decimals.

    An unknown name, a pair that is not ``NAME=VALUE``, a value that is not
    a finite number, or a name given twice is an :class:`InputError`
    naming the item.
    """
    values: dict[str, Decimal] = {}
    if not text.strip():
        if allow_empty:
            return values
        raise InputError(f"{what}: empty; expected NAME=VALUE pairs separated by commas, "
                         f"names from {', '.join(names)}")
    for raw in text.split(","):
        item = raw.strip()
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise InputError(f"{what}: malformed item {item!r}; expected NAME=VALUE "
                             f"such as x=0.1")
        if name not in names:
            raise InputError(f"{what}: unknown parameter {name!r} in {item!r}; "
                             f"expected one of {', '.join(names)}")
        if name in values:
            raise InputError(f"{what}: parameter {name!r} given twice")
        try:
            number = Decimal(value)
        except InvalidOperation:
            raise InputError(f"{what}: value of {name!r} is not a number: {value!r}") from None
        if not number.is_finite():
            raise InputError(f"{what}: value of {name!r} is not finite: {value!r}")
        values[name] = number
    return values


def parse_state(text: str, what: str = "--state") -> np.ndarray:
    """The 12-parameter vector (SI) of ``x=..,y=..``; omitted parameters are 0.

    Each value must fit clingo's integers once in mm, mrad, mm/s or mrad/s
    (at most :data:`qsrsim.core.asp.INT_BOUND` / 1000 = 46.34 in SI units).
    """
    from qsrsim.core.asp import INT_BOUND  # deferred: start-up time (clingo)
    values = parse_items(text, PARAMETERS, what)
    limit = Decimal(INT_BOUND) / 1000
    for name, v in values.items():
        if abs(v) > limit:
            raise InputError(f"{what}: {name}={v} is outside [-{limit}, {limit}], the "
                             f"range qsrsim allows for clingo's 32-bit integers "
                             f"(x 1000 in mm, mrad, mm/s, mrad/s)")
    return np.array([float(values.get(p, 0)) for p in PARAMETERS], dtype=float)


def to_integer_units(values: dict[str, Decimal], scale: int) -> dict[str, int]:
    """Exact decimal values times ``scale``, rounded half to even."""
    return {k: int((v * scale).to_integral_value(ROUND_HALF_EVEN)) for k, v in values.items()}
