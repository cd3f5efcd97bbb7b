"""What ``brakevib lyapunov``, ``brakevib bifurcation`` and ``brakevib simulate`` parse
alike, for any system (:class:`~brakevib.model.system.System`): the system, its parameters
(its quantities, presets, formulations and friction law where it has them) and initial
state, the run's times in its time unit."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import click
import numpy as np

from ..errors import ParameterError
from ..integrate.choice import INTEGRATORS, RK4, Integrator, choose_integrator
from ..model import DEFAULT_SYSTEM, SYSTEM_HELP, get_system
from ..model.friction import FrictionLaw
from ..units import to_si
from .options import formulation_option, friction_options, load_config, parse_assignments, system_options, system_values

if TYPE_CHECKING:
    from ..model.system import System


def dynamics_options(command):
    """Options shared by the nonlinear-dynamics commands (after ``brake_options``)."""
    before = [
        click.option("--duration", "-t", default=None,
                     help="recorded time after the transient, in the system's time unit (s for the brake and the "
                          "belt) [default: per system, brake 1 s]"),
        click.option("--transient", default=None, help="time discarded first [default: per system, brake 0.5 s]"),
        click.option("--dt", default=None, help="RK4 step, also of auto's switching runs (--friction-model event: "
                     "the sampling interval of the adaptive steps) [default: per system, brake 1e-5 s]"),
    ]
    after = [
        formulation_option,
        click.option("--initial", default=None,
                     help="rest (the zero state), steady (the steady state) or a comma list of states "
                          "[default: per system: the brake at rest]"),
        click.option("--perturb", multiple=True, metavar="STATE=VALUE", help="add to the initial state: dx2=1e-3"),
        click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0),
                     help="seed of the initial tangent vectors"),
        click.option("--d0", default=1e-9, show_default=True, type=float,
                     help="two-trajectory distance (the system's scaled norm: m for the brake)"),
        click.option("--workers", default=None, type=int,
                     help="processes for sweeps [default: all CPUs]; 1 runs in this process"),
        integrator_option,
    ]  # fmt: skip
    command = _with_options(friction_options(_with_options(command, after)), before)
    return system_options(help=SYSTEM_HELP + "; --set NAME=VALUE sets its parameters")(command)


integrator_option = click.option(
    "--integrator", default="auto", show_default=True,
    help="rk4 (fixed step --dt), adaptive (stiff LSODA with the analytic Jacobian, --dt its output grid) or auto: "
         "adaptive where RK4 would need steps below 1/10 of the system's default --dt (a regularised law at stick)")


def _with_options(command, options):
    """``command`` with the click ``options``, listed in the order of its ``--help``."""
    for option in reversed(options):
        command = option(command)
    return command


@dataclass
class Run:
    """A parsed run: the system, its packed parameters, the start and the times (in the
    system's time unit), and the choices its parameter vector was built with."""

    system: System
    p: np.ndarray
    z0: np.ndarray
    dt: float
    duration: float
    transient: float
    law: FrictionLaw | None = None
    formulation: str | None = None
    initial: str = "rest"
    perturbation: dict | None = None
    preset: str | None = None
    integrator: Integrator = RK4

    @property
    def brake_sweeps(self) -> bool:
        """Whether the system's vectors are the brake's, for the sweeps of
        :mod:`brakevib.sweep.diagram` that take :class:`~brakevib.model.parameters.BrakeParameters`
        (:func:`~brakevib.model.brake.system.takes_brake_parameters`)."""
        from ..model.brake.system import takes_brake_parameters

        return takes_brake_parameters(self.system)

    @property
    def params(self):
        """The brake's :class:`~brakevib.model.parameters.BrakeParameters` inside :attr:`p`,
        for the sweeps of :mod:`brakevib.sweep.diagram` that still take them
        (:attr:`brake_sweeps`)."""
        from ..model.brake.system import parameters_of

        return parameters_of(self.p)

    @property
    def integration(self):
        """How the run integrates friction (:func:`~brakevib.simulation.integration_of`)."""
        from ..simulation import integration_of

        return integration_of(self.system, self.p, self.law)

    @property
    def event_driven(self) -> bool:
        """Whether the friction treatment is event-driven stick-slip (:mod:`brakevib.stickslip`)."""
        return self.integration.event_driven

    @property
    def switching(self) -> bool:
        """Whether the run is fixed-step RK4 with switching contact modes (``auto``)."""
        return self.integration.switching

    def parameters(self) -> dict[str, Any]:
        """The parameters by name (SI), the friction law by name, the formulation and the
        quantities given in a user unit also in that unit (``speed_km_h``)."""
        from ..simulation import run_parameters

        return run_parameters(self.system, self.p, self.law, self.formulation)


def _time(value, name: str, default: float, system: System) -> float:
    if value is None:
        return default
    return to_si(value, name=name, si_unit=system.time_unit)


def system_parameters(system: System, *, cfg=None, **choices) -> tuple[np.ndarray, FrictionLaw | None, str | None]:
    """The parameter vector the options give ``system`` (:func:`~.options.system_values`,
    :meth:`~brakevib.model.system.System.vector`), its friction law (None for a system
    without one) and formulation."""
    given = system_values(system, config=cfg or {}, **choices)
    return system.vector(given.values, **given.options), given.law, given.options.get("formulation")


def initial_state(system: System, p: np.ndarray, initial: str | None, perturbation: dict | None) -> tuple[np.ndarray, str]:
    """The start ``--initial`` names: ``rest`` (the zero state), ``steady`` (the system's
    steady state at ``p``), a comma list of the states, or None for the system's default
    (:attr:`~brakevib.model.system.RunSettings.initial`); plus ``perturbation`` by state
    name. Returns the state and how it was chosen (rest, steady, given, default)."""
    if initial is None:
        z0 = np.array(system.settings.initial, dtype=float)
        kind = "rest" if not np.any(z0) else "default"
    elif initial.strip() == "rest":
        z0, kind = np.zeros(system.dimension), "rest"
    elif initial.strip() == "steady":
        z0, kind = np.array(system.steady_state(p), dtype=float), "steady"
    else:
        try:
            z0 = np.array([float(v) for v in initial.split(",")])
        except ValueError:
            raise ParameterError(f"--initial {initial!r}: expected rest, steady or {system.dimension} "
                                 "comma-separated numbers") from None  # fmt: skip
        if z0.size != system.dimension:
            raise ParameterError(f"--initial {initial!r}: {system.name} has {system.dimension} states "
                                 f"({', '.join(system.state_names)})")  # fmt: skip
        kind = "given"
    for name, value in (perturbation or {}).items():
        if name not in system.state_names:
            raise ParameterError(f"cannot perturb {name!r}: states are {', '.join(system.state_names)}")
        z0[system.state_names.index(name)] += float(value)
    return z0, kind


def check_integrator_choice(integrator: str | None, how, law, why: str | None = None) -> None:
    """Refuse, in one line, an ``--integrator`` that is unknown or that the run's
    integration ``how`` (:func:`~brakevib.simulation.integration_of`) chooses itself:
    auto switches contact modes on the fixed RK4 step (``rk4`` allowed), event and an
    explicit ``--method`` choose their own steps (``why`` says which)."""
    if integrator not in (None, *INTEGRATORS):
        raise ParameterError(f"unknown integrator {integrator!r}; known: {', '.join(INTEGRATORS)}")
    if integrator in (None, "auto") or (integrator == "rk4" and how.switching and why is None):
        return
    treatment = f"--friction-model {law.treatment if law else 'auto'}"
    why = why or (f"{treatment} switches contact modes on the fixed RK4 step" if how.switching else
                  f"{treatment} chooses its own steps")  # fmt: skip
    raise ParameterError(f"--integrator {integrator}: {why} (the adaptive integrator is for sgn and tanh)")


def parse_run(*, system_name, pressure, speed, preset, sets, config, duration, transient, dt, eps, formulation,
              initial, perturb, friction_law=None, friction_model=None, delta=None, integrator=None) -> Run:  # fmt: skip
    """The :class:`Run` the options describe; every bad value raises :class:`ParameterError`."""
    from ..simulation import visited_states

    system = get_system(system_name)
    defaults = system.settings
    times = dict(
        dt=_time(dt, "dt", defaults.dt, system),
        duration=_time(duration, "duration", defaults.duration, system),
        transient=_time(transient, "transient", defaults.transient, system),
    )
    for name, value in times.items():
        if not (np.isfinite(value) and (value > 0 or (name == "transient" and value == 0))):
            raise ParameterError(f"--{name} = {value!r}: must be a {'non-negative' if name == 'transient' else 'positive'} time")
    perturbation = {k: to_si(v, name=k, si_unit="") for k, v in parse_assignments(perturb, "--perturb").items()}
    cfg = load_config(config)
    p, law, form = system_parameters(system, pressure=pressure, speed=speed, preset=preset, sets=sets, cfg=cfg,
                                     friction_law=friction_law, friction_model=friction_model, eps=eps, delta=delta,
                                     formulation=formulation)  # fmt: skip
    z0, init = initial_state(system, p, initial if initial is not None else cfg.get("initial"), perturbation)
    if form is None and system.formulations:
        form = system.formulations[0]
    run = Run(system, p, z0, law=law, formulation=form, initial=init, perturbation=perturbation,
              preset=preset if preset is not None else cfg.get("preset"), **times)  # fmt: skip
    how = run.integration
    if how.note:
        click.echo(f"brakevib: note: {how.note}", err=True)
    if how.event_driven or how.switching:  # event: own steps; auto: contact modes on the fixed step
        check_integrator_choice(integrator, how, law)
        if how.switching:
            choose_integrator(system, p, visited_states(system, p, z0), times["dt"], "rk4")  # checks the step
        return run
    chosen = choose_integrator(system, p, visited_states(system, p, z0), times["dt"], integrator)
    if chosen.note:
        click.echo(chosen.note, err=True)
    return replace(run, integrator=chosen)


def system_sweep(run: Run, vary: str, settings, *, sweep: str = "fresh", workers=None, progress=None,
                 engine: SweepEngine | None = None, second=None):  # fmt: skip
    """The orbit (and Lyapunov) diagram of a run's system over ``--vary NAME=...`` (any of
    its quantities, :func:`~brakevib.sweep.diagram.system_bifurcation`): on the ensemble
    engine where ``engine`` holds one (``--dask``, ``-o STORE.zarr``), else one value per
    task; fixed-step RK4, with switching contact modes under ``--friction-model auto``
    (the default, for a system with contacts), or event-driven stick-slip under ``event``;
    ``second`` = (quantity, values in its user unit): the largest exponent over both."""
    from ..sweep.diagram import system_bifurcation
    from ..units import split_vary

    name, text = split_vary(vary)
    quantity = run.system.quantity(name.strip())
    return system_bifurcation(run.system, run.p, quantity, quantity.parse_values(text), settings, z0=run.z0,
                              second=second,
                              sweep=sweep, event_driven=run.event_driven, switching=run.switching, workers=workers,
                              progress=progress,
                              engine="values" if engine is None else engine.engine,
                              ensemble=None if engine is None else engine.ensemble)  # fmt: skip


def sweep_json(ds) -> dict:
    """The JSON summary of a sweep Dataset (1-D or 2-D)."""
    name = ds.attrs["parameter"]
    out = {"system": ds.attrs["system"], "parameter": name, "units": ds[name].attrs.get("units", ""),
           "values": ds[name].values.tolist()}  # fmt: skip
    if "second_parameter" in ds.attrs:
        second = ds.attrs["second_parameter"]
        out.update(second_parameter=second, second_units=ds[second].attrs.get("units", ""),
                   second_values=ds[second].values.tolist())  # fmt: skip
    for var in ("regime", "motion", "largest_lyapunov", "lyapunov_uncertainty", "period", "lyapunov_settled",
                "lyapunov_transient"):
        if var in ds:
            out["uncertainty" if var == "lyapunov_uncertainty" else var] = ds[var].values.tolist()
    if "direction" in ds.dims:
        out["direction"] = ds["direction"].values.tolist()
    out["lyapunov_method"] = ds.attrs.get("lyapunov_method")
    return out


def ensemble_options(command):
    """Options of the sweeps that run on the ensemble engine (after ``dynamics_options``)."""
    options = [
        click.option("--dask", default=None, metavar="tcp://HOST:PORT|local:N",
                     help="run the sweep's chunks on a Dask cluster (a running scheduler, or N local workers)"),
        click.option("--resume", is_flag=True,
                     help="continue the interrupted sweep in -o STORE.zarr, computing only what is missing"),
        click.option("--overwrite", is_flag=True, help="replace an existing -o STORE.zarr"),
        click.option("--chunk-size", type=int, default=None, help="values per chunk [default: a few seconds of work]"),
    ]  # fmt: skip
    return _with_options(command, options)


@dataclass
class SweepEngine:
    """How a sweep command runs: ``engine`` for :mod:`brakevib.sweep`, the ensemble runner
    (None: one value per task), the Zarr ``store`` (None: ``netcdf`` or nothing written)."""

    engine: str
    ensemble: Any
    store: Any = None
    netcdf: Any = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.ensemble is not None and self.ensemble.executor is not None:
            self.ensemble.executor.close()

    def finish(self, ds, out: dict) -> None:
        """Write the diagram (into the store's ``diagram`` group, or as NetCDF) and add
        what the ensemble did to the JSON summary ``out``."""
        if self.store is not None:
            from ..ensemble.orbits import write_diagram

            write_diagram(ds, self.store)
            out["store"] = str(self.store)
        elif self.netcdf is not None:
            from ..results import save

            save(ds, self.netcdf)
        if self.ensemble is not None and self.ensemble.reports:
            reports = self.ensemble.reports
            out["ensemble"] = {"chunks": sum(r.chunks for r in reports), "computed": sum(r.computed for r in reports),
                               "skipped": sum(r.skipped for r in reports), "seconds": sum(r.seconds for r in reports),
                               "steps_per_second": sum(r.steps for r in reports) / max(1e-12, sum(r.seconds for r in
                                                                                                  reports))}  # fmt: skip


def sweep_engine(run: Run, output, dask, resume, overwrite, chunk_size, workers, metadata: dict) -> SweepEngine:
    """The :class:`SweepEngine` of a sweep: with ``--dask`` or ``-o STORE.zarr`` the ensemble
    engine is required, for any system (its own kernels, :attr:`~brakevib.model.system.System.fast_path`,
    else the generic ones; a sweep the engine cannot run is a one-line error); otherwise a
    system with its own kernels, or one whose contacts switch modes (``auto``), runs on it
    where it can, on a local process pool (``--workers``), and any other one value per task."""
    from ..ensemble.executor import make_executor
    from ..ensemble.orbits import OrbitEnsemble

    from ..results import output_format

    zarr = output is not None and output_format(output, (".nc", ".zarr")) == ".zarr"
    if resume and not zarr:
        raise ParameterError("--resume needs the store to continue: -o STORE.zarr")
    if overwrite and not zarr:
        raise ParameterError("--overwrite applies to a Zarr store: -o STORE.zarr")
    if chunk_size is not None and chunk_size < 1:
        raise ParameterError(f"--chunk-size {chunk_size}: must be at least 1")
    required = bool(dask) or zarr
    if ((run.system.fast_path is None and not run.switching) or run.event_driven) and not required:  # one per task
        return SweepEngine("values", None, netcdf=output)
    if dask is None and workers is not None and workers < 1:
        raise ParameterError(f"--workers {workers}: must be at least 1")
    ensemble = OrbitEnsemble(executor=make_executor(dask, workers), store=output if zarr else None, resume=resume,
                             overwrite=overwrite, chunk_size=chunk_size, metadata=metadata,
                             switching=run.switching)  # fmt: skip
    return SweepEngine("ensemble" if required else "auto", ensemble, store=output if zarr else None,
                       netcdf=None if zarr else output)
