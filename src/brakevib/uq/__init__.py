"""Squeal propensity under scatter: uncertain parameters and the probability that steady
sliding is unstable.

* :mod:`.distributions`: the law of each uncertain quantity (``--distribution
  "mu_s=normal(0.57, 0.02)"``, a config's ``[uncertain]`` table), correlated by a Gaussian
  copula, sampled at random or by scrambled Sobol points (:class:`Joint`);
* :mod:`.cea`: complex eigenvalue analysis of every sample at once (stacks of Jacobians,
  eigenvalues in chunks on every core), the probability of instability with its Wilson
  interval at a point (:func:`probability_unstable`) and over a map of two quantities
  (:func:`probability_map`, the same samples at every point), each sample's critical value
  of a quantity (:func:`critical_values`);
* :mod:`.chunked`: a map in chunks of its points, a point in chunks of its samples, on
  any executor of :mod:`brakevib.ensemble` (threads, processes, Dask), into a resumable
  Zarr store (:class:`~.chunked.MapStore`, :class:`~.chunked.PointStore`).
"""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".cea": ("CriticalValues", "UQPoint", "critical_values", "eigenvalues", "least_stable_batch", "least_stable_of",
             "linearised", "probability_map", "probability_unstable", "sample_vectors", "spectra", "steady_jacobians",
             "steady_states", "summary", "unstable_of", "wilson_interval"),
    ".distributions": ("Distribution", "Joint", "joint_from", "parse_distribution"),
})  # fmt: skip

__all__ = [
    "CriticalValues", "Distribution", "Joint", "UQPoint", "critical_values", "eigenvalues", "joint_from",
    "least_stable_batch", "least_stable_of", "linearised", "parse_distribution", "probability_map",
    "probability_unstable", "sample_vectors", "spectra", "steady_jacobians", "steady_states", "summary",
    "unstable_of", "wilson_interval",
]  # fmt: skip
