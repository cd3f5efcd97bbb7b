"""Figures of stability results. They take Datasets made by :mod:`brakevib.stability`
and never recompute an eigenvalue."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr


def _label(ds: xr.Dataset, name: str) -> str:
    var = ds[name]
    unit = var.attrs.get("units", "")
    return f"{var.attrs.get('long_name', name)} [{unit}]" if unit else var.attrs.get("long_name", name)


def stability_map_figure(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """Contours of the largest real part (left) and of the least stable mode's frequency
    (right) over a :func:`~brakevib.stability.stability_map`, with the traced boundary."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    from .run import save_figure

    name2, name1 = ds["max_real"].dims
    x, y = ds[name1].values, ds[name2].values
    growth = ds["max_real"].values
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    low, high = float(np.nanmin(growth)), float(np.nanmax(growth))
    if low < 0 < high:
        # as many levels on each side of zero: growth and decay rates differ by orders of magnitude
        levels = np.concatenate([np.linspace(low, 0.0, 16)[:-1], np.linspace(0.0, high, 16)])
        filled = axes[0].contourf(x, y, growth, levels=levels, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, low, high))
    else:
        pad = max(abs(high - low), 1e-9 * max(abs(low), abs(high), 1.0))
        levels = np.linspace(low - 0.01 * pad, high + 0.01 * pad, 31)
        filled = axes[0].contourf(x, y, growth, levels=levels, cmap="Reds" if low > 0 else "Blues_r")
    fig.colorbar(filled, ax=axes[0], label=_label(ds, "max_real"))
    freq = axes[1].contourf(x, y, ds["frequency"].values, levels=31, cmap="viridis")
    fig.colorbar(freq, ax=axes[1], label=_label(ds, "frequency"))
    for ax in axes:
        if np.nanmin(growth) < 0 < np.nanmax(growth):
            ax.contour(x, y, growth, levels=[0.0], colors="k", linestyles="dotted", linewidths=0.8)
        if "boundary" in ds:
            for n in range(ds.sizes["crossing"]):
                ax.plot(ds["boundary"].values[:, n], y, "k-", lw=1.6,
                        label="traced boundary (max Re = 0)" if n == 0 else None)  # fmt: skip
        ax.set(xlabel=_label(ds, name1), ylabel=_label(ds, name2), xlim=(x.min(), x.max()), ylim=(y.min(), y.max()))
    axes[0].set_title("growth rate of the least stable mode (red: unstable)")
    axes[1].set_title("its frequency")
    if "boundary" in ds and np.isfinite(ds["boundary"].values).any():
        axes[0].legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def root_locus_figure(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """Frequency (top) and growth rate (bottom) of every tracked mode against the
    parameter of a :func:`~brakevib.stability.root_locus`, a colour per mode, with the
    zero line and the crossings of the largest real part marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .run import save_figure

    name = ds.attrs["parameter"]
    x = ds[name].values
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.6), sharex=True, layout="constrained")
    colours = plt.get_cmap("tab10")
    for k in ds["mode"].values:
        # dashed every other mode: two modes of one frequency (lock-in) stay visible
        style = dict(color=colours(int(k) % 10), lw=1.5, ls="-" if k % 2 == 0 else "--")
        frequency, growth = ds["frequency"].sel(mode=k).values, ds["growth_rate"].sel(mode=k).values
        start = frequency[np.isfinite(frequency)]
        top.plot(x, frequency, label=f"mode {k}" + (f", from {start[0]:.4g} {ds['frequency'].attrs.get('units', '')}".rstrip() if start.size else ""), **style)
        bottom.plot(x, growth, **style)
    bottom.axhline(0.0, color="k", lw=0.8)
    values, frequencies = ds["crossing_value"].values, ds["crossing_frequency"].values
    if values.size:
        top.plot(values, frequencies, "kx", ms=9, mew=2, label="max Re = 0")
        bottom.plot(values, np.zeros_like(values), "kx", ms=9, mew=2)
        for value in values:
            for ax in (top, bottom):
                ax.axvline(value, color="k", lw=0.6, ls=":")
    top.set(ylabel=_label(ds, "frequency"), title="frequency of each mode")
    bottom.set(xlabel=_label(ds, name), ylabel=_label(ds, "growth_rate"), xlim=(x.min(), x.max()),
               title="growth rate (above zero: the mode grows)")  # fmt: skip
    fig.legend(loc="outside right upper", fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
