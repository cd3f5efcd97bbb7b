"""A braking stop: the disc speed falls from v0 at a constant deceleration (or along a
given speed profile, :class:`~brakevib.model.speed_profile.SpeedProfile`) to rest, with
the creep and stick-slip at its end; its energy books and its spectrogram.

The energy books of a run (``attrs["energy_books"]`` of an event-driven Dataset, the
integrals the integrator accumulated over the run with Gauss-Legendre quadrature on each
step's interpolant) close as

    W_friction = dT + dV + W_dampers - W_pressure

(the work of the friction forces on the bodies equals the kinetic energy gained plus the
potential energy gained plus what the dampers took minus the work of the brake force p),
and, with the sliding surface, W_drive + W_pressure = Q_friction + W_dampers + dT + dV:
the work the disc's rotation delivers (F1 + F3) v goes to friction heat -(F vr), dampers
and the stored energy.
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr
from scipy.signal import spectrogram as _scipy_spectrogram

from ..errors import ParameterError
from ..model.friction import FrictionLaw
from ..model.parameters import BrakeParameters
from ..model.speed_profile import SpeedProfile
from ..simulation import simulate


def braking_stop(
    params: BrakeParameters,
    deceleration: float | None = None,
    *,
    speed_profile: SpeedProfile | None = None,
    after_stop: float = 0.05,
    friction: FrictionLaw | None = None,
    sample_rate: float = 20_000.0,
    initial: str = "steady",
    perturbation: dict | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-13,
) -> xr.Dataset:
    """Brake from ``params.speed`` to rest at ``deceleration`` [m/s^2] (or along
    ``speed_profile``, from its speed at t = 0) and go on for ``after_stop`` s at rest;
    event-driven stick-slip unless ``friction`` says otherwise. ``initial``/``perturbation``
    as in :func:`~brakevib.simulation.simulate`."""
    friction = friction or FrictionLaw.of("cubic", "event")
    if speed_profile is not None:
        if deceleration is not None:
            raise ParameterError("give a deceleration or a speed profile, not both")
        if not math.isfinite(speed_profile.stop_time):
            raise ParameterError(f"{speed_profile.source} does not come to rest (its last speed is above 0)")
        return simulate(params, duration=speed_profile.stop_time + after_stop, sample_rate=sample_rate,
                        friction=friction, initial=initial, perturbation=perturbation, speed_profile=speed_profile,
                        rtol=rtol, atol=atol)  # fmt: skip
    if deceleration is None or not deceleration > 0:
        raise ParameterError(f"deceleration = {deceleration!r}: a stop needs a positive rate in m/s^2")
    duration = params.speed / deceleration + after_stop
    return simulate(params, duration=duration, sample_rate=sample_rate, friction=friction, initial=initial,
                    perturbation=perturbation, deceleration=deceleration, rtol=rtol, atol=atol)  # fmt: skip


def energy_books(ds: xr.Dataset, system=None) -> dict[str, float]:
    """The energy books of an event-driven run [J] of ``system`` (default: the one the
    run's attributes name) and their two residuals (module doc): ``friction_work``,
    ``kinetic_change``, ``potential_change``, ``damper_work``, ``pressure_work``,
    ``friction_heat``, ``drive_work``, ``residual`` (of the first identity),
    ``residual_drive`` (of the second). The energies are the system's own
    (:attr:`~brakevib.model.system.System.energy`)."""
    from ..analysis.signal import _system_of, vector_of

    if "energy_books" not in ds.attrs or not ds.attrs["energy_books"]:
        raise ParameterError("the run has no energy books: they come with the event-driven treatment")
    books = ds.attrs["energy_books"]
    books = json.loads(books) if isinstance(books, str) else dict(books)  # as read back from NetCDF
    system = _system_of(ds, system)
    if system.energy is None:
        raise ParameterError(f"{system.name} has no mechanical energy to close energy books with")
    ends = np.stack([ds[n].values[[0, -1]] for n in system.state_names], axis=-1)
    kinetic, potential = system.energy(vector_of(ds, system), ends)
    d_kin = float(kinetic[1] - kinetic[0])
    d_pot = float(potential[1] - potential[0])
    out = {
        "friction_work": books["friction_power"],
        "kinetic_change": d_kin,
        "potential_change": d_pot,
        "damper_work": books["damping_power"],
        "pressure_work": books["pressure_power"],
        "friction_heat": books["friction_heat"],
        "drive_work": books["drive_power"],
    }
    out["residual"] = out["friction_work"] - (d_kin + d_pot + out["damper_work"] - out["pressure_work"])
    out["residual_drive"] = (out["drive_work"] + out["pressure_work"]) - (
        out["friction_heat"] + out["damper_work"] + d_kin + d_pot
    )
    return out


def spectrogram(ds: xr.Dataset, variable: str = "x2", window: float | None = None, overlap: float = 0.75,
                band: tuple[float, float] = (0.0, 3000.0)) -> xr.Dataset:  # fmt: skip
    """Amplitude spectrogram of ``variable``: Hann windows of ``window`` s (default: the
    run's length / 40 but at least 20 ms where the run is long enough; 64 samples at least), ``overlap`` fraction shared, amplitude scaled
    so that a sine of amplitude A shows A. Dimensions ``frequency`` [Hz], ``time`` [s]
    (window centres); the disc speed at those times is a coordinate when the run has it."""
    t = ds["time"].values
    if t.size < 128:
        raise ParameterError("the run is too short for a spectrogram (fewer than 128 samples)")
    interval = float(np.mean(np.diff(t)))
    length = t[-1] - t[0]
    if window is None:  # 1/40 of the run, at least 20 ms (50 Hz resolution) where the run allows
        window = max(length / 40, min(0.02, length / 4))
    n = int(round(window / interval))
    n = max(64, min(n, t.size))
    x = ds[variable].values
    f, tc, sxx = _scipy_spectrogram(x, fs=1.0 / interval, window="hann", nperseg=n, noverlap=int(overlap * n),
                                    detrend="constant", scaling="spectrum", mode="magnitude")  # fmt: skip
    amp = 2.0 * sxx
    keep = (f >= band[0]) & (f <= band[1])
    tc = tc + t[0]
    coords = {"frequency": ("frequency", f[keep], {"units": "Hz", "long_name": "frequency"}),
              "time": ("time", tc, {"units": "s", "long_name": "window centre"})}  # fmt: skip
    out = xr.Dataset({variable: (("frequency", "time"), amp[keep], {"units": ds[variable].attrs.get("units", ""),
                                                                    "long_name": f"amplitude of {variable}"})},
                     coords=coords, attrs={"window_s": n * interval, "overlap": overlap})  # fmt: skip
    if "disc_speed" in ds:
        out = out.assign_coords(disc_speed=("time", np.interp(tc, t, ds["disc_speed"].values),
                                            {"units": "m/s", "long_name": "disc speed"}))  # fmt: skip
    return out
