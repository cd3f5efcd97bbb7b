"""Period and amplitude of the final cycle of a run.

For an event-driven run the cycle is read off its transitions, located to root-finding
precision: the releases (stick -> slip) of a contact recur with the period; the smallest
number m of releases after which the state repeats gives a period-m cycle. Its amplitude
is half the peak-to-peak excursion of the observed coordinate over that last cycle, from
the extrema the integrator located (zero crossings of the velocity) and the transition
states. Sampled runs (fixed-step sgn, tanh) use :func:`sampled_final_cycle`.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.contacts import STICK
from ..integrate.event import StickSlipRun

MAX_MULTIPLICITY = 8


def _repeat(marks: np.ndarray, tol: float) -> int | None:
    """Smallest m with the last mark equal to the m-th before it: displacements and
    velocities (the two halves of a mechanical state) each within ``tol`` of their size."""
    if marks.shape[0] < 2:
        return None
    half = marks.shape[1] // 2
    blocks = (slice(0, half), slice(half, None))
    scales = [max(np.max(np.abs(marks[:, b])), 1e-300) for b in blocks]
    for m in range(1, min(MAX_MULTIPLICITY, marks.shape[0] - 1) + 1):
        diff = marks[-1] - marks[-1 - m]
        if all(np.max(np.abs(diff[b])) <= tol * s for b, s in zip(blocks, scales)):
            return m
    return None


def cycle_from_transitions(
    times: np.ndarray,
    contacts: np.ndarray,
    before: np.ndarray,
    after: np.ndarray,
    states: np.ndarray,
    extrema_times: np.ndarray,
    extrema_values: np.ndarray,
    observed: int,
    tol: float = 1e-6,
) -> dict:
    """``period_s``, ``amplitude`` (of state ``observed``), ``multiplicity`` (releases per
    period) and ``cycle_start_s`` of the last stick-slip cycle, from the transitions
    (times, switching contact, modes before/after (n, contacts), states (n, dim)) and the
    located extrema of the observed coordinate; all None where the run ends in no
    repeating stick-slip cycle (no releases, or no repeat within ``tol``)."""
    none = {"period_s": None, "amplitude": None, "multiplicity": None, "cycle_start_s": None}
    idx = np.arange(len(times))
    releases = {}
    for j in np.unique(contacts) if len(contacts) else []:
        mask = (contacts == j) & (before[idx, j] == STICK) & (after[idx, j] != STICK)
        if mask.any():
            releases[int(j)] = np.nonzero(mask)[0]
    if not releases:
        return none
    contact = max(releases, key=lambda j: (len(releases[j]), -j))
    marks = releases[contact]
    m = _repeat(states[marks], tol)
    if m is None:
        return none
    start, end = times[marks[-1 - m]], times[marks[-1]]
    inside = (times >= start) & (times <= end)
    values = list(states[inside, observed])
    ext = (extrema_times >= start) & (extrema_times <= end)
    values += list(extrema_values[ext])
    return {"period_s": float(end - start), "amplitude": float(0.5 * (max(values) - min(values))),
            "multiplicity": int(m), "cycle_start_s": float(start)}  # fmt: skip


def final_cycle(run: StickSlipRun, observed: int, tol: float = 1e-6) -> dict:
    """:func:`cycle_from_transitions` of an event-driven run."""
    tr = run.transitions
    nc = run.modes.shape[1]
    dim = run.states.shape[1]
    return cycle_from_transitions(
        np.array([t.time for t in tr]), np.array([t.contact for t in tr], dtype=int),
        np.array([t.before for t in tr], dtype=int).reshape(-1, nc), np.array([t.after for t in tr], dtype=int).reshape(-1, nc),
        np.array([t.state for t in tr]).reshape(-1, dim), run.extrema_times, run.extrema_values, observed, tol,
    )  # fmt: skip


def cycle_of(ds, coordinate: str, tol: float = 1e-6) -> dict:
    """The final cycle of a run Dataset: from its transitions for an event-driven run
    (:func:`cycle_from_transitions`), else from the samples of ``coordinate``
    (:func:`sampled_final_cycle`; where the cycles jitter, as fixed-step sgn runs do, the
    mean cycle of the second half, :func:`sampled_cycle_statistics`, if its period
    spread is within 1 %)."""
    if "transition_time" in ds:
        names = [str(n) for n in ds["state"].values]
        return cycle_from_transitions(
            ds["transition_time"].values, ds["transition_contact"].values, ds["transition_mode_before"].values,
            ds["transition_mode_after"].values, ds["transition_state"].values, ds["extremum_time"].values,
            ds["extremum_value"].values, names.index(coordinate), tol,
        )  # fmt: skip
    t, x = ds["time"].values, ds[coordinate].values
    out = sampled_final_cycle(t, x)
    if out["period_s"] is None:
        # a fixed-step sgn run jitters from cycle to cycle: its mean cycle, if the jitter is small
        half = t.size // 2
        stats = sampled_cycle_statistics(t[half:], x[half:])
        if stats["period_s"] is not None and stats["period_spread_s"] < 0.01 * stats["period_s"]:
            out = {"period_s": stats["period_s"], "amplitude": stats["amplitude"], "multiplicity": None,
                   "cycle_start_s": None}  # fmt: skip
    return out


def _peaks(t: np.ndarray, x: np.ndarray, sign: float) -> tuple[np.ndarray, np.ndarray]:
    """Times and values of the local maxima of sign * x, refined by a parabola through the
    three samples around each."""
    y = sign * x
    i = np.nonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]))[0] + 1
    a, b, c = y[i - 1], y[i], y[i + 1]
    denom = a - 2 * b + c
    shift = np.where(denom != 0, 0.5 * (a - c) / np.where(denom != 0, denom, 1.0), 0.0)
    dt = t[i + 1] - t[i]
    return t[i] + shift * dt, sign * (b - 0.25 * (a - c) * shift)


def sampled_final_cycle(t: np.ndarray, x: np.ndarray, tol: float = 1e-3, min_prominence: float = 1e-9) -> dict:
    """``period_s`` and ``amplitude`` of the last cycle of a sampled signal ``x(t)``: the
    maxima (parabola-refined) repeat with the period (smallest m for which the last m
    peak values repeat the m before them within ``tol`` of the signal's range); the
    period is then measured between interpolated crossings of the cycle's mean
    (:func:`brakevib.analysis.signal.cycle_period`), the amplitude is half the largest
    minus smallest value over the last period. None where the signal has no repeating
    oscillation."""
    none = {"period_s": None, "amplitude": None, "multiplicity": None, "cycle_start_s": None}
    if np.ptp(x[len(x) // 2:]) <= min_prominence * max(1.0, np.max(np.abs(x))):
        return none
    tmax, vmax = _peaks(t, x, 1.0)
    if tmax.size < 3:
        return none
    span = np.ptp(x[len(x) // 2:])
    m = None
    for mult in range(1, min(MAX_MULTIPLICITY, (tmax.size - 1) // 2) + 1):
        # the whole last cycle (its mult maxima) repeats the one before
        if all(abs(vmax[-1 - i] - vmax[-1 - i - mult]) <= tol * span for i in range(mult)):
            m = mult
            break
    if m is None:
        return none
    start, end = tmax[-1 - m], tmax[-1]
    tmin, vmin = _peaks(t, x, -1.0)
    lows = vmin[(tmin >= start) & (tmin <= end)]
    highs = vmax[(tmax >= start) & (tmax <= end)]
    if lows.size == 0:
        return none
    from ..analysis.signal import cycle_period

    period = cycle_period(t, x, end - start)
    return {"period_s": float(end - start) if period is None else period,
            "amplitude": float(0.5 * (highs.max() - lows.min())), "multiplicity": int(m),
            "cycle_start_s": float(start)}  # fmt: skip


def stick_fractions(run: StickSlipRun, start: float | None = None, end: float | None = None) -> list[float]:
    """Fraction of [start, end] (default the whole run) each contact sticks, from the
    transition times (exact, not from samples)."""
    t0 = run.times[0] if start is None else start
    t1 = run.final_time if end is None else end
    if t1 <= t0:
        return [math.nan] * run.modes.shape[1]
    out = []
    for j in range(run.modes.shape[1]):
        mode = run.modes[0, j]
        time, stuck = run.times[0], 0.0
        for tr in run.transitions:
            if tr.contact != j and tr.before[j] == tr.after[j]:
                continue
            a, b = max(time, t0), min(tr.time, t1)
            if mode == STICK and b > a:
                stuck += b - a
            time, mode = tr.time, tr.after[j]
        a, b = max(time, t0), t1
        if mode == STICK and b > a:
            stuck += b - a
        out.append(stuck / (t1 - t0))
    return out


def sampled_cycle_statistics(t: np.ndarray, x: np.ndarray, cycles: int = 20) -> dict:
    """Mean and spread of the period and amplitude over the last ``cycles`` oscillations of
    a sampled signal (maximum to maximum, parabola-refined): a fixed-step ``sgn`` run is
    not exactly periodic (its chatter at vr = 0 jitters every stick), so it converges to
    the event-driven cycle in the mean, with a spread that shrinks with the step.
    Keys ``period_s``, ``period_spread_s``, ``amplitude``, ``amplitude_spread``, ``cycles``."""
    tmax, vmax = _peaks(t, x, 1.0)
    tmin, vmin = _peaks(t, x, -1.0)
    periods, amplitudes = [], []
    for a, b, va in zip(tmax[:-1], tmax[1:], vmax[:-1]):
        lows = vmin[(tmin > a) & (tmin < b)]
        if lows.size:
            periods.append(b - a)
            amplitudes.append(0.5 * (max(va, vmax[tmax == b][0]) - lows.min()))
    periods, amplitudes = np.array(periods[-cycles:]), np.array(amplitudes[-cycles:])
    if periods.size < 2:
        return {"period_s": None, "period_spread_s": None, "amplitude": None, "amplitude_spread": None, "cycles": 0}
    return {"period_s": float(periods.mean()), "period_spread_s": float(periods.std(ddof=1)),
            "amplitude": float(amplitudes.mean()), "amplitude_spread": float(amplitudes.std(ddof=1)),
            "cycles": int(periods.size)}  # fmt: skip
