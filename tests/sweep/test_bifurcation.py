"""Orbit diagrams: the sections against analytic orbits, regime changes where theory puts
them (the belt's Hopf point, Rossler's first period doubling from Floquet multipliers,
Lorenz's coexisting attractors), worker independence, the Dataset and its NetCDF file."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from brakevib.dynamics import OrbitSettings, Section, orbit_diagram, record_orbit
from brakevib.errors import ParameterError
from brakevib.integrate import integrate
from brakevib.model import BELT, LORENZ, ROSSLER
from brakevib.model.belt import belt_equilibrium
from brakevib.model.linear import linear_system
from brakevib.model.lorenz import lorenz_equilibrium
from brakevib.model.parameters import BrakeParameters
from brakevib.results import load, save
from brakevib.sweep.diagram import brake_bifurcation, parse_values, parse_vary, sweep_variable

ROTATION, ROTATION_P = linear_system([[0.0, 1.0], [-1.0, 0.0]])  # x = cos t, y = -sin t from (1, 0)


DT = 1e-3
HERMITE = 1e-12  # cubic Hermite interpolation within a step: error O(dt^4)


@pytest.mark.parametrize(
    "section, value, first, count, tol",
    [
        (Section("z0"), 1.0, 2 * math.pi, 7, 1e-10),  # maxima of cos t (parabolic vertex)
        (Section("z0", "poincare", "z1", 0.0, -1), 1.0, 2 * math.pi, 7, HERMITE),  # y = -sin t falls through 0
        (Section("z0", "poincare", "z1", 0.0, +1), -1.0, math.pi, 8, HERMITE),  # and rises
        (Section("z0", "poincare", "z1", 0.0, 0), 1.0, math.pi, 15, HERMITE),  # both: x = -1, 1, -1, ...
    ],
)
def test_sections_of_a_circle(section, value, first, count, tol):
    s = OrbitSettings(dt=DT, duration=50.0, transient=0.0, section=section)
    rec = record_orbit(ROTATION, ROTATION_P, np.array([1.0, 0.0]), s)
    assert rec.samples.size == count == rec.found
    if section.direction == 0:
        np.testing.assert_allclose(rec.samples, -np.cos(np.arange(1, 16) * math.pi + math.pi), atol=HERMITE)
        np.testing.assert_allclose(np.diff(rec.times), math.pi, atol=1e-9)
    else:
        np.testing.assert_allclose(rec.samples, value, atol=tol)
        np.testing.assert_allclose(np.diff(rec.times), 2 * math.pi, atol=1e-9)
    assert rec.times[0] == pytest.approx(first, abs=1e-9)


def test_strobe_of_a_circle():
    s = OrbitSettings(dt=1e-3, duration=10.0, transient=0.0, section=Section("z0", "strobe", period=0.5))
    rec = record_orbit(ROTATION, ROTATION_P, np.array([1.0, 0.0]), s)
    np.testing.assert_allclose(rec.times, 0.5 * np.arange(1, 21), atol=1e-12)
    np.testing.assert_allclose(rec.samples, np.cos(rec.times), atol=1e-10)


# -- the belt across its Hopf point ------------------------------------------------------


BELT_P = BELT.pack({"c": 0.1, "friction_law": 1, "eps": 1e-3})


def _hopf_speed(p):
    """c - N mu'(-v) = 0 with mu'(vr) = alpha - 3 beta vr^2 (the tanh term is flat there)."""
    m, c, k, n, v, mu_s, mu_m, v_m = p[:8]
    alpha, beta = 1.5 * (mu_s - mu_m) / v_m, 0.5 * (mu_s - mu_m) / v_m**3
    return math.sqrt((alpha - c / n) / (3 * beta))


@pytest.fixture(scope="module")
def belt_diagram():
    values = np.array([0.31, 0.35, 0.39, 0.43, 0.47, 0.51, 0.55, 0.59])
    s = OrbitSettings(dt=1e-3, duration=200.0, transient=150.0, section=Section("q"), lyapunov="tangent")
    # from rest: the belt drags the mass off, a large first swing
    return orbit_diagram(BELT, BELT_P, "belt_speed", values, s, z0=np.zeros(2), workers=2)


def test_belt_loses_steady_sliding_at_its_hopf_point(belt_diagram):
    v_hopf = _hopf_speed(BELT_P)
    assert v_hopf == pytest.approx(0.4606, abs=1e-4)
    speeds = belt_diagram["belt_speed"].values
    regime = belt_diagram["regime"].values
    assert list(regime[speeds < v_hopf]) == ["periodic"] * int(np.sum(speeds < v_hopf))
    assert list(regime[speeds > v_hopf]) == ["steady"] * int(np.sum(speeds > v_hopf))
    # the stick-slip cycle: one maximum per period, zero largest exponent
    below = belt_diagram.sel(belt_speed=speeds[speeds < v_hopf])
    assert np.all(below["period_samples"] == 1)
    # zero up to the finite-time error, a few 1/T (T = 200)
    assert np.all(np.abs(below["largest_lyapunov"]) < 0.02)


def test_belt_exponent_at_steady_sliding_is_the_eigenvalue(belt_diagram):
    speeds = belt_diagram["belt_speed"].values
    for v in speeds[speeds > _hopf_speed(BELT_P)]:
        p = BELT_P.copy()
        p[BELT.parameter_names.index("belt_speed")] = v
        expected = np.linalg.eigvals(BELT.jac(0.0, belt_equilibrium(p), p)).real.max()
        assert float(belt_diagram["largest_lyapunov"].sel(belt_speed=v)) == pytest.approx(expected, rel=0.02)


# -- Rossler's first period doubling ------------------------------------------------------


def _floquet_multiplier(c):
    """The non-trivial Floquet multiplier closest to -1 of Rossler's cycle (a = b = 0.2):
    the cycle from the package's RK4, one period of the variational equations by scipy."""
    p = ROSSLER.pack({"c": c})
    z = integrate(ROSSLER, p, np.array([1.0, 1.0, 0.0]), 1500.0, dt=0.01, sample_rate=1.0).states[-1]

    def f(t, u):
        x, y, zz = u[:3]
        J = np.array([[0, -1, -1], [1, 0.2, 0], [zz, 0, x - c]])
        return np.concatenate([[-y - zz, x + 0.2 * y, 0.2 + zz * (x - c)], (J @ u[3:].reshape(3, 3)).ravel()])

    def section(t, u):
        return u[1]

    section.direction = 1
    sol = solve_ivp(f, (0, 15), np.concatenate([z, np.eye(3).ravel()]), rtol=1e-10, atol=1e-12, events=section)
    start = sol.y_events[0][0]
    sol = solve_ivp(f, (0, 15), np.concatenate([start[:3], np.eye(3).ravel()]), rtol=1e-10, atol=1e-12,
                    events=section)  # fmt: skip
    k = int(np.argmax(sol.t_events[0] > 0.5))
    mult = np.linalg.eigvals(sol.y_events[0][k][3:].reshape(3, 3))
    return float(mult[np.argmin(np.abs(mult + 1))].real)


def test_rossler_period_doubles_where_a_floquet_multiplier_crosses_minus_one():
    values = np.array([2.5, 2.75, 2.87, 3.2])
    s = OrbitSettings(dt=0.02, duration=600.0, transient=2000.0, section=Section("x"))
    ds = orbit_diagram(ROSSLER, ROSSLER.pack(), "c", values, s, z0=np.array([1.0, 1.0, 0.0]), workers=2)
    assert list(ds["regime"].values) == ["periodic"] * 4
    assert list(ds["period_samples"].values) == [1, 1, 2, 2]
    # theory: the period-1 cycle's multiplier passes -1 between 2.75 and 2.87
    assert _floquet_multiplier(2.75) > -1 > _floquet_multiplier(2.87)
    # a period-2 orbit takes about twice the time of the period-1 one
    assert float(ds["period"].sel(c=2.87)) == pytest.approx(2 * float(ds["period"].sel(c=2.75)), rel=0.05)


# -- hysteresis: Lorenz's chaotic attractor coexists with the stable equilibria ---------


def test_up_down_sweep_finds_lorenz_coexisting_attractors():
    """For 24.06 < rho < 24.74 the equilibria C+- are stable beside the strange attractor
    (Kaplan & Yorke 1979): sweeping up from C+ stays steady, sweeping down from chaos stays
    chaotic; above 24.74 only chaos remains."""
    values = [24.2, 24.4, 24.6, 25.0]
    start = lorenz_equilibrium(LORENZ.pack({"rho": 24.2})) + np.array([0.01, 0.0, 0.0])
    s = OrbitSettings(dt=0.01, duration=500.0, transient=100.0, section=Section("z"), lyapunov="tangent")
    ds = orbit_diagram(LORENZ, LORENZ.pack(), "rho", values, s, z0=start, sweep="up-down", workers=1)
    assert list(ds["direction"].values) == ["up", "down"]
    assert list(ds["regime"].sel(direction="up").values) == ["steady", "steady", "steady", "chaotic"]
    assert list(ds["regime"].sel(direction="down").values) == ["chaotic"] * 4
    assert np.all(ds["largest_lyapunov"].sel(direction="down") > 0.5)


# -- the Dataset --------------------------------------------------------------------------


def test_results_do_not_depend_on_the_number_of_workers():
    s = OrbitSettings(dt=0.01, duration=100.0, transient=20.0, section=Section("z"), lyapunov="tangent")
    values = [20.0, 24.0, 28.0, 35.0, 99.5]
    one = orbit_diagram(LORENZ, LORENZ.pack(), "rho", values, s, z0=np.array([1.0, 1.0, 1.0]), workers=1)
    two = orbit_diagram(LORENZ, LORENZ.pack(), "rho", values, s, z0=np.array([1.0, 1.0, 1.0]), workers=2)
    for name in one.data_vars:
        np.testing.assert_array_equal(one[name].values, two[name].values)


def test_dataset_layout_and_netcdf_round_trip(tmp_path):
    calls = []
    s = OrbitSettings(dt=0.01, duration=200.0, transient=50.0, section=Section("z"), lyapunov="two-trajectory")
    # rho = 1.2: a node (real eigenvalues), no maxima at all; rho = 28: chaos, many
    ds = orbit_diagram(LORENZ, LORENZ.pack(), "rho", [1.2, 28.0], s, z0=np.array([1.0, 1.0, 1.0]), workers=1,
                       progress=calls.append)  # fmt: skip
    assert calls == [0.5, 1.0]
    assert ds["samples"].dims == ("rho", "sample")
    counts = ds["n_samples"].values
    assert counts[0] <= 2 < 100 < counts[1] == ds.sizes["sample"]  # round-off wiggles at most, at the node
    assert np.all(np.isnan(ds["samples"].values[0, counts[0]:])) and np.all(np.isfinite(ds["samples"].values[1]))
    assert list(ds["regime"].values) == ["steady", "chaotic"]
    assert ds["regime"].dtype.kind == "U"
    assert ds.attrs["regime_period_rtol"] == 1e-3 and ds.attrs["lyapunov_method"] == "two-trajectory"
    path = save(ds, tmp_path / "bif.nc")
    back = load(path)
    assert list(back["regime"].values) == list(ds["regime"].values)
    np.testing.assert_array_equal(back["largest_lyapunov"].values, ds["largest_lyapunov"].values)


def test_brake_sweep_coordinates_in_user_units_and_stiffness_pairs():
    params = BrakeParameters()
    ds = brake_bifurcation(params, "speed", np.array([0.0, 20.0, 60.0]), duration=0.05, transient=0.3, workers=1)
    assert ds["speed"].attrs["units"] == "km/h"
    np.testing.assert_array_equal(ds["speed"].values, [0.0, 20.0, 60.0])
    # v = 0 is the static case: the pads rest on the disc
    assert list(ds["motion"].values) == ["stick", "slip", "slip"]
    # sliding speeds: the pads barely move against the disc, so |vr| is about v
    np.testing.assert_allclose(ds["min_sliding_speed_pad1"].values[1:], np.array([20.0, 60.0]) / 3.6, rtol=0.01)
    # the reference for the exponent: the largest real eigenvalue at steady sliding
    assert float(ds["steady_sliding_rate"].sel(speed=20.0)) < 0
    # pad_stiffness sets k1 and k3 together: both pads settle at mu0 p / k
    ks = np.array([1e7, 6e7])
    ds = brake_bifurcation(params, "pad_stiffness", ks, duration=0.05, transient=0.5, workers=1)
    mu0 = 0.57 - params.alpha * params.speed + params.beta * params.speed**3
    x1 = ds["final_state"].sel(state="x1").values
    x3 = ds["final_state"].sel(state="x3").values
    np.testing.assert_allclose(x1, mu0 * params.pressure / ks, rtol=1e-3)
    np.testing.assert_allclose(x3, mu0 * params.pressure / ks, rtol=1e-3)
    assert ds["pad_stiffness"].attrs["units"] == "N/m"


def test_sweep_parsing_and_errors():
    np.testing.assert_allclose(parse_values("0:100:5"), [0, 25, 50, 75, 100])
    np.testing.assert_allclose(parse_values("1000, 6000"), [1000, 6000])
    var, values = parse_vary("disc_stiffness=1e7:6e7:6")
    assert var.fields == ("k2x", "k2y") and values.size == 6
    assert sweep_variable("c12").display_unit == "N*s/m"  # pint's spelling, as every parameter unit
    for bad in ("speed", "speed=1:2", "speed=a:b:3", "speed=1:2:0", "warp=1:2:3"):
        with pytest.raises(ParameterError):
            parse_vary(bad)
    s = OrbitSettings(dt=0.01, duration=1.0, transient=0.0, section=Section("q"))
    with pytest.raises(ParameterError, match="unknown parameter"):
        orbit_diagram(BELT, BELT.pack(), "nope", [1.0], s)
    with pytest.raises(ParameterError, match="unknown coordinate"):
        orbit_diagram(BELT, BELT.pack(), "c", [1.0], OrbitSettings(dt=0.01, duration=1.0, transient=0.0,
                                                                    section=Section("x9")))  # fmt: skip
    with pytest.raises(ParameterError):
        brake_bifurcation(BrakeParameters(), "pressure", np.array([-5.0]), duration=0.01, transient=0.0)


def test_a_plugin_systems_orbit_diagram_on_the_ensemble_engine_meets_its_closed_forms(tmp_path):
    """A user's Duffing oscillator (a file outside the package, beta = 0: the damped linear
    oscillator) swept over its quantity ``damping`` on the generic ensemble kernels: the
    coordinate in the quantity's unit, the tangent exponent and the steady state's rate both
    the real part of the eigenvalues, -delta/2; the same samples as one value per task."""
    import shutil
    from pathlib import Path

    from brakevib.model import get_system
    from brakevib.sweep.diagram import system_bifurcation

    plugin = tmp_path / "duffing.py"
    shutil.copy(Path(__file__).parents[1] / "plugins" / "duffing.py", plugin)
    system = get_system(f"{plugin}:DUFFING")
    p, deltas = system.vector({"beta": 0.0}), np.array([0.1, 0.2])
    settings = OrbitSettings(dt=0.01, duration=200.0, transient=10.0, section=Section("x"), lyapunov="tangent",
                             align=10.0)  # fmt: skip
    common = dict(z0=np.array([0.1, 0.0]), workers=1)
    ds = system_bifurcation(system, p, "damping", deltas, settings, engine="ensemble", **common)
    one = system_bifurcation(system, p, "damping", deltas, settings, engine="values", **common)
    assert ds["delta"].attrs["units"] == "1/s" and ds.attrs["rate_unit"] == "1/s"
    np.testing.assert_array_equal(ds["samples"].values, one["samples"].values)
    np.testing.assert_allclose(ds["steady_state_rate"].values, -deltas / 2, rtol=1e-12)
    np.testing.assert_allclose(ds["largest_lyapunov"].values, -deltas / 2, rtol=5e-3)
    assert ds["steady_state_rate"].attrs["units"] == "1/s"
