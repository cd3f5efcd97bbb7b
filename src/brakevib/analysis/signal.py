"""One-run analyses of a sampled response: spectrum, dominant frequency, phase plane,
steady-state amplitude, settling time, stick fraction.

Each function takes a run Dataset (dimension ``time``) and returns plain numbers or a
Dataset; none integrates anything.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..errors import BrakevibError, ParameterError
from ..model.friction import FrictionLaw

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


def window_of(name: str, n: int) -> np.ndarray:
    """The periodic (spectral-analysis) window ``name`` of ``n`` samples, as
    ``scipy.signal.get_window(name, n)`` gives it. The Hann window, the default of every
    spectrum here, is computed by the same operations in numpy, bit for bit, because
    importing ``scipy.signal`` costs about a second of start-up; other names ask scipy."""
    if name != "hann" or n < 2:
        from scipy.signal import get_window

        return get_window(name, n)
    fac = np.linspace(-np.pi, np.pi, n + 1)
    w = np.zeros(n + 1)
    for k, a in enumerate((0.5, 0.5)):
        w += a * np.cos(k * fac)
    return w[:-1]


def peaks_and_prominences(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interior local maxima of ``x`` (the middle sample of a flat top) and their
    topographic prominences: what ``scipy.signal.find_peaks(x, prominence=0)`` returns,
    by the same search, without importing ``scipy.signal`` (see :func:`window_of`)."""
    x = np.asarray(x, dtype=float)
    peaks = []
    i, last = 1, x.size - 1
    while i < last:
        if x[i - 1] < x[i]:
            ahead = i + 1
            while ahead < last and x[ahead] == x[i]:
                ahead += 1
            if x[ahead] < x[i]:
                peaks.append((i + ahead - 1) // 2)
                i = ahead
        i += 1
    prominences = np.empty(len(peaks))
    for n, k in enumerate(peaks):
        higher_left = np.flatnonzero(x[:k] > x[k])
        higher_right = np.flatnonzero(x[k + 1 :] > x[k])
        lo = higher_left[-1] + 1 if higher_left.size else 0
        hi = k + 1 + higher_right[0] if higher_right.size else x.size
        prominences[n] = x[k] - max(x[lo : k + 1].min(), x[k:hi].min())
    return np.array(peaks, dtype=np.intp), prominences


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
    lo, hi = band
    if not (0 <= lo < hi):
        raise ParameterError(f"band = {band!r}: expected 0 <= low < high in Hz")
    part = _after(ds, start)
    t = part["time"].values
    if t.size < 8:
        raise ParameterError("the run is too short for a spectrum (fewer than 8 samples)")
    interval = float(np.mean(np.diff(t)))
    w = window_of(window, t.size)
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


def _log_parabola(a: np.ndarray, k: int) -> tuple[float, np.ndarray]:
    """Offset (in bins) of the vertex of the parabola through the logarithms of the
    amplitudes at bins k-1, k, k+1, and its derivatives with respect to those logarithms."""
    left, centre, right = np.log(np.maximum(a[k - 1 : k + 2], 1e-300))
    curvature = left - 2.0 * centre + right
    if not curvature < 0:
        return 0.0, np.zeros(3)
    offset = 0.5 * (left - right) / curvature
    grad = np.array([0.5 - offset, 2.0 * offset, -0.5 - offset]) / curvature
    return float(np.clip(offset, -0.5, 0.5)), grad


_BIAS: dict[str, float] = {}


def interpolation_bias(window: str) -> float:
    """Largest error, in bins, of :func:`_log_parabola` on a pure tone seen through
    ``window``: the window's own transform sampled at offsets 0 ... 0.5 bin from the tone
    (a property of the window: 0.0136 bin for the Hann window, 0 for a Gaussian)."""
    if window in _BIAS:
        return _BIAS[window]
    n = 4096
    w = window_of(window, n)
    worst = 0.0
    for true in np.linspace(0.0, 0.5, 51):
        bins = np.arange(-1, 2)
        phase = np.exp(-2j * np.pi * np.outer(bins - true, np.arange(n)) / n)
        a = np.abs(phase @ w)
        worst = max(worst, abs(_log_parabola(a, 1)[0] - true))
    _BIAS[window] = worst
    return worst


def _peak(a: np.ndarray) -> tuple[int, float, float] | None:
    """The dominant peak of an amplitude spectrum ``a``: (bin, interpolated offset in bins,
    its noise standard deviation in bins), or None where there is no interior peak."""
    peaks, prominences = peaks_and_prominences(a)
    if peaks.size == 0 or a.max() == 0:
        return None
    k = int(peaks[np.argmax(prominences)])
    offset, grad = _log_parabola(a, k)
    # each bin's amplitude is off by about the spectrum's floor (its median): first-order
    # propagation of those relative errors into the vertex
    floor = float(np.median(a))
    noise = float(np.sqrt(np.sum((grad * floor / np.maximum(a[k - 1 : k + 2], 1e-300)) ** 2)))
    return k, offset, noise


def dominant_frequency(spec: xr.Dataset) -> dict[str, float]:
    """Main frequency [Hz] of each variable of a :func:`spectrum`: the spectral peak of
    largest prominence (scipy.signal.peak_prominences), so that the broadband floor of a
    dying transient or a load step, which is largest at the lowest bins, is not taken for
    a vibration, located between the bins by the parabola through the logarithms of the
    three amplitudes around it (Gaussian interpolation; Gasior & Gonzalez, CERN
    AB-Note-2004-021, 2004), which is exact for a Gaussian window and off by at most
    :func:`interpolation_bias` (0.016 bin) for the Hann window, whatever the tone's
    decay. NaN where the spectrum has no interior peak (e.g. a constant signal). Its
    uncertainty: :func:`frequency_uncertainty`."""
    f = spec["frequency"].values
    step = float(f[1] - f[0]) if f.size > 1 else float("nan")
    out = {}
    for name in spec.data_vars:
        peak = _peak(spec[name].values)
        out[str(name)] = float("nan") if peak is None else float(f[peak[0]] + peak[1] * step)
    return out


def frequency_uncertainty(spec: xr.Dataset) -> dict[str, float]:
    """Uncertainty [Hz] of each :func:`dominant_frequency`: the interpolation's largest
    bias for the spectrum's window plus twice the standard deviation that the spectrum's
    floor (its median amplitude, taken as the error of every bin) puts on the interpolated
    peak; in bins of ``attrs["resolution_hz"]``. NaN where there is no peak."""
    f = spec["frequency"].values
    step = float(f[1] - f[0]) if f.size > 1 else float("nan")
    bias = interpolation_bias(str(spec.attrs.get("window", "hann")))
    out = {}
    for name in spec.data_vars:
        peak = _peak(spec[name].values)
        out[str(name)] = float("nan") if peak is None else float((bias + 2.0 * peak[2]) * step)
    return out


def crossing_times(t: np.ndarray, x: np.ndarray, level: float = 0.0, direction: int = 1) -> np.ndarray:
    """Times [units of ``t``] where the sampled signal ``x(t)`` crosses ``level`` upwards
    (``direction`` +1) or downwards (-1), each located between its two samples on the
    cubic through the four samples around it (Newton's method from the linear
    interpolation; linear at the ends of the record): error O(h^4) in the sample spacing
    h for a smooth signal, not the O(h) of taking a sample's time."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(x, dtype=float) - level
    sign = 1.0 if direction >= 0 else -1.0
    i = np.nonzero((sign * y[:-1] < 0) & (sign * y[1:] >= 0))[0]
    h = t[i + 1] - t[i]
    root = -y[i] / (y[i + 1] - y[i]) * h  # linear interpolation, from t[i]
    inner = i[(i >= 1) & (i + 2 < y.size)]
    if inner.size:
        nodes = np.stack([t[inner + j] - t[inner] for j in (-1, 0, 1, 2)])
        values = np.stack([y[inner + j] for j in (-1, 0, 1, 2)])
        coef = values.copy()  # Newton's divided differences of the cubic through the four samples
        for order in (1, 2, 3):
            coef[order:] = (coef[order:] - coef[order - 1 : -1]) / (nodes[order:] - nodes[: -order])
        where = np.searchsorted(i, inner)
        s = root[where]
        for _ in range(8):
            value, slope = coef[3], np.zeros_like(s)
            for order in (2, 1, 0):
                slope = slope * (s - nodes[order]) + value
                value = value * (s - nodes[order]) + coef[order]
            s = s - value / np.where(slope != 0, slope, np.inf)
        good = np.isfinite(s) & (s >= 0) & (s <= h[where])
        root[where[good]] = s[good]
    return t[i] + root


def cycle_period(t: np.ndarray, x: np.ndarray, rough: float) -> float | None:
    """Period [units of ``t``] of the final cycle of a sampled signal: the time between
    the last upward crossing of the cycle's mean (over the last ``rough`` of the record)
    and the crossing at the same phase one period before it (the one nearest ``rough``,
    a period known to a small fraction of itself, e.g. from maxima, earlier), both
    located by :func:`crossing_times`. None where there is no such pair."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if not (rough > 0 and t.size > 3):
        return None
    last = t >= t[-1] - rough
    crossings = crossing_times(t, x, float(np.mean(x[last])))
    if crossings.size < 2:
        return None
    end = crossings[-1]
    start = crossings[np.argmin(np.abs(crossings - (end - rough)))]
    if not abs(end - start - rough) < 0.25 * rough:
        return None
    return float(end - start)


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


def unit_key(name: str, unit: str) -> str:
    """A JSON key that states its unit: ``period_s``, ``dominant_frequency_hz``, and the
    bare name for a dimensionless quantity (a system with a dimensionless time)."""
    return f"{name}_{unit.lower().replace('/', '_per_')}" if unit else name


def _system_of(ds: xr.Dataset, system):
    """``system``, else the one the run's attributes name (the default system for a
    Dataset that names none)."""
    from ..model import DEFAULT_SYSTEM, get_system

    return system if system is not None else get_system(ds.attrs.get("system_spec", ds.attrs.get("system", DEFAULT_SYSTEM)))


def vector_of(ds: xr.Dataset, system=None) -> np.ndarray:
    """The parameter vector a run was made with, read back from its attributes: its
    quantities (packed parameters for a system without a builder), friction law and
    formulation (:meth:`~brakevib.model.system.System.vector`)."""
    system = _system_of(ds, system)
    options = {}
    if "friction_law" in system.parameter_names:
        options["friction"] = FrictionLaw.from_attrs(ds.attrs)
    if system.formulations and "formulation" in ds.attrs:
        options["formulation"] = str(ds.attrs["formulation"])
    names = [q.name for q in system.quantities] if system.build is not None else list(system.parameter_names)
    coded = ("friction_law", "eps", "delta", "formulation")
    values = {n: float(ds.attrs[n]) for n in names
              if n in ds.attrs and n not in coded and isinstance(ds.attrs[n], (int, float, np.number))}  # fmt: skip
    return system.vector(values, **options)


def stick_fraction(ds: xr.Dataset, threshold: float = 1e-3, *, system=None, p=None) -> dict[str, float]:
    """Fraction of the run each contact of the system sticks, keyed by contact name (the
    brake's ``pad1``/``pad3``): its stick mode where the run has one (event-driven), else
    |vr| < ``threshold`` [m/s] of its sliding velocity."""
    if not threshold > 0:
        raise ParameterError(f"stick threshold = {threshold!r}: must be a positive speed in m/s")
    system = _system_of(ds, system)
    if system.contacts is None:
        return {}
    sliding = system.record(vector_of(ds, system) if p is None else p).sliding
    out = {}
    for name, vr in zip(system.contacts.contact_names, sliding):
        mode = f"stick_{name}"
        out[name] = float((ds[mode] == 1).mean()) if mode in ds else \
            float(np.mean(np.abs(ds[vr].values) < threshold))  # fmt: skip
    return out


def summary(ds: xr.Dataset, band: tuple[float, float] = DEFAULT_BAND, stick_threshold: float = 1e-3, *,
            system=None, p=None) -> dict:  # fmt: skip
    """Everything ``brakevib simulate --json`` reports about one run of a system: of its
    summarised states (:attr:`~brakevib.model.system.RunSettings.summarised`) the final
    value, the steady state (where it has one), the dominant frequencies, amplitudes and
    settling time; the stick fraction of its contacts (a number for one contact). Keys
    carry the system's units (``settling_time_s``, ``dominant_frequency_hz``)."""
    system = _system_of(ds, system)
    p = vector_of(ds, system) if p is None else p
    coords = list(system.settings.summarised or system.state_names)
    settle = settling_time(ds, coords)
    finite = [v for v in settle.values() if np.isfinite(v)]
    spec = spectrum(ds, coords, band=band)
    freq, time = system.frequency_unit, system.time_unit
    out: dict = {"final_state": {c: float(ds[c].values[-1]) for c in coords}}
    steady = None
    for q in (p, None):  # a braking stop's: steady sliding at its starting speed (its attributes)
        try:
            steady = system.steady_state(vector_of(ds, system) if q is None else q)
            break
        except BrakevibError:  # a singular system: no steady state
            continue
    if steady is not None:
        out["equilibrium"] = {c: float(steady[system.state_names.index(c)]) for c in coords}
    out.update({
        unit_key("dominant_frequency", freq): dominant_frequency(spec),
        unit_key("frequency_resolution", freq): float(spec.attrs["resolution_hz"]),
        unit_key("frequency_uncertainty", freq): frequency_uncertainty(spec),
        "amplitude": steady_amplitude(ds, coords),
        unit_key("settling_time", time): max(finite) if len(finite) == len(coords) else None,
    })  # fmt: skip
    sticking = stick_fraction(ds, stick_threshold, system=system, p=p)
    if sticking:
        out["stick_fraction"] = next(iter(sticking.values())) if len(sticking) == 1 else sticking
    return out
