"""A braking stop: the disc speed profile, the stick-slip that ends in stick at rest, the
energy books (a conservation law), the spectrogram's scaling and the command line."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from brakevib import BrakeParameters, ParameterError
from brakevib.stickslip.braking import braking_stop, energy_books, spectrogram

BRAKEVIB = str(Path(sys.executable).with_name("brakevib"))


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


def test_cli_braking_stop(tmp_path):
    png = tmp_path / "stop.png"
    r = subprocess.run([BRAKEVIB, "simulate", "--speed", "7.2", "--deceleration", "10 m/s^2", "--pressure", "16 kN",
                        "--friction-model", "event", "--initial", "steady", "--perturb", "dx2=-2", "-t", "0.25",
                        "--json", "--spectrogram", str(png)], capture_output=True, text=True, timeout=300)  # fmt: skip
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
