"""The event-driven treatment in sweeps: a bifurcation sweep of the belt against the
piecewise reference at every value, the brake's stick-slip cycle classified periodic with
a zero exponent (saltation and two trajectories) and the period of fixed-step sgn, the
Dataset of the RK4 path, and the command line."""

import json

import numpy as np
import pytest

from brakevib import BrakeParameters
from brakevib.cli.main import main
from brakevib.dynamics.orbit import OrbitSettings, Section, orbit_diagram
from brakevib.errors import ParameterError
from brakevib.model.belt import BELT, BELT_CONTACTS, V
from brakevib.model.brake import BRAKE_CONTACTS, pack
from brakevib.model.friction import FrictionLaw
from brakevib.simulation import belt_vector
from brakevib.stickslip.reference import belt_cycle
from brakevib.sweep.events import event_orbit_diagram
from brakevib.sweep.diagram import brake_bifurcation

BELT_P = belt_vector(dict(m=1.0, k=1.0, c=0.0, N=1.0, mu_s=1.0, delta=3.0), FrictionLaw.of("decaying", "event"))
SPEEDS = [0.1, 0.2, 0.3]
BELT_SETTINGS = dict(dt=1e-2, duration=120.0, transient=150.0)


def _reference(speed):
    p = BELT_P.copy()
    p[V] = speed
    return belt_cycle(p)


@pytest.fixture(scope="module")
def belt_sweep():
    s = OrbitSettings(section=Section("q"), lyapunov="tangent", align=30.0, **BELT_SETTINGS)
    return event_orbit_diagram(BELT_CONTACTS, BELT_P, "belt_speed", SPEEDS, s, z0=np.zeros(2), workers=2)


def test_belt_sweep_gives_the_piecewise_cycle_at_every_speed(belt_sweep):
    for i, speed in enumerate(SPEEDS):
        ref = _reference(speed)
        assert belt_sweep["regime"].values[i] == "periodic"
        assert belt_sweep["period_samples"].values[i] == 1
        # measured: 2e-11 ... 1.3e-10 relative (period), maxima within 4e-10 of q_max
        assert belt_sweep["period"].values[i] == pytest.approx(ref.period, rel=1e-8)
        maxima = belt_sweep["samples"].values[i]
        maxima = maxima[np.isfinite(maxima)]
        assert maxima.size >= 5
        np.testing.assert_allclose(maxima, ref.q_max, rtol=1e-8)
        # the stable cycle of an autonomous system: largest exponent 0 (saltation, measured <= 3e-10)
        assert abs(belt_sweep["largest_lyapunov"].values[i]) < 1e-8
    assert belt_sweep.attrs["lyapunov_method"] == "saltation" and belt_sweep.attrs["friction_model"] == "event"


def test_belt_amplitude_from_a_poincare_section_both_ways():
    s = OrbitSettings(section=Section("q", "poincare", "dq", 0.0, 0), **BELT_SETTINGS)
    ds = event_orbit_diagram(BELT_CONTACTS, BELT_P, "belt_speed", SPEEDS, s, z0=np.zeros(2), workers=1)
    for i, speed in enumerate(SPEEDS):
        ref = _reference(speed)
        turns = ds["samples"].values[i]
        turns = turns[np.isfinite(turns)]  # q where dq = 0: maxima and minima in turn
        assert ds["period_samples"].values[i] == 2
        assert ds["period"].values[i] == pytest.approx(ref.period, rel=1e-8)
        # measured: 3e-11 ... 1.8e-10 relative
        assert 0.5 * (turns.max() - turns.min()) == pytest.approx(ref.amplitude, rel=1e-8)


def test_event_sweep_has_the_layout_of_the_rk4_sweep(belt_sweep):
    s = OrbitSettings(section=Section("q"), lyapunov="tangent", **BELT_SETTINGS)
    rk4 = orbit_diagram(BELT, belt_vector({"c": 0.1}, FrictionLaw.of("cubic", "tanh")), "belt_speed", SPEEDS, s,
                        z0=np.zeros(2), workers=1)  # fmt: skip
    assert set(rk4.data_vars) == set(belt_sweep.data_vars)
    for name in rk4.data_vars:
        assert rk4[name].dims == belt_sweep[name].dims, name
        assert rk4[name].attrs == belt_sweep[name].attrs, name
    assert set(rk4.attrs) <= set(belt_sweep.attrs)


def test_event_sweep_is_the_same_on_any_number_of_workers(belt_sweep):
    s = OrbitSettings(section=Section("q"), lyapunov="tangent", align=30.0, **BELT_SETTINGS)
    one = event_orbit_diagram(BELT_CONTACTS, BELT_P, "belt_speed", SPEEDS, s, z0=np.zeros(2), workers=1)
    for name in ("samples", "sample_time", "largest_lyapunov", "final_state"):
        np.testing.assert_array_equal(one[name].values, belt_sweep[name].values)


def test_up_down_sweep_carries_the_state_and_its_contact_modes():
    s = OrbitSettings(section=Section("q"), **BELT_SETTINGS)
    ds = event_orbit_diagram(BELT_CONTACTS, BELT_P, "belt_speed", [0.2, 0.3], s, z0=np.zeros(2), sweep="up-down",
                             workers=1)  # fmt: skip
    assert ds["regime"].dims == ("direction", "belt_speed")
    assert np.all(ds["regime"].values == "periodic")  # one attractor: the same cycle both ways
    np.testing.assert_allclose(ds["period"].values[0], ds["period"].values[1], rtol=1e-8)


# -- the brake ------------------------------------------------------------------------------


BRAKE_POINT = BrakeParameters().with_(pressure=16000.0, speed=1.0)
BRAKE_RUN = dict(initial="steady", perturbation={"dx2": -1.0}, duration=0.1, transient=0.4, workers=1)


@pytest.mark.parametrize("method", ["tangent", "two-trajectory"])
def test_brake_stick_slip_cycle_is_periodic_with_a_zero_exponent(method):
    ds = brake_bifurcation(BRAKE_POINT, "pressure", np.array([16000.0]), friction=FrictionLaw.of("cubic", "event"),
                           lyapunov=method, lyapunov_duration=0.2, align=0.5, **BRAKE_RUN)  # fmt: skip
    assert ds["regime"].values[0] == "periodic" and ds["motion"].values[0] == "stick-slip"
    assert 1 / ds["period"].values[0] == pytest.approx(276.0, rel=0.01)  # the disc mode
    lam, sigma = ds["largest_lyapunov"].values[0], ds["lyapunov_uncertainty"].values[0]
    # measured: saltation -3.7e-6 +- 2.0e-6, two trajectories -8.8e-4 +- 4.7e-4 (1/s), against
    # the cycle's leading Floquet exponent -17 1/s (tests/test_stickslip_lyapunov.py)
    assert abs(lam) <= 3 * sigma
    assert abs(lam) < 3e-3
    assert ds["steady_sliding_rate"].values[0] > 0  # steady sliding is unstable here


def test_brake_event_sweep_agrees_with_fixed_step_sgn_in_period():
    event = brake_bifurcation(BRAKE_POINT, "pressure", np.array([16000.0]), friction=FrictionLaw.of("cubic", "event"),
                              **BRAKE_RUN)  # fmt: skip
    sgn = brake_bifurcation(BRAKE_POINT, "pressure", np.array([16000.0]), dt=1e-6, **BRAKE_RUN)
    # the sgn run's chatter jitters its cycle (aperiodic by the rule): its mean spacing of maxima
    sgn_period = np.nanmean(np.diff(sgn["sample_time"].values[0]))
    assert event["period"].values[0] == pytest.approx(sgn_period, rel=1e-4)  # measured 1.4e-5
    assert sgn["motion"].values[0] == event["motion"].values[0] == "stick-slip"
    # the maxima: sgn approaches the event-driven value at first order in dt (measured: 1.4 %
    # of the cycle's swing of x2, 1.2e-3 m, at dt = 1e-6 s)
    e_max, s_max = event["samples"].values[0], sgn["samples"].values[0]
    assert abs(np.nanmean(s_max) - np.nanmean(e_max)) < 0.03 * 1.2e-3
    assert np.nanmax(np.abs(np.diff(e_max[np.isfinite(e_max)]))) < 1e-12  # the event-driven cycle repeats


def test_brake_event_sweep_needs_the_consistent_formulation():
    with pytest.raises(ParameterError, match="consistent"):
        brake_bifurcation(BRAKE_POINT, "pressure", np.array([16000.0]), friction=FrictionLaw.of("cubic", "event"),
                          formulation="printed", **BRAKE_RUN)  # fmt: skip


def test_brake_contacts_check_before_the_workers_start():
    with pytest.raises(ParameterError, match="consistent"):
        event_orbit_diagram(BRAKE_CONTACTS, pack(BRAKE_POINT, FrictionLaw.of("cubic", "event"), "printed"),
                            "pressure", [16000.0], OrbitSettings(dt=1e-5, duration=0.01, transient=0.0,
                                                                 section=Section("x2")), workers=2)  # fmt: skip


# -- the command line -------------------------------------------------------------------------


BELT_ARGS = ["--system", "belt", "--friction-law", "decaying", "--friction-model", "event", "--set", "m=1", "--set",
             "k=1", "--set", "c=0", "--set", "N=1", "--set", "mu_s=1", "--set", "delta=3"]  # fmt: skip


def _run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_bifurcation_of_the_belt_event_driven(capsys):
    status, out, err = _run(capsys, "bifurcation", *BELT_ARGS, "--vary", "belt_speed=0.2", "--duration", "120",
                            "--transient", "150", "--dt", "0.01", "--workers", "1", "--json")  # fmt: skip
    assert status == 0, err
    data = json.loads(out)
    assert data["regime"] == ["periodic"]
    assert data["period"][0] == pytest.approx(_reference(0.2).period, rel=1e-8)


def test_cli_brake_sweeps_event_driven(capsys, tmp_path):
    brake = ["--pressure", "16000", "--speed", "1 m/s", "--friction-model", "event", "--initial", "steady",
             "--perturb", "dx2=-1", "--duration", "0.05", "--transient", "0.4", "--workers", "1"]  # fmt: skip
    nc = tmp_path / "b.nc"
    status, out, err = _run(capsys, "bifurcation", *brake, "--vary", "pressure=16000", "--json", "-o", str(nc))
    assert status == 0, err
    data = json.loads(out)
    assert data["regime"] == ["periodic"] and data["motion"] == ["stick-slip"]
    assert nc.stat().st_size > 0
    status, out, err = _run(capsys, "lyapunov", *brake, "--vary", "pressure=16000", "--align", "0.3", "--json")
    assert status == 0, err
    data = json.loads(out)
    assert data["lyapunov_method"] == "saltation" and abs(data["largest_lyapunov"][0]) < 0.05


def test_cli_lyapunov_of_one_belt_point_event_driven(capsys):
    status, out, err = _run(capsys, "lyapunov", *BELT_ARGS, "--duration", "600", "--transient", "100", "--interval",
                            "6", "--json")  # fmt: skip
    assert status == 0, err
    data = json.loads(out)
    assert data["method"] == "saltation"
    assert abs(data["exponents"][0]) < 1e-8 and abs(data["two_trajectory"]["largest"]) < 1e-5


@pytest.mark.parametrize("args, culprit", [
    (["bifurcation", "--system", "lorenz", "--friction-model", "event", "--vary", "rho=28"], "--friction-model"),
    (["lyapunov", "--friction-model", "event", "--formulation", "printed"], "consistent"),
    (["bifurcation", "--friction-model", "stick", "--vary", "pressure=1000"], "stick"),
])  # fmt: skip
def test_cli_bad_event_sweeps_are_one_line(capsys, args, culprit):
    status, _, err = _run(capsys, *args, "--json")
    lines = err.strip().splitlines()
    assert status != 0 and len(lines) == 1 and culprit in lines[0], lines
