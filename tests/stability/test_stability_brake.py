"""The disc brake's steady sliding: where it is unstable, checked against the hand-built
tangential subsystem and against nonlinear simulations of the full model."""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from brakevib.model.brake import steady_sliding
from brakevib.model.parameters import BrakeParameters
from brakevib.simulation import simulate
from brakevib.stability import BrakeProblem, critical_value, onset_nature, stability_map
from brakevib.units import KMH

sys.path.insert(0, str(Path(__file__).parent))
from stability_helpers import rate_and_frequency  # noqa: E402
from test_stability_modes import brake_matrices, quadratic_eigenvalues  # noqa: E402


def hand_built_max_real(pressure, speed_kmh):
    P = BrakeParameters().with_(pressure=pressure, speed=speed_kmh * KMH)
    M, _, (Cx, Kx) = brake_matrices(P)
    return np.max(quadratic_eigenvalues(M, Cx, Kx).real)


def test_table1_is_linearly_stable_up_to_6000_newton():
    ds = stability_map(BrakeProblem(), ("pressure", np.linspace(1000, 6000, 11)), ("speed", np.linspace(0, 100, 21)))
    assert float(ds["max_real"].max()) < -8.0  # -8.2 1/s at 6000 N, 0 km/h: the disc mode, damped
    assert np.all(np.isnan(ds["boundary"].values))
    assert ds["speed"].attrs["units"] == "km/h" and ds["pressure"].attrs["units"] == "N"


@pytest.mark.parametrize("speed_kmh", [0.0, 20.0, 40.0, 80.0])
def test_critical_pressure_matches_the_hand_built_tangential_subsystem(speed_kmh):
    onset = critical_value(BrakeProblem(), "pressure", 1000, 100000, fixed={"speed": speed_kmh})
    expected = brentq(hand_built_max_real, 1000, 100000, args=(speed_kmh,), xtol=1e-9)
    assert onset.critical_value == pytest.approx(expected, rel=1e-8)
    assert onset.kind == "hopf" and onset.unstable_side == "above"
    assert onset.frequency_hz == pytest.approx(275.75, abs=0.01)  # the disc's tangential mode


def test_no_onset_beyond_the_friction_minimum():
    # above v_m = 90 km/h the friction slope is positive damping: stable at any pressure
    onset = critical_value(BrakeProblem(), "pressure", 1000, 100000, fixed={"speed": 95.0})
    assert onset.critical_value is None and onset.stable_throughout


@pytest.mark.parametrize("pressure", [12000.0, 16000.0])
def test_simulation_decays_or_grows_at_the_predicted_rate(pressure):
    # onset at 13923 N for 40 km/h: 12 kN decays, 16 kN grows, both from steady sliding
    mode = BrakeProblem().modes({"pressure": pressure, "speed": 40.0}).least_stable
    params = BrakeParameters().with_(pressure=pressure, speed=40 * KMH)
    ds = simulate(params, duration=1.0, initial="steady", perturbation={"dx2": 1e-3})
    keep = ds["time"].values > 0.05  # the pad modes (|sigma| > 900 1/s) have died out
    x2 = ds["x2"].values - steady_sliding(params)[2]
    rate, freq = rate_and_frequency(ds["time"].values[keep], x2[keep])
    assert (rate > 0) == (pressure > 13923)
    # relative velocities stay below 0.02 m/s against 11 m/s sliding: linear to 1e-5
    assert rate == pytest.approx(mode.growth_rate, rel=1e-4)
    assert freq == pytest.approx(mode.frequency_hz, rel=1e-6)


def test_onset_at_40_kmh_is_supercritical():
    problem = BrakeProblem(friction="sgn")  # its runs slide throughout: sgn's plain RK4 is the faster
    onset = critical_value(problem, "pressure", 1000, 100000, fixed={"speed": 40.0})
    nature = onset_nature(problem, onset, offset=0.05, max_duration=30.0)
    assert nature.nature == "supercritical" and nature.response == "dx2"
    cycles = [r.final_amplitude for r in nature.runs if r.side == "unstable"]
    assert max(cycles) / min(cycles) < 1.01  # near and far starts end on one cycle
    assert max(cycles) < 40 * KMH  # the disc's velocity swing stays below the sliding speed
    assert nature.cycle.sticks is False


def test_stiffness_aliases_and_speed_units():
    from brakevib.model.brake import parameters_of

    problem = BrakeProblem()
    params = parameters_of(problem.vector({"pad_stiffness": 4e7, "disc_stiffness": 1e7, "speed": 72.0}))
    assert (params.k1, params.k3, params.k2x, params.k2y) == (4e7, 4e7, 1e7, 1e7)
    assert params.speed == pytest.approx(20.0)
    assert problem.unit("speed") == "km/h" and problem.unit("pad_stiffness") == "N/m"
    assert problem.parse("speed", "20 m/s") == pytest.approx(72.0)
    assert problem.value("speed") == pytest.approx(BrakeParameters().speed * 3.6, rel=1e-15)  # km/h, Table 1
    with pytest.raises(ValueError, match="speed"):
        problem.vector({"speed": -1.0})


@pytest.mark.parametrize("pressure, speed_kmh", [(5000.0, 0.0), (22348.5, 0.0), (60000.0, 40.0)])
def test_antisymmetric_pad_mode_has_closed_form_damping(pressure, speed_kmh):
    # x1 = -x3 with the disc at rest: m1 x1'' + (c1 - p s) x1' + k1 x1 = 0 exactly, so this
    # mode's onset is p = c1 / s(v) (22348 N at v -> 0) at sqrt(k1 / m1) / 2 pi = 2165.8 Hz
    P = BrakeParameters().with_(pressure=pressure, speed=speed_kmh * KMH)
    s = P.alpha - 3 * P.beta * P.speed**2
    modes = BrakeProblem(P).modes().modes
    pad = next(m for m in modes if m.participation["x2"] < 1e-20 and m.participation["x1"] > 0.4)
    sigma = (pressure * s - P.c1) / (2 * P.m1)
    assert pad.growth_rate == pytest.approx(sigma, rel=1e-9, abs=1e-9 * abs(pad.eigenvalue))
    assert pad.frequency_hz == pytest.approx(np.sqrt(P.k1 / P.m1 - sigma**2) / (2 * np.pi), rel=1e-12)
