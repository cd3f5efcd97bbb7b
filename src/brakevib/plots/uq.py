"""Figures of squeal propensity under scatter (:mod:`brakevib.uq`): the probability of
instability over two operating parameters, Sobol indices with their intervals, the
distribution of a critical value. They take the Datasets the ``uq`` command writes and
never recompute an eigenvalue.

Each figure has a ``draw_*`` function that draws on given axes (what the tests inspect)
and a ``*_figure`` function that makes, titles and writes the figure.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr


def _label(var: xr.DataArray, name: str | None = None) -> str:
    unit = var.attrs.get("units", "")
    long = var.attrs.get("long_name", name or var.name)
    return f"{long} [{unit}]" if unit else str(long)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_probability_map(ax, ds: xr.Dataset):
    """The probability of instability (colour, 0 to 1) over the grid of ``ds``
    (``probability`` on two dimensions: the second along y, the first along x), its
    0.5 contour, and where ``ds`` has it the stability boundary of the nominal parameters
    (``nominal_boundary``: values of the x quantity on (y, crossing), as
    :func:`~brakevib.stability.stability_map` traces it). Returns the mesh (for a colour
    bar)."""
    name_y, name_x = ds["probability"].dims
    x, y = ds[name_x].values, ds[name_y].values
    probability = ds["probability"].values
    mesh = ax.pcolormesh(x, y, probability, shading="nearest", cmap="magma_r", vmin=0.0, vmax=1.0)
    if np.nanmin(probability) < 0.5 < np.nanmax(probability):
        ax.contour(x, y, probability, levels=[0.5], colors="w", linewidths=1.0, linestyles="dashed")
    if "nominal_boundary" in ds:
        boundary = ds["nominal_boundary"].values
        for n in range(boundary.shape[1]):
            ax.plot(boundary[:, n], y, color="tab:cyan", lw=1.8,
                    label="nominal parameters: max Re = 0" if n == 0 else None)  # fmt: skip
        if np.isfinite(boundary).any():
            ax.legend(loc="best", fontsize=8)
    ax.set(xlabel=_label(ds[name_x], name_x), ylabel=_label(ds[name_y], name_y), xlim=(x.min(), x.max()),
           ylim=(y.min(), y.max()))  # fmt: skip
    return mesh


def probability_map_figure(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """The probability of instability over two parameters (:func:`draw_probability_map`)
    and, beside it, the width of its confidence interval (``ci_high - ci_low``)."""
    plt = _pyplot()
    from .run import save_figure

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    mesh = draw_probability_map(axes[0], ds)
    fig.colorbar(mesh, ax=axes[0], label=_label(ds["probability"], "probability"))
    axes[0].set_title(f"probability of instability ({ds.attrs.get('samples', '?')} samples a point)")
    name_y, name_x = ds["probability"].dims
    width = ds["ci_high"] - ds["ci_low"]
    level = ds.attrs.get("level", 0.95)
    wide = axes[1].pcolormesh(ds[name_x].values, ds[name_y].values, width.values, shading="nearest", cmap="viridis")
    fig.colorbar(wide, ax=axes[1], label=f"width of the {100 * level:g} % interval")
    axes[1].set(xlabel=_label(ds[name_x], name_x), ylabel=_label(ds[name_y], name_y), title="its confidence interval")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def draw_sobol_indices(ax, ds: xr.Dataset, output: str | None = None):
    """Bars of the first-order (``S1``) and total (``ST``) Sobol indices of each
    ``parameter`` of ``ds``, side by side, with their confidence intervals as error bars
    (``S1_conf``/``ST_conf``: the half-widths SALib's bootstrap gives). ``output`` names
    the quantity analysed, for the title. Returns the two bar containers."""
    names = [str(n) for n in ds["parameter"].values]
    at = np.arange(len(names))
    width = 0.38
    level = ds.attrs.get("level", 0.95)
    bars = []
    for shift, index, colour, what in ((-width / 2, "S1", "tab:blue", "first order"),
                                       (width / 2, "ST", "tab:orange", "total")):  # fmt: skip
        conf = ds[f"{index}_conf"].values if f"{index}_conf" in ds else None
        bars.append(ax.bar(at + shift, ds[index].values, width, yerr=conf, capsize=4, color=colour,
                           label=f"{what} ({index})", error_kw={"elinewidth": 1.2}))  # fmt: skip
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(at, names)
    ax.set(xlabel="uncertain parameter", ylabel="Sobol index [-]",
           title=f"Sobol indices of {output or ds.attrs.get('output', 'the output')}, {100 * level:g} % intervals")
    ax.legend(loc="best", fontsize=8)
    return bars


def sobol_figure(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """The Sobol indices of :func:`draw_sobol_indices` as a figure."""
    plt = _pyplot()
    from .run import save_figure

    fig, ax = plt.subplots(figsize=(max(5.0, 1.2 * ds.sizes["parameter"] + 3), 4.0), layout="constrained")
    draw_sobol_indices(ax, ds)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def draw_critical_histogram(ax, ds: xr.Dataset, name: str = "critical_value"):
    """The histogram of each sample's critical value (``ds[name]`` on ``sample``; NaN
    where the sample has none in the searched range), with the nominal parameters'
    critical value (the attribute ``nominal``) and the sample mean marked. Returns the
    histogram's bar patches."""
    var = ds[name]
    values = var.values[np.isfinite(var.values)]
    bins = max(10, min(60, int(np.sqrt(max(values.size, 1)))))
    _, _, patches = ax.hist(values, bins=bins, color="tab:blue", alpha=0.75,
                            label=f"{values.size} of {var.size} samples")  # fmt: skip
    nominal = var.attrs.get("nominal")
    unit = var.attrs.get("units", "")
    if nominal is not None and np.isfinite(nominal):
        ax.axvline(nominal, color="k", lw=1.8, label=f"nominal parameters: {nominal:.5g} {unit}".rstrip())
    if values.size:
        ax.axvline(values.mean(), color="tab:red", lw=1.2, ls="--", label=f"mean {values.mean():.5g} {unit}".rstrip())
    ax.set(xlabel=_label(var, name), ylabel="samples", title=f"distribution of the {var.attrs.get('long_name', name)}")
    ax.legend(loc="best", fontsize=8)
    return patches


def critical_histogram_figure(ds: xr.Dataset, path: str | Path, title: str | None = None,
                              name: str = "critical_value") -> Path:  # fmt: skip
    """The histogram of :func:`draw_critical_histogram` as a figure."""
    plt = _pyplot()
    from .run import save_figure

    fig, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    draw_critical_histogram(ax, ds, name)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
