"""``brakevib simulate``: one run, its summary, NetCDF and a figure."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import click

from ..analysis.signal import summary
from ..results import jsonable
from ..model.friction import FrictionLaw
from ..units import to_si
from .main import app
from .options import brake_options, brake_parameters, load_config, parse_assignments
from .progress import progress_bar


def _pick(cli_value, config: dict, key: str, default):
    return cli_value if cli_value is not None else config.get(key, default)


@app.command()
@brake_options
@click.option("--duration", "-t", default=None, help="simulated time; s unless a unit is given [default: 0.5]")
@click.option("--dt", default=None, help="RK4 step; s unless a unit is given [default: 1e-5]")
@click.option("--sample-rate", default=None, help="output sample rate; Hz [default: 20000]")
@click.option("--friction", default=None, help="friction law: sgn (paper), tanh, coulomb [default: sgn]")
@click.option("--eps", default=None, help="tanh regularisation velocity; m/s [default: 1e-3]")
@click.option("--formulation", default=None, help="consistent (default) or printed (Eq. 2 as printed)")
@click.option("--initial", default=None, help="initial state: rest (default) or steady (steady sliding)")
@click.option("--perturb", multiple=True, metavar="STATE=VALUE", help="add to the initial state, SI: dx1=0.01")
@click.option("--method", default=None, help="rk4 (default, fixed step) or dop853 (adaptive reference)")
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None, help="write the run as NetCDF (.nc)")
@click.option("--plot", type=click.Path(path_type=Path), default=None,
              help="write a figure: time response, spectrum, phase plane (.png)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object with the run's summary on stdout")
def simulate(pressure, speed, preset, sets, config, duration, dt, sample_rate, friction, eps, formulation,
             initial, perturb, method, output, plot, as_json) -> None:  # fmt: skip
    """Simulate the disc brake once and summarise the response."""
    from ..results import save
    from ..simulation import simulate as run_simulation

    cfg = load_config(config)
    params = brake_parameters(preset, pressure, speed, sets, cfg)
    eps_value = _pick(eps, cfg, "eps", None)
    law = FrictionLaw.named(
        _pick(friction, cfg, "friction", "sgn"),
        None if eps_value is None else to_si(eps_value, name="eps", si_unit="m/s"),
    )
    perturbation = {k: to_si(v, name=k, si_unit="") for k, v in parse_assignments(perturb, "--perturb").items()}
    perturbation = {**{k: float(v) for k, v in cfg.get("perturb", {}).items()}, **perturbation}
    duration_s = to_si(_pick(duration, cfg, "duration", 0.5), name="duration", si_unit="s")
    with progress_bar("simulating", enabled=not as_json) as progress:
        ds = run_simulation(
            params,
            duration=duration_s,
            dt=to_si(_pick(dt, cfg, "dt", 1e-5), name="dt", si_unit="s"),
            sample_rate=to_si(_pick(sample_rate, cfg, "sample_rate", 20_000.0), name="sample_rate", si_unit="Hz"),
            friction=law,
            formulation=_pick(formulation, cfg, "formulation", "consistent"),
            initial=_pick(initial, cfg, "initial", "rest"),
            perturbation=perturbation,
            method=_pick(method, cfg, "method", "rk4"),
            progress=progress,
        )
    result = summary(ds)
    if output is not None:
        save(ds, output)
    if plot is not None:
        from ..plots import run_figure

        run_figure(ds, plot)
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
    else:
        _print_summary(result, output, plot)


def _print_summary(result: dict, output: Path | None, plot: Path | None) -> None:
    from rich.console import Console
    from rich.table import Table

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
    console = Console()
    console.print(table)
    settle = result["settling_time_s"]
    console.print(f"settling time: {'not settled' if settle is None else f'{settle:.4f} s'}")
    sf = result["stick_fraction"]
    console.print(f"stick fraction: pad 1 {sf['pad1']:.3f}, pad 3 {sf['pad3']:.3f}")
    for label, path in (("run", output), ("figure", plot)):
        if path is not None:
            console.print(f"{label} written to {path}")
