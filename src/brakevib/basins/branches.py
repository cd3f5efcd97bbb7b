"""What a basin figure draws beside the basins, from the local analyses: steady sliding's
stability along the swept parameter (the complex eigenvalue analysis), its Hopf point,
the branch of cycles born there (:func:`~brakevib.periodic.continue_from_hopf`, on
through grazing along the stick-slip branch with
:func:`~brakevib.periodic.continue_through_grazing`: the fold at grazing), and the
unstable cycle at each value, the edge of steady sliding's basin in a subcritical range,
projected onto two states for a 2-D basin image (:func:`projected_cycles`, the cycle by
:func:`brakevib.basins.cycles.unstable_cycle`).

These are the same computations as ``brakevib continuation`` (the branch) and ``brakevib
periodic-orbit`` (one cycle by shooting), on the basin run's parameters: a
:class:`~brakevib.stability.StabilityProblem` built from the same values and options as
the basins' parameter vectors. Everything here is in the parameter's user units (those
of the basins Dataset's ``value``). Continuation of the brake takes a while (measured
in docs/basins.md): a figure asks for it, the basins never need it.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import xarray as xr

from ..errors import BrakevibError, ParameterError

NO_HOPF = math.nan
"""``hopf_value`` of a branches Dataset whose range holds no Hopf point."""


def cycle_branch(problem, name: str, hopf: float, low: float, high: float, *, coordinate: str | None = None,
                 treatment: str = "auto", through_grazing: bool = True, max_points: int = 60,
                 progress: Callable[[float], None] | None = None):  # fmt: skip
    """The :class:`~brakevib.periodic.Branch` of cycles born at the Hopf point ``hopf`` of
    ``name``, kept in [low, high], and (``through_grazing``, a friction law with a jump)
    on through grazing along the stick-slip branch, as ``brakevib continuation``."""
    from ..periodic import continue_from_hopf, continue_through_grazing, family_of

    from ..periodic.continuation import continuation_settings, cycle_flows

    smooth, event = cycle_flows(problem, treatment)
    settings = continuation_settings(hopf, low, high, max_points)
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
    from ..stability import critical_value

    onset = critical_value(problem, name, low, high)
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


def projected_cycles(problem, name: str | None, values: np.ndarray, states: tuple[str, str], *,
                     points: int = 200) -> xr.Dataset:  # fmt: skip
    """The unstable cycle at each of ``values`` of ``name`` (user units; None: the
    problem's own parameters, one value), projected onto the two ``states`` for a 2-D
    basin image: ``cycle_<state>`` (value, cycle_point) resampled linearly to ``points``
    points over one period, and ``cycle_period`` (value); NaN where there is none (steady
    sliding unstable, or no guess converged). Each cycle by
    :func:`brakevib.basins.cycles.unstable_cycle` (``periodic-orbit``'s shooting from the
    least stable mode, at a size scanned for the basin's edge)."""
    from ..stability import StabilityProblem
    from .cycles import unstable_cycle

    system = problem.system
    index = [system.state_names.index(s) for s in states]
    values = np.atleast_1d(np.asarray(values, dtype=float))
    out = np.full((values.size, 2, points), np.nan)
    period = np.full(values.size, np.nan)
    for k, v in enumerate(values):
        at = problem
        if name is not None:
            q = system.quantity(name)
            at = StabilityProblem(system, {**problem.values, q.name: q.to_si(float(v))}, **problem.options)
        try:
            orbit = unstable_cycle(at)
        except BrakevibError:  # steady sliding unstable, or no unstable cycle found: nothing to draw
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
