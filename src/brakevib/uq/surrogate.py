"""Surrogates of dear outputs: polynomial chaos fitted by least squares on a sample, with
its error on a held-out part, and the Sobol indices its coefficients hold.

A polynomial chaos expansion (Wiener 1938; Xiu & Karniadakis 2002) writes an output as

    y(x) ~ sum_a c_a Psi_a(x),   Psi_a(x) = prod_i phi^(i)_{a_i}(x_i),

over the multi-indices ``a`` of total degree <= ``order``, each ``phi^(i)_k`` the degree-k
polynomial orthonormal under input i's law (chaospy's three-term recurrence: Legendre
for a uniform input, Hermite for a normal one, discretised Stieltjes for the others).
The coefficients come from least squares on the fitted samples (point collocation,
Hosder, Walters & Balch 2007; ``fit`` samples at least the number of terms, twice that
advised). The basis is orthonormal, so the mean is ``c_0``, the variance the sum of the
other ``c_a^2``, and the Sobol indices are sums of squares (Sudret 2008): S1_i over the
``a`` with only ``a_i > 0``, ST_i over all ``a`` with ``a_i > 0``.

The held-out part (``holdout`` of the samples, at random by ``seed``) is not fitted; the
``validation_error`` is the RMS of the surrogate's error there divided by the standard
deviation of the output there (0: exact; 1: no better than the mean).

:func:`ensemble_model` is a model function of simulated quantities: the amplitude of a
coordinate after the transient (stick-slip, a limit cycle) and the largest Lyapunov
exponent of each sample, all samples in one ensemble run
(:func:`~brakevib.ensemble.run.run_ensemble`), for the surrogate or for
:func:`~brakevib.uq.sensitivity.sobol_indices` directly.

References: Sudret (2008), Reliab. Eng. Syst. Saf. 93, 964-979; Xiu & Karniadakis (2002),
SIAM J. Sci. Comput. 24, 619-644; Hosder, Walters & Balch (2007), AIAA 2007-1939;
Feinberg & Langtangen (2015), chaospy, J. Comput. Sci. 11, 46-57.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import xarray as xr

from ..errors import ParameterError


def _chaospy_marginal(marginal):
    """The chaospy distribution of one of :class:`~brakevib.uq.distributions.Joint`'s
    marginals (the parametrisations of :data:`~brakevib.uq.distributions.KINDS`)."""
    import chaospy

    a = tuple(float(x) for x in marginal.args)
    if marginal.kind == "uniform":
        return chaospy.Uniform(a[0], a[1])
    if marginal.kind == "normal":
        return chaospy.Normal(a[0], a[1])
    if marginal.kind == "lognormal":  # log X ~ N(log median, sigma^2)
        return chaospy.LogNormal(math.log(a[0]), a[1])
    if marginal.kind == "truncnormal":
        return chaospy.TruncNormal(lower=a[2], upper=a[3], mu=a[0], sigma=a[1])
    raise ParameterError(f"polynomial chaos of {marginal.name}: no basis for a {marginal.kind} law")


def multi_indices(dimension: int, order: int) -> np.ndarray:
    """Every multi-index of ``dimension`` entries and total degree <= ``order``, by degree
    (the constant first), (terms, dimension)."""
    found = [a for a in itertools.product(range(order + 1), repeat=dimension) if sum(a) <= order]
    found.sort(key=lambda a: (sum(a), tuple(-x for x in a)))
    return np.array(found, dtype=int).reshape(-1, dimension)


@dataclass(frozen=True)
class PolynomialChaos:
    """A fitted expansion (module docstring): ``names`` of its inputs, ``indices`` (terms,
    d), ``coefficients`` (terms,) or (terms, outputs); its ``validation_error`` on the
    ``held_out`` samples it was not fitted on (NaN without any), ``fitted`` samples."""

    names: tuple[str, ...]
    order: int
    indices: np.ndarray = field(repr=False)
    coefficients: np.ndarray = field(repr=False)
    validation_error: float | np.ndarray
    fitted: int
    held_out: int
    bases: tuple = field(repr=False, compare=False, default=())

    def basis(self, X: np.ndarray) -> np.ndarray:
        """The basis at ``X`` (n, d), SI: (n, terms)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != len(self.names):
            raise ParameterError(f"the surrogate takes {len(self.names)} inputs ({', '.join(self.names)}), "
                                 f"got {X.shape[1]} columns")  # fmt: skip
        Phi = np.ones((X.shape[0], self.indices.shape[0]))
        for i, polynomials in enumerate(self.bases):
            values = np.asarray(polynomials(X[:, i]), dtype=float).reshape(self.order + 1, X.shape[0])  # (order+1, n)
            Phi *= values[self.indices[:, i]].T
        return Phi

    def predict(self, X: np.ndarray) -> np.ndarray:
        """The surrogate's output at ``X`` (n, d), SI: (n,) or (n, outputs)."""
        return self.basis(X) @ self.coefficients

    __call__ = predict

    @property
    def mean(self):
        return self.coefficients[0]

    @property
    def variance(self):
        return np.sum(self.coefficients[1:] ** 2, axis=0)

    @property
    def sobol(self) -> xr.Dataset:
        """First-order and total Sobol indices from the coefficients (Sudret 2008): ``S1``,
        ``ST`` over ``parameter`` (and ``output`` for several outputs), the ``mean`` and
        ``variance``; NaN for an output without variance."""
        c2 = self.coefficients.reshape(self.indices.shape[0], -1) ** 2
        var = c2[1:].sum(axis=0)
        active = self.indices > 0
        only = active & (active.sum(axis=1, keepdims=True) == 1)
        with np.errstate(divide="ignore", invalid="ignore"):
            S1 = np.stack([c2[only[:, i]].sum(axis=0) for i in range(len(self.names))]) / var
            ST = np.stack([c2[active[:, i]].sum(axis=0) for i in range(len(self.names))]) / var
        several = self.coefficients.ndim == 2
        dims = ("parameter", "output") if several else ("parameter",)

        def shaped(a):
            return a if several else a[:, 0]

        coords = {"parameter": list(self.names)}
        if several:
            coords["output"] = np.arange(c2.shape[1])
        data = {
            "S1": (dims, shaped(S1), {"long_name": "first-order Sobol index, from the chaos coefficients"}),
            "ST": (dims, shaped(ST), {"long_name": "total Sobol index, from the chaos coefficients"}),
            "mean": (dims[1:], np.asarray(self.mean), {"long_name": "mean of the output (the constant term)"}),
            "variance": (dims[1:], var if several else var[0], {"long_name": "variance of the output"}),
        }
        return xr.Dataset(data, coords=coords, attrs={"method": "polynomial chaos (Sudret 2008)", "order": self.order,
                                                      "fitted": self.fitted, "held_out": self.held_out})  # fmt: skip


def fit_polynomial_chaos(X: np.ndarray, y: np.ndarray, joint, order: int, holdout: float = 0.2,
                         seed: int = 0) -> PolynomialChaos:  # fmt: skip
    """The polynomial chaos of total degree ``order`` in ``joint``'s inputs (independent:
    a correlation is refused) fitted by least squares to the outputs ``y`` (n,) or (n, k)
    at the samples ``X`` (n, d), SI, all but a random ``holdout`` fraction of them (``seed``),
    on which the ``validation_error`` is measured (module docstring)."""
    import chaospy

    X = np.atleast_2d(np.asarray(X, dtype=float))
    y = np.asarray(y, dtype=float)
    marginals = tuple(joint.marginals)
    names = tuple(m.name for m in marginals)
    correlation = getattr(joint, "correlation", None)
    if correlation is not None and np.any(np.asarray(correlation) != np.eye(len(names))):
        raise ParameterError("polynomial chaos needs independent inputs: the joint law is correlated; drop the "
                             "correlation")  # fmt: skip
    if X.shape[1] != len(names):
        raise ParameterError(f"samples of {X.shape[1]} columns for {len(names)} uncertain inputs ({', '.join(names)})")
    if y.shape[0] != X.shape[0] or y.ndim not in (1, 2):
        raise ParameterError(f"outputs of shape {y.shape} for {X.shape[0]} samples: expected ({X.shape[0]},) or "
                             f"({X.shape[0]}, outputs)")  # fmt: skip
    finite = np.isfinite(X).all(axis=1) & np.isfinite(y.reshape(len(y), -1)).all(axis=1)
    if not finite.all():
        raise ParameterError(f"{int((~finite).sum())} of {len(y)} samples have a non-finite input or output: fit on "
                             "the others")  # fmt: skip
    if int(order) != order or order < 0:
        raise ParameterError(f"order = {order!r}: must be a whole number >= 0")
    if not 0 <= holdout < 1:
        raise ParameterError(f"holdout = {holdout!r}: the held-out fraction must lie in [0, 1)")
    order = int(order)
    indices = multi_indices(len(names), order)
    n = X.shape[0]
    n_out = int(round(holdout * n))
    n_fit = n - n_out
    if n_fit < indices.shape[0]:
        raise ParameterError(f"{n_fit} fitted samples for the {indices.shape[0]} terms of order {order} in "
                             f"{len(names)} inputs: give at least {indices.shape[0]} (twice that is advised), or "
                             "lower the order")  # fmt: skip
    bases = tuple(chaospy.generate_expansion(order, _chaospy_marginal(m), normed=True) for m in marginals)
    order_of = np.random.default_rng(seed).permutation(n)
    fit, held = order_of[:n_fit], order_of[n_fit:]
    draft = PolynomialChaos(names, order, indices, np.zeros(indices.shape[0]), math.nan, n_fit, n_out, bases)
    coefficients = np.linalg.lstsq(draft.basis(X[fit]), y[fit], rcond=None)[0]
    error: float | np.ndarray = math.nan
    if n_out >= 2:
        truth = y[held]
        miss = draft.basis(X[held]) @ coefficients - truth
        with np.errstate(divide="ignore", invalid="ignore"):
            error = np.sqrt(np.mean(miss**2, axis=0)) / np.std(truth, axis=0)
        error = float(error) if np.ndim(error) == 0 else error
    return PolynomialChaos(names, order, indices, coefficients, error, n_fit, n_out, bases)


# -- simulated outputs -------------------------------------------------------------------


@dataclass(frozen=True)
class EnsembleModel:
    """A model function (``model(X) -> {name: array}``) of simulated quantities at samples
    ``X`` (n, d) of the quantities ``names`` (SI): one ensemble run of every sample
    (:func:`ensemble_model`)."""

    system: object
    names: tuple[str, ...]
    values: Mapping[str, float] | None
    options: Mapping[str, object] | None
    duration: float
    dt: float
    transient: float
    coordinate: str
    initial: str | None = None
    lyapunov_every: int = 0
    switching: bool | None = None
    threads: int | None = None

    def __call__(self, X: np.ndarray) -> dict[str, np.ndarray]:
        from ..ensemble.run import Reducer, run_ensemble
        from ..model.contacts import integration_of
        from ..model.friction import FrictionLaw
        from ..sweep.ensemble import start_state
        from .cea import sample_vectors

        system = self.system
        P = sample_vectors(system, self.values, self.options, self.names, X)
        Z0 = np.stack([start_state(system, p, self.initial) for p in P])
        n_steps, n_transient = int(round(self.duration / self.dt)), int(round(self.transient / self.dt))
        k = system.state_names.index(self.coordinate)
        reducer = Reducer(transient=n_transient, observables=(tuple(float(i == k) for i in range(system.dimension)),),
                          lyapunov_every=self.lyapunov_every, lyapunov_blocks=4 if self.lyapunov_every else 1,
                          lyapunov_method="tangent" if self.lyapunov_every else "two-trajectory")  # fmt: skip
        switching = self.switching
        if switching is None:
            law = dict(self.options or {}).get("friction")
            law = FrictionLaw.named(law) if isinstance(law, str) else law
            switching = integration_of(system, P[0], law).switching
        result = run_ensemble(system, P, Z0, self.dt, n_steps, reducer, switching=switching, threads=self.threads)
        if (result.status >= 0).any():
            i = int(np.argmax(result.status >= 0))
            raise ParameterError(f"sample {i} ({', '.join(f'{n}={x:g}' for n, x in zip(self.names, X[i]))}) left "
                                 f"the box at t = {result.diverged_at[i]:g}: no amplitude")  # fmt: skip
        r = result.ranges[:, 0]
        out = {"amplitude": 0.5 * (np.maximum(r[:, 1], r[:, 3]) - np.minimum(r[:, 0], r[:, 2]))}
        if self.lyapunov_every:
            out["largest_lyapunov"] = result.largest_lyapunov
        return out


def ensemble_model(system, joint, values: Mapping[str, float] | None = None,
                   options: Mapping[str, object] | None = None, *, duration: float | None = None,
                   dt: float | None = None, transient: float | None = None, coordinate: str | None = None,
                   initial: str | None = None, lyapunov_every: int = 0, switching: bool | None = None,
                   threads: int | None = None) -> EnsembleModel:  # fmt: skip
    """Simulated outputs of ``system`` at each sample of ``joint``'s quantities over the
    base ``values`` and ``options`` (as ``brakevib ensemble`` takes them), one ensemble
    run of ``duration`` (transient included; default the system's ensemble settings,
    :attr:`~brakevib.model.system.RunSettings.ensemble`) in RK4 steps of ``dt`` from
    ``initial`` (:func:`~brakevib.sweep.ensemble.start_state`), the contacts switching
    where the friction treatment does: ``amplitude``, half the range of ``coordinate``
    (default the system's) after the ``transient``, and with ``lyapunov_every`` > 0
    steps ``largest_lyapunov`` (the tangent method, renormalised that often)."""
    names = tuple(m.name for m in joint.marginals)
    step, length, settle = system.settings.ensemble
    coordinate = coordinate or system.settings.coordinate
    if coordinate not in system.state_names:
        raise ParameterError(f"unknown coordinate {coordinate!r}; states of {system.name}: "
                             f"{', '.join(system.state_names)}")  # fmt: skip
    dt, duration, transient = (float(step if dt is None else dt), float(length if duration is None else duration),
                               float(settle if transient is None else transient))  # fmt: skip
    finite = all(map(math.isfinite, (dt, duration, transient)))
    if not (finite and dt > 0 and duration > transient + dt and transient >= 0):
        raise ParameterError(f"duration {duration:g} must exceed the transient {transient:g} by a step ({dt:g}) "
                             "or more")  # fmt: skip
    return EnsembleModel(system, names, values, options, duration, dt, transient, coordinate, initial,
                         int(lyapunov_every), switching, threads)  # fmt: skip
