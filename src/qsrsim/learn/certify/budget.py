"""The budget's stages: how ``qsrsim run`` splits its simulations between
the two exploration rounds and the certification (:func:`plan_stages`,
the one place the split is written)."""

from __future__ import annotations

from dataclasses import dataclass

from qsrsim.core.errors import InputError


@dataclass
class Stages:
    """Sizes of the stages of a budget: ``explore1`` (over the limits),
    ``explore2`` (inside the straddle region), ``certify``."""

    explore1: int
    explore2: int
    certify: int

    @property
    def budget(self) -> int:
        """The simulations of all three stages."""
        return self.explore1 + self.explore2 + self.certify

    def as_dict(self) -> dict:
        """The sizes and the budget, as the proposal records them."""
        return {"explore1": self.explore1, "explore2": self.explore2,
                "certify": self.certify, "budget": self.budget}


def plan_stages(budget: int | None, n: int | None, n_certify: int | None) -> Stages:
    """The stages of ``qsrsim run``.

    ``n`` (``-n``) is round 1, default half the budget; round 2 takes a
    sixth of the budget; certification the rest, or ``n_certify``
    (``--calibration``) when given.  Default budget: 6000 (or 2 n)."""
    if budget is None:
        budget = 2 * n if n is not None else 6000
    if budget < 3:
        raise InputError(f"--budget {budget}: must be at least 3")
    n1 = n if n is not None else max(1, budget // 2)
    n2 = int(round(budget / 6))
    n3 = n_certify if n_certify is not None else budget - n1 - n2
    if n3 < 1:
        raise InputError(f"--budget {budget}: leaves no certification release after "
                         f"{n1} + {n2} exploration releases (raise --budget or lower -n)")
    return Stages(n1, n2, n3)
