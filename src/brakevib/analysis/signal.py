"""One-run analyses of a sampled response: spectrum, dominant frequency, phase plane,
steady-state amplitude, settling time, stick fraction.

Each function takes a run Dataset (dimension ``time``) and returns plain numbers or a
Dataset; none integrates anything.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..errors import ParameterError
from ..model.brake import COORDINATES, steady_sliding
from ..model.friction import FrictionLaw
from ..simulation import parameters_of

DEFAULT_BAND = (0.0, 500.0)
"""Frequency band of the paper's spectra [Hz]."""


def _variables(ds: xr.Dataset, variables) -> list[str]:
    names = [str(v) for v in ds.data_vars if ds[v].dims == ("time",)] if variables is None else list(variables)
    for name in names:
        if name not in ds:
            raise ParameterError(f"no variable {name!r} in the run; it has {', '.join(map(str, ds.data_vars))}")
    return names


def _after(ds: xr.Dataset, start: float | None) -> xr.Dataset:
    return ds if start is None else ds.sel(time=slice(start, None))


def spectrum(
    ds: xr.Dataset,
    variables: list[str] | None = None,
    *,
    band: tuple[float, float] = DEFAULT_BAND,
    window: str = "hann",
    start: float | None = None,
) -> xr.Dataset:
    """Single-sided amplitude spectrum of each variable over ``band`` [Hz].

    The mean is removed and the signal windowed (``window``, any scipy window name); the
    amplitude is scaled by the window's coherent gain, so a sine of amplitude A shows a
    peak of height A (at a bin centre). ``start`` drops samples before that time [s].
    Dimension ``frequency`` [Hz]; each variable keeps its unit; ``attrs["resolution_hz"]``.
    """
    from scipy.signal import get_window

    lo, hi = band
    if not (0 <= lo < hi):
        raise ParameterError(f"band = {band!r}: expected 0 <= low < high in Hz")
    part = _after(ds, start)
    t = part["time"].values
    if t.size < 8:
        raise ParameterError("the run is too short for a spectrum (fewer than 8 samples)")
    interval = float(np.mean(np.diff(t)))
    w = get_window(window, t.size)
    freqs = np.fft.rfftfreq(t.size, interval)
    keep = (freqs >= lo) & (freqs <= hi)
    out = {}
    for name in _variables(part, variables):
        x = part[name].values
        amp = 2.0 * np.abs(np.fft.rfft((x - x.mean()) * w)) / w.sum()
        out[name] = ("frequency", amp[keep], {"units": part[name].attrs.get("units", ""),
                                              "long_name": f"amplitude of {name}"})  # fmt: skip
    return xr.Dataset(
        out,
        coords={"frequency": ("frequency", freqs[keep], {"units": "Hz", "long_name": "frequency"})},
        attrs={"resolution_hz": 1.0 / (t.size * interval), "window": window, "band_hz": list(band)},
    )


def dominant_frequency(spec: xr.Dataset) -> dict[str, float]:
    """Main frequency [Hz] of each variable of a :func:`spectrum`: the spectral peak of
    largest prominence (scipy.signal.peak_prominences), so that the broadband floor of a
    dying transient or a load step, which is largest at the lowest bins, is not taken for
    a vibration. NaN where the spectrum has no interior peak (e.g. a constant signal)."""
    from scipy.signal import find_peaks

    f = spec["frequency"].values
    out = {}
    for name in spec.data_vars:
        a = spec[name].values
        peaks, props = find_peaks(a, prominence=0)
        if peaks.size == 0 or a.max() == 0:
            out[str(name)] = float("nan")
            continue
        out[str(name)] = float(f[peaks[np.argmax(props["prominences"])]])
    return out


def phase_plane(ds: xr.Dataset, coordinate: str, start: float | None = None) -> tuple[xr.DataArray, xr.DataArray]:
    """(displacement, velocity) of ``coordinate`` (e.g. ``"x1"``), from ``start`` [s]."""
    part = _after(ds, start)
    _variables(part, [coordinate, "d" + coordinate])
    return part[coordinate], part["d" + coordinate]


def steady_amplitude(ds: xr.Dataset, variables: list[str] | None = None, tail: float = 0.2) -> dict[str, float]:
    """Half the peak-to-peak excursion of each variable over the last ``tail`` fraction of
    the run (zero for a run that has settled onto an equilibrium)."""
    n = ds.sizes["time"]
    part = ds.isel(time=slice(n - max(2, int(round(tail * n))), None))
    return {v: float((part[v].max() - part[v].min()) / 2) for v in _variables(part, variables)}


def peak_excursion(ds: xr.Dataset, variables: list[str] | None = None, tail: float = 0.05) -> dict[str, float]:
    """Largest deviation of each variable from its final value (the mean over the last
    ``tail`` of the run): the size of a transient that dies out, or of a steady motion."""
    n_tail = max(2, int(round(tail * ds.sizes["time"])))
    out = {}
    for name in _variables(ds, variables):
        x = ds[name].values
        out[name] = float(np.max(np.abs(x - x[-n_tail:].mean())))
    return out


def settling_time(
    ds: xr.Dataset, variables: list[str] | None = None, tolerance: float = 0.02, tail: float = 0.05
) -> dict[str, float]:
    """Time [s] after which each variable stays within ``tolerance`` x its largest
    deviation from its final value (the mean over the last ``tail`` of the run).

    NaN when the variable is still outside that band inside the final ``tail`` (it has
    not settled, e.g. on a limit cycle); 0 for a variable that never moved.
    """
    t = ds["time"].values
    n = t.size
    n_tail = max(2, int(round(tail * n)))
    out = {}
    for name in _variables(ds, variables):
        x = ds[name].values
        final = x[-n_tail:].mean()
        dev = np.abs(x - final)
        peak = dev.max()
        if peak == 0:
            out[name] = 0.0
            continue
        outside = np.nonzero(dev > tolerance * peak)[0]
        last = outside[-1] if outside.size else -1
        out[name] = float("nan") if last >= n - n_tail else float(t[last + 1])
    return out


def stick_fraction(ds: xr.Dataset, threshold: float = 1e-3) -> dict[str, float]:
    """Fraction of the run each pad sticks, |vr| < ``threshold`` [m/s], keyed ``pad1``/``pad3``."""
    if not threshold > 0:
        raise ParameterError(f"stick threshold = {threshold!r}: must be a positive speed in m/s")
    return {pad: float(np.mean(np.abs(ds[vr].values) < threshold)) for pad, vr in (("pad1", "vr1"), ("pad3", "vr3"))}


def summary(ds: xr.Dataset, band: tuple[float, float] = DEFAULT_BAND, stick_threshold: float = 1e-3) -> dict:
    """Everything ``brakevib simulate --json`` reports about one brake run."""
    params = parameters_of(ds)
    law = FrictionLaw.from_attrs(ds.attrs)
    equilibrium = steady_sliding(params, law)
    coords = list(COORDINATES)
    settle = settling_time(ds, coords)
    finite = [v for v in settle.values() if np.isfinite(v)]
    spec = spectrum(ds, coords, band=band)
    return {
        "final_state": {c: float(ds[c].values[-1]) for c in coords},
        "equilibrium": dict(zip(coords, map(float, equilibrium[:6]))),
        "dominant_frequency_hz": dominant_frequency(spec),
        "frequency_resolution_hz": float(spec.attrs["resolution_hz"]),
        "amplitude": steady_amplitude(ds, coords),
        "settling_time_s": max(finite) if len(finite) == len(coords) else None,
        "stick_fraction": stick_fraction(ds, stick_threshold),
    }
