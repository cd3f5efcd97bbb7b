"""Sobol indices and Morris screening (uq/sensitivity.py) against closed forms: the
Ishigami function's analytic indices, and the mode-coupling oscillator of Hoffmann,
Fischer & Gaul (2002), whose flutter boundary mu_c(k3) is known in closed form, so that
the indices of its instability indicator are one-dimensional integrals. Both go through
the same path; only the model function differs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from closed_forms import ishigami, ishigami_indices
from scipy.integrate import quad

from brakevib.errors import ParameterError
from brakevib.model import load_model
from brakevib.model.matrix import read_model
from brakevib.uq.distributions import Distribution, Joint
from brakevib.uq.sensitivity import morris_screening, sobol_analysis, sobol_design, sobol_indices, stability_model

HOFFMANN = Path(__file__).resolve().parents[2] / "examples" / "hoffmann-2dof.toml"


def test_the_ishigami_indices_are_the_analytic_ones_within_the_bootstrap_intervals():
    """n = 2048 (10240 runs), 100 bootstrap resamples: every estimate within its 95%
    interval (half-widths 0.02 to 0.07) and within 0.01 of the exact S1 = 0.3139, 0.4424,
    0 and ST = 0.5576, 0.4424, 0.2437 (measured over seeds 0, 1, 2: errors up to 0.0041;
    the scrambled Sobol points beat the bootstrap's independent-sample intervals)."""
    S1, ST = ishigami_indices()
    np.testing.assert_allclose(S1, [0.3139, 0.4424, 0.0], atol=5e-5)  # SALib's table (its docs)
    np.testing.assert_allclose(ST, [0.5576, 0.4424, 0.2437], atol=5e-5)
    joint = Joint(tuple(Distribution(f"x{i}", "uniform", (-math.pi, math.pi)) for i in (1, 2, 3)))
    ds = sobol_indices(ishigami, joint, 2048, seed=0)
    assert ds.attrs["model_runs"] == 2048 * 5 and list(ds.parameter.values) == ["x1", "x2", "x3"]
    assert np.all(np.abs(ds.S1.values - S1) <= ds.S1_conf.values)
    assert np.all(np.abs(ds.ST.values - ST) <= ds.ST_conf.values)
    np.testing.assert_allclose(ds.S1.values, S1, atol=0.01)
    np.testing.assert_allclose(ds.ST.values, ST, atol=0.01)
    # a SALib problem of the same bounds is the same design through SALib's own scaling
    problem = {"names": ["x1", "x2", "x3"], "bounds": [[-math.pi, math.pi]] * 3}
    X, Y = sobol_design(joint, 256)[1], sobol_design(problem, 256)[1]
    np.testing.assert_allclose(X, Y, rtol=1e-15, atol=0)


# -- the mode-coupling oscillator ----------------------------------------------------------

MU, K3 = (0.4, 0.8), (4.8e5, 5.2e5)


def flutter_boundary():
    """mu_c(k3) of the oscillator's file (tests/model/test_matrix_model.py derives it)."""
    model = read_model(HOFFMANN)
    (k11, k12), (k21, k22) = model.stiffness
    m, c = model.mass[0, 0], model.damping[0, 0]
    return lambda k3: (k12 + ((k11 - k22 - k3) ** 2 + 2 * c * c * (k11 + k22 + k3) / m) / (4 * k21)) / k3


def indicator_indices() -> dict[str, float]:
    """Exact indices of I = 1[mu > mu_c(k3)], mu ~ U(a, b), k3 ~ U(c, d), mu_c falling in
    k3 and inside (a, b) on [c, d]. E[I | k3] = g(k3) = (b - mu_c(k3)) / (b - a), p = E g;
    E[I | mu] = h(mu) = P(mu_c(k3) < mu), so E h^2 = P(mu > max(mu_c(K1), mu_c(K2))) =
    E[g(min(K1, K2))], min(K1, K2) of density 2 (d - k) / (d - c)^2. With V = p (1 - p):
    S1_mu = (E h^2 - p^2) / V, S1_k3 = (E g^2 - p^2) / V, ST_mu = (p - E g^2) / V,
    ST_k3 = (p - E h^2) / V."""
    mu_c = flutter_boundary()
    (a, b), (c, d) = MU, K3
    grid = np.linspace(c, d, 101)
    assert np.all(np.diff(mu_c(grid)) < 0) and a < mu_c(d) < mu_c(c) < b  # the conditions of the formulas

    def g(k):
        return (b - mu_c(k)) / (b - a)

    p = quad(g, c, d, epsabs=0, epsrel=1e-12)[0] / (d - c)
    Eg2 = quad(lambda k: g(k) ** 2, c, d, epsabs=0, epsrel=1e-12)[0] / (d - c)
    Eh2 = quad(lambda k: g(k) * 2 * (d - k) / (d - c) ** 2, c, d, epsabs=0, epsrel=1e-12)[0]
    V = p * (1 - p)
    return {"p": p, "S1_mu": (Eh2 - p * p) / V, "S1_k3": (Eg2 - p * p) / V, "ST_mu": (p - Eg2) / V,
            "ST_k3": (p - Eh2) / V}  # fmt: skip


@pytest.fixture(scope="module")
def oscillator():
    system = load_model(HOFFMANN)
    joint = Joint((Distribution("mu_m", "uniform", MU), Distribution("k_belt", "uniform", K3),
                   Distribution("pressure", "uniform", (500.0, 1500.0))))  # fmt: skip
    return system, joint


def test_the_oscillators_instability_indices_converge_to_the_closed_form(oscillator):
    """mu ~ U(0.4, 0.8), k3 ~ U(480, 520) kN/m, the preload p ~ U(500, 1500) N, which the
    linearised oscillator does not see. Exact: p_unstable = 0.54507, S1 = 0.84418 (mu),
    0.01808 (k3), ST = 0.98192 (mu), 0.15582 (k3), and 0 for p. At n = 128 and n = 1024
    (640 and 5120 CEAs) every estimate lies within its 95% bootstrap interval of the exact
    value, the intervals shrink as 1/sqrt(n) (measured: widest 0.172 -> 0.068), and p's
    indices are exactly 0 (its column never changes the indicator)."""
    system, joint = oscillator
    exact = indicator_indices()
    assert exact["S1_mu"] == pytest.approx(0.84418, abs=1e-5) and exact["ST_k3"] == pytest.approx(0.15582, abs=1e-5)
    model = stability_model(system, joint, threads=1)
    widest = []
    for n in (128, 1024):
        ds = sobol_indices(model, joint, n, seed=0)["unstable"]
        S1, ST, S1c, STc = (ds[k].values for k in ("S1", "ST", "S1_conf", "ST_conf"))
        assert abs(S1[0] - exact["S1_mu"]) <= S1c[0] and abs(S1[1] - exact["S1_k3"]) <= S1c[1]
        assert abs(ST[0] - exact["ST_mu"]) <= STc[0] and abs(ST[1] - exact["ST_k3"]) <= STc[1]
        assert S1[2] == 0.0 and ST[2] == 0.0
        assert abs(float(ds["mean"]) - exact["p"]) < 3 * math.sqrt(exact["p"] * (1 - exact["p"]) / (5 * n))
        widest.append(max(S1c[:2].max(), STc[:2].max()))
    assert widest[1] < widest[0] / 2  # 1/sqrt(8) expected: 0.35


def test_a_map_of_the_indicator_shares_its_samples_and_a_stable_point_has_no_indices(oscillator):
    """Over a map of k3 = 300 and 480 kN/m (x c3 = 0, 1 N s/m) the indicator at each point is
    a function of mu alone (p irrelevant): ST_p = 0 exactly and S1_mu within its interval of
    1; at k3 = 300 kN/m (mu_c = 1.49 > 0.8) no sample is unstable: no variance, NaN. The
    map's mean is the probability E's probability_map counts on the same samples."""
    from brakevib.uq.cea import probability_map
    system, _ = oscillator
    joint = Joint((Distribution("mu_m", "uniform", MU), Distribution("pressure", "uniform", (500.0, 1500.0))))
    axes = [("k_belt", [3.0e5, 4.8e5]), ("c_belt", [0.0, 1.0])]
    model = stability_model(system, joint, map=axes, threads=1)
    ds = sobol_indices(model, joint, 64, seed=1)["unstable_map"]
    assert ds.S1.dims == ("parameter", "c_belt", "k_belt")
    assert np.isnan(ds.S1.sel(k_belt=3.0e5)).all() and (ds["mean"].sel(k_belt=3.0e5) == 0).all()
    live = ds.sel(k_belt=4.8e5)
    assert (live.ST.sel(parameter="pressure") == 0).all()
    assert (np.abs(live.S1.sel(parameter="mu_m") - 1) <= live.S1_conf.sel(parameter="mu_m")).all()
    _, X = sobol_design(joint, 64, seed=1)
    counted = probability_map(system, axes, None, None, joint, X=X, threads=1)
    np.testing.assert_array_equal(ds["mean"].transpose("c_belt", "k_belt").values, counted["probability"].values)


def test_the_critical_value_per_sample_is_the_closed_form_and_depends_on_k3_alone(oscillator):
    """critical=("mu_m", 0.1, 1.0): each sample's flutter mu is mu_c(k3) to 1e-9, and the
    preload's indices on it are exactly 0."""
    system, _ = oscillator
    joint = Joint((Distribution("k_belt", "uniform", K3), Distribution("pressure", "uniform", (500.0, 1500.0))))
    model = stability_model(system, joint, critical=("mu_m", 0.1, 1.0), threads=1)
    _, X = sobol_design(joint, 4, seed=0)
    Y = model(X)
    np.testing.assert_allclose(Y["critical_mu_m"], flutter_boundary()(X[:, 0]), rtol=1e-9)
    ds = sobol_analysis(joint, Y)["critical_mu_m"]
    assert ds.S1.sel(parameter="pressure") == 0 and ds.ST.sel(parameter="pressure") == 0


def test_morris_ranks_the_friction_coefficient_first_on_the_oscillator(oscillator):
    """Eight of the oscillator's quantities uncertain, 20 trajectories (180 CEAs) of the
    largest real part: mu first, then k3 and c3; the five its linearisation does not see
    under Coulomb friction (the static coefficient, v_m, delta, the preload, the speed)
    have exactly zero effects."""
    system, _ = oscillator
    joint = Joint((Distribution("mu_m", "uniform", MU), Distribution("k_belt", "uniform", K3),
                   Distribution("c_belt", "uniform", (0.0, 5.0)), Distribution("mu_s_belt", "uniform", (0.8, 1.0)),
                   Distribution("v_m_belt", "uniform", (1.0, 10.0)), Distribution("delta_belt", "uniform", (0.0, 1.0)),
                   Distribution("pressure", "uniform", (500.0, 1500.0)),
                   Distribution("speed", "uniform", (0.5, 2.0))))  # fmt: skip
    ds = morris_screening(stability_model(system, joint, threads=1), joint, trajectories=20, seed=0)["max_real"]
    assert ds.attrs["model_runs"] == 20 * 9
    ranked = list(ds.parameter.values[np.argsort(ds["rank"].values)])
    assert ranked[0] == "mu_m" and set(ranked[1:3]) == {"k_belt", "c_belt"}
    blind = ["mu_s_belt", "v_m_belt", "delta_belt", "pressure", "speed"]
    assert (ds.mu_star.sel(parameter=blind) == 0).all() and (ds.sigma.sel(parameter=blind) == 0).all()
    top = ds.sel(parameter="mu_m")
    assert (top.mu_star - top.mu_star_conf > ds.mu_star.drop_sel(parameter="mu_m") + ds.mu_star_conf.drop_sel(
        parameter="mu_m")).all()  # fmt: skip


def test_morris_on_salibs_grid_is_salibs_own_analysis():
    """tail = 0 on a SALib problem: the grid from bound to bound, the numbers of
    SALib.analyze.morris on the same design (elementary effects per unit of the cube)."""
    from SALib.analyze import morris as salib_morris
    from SALib.sample import morris as salib_sample

    problem = {"names": ["x1", "x2", "x3"], "bounds": [[-math.pi, math.pi]] * 3}
    ours = morris_screening(ishigami, problem, trajectories=10, seed=3, tail=0.0)
    X = salib_sample.sample(dict(problem, num_vars=3), 10, num_levels=4, seed=3)
    theirs = salib_morris.analyze(dict(problem, num_vars=3), X, ishigami(X), num_levels=4, seed=4, num_resamples=1000)
    for key in ("mu", "mu_star", "sigma", "mu_star_conf"):
        np.testing.assert_allclose(ours[key].values, theirs[key], rtol=1e-12, atol=1e-12)


def test_morris_effects_are_per_unit_of_quantile():
    """y = 3 x1 - 0.5 x2 with x1 ~ U(0, 2), x2 ~ U(10, 30): dy/du = 6 and -10 per unit of
    quantile, sigma 0, at the default tail (bins' centres) and at tail = 0 alike."""
    joint = Joint((Distribution("x1", "uniform", (0.0, 2.0)), Distribution("x2", "uniform", (10.0, 30.0))))
    for tail in (None, 0.0, 0.1):
        ds = morris_screening(lambda X: 3 * X[:, 0] - 0.5 * X[:, 1], joint, trajectories=6, seed=1, tail=tail)
        np.testing.assert_allclose(ds.mu.values, [6.0, -10.0], rtol=1e-12)
        np.testing.assert_allclose(ds.mu_star.values, [6.0, 10.0], rtol=1e-12)
        np.testing.assert_allclose(ds.sigma.values, [0.0, 0.0], atol=1e-9)
        assert ds["rank"].values.tolist() == [2, 1]


def test_what_the_indices_refuse(oscillator):
    normals = Joint((Distribution("mu_s", "normal", (0.57, 0.02)), Distribution("mu_m", "normal", (0.35, 0.02))),
                    correlation=np.array([[1.0, 0.5], [0.5, 1.0]]))  # fmt: skip
    with pytest.raises(ParameterError, match=r"independent inputs: mu_s and mu_m are correlated \(0.5\)"):
        sobol_indices(lambda X: X[:, 0], normals, 64)
    with pytest.raises(ParameterError, match="independent inputs"):
        morris_screening(lambda X: X[:, 0], normals)
    joint = Joint((Distribution("x1", "uniform", (0.0, 1.0)), Distribution("x2", "normal", (0.0, 1.0))))
    with pytest.raises(ParameterError, match=r"n = 100: must be a power of two .*128"):
        sobol_indices(lambda X: X[:, 0], joint, 100)
    with pytest.raises(ParameterError, match="output Y is not finite at 1 of 256 samples"):
        sobol_indices(lambda X: np.where(np.arange(len(X)) == 7, np.nan, X[:, 0]), joint, 64)
    with pytest.raises(ParameterError, match="tail = 0 puts a Morris level of x2 at an infinite value"):
        morris_screening(lambda X: X[:, 0], joint, tail=0.0)
    with pytest.raises(ParameterError, match="levels = 3: must be even"):
        morris_screening(lambda X: X[:, 0], joint, levels=3)
    system, _ = oscillator
    mu = Joint((Distribution("mu_m", "uniform", MU),))
    with pytest.raises(ParameterError, match="mu_m is both uncertain and the quantity whose critical value"):
        stability_model(system, mu, critical=("mu_m", 0.1, 1.0))
    with pytest.raises(ParameterError, match="mu_m is both uncertain and a map axis"):
        stability_model(system, mu, map=[("mu_m", [0.3, 0.5]), ("pressure", [1000.0])])
    with pytest.raises(ParameterError, match="16 model runs are no Saltelli design of 1 inputs"):
        sobol_analysis(mu, np.zeros(16))
