"""The binomial bounds of qsrsim.core.stats against scipy and by hand."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.stats import binomtest

from qsrsim.core.stats import ALPHA, Z_LOWER, cp_lower, cp_upper, wilson_interval


@given(n=st.integers(1, 20000), frac=st.floats(0, 1))
def test_wilson_equals_scipy_to_1e_12(n, frac):
    k = int(round(frac * n))
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert abs(lo - ci.low) < 1e-12 and abs(hi - ci.high) < 1e-12
    assert lo <= k / n <= hi


@given(n=st.integers(1, 5000), frac=st.floats(0, 1))
def test_one_sided_wilson_is_the_90_percent_interval(n, frac):
    k = int(round(frac * n))
    ci = binomtest(k, n).proportion_ci(confidence_level=0.90, method="wilson")
    assert abs(wilson_interval(k, n, z=Z_LOWER)[0] - ci.low) < 1e-12
    assert abs(wilson_interval(k, n, 0.90)[0] - ci.low) < 1e-12


def test_wilson_takes_arrays_and_an_empty_count():
    lo, hi = wilson_interval(np.array([0, 5, 10]), np.array([0, 10, 10]))
    assert lo[0] == 0.0 and hi[0] == 1.0
    assert lo[1] == pytest.approx(0.2366, abs=1e-4) and hi[1] == pytest.approx(0.7634, abs=1e-4)
    assert hi[2] == 1.0
    with pytest.raises(ValueError):
        wilson_interval(3, 2)
    with pytest.raises(ValueError):
        wilson_interval(1, 2, 1.64)       # a quantile passed as a confidence


@given(n=st.integers(1, 3000), frac=st.floats(0, 1))
def test_clopper_pearson_equals_scipy_exact_one_sided(n, frac):
    k = int(round(frac * n))
    low = binomtest(k, n, alternative="greater").proportion_ci(0.95, method="exact").low
    high = binomtest(k, n, alternative="less").proportion_ci(0.95, method="exact").high
    assert cp_lower(k, n) == pytest.approx(low, abs=1e-12)
    assert cp_upper(k, n) == pytest.approx(high, abs=1e-12)


def test_clopper_pearson_by_hand():
    # with no failure the bound solves p**n = alpha: 299 draws reach 0.99
    assert cp_lower(299, 299) >= 0.99 > cp_lower(298, 298)
    assert cp_lower(10, 10) == pytest.approx(ALPHA ** (1 / 10))
    assert cp_upper(0, 10) == pytest.approx(1 - ALPHA ** (1 / 10))
    assert cp_lower(0, 10) == 0.0 and cp_upper(10, 10) == 1.0
    assert cp_lower(0, 0) == 0.0 and cp_upper(0, 0) == 1.0
    arr = cp_lower(np.array([10, 0, 299]), np.array([10, 10, 299]))
    assert arr.shape == (3,) and arr[1] == 0.0
    assert arr[0] == pytest.approx(math.exp(math.log(ALPHA) / 10))
