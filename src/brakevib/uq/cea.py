"""Complex eigenvalue analysis over many samples at once: the probability that steady
sliding is unstable, at a point and over a map, and each sample's critical value.

A sample is a parameter vector: the base values and options of ``brakevib stability``
(:func:`~brakevib.cli.options.system_values`: ``values`` SI by quantity name, the builder's
``options``) with the uncertain quantities set to the sample's values (:func:`sample_vectors`).
Each is linearised about its steady state (:func:`linearised`): by default
Newton's method on the whole batch (its right-hand sides and Jacobians in one compiled
loop, :mod:`._kernels`), checked against the system's own steady state, which equals it
to rounding (the brake's least stable modes within 1e-13 of |lambda|); with
``steady="system"`` as :meth:`~brakevib.stability.problem.StabilityProblem.linearise`
does it (:meth:`~brakevib.model.system.System.steady_state` row by row, then the
Jacobian kernel), bit for bit the single-point numbers and slower where the system's
steady state is Python. The eigenvalues of the stack of Jacobians come from
``np.linalg.eigvals`` in chunks on every core (:func:`spectra`; threads: the loop and
LAPACK release the GIL; BLAS on one thread per call, so a sample's numbers do not depend
on the split). The least stable mode of each sample is
:func:`~brakevib.stability.modes.least_stable`'s arithmetic, vectorised
(:func:`least_stable_of`). A sample is *unstable* as in
:func:`~brakevib.stability.modes.modal_analysis` (the verdict ``brakevib stability``
prints): some eigenvalue has ``Re lambda > NEUTRAL_TOLERANCE |lambda|``
(:func:`unstable_of`).

The probability of instability is the fraction of unstable samples, with the Wilson
score interval (:func:`wilson_interval`; for Sobol points the interval that as many
independent samples would have, which the quasi-random points usually beat).
:func:`probability_map` reuses the same samples at every point of a grid of two
quantities (common random numbers: the map is smooth where the boundary moves, and two
points' difference is estimated far better than either). :func:`critical_values` scans
one quantity for every sample at once and refines each sample's first crossing by
bisection on the whole batch (the scan of :func:`~brakevib.stability.onset.critical_value`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..analysis.proportions import wilson_interval
from ..errors import BrakevibError, ParameterError
from ..stability.modes import NEUTRAL_TOLERANCE
from .distributions import Joint

CHUNK = 2048
"""Samples per task at most (a few MB of Jacobians for the brake's 12 x 12)."""
MIN_CHUNK = 256
"""Samples per task at least (the Python around a task costs more below)."""


# -- parameter vectors ---------------------------------------------------------------


def sample_vectors(system, values: Mapping[str, float] | None, options: Mapping[str, Any] | None,
                   names: Sequence[str], X: np.ndarray) -> np.ndarray:  # fmt: skip
    """The parameter vectors (n, parameters) of ``system`` at the base ``values`` and
    ``options`` (as :meth:`~brakevib.model.system.System.vector` takes them) with the
    quantities ``names`` set to the columns of ``X`` (n, len(names), SI).

    The base vector is built once and each quantity's packed fields are filled in; this
    is checked, bit for bit, against the system's builder on the first row and the rows
    holding each column's extremes (a builder that derives other entries from them is
    called for every row instead), and every value against its quantity's bounds. A
    quantity of the tail (an entry of a matrix model's matrices,
    :attr:`~brakevib.model.quantity.Quantity.tail`) is written by the builder alone:
    every row is built."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    names = list(names)
    if X.shape[1] != len(names):
        raise ParameterError(f"samples of {len(names)} quantities ({', '.join(names)}), got {X.shape[1]} columns")
    values = dict(values or {})
    options = {k: v for k, v in (options or {}).items() if v is not None}
    quantities = [system.quantity(n) for n in names]
    for j, q in enumerate(quantities):
        column = X[:, j]
        low, high = q.bounds
        bad = ~np.isfinite(column) | (column < low) | (column > high)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            try:
                q.check(float(column[i]))
            except ParameterError as exc:
                raise ParameterError(f"sample {i}: {exc} (truncate its law: truncnormal)") from None

    def built(i: int) -> np.ndarray:
        try:
            return system.vector({**values, **{q.name: float(X[i, j]) for j, q in enumerate(quantities)}}, **options)
        except ParameterError as exc:
            raise ParameterError(f"sample {i}: {exc}") from None

    if any(q.tail for q in quantities):
        return np.stack([built(i) for i in range(X.shape[0])])
    base = system.vector(values, **options)
    P = np.repeat(base[None, :], X.shape[0], axis=0)
    for j, q in enumerate(quantities):
        for target in q.fields:
            P[:, system.parameter_names.index(target)] = X[:, j]

    rows = {0, *map(int, np.argmin(X, axis=0)), *map(int, np.argmax(X, axis=0))}
    if all(np.array_equal(built(i), P[i]) for i in sorted(rows)):
        return P
    return np.stack([built(i) for i in range(X.shape[0])])


# -- linearisation and eigenvalues -----------------------------------------------------


def _threads(threads: int | None) -> int:
    from ..ensemble.run import available_threads

    return available_threads() if threads is None else max(1, int(threads))


def _chunked(function: Callable[[slice], None], n: int, threads: int, chunk: int = CHUNK) -> None:
    """``function(slice)`` over ``range(n)`` in chunks, on ``threads`` threads, BLAS and
    LAPACK on one thread per call (:func:`~brakevib.ensemble.run.on_threads`)."""
    from ..ensemble.run import on_threads

    chunk = min(chunk, max(MIN_CHUNK, -(-n // threads)))  # every thread busy on a small batch
    on_threads(function, [slice(i, min(i + chunk, n)) for i in range(0, n, chunk)], threads)


STEADY = ("system", "newton")
"""How :func:`linearised` finds each sample's steady state."""
DEFAULT_STEADY = "newton"
NEWTON_RTOL = 1e-13
NEWTON_ITERATIONS = 50
AGREE = 1e-9
"""The batched Newton states must agree with the system's own at the checked rows to
this, relative to the largest state entry (else every row takes the system's own)."""


def steady_jacobians(system, P: np.ndarray, *, steady: str = DEFAULT_STEADY) -> np.ndarray:
    """The Jacobians (n, dim, dim) of steady sliding at the rows of ``P``
    (:func:`steady_states`, then the Jacobian kernel at t = 0)."""
    return linearised(system, P, steady=steady)[1]


def steady_states(system, P: np.ndarray, *, steady: str = DEFAULT_STEADY) -> np.ndarray:
    """The steady states (n, dim) at the rows of ``P`` (:func:`linearised`)."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    return _states(system, P, steady)


def linearised(system, P: np.ndarray, *, steady: str = DEFAULT_STEADY) -> tuple[np.ndarray, np.ndarray]:
    """(steady states (n, dim), Jacobians (n, dim, dim)) at the rows of ``P``.

    ``steady="system"``: each as
    :meth:`~brakevib.stability.problem.StabilityProblem.linearise` computes it (the
    system's :meth:`~brakevib.model.system.System.steady_state`, then its Jacobian kernel
    at t = 0): bit for bit the single-point numbers. ``"newton"``: Newton's method on the
    whole batch (the rule of :func:`~brakevib.model.system.newton_equilibrium`, the
    linear solves stacked) from the zero state, so that a row's result depends on that
    row alone (not on the batch, its chunks or the threads), checked
    against the system's own at the first, middle and last rows (every row takes the
    system's own if one differs by more than :data:`AGREE`): the same states to rounding
    (a few ulps for the brake, whose steady sliding is linear in the displacements), at
    a fraction of the cost where the system's closed form is Python. A sample without a
    steady state is one :class:`BrakevibError` naming it."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    Z = _states(system, P, steady)
    return Z, _jacobians(system, Z, P)


def _states(system, P: np.ndarray, steady: str) -> np.ndarray:
    if steady not in STEADY:
        raise ParameterError(f"steady = {steady!r}: known: {', '.join(STEADY)}")
    if steady == "newton":
        found = _newton(system, P)
        if found is not None:
            return found
    Z = np.empty((P.shape[0], system.dimension))
    for i in range(P.shape[0]):
        Z[i] = _system_steady(system, P, i)
    return Z


def _system_steady(system, P: np.ndarray, i: int) -> np.ndarray:
    try:
        return system.steady_state(P[i])
    except BrakevibError as exc:
        raise type(exc)(f"sample {i}: {exc}") from None


def _jacobians(system, Z: np.ndarray, P: np.ndarray, rows: np.ndarray | None = None, out: np.ndarray | None = None,
               F: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """The Jacobian kernel at t = 0 on ``rows`` (default all) of ``Z``, ``P``, into
    ``out`` (n, dim, dim), and the right-hand side into ``F`` if given, by the compiled
    loop :func:`~brakevib.uq._kernels.evaluate_rows`."""
    from ._kernels import evaluate_rows

    n, dim = Z.shape
    rows = np.arange(n, dtype=np.int64) if rows is None else np.ascontiguousarray(rows, dtype=np.int64)
    J = np.empty((n, dim, dim)) if out is None else out
    with_rhs = F is not None
    evaluate_rows(system.rhs, system.jacobian, Z, P, F if with_rhs else Z, J, rows, with_rhs)
    return J


def _newton(system, P: np.ndarray) -> np.ndarray | None:
    """Every row's steady state by Newton's method on the batch (see
    :func:`linearised`); None where it fails or disagrees with the system's own."""
    n, dim = P.shape[0], system.dimension
    Z = np.zeros((n, dim))  # each row from the zero state: its result depends on that row alone
    F = np.empty((n, dim))
    J = np.empty((n, dim, dim))
    active = np.arange(n, dtype=np.int64)
    for _ in range(NEWTON_ITERATIONS):
        _jacobians(system, Z, P, active, J, F)
        every = active.size == n  # plain views, not copies, while every row is active
        Ja, Fa = (J, F) if every else (J[active], F[active])
        try:
            step = np.linalg.solve(Ja, -Fa[..., None])[..., 0]
        except np.linalg.LinAlgError:
            return None
        if every:
            Z += step
            z = Z
        else:
            Z[active] += step
            z = Z[active]
        if not np.all(np.isfinite(z)):
            return None
        size = np.max(np.abs(step), axis=1)
        done = (size <= NEWTON_RTOL * np.max(np.abs(z), axis=1)) | (size < 1e-300)
        active = active[~done]
        if active.size == 0:
            break
    else:
        return None
    for i in sorted({0, n // 2, n - 1}):
        own = _system_steady(system, P, i)
        if np.max(np.abs(Z[i] - own)) > AGREE * max(np.max(np.abs(own)), 1e-300):
            return None
    return Z


def spectra(system, P: np.ndarray, *, steady: str = DEFAULT_STEADY, threads: int | None = None) -> np.ndarray:
    """Every eigenvalue (n, dim) of the Jacobian of steady sliding at each row of ``P``:
    :func:`steady_jacobians` and ``np.linalg.eigvals`` chunk by chunk on ``threads``
    threads (default every CPU this process may use; the compiled loop and LAPACK release
    the GIL)."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    lam = np.empty((P.shape[0], system.dimension), dtype=complex)

    def work(s: slice) -> None:
        lam[s] = np.linalg.eigvals(steady_jacobians(system, P[s], steady=steady))

    _chunked(work, P.shape[0], _threads(threads))
    return lam


def eigenvalues(J: np.ndarray, *, threads: int | None = None) -> np.ndarray:
    """``np.linalg.eigvals`` of each of the stack ``J`` (n, dim, dim), in chunks on
    ``threads`` threads (default every CPU this process may use); (n, dim) complex."""
    J = np.asarray(J, dtype=float)
    lam = np.empty(J.shape[:2], dtype=complex)

    def work(s: slice) -> None:
        lam[s] = np.linalg.eigvals(J[s])

    _chunked(work, J.shape[0], _threads(threads))
    return lam


def least_stable_of(lam: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(largest real part, frequency of that eigenvalue, its damping ratio) of each row of
    ``lam`` (n, dim): :func:`~brakevib.stability.modes.least_stable`'s arithmetic."""
    lam = np.atleast_2d(lam)
    k = np.argmax(lam.real, axis=1)
    worst = lam[np.arange(lam.shape[0]), k]
    # abs() of each scalar, as least_stable takes it: numpy's vectorised complex absolute
    # may round the last bit otherwise
    size = np.fromiter(map(abs, worst), dtype=float, count=worst.size)
    re, im = worst.real.copy(), worst.imag
    with np.errstate(divide="ignore", invalid="ignore"):
        damping = np.where(size > 0, -re / size, 0.0)
    return re, np.abs(im) / (2 * math.pi), damping


def unstable_of(lam: np.ndarray, neutral_tolerance: float = NEUTRAL_TOLERANCE) -> np.ndarray:
    """Whether each row of ``lam`` has a growing mode, the rule of
    :func:`~brakevib.stability.modes.modal_analysis` (``Re > tol |lambda|``)."""
    lam = np.atleast_2d(lam)
    size = np.abs(lam)
    growing = lam.real > neutral_tolerance * size
    # where the vectorised |lambda| might round otherwise than abs() of the scalar, which
    # modal_analysis takes, decide by the scalar's
    near = np.abs(lam.real - neutral_tolerance * size) <= 8 * np.finfo(float).eps * neutral_tolerance * size
    for i, k in zip(*np.nonzero(near)):
        growing[i, k] = lam[i, k].real > neutral_tolerance * abs(lam[i, k])
    return np.any(growing, axis=1)


def least_stable_batch(system, P: np.ndarray, *, steady: str = DEFAULT_STEADY,
                       threads: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """(largest real part [rate unit], frequency [frequency unit], damping ratio) of the
    least stable mode at each row of ``P``: the single-point numbers
    (:func:`~brakevib.stability.modes.largest_real_part`), bit for bit."""
    return least_stable_of(spectra(system, P, steady=steady, threads=threads))


# -- probability of instability ---------------------------------------------------------


def summary(values) -> dict | None:
    """Mean, standard deviation, extremes and the 5, 50, 95 % quantiles of the finite
    ``values`` (a sample's largest real parts, its critical values), as a dict for JSON;
    None when there are none."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if not values.size:
        return None
    q05, q50, q95 = np.quantile(values, [0.05, 0.5, 0.95])
    return {"count": int(values.size), "mean": float(values.mean()), "std": float(values.std(ddof=1)) if values.size > 1
            else 0.0, "min": float(values.min()), "q05": float(q05), "median": float(q50), "q95": float(q95),
            "max": float(values.max())}  # fmt: skip


@dataclass(frozen=True)
class UQPoint:
    """The probability of instability at one operating point, and every sample's least
    stable mode (growth rate = its real part, in the system's rate unit; frequency in its
    frequency unit)."""

    probability: float
    ci: tuple[float, float]
    samples: int
    unstable_count: int
    level: float
    method: str
    seed: int | None
    names: tuple[str, ...]
    X: np.ndarray = field(repr=False)  # (n, d) the samples, SI
    unstable: np.ndarray = field(repr=False)  # (n,) bool
    growth_rate: np.ndarray = field(repr=False)  # (n,) largest real part
    frequency: np.ndarray = field(repr=False)  # (n,) of that eigenvalue
    damping_ratio: np.ndarray = field(repr=False)
    eigenvalues: np.ndarray | None = field(default=None, repr=False)  # (n, dim) with keep_eigenvalues

    def unstable_modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(sample index, frequency, growth rate) of every growing mode of every sample
        (each complex pair once); needs ``keep_eigenvalues``."""
        if self.eigenvalues is None:
            raise ParameterError("unstable_modes needs the eigenvalues: probability_unstable(..., "
                                 "keep_eigenvalues=True)")
        lam = self.eigenvalues
        growing = (lam.real > NEUTRAL_TOLERANCE * np.abs(lam)) & (lam.imag >= 0)
        rows, cols = np.nonzero(growing)
        picked = lam[rows, cols]
        return rows, np.abs(picked.imag) / (2 * math.pi), picked.real.copy()

    def to_dataset(self, system, attrs: Mapping[str, Any] | None = None):
        """The samples as an ``xarray.Dataset`` over ``sample``: each uncertain quantity in
        its user unit, ``unstable``, ``growth_rate`` (the largest real part),
        ``frequency`` and ``damping_ratio`` of the least stable mode; the probability, its
        interval and the sampling in ``attrs``."""
        import xarray as xr

        data = {}
        for j, name in enumerate(self.names):
            q = system.quantity(name)
            data[name] = ("sample", self.X[:, j] / q.factor,
                          {"units": q.display_unit, "long_name": q.long_name or name})  # fmt: skip
        data.update({
            "unstable": ("sample", self.unstable.astype(np.int8),
                         {"units": "", "long_name": "steady sliding unstable (1)"}),
            "growth_rate": ("sample", self.growth_rate, {"units": system.rate_unit,
                                                          "long_name": "largest real part of the eigenvalues"}),
            "frequency": ("sample", self.frequency, {"units": system.frequency_unit,
                                                      "long_name": "frequency of the least stable mode"}),
            "damping_ratio": ("sample", self.damping_ratio, {"units": "",
                                                              "long_name": "damping ratio of the least stable mode"}),
        })  # fmt: skip
        summary = {"probability_unstable": self.probability, "ci_low": self.ci[0], "ci_high": self.ci[1],
                   "samples": self.samples, "unstable_samples": self.unstable_count, "level": self.level,
                   "method": self.method, "seed": -1 if self.seed is None else int(self.seed),
                   "system": system.spec}  # fmt: skip
        return xr.Dataset(data, coords={"sample": np.arange(self.samples)}, attrs={**summary, **dict(attrs or {})})

    def to_dict(self) -> dict:
        """``probability_unstable``, ``ci``, ``samples`` and the summary beside them."""
        unstable = self.unstable
        return {
            "probability_unstable": self.probability,
            "ci": [float(self.ci[0]), float(self.ci[1])],
            "samples": self.samples,
            "unstable_samples": self.unstable_count,
            "level": self.level,
            "method": self.method,
            "seed": self.seed,
            "uncertain": list(self.names),
            "max_real": {"mean": float(np.mean(self.growth_rate)), "max": float(np.max(self.growth_rate))},
            "unstable_frequency": (
                {"mean": float(np.mean(self.frequency[unstable])), "min": float(np.min(self.frequency[unstable])),
                 "max": float(np.max(self.frequency[unstable]))} if unstable.any() else None),
        }  # fmt: skip


def _draw(joint: Joint, samples: int, method: str, seed, X) -> np.ndarray:
    if X is not None:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != joint.dimension:
            raise ParameterError(f"given samples have {X.shape[1]} columns, the joint law {joint.dimension}")
        return X
    return joint.sample(samples, method=method, seed=seed)


def probability_unstable(system, values: Mapping[str, float] | None, options: Mapping[str, Any] | None, joint: Joint,
                         samples: int = 4096, method: str = "sobol", seed: int | None = 0, level: float = 0.95, *,
                         X: np.ndarray | None = None, keep_eigenvalues: bool = False,
                         steady: str = DEFAULT_STEADY, threads: int | None = None) -> UQPoint:  # fmt: skip
    """The probability that steady sliding is unstable at the point ``values`` (SI, by
    quantity name) with ``options`` (the builder's: friction law, formulation, preset),
    the quantities of ``joint`` drawn ``samples`` times by ``method`` (or given as ``X``
    (n, d), SI), with its Wilson interval at ``level``."""
    how = method if X is None else "given"
    X = _draw(joint, samples, method, seed, X)
    P = sample_vectors(system, values, options, joint.names, X)
    lam = spectra(system, P, steady=steady, threads=threads)
    re, freq, damping = least_stable_of(lam)
    unstable = unstable_of(lam)
    k, n = int(unstable.sum()), int(X.shape[0])
    low, high = wilson_interval(k, n, level)
    return UQPoint(k / n, (float(low), float(high)), n, k, level, how, seed, joint.names,
                   X, unstable, re, freq, damping, lam if keep_eigenvalues else None)  # fmt: skip


def probability_map(system, varies: Sequence[tuple[str, Sequence[float]]], values: Mapping[str, float] | None,
                    options: Mapping[str, Any] | None, joint: Joint, samples: int = 4096, method: str = "sobol",
                    seed: int | None = 0, level: float = 0.95, *, X: np.ndarray | None = None,
                    steady: str = DEFAULT_STEADY, threads: int | None = None, executor=None,
                    progress: Callable[[float], None] | None = None):  # fmt: skip
    """The probability of instability over a grid of two quantities ``varies`` = [(name,
    values in its user unit), (name, values)] (as ``brakevib stability --vary`` gives
    them; a :class:`~brakevib.model.quantity.Quantity` for a name will do), the same
    samples of ``joint`` at every point; an ``xarray.Dataset`` with dims (second, first)
    as :func:`~brakevib.stability.maps.stability_map`'s: ``probability``, ``ci_low``,
    ``ci_high``, ``unstable_count``, ``mean_max_real``. Computed in chunks of points on
    ``executor`` (default: this process's ``threads``; :mod:`.chunked`, which also writes
    them to a resumable store); ``progress(fraction)`` is called after each chunk."""
    from .chunked import map_dataset, map_spec, run_chunked

    spec = map_spec(system, varies, values, options, joint, samples, method, seed, X=X, steady=steady)
    result, _ = run_chunked(spec, executor, threads=threads, progress=progress)
    return map_dataset(system, spec, result, level)


# -- critical values -------------------------------------------------------------------


@dataclass(frozen=True)
class CriticalValues:
    """Each sample's critical value of ``quantity`` (user units; NaN where the range holds
    no crossing) and the least stable mode's frequency there; ``above``: the unstable
    side is above it; ``stable_throughout`` where there is no crossing."""

    quantity: str
    unit: str
    range: tuple[float, float]
    value: np.ndarray
    frequency: np.ndarray
    hopf: np.ndarray
    above: np.ndarray
    stable_throughout: np.ndarray

    def to_dict(self) -> dict:
        found = np.isfinite(self.value)
        return {"quantity": self.quantity, "unit": self.unit, "range": list(self.range), "samples": int(found.size),
                "found": int(found.sum()), "stable_throughout": int(self.stable_throughout.sum()),
                "mean": float(np.mean(self.value[found])) if found.any() else None,
                "std": float(np.std(self.value[found])) if found.any() else None}  # fmt: skip


def critical_values(system, quantity: str, P: np.ndarray, low: float | None = None, high: float | None = None, *,
                    scan: int = 64,
                    rtol: float = 1e-10, steady: str = DEFAULT_STEADY, threads: int | None = None,
                    chunk: int = 256) -> CriticalValues:  # fmt: skip
    """The critical value of ``quantity`` in [low, high] (user units) for each row of
    ``P`` (parameter vectors, :func:`sample_vectors`): the scan of
    :func:`~brakevib.stability.onset.critical_value` (default range: the quantity's
    :attr:`~brakevib.model.quantity.Quantity.span`; ``scan`` points,
    :func:`~brakevib.stability.onset.scan_grid`), every sample at once, each sample's
    first sign change of the largest real part from ``low`` refined by bisection of the
    whole batch to ``rtol`` times the range's larger end (where
    :func:`~brakevib.stability.onset.critical_value` uses Brent's method: the two agree
    to that tolerance). The quantity's packed fields are set in each row, its value times
    its user unit's factor, as a system without a builder packs it (and the brake's
    builder: its pressure and speed are packed as given); an entry of a matrix model's
    matrices is written by the model (:meth:`~brakevib.model.system.System.write`)."""
    from ..stability.onset import scan_grid

    q = system.quantity(quantity)
    if low is None or high is None:
        if q.span is None:
            raise ParameterError(f"critical {q.name}: give its range (low, high); the quantity has no default span")
        low, high = (q.span[0] if low is None else low), (q.span[1] if high is None else high)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ParameterError(f"range of {quantity} = {low!r}:{high!r}: expected two numbers, low < high")
    q.check(q.to_si(low))
    q.check(q.to_si(high))
    P = np.atleast_2d(np.asarray(P, dtype=float))
    index = None if q.tail else [system.parameter_names.index(f) for f in q.fields]
    grid = scan_grid(low, high, scan)
    xtol = rtol * max(abs(grid[0]), abs(grid[-1]), 1e-300)
    n = P.shape[0]
    value, frequency = np.full(n, np.nan), np.full(n, np.nan)
    hopf, above, stable = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)

    def at(rows: np.ndarray, x: np.ndarray) -> np.ndarray:
        if index is None:  # an entry of a matrix model's matrices: each row written by the model
            Px = np.stack([system.write(row, q, v) for row, v in zip(rows, x * q.factor)])
        else:
            Px = rows.copy()
            Px[:, index] = (x * q.factor)[:, None]
        return spectra(system, Px, steady=steady, threads=threads)

    for start in range(0, n, chunk):
        rows = P[start:start + chunk]
        m = rows.shape[0]
        lam = at(np.repeat(rows, grid.size, axis=0), np.tile(grid, m))
        growth = np.max(lam.real, axis=1).reshape(m, grid.size)
        ga, gb = growth[:, :-1], growth[:, 1:]
        change = np.isfinite(ga) & np.isfinite(gb) & ((ga > 0) != (gb > 0))
        has = change.any(axis=1)
        out = slice(start, start + m)
        stable[out] = ~has & np.all(growth < 0, axis=1)
        if not has.any():
            continue
        first = np.argmax(change, axis=1)
        picked = np.flatnonzero(has)
        a, b = grid[first[picked]], grid[first[picked] + 1]
        g_a = ga[picked, first[picked]]
        g_b = gb[picked, first[picked]]
        above[start + picked] = g_b > 0
        on_a = g_a == 0
        left_positive = g_a > 0
        active = ~on_a
        while True:
            open_ = active & (b - a > 2 * xtol)
            if not open_.any():
                break
            k = np.flatnonzero(open_)
            mid = 0.5 * (a[k] + b[k])
            g = np.max(at(rows[picked[k]], mid).real, axis=1)
            right = (g > 0) == left_positive[k]  # the sign of the left end: the root is to the right
            a[k] = np.where(right, mid, a[k])
            b[k] = np.where(right, b[k], mid)
        root = np.where(on_a, a, 0.5 * (a + b))
        lam = at(rows[picked], root)
        kk = np.argmax(lam.real, axis=1)
        worst = lam[np.arange(picked.size), kk]
        value[start + picked] = root
        frequency[start + picked] = np.abs(worst.imag) / (2 * math.pi)
        hopf[start + picked] = np.abs(worst.imag) > 1e-8 * np.abs(worst)
    return CriticalValues(q.name, q.display_unit, (float(low), float(high)), value, frequency, hopf, above, stable)
