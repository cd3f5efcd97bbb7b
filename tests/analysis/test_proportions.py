"""The confidence intervals of proportions (basin fractions, probabilities of instability)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakevib.analysis.proportions import wilson_interval
from brakevib.errors import ParameterError

CASES = [(0, 10), (1, 10), (7, 40), (20, 40), (399, 400), (400, 400), (13, 1000), (537, 1024), (1, 100000)]


@pytest.mark.parametrize("level", [0.9, 0.95, 0.99])
def test_wilson_interval_is_scipys(level):
    """Against scipy's own Wilson interval (an independent implementation), one number at
    a time and as arrays; exactly 0 and 1 at the ends."""
    from scipy.stats import binomtest

    k, n = np.array(CASES).T
    low, high = wilson_interval(k, n, level)
    for j, (kj, nj) in enumerate(CASES):
        ci = binomtest(int(kj), int(nj)).proportion_ci(confidence_level=level, method="wilson")
        assert wilson_interval(int(kj), int(nj), level) == pytest.approx((ci.low, ci.high), rel=1e-12, abs=1e-15)
        assert (low[j], high[j]) == wilson_interval(int(kj), int(nj), level)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0


def test_no_samples_and_bad_levels():
    assert all(math.isnan(x) for x in wilson_interval(0, 0))
    with pytest.raises(ParameterError, match="confidence level"):
        wilson_interval(1, 10, 1.5)
