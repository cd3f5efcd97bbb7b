"""Uncertain entries of a model file's matrices through ``brakevib uq`` (the entries:
model/matrix/entries.py), against closed forms: the Hoffmann oscillator's probability of
instability with its coupling stiffness uniform is the measure of the flutter interval in
closed form, whose ends ``stability --critical stiffness[x,y]`` finds; its Morris screening equals the
screening of its eigenvalues in closed form on the same design, gives exactly 0 to the
load, which provably does not enter the linearisation, and the first rank to the
coupling; and a screening of 24 entries of the paper's brake runs in about a second."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from brakevib.model import load_model
from brakevib.model.matrix import read_model
from brakevib.uq.distributions import joint_from
from brakevib.uq.sensitivity import morris_screening, stability_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HOFFMANN, PAPER = EXAMPLES / "hoffmann-2dof.toml", EXAMPLES / "paper-6dof.toml"


def flutter_interval(mu: float) -> tuple[float, float]:
    """The coupling stiffness s = k12 = k21 between whose roots the Hoffmann oscillator
    flutters at friction coefficient ``mu``: its onset mu_c = [k12 + D / (4 k21)] / k3,
    D = (k11 - k22 - k3)^2 + 2 c^2 (k11 + k22 + k3) / m (tests/model/test_matrix_model.py),
    with k12 = k21 = s is mu k3 > s + D / (4 s): s^2 - mu k3 s + D / 4 < 0."""
    model = read_model(HOFFMANN)
    (k11, _), (_, k22) = model.stiffness
    m, c, k3 = model.mass[0, 0], model.damping[0, 0], model.contacts[0].k
    D = (k11 - k22 - k3) ** 2 + 2 * c * c * (k11 + k22 + k3) / m
    root = math.sqrt((mu * k3) ** 2 - D)
    return (mu * k3 - root) / 2, (mu * k3 + root) / 2


def test_the_flutter_onset_in_the_coupling_stiffness_is_the_closed_form(in_process):
    low, high = flutter_interval(0.7)  # 54169.5 and 295830.5 N/m
    for bounds, expected, side in (("1e4:2.5e5", low, "above"), ("2.5e5:4e5", high, "below")):
        run = in_process("stability", "--model", str(HOFFMANN), "--set", "mu_m=0.7", "--critical", "stiffness[x,y]",
                         "--range", bounds, "--json")  # fmt: skip
        assert run.returncode == 0, run.stderr
        found = json.loads(run.stdout)
        assert found["critical_value"] == pytest.approx(expected, rel=1e-9)
        assert found["unstable_side"] == side


def test_the_probability_of_flutter_is_the_measure_of_the_closed_form_interval(in_process):
    """mu = 0.7, s = k12 = k21 ~ uniform(150, 350) kN/m: the oscillator flutters for s in
    (54.17, 295.83) kN/m, probability (295830.5 - 150000) / 200000 = 0.7292; 1024
    independent samples give 0.7188 with the Wilson interval (0.690, 0.745)."""
    low, high = flutter_interval(0.7)
    exact = (min(high, 3.5e5) - max(low, 1.5e5)) / 2e5
    run = in_process("uq", "--model", str(HOFFMANN), "--set", "mu_m=0.7", "--distribution",
                     "stiffness[x,y]=uniform(150 kN/m, 350 kN/m)", "--samples", "1024", "--method", "random",
                     "--seed", "1", "--json")  # fmt: skip
    assert run.returncode == 0, run.stderr
    found = json.loads(run.stdout)
    assert found["samples"] == 1024 and found["uncertain"] == ["stiffness[x,y]"]
    assert found["ci"][0] <= exact <= found["ci"][1]
    assert found["ci"][1] - found["ci"][0] < 0.06


def hoffmann_growth(X: np.ndarray, names: list[str], mu: float) -> np.ndarray:
    """The largest real part of the oscillator's eigenvalues in closed form: with M = m I
    and C = c I, lambda = (-c +- sqrt(c^2 - 4 m w2)) / 2m for each eigenvalue w2 of the
    stiffness with friction A = [[k11, k12 - mu k3], [k21, k22 + k3]] (the load leaves the
    steady state's contact closed and does not enter)."""
    model = read_model(HOFFMANN)
    m, c, k3 = model.mass[0, 0], model.damping[0, 0], model.contacts[0].k
    column = {name: X[:, names.index(name)] for name in names}
    k11 = column.get("stiffness[x,x]", model.stiffness[0, 0])
    k22 = column.get("stiffness[y,y]", model.stiffness[1, 1])
    s = column.get("stiffness[x,y]", model.stiffness[0, 1])
    out = np.empty(X.shape[0])
    for i in range(X.shape[0]):
        A = np.array([[k11[i], s[i] - mu * k3], [s[i], k22[i] + k3]])
        w2 = np.linalg.eigvals(A).astype(complex)
        lam = np.concatenate([(-c + sign * np.sqrt(c * c - 4 * m * w2)) / (2 * m) for sign in (1, -1)])
        out[i] = lam.real.max()
    return out


def test_morris_of_the_entries_is_the_closed_form_screening_the_load_exactly_zero():
    system = load_model(HOFFMANN)
    laws = {"stiffness[x,y]": (1.9e5, 2.4e5), "stiffness[x,x]": (1.12e6, 1.13e6), "stiffness[y,y]": (3.7e5, 3.8e5),
            "load[x]": (-1.0, 1.0), "load[y]": (0.5, 1.5)}  # fmt: skip
    joint = joint_from(system, [f"{n}=uniform({a}, {b})" for n, (a, b) in laws.items()])
    model = stability_model(system, joint, {"mu_m": 0.7}, {})
    found = morris_screening(lambda X: model(X)["max_real"], joint, 12, seed=3)
    exact = morris_screening(lambda X: hoffmann_growth(X, list(joint.names), 0.7), joint, 12, seed=3)
    np.testing.assert_allclose(found.mu.values, exact.mu.values, rtol=1e-10, atol=0)
    np.testing.assert_allclose(found.mu_star.values, exact.mu_star.values, rtol=1e-10, atol=0)
    mu_star = dict(zip(found.parameter.values, found.mu_star.values))
    sigma = dict(zip(found.parameter.values, found.sigma.values))
    assert mu_star["load[x]"] == mu_star["load[y]"] == sigma["load[x]"] == sigma["load[y]"] == 0.0
    rank = dict(zip(found.parameter.values, found["rank"].values))
    assert rank["stiffness[x,y]"] == 1 and mu_star["stiffness[x,y]"] > 1.0  # 1/s per unit of quantile


def test_morris_of_24_entries_of_the_brake_through_the_command(in_process):
    """Masses, dampings and stiffnesses of the six coordinates, two couplings, the load on
    every coordinate: 24 entries, 8 trajectories (200 CEAs). The load along the disc
    (x1, x2, x3) provably leaves the linearisation as it is: the normal forces, through which
    alone the steady state enters the Jacobian, are the y-coordinates', whose equations
    hold no x; its effects are exactly 0."""
    args = []
    for d in ("x1", "y1", "x2", "y2", "x3", "y3"):
        heavy = d.endswith("2")
        args += ["--distribution", f"mass[{d},{d}]=uniform({8.0 if heavy else 0.12}, {8.6 if heavy else 0.15})",
                 "--distribution", f"damping[{d},{d}]=uniform(250, 350)",
                 "--distribution", f"stiffness[{d},{d}]=uniform(2.2e7, 2.8e7)"]  # fmt: skip
    args += ["--distribution", "stiffness[x1,x2]=uniform(-1e6, 1e6)", "--distribution",
             "stiffness[x2,x3]=uniform(-1e6, 1e6)"]  # fmt: skip
    args += [a for d, law in (("x1", "uniform(-0.1, 0.1)"), ("x2", "uniform(-0.1, 0.1)"),
                              ("x3", "uniform(-0.1, 0.1)"), ("y2", "uniform(-0.1, 0.1)"))
             for a in ("--distribution", f"load[{d}]={law}")]  # fmt: skip
    assert args.count("--distribution") == 24
    run = in_process("uq", "--model", str(PAPER), *args, "--sensitivity", "morris", "--samples", "8", "--json")
    assert run.returncode == 0, run.stderr
    found = json.loads(run.stdout)["sensitivity"]
    assert found["model_runs"] == 8 * 25 and len(found["indices"]) == 24
    for d in ("x1", "x2", "x3"):
        assert found["indices"][f"load[{d}]"]["mu_star"] == 0.0
    assert found["indices"]["load[y2]"]["mu_star"] > 0
    assert found["indices"]["damping[x2,x2]"]["rank"] == 1  # the disc's damping, as the brake's c2x


def test_a_map_over_the_coupling_stiffness_is_the_closed_form_probability(in_process):
    """k11 ~ uniform(1.0, 1.25) MN/m over a map of the coupling s and mu: the oscillator
    flutters where (k11 - k22 - k3)^2 + 2 c^2 (k11 + k22 + k3) / m < 4 s (mu k3 - s) (the
    onset above), a quadratic in k11 whose interval's measure is the probability. 256
    scrambled Sobol points put one point in each of 256 cells of equal probability, so
    every point's estimate is within 2 / 256 of it (measured: 0.003 at most)."""
    model = read_model(HOFFMANN)
    k22, k3, c, m = model.stiffness[1, 1], model.contacts[0].k, model.damping[0, 0], model.mass[0, 0]
    run = in_process("uq", "--model", str(HOFFMANN), "--distribution", "K[x,x]=uniform(1.0e6, 1.25e6)", "--map",
                     "stiffness[x,y]=1.5e5:3e5:4", "--map", "mu_m=0.6:0.8:3", "--samples", "256", "--json")  # fmt: skip
    assert run.returncode == 0, run.stderr
    found = json.loads(run.stdout)
    a, b = k22 + k3, 2 * c * c / m
    probability = np.array(found["probability"])
    assert probability.shape == (3, 4)
    for i, mu in enumerate(found["mu_m"]):
        for j, s in enumerate(found["stiffness[x,y]"]):
            disc = (2 * a - b) ** 2 - 4 * (a * a + a * b - 4 * s * (mu * k3 - s))  # u^2 + (b - 2a) u + ... < 0
            low, high = ((2 * a - b) - math.sqrt(max(disc, 0.0))) / 2, ((2 * a - b) + math.sqrt(max(disc, 0.0))) / 2
            exact = max(0.0, min(high, 1.25e6) - max(low, 1.0e6)) / 0.25e6
            assert abs(probability[i, j] - exact) <= 2 / 256, (mu, s)
    assert probability.min() == 0.0 and probability.max() == 1.0  # the map crosses the whole boundary


def test_each_samples_critical_coupling_stiffness_is_the_closed_form_root():
    """k11 uncertain, mu = 0.7: each sample's onset in the coupling s (the lower root of
    s^2 - mu k3 s + D(k11) / 4), found by the batched scan and bisection over the entry,
    which the model writes row by row; where the root is below the range the sample is
    unstable throughout, where D > (mu k3)^2 it never flutters (no crossing, stable)."""
    from brakevib.uq.cea import critical_values, sample_vectors

    system = load_model(HOFFMANN)
    model = read_model(HOFFMANN)
    joint = joint_from(system, ["stiffness[x,x]=uniform(1.0e6, 1.25e6)"])
    X = joint.sample(16)
    P = sample_vectors(system, {"mu_m": 0.7}, {}, joint.names, X)
    found = critical_values(system, "stiffness[x,y]", P, 2e4, 2e5)
    k11, k22, k3 = X[:, 0], model.stiffness[1, 1], model.contacts[0].k
    c, m = model.damping[0, 0], model.mass[0, 0]
    D = (k11 - k22 - k3) ** 2 + 2 * c * c * (k11 + k22 + k3) / m
    flutters = D < (0.7 * k3) ** 2
    root = np.where(flutters, (0.7 * k3 - np.sqrt(np.where(flutters, (0.7 * k3) ** 2 - D, 0.0))) / 2, np.nan)
    inside = flutters & (root > 2e4)
    assert inside.sum() >= 8 and (~flutters).sum() >= 1 and (flutters & ~inside).sum() >= 1  # every case met
    np.testing.assert_allclose(found.value[inside], root[inside], rtol=1e-9)
    assert np.all(found.above[inside]) and np.all(np.isnan(found.value[~inside]))
    assert np.array_equal(found.stable_throughout, ~flutters)


def test_entries_in_a_config_table_and_correlated_by_name():
    """[uncertain] keys and --correlation pairs of entries (whose names hold a comma); two
    spellings of one symmetric entry are one quantity, given twice."""
    from brakevib.errors import ParameterError

    system = load_model(HOFFMANN)
    table = {"K[y,x]": "uniform(1.5e5, 3.5e5)", "mass[x,x]": "normal(1.0, 0.01)",
             "correlation": {"names": ["stiffness[x,y]", "M[x,x]"], "matrix": [[1.0, 0.4], [0.4, 1.0]]}}  # fmt: skip
    joint = joint_from(system, ["damping[x,x]=uniform(18, 22)"], table, ["stiffness[x,y], damping[x,x]=0.2"])
    assert joint.names == ("stiffness[x,y]", "mass[x,x]", "damping[x,x]")
    np.testing.assert_array_equal(joint.correlation, [[1.0, 0.4, 0.2], [0.4, 1.0, 0.0], [0.2, 0.0, 1.0]])
    with pytest.raises(ParameterError, match=r"stiffness\[x,y\] has a distribution already"):
        joint_from(system, ["stiffness[x,y]=uniform(1, 2)", "K[y, x]=uniform(1, 2)"])
