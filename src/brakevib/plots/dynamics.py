"""Figures of the nonlinear-dynamics results: orbit (bifurcation) diagrams with their
regimes, Lyapunov diagrams (Figures 5 and 14 of the paper), convergence histories.

Every function takes Datasets made by :mod:`brakevib.dynamics` / :mod:`brakevib.sweep`
and never recomputes anything.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from .run import save_figure  # noqa: E402

REGIME_COLORS = {
    "steady": "tab:green", "periodic": "tab:blue", "quasiperiodic": "tab:purple", "chaotic": "tab:red",
    "aperiodic": "tab:orange", "diverged": "black", "undetermined": "tab:gray",
}  # fmt: skip


def _axis_label(ds: xr.Dataset, name: str) -> str:
    units = ds[name].attrs.get("units", "")
    long = ds[name].attrs.get("long_name", name)
    return f"{long} [{units}]" if units else long


def _regime_strip(ax, x: np.ndarray, regimes: np.ndarray) -> None:
    """Colour the background of ``ax`` by regime, one band per swept value."""
    if x.size == 0:
        return
    edges = np.concatenate([[x[0]], 0.5 * (x[1:] + x[:-1]), [x[-1]]]) if x.size > 1 else np.array([x[0] - 0.5, x[0] + 0.5])
    for lo, hi, reg in zip(edges[:-1], edges[1:], regimes):
        ax.axvspan(lo, hi, color=REGIME_COLORS.get(str(reg), "white"), alpha=0.12, lw=0)


def _legend_regimes(ax, regimes, extra=()) -> None:
    from matplotlib.patches import Patch

    present = [r for r in REGIME_COLORS if r in set(map(str, np.ravel(regimes)))]
    handles = list(extra) + [Patch(color=REGIME_COLORS[r], alpha=0.3, label=r) for r in present]
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize="small", framealpha=0.8)


def draw_orbit(ax, ds: xr.Dataset) -> None:
    """Samples against the swept parameter; up and down sweeps in two colours."""
    name = ds.attrs["parameter"]
    x = ds[name].values
    from matplotlib.lines import Line2D

    parts = [(None, ds)] if "direction" not in ds.dims else [(d, ds.sel(direction=d)) for d in ds["direction"].values]
    sweeps = []
    for (direction, part), color in zip(parts, ("k", "tab:red")):
        s = part["samples"].values
        xx = np.broadcast_to(x[:, None], s.shape)
        ax.plot(xx.ravel(), s.ravel(), ",", color=color, ms=1, alpha=0.8)
        ax.plot(xx[:, 0], s[:, 0], ".", color=color, ms=2)
        if direction is not None:
            sweeps.append(Line2D([], [], color=color, marker=".", ls="", label=f"sweep {direction}"))
    # with two sweeps the background shows the up sweep's regimes
    _regime_strip(ax, x, parts[0][1]["regime"].values)
    _legend_regimes(ax, parts[0][1]["regime"].values, sweeps)
    coord = ds.attrs["coordinate"]
    unit = ds["samples"].attrs.get("units", "")
    ax.set(xlabel=_axis_label(ds, name), ylabel=f"{ds.attrs['section']} of {coord}" + (f" [{unit}]" if unit else ""))


def draw_lyapunov(ax, ds: xr.Dataset) -> None:
    """Largest exponent (with its standard error) against the swept parameter; one
    curve per value of a second parameter when there is one."""
    name = ds.attrs["parameter"]
    x = ds[name].values
    lam = ds["largest_lyapunov"]
    err = ds["lyapunov_uncertainty"]
    if "second_parameter" in ds.attrs:
        second = ds.attrs["second_parameter"]
        unit = ds[second].attrs.get("units", "")
        for value in ds[second].values:
            ax.errorbar(x, lam.sel({second: value}), yerr=err.sel({second: value}), marker="o", ms=3, capsize=2,
                        label=f"{second} = {value:g} {unit}")  # fmt: skip
        ax.legend(fontsize="small")
    elif "direction" in ds.dims:
        for d in ds["direction"].values:
            ax.errorbar(x, lam.sel(direction=d), yerr=err.sel(direction=d), marker="o", ms=3, capsize=2, label=str(d))
        ax.legend(fontsize="small")
    else:
        ax.errorbar(x, lam, yerr=err, marker="o", ms=3, capsize=2, color="k")
        _regime_strip(ax, x, ds["regime"].values)
        _legend_regimes(ax, ds["regime"].values)
    ax.axhline(0.0, color="0.4", lw=0.8, ls="--")
    unit = lam.attrs.get("units", "")
    ax.set(xlabel=_axis_label(ds, name), ylabel="largest Lyapunov exponent" + (f" [{unit}]" if unit else ""))


def _quantities(attrs) -> tuple:
    """The quantities of the system a Dataset's attributes name (none for one brakevib
    cannot load)."""
    from ..errors import BrakevibError
    from ..model import get_system

    try:
        return get_system(str(attrs.get("system_spec", attrs.get("system", "")))).quantities
    except BrakevibError:
        return ()


def _title(ds: xr.Dataset) -> str:
    a = ds.attrs
    bits = [a.get("system", "")]
    # the operating point of a sweep of brakevib.sweep (attributes param_NAME, SI): the
    # system's quantities with a default range, in their user units
    swept = (a.get("parameter"), a.get("second_parameter"))
    fixed = [q for q in _quantities(a) if q.span is not None and q.name not in swept and f"param_{q.name}" in a]
    bits += [f"{q.name} = {q.from_si(a[f'param_{q.name}']):g} {q.display_unit}".rstrip() for q in fixed]
    if "friction_law" in a and "initial_state" in a:
        bits.append(f"{a.get('friction_law')} friction, from {a.get('initial_state')}")
    bits.append(f"transient {a['transient']:g}, record {a['duration']:g}")
    return ", ".join(b for b in bits if b)


def bifurcation_figure(ds: xr.Dataset, path: str | Path) -> Path:
    """Orbit diagram (with regimes); the largest exponent below it when the Dataset has it."""
    rows = 2 if "largest_lyapunov" in ds else 1
    fig, axes = plt.subplots(rows, 1, figsize=(9, 3.8 * rows), layout="constrained", sharex=True, squeeze=False)
    draw_orbit(axes[0, 0], ds)
    if rows == 2:
        draw_lyapunov(axes[1, 0], ds)
    fig.suptitle(_title(ds))
    return save_figure(fig, path)


def lyapunov_figure(ds: xr.Dataset, path: str | Path) -> Path:
    """The largest exponent against the swept parameter (Figures 5 and 14)."""
    fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
    draw_lyapunov(ax, ds)
    fig.suptitle(_title(ds))
    return save_figure(fig, path)


def convergence_figure(results: Mapping[str, xr.Dataset], path: str | Path, title: str | None = None) -> Path:
    """Running estimates of the exponents against time, one panel per method
    (Datasets of :meth:`brakevib.dynamics.LyapunovResult.to_dataset`)."""
    fig, axes = plt.subplots(1, len(results), figsize=(6 * len(results), 4), layout="constrained", squeeze=False)
    for ax, (method, res) in zip(axes[0], results.items()):
        t = res["history_time"].values
        for i in res["exponent"].values:
            h = res["history"].sel(exponent=i)
            final, err = float(res["exponents"].sel(exponent=i)), float(res["uncertainty"].sel(exponent=i))
            ax.plot(t, h, lw=1, label=f"lambda_{i} = {final:.4g} +- {err:.2g}")
        ax.set(xscale="log", xlabel=f"time after the transient [{res['history_time'].attrs.get('units', '')}]",
               ylabel=f"running estimate [{res['exponents'].attrs.get('units', '')}]", title=method)  # fmt: skip
        ax.legend(fontsize="small")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
