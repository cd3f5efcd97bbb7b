"""The bifurcation diagram engineers read: steady sliding (stable solid, unstable dashed,
from the stability analysis) and the branches of cycles (stable solid, unstable dashed,
from their Floquet multipliers; smooth cycles blue, stick-slip cycles cyan) against the
parameter, drawn over the brute-force
samples of an orbit diagram (which only ever show attracting motions)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .run import save_figure


def _runs(stable: np.ndarray) -> list[slice]:
    """Slices of consecutive points with the same verdict, each overlapping the next by
    one point so that the drawn line is unbroken."""
    edges = [0] + [i for i in range(1, stable.size) if stable[i] != stable[i - 1]] + [stable.size]
    return [slice(a, min(b + 1, stable.size)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def _line(ax, x, y, stable, color, label):
    for part in _runs(stable):
        ax.plot(x[part], y[part], "-" if stable[part.start] else "--", color=color, lw=1.6)
    ax.plot([], [], "-", color=color, lw=1.6, label=f"{label}, stable")
    ax.plot([], [], "--", color=color, lw=1.6, label=f"{label}, unstable")


def draw_branch(ax, branch: xr.Dataset, steady: xr.Dataset | None = None) -> None:
    """The cycles' maximum and minimum of the response coordinate and the steady value
    against the parameter; special points marked."""
    name = branch.attrs["parameter"]
    x = branch[name].values
    stable = branch["stable"].values.astype(bool)
    kinds = np.array([str(k) for k in branch["kind"].values]) if "kind" in branch else np.full(x.size, "smooth")
    for kind, color, label in (("smooth", "tab:blue", "cycle (max, min)"),
                               ("stick-slip", "tab:cyan", "stick-slip cycle (max, min)")):  # fmt: skip
        pick = np.flatnonzero(kinds == kind)
        if not pick.size:
            continue
        if kind == "stick-slip" and pick[0] > 0:  # joined to the grazing cycle it starts from
            pick = np.concatenate([[pick[0] - 1], pick])
        xs, st = x[pick], stable[pick]
        if kind == "stick-slip" and pick.size > 1:
            st = st.copy()
            st[0] = st[1]
        _line(ax, xs, branch["maximum"].values[pick], st, color, label)
        for part in _runs(st):
            ax.plot(xs[part], branch["minimum"].values[pick][part], "-" if st[part.start] else "--", color=color,
                    lw=1.6)  # fmt: skip
    if steady is not None:
        _line(ax, steady["steady_value"].values, steady["steady_response"].values,
              steady["steady_stable"].values.astype(bool), "k", "steady sliding")  # fmt: skip
    markers = {"hopf": ("o", "tab:red"), "fold": ("s", "tab:green"), "period-doubling": ("D", "tab:purple"),
               "torus": ("^", "tab:orange"), "grazing": ("v", "tab:brown")}  # fmt: skip
    types = [str(t) for t in branch["special_type"].values]
    for kind, (marker, color) in markers.items():
        pick = [i for i, t in enumerate(types) if t == kind]
        if not pick:
            continue
        values = branch["special_value"].values[pick]
        # drawn at the cycle's top: steady value plus the amplitude (zero at a Hopf point)
        centre = (np.interp(values, steady["steady_value"].values, steady["steady_response"].values)
                  if steady is not None else np.zeros(values.size))  # fmt: skip
        ax.plot(values, centre + np.nan_to_num(branch["special_amplitude"].values[pick]), marker, color=color, ms=7,
                mfc="none", mew=1.6, label=kind, ls="")  # fmt: skip


def branch_figure(branch: xr.Dataset, path: str | Path, *, steady: xr.Dataset | None = None,
                  samples: xr.Dataset | None = None, title: str | None = None) -> Path:  # fmt: skip
    """Write the diagram: the orbit diagram's samples (grey, up and down sweeps), steady
    sliding and the branch, with the parameter and response in their units."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 5.0), constrained_layout=True)
    if samples is not None:
        name = samples.attrs["parameter"]
        parts = [samples] if "direction" not in samples.dims else [samples.sel(direction=d)
                                                                   for d in samples["direction"].values]  # fmt: skip
        for part, color, label in zip(parts, ("0.55", "tab:pink"), ("simulation, sweep up", "simulation, sweep down")):
            s = part["samples"].values
            xx = np.broadcast_to(part[name].values[:, None], s.shape)
            ax.plot(xx.ravel(), s.ravel(), ".", color=color, ms=2.5, alpha=0.7,
                    label=label if len(parts) > 1 else "simulation (maxima, after the transient)")  # fmt: skip
    draw_branch(ax, branch, steady)
    name = branch.attrs["parameter"]
    unit = branch[name].attrs.get("units", "")
    coord = branch.attrs["coordinate"]
    runit = branch["maximum"].attrs.get("units", "")
    ax.set(xlabel=name + (f" [{unit}]" if unit else ""), ylabel=coord + (f" [{runit}]" if runit else ""),
           title=title or f"{branch.attrs['system']}: cycles and steady sliding against {name}")  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return save_figure(fig, path)
