"""Figures of stick-slip studies: the spectrogram of a braking stop
(:mod:`brakevib.stickslip.braking`) and the convergence of sgn and tanh to the
event-driven cycle (:mod:`brakevib.stickslip.convergence`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .run import plt, save_figure


def spectrogram_figure(ds: xr.Dataset, path: str | Path, variable: str = "x2") -> Path:
    """A time-frequency figure of a run (a braking stop): the spectrogram of ``variable``
    in dB over time, the disc speed on a second axis, the stop time marked."""
    from ..stickslip.braking import spectrogram

    spec = spectrogram(ds, variable)
    fig, ax = plt.subplots(figsize=(9, 5), constrained_layout=True)
    amp = spec[variable].values
    floor = max(amp.max() * 1e-6, 1e-300)
    mesh = ax.pcolormesh(spec["time"], spec["frequency"], 20 * np.log10(np.maximum(amp, floor)), shading="auto",
                         cmap="magma")  # fmt: skip
    fig.colorbar(mesh, ax=ax, label=f"amplitude of {variable} [dB re 1 {spec[variable].attrs['units']}]")
    ax.set(xlabel="time [s]", ylabel="frequency [Hz]", title=f"spectrogram of {variable}")
    if "disc_speed" in ds:
        twin = ax.twinx()
        twin.plot(ds["time"], ds["disc_speed"] * 3.6, color="cyan", lw=1.2)
        twin.set_ylabel("disc speed [km/h]", color="cyan")
    if "stop_time_s" in ds.attrs:
        ax.axvline(float(ds.attrs["stop_time_s"]), color="white", ls="--", lw=1)
    return save_figure(fig, path)


def treatment_convergence_figure(ds: xr.Dataset, path: str | Path) -> Path:
    """Relative errors of period and amplitude against dt (sgn) and eps (tanh), log-log."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for ax, (name, dim, label) in zip(axes, (("sgn", "dt", "RK4 step dt [s]"), ("tanh", "eps", "tanh eps [m/s]"))):
        for quantity in ("period", "amplitude"):
            err = np.abs(ds[f"{name}_{quantity}_error"].values)
            order = ds.attrs.get(f"{name}_{quantity}_order", np.nan)
            ax.loglog(ds[dim], err, "o-", label=f"{quantity} (order {order:.2f})")
        ax.set(xlabel=label, ylabel="relative error against the event-driven cycle", title=f"{name} -> event")
        ax.legend()
    return save_figure(fig, path)
