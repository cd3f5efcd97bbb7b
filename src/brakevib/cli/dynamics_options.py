"""What ``brakevib lyapunov`` and ``brakevib bifurcation`` parse alike: the system, its
parameters and initial state, the run's times, the friction options of the brake."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import click
import numpy as np

from ..errors import ParameterError
from ..model import get_system
from ..model.friction import FrictionLaw
from ..model.parameters import BrakeParameters
from ..units import to_si
from .options import (brake_parameters, friction_choice, friction_options, load_config, parse_assignments,
                      refuse_set_speed, sliding_speed)

if TYPE_CHECKING:
    from ..model.system import System


def dynamics_options(command):
    """Options shared by the nonlinear-dynamics commands (after ``brake_options``)."""
    before = [
        click.option("--system", "system_name", default="brake", show_default=True,
                     help="brake, belt, lorenz or rossler; --set NAME=VALUE sets their parameters"),
        click.option("--duration", "-t", default=None,
                     help="recorded time after the transient; s for the brake [default: per system, brake 1]"),
        click.option("--transient", default=None, help="time discarded first [default: per system, brake 0.5]"),
        click.option("--dt", default=None, help="RK4 step (--friction-model event: the sampling interval of the "
                     "adaptive steps) [default: per system, brake 1e-5 s]"),
    ]
    after = [
        click.option("--formulation", default=None, help="brake equations: consistent (default) or printed"),
        click.option("--initial", default=None,
                     help="brake: rest (default) or steady (steady sliding); other systems: comma list of states"),
        click.option("--perturb", multiple=True, metavar="STATE=VALUE", help="add to the initial state: dx2=1e-3"),
        click.option("--seed", default=0, show_default=True, type=int, help="seed of the initial tangent vectors"),
        click.option("--d0", default=1e-9, show_default=True, type=float,
                     help="two-trajectory distance (scaled norm: m for the brake)"),
        click.option("--workers", default=None, type=int,
                     help="processes for sweeps [default: all CPUs]; 1 runs in this process"),
    ]  # fmt: skip
    return _with_options(friction_options(_with_options(command, after)), before)


def _with_options(command, options):
    """``command`` with the click ``options``, listed in the order of its ``--help``."""
    for option in reversed(options):
        command = option(command)
    return command


@dataclass
class Run:
    """A parsed run: the system, its packed parameters, the start and the times."""

    system: System
    p: np.ndarray
    z0: np.ndarray
    dt: float
    duration: float
    transient: float
    params: BrakeParameters | None = None  # the brake's
    law: FrictionLaw | None = None
    formulation: str = "consistent"
    initial: str = "rest"
    perturbation: dict | None = None

    @property
    def is_brake(self) -> bool:
        return self.system.name == "brake"

    @property
    def event_driven(self) -> bool:
        """Whether the friction treatment is event-driven stick-slip (:mod:`brakevib.stickslip`)."""
        return self.law is not None and self.law.event_driven

    def parameters(self) -> dict[str, Any]:
        if self.is_brake:
            return {**self.params.model_dump(), "speed_kmh": self.params.speed * 3.6, "friction_law": self.law.kind,
                    "friction_model": self.law.treatment, "eps": self.law.eps,
                    "formulation": self.formulation}  # fmt: skip
        return dict(zip(self.system.parameter_names, map(float, self.p)))


def _time(value, name: str, default: float, brake: bool) -> float:
    if value is None:
        return default
    return to_si(value, name=name, si_unit="s") if brake else to_si(value, name=name, si_unit="")


def parse_run(*, system_name, pressure, speed, preset, sets, config, duration, transient, dt, eps, formulation,
              initial, perturb, friction_law=None, friction_model=None, delta=None) -> Run:  # fmt: skip
    """The :class:`Run` the options describe; every bad value raises :class:`ParameterError`."""
    from ..integrate import check_step
    from ..model.brake import pack
    from ..simulation import initial_state, representative_states

    system = get_system(system_name)
    defaults = system.settings
    brake = system.name == "brake"
    times = dict(
        dt=_time(dt, "dt", defaults.dt, brake),
        duration=_time(duration, "duration", defaults.duration, brake),
        transient=_time(transient, "transient", defaults.transient, brake),
    )
    for name, value in times.items():
        if not (np.isfinite(value) and (value > 0 or (name == "transient" and value == 0))):
            raise ParameterError(f"--{name} = {value!r}: must be a {'non-negative' if name == 'transient' else 'positive'} time")
    perturbation = {k: to_si(v, name=k, si_unit="") for k, v in parse_assignments(perturb, "--perturb").items()}
    if brake:
        cfg = load_config(config)
        params = brake_parameters(preset, pressure, speed, sets, cfg)
        law = friction_choice(friction_law, friction_model, eps, delta, cfg)
        form = formulation or cfg.get("formulation", "consistent")
        init = initial or cfg.get("initial", "rest")
        p = pack(params, law, form)
        z0 = initial_state(params, init, perturbation, law)
        if not law.event_driven:  # the event-driven integrator chooses its own steps
            check_step(system, p, representative_states(params, law), times["dt"])
        return Run(system, p, z0, params=params, law=law, formulation=form, initial=init, perturbation=perturbation,
                   **times)  # fmt: skip
    friction_flags = (("--friction-law", friction_law), ("--friction-model", friction_model), ("--eps", eps),
                      ("--delta", delta))  # fmt: skip
    with_friction = "friction_law" in system.parameter_names
    brake_only = (("--pressure", pressure), ("--preset", preset), ("--config", config),
                  ("--formulation", formulation)) + (() if with_friction else friction_flags)  # fmt: skip
    for flag, value in brake_only:
        if value is not None:
            where = "the brake and the belt" if flag in dict(friction_flags) else "the brake only"
            raise ParameterError(f"{flag} applies to {where}; set {system.name} parameters with --set NAME=VALUE")
    assignments = parse_assignments(sets)
    refuse_set_speed(system, assignments)
    values = {k: to_si(v, name=k, si_unit=system.parameter_unit(k)) for k, v in assignments.items()}
    values.update(sliding_speed(system, speed))
    law = None
    if with_friction and any(value is not None for _, value in friction_flags):
        # the belt's law, treatment, eps and delta as simulate sets them (a --set delta wins)
        law = friction_choice(friction_law, friction_model, eps, delta, {})
        values.setdefault("delta", law.delta)
        values.update(friction_law=law.code, eps=law.eps)
    p = system.pack(values)
    if initial is None:
        z0 = np.array(defaults.initial, dtype=float)
    else:
        try:
            z0 = np.array([float(v) for v in initial.split(",")])
        except ValueError:
            raise ParameterError(f"--initial {initial!r}: expected {system.dimension} comma-separated numbers") from None
        if z0.size != system.dimension:
            raise ParameterError(f"--initial {initial!r}: {system.name} has {system.dimension} states "
                                 f"({', '.join(system.state_names)})")  # fmt: skip
    for name, value in perturbation.items():
        if name not in system.state_names:
            raise ParameterError(f"cannot perturb {name!r}: states are {', '.join(system.state_names)}")
        z0[system.state_names.index(name)] += value
    return Run(system, p, z0, law=law, initial="given" if initial else "default", perturbation=perturbation, **times)


def system_vary(run: Run, text: str) -> tuple[str, np.ndarray]:
    """The parameter and values of ``--vary NAME=...`` for a system other than the brake
    (whose sweep variables :func:`brakevib.sweep.parse_vary` reads): SI, or with a unit."""
    from ..units import parse_grid, reader, split_vary

    name, values = split_vary(text)
    return name, parse_grid(values, f"--vary {name}", reader(name, run.system.parameter_unit(name)))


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
    """The :class:`SweepEngine` of a brake sweep: with ``--dask`` or ``-o STORE.zarr`` the
    ensemble engine is required (a sweep it cannot run is a one-line error); otherwise it
    runs where it can, on a local process pool (``--workers``)."""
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
    if not run.is_brake:
        if required:
            raise ParameterError("--dask and Zarr stores apply to sweeps of the brake")
        return SweepEngine("values", None, netcdf=output)
    if run.event_driven and not required:
        return SweepEngine("values", None, netcdf=output)
    if dask is None and workers is not None and workers < 1:
        raise ParameterError(f"--workers {workers}: must be at least 1")
    ensemble = OrbitEnsemble(executor=make_executor(dask, workers), store=output if zarr else None, resume=resume,
                             overwrite=overwrite, chunk_size=chunk_size, metadata=metadata)  # fmt: skip
    return SweepEngine("ensemble" if required else "auto", ensemble, store=output if zarr else None,
                       netcdf=None if zarr else output)
