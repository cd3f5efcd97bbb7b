"""The batched CEA against closed forms and the single-point analysis: the mode-coupling
oscillator's probability of flutter under a uniform friction coefficient, the brake's
verdicts and least stable modes sample by sample against what ``brakevib stability``
computes, the map's common random numbers, the critical pressure against
``stability.critical_value``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from brakevib.errors import ParameterError
from brakevib.model import get_system
from brakevib.model.matrix import read_model
from brakevib.stability import StabilityProblem, critical_value
from brakevib.stability.modes import least_stable
from brakevib.uq import (critical_values, eigenvalues, joint_from, least_stable_batch, linearised, probability_map,
                         probability_unstable, sample_vectors, spectra, steady_jacobians, steady_states)  # fmt: skip

HOFFMANN = Path(__file__).resolve().parents[2] / "examples" / "hoffmann-2dof.toml"
POINT = {"pressure": 14000.0, "speed": 40 / 3.6}


def _flutter_mu(model) -> float:
    """The closed form of tests/model's Hoffmann test: mu_c = [k12 + ((k11 - k22 - k3)^2 +
    2 c^2 (k11 + k22 + k3) / m) / (4 k21)] / k3."""
    (k11, k12), (k21, k22) = model.stiffness
    m, c, k3 = model.mass[0, 0], model.damping[0, 0], model.contacts[0].k
    return (k12 + ((k11 - k22 - k3) ** 2 + 2 * c * c * (k11 + k22 + k3) / m) / (4 * k21)) / k3


@pytest.mark.parametrize("method", ["random", "sobol"])
def test_mode_coupling_probability_is_the_measure_above_flutter(method):
    """mu ~ uniform(low, high): P(unstable) = (high - mu_c) / (high - low) inside the 95 %
    Wilson interval; Sobol points (one in each of n equal cells of mu) within 1/n of it."""
    system = get_system(str(HOFFMANN))
    mu_c = _flutter_mu(read_model(HOFFMANN))
    assert mu_c == pytest.approx(0.5810453109124398, rel=1e-12)
    low, high = 0.4, 0.7
    exact = (high - mu_c) / (high - low)
    n = 2048
    joint = joint_from(system, [f"mu_m=uniform({low}, {high})"])
    point = probability_unstable(system, {}, {}, joint, n, method, seed=5)
    assert point.samples == n and point.method == method
    assert point.ci[0] < exact < point.ci[1], (point.probability, point.ci, exact)
    assert point.ci[1] - point.ci[0] < 0.05
    if method == "sobol":
        assert abs(point.probability - exact) <= 1 / n + 1e-12
    # the unstable samples are those above mu_c, their mode the merged one near 159 Hz
    assert np.array_equal(point.unstable, point.X[:, 0] > mu_c)
    assert np.all(np.abs(point.frequency[point.unstable] - 159.2) < 5)


@pytest.fixture(scope="module")
def brake():
    return get_system("brake")


@pytest.fixture(scope="module")
def scatter(brake):
    return joint_from(brake, ["mu_s=normal(0.57, 0.02)", "k12=uniform(35MN/m, 43MN/m)", "c12=lognormal(400, 0.3)"])


@pytest.fixture(scope="module")
def at_point(brake, scatter):
    return probability_unstable(brake, POINT, {}, scatter, 256, "sobol", seed=1, keep_eigenvalues=True)


def _problem(brake, joint, x):
    return StabilityProblem(brake, {**POINT, **dict(zip(joint.names, map(float, x)))})


def test_brake_probability_is_the_fraction_of_single_point_verdicts(brake, scatter, at_point):
    """Every sample's verdict equals StabilityProblem.modes().stable, the analysis
    ``brakevib stability`` prints, so the probability is their fraction."""
    verdicts = np.array([not _problem(brake, scatter, x).modes().stable for x in at_point.X])
    assert 0.2 < verdicts.mean() < 0.8  # both verdicts occur: the test can fail
    assert np.array_equal(at_point.unstable, verdicts)
    assert at_point.probability == verdicts.mean() and at_point.unstable_count == verdicts.sum()
    rows, freq, growth = at_point.unstable_modes()
    assert set(rows) == set(np.flatnonzero(verdicts)) and np.all(growth > 0)


def test_brake_verdicts_equal_the_command_on_a_handful(brake, scatter, at_point, in_process):
    for i in np.flatnonzero(at_point.unstable)[:2].tolist() + np.flatnonzero(~at_point.unstable)[:1].tolist():
        sets = [f"--set={name}={value!r}" for name, value in zip(scatter.names, at_point.X[i].tolist())]
        run = in_process("stability", "--pressure", "14000", "--speed", "40", *sets, "--json")
        assert run.returncode == 0, run.stderr
        result = json.loads(run.stdout)
        assert result["stable"] == (not at_point.unstable[i])
        assert result["max_real"] == pytest.approx(at_point.growth_rate[i], abs=1e-12 * 2 * math.pi * 300)


def test_batched_least_stable_modes_equal_the_single_point_ones(brake, scatter, at_point):
    """steady="system": bit for bit stability.modes.least_stable of each point's Jacobian;
    the default batched Newton steady states: within 1e-13 of |lambda|."""
    X = at_point.X[:64]
    single = np.array([least_stable(np.linalg.eigvals(_problem(brake, scatter, x).linearise()[0])) for x in X])
    P = sample_vectors(brake, POINT, {}, scatter.names, X)
    exact = np.column_stack(least_stable_batch(brake, P, steady="system"))
    assert np.array_equal(exact, single)
    newton = np.column_stack(least_stable_batch(brake, P))
    scale = 2 * math.pi * single[:, 1]  # |lambda| of the least stable mode, near its Im
    assert np.all(np.abs(newton[:, 0] - single[:, 0]) <= 1e-13 * scale)
    assert np.all(np.abs(newton[:, 1] - single[:, 1]) <= 1e-13 * single[:, 1])
    assert np.all(np.abs(newton[:, 2] - single[:, 2]) <= 1e-13)
    assert np.array_equal(at_point.growth_rate[:64], newton[:, 0])
    Z, J = linearised(brake, P[:4], steady="system")
    assert np.array_equal(Z[1], brake.steady_state(P[1])) and np.array_equal(J[2], brake.jac(0.0, Z[2], P[2]))
    assert np.array_equal(steady_states(brake, P[:4], steady="system"), Z)
    assert np.array_equal(steady_jacobians(brake, P[:4], steady="system"), J)
    assert np.array_equal(eigenvalues(J, threads=2), np.linalg.eigvals(J))
    # a sample's numbers do not depend on the batch it is in, its chunks or the threads
    assert np.array_equal(spectra(brake, P[5:9], threads=1), spectra(brake, P, threads=2)[5:9])


def test_the_map_reuses_the_samples_at_every_point(brake, scatter, at_point):
    X = at_point.X[:128]
    ds = probability_map(brake, [("pressure", [8000.0, 14000.0, 20000.0]), ("speed", [20.0, 40.0])], {}, {},
                         scatter, X=X)  # fmt: skip
    assert ds["probability"].dims == ("speed", "pressure") and ds.attrs["samples"] == 128
    for speed in (20.0, 40.0):
        for pressure in (8000.0, 14000.0, 20000.0):
            point = probability_unstable(brake, {"pressure": pressure, "speed": speed / 3.6}, {}, scatter, X=X)
            cell = ds.sel(speed=speed, pressure=pressure)
            assert int(cell["unstable_count"]) == point.unstable_count
            assert (float(cell["ci_low"]), float(cell["ci_high"])) == point.ci
    assert np.array_equal(ds["unstable_count"].sel(speed=40.0, pressure=14000.0), at_point.unstable[:128].sum())
    with pytest.raises(ParameterError, match="mu_s is both uncertain and a map axis"):
        probability_map(brake, [("mu_s", [0.5, 0.6]), ("speed", [20.0, 40.0])], POINT, {}, scatter, X=X)


def test_critical_pressures_equal_critical_value_per_sample(brake, scatter, at_point):
    X = at_point.X[:24]
    P = sample_vectors(brake, {"speed": POINT["speed"]}, {}, scatter.names, X)
    crit = critical_values(brake, "pressure", P, 1000.0, 100000.0)
    found = np.isfinite(crit.value)
    assert found.sum() >= 20 and crit.unit == "N"
    # unstable above the critical pressure: the verdict at 14 kN says on which side it lies
    above = found & crit.above
    assert above.sum() >= 20 and np.array_equal((crit.value < POINT["pressure"])[above], at_point.unstable[:24][above])
    for i in np.flatnonzero(found)[:3]:
        onset = critical_value(StabilityProblem(brake, {"speed": POINT["speed"], **dict(zip(scatter.names, X[i]))}),
                               "pressure", 1000.0, 100000.0)  # fmt: skip
        assert crit.value[i] == pytest.approx(onset.critical_value, abs=2e-10 * 100000.0)
        assert crit.frequency[i] == pytest.approx(onset.frequency_hz, rel=1e-6)
        assert crit.hopf[i] == (onset.kind == "hopf") and crit.above[i] == (onset.unstable_side == "above")


def test_a_sample_outside_the_physical_range_is_named(brake):
    joint = joint_from(brake, ["mu_s=normal(0.5, 0.05)"])
    with pytest.raises(ParameterError, match=r"sample 1: mu_s = -0.1: must be >= 0 \(truncate its law"):
        sample_vectors(brake, POINT, {}, joint.names, [[0.5], [-0.1]])
    with pytest.raises(ParameterError, match=r"friction_law=uniform\(0, 1\)'?: friction_law of system 'brake' is set "
                                             r"by its options \(--friction-law, --friction-model\), not as a value"):
        joint_from(brake, ["friction_law=uniform(0, 1)"])


def test_the_decaying_laws_rate_scatters_about_its_critical_value(brake):
    """delta ~ uniform(0.04, 0.06) s/m at 10 kN, 30 km/h under the decaying law: sliding is
    unstable above the critical rate that stability.critical_value finds by bisecting
    single-point analyses, so P = (0.06 - delta_c) / 0.02 (Sobol points: within 1/n), and
    each sample's vector is the one the builder makes from the law with that rate."""
    from brakevib.model.friction import FrictionLaw

    at, law = {"pressure": 10000.0, "speed": 30 / 3.6}, FrictionLaw.named("decaying")
    onset = critical_value(StabilityProblem(brake, at, friction=law), "delta", 0.001, 0.2)
    assert 0.04 < onset.critical_value < 0.06 and onset.unstable_side == "above"
    n = 512
    point = probability_unstable(brake, at, {"friction": law}, joint_from(brake, ["delta=uniform(0.04, 0.06)"]), n,
                                 "sobol", seed=2)  # fmt: skip
    assert abs(point.probability - (0.06 - onset.critical_value) / 0.02) <= 1 / n + 1e-12
    assert np.array_equal(point.unstable, point.X[:, 0] > onset.critical_value)
    P = sample_vectors(brake, at, {"friction": law}, ["delta"], point.X[:3])
    for row, x in zip(P, point.X[:3, 0]):
        assert np.array_equal(row, brake.vector(at, friction=FrictionLaw.named("decaying", delta=float(x))))


def test_a_point_as_a_dataset(brake, scatter, at_point):
    ds = at_point.to_dataset(brake)
    assert ds.sizes["sample"] == 256 and ds.attrs["probability_unstable"] == at_point.probability
    assert np.array_equal(ds["unstable"].values.astype(bool), at_point.unstable)
    assert np.array_equal(ds["k12"].values, at_point.X[:, 1]) and ds["k12"].attrs["units"] == "N/m"
    assert at_point.to_dict()["ci"] == list(at_point.ci)


def test_a_builder_that_derives_entries_builds_every_row():
    """The fast fill sets a quantity's packed fields; where the builder derives more from
    them, the check against it sends every row through the builder."""
    from brakevib.model.quantity import Quantity

    class Derived:
        parameter_names = ("a", "twice_a")

        def quantity(self, name):
            return Quantity(name, bounds=(0.0, 10.0))

        def vector(self, values, **options):
            a = values.get("a", 1.0)
            return np.array([a, 2 * a])

    assert sample_vectors(Derived(), {}, {}, ["a"], [[1.5], [3.0]]).tolist() == [[1.5, 3.0], [3.0, 6.0]]
    with pytest.raises(ParameterError, match="sample 1: a = 11: must be <= 10"):
        sample_vectors(Derived(), {}, {}, ["a"], [[1.5], [11.0]])
