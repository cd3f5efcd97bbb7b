"""``brakevib basins``: attractors and their basin fractions across a parameter, from
sampled initial states on the ensemble engine (docs/basins.md), into a resumable Zarr
store, with the figure engineers read and the critical disturbance per value."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click

from ..errors import ParameterError
from ..results import jsonable
from .options import (executor_options, formulation_option, friction_options, parameter_options, system_options,
                      system_values)  # fmt: skip
from .progress import progress_bars


@click.command()
@system_options()
@parameter_options
@click.option("--vary", "varies", multiple=True, metavar="NAME=START:STOP:COUNT",
              help="the swept parameter, in its unit (pressure=9000:11000:41, or NAME=V1,V2,...); none: one point")
@click.option("--box", "boxes", multiple=True, metavar="STATE=LOW:HIGH",
              help="initial states uniform in this range of a state (absolute values, its unit unless given: "
                   "x2=-5mm:5mm; repeatable); states not named start at steady sliding")  # fmt: skip
@click.option("--around", default=None, metavar="steady",
              help="initial states Gaussian around steady sliding, of RMS size --radius in the scaled norm")
@click.option("--plane", default=None, metavar="mode",
              help="initial states uniform in a disc of radius --radius (scaled norm) in the least stable mode's plane")
@click.option("--radius", type=float, default=None,
              help="size of --around/--plane disturbances in the scaled norm [default: the system's disturbance, "
                   "for its own kind of them]")
@click.option("--grid", type=int, default=0, show_default=True,
              help="an N x N image of initial states over the two --box states instead of random samples")
@click.option("--samples", type=int, default=256, show_default=True, help="initial states per value (random samplers)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="seed of the random initial states")
@click.option("--dt", default=None, help="RK4 step, the system's time unit [default: per system, brake 2e-5 s]")
@click.option("--duration", "-t", default=None,
              help="time each initial state runs in a pass, transient included [default: per system, brake 1.5 s]")
@click.option("--transient", default=None, help="time discarded before a pass records [default: per system]")
@click.option("--max-duration", default=None,
              help="longest run of an initial state not yet settled (extension passes) [default: per system]")
@click.option("--coordinate", default=None, help="the state sampled [default: per system, brake x2]")
@friction_options
@formulation_option
@click.option("--critical", default=None, is_flag=False, flag_value="min", metavar="[STATE|min]",
              help="also the critical disturbance per value: the smallest (scaled norm) that leaves steady "
                   "sliding's basin, along a state or minimised over directions (min, the flag alone)")  # fmt: skip
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None,
              help="Zarr store (.zarr) of the run: every pass and the basins Dataset")
@click.option("--resume", is_flag=True, help="continue the interrupted run in --output, computing only what is missing")
@click.option("--overwrite", is_flag=True, help="replace an existing --output store")
@executor_options
@click.option("--plot", type=click.Path(path_type=Path), default=None,
              help="write the figure (.png): fractions against --vary, or the basin images of --grid")
@click.option("--branches/--no-branches", default=None,
              help="draw steady sliding's and the cycles' branches from continuation on --plot [default: where the "
                   "system has a Hopf point near the range]; on --grid images: the unstable cycle [default: on]")  # fmt: skip
@click.option("--json", "as_json", is_flag=True, help="print one JSON object {\"basins\": [...], ...} on stdout")
def basins(system_name, pressure, speed, preset, sets, config, varies, boxes, around, plane, radius, grid, samples,
           seed, dt, duration, transient, max_duration, coordinate, friction_law, friction_model, eps, delta,
           formulation, critical, output, resume, overwrite, dask, workers, chunk_size, plot, branches,
           as_json) -> None:  # fmt: skip
    """Attractors and basin fractions across a parameter, from sampled initial states; the
    critical disturbance of steady sliding.

    The initial states of every value run as one ensemble, each is identified (steady,
    periodic, stick-slip, quasiperiodic, chaotic, divergent, or undetermined), grouped and
    matched across values; fractions with 95 % Wilson intervals (docs/basins.md)."""
    from ..basins.run import basin_settings, basins as run_basins, parameter_vectors, summary
    from ..model import get_system
    from ..results import output_format
    from ..sweep.ensemble import parse_vary
    from .writable import check_writable

    check_writable(output=output, plot=plot)
    if output is not None:
        output_format(output, (".zarr",))
    if plot is not None and plot.suffix.lower() != ".png":
        raise ParameterError(f"--plot {plot}: a figure is written as .png")
    if resume and output is None:
        raise ParameterError("--resume needs the store to continue: -o STORE.zarr")
    if resume and overwrite:
        raise ParameterError("--resume and --overwrite: give one")
    if len(varies) > 1:
        raise ParameterError(f"--vary given {len(varies)} times: basins sweep one parameter (or none: one point)")
    vary = varies[0] if varies else None
    system = get_system(system_name)
    given = system_values(system, pressure=pressure, speed=speed, preset=preset, sets=sets, config=config,
                          friction_law=friction_law, friction_model=friction_model, eps=eps, delta=delta,
                          formulation=formulation)  # fmt: skip
    if given.event_driven:
        raise ParameterError("--friction-model event: basins run on the ensemble engine (fixed-step RK4, contacts "
                             "switching inside the step); use auto (the default), sgn or tanh")  # fmt: skip
    varied = None if vary is None else parse_vary(system, vary)
    _, vectors = parameter_vectors(system, varied, given.values, given.options)
    sampler = _sampler(system, vectors[0], boxes, around, plane, radius, grid, seed)
    unit = system.time_unit

    def time(text, name):
        from ..units import to_si

        return None if text is None else to_si(text, name=name, si_unit=unit)

    settings = basin_settings(system, dt=time(dt, "dt"), duration=time(duration, "duration"),
                              transient=time(transient, "transient"), max_duration=time(max_duration, "max-duration"),
                              coordinate=coordinate)  # fmt: skip
    if critical is not None and critical != "min" and critical not in system.state_names:
        raise ParameterError(f"--critical {critical}: a state ({', '.join(system.state_names)}) or min")
    if branches and plot is None:
        raise ParameterError("--branches draws on the figure: give --plot FILE.png")
    if chunk_size is not None and chunk_size < 1:
        raise ParameterError(f"--chunk-size {chunk_size}: must be at least 1")

    from ..basins.store import BasinStore
    from ..ensemble.executor import make_executor

    store = None
    if output is not None:
        metadata = {"vary": vary, "sampler": sampler.describe(), "samples": samples, "critical": critical,
                    "values": {k: float(v) for k, v in given.values.items()},
                    "options": {k: str(getattr(v, "kind", v)) for k, v in given.options.items()}}  # fmt: skip
        store = BasinStore.open(output) if resume else BasinStore.create(output, metadata=metadata, overwrite=overwrite)
    with make_executor(dask, workers) as executor, progress_bars("basins", enabled=not as_json) as progress:
        runner = store.runner(executor, chunk_size=chunk_size, progress=progress) if store is not None else \
            _plain_runner(executor, chunk_size, progress)  # fmt: skip
        ds = run_basins(system, varied, given.values, given.options, sampler, samples, settings, runner=runner)
        found = None
        if critical is not None:
            from ..basins.critical import critical_disturbances

            found = critical_disturbances(system, vectors, settings, direction=None if critical == "min" else critical,
                                          seed=seed, runner=runner)  # fmt: skip
            ds["critical_disturbance"] = ("value", [c.radius for c in found],
                                          {"long_name": "critical disturbance (scaled norm)", "units": "",
                                           "direction": critical})  # fmt: skip
    if store is not None:
        store.write(ds)
    figure = {}
    if plot is not None:
        figure = _plot(ds, plot, system, given, varied, sampler, settings, branches)
        drawn = figure.pop("branches", None)
        if store is not None and drawn is not None:
            store.write(drawn, "branches")
    info = summary(ds)
    if found is not None:
        for entry, c in zip(info["basins"], found):
            entry["critical_disturbance"] = _finite(c.radius)
            entry["critical"] = c.to_dict(system.state_names)
    reports = store.reports if store is not None else runner.reports
    info.update(
        passes=[{"label": r.label, "trajectories": r.trajectories, "chunks": r.chunks, "computed": r.computed,
                 "skipped": r.skipped, "seconds": r.seconds} for r in reports],
        chunks=sum(r.chunks for r in reports), computed=sum(r.computed for r in reports),
        skipped=sum(r.skipped for r in reports), seconds=sum(r.seconds for r in reports),
        settings={k: ds.attrs[f"settings_{k}"] for k in ("dt", "duration", "transient", "max_duration")
                  if f"settings_{k}" in ds.attrs},
        store=None if output is None else str(output), plot=None if plot is None else str(plot), **figure,
    )  # fmt: skip
    if as_json:
        sys.stdout.write(json.dumps(jsonable(info)) + "\n")
        return
    _print(info, ds, system)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _sampler(system, p, boxes, around, plane, radius, grid, seed):
    """The :class:`~brakevib.basins.sampling.Sampler` the options name (one kind of them),
    or the system's default around steady sliding."""
    from dataclasses import replace

    from ..basins.sampling import Sampler, default_sampler, parse_box

    named = [flag for flag, given in (("--box", bool(boxes)), ("--around", around is not None),
                                      ("--plane", plane is not None)) if given]  # fmt: skip
    if len(named) > 1:
        raise ParameterError(f"{' and '.join(named)}: give one way to draw initial states")
    if around is not None and around != "steady":
        raise ParameterError(f"--around {around}: only steady (Gaussian around steady sliding)")
    if plane is not None and plane != "mode":
        raise ParameterError(f"--plane {plane}: only mode (the least stable mode's plane)")
    if radius is not None and not (around or plane):
        raise ParameterError("--radius sizes --around steady or --plane mode disturbances")
    if grid and not boxes:
        raise ParameterError(f"--grid {grid}: an image needs two --box states")
    if boxes:
        sampler = Sampler("box", box=tuple(parse_box(system, b) for b in boxes), grid=grid, seed=seed)
    elif around or plane:
        kind, flag = ("around", "--around steady") if around else ("mode", "--plane mode")
        if radius is None and kind != system.settings.disturbance_kind:
            # the default size is the one of the system's own kind: an isotropic Gaussian of
            # a mode disc's radius moves every state (on the brake it pulls the pads off)
            raise ParameterError(f"{flag} needs --radius on {system.name}: its default disturbance "
                                 f"({system.settings.disturbance:g}, scaled norm) is sized for "
                                 f"{'--plane mode' if around else '--around steady'}")  # fmt: skip
        size = float(system.settings.disturbance) if radius is None else radius
        sampler = Sampler(kind, radius=size, seed=seed)
    else:
        sampler = replace(default_sampler(system, p), seed=seed)
    sampler.validate(system)
    return sampler


def _plain_runner(executor, chunk_size, progress):
    """A runner without a store: each pass through ``run_sweep`` on ``executor``; its
    ``reports`` as a store's."""
    from ..basins.store import PassReport
    from ..ensemble.executor import run_sweep

    reports: list = []

    def run(spec, label):
        tick = None if progress is None else (lambda fraction: progress(label, fraction))
        result, report = run_sweep(spec, executor, chunk_size=chunk_size, progress=tick)
        reports.append(PassReport(label, spec.size, report.chunks, report.computed, report.skipped, report.seconds,
                                  report.steps))  # fmt: skip
        return result

    run.reports = reports
    return run


def _plot(ds, path, system, given, varied, sampler, settings, branches) -> dict:
    """Write the figure. A sweep's fractions with the branches from continuation where
    asked for or, by default, where the system has a Hopf point near the range; a
    ``--grid`` run's images with the unstable cycle at each value shown (unless
    ``--no-branches``). Returns what the JSON says of it (``hopf_value``, ``folds``, the
    seconds continuation took) and ``branches``, the Dataset drawn (None: none)."""
    import time

    from ..basins import branches as B
    from ..plots.basins import fractions_figure, image_figure, image_states, shown
    from ..stability import StabilityProblem, critical_value

    problem = StabilityProblem(system, given.values, **given.options)
    if sampler.grid:
        cycles = None
        if branches is not False:
            values = ds["value"].values[shown(ds.sizes["value"])]
            cycles = B.projected_cycles(problem, None if varied is None else varied[0].name, values, image_states(ds))
        image_figure(ds, path, cycles=cycles)
        return {}
    info: dict = {}
    drawn = None
    if branches is not False and varied is not None:
        name = varied[0].name
        values = ds["value"].values
        low, high = float(values.min()), float(values.max())
        pad = 0.5 * (high - low) or 0.05 * abs(low) or 0.05
        low, high = _within_span(varied[0], low - pad, high + pad)
        onset = critical_value(problem, name, low, high)
        info["hopf_value"] = onset.critical_value if onset.kind == "hopf" else None
        if info["hopf_value"] is not None or branches:
            start = time.perf_counter()
            treatment = given.law.treatment if given.law is not None else "auto"
            drawn = B.branches(problem, name, low, high, coordinate=settings.coordinate, treatment=treatment)
            info["branch_seconds"] = time.perf_counter() - start
            if "special_type" in drawn:
                info["folds"] = [float(v) for t, v in zip(drawn["special_type"].values, drawn["special_value"].values)
                                 if str(t) == "fold"]  # fmt: skip
    fractions_figure(ds, path, branches=drawn)
    return {**info, "branches": drawn}


def _within_span(quantity, low: float, high: float) -> tuple[float, float]:
    """[low, high] clipped to the quantity's span where it has one (a padded range must
    not reach, say, a negative pressure)."""
    if quantity.span is None:
        return low, high
    return max(low, quantity.span[0]), min(high, quantity.span[1])


def _print(info: dict, ds, system) -> None:
    from rich.table import Table

    from .console import console

    console = console()
    name, unit = info.get("quantity", ""), info.get("units", "")
    time_unit = f" [{system.time_unit}]" if system.time_unit else ""
    coordinate = ds.attrs.get("coordinate", "")
    cunit = system.state_unit(coordinate) if coordinate else ""
    console.print(f"basins of {system.name}: {info['samples']} initial states per value ({info['sampler']}); "
                  f"{info['computed']} of {info['chunks']} chunks computed in {info['seconds']:.1f} s")  # fmt: skip
    critical = any("critical_disturbance" in entry for entry in info["basins"])
    rows: list[list[str] | None] = []  # None: a section's end
    for entry in info["basins"]:
        value = "" if entry["value"] is None else f"{entry['value']:.6g}"
        c = entry.get("critical_disturbance")
        first = [value] + ([("undefined" if c is None else f"{c:.4g}")] if critical else [])
        for a in entry["attractors"]:
            row = [str(a["id"]), a["kind"], f"{a['fraction']:.3f}", f"{a['ci'][0]:.3f}-{a['ci'][1]:.3f}",
                   "" if a["period_s"] is None else f"{a['period_s']:.4g}",
                   "" if a["amplitude"] is None else f"{a['amplitude']:.4g}"]  # fmt: skip
            rows.append([first[0], *row, *first[1:]])
            first = [""] * len(first)
        rows.append(None)
    headers = [f"{name} [{unit}]" if unit else (name or "point"), "id", "kind", "fraction", "95 % CI",
               f"period{time_unit}", "amplitude" + (f" [{cunit}]" if cunit else ""),
               *(("critical",) if critical else ())]  # fmt: skip
    table = Table(collapse_padding=True, pad_edge=False)  # every cell whole (at least the widest), headers may wrap
    for j, header in enumerate(headers):
        widest = max((len(row[j]) for row in rows if row is not None), default=0)
        table.add_column(header, justify="left" if header == "kind" else "right", min_width=widest)
    for row in rows:
        if row is None:
            table.add_section()
        else:
            table.add_row(*row)
    console.print(table)
    if info.get("hopf_value") is not None:
        console.print(f"Hopf point of steady sliding at {name} = {info['hopf_value']:.6g} {unit}".rstrip())
    for what in ("store", "plot"):
        if info.get(what):
            console.print(f"{what} written to {info[what]}", soft_wrap=True)  # a path is not wrapped
