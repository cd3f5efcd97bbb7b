"""Orbit and Lyapunov diagrams on the ensemble engine.

:class:`OrbitEnsemble` is the *runner* that :func:`brakevib.dynamics.orbit_diagram` and
:func:`brakevib.dynamics.lyapunov_diagram` accept for a fresh sweep: instead of one
:func:`~brakevib.dynamics.orbit.record_orbit` per value in worker processes, all values
go through :func:`~.executor.run_sweep` (chunks on this process's threads, a process
pool or Dask; into a resumable :class:`~.store.SweepStore` when given a path). It
returns the same :class:`~brakevib.dynamics.orbit.OrbitRecord` per value, so the regimes,
periods and the Dataset are built by the same code as before.

The work is what ``record_orbit`` does, in two ensembles:

1. *record*: the transient, then ``duration`` with the samples of the section and the
   ranges of the observables over each half of the record. Every sample, time, count
   and range of a value that stays in the box is bit for bit the one of
   ``record_orbit`` (same RK4 arithmetic, same sample rules, same time formula).
2. *lyapunov*: from each record's final state, the largest exponent in the scaled norm
   of ``settings.scale``, renormalised every 10 steps, ``align`` uncounted, by the
   method of ``settings.lyapunov``: ``two-trajectory`` (Benettin's two trajectories, the
   neighbour along the same seeded direction, the logarithms those of
   :func:`~brakevib.dynamics.lyapunov.two_trajectory`) or ``tangent`` (one tangent vector
   from the same seeded direction, advanced by the model's Jacobian in the state's RK4
   stages, the logarithms those of :func:`~brakevib.dynamics.lyapunov.lyapunov_spectrum`
   with ``k=1``). The logarithms are bit for bit the one-at-a-time ones; the exponent
   differs only in the rounding of the final sum (by blocks, then their sum, where numpy
   sums pairwise) and of the duration it is divided by (a few ulps), its uncertainty
   also by where the blocks' edges fall when the intervals do not divide evenly.

With ``switching`` (the ``auto`` friction treatment of a system with contacts) both
ensembles switch each trajectory's contact modes inside the RK4 steps
(:func:`~.run.run_ensemble` with ``switching=True``); the Lyapunov phase starts in the
modes the record ended in, its tangent vector jumps by the saltation matrices. A value
of an up-down sweep, which carries its state from value to value, is one lane of the
same engine (:class:`SwitchingRecord`), its modes re-derived from the carried state.

A diagram whose values are recorded by another function (``record``, e.g. the
event-driven stick-slip recorder of :mod:`brakevib.sweep.events`, which no
fixed-step kernel can run) goes through the same chunks, executors and stores one value
at a time (:class:`RecordSpec`), with the same records as in worker processes.

What cannot run here raises a one-line :class:`~brakevib.errors.ParameterError`
(:func:`unsupported` says why): up-down sweeps (each value starts where the previous
ended). Poincare crossings are located on the cubic Hermite interpolant of the step, as
``record_orbit`` locates them (``Reducer(interpolation="hermite")``).

A value that leaves the box keeps the time and the samples ``record_orbit`` gives; its
final state and ranges are those of the kernel, which integrates a block to its end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import ParameterError
from ..model.system import System, compile_elsewhere
from .executor import EnsembleSpec, Executor, SweepReport, ThreadExecutor, run_sweep
from .run import LYAPUNOV_METHODS, EnsembleResult, Reducer

RENORMALISE_EVERY = 10
"""Steps between renormalisations of the two-trajectory method (its default)."""
LYAPUNOV_BLOCKS = 10
"""Blocks of the uncertainty estimate (the default of ``two_trajectory``)."""
ENSEMBLE_OPTIONS = "--dask and Zarr stores (-o STORE.zarr)"
SWITCHING_LYAPUNOV_METHODS = ("tangent",)
"""The Lyapunov methods of a switching ensemble: tangent vectors with saltation jumps."""


def unsupported(*, event_driven: bool = False, sweep: str = "fresh", lyapunov: str | None = None,
                switching: bool = False) -> str | None:  # fmt: skip
    """Why a sweep cannot run on the ensemble engine (a one-line message), or None; an
    ``event_driven`` one runs there one value at a time, whatever its section and method;
    a ``switching`` one (``auto`` on a system with contacts) in its compiled blocks.
    Both Lyapunov methods run on the kernel."""
    if sweep != "fresh":
        return f"an {sweep} sweep carries the state from value to value; {ENSEMBLE_OPTIONS} need --sweep fresh"
    if event_driven:
        return None
    if switching and lyapunov is not None and lyapunov not in SWITCHING_LYAPUNOV_METHODS:
        return switching_refusal(lyapunov)
    if lyapunov is not None and lyapunov not in LYAPUNOV_METHODS:
        return f"unknown Lyapunov method {lyapunov!r}; {ENSEMBLE_OPTIONS} know: {', '.join(LYAPUNOV_METHODS)}"
    return None


def switching_refusal(lyapunov: str) -> str:
    """Why a sweep with switching contact modes cannot give the exponent by ``lyapunov``."""
    return (f"--lyapunov-method {lyapunov} with --friction-model auto: across stick-slip switches the exponent "
            f"comes from {', '.join(SWITCHING_LYAPUNOV_METHODS)} vectors with saltation jumps; use --lyapunov-method "
            "tangent, or --friction-model event")  # fmt: skip


@dataclass
class OrbitEnsemble:
    """How a diagram runs on the ensemble engine: the ``executor`` (default: this
    process's threads, ``threads`` of them, None for every CPU), an optional Zarr
    ``store`` path (``resume`` an interrupted one, ``overwrite`` an old one), the
    ``chunk_size`` in values and ``metadata`` recorded in the store. After a run,
    ``reports`` holds the :class:`~.executor.SweepReport` of each phase."""

    executor: Executor | None = None
    store: Path | None = None
    resume: bool = False
    overwrite: bool = False
    chunk_size: int | None = None
    threads: int | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    reports: list[SweepReport] = field(default_factory=list)
    switching: bool = False
    """Switch the trajectories' contact modes (module doc)."""

    def __call__(self, system: System, P: np.ndarray, Z0: np.ndarray, settings,
                 progress: Callable[[float], None] | None = None, record: Callable | None = None) -> list:  # fmt: skip
        """One :class:`~brakevib.dynamics.orbit.OrbitRecord` per row of ``P``/``Z0``: by the
        kernel, or by ``record(system, p, z0, settings)`` one value at a time."""
        from ..dynamics.orbit import OrbitRecord

        s = settings
        if record is not None:
            record = portable(record)
            spec = orbit_spec(system, P, Z0, s)
            result = self._run(RecordSpec(**{f.name: getattr(spec, f.name) for f in fields(spec)}, record=record,
                                          settings=s), "", progress)  # fmt: skip
            return [_stored_record(result, i) for i in range(spec.size)]
        reason = unsupported(lyapunov=s.lyapunov, switching=self.switching)
        if reason:
            raise ParameterError(reason)
        record_spec = orbit_spec(system, P, Z0, s, switching=self.switching)
        lyapunov = s.lyapunov is not None
        phase = _phases(progress, 2 if lyapunov else 1)
        # the tangent method's kernel compiles beside the record's, on another core
        fast = system.fast_path
        ahead = compile_elsewhere(fast.module, fast.tangent) if (
            s.lyapunov == "tangent" and fast is not None and fast.tangent and not self.switching) else None  # fmt: skip
        first = self._run(record_spec, "", next(phase))
        if ahead is not None:
            ahead.wait()
        n_transient, n_record = record_spec.reducer.transient, record_spec.n_steps - record_spec.reducer.transient
        records = [_record(first, i, s.dt, n_transient, n_record) for i in range(record_spec.size)]
        if not lyapunov:
            return records
        ok = np.flatnonzero(first.status < 0)
        if ok.size == 0:
            return records
        checked = s.settle or isinstance(s.align, str)
        spec = lyapunov_spec(system, P[ok], first.final_state[ok],
                             replace(s, align=FIRST_ALIGN * (s.lyapunov_duration or s.duration))
                             if isinstance(s.align, str) else s, switching=self.switching,
                             modes=first.modes[ok] if self.switching else None)  # fmt: skip
        second = self._run(spec, "lyapunov", next(phase))
        redo = []
        for k, i in enumerate(ok):
            r = records[i]
            if second.status[k] >= 0:
                records[i] = OrbitRecord(r.samples, r.times, r.found, r.ranges, r.final_state,
                                         float(second.status[k] * s.dt))  # fmt: skip
                continue
            lam = float(second.largest_lyapunov[k])
            trusted, err = _trusted(second.lyapunov_sums[k], spec, lam, float(second.lyapunov_error[k]), r.ranges[0], s)
            if checked and not trusted:
                redo.append(i)
            records[i] = OrbitRecord(r.samples, r.times, r.found, r.ranges, r.final_state, math.nan, lam, err)
        if redo:
            workers = self.executor.workers if self.executor is not None else self.threads
            records = _checked_exponents(system, P, records, np.array(redo), s, workers, None, self.switching)
        return records

    def _run(self, spec: EnsembleSpec, part: str, progress) -> EnsembleResult:
        from .store import SweepStore

        executor = self.executor or ThreadExecutor(self.threads)
        store = None
        if self.store is not None:
            path = Path(self.store) / part if part else Path(self.store)
            if self.resume and (path.exists() or not part):
                store = SweepStore.open(path, spec)
            else:
                # a resumed sweep interrupted before this phase began starts it afresh
                store = SweepStore.create(path, spec, chunk_size=self.chunk_size, workers=executor.workers,
                                          metadata={**self.metadata, "phase": part or "record"},
                                          overwrite=self.overwrite and not part)  # fmt: skip
        result, report = run_sweep(spec, executor, store=store, chunk_size=self.chunk_size, progress=progress)
        self.reports.append(report)
        return result


@dataclass(frozen=True)
class RecordSpec(EnsembleSpec):
    """An ensemble whose trajectories ``record(system, p, z0, settings)`` integrates one
    at a time (its :class:`~brakevib.dynamics.orbit.OrbitRecord` packed into the arrays
    of an :class:`~.run.EnsembleResult`), so that it runs in the chunks, executors and
    stores of any ensemble. ``reducer`` gives the arrays' shapes (samples, observables)."""

    record: Callable | None = None
    settings: Any = None

    def describe(self) -> str:
        rec = self.record
        fields_ = {k: v for k, v in vars(rec).items() if isinstance(v, (int, float, str))} if hasattr(rec, "__dict__") \
            else {}  # fmt: skip
        return repr((type(rec).__qualname__, sorted(fields_.items()), self.settings))

    def run(self, threads: int | None = None) -> EnsembleResult:
        from ..model import get_system

        system = get_system(self.system)
        n, capacity = self.size, self.reducer.capacity
        out = EnsembleResult(
            final_state=np.full(self.Z0.shape, math.nan), status=np.full(n, -1, dtype=np.int64),
            sample_count=np.zeros(n, dtype=np.int64), samples=np.full((n, capacity), math.nan),
            sample_times=np.full((n, capacity), math.nan), ranges=np.full((n, len(self.reducer.observables), 4), math.nan),
            lyapunov_sums=np.zeros((n, 0)), largest_lyapunov=np.full(n, math.nan),
            lyapunov_error=np.full(n, math.nan), diverged_at=np.full(n, math.nan), steps=self.n_steps,
        )  # fmt: skip
        for i in range(n):
            r = self.record(system, self.P[i], self.Z0[i], self.settings)
            m = r.samples.size
            out.samples[i, :m], out.sample_times[i, :m], out.sample_count[i] = r.samples, r.times, r.found
            out.ranges[i], out.final_state[i] = r.ranges, r.final_state
            out.diverged_at[i], out.largest_lyapunov[i], out.lyapunov_error[i] = (r.diverged_at, r.largest_lyapunov,
                                                                                  r.lyapunov_error)  # fmt: skip
            out.status[i] = -1 if math.isnan(r.diverged_at) else 0
        return out


@dataclass(frozen=True)
class EventRecording:
    """The event-driven recorder (:class:`brakevib.sweep.events.EventRecorder`) of the
    contacts of the system ``system`` (its :attr:`~brakevib.model.system.System.spec`),
    named instead of pickled: a worker builds it from its own imports (compiled functions
    from the disk cache), where unpickling its compiled functions would compile them
    again in every task."""

    system: str
    rtol: float
    atol: float

    def __call__(self, system: System, p: np.ndarray, z0: np.ndarray, settings):
        return _event_recorder(self.system, self.rtol, self.atol)(system, p, z0, settings)


@lru_cache(maxsize=None)
def _event_recorder(spec: str, rtol: float, atol: float):
    from ..model import get_system
    from ..sweep.events import EventRecorder, contact_system

    return EventRecorder(contact_system(get_system(spec)), rtol, atol)


@dataclass(frozen=True)
class SwitchingRecord:
    """``record(system, p, z0, settings)`` of one value with switching contact modes: the
    value alone as one lane of the switching ensemble, on the calling thread, so that a
    value of an up-down sweep (its state carried, its modes re-derived from that state by
    :func:`~brakevib.integrate.event.initial_modes`) records what it would in a fresh one."""

    def __call__(self, system: System, p: np.ndarray, z0: np.ndarray, settings):
        ensemble = OrbitEnsemble(threads=1, switching=True)
        return ensemble(system, np.asarray(p, dtype=float)[None], np.asarray(z0, dtype=float)[None], settings)[0]


def switching_exponent_record(system: System, p: np.ndarray, z: np.ndarray, s):
    """:func:`~brakevib.dynamics.orbit.exponent_record` with switching contact modes: where
    every contact slides throughout (:func:`~brakevib.stickslip.lyapunov.slides_after`),
    that of the smooth flow itself; else the largest exponent from ``z`` by a tangent
    vector with saltation jumps on the fixed step ``s.dt``
    (:func:`~brakevib.stickslip.lyapunov.saltation_lyapunov`), after a transient of
    ``s.transient`` where ``s.settle`` asks for one, re-orthonormalised
    :data:`~brakevib.sweep.events.LYAPUNOV_INTERVALS` times."""
    from ..dynamics.orbit import OrbitRecord, exponent_record
    from ..errors import DivergenceError
    from ..stickslip.lyapunov import saltation_lyapunov, slides_after
    from ..sweep.events import LYAPUNOV_BLOCKS as BLOCKS, LYAPUNOV_INTERVALS

    empty = np.empty(0)
    length = s.lyapunov_duration or s.duration
    transient = s.transient if s.settle else 0.0
    try:
        if slides_after(system.contacts, p, z, 0.0, transient + length, s.dt):
            return exponent_record(system, p, z, s)  # nothing switches: the smooth flow's rules
    except DivergenceError as exc:
        return OrbitRecord(empty, empty, 0, np.empty((0, 4)), z, exc.time)
    try:
        res = saltation_lyapunov(system.contacts, p, z, k=1, transient=transient, duration=length,
                                 interval=length / LYAPUNOV_INTERVALS, dt=s.dt, seed=s.seed, blocks=BLOCKS,
                                 scale=np.ones(system.dimension) if s.scale is None else np.asarray(s.scale, dtype=float),
                                 align=None if isinstance(s.align, str) else (s.align or None))  # fmt: skip
    except DivergenceError as exc:
        return OrbitRecord(empty, empty, 0, np.empty((0, 4)), z, exc.time)
    return OrbitRecord(empty, empty, 0, np.empty((0, 4)), z, math.nan, res.largest, float(res.uncertainty[0]),
                       transient, True)  # fmt: skip


def portable(record: Callable) -> Callable:
    """``record`` as it travels to workers: the event recorder of a system's own contacts
    by the system's spec (:class:`EventRecording`), anything else as it is."""
    from ..model import get_system
    from ..sweep.events import EventRecorder

    if isinstance(record, EventRecorder):
        system = getattr(record.contacts, "system", None)
        try:
            found = system is not None and get_system(system.spec).contacts is record.contacts
        except ParameterError:
            found = False
        if found:
            return EventRecording(system.spec, record.rtol, record.atol)
    return record


def _stored_record(result: EnsembleResult, i: int):
    """Value ``i``'s :class:`OrbitRecord` back from the arrays of a :class:`RecordSpec`."""
    from ..dynamics.orbit import OrbitRecord

    m = min(int(result.sample_count[i]), result.samples.shape[1])
    return OrbitRecord(result.samples[i, :m].copy(), result.sample_times[i, :m].copy(), int(result.sample_count[i]),
                       result.ranges[i].copy(), result.final_state[i].copy(), float(result.diverged_at[i]),
                       float(result.largest_lyapunov[i]), float(result.lyapunov_error[i]))  # fmt: skip


def orbit_spec(system: System, P: np.ndarray, Z0: np.ndarray, s, switching: bool = False) -> EnsembleSpec:
    """The record ensemble of :func:`~brakevib.dynamics.orbit.record_orbit` with settings
    ``s`` (``switching``: with the contacts' modes)."""
    idx = system.state_names.index
    sec = s.section
    n = system.dimension
    coordinate = tuple(1.0 if i == idx(sec.coordinate) else 0.0 for i in range(n))
    plane = None
    if sec.kind == "poincare":
        plane = tuple(1.0 if i == idx(sec.plane_state) else 0.0 for i in range(n))
    n_transient = int(round(s.transient / s.dt))
    n_record = int(round(s.duration / s.dt))
    reducer = Reducer(
        samples=sec.kind,
        coordinate=idx(sec.coordinate),
        capacity=s.max_samples,
        transient=n_transient,
        plane=plane,
        offset=sec.level,
        direction=sec.direction,
        strobe_every=max(1, int(round(sec.period / s.dt))) if sec.kind == "strobe" else 1,
        observables=(coordinate,) + tuple(tuple(float(w) for w in row) for row in s.observables.values()),
        interpolation="hermite",  # Poincare crossings on the cubic Hermite interpolant, as record_orbit
    )
    return EnsembleSpec(system.spec, np.ascontiguousarray(P), np.ascontiguousarray(Z0), s.dt, n_transient + n_record,
                        reducer, bound=s.bound, switching=switching)  # fmt: skip


def lyapunov_spec(system: System, P: np.ndarray, Z0: np.ndarray, s, switching: bool = False,
                  modes: np.ndarray | None = None) -> EnsembleSpec:  # fmt: skip
    """The Lyapunov ensemble of ``s.lyapunov`` from the record's final states ``Z0``:
    :func:`~brakevib.dynamics.lyapunov.two_trajectory` or, ``tangent``,
    :func:`~brakevib.dynamics.lyapunov.lyapunov_spectrum` with ``k=1`` (their defaults:
    renormalised every 10 steps, 10 blocks, the seeded direction); ``switching`` from the
    record's final contact ``modes``."""
    from ..dynamics.lyapunov import initial_directions

    every = RENORMALISE_EVERY
    n_intervals = int(round((s.lyapunov_duration or s.duration) / s.dt)) // every
    if n_intervals < 1:
        raise ParameterError(f"duration = {s.lyapunov_duration or s.duration:g} is shorter than one renormalisation "
                             "interval")  # fmt: skip
    n_align = int(round(s.align / s.dt)) // every
    scale = None if s.scale is None else np.asarray(s.scale, dtype=float)
    direction = initial_directions(system.dimension, 1, s.seed, scale)[:, 0]
    reducer = Reducer(
        transient=n_align * every,
        lyapunov_every=every,
        lyapunov_blocks=min(LYAPUNOV_BLOCKS, n_intervals),
        d0=s.d0,
        lyapunov_direction=tuple(float(v) for v in direction),
        lyapunov_scale=None if scale is None else tuple(float(v) for v in scale),
        lyapunov_method=s.lyapunov,
    )
    return EnsembleSpec(system.spec, np.ascontiguousarray(P), np.ascontiguousarray(Z0), s.dt,
                        (n_align + n_intervals) * every, reducer, bound=s.bound, switching=switching,
                        M0=None if modes is None else np.ascontiguousarray(modes, dtype=np.int64))  # fmt: skip


FIRST_ALIGN = 0.5
"""With ``align="auto"`` the ensemble first aligns for this fraction of the duration."""


def _trusted(sums: np.ndarray, spec: EnsembleSpec, largest: float, error: float, coordinate_ranges: np.ndarray,
             s) -> tuple[bool, float]:  # fmt: skip
    """(whether the ensemble's exponent of one value can stand, its uncertainty with the
    difference between its halves, as :func:`~brakevib.dynamics.lyapunov.lyapunov_spectrum`
    reports it). It stands where the record had settled, by the
    envelope of the coordinate over the record's halves: moved by at most
    :data:`~brakevib.dynamics.lyapunov.DRIFT_TOLERANCE` e-folds over the record, or
    decayed by :data:`~brakevib.dynamics.lyapunov.SETTLE_DECAY` e-folds or more at the
    exponent's rate (to 10 %); and
    where the exponent does not drift between its halves
    (:func:`~brakevib.dynamics.lyapunov.drifting`). Else the value is done again by the
    one-value rule, which extends the transient and aligns until the data agree."""
    from ..dynamics.lyapunov import DRIFT_TOLERANCE, SETTLE_DECAY, combined_uncertainty, drifting

    r = spec.reducer
    n_intervals = (spec.n_steps - r.lyapunov_transient) // r.lyapunov_every
    per_block = np.bincount(np.arange(n_intervals) * r.lyapunov_blocks // n_intervals, minlength=r.lyapunov_blocks)
    times = per_block * r.lyapunov_every * spec.dt
    half = r.lyapunov_blocks // 2
    if half < 1:
        return False, error
    # the halves along the blocks' edges, as dynamics.lyapunov._blocks takes them
    difference = abs(sums[:half].sum() / times[:half].sum() - sums[half:].sum() / times[half:].sum())
    uncertainty = float(combined_uncertainty(np.array([error]), np.array([difference]))[0])
    lo1, hi1, lo2, hi2 = coordinate_ranges
    if not (hi1 - lo1 > 0 and hi2 - lo2 > 0):
        settled = hi1 - lo1 == hi2 - lo2 == 0.0
    else:
        change = math.log((hi2 - lo2) / (hi1 - lo1)) * 2.0  # e-folds over the record
        rate = change / s.duration
        decayed = change <= -SETTLE_DECAY and abs(rate - largest) <= 0.1 * abs(largest)
        settled = abs(change) <= DRIFT_TOLERANCE or decayed
    steady = not bool(drifting((sums / times)[:, None], np.array([difference]))[0])
    return settled and steady, uncertainty


def _checked_exponents(system: System, P: np.ndarray, records: list, ok: np.ndarray, s, workers: int | None,
                       progress, switching: bool = False) -> list:  # fmt: skip
    """The records with the exponent of each value in ``ok`` from its final state, by the
    one-value rule of :func:`~brakevib.dynamics.orbit.record_exponent` in worker processes:
    a transient that must settle and an alignment chosen from the data
    (``settings.settle``, ``align="auto"``) differ from value to value, which one compiled
    ensemble call cannot do. ``switching``: by :func:`switching_exponent_record` instead."""
    from ..dynamics.orbit import OrbitRecord, _Task, exponent_record, run_tasks

    rule = switching_exponent_record if switching else exponent_record
    tasks = [_Task(system, P[i], (), (0.0,), records[i].final_state, s, False, rule) for i in ok]
    for i, (e,) in zip(ok, run_tasks(tasks, workers, progress)):
        r = records[i]
        records[i] = OrbitRecord(r.samples, r.times, r.found, r.ranges, r.final_state, e.diverged_at,
                                 e.largest_lyapunov, e.lyapunov_error, e.lyapunov_transient,
                                 e.lyapunov_settled)  # fmt: skip
    return records


def _record(result: EnsembleResult, i: int, dt: float, n_transient: int, n_record: int):
    """Value ``i``'s :class:`OrbitRecord` as ``record_orbit`` reports it."""
    from ..dynamics.orbit import OrbitRecord

    count = int(result.sample_count[i])
    m = min(count, result.samples.shape[1])
    samples, times = result.samples[i, :m].copy(), result.sample_times[i, :m].copy()
    ranges, final = result.ranges[i].copy(), result.final_state[i].copy()
    status = int(result.status[i])
    if status < 0:
        return OrbitRecord(samples, times, count, ranges, final)
    if status <= n_transient:
        return OrbitRecord(samples[:0], times[:0], 0, np.full_like(ranges, math.nan), np.full_like(final, math.nan),
                           status * dt)  # fmt: skip
    # the failing half's start plus the steps done in it, as record_orbit adds them
    local, half = status - n_transient, n_record // 2
    t0 = n_transient * dt
    t = t0 + local * dt if local <= half else (t0 + half * dt) + (local - half) * dt
    return OrbitRecord(samples, times, count, ranges, final, t)


def _phases(progress, n: int):
    """Progress callbacks of ``n`` equal phases of one bar."""
    for k in range(n):
        yield None if progress is None else (lambda f, k=k: progress((k + f) / n))


def write_diagram(ds, store: Path) -> None:
    """The finished diagram Dataset into the ``diagram`` group of its sweep store
    (read it back with ``xarray.open_zarr(store, group="diagram", consolidated=False)``)."""
    from .store import write_group

    write_group(ds, store, "diagram")
