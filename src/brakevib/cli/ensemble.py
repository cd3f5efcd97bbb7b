"""``brakevib ensemble``: a plain sweep of any system over one or two of its parameters on
the ensemble engine, in chunks (this machine's processes or a Dask cluster), into a
resumable Zarr store."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..model import DEFAULT_SYSTEM, SYSTEM_HELP
from ..results import jsonable
from ..units import to_si
from .options import (executor_options, formulation_option, friction_choice, friction_options, load_config,
                      parameter_options, parse_assignments, refuse_set_speed, system_options)  # fmt: skip
from .progress import progress_bar


@click.command()
@system_options()
@parameter_options
@click.option("--vary", "varies", multiple=True, required=True, metavar="NAME=START:STOP:COUNT",
              help="a swept parameter (once or twice), in its unit: the brake's pressure [N], speed [km/h], "
                   "pad_stiffness (k1=k3), disc_stiffness (k2x=k2y) [N/m] or any symbol (SI); any parameter of "
                   "another system; or NAME=V1,V2,...; values bare or with a unit: pressure=4kN:6kN:3")  # fmt: skip
@click.option("--duration", "-t", default=None,
              help="simulated time per point, transient included; in the system's time unit (s for the brake) "
                   "[default: per system, brake 0.2 s]")  # fmt: skip
@click.option("--transient", default=None,
              help="time discarded before samples are kept [default: per system, brake 0.1 s]")
@click.option("--dt", default=None, help="RK4 step (also of auto's switching runs) [default: per system, brake 1e-6 s]")
@friction_options
@formulation_option
@click.option("--initial", default="default", show_default=True,
              help="default (the system's start: the brake at rest), rest (the zero state) or steady (the steady "
                   "state of each point)")  # fmt: skip
@click.option("--perturb", multiple=True, metavar="STATE=VALUE", help="add to the initial state, SI: dx1=0.01")
@click.option("--record", default="maxima", show_default=True, help="samples kept: maxima, poincare, none")
@click.option("--coordinate", default=None, help="the state sampled [default: per system, brake x2]")
@click.option("--samples", "capacity", default=64, show_default=True, help="samples stored per point (all are counted)")
@click.option("--lyapunov-every", default=0, show_default=True,
              help="also the largest Lyapunov exponent, renormalising every N steps (0: off)")  # fmt: skip
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None, help="Zarr store (.zarr) of the sweep")
@click.option("--resume", is_flag=True, help="continue the interrupted sweep in --output, computing only what is missing")
@click.option("--overwrite", is_flag=True, help="replace an existing --output store")
@executor_options
@click.option("--json", "as_json", is_flag=True, help="print one JSON object with the sweep's summary on stdout")
def ensemble(system_name, pressure, speed, preset, sets, config, varies, duration, transient, dt, friction_law,
             friction_model, eps, delta, formulation, initial, perturb, record, coordinate, capacity, lyapunov_every,
             output, resume, overwrite, dask, workers, chunk_size, as_json) -> None:  # fmt: skip
    """Sweep a system (the brake by default) over one or two parameters: many runs in one
    compiled ensemble (the system's own vectorised kernel where it has one)."""
    from ..ensemble.executor import make_executor, run_sweep
    from ..ensemble.store import SweepStore
    from ..errors import ParameterError
    from ..model import get_system
    from ..sweep.ensemble import ensemble_sweep, parse_vary, summary, summary_keys, sweep_dataset
    from .writable import check_writable

    check_writable(output=output)

    if output is not None:
        from ..results import output_format

        output_format(output, (".zarr",))
    cfg = load_config(config)
    system = get_system(cfg.get("system", system_name) if system_name == DEFAULT_SYSTEM else system_name)
    values = _values(system, pressure, speed, sets, cfg)
    options, law = _options(system, preset or cfg.get("preset"), formulation or cfg.get("formulation"),
                            (friction_law, friction_model, eps, delta), cfg)  # fmt: skip
    if law is not None and law.event_driven:
        raise ParameterError("--friction-model event: the ensemble engine integrates fixed-step RK4; use auto, sgn or "
                             "tanh here, or bifurcation/lyapunov --vary ... --friction-model event")
    switching = _switching(system, values, options, law)
    perturbation = {k: to_si(v, name=k, si_unit=system.state_unit(k))
                    for k, v in parse_assignments(perturb, "--perturb").items()}  # fmt: skip
    if resume and output is None:
        raise ParameterError("--resume needs the store to continue: -o STORE.zarr")
    s_dt, s_duration, s_transient = system.settings.ensemble
    unit = system.time_unit

    def time(text, name, default):
        return default if text is None else to_si(text, name=name, si_unit=unit)

    coordinate = coordinate or system.settings.coordinate
    spec, grid = ensemble_sweep(
        system,
        [parse_vary(system, v) for v in varies],
        duration=time(duration, "duration", s_duration),
        dt=time(dt, "dt", s_dt),
        transient=time(transient, "transient", s_transient),
        values=values,
        options=options,
        initial=initial,
        perturbation=perturbation,
        samples=record,
        coordinate=coordinate,
        capacity=capacity,
        lyapunov_every=lyapunov_every,
        switching=switching,
    )
    executor = make_executor(dask, workers)
    with executor:
        store = None
        if output is not None:
            if resume:
                store = SweepStore.open(output, spec)
            else:
                metadata = {"varies": list(varies), "initial": initial, "coordinate": coordinate,
                            "time_unit": system.time_unit, "rate_unit": system.rate_unit,
                            **{k: getattr(v, "kind", v) for k, v in options.items() if v is not None}}  # fmt: skip
                store = SweepStore.create(output, spec, chunk_size=chunk_size, workers=executor.workers, grid=grid,
                                          metadata=metadata, overwrite=overwrite)  # fmt: skip
        with progress_bar("ensemble", enabled=not as_json) as progress:
            result, report = run_sweep(spec, executor, store=store, chunk_size=chunk_size, progress=progress)
    ds = sweep_dataset(system, result, grid, coordinate=coordinate)
    info = summary(ds)
    info.update(
        system=system.spec, trajectories=spec.size, steps_per_trajectory=spec.n_steps, chunks=report.chunks,
        computed=report.computed, skipped=report.skipped, seconds=report.seconds,
        steps_per_second=report.steps_per_second, store=None if output is None else str(output),
    )  # fmt: skip
    if as_json:
        sys.stdout.write(json.dumps(jsonable(info)) + "\n")
        return
    from .console import console

    console = console()
    dims = " x ".join(f"{n} ({len(v)})" for n, v in grid.items())
    state_unit = system.state_unit(coordinate)
    largest, smallest = summary_keys(coordinate, state_unit)
    console.print(f"{spec.size} runs of {system.name} over {dims}, {spec.n_steps} RK4 steps each"
                  + (", with switching contact modes" if spec.switching else ""))
    console.print(f"chunks: {report.chunks} ({report.computed} computed, {report.skipped} already in the store)")
    console.print(f"time: {report.seconds:.2f} s, {report.steps_per_second:.3g} RK4 steps/s")
    console.print(f"{coordinate} half-range after the transient: {info[smallest]:.3e} ... {info[largest]:.3e} "
                  f"{state_unit}".rstrip() + f"; diverged: {info['diverged']}")  # fmt: skip
    if "max_largest_lyapunov" in info:
        console.print(f"largest Lyapunov exponent: {info['min_largest_lyapunov']:.4g} ... "
                      f"{info['max_largest_lyapunov']:.4g} {system.rate_unit}".rstrip())  # fmt: skip
    if output is not None:
        console.print(f"store written to {output}")


def _switching(system, values, options, law) -> bool:
    """Whether the sweep's trajectories switch contact modes (``auto`` on a system with
    contacts, :func:`~brakevib.simulation.integration_of`); its note, if any, on stderr."""
    from ..simulation import integration_of

    how = integration_of(system, system.vector(values, **options), law)
    if how.note:
        click.echo(f"brakevib: note: {how.note}", err=True)
    return how.switching


def _values(system, pressure, speed, sets, cfg) -> dict[str, float]:
    """SI values by quantity name: the config's [parameters], then ``--set``, then
    ``--pressure`` (the system's quantity ``pressure``) and ``--speed`` (its sliding speed)."""
    from ..errors import ParameterError

    assignments = {k: str(v) for k, v in cfg.get("parameters", {}).items()}
    assignments.update(parse_assignments(sets))
    refuse_set_speed(system, [system.quantity(n).name for n in assignments])
    values = {system.quantity(n).name: system.quantity(n).parse(text, what=n) for n, text in assignments.items()}
    pressure = pressure if pressure is not None else cfg.get("pressure")
    speed = speed if speed is not None else cfg.get("speed")
    if pressure is not None:
        if "pressure" not in system.quantity_names():
            raise ParameterError(f"--pressure: {system.name} has no quantity pressure; set its parameters with "
                                 "--set NAME=VALUE")  # fmt: skip
        values["pressure"] = system.quantity("pressure").parse(pressure, what="pressure")
    if speed is not None:
        if not system.sliding_speed:
            raise ParameterError(f"--speed: {system.name} has no sliding speed; set its parameters with --set NAME=VALUE")
        q = system.quantity(system.sliding_speed)
        values[q.name] = q.parse(speed, what="speed")
    return values


def _options(system, preset, formulation, friction, cfg) -> tuple[dict, object]:
    """The options of the system's parameter builder (:meth:`System.vector`): the friction
    law where the system has one (a packed ``friction_law``), the formulation and the
    preset where it names some; and the law (None: the system has none)."""
    from ..errors import ParameterError
    from ..ensemble.run import LAW_PARAMETER

    options: dict = {}
    law = None
    friction_law, friction_model, eps, delta = friction
    if LAW_PARAMETER in system.parameter_names:
        law = options["friction"] = friction_choice(friction_law, friction_model, eps, delta, cfg)
    elif any(v is not None for v in friction):
        raise ParameterError(f"--friction-law/--friction-model/--eps/--delta: {system.name} has no friction law")
    for name, value, known in (("formulation", formulation, system.formulations), ("preset", preset, system.presets)):
        if value is None:
            continue
        if not known:
            raise ParameterError(f"--{name}: {system.name} has no {name}s")
        if value not in known:
            raise ParameterError(f"--{name} {value!r}: {system.name} knows {', '.join(known)}")
        options[name] = value
    return options, law
