"""``brakevib simulate``: one run of any system, its summary, NetCDF and figures; a braking
stop (``--deceleration``, ``--speed-profile``) of a system whose sliding speed falls."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click

from ..errors import ParameterError
from ..model import DEFAULT_SYSTEM, SYSTEM_HELP
from ..results import jsonable
from ..units import to_si
from .dynamics_options import integrator_option
from .options import (brake_options, formulation_option, friction_options, load_config, parse_assignments,
                      system_options)  # fmt: skip
from .progress import progress_bar

def _pick(cli_value, config: dict, key: str, default):
    return cli_value if cli_value is not None else config.get(key, default)


@click.command()
@brake_options
@system_options("system", default=None, help=SYSTEM_HELP + f" [default: {DEFAULT_SYSTEM}]")
@click.option("--duration", "-t", default=None,
              help="simulated time, in the system's time unit (s for the brake and the belt) unless a unit is given "
                   "[default: per system: brake 0.5 s, belt 300 s]")
@click.option("--dt", default=None,
              help="RK4 step, in the system's time unit unless a unit is given [default: per system: brake 1e-5 s, "
                   "belt 1e-3 s]")
@click.option("--sample-rate", default=None,
              help="output sample rate, per time unit (Hz for the brake and the belt) [default: per system: brake "
                   "20000 Hz, belt 100 Hz, otherwise every step]")
@friction_options
@click.option("--deceleration", default=None,
              help="braking stop (a system with a deceleration parameter: the brake, a model file): the sliding "
                   "speed falls from --speed to rest at this rate; m/s^2 unless a unit is given")
@click.option("--speed-profile", type=click.Path(path_type=Path), default=None,
              help="braking stop along a given disc speed (as --deceleration): CSV with a header 't [s], v [km/h]' "
                   "(or v [m/s]) and one knot per row, piecewise linear between them; its speed at t = 0 is the "
                   "run's (not with --speed or --deceleration)")
@click.option("--rtol", default=None, help="relative tolerance of the adaptive integrators (event, dop853) "
              "[default: 1e-10]")
@formulation_option
@click.option("--initial", default=None,
              help="initial state: rest (the zero state), steady (the steady state) or a comma list of states "
                   "[default: per system: the brake and the belt at rest]")
@click.option("--perturb", multiple=True, metavar="STATE=VALUE", help="add to the initial state, SI: dx1=0.01")
@click.option("--method", default=None, help="rk4 (default, fixed step) or dop853 (adaptive reference of the "
              "right-hand side as written: sgn for auto); not with event")
@integrator_option
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None,
              help="write the run, streamed as it runs, by suffix: NetCDF (.nc), Zarr store (.zarr) or CSV (.csv)")
@click.option("--plot", type=click.Path(path_type=Path), default=None,
              help="write a figure: time response, spectrum, phase plane of two summarised states (.png)")
@click.option("--spectrogram", type=click.Path(path_type=Path), default=None,
              help="write a time-frequency figure of the run (.png), e.g. of a braking stop")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object with the run's summary on stdout")
def simulate(pressure, speed, preset, sets, config, system, duration, dt, sample_rate, friction_law, friction_model,
             eps, delta, deceleration, speed_profile, rtol, formulation, initial, perturb, method, output,
             plot, spectrogram, as_json, integrator) -> None:  # fmt: skip
    """Simulate a system once (the disc brake by default) and summarise the response."""
    from ..model import get_system
    from ..results import output_format
    from ..simulation import run_attrs, visited_states
    from ..integrate.choice import choose_integrator
    from .dynamics_options import check_integrator_choice, initial_state, system_parameters
    from .writable import check_writable

    if output is not None:
        output_format(output)
    check_writable(output=output, plot=plot, spectrogram=spectrogram)
    cfg = load_config(config)
    system = get_system(_pick(system, cfg, "system", DEFAULT_SYSTEM))
    settings = system.settings
    unit = system.time_unit
    given_rate = _pick(sample_rate, cfg, "sample_rate", None)
    common = dict(
        duration=to_si(_pick(duration, cfg, "duration", settings.span), name="duration", si_unit=unit),
        dt=to_si(_pick(dt, cfg, "dt", settings.dt), name="dt", si_unit=unit),
        sample_rate=settings.sample_rate if given_rate is None else to_si(given_rate, name="sample_rate",
                                                                           si_unit=system.frequency_unit),
        method=_pick(method, cfg, "method", "rk4"),
        rtol=to_si(_pick(rtol, cfg, "rtol", 1e-10), name="rtol", si_unit=""),
    )  # fmt: skip
    if not 0 < common["rtol"] < 1:
        raise ParameterError(f"rtol = {common['rtol']!r}: must lie between 0 and 1")
    perturbation = {k: to_si(v, name=k, si_unit="") for k, v in parse_assignments(perturb, "--perturb").items()}
    perturbation = {**{k: float(v) for k, v in cfg.get("perturb", {}).items()}, **perturbation}
    stop = _braking_stop(system, _pick(deceleration, cfg, "deceleration", None),
                         _pick(speed_profile, cfg, "speed_profile", None), _pick(speed, cfg, "speed", None))
    choices = dict(pressure=pressure, speed=speed, preset=preset, sets=sets, cfg=cfg, friction_law=friction_law,
                   friction_model=friction_model, eps=eps, delta=delta, formulation=formulation)  # fmt: skip
    p, law, form = system_parameters(system, **choices, **stop)
    if law is not None and law.event_driven and _pick(method, cfg, "method", None) is not None:
        raise ParameterError("--method with --friction-model event: the event-driven integrator chooses its own "
                             "steps (set --rtol); leave --method out")
    if form is None and system.formulations:
        form = system.formulations[0]
    # a braking stop starts where it would slide steadily at its starting speed: the steady
    # state and the step check are those of that start
    start = system_parameters(system, **choices, **_start_of(stop))[0] if stop else p
    z0, init = initial_state(system, start, _pick(initial, cfg, "initial", None), perturbation)
    attrs = {**run_attrs(system, p, law, form), "initial_state": init, "perturbation": json.dumps(perturbation)}
    if "deceleration" in stop:
        attrs["deceleration"] = stop["deceleration"]
    states = visited_states(system, start, z0)
    files = {"output": output, "spectrogram": spectrogram}
    how = _integration(system, p, law, common["method"])
    if not (how.event_driven or how.switching) and _pick(method, cfg, "method", None) is None:
        chosen = choose_integrator(system, start, states, common["dt"], integrator,
                                   rtol=None if _pick(rtol, cfg, "rtol", None) is None else common["rtol"])  # fmt: skip
        if chosen.adaptive:
            common.update(method="adaptive", rtol=chosen.rtol)
            if chosen.note:
                click.echo(chosen.note, err=True)
    else:
        check_integrator_choice(integrator, how, law, None if how.event_driven or how.switching else
                                f"--method {common['method']} chooses its own steps")  # fmt: skip
    with progress_bar("simulating", enabled=not as_json) as progress:
        ds, result = _run(system, p, z0, attrs, states, common, how, progress, files)
    if plot is not None:
        from ..plots.run import run_figure

        run_figure(ds, plot, coordinates=_panels(system))
    if spectrogram is not None:
        from ..plots.stickslip import spectrogram_figure

        spectrogram_figure(ds, spectrogram, settings.coordinate)
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
    else:
        _print_summary(system, result, output, plot, spectrogram)


def _panels(system) -> tuple[str, str]:
    """The two states a run's figure shows: the first two summarised states with a
    velocity ``d<name>`` among the states (the brake's pad x1 and disc x2)."""
    names = [n for n in (system.settings.summarised or system.state_names)]
    with_velocity = [n for n in names if "d" + n in system.state_names] or names
    if len(with_velocity) < 2:
        with_velocity = (with_velocity + list(system.state_names))[:2]
    return tuple(with_velocity[:2])


def _braking_stop(system, deceleration, speed_profile, speed) -> dict:
    """The build options of a braking stop (``--deceleration``, ``--speed-profile``), for
    a system with a ``deceleration`` parameter; {} for none."""
    if deceleration is None and speed_profile is None:
        return {}
    flag = "--deceleration" if deceleration is not None else "--speed-profile"
    if "deceleration" not in system.parameter_names or not system.sliding_speed:
        raise ParameterError(f"{flag}: a braking stop needs a system whose sliding speed falls (a deceleration "
                             f"parameter); {system.name} has none")  # fmt: skip
    if speed_profile is not None:
        from ..model.speed_profile import SpeedProfile

        decel = None if deceleration is None else to_si(deceleration, name="deceleration", si_unit="m/s^2")
        if decel:
            raise ParameterError("--speed-profile and --deceleration: give one of them")
        if speed is not None:
            raise ParameterError("--speed-profile and --speed: the profile gives the speed (its value at t = 0)")
        return {"speed_profile": SpeedProfile.from_csv(speed_profile)}
    decel = to_si(deceleration, name="deceleration", si_unit="m/s^2")
    if not (math.isfinite(decel) and decel >= 0):
        raise ParameterError(f"deceleration = {decel!r}: must be a non-negative rate in m/s^2")
    return {"deceleration": decel} if decel else {}


def _start_of(stop: dict) -> dict:
    """The build options of a braking stop's start: its speed, no stop."""
    profile = stop.get("speed_profile")
    return {} if profile is None else {"speed_si": profile.initial_speed}


STEPS_NOTED = 1e9
"""Above this many RK4 steps a run says on stderr how long it will take."""
STEPS_PER_SECOND = 1e6
"""RK4 steps a second of one core, about (``make bench`` measures it), for that note."""


def _record(run, files: dict, progress, summarised: tuple[str, ...], sliding: tuple[str, ...]):
    """Stream a fixed-step run to ``-o`` (if given) in bounded memory; its recorder."""
    from ..record import DISK_REMEDY, KEPT_SAMPLES, Recorder, record_run
    from ..results import require_disk

    if files["output"] is not None:
        require_disk(files["output"], run.samples, run.variables, DISK_REMEDY)
    if files["spectrogram"] is not None and run.samples > KEPT_SAMPLES:
        raise ParameterError(f"--spectrogram needs the whole record in memory, at most {KEPT_SAMPLES} samples, and "
                             f"this run has {run.samples}: lower --sample-rate or shorten --duration")  # fmt: skip
    if run.steps > STEPS_NOTED:
        hours = run.steps / STEPS_PER_SECOND / 3600
        sys.stderr.write(f"brakevib: note: {run.steps:.3g} RK4 steps (--duration / --dt) take about {hours:.3g} h "
                         f"at {STEPS_PER_SECOND:.0e} steps/s\n")  # fmt: skip
    return record_run(run, files["output"], Recorder(run, summarised, sliding), progress=progress)


def _integration(system, p, law, method):
    """The run's integration (:func:`~brakevib.simulation.integration_of`); its note, if
    any, on stderr. ``--method dop853`` integrates the right-hand side as written."""
    from ..simulation import Integration, integration_of

    if method != "rk4" and (law is None or law.switching):
        return Integration("smooth")
    how = integration_of(system, p, law)
    if how.note:
        click.echo(f"brakevib: note: {how.note}", err=True)
    return how


def _run(system, p, z0, attrs, states, common, how, progress, files):
    """Run ``system`` (streamed where it is fixed-step RK4, with or without switching
    contact modes, else held in memory) and summarise it:
    :func:`~brakevib.record.run_summary`, the final cycle of its sampled coordinate, the
    transitions (and energy books of an event-driven run)."""
    from ..analysis.signal import summary, unit_key
    from ..stickslip.cycle import cycle_of

    coordinate = system.settings.coordinate
    if common["method"] == "rk4" and not how.event_driven:
        from ..record import run_summary
        from ..simulation import fixed_step_run

        run = fixed_step_run(system, p, z0, duration=common["duration"], dt=common["dt"],
                             sample_rate=common["sample_rate"], attrs=attrs, states=states,
                             switching=how.switching)  # fmt: skip
        summarised = tuple(system.settings.summarised or system.state_names)
        recorder = _record(run, files, progress, summarised, system.record(p).sliding)
        ds = recorder.dataset()
        result = {"system": system.name, **run_summary(recorder)}
        if how.switching:
            result["transitions"] = len(run.transitions)
    else:
        from ..results import write_record
        from ..simulation import simulate_system

        ds = simulate_system(system, p, z0, duration=common["duration"], dt=common["dt"],
                             sample_rate=common["sample_rate"], event_driven=how.event_driven, method=common["method"],
                             rtol=common["rtol"], atol=system.settings.atol, attrs=attrs, progress=progress,
                             states=states)  # fmt: skip
        if files["output"] is not None:
            write_record(ds, files["output"])
        result = {"system": system.name, **summary(ds, system=system, p=p)}
    cycle = cycle_of(ds, coordinate)
    period = unit_key("period", system.time_unit)
    result.update({period: cycle["period_s"], "cycle_amplitude": cycle["amplitude"],
                   "cycle_multiplicity": cycle["multiplicity"], "cycle_coordinate": coordinate})  # fmt: skip
    if "friction_law" in ds.attrs:
        result.update(friction_law=ds.attrs["friction_law"], friction_model=ds.attrs["friction_model"])
    if "record" in result:
        result["record"]["from_kept_samples"] += [period, "cycle_amplitude", "cycle_multiplicity"]
        result["record"] = result.pop("record")
    if "stop_time_s" in ds.attrs:
        result["stop_time_s"] = float(ds.attrs["stop_time_s"])
    _add_event_results(ds, result)
    return ds, result


def _add_event_results(ds, result: dict) -> None:
    if "transition_time" in ds:
        result["transitions"] = int(ds.sizes["transition"])
        result["energy_books_j"] = dict(ds.attrs["energy_books"])


def _print_summary(system, result: dict, output: Path | None, plot: Path | None, spectrogram: Path | None) -> None:
    from rich.table import Table

    from ..analysis.signal import unit_key
    from .console import console

    console = console()
    freq, time = system.frequency_unit, system.time_unit
    table = Table(title=f"{system.name} run", show_lines=False)
    units = {c: system.state_unit(c) for c in result["final_state"]}
    for col in ("state", "final", "equilibrium", "amplitude", "dominant" + (f" [{freq}]" if freq else "")):
        table.add_column(col, justify="right")
    for c, final in result["final_state"].items():
        f = result[unit_key("dominant_frequency", freq)][c]
        unit = _with(units[c])
        eq = result.get("equilibrium", {}).get(c)
        table.add_row(c, f"{final:.4e}{unit}", "-" if eq is None else f"{eq:.4e}{unit}",
                      f"{result['amplitude'][c]:.3e}{unit}", "-" if not math.isfinite(f) else f"{f:.1f}")  # fmt: skip
    console.print(table)
    settle = result[unit_key("settling_time", time)]
    console.print(f"settling time: {'not settled' if settle is None else f'{settle:.4f}{_with(time)}'}")
    sf = result.get("stick_fraction")
    if isinstance(sf, dict):
        console.print("stick fraction: " + ", ".join(f"{name} {v:.3f}" for name, v in sf.items()))
    elif sf is not None:
        console.print(f"stick fraction: {sf:.3f}")
    if "stop_time_s" in result:
        console.print(f"stop time: {result['stop_time_s']:.4f} s")
    period = result[unit_key("period", time)]
    coordinate = result["cycle_coordinate"]
    console.print(f"final cycle of {coordinate}: " + ("none found" if period is None else
                  f"period {period:.9g}{_with(time)}, amplitude {result['cycle_amplitude']:.9g}"
                  f"{_with(system.state_unit(coordinate))}"))  # fmt: skip
    if "record" in result:
        rec = result["record"]
        console.print(f"record: {rec['samples']} samples, the last {rec['kept_samples']} (from "
                      f"{rec['kept_from_s']:.6g}{_with(time)}) kept in memory for the spectrum, the final cycle and the "
                      f"figure; {', '.join(rec['from_running_summaries_of_all_samples'])} from all samples")  # fmt: skip
    for label, path in (("run", output), ("figure", plot), ("spectrogram", spectrogram)):
        if path is not None:
            console.print(f"{label} written to {path}")


def _with(unit: str) -> str:
    """`` unit`` after a number, nothing for a dimensionless one."""
    return f" {unit}" if unit else ""
