"""What a basin figure draws beside the basins, from the local analyses: steady sliding's
stability along the swept parameter (the complex eigenvalue analysis), its Hopf point,
the branch of cycles born there (:func:`~brakevib.periodic.continue_from_hopf`, on
through grazing along the stick-slip branch with
:func:`~brakevib.periodic.continue_through_grazing`: the fold at grazing), and the
unstable cycle at one value, the edge of steady sliding's basin in a subcritical range
(projected onto two states for a 2-D basin image).

These are the same computations as ``brakevib continuation`` (the branch) and ``brakevib
periodic-orbit`` (one cycle by shooting), on the basin run's parameters: a
:class:`~brakevib.stability.StabilityProblem` built from the same values and options as
the basins' parameter vectors. Everything here is in the parameter's user units (those
of the basins Dataset's ``value``). Continuation of the brake takes a while (measured
in docs/basins.md): a figure asks for it, the basins never need it.
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np
import xarray as xr

from ..errors import BrakevibError, ParameterError

NO_HOPF = math.nan
"""``hopf_value`` of a branches Dataset whose range holds no Hopf point."""


def cycle_flows(problem, treatment: str = "auto"):
    """The flows of the cycles of ``problem``'s system, as ``brakevib continuation`` picks
    them: (smooth flow, event-driven flow or None). A system with friction contacts and a
    law with its jump at vr = 0 (every treatment but tanh) follows its smooth cycles with
    every contact held sliding (:class:`~brakevib.periodic.SlidingFlow`: past grazing they
    are virtual, so grazing can be located) and its stick-slip cycles event-driven; any
    other system its smooth flow only."""
    from ..periodic import EventFlow, SlidingFlow, SmoothFlow

    system = problem.system
    if system.contacts is not None and treatment != "tanh":
        return SlidingFlow(system), EventFlow(system.contacts, rtol=1e-10, atol=1e-13)
    if system.contacts is not None:
        return SmoothFlow(system, max_evaluations=60_000), None
    return SmoothFlow(system), None


def _settings(hopf: float, low: float, high: float, max_points: int):
    from ..periodic import ContinuationSettings

    # the parameter's scale: 5 % of the Hopf value (the default at zero), so that a
    # branch reaches grazing in tens of points, as `brakevib continuation` does
    scale = 0.05 * abs(hopf) or None
    return ContinuationSettings(step=0.05, max_step=0.5, max_points=max_points, bounds=(low, high),
                                parameter_scale=scale)  # fmt: skip


def hopf_point(problem, name: str, low: float, high: float):
    """Steady sliding's onset along ``name`` in [low, high] (user units): the
    :class:`~brakevib.stability.onset.Onset` of :func:`~brakevib.stability.critical_value`
    (its ``critical_value`` None, or ``kind`` not ``hopf``, where there is no Hopf point)."""
    from ..stability import critical_value

    return critical_value(problem, name, low, high)


def cycle_branch(problem, name: str, hopf: float, low: float, high: float, *, coordinate: str | None = None,
                 treatment: str = "auto", through_grazing: bool = True, max_points: int = 60,
                 progress: Callable[[float], None] | None = None):  # fmt: skip
    """The :class:`~brakevib.periodic.Branch` of cycles born at the Hopf point ``hopf`` of
    ``name``, kept in [low, high], and (``through_grazing``, a friction law with a jump)
    on through grazing along the stick-slip branch, as ``brakevib continuation``."""
    from ..periodic import continue_from_hopf, continue_through_grazing, family_of

    smooth, event = cycle_flows(problem, treatment)
    settings = _settings(hopf, low, high, max_points)
    family = family_of(problem, name, flow=smooth, coordinate=coordinate or problem.system.settings.coordinate)
    branch = continue_from_hopf(problem, name, hopf, family=family, settings=settings, progress=progress)
    if through_grazing and event is not None and branch.stopped == "grazing":
        branch = continue_through_grazing(branch, event, settings=settings, progress=progress)
    return branch


def branches(problem, name: str, low: float, high: float, *, coordinate: str | None = None, treatment: str = "auto",
             through_grazing: bool = True, max_points: int = 60, steady_points: int = 41,
             progress: Callable[[float], None] | None = None) -> xr.Dataset:  # fmt: skip
    """Steady sliding and the cycles along ``name`` in [low, high] (user units), for the
    basin fractions' figure: the Dataset ``brakevib continuation -o`` writes (the branch
    along ``point``, its special points along ``special``: ``hopf``, ``fold``,
    ``grazing``), merged with :func:`~brakevib.periodic.steady_branch` on
    ``steady_points`` values (``steady_value``, ``steady_stable``...), and attributes
    ``parameter``, ``coordinate``, ``hopf_value`` (:data:`NO_HOPF` where the range holds
    none: then only steady sliding) and ``hopf_nature``. A continuation that fails keeps
    steady sliding and says why in ``attrs["cycles"]``."""
    from ..periodic import steady_branch

    system = problem.system
    coordinate = coordinate or system.settings.coordinate
    if coordinate not in system.state_names:
        raise ParameterError(f"unknown coordinate {coordinate!r} of {system.name!r}; states: "
                             f"{', '.join(system.state_names)}")  # fmt: skip
    if not low < high:
        raise ParameterError(f"range of {name} = {low!r}:{high!r}: expected low < high")
    steady = steady_branch(problem, name, np.linspace(low, high, steady_points), coordinate=coordinate)
    onset = hopf_point(problem, name, low, high)
    attrs = {"system": system.name, "parameter": name, "coordinate": coordinate, "hopf_value": NO_HOPF,
             "hopf_nature": "", "range": [float(low), float(high)]}  # fmt: skip
    if onset.critical_value is None or onset.kind != "hopf":
        state = "stable" if onset.stable_throughout else "unstable"
        return steady.assign_attrs(attrs, cycles=f"no Hopf point in range (steady sliding {state} throughout)")
    try:
        branch = cycle_branch(problem, name, onset.critical_value, low, high, coordinate=coordinate,
                              treatment=treatment, through_grazing=through_grazing, max_points=max_points,
                              progress=progress)  # fmt: skip
    except BrakevibError as exc:  # a Hopf point whose branch cannot be started: steady sliding still drawn
        attrs.update(hopf_value=float(onset.critical_value), cycles=f"continuation failed: {exc}")
        return steady.assign_attrs(attrs)
    ds = branch.to_dataset().merge(steady)
    ds.attrs.update(attrs, hopf_value=float(onset.critical_value), hopf_nature=str(branch.info.get("nature", "")),
                    cycles=f"continued from the Hopf point; stopped: {branch.stopped}")  # fmt: skip
    return ds


def unstable_cycle(problem, name: str, value: float, *, branch: xr.Dataset | None = None, treatment: str = "auto",
                   low: float | None = None, high: float | None = None, max_points: int = 60):  # fmt: skip
    """The unstable smooth cycle of ``problem`` at ``name`` = ``value`` (user units), the
    boundary of steady sliding's basin where the onset is subcritical: a
    :class:`~brakevib.periodic.PeriodicOrbit` (its ``states`` one period), or None where
    the branch from the Hopf point has no unstable smooth cycle at ``value``.

    Shot (:func:`~brakevib.periodic.shoot`, as ``periodic-orbit``) from the unstable
    smooth cycles of the branch from the Hopf point (``branch``: a :func:`branches`
    Dataset, else continued here from the Hopf point, looked for in [low, high] (default
    the quantity's span), to the value): the guess is interpolated
    between the two branch points that bracket ``value``. The shooting guess from the
    least stable mode, ``periodic-orbit``'s start near an onset, lands on the stable cycle
    or fails once the cycle is large (tried on the belt and the Hopf normal form), hence
    the branch."""
    from ..periodic import shoot
    from ..periodic.shooting import ConvergenceError

    if branch is None:
        branch = _branch_to(problem, name, value, treatment, low, high, max_points)
    if branch is None or "cycle_state" not in branch:
        return None
    values = branch[name].values
    kinds = np.array([str(k) for k in branch["kind"].values])
    unstable = (branch["stable"].values == 0) & (kinds == "smooth")
    guess = _bracketed(values, unstable, branch["cycle_state"].values, branch["period"].values, value)
    if guess is None:
        return None
    z, period = guess
    smooth, _ = cycle_flows(problem, treatment)
    try:
        orbit = shoot(smooth, problem.vector({name: float(value)}), z, period)
    except (ConvergenceError, BrakevibError):
        return None
    return None if orbit.stable else orbit


def _branch_to(problem, name, value, treatment, low, high, max_points) -> xr.Dataset | None:
    """The smooth branch from the Hopf point (looked for in [low, high], default the
    quantity's span) far enough to pass ``value``."""
    span = problem.quantity(name).span or (value - abs(value) - 1.0, value + abs(value) + 1.0)
    low, high = span[0] if low is None else low, span[1] if high is None else high
    onset = hopf_point(problem, name, min(low, value), max(high, value))
    if onset.critical_value is None or onset.kind != "hopf":
        return None
    hopf = float(onset.critical_value)
    pad = 0.5 * abs(value - hopf) or 0.05 * abs(hopf) or 0.05
    try:
        return cycle_branch(problem, name, hopf, min(value, hopf) - pad, max(value, hopf) + pad, treatment=treatment,
                            through_grazing=False, max_points=max_points).to_dataset()  # fmt: skip
    except BrakevibError:
        return None


def _bracketed(values: np.ndarray, usable: np.ndarray, states: np.ndarray, periods: np.ndarray,
               value: float) -> tuple[np.ndarray, float] | None:  # fmt: skip
    """(state, period) interpolated linearly between consecutive usable branch points
    whose values bracket ``value``; the nearest usable point when none do (None: none)."""
    for i in range(values.size - 1):
        a, b = values[i], values[i + 1]
        if usable[i] and usable[i + 1] and min(a, b) <= value <= max(a, b) and a != b:
            w = (value - a) / (b - a)
            return (1 - w) * states[i] + w * states[i + 1], float((1 - w) * periods[i] + w * periods[i + 1])
    pick = np.flatnonzero(usable)
    if not pick.size:
        return None
    i = pick[np.argmin(np.abs(values[pick] - value))]
    return states[i], float(periods[i])


def projected_cycles(problem, name: str | None, values: np.ndarray, states: tuple[str, str], *,
                     branch: xr.Dataset | None = None, treatment: str = "auto",
                     fixed: Mapping[str, float] | None = None, points: int = 200) -> xr.Dataset:  # fmt: skip
    """The unstable cycle at each of ``values`` of ``name`` (None: the problem's own
    parameters, one value), projected onto the two ``states`` for a 2-D basin image:
    ``cycle_<state>`` (value, cycle_point) resampled to ``points`` points over one period
    (NaN where there is none), and ``cycle_period`` (value)."""
    system = problem.system
    index = [system.state_names.index(s) for s in states]
    values = np.atleast_1d(np.asarray(values, dtype=float))
    out = np.full((values.size, 2, points), np.nan)
    period = np.full(values.size, np.nan)
    for k, v in enumerate(values):
        if name is None:
            orbit = _one_cycle(problem, treatment)
        else:
            orbit = unstable_cycle(problem, name, float(v), branch=branch, treatment=treatment)
        if orbit is None:
            continue
        t = np.linspace(orbit.times[0], orbit.times[-1], points)
        for j, i in enumerate(index):
            out[k, j] = np.interp(t, orbit.times, orbit.states[:, i])
        period[k] = orbit.period
    data = {f"cycle_{s}": (("value", "cycle_point"), out[:, j], {"units": system.state_unit(s),
                                                                 "long_name": f"{s} on the unstable cycle"})
            for j, s in enumerate(states)}  # fmt: skip
    data["cycle_period"] = ("value", period, {"units": system.time_unit, "long_name": "period of the unstable cycle"})
    return xr.Dataset(data, coords={"value": values}, attrs={"states": list(states)})


def _one_cycle(problem, treatment: str):
    """The unstable cycle at the problem's own parameters, from a parameter with a Hopf
    point: the first of the system's quantities whose span holds one."""
    for q in problem.system.quantities:
        if q.span is None:
            continue
        value = problem.value(q.name)
        orbit = unstable_cycle(problem, q.name, value, treatment=treatment, low=q.span[0], high=q.span[1])
        if orbit is not None:
            return orbit
    return None
