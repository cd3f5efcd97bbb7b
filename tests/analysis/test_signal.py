"""One-run analyses on signals with known answers, and the disc's tangential frequency
against sqrt(k2x / m2) / 2 pi."""

import math

import numpy as np
import pytest
import xarray as xr

from brakevib import ParameterError, simulate
from brakevib.analysis import (
    dominant_frequency,
    frequency_uncertainty,
    phase_plane,
    settling_time,
    spectrum,
    steady_amplitude,
    stick_fraction,
)
from brakevib.analysis.signal import crossing_times, cycle_period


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


@pytest.mark.parametrize("f0", [276.0, 276.1, 276.37, 276.5, 276.93])
@pytest.mark.parametrize("decay, noise", [(0.0, 0.0), (0.0, 0.1), (10.0, 0.0), (10.0, 0.02)])
def test_dominant_frequency_is_interpolated_between_bins(f0, decay, noise):
    """A tone between bins, 1 s at 50 kHz (1 Hz bins): the interpolated peak is within
    2 % of a bin of the tone's frequency (noise-free) or within the printed uncertainty,
    itself a small fraction of a bin (noisy), whatever the decay of the envelope."""
    rng = np.random.default_rng(12)
    ds = _run({"x": lambda t: np.exp(-decay * t) * np.cos(2 * np.pi * f0 * t + 0.3) + noise * rng.normal(size=t.size)},
              fs=50_000)  # fmt: skip
    spec = spectrum(ds, ["x"])
    assert spec.attrs["resolution_hz"] == pytest.approx(1.0, rel=1e-12)  # 1 / T
    error = dominant_frequency(spec)["x"] - f0
    uncertainty = frequency_uncertainty(spec)["x"]
    assert abs(error) <= uncertainty < 0.1
    if noise == 0:
        assert abs(error) < 0.02  # measured at most 0.014 bin (the Hann window's interpolation bias)


def test_interpolated_frequency_of_a_decaying_brake_response_is_its_eigenvalue(table1):
    """Steady sliding at 8000 N, 30 km/h is stable; a kick rings down at the least stable
    pair's frequency Im(lambda) / 2 pi (the eigenvalues of the linearisation)."""
    from brakevib.stability import BrakeProblem

    params = table1.with_(pressure=8000.0, speed=30 / 3.6)
    lam = np.linalg.eigvals(BrakeProblem(params).linearise()[0])
    lam = max(lam[lam.imag > 0], key=lambda x: x.real)
    assert -10 < lam.real < 0  # a slowly decaying disc mode
    run = simulate(params, duration=1.0, initial="steady", perturbation={"dx2": 1e-4})
    spec = spectrum(run, ["x2"])
    error = dominant_frequency(spec)["x2"] - lam.imag / (2 * math.pi)
    assert abs(error) <= frequency_uncertainty(spec)["x2"] < 0.05 * spec.attrs["resolution_hz"]  # measured 0.004 bin


@pytest.mark.parametrize("samples_per_period", [8, 20, 50])
def test_period_from_interpolated_crossings_of_a_sine(samples_per_period):
    f0, phase = 7.3, 0.4
    dt = 1 / (f0 * samples_per_period) * 1.0371  # off the period's grid
    t = np.arange(0, 3, dt)
    x = 0.2 + np.sin(2 * np.pi * f0 * t + phase)
    crossings = crossing_times(t, x, 0.2)
    exact = (np.arange(1, crossings.size + 1) - phase / (2 * np.pi)) / f0
    assert np.max(np.abs(crossings - exact)) < 0.01 * dt  # measured 2e-3 dt at 8 samples per period
    assert abs(cycle_period(t, x, 1.1 / f0) - 1 / f0) < 0.01 * dt
    falling = crossing_times(t, x, 0.2, direction=-1)
    assert falling[0] == pytest.approx((0.5 - phase / (2 * np.pi)) / f0, abs=0.01 * dt)


@pytest.mark.parametrize("n", [2, 3, 8, 1001, 4096, 65536, 100_001])
def test_hann_window_is_scipys_bit_for_bit(n):
    """The numpy Hann window of the spectra (no scipy.signal import at start-up) is
    scipy.signal.get_window("hann", n) exactly."""
    from scipy.signal import get_window

    from brakevib.analysis.signal import window_of

    np.testing.assert_array_equal(window_of("hann", n), get_window("hann", n))


def test_peaks_and_prominences_are_scipys():
    """Local maxima (flat tops, edges, ties) and prominences as scipy.signal.find_peaks
    computes them, on random spectra and on integer-valued signals full of plateaus."""
    from scipy.signal import find_peaks

    from brakevib.analysis.signal import peaks_and_prominences

    rng = np.random.default_rng(3)
    cases = [rng.random(n) for n in (3, 10, 501)] + [rng.integers(0, 4, 300).astype(float) for _ in range(20)]
    cases += [np.array([0.0, 1, 1, 1, 0, 2, 2, 0]), np.ones(5), np.array([1.0, 0, 1]), np.zeros(0)]
    for x in cases:
        ref, props = find_peaks(x, prominence=0) if x.size else (np.zeros(0, int), {"prominences": np.zeros(0)})
        peaks, prominences = peaks_and_prominences(x)
        np.testing.assert_array_equal(peaks, ref)
        np.testing.assert_array_equal(prominences, props["prominences"])
