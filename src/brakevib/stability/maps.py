"""Stability maps over two parameters, with the boundary traced by root finding.

On a grid of two parameters the largest real part of the eigenvalues of steady sliding
(and the frequency and damping ratio of that least stable mode) form a Dataset with
the parameters as coordinates in user units. The stability boundary is not read off the
grid: along the first parameter, for every value of the second, each sign change of the
largest real part is refined by Brent's method (:func:`~brakevib.stability.onset.refine_crossings`).

A large system's map is computed row by row (:data:`STRUCTURED_DIMENSION`): where its
Jacobian is affine in the first parameter with a slope of low rank, from one
eigendecomposition a row (:mod:`.lowrank`), every point checked and the dense eigenvalues
where a check fails. Its rows, or a large system's points, are spread over threads (the
eigenvalue solver releases the GIL), with the linear algebra on one thread per task, so
the map does not depend on the split.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import xarray as xr

from .._version import __version__
from ..errors import ParameterError
from .lowrank import affine_family
from .modes import least_stable
from .onset import refine_crossings
from .problem import StabilityProblem

STRUCTURED_DIMENSION = 64
"""From this many states on, a map is computed row by row (one row: the first parameter
over its values, the second fixed), each row through :mod:`.lowrank` where the Jacobian
is affine in the first parameter with a slope of low rank (a matrix model's brake force):
one eigendecomposition a row, every point checked, the dense eigenvalues where a check
fails or the row is not of that form."""

THREADED_DIMENSION = 64
"""From this many states on, a map's points are computed on every core (below, the
Python around a small eigenvalue problem costs more than it gains)."""


def _map(function, items, dimension: int) -> list:
    """``[function(x) for x in items]``, on a thread per core for a system of
    ``dimension`` states from :data:`THREADED_DIMENSION` on; BLAS and LAPACK on one
    thread per call either way (:func:`~brakevib.ensemble.run.on_threads`)."""
    from ..ensemble.run import available_threads, on_threads

    return on_threads(function, items, available_threads() if dimension >= THREADED_DIMENSION else 1)


def _structured_row(problem: StabilityProblem, name1: str, values1: np.ndarray, fixed: dict, trace: bool,
                    rtol: float) -> tuple[list, list | None]:  # fmt: skip
    """The least stable modes of one row of a large system's map (``name1`` over
    ``values1``, ``fixed`` the second parameter) and, with ``trace``, its crossings: from
    the row's :class:`~brakevib.stability.lowrank.AffineFamily` where the Jacobian is
    affine in ``name1`` with a slope of low rank (every point checked, the dense
    eigenvalues where a check fails), else the dense eigenvalues point by point."""

    def jacobian(a: float) -> np.ndarray:
        return problem.linearise({**fixed, name1: a})[0]

    family = affine_family(jacobian, values1)

    def spectrum(a: float, start: np.ndarray | None) -> tuple[np.ndarray, bool]:
        """Every eigenvalue at ``a``, and whether the family gave them (root k continues
        root k of ``start``) or the dense solver."""
        J = jacobian(a)
        if family is not None:
            lam = family.eigenvalues(a, J, family.start(a) if start is None else start)
            if lam is not None:
                return lam, True
        return np.linalg.eigvals(J), False

    roots, from_family = [], []
    for i, a in enumerate(values1):
        start = roots[-1] if roots else None
        if i >= 2 and from_family[-1] and from_family[-2]:  # the secant through the last two
            start = start + (a - values1[i - 1]) / (values1[i - 1] - values1[i - 2]) * (start - roots[-2])
        lam, structured = spectrum(float(a), start)
        roots.append(lam)
        from_family.append(structured)
    modes = [least_stable(lam) for lam in roots]
    if not trace:
        return modes, None

    def eigenvalues(x: float) -> np.ndarray:
        return spectrum(x, roots[int(np.argmin(np.abs(values1 - x)))])[0]

    growth = np.array([m[0] for m in modes])
    crossings = refine_crossings(problem, name1, values1, growth, fixed, rtol=rtol,
                                 eigenvalues=None if family is None else eigenvalues)  # fmt: skip
    return modes, crossings


def stability_map(
    problem: StabilityProblem,
    first: tuple[str, Sequence[float]],
    second: tuple[str, Sequence[float]],
    *,
    trace: bool = True,
    rtol: float = 1e-10,
) -> xr.Dataset:
    """Largest real part over the grid ``first`` x ``second`` (each ``(name, values)``,
    user units), and the boundary traced along ``first`` for each value of ``second``.

    Variables: ``max_real`` [1/s], ``frequency`` [Hz] and ``damping_ratio`` of the least
    stable mode, ``unstable`` (1/0), on dimensions (second, first); with ``trace``,
    ``boundary`` (second, crossing): the values of ``first`` where ``max_real`` = 0 (NaN
    where fewer crossings), and ``boundary_frequency`` [Hz] there.
    """
    (name1, values1), (name2, values2) = first, second
    for name in (name1, name2):
        problem.check_name(name)
    if name1 == name2:
        raise ParameterError(f"both map axes vary {name1!r}; vary two different parameters")
    values1, values2 = np.asarray(values1, dtype=float), np.asarray(values2, dtype=float)
    for name, values in ((name1, values1), (name2, values2)):
        if values.ndim != 1 or values.size < 2 or not np.all(np.isfinite(values)):
            raise ParameterError(f"{name}: a map axis needs at least two finite values")
        # validate the extremes once, so that a bad range names its parameter up front
        problem.vector({name: float(values.min())})
        problem.vector({name: float(values.max())})

    shape = (values2.size, values1.size)
    dimension = problem.system.dimension

    rows = None
    if dimension >= STRUCTURED_DIMENSION:
        rows = _map(lambda b: _structured_row(problem, name1, values1, {name2: b}, trace, rtol), values2, dimension)
        modes = np.array([m for row in rows for m in row[0]], dtype=float)
    else:

        def point(ba):
            return least_stable(np.linalg.eigvals(problem.linearise({name1: ba[1], name2: ba[0]})[0]))

        modes = np.array(_map(point, ((b, a) for b in values2 for a in values1), dimension), dtype=float)
    max_real, frequency, damping = (modes[:, c].reshape(shape) for c in range(3))

    def coord(name, values):
        return xr.Variable(name, values, {"units": problem.unit(name), "long_name": problem.long_name(name)})

    coords = {name1: coord(name1, values1), name2: coord(name2, values2)}
    rate_unit, freq_unit = problem.system.rate_unit, problem.system.frequency_unit
    dims = (name2, name1)
    data = {
        "max_real": (dims, max_real, {"units": rate_unit, "long_name": "largest real part of the eigenvalues"}),
        "frequency": (dims, frequency, {"units": freq_unit, "long_name": "frequency of the least stable mode"}),
        "damping_ratio": (dims, damping, {"units": "", "long_name": "damping ratio of the least stable mode"}),
        "unstable": (dims, (max_real > 0).astype(np.int8), {"units": "", "long_name": "steady sliding unstable (1)"}),
    }
    attrs = {
        "system": problem.system.spec,
        "traced_along": name1,
        "parameters": problem.describe(),
        "parameter_units": problem.units(),
        "brakevib_version": __version__,
    }
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    if trace:
        if rows is not None:
            rows = [row[1] for row in rows]
        else:

            def crossings(jb):
                return refine_crossings(problem, name1, values1, max_real[jb[0]], {name2: jb[1]}, rtol=rtol)

            rows = _map(crossings, enumerate(values2), dimension)
        count = max([len(r) for r in rows] + [1])
        boundary = np.full((values2.size, count), np.nan)
        boundary_frequency = np.full((values2.size, count), np.nan)
        for j, row in enumerate(rows):
            for n, crossing in enumerate(row):
                boundary[j, n] = crossing.value
                boundary_frequency[j, n] = crossing.frequency_hz
        ds["boundary"] = ((name2, "crossing"), boundary,
                          {"units": problem.unit(name1), "long_name": f"critical {name1} (max_real = 0)"})
        ds["boundary_frequency"] = ((name2, "crossing"), boundary_frequency,
                                    {"units": freq_unit, "long_name": "frequency of the mode crossing the boundary"})
        ds = ds.assign_coords(crossing=np.arange(count))
    return ds
