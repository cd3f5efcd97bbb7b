"""Orbit (bifurcation) diagrams of any :class:`~brakevib.model.system.System`.

For each value of a swept parameter: integrate, discard a transient, record samples of
one state (local maxima, Poincare section crossings or stroboscopic samples, see
:class:`Section`), optionally the largest Lyapunov exponent, and classify the motion
(:mod:`.regimes`). Initial states are either fresh at every value, or carried from the
previous value while sweeping up and then down (hysteresis, coexisting attractors).

Values run in parallel in worker processes; each value's work depends only on its
inputs (the seed of the tangent vector is the same for every value), so the result is
bit for bit the same for any number of workers.
"""

from __future__ import annotations

import math
import os
import pickle
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Callable, Sequence

import numpy as np
import xarray as xr

from .._version import __version__
from ..errors import DivergenceError, ParameterError, UnsettledError
from ..integrate import DEFAULT_BOUND
from ..integrate.choice import RK4, Integrator
from ..model.system import System
from ._kernels import MAXIMA, POINCARE, STROBE, _hermite, _hermite_root, orbit_segment
from .lyapunov import METHODS, discard_transient, largest_lyapunov
from .regimes import RegimeRule, classify

SECTIONS = {"maxima": MAXIMA, "poincare": POINCARE, "strobe": STROBE}
SWEEPS = ("fresh", "up-down")


@dataclass(frozen=True)
class Section:
    """What an orbit diagram samples of state ``coordinate``.

    ``kind``: ``maxima`` (local maxima, the default), ``poincare`` (crossings of the
    hyperplane ``plane_state`` = ``level`` in ``direction`` +1 increasing, -1 decreasing,
    0 both) or ``strobe`` (every ``period`` time units).
    """

    coordinate: str
    kind: str = "maxima"
    plane_state: str | None = None
    level: float = 0.0
    direction: int = 1
    period: float | None = None

    def validate(self, system: System, dt: float) -> None:
        names = system.state_names
        if self.kind not in SECTIONS:
            raise ParameterError(f"unknown section {self.kind!r}; known: {', '.join(SECTIONS)}")
        if self.coordinate not in names:
            raise ParameterError(f"unknown coordinate {self.coordinate!r} of {system.name!r}; states: {', '.join(names)}")
        if self.kind == "poincare" and self.plane_state not in names:
            raise ParameterError(f"the Poincare section needs a plane state of {system.name!r}: {', '.join(names)}")
        if self.direction not in (-1, 0, 1):
            raise ParameterError(f"section direction {self.direction!r}: must be +1, -1 or 0")
        if self.kind == "strobe" and not (self.period and math.isfinite(self.period) and self.period >= dt):
            raise ParameterError(f"strobe period {self.period!r}: must be a time of at least one step dt = {dt:g}")


@dataclass(frozen=True)
class OrbitSettings:
    """Integration and recording settings shared by every value of a sweep (times in
    the system's unit): RK4 step, recorded ``duration`` after the ``transient``, the
    :class:`Section`, at most ``max_samples`` stored per value; with ``lyapunov`` (a
    method of :mod:`.lyapunov`) the largest exponent over ``lyapunov_duration`` (default
    ``duration``) from the end of the record, with ``d0``, ``align`` (a time or
    ``"auto"``), ``scale``, ``seed`` as there, and with ``settle`` after a further
    transient from the record's end that must settle (else the value's exponent is NaN,
    ``lyapunov_settled`` False); linear ``observables`` (name -> weights per state) whose
    range is kept; the ``integrator`` (RK4, or adaptive with ``dt`` its output grid,
    :func:`~brakevib.integrate.choice.choose_integrator`)."""

    dt: float
    duration: float
    transient: float
    section: Section
    max_samples: int = 1000
    lyapunov: str | None = None
    lyapunov_duration: float | None = None
    d0: float = 1e-9
    align: float | str = 0.0
    settle: bool = False
    scale: tuple[float, ...] | None = None
    seed: int = 0
    bound: float = DEFAULT_BOUND
    observables: dict[str, tuple[float, ...]] = field(default_factory=dict)
    rule: RegimeRule = RegimeRule()
    integrator: Integrator = RK4

    def validate(self, system: System) -> None:
        for name in ("dt", "duration"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} = {value!r}: must be a positive time")
        if not (math.isfinite(self.transient) and self.transient >= 0):
            raise ParameterError(f"transient = {self.transient!r}: must be a non-negative time")
        if self.duration < 4 * self.dt:
            raise ParameterError(f"duration = {self.duration:g} holds fewer than 4 steps of dt = {self.dt:g}")
        if self.lyapunov is not None and self.lyapunov not in METHODS:
            raise ParameterError(f"unknown Lyapunov method {self.lyapunov!r}; known: {', '.join(METHODS)}")
        if self.max_samples < 1:
            raise ParameterError(f"max_samples = {self.max_samples}: must be at least 1")
        for name, row in self.observables.items():
            if len(row) != system.dimension:
                raise ParameterError(f"observable {name!r} needs {system.dimension} weights, got {len(row)}")
        self.section.validate(system, self.dt)


@dataclass(frozen=True)
class OrbitRecord:
    """What one value of a sweep produced (arrays NaN-free, of the recorded length)."""

    samples: np.ndarray
    times: np.ndarray
    found: int
    ranges: np.ndarray  # (observables, 4): min, max over the 1st half, min, max over the 2nd half
    final_state: np.ndarray
    diverged_at: float = math.nan
    largest_lyapunov: float = math.nan
    lyapunov_error: float = math.nan
    lyapunov_transient: float = 0.0  # the transient run before the exponent (settings.settle)
    lyapunov_settled: bool = True


def record_exponent(system: System, p: np.ndarray, z: np.ndarray, s: OrbitSettings) -> tuple[float, float, float, bool]:
    """(largest exponent, uncertainty, transient run, settled) from the record's final
    state ``z`` by the settings' method; with ``s.settle`` after a transient of at least
    ``s.transient`` that must settle (:func:`~.lyapunov.settle_transient`), else NaN."""
    try:
        res = largest_lyapunov(system, p, z, method=s.lyapunov, dt=s.dt, duration=s.lyapunov_duration or s.duration,
                               d0=s.d0, align=s.align, scale=s.scale, seed=s.seed, bound=s.bound,
                               integrator=s.integrator,
                               **({"transient": s.transient, "settle": True} if s.settle else {}))  # fmt: skip
    except UnsettledError as exc:
        return math.nan, math.nan, exc.transient, False
    return res.largest, float(res.uncertainty[0]), res.settings["transient"], True


def exponent_record(system: System, p: np.ndarray, z: np.ndarray, s: OrbitSettings) -> OrbitRecord:
    """An :class:`OrbitRecord` holding only the exponent from ``z`` (:func:`record_exponent`),
    for a runner whose records came from elsewhere (:mod:`brakevib.ensemble.orbits`)."""
    empty = np.empty(0)
    try:
        lam, err, extra, settled = record_exponent(system, p, z, s)
    except DivergenceError as exc:
        return OrbitRecord(empty, empty, 0, np.empty((0, 4)), z, exc.time)
    return OrbitRecord(empty, empty, 0, np.empty((0, 4)), z, math.nan, lam, err, extra, settled)


def record_orbit(system: System, p: np.ndarray, z0: np.ndarray, settings: OrbitSettings) -> OrbitRecord:
    """Integrate from ``z0``, discard the transient, record samples (and the exponent)."""
    s = settings
    p = np.ascontiguousarray(p, dtype=float)
    idx = system.state_names.index
    sec = s.section
    n = system.dimension
    obs = np.zeros((1 + len(s.observables), n))
    obs[0, idx(sec.coordinate)] = 1.0
    for row, weights in enumerate(s.observables.values(), start=1):
        obs[row] = weights
    ranges = np.empty((obs.shape[0], 4))
    ranges[:, 0::2] = math.inf
    ranges[:, 1::2] = -math.inf
    values = np.full(s.max_samples, math.nan)
    times = np.full(s.max_samples, math.nan)
    try:
        z, t0 = discard_transient(system, p, z0, s.dt, s.transient, s.bound, s.integrator)
    except DivergenceError as exc:
        return OrbitRecord(values[:0], times[:0], 0, np.full_like(ranges, math.nan), np.full(n, math.nan), exc.time)
    normal = np.zeros(n)
    if sec.kind == "poincare":
        normal[idx(sec.plane_state)] = 1.0
    strobe_every = max(1, int(round(sec.period / s.dt))) if sec.kind == "strobe" else 1
    n_steps = int(round(s.duration / s.dt))
    count = np.zeros(1, dtype=np.int64)
    halves = (n_steps // 2, n_steps - n_steps // 2)
    t = t0
    failed = -1
    for half, steps in enumerate(halves):
        r = np.empty((obs.shape[0], 2))
        r[:, 0], r[:, 1] = math.inf, -math.inf
        segment = partial(grid_orbit_segment, system, s.integrator) if s.integrator.adaptive else \
            partial(orbit_segment, system.rhs)  # fmt: skip
        failed = segment(z, p, t, s.dt, steps, SECTIONS[sec.kind], idx(sec.coordinate), normal, sec.level,
                         sec.direction, strobe_every, values, times, obs, r, count, s.bound)  # fmt: skip
        ranges[:, 2 * half : 2 * half + 2] = r
        if failed >= 0:
            t += failed * s.dt
            break
        t += steps * s.dt
    m = int(min(count[0], s.max_samples))
    if failed >= 0:
        return OrbitRecord(values[:m], times[:m], int(count[0]), ranges, z, t)
    lam = err = math.nan
    extra, settled = 0.0, True
    if s.lyapunov is not None:
        try:
            lam, err, extra, settled = record_exponent(system, p, z, s)
        except DivergenceError as exc:
            return OrbitRecord(values[:m], times[:m], int(count[0]), ranges, z, exc.time)
    return OrbitRecord(values[:m], times[:m], int(count[0]), ranges, z, math.nan, lam, err, extra, settled)


GRID_ROWS = 200_000
"""Rows of an adaptive run's output grid held at once by :func:`grid_orbit_segment`."""


def grid_orbit_segment(system: System, integrator: Integrator, z, p, t0, dt, n_steps, mode, coordinate, normal,
                       offset, direction, strobe_every, sample_values, sample_times, observables, ranges, count,
                       bound) -> int:  # fmt: skip
    """:func:`~._kernels.orbit_segment` for an adaptive ``integrator``: the same samples,
    by the same rules (maxima by the parabola through three grid points, Poincare
    crossings on the cubic Hermite interpolant between grid points, every
    ``strobe_every``-th grid point), from the states it gives on the grid ``t0 + i dt``,
    ``n_steps`` grid points, :data:`GRID_ROWS` at a time. Returns as the kernel."""
    capacity = sample_values.size
    prev = z[None].copy()  # the grid points before this piece: the maxima rule needs two
    done = 0
    found_values, found_times = [], []
    while done < n_steps:
        rows = min(GRID_ROWS, n_steps - done)
        out = np.empty((rows, z.size))
        failed = integrator.state_segment(system, z, p, t0 + done * dt, dt, rows, 1, out, bound)
        if failed >= 0:
            return done + failed
        grid = np.concatenate((prev, out))  # grid[j] at t0 + (done + j - len(prev) + 1) dt
        first = done + 1 - len(prev)  # grid step of grid[0]
        v = out @ observables.T
        ranges[:, 0] = np.minimum(ranges[:, 0], v.min(axis=0))
        ranges[:, 1] = np.maximum(ranges[:, 1], v.max(axis=0))
        c = grid[:, coordinate]
        if mode == MAXIMA:
            i = np.arange(1, c.size - 1)
            i = i[(c[i] > c[i - 1]) & (c[i] >= c[i + 1])]
            curv = c[i - 1] - 2.0 * c[i] + c[i + 1]
            shift = np.where(curv == 0.0, 0.0, 0.5 * (c[i - 1] - c[i + 1]) / np.where(curv == 0.0, 1.0, curv))
            found_values.append(c[i] - 0.25 * (c[i - 1] - c[i + 1]) * shift)
            found_times.append(t0 + (first + i + shift) * dt)
        elif mode == POINCARE:
            g = grid @ normal - offset
            j = np.arange(len(prev), c.size)  # the pairs ending at a new grid point
            up, down = (g[j - 1] < 0.0) & (g[j] >= 0.0), (g[j - 1] > 0.0) & (g[j] <= 0.0)
            for j in j[(up & (direction >= 0)) | (down & (direction <= 0))]:
                t = t0 + (first + j) * dt
                f0, f1 = system.f(t - dt, grid[j - 1], p), system.f(t, grid[j], p)
                frac = _hermite_root(grid[j - 1], grid[j], f0, f1, dt, normal, offset, g[j - 1] / (g[j - 1] - g[j]))
                found_values.append([_hermite(grid[j - 1, coordinate], grid[j, coordinate], f0[coordinate],
                                              f1[coordinate], dt, frac)])  # fmt: skip
                found_times.append([t - dt + frac * dt])
        else:
            j = np.arange(len(prev), c.size)
            j = j[(first + j) % strobe_every == 0]
            found_values.append(c[j])
            found_times.append(t0 + (first + j) * dt)
        prev = grid[-2:]
        done += rows
    values = np.concatenate(found_values) if found_values else np.empty(0)
    times = np.concatenate(found_times) if found_times else np.empty(0)
    start = int(count[0])
    keep = max(0, min(values.size, capacity - start))
    sample_values[start:start + keep] = values[:keep]
    sample_times[start:start + keep] = times[:keep]
    count[0] += values.size
    return -1


# -- sweeps -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    system: System
    p: np.ndarray
    names: tuple[str, ...]
    values: tuple[float, ...]
    z0: np.ndarray | Callable[[np.ndarray], np.ndarray]
    settings: OrbitSettings
    chain: bool  # carry the final state from one value to the next
    record: Callable | None = None  # record(system, p, z0, settings) -> OrbitRecord; None: record_orbit


def _with(system: System, p: np.ndarray, names: Sequence[str], value: float) -> np.ndarray:
    q = np.array(p, dtype=float)
    for name in names:
        q[system.parameter_names.index(name)] = value
    return q


def _start(z0, p: np.ndarray) -> np.ndarray:
    return np.array(z0(p) if callable(z0) else z0, dtype=float)


def _run(task: _Task) -> list[OrbitRecord]:
    out = []
    z = None
    for value in task.values:
        p = _with(task.system, task.p, task.names, value)
        start = _start(task.z0, p) if (z is None or not task.chain) else z
        rec = (task.record or record_orbit)(task.system, p, start, task.settings)
        out.append(rec)
        # after a divergence the chain starts afresh
        z = None if not np.all(np.isfinite(rec.final_state)) else rec.final_state.copy()
    return out


def default_workers() -> int:
    """Worker processes for sweeps: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_tasks(tasks: list[_Task], workers: int | None, progress: Callable[[float], None] | None) -> list:
    """Results of ``tasks`` in order, on ``workers`` processes (1: in this process; also
    when a task cannot be pickled, e.g. a lambda as initial state)."""
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ParameterError(f"workers = {workers}: must be at least 1")
    total = sum(len(t.values) for t in tasks)
    results: list = [None] * len(tasks)
    done = 0
    if workers > 1 and len(tasks) > 1:
        # Pickling a compiled kernel gives it an id that a forked worker finds in its copy
        # of the parent's memory; done only after the fork, every worker would rebuild and
        # recompile the kernels (seconds each). So pickle once before the workers start.
        # What cannot be pickled (a lambda as initial state) runs here instead.
        try:
            pickle.dumps(tasks)
        except (pickle.PicklingError, AttributeError, TypeError):
            workers = 1
    if workers == 1 or len(tasks) == 1:
        for i, task in enumerate(tasks):
            results[i] = _run(task)
            done += len(task.values)
            if progress:
                progress(done / total)
        return results
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
        futures = {pool.submit(_run, task): i for i, task in enumerate(tasks)}
        for future in as_completed(futures):
            i = futures[future]
            results[i] = future.result()
            done += len(tasks[i].values)
            if progress:
                progress(done / total)
    return results


def _records(tasks: list[_Task], workers: int | None, progress, runner: Callable | None) -> list[OrbitRecord]:
    """The record of each one-value task: by ``runner`` on all at once, else in workers."""
    if runner is None:
        return [r[0] for r in run_tasks(tasks, workers, progress)]
    system, settings = tasks[0].system, tasks[0].settings
    P = np.array([_with(t.system, t.p, t.names, t.values[0]) for t in tasks])
    Z0 = np.array([_start(t.z0, q) for t, q in zip(tasks, P)])
    return runner(system, P, Z0, settings, progress, record=tasks[0].record)


def _records_dataset(records: list[OrbitRecord], settings: OrbitSettings, system: System) -> dict:
    """Arrays over the values of one sweep direction."""
    rule = settings.rule
    n = len(records)
    width = max([1] + [r.samples.size for r in records])
    samples = np.full((n, width), math.nan)
    times = np.full((n, width), math.nan)
    regime, period, period_samples = [], np.full(n, math.nan), np.zeros(n, dtype=np.int64)
    n_obs = len(settings.observables)
    obs_min, obs_max = np.full((n, n_obs), math.nan), np.full((n, n_obs), math.nan)
    for i, r in enumerate(records):
        samples[i, : r.samples.size] = r.samples
        times[i, : r.times.size] = r.times
        diverged = math.isfinite(r.diverged_at)
        c = r.ranges[0]
        magnitude = float(np.max(np.abs(c))) if np.all(np.isfinite(c)) else math.nan
        reg = classify(r.samples, r.times, c[1] - c[0], c[3] - c[2], magnitude, diverged=diverged,
                       largest_lyapunov=None if settings.lyapunov is None else r.largest_lyapunov,
                       lyapunov_error=r.lyapunov_error, rule=rule)  # fmt: skip
        regime.append(reg.name)
        period[i], period_samples[i] = reg.period, reg.period_samples
        if n_obs:
            obs_min[i] = np.minimum(r.ranges[1:, 0], r.ranges[1:, 2])
            obs_max[i] = np.maximum(r.ranges[1:, 1], r.ranges[1:, 3])
    unit = system.state_units[system.state_names.index(settings.section.coordinate)]
    out = {
        "samples": (samples, {"units": unit, "long_name": f"{settings.section.kind} samples of {settings.section.coordinate}"}),
        "sample_time": (times, {"units": system.time_unit, "long_name": "time of each sample"}),
        "n_samples": (np.array([r.found for r in records]), {"long_name": "samples found (also those not stored)"}),
        "regime": (np.array(regime, dtype=object), {"long_name": "regime of motion (rule in attrs)"}),
        "period": (period, {"units": system.time_unit, "long_name": "period of a periodic regime"}),
        "period_samples": (period_samples, {"long_name": "period in samples (0 unless periodic)"}),
        "diverged_at": (np.array([r.diverged_at for r in records]), {"long_name": "time the run diverged (NaN: it did not)"}),
        "final_state": (np.array([r.final_state for r in records]), {"long_name": "state at the end of the record"}),
    }  # fmt: skip
    if settings.lyapunov is not None:
        lunit = system.rate_unit
        out["largest_lyapunov"] = (np.array([r.largest_lyapunov for r in records]),
                                   {"units": lunit, "long_name": "largest Lyapunov exponent"})  # fmt: skip
        out["lyapunov_uncertainty"] = (np.array([r.lyapunov_error for r in records]),
                                       {"units": lunit, "long_name": "uncertainty of the largest exponent"})  # fmt: skip
        if settings.settle:
            out["lyapunov_transient"] = (np.array([r.lyapunov_transient for r in records]),
                                         {"units": system.time_unit,
                                          "long_name": "transient run from the record's end before the exponent"})
            out["lyapunov_settled"] = (np.array([r.lyapunov_settled for r in records]),
                                       {"long_name": "the motion had stopped drifting (else the exponent is NaN)"})
    for j, name in enumerate(settings.observables):
        out[f"{name}_min"] = (obs_min[:, j], {"long_name": f"minimum of {name} over the record"})
        out[f"{name}_max"] = (obs_max[:, j], {"long_name": f"maximum of {name} over the record"})
    return out


def orbit_diagram(
    system: System,
    p: np.ndarray,
    parameter: str | Sequence[str],
    values: Sequence[float],
    settings: OrbitSettings,
    *,
    z0: np.ndarray | Callable[[np.ndarray], np.ndarray] | None = None,
    sweep: str = "fresh",
    label: str | None = None,
    coordinate_values: Sequence[float] | None = None,
    units: str = "",
    long_name: str | None = None,
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    record: Callable | None = None,
    runner: Callable | None = None,
) -> xr.Dataset:
    """The orbit diagram of ``system`` over ``values`` of ``parameter``.

    ``parameter`` names one entry of the system's parameter vector, or several set
    together (``("k1", "k3")``); ``values`` are in the system's units. The coordinate of
    the result is called ``label`` (default: the parameter) with ``coordinate_values``
    (default: ``values``) in ``units``. ``z0`` is the initial state, or a function of the
    parameter vector giving it (default: zeros). ``sweep``: ``fresh`` (start from ``z0``
    at every value) or ``up-down`` (carry the final state from value to value, up then
    down; the result gets a dimension ``direction``).

    Dataset: dims (``direction``,) ``label`` and ``sample``; variables ``samples``,
    ``sample_time``, ``regime`` (strings), ``period``, ``largest_lyapunov`` (if
    ``settings.lyapunov``), the observables' ranges; the rule and settings in attrs.
    ``record`` replaces :func:`record_orbit` (same signature; e.g. the event-driven
    stick-slip recorder of :mod:`brakevib.sweep.events`). ``runner`` replaces the
    worker processes of a fresh sweep: ``runner(system, P, Z0, settings, progress,
    record=record)`` returns an :class:`OrbitRecord` per row of the parameter matrix ``P``
    and initial states ``Z0`` (e.g. :class:`brakevib.ensemble.orbits.OrbitEnsemble`).
    """
    names = (parameter,) if isinstance(parameter, str) else tuple(parameter)
    for name in names:
        if name not in system.parameter_names:
            raise ParameterError(
                f"unknown parameter {name!r} of {system.name!r}; known: {', '.join(system.parameter_names)}"
            )
    if sweep not in SWEEPS:
        raise ParameterError(f"unknown sweep {sweep!r}; known: {', '.join(SWEEPS)}")
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size < 1 or not np.all(np.isfinite(values)):
        raise ParameterError("the swept values must be a non-empty list of finite numbers")
    settings.validate(system)
    z0 = np.zeros(system.dimension) if z0 is None else z0
    if not callable(z0) and np.shape(z0) != (system.dimension,):
        raise ParameterError(f"initial state has shape {np.shape(z0)}, system {system.name!r} needs ({system.dimension},)")
    p = np.ascontiguousarray(p, dtype=float)
    label = label or names[0]
    coord_values = values if coordinate_values is None else np.asarray(coordinate_values, dtype=float)
    coord = xr.Variable(label, coord_values, {"units": units, "long_name": long_name or label})
    if runner is not None and sweep != "fresh":
        raise ParameterError("a runner replaces the worker processes of a fresh sweep only")
    if sweep == "fresh":
        tasks = [_Task(system, p, names, (float(v),), z0, settings, False, record) for v in values]
        records = _records(tasks, workers, progress, runner)
        arrays = _records_dataset(records, settings, system)
        data = {k: ((label, "sample") if v[0].ndim == 2 else (label,), v[0], v[1]) for k, v in arrays.items()}
        data["final_state"] = ((label, "state"), arrays["final_state"][0], arrays["final_state"][1])
    else:
        order = np.argsort(values, kind="stable")
        up = tuple(float(v) for v in values[order])
        task = _Task(system, p, names, up + up[::-1], z0, settings, True, record)
        records = run_tasks([task], workers, progress)[0]
        n = len(up)
        parts = [_records_dataset(records[:n], settings, system), _records_dataset(records[n:][::-1], settings, system)]
        coord = xr.Variable(label, coord_values[order], coord.attrs)
        data = {}
        for k in parts[0]:
            a, b = parts[0][k][0], parts[1][k][0]
            if a.ndim == 2:
                width = max(a.shape[1], b.shape[1])
                pad = lambda x: np.pad(x, ((0, 0), (0, width - x.shape[1])), constant_values=math.nan)  # noqa: E731
                a, b = (pad(a), pad(b)) if k != "final_state" else (a, b)
            dims = ("direction", label) + (("state",) if k == "final_state" else ("sample",) if a.ndim == 2 else ())
            data[k] = (dims, np.stack([a, b]), parts[0][k][1])
    coords = {label: coord, "state": ("state", list(system.state_names))}
    if sweep == "up-down":
        coords["direction"] = ("direction", ["up", "down"])
    attrs = {
        "system": system.name, "parameter": label, "parameter_names": list(names), "sweep": sweep,
        "section": settings.section.kind, "coordinate": settings.section.coordinate,
        "dt": settings.dt, "duration": settings.duration, "transient": settings.transient,
        "lyapunov_method": settings.lyapunov or "none", "seed": settings.seed, "brakevib_version": __version__,
        **settings.rule.as_attrs(), **settings.integrator.describe(),
    }  # fmt: skip
    if settings.section.kind == "poincare":
        attrs.update(plane_state=settings.section.plane_state, level=settings.section.level,
                     direction=settings.section.direction)  # fmt: skip
    if settings.section.kind == "strobe":
        attrs["strobe_period"] = settings.section.period
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    ds["regime"] = ds["regime"].astype(str)
    return ds


def lyapunov_diagram(
    system: System,
    p: np.ndarray,
    first: tuple[str | Sequence[str], Sequence[float]],
    second: tuple[str | Sequence[str], Sequence[float]],
    settings: OrbitSettings,
    *,
    z0: np.ndarray | Callable[[np.ndarray], np.ndarray] | None = None,
    labels: tuple[str, str] | None = None,
    coordinate_values: tuple[Sequence[float], Sequence[float]] | None = None,
    units: tuple[str, str] = ("", ""),
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    record: Callable | None = None,
    runner: Callable | None = None,
) -> xr.Dataset:
    """The largest Lyapunov exponent over ``first`` = (parameter, values) for each of
    ``second`` = (parameter, values) (the paper's Figures 5 and 14), from a fresh state at
    every point, with the orbit samples and regime of each point.

    Dataset dims (second label, first label, sample); ``largest_lyapunov`` is there with
    ``settings.lyapunov`` (default ``tangent`` if None); ``record`` and ``runner`` as in
    :func:`orbit_diagram`.
    """
    settings = settings if settings.lyapunov is not None else replace(settings, lyapunov="tangent")
    (n1, v1), (n2, v2) = first, second
    names1 = (n1,) if isinstance(n1, str) else tuple(n1)
    names2 = (n2,) if isinstance(n2, str) else tuple(n2)
    for name in names1 + names2:
        if name not in system.parameter_names:
            raise ParameterError(f"unknown parameter {name!r} of {system.name!r}; known: {', '.join(system.parameter_names)}")
    v1, v2 = np.asarray(v1, dtype=float), np.asarray(v2, dtype=float)
    if v1.size < 1 or v2.size < 1 or not (np.all(np.isfinite(v1)) and np.all(np.isfinite(v2))):
        raise ParameterError("both swept parameters need a non-empty list of finite values")
    settings.validate(system)
    z0 = np.zeros(system.dimension) if z0 is None else z0
    p = np.ascontiguousarray(p, dtype=float)
    tasks = [_Task(system, _with(system, p, names2, b), names1, (float(a),), z0, settings, False, record)
             for b in v2 for a in v1]  # fmt: skip
    records = _records(tasks, workers, progress, runner)
    l1, l2 = labels or (names1[0], names2[0])
    c1, c2 = coordinate_values or (v1, v2)
    rows = [_records_dataset(records[i * v1.size : (i + 1) * v1.size], settings, system) for i in range(v2.size)]
    data = {}
    for k in rows[0]:
        arrs = [r[k][0] for r in rows]
        if arrs[0].ndim == 2 and k != "final_state":
            width = max(a.shape[1] for a in arrs)
            arrs = [np.pad(a, ((0, 0), (0, width - a.shape[1])), constant_values=math.nan) for a in arrs]
        dims = (l2, l1) + (("state",) if k == "final_state" else ("sample",) if arrs[0].ndim == 2 else ())
        data[k] = (dims, np.stack(arrs), rows[0][k][1])
    coords = {
        l1: (l1, np.asarray(c1, dtype=float), {"units": units[0], "long_name": l1}),
        l2: (l2, np.asarray(c2, dtype=float), {"units": units[1], "long_name": l2}),
        "state": ("state", list(system.state_names)),
    }
    attrs = {
        "system": system.name, "parameter": l1, "second_parameter": l2, "parameter_names": list(names1),
        "second_parameter_names": list(names2), "sweep": "fresh", "section": settings.section.kind,
        "coordinate": settings.section.coordinate, "dt": settings.dt, "duration": settings.duration,
        "transient": settings.transient, "lyapunov_method": settings.lyapunov, "seed": settings.seed,
        "brakevib_version": __version__, **settings.rule.as_attrs(), **settings.integrator.describe(),
    }  # fmt: skip
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    ds["regime"] = ds["regime"].astype(str)
    return ds
