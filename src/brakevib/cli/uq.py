"""``brakevib uq``: squeal propensity under scatter. Parameters drawn from distributions
(``--distribution`` or a config's ``[uncertain]`` table), the complex eigenvalue analysis
of every sample: the probability that steady sliding is unstable, with its confidence
interval, at one operating point or over a map of two parameters; the distributions of
the unstable modes and of a critical value; Sobol or Morris sensitivity indices."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..errors import ParameterError
from ..results import jsonable
from .options import brake_options, friction_options, system_options, system_values

UNCERTAIN_CONFIG = {"uncertain": dict}
"""The config table of ``uq`` that other commands do not take: the uncertain parameters."""


@click.command()
@brake_options
@system_options()
@friction_options
@click.option("--formulation", default=None, help="the system's formulation (the brake: consistent, the default, or "
              "printed, Eq. 2 as printed)")  # fmt: skip
@click.option("--distribution", "distributions", multiple=True, metavar="NAME=KIND(ARGS)",
              help="an uncertain parameter, named as --set names it, SI unless a unit is given (repeatable): "
                   "normal(mean, std), uniform(low, high), lognormal(median, sigma of log), "
                   "truncnormal(mean, std, low, high); e.g. 'mu_s=normal(0.57, 0.02)', "
                   "'k12=uniform(35MN/m, 43MN/m)'; correlations in a config's [uncertain.correlation] (docs/uq.md)")  # fmt: skip
@click.option("--samples", default=4096, show_default=True, type=int,
              help="samples of the uncertain parameters (a power of two suits --method sobol)")
@click.option("--method", default="sobol", show_default=True, type=click.Choice(["sobol", "random"]),
              help="sobol: scrambled Sobol quasi-Monte Carlo points; random: plain Monte Carlo")
@click.option("--seed", default=0, show_default=True, type=int, help="seed of the sample (and of the bootstrap)")
@click.option("--level", default=0.95, show_default=True, type=float, help="level of the confidence intervals")
@click.option("--map", "maps", multiple=True, metavar="NAME=START:STOP:COUNT",
              help="twice: the probability over a map of two parameters, in their units, e.g. "
                   "--map pressure=1000:30000:60 --map speed=0:100:51 (the same samples at every point)")  # fmt: skip
@click.option("--critical", default=None, metavar="NAME",
              help="at a point: each sample's critical value of this parameter (where steady sliding loses "
                   "stability), its distribution")  # fmt: skip
@click.option("--range", "range_", default=None, metavar="LOW:HIGH",
              help="search range for --critical, in its unit [default: the quantity's span, else base/10:base*10]")
@click.option("--sensitivity", default=None, type=click.Choice(["sobol", "morris"]),
              help="global sensitivity of the largest real part at the point (of the critical value with "
                   "--critical; of the unstable fraction of the map with --map): sobol, first-order and total "
                   "indices with bootstrap intervals (Saltelli sampling, --samples base points), or morris "
                   "screening (--samples trajectories)")  # fmt: skip
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None,
              help="write the samples, or the map, and the indices as NetCDF (.nc)")
@click.option("--plot", type=click.Path(path_type=Path), default=None,
              help="figure (.png): the probability map, the histogram of the critical value (else of the largest "
                   "real part), the Sobol indices")  # fmt: skip
@click.option("--json", "as_json", is_flag=True, help="print one JSON object on stdout")
def uq(pressure, speed, preset, sets, config, system_name, friction_law, friction_model, eps, delta, formulation,
       distributions, samples, method, seed, level, maps, critical, range_, sensitivity, output, plot,
       as_json) -> None:  # fmt: skip
    """Squeal propensity under scatter: the probability of instability of steady sliding.

    The uncertain parameters' samples, each through the complex eigenvalue analysis: at
    the operating point (--pressure, --speed, --set) by default, the probability that
    steady sliding is unstable with its confidence interval and the unstable modes'
    frequencies and growth rates; with --critical, each sample's critical value; with two
    --map, the probability over a grid; with --sensitivity, which parameter drives it.
    """
    from ..model import get_system
    from .options import load_config
    from .writable import check_writable

    check_writable(output=output, plot=plot)
    if output is not None:
        from ..results import output_format

        output_format(output, (".nc",))
    if plot is not None and plot.suffix.lower() != ".png":
        raise ParameterError(f"--plot {plot}: a figure is written as .png")
    _check_counts(samples, level, maps, critical, range_)
    cfg = load_config(config, extra=UNCERTAIN_CONFIG)
    table = cfg.pop("uncertain", None)
    given = system_values(get_system(system_name), pressure=pressure, speed=speed, preset=preset, sets=sets,
                          config=cfg, friction_law=friction_law, friction_model=friction_model, eps=eps,
                          delta=delta, formulation=formulation)  # fmt: skip
    from ..uq.distributions import joint_from

    if not distributions and not table:
        raise ParameterError("no uncertain parameter: give --distribution NAME=KIND(ARGS), e.g. "
                             "'mu_s=normal(0.57, 0.02)', or an [uncertain] table in --config")  # fmt: skip
    joint = joint_from(given.system, list(distributions), table)
    run = Run(given, joint, samples, method, seed, level)
    if maps:
        _map(run, maps, sensitivity, output, plot, as_json)
    else:
        _point(run, critical, range_, sensitivity, output, plot, as_json)


def _check_counts(samples, level, maps, critical, range_) -> None:
    if samples < 2:
        raise ParameterError(f"--samples {samples}: at least 2")
    if not 0 < level < 1:
        raise ParameterError(f"--level {level}: a confidence level between 0 and 1, e.g. 0.95")
    if maps and len(maps) != 2:
        raise ParameterError(f"--map: give two (a map over two parameters), got {len(maps)}")
    if maps and critical is not None:
        raise ParameterError("--critical and --map: choose one (a critical value's distribution at a point, or the "
                             "probability over a map)")  # fmt: skip
    if range_ is not None and critical is None:
        raise ParameterError("--range needs --critical NAME")


class Run:
    """What every part of the command shares: the system and its values, the joint
    distribution and how it is sampled."""

    def __init__(self, given, joint, samples, method, seed, level):
        from ..stability import StabilityProblem

        self.given, self.joint = given, joint
        self.system = given.system
        self.samples, self.method, self.seed, self.level = samples, method, seed, level
        self.problem = StabilityProblem(given.system, given.values, **given.options)
        uncertain = [d.name for d in joint.marginals]
        for name in uncertain:
            if name == self.system.sliding_speed or name == "pressure":
                pass  # an uncertain operating point is allowed at a point; a map's axis is checked there
        self.uncertain = uncertain

    def header(self) -> dict:
        """What every JSON result says about the sampling."""
        return {"system": self.system.spec, "method": self.method, "seed": self.seed, "samples": self.samples,
                "level": self.level, "distributions": [_describe(d) for d in self.joint.marginals],
                "correlation": None if self.joint.correlation is None else self.joint.correlation.tolist(),
                "operating_point": {**self.problem.describe(), "units": self.problem.units()},
                "rate_unit": self.system.rate_unit, "frequency_unit": self.system.frequency_unit}  # fmt: skip


def _describe(d) -> dict:
    return {"name": d.name, "kind": d.kind, "args": list(d.args), "text": d.describe()}


def _parse_map(system, text: str):
    """``NAME=START:STOP:COUNT`` -> (the system's quantity, its values in user units)."""
    name, sep, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    if not sep or not name or spec.count(":") != 2:
        raise ParameterError(f"--map {text!r}: expected NAME=START:STOP:COUNT, e.g. pressure=1000:30000:60")
    quantity = system.quantity(name)
    values = quantity.parse_values(spec, what=f"--map {name}")
    if values.size < 2 or not values[0] < values[-1]:
        raise ParameterError(f"--map {text!r}: at least two values, START below STOP")
    return quantity, values


def _stats(values) -> dict | None:
    """Mean, standard deviation, extremes and the 5, 50, 95 % quantiles of the finite
    ``values`` (None when there are none)."""
    import numpy as np

    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if not values.size:
        return None
    q05, q50, q95 = np.quantile(values, [0.05, 0.5, 0.95])
    return {"count": int(values.size), "mean": float(values.mean()), "std": float(values.std(ddof=1)) if values.size > 1
            else 0.0, "min": float(values.min()), "q05": float(q05), "median": float(q50), "q95": float(q95),
            "max": float(values.max())}  # fmt: skip


def _point(run: Run, critical, range_, sensitivity, output, plot, as_json) -> None:
    raise NotImplementedError


def _map(run: Run, maps, sensitivity, output, plot, as_json) -> None:
    raise NotImplementedError
