"""``brakevib uq``: squeal propensity under scatter. Parameters drawn from distributions
(``--distribution`` or a config's ``[uncertain]`` table), the complex eigenvalue analysis
of every sample: the probability that steady sliding is unstable, with its confidence
interval, at one operating point or over a map of two parameters; the distributions of
the unstable modes and of a critical value; Sobol or Morris sensitivity indices."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import click

from ..errors import ParameterError
from ..results import jsonable
from .options import executor_options, steady_sliding_options, system_values

UNCERTAIN_CONFIG = {"uncertain": dict}
"""The config table of ``uq`` that other commands do not take: the uncertain parameters."""

SURROGATE_OUTPUTS = {"amplitude": ("amplitude", "amplitude after the transient"),
                     "lyapunov": ("largest_lyapunov", "largest Lyapunov exponent")}
"""What ``--surrogate`` fits: the output of :func:`brakevib.uq.surrogate.ensemble_model` and its long name."""
LYAPUNOV_EVERY = 10
"""With ``--surrogate lyapunov``: renormalise the tangent vector every this many steps (as ``ensemble``)."""


@click.command()
@steady_sliding_options
@click.option("--distribution", "distributions", multiple=True, metavar="NAME=KIND(ARGS)",
              help="an uncertain parameter, named as --set names it, SI unless a unit is given (repeatable): "
                   "normal(mean, std), uniform(low, high), lognormal(median, sigma of log), "
                   "truncnormal(mean, std, low, high); e.g. 'mu_s=normal(0.57, 0.02)', "
                   "'k12=uniform(35MN/m, 43MN/m)'; correlations by --correlation or a config's "
                   "[uncertain.correlation] (docs/uq.md)")  # fmt: skip
@click.option("--correlation", "correlations", multiple=True, metavar="NAME,NAME=VALUE",
              help="correlation of two uncertain parameters' normal scores (a Gaussian copula), e.g. k1,k3=0.6 "
                   "(repeatable; pairs not given are uncorrelated)")  # fmt: skip
@click.option("--samples", default=4096, show_default=True, type=int,
              help="samples of the uncertain parameters (a power of two suits --method sobol)")
@click.option("--method", default="sobol", show_default=True, type=click.Choice(["sobol", "random"]),
              help="sobol: scrambled Sobol quasi-Monte Carlo points; random: plain Monte Carlo")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0),
              help="seed of the sample (and of the bootstrap)")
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
@click.option("--surrogate", default=None, type=click.Choice(list(SURROGATE_OUTPUTS)),
              help="at a point: a polynomial chaos surrogate (chaospy) of a simulated quantity, fitted on one "
                   "ensemble run of the samples: amplitude (half the range of --coordinate after the transient) or "
                   "lyapunov (the largest Lyapunov exponent), with its error on a held-out fifth of the samples and "
                   "the Sobol indices of its coefficients")  # fmt: skip
@click.option("--order", default=3, show_default=True, type=int, help="with --surrogate: total degree of the chaos")
@click.option("--duration", "-t", default=None,
              help="with --surrogate: simulated time per sample, transient included, in the system's time unit "
                   "[default: per system, as brakevib ensemble]")  # fmt: skip
@click.option("--transient", default=None, help="with --surrogate: time discarded before the amplitude is taken")
@click.option("--dt", default=None, help="with --surrogate: RK4 step [default: per system]")
@click.option("--coordinate", default=None, help="with --surrogate amplitude: the state [default: per system]")
@click.option("--output", "-o", type=click.Path(path_type=Path), default=None,
              help="write the samples, or the map, and the indices as NetCDF (.nc), or into a resumable Zarr store "
                   "(.zarr) written chunk by chunk (the Dataset in its group 'map', or 'samples' at a point)")  # fmt: skip
@click.option("--resume", is_flag=True, help="continue the interrupted run in -o STORE.zarr, computing only the "
              "chunks not in it")  # fmt: skip
@click.option("--overwrite", is_flag=True, help="replace an existing -o STORE.zarr")
@executor_options(items="map points (at a point: samples)", workers="running the chunks [default: this process's "
                  "threads, every core]; 0 the same, 1 one thread")  # fmt: skip
@click.option("--plot", type=click.Path(path_type=Path), default=None,
              help="figure (.png): the probability map, the histogram of the critical value (else of the largest "
                   "real part), the Sobol indices")  # fmt: skip
@click.option("--json", "as_json", is_flag=True, help="print one JSON object on stdout")
def uq(pressure, speed, preset, sets, config, system_name, friction_law, friction_model, eps, delta, formulation,
       distributions, correlations, samples, method, seed, level, maps, critical, range_, sensitivity, surrogate, order,
       duration, transient, dt, coordinate, output, resume, overwrite, dask, workers, chunk_size, plot,
       as_json) -> None:  # fmt: skip
    """Squeal propensity under scatter: the probability of instability of steady sliding.

    The uncertain parameters' samples, each through the complex eigenvalue analysis: at
    the operating point (--pressure, --speed, --set) by default, the probability that
    steady sliding is unstable with its confidence interval and the unstable modes'
    frequencies and growth rates; with --critical, each sample's critical value; with two
    --map, the probability over a grid; with --sensitivity, which parameter drives it;
    with --surrogate, a polynomial chaos of a simulated quantity.
    """
    from ..model import get_system
    from .options import load_config
    from .writable import check_writable

    check_writable(output=output, plot=plot)
    engine = Engine(output, resume, overwrite, dask, workers, chunk_size)
    engine.check()
    if plot is not None and plot.suffix.lower() != ".png":
        raise ParameterError(f"--plot {plot}: a figure is written as .png")
    _check_counts(samples, level, maps, critical, range_, sensitivity)
    simulation = {"duration": duration, "transient": transient, "dt": dt, "coordinate": coordinate}
    if surrogate is None and any(v is not None for v in simulation.values()):
        given_ = next(k for k, v in simulation.items() if v is not None)
        raise ParameterError(f"--{given_} needs --surrogate (the simulation the surrogate is fitted on)")
    if surrogate is not None and maps:
        raise ParameterError("--surrogate and --map: a surrogate is fitted at a point")
    cfg = load_config(config, extra=UNCERTAIN_CONFIG)
    table = cfg.pop("uncertain", None)
    given = system_values(get_system(system_name), pressure=pressure, speed=speed, preset=preset, sets=sets,
                          config=cfg, friction_law=friction_law, friction_model=friction_model, eps=eps,
                          delta=delta, formulation=formulation)  # fmt: skip
    if surrogate is not None and given.event_driven:
        raise ParameterError("--surrogate with --friction-model event: the ensemble run it is fitted on integrates "
                             "fixed-step RK4; use auto (the default: its contacts stick and slip), sgn or tanh")  # fmt: skip
    from ..uq.distributions import joint_from

    joint = joint_from(given.system, list(distributions), table, list(correlations))
    run = Run(given, joint, samples, method, seed, level)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if maps:
            _map(run, maps, sensitivity, engine, plot, as_json)
        else:
            fit = None if surrogate is None else (surrogate, order, simulation)
            _point(run, critical, range_, sensitivity, fit, engine, plot, as_json)
    for warning in caught:  # one line each (Sobol points of a count that is not a power of two)
        print(f"brakevib: warning: {warning.message}", file=sys.stderr)


class Engine:
    """Where the chunks of a map (of a point) run and go: ``--dask``/``--workers``/
    ``--chunk-size`` (the executors of ``brakevib ensemble``; by default this process's
    threads) and ``-o`` (NetCDF at the end, or a Zarr store chunk by chunk, ``--resume``,
    ``--overwrite``; :mod:`brakevib.uq.chunked`)."""

    def __init__(self, output, resume, overwrite, dask, workers, chunk_size):
        self.output, self.resume, self.overwrite = output, resume, overwrite
        self.dask, self.workers, self.chunk_size = dask, workers, chunk_size

    @property
    def store(self):
        return self.output if self.output is not None and self.output.suffix.lower() == ".zarr" else None

    def check(self) -> None:
        """One line for options that do not go together, before anything is computed."""
        if self.output is not None:
            from ..results import output_format

            output_format(self.output, (".nc", ".zarr"))
        if (self.resume or self.overwrite) and self.store is None:
            flag = "--resume" if self.resume else "--overwrite"
            raise ParameterError(f"{flag} needs the run's store: -o STORE.zarr")
        if self.resume and self.overwrite:
            raise ParameterError("--resume and --overwrite: continue the store, or replace it")

    @property
    def chunked(self) -> bool:
        """Whether a point runs in chunks of its samples (into a store, or on workers)."""
        return self.store is not None or any(v is not None for v in (self.dask, self.workers, self.chunk_size))

    def run(self, spec, label: str, quiet: bool):
        """Run ``spec`` (:mod:`brakevib.uq.chunked`) on the executor, into the store, a
        progress bar per chunk: (its result, what ran for the JSON)."""
        from ..uq.chunked import run_chunked
        from .progress import progress_bar

        with self.executor() as executor, progress_bar(label, enabled=not quiet) as bar:
            found, report = run_chunked(spec, executor, store=self.store, resume=self.resume, overwrite=self.overwrite,
                                        chunk_size=self.chunk_size, progress=bar)  # fmt: skip
        return found, {"chunks": report.chunks, "computed": report.computed, "skipped": report.skipped,
                       "seconds": report.seconds, "store": None if self.store is None else str(self.store)}  # fmt: skip

    def executor(self):
        """The executor (:func:`~brakevib.ensemble.executor.make_executor`): this
        process's threads unless ``--workers`` or ``--dask`` says otherwise."""
        from ..ensemble.executor import make_executor

        return make_executor(self.dask, 0 if self.workers is None else self.workers)


def _check_counts(samples, level, maps, critical, range_, sensitivity) -> None:
    if samples < 2:
        raise ParameterError(f"--samples {samples}: at least 2")
    if sensitivity == "sobol" and samples & (samples - 1):
        raise ParameterError(f"--samples {samples}: --sensitivity sobol takes a power of two (the base sample of "
                             f"Saltelli's design), e.g. {1 << samples.bit_length()}")  # fmt: skip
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
    """What every part of the command shares: the system and its values, the joint law
    of the uncertain parameters and how it is sampled."""

    def __init__(self, given, joint, samples, method, seed, level):
        from ..stability import StabilityProblem

        self.given, self.joint, self.system = given, joint, given.system
        def sets(name: str) -> set[str]:  # what a quantity sets: its packed fields, or itself (an entry)
            q = given.system.quantity(name)
            return {q.name} if q.tail else set(q.fields)

        for name in given.given:  # a value given at the command line or in the config, and a law
            both = [law for law in joint.names if sets(law) & sets(name)]
            if both:
                law = "a distribution" if given.system.quantity(name).name == both[0] else f"{both[0]} a distribution"
                raise ParameterError(f"{name} is given a value (--set, --pressure, --speed or the config's "
                                     f"[parameters]) and {law}: give one")  # fmt: skip
        self.samples, self.method, self.seed, self.level = samples, method, seed, level
        self.problem = StabilityProblem(given.system, given.values, **given.options)

    def header(self) -> dict:
        """What every JSON result says about the sampling and the operating point."""
        law = self.joint.to_dict()
        return {"system": self.system.spec, "method": self.method, "seed": self.seed, "samples": self.samples,
                "level": self.level, "distributions": law["marginals"], "correlation": law["correlation"],
                "operating_point": {**self.problem.describe(), "units": self.problem.units()},
                "rate_unit": self.system.rate_unit, "frequency_unit": self.system.frequency_unit}  # fmt: skip

    def attrs(self) -> dict:
        """The Dataset attributes of every output file."""
        from .._version import __version__

        return {"system": self.system.spec, "method": self.method, "seed": self.seed, "samples": self.samples,
                "level": self.level, "uncertain": list(self.joint.names), "distributions": self.joint.describe(),
                "correlation": self.joint.to_dict()["correlation"] or "none", "parameters": self.problem.describe(),
                "parameter_units": self.problem.units(), "brakevib_version": __version__}  # fmt: skip

    def headline(self, without: tuple[str, ...] = ()) -> str:
        """The system and the parameters set at the command line, for titles."""
        from .stability import _headline

        return _headline(self.problem, self.given, without)

    def title(self, without: tuple[str, ...] = ()) -> str:
        """A figure's title: the headline and the uncertain parameters."""
        return f"{self.headline(without)}\nuncertain: {'; '.join(self.joint.describe())}"

    def not_uncertain(self, name: str, option: str) -> str:
        """The canonical name of quantity ``name``, refused if it has a distribution."""
        self.problem.check_name(name)
        canonical = self.system.quantity(name).name
        if canonical in self.joint.names:
            raise ParameterError(f"{option} {name}: {canonical} is uncertain (it has a distribution); "
                                 f"{option} another quantity, or fix it")  # fmt: skip
        return canonical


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


def _point(run: Run, critical, range_, sensitivity, surrogate, engine: Engine, plot, as_json) -> None:
    from ..uq.cea import probability_unstable, summary
    from ..uq.chunked import point_spec

    problem, system = run.problem, run.system
    output = engine.output
    if critical is not None:
        critical = run.not_uncertain(critical, "--critical")
    ran = None
    if engine.chunked:
        spec = point_spec(system, run.given.values, run.given.options, run.joint, run.samples, run.method, run.seed)
        found, ran = engine.run(spec, "uq point", as_json)
        point = spec.point(found, run.level)
    else:
        point = probability_unstable(system, run.given.values, run.given.options, run.joint, run.samples, run.method,
                                     run.seed, run.level, keep_eigenvalues=True)  # fmt: skip
    _, mode_frequency, mode_growth = point.unstable_modes()
    nominal = _nominal_modes(problem)
    result = {
        **point.to_dict(),
        **run.header(),
        "nominal": nominal,
        "max_real": summary(point.growth_rate),
        "unstable_modes": {"count": int(mode_frequency.size), "frequency": summary(mode_frequency),
                           "growth_rate": summary(mode_growth)},
    }  # fmt: skip
    ds = _samples_dataset(run, point, nominal)
    if critical is not None:
        result["critical"] = _critical(run, critical, range_, point, ds)
    if sensitivity is not None:
        bounds = None if critical is None else (critical, *result["critical"]["range"])
        result["sensitivity"] = _sensitivity(run, sensitivity, ds, critical=bounds)
    if surrogate is not None:
        result["surrogate"] = _surrogate(run, *surrogate, point, ds)
    if ran is not None:
        result["run"] = ran
    _write(run, ds, output, plot, result, title=run.title(), group="samples")
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
        return
    from .console import console

    console = console()
    rate, freq = _in(system.rate_unit), _in(system.frequency_unit)
    console.print(f"{run.headline()}; uncertain: {'; '.join(run.joint.describe())}")
    kind = "Sobol" if run.method == "sobol" else "random"
    console.print(f"probability that steady sliding is unstable: {point.probability:.4g} "
                  f"({100 * run.level:g} % interval {point.ci[0]:.4g} .. {point.ci[1]:.4g}; {point.unstable_count} of "
                  f"{point.samples} {kind} samples, seed {run.seed})")  # fmt: skip
    console.print(f"nominal parameters: {'unstable' if nominal['unstable'] else 'stable'}, largest real part "
                  f"{nominal['max_real']:.4g}{rate} at {nominal['frequency']:.2f}{freq}")  # fmt: skip
    stats = result["max_real"]
    console.print(f"largest real part over the samples: mean {stats['mean']:.4g}{rate}, 5 % .. 95 % "
                  f"{stats['q05']:.4g} .. {stats['q95']:.4g}{rate}")  # fmt: skip
    modes = result["unstable_modes"]
    if modes["count"]:
        f, g = modes["frequency"], modes["growth_rate"]
        console.print(f"unstable modes ({modes['count']} in {point.unstable_count} samples): frequency "
                      f"{f['min']:.2f} .. {f['max']:.2f}{freq} (median {f['median']:.2f}), growth rate median "
                      f"{g['median']:.4g}{rate}, 95 % quantile {g['q95']:.4g}{rate}")  # fmt: skip
    if "critical" in result:
        c = result["critical"]
        unit = _in(c["unit"])
        if c["distribution"] is None:
            console.print(f"critical {c['quantity']}: none of the samples crosses in {c['range'][0]:g} .. "
                          f"{c['range'][1]:g}{unit}")  # fmt: skip
        else:
            d = c["distribution"]
            nom = "none" if c["nominal"] is None else f"{c['nominal']:.6g}{unit}"
            console.print(f"critical {c['quantity']} (nominal {nom}): mean {d['mean']:.6g}{unit}, std "
                          f"{d['std']:.4g}{unit}, 5 % .. 95 % {d['q05']:.6g} .. {d['q95']:.6g}{unit}; "
                          f"{c['found']} of {c['samples']} samples cross in the range, {c['stable_throughout']} "
                          f"stable throughout")  # fmt: skip
    if ran is not None and engine.store is not None:
        console.print(f"chunks: {ran['chunks']} ({ran['computed']} computed, {ran['skipped']} already in the store)")
    _print_sensitivity(console, result.get("sensitivity"))
    if "surrogate" in result:
        f = result["surrogate"]
        unit = _in(f["unit"])
        indices = ", ".join(f"{n} S1 {v['S1']:.3g} ST {v['ST']:.3g}" for n, v in f["indices"].items())
        console.print(f"polynomial chaos of order {f['order']} ({f['terms']} terms) of the {f['long_name']}, fitted on "
                      f"{f['fitted']} simulated samples: relative error {f['validation_error']:.3g} on the "
                      f"{f['held_out']} held out; mean {f['mean']:.4g}{unit}, std {f['std']:.4g}{unit}; {indices}")  # fmt: skip
    _print_written(console, output, plot)


def _in(unit: str) -> str:
    return f" {unit}" if unit else ""


def _nominal_modes(problem) -> dict:
    analysis = problem.modes()
    worst = analysis.least_stable
    return {"unstable": not analysis.stable, "max_real": analysis.max_real, "frequency": worst.frequency_hz}


def _samples_dataset(run: Run, point, nominal: dict):
    """Every sample on a ``sample`` dimension (:meth:`~brakevib.uq.cea.UQPoint.to_dataset`),
    with each law and the nominal parameters' largest real part for the figure."""
    ds = point.to_dataset(run.system, attrs=run.attrs())
    ds["growth_rate"].attrs.update(nominal=nominal["max_real"], threshold=0.0)
    for d in run.joint.marginals:
        ds[d.name].attrs["distribution"] = d.describe()
    return ds


def _critical(run: Run, name: str, range_, point, ds) -> dict:
    """Each sample's critical value of ``name`` (added to ``ds``) and its distribution,
    with the nominal parameters' (``stability.critical_value``, the single-point path)."""
    import numpy as np

    from ..stability import critical_value
    from ..uq.cea import critical_values, sample_vectors, summary
    from .stability import _parse_bounds, default_range

    problem, system = run.problem, run.system
    low, high = _parse_bounds(problem, name, range_ or default_range(problem, name), "--range")
    P = sample_vectors(system, run.given.values, run.given.options, run.joint.names, point.X)
    found = critical_values(system, name, P, low, high)
    nominal = critical_value(problem, name, low, high).critical_value
    quantity = system.quantity(name)
    long = f"critical {quantity.long_name or name}"
    ds["critical_value"] = ("sample", found.value,
                            {"units": found.unit, "long_name": long, "quantity": name,
                             "nominal": float("nan") if nominal is None else nominal})  # fmt: skip
    ds["critical_frequency"] = ("sample", found.frequency, {"units": system.frequency_unit,
                                                            "long_name": "frequency of the mode at the critical value"})
    return {**found.to_dict(), "nominal": nominal, "distribution": summary(found.value),
            "unstable_throughout": int((~found.stable_throughout & ~np.isfinite(found.value)).sum())}  # fmt: skip


SENSITIVITY_KEYS = {"sobol": ("S1", "S1_conf", "ST", "ST_conf"), "morris": ("mu", "mu_star", "mu_star_conf", "sigma",
                                                                          "rank")}  # fmt: skip
"""The variables of each sensitivity method that go into the command's Dataset and JSON."""


def _sensitivity(run: Run, method: str, ds, *, critical: tuple | None = None, axes: list | None = None) -> dict:
    """Sobol indices or Morris screening (:mod:`brakevib.uq.sensitivity`) of one output of
    the CEA at the joint's samples: the largest real part at the point, else with
    ``critical`` = (quantity, low, high) its critical value, else with the map's ``axes``
    the unstable fraction of the map; its variables are added to ``ds`` on a
    ``parameter`` dimension."""
    from ..uq.sensitivity import morris_screening, sobol_indices, stability_model

    system = run.system
    model = stability_model(system, run.joint, run.given.values, run.given.options, map=axes, critical=critical)
    if axes is not None:
        output, unit, long = "unstable_fraction", "", "unstable fraction of the map"
    elif critical is not None:
        quantity = system.quantity(critical[0])
        output, unit = f"critical_{quantity.name}", quantity.display_unit
        long = f"critical {quantity.long_name or quantity.name}"
    else:
        output, unit, long = "max_real", system.rate_unit, "largest real part"

    def outputs(X):
        found = model(X)
        if axes is None:
            return {output: found[output]}
        # the map's indicator at every point too: its indices say which parameter drives it where
        return {output: found["unstable_map"].mean(axis=(1, 2)), "unstable_map": found["unstable_map"]}

    grid = None if axes is None else {axes[1][0]: axes[1][1], axes[0][0]: axes[0][1]}
    analyse = sobol_indices if method == "sobol" else morris_screening
    results = analyse(outputs, run.joint, run.samples, seed=run.seed, level=run.level, output_coords=grid)
    if not isinstance(results, dict):
        results = {output: results}
    found = results[output]
    keys = SENSITIVITY_KEYS[method]
    for key in keys:
        ds[key] = found[key]
        ds[key].attrs.update(output=long, output_variable=output)
        if key in ("mu", "mu_star", "mu_star_conf", "sigma"):
            ds[key].attrs["units"] = unit
        if "unstable_map" in results:
            ds[f"map_{key}"] = results["unstable_map"][key]
            ds[f"map_{key}"].attrs.update(output="instability indicator at each point of the map",
                                          output_variable="unstable")  # fmt: skip
    ds.attrs.update(sensitivity=method, sensitivity_output=output, sensitivity_runs=int(found.attrs["model_runs"]))
    names = [str(n) for n in found["parameter"].values]
    return {**found.attrs, "method": method, "estimator": found.attrs["method"], "output": output, "long_name": long,
            "unit": unit,
            "mean": float(found["mean"]), "variance": float(found["variance"]),
            "indices": {n: {k: found[k].values[i].item() for k in keys} for i, n in enumerate(names)}}  # fmt: skip


def _print_sensitivity(console, info) -> None:
    if info is None:
        return
    from rich.table import Table

    keys = SENSITIVITY_KEYS[info["method"]]
    what = "Sobol indices" if info["method"] == "sobol" else "Morris screening (per unit of quantile)"
    table = Table(title=f"{what} of the {info['long_name']}, {info['model_runs']} runs, {100 * info['level']:g} % "
                        "intervals")  # fmt: skip
    table.add_column("parameter")
    for key in keys:
        table.add_column(key, justify="right")
    for name, row in info["indices"].items():
        table.add_row(name, *(f"{row[k]:.3g}" if isinstance(row[k], float) else str(row[k]) for k in keys))
    console.print(table)


def _surrogate(run: Run, which: str, order: int, simulation: dict, point, ds) -> dict:
    """A polynomial chaos (:func:`brakevib.uq.surrogate.fit_polynomial_chaos`) of a
    simulated quantity at the point's samples, one ensemble run of them
    (:func:`~brakevib.uq.surrogate.ensemble_model`); the simulated values are added to
    ``ds`` and the chaos's Sobol indices as ``surrogate_S1``, ``surrogate_ST``."""
    import numpy as np

    from ..units import to_si
    from ..uq.surrogate import ensemble_model, fit_polynomial_chaos

    system = run.system
    times = {k: None if simulation[k] is None else to_si(simulation[k], name=k, si_unit=system.time_unit)
             for k in ("duration", "transient", "dt")}  # fmt: skip
    key, long = SURROGATE_OUTPUTS[which]
    model = ensemble_model(system, run.joint, run.given.values, run.given.options, coordinate=simulation["coordinate"],
                           lyapunov_every=LYAPUNOV_EVERY if which == "lyapunov" else 0, **times)  # fmt: skip
    y = model(point.X)[key]
    pce = fit_polynomial_chaos(point.X, y, run.joint, order, holdout=0.2, seed=run.seed)
    unit = system.state_unit(model.coordinate) if which == "amplitude" else system.rate_unit
    if which == "amplitude":
        long = f"amplitude of {model.coordinate} after the transient"
    ds[key] = ("sample", y, {"units": unit, "long_name": long})
    sobol = pce.sobol
    for index in ("S1", "ST"):
        ds[f"surrogate_{index}"] = ("parameter", sobol[index].values,
                                    {"long_name": f"{sobol[index].attrs['long_name']} of the {long}"})
    names = list(pce.names)
    ds.coords["parameter"] = names
    return {"output": key, "long_name": long, "unit": unit, "order": order, "terms": int(pce.indices.shape[0]),
            "fitted": pce.fitted, "held_out": pce.held_out, "validation_error": float(pce.validation_error),
            "mean": float(pce.mean), "std": float(np.sqrt(pce.variance)),
            "simulated": {"mean": float(np.mean(y)), "std": float(np.std(y, ddof=1))},
            "settings": {"duration": model.duration, "transient": model.transient, "dt": model.dt,
                         "coordinate": model.coordinate, "time_unit": system.time_unit},
            "indices": {n: {"S1": float(sobol["S1"].values[i]), "ST": float(sobol["ST"].values[i])}
                        for i, n in enumerate(names)}}  # fmt: skip


def _write(run: Run, ds, output, plot, result: dict, title: str, group: str = "map") -> None:
    from ..results import save

    if output is not None and output.suffix.lower() == ".zarr":
        from ..ensemble.store import write_group

        write_group(ds, output, group)
    elif output is not None:
        save(ds, output)
    if plot is not None:
        from ..plots.uq import uq_figure

        uq_figure(ds, plot, title=title)
    result.update(output=None if output is None else str(output), plot=None if plot is None else str(plot))


def _print_written(console, output, plot) -> None:
    for label, path in (("results", output), ("figure", plot)):
        if path is not None:
            console.print(f"{label} written to {path}")


def _thresholds(values, probability, levels=(0.05, 0.5, 0.95)) -> list[str]:
    """For one row of a map: the first value where the probability reaches each level."""
    import numpy as np

    out = []
    for level in levels:
        reached = np.flatnonzero(probability >= level)
        out.append(f"{values[reached[0]]:g}" if reached.size else "-")
    return out


def _map(run: Run, maps, sensitivity, engine: Engine, plot, as_json) -> None:
    import numpy as np

    from ..stability import stability_map
    from ..uq.chunked import map_dataset, map_spec

    system, problem = run.system, run.problem
    (q1, values1), (q2, values2) = (_parse_map(system, m) for m in maps)
    name1, name2 = (run.not_uncertain(q.name, "--map") for q in (q1, q2))
    if name1 == name2:
        raise ParameterError(f"--map {name1} twice: map two different quantities")
    spec = map_spec(system, [(name1, values1), (name2, values2)], run.given.values, run.given.options, run.joint,
                    run.samples, run.method, run.seed)  # fmt: skip
    found, ran = engine.run(spec, "uq map", as_json)
    ds = map_dataset(system, spec, found, run.level, run.attrs())
    output = engine.output
    nominal = stability_map(problem, (name1, values1), (name2, values2))
    ds["nominal_boundary"] = nominal["boundary"].rename(crossing="nominal_crossing")
    ds["nominal_boundary"].attrs["long_name"] = f"critical {name1} of the nominal parameters (max_real = 0)"
    ds["nominal_max_real"] = nominal["max_real"]
    ds["nominal_max_real"].attrs["long_name"] = "largest real part of the nominal parameters"
    ds = ds.assign_coords(nominal_crossing=np.arange(ds.sizes["nominal_crossing"]))
    probability = ds["probability"].values
    result = {
        **run.header(),
        "parameters": [name1, name2],
        "units": [problem.unit(name1), problem.unit(name2)],
        "shape": [int(ds.sizes[name2]), int(ds.sizes[name1])],
        name1: values1.tolist(),
        name2: values2.tolist(),
        "probability": probability.tolist(),
        "probability_range": [float(probability.min()), float(probability.max())],
        "points_certainly_stable": int((ds["unstable_count"].values == 0).sum()),
        "points_certainly_unstable": int((ds["unstable_count"].values == run.samples).sum()),
        "run": ran,
    }
    if sensitivity is not None:
        result["sensitivity"] = _sensitivity(run, sensitivity, ds, axes=[(name1, values1), (name2, values2)])
    _write(run, ds, output, plot, result, title=run.title(without=(name1, name2)))
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
        return
    from rich.table import Table

    from .console import console

    console = console()
    table = Table(title=f"probability of instability over {name1} x {name2}, {run.samples} samples a point "
                        f"({'; '.join(run.joint.describe())})")  # fmt: skip
    unit1 = f" [{problem.unit(name1)}]" if problem.unit(name1) else ""
    table.caption = (f"entries: the least {name1}{unit1} where the probability p of instability reaches the level; "
                     f"nominal: where the nominal parameters' largest real part crosses 0")  # fmt: skip
    table.add_column(f"{name2}{' [' + problem.unit(name2) + ']' if problem.unit(name2) else ''}", justify="right")
    for level in ("5 %", "50 %", "95 %"):
        table.add_column(f"p >= {level}", justify="right")
    table.add_column("nominal", justify="right")
    for b, row, crossings in zip(values2, probability, ds["nominal_boundary"].values):
        shown = ", ".join(f"{x:.6g}" for x in crossings[np.isfinite(crossings)]) or "-"
        table.add_row(f"{b:g}", *_thresholds(values1, row), shown)
    console.print(table)
    console.print(f"probability over the map {result['probability_range'][0]:.4g} .. "
                  f"{result['probability_range'][1]:.4g}: 0 at {result['points_certainly_stable']} of "
                  f"{probability.size} points (every sample stable), 1 at {result['points_certainly_unstable']} "
                  "(every sample unstable)")  # fmt: skip
    if engine.store is not None:
        console.print(f"chunks: {ran['chunks']} ({ran['computed']} computed, {ran['skipped']} already in the store)")
    _print_sensitivity(console, result.get("sensitivity"))
    _print_written(console, output, plot)
