"""A braking stop: the disc speed profile, the stick-slip that ends in stick at rest, the
energy books (a conservation law), the spectrogram's scaling and the command line."""

import json

import numpy as np
import pytest
import xarray as xr

from brakevib import BrakeParameters, ParameterError
from brakevib.stickslip.braking import braking_stop, energy_books, spectrogram



@pytest.fixture(scope="module")
def stop():
    """From 2 m/s at 10 m/s^2 (stop at 0.2 s), p = 16 kN (sliding unstable), both pads
    starting at stick: stick-slip all the way down, then rest."""
    params = BrakeParameters().with_(pressure=16000.0, speed=2.0)
    return braking_stop(params, 10.0, after_stop=0.03, perturbation={"dx2": -2.0})


def test_speed_falls_linearly_to_rest(stop):
    assert stop.attrs["stop_time_s"] == pytest.approx(0.2, rel=1e-15)
    t, v = stop["time"].values, stop["disc_speed"].values
    assert np.allclose(v, np.maximum(2.0 - 10.0 * t, 0.0), rtol=0, atol=1e-15)


def test_stick_slip_during_the_stop_and_stick_at_rest(stop):
    t = stop["time"].values
    during = t < 0.19
    assert 0.05 < stop["stick_pad1"].values[during].mean() < 0.9  # stick-slip on the way down
    after = t > 0.21
    assert np.all(stop["stick_pad1"].values[after] == 1) and np.all(stop["stick_pad3"].values[after] == 1)
    assert np.max(np.abs(stop["vr1"].values[after])) < 1e-9  # the static case at v = 0


def test_energy_books_close(stop):
    books = energy_books(stop)
    scale = max(abs(books[k]) for k in ("friction_work", "kinetic_change", "damper_work", "potential_change"))
    # W_friction = dT + dV + W_dampers - W_pressure (measured residual 5e-11 of the scale)
    assert abs(books["residual"]) < 1e-9 * scale
    assert books["kinetic_change"] < 0  # the disc's kick is braked away
    # with the rotating surface: W_drive + W_pressure = Q_friction + W_dampers + dT + dV
    assert abs(books["residual_drive"]) < 1e-9 * books["drive_work"]
    assert books["friction_heat"] > 0 and books["damper_work"] > 0


def test_books_need_the_event_treatment(table1):
    from brakevib import simulate

    ds = simulate(table1, duration=0.01)
    with pytest.raises(ParameterError, match="event"):
        energy_books(ds)


def test_spectrogram_shows_a_sine_at_its_amplitude():
    t = np.arange(0, 0.5, 1e-4)
    x = 3e-5 * np.sin(2 * np.pi * 250.0 * t)
    ds = xr.Dataset({"x2": ("time", x, {"units": "m"})}, coords={"time": ("time", t, {"units": "s"})})
    spec = spectrogram(ds, "x2", window=0.1)
    peak = spec["x2"].max("frequency")
    assert np.allclose(peak, 3e-5, rtol=0.02)  # Hann: a bin-centred sine shows its amplitude
    assert float(spec["frequency"][int(spec["x2"].isel(time=0).argmax("frequency"))]) == pytest.approx(250.0, abs=10.0)


def test_cli_braking_stop(tmp_path, in_process):
    png = tmp_path / "stop.png"
    r = in_process("simulate", "--speed", "7.2", "--deceleration", "10 m/s^2", "--pressure", "16 kN",
                   "--friction-model", "event", "--initial", "steady", "--perturb", "dx2=-2", "-t", "0.25",
                   "--json", "--spectrogram", str(png))  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["stop_time_s"] == pytest.approx(0.2, rel=1e-12)
    assert out["friction_model"] == "event" and out["transitions"] > 10
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, culprit", [(["--deceleration", "-5"], "deceleration"),
                                           (["--deceleration", "5 kg"], "deceleration")])  # fmt: skip
def test_cli_rejects_a_bad_deceleration(capsys, args, culprit):
    from brakevib.cli.main import main

    assert main(["simulate", "-t", "0.01", *args]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and culprit in err[0]


# -- a given speed profile --------------------------------------------------------------------


def _state(ds):
    from brakevib.model.brake import STATE_NAMES

    return np.array([ds[n].values[-1] for n in STATE_NAMES])


def test_a_profile_of_constant_deceleration_is_the_deceleration_run():
    from brakevib import simulate
    from brakevib.model.friction import FrictionLaw
    from brakevib.model.speed_profile import SpeedProfile

    params = BrakeParameters().with_(pressure=16000.0, speed=1.5)
    stop = braking_stop(params, 7.0, after_stop=0.02, perturbation={"dx2": -1.5})
    t_stop = 1.5 / 7.0
    profile = SpeedProfile([0.0, t_stop, 1.0], [1.5, 0.0, 0.0])  # at rest from t_stop on
    run = simulate(params.with_(speed=9.0), duration=t_stop + 0.02, friction=FrictionLaw.of("cubic", "event"),
                   initial="steady", perturbation={"dx2": -1.5}, speed_profile=profile)  # fmt: skip
    assert run.attrs["stop_time_s"] == stop.attrs["stop_time_s"] == pytest.approx(t_stop, rel=1e-15)
    assert run.attrs["speed"] == 1.5  # the profile's speed at t = 0
    np.testing.assert_allclose(run["disc_speed"].values, stop["disc_speed"].values, rtol=0, atol=1e-15)
    assert run.attrs["transitions"] == stop.attrs["transitions"] > 100
    scale = np.r_[np.full(6, 1e-3), np.full(6, 1.0)]  # m, m/s
    # measured: identical to the last bit (the profile's slope is the rate exactly)
    assert np.max(np.abs(_state(run) - _state(stop)) / scale) < 1e-9
    assert abs(energy_books(run)["residual"] - energy_books(stop)["residual"]) < 1e-12


def test_energy_books_close_along_a_nonlinear_profile():
    from brakevib.model.speed_profile import SpeedProfile

    t = np.linspace(0.0, 0.25, 26)
    v = 2.0 * (1 - t / 0.25) ** 2  # braking hard first, then gently into the stop
    run = braking_stop(BrakeParameters().with_(pressure=16000.0), speed_profile=SpeedProfile(t, v), after_stop=0.03,
                       perturbation={"dx2": -2.0})  # fmt: skip
    assert run.attrs["stop_time_s"] == pytest.approx(0.25, rel=1e-15)
    np.testing.assert_allclose(run["disc_speed"].values, np.interp(run["time"].values, t, v), rtol=0, atol=1e-14)
    books = energy_books(run)
    # measured: residuals 1.7e-9 J and 1.6e-9 J against 21 J of friction work and 2.9 kJ of drive work
    assert abs(books["residual"]) < 1e-9 * books["drive_work"]
    assert abs(books["residual_drive"]) < 1e-9 * books["drive_work"]
    assert 0.05 < run["stick_pad1"].values[run["time"].values < 0.24].mean() < 0.9  # stick-slip on the way down
    after = run["time"].values > 0.26
    assert np.all(run["stick_pad1"].values[after] == 1) and np.all(run["stick_pad3"].values[after] == 1)


def test_cli_speed_profile_in_kmh_reproduces_the_deceleration_run(capsys, tmp_path):
    from brakevib.cli.main import main

    csv = tmp_path / "stop.csv"
    csv.write_text("# a stop from 7.2 km/h at 10 m/s^2\nt [s], v [km/h]\n0, 7.2\n0.2, 0\n")
    common = ["--pressure", "16 kN", "--friction-model", "event", "--initial", "steady", "--perturb", "dx2=-2",
              "-t", "0.22", "--json"]  # fmt: skip
    runs = []
    for extra in (["--speed-profile", str(csv)], ["--speed", "7.2", "--deceleration", "10 m/s^2"]):
        status = main(["simulate", *common, *extra])
        out, err = capsys.readouterr()
        assert status == 0, err
        runs.append(json.loads(out))
    profile, rate = runs
    assert profile["stop_time_s"] == pytest.approx(rate["stop_time_s"], rel=1e-12) == 0.2
    for name, value in rate["final_state"].items():
        assert profile["final_state"][name] == pytest.approx(value, rel=1e-9, abs=1e-15), name
    assert profile["transitions"] == rate["transitions"]


@pytest.mark.parametrize("text, culprit", [
    (None, "no such file"),
    ("t, v\n0, 1\n1, 0\n", "row 1"),  # no units in the header
    ("t [s], v [kg]\n0, 1\n1, 0\n", "unit"),
    ("t [s], v [m/s]\n0, 1\n0.5, 2\n0.5, 0\n", "row 4"),  # time does not increase
    ("t [s], v [m/s]\n0, 1\n0.5, -1\n", "row 3"),  # negative speed
    ("t [s], v [m/s]\n0, 1\n0.5, fast\n", "row 3"),
    ("t [s], v [m/s]\n0, 1, 2\n", "row 2"),
    ("t [s], v [m/s]\n0, 1\n", "two knots"),
])  # fmt: skip
def test_cli_rejects_a_bad_speed_profile_in_one_line(capsys, tmp_path, text, culprit):
    from brakevib.cli.main import main

    csv = tmp_path / "profile.csv"
    if text is not None:
        csv.write_text(text)
    assert main(["simulate", "-t", "0.01", "--speed-profile", str(csv)]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and culprit in err[0] and str(csv) in err[0], err


@pytest.mark.parametrize("extra, culprit", [(["--deceleration", "5"], "--deceleration"), (["--speed", "40"], "--speed"),
                                            (["--system", "belt"], "belt")])  # fmt: skip
def test_cli_speed_profile_excludes_other_speeds(capsys, tmp_path, extra, culprit):
    from brakevib.cli.main import main

    csv = tmp_path / "profile.csv"
    csv.write_text("t [s], v [m/s]\n0, 1\n1, 0\n")
    assert main(["simulate", "-t", "0.01", "--speed-profile", str(csv), *extra]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and culprit in err[0], err


def test_profile_and_deceleration_together_are_refused():
    from brakevib.model.brake import pack
    from brakevib.model.speed_profile import SpeedProfile

    with pytest.raises(ParameterError, match="not both"):
        pack(BrakeParameters().with_(speed=1.0), deceleration=5.0, speed_profile=SpeedProfile([0, 1], [1, 0]))
    with pytest.raises(ParameterError, match="differs"):
        pack(BrakeParameters().with_(speed=2.0), speed_profile=SpeedProfile([0, 1], [1, 0]))
