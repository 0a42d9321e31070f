"""The safe default of Allowed/3 under its old import path: a re-export.

The box model lives in :mod:`qsrsim.learn.boxes` (the class),
:mod:`qsrsim.learn.box_index` (its search index),
:mod:`qsrsim.learn.box_records` (its ASP facts and JSON section) and
:mod:`qsrsim.learn.box_fit` (growing and calibrating it); the integer
touchdown geometry, beside its ASP twins, in :mod:`qsrsim.world.touchdown`.
The documented path ``qsrsim.learn.safe.touchdown_margin`` and every name
below keep working from here.
"""

from __future__ import annotations

from qsrsim.core.stats import Z95, Z_LOWER, wilson_interval
from qsrsim.learn.box_fit import (
                                  DEFAULT_CALIBRATION_SHARE,
                                  DEFAULT_PRECISION,
                                  LEAF_SIZES,
                                  calibrate_threshold,
                                  calibration_aim,
                                  empty_model,
                                  feature_variants,
                                  fit_safe_boxes,
                                  int_limits,
                                  model_root,
                                  select_safe_boxes,
                                  set_tree,
                                  tree_boxes,
                                  variant_fits,
)
from qsrsim.learn.box_index import INDEX_BUCKET, box_index
from qsrsim.learn.boxes import DEFAULT_MIN_LEAF, SafeBoxes, box_mask, score_permille
from qsrsim.world.touchdown import (
                                  ASP_INT_MAX,
                                  CLEAR_FEATURE,
                                  MARGIN_FEATURE,
                                  TOUCHDOWN_FEATURES,
                                  clearance_fits,
                                  margin_fits,
                                  outline_centre,
                                  outline_edges,
                                  touchdown,
                                  touchdown_clearance,
                                  touchdown_fits,
                                  touchdown_margin,
)

__all__ = ["SafeBoxes", "wilson_interval", "fit_safe_boxes", "calibrate_threshold",
           "calibration_aim", "touchdown", "touchdown_fits", "TOUCHDOWN_FEATURES",
           "MARGIN_FEATURE", "CLEAR_FEATURE", "outline_edges", "outline_centre",
           "touchdown_margin", "touchdown_clearance", "clearance_fits", "variant_fits",
           "select_safe_boxes", "LEAF_SIZES",
           "DEFAULT_PRECISION", "DEFAULT_MIN_LEAF", "DEFAULT_CALIBRATION_SHARE",
           # not in the old __all__, but imported from here by other modules
           "Z95", "Z_LOWER", "ASP_INT_MAX", "INDEX_BUCKET", "box_index", "box_mask",
           "score_permille", "empty_model", "model_root", "set_tree", "tree_boxes",
           "int_limits", "feature_variants", "margin_fits"]
