"""The regime rule of brakevib.dynamics.regimes, case by case, then on systems whose
regime is known (Lorenz at rho = 20 and 28, Rossler period 1, 2 and its chaotic band)."""

import math

import numpy as np
import pytest

from brakevib.dynamics import OrbitSettings, RegimeRule, Section, classify, orbit_diagram
from brakevib.dynamics.regimes import REGIMES
from brakevib.model import LORENZ, ROSSLER

T = np.arange(1, 61) * 2.0  # sample times: one sample every 2 time units


def test_diverged_comes_first():
    assert classify(np.ones(60), T, 1.0, 1.0, 1.0, diverged=True).name == "diverged"


def test_steady_by_size_or_by_decay():
    assert classify(np.ones(60), T, 1e-9, 1e-9, 1.0).name == "steady"  # below steady_rtol * M
    assert classify(np.ones(60), T, 1.0, 0.75, 5.0).name == "steady"  # shrinking by 25 %: still decaying
    assert classify(np.ones(60), T, 1.0, 0.85, 5.0).name != "steady"


def test_growing_or_sampleless_motion_is_undetermined():
    assert classify(np.linspace(0, 1, 60), T, 1.0, 1.3, 5.0).name == "undetermined"  # grows by 30 %
    assert classify(np.ones(3), T[:3], 1.0, 1.0, 5.0).name == "undetermined"


@pytest.mark.parametrize("period", [1, 2, 3, 7])
def test_periodic_finds_the_smallest_period(period):
    pattern = np.sin(np.arange(period) + 0.3) + 2.0
    samples = np.tile(pattern, 60 // period + 1)[:60] + 1e-6 * np.random.default_rng(0).standard_normal(60)
    reg = classify(samples, T, 2.0, 2.0, 3.0)
    assert reg.name == "periodic"
    assert reg.period_samples == period
    assert reg.period == pytest.approx(2.0 * period)


def test_period_needs_enough_repeats():
    rule = RegimeRule(max_period=32, min_repeats=3)
    samples = np.tile(np.arange(25.0), 2)[:50]  # period 25 seen only twice
    assert classify(samples, T[:50], 25.0, 25.0, 25.0, rule=rule).name == "aperiodic"


def test_chaotic_versus_quasiperiodic_by_the_exponent():
    samples = np.random.default_rng(1).uniform(0, 1, 60)
    assert classify(samples, T, 1.0, 1.0, 1.0).name == "aperiodic"
    # zero threshold: max(3 sigma, zero_per_cycle / tau) = max(0.003, 0.01 / 2) = 0.005
    assert classify(samples, T, 1.0, 1.0, 1.0, largest_lyapunov=0.006, lyapunov_error=0.001).name == "chaotic"
    assert classify(samples, T, 1.0, 1.0, 1.0, largest_lyapunov=0.004, lyapunov_error=0.001).name == "quasiperiodic"
    assert classify(samples, T, 1.0, 1.0, 1.0, largest_lyapunov=0.02, lyapunov_error=0.01).name == "quasiperiodic"
    assert classify(samples, T, 1.0, 1.0, 1.0, largest_lyapunov=math.nan).name == "aperiodic"


def test_rule_is_stored_with_the_result_and_regimes_on_known_systems():
    s = OrbitSettings(dt=0.01, duration=300.0, transient=100.0, section=Section("z"), lyapunov="tangent")
    lorenz = orbit_diagram(LORENZ, LORENZ.pack(), "rho", [20.0, 28.0], s, z0=np.array([1.0, 1.0, 1.0]), workers=1)
    assert list(lorenz["regime"].values) == ["steady", "chaotic"]
    for key, value in RegimeRule().as_attrs().items():
        assert lorenz.attrs[key] == value
    s = OrbitSettings(dt=0.02, duration=600.0, transient=1000.0, section=Section("x"), lyapunov="tangent")
    rossler = orbit_diagram(ROSSLER, ROSSLER.pack(), "c", [2.5, 3.5, 5.0], s, z0=np.array([1.0, 1.0, 0.0]), workers=1)
    assert list(rossler["regime"].values) == ["periodic", "periodic", "chaotic"]
    assert list(rossler["period_samples"].values) == [1, 2, 0]
    assert set(rossler["regime"].values) <= set(REGIMES)
