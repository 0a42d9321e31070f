"""Domain randomisation: the physical factors of each sampled instance,
and the execution noise of a release.

Every draw comes from its own random stream, keyed by the seed, a purpose
tag and the instance (or trial) index, so instance ``i`` gets the same
factors whatever ``n``, ``--jobs`` or the chunking of a run is, and a
resumed run draws what the first one would have.
"""

from __future__ import annotations

import numpy as np

from qsrsim.core.params import PARAMETERS
from qsrsim.world.scene import FACTORS, Uncertainty

#: stream tags (arbitrary constants, fixed forever: changing one changes datasets)
_FACTOR_TAG = 0x0F4C          # factors of sampled instances
TRIAL_FACTOR_TAG = 0x7F4C     # factors of robustness trials
_NOISE_TAG = 0x0A15           # execution noise of robustness trials


def factor_names(unc: Uncertainty | None) -> tuple[str, ...]:
    """The factors a scene draws, in :data:`FACTORS` order."""
    if unc is None:
        return ()
    return tuple(f for f in FACTORS if f in unc.factors)


def factor_column(name: str) -> str:
    """Dataset column of a factor: ``mass`` -> ``mass_factor``."""
    return f"{name}_factor"


def _stream(seed: int, tag: int, index: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(
        np.random.SeedSequence(int(seed), spawn_key=(tag, int(index)))))


def draw_factors(unc: Uncertainty | None, seed: int, indices,
                 tag: int = _FACTOR_TAG) -> np.ndarray:
    """Factors of the instances ``indices``: (len(indices), len(factor_names)).

    Each factor is uniform in its range; row ``k`` depends only on
    ``seed``, ``tag`` (sampled instances by default; robustness trials use
    :data:`TRIAL_FACTOR_TAG`) and ``indices[k]``.
    """
    names = factor_names(unc)
    indices = list(indices)
    out = np.ones((len(indices), len(names)))
    if not names:
        return out
    lo = np.array([unc.factors[f][0] for f in names])
    hi = np.array([unc.factors[f][1] for f in names])
    for k, i in enumerate(indices):
        out[k] = lo + _stream(seed, tag, i).random(len(names)) * (hi - lo)
    return out


def noise_sigma(unc: Uncertainty | None) -> np.ndarray:
    """(12,) standard deviations of the execution noise (SI), 0 where none."""
    if unc is None:
        return np.zeros(len(PARAMETERS))
    return np.array([unc.noise.get(p, 0.0) for p in PARAMETERS])


def add_noise(state, unc: Uncertainty | None, seed: int, indices) -> np.ndarray:
    """``state`` (12,) executed with noise: one (12,) row per trial index.

    Row ``k`` adds independent normal noise of :func:`noise_sigma` to the
    state, drawn from the stream of ``seed`` and ``indices[k]`` alone.
    The result is not clipped to the limits: a real release is not.
    """
    state = np.asarray(state, dtype=float)
    sigma = noise_sigma(unc)
    indices = list(indices)
    out = np.tile(state, (len(indices), 1))
    if not sigma.any():
        return out
    for k, i in enumerate(indices):
        out[k] += _stream(seed, _NOISE_TAG, i).standard_normal(len(PARAMETERS)) * sigma
    return out
