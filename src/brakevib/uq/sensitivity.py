"""Global sensitivity of a model's outputs to its uncertain inputs: Sobol indices and
Morris screening, on any model function ``f(X (n, d)) -> Y (n, ...)``.

The inputs are a :class:`~brakevib.uq.distributions.Joint` (its marginals' inverse CDFs
map a design on the unit cube to SI values) or a SALib problem dict
(``names``, ``bounds``, optional ``dists``: SALib's own scaling). Both methods sample the
unit cube with SALib and hand the model the mapped values; the model is called once, on
the whole design, and may return several outputs at once (a mapping of name to array),
so that a CEA per sample serves the largest real part, the critical pressure and the
instability indicator of every point of a map in one pass (:func:`stability_model`).

* :func:`sobol_indices`: first-order and total indices S1, ST of each input on each output
  from Saltelli's design (the Sobol sequence, scrambled; ``n (d + 2)`` model runs), the
  estimators of Saltelli et al. (2010) for S1 and of Jansen (1999) for ST, with
  bootstrap confidence intervals, by :func:`SALib.analyze.sobol.analyze`.
* :func:`morris_screening`: the elementary effects of Morris (1991) on ``trajectories``
  one-at-a-time paths through a grid of ``levels`` levels, ranked by mu* (Campolongo,
  Cariboni & Saltelli 2007), by :func:`SALib.analyze.morris.analyze`: cheap
  (``trajectories (d + 1)`` runs) for many inputs, a screening, not a variance share.

Both assume independent inputs: a joint with correlated marginals is refused (Sobol's
variance decomposition is unique only for independent inputs; correlated inputs need
grouping or Shapley effects, not built here).

References: Sobol (2001), Math. Comput. Simul. 55, 271-280; Saltelli, Annoni, Azzini,
Campolongo, Ratto & Tarantola (2010), Comput. Phys. Commun. 181, 259-270; Morris (1991),
Technometrics 33, 161-174; Campolongo, Cariboni & Saltelli (2007), Environ. Model. Softw.
22, 1509-1518; Herman & Usher (2017), SALib, J. Open Source Softw. 2(9), 97.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np
import xarray as xr

from ..errors import ParameterError

Model = Callable[[np.ndarray], "np.ndarray | Mapping[str, np.ndarray]"]
Indices = "xr.Dataset | dict[str, xr.Dataset]"
"""One Dataset for a model of one output, a dict of them by name for a mapping of outputs."""
Coords = "Mapping[str, Sequence] | None"

_OPEN = np.finfo(float).eps
"""How far from 0 and 1 a design point is kept: a normal's quantile of 0 is -inf."""


@dataclass(frozen=True)
class Inputs:
    """The uncertain inputs of an analysis: their ``names`` and ``values(U)``, the SI
    values (n, d) of points ``U`` (n, d) of the unit cube (each column its input's
    quantile level)."""

    names: tuple[str, ...]
    values: Callable[[np.ndarray], np.ndarray]

    @property
    def problem(self) -> dict:
        """The SALib problem of the unit cube these inputs are sampled on."""
        return {"num_vars": len(self.names), "names": list(self.names), "bounds": [[0.0, 1.0]] * len(self.names)}


def inputs_of(joint_or_problem) -> Inputs:
    """The :class:`Inputs` of a :class:`~brakevib.uq.distributions.Joint` (its
    ``transform``: each marginal's inverse CDF; a correlation among them is refused, module
    docstring) or of a SALib problem dict (``names``, ``bounds``, optional ``dists``, scaled
    as SALib scales them)."""
    if isinstance(joint_or_problem, Inputs):
        return joint_or_problem
    if isinstance(joint_or_problem, Mapping):
        problem = dict(joint_or_problem)
        names = tuple(problem.get("names") or ())
        if not names or len(problem.get("bounds") or ()) != len(names):
            raise ParameterError("a SALib problem needs 'names' and one 'bounds' pair per name")

        def scaled(U: np.ndarray) -> np.ndarray:
            from SALib.util import scale_samples

            return scale_samples(np.array(U, dtype=float), dict(problem, num_vars=len(names)))

        return Inputs(names, scaled)
    marginals = tuple(joint_or_problem.marginals)
    correlation = getattr(joint_or_problem, "correlation", None)
    if correlation is not None:
        R = np.asarray(correlation, dtype=float)
        off = R - np.diag(np.diag(R))
        if np.any(off != 0):
            i, j = np.argwhere(off != 0)[0]
            names = [m.name for m in marginals]
            raise ParameterError(f"Sobol and Morris indices need independent inputs: {names[i]} and {names[j]} "
                                 f"are correlated ({R[i, j]:g}); drop the correlation")  # fmt: skip
    names = tuple(m.name for m in marginals)
    if not names:
        raise ParameterError("a sensitivity analysis needs at least one uncertain input")
    return Inputs(names, joint_or_problem.transform)


def _outputs(Y, n_runs: int) -> dict[str, np.ndarray]:
    """The model's outputs by name (one unnamed output: the key ""), each (runs, ...)."""
    named = dict(Y) if isinstance(Y, Mapping) else {"": Y}
    out = {}
    for name, y in named.items():
        y = np.asarray(y, dtype=float)
        if y.ndim == 0 or y.shape[0] != n_runs:
            raise ParameterError(f"the model's output {name or 'Y'} has shape {y.shape}: expected one row per "
                                 f"sample, ({n_runs}, ...)")  # fmt: skip
        bad = ~np.isfinite(y.reshape(n_runs, -1)).all(axis=1)
        if bad.any():
            raise ParameterError(f"the model's output {name or 'Y'} is not finite at {int(bad.sum())} of {n_runs} "
                                 "samples: sensitivity indices need a value at every sample")  # fmt: skip
        out[name] = y
    return out


def _output_coords(shape: tuple[int, ...], output_coords: Mapping[str, Sequence] | None) -> dict:
    """Dimension names and coordinates of an output's trailing ``shape``: ``output_coords``
    in order where their lengths match, else ``output`` (and ``output_1``, ...) numbered."""
    given = list((output_coords or {}).items())
    coords: dict = {}
    for k, size in enumerate(shape):
        if k < len(given) and len(given[k][1]) == size:
            coords[given[k][0]] = np.asarray(given[k][1])
        else:
            coords["output" if k == 0 else f"output_{k}"] = np.arange(size)
    return coords


def _results(inputs: Inputs, outputs: dict[str, np.ndarray], analyse: Callable[[np.ndarray], dict],
             keys: Sequence[str], output_coords, attrs: dict) -> Indices:  # fmt: skip
    """One Dataset per output (variables ``keys``, dims parameter + the output's own) from
    ``analyse(y (runs,)) -> {key: (d,)}`` on each of its columns."""
    d = len(inputs.names)
    done = {}
    for name, y in outputs.items():
        trailing = y.shape[1:]
        columns = y.reshape(y.shape[0], -1)
        found = {key: np.full((d, columns.shape[1]), np.nan) for key in keys}
        for c in range(columns.shape[1]):
            if np.ptp(columns[:, c]) > 0:  # a constant output has no variance to share: NaN
                for key, value in analyse(columns[:, c]).items():
                    found[key][:, c] = value
        coords = _output_coords(trailing, output_coords)
        dims = ("parameter",) + tuple(coords)
        data = {key: (dims, found[key].reshape((d,) + trailing), dict(_DOCS[key])) for key in keys}
        data["mean"] = (tuple(coords), columns.mean(axis=0).reshape(trailing), {"long_name": "mean of the output"})
        data["variance"] = (tuple(coords), columns.var(axis=0).reshape(trailing),
                            {"long_name": "variance of the output over the design"})  # fmt: skip
        done[name] = xr.Dataset(data, coords={"parameter": list(inputs.names), **coords},
                                attrs=dict(attrs, output=name) if name else dict(attrs))  # fmt: skip
    return done if len(done) > 1 or "" not in done else done[""]


_DOCS = {
    "S1": {"long_name": "first-order Sobol index"},
    "S1_conf": {"long_name": "half-width of the bootstrap confidence interval of S1"},
    "ST": {"long_name": "total Sobol index"},
    "ST_conf": {"long_name": "half-width of the bootstrap confidence interval of ST"},
    "mu": {"long_name": "mean elementary effect, per unit of the input's quantile"},
    "mu_star": {"long_name": "mean absolute elementary effect, per unit of the input's quantile"},
    "mu_star_conf": {"long_name": "half-width of the bootstrap confidence interval of mu_star"},
    "sigma": {"long_name": "standard deviation of the elementary effects, per unit of the input's quantile"},
}


def _check(n: int, what: str, at_least: int) -> int:
    if int(n) != n or n < at_least:
        raise ParameterError(f"{what} = {n!r}: must be an integer of at least {at_least}")
    return int(n)


def _check_level(level: float) -> float:
    if not 0 < level < 1:
        raise ParameterError(f"confidence level {level!r}: must lie between 0 and 1")
    return float(level)


def _resampling(seed: int | None) -> int | None:
    """The seed of SALib's bootstrap resamples for ours: SALib draws unseeded for a seed of
    0, so ours + 1 (None: unseeded)."""
    return None if seed is None else int(seed) + 1


def _seed_attr(seed: int | None) -> int:
    return -1 if seed is None else int(seed)


def sobol_design(inputs, n: int, *, seed: int | None = 0) -> tuple[np.ndarray, np.ndarray]:
    """Saltelli's design for first-order and total indices of ``inputs``: the points
    ``U`` (n (d + 2), d) on the unit cube (SALib's scrambled Sobol sequence, seeded) and
    their SI values ``X``; ``n``, the base sample, a power of two (``seed`` None: a fresh
    scramble)."""
    from SALib.sample import sobol as sobol_sample

    inputs = inputs_of(inputs)
    n = _check(n, "the base sample n", 2)
    if n & (n - 1):
        raise ParameterError(f"the base sample n = {n}: must be a power of two for the Sobol sequence "
                             f"(e.g. {1 << n.bit_length()})")  # fmt: skip
    U = sobol_sample.sample(inputs.problem, n, calc_second_order=False, scramble=True, seed=seed)
    U = np.clip(U, _OPEN, 1.0 - _OPEN)
    return U, inputs.values(U)


def sobol_indices(model: Model, inputs, n: int, *, seed: int | None = 0, bootstrap: int = 100, level: float = 0.95,
                  output_coords: Coords = None) -> Indices:  # fmt: skip
    """First-order and total Sobol indices of ``inputs`` (a Joint or a SALib problem, module
    docstring) on the outputs of ``model``, from Saltelli's design of base sample ``n`` (a
    power of two; ``n (d + 2)`` runs of the model, in one call on the whole design,
    :func:`sobol_design`), analysed by :func:`sobol_analysis`.

    ``model(X (runs, d) SI) -> Y``: an array (runs,) or (runs, ...) or a mapping of output
    name to such arrays (every output of one pass). ``output_coords`` (by default the
    model's own attribute of that name) names the outputs' trailing dims."""
    ins = inputs_of(inputs)
    _check(bootstrap, "bootstrap", 2), _check_level(level)  # before a dear model runs
    _, X = sobol_design(ins, n, seed=seed)
    coords = output_coords if output_coords is not None else getattr(model, "output_coords", None)
    return sobol_analysis(ins, model(X), seed=seed, bootstrap=bootstrap, level=level, output_coords=coords)


def sobol_analysis(inputs, Y, *, seed: int | None = 0, bootstrap: int = 100, level: float = 0.95,
                   output_coords: Coords = None) -> Indices:  # fmt: skip
    """The Sobol indices of ``inputs`` from the outputs ``Y`` of a model at the points of
    :func:`sobol_design` (in its order; an array (runs, ...) or a mapping of name to such
    arrays), by :func:`SALib.analyze.sobol.analyze` (first order and total), the bootstrap
    resamples seeded by ``seed``.

    Each output's Dataset has ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` over dims
    ``parameter`` and the output's own (``output_coords`` names them in order where the
    lengths match, else ``output``, numbered), and the output's ``mean`` and ``variance``
    over the design; the ``_conf`` entries are the half-widths of the ``level`` intervals
    from ``bootstrap`` resamples (SALib: the normal quantile times the resamples' standard
    deviation). A constant output (an instability indicator that is 0 at every sample of
    a map point) has no variance to share out: its indices are NaN. One output: a
    Dataset; a mapping: a dict of Datasets by name."""
    from SALib.analyze import sobol as sobol_analyze

    ins = inputs_of(inputs)
    bootstrap = _check(bootstrap, "bootstrap", 2)
    level = _check_level(level)
    d = len(ins.names)
    runs = len(next(iter(Y.values()))) if isinstance(Y, Mapping) else len(Y)
    if runs % (d + 2) or runs < 2 * (d + 2):
        raise ParameterError(f"{runs} model runs are no Saltelli design of {d} inputs (n (d + 2) = n x {d + 2})")
    outputs = _outputs(Y, runs)

    def analyse(y: np.ndarray) -> dict:
        found = sobol_analyze.analyze(ins.problem, y, calc_second_order=False, num_resamples=bootstrap,
                                      conf_level=level, seed=_resampling(seed))  # fmt: skip
        return {key: np.asarray(found[key]) for key in ("S1", "S1_conf", "ST", "ST_conf")}

    attrs = {"method": "Sobol indices, Saltelli's design (SALib)", "base_samples": runs // (d + 2),
             "model_runs": runs, "bootstrap": bootstrap, "level": level, "seed": _seed_attr(seed)}  # fmt: skip
    return _results(ins, outputs, analyse, ("S1", "S1_conf", "ST", "ST_conf"), output_coords, attrs)


def morris_screening(model: Model, inputs, trajectories: int = 20, levels: int = 4, *, seed: int | None = 0,
                     tail: float | None = None, bootstrap: int = 1000, level: float = 0.95,
                     output_coords: Coords = None) -> Indices:  # fmt: skip
    """Morris screening of ``inputs`` (a Joint or a SALib problem) on the outputs of
    ``model`` (as :func:`sobol_indices` takes it): ``trajectories`` one-at-a-time paths on a
    grid of ``levels`` (even) levels per input, ``trajectories (d + 1)`` runs of the model
    in one call.

    The grid's levels are quantiles of each input, evenly spaced from ``tail`` to ``1 -
    tail``; the default, ``1 / (2 levels)``, puts them at the centres of equal-probability
    bins, every one finite for a normal input; ``tail = 0`` is SALib's grid, from bound to
    bound (for bounded inputs only). The elementary effects are per unit of quantile,
    comparable across inputs of any unit. Each output's Dataset: ``mu``, ``mu_star``, ``sigma``, ``mu_star_conf`` (the
    half-width of the ``level`` bootstrap interval) over dims ``parameter`` and the
    output's own, and ``rank`` (1: the largest mu*)."""
    from SALib.analyze import morris as morris_analyze
    from SALib.sample import morris as morris_sample

    ins = inputs_of(inputs)
    trajectories = _check(trajectories, "trajectories", 2)
    levels = _check(levels, "levels", 2)
    if levels % 2:
        raise ParameterError(f"levels = {levels}: must be even (Morris's step of levels / (2 (levels - 1)))")
    bootstrap = _check(bootstrap, "bootstrap", 2)
    level = _check_level(level)
    tail = 0.5 / levels if tail is None else float(tail)
    if not 0 <= tail < 0.5:
        raise ParameterError(f"tail = {tail!r}: the Morris levels' lowest quantile must lie in [0, 0.5)")
    U = morris_sample.sample(ins.problem, trajectories, num_levels=levels, seed=seed)
    X = ins.values(tail + (1.0 - 2.0 * tail) * U)
    infinite = ~np.isfinite(X).all(axis=0)
    if infinite.any():
        raise ParameterError(f"tail = {tail:g} puts a Morris level of {ins.names[int(np.argmax(infinite))]} at an "
                             "infinite value: take tail > 0")  # fmt: skip
    outputs = _outputs(model(X), U.shape[0])
    # SALib divides by its grid's step; in quantile the step is (1 - 2 tail) of that
    per_quantile = 1.0 / (1.0 - 2.0 * tail)

    def analyse(y: np.ndarray) -> dict:
        found = morris_analyze.analyze(ins.problem, U, y, num_resamples=bootstrap, conf_level=level, num_levels=levels,
                                       seed=_resampling(seed))  # fmt: skip
        return {key: per_quantile * np.asarray(found[key], dtype=float) for key in ("mu", "mu_star", "sigma",
                                                                                    "mu_star_conf")}  # fmt: skip

    attrs = {"method": "Morris screening (SALib)", "trajectories": trajectories, "levels": levels, "tail": tail,
             "model_runs": U.shape[0], "bootstrap": bootstrap, "level": level, "seed": _seed_attr(seed)}  # fmt: skip
    coords = output_coords if output_coords is not None else getattr(model, "output_coords", None)
    found = _results(ins, outputs, analyse, ("mu", "mu_star", "sigma", "mu_star_conf"), coords, attrs)
    for ds in found.values() if isinstance(found, dict) else (found,):
        mu_star = np.nan_to_num(ds["mu_star"].values, nan=-math.inf)
        rank = np.argsort(np.argsort(-mu_star, axis=0, kind="stable"), axis=0) + 1
        ds["rank"] = (ds["mu_star"].dims, rank, {"long_name": "rank by mu_star (1: the most influential)"})
    return found


# -- the outputs of a stability analysis, for either method ----------------------------------


@dataclass(frozen=True)
class StabilityModel:
    """A model function (``model(X) -> {name: array}``) of the complex eigenvalue analysis of
    ``system`` at samples ``X`` (n, d) of the quantities ``names`` (SI) over the base
    ``values`` and ``options`` (:func:`~brakevib.uq.cea.sample_vectors`): each sample's
    eigenvalues are computed once and give every output (:func:`stability_model`)."""

    system: object
    names: tuple[str, ...]
    values: Mapping[str, float] | None = None
    options: Mapping[str, object] | None = None
    map: tuple | None = None
    critical: tuple[str, float, float] | None = None
    threads: int | None = None

    def __call__(self, X: np.ndarray) -> dict[str, np.ndarray]:
        from .cea import critical_values, least_stable_of, sample_vectors, spectra, unstable_of

        system = self.system
        P = sample_vectors(system, self.values, self.options, self.names, X)
        lam = spectra(system, P, threads=self.threads)
        out = {"max_real": least_stable_of(lam)[0], "unstable": unstable_of(lam).astype(float)}
        if self.map is not None:
            out["unstable_map"] = self._map_indicators(X)
        if self.critical is not None:
            quantity, low, high = self.critical
            found = critical_values(system, quantity, P, low, high, threads=self.threads)
            out[f"critical_{found.quantity}"] = found.value
        return out

    def _map_indicators(self, X: np.ndarray) -> np.ndarray:
        """(n, len(second values), len(first values)): whether each sample is unstable at
        each point of the map (dims as :func:`~brakevib.uq.cea.probability_map`'s)."""
        from .cea import sample_vectors, spectra, unstable_of

        (q1, values1), (q2, values2) = self._axes()
        out = np.empty((X.shape[0], values2.size, values1.size))
        for i, b in enumerate(values2):
            for j, a in enumerate(values1):
                here = dict(self.values or {}, **{q1.name: q1.to_si(a), q2.name: q2.to_si(b)})
                P = sample_vectors(self.system, here, self.options, self.names, X)
                out[:, i, j] = unstable_of(spectra(self.system, P, threads=self.threads))
        return out

    def _axes(self):
        (name1, values1), (name2, values2) = self.map
        q1, q2 = self.system.quantity(name1), self.system.quantity(name2)
        return (q1, np.asarray(values1, dtype=float)), (q2, np.asarray(values2, dtype=float))

    @property
    def output_coords(self) -> dict:
        """The map's axes (second, first, user units), for the indices' Datasets."""
        if self.map is None:
            return {}
        (q1, values1), (q2, values2) = self._axes()
        return {q2.name: values2, q1.name: values1}


def stability_model(system, joint, values: Mapping[str, float] | None = None,
                    options: Mapping[str, object] | None = None, *, map: Sequence | None = None,
                    critical: tuple[str, float, float] | None = None,
                    threads: int | None = None) -> StabilityModel:  # fmt: skip
    """The outputs of ``brakevib stability`` at each sample of ``joint``'s quantities, as
    one model function for :func:`sobol_indices` and :func:`morris_screening`:
    ``max_real``, the largest real part at the point ``values`` [rate unit], and
    ``unstable``, 1 where steady sliding is unstable there, else 0
    (:func:`~brakevib.uq.cea.unstable_of`: the mean of its indices' Dataset is the
    probability of instability); with ``map = [(name, values), (name, values)]`` (user
    units, as :func:`~brakevib.uq.cea.probability_map` takes them) ``unstable_map``, that
    indicator at every point of the map (samples, second, first); with ``critical =
    (quantity, low, high)`` ``critical_QUANTITY``, each sample's critical value in [low,
    high] (user units, :func:`~brakevib.uq.cea.critical_values`; a sample without one
    makes the indices refuse: widen the range)."""
    names = tuple(joint.names) if hasattr(joint, "names") else tuple(inputs_of(joint).names)
    model = StabilityModel(system, names, values, options, tuple(map) if map is not None else None, critical, threads)
    if map is not None:
        if len(model.map) != 2:
            raise ParameterError(f"a probability map varies two quantities, got {len(model.map)}")
        (q1, _), (q2, _) = model._axes()
        if q1.name == q2.name:
            raise ParameterError(f"map over {q1.name} twice: give two quantities")
        for q in (q1, q2):
            if q.name in names:
                raise ParameterError(f"{q.name} is both uncertain and a map axis: choose one")
    if critical is not None:
        if len(critical) != 3:
            raise ParameterError(f"critical = {critical!r}: expected (quantity, low, high)")
        q = system.quantity(critical[0])
        if q.name in names:
            raise ParameterError(f"{q.name} is both uncertain and the quantity whose critical value is sought: "
                                 "choose one")  # fmt: skip
    return model
