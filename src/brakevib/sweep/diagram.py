"""Parameter sweeps of the disc brake: the brake's names and units on top of the general
orbit and Lyapunov diagrams of :mod:`brakevib.dynamics`.

A sweep varies one of the brake's quantities (:class:`~brakevib.model.quantity.Quantity`,
:meth:`~brakevib.model.system.System.quantity`): ``pressure`` [N], ``speed`` [km/h, as
users speak], ``pad_stiffness`` (k1 = k3) and ``disc_stiffness`` (k2x = k2y) [N/m], or
any symbol of the model (SI). Coordinates of the results are in the quantities' user
units, with a ``units`` attribute; inside, everything is SI.

Besides the regime, brake sweeps report how the pads slide: ``min_sliding_speed_pad1``/
``_pad3`` is the smallest |vr| over the record (0 when the pad reaches the disc's
speed), and ``motion`` is ``stick-slip`` when a pad comes within ``stick_threshold`` of
sticking, else ``slip``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from functools import partial
from typing import Callable, Mapping

import numpy as np
import xarray as xr

from ..dynamics.orbit import OrbitSettings, Section, lyapunov_diagram, orbit_diagram
from ..dynamics.regimes import RegimeRule
from ..errors import ParameterError
from ..integrate import check_step
from ..integrate.choice import RK4, Integrator
from ..model.brake import BRAKE, PHYSICAL_NAMES, STATE_NAMES, pack, steady_sliding
from ..model.friction import FrictionLaw
from ..model.parameters import BrakeParameters
from ..model.quantity import Quantity
from ..model.system import System
from ..simulation import Integration, initial_state, integration_of, representative_states
from ..units import parse_grid, reader, split_vary

STICK_THRESHOLD = 1e-3
"""A pad within this sliding speed [m/s] of the disc counts as sticking."""


def sweep_variable(name: str) -> Quantity:
    """The brake's quantity ``name`` (:meth:`~brakevib.model.system.System.quantity`)."""
    return BRAKE.quantity(name)


def parse_values(text: str, what: str = "values", name: str | None = None) -> np.ndarray:
    """``"0:100:51"`` (start:stop:count, both ends included) or ``"1000,2000,6000"``; with
    the quantity ``name``, in its user unit or with a unit (``"4kN:6kN:3"``)."""
    number = float if name is None else reader(name, sweep_variable(name).display_unit)
    return parse_grid(text, what, number)


def parse_vary(text: str) -> tuple[Quantity, np.ndarray]:
    """``"speed=0:100:51"`` or ``"speed=10km/h:30km/h:5"`` -> (the quantity, its values in
    user units)."""
    name, values = split_vary(text)
    var = sweep_variable(name)
    return var, parse_grid(values, f"--vary {name}", reader(name, var.display_unit))


@dataclass(frozen=True)
class BrakeStart:
    """The initial state of a brake sweep as a function of the packed parameters (a
    picklable callable for the worker processes): ``rest`` or ``steady`` sliding under
    ``friction``, plus a perturbation by state index."""

    initial: str = "rest"
    perturbation: tuple[tuple[int, float], ...] = ()
    friction: FrictionLaw | None = None

    def __call__(self, p: np.ndarray) -> np.ndarray:
        if self.initial == "rest":
            z = np.zeros(12)
        else:
            index = BRAKE.parameter_names.index
            params = BrakeParameters.model_construct(**{n: float(p[index(n)]) for n in PHYSICAL_NAMES})
            z = steady_sliding(params, self.friction)
        for i, dv in self.perturbation:
            z[i] += dv
        return z


def _start(initial: str, perturbation: Mapping[str, float] | None, params: BrakeParameters,
           law: FrictionLaw) -> BrakeStart:  # fmt: skip
    initial_state(params, initial, perturbation, law)  # validates names and the initial kind
    return BrakeStart(initial, tuple((STATE_NAMES.index(k), float(v)) for k, v in (perturbation or {}).items()), law)


def _checked(params: BrakeParameters, var: Quantity, values: np.ndarray, law: FrictionLaw, dt: float,
             integrator: Integrator = RK4) -> None:  # fmt: skip
    """Every value must give valid parameters and a stable RK4 step (event-driven and
    adaptive runs choose their own steps)."""
    for v in values:
        q = params.with_(**{f: var.to_si(float(v)) for f in var.fields})
        if not (law.event_driven or integrator.adaptive):
            check_step(BRAKE, pack(q, law), representative_states(q, law), dt)


def _observables() -> dict[str, tuple[float, ...]]:
    # dx_pad - dx2: the pad's velocity relative to the disc body; sliding vr = that - v
    rows = {}
    for pad, i in (("pad1", 6), ("pad3", 10)):
        w = np.zeros(12)
        w[i], w[8] = 1.0, -1.0
        rows[f"relative_velocity_{pad}"] = tuple(w)
    return rows


def _add_sliding(ds: xr.Dataset, speed_name: str | None, speed: float, threshold: float) -> xr.Dataset:
    """Add the sliding information; the braking speed [m/s] is the swept coordinate
    ``speed_name`` (km/h) when there is one, else ``speed``."""
    to_si = np.vectorize(sweep_variable(speed_name).to_si) if speed_name else None
    speeds = xr.DataArray(to_si(ds[speed_name].values), dims=(speed_name,)) if speed_name else speed
    stick = None
    for pad in ("pad1", "pad3"):
        lo, hi = ds[f"relative_velocity_{pad}_min"], ds[f"relative_velocity_{pad}_max"]
        gap = np.maximum(0.0, np.maximum(speeds - hi, lo - speeds)).transpose(*ds["regime"].dims)
        ds[f"min_sliding_speed_{pad}"] = (gap.dims, gap.values,
                                          {"units": "m/s", "long_name": f"smallest |vr| of the {pad} over the record"})
        stick = gap.values < threshold if stick is None else stick | (gap.values < threshold)
        ds[f"relative_velocity_{pad}_min"].attrs["units"] = "m/s"
        ds[f"relative_velocity_{pad}_max"].attrs["units"] = "m/s"
    regime = ds["regime"].values
    motion = np.where(stick, "stick-slip", "slip").astype(object)
    motion[stick & (regime == "steady")] = "stick"
    motion[regime == "diverged"] = "diverged"
    ds["motion"] = (ds["regime"].dims, motion.astype(str),
                    {"long_name": f"slip, stick (steady, a pad within {threshold:g} m/s of sticking), "
                                  "stick-slip (moving, a pad sticks at times) or diverged"})  # fmt: skip
    return ds


def _add_steady_rates(ds: xr.Dataset, params: BrakeParameters, law: FrictionLaw, formulation: str,
                      sets: dict[str, Quantity]) -> xr.Dataset:  # fmt: skip
    """The largest real part of the Jacobian's eigenvalues at steady sliding at every point:
    the largest exponent there whenever steady sliding is the attractor."""
    dims = [d for d in ds["regime"].dims if d != "direction"]
    grids = np.meshgrid(*[ds[d].values for d in dims], indexing="ij")
    rate = np.empty(grids[0].shape)
    for index in np.ndindex(rate.shape):
        changes = {f: sets[d].to_si(float(g[index])) for d, g in zip(dims, grids) for f in sets[d].fields}
        rate[index] = stable_sliding_rate(params.with_(**changes), law, formulation)
    ds["steady_sliding_rate"] = (tuple(dims), rate, {"units": "1/s", "long_name":
                                 "largest real part of the Jacobian's eigenvalues at steady sliding"})  # fmt: skip
    return ds


def _settings(params, dt, duration, transient, section, lyapunov, lyapunov_duration, d0, align, seed, max_samples,
              rule, settle=False, integrator=RK4):  # fmt: skip
    return OrbitSettings(dt=dt, duration=duration, transient=transient, section=section, lyapunov=lyapunov,
                         lyapunov_duration=lyapunov_duration, d0=d0, align=align, seed=seed, max_samples=max_samples,
                         scale=tuple(float(x) for x in BRAKE.scale(pack(params))), observables=_observables(), rule=rule,
                         settle=settle, integrator=integrator)  # fmt: skip


def _diagrams(system: System, how: Integration, runner):
    """(orbit diagram, Lyapunov diagram) of ``system`` for its integration ``how``
    (:func:`~brakevib.simulation.integration_of`), on the ensemble ``runner`` where there
    is one: fixed-step RK4, with switching contact modes (without a runner one value at a
    time as one lane of the ensemble, :class:`~brakevib.ensemble.orbits.SwitchingRecord`),
    or event-driven stick-slip (:mod:`brakevib.sweep.events`)."""
    extra = {"runner": runner} if runner is not None else {}
    if how.event_driven:
        from .events import contact_system, event_lyapunov_diagram, event_orbit_diagram

        cs = contact_system(system)
        return partial(event_orbit_diagram, cs, **extra), partial(event_lyapunov_diagram, cs, **extra)
    if not how.switching:
        return partial(orbit_diagram, system, **extra), partial(lyapunov_diagram, system, **extra)
    from ..ensemble.orbits import SwitchingRecord

    extra = extra or {"record": SwitchingRecord()}
    return partial(_switching(orbit_diagram), system, **extra), partial(_switching(lyapunov_diagram), system, **extra)


def _switching(diagram: Callable) -> Callable:
    """``diagram`` whose Dataset says that its values switched contact modes."""

    def marked(*args, **kwargs):
        ds = diagram(*args, **kwargs)
        ds.attrs.update(friction_model="auto", integrator="rk4 with located stick-slip switches")
        return ds

    return marked


ENGINES = ("auto", "ensemble", "values")


def _runner(engine: str, ensemble, event_driven: bool, sweep: str, section: Section, lyapunov: str | None,
            workers: int | None, switching: bool = False, adaptive: bool = False):  # fmt: skip
    """The ensemble runner of a sweep (``ensemble``, default an
    :class:`brakevib.ensemble.orbits.OrbitEnsemble` on ``workers`` threads; ``switching``
    contact modes in its blocks), or None for one value per task in worker processes.
    ``engine``: ``ensemble`` (required: a sweep it cannot run is an error), ``values``
    (one value per task) or ``auto`` (the ensemble wherever its kernel can run the sweep).
    ``adaptive`` (the stiff integrator): one value per task."""
    from ..ensemble.orbits import SWITCHING_LYAPUNOV_METHODS, OrbitEnsemble, switching_refusal, unsupported

    if engine not in ENGINES:
        raise ParameterError(f"unknown engine {engine!r}; known: {', '.join(ENGINES)}")
    if adaptive:
        if engine == "ensemble":
            raise ParameterError("the adaptive integrator runs one value per task, not on the ensemble engine "
                                 "(--dask, -o STORE.zarr): write NetCDF (-o FILE.nc), or --integrator rk4")
        return None
    if switching and lyapunov not in (None, *SWITCHING_LYAPUNOV_METHODS):
        raise ParameterError(switching_refusal(lyapunov))  # no other way to run it either
    reason = unsupported(event_driven=event_driven, sweep=sweep, lyapunov=lyapunov, switching=switching)
    if engine == "ensemble" and reason:
        raise ParameterError(reason)
    if engine == "values" or reason or (engine == "auto" and event_driven):
        return None  # event-driven values run in worker processes unless a store or Dask asks for chunks
    runner = ensemble or OrbitEnsemble(threads=workers)
    if runner.switching != switching:  # the same executor, store and reports
        runner = replace(runner, switching=switching)
    return runner


def _attrs(params: BrakeParameters, law: FrictionLaw, formulation: str, initial: str, perturbation) -> dict:
    return {**{f"param_{k}": v for k, v in params.model_dump().items()}, "friction_law": law.kind, "eps": law.eps,
            "formulation": formulation, "initial_state": initial, "perturbation": json.dumps(dict(perturbation or {})),
            "stick_threshold": STICK_THRESHOLD}  # fmt: skip


def brake_bifurcation(
    params: BrakeParameters,
    vary: str | Quantity,
    values: np.ndarray,
    *,
    friction: FrictionLaw | None = None,
    formulation: str = "consistent",
    initial: str = "rest",
    perturbation: Mapping[str, float] | None = None,
    dt: float = 1e-5,
    duration: float = 1.0,
    transient: float = 0.5,
    coordinate: str = "x2",
    section: Section | None = None,
    sweep: str = "fresh",
    lyapunov: str | None = None,
    lyapunov_duration: float | None = None,
    d0: float = 1e-9,
    align: float | str = 0.5,
    settle: bool = False,
    seed: int = 0,
    max_samples: int = 1000,
    rule: RegimeRule = RegimeRule(),
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    engine: str = "auto",
    ensemble=None,
    integrator: Integrator = RK4,
) -> xr.Dataset:
    """Orbit diagram of the brake over ``values`` (user units) of ``vary``.

    ``section`` defaults to the maxima of ``coordinate``. Times in s; ``lyapunov``
    (``tangent`` or ``two-trajectory``) adds the largest exponent over
    ``lyapunov_duration`` (default ``duration``) after ``align`` s, in the norm of
    ``BRAKE.scale`` (``align="auto"`` and ``settle``: chosen and checked per value,
    :class:`~brakevib.dynamics.orbit.OrbitSettings`). Returns the Dataset
    of :func:`brakevib.dynamics.orbit_diagram` with the coordinate named after the
    variable in user units, the sliding information (module docstring) and the
    parameters in attrs. ``engine`` (:func:`_runner`): a fresh sweep of the smooth
    treatments, any section, with no exponent or either method's, runs
    on the ensemble engine (``workers`` threads) with the same samples; event-driven
    values run there one at a time with ``engine="ensemble"``; ``ensemble``, an
    :class:`~brakevib.ensemble.orbits.OrbitEnsemble`, gives its executor and Zarr store.
    An adaptive ``integrator`` (:func:`~brakevib.integrate.choice.choose_integrator`) runs
    one value per task, ``dt`` its output grid.
    """
    var = vary if isinstance(vary, Quantity) else sweep_variable(vary)
    law = friction or FrictionLaw()
    values = np.asarray(values, dtype=float)
    _checked(params, var, values, law, dt, integrator)
    section = section or Section(coordinate)
    settings = _settings(params, dt, duration, transient, section, lyapunov, lyapunov_duration, d0, align, seed,
                         max_samples, rule, settle, integrator)  # fmt: skip
    p = pack(params, law, formulation)
    how = integration_of(BRAKE, p, law)
    runner = _runner(engine, ensemble, how.event_driven, sweep, section, lyapunov, workers, how.switching,
                     integrator.adaptive)  # fmt: skip
    ds = _diagrams(BRAKE, how, runner)[0](p, var.fields, values * var.factor, settings,
                                          z0=_start(initial, perturbation, params, law), sweep=sweep, label=var.name,
                                          coordinate_values=values, units=var.display_unit, long_name=var.long_name,
                                          workers=workers, progress=progress)  # fmt: skip
    ds = _add_sliding(ds, "speed" if var.name == "speed" else None, params.speed, STICK_THRESHOLD)
    ds = _add_steady_rates(ds, params, law, formulation, {var.name: var})
    ds.attrs.update(_attrs(params, law, formulation, initial, perturbation))
    return ds


def brake_lyapunov_diagram(
    params: BrakeParameters,
    first: tuple[str, np.ndarray],
    second: tuple[str, np.ndarray],
    *,
    friction: FrictionLaw | None = None,
    formulation: str = "consistent",
    initial: str = "rest",
    perturbation: Mapping[str, float] | None = None,
    dt: float = 1e-5,
    duration: float = 1.0,
    transient: float = 0.5,
    coordinate: str = "x2",
    method: str = "tangent",
    d0: float = 1e-9,
    align: float | str = 0.5,
    settle: bool = False,
    seed: int = 0,
    max_samples: int = 1000,
    rule: RegimeRule = RegimeRule(),
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    engine: str = "auto",
    ensemble=None,
    integrator: Integrator = RK4,
) -> xr.Dataset:
    """Largest exponent of the brake over ``first`` = (variable, values) for each of
    ``second`` (user units), e.g. against speed for several pressures (Figure 5);
    ``engine``, ``ensemble`` and ``integrator`` as in :func:`brake_bifurcation`."""
    v1, v2 = sweep_variable(first[0]), sweep_variable(second[0])
    if set(v1.fields) & set(v2.fields):
        raise ParameterError(f"cannot sweep {v1.name!r} against {v2.name!r}: they set the same parameter")
    law = friction or FrictionLaw()
    a, b = np.asarray(first[1], dtype=float), np.asarray(second[1], dtype=float)
    for value in b:
        q = params.with_(**{f: v2.to_si(float(value)) for f in v2.fields})
        _checked(q, v1, a, law, dt, integrator)
    settings = _settings(params, dt, duration, transient, Section(coordinate), method, duration, d0, align, seed,
                         max_samples, rule, settle, integrator)  # fmt: skip
    p = pack(params, law, formulation)
    how = integration_of(BRAKE, p, law)
    runner = _runner(engine, ensemble, how.event_driven, "fresh", settings.section, method, workers, how.switching,
                     integrator.adaptive)  # fmt: skip
    ds = _diagrams(BRAKE, how, runner)[1](p, (v1.fields, a * v1.factor), (v2.fields, b * v2.factor), settings,
                                          z0=_start(initial, perturbation, params, law), labels=(v1.name, v2.name),
                                          coordinate_values=(a, b), units=(v1.display_unit, v2.display_unit),
                                          workers=workers, progress=progress)  # fmt: skip
    ds[v1.name].attrs["long_name"] = v1.long_name
    ds[v2.name].attrs["long_name"] = v2.long_name
    ds = _add_sliding(ds, "speed" if "speed" in (v1.name, v2.name) else None, params.speed, STICK_THRESHOLD)
    ds = _add_steady_rates(ds, params, law, formulation, {v1.name: v1, v2.name: v2})
    ds.attrs.update(_attrs(params, law, formulation, initial, perturbation))
    return ds


def system_bifurcation(
    system: System,
    p: np.ndarray,
    vary: str | Quantity,
    values: np.ndarray,
    settings: OrbitSettings,
    *,
    z0: np.ndarray | Callable[[np.ndarray], np.ndarray] | None = None,
    sweep: str = "fresh",
    event_driven: bool = False,
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    engine: str = "auto",
    ensemble=None,
    switching: bool = False,
    second: tuple[str | Quantity, np.ndarray] | None = None,
) -> xr.Dataset:
    """Orbit diagram of any system over ``values`` (user units) of its quantity ``vary``
    from the packed parameters ``p``: on the ensemble engine (the system's own kernel, else
    the generic one; ``engine`` and ``ensemble`` as in :func:`brake_bifurcation`, with its
    executor and Zarr store) wherever it can run the sweep, else one value per task;
    ``event_driven``: stick-slip on the system's contacts, event-driven; ``switching``:
    on the fixed step with switching contact modes. The coordinate is named after
    the quantity, in its user unit; a system with a steady state in closed form
    (``system.steady``) gets ``steady_state_rate``, the largest real part of the
    Jacobian's eigenvalues there at every value (the largest exponent where it attracts),
    in the system's rate unit. ``second`` = (quantity, values): the largest Lyapunov
    exponent over both, dims (second, first), one fresh run per point (as
    :func:`brake_lyapunov_diagram`)."""
    q = vary if isinstance(vary, Quantity) else system.quantity(vary)
    values = np.asarray(values, dtype=float)
    axes = [(q, values)]
    if second is not None:
        q2 = second[0] if isinstance(second[0], Quantity) else system.quantity(second[0])
        if set(q.fields) & set(q2.fields):
            raise ParameterError(f"cannot sweep {q.name!r} against {q2.name!r}: they set the same parameter")
        axes.insert(0, (q2, np.asarray(second[1], dtype=float)))
    if event_driven and switching:
        raise ParameterError("a sweep is event-driven or switching on the fixed step, not both")
    how = Integration("event" if event_driven else "switching" if switching else "smooth")
    runner = _runner(engine, ensemble, event_driven, sweep, settings.section, settings.lyapunov, workers, switching,
                     settings.integrator.adaptive)  # fmt: skip
    if second is None:
        ds = _diagrams(system, how, runner)[0](p, q.fields, values * q.factor, settings, z0=z0, sweep=sweep,
                                               label=q.name, coordinate_values=values, units=q.display_unit,
                                               long_name=q.long_name or q.name, workers=workers,
                                               progress=progress)  # fmt: skip
    else:
        if sweep != "fresh":
            raise ParameterError("a sweep over two parameters starts every point afresh (sweep 'fresh')")
        (q2, values2), _ = axes
        ds = _diagrams(system, how, runner)[1](p, (q.fields, values * q.factor), (q2.fields, values2 * q2.factor),
                                               settings, z0=z0, labels=(q.name, q2.name),
                                               coordinate_values=(values, values2),
                                               units=(q.display_unit, q2.display_unit), workers=workers,
                                               progress=progress)  # fmt: skip
        for quantity in (q, q2):
            ds[quantity.name].attrs["long_name"] = quantity.long_name or quantity.name
    if system.steady is not None:
        rates = np.empty(tuple(v.size for _, v in axes))
        for k in np.ndindex(rates.shape):
            p_k = np.array(p, dtype=float)
            for (quantity, v), i in zip(axes, k):
                p_k[[system.parameter_names.index(f) for f in quantity.fields]] = v[i] * quantity.factor
            z = system.steady_state(p_k)
            rates[k] = np.max(np.linalg.eigvals(system.jac(0.0, z, p_k)).real)
        ds["steady_state_rate"] = (tuple(quantity.name for quantity, _ in axes), rates, {"units": system.rate_unit,
                                   "long_name": "largest real part of the Jacobian's eigenvalues at the steady "
                                   "state"})  # fmt: skip
    ds.attrs.update(system=system.name, system_spec=system.spec, time_unit=system.time_unit,
                    rate_unit=system.rate_unit)  # fmt: skip
    return ds


def stable_sliding_rate(params: BrakeParameters, friction: FrictionLaw | None = None,
                        formulation: str = "consistent") -> float:  # fmt: skip
    """Largest real part of the Jacobian's eigenvalues at steady sliding [1/s]: the
    largest Lyapunov exponent there when steady sliding is stable."""
    law = friction or FrictionLaw()
    p = pack(params, law, formulation)
    return float(np.max(np.linalg.eigvals(BRAKE.jac(0.0, steady_sliding(params, law), p)).real))


__all__ = [
    "BrakeStart", "ENGINES", "STICK_THRESHOLD", "brake_bifurcation", "brake_lyapunov_diagram",
    "parse_values", "parse_vary", "stable_sliding_rate", "sweep_variable", "system_bifurcation",
]  # fmt: skip
