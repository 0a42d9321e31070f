"""Fitting step 3 on a labelled dataset: N-Bins and the box model of the
default ``allowed/3``, with the dataset's touchdown inputs.

``qsrsim fit`` and ``qsrsim run`` (and the plans' worlds) fit through
these functions, in integer units (SI x
:data:`~qsrsim.core.params.UNIT_SCALE`).  The box model's derived features
take their inputs from the dataset's ``touchdown`` metadata
(:func:`touchdown_at_of`): object2's surface height, the gravity, the
outline's half-planes and the clutter footprints' half-planes, all written
there when the dataset was labelled.
"""

from __future__ import annotations

import math

import numpy as np

from qsrsim.core.errors import InputError
from qsrsim.core.params import AUG_BIN, BIN_MUL, PARAMETERS, UNIT_SCALE
from qsrsim.learn.box_fit import int_limits, select_safe_boxes
from qsrsim.learn.result_format import nbins_model
from qsrsim.world.touchdown import int_triples

__all__ = ["fit_training", "fit_safe", "touchdown_at_of"]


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


def fit_safe(data, calibration=None, target: float = 0.99, source=None,
             calibration_source=None):
    """The box model of the default Allowed/3 for a TrainingData.

    The tree grows on ``data`` and is calibrated on ``calibration`` (a
    TrainingData of other releases); without one, every third row (by
    instance number, ``instance % 3 == 0``: the share 1/3) is split off for
    calibration and the tree grows on the rest.
    """
    X = np.rint(data.X * UNIT_SCALE)
    lim = int_limits(data.limits * UNIT_SCALE)
    if calibration is None:
        ids = data.instances if data.instances is not None else np.arange(len(data.y))
        cal = (np.asarray(ids) % 3) == 0
        where = f"{source or 'training data'}: 1/3 split off (instance % 3 == 0)"
        Xt, yt, Xc, yc = X[~cal], data.y[~cal], X[cal], data.y[cal]
    else:
        where = str(calibration_source or "calibration data")
        Xt, yt = X, data.y
        Xc, yc = np.rint(calibration.X * UNIT_SCALE), calibration.y
    if len(yc) == 0:
        raise InputError(f"{where}: no labelled calibration instances")
    if len(set(yt.tolist())) < 2:
        raise InputError(f"{source or 'dataset'}: the box model needs both outcomes "
                         "in its training rows")
    return select_safe_boxes(Xt, yt, lim, Xc, yc, target=target, source=where,
                             touchdown_at=touchdown_at_of(data.meta))


def touchdown_at_of(meta) -> tuple | None:
    """What the box model's derived features need, from a dataset's
    ``touchdown`` metadata: ``(height, gravity, edges, clutter)`` when the
    metadata hold the outline's edges and valid clutter footprints,
    otherwise ``(height, gravity, edges or None)``; None without a valid
    height and gravity."""
    td = (meta or {}).get("touchdown")
    if not (isinstance(td, dict) and isinstance(td.get("height"), int)
            and isinstance(td.get("gravity"), int) and td["gravity"] > 0):
        return None
    edges = td.get("edges")
    edges = edges if int_triples(edges, 3) else None
    clutter = td.get("clutter")
    if edges is not None and isinstance(clutter, list) and clutter \
            and all(int_triples(body, 3) for body in clutter):
        return (td["height"], td["gravity"], edges, clutter)
    return (td["height"], td["gravity"], edges)
