"""Orbit (bifurcation) and Lyapunov diagrams with event-driven stick-slip (issue 7: the
event treatment for every sweep).

The sweeps themselves are :func:`~brakevib.dynamics.orbit.orbit_diagram` and
:func:`~brakevib.dynamics.orbit.lyapunov_diagram` (values in parallel, ``fresh`` or
``up-down``, the same Dataset); only what one value records changes: :class:`EventRecorder`
replaces the fixed-step RK4 :func:`~brakevib.dynamics.orbit.record_orbit`. For each value
it integrates with :func:`~brakevib.stickslip.integrate_events`, discards the transient
and records, from the integrator's 7th-order dense output:

* ``maxima`` of a coordinate q: the zero crossings of its velocity ``dq`` from + to -,
  located by root finding on the step's interpolant (a coordinate without a velocity
  state: the parabola through three samples, as the RK4 path does);
* ``poincare``: the crossings of ``plane_state = level`` in the section's direction,
  located the same way;
* ``strobe``: the interpolated state every ``period``;
* the ranges of the coordinate and the observables over both halves of the record, from
  samples every ``settings.dt`` (the RK4 path's step: here only the sampling interval);
* with ``settings.lyapunov``, the largest exponent from the end of the record:
  ``tangent`` by tangent vectors with saltation matrices
  (:func:`~brakevib.stickslip.lyapunov.saltation_lyapunov`), ``two-trajectory`` by two
  event-driven trajectories, re-orthonormalised :data:`LYAPUNOV_INTERVALS` times, over
  a whole number of periods where the record is periodic (:func:`_whole_periods`).

The regime follows from the same rule (:func:`~brakevib.dynamics.regimes.classify`). Of
more than ``max_samples`` samples the first are kept, as on the RK4 path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import xarray as xr

from ..dynamics.orbit import OrbitRecord, OrbitSettings, lyapunov_diagram, orbit_diagram
from ..dynamics.regimes import classify
from ..errors import DivergenceError, ParameterError
from ..model.contacts import ContactSystem
from ..model.system import System
from ..integrate.event import integrate_events
from ..stickslip.lyapunov import saltation_lyapunov, two_trajectory_lyapunov

RTOL, ATOL = 1e-10, 1e-13
"""Tolerances of the event-driven integration in sweeps (those of ``brakevib simulate``)."""
CHUNK = 20_000
"""Samples per call of the integrator while recording (bounds the memory of long records)."""
LYAPUNOV_INTERVALS = 100
"""Re-orthonormalisations of the tangent vector over the exponent's duration."""
LYAPUNOV_BLOCKS = 10
"""Blocks of the exponent's uncertainty (standard error of the block means)."""

def contact_system(system: System | str) -> ContactSystem:
    """The frictional contacts (:mod:`brakevib.model.contacts`) a system declares
    (:attr:`~brakevib.model.system.System.contacts`; ``system`` or what
    :func:`~brakevib.model.get_system` takes); a system without any has nothing to treat
    event-driven (:class:`ParameterError`)."""
    if isinstance(system, str):
        from ..model import get_system

        system = get_system(system)
    if system.contacts is None:
        raise ParameterError(f"the event-driven friction treatment needs a system with frictional contacts; "
                             f"{system.name!r} declares none")  # fmt: skip
    return system.contacts


def _section_crossing(cs: ContactSystem, settings: OrbitSettings) -> tuple[tuple[int, float, int], bool]:
    """(crossing for the integrator, whether maxima come from samples instead)."""
    sec = settings.section
    idx = cs.system.state_names.index
    if sec.kind == "maxima":
        rate = "d" + sec.coordinate
        if rate in cs.system.state_names:
            return (idx(rate), 0.0, -1), False  # the velocity falls through 0 at a maximum
        return (-1, 0.0, 0), True
    if sec.kind == "poincare":
        return (idx(sec.plane_state), float(sec.level), int(sec.direction)), False
    return (-1, 0.0, 0), False


def _sampled_maxima(c: np.ndarray, t: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Local maxima of the samples ``c`` (c[0] the start) by the parabola through three
    samples, exactly as :func:`brakevib.dynamics._kernels.orbit_segment` finds them."""
    prev2, prev1, cur = np.r_[c[0], c[:-2]], c[:-1], c[1:]
    hit = (prev1 > prev2) & (prev1 >= cur)
    hit[0] = False  # the first step has no predecessor
    a, b, e = prev2[hit], prev1[hit], cur[hit]
    curv = a - 2.0 * b + e
    shift = np.where(curv == 0.0, 0.0, 0.5 * (a - e) / np.where(curv == 0.0, 1.0, curv))
    return b - 0.25 * (a - e) * shift, t[1:][hit] - dt + shift * dt


def record_events(cs: ContactSystem, p: np.ndarray, z0: np.ndarray, settings: OrbitSettings, *,
                  rtol: float = RTOL, atol: float = ATOL) -> OrbitRecord:  # fmt: skip
    """:func:`~brakevib.dynamics.orbit.record_orbit` with event-driven stick-slip (module doc)."""
    s = settings
    p = np.ascontiguousarray(p, dtype=float)
    names = cs.system.state_names
    sec = s.section
    n = cs.dimension
    coordinate = names.index(sec.coordinate)
    obs = np.zeros((1 + len(s.observables), n))
    obs[0, coordinate] = 1.0
    for row, weights in enumerate(s.observables.values(), start=1):
        obs[row] = weights
    ranges = np.empty((obs.shape[0], 4))
    ranges[:, 0::2] = math.inf
    ranges[:, 1::2] = -math.inf
    crossing, sampled = _section_crossing(cs, s)
    strobe_every = max(1, int(round(sec.period / s.dt))) if sec.kind == "strobe" else 0
    n_samples = int(round(s.duration / s.dt))
    first_half = n_samples // 2
    values, times = [], []
    found = 0
    series_c, series_t = [np.array([z0[coordinate]])], [np.array([0.0])]
    t, z, modes = 0.0, np.array(z0, dtype=float), None
    common = dict(rtol=rtol, atol=atol, bound=s.bound)
    try:
        if s.transient > 0:
            run = integrate_events(cs, p, z, s.transient, **common)
            t, z, modes = run.final_time, run.final_state, run.final_modes
        series_c[0][0], series_t[0][0] = z[coordinate], t
        done = 0
        while done < n_samples:
            m = min(CHUNK, n_samples - done)
            run = integrate_events(cs, p, z, m * s.dt, t0=t, sample_interval=s.dt, modes=modes, crossing=crossing,
                                   observed=coordinate, extrema_capacity=m + 16, **common)  # fmt: skip
            states = run.states[1:]
            index = done + 1 + np.arange(m)  # 1-based sample (step) numbers of the record
            projected = states @ obs.T
            for half, mask in enumerate((index <= first_half, index > first_half)):
                if mask.any():
                    ranges[:, 2 * half] = np.minimum(ranges[:, 2 * half], projected[mask].min(axis=0))
                    ranges[:, 2 * half + 1] = np.maximum(ranges[:, 2 * half + 1], projected[mask].max(axis=0))
            if strobe_every:
                pick = index % strobe_every == 0
                values.append(states[pick, coordinate])
                times.append(run.times[1:][pick])
                found += int(pick.sum())
            elif sampled:
                series_c.append(states[:, coordinate])
                series_t.append(run.times[1:])
            else:
                values.append(run.extrema_values)
                times.append(run.extrema_times)
                found += run.extrema_found
            t, z, modes = run.final_time, run.final_state, run.final_modes
            done += m
    except DivergenceError as exc:
        return OrbitRecord(np.empty(0), np.empty(0), 0, np.full_like(ranges, math.nan), np.full(n, math.nan),
                           exc.time)  # fmt: skip
    if sampled:
        v, tv = _sampled_maxima(np.concatenate(series_c), np.concatenate(series_t), s.dt)
        values, times, found = [v], [tv], v.size
    values = np.concatenate(values)[: s.max_samples] if values else np.empty(0)
    times = np.concatenate(times)[: s.max_samples] if times else np.empty(0)
    lam = err = math.nan
    if s.lyapunov is not None:
        length = _whole_periods(s.lyapunov_duration or s.duration, values, times, ranges[0], s)
        settings_l = dict(transient=0.0, duration=length, interval=length / LYAPUNOV_INTERVALS,
                          scale=np.ones(n) if s.scale is None else np.asarray(s.scale, dtype=float), rtol=rtol,
                          atol=atol, seed=s.seed, align=None if isinstance(s.align, str) else (s.align or None),
                          t0=t, modes=modes, blocks=LYAPUNOV_BLOCKS)  # fmt: skip
        try:
            if s.lyapunov == "tangent":
                res = saltation_lyapunov(cs, p, z, k=1, **settings_l)
            else:
                res = two_trajectory_lyapunov(cs, p, z, d0=s.d0, **settings_l)
            lam, err = res.largest, float(res.uncertainty[0])
        except DivergenceError as exc:
            return OrbitRecord(values, times, found, ranges, z, exc.time)
    return OrbitRecord(values, times, found, ranges, z, math.nan, lam, err)


def _whole_periods(length: float, values: np.ndarray, times: np.ndarray, coordinate_range: np.ndarray,
                   settings: OrbitSettings) -> float:  # fmt: skip
    """``length`` rounded to a whole number of periods where the record is periodic (to a
    multiple of :data:`LYAPUNOV_BLOCKS` periods where it holds that many): the stretching
    of the neutral direction along the flow then cancels exactly, over the run and over
    every block, instead of biasing the exponent by log(|f(end)| / |f(start)|) / length."""
    c = coordinate_range
    if not np.all(np.isfinite(c)):
        return length
    regime = classify(values, times, c[1] - c[0], c[3] - c[2], float(np.max(np.abs(c))), rule=settings.rule)
    if regime.name != "periodic" or not regime.period > 0:
        return length
    cycles = round(length / regime.period)
    if cycles >= LYAPUNOV_BLOCKS:  # every block of the uncertainty estimate whole periods too
        cycles = LYAPUNOV_BLOCKS * round(cycles / LYAPUNOV_BLOCKS)
    return max(1, cycles) * regime.period


@dataclass(frozen=True)
class EventRecorder:
    """What one value of a sweep records, event-driven: ``record(system, p, z0, settings)``
    for :func:`~brakevib.dynamics.orbit.orbit_diagram` (picklable for its workers)."""

    contacts: ContactSystem
    rtol: float = RTOL
    atol: float = ATOL

    def __call__(self, system: System, p: np.ndarray, z0: np.ndarray, settings: OrbitSettings) -> OrbitRecord:
        return record_events(self.contacts, p, z0, settings, rtol=self.rtol, atol=self.atol)


def _prepare(cs: ContactSystem, p: np.ndarray, rtol: float, atol: float) -> EventRecorder:
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not (math.isfinite(value) and 0 < value < 1):
            raise ParameterError(f"{name} = {value!r}: must lie between 0 and 1")
    if cs.check is not None:
        cs.check(np.asarray(p, dtype=float))  # e.g. the brake's consistent formulation, before any worker starts
    return EventRecorder(cs, rtol, atol)


def _mark(ds: xr.Dataset, recorder: EventRecorder) -> xr.Dataset:
    ds.attrs.update(friction_model="event", integrator="event-driven DOP853", rtol=recorder.rtol, atol=recorder.atol,
                    dt_meaning="sampling interval of the ranges (and strobe)")  # fmt: skip
    if ds.attrs.get("lyapunov_method") == "tangent":
        ds.attrs["lyapunov_method"] = "saltation"
    return ds


def event_orbit_diagram(cs: ContactSystem, p: np.ndarray, parameter: str | Sequence[str], values: Sequence[float],
                        settings: OrbitSettings, *, rtol: float = RTOL, atol: float = ATOL,
                        **kwargs) -> xr.Dataset:  # fmt: skip
    """:func:`~brakevib.dynamics.orbit.orbit_diagram` of the contact system ``cs`` with
    event-driven stick-slip at ``rtol``/``atol`` (module doc); keyword arguments as there."""
    recorder = _prepare(cs, p, rtol, atol)
    return _mark(orbit_diagram(cs.system, p, parameter, values, settings, record=recorder, **kwargs), recorder)


def event_lyapunov_diagram(cs: ContactSystem, p: np.ndarray, first, second, settings: OrbitSettings, *,
                           rtol: float = RTOL, atol: float = ATOL, **kwargs) -> xr.Dataset:  # fmt: skip
    """:func:`~brakevib.dynamics.orbit.lyapunov_diagram` of ``cs``, event-driven."""
    recorder = _prepare(cs, p, rtol, atol)
    return _mark(lyapunov_diagram(cs.system, p, first, second, settings, record=recorder, **kwargs), recorder)


__all__ = ["EventRecorder", "contact_system", "event_lyapunov_diagram", "event_orbit_diagram",
           "record_events"]  # fmt: skip
