"""Figures of squeal propensity under scatter (:mod:`brakevib.uq`): the probability of
instability over two operating parameters, Sobol indices with their intervals, the
distribution of a critical value. They take the Datasets the ``uq`` command writes and
never recompute an eigenvalue.

Each panel has a ``draw_*`` function that draws on given axes (what the tests inspect);
:func:`uq_figure` makes, titles and writes the figure of what a Dataset holds.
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
    ax.set(xlabel=_label(ds[name_x], name_x), ylabel=_label(ds[name_y], name_y))
    return mesh


def draw_interval_width(ax, ds: xr.Dataset, fig=None):
    """The width of the probability's confidence interval (``ci_high - ci_low``) over the
    map of ``ds``, with a colour bar on ``fig`` if given. Returns the mesh."""
    name_y, name_x = ds["probability"].dims
    level = ds.attrs.get("level", 0.95)
    width = (ds["ci_high"] - ds["ci_low"]).values
    mesh = ax.pcolormesh(ds[name_x].values, ds[name_y].values, width, shading="nearest", cmap="viridis")
    if fig is not None:
        fig.colorbar(mesh, ax=ax, label=f"width of the {100 * level:g} % interval [-]")
    ax.set(xlabel=_label(ds[name_x], name_x), ylabel=_label(ds[name_y], name_y), title="its confidence interval")
    return mesh


def draw_sobol_indices(ax, ds: xr.Dataset, output: str | None = None):
    """Bars of the first-order (``S1``) and total (``ST``) Sobol indices of each
    ``parameter`` of ``ds``, side by side, with their confidence intervals as error bars
    (``S1_conf``/``ST_conf``: the half-widths SALib's bootstrap gives). ``output`` names
    the quantity analysed, for the title (default: the ``output`` attribute of ``S1``, else
    of ``ds``). Returns the two bar containers."""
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
    output = output or ds["S1"].attrs.get("output") or ds.attrs.get("output") or "the output"
    ax.set(xlabel="uncertain parameter", ylabel="Sobol index [-]",
           title=f"Sobol indices of the {output}\n({100 * level:g} % intervals)")
    ax.legend(loc="best", fontsize=8)
    return bars


def draw_morris(ax, ds: xr.Dataset):
    """Morris screening: each ``parameter``'s mean absolute elementary effect ``mu_star``
    (with its interval ``mu_star_conf`` as a horizontal error bar) against the standard
    deviation of its effects ``sigma`` (an effect that depends on the other parameters, or
    is not linear, has a large ``sigma``), each point labelled. Returns the error-bar
    container."""
    mu_star, sigma = ds["mu_star"].values, ds["sigma"].values
    conf = ds["mu_star_conf"].values if "mu_star_conf" in ds else None
    bars = ax.errorbar(mu_star, sigma, xerr=conf, fmt="o", capsize=4, color="tab:blue")
    for name, x, y in zip(ds["parameter"].values, mu_star, sigma):
        ax.annotate(str(name), (x, y), textcoords="offset points", xytext=(5, 5), fontsize=9)
    unit = ds["mu_star"].attrs.get("units", "")
    per = f" [{unit}]" if unit else ""
    output = ds["mu_star"].attrs.get("output") or ds.attrs.get("output") or "the output"
    ax.set(xlabel=f"mu* (mean absolute effect per unit of quantile){per}", ylabel=f"sigma{per}",
           title=f"Morris screening of the {output}")  # fmt: skip
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    return bars


def draw_histogram(ax, ds: xr.Dataset, name: str = "critical_value"):
    """The histogram of each sample's value of ``ds[name]`` (on ``sample``; NaN where a
    sample has none, e.g. no critical value in the searched range), with the nominal
    parameters' value (the variable's attribute ``nominal``), the sample mean and, where
    the variable has one, its ``threshold`` (the largest real part's zero: the stability
    limit) marked. Returns the histogram's bar patches."""
    var = ds[name]
    values = var.values[np.isfinite(var.values)]
    bins = max(10, min(60, int(np.sqrt(max(values.size, 1)))))
    _, _, patches = ax.hist(values, bins=bins, color="tab:blue", alpha=0.75,
                            label=f"{values.size} of {var.size} samples")  # fmt: skip
    unit = var.attrs.get("units", "")
    nominal = var.attrs.get("nominal")
    if nominal is not None and np.isfinite(nominal):
        ax.axvline(nominal, color="k", lw=1.8, label=f"nominal parameters: {nominal:.5g} {unit}".rstrip())
    if values.size:
        ax.axvline(values.mean(), color="tab:red", lw=1.2, ls="--", label=f"mean {values.mean():.5g} {unit}".rstrip())
    if "threshold" in var.attrs:
        ax.axvline(var.attrs["threshold"], color="0.4", lw=1.0, ls=":", label="stability limit")
    ax.set(xlabel=_label(var, name), ylabel="samples", title=f"distribution of the {var.attrs.get('long_name', name)}")
    ax.legend(loc="best", fontsize=8)
    return patches


def uq_figure(ds: xr.Dataset, path: str | Path, title: str | None = None) -> Path:
    """The figure of what ``ds`` (as ``brakevib uq`` writes it) holds, a panel each: a
    map's probability and its interval's width, else the histogram of the samples'
    critical value (else of their largest real part); and the Sobol indices (``S1``) or the
    Morris screening (``mu_star``) where it has them."""
    plt = _pyplot()
    from .run import save_figure

    is_map = "probability" in ds and ds["probability"].ndim == 2
    sensitivity = "S1" in ds or "mu_star" in ds
    panels = (2 if is_map else 1) + int(sensitivity)
    fig, axes = plt.subplots(1, panels, figsize=(max(8.0, 5.5 * panels), 4.4), layout="constrained", squeeze=False)
    axes = list(axes[0])
    if is_map:
        mesh = draw_probability_map(axes[0], ds)
        fig.colorbar(mesh, ax=axes[0], label=_label(ds["probability"], "probability"))
        axes[0].set_title(f"probability of instability ({ds.attrs.get('samples', '?')} samples a point)")
        draw_interval_width(axes[1], ds, fig)
    else:
        draw_histogram(axes[0], ds, "critical_value" if "critical_value" in ds else "growth_rate")
    if "S1" in ds:
        draw_sobol_indices(axes[-1], ds)
    elif "mu_star" in ds:
        draw_morris(axes[-1], ds)
    if title:
        fig.suptitle(title, fontsize="medium")
    return save_figure(fig, path)
