"""The root locus of steady sliding along one parameter: frequency and growth rate of
every mode against the parameter (the mode-coupling / lock-in plot of complex eigenvalue
analysis).

At each value the eigenvalues of the Jacobian at steady sliding are matched to those at
the previous value by the assignment that minimises the summed distance to a linear
prediction from the two values before (the Hungarian method,
:func:`scipy.optimize.linear_sum_assignment`; Kuhn 1955). A mode thus keeps its index
through near-crossings of frequency and through lock-in, where two modes merge in
frequency and their growth rates split (Hoffmann et al. 2002), instead of swapping
whenever a sort by frequency would.

Of a complex-conjugate pair one branch is kept (positive frequency); a real eigenvalue is
a mode of its own (frequency 0). Where a pair splits into two real eigenvalues within the
range, the second of them is a mode only there (NaN where it is the conjugate of the
first). The zeros of the largest real part are not read off the grid: each sign change is
refined by Brent's method (:func:`~brakevib.stability.onset.refine_crossings`); where it
is neutral (an undamped mode, :data:`~brakevib.stability.modes.NEUTRAL_TOLERANCE`) it has
no sign, so an undamped system whose modes merge shows no crossing, only the merge.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .._version import __version__
from ..errors import ParameterError
from .modes import NEUTRAL_TOLERANCE
from .onset import Crossing, refine_crossings
from .problem import StabilityProblem

if TYPE_CHECKING:
    import xarray as xr


def track_eigenvalues(spectra: np.ndarray) -> np.ndarray:
    """``spectra`` (values, n) with every row's eigenvalues reordered so that column k is
    one continuous branch: row i is matched to the linear prediction from rows i-1 and
    i-2 (to row i-1 alone for i = 1). Row 0 is ordered by frequency, then real part."""
    from scipy.optimize import linear_sum_assignment

    spectra = np.asarray(spectra, dtype=complex)
    out = np.empty_like(spectra)
    first = spectra[0]
    out[0] = first[np.lexsort((first.real, np.abs(first.imag), first.imag < 0))]
    for i in range(1, spectra.shape[0]):
        predicted = out[i - 1] if i == 1 else 2 * out[i - 1] - out[i - 2]
        rows, cols = linear_sum_assignment(np.abs(predicted[:, None] - spectra[i][None, :]))
        out[i, rows] = spectra[i, cols]
    return out


def _modes(branches: np.ndarray) -> np.ndarray:
    """The modes among tracked ``branches``: each branch where its eigenvalue has a
    non-negative imaginary part (NaN where it is the lower half of a conjugate pair);
    branches that are nowhere a mode are left out."""
    modes = np.where(branches.imag >= 0, branches, np.nan)
    return modes[:, ~np.all(np.isnan(modes), axis=0)]


def root_locus(
    problem: StabilityProblem,
    name: str,
    values: Sequence[float],
    *,
    fixed: Mapping[str, float] | None = None,
    rtol: float = 1e-10,
) -> xr.Dataset:
    """Frequency and growth rate of every tracked mode of steady sliding over ``values``
    of parameter ``name`` (user units, :meth:`StabilityProblem.unit`), other parameters
    at ``fixed`` over the problem's base values.

    Variables on dimensions (``name``, ``mode``): ``frequency`` [Hz], ``growth_rate``
    (real part of the eigenvalue) [1/s], ``damping_ratio``; on ``name``: ``max_real``
    [1/s]; on ``crossing``: ``crossing_value`` (user units), ``crossing_frequency`` [Hz]
    and ``crossing_direction`` (+1 stable to unstable as the parameter increases, -1
    back): the zeros of the largest real part, refined by Brent's method to ``rtol``
    relative to the range.
    """
    import xarray as xr

    problem.check_name(name)
    fixed = dict(fixed or {})
    if name in fixed:
        raise ParameterError(f"{name} is both varied and fixed; give it once")
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size < 2 or not np.all(np.isfinite(values)):
        raise ParameterError(f"{name}: a root locus needs at least two finite values")
    if not np.all(np.diff(values) > 0):
        raise ParameterError(f"{name}: the values of a root locus must increase strictly")
    # validate the extremes once, so that a bad range names its parameter up front
    problem.vector({**fixed, name: float(values.min())})
    problem.vector({**fixed, name: float(values.max())})

    spectra = np.array([np.linalg.eigvals(problem.linearise({**fixed, name: x})[0]) for x in values])
    modes = _modes(track_eigenvalues(spectra))
    growth = spectra.real.max(axis=1)
    # a neutral largest real part (an undamped mode, round-off of either sign) is no side
    # of a crossing: only a definite change of sign is refined
    neutral = np.abs(growth) <= NEUTRAL_TOLERANCE * np.abs(spectra).max(axis=1)
    crossings = refine_crossings(problem, name, values, np.where(neutral, np.nan, growth), fixed, rtol=rtol)

    absent = np.isnan(modes)
    frequency = np.where(absent, np.nan, np.abs(modes.imag) / (2 * math.pi))
    magnitude = np.abs(modes)
    with np.errstate(invalid="ignore", divide="ignore"):
        damping = np.where(absent, np.nan, np.where(magnitude > 0, -modes.real / magnitude, 0.0))
    dims = (name, "mode")
    rate_unit, freq_unit = problem.system.rate_unit, problem.system.frequency_unit
    coords = {
        name: xr.Variable(name, values, {"units": problem.unit(name), "long_name": problem.long_name(name)}),
        "mode": xr.Variable("mode", np.arange(modes.shape[1]), {"long_name": "tracked mode (continuous branch)"}),
        "crossing": np.arange(len(crossings)),
    }
    data = {
        "frequency": (dims, frequency, {"units": freq_unit, "long_name": "frequency"}),
        "growth_rate": (dims, modes.real, {"units": rate_unit, "long_name": "growth rate (real part of the eigenvalue)"}),
        "damping_ratio": (dims, damping, {"units": "", "long_name": "damping ratio"}),
        "max_real": (name, growth, {"units": rate_unit, "long_name": "largest real part of the eigenvalues"}),
        "crossing_value": ("crossing", [c.value for c in crossings],
                           {"units": problem.unit(name), "long_name": f"{name} where the largest real part is 0"}),
        "crossing_frequency": ("crossing", [c.frequency_hz for c in crossings],
                               {"units": freq_unit, "long_name": "frequency of the mode crossing zero"}),
        "crossing_direction": ("crossing", np.array([_direction(c) for c in crossings], dtype=np.int8),
                               {"units": "", "long_name": "+1: stable to unstable as the parameter grows; -1: back"}),
    }  # fmt: skip
    attrs = {
        "system": problem.system.spec,
        "parameter": name,
        "fixed": fixed,
        "parameters": problem.describe(fixed),
        "parameter_units": problem.units(),
        "brakevib_version": __version__,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _direction(crossing: Crossing) -> int:
    return 1 if crossing.unstable_side == "above" else -1


def locus_crossings(ds: xr.Dataset) -> list[dict]:
    """The zero crossings stored in a :func:`root_locus` Dataset, as JSON-ready records:
    ``value`` (user units), ``frequency_hz``, ``direction`` ("stable->unstable" or
    "unstable->stable", as the parameter increases)."""
    return [{"value": float(v), "frequency_hz": float(f),
             "direction": "stable->unstable" if d > 0 else "unstable->stable"}
            for v, f, d in zip(ds["crossing_value"].values, ds["crossing_frequency"].values,
                               ds["crossing_direction"].values)]  # fmt: skip
