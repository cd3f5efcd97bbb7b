"""The belt oscillator m q'' + c q' + k q = N mu(q' - v) with the paper's cubic law:
steady sliding loses stability where the equivalent damping c - N mu'(-v) crosses zero,
mu'(vr) = alpha - 3 beta vr^2. The traced onsets against that closed form, and
nonlinear simulations against the linear prediction."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from brakevib.integrate import integrate
from brakevib.model.belt import BELT
from brakevib.stability import BeltProblem, critical_value, onset_nature, stability_map

sys.path.insert(0, str(Path(__file__).parent))
from stability_helpers import rate_and_frequency  # noqa: E402

MU_S, MU_M, V_M = 0.57, 0.35, 0.5  # the belt's defaults
ALPHA = 3 * (MU_S - MU_M) / (2 * V_M)
BETA = (MU_S - MU_M) / (2 * V_M**3)


def slope(v):
    """d mu / d vr at steady sliding, vr = -v."""
    return ALPHA - 3 * BETA * v**2


def problem(**values):
    return BeltProblem({"c": 0.1, **values})


def test_critical_belt_speed_is_where_equivalent_damping_vanishes():
    # c = N s(v): v_c = sqrt((alpha - c / N) / (3 beta)) = 0.46057 m/s; unstable below it
    onset = critical_value(problem(), "belt_speed", 0.05, 0.49)
    exact = math.sqrt((ALPHA - 0.1) / (3 * BETA))
    assert onset.critical_value == pytest.approx(exact, rel=1e-9)
    assert onset.unstable_side == "below" and onset.kind == "hopf"
    assert onset.frequency_hz == pytest.approx(1 / (2 * math.pi), rel=1e-9)  # sqrt(k / m) at zero damping


def test_critical_N_and_damping():
    v = 0.2
    onset = critical_value(problem(belt_speed=v), "N", 0.01, 2.0)
    assert onset.critical_value == pytest.approx(0.1 / slope(v), rel=1e-9)
    assert onset.unstable_side == "above"
    onset = critical_value(problem(belt_speed=0.3), "c", 0.0, 1.0)
    assert onset.critical_value == pytest.approx(1.0 * slope(0.3), rel=1e-9)
    assert onset.unstable_side == "below"
    stable = critical_value(problem(belt_speed=0.6), "N", 0.01, 2.0)  # beyond v_m: positive slope damping
    assert stable.critical_value is None and stable.stable_throughout


def test_map_boundary_is_traced_to_the_closed_form():
    speeds = np.linspace(0.05, 0.45, 9)
    ds = stability_map(problem(), ("N", np.linspace(0.05, 2.0, 40)), ("belt_speed", speeds))
    assert ds["max_real"].dims == ("belt_speed", "N")
    exact = 0.1 / slope(speeds)
    traced = ds["boundary"].sel(crossing=0).values
    assert np.max(np.abs(traced / exact - 1)) < 1e-9
    # the grid agrees: unstable exactly right of the traced boundary
    right_of = ds["N"].values[None, :] > exact[:, None]
    assert np.array_equal(ds["unstable"].values == 1, right_of)
    assert ds["max_real"].attrs["units"] == "1/s" and ds.attrs["traced_along"] == "N"


@pytest.mark.parametrize("factor", [1.03, 0.97])
def test_small_perturbation_decays_or_grows_at_the_predicted_rate(factor):
    v = factor * math.sqrt((ALPHA - 0.1) / (3 * BETA))  # 3 % beyond / before the onset
    prob = problem(belt_speed=v)
    mode = prob.modes().least_stable
    # the linear prediction is the closed form: sigma = (N s - c) / 2m, omega^2 = k/m - sigma^2
    sigma = (slope(v) - 0.1) / 2
    assert mode.growth_rate == pytest.approx(sigma, rel=1e-12)
    assert mode.frequency_hz == pytest.approx(math.sqrt(1 - sigma**2) / (2 * math.pi), rel=1e-12)
    p = prob.vector()
    z_eq = prob.linearise()[1]
    traj = integrate(BELT, p, z_eq + [0.0, 1e-6], 300.0, dt=1e-2, sample_rate=None)
    rate, freq = rate_and_frequency(traj.times, traj.states[:, 1])
    assert (rate < 0) == (factor > 1)
    # velocity amplitudes A stay below 1.5e-4 m/s: the cubic term of the law changes the
    # rate by (3/8) N beta A^2 / m < 1e-8 1/s, under 1e-6 of sigma
    assert rate == pytest.approx(sigma, rel=1e-4)
    assert freq == pytest.approx(mode.frequency_hz, rel=1e-6)


def test_onset_is_supercritical_with_the_averaging_amplitude():
    onset = critical_value(problem(), "belt_speed", 0.05, 0.49)
    nature = onset_nature(problem(), onset, offset=0.01)
    assert nature.nature == "supercritical"
    assert all(not r.sustained for r in nature.runs if r.side == "stable")
    assert nature.cycle.sticks is False  # 1 % beyond the onset the cycle slides throughout
    # first-order averaging: velocity amplitude A^2 = 4 (N s(v) - c) / (3 N beta); the
    # cycle from a small start and the far starts agree (one attractor)
    v = onset.critical_value * 0.99
    prob = problem(belt_speed=v)
    z_eq = prob.linearise()[1]
    traj = integrate(BELT, prob.vector(), z_eq + [0.0, 1e-3], 3000.0, dt=1e-2, sample_rate=None)
    tail = traj.states[-len(traj.times) // 20 :, 1]
    amplitude = 0.5 * (tail.max() - tail.min())
    predicted = math.sqrt(4 * (slope(v) - 0.1) / (3 * BETA))
    assert amplitude == pytest.approx(predicted, rel=0.01)  # averaging errs by O(offset) = 1 %
