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
"""The paper's two panels: the fixed pad left, the disc right (:func:`paper_figure`)."""


def _title(ds: xr.Dataset) -> str:
    a = ds.attrs
    if {"pressure", "speed_kmh", "friction_law"} <= set(a):
        return f"p = {a['pressure']:g} N, v = {a['speed_kmh']:g} km/h, {a['friction_law']} friction"
    return ", ".join(str(b) for b in (a.get("system", ""), a.get("friction_law") and f"{a['friction_law']} friction")
                     if b)  # fmt: skip


def _unit(da) -> str:
    unit = da.attrs.get("units", "")
    return f" [{unit}]" if unit else ""


def panels_of(ds: xr.Dataset, names) -> tuple[tuple[str, str], ...]:
    """Panels for the states ``names`` of a run: (name, "long name (name)")."""
    return tuple((n, f"{ds[n].attrs.get('long_name', n)} ({n})") for n in names)


def draw_time(axes, ds: xr.Dataset, panels=PANELS) -> None:
    for ax, (name, label) in zip(axes, panels):
        ax.plot(ds["time"], ds[name], lw=0.7)
        ax.set(xlabel="time" + _unit(ds["time"]), ylabel=f"{name}{_unit(ds[name])}", title=label)


def draw_spectrum(axes, spec: xr.Dataset, panels=PANELS) -> None:
    for ax, (name, label) in zip(axes, panels):
        ax.plot(spec["frequency"], spec[name], lw=0.8)
        ax.set(xlabel="frequency" + _unit(spec["frequency"]), ylabel=f"amplitude of {name}{_unit(spec[name])}",
               title=label)  # fmt: skip


def draw_phase(axes, ds: xr.Dataset, start: float | None = None, panels=PANELS) -> None:
    for ax, (name, label) in zip(axes, panels):
        if "d" + name not in ds:
            ax.set_axis_off()
            continue
        q, dq = phase_plane(ds, name, start)
        ax.plot(q, dq, lw=0.5)
        ax.set(xlabel=f"{name}{_unit(ds[name])}", ylabel=f"d{name}/dt{_unit(ds['d' + name])}", title=label)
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


def run_figure(ds: xr.Dataset, path: str | Path, band=(0.0, 500.0), coordinates=None) -> Path:
    """Time response, spectrum and phase plane of one run, two states side by side: the
    ``coordinates`` (default the paper's pad x1 left and disc x2 right)."""
    panels = PANELS if coordinates is None else panels_of(ds, coordinates)
    fig, axes = plt.subplots(3, 2, figsize=(10, 9), layout="constrained")
    draw_time(axes[0], ds, panels)
    draw_spectrum(axes[1], spectrum(ds, [n for n, _ in panels], band=band), panels)
    draw_phase(axes[2], ds, panels=panels)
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
