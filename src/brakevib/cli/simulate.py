"""``brakevib simulate``: one run, its summary, NetCDF and figures."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import click

from ..errors import ParameterError
from ..results import jsonable
from ..units import to_si
from .options import (brake_options, brake_parameters, friction_choice, friction_options, load_config,
                      parse_assignments, refuse_set_speed, sliding_speed)
from .progress import progress_bar

DEFAULTS = {
    "brake": {"duration": 0.5, "dt": 1e-5, "sample_rate": 20_000.0},
    "belt": {"duration": 300.0, "dt": 1e-3, "sample_rate": 100.0},
}
"""Run settings by system: the brake's 1e-5 s step resolves its 2.7 kHz pad modes; the
belt (m = k = 1 by default) has periods of about 2 pi."""


def _pick(cli_value, config: dict, key: str, default):
    return cli_value if cli_value is not None else config.get(key, default)


@click.command()
@brake_options
@click.option("--system", default=None, help="brake (default, the 6-DOF disc brake) or belt (1-DOF mass on a belt)")
@click.option("--duration", "-t", default=None, help="simulated time; s unless a unit is given [default: 0.5, belt 300]")
@click.option("--dt", default=None, help="RK4 step; s unless a unit is given [default: 1e-5, belt 1e-3]")
@click.option("--sample-rate", default=None, help="output sample rate; Hz [default: 20000, belt 100]")
@friction_options
@click.option("--deceleration", default=None,
              help="braking stop: the disc speed falls from --speed to rest at this rate; m/s^2 unless a unit is given")
@click.option("--speed-profile", type=click.Path(path_type=Path), default=None,
              help="braking stop along a given disc speed: CSV with a header 't [s], v [km/h]' (or v [m/s]) and "
                   "one knot per row, piecewise linear between them; its speed at t = 0 is the run's (not with "
                   "--speed or --deceleration)")
@click.option("--rtol", default=None, help="relative tolerance of the adaptive integrators (event, dop853) [default: 1e-10]")
@click.option("--formulation", default=None, help="consistent (default) or printed (Eq. 2 as printed)")
@click.option("--initial", default=None, help="initial state: rest (default) or steady (steady sliding)")
@click.option("--perturb", multiple=True, metavar="STATE=VALUE", help="add to the initial state, SI: dx1=0.01")
@click.option("--method", default=None, help="rk4 (default, fixed step) or dop853 (adaptive reference); sgn/tanh only")
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None,
              help="write the run, streamed as it runs, by suffix: NetCDF (.nc), Zarr store (.zarr) or CSV (.csv)")
@click.option("--plot", type=click.Path(path_type=Path), default=None,
              help="write a figure: time response, spectrum, phase plane (.png)")
@click.option("--spectrogram", type=click.Path(path_type=Path), default=None,
              help="write a time-frequency figure of the run (.png), e.g. of a braking stop")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object with the run's summary on stdout")
def simulate(pressure, speed, preset, sets, config, system, duration, dt, sample_rate, friction_law, friction_model,
             eps, delta, deceleration, speed_profile, rtol, formulation, initial, perturb, method, output,
             plot, spectrogram, as_json) -> None:  # fmt: skip
    """Simulate the disc brake (or the belt oscillator) once and summarise the response."""
    from ..results import output_format
    from .writable import check_writable

    if output is not None:
        output_format(output)
    check_writable(output=output, plot=plot, spectrogram=spectrogram)
    cfg = load_config(config)
    system = _pick(system, cfg, "system", "brake")
    if system not in DEFAULTS:
        raise ParameterError(f"unknown system {system!r}; known: {', '.join(DEFAULTS)}")
    assignments = parse_assignments(sets)
    if "delta" in assignments:
        delta = delta if delta is not None else assignments.pop("delta")
        assignments.pop("delta", None)
    law = friction_choice(friction_law, friction_model, eps, delta, cfg)
    if law.event_driven and _pick(method, cfg, "method", None) is not None:
        raise ParameterError("--method with --friction-model event: the event-driven integrator chooses its own "
                             "steps (set --rtol); leave --method out")
    defaults = DEFAULTS[system]
    common = dict(
        duration=to_si(_pick(duration, cfg, "duration", defaults["duration"]), name="duration", si_unit="s"),
        dt=to_si(_pick(dt, cfg, "dt", defaults["dt"]), name="dt", si_unit="s"),
        sample_rate=to_si(_pick(sample_rate, cfg, "sample_rate", defaults["sample_rate"]), name="sample_rate",
                          si_unit="Hz"),
        friction=law,
        method=_pick(method, cfg, "method", "rk4"),
        rtol=to_si(_pick(rtol, cfg, "rtol", 1e-10), name="rtol", si_unit=""),
    )  # fmt: skip
    if not 0 < common["rtol"] < 1:
        raise ParameterError(f"rtol = {common['rtol']!r}: must lie between 0 and 1")
    perturbation = {k: to_si(v, name=k, si_unit="") for k, v in parse_assignments(perturb, "--perturb").items()}
    perturbation = {**{k: float(v) for k, v in cfg.get("perturb", {}).items()}, **perturbation}
    decel_value = _pick(deceleration, cfg, "deceleration", None)
    decel = 0.0 if decel_value is None else to_si(decel_value, name="deceleration", si_unit="m/s^2")
    if not (math.isfinite(decel) and decel >= 0):
        raise ParameterError(f"deceleration = {decel!r}: must be a non-negative rate in m/s^2")
    profile_path = _pick(speed_profile, cfg, "speed_profile", None)
    if profile_path is not None:
        from ..model.speed_profile import SpeedProfile

        if system != "brake":
            raise ParameterError("--speed-profile: the braking stop is a brake run; the belt runs at constant speed")
        if decel:
            raise ParameterError("--speed-profile and --deceleration: give one of them")
        if _pick(speed, cfg, "speed", None) is not None:
            raise ParameterError("--speed-profile and --speed: the profile gives the speed (its value at t = 0)")
        common["speed_profile"] = SpeedProfile.from_csv(profile_path)
    files = {"output": output, "spectrogram": spectrogram}
    with progress_bar("simulating", enabled=not as_json) as progress:
        if system == "brake":
            ds, result = _run_brake(pressure, speed, preset, assignments, cfg, common, decel, formulation, initial,
                                    perturbation, progress, files)  # fmt: skip
        else:
            ds, result = _run_belt(pressure, speed, preset, assignments, cfg, common, decel, formulation, initial,
                                   perturbation, progress, files)  # fmt: skip
    if plot is not None:
        if system != "brake":
            raise ParameterError("--plot draws the brake's pad and disc; for the belt use --spectrogram or --output")
        from ..plots.run import run_figure

        run_figure(ds, plot)
    if spectrogram is not None:
        from ..plots.stickslip import spectrogram_figure

        spectrogram_figure(ds, spectrogram, "x2" if system == "brake" else "q")
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
    else:
        _print_summary(system, result, output, plot, spectrogram)


STEPS_NOTED = 1e9
"""Above this many RK4 steps a run says on stderr how long it will take."""
STEPS_PER_SECOND = 1e6
"""RK4 steps a second of one core, about (``make bench`` measures it), for that note."""


def _streamed(common: dict) -> bool:
    return common["method"] == "rk4" and not common["friction"].event_driven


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


def _held(simulate_fn, files: dict, **settings):
    """An event-driven or DOP853 run, held in memory whole (refused where it would not fit)."""
    from ..results import write_record

    ds = simulate_fn(**settings)
    if files["output"] is not None:
        write_record(ds, files["output"])
    return ds


def _run_brake(pressure, speed, preset, assignments, cfg, common, decel, formulation, initial, perturbation, progress,
               files):  # fmt: skip
    from ..analysis.signal import summary
    from ..stickslip.cycle import cycle_of

    params = brake_parameters(preset, pressure, speed, [f"{k}={v}" for k, v in assignments.items()], cfg)
    settings = dict(common, deceleration=decel, formulation=_pick(formulation, cfg, "formulation", "consistent"),
                    initial=_pick(initial, cfg, "initial", "rest"), perturbation=perturbation)  # fmt: skip
    if _streamed(common):
        from ..model.brake import COORDINATES
        from ..record import brake_summary
        from ..simulation import brake_run

        run = brake_run(params, **{k: v for k, v in settings.items() if k not in ("method", "rtol")})
        recorder = _record(run, files, progress, COORDINATES, ("vr1", "vr3"))
        ds = recorder.dataset()
        result = brake_summary(recorder)
    else:
        from ..simulation import simulate as run_simulation

        ds = _held(run_simulation, files, params=params, **settings, progress=progress)
        result = summary(ds)
    cycle = cycle_of(ds, "x2")
    result.update(period_s=cycle["period_s"], cycle_amplitude=cycle["amplitude"], cycle_coordinate="x2",
                  friction_law=ds.attrs["friction_law"], friction_model=ds.attrs["friction_model"])  # fmt: skip
    if "record" in result:
        result["record"]["from_kept_samples"] += ["period_s", "cycle_amplitude"]
        result["record"] = result.pop("record")
    if "stop_time_s" in ds.attrs:
        result["stop_time_s"] = float(ds.attrs["stop_time_s"])
    _add_event_results(ds, result)
    return ds, result


def _run_belt(pressure, speed, preset, assignments, cfg, common, decel, formulation, initial, perturbation, progress,
              files):  # fmt: skip
    from ..model.belt import BELT, UNITS
    from ..stickslip.cycle import cycle_of

    for flag, value in (("--pressure", pressure), ("--preset", preset), ("--formulation", formulation),
                        ("--initial", initial)):  # fmt: skip
        if value is not None:
            raise ParameterError(f"{flag} applies to the brake, not the belt (set N, and --perturb q=... / dq=...)")
    if decel:
        raise ParameterError("--deceleration: the braking stop is a brake run; the belt runs at constant speed")
    values: dict[str, float] = {}
    allowed = [n for n in BELT.parameter_names if n not in ("friction_law", "eps", "delta", "belt_speed")]
    texts = {**{k: str(v) for k, v in cfg.get("parameters", {}).items()}, **assignments}
    refuse_set_speed(BELT, texts)
    for name, text in texts.items():
        if name not in allowed:
            raise ParameterError(f"unknown belt parameter {name!r}; known: {', '.join(allowed)}")
        values[name] = to_si(text, name=name, si_unit=UNITS[name])
    values.update(sliding_speed(BELT, _pick(speed, cfg, "speed", None)))
    recorder = None
    if _streamed(common):
        from ..simulation import belt_run

        run = belt_run(values, **{k: v for k, v in common.items() if k not in ("method", "rtol")},
                       initial=perturbation)  # fmt: skip
        recorder = _record(run, files, progress, (), ("vr",))
        ds = recorder.dataset()
    else:
        from ..simulation import simulate_belt

        ds = _held(simulate_belt, files, values=values, **common, initial=perturbation, progress=progress)
    cycle = cycle_of(ds, "q")
    result: dict[str, Any] = {
        "system": "belt",
        "friction_law": ds.attrs["friction_law"],
        "friction_model": ds.attrs["friction_model"],
        "period_s": cycle["period_s"],
        "amplitude": cycle["amplitude"],
        "cycle_multiplicity": cycle["multiplicity"],
        "final_state": {n: float(ds[n].values[-1]) for n in BELT.state_names},
        "stick_fraction": float(((ds["stick_belt"] == 1) if "stick_belt" in ds else (abs(ds["vr"]) < 1e-3)).mean()),
    }
    if recorder is not None and not recorder.whole:
        result["stick_fraction"] = recorder.stick_fraction("vr")
        result["record"] = recorder.describe(["period_s", "amplitude", "cycle_multiplicity", "final_state"],
                                             ["stick_fraction"])  # fmt: skip
    _add_event_results(ds, result)
    return ds, result


def _add_event_results(ds, result: dict) -> None:
    if "transition_time" in ds:
        result["transitions"] = int(ds.sizes["transition"])
        result["energy_books_j"] = dict(ds.attrs["energy_books"])


def _print_summary(system: str, result: dict, output: Path | None, plot: Path | None, spectrogram: Path | None) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    if system == "brake":
        table = Table(title="brake run", show_lines=False)
        for col in ("coordinate", "final [m]", "equilibrium [m]", "amplitude [m]", "dominant [Hz]"):
            table.add_column(col, justify="right")
        for c in result["final_state"]:
            f = result["dominant_frequency_hz"][c]
            table.add_row(
                c,
                f"{result['final_state'][c]:.4e}",
                f"{result['equilibrium'][c]:.4e}",
                f"{result['amplitude'][c]:.3e}",
                "-" if not math.isfinite(f) else f"{f:.1f}",
            )
        console.print(table)
        settle = result["settling_time_s"]
        console.print(f"settling time: {'not settled' if settle is None else f'{settle:.4f} s'}")
        sf = result["stick_fraction"]
        console.print(f"stick fraction: pad 1 {sf['pad1']:.3f}, pad 3 {sf['pad3']:.3f}")
        if "stop_time_s" in result:
            console.print(f"stop time: {result['stop_time_s']:.4f} s")
        amplitude = result["cycle_amplitude"]
    else:
        console.print(f"belt run: final q = {result['final_state']['q']:.6g} m, dq = {result['final_state']['dq']:.6g} m/s")
        console.print(f"stick fraction: {result['stick_fraction']:.3f}")
        amplitude = result["amplitude"]
    period = result["period_s"]
    console.print("final cycle: " + ("none found" if period is None else f"period {period:.9g} s, amplitude {amplitude:.9g} m"))
    if "record" in result:
        rec = result["record"]
        console.print(f"record: {rec['samples']} samples, the last {rec['kept_samples']} (from "
                      f"{rec['kept_from_s']:.6g} s) kept in memory for the spectrum, the final cycle and the figure; "
                      f"{', '.join(rec['from_running_summaries_of_all_samples'])} from all samples")  # fmt: skip
    for label, path in (("run", output), ("figure", plot), ("spectrogram", spectrogram)):
        if path is not None:
            console.print(f"{label} written to {path}")
