"""One-run analyses on signals with known answers, and the disc's tangential frequency
against sqrt(k2x / m2) / 2 pi."""

import math

import numpy as np
import pytest
import xarray as xr

from brakevib import ParameterError, simulate
from brakevib.analysis import (
    dominant_frequency,
    phase_plane,
    settling_time,
    spectrum,
    steady_amplitude,
    stick_fraction,
)


def _run(signals: dict, fs=2000.0, seconds=1.0):
    t = np.arange(int(fs * seconds)) / fs
    return xr.Dataset({k: ("time", f(t), {"units": "m"}) for k, f in signals.items()}, coords={"time": t})


def test_spectrum_of_a_sine_shows_its_amplitude_and_frequency():
    ds = _run({"x": lambda t: 0.003 * np.sin(2 * np.pi * 210 * t) + 0.001 * np.sin(2 * np.pi * 80 * t) + 5.0})
    spec = spectrum(ds, ["x"], band=(0, 500))
    assert spec.attrs["resolution_hz"] == pytest.approx(1.0)
    assert spec.frequency.max() <= 500
    assert dominant_frequency(spec)["x"] == pytest.approx(210, abs=0.5)
    a = spec.x.sel(frequency=210).item()
    assert a == pytest.approx(0.003, rel=1e-3)  # coherent-gain scaling, bin-centred sine
    assert spec.x.sel(frequency=80).item() == pytest.approx(0.001, rel=1e-3)
    assert spec.x.sel(frequency=0).item() < 1e-6  # the mean is removed


def test_band_selection():
    ds = _run({"x": lambda t: np.sin(2 * np.pi * 700 * t) + 0.1 * np.sin(2 * np.pi * 300 * t)}, fs=4000)
    assert dominant_frequency(spectrum(ds, band=(0, 500)))["x"] == pytest.approx(300, abs=0.5)
    assert dominant_frequency(spectrum(ds, band=(0, 1000)))["x"] == pytest.approx(700, abs=0.5)
    with pytest.raises(ParameterError):
        spectrum(ds, band=(500, 100))


def test_settling_time_of_a_decaying_oscillation():
    sigma = 20.0
    ds = _run({"x": lambda t: 1.0 + np.exp(-sigma * t) * np.cos(2 * np.pi * 50 * t)}, fs=20000)
    # the envelope exp(-sigma t) falls to 2 % at t = ln(50) / sigma; the last excursion
    # beyond it comes within one half period of that
    t_settle = settling_time(ds, ["x"], tolerance=0.02)["x"]
    expected = math.log(50) / sigma
    assert expected - 0.01 <= t_settle <= expected + 1e-3


def test_a_limit_cycle_does_not_settle():
    ds = _run({"x": lambda t: np.sin(2 * np.pi * 30 * t)})
    assert math.isnan(settling_time(ds, ["x"])["x"])


def test_steady_amplitude_is_half_the_peak_to_peak_at_the_end():
    # a large transient, then amplitude 2 about an offset of 3
    ds = _run({"x": lambda t: 3 + np.where(t < 0.5, 10, 2) * np.sin(2 * np.pi * 40 * t)}, fs=8000)
    assert steady_amplitude(ds, ["x"], tail=0.2)["x"] == pytest.approx(2.0, rel=1e-9)


def test_stick_fraction_counts_samples_below_threshold():
    ds = _run({"vr1": lambda t: np.where(t < 0.25, 0.0, -1.0), "vr3": lambda t: -np.ones_like(t)})
    assert stick_fraction(ds) == {"pad1": 0.25, "pad3": 0.0}


def test_phase_plane_pairs_displacement_and_velocity():
    ds = _run({"x1": lambda t: np.sin(t), "dx1": lambda t: np.cos(t)})
    q, dq = phase_plane(ds, "x1")
    assert q.name == "x1" and dq.name == "dx1"
    with pytest.raises(ParameterError, match="x9"):
        phase_plane(ds, "x9")


@pytest.mark.parametrize("k2x", [1e7, 2.5e7, 6e7])
def test_disc_tangential_frequency_is_its_support_frequency(table1, k2x):
    run = simulate(table1.with_(k2x=k2x), duration=1.0)
    spec = spectrum(run, ["x2"], band=(0, 1000))
    expected = math.sqrt(k2x / table1.m2) / (2 * math.pi)
    assert abs(dominant_frequency(spec)["x2"] - expected) <= spec.attrs["resolution_hz"]


def test_main_frequency_is_a_peak_not_the_floor_of_a_load_step():
    # a unit step at 2 ms puts a broadband floor, largest at the lowest bins, under a
    # small 210 Hz vibration: the main frequency is the vibration's
    ds = _run({"x": lambda t: np.where(t < 0.002, 0.0, 1.0) + 1e-3 * np.sin(2 * np.pi * 210 * t)}, fs=4000)
    spec = spectrum(ds, band=(0, 500))
    assert np.argmax(spec.x.values) <= 2  # the floor is higher than the peak ...
    assert dominant_frequency(spec)["x"] == pytest.approx(210, abs=0.5)  # ... the peak is the vibration
    flat = _run({"x": lambda t: np.ones_like(t)})
    assert math.isnan(dominant_frequency(spectrum(flat))["x"])
