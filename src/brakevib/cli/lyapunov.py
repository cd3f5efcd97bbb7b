"""``brakevib lyapunov``: Lyapunov exponents of one operating point, or the largest
exponent over a sweep (the paper's Figures 5 and 14)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click
import numpy as np

from ..errors import ParameterError
from ..results import jsonable
from .dynamics_options import (Run, dynamics_options, ensemble_options, parse_run, sweep_engine, sweep_json,
                               system_sweep)  # fmt: skip
from .options import brake_options
from .progress import progress_bar

METHOD_CHOICES = ("both", "tangent", "two-trajectory")


@click.command()
@brake_options
@dynamics_options
@click.option("--spectrum", "-k", "k", default=1, show_default=True, type=int,
              help="number of exponents (tangent method), largest first")
@click.option("--method", default="both", show_default=True,
              help="tangent, two-trajectory, or both (the two-trajectory largest exponent beside the tangent one)")
@click.option("--align", default=None,
              help="time the directions evolve uncounted after the transient; s for the brake [default: auto, "
                   "until two seeded frames stretch alike]")
@click.option("--interval", default=None, help="re-orthonormalisation / renormalisation interval [default: 10 steps; "
              "adaptive, the largest exponent alone: 1/100 of the duration]")
@click.option("--blocks", default=10, show_default=True, type=int, help="blocks of the uncertainty estimate")
@click.option("--vary", default=None, metavar="NAME=START:STOP:COUNT",
              help="sweep: largest exponent against a parameter, e.g. speed=0:100:51 (km/h) or "
                   "speed=10km/h:30km/h:5")
@click.option("--pressures", default=None, help="with --vary: one curve per brake force, N: 1000,6000 or 1000:6000:6")
@click.option("--speeds", default=None, help="with --vary: one curve per braking speed, km/h: 10,40,60")
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None,
              help="write the result as NetCDF (.nc); a sweep also as a resumable Zarr sweep store (.zarr)")
@click.option("--plot", type=click.Path(path_type=Path), default=None,
              help="write a figure: convergence history, or the exponent against the swept parameter (.png)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object on stdout")
@ensemble_options
def lyapunov(pressure, speed, preset, sets, config, system_name, duration, transient, dt, friction_law,
             friction_model, eps, delta, formulation, initial, perturb, seed, d0, workers, k, method, align, interval,
             blocks, vary, pressures, speeds, output, plot, as_json, dask, resume, overwrite,
             chunk_size, integrator) -> None:  # fmt: skip
    """Lyapunov exponents: the spectrum by tangent dynamics and the largest by two trajectories."""
    from .writable import check_writable

    check_writable(output=output, plot=plot)
    run = parse_run(system_name=system_name, pressure=pressure, speed=speed, preset=preset, sets=sets, config=config,
                    duration=duration, transient=transient, dt=dt, eps=eps,
                    formulation=formulation, initial=initial, perturb=perturb, friction_law=friction_law,
                    friction_model=friction_model, delta=delta, integrator=integrator)  # fmt: skip
    if method not in METHOD_CHOICES:
        raise ParameterError(f"unknown method {method!r}; known: {', '.join(METHOD_CHOICES)}")
    if output is not None:
        from ..results import output_format

        output_format(output, (".nc", ".zarr"))
    # the transient is a minimum: extended while the motion still drifts (dynamics.lyapunov)
    align_t = "auto" if align is None else _time(align, "align", 0.0, run)
    interval_t = None if interval is None else _time(interval, "interval", 0.0, run)
    if vary is None:
        if pressures or speeds:
            raise ParameterError("--pressures/--speeds need --vary (the parameter along each curve)")
        if dask or resume or overwrite or chunk_size is not None or (output is not None and output.suffix == ".zarr"):
            raise ParameterError("--dask, --resume, --overwrite, --chunk-size and Zarr stores apply to sweeps (--vary)")
        _single(run, k, method, align_t, interval_t, blocks, seed, d0, output, plot, as_json)
    else:
        if k != 1:
            raise ParameterError("--spectrum applies to one operating point; a sweep computes the largest exponent")
        engine = sweep_engine(run, output, dask, resume, overwrite, chunk_size, workers,
                              jsonable({"command": "lyapunov", "vary": vary, "pressures": pressures, "speeds": speeds,
                                        "method": method, "parameters": run.parameters()}))  # fmt: skip
        with engine:
            _sweep(run, vary, pressures, speeds, method, align_t, seed, d0, workers, engine, plot, as_json)


def _time(value, name: str, default: float, run: Run) -> float:
    from ..units import to_si

    if value is None:
        return default
    t = to_si(value, name=name, si_unit=run.system.time_unit)
    if not (np.isfinite(t) and t >= 0):
        raise ParameterError(f"--{name} = {value!r}: must be a non-negative time")
    return t


def _event_exponents(run: Run, k, method, align, interval, blocks, seed, d0) -> dict:
    """The exponents of a run with contact modes: tangent vectors with saltation matrices
    and two trajectories (:mod:`brakevib.stickslip.lyapunov`), event-driven or, under
    ``auto``, tangent vectors only, on the fixed step ``--dt`` with located switches; the
    interval defaults to 1/100 of the duration."""
    from ..stickslip.lyapunov import saltation_lyapunov, two_trajectory_lyapunov
    from ..sweep.events import LYAPUNOV_INTERVALS

    cs = run.system.contacts
    scale = _scale(run)
    common = dict(transient=run.transient, duration=run.duration,
                  interval=interval or run.duration / LYAPUNOV_INTERVALS,
                  align=None if align == "auto" else (align or None), seed=seed,
                  blocks=blocks, scale=None if scale is None else np.asarray(scale),
                  dt=run.dt if run.switching else None)  # fmt: skip
    results = {}
    if run.switching and method != "tangent":  # as the sweeps: not across switches on the fixed step
        from ..ensemble.orbits import switching_refusal

        if method == "two-trajectory":
            raise ParameterError(switching_refusal(method).replace("--lyapunov-method", "--method"))
        click.echo("brakevib: note: the two-trajectory exponent is not offered across stick-slip switches on the "
                   "fixed step (--friction-model event gives it); the tangent method's only", err=True)  # fmt: skip
        method = "tangent"
    if method in ("both", "tangent"):
        results["tangent"] = saltation_lyapunov(cs, run.p, run.z0, k=k, **common)
    if method in ("both", "two-trajectory"):
        if method == "two-trajectory" and k != 1:
            raise ParameterError("the two-trajectory method gives the largest exponent only; use --spectrum 1")
        results["two-trajectory"] = two_trajectory_lyapunov(cs, run.p, run.z0, d0=d0,
                                                            **{k_: v for k_, v in common.items() if k_ != "dt"})
    return results


def _slides(run: Run) -> bool:
    """Whether a run under auto slides throughout its record (after the transient): then
    its exponents are those of the smooth flow, by the fixed-step rules
    (:func:`~brakevib.stickslip.lyapunov.slides_after`)."""
    from ..stickslip.lyapunov import slides_after

    return slides_after(run.system.contacts, run.p, run.z0, run.transient, run.duration, run.dt)


def _single(run: Run, k, method, align, interval, blocks, seed, d0, output, plot, as_json) -> None:
    from ..dynamics.lyapunov import lyapunov_spectrum, two_trajectory

    scale = _scale(run)
    common = dict(dt=run.dt, duration=run.duration, transient=run.transient, settle=True, align=align, seed=seed,
                  blocks=blocks, scale=scale, integrator=run.integrator)  # fmt: skip
    results = {}
    with progress_bar("Lyapunov exponents", enabled=not as_json) as progress:
        modes = run.event_driven or (run.switching and not _slides(run))
        if modes:
            results = _event_exponents(run, k, method, align, interval, blocks, seed, d0)
        if method in ("both", "tangent") and not modes:
            results["tangent"] = lyapunov_spectrum(run.system, run.p, run.z0, k=k, reorthonormalize=interval,
                                                   progress=progress, **common)  # fmt: skip
        if method in ("both", "two-trajectory") and not modes:
            if method == "two-trajectory" and k != 1:
                raise ParameterError("the two-trajectory method gives the largest exponent only; use --spectrum 1")
            results["two-trajectory"] = two_trajectory(run.system, run.p, run.z0, renormalize=interval, d0=d0,
                                                       progress=progress, **common)  # fmt: skip
    if method == "both" and "two-trajectory" not in results:  # not across switches (the note said so)
        method = "tangent"
    main = results.get("tangent") or results["two-trajectory"]
    _say_extended(results.values())
    _say_drifting(results.values())
    out = {
        "system": run.system.name,
        "method": main.method,
        "exponents": main.exponents.tolist(),
        "uncertainty": main.uncertainty.tolist(),
        "units": run.system.rate_unit,
    }
    if main.standard_error is not None:
        out["standard_error"] = main.standard_error.tolist()
        out["half_difference"] = main.half_difference.tolist()
    if main.frame_difference is not None:
        out["frame_difference"] = main.frame_difference.tolist()
    if "tangent" in results:
        out["computed_exponents"] = int(main.exponents.size)
        out["sum_of_computed_exponents"] = main.sum_of_computed_exponents
        out["mean_divergence_full_spectrum"] = main.mean_divergence_full_spectrum
        out["mean_divergence_note"] = (f"the time average of the trace of the Jacobian, which all "
                                       f"{run.system.dimension} exponents sum to (Liouville), not the "
                                       f"{main.exponents.size} computed")  # fmt: skip
    if method == "both":
        other = results["two-trajectory"]
        out["two_trajectory"] = {"largest": other.largest, "uncertainty": float(other.uncertainty[0])}
    rate = _steady_rate(run)
    if rate is not None:
        out["steady_sliding_max_real_eigenvalue"] = rate
    out["settings"] = {k_: v for k_, v in main.settings.items()}
    out["parameters"] = run.parameters()
    if output is not None:
        import xarray as xr

        from ..results import save

        parts = [r.to_dataset(run.system).rename({n: f"{n}_{name.replace('-', '_')}" for n in
                                                  ("exponents", "uncertainty", "history", "block_exponents")})
                 .rename({"exponent": f"exponent_{name.replace('-', '_')}"})
                 for name, r in results.items()]  # fmt: skip
        ds = xr.merge(parts, combine_attrs="drop_conflicts", compat="override", join="outer")
        ds.attrs.update({k_: v for k_, v in out.items() if not isinstance(v, (list, dict))})
        ds.attrs["parameters"] = run.parameters()
        save(ds, output)
    if plot is not None:
        from ..plots.dynamics import convergence_figure

        convergence_figure({name: r.to_dataset(run.system) for name, r in results.items()}, plot,
                           title=_title(run))  # fmt: skip
    if as_json:
        sys.stdout.write(json.dumps(jsonable(out)) + "\n")
    else:
        _print(out, output, plot)


def _say_drifting(results) -> None:
    """One line on stderr when an estimate still drifts between the run's halves
    (:attr:`~brakevib.dynamics.lyapunov.LyapunovResult.drifting`): a bias the uncertainty
    may not cover."""
    for r in results:
        drifting = np.flatnonzero(r.drifting)
        if drifting.size:
            which = ", ".join(f"lambda_{i + 1}" for i in drifting)
            click.echo(f"brakevib: {r.method} {which} still drifting between the run's halves: lengthen --duration "
                       "(or --align, or leave it to choose itself)", err=True)  # fmt: skip
            return


def _say_extended(results) -> None:
    """One line on stderr when the transient had to be extended before the exponents."""
    longest = max(results, key=lambda r: r.settings.get("transient", 0.0))
    if longest.settings.get("transient_doublings", 0) > 0:
        click.echo(f"brakevib: the motion still drifted after the transient: extended to "
                   f"{longest.settings['transient']:g} until it stopped (--transient sets where it starts)",
                   err=True)  # fmt: skip


def _scale(run: Run):
    """The system's norm scale of Lyapunov distances (None: the plain norm)."""
    return None if run.system.state_scale is None else run.system.scale(run.p)


def _steady_rate(run: Run) -> float | None:
    """The largest real part of the Jacobian's eigenvalues at the system's steady state in
    closed form (the largest Lyapunov exponent there when it is stable); None for a system
    without one."""
    from ..errors import BrakevibError

    if run.system.steady is None:
        return None
    try:
        z = run.system.steady_state(run.p)
    except BrakevibError:
        return None
    return float(np.max(np.linalg.eigvals(run.system.jac(0.0, z, run.p)).real))


def _title(run: Run) -> str:
    """The system and its operating point: the quantities with a default range, else every
    parameter; the friction law."""
    system = run.system
    point = [q for q in system.quantities if q.span is not None]
    if point:
        bits = [f"{q.name} = {q.from_si(run.p[system.parameter_names.index(q.fields[0])]):g} {q.display_unit}".rstrip()
                for q in point]  # fmt: skip
    else:
        bits = [f"{k} = {v:g}" for k, v in run.parameters().items() if isinstance(v, float)]
    if run.law is not None:
        law = run.law
        bits.append(f"{law.kind} friction" if not law.uses_modes else f"{law.law} friction, {law.treatment}")
    return f"{system.name}: " + ", ".join(bits)


def _sweep(run: Run, vary, pressures, speeds, method, align, seed, d0, workers, engine, plot, as_json) -> None:
    from ..dynamics.orbit import OrbitSettings, Section
    from ..sweep.diagram import brake_bifurcation, brake_lyapunov_diagram, parse_values, parse_vary

    lmethod = "tangent" if method == "both" else method
    # with the alignment chosen per value the transient is checked per value too, one value
    # at a time; a fixed --align runs every value in one compiled ensemble, as given
    settle = align == "auto"
    if pressures and speeds:
        raise ParameterError("give --pressures or --speeds, not both")
    if run.brake_sweeps:  # the sweeps of brakevib.sweep.diagram
        var, values = parse_vary(vary)
        common = dict(friction=run.law, formulation=run.formulation, initial=run.initial,
                      perturbation=run.perturbation, dt=run.dt, duration=run.duration, transient=run.transient,
                      d0=d0, seed=seed, workers=workers, engine=engine.engine, ensemble=engine.ensemble,
                      settle=settle, integrator=run.integrator)  # fmt: skip
        with progress_bar("Lyapunov sweep", enabled=not as_json) as progress:
            if pressures or speeds:
                second = ("pressure", parse_values(pressures, "--pressures", "pressure")) if pressures else \
                    ("speed", parse_values(speeds, "--speeds", "speed"))  # fmt: skip
                ds = brake_lyapunov_diagram(run.params, (var.name, values), second, method=lmethod, progress=progress,
                                            align=align, **common)  # fmt: skip
            else:
                ds = brake_bifurcation(run.params, var, values, lyapunov=lmethod, progress=progress, align=align,
                                       **common)  # fmt: skip
    else:
        second = None
        if pressures or speeds:
            flag, name = ("--pressures", "pressure") if pressures else ("--speeds", run.system.sliding_speed)
            if name is None or name not in run.system.quantity_names():
                raise ParameterError(f"{flag}: {run.system.name} has no {name or 'sliding speed'}; sweep one "
                                     "parameter with --vary")  # fmt: skip
            quantity = run.system.quantity(name)
            second = (quantity, quantity.parse_values(pressures or speeds, what=flag))
        settings = OrbitSettings(dt=run.dt, duration=run.duration, transient=run.transient,
                                 section=Section(run.system.settings.coordinate), lyapunov=lmethod,
                                 d0=d0, align=align, seed=seed, settle=settle, integrator=run.integrator)  # fmt: skip
        with progress_bar("Lyapunov sweep", enabled=not as_json) as progress:
            ds = system_sweep(run, vary, settings, workers=workers, progress=progress, engine=engine, second=second)
    out = sweep_json(ds)
    if "lyapunov_settled" in ds and not bool(ds["lyapunov_settled"].all()):
        unsettled = ds[ds.attrs["parameter"]].broadcast_like(ds["lyapunov_settled"]).values[
            ~ds["lyapunov_settled"].values]
        click.echo(f"brakevib: no exponent at {ds.attrs['parameter']} = {', '.join(f'{v:g}' for v in unsettled)}: "
                   f"the motion still drifted after a transient of {float(ds['lyapunov_transient'].max()):g} "
                   "(set a longer --transient)", err=True)  # fmt: skip
    engine.finish(ds, out)
    if plot is not None:
        from ..plots.dynamics import lyapunov_figure

        lyapunov_figure(ds, plot)
    if as_json:
        sys.stdout.write(json.dumps(jsonable(out)) + "\n")
    else:
        _print_sweep(out, engine.store or engine.netcdf, plot)


def _print(out: dict, output, plot) -> None:
    from .console import console

    console = console(highlight=False)
    console.print(f"system {out['system']}, method {out['method']}" + (f" [{out['units']}]" if out["units"] else ""))
    for i, (lam, err) in enumerate(zip(out["exponents"], out["uncertainty"]), start=1):
        console.print(f"  lambda_{i} = {lam: .6g} +- {err:.2g}")
    if "two_trajectory" in out:
        tt = out["two_trajectory"]
        console.print(f"  two-trajectory largest = {tt['largest']: .6g} +- {tt['uncertainty']:.2g}")
    if "steady_sliding_max_real_eigenvalue" in out:
        console.print(f"  max Re(eigenvalue) at steady sliding = {out['steady_sliding_max_real_eigenvalue']:.6g}")
    for label, path in (("result", output), ("figure", plot)):
        if path is not None:
            console.print(f"{label} written to {path}")


def _print_sweep(out: dict, output, plot) -> None:
    from rich.table import Table

    from .console import console

    console = console(highlight=False)
    lam = np.atleast_2d(np.asarray(out.get("largest_lyapunov"), dtype=float))
    reg = np.atleast_2d(np.asarray(out.get("regime"), dtype=object))
    seconds = out.get("second_values", [None])
    table = Table(title=f"largest Lyapunov exponent against {out['parameter']} [{out['units']}]")
    table.add_column(out["parameter"], justify="right")
    for s in seconds:
        table.add_column("lambda_1" if s is None else f"{out['second_parameter']} = {s:g}", justify="right")
    for j, v in enumerate(out["values"]):
        table.add_row(f"{v:g}", *[f"{lam[i, j]:.4g} ({reg[i, j]})" for i in range(len(seconds))])
    console.print(table)
    for label, path in (("result", output), ("figure", plot)):
        if path is not None:
            console.print(f"{label} written to {path}")
