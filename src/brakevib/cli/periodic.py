"""``brakevib periodic-orbit`` and ``brakevib continuation``: one limit cycle by shooting
(from a simulation or from the Hopf mode) with its Floquet multipliers, and a branch of
cycles continued in one parameter from a Hopf point, drawn with steady sliding over the
brute-force orbit diagram."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import click
import numpy as np

from ..errors import ParameterError
from ..results import jsonable
from ..model import SYSTEM_HELP
from .options import brake_options, formulation_option, friction_options, system_options, system_values
from .progress import progress_bar

def periodic_options(command):
    """The system and its parameters, shared by both commands (after ``brake_options``)."""
    system = system_options(help=SYSTEM_HELP + "; --set NAME=VALUE sets its parameters")
    options = [
        formulation_option,
        click.option("--coordinate", default=None,
                     help="state whose amplitude is reported [default: the system's sampled coordinate: x2 brake, "
                          "q belt, x hopf]"),
        click.option("--json", "as_json", is_flag=True, help="print one JSON object on stdout"),
    ]  # fmt: skip
    for option in reversed(options):
        command = option(command)
    return system(friction_options(command))


@dataclass
class Setup:
    """A parsed system: its stability problem, flow, starting state and reporting names."""

    problem: object
    flow: object
    z0: np.ndarray
    coordinate: str
    event: bool
    label: str
    treatment: str = ""
    given: object = None


def _setup(system_name, pressure, speed, preset, sets, config, friction_law, friction_model, eps, delta,
           formulation, coordinate) -> Setup:  # fmt: skip
    """Any system by its descriptor: parameters from the shared options, the flow (event-driven
    for the auto and event treatments of a system with contacts; a branch from a Hopf
    point takes the sliding flow itself), a start off steady sliding (its last far start: the brake's disc kicked to
    stick; else its default initial state)."""
    from ..model import get_system
    from ..model.friction import DEFAULT_TREATMENT
    from ..simulation import integration_of
    from ..periodic import EventFlow, SmoothFlow
    from ..stability import StabilityProblem
    from .stability import _headline

    system = get_system(system_name)
    given = system_values(system, pressure=pressure, speed=speed, preset=preset, sets=sets, config=config,
                          friction_law=friction_law, friction_model=friction_model, eps=eps, delta=delta,
                          formulation=formulation)  # fmt: skip
    problem = StabilityProblem(system, given.values, **given.options)
    if given.event_driven and system.contacts is None:
        raise ParameterError(f"--friction-model event: system {system.name!r} has no friction contacts")
    how = integration_of(system, problem.vector(), given.law)
    if how.note:
        click.echo(f"brakevib: note: {how.note}", err=True)
    event = how.event_driven or how.switching  # auto shoots stick-slip cycles event-driven
    if event:
        flow = EventFlow(system.contacts, rtol=1e-10, atol=1e-13)
    elif system.contacts is not None:  # a trial orbit past grazing meets the jump of sgn friction: give it up early
        flow = SmoothFlow(system, max_evaluations=60_000)
    else:
        flow = SmoothFlow(system)
    if system.far_states is not None:  # from rest a load step may dominate; start beside steady sliding instead
        p = problem.vector()
        z0 = problem.far_states(p, problem.equilibrium(p))[-1]
    else:
        z0 = np.array(system.settings.initial, dtype=float)
    coordinate = coordinate or system.settings.coordinate
    if coordinate not in system.state_names:
        raise ParameterError(f"unknown coordinate {coordinate!r} of {system.name!r}; states: "
                             f"{', '.join(system.state_names)}")  # fmt: skip
    treatment = given.law.treatment if given.law is not None else (DEFAULT_TREATMENT if system.contacts is not None
                                                                   else "")  # fmt: skip
    if system.contacts is not None and treatment == "auto" and how.note:  # the note above: sgn as written
        treatment = "sgn"
    return Setup(problem, flow, z0, coordinate, event, _headline(problem, given), treatment, given)


def _fixed_label(s: Setup, vary: str) -> str:
    """The title of a diagram along ``vary``: the label without the varied value."""
    from .stability import _headline

    return f"{_headline(s.problem, s.given, without=(vary,))} ({vary} varied)"


def _time(text: str | None, name: str, default: float, unit: str) -> float:
    from ..units import to_si

    value = default if text is None else to_si(text, name=name, si_unit=unit)
    if not (math.isfinite(value) and value >= 0):
        raise ParameterError(f"--{name} {text!r}: must be a non-negative time")
    return value


@click.command("periodic-orbit")
@brake_options
@periodic_options
@click.option("--guess", default=None,
              help="simulation (run, then the first return to a section) or mode (the least stable mode of "
                   "steady sliding, the Hopf mode near an onset) [default: simulation, mode near a Hopf "
                   "point]")  # fmt: skip
@click.option("--amplitude", default=None, type=float,
              help="the Hopf-mode guess's amplitude in the coordinate (implies --guess mode) [default: the Hopf "
                   "normal form's, else the system's (brake 1e-3 m, belt and hopf 0.1)]")
@click.option("--transient", default=None, help="with --guess simulation: time run first, in the system's time "
              "unit [default: the system's transient, brake 0.5 s, belt and hopf 200]")  # fmt: skip
@click.option("--window", default=None, help="with --guess simulation: time searched for the return "
              "[default: the system's window, brake 0.05 s, belt and hopf 60]")  # fmt: skip
def periodic_orbit(pressure, speed, preset, sets, config, system_name, friction_law, friction_model, eps, delta,
                   formulation, coordinate, as_json, guess, amplitude, transient, window) -> None:  # fmt: skip
    """One periodic orbit by shooting: period, amplitude, Floquet multipliers, stability."""
    from ..periodic.shooting import CycleNotFound, find_cycle

    s = _setup(system_name, pressure, speed, preset, sets, config, friction_law, friction_model, eps, delta,
               formulation, coordinate)  # fmt: skip
    if guess not in (None, "simulation", "mode"):
        raise ParameterError(f"--guess {guess!r}: known simulation, mode")
    if amplitude is not None:
        if guess == "simulation":
            raise ParameterError("--amplitude applies to --guess mode")
        guess = "mode"
    system = s.problem.system
    settings = system.settings
    first = _time(transient, "transient", settings.transient, system.time_unit)
    try:
        orbit, guess = find_cycle(s.flow, s.problem, s.z0, guess=guess, amplitude=amplitude,
                                  probe=settings.amplitude, transient=first,
                                  window=_time(window, "window", settings.window, system.time_unit),
                                  coordinate=s.coordinate,
                                  notify=lambda text: click.echo(f"brakevib: {text}", err=True))  # fmt: skip
    except CycleNotFound as exc:
        tried = exc.suggestion
        unit = s.problem.system.state_units[s.problem.system.state_names.index(s.coordinate)]
        options = []
        if "friction_model" in tried:
            options.append(f"--friction-model {tried['friction_model']}")
        if "transient" in tried:
            options.append(f"--transient {tried['transient']:g}")
        if "amplitude" in tried:
            options.append(f"--guess mode --amplitude {tried['amplitude']:.3g} ({unit + ' ' if unit else ''}of "
                           f"{s.coordinate})")  # fmt: skip
        raise CycleNotFound(f"{exc}: try {' or '.join(options)}", tried) from None
    result = {**orbit.to_dict(s.coordinate), "guess": guess, "frequency_hz": 1.0 / orbit.period,
              "frequency_unit": s.problem.system.frequency_unit}
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
        return
    from rich.text import Text

    from .console import console, red

    console = console()
    unit = s.problem.system.state_units[s.problem.system.state_names.index(s.coordinate)]
    time, freq = (f" {u}" if u else "" for u in (system.time_unit, system.frequency_unit))
    console.print(f"periodic orbit of the {s.label} ({orbit.flow} flow, {orbit.iterations} Newton iterations)")
    console.print(f"period {orbit.period:.10g}{time} ({1 / orbit.period:.6g}{freq}), amplitude of {s.coordinate} "
                  f"{result['amplitude']:.6g} {unit}, {orbit.transitions} stick/slip transitions per period")  # fmt: skip
    mults = ", ".join(f"{m.real:.6g}{m.imag:+.3g}i" if abs(m.imag) > 1e-12 else f"{m.real:.6g}"
                      for m in orbit.multipliers)  # fmt: skip
    console.print(f"Floquet multipliers: {mults}")
    console.print(Text.assemble("the cycle is ", "stable" if orbit.stable else red("unstable"),
                                f" (trivial multiplier 1 to {result['trivial_multiplier_error']:.1e})"))  # fmt: skip


@click.command()
@brake_options
@periodic_options
@click.option("--from-hopf", "from_hopf", is_flag=True, required=True,
              help="start at the Hopf point of steady sliding along --vary (the only start so far)")
@click.option("--vary", required=True, metavar="NAME", help="continuation parameter: any quantity of the system "
              "(the brake's pressure in N, speed in km/h, any symbol; the belt's belt_speed, c, N...)")  # fmt: skip
@click.option("--range", "range_", default=None, metavar="LOW:HIGH",
              help="where to look for the Hopf point and keep the branch [default: the quantity's span (brake "
                   "pressure 1000:100000 N, speed 1:100 km/h, hopf mu -1:1), else base/10:base*10]")  # fmt: skip
@click.option("--max-points", default=60, show_default=True, type=int, help="most points on the branch")
@click.option("--step", default=0.05, show_default=True, type=float, help="first step (scaled arclength)")
@click.option("--samples", default=11, show_default=True, type=int,
              help="brute-force orbit diagram values for --plot (a system with friction contacts: each from a "
                   "stick; others swept up and down; 0: none)")
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None, help="write the branch as NetCDF (.nc)")
@click.option("--plot", type=click.Path(path_type=Path), default=None, help="write the bifurcation diagram (.png)")
@click.option("--through-grazing/--stop-at-grazing", "through_grazing", default=True, show_default=True,
              help="where the smooth cycle grazes (any friction treatment but tanh), go on along the stick-slip "
                   "branch with the event-driven flow (saltation monodromy), or stop there")  # fmt: skip
def continuation(pressure, speed, preset, sets, config, system_name, friction_law, friction_model, eps, delta,
                 formulation, coordinate, as_json, from_hopf, vary, range_, max_points, step, samples, output,
                 plot, through_grazing) -> None:  # fmt: skip
    """Continue the branch of cycles born at a Hopf point: amplitude, period and stability
    against one parameter, with folds, period doublings and torus points, and (friction
    with its jump at vr = 0: every treatment but tanh) on through grazing along the
    stick-slip branch."""
    from ..periodic.continuation import continuation_settings, cycle_flows
    from ..periodic import continue_from_hopf, family_of, steady_branch
    from ..results import save
    from ..stability import critical_value
    from .stability import _parse_bounds, default_range
    from .writable import check_writable

    check_writable(output=output, plot=plot)

    if output is not None:
        from ..results import output_format

        output_format(output, (".nc",))
    s = _setup(system_name, pressure, speed, preset, sets, config, friction_law, friction_model, eps, delta,
               formulation, coordinate)  # fmt: skip
    problem = s.problem
    problem.check_name(vary)
    if range_ is None:
        range_ = default_range(problem, vary)
    low, high = _parse_bounds(problem, vary, range_, "--range")
    onset = critical_value(problem, vary, low, high)
    if onset.critical_value is None or onset.kind != "hopf":
        state = "stable" if onset.stable_throughout else "unstable"
        raise ParameterError(f"no Hopf point of steady sliding for {vary} in {low:g}:{high:g} "
                             f"{problem.unit(vary)} (steady sliding is {state} throughout): nothing to continue")
    settings = continuation_settings(onset.critical_value, low, high, max_points, step)
    # a law with a jump at vr = 0 (every treatment but tanh): the smooth cycles with every contact held sliding,
    # which go on past grazing as virtual cycles, so that the sliding margin's zero can be located; then the
    # stick-slip ones event-driven
    smooth, event_flow = cycle_flows(problem, s.treatment)
    family = family_of(problem, vary, flow=smooth, coordinate=s.coordinate)
    with progress_bar(f"continuation in {vary}", enabled=not as_json) as progress:
        branch = continue_from_hopf(problem, vary, onset.critical_value, family=family, settings=settings,
                                    progress=progress)  # fmt: skip
    if through_grazing and branch.stopped == "grazing" and event_flow is not None:
        from ..periodic import continue_through_grazing

        with progress_bar("stick-slip branch", enabled=not as_json) as progress:
            branch = continue_through_grazing(branch, event_flow, settings=settings, progress=progress)
    ds = branch.to_dataset()
    values = ds[vary].values
    lo_v, hi_v = (min(values.min(), onset.critical_value), max(values.max(), onset.critical_value))
    pad = 0.25 * (hi_v - lo_v) or 0.01 * abs(onset.critical_value) or 1.0
    grid = np.linspace(max(low, lo_v - pad), min(high, hi_v + pad), 41)
    steady = steady_branch(problem, vary, grid, coordinate=s.coordinate)
    ds = ds.merge(steady)
    if output is not None:
        save(ds, output)
    if plot is not None:
        from ..plots.periodic import branch_figure

        brute = None
        if samples > 0:
            with progress_bar("orbit diagram", enabled=not as_json) as progress:
                brute = _brute_force(s, problem, vary, np.linspace(grid[0], grid[-1], samples), branch, progress)
        branch_figure(ds, plot, steady=steady, samples=brute, title=_fixed_label(s, vary))
    result = {**branch.to_dict(), "hopf": onset.to_dict(), "output": None if output is None else str(output),
              "plot": None if plot is None else str(plot)}  # fmt: skip
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
        return
    _print_branch(branch, result, vary, problem.unit(vary), s.label, problem.system.time_unit)


def _brute_force(s: Setup, problem, vary: str, values: np.ndarray, branch, progress):
    """The orbit diagram (maxima of the coordinate) over ``values``, a few hundred periods
    of the cycle at every value: a system with friction contacts from a stick at every
    value (its first far start where a contact sticks: the brake's disc kicked to -v, the
    belt's mass kicked past the belt; stick-slip wherever it attracts; carrying a
    near-critical steady state up would take far longer to leave it), at its own step;
    other systems swept up and down from beside steady sliding, 200 steps a period."""
    from ..dynamics.orbit import OrbitSettings, Section, orbit_diagram

    system = problem.system
    period = branch.points[-1].orbit.period if branch.points else 1.0
    q = problem.quantity(vary)
    p = problem.vector()
    coords = dict(label=vary, coordinate_values=values, units=q.display_unit, long_name=q.long_name or vary)
    si = [q.to_si(v) for v in values]

    def stick(p):
        starts = problem.far_states(p, problem.equilibrium(p))
        return next((z for z in starts if problem.sticking(z[None, :], p)), None)

    if system.contacts is not None and stick(p) is not None:
        settings = OrbitSettings(dt=system.settings.dt, duration=60 * period, transient=400 * period,
                                 section=Section(s.coordinate))  # fmt: skip
        record = {}
        if s.treatment == "auto":  # stick-slip on the fixed step, each value one lane of the switching engine
            from ..ensemble.orbits import SwitchingRecord

            record = {"record": SwitchingRecord()}
        return orbit_diagram(system, p, q.fields, si, settings, z0=stick, sweep="fresh", workers=1, progress=progress,
                             **coords, **record)  # fmt: skip
    settings = OrbitSettings(dt=period / 200, duration=20 * period, transient=300 * period, section=Section(s.coordinate))
    z0 = problem.equilibrium(p) + 1e-2 * np.eye(system.dimension)[1 % system.dimension]
    return orbit_diagram(system, p, q.fields, si, settings, z0=z0, sweep="up-down", progress=progress, **coords)


def _print_branch(branch, result, vary, unit, label, time_unit) -> None:
    from rich.table import Table

    from .console import console, red

    u = f" [{unit}]" if unit else ""
    table = Table(title=f"cycles of the {label} along {vary} ({branch.info.get('nature', '')} Hopf point at "
                        f"{branch.info.get('hopf_value', math.nan):.6g} {unit})")  # fmt: skip
    from ..periodic.floquet import split_trivial

    for col in (f"{vary}{u}", "kind", f"period [{time_unit}]" if time_unit else "period", f"amplitude of {result['coordinate']}", "stable",
                "largest nontrivial |multiplier|"):
        table.add_column(col, justify="right")
    points = result["branch"]
    every = max(1, len(points) // 20)
    for pt in points[::every] + ([points[-1]] if (len(points) - 1) % every else []):
        _, others = split_trivial(np.array([complex(*m) for m in pt["multipliers"]]))
        table.add_row(f"{pt['value']:.6g}", pt["kind"], f"{pt['period_s']:.6g}", f"{pt['amplitude']:.4g}",
                      "yes" if pt["stable"] else red("no"), f"{np.max(np.abs(others), initial=0):.6g}")
    console = console()
    console.print(table)
    for sp in result["special_points"]:
        console.print(f"{sp['type']} at {vary} = {sp['value']:.6g}{' ' + unit if unit else ''}"
                      + (f": {sp['note']}" if sp.get("note") else ""))  # fmt: skip
    console.print(f"the branch stopped: {branch.stopped}")
    for what in ("output", "plot"):
        if result[what]:
            console.print(f"{what} written to {result[what]}")
