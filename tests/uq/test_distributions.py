"""Uncertain parameters: specs in the units and names of --set, one-line errors naming the
culprit, marginals against scipy.stats, the Gaussian copula's correlation, reproducible
random and Sobol samples, the Wilson interval against scipy's."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from brakevib.errors import ParameterError
from brakevib.model import get_system
from brakevib.uq import Joint, joint_from, parse_distribution
from brakevib.units import KMH


@pytest.fixture(scope="module")
def brake():
    return get_system("brake")


def test_specs_read_values_as_set_does(brake):
    d = parse_distribution(brake, "k12=uniform(35MN/m, 43 MN/m)")
    assert (d.name, d.kind, d.args) == ("k12", "uniform", (3.5e7, 4.3e7))
    d = parse_distribution(brake, "speed=normal(40, 2 km/h)")  # speed: km/h as --speed reads it
    assert d.args == pytest.approx((40 * KMH, 2 * KMH), rel=1e-15) and d.unit == "km/h"
    assert d.describe() == "speed ~ normal(40, 2) [km/h]"
    d = parse_distribution(brake, "pad_stiffness=lognormal(2e7, 0.1)")
    assert d.frozen().median() == pytest.approx(2e7, rel=1e-14)
    d = parse_distribution(brake, "mu_m = truncnormal(0.4, 0.05, 0.3, 0.5)")
    assert (d.name, d.args) == ("mu_m", (0.4, 0.05, 0.3, 0.5))
    assert d.ppf([0.0, 1.0]).tolist() == [0.3, 0.5]


@pytest.mark.parametrize("spec, message", [
    ("mu_s normal(0.5, 0.1)", "expected NAME=KIND(ARGS)"),
    ("zeta=normal(0.5, 0.1)", "unknown parameter 'zeta'"),
    ("mu_s=gamma(2, 1)", "unknown distribution 'gamma'; known: normal, uniform, lognormal, truncnormal"),
    ("mu_s=normal 0.5", "expected KIND(ARGS)"),
    ("mu_s=normal(0.5)", "normal takes 2 arguments (mean, std), got 1"),
    ("mu_s=uniform(0.4, 0.5, 0.6)", "uniform takes 2 arguments (low, high), got 3"),
    ("mu_s=normal(0.5, 0)", "std = 0.0 must be positive"),
    ("mu_s=lognormal(0.5, -0.1)", "sigma = -0.1 must be positive"),
    ("mu_s=uniform(0.6, 0.5)", "low must be below high"),
    ("mu_s=truncnormal(0.5, 0.1, 0.6, 0.6)", "low must be below high"),
    ("k12=uniform(-1e6, 4e7)", "k12 = -1e+06 N/m: must be >="),
    ("k12=uniform(3 kN, 4 kN)", "low"),
    ("mu_s=normal(0.05, 0.05)", "outside the physical range of mu_s"),
    ("mu_s=normal(0.5, 0.15)", "puts probability 0.000429 outside the physical range of mu_s (0 to inf)"),
    ("mu_s=normal(0.5, nan)", "std = 'nan': must be a finite number"),
])  # fmt: skip
def test_a_bad_spec_is_one_line_naming_the_culprit(brake, spec, message):
    with pytest.raises(ParameterError, match=None) as info:
        parse_distribution(brake, spec)
    text = str(info.value)
    assert "\n" not in text and message in text and repr(spec) in text, text


def test_joint_from_the_command_line_and_a_config_table(brake):
    table = {"mu_s": "normal(0.57, 0.02)", "k1": "normal(2e7, 1e6)", "k3": "normal(2e7, 1e6)",
             "correlation": {"names": ["k1", "k3"], "matrix": [[1.0, 0.6], [0.6, 1.0]]}}  # fmt: skip
    joint = joint_from(brake, ["mu_s=uniform(0.5, 0.6)", "k12=uniform(35MN/m, 43MN/m)"], table)
    assert joint.names == ("mu_s", "k1", "k3", "k12")
    assert joint.marginals[0].kind == "uniform"  # the command line wins
    assert joint.correlation.tolist() == [[1, 0, 0, 0], [0, 1, 0.6, 0], [0, 0.6, 1, 0], [0, 0, 0, 1]]
    pairs = joint_from(brake, ["k1=normal(2e7, 1e6)", "k3=normal(2e7, 1e6)"], correlations=["k3,k1=-0.5"])
    assert pairs.correlation.tolist() == [[1.0, -0.5], [-0.5, 1.0]]
    assert joint_from(brake, ["mu_s=normal(0.57, 0.02)"]).correlation is None


@pytest.mark.parametrize("specs, table, correlations, message", [
    ([], None, [], "no uncertain parameters"),
    (["mu_s=normal(0.5, 0.1)", "mu_s=normal(0.5, 0.05)"], None, [], "mu_s has a distribution already"),
    (["pad_stiffness=normal(2e7, 1e6)", "k1=normal(2e7, 1e6)"], None, [], "k1 and pad_stiffness both set k1"),
    ([], {"mu_s": 0.5}, [], "[uncertain] mu_s = 0.5: expected a string"),
    ([], {"zeta": "normal(1, 1)"}, [], "unknown parameter 'zeta'"),
    (["k1=normal(2e7, 1e6)"], None, ["k1,k3=0.5"], "k3 has no distribution"),
    (["k1=normal(2e7, 1e6)", "k3=normal(2e7, 1e6)"], None, ["k1,k3=1.0"], "strictly between -1 and 1"),
    (["k1=normal(2e7, 1e6)", "k3=normal(2e7, 1e6)"], None, ["k1;k3=0.5"], "expected NAME,NAME=VALUE"),
    (["k1=normal(2e7, 1e6)", "k3=normal(2e7, 1e6)"], {"correlation": {"names": ["k1", "k3"],
     "matrix": [[1.0, 0.5], [0.4, 1.0]]}}, [], "not symmetric at (k1, k3): 0.5 != 0.4"),
    (["k1=normal(2e7, 1e6)", "k3=normal(2e7, 1e6)"], {"correlation": {"names": ["k1", "k3"],
     "matrix": [[1.0, 0.5], [0.5, 2.0]]}}, [], "diagonal entry of k3 is 2.0, must be 1"),
    (["k1=normal(2e7, 1e6)"], {"correlation": {"names": ["k1"], "matrix": [[1.0, 0.5]]}}, [],
     "shape (1, 2), expected (1, 1)"),
    (["k1=normal(2e7, 1e6)", "k3=normal(2e7, 1e6)", "k12=normal(4e7, 1e6)"], None,
     ["k1,k3=0.9", "k1,k12=0.9", "k3,k12=-0.9"], "correlation matrix of k1, k3, k12: not positive definite"),
])  # fmt: skip
def test_a_bad_joint_is_one_line_naming_the_culprit(brake, specs, table, correlations, message):
    with pytest.raises(ParameterError) as info:
        joint_from(brake, specs, table, correlations)
    assert "\n" not in str(info.value) and message in str(info.value), str(info.value)


@pytest.fixture(scope="module")
def mixed(brake):
    specs = ["mu_s=normal(0.57, 0.02)", "k12=uniform(35MN/m, 43MN/m)", "c12=lognormal(400, 0.2)",
             "mu_m=truncnormal(0.4, 0.05, 0.35, 0.6)"]  # fmt: skip
    return joint_from(brake, specs)


@pytest.mark.parametrize("method", ["random", "sobol"])
def test_marginals_against_scipy(mixed, method):
    """Kolmogorov-Smirnov distance of each column from scipy's CDF: random samples below
    the 0.1 % critical value; a scrambled Sobol column is a (0, m, 1)-net (one point in
    each of n equal cells), so its distance is at most 1/n; Sobol means within 1 % of a
    std of scipy's (random ones scatter by 1.6 %)."""
    n = 4096
    X = mixed.sample(n, method=method, seed=7)
    for j, m in enumerate(mixed.marginals):
        frozen = m.frozen()
        distance = stats.kstest(X[:, j], frozen.cdf).statistic
        assert distance < (1.95 / np.sqrt(n) if method == "random" else 1 / n + 1e-9), (m.name, distance)
        if method == "sobol":
            assert abs(X[:, j].mean() - frozen.mean()) < 0.01 * frozen.std(), m.name
            assert X[:, j].std() == pytest.approx(frozen.std(), rel=0.01), m.name


def test_correlated_normals_by_the_gaussian_copula(brake):
    table = {"k1": "normal(2e7, 1e6)", "k3": "normal(2e7, 2e6)", "mu_s": "uniform(0.5, 0.6)",
             "correlation": {"names": ["k1", "k3", "mu_s"],
                             "matrix": [[1.0, 0.6, -0.3], [0.6, 1.0, 0.0], [-0.3, 0.0, 1.0]]}}  # fmt: skip
    joint = joint_from(brake, table=table)
    X = joint.sample(8192, method="sobol", seed=3)
    assert np.corrcoef(X[:, 0], X[:, 1])[0, 1] == pytest.approx(0.6, abs=0.01)
    scores = stats.norm.ppf((X[:, 2] - 0.5) / 0.1)  # the uniform's normal scores
    assert np.corrcoef(X[:, 0], scores)[0, 1] == pytest.approx(-0.3, abs=0.01)
    assert abs(np.corrcoef(X[:, 1], scores)[0, 1]) < 0.01
    for j, m in enumerate(joint.marginals):  # the copula leaves the marginals alone
        assert stats.kstest(X[:, j], m.frozen().cdf).statistic < 1.95 / np.sqrt(X.shape[0])


def test_samples_are_reproducible_by_seed(mixed):
    for method in ("random", "sobol"):
        a, b, c = (mixed.sample(256, method=method, seed=s) for s in (1, 1, 2))
        assert np.array_equal(a, b) and not np.array_equal(a, c)
    with pytest.warns(UserWarning, match="1000 samples is not a power of two"):
        assert mixed.sample(1000, method="sobol").shape == (1000, 4)
    with pytest.raises(ParameterError, match="sampling method 'lhs'"):
        mixed.sample(16, method="lhs")
    for seed in (-1, 1.5):
        with pytest.raises(ParameterError, match=rf"seed = {seed}: must be a non-negative integer"):
            mixed.sample(16, seed=seed)
    with pytest.raises(ParameterError, match="no uncertain parameters"):
        Joint(())


def test_the_documented_config_table_reads(brake):
    """The [uncertain] table of the module docstring, through tomllib as --config reads it."""
    import textwrap
    import tomllib

    import brakevib.uq.distributions as module

    doc = module.__doc__
    text = textwrap.dedent(doc[doc.index("    [uncertain]\n"):doc.index("\nPairs may")])
    table = tomllib.loads(text)["uncertain"]
    joint = joint_from(brake, table=table)
    assert joint.names == ("k1", "k3", "mu_s") and joint.correlation[0, 1] == 0.6
    X = joint.sample(1024, seed=2)
    assert np.corrcoef(X[:, 0], X[:, 1])[0, 1] == pytest.approx(0.6, abs=0.02)


def test_lognormal_is_median_and_sigma_of_the_log(brake):
    joint = joint_from(brake, ["c12=lognormal(400, 0.3)"])
    logs = np.log(joint.sample(4096, seed=4)[:, 0])
    assert np.exp(np.median(logs)) == pytest.approx(400, rel=2e-3) and logs.std() == pytest.approx(0.3, rel=1e-2)
