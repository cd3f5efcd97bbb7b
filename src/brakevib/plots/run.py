"""Figures in the paper's layout: the fixed pad (x1) and the disc (x2) side by side.

Plot functions take Datasets made elsewhere and never recompute a simulation.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from ..analysis.signal import phase_plane, spectrum  # noqa: E402
from ..errors import BrakevibError  # noqa: E402

PANELS = (("x1", "brake pad (x1)"), ("x2", "brake disc (x2)"))


def _title(ds: xr.Dataset) -> str:
    a = ds.attrs
    return f"p = {a['pressure']:g} N, v = {a['speed_kmh']:g} km/h, {a['friction_law']} friction"


def draw_time(axes, ds: xr.Dataset) -> None:
    for ax, (name, label) in zip(axes, PANELS):
        ax.plot(ds["time"], ds[name], lw=0.7)
        ax.set(xlabel="time [s]", ylabel=f"displacement {name} [m]", title=label)


def draw_spectrum(axes, spec: xr.Dataset) -> None:
    for ax, (name, label) in zip(axes, PANELS):
        ax.plot(spec["frequency"], spec[name], lw=0.8)
        ax.set(xlabel="frequency [Hz]", ylabel=f"amplitude of {name} [m]", title=label)


def draw_phase(axes, ds: xr.Dataset, start: float | None = None) -> None:
    for ax, (name, label) in zip(axes, PANELS):
        q, dq = phase_plane(ds, name, start)
        ax.plot(q, dq, lw=0.5)
        ax.set(xlabel=f"{name} [m]", ylabel=f"d{name}/dt [m/s]", title=label)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))


def save_figure(fig, path: str | Path) -> Path:
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise BrakevibError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
    return path


def paper_figure(kind: str, data: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """One figure of the paper's kind ``time``, ``spectrum`` or ``phase``: pad and disc
    side by side. ``data`` is a run (time, phase) or a :func:`spectrum` (spectrum)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
    {"time": draw_time, "spectrum": draw_spectrum, "phase": draw_phase}[kind](axes, data)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def run_figure(ds: xr.Dataset, path: str | Path, band=(0.0, 500.0)) -> Path:
    """Time response, spectrum and phase plane of one run, pad left and disc right."""
    fig, axes = plt.subplots(3, 2, figsize=(10, 9), layout="constrained")
    draw_time(axes[0], ds)
    draw_spectrum(axes[1], spectrum(ds, [n for n, _ in PANELS], band=band))
    draw_phase(axes[2], ds)
    fig.suptitle(_title(ds))
    return save_figure(fig, path)


def family_figure(kind: str, data: xr.Dataset, variable: str, path: str | Path, title: str | None = None) -> Path:
    """One variable of a family of runs along dimension ``case`` (e.g. several support
    stiffnesses): ``time`` (a panel per case), ``spectrum`` or ``phase`` (overlaid)."""
    cases = data["case"].values
    label = data["case"].attrs.get("long_name", "case")
    unit = data["case"].attrs.get("units", "")
    names = [f"{label} = {c:.3g} {unit}".strip() for c in cases]
    if kind == "time":
        fig, axes = plt.subplots(len(cases), 1, figsize=(8, 1.4 * len(cases) + 1), sharex=True, layout="constrained")
        for ax, c, name in zip(np.atleast_1d(axes), cases, names):
            ax.plot(data["time"], data[variable].sel(case=c), lw=0.6)
            ax.set_ylabel(f"{variable} [m]")
            ax.set_title(name, fontsize=8)
        np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    else:
        fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
        for c, name in zip(cases, names):
            sel = data.sel(case=c)
            if kind == "spectrum":
                ax.plot(sel["frequency"], sel[variable], lw=0.8, label=name)
                ax.set(xlabel="frequency [Hz]", ylabel=f"amplitude of {variable} [m]")
            else:
                ax.plot(sel[variable], sel["d" + variable], lw=0.5, label=name)
                ax.set(xlabel=f"{variable} [m]", ylabel=f"d{variable}/dt [m/s]")
                ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
        ax.legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
