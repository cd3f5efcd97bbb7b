"""``brakevib ensemble``: a plain sweep over one or two parameters on the ensemble engine,
in chunks (this machine's processes or a Dask cluster), into a resumable Zarr store."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..results import jsonable
from ..units import to_si
from .options import (brake_options, brake_parameters, friction_choice, friction_options, load_config,
                      parse_assignments)
from .progress import progress_bar


@click.command()
@brake_options
@click.option("--vary", "varies", multiple=True, required=True, metavar="NAME=START:STOP:COUNT",
              help="a swept parameter (once or twice): pressure [N], speed [km/h], pad_stiffness (k1=k3), "
                   "disc_stiffness (k2x=k2y) [N/m] or any symbol (SI); or NAME=V1,V2,...; values bare or with a "
                   "unit: pressure=4kN:6kN:3")  # fmt: skip
@click.option("--duration", "-t", default="0.2", show_default=True, help="simulated time per point, transient included; s")
@click.option("--transient", default="0.1", show_default=True, help="time discarded before samples are kept; s")
@click.option("--dt", default="1e-6", show_default=True, help="RK4 step; s")
@friction_options
@click.option("--formulation", default="consistent", show_default=True, help="consistent or printed")
@click.option("--initial", default="rest", show_default=True, help="rest or steady (steady sliding of each point)")
@click.option("--perturb", multiple=True, metavar="STATE=VALUE", help="add to the initial state, SI: dx1=0.01")
@click.option("--record", default="maxima", show_default=True, help="samples kept: maxima, poincare, none")
@click.option("--coordinate", default="x2", show_default=True, help="the state sampled")
@click.option("--samples", "capacity", default=64, show_default=True, help="samples stored per point (all are counted)")
@click.option("--lyapunov-every", default=0, show_default=True,
              help="also the largest Lyapunov exponent, renormalising every N steps (0: off)")  # fmt: skip
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None, help="Zarr store (.zarr) of the sweep")
@click.option("--resume", is_flag=True, help="continue the interrupted sweep in --output, computing only what is missing")
@click.option("--overwrite", is_flag=True, help="replace an existing --output store")
@click.option("--dask", default=None, metavar="tcp://HOST:PORT|local:N", help="run the chunks on a Dask cluster")
@click.option("--workers", type=int, default=None,
              help="local worker processes [default: one per CPU]; 0 runs in this process's threads")  # fmt: skip
@click.option("--chunk-size", type=int, default=None, help="trajectories per chunk [default: a few seconds of work]")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object with the sweep's summary on stdout")
def ensemble(pressure, speed, preset, sets, config, varies, duration, transient, dt, friction_law, friction_model,
             eps, delta, formulation, initial, perturb, record, coordinate, capacity, lyapunov_every, output, resume,
             overwrite, dask, workers, chunk_size, as_json) -> None:  # fmt: skip
    """Sweep the brake over one or two parameters: many runs in one compiled ensemble."""
    from ..sweep.ensemble import brake_sweep, parse_vary, summary, sweep_dataset
    from ..ensemble.executor import make_executor, run_sweep
    from ..ensemble.store import SweepStore
    from ..errors import ParameterError
    from .writable import check_writable

    check_writable(output=output)

    if output is not None:
        from ..results import output_format

        output_format(output, (".zarr",))
    cfg = load_config(config)
    params = brake_parameters(preset, pressure, speed, sets, cfg)
    law = friction_choice(friction_law, friction_model, eps, delta, cfg)
    if law.event_driven:
        raise ParameterError("--friction-model event: the ensemble engine integrates fixed-step RK4; use sgn or tanh "
                             "here, or bifurcation/lyapunov --vary ... --friction-model event")
    perturbation = {k: to_si(v, name=k, si_unit="") for k, v in parse_assignments(perturb, "--perturb").items()}
    if record not in ("maxima", "poincare", "none"):
        raise ParameterError(f"--record {record!r}: expected maxima, poincare or none")
    if resume and output is None:
        raise ParameterError("--resume needs the store to continue: -o STORE.zarr")
    spec, grid = brake_sweep(
        params,
        [parse_vary(v) for v in varies],
        duration=to_si(duration, name="duration", si_unit="s"),
        dt=to_si(dt, name="dt", si_unit="s"),
        transient=to_si(transient, name="transient", si_unit="s"),
        friction=law,
        formulation=formulation,
        initial=initial,
        perturbation=perturbation,
        samples=record,
        coordinate=coordinate,
        capacity=capacity,
        lyapunov_every=lyapunov_every,
    )
    executor = make_executor(dask, workers)
    with executor:
        store = None
        if output is not None:
            if resume:
                store = SweepStore.open(output, spec)
            else:
                store = SweepStore.create(output, spec, chunk_size=chunk_size, workers=executor.workers, grid=grid,
                                          metadata={"varies": list(varies), "friction": law.kind,
                                                    "formulation": formulation, "initial": initial},
                                          overwrite=overwrite)  # fmt: skip
        with progress_bar("ensemble", enabled=not as_json) as progress:
            result, report = run_sweep(spec, executor, store=store, chunk_size=chunk_size, progress=progress)
    ds = sweep_dataset(result, grid)
    info = summary(ds)
    info.update(
        trajectories=spec.size, steps_per_trajectory=spec.n_steps, chunks=report.chunks, computed=report.computed,
        skipped=report.skipped, seconds=report.seconds, steps_per_second=report.steps_per_second,
        store=None if output is None else str(output),
    )  # fmt: skip
    if as_json:
        sys.stdout.write(json.dumps(jsonable(info)) + "\n")
        return
    from rich.console import Console

    console = Console()
    dims = " x ".join(f"{n} ({len(v)})" for n, v in grid.items())
    console.print(f"{spec.size} runs over {dims}, {spec.n_steps} RK4 steps each")
    console.print(f"chunks: {report.chunks} ({report.computed} computed, {report.skipped} already in the store)")
    console.print(f"time: {report.seconds:.2f} s, {report.steps_per_second:.3g} RK4 steps/s")
    console.print(f"x2 half-range after the transient: {info['min_x2_amplitude_m']:.3e} ... "
                  f"{info['max_x2_amplitude_m']:.3e} m; diverged: {info['diverged']}")  # fmt: skip
    if output is not None:
        console.print(f"store written to {output}")
