"""``brakevib stability``: complex eigenvalue analysis of steady sliding, the critical
value of a parameter (and the nature of the onset), the root locus along one parameter,
stability maps over two parameters."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click
import numpy as np

from ..errors import ParameterError
from ..model import SYSTEM_HELP
from ..results import jsonable
from ..units import split_vary
from .options import steady_sliding_options, system_values


def default_range(problem, name: str) -> str:
    """--range when none is given (user units): the quantity's ``span``, else base / 10 ...
    base * 10 (-1:1 about a base of zero)."""
    span = problem.quantity(name).span
    if span is not None:
        return f"{span[0]!r}:{span[1]!r}"
    base = problem.value(name)
    low, high = sorted((base / 10, base * 10)) if base else (-1.0, 1.0)
    return f"{low!r}:{high!r}"


def _parse_bounds(problem, name: str, text: str, what: str) -> tuple[float, float]:
    parts = text.split(":")
    if len(parts) != 2 or not all(p.strip() for p in parts):
        raise ParameterError(f"{what} {text!r}: expected LOW:HIGH, e.g. 1000:100000")
    low, high = (problem.parse(name, p.strip()) for p in parts)
    if not low < high:
        raise ParameterError(f"{what} {text!r}: LOW must be below HIGH")
    return low, high


def _parse_vary(problem, text: str) -> tuple[str, np.ndarray]:
    name, spec = split_vary(text)
    parts = spec.split(":")
    if len(parts) != 3:
        raise ParameterError(f"--vary {text!r}: expected NAME=LOW:HIGH:N, e.g. pressure=1000:30000:60")
    problem.check_name(name)
    q = problem.quantity(name)
    try:
        count = int(parts[2])
    except ValueError:
        raise ParameterError(f"--vary {text!r}: N = {parts[2]!r} must be a whole number of points") from None
    if count < 2:
        raise ParameterError(f"--vary {text!r}: N = {count} must be at least 2")
    values = q.parse_values(spec, what=f"--vary {name}")
    if not values[0] < values[-1]:
        raise ParameterError(f"--vary {name} {spec!r}: LOW must be below HIGH")
    return name, values


@click.command()
@steady_sliding_options
@click.option("--critical", "critical", default=None, metavar="NAME",
              help="find the critical value of this parameter (any quantity of the system: the brake's pressure, "
                   "speed, any symbol, pad_stiffness, disc_stiffness) where steady sliding loses stability")  # fmt: skip
@click.option("--range", "range_", default=None, metavar="LOW:HIGH",
              help="search range for --critical, in its unit (the brake's N, km/h, SI) [default: the quantity's "
                   "span (brake pressure 1000:100000, speed 1:100), else base/10:base*10]")  # fmt: skip
@click.option("--nature", is_flag=True, help="with --critical: decide by simulations whether the onset is "
              "supercritical or subcritical")  # fmt: skip
@click.option("--offset", default=0.05, show_default=True, type=float,
              help="with --nature: simulate at critical * (1 -+ offset)")
@click.option("--max-duration", default=30.0, show_default=True, type=float,
              help="with --nature: longest simulated time of one run, in the system's time unit (s)")
@click.option("--vary", multiple=True, metavar="NAME=LOW:HIGH:N",
              help="one: the root locus (every mode's frequency and growth rate) along it, e.g. "
                   "--vary pressure=1000:30000:200; two: a map, e.g. --vary pressure=1000:30000:60 "
                   "--vary speed=0:100:51, the boundary traced along the first")  # fmt: skip
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None,
              help="write the modes, locus or map as NetCDF (.nc)")
@click.option("--plot", type=click.Path(path_type=Path), default=None,
              help="with --vary: locus or contour figure (.png)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object on stdout")
def stability(pressure, speed, preset, sets, config, system_name, friction_law, friction_model, eps, delta, formulation,
              critical, range_, nature, offset, max_duration, vary, output, plot, as_json) -> None:  # fmt: skip
    """Linear stability of steady sliding (complex eigenvalue analysis).

    By default: the modes at the operating point. With --critical: where a parameter
    makes steady sliding unstable. With one --vary: the root locus (frequency and growth
    rate of every mode along it). With two --vary: a stability map.
    """
    from ..model import get_system
    from ..stability import StabilityProblem
    from .writable import check_writable

    check_writable(output=output, plot=plot)

    if output is not None:
        from ..results import output_format

        output_format(output, (".nc",))
    given = system_values(get_system(system_name), pressure=pressure, speed=speed, preset=preset, sets=sets,
                          config=config, friction_law=friction_law, friction_model=friction_model, eps=eps,
                          delta=delta, formulation=formulation)  # fmt: skip
    if nature and given.event_driven:
        raise ParameterError("--nature with --friction-model event: its simulations run fixed-step RK4; use "
                             "--friction-model auto (fixed-step RK4 with stick-slip switches) or sgn (steady sliding "
                             "and its modes are the same as with event)")
    problem = StabilityProblem(given.system, given.values, **given.options)
    if critical is not None and vary:
        raise ParameterError("--critical and --vary: choose one (a critical value, a locus or a map)")
    if range_ is not None and critical is None:
        raise ParameterError("--range needs --critical NAME")
    if nature and critical is None:
        raise ParameterError("--nature needs --critical NAME")
    if plot is not None and not vary:
        raise ParameterError("--plot needs a locus or a map: give one or two --vary NAME=LOW:HIGH:N")
    if len(vary) == 1:
        _locus(problem, given, vary[0], output, plot, as_json)
    elif vary:
        _map(problem, given, vary, output, plot, as_json)
    elif critical is not None:
        _critical(problem, critical, range_, nature, offset, max_duration, as_json)
    else:
        _modes(problem, given, output, as_json)


def _operating_point(problem) -> dict:
    """Every parameter in its user unit (:meth:`StabilityProblem.describe`) and the units."""
    return {**problem.describe(), "units": problem.units()}


def _units(problem) -> dict:
    """The units of the rates and frequencies in a JSON result (the system's)."""
    return {"rate_unit": problem.system.rate_unit, "frequency_unit": problem.system.frequency_unit}


def _in(unit: str) -> str:
    return f" {unit}" if unit else ""


def _headline(problem, given, without: tuple[str, ...] = ()) -> str:
    """The system and the parameters set at the command line (and its sliding speed), for
    titles: ``brake: pressure = 4000 N, speed = 40 km/h, cubic-sgn friction``."""
    names = list(given.given)
    if problem.system.sliding_speed and problem.system.sliding_speed not in names:
        names.append(problem.system.sliding_speed)
    parts = []
    for name in names:
        if name not in without and name in problem.names:
            unit = problem.unit(name)
            parts.append(f"{name} = {problem.value(name):g}{' ' + unit if unit else ''}")
    if given.law is not None:
        parts.append(f"{given.law.kind} friction")
    return problem.system.name + (": " + ", ".join(parts) if parts else "")


def _modes(problem, given, output, as_json) -> None:
    from ..results import save

    analysis = problem.modes()
    system = problem.system
    result = {**analysis.to_dict(), **_units(problem), "operating_point": _operating_point(problem),
              "steady_state": dict(zip(system.state_names, map(float, analysis.state)))}  # fmt: skip
    if output is not None:
        attrs = {**problem.describe(), "system": system.spec, "parameter_units": problem.units()}
        save(analysis.to_dataset(attrs, rate_unit=system.rate_unit, frequency_unit=system.frequency_unit), output)
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
        return
    from rich.table import Table
    from rich.text import Text

    from .console import console, red

    rate, freq = system.rate_unit, system.frequency_unit
    table = Table(title=f"modes of steady sliding, {_headline(problem, given)}")
    for col in (f"frequency [{freq}]" if freq else "frequency", f"growth rate [{rate}]" if rate else "growth rate",
                "damping ratio", "state", "main participation"):  # fmt: skip
        table.add_column(col, justify="left" if col in ("state", "main participation") else "right")
    for mode in analysis.modes:
        shares = ", ".join(f"{c} {s:.2f}" for c, s in mode.dominant(3) if s >= 0.01)
        table.add_row(f"{mode.frequency_hz:.2f}", f"{mode.growth_rate:.4g}", f"{mode.damping_ratio:.4g}",
                      red("unstable") if mode.unstable else "stable", shares)  # fmt: skip
    console = console()
    console.print(table)
    verdict = "stable" if analysis.stable else red(f"unstable ({len(analysis.unstable_modes)} mode(s))")
    longs = dict(zip(system.state_names, system.state_long_names))
    console.print("coordinates: " + ", ".join(f"{c} {longs.get(c, c)}" for c in analysis.coordinates if longs.get(c, c) != c))
    console.print(Text.assemble("steady sliding is ", verdict,
                                f"; largest real part {analysis.max_real:.4g}{_in(rate)} at "
                                f"{analysis.least_stable.frequency_hz:.2f}{_in(freq)}"))  # fmt: skip
    if output is not None:
        console.print(f"modes written to {output}")


def _critical(problem, name, range_, nature, offset, max_duration, as_json) -> None:
    from ..stability import critical_value, onset_nature

    problem.check_name(name)
    if range_ is None:
        range_ = default_range(problem, name)
    low, high = _parse_bounds(problem, name, range_, "--range")
    onset = critical_value(problem, name, low, high)
    result = {**onset.to_dict(), **_units(problem), "operating_point": _operating_point(problem)}
    time_unit = problem.system.time_unit
    if nature and onset.critical_value is not None:
        if not (math.isfinite(max_duration) and max_duration > 0):
            raise ParameterError(f"--max-duration {max_duration!r}: must be a positive time{_in(time_unit)}")
        result["nature"] = onset_nature(problem, onset, offset=offset, max_duration=max_duration).to_dict()
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
        return
    from .console import console

    console = console()
    unit, freq = _in(onset.unit), _in(problem.system.frequency_unit)
    if onset.critical_value is None:
        state = "stable" if onset.stable_throughout else "unstable"
        console.print(f"no loss of stability for {name} in {low:g}:{high:g}{unit}: "
                      f"steady sliding is {state} throughout")
        return
    console.print(f"critical {name} = {onset.critical_value:.6g}{unit} ({onset.kind}, unstable {onset.unstable_side}), "
                  f"mode at {onset.frequency_hz:.2f}{freq}")  # fmt: skip
    for extra in onset.crossings[1:]:
        console.print(f"  further crossing at {name} = {extra.value:.6g}{unit} ({extra.frequency_hz:.2f}{freq})")
    if "nature" in result:
        verdict = result["nature"]
        console.print(f"nature: {verdict['nature']} ({verdict['reason']})")
        sticks = {True: ", with stick phases", False: ", sliding throughout", None: ""}[verdict["cycle_sticks"]]
        console.print(f"self-excited cycle at {name} = {verdict['cycle_value']:.6g}{unit}: {verdict['response']} "
                      f"amplitude {verdict['cycle_amplitude']:.3g}{sticks}")  # fmt: skip
        for run in verdict["runs"]:
            console.print(f"  {run['side']:>8} side, {run['start']:>4} start, {name} = {run['value']:.6g}: "
                          f"{verdict['response']} amplitude {run['initial_amplitude']:.3g} -> "
                          f"{run['final_amplitude']:.3g} "
                          f"in {run['duration']:.3g}{_in(time_unit)}")  # fmt: skip


def _locus(problem, given, vary, output, plot, as_json) -> None:
    from ..results import save
    from ..stability import locus_crossings, root_locus

    name, values = _parse_vary(problem, vary)
    ds = root_locus(problem, name, values)
    if output is not None:
        save(ds, output)
    if plot is not None:
        from ..plots.stability import root_locus_figure

        root_locus_figure(ds, plot, title=f"root locus along {name}, {_headline(problem, given, without=(name,))}")
    crossings = locus_crossings(ds)
    unit = problem.unit(name)
    if as_json:
        frequency, growth, damping = (ds[v].values for v in ("frequency", "growth_rate", "damping_ratio"))
        locus = [{"value": float(x), "modes": [{"frequency_hz": float(f), "real": float(g), "damping_ratio": float(d)}
                                               for f, g, d in zip(frequency[i], growth[i], damping[i])]}
                 for i, x in enumerate(values)]  # fmt: skip
        result = {"parameter": name, "unit": unit, **_units(problem), "operating_point": _operating_point(problem),
                  "locus": locus, "crossings": crossings, "output": None if output is None else str(output),
                  "plot": None if plot is None else str(plot)}  # fmt: skip
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
        return
    from .console import console

    console = console()
    suffix, freq = _in(unit), _in(problem.system.frequency_unit)
    console.print(f"root locus of {ds.sizes['mode']} modes along {name} = {values[0]:g}:{values[-1]:g}{suffix} "
                  f"({values.size} values), {_headline(problem, given, without=(name,))}")  # fmt: skip
    if not crossings:
        state = "unstable" if ds["max_real"].values[0] > 0 else "stable"
        console.print(f"no zero crossing of the largest real part: steady sliding is {state} throughout")
    for crossing in crossings:
        console.print(f"largest real part crosses zero at {name} = {crossing['value']:.8g}{suffix} "
                      f"({crossing['direction']}), mode at {crossing['frequency_hz']:.2f}{freq}")  # fmt: skip
    for label, path in (("locus", output), ("figure", plot)):
        if path is not None:
            console.print(f"{label} written to {path}")


def _map(problem, given, vary, output, plot, as_json) -> None:
    from ..results import save
    from ..stability import stability_map

    if len(vary) != 2:
        raise ParameterError(f"--vary: give one (a root locus) or two (a map), got {len(vary)}")
    first, second = (_parse_vary(problem, v) for v in vary)
    ds = stability_map(problem, first, second)
    if output is not None:
        save(ds, output)
    name1, name2 = first[0], second[0]
    if plot is not None:
        from ..plots.stability import stability_map_figure

        stability_map_figure(ds, plot, title=f"steady sliding, {_headline(problem, given, without=(name1, name2))}")
    boundary = {f"{b:g}": [float(x) for x in row if np.isfinite(x)]
                for b, row in zip(ds[name2].values, ds["boundary"].values)}  # fmt: skip
    result = {
        "parameters": [name1, name2],
        "units": [problem.unit(name1), problem.unit(name2)],
        **_units(problem),
        "shape": [int(ds.sizes[name2]), int(ds.sizes[name1])],
        "unstable_fraction": float(ds["unstable"].mean()),
        "max_real": float(ds["max_real"].max()),
        "boundary": boundary,
        "output": None if output is None else str(output),
        "plot": None if plot is None else str(plot),
    }
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
        return
    from rich.table import Table

    from .console import console
    unit1 = f" [{problem.unit(name1)}]" if problem.unit(name1) else ""
    unit2 = f" [{problem.unit(name2)}]" if problem.unit(name2) else ""
    freq = problem.system.frequency_unit
    table = Table(title=f"stability boundary: critical {name1} for each {name2}")
    table.add_column(f"{name2}{unit2}", justify="right")
    table.add_column(f"critical {name1}{unit1}", justify="right")
    table.add_column(f"frequency [{freq}]" if freq else "frequency", justify="right")
    for b, row, f in zip(ds[name2].values, ds["boundary"].values, ds["boundary_frequency"].values):
        keep = np.isfinite(row)
        table.add_row(f"{b:g}", ", ".join(f"{x:.6g}" for x in row[keep]) or "none in range",
                      ", ".join(f"{v:.2f}" for v in f[keep]) or "-")  # fmt: skip
    console = console()
    console.print(table)
    console.print(f"unstable on {100 * result['unstable_fraction']:.1f} % of the grid; largest real part "
                  f"{result['max_real']:.4g}{_in(problem.system.rate_unit)}")  # fmt: skip
    for label, path in (("map", output), ("figure", plot)):
        if path is not None:
            console.print(f"{label} written to {path}")
