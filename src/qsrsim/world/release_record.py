"""The record of one release of object1: :class:`Rollout`.

:meth:`qsrsim.world.sim.Simulator.release` returns one; the example, the
sampling workers, the validation and the recordings read it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qsrsim.world.measure import BodyState


@dataclass
class Rollout:
    """The outcome of one release.

    reason : "" when the simulation is usable, else one of "nan",
        "escaped", "penetrating"
    trajectory : when recorded, (times (k,), positions (k, 3),
        orientations (k, 4) x y z w)
    """

    initial: BodyState
    final: BodyState
    steps: int
    settled: bool
    reason: str = ""
    trajectory: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    end_penetration: float = 0.0
    #: the final states of the scene's ``placed`` objects, in order
    others: tuple = ()

    @property
    def ok(self) -> bool:
        """Whether the simulation is usable (no ``reason`` against it)."""
        return not self.reason
