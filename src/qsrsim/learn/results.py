"""N-Bins results under their old import path: a re-export.

The result format (:class:`NBinsResult`, its ASP facts and JSON twin, and
:func:`nbins_model`) lives in :mod:`qsrsim.learn.result_format`, the
numbers and names of its facts in :mod:`qsrsim.learn.asp_numbers`, and its
files (:func:`read_results`, :func:`write_result`,
:func:`write_fitted_model`) in :mod:`qsrsim.learn.result_files`.  The
fitting of step 3 on a dataset moved to :mod:`qsrsim.pipeline.fitting`.
The documented paths ``qsrsim.learn.results.read_results`` and
``qsrsim.learn.results.nbins_model`` and every name below keep working.
"""

from __future__ import annotations

from qsrsim.core.params import UNIT_SCALE
from qsrsim.learn.asp_numbers import (
                                      ASP_VALUE_BOUND,
                                      STRENGTH_BUDGET,
                                      WEIGHT_SCALE,
                                      asp_term,
                                      asp_unit,
                                      bin_int_bounds,
                                      si_unit,
)
from qsrsim.learn.result_files import (
                                      read_results,
                                      twin_paths,
                                      write_atomic,
                                      write_fitted_model,
                                      write_result,
)
from qsrsim.learn.result_format import FORMAT_VERSION, NBinsResult, nbins_model

__all__ = ["NBinsResult", "nbins_model", "read_results", "write_result", "write_fitted_model",
           "twin_paths", "write_atomic", "asp_term", "asp_unit", "si_unit",
           "bin_int_bounds", "ASP_VALUE_BOUND", "WEIGHT_SCALE", "STRENGTH_BUDGET",
           "FORMAT_VERSION", "UNIT_SCALE"]
