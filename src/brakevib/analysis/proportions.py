"""Confidence intervals of proportions: the fraction of samples that do something (reach
an attractor, are unstable), for the basins of attraction and the squeal propensity."""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

from ..errors import ParameterError


def wilson_interval(k, n, level: float = 0.95):
    """The Wilson score interval (Wilson 1927; Agresti & Coull 1998) of a binomial
    proportion k / n at confidence ``level``:
    (p + z^2/2n -+ z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n), z the two-sided
    normal quantile; the interval of ``scipy.stats.binomtest(k, n).proportion_ci(method=
    "wilson")``. ``k``, ``n`` numbers (a pair of floats back; NaN for n = 0) or arrays (a
    pair of arrays). It stays inside [0, 1] and is honest near 0 and 1, where the normal
    approximation is not."""
    if not 0 < level < 1:
        raise ParameterError(f"confidence level {level!r}: must be between 0 and 1")
    z = NormalDist().inv_cdf(0.5 + 0.5 * level)
    scalar = np.ndim(k) == 0 and np.ndim(n) == 0
    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = k / n
        denominator = 1.0 + z * z / n
        centre = (p + z * z / (2 * n)) / denominator
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator
    low = np.where(k <= 0, 0.0, np.clip(centre - half, 0.0, 1.0))  # exactly 0 (not 3.5e-18) when none
    high = np.where(k >= n, 1.0, np.clip(centre + half, 0.0, 1.0))
    low, high = np.where(n > 0, low, np.nan), np.where(n > 0, high, np.nan)
    if scalar:
        return (float(low), float(high)) if math.isfinite(float(n)) else (math.nan, math.nan)
    return low, high
