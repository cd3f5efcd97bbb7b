"""``brakevib bifurcation``: orbit diagram over one swept parameter, with regimes and,
optionally, the largest Lyapunov exponent at every value."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..errors import ParameterError
from ..results import jsonable
from .dynamics_options import dynamics_options, ensemble_options, parse_run, sweep_engine, sweep_json, system_sweep
from .options import brake_options
from .progress import progress_bar

DIRECTIONS = {"up": 1, "down": -1, "both": 0}


@click.command()
@brake_options
@dynamics_options
@click.option("--vary", required=True, metavar="NAME=START:STOP:COUNT",
              help="swept parameter: pressure (N), speed (km/h), pad_stiffness (k1=k3), disc_stiffness (k2x=k2y), "
                   "any model symbol (SI); for other systems their parameter names; values bare or with a unit: "
                   "pressure=4kN:6kN:3")  # fmt: skip
@click.option("--coordinate", default=None, help="state sampled [default: x2 for the brake, per system otherwise]")
@click.option("--section", default="maxima", show_default=True, help="maxima, poincare or strobe")
@click.option("--plane", default=None, metavar="STATE=LEVEL",
              help="Poincare section hyperplane, e.g. dx2=0 [default: d<coordinate>=0, or the coordinate's own 0]")
@click.option("--direction", default="up", show_default=True, help="Poincare crossing direction: up, down, both")
@click.option("--strobe-period", default=None, help="stroboscopic sampling period, in the system's time unit (s for the brake)")
@click.option("--sweep", default="fresh", show_default=True,
              help="fresh (new initial state at every value) or up-down (carry the state, sweep up then down)")
@click.option("--lyapunov", "with_lyapunov", is_flag=True, help="also compute the largest Lyapunov exponent")
@click.option("--lyapunov-method", default="tangent", show_default=True, help="tangent or two-trajectory")
@click.option("--align", default=None, help="Lyapunov: time the direction evolves uncounted, in the system's time unit [default: per "
                   "system, brake 0.5 s]")
@click.option("--max-samples", default=1000, show_default=True, type=int, help="samples kept per value")
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None,
              help="write the diagram: NetCDF (.nc), or a resumable Zarr sweep store (.zarr) written chunk by chunk")
@click.option("--plot", type=click.Path(path_type=Path), default=None, help="write the diagram as a figure (.png)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object on stdout")
@ensemble_options
def bifurcation(pressure, speed, preset, sets, config, system_name, duration, transient, dt, friction_law,
                friction_model, eps, delta, formulation, initial, perturb, seed, d0, workers, vary, coordinate,
                section, plane, direction, strobe_period, sweep, with_lyapunov, lyapunov_method, align, max_samples,
                output, plot, as_json, dask, resume, overwrite, chunk_size, integrator) -> None:  # fmt: skip
    """Bifurcation (orbit) diagram: sampled coordinate and regime against one parameter."""
    from ..dynamics.orbit import SWEEPS, OrbitSettings, Section
    from ..sweep.diagram import brake_bifurcation, parse_vary
    from ..units import to_si
    from .writable import check_writable

    check_writable(output=output, plot=plot)

    run = parse_run(system_name=system_name, pressure=pressure, speed=speed, preset=preset, sets=sets, config=config,
                    duration=duration, transient=transient, dt=dt, eps=eps,
                    formulation=formulation, initial=initial, perturb=perturb, friction_law=friction_law,
                    friction_model=friction_model, delta=delta, integrator=integrator)  # fmt: skip
    system = run.system
    unit = system.time_unit
    coordinate = coordinate or system.settings.coordinate
    if coordinate not in system.state_names:
        raise ParameterError(f"--coordinate {coordinate!r}: states of {system.name} are {', '.join(system.state_names)}")
    if sweep not in SWEEPS:
        raise ParameterError(f"unknown --sweep {sweep!r}; known: {', '.join(SWEEPS)}")
    if direction not in DIRECTIONS:
        raise ParameterError(f"unknown --direction {direction!r}; known: {', '.join(DIRECTIONS)}")
    plane_state, level = None, 0.0
    if section == "poincare":
        if plane is None:
            plane_state = "d" + coordinate if "d" + coordinate in system.state_names else coordinate
        else:
            plane_state, sep, text = plane.partition("=")
            plane_state = plane_state.strip()
            if not sep:
                raise ParameterError(f"--plane {plane!r}: expected STATE=LEVEL, e.g. dx2=0")
            level = to_si(text, name="--plane level", si_unit="")
    elif plane is not None:
        raise ParameterError("--plane applies to --section poincare")
    period = None if strobe_period is None else to_si(strobe_period, name="--strobe-period", si_unit=unit)
    if section == "strobe" and period is None:
        raise ParameterError("--section strobe needs --strobe-period")
    sec = Section(coordinate, section, plane_state, level, DIRECTIONS[direction], period)
    lmethod = lyapunov_method if with_lyapunov else None
    align_t = system.settings.align if align is None else to_si(align, name="--align", si_unit=unit)
    metadata = jsonable({"command": "bifurcation", "vary": vary, "section": section, "parameters": run.parameters()})
    engine = sweep_engine(run, output, dask, resume, overwrite, chunk_size, workers, metadata)
    with engine, progress_bar("bifurcation sweep", enabled=not as_json) as progress:
        if run.brake_sweeps:  # the sweeps of brakevib.sweep.diagram
            var, values = parse_vary(vary)
            ds = brake_bifurcation(run.params, var, values, friction=run.law, formulation=run.formulation,
                                   initial=run.initial, perturbation=run.perturbation, dt=run.dt,
                                   duration=run.duration, transient=run.transient, section=sec, sweep=sweep,
                                   lyapunov=lmethod, d0=d0, align=align_t, seed=seed, max_samples=max_samples,
                                   workers=workers, progress=progress, engine=engine.engine,
                                   ensemble=engine.ensemble, integrator=run.integrator)  # fmt: skip
        else:
            settings = OrbitSettings(dt=run.dt, duration=run.duration, transient=run.transient, section=sec,
                                     lyapunov=lmethod, d0=d0, align=align_t, seed=seed,
                                     max_samples=max_samples, integrator=run.integrator)  # fmt: skip
            ds = system_sweep(run, vary, settings, sweep=sweep, workers=workers, progress=progress, engine=engine)
    out = sweep_json(ds)
    out["coordinate"] = coordinate
    out["section"] = section
    out["sweep"] = sweep
    engine.finish(ds, out)
    if plot is not None:
        from ..plots.dynamics import bifurcation_figure

        bifurcation_figure(ds, plot)
    if as_json:
        sys.stdout.write(json.dumps(jsonable(out)) + "\n")
        return
    _print(out, output, plot)


def _print(out: dict, output, plot) -> None:
    from collections import Counter

    import numpy as np
    from .console import console

    console = console(highlight=False)
    regimes = Counter(np.asarray(out["regime"], dtype=object).ravel().tolist())
    console.print(f"{out['system']}: {out['coordinate']} ({out['section']}) against {out['parameter']} "
                  f"[{out['units']}], {len(out['values'])} values, sweep {out['sweep']}")  # fmt: skip
    console.print("regimes: " + ", ".join(f"{k} {v}" for k, v in sorted(regimes.items())))
    if "largest_lyapunov" in out:
        lam = np.asarray(out["largest_lyapunov"], dtype=float)
        if np.any(np.isfinite(lam)):
            console.print(f"largest Lyapunov exponent: {np.nanmin(lam):.4g} ... {np.nanmax(lam):.4g}")
    for label, path in (("diagram", output), ("figure", plot)):
        if path is not None:
            console.print(f"{label} written to {path}")
