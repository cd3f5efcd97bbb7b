"""The adaptive stiff integrator (integrate/stiff.py) and the one choice between it and
RK4 (integrate/choice.py), against results known without them: the closed form of a
linear system, its eigenvalues' real parts as Lyapunov exponents, the Lorenz spectrum of
the literature and Liouville's formula, the Hopf normal form's cycle, fixed-step RK4 at
a step small enough for the stiff mode; and the automatic choice for the brake with the
tanh and sgn treatments, said in one line on stderr."""

import json
import math

import numpy as np
import pytest
import xarray as xr
from scipy.linalg import expm

from brakevib.cli.main import main
from brakevib.dynamics import lyapunov_spectrum, two_trajectory
from brakevib.dynamics.orbit import OrbitSettings, Section, record_orbit
from brakevib.errors import ParameterError, StepSizeError
from brakevib.integrate import integrate
from brakevib.integrate.choice import STIFF_RATIO, Integrator, choose_integrator, stable_step
from brakevib.model import BRAKE, LORENZ, get_system
from brakevib.model.linear import linear_system
from brakevib.simulation import visited_states

ADAPTIVE = Integrator("adaptive")

# a lightly damped oscillator beside a mode 1e5 times faster: stiff for RK4 (dt < 2.8e-5)
STIFF_MATRIX = np.array([[-0.1, 2.0, 0.0], [-2.0, -0.1, 1.0], [0.0, 0.0, -1e5]])
# Sprott, Chaos and Time-Series Analysis (Oxford 2003)
LORENZ_SPECTRUM = (0.9056, 0.0, -14.5723)


def brake_at(pressure: float, treatment: str) -> np.ndarray:
    return BRAKE.vector({"pressure": pressure}, friction=treatment)


def test_adaptive_run_matches_the_closed_form_of_a_stiff_linear_system():
    system, p = linear_system(STIFF_MATRIX)
    z0 = np.array([1.0, 0.0, 1.0])
    traj = integrate(system, p, z0, 5.0, dt=0.01, sample_rate=10.0, method="adaptive", rtol=1e-10, atol=1e-12)
    exact = np.array([expm(STIFF_MATRIX * t) @ z0 for t in traj.times])
    assert traj.times[-1] == pytest.approx(5.0)
    assert np.max(np.abs(traj.states - exact)) < 1e-8


def test_tangent_spectrum_of_a_stiff_linear_system_is_its_eigenvalues_real_parts():
    # non-normal, with a stiff third direction: the two leading exponents are the real
    # parts, to the log(condition) / duration that the start of the frame costs
    matrix = np.array([[-0.5, 1.0, 0.0], [0.0, -2.0, 1.0], [0.0, 0.0, -1e4]])
    system, p = linear_system(matrix)
    res = lyapunov_spectrum(system, p, [1.0, 0.0, 1.0], k=2, dt=0.01, duration=100.0, reorthonormalize=0.5,
                            integrator=ADAPTIVE)  # fmt: skip
    assert res.exponents == pytest.approx([-0.5, -2.0], abs=1e-2)
    assert res.settings["integrator"] == "adaptive"


def test_tangent_spectrum_adaptive_equals_rk4_where_both_are_accurate():
    # a damped oscillator coupled to a decaying mode: the finite-time exponents (biased
    # alike from the eigenvalues' real parts) of the same frames, by two integrators
    matrix = np.array([[-0.1, 2.0, 0.0], [-2.0, -0.1, 1.0], [0.0, 0.0, -5.0]])
    system, p = linear_system(matrix)
    kw = dict(dt=0.01, duration=100.0, reorthonormalize=0.5)
    rk4 = lyapunov_spectrum(system, p, [1.0, 0.0, 1.0], **kw)
    adaptive = lyapunov_spectrum(system, p, [1.0, 0.0, 1.0], integrator=ADAPTIVE, **kw)
    assert adaptive.exponents == pytest.approx(rk4.exponents, abs=1e-6)


def test_lorenz_spectrum_and_liouville_under_the_adaptive_integrator():
    p = LORENZ.pack()
    res = lyapunov_spectrum(LORENZ, p, [1.0, 1.0, 1.0], dt=0.01, duration=300.0, transient=10.0, reorthonormalize=0.5,
                            integrator=ADAPTIVE)  # fmt: skip
    lam = res.exponents
    # 300 time units: a statistical error of about 0.03 (the uncertainty), 0.05 is ~2 of it
    assert lam[0] == pytest.approx(LORENZ_SPECTRUM[0], abs=0.05)
    assert abs(lam[1]) < 0.05
    assert lam[2] == pytest.approx(LORENZ_SPECTRUM[2], abs=0.05)
    sigma, _, beta = p
    # the sum of the spectrum is log det of the tangent map over time: trace J, constant
    assert res.sum_of_computed_exponents == pytest.approx(-(sigma + 1 + beta), abs=1e-6)
    assert res.mean_divergence_full_spectrum == pytest.approx(-(sigma + 1 + beta), abs=1e-8)
    benettin = two_trajectory(LORENZ, p, [1.0, 1.0, 1.0], dt=0.01, duration=300.0, transient=10.0, renormalize=0.5,
                              integrator=ADAPTIVE)  # fmt: skip
    assert benettin.largest == pytest.approx(lam[0], abs=0.05)


def test_adaptive_matches_small_step_rk4_on_the_tanh_brake_at_stick():
    # the start with both pads at stick (vr = 0), where tanh's mode is 6.5e7 1/s
    p = brake_at(15000.0, "tanh")
    z0 = visited_states(BRAKE, p, BRAKE.steady_state(p))[-1]
    limit, _ = stable_step(BRAKE, p, [z0])
    steps = math.ceil(4 * 1e-4 / limit)  # RK4 steps per 1e-4 s sample, at most a quarter of the limit
    rk4 = integrate(BRAKE, p, z0, 2e-3, dt=1e-4 / steps, sample_rate=1e4)
    adaptive = integrate(BRAKE, p, z0, 2e-3, dt=1e-4, method="adaptive", rtol=1e-10, atol=1e-13)
    scale = np.max(np.abs(rk4.states), axis=0)
    scale[scale == 0] = 1.0  # states that stay zero (the symmetric pads' y motion)
    assert rk4.times == pytest.approx(adaptive.times, rel=1e-12)
    assert np.max(np.abs(adaptive.states - rk4.states) / scale) < 1e-6


def test_orbit_record_of_the_hopf_cycle_under_the_adaptive_integrator():
    hopf = get_system("hopf")
    p = hopf.pack({"mu": 0.25, "omega": 2.0})  # a stable cycle of radius 0.5, period pi
    sections = {"maxima": Section("x"), "poincare": Section("x", "poincare", "y", 0.0, 1)}
    for kind, section in sections.items():
        settings = OrbitSettings(dt=0.01, duration=30.0, transient=60.0, section=section, integrator=ADAPTIVE)
        rec = record_orbit(hopf, p, np.array([0.1, 0.0]), settings)
        assert rec.found == 9 or rec.found == 10  # 30 time units of a period pi
        # the maxima of x and the upward crossings of y = 0 are both at x = r = 0.5
        assert np.max(np.abs(rec.samples - 0.5)) < 1e-6, kind
        assert np.diff(rec.times) == pytest.approx(np.full(rec.times.size - 1, math.pi), abs=1e-6)


def test_auto_chooses_adaptive_for_tanh_at_15_kN_and_rk4_for_sgn():
    dt = BRAKE.settings.dt
    p = brake_at(15000.0, "tanh")
    states = visited_states(BRAKE, p, np.zeros(12))
    chosen = choose_integrator(BRAKE, p, states, dt)
    assert chosen.adaptive and chosen.stable_step < dt / STIFF_RATIO
    # the stable step is where RK4's amplification of the fastest mode reaches 1 (2.78 on the real axis)
    assert chosen.stable_step == pytest.approx(4.25e-8, rel=0.02)
    assert chosen.note.startswith("brakevib: stiff:") and "\n" not in chosen.note
    with pytest.raises(StepSizeError):
        choose_integrator(BRAKE, p, states, dt, "rk4")
    p = brake_at(15000.0, "sgn")
    chosen = choose_integrator(BRAKE, p, visited_states(BRAKE, p, np.zeros(12)), dt)
    assert not chosen.adaptive and chosen.note == ""
    forced = choose_integrator(BRAKE, p, visited_states(BRAKE, p, np.zeros(12)), dt, "adaptive")
    assert forced.adaptive and forced.note == ""
    with pytest.raises(ParameterError, match="unknown integrator 'rk5'"):
        choose_integrator(BRAKE, p, [], dt, "rk5")


def brakevib(capsys, *args):
    status = main(list(args))  # the command line's entry point, in this process
    out, err = capsys.readouterr()
    return status, out, err


def test_commands_say_the_automatic_choice_in_one_line(capsys):
    status, _, err = brakevib(capsys, "simulate", "--pressure", "15000", "--friction-model", "tanh", "--duration",
                              "0.005", "--json")  # fmt: skip
    assert status == 0, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("brakevib: stiff: RK4 would need steps below 4.3e-08 s")
    status, _, err = brakevib(capsys, "simulate", "--pressure", "15000", "--duration", "0.005", "--json")
    assert status == 0 and err == ""
    status, out, err = brakevib(capsys, "lyapunov", "--pressure", "15000", "--friction-model", "tanh", "--duration",
                                "0.01", "--transient", "0", "--method", "tangent", "--align", "0", "--json")  # fmt: skip
    assert status == 0, err
    assert err.splitlines()[0].startswith("brakevib: stiff:")
    assert json.loads(out)["settings"]["integrator"] == "adaptive"
    status, _, err = brakevib(capsys, "simulate", "--integrator", "rk5", "--duration", "0.005")
    assert status == 2 and err == "brakevib: error: unknown integrator 'rk5'; known: auto, rk4, adaptive\n"


def test_bifurcation_under_the_adaptive_integrator(capsys, tmp_path):
    # the Hopf normal form's cycle: period 2 pi / omega, largest exponent 0 (the flow's direction)
    status, out, err = brakevib(capsys, "bifurcation", "--system", "hopf", "--vary", "mu=0.1:0.25:2", "--integrator",
                                "adaptive", "--lyapunov", "--workers", "1", "--json")  # fmt: skip
    assert status == 0, err
    result = json.loads(out)
    assert result["regime"] == ["periodic", "periodic"]
    assert result["period"] == pytest.approx([2 * math.pi] * 2, rel=1e-7)
    assert np.all(np.abs(result["largest_lyapunov"]) < 2 * np.array(result["uncertainty"]))
    status, _, err = brakevib(capsys, "bifurcation", "--system", "hopf", "--vary", "mu=0.1:0.25:2", "--integrator",
                              "adaptive", "-o", str(tmp_path / "diagram.zarr"))  # fmt: skip
    assert status == 2 and err.startswith("brakevib: error: the adaptive integrator runs one value per task")
    assert len(err.splitlines()) == 1
    status, _, err = brakevib(capsys, "bifurcation", "--system", "hopf", "--vary", "mu=0.1:0.25:2", "--integrator",
                              "adaptive", "--workers", "1", "-o", str(tmp_path / "diagram.nc"))  # fmt: skip
    assert status == 0, err
    with xr.open_dataset(tmp_path / "diagram.nc") as ds:
        assert (ds.attrs["integrator"], ds.attrs["integrator_method"]) == ("adaptive", "LSODA")
