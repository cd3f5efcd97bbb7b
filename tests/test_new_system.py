"""A new system in one file, with no edit of the package: every command runs the
plug-ins of ``tests/plugins/`` through ``--system FILE.py:NAME``, each result checked
against a closed form:

* Duffing (``duffing.py``): its damped equilibrium, the origin, has the eigenvalues
  -delta/2 +- i sqrt(alpha - delta^2/4) (stability), hence two Lyapunov exponents equal
  to -delta/2 summing to the trace -delta (lyapunov, ensemble); with beta = 0 it is the
  linear oscillator, whose free motion is known in closed form (simulate) and whose
  forced response is the circle of amplitude gamma / sqrt((alpha - w^2)^2 + (delta w)^2)
  and period 2 pi / w, steady without forcing (bifurcation);
* the 2-DOF friction oscillator (``friction2dof.py``): steady sliding in closed form
  (simulate), its modes = the roots of det(M s^2 + C s + K) = 0 with the friction slope
  in C (stability), and the critical belt speed where the largest real part of those
  roots crosses zero (stability --critical); its contact sticks and slips in the
  event-driven integrator with its energy balanced (a conservation law);
* a user's copy of the Hopf normal form (``normal_form.py``): the cycle of radius
  sqrt(mu), period 2 pi / omega and radial multiplier exp(-2 mu T) (periodic-orbit,
  continuation).

Units: every command reports the plug-in's own (time in s, rates in 1/s, the
parameter's unit). The commands run in this process (``cli.main.main``), files are
real NetCDF / Zarr.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scipy.optimize import brentq

from brakevib.cli.main import main

PLUGINS = Path(__file__).resolve().parent / "plugins"
DUFFING = f"{PLUGINS / 'duffing.py'}:DUFFING"
FRICTION = f"{PLUGINS / 'friction2dof.py'}:FRICTION2DOF"
NORMAL_FORM = f"{PLUGINS / 'normal_form.py'}:NORMAL_FORM"


def run(capsys, *args: str) -> dict:
    """The JSON a command prints (it must succeed)."""
    capsys.readouterr()
    status = main([*args, "--json"])
    out = capsys.readouterr()
    assert status == 0, out.err
    return json.loads(out.out)


def key(out: dict, *names: str):
    """The first of ``names`` in ``out`` (a key whose spelling another helper may set)."""
    for name in names:
        if name in out:
            return out[name]
    raise AssertionError(f"none of {names} in {sorted(out)}")


# -- Duffing: the damped equilibrium ------------------------------------------------------

DELTA, ALPHA = 0.3, 1.0
RATE = -DELTA / 2  # the real part of both eigenvalues
OMEGA_D = math.sqrt(ALPHA - DELTA**2 / 4)


def test_simulate_duffing_is_the_damped_linear_oscillator(capsys, tmp_path):
    """beta = 0: x(t) = x0 e^(-delta t / 2) (cos wd t + delta / (2 wd) sin wd t) from
    (x0, 0); RK4 with dt = 0.01 is within dt^4 of it."""
    out = tmp_path / "duffing.nc"
    run(capsys, "simulate", "--system", DUFFING, "--set", "beta=0", "--set", f"delta={DELTA}", "-t", "20",
        "-o", str(out))  # fmt: skip
    with xr.open_dataset(out) as ds:
        t = ds["time"].values
        exact = 0.1 * np.exp(RATE * t) * (np.cos(OMEGA_D * t) + DELTA / (2 * OMEGA_D) * np.sin(OMEGA_D * t))
        assert t[-1] == pytest.approx(20.0)
        assert np.max(np.abs(ds["x"].values - exact)) < 1e-9
        assert ds["time"].attrs["units"] == "s" and ds["x"].attrs["units"] == "m" and ds["v"].attrs["units"] == "m/s"


def test_lyapunov_of_duffing_is_the_real_part_of_its_eigenvalues(capsys):
    """Both exponents are -delta/2; their sum is the trace -delta at every point. The
    finite-time estimate of a focus oscillates within ln(cond V) / T of the limit (V:
    the eigenvectors), T the recorded time."""
    out = run(capsys, "lyapunov", "--system", DUFFING, "--set", f"delta={DELTA}", "-k", "2", "--method", "tangent")
    exponents = np.array(out["exponents"])
    V = np.linalg.eig(np.array([[0.0, 1.0], [-ALPHA, -DELTA]]))[1]
    bound = math.log(np.linalg.cond(V)) / out["settings"]["duration"]
    assert np.max(np.abs(exponents - RATE)) < bound
    assert exponents.sum() == pytest.approx(-DELTA, abs=1e-9)
    assert out["units"] == "1/s"


def test_stability_of_duffing_gives_the_closed_form_eigenvalues(capsys):
    out = run(capsys, "stability", "--system", DUFFING, "--set", f"delta={DELTA}")
    eigenvalues = [complex(*mode["eigenvalue"]) for mode in out["modes"]]
    assert any(abs(abs(lam.imag) - OMEGA_D) < 1e-12 for lam in eigenvalues)
    for lam in eigenvalues:
        assert lam.real == pytest.approx(RATE, abs=1e-12) and abs(lam.imag) == pytest.approx(OMEGA_D, abs=1e-12)
    assert out["max_real"] == pytest.approx(RATE, abs=1e-12) and out["stable"] is True
    assert out["frequency_hz"] == pytest.approx(OMEGA_D / (2 * math.pi), rel=1e-12)


def test_bifurcation_of_duffing_steady_then_the_forced_circle(capsys, tmp_path):
    """beta = 0, w = 1.2: no forcing, the orbit settles on the origin (steady); forced,
    on the response of amplitude gamma / sqrt((alpha - w^2)^2 + (delta w)^2), period 2 pi / w."""
    w, gamma = 1.2, 0.2
    out_nc = tmp_path / "diagram.nc"
    out = run(capsys, "bifurcation", "--system", DUFFING, "--set", "beta=0", "--vary", f"gamma=0,{gamma}",
              "--workers", "1", "-o", str(out_nc))  # fmt: skip
    assert out["regime"] == ["steady", "periodic"]
    assert out["period"][1] == pytest.approx(2 * math.pi / w, rel=1e-6)
    assert out["units"] == "m/s**2"  # the plug-in's unit of gamma
    amplitude = gamma / math.sqrt((ALPHA - w * w) ** 2 + (0.2 * w) ** 2)
    with xr.open_dataset(out_nc) as ds:
        last = ds["samples"].values[1, int(ds["n_samples"].values[1]) - 1]
        assert last == pytest.approx(amplitude, rel=1e-6)
        assert ds["samples"].attrs["units"] == "m" and ds["gamma"].attrs["units"] == "m/s**2"
        assert ds["period"].attrs["units"] == "s"


def test_ensemble_of_duffing_gives_the_largest_exponent_per_point(capsys, tmp_path):
    """A store of two damping rates: the largest exponent of each is -delta/2 (within
    the finite-time bound of the Lyapunov test), and the store names the plug-in so
    that a reader gets the system back."""
    store = tmp_path / "store.zarr"
    deltas = (0.2, 0.4)
    run(capsys, "ensemble", "--system", DUFFING, "--vary", "delta=" + ",".join(map(str, deltas)), "-t", "300",
        "--transient", "100", "--lyapunov-every", "10", "--workers", "0", "-o", str(store))  # fmt: skip
    with xr.open_zarr(store, consolidated=False) as ds:
        largest = ds["largest_lyapunov"].values
        assert ds.attrs["system"] == DUFFING
    for delta, value in zip(deltas, largest):
        V = np.linalg.eig(np.array([[0.0, 1.0], [-ALPHA, -delta]]))[1]
        assert abs(value + delta / 2) < math.log(np.linalg.cond(V)) / 200.0


# -- the 2-DOF friction oscillator: steady sliding and its onset ------------------------------


def _friction_polynomial(p: np.ndarray) -> np.ndarray:
    """det(M s^2 + C s + K) of the oscillator linearised at steady sliding, by hand: the
    falling Stribeck law adds N mu'(belt_speed) to the damping of mass 1."""
    m1, m2, k1, k2, k12, c1, c2, normal, v, mu_s, mu_k, v_s, _ = p
    ce = c1 - normal * (mu_s - mu_k) / v_s * math.exp(-v / v_s)
    k11, k22 = k1 + k12, k2 + k12
    return np.array([m1 * m2, m1 * c2 + ce * m2, m1 * k22 + ce * c2 + k11 * m2, ce * k22 + k11 * c2,
                     k11 * k22 - k12**2])  # fmt: skip


def _friction_parameters(**values) -> np.ndarray:
    from brakevib.model import get_system

    return get_system(FRICTION).pack(values)


def test_simulate_friction_oscillator_settles_on_closed_form_steady_sliding(capsys, tmp_path):
    """From steady sliding (closed form, module docstring of the plug-in) kicked by 0.01 m
    in x2, at 1.5 m/s (stable): after T the state is back within 0.01 e^(max_real T)
    times the modal condition number of it."""
    p = _friction_parameters()
    m1, m2, k1, k2, k12, _, _, normal, v, mu_s, mu_k, v_s, _ = p
    x1 = normal * (mu_k + (mu_s - mu_k) * math.exp(-v / v_s)) / (k1 + k12 - k12**2 / (k2 + k12))
    steady = np.array([x1, 0.0, k12 * x1 / (k2 + k12), 0.0])
    start = steady + np.array([0.0, 0.0, 0.01, 0.0])
    out = tmp_path / "friction.nc"
    duration = 600.0
    run(capsys, "simulate", "--system", FRICTION, "--initial", ",".join(repr(float(v)) for v in start), "-t", str(duration),
        "--sample-rate", "10", "-o", str(out))  # fmt: skip
    roots = np.roots(_friction_polynomial(p))
    with xr.open_dataset(out) as ds:
        final = np.array([ds[name].values[-1] for name in ("x1", "v1", "x2", "v2")])
        assert ds["x1"].attrs["units"] == "m" and ds["time"].attrs["units"] == "s"
    assert np.max(np.abs(final - steady)) < 0.01 * 10 * math.exp(roots.real.max() * duration)


def test_stability_of_the_friction_oscillator_is_its_characteristic_polynomial(capsys):
    out = run(capsys, "stability", "--system", FRICTION)
    roots = np.roots(_friction_polynomial(_friction_parameters()))
    upper = np.sort_complex(roots[roots.imag > 0])
    eigenvalues = np.sort_complex(np.array([complex(*mode["eigenvalue"]) for mode in out["modes"]]))
    eigenvalues = eigenvalues[eigenvalues.imag > 0]
    np.testing.assert_allclose(eigenvalues, upper, rtol=1e-10)
    assert out["stable"] is True and out["max_real"] == pytest.approx(roots.real.max(), abs=1e-12)


def test_stability_critical_belt_speed_is_where_the_roots_cross(capsys):
    """Below the critical belt speed the falling law's negative damping wins: the speed
    where the largest real part of the polynomial's roots is zero, and the frequency of
    the crossing pair."""

    def largest(v: float) -> float:
        return np.roots(_friction_polynomial(_friction_parameters(belt_speed=v))).real.max()

    critical = brentq(largest, 0.3, 1.5, xtol=1e-13)
    roots = np.roots(_friction_polynomial(_friction_parameters(belt_speed=critical)))
    frequency = abs(roots[np.argmax(roots.real)].imag) / (2 * math.pi)
    out = run(capsys, "stability", "--system", FRICTION, "--critical", "belt_speed", "--range", "0.3:1.5")
    assert out["critical_value"] == pytest.approx(critical, rel=1e-6)
    assert out["frequency_hz"] == pytest.approx(frequency, rel=1e-6)
    assert out["unstable_side"] == "below" and out["unit"] == "m/s"


def test_friction_oscillator_contact_sticks_and_slips_with_its_energy_balanced():
    """Its contact through the event-driven integrator, from rest at 0.5 m/s (steady
    sliding unstable): stick phases hold x1' = belt_speed exactly, and the mechanical
    energy gained is the friction work on mass 1 less the dampers' dissipation, both
    integrated from the plug-in's power kernel (a conservation law, to the integrator's
    tolerance)."""
    from brakevib.integrate.event import integrate_events
    from brakevib.model import get_system

    system = get_system(FRICTION)
    p = system.pack({"belt_speed": 0.5})
    run = integrate_events(system.contacts, p, np.zeros(4), 100.0, sample_interval=0.05, books=True)
    sticking = run.modes[:, 0] == 0
    assert len(run.transitions) >= 10 and sticking.any() and not sticking.all()
    assert np.max(np.abs(run.states[sticking, 1] - 0.5)) < 1e-12
    m1, m2, k1, k2, k12 = p[:5]

    def energy(z):
        return (m1 * z[1] ** 2 + m2 * z[3] ** 2 + k1 * z[0] ** 2 + k2 * z[2] ** 2 + k12 * (z[0] - z[2]) ** 2) / 2

    gained = energy(run.final_state) - energy(np.zeros(4))
    assert gained == pytest.approx(run.books["friction_power"] - run.books["damping_power"], rel=1e-7)


# -- the Hopf normal form: its cycles ------------------------------------------------------


def test_periodic_orbit_of_the_normal_form_is_the_circle(capsys):
    mu, omega = 0.36, 2.0
    out = run(capsys, "periodic-orbit", "--system", NORMAL_FORM, "--set", f"mu={mu}")
    period = key(out, "period", "period_s")
    assert period == pytest.approx(2 * math.pi / omega, rel=1e-8)
    assert out["amplitude"] == pytest.approx(math.sqrt(mu), rel=1e-8)
    multipliers = sorted(complex(*m).real for m in out["multipliers"])
    assert multipliers[0] == pytest.approx(math.exp(-2 * mu * period), rel=1e-6)
    assert multipliers[1] == pytest.approx(1.0, abs=1e-8) and out["stable"] is True


def test_continuation_of_the_normal_form_follows_r_squared_equal_mu(capsys):
    out = run(capsys, "continuation", "--system", NORMAL_FORM, "--from-hopf", "--vary", "mu", "--range", "-0.5:1",
              "--max-points", "12", "--samples", "0")  # fmt: skip
    assert out["hopf_value"] == pytest.approx(0.0, abs=1e-8) and out["nature"] == "supercritical"
    assert len(out["branch"]) >= 5
    for point in out["branch"]:  # r = sqrt(mu) to the shooting's 1e-8
        period = key(point, "period", "period_s")
        assert period == pytest.approx(math.pi, rel=1e-8)
        assert point["amplitude"] == pytest.approx(math.sqrt(point["value"]), abs=1e-8)
        radial = min(complex(*m).real for m in point["multipliers"])
        assert radial == pytest.approx(math.exp(-2 * point["value"] * period), rel=1e-6)
        assert point["stable"] is True
