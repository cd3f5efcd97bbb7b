"""Which motion a run settles on: a documented rule with thresholds, not a guess.

For one parameter value the inputs are the record after the transient: the samples
s_1 .. s_m of a coordinate (maxima, Poincare section or stroboscopic) at times t_i, the
coordinate's range (max - min) over the first half (A1) and the second half (A2) of the
record, its largest magnitude M, and optionally the largest Lyapunov exponent lambda_1
with its standard error sigma. The rule, applied in order:

1. ``diverged``: the run left the divergence box (or became NaN).
2. ``steady`` (an equilibrium): A2 <= ``steady_rtol`` * M, or the motion is still
   decaying, A2 <= ``decay_ratio`` * A1 (a periodic or chaotic motion keeps its range).
3. ``undetermined``: the motion is still growing, A2 * ``decay_ratio`` >= A1 (the
   record has not reached its attractor: lengthen the transient), or there are fewer
   than ``min_samples`` samples (e.g. a slow drift); nothing can be said.
4. ``periodic`` of period P samples: the smallest P <= ``max_period`` with
   |s_{i+P} - s_i| <= ``period_rtol`` * A for every i over the record (A the coordinate's
   range over the record) and at least ``min_repeats`` P samples; the period in time is
   the mean of t_{i+P} - t_i.
5. Otherwise the samples do not repeat. With lambda_1: ``chaotic`` if
   lambda_1 > max(3 sigma, ``zero_per_cycle`` / tau), tau the mean time between samples
   (an exponent is "zero" when a neighbour separates by less than ``zero_per_cycle``
   e-folds per sample interval, about per oscillation), else ``quasiperiodic``. Without
   lambda_1: ``aperiodic`` (quasi-periodic or chaotic; compute the exponent to tell).

Near a bifurcation, finite runs decay or grow slowly and any finite rule is uncertain
there; the thresholds and the record length are stored with the result.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

REGIMES = ("steady", "periodic", "quasiperiodic", "chaotic", "aperiodic", "diverged", "undetermined")


@dataclass(frozen=True)
class RegimeRule:
    """Thresholds of the classification rule (see the module docstring)."""

    steady_rtol: float = 1e-6
    decay_ratio: float = 0.8
    min_samples: int = 4
    period_rtol: float = 1e-3
    max_period: int = 32
    min_repeats: int = 3
    zero_per_cycle: float = 0.01

    def as_attrs(self) -> dict:
        return {f"regime_{k}": v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class Regime:
    """A classification: ``name`` (one of :data:`REGIMES`), ``period_samples`` (P, 0
    unless periodic) and ``period`` (time, NaN unless periodic)."""

    name: str
    period_samples: int = 0
    period: float = math.nan


def classify(
    samples: np.ndarray,
    times: np.ndarray,
    range_first: float,
    range_second: float,
    magnitude: float,
    *,
    diverged: bool = False,
    largest_lyapunov: float | None = None,
    lyapunov_error: float | None = None,
    rule: RegimeRule = RegimeRule(),
) -> Regime:
    """Classify one record by :class:`RegimeRule` ``rule`` (module docstring)."""
    if diverged:
        return Regime("diverged")
    if range_second <= rule.steady_rtol * magnitude or range_second <= rule.decay_ratio * range_first:
        return Regime("steady")
    s = np.asarray(samples, dtype=float)
    t = np.asarray(times, dtype=float)
    if range_second * rule.decay_ratio >= range_first or s.size < rule.min_samples:
        return Regime("undetermined")
    spread = max(range_first, range_second)
    tol = rule.period_rtol * spread
    for period in range(1, rule.max_period + 1):
        if s.size < rule.min_repeats * period:
            break
        if np.all(np.abs(s[period:] - s[:-period]) <= tol):
            return Regime("periodic", period, float(np.mean(t[period:] - t[:-period])))
    if largest_lyapunov is None or not math.isfinite(largest_lyapunov):
        return Regime("aperiodic")
    tau = float(np.mean(np.diff(t))) if t.size > 1 else math.inf
    sigma = lyapunov_error if lyapunov_error is not None and math.isfinite(lyapunov_error) else 0.0
    if largest_lyapunov > max(3.0 * sigma, rule.zero_per_cycle / tau):
        return Regime("chaotic")
    return Regime("quasiperiodic")
