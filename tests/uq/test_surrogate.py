"""Polynomial chaos surrogates (uq/surrogate.py): on the Ishigami function against its
analytic mean, variance and Sobol indices, and on a tiny ensemble of the belt's
stick-slip, whose amplitude is known in closed form, with its Sobol indices against
SALib's on the same model (a second method)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from closed_forms import A, B, ishigami, ishigami_indices

from brakevib.errors import ParameterError
from brakevib.model.belt import BELT
from brakevib.model.friction import FrictionLaw
from brakevib.uq.distributions import Distribution, Joint
from brakevib.uq.sensitivity import sobol_indices
from brakevib.uq.surrogate import _chaospy_marginal, ensemble_model, fit_polynomial_chaos, multi_indices


def test_the_chaos_of_the_ishigami_function_holds_its_analytic_moments_and_indices():
    """Order 10 (286 terms) on 1024 Sobol points, 819 fitted and 205 held out: relative
    RMS error 0.005 there (measured), mean a/2 and variance a^2/8 + b pi^4/5 + b^2 pi^8/18
    + 1/2 within 0.1%, S1 and ST within 1e-3 of the analytic ones (measured: 2e-4)."""
    joint = Joint(tuple(Distribution(f"x{i}", "uniform", (-math.pi, math.pi)) for i in (1, 2, 3)))
    X = joint.sample(1024, "sobol", seed=0)
    pce = fit_polynomial_chaos(X, ishigami(X), joint, order=10, holdout=0.2, seed=0)
    assert (pce.fitted, pce.held_out, pce.indices.shape) == (819, 205, (286, 3))
    assert pce.validation_error < 0.01
    pi4 = math.pi**4
    variance = A * A / 8 + B * pi4 / 5 + B * B * pi4 * pi4 / 18 + 0.5
    assert pce.mean == pytest.approx(A / 2, rel=1e-3) and pce.variance == pytest.approx(variance, rel=1e-3)
    S1, ST = ishigami_indices()
    np.testing.assert_allclose(pce.sobol.S1.values, S1, atol=1e-3)
    np.testing.assert_allclose(pce.sobol.ST.values, ST, atol=1e-3)
    # several outputs at once: 2 f + 1 has the same indices, twice the coefficients but the mean's
    twice = fit_polynomial_chaos(X, np.column_stack([ishigami(X), 2 * ishigami(X) + 1]), joint, order=10)
    np.testing.assert_allclose(twice.coefficients[1:, 1], 2 * pce.coefficients[1:], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(twice.sobol.ST.values, np.column_stack([pce.sobol.ST.values] * 2), rtol=1e-9)
    assert twice.validation_error.shape == (2,) and twice.validation_error[1] == pytest.approx(pce.validation_error)
    # a degree-1 expansion is the regression line: held out, no better than that
    assert fit_polynomial_chaos(X, ishigami(X), joint, order=1).validation_error > 0.8


def test_each_marginal_is_the_same_law_in_chaospy_and_multi_indices_are_by_degree():
    u = np.array([0.01, 0.3, 0.5, 0.9, 0.999])
    for law in (Distribution("k", "uniform", (3.5e7, 4.3e7)), Distribution("mu", "normal", (0.57, 0.02)),
                Distribution("c", "lognormal", (20.0, 0.1)),
                Distribution("m", "truncnormal", (0.4, 0.05, 0.3, 0.5))):  # fmt: skip
        np.testing.assert_allclose(_chaospy_marginal(law).inv(u), law.ppf(u), rtol=1e-9)
    idx = multi_indices(2, 2)
    assert idx.tolist() == [[0, 0], [1, 0], [0, 1], [2, 0], [1, 1], [0, 2]]
    assert len(multi_indices(4, 3)) == math.comb(4 + 3, 3)


# -- a tiny ensemble: the belt's stick-slip ---------------------------------------------------

BELT_BASE = {"m": 1.0, "k": 1.0, "c": 0.0, "N": 1.0, "mu_m": 0.3}


def belt_amplitude(X: np.ndarray) -> np.ndarray:
    """The stick-slip cycle of the undamped belt under Coulomb friction (kinetic mu_m,
    static mu_s): slipping, the mass swings about q_k = N mu_m / k at omega^2 = k / m on
    the circle through the end of sticking (q_k + Delta, v), Delta = N (mu_s - mu_m) / k;
    half its range is the circle's radius, sqrt(Delta^2 + m v^2 / k)."""
    mu_s, v = X[:, 0], X[:, 1]
    b = BELT_BASE
    return np.sqrt((b["N"] * (mu_s - b["mu_m"]) / b["k"]) ** 2 + b["m"] * v * v / b["k"])


def test_a_chaos_of_the_belts_stick_slip_amplitude_from_a_tiny_ensemble():
    """40 members (mu_s ~ U(0.4, 0.6), belt speed ~ U(0.1, 0.2) m/s), 23 s each in RK4
    steps of 10 ms with stick-slip switching, 10 s of transient, in one ensemble run:
    every amplitude is the closed form within 1e-4 (measured 7e-6); order 4 (15 terms) on
    32 of them, 8 held out: relative RMS error below 0.01 there (measured 0.0013; order 2:
    0.018, 5: 0.0005); its Sobol indices (S1 = 0.866, 0.130; ST = 0.870, 0.134) against
    SALib's on the closed-form amplitude (n = 4096): within SALib's intervals and 0.002
    (measured 8e-5).

    The largest Lyapunov exponent of the same run (tangent method): a stick leaves the
    tangent vector along the flow f only, which over the T = 13 s record grows by
    |f(end)| / |f(start)|; with m = k = 1, |f| = v while sticking and |f| = A while slipping
    (|f|^2 = dq^2 + (q - q_k)^2, the circle), so lambda T is 0 or +-ln(A / v) (measured: to
    3e-12)."""
    joint = Joint((Distribution("mu_s", "uniform", (0.4, 0.6)), Distribution("belt_speed", "uniform", (0.1, 0.2))))
    model = ensemble_model(BELT, joint, BELT_BASE, {"friction": FrictionLaw.of("coulomb")}, duration=23.0, dt=0.01,
                           transient=10.0, coordinate="q", initial="rest", lyapunov_every=10, threads=1)  # fmt: skip
    X = joint.sample(40, "random", seed=2)
    out = model(X)
    exact = belt_amplitude(X)
    np.testing.assert_allclose(out["amplitude"], exact, rtol=1e-4)
    growth = out["largest_lyapunov"] * 13.0
    ratio = np.log(exact / X[:, 1])
    assert np.all(np.min(np.abs(growth - np.stack([0 * ratio, ratio, -ratio])), axis=0) < 1e-9)
    assert 0 < np.sum(np.abs(growth) > 1e-6) < 40  # records ending in either phase: both kinds are checked
    pce = fit_polynomial_chaos(X, out["amplitude"], joint, order=4, holdout=0.2, seed=0)
    assert (pce.fitted, pce.held_out) == (32, 8) and pce.validation_error < 0.01
    salib = sobol_indices(belt_amplitude, joint, 4096, seed=0)
    ours = pce.sobol
    for key in ("S1", "ST"):
        assert np.all(np.abs(ours[key].values - salib[key].values) <= salib[f"{key}_conf"].values)
        np.testing.assert_allclose(ours[key].values, salib[key].values, atol=0.002)


def test_what_the_chaos_refuses():
    joint = Joint((Distribution("x", "uniform", (0.0, 1.0)), Distribution("y", "normal", (0.0, 1.0))))
    X = joint.sample(16, "random", seed=0)
    with pytest.raises(ParameterError, match="13 fitted samples for the 15 terms of order 4 in 2 inputs"):
        fit_polynomial_chaos(X, X[:, 0], joint, order=4)
    with pytest.raises(ParameterError, match="outputs of shape"):
        fit_polynomial_chaos(X, X[:3, 0], joint, order=1)
    bad = X[:, 0].copy()
    bad[3] = np.nan
    with pytest.raises(ParameterError, match="1 of 16 samples have a non-finite"):
        fit_polynomial_chaos(X, bad, joint, order=1)
    correlated = Joint(joint.marginals[1:] + (Distribution("z", "normal", (0.0, 1.0)),),
                       correlation=np.array([[1.0, 0.3], [0.3, 1.0]]))  # fmt: skip
    with pytest.raises(ParameterError, match="independent inputs"):
        fit_polynomial_chaos(X, X[:, 0], correlated, order=1)
