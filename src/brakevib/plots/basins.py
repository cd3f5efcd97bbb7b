"""The figures of basins of attraction: (a) the basin fractions stacked against the swept
parameter, each matched attractor in its colour with its Wilson interval as a whisker,
over the branches from continuation on a second axis (steady sliding and the cycles'
amplitude, stable solid, unstable dashed; the Hopf point and the folds as vertical
lines) and, where computed, the critical disturbance below; (b) 2-D basin images (a
grid of initial states over two states) coloured by attractor, with the unstable cycle
projected onto the two states.

They take the Dataset of :func:`brakevib.basins.run.basins` (and the Datasets of
:mod:`brakevib.basins.branches`) and never recompute anything.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

UNDETERMINED = "undetermined"
_GREY = "0.78"


def colours(ds: xr.Dataset) -> dict[int, object]:
    """A colour per attractor id of ``ds`` (the same in every figure of one run): tab10 in
    the order of the ids (tab20 beyond ten), grey for the ``undetermined`` members."""
    import matplotlib

    kinds = [str(k) for k in ds["attractor_kind"].values]
    many = sum(k != UNDETERMINED for k in kinds) > 10
    cycle = matplotlib.colormaps["tab20" if many else "tab10"].colors
    out, k = {}, 0
    for i, kind in zip(ds["attractor"].values, kinds):
        if kind == UNDETERMINED:
            out[int(i)] = _GREY
        else:
            out[int(i)] = cycle[k % len(cycle)]
            k += 1
    return out


def attractor_label(ds: xr.Dataset, index: int) -> str:
    """``"2: stick-slip, T = 0.0071 s"``: the id, the kind and (a cycle) its median period."""
    kind = str(ds["attractor_kind"].values[index])
    label = f"{int(ds['attractor'].values[index])}: {kind}"
    if "attractor_period" in ds:
        periods = np.asarray(ds["attractor_period"].values[:, index], dtype=float)
        periods = periods[np.isfinite(periods)]
        if periods.size:
            unit = ds["attractor_period"].attrs.get("units", "")
            label += f", T = {np.median(periods):.3g}" + (f" {unit}" if unit else "")
    return label


def _axis_label(var: xr.DataArray, fallback: str) -> str:
    name = var.attrs.get("name") or var.attrs.get("long_name") or fallback
    unit = var.attrs.get("units", "")
    return f"{name} [{unit}]" if unit else str(name)


def draw_fractions(ax, ds: xr.Dataset) -> None:
    """The basin fractions stacked against ``value`` (each value's held over its cell, half
    way to its neighbours; bars for a single value), each
    attractor's Wilson interval as a whisker on the top of its band (none on a band whose
    top is 1: that edge does not move with its fraction)."""
    x = np.asarray(ds["value"].values, dtype=float)
    single = x.size == 1 and not np.isfinite(x[0])  # one parameter point, no swept value
    if single:
        x = np.zeros(1)
    fractions = np.nan_to_num(np.asarray(ds["fraction"].values, dtype=float))  # (value, attractor)
    low = np.asarray(ds["ci_low"].values, dtype=float)
    high = np.asarray(ds["ci_high"].values, dtype=float)
    colour = colours(ds)
    ids = [int(i) for i in ds["attractor"].values]
    bottom = np.zeros(x.size)
    width = 0.8 * (np.min(np.diff(x)) if x.size > 1 else 1.0)
    # each value's fractions held over its cell (half-way to its neighbours), not interpolated
    edges = np.concatenate([[x[0]], 0.5 * (x[1:] + x[:-1]), [x[-1]]]) if x.size > 1 else x
    cells = np.repeat(edges, 2)[1:-1]
    labelled_undetermined = False
    for k, i in enumerate(ids):
        f = fractions[:, k]
        if not np.any(f > 0):
            continue
        top = bottom + f
        label = attractor_label(ds, k)
        if str(ds["attractor_kind"].values[k]) == UNDETERMINED:  # one grey, one legend entry
            label, labelled_undetermined = (None if labelled_undetermined else UNDETERMINED), True
        if x.size > 1:
            ax.fill_between(cells, np.repeat(bottom, 2), np.repeat(top, 2), color=colour[i], alpha=0.75, lw=0,
                            label=label)  # fmt: skip
        else:
            ax.bar(x, f, width, bottom=bottom, color=colour[i], alpha=0.75, label=label)
        # a band topping at 1 stays there whatever its own fraction: no whisker for it
        present = np.isfinite(low[:, k]) & (f > 0) & (top < 1.0 - 1e-12)
        if np.any(present):
            ax.errorbar(x[present], top[present],
                        yerr=np.vstack([f[present] - low[present, k], high[present, k] - f[present]]),
                        fmt="none", ecolor="k", elinewidth=0.8, capsize=2, alpha=0.8)  # fmt: skip
        bottom = top
    ax.set(ylim=(0.0, 1.0), xlabel=_axis_label(ds["value"], "value"), ylabel="basin fraction")
    if single:
        ax.set(xticks=[], xlabel="")
    if x.size > 1:  # half a spacing beyond the ends, so that their whiskers show
        ax.set_xlim(x[0] - 0.5 * (x[1] - x[0]), x[-1] + 0.5 * (x[-1] - x[-2]))


def draw_branches(ax, branches: xr.Dataset, ds: xr.Dataset | None = None) -> None:
    """On ``ax`` (a second axis, the amplitude of the coordinate): steady sliding (zero
    amplitude; stable solid, unstable dashed), the cycles' amplitude along the branch
    (smooth cycles blue, stick-slip cycles cyan; stable solid, unstable dashed), the
    Hopf point and the folds (the non-smooth one at grazing included) as vertical lines,
    and, given the basins ``ds``, each attractor's amplitude as dots in its colour."""
    from .periodic import _line, _runs

    steady = branches["steady_value"].values
    _line(ax, steady, np.zeros(steady.size), branches["steady_stable"].values.astype(bool), "k", "steady sliding")
    name = branches.attrs["parameter"]
    if "amplitude" in branches and branches.sizes.get("point", 0):
        x = branches[name].values
        amplitude = branches["amplitude"].values
        stable = branches["stable"].values.astype(bool)
        kinds = np.array([str(k) for k in branches["kind"].values])
        for kind, colour, label in (("smooth", "tab:blue", "cycle"), ("stick-slip", "tab:cyan", "stick-slip cycle")):
            pick = np.flatnonzero(kinds == kind)
            if not pick.size:
                continue
            if kind == "stick-slip" and pick[0] > 0:  # joined to the grazing cycle it starts from
                pick = np.concatenate([[pick[0] - 1], pick])
            st = stable[pick].copy()
            if kind == "stick-slip" and st.size > 1:
                st[0] = st[1]
            for part in _runs(st):
                ax.plot(x[pick][part], amplitude[pick][part], "-" if st[part.start] else "--", color=colour, lw=1.6)
            ax.plot([], [], "-", color=colour, lw=1.6, label=f"{label}, stable")
            ax.plot([], [], "--", color=colour, lw=1.6, label=f"{label}, unstable")
    for kind, colour, style in (("hopf", "tab:red", "-."), ("fold", "tab:green", ":")):
        values = _special(branches, kind)
        for k, value in enumerate(values):
            ax.axvline(value, color=colour, ls=style, lw=1.4, label=f"{kind} {value:.6g}" if k == 0 else None)
    if ds is not None and "attractor_amplitude" in ds:
        colour = colours(ds)
        x = ds["value"].values
        for k, i in enumerate(ds["attractor"].values):
            if str(ds["attractor_kind"].values[k]) == UNDETERMINED:
                continue
            ax.plot(x, ds["attractor_amplitude"].values[:, k], "o", ms=3.5, mfc="none", color=colour[int(i)])
    coordinate = branches.attrs.get("coordinate", "")
    unit = branches["amplitude"].attrs.get("units", "") if "amplitude" in branches else ""
    ax.set_ylabel(f"amplitude of {coordinate}" + (f" [{unit}]" if unit else ""))
    ax.set_ylim(bottom=0.0)


def _special(branches: xr.Dataset, kind: str) -> list[float]:
    """The values of the special points of ``kind`` (``hopf``: the onset of the range,
    else the branch's special points), without repeats."""
    values = []
    if kind == "hopf" and np.isfinite(branches.attrs.get("hopf_value", np.nan)):
        values.append(float(branches.attrs["hopf_value"]))
    if "special_type" in branches:
        for t, v in zip(branches["special_type"].values, branches["special_value"].values):
            if str(t) == kind and not any(np.isclose(v, u, rtol=1e-9, atol=0) for u in values):
                values.append(float(v))
    return values


def draw_critical(ax, ds: xr.Dataset) -> None:
    """The critical disturbance (the smallest that leaves steady sliding's basin) against
    ``value``; undefined values (nothing left the basin) as gaps."""
    var = ds["critical_disturbance"]
    ax.plot(ds["value"].values, var.values, "o-", color="tab:purple", ms=3.5, lw=1.2, label="critical disturbance")
    ax.set(xlabel=_axis_label(ds["value"], "value"), ylabel=_axis_label(var, "critical disturbance"))
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)


def fractions_figure(ds: xr.Dataset, path: str | Path, *, branches: xr.Dataset | None = None,
                     title: str | None = None) -> Path:  # fmt: skip
    """Write figure (a): the stacked basin fractions against the parameter, the branches
    on a second axis (``branches``: a :func:`brakevib.basins.branches.branches` Dataset),
    and the critical disturbance in a panel below where ``ds`` has it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .run import save_figure

    critical = "critical_disturbance" in ds and np.isfinite(ds["critical_disturbance"].values).any()
    rows = 2 if critical else 1
    fig, axes = plt.subplots(rows, 1, figsize=(8.5, 5.0 + 2.2 * (rows - 1)), sharex=True, squeeze=False,
                             layout="constrained", height_ratios=[3, 1.3][:rows])  # fmt: skip
    ax = axes[0, 0]
    draw_fractions(ax, ds)
    handles, labels = ax.get_legend_handles_labels()
    if branches is not None:
        twin = ax.twinx()
        draw_branches(twin, branches, ds)
        twin.set_xlim(ax.get_xlim())  # the branches may run past the sweep
        more, names = twin.get_legend_handles_labels()
        handles, labels = handles + more, labels + names
    fig.legend(handles, labels, fontsize=7, loc="outside right upper")
    if critical:
        draw_critical(axes[1, 0], ds)
        ax.set_xlabel("")
    name = ds["value"].attrs.get("name", "")
    ax.set_title(title or f"{ds.attrs.get('system', '')}: basins of attraction" + (f" against {name}" if name else ""))
    return save_figure(fig, path)


def image_states(ds: xr.Dataset) -> tuple[str, str]:
    """The two states of a basin image (the Dataset's ``image_states`` attribute, else the
    two states whose initial values vary)."""
    names = ds.attrs.get("image_states")
    if names is not None and len(names) == 2:
        return str(names[0]), str(names[1])
    z = np.asarray(ds["initial_state"].values)
    varying = [s for k, s in enumerate(ds["state"].values) if np.ptp(z[..., k]) > 0]
    if len(varying) != 2:
        raise ValueError(f"a basin image needs initial states over exactly two states; these vary over {varying}")
    return str(varying[0]), str(varying[1])


def image_of(ds: xr.Dataset, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, labels): the grid of initial values of the two image states at value
    ``index`` and the attractor id each reached (labels[j, i] at y[j], x[i]), from the
    initial states themselves, whatever order the samples are in."""
    s1, s2 = image_states(ds)
    states = [str(s) for s in ds["state"].values]
    z = np.asarray(ds["initial_state"].values[index])
    a, b = z[:, states.index(s1)], z[:, states.index(s2)]
    x, ix = np.unique(a, return_inverse=True)
    y, iy = np.unique(b, return_inverse=True)
    labels = np.full((y.size, x.size), -1, dtype=int)
    labels[iy, ix] = np.asarray(ds["label"].values[index], dtype=int)
    return x, y, labels


def draw_image(ax, ds: xr.Dataset, index: int, cycles: xr.Dataset | None = None) -> None:
    """The basin image at value ``index``: each initial state coloured by the attractor it
    reached, the unstable cycle at that value (``cycles``:
    :func:`brakevib.basins.branches.projected_cycles`, matched by value) drawn over it."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    x, y, labels = image_of(ds, index)
    colour = colours(ds)
    ids = sorted(colour)
    cmap = ListedColormap(["white"] + [colour[i] for i in ids])
    code = {i: k + 1 for k, i in enumerate(ids)}
    image = np.vectorize(lambda v: code.get(int(v), 0))(labels)
    norm = BoundaryNorm(np.arange(len(ids) + 2) - 0.5, cmap.N)
    ax.pcolormesh(x, y, image, cmap=cmap, norm=norm, shading="nearest")
    s1, s2 = image_states(ds)
    value = float(ds["value"].values[index])
    if cycles is not None and f"cycle_{s1}" in cycles:
        at = _same_value(cycles["value"].values, value)
        if at is not None and np.isfinite(cycles[f"cycle_{s1}"].values[at]).any():
            ax.plot(cycles[f"cycle_{s1}"].values[at], cycles[f"cycle_{s2}"].values[at], "k--", lw=1.6,
                    label="unstable cycle")  # fmt: skip
    units = dict(zip([str(s) for s in ds["state"].values], ds.attrs.get("state_units", ())))

    def bounds(v):  # the image's cells reach half a spacing beyond the centres
        half = 0.5 * (v[1] - v[0]) if v.size > 1 else 0.5
        return v[0] - half, v[-1] + half

    ax.set(xlabel=s1 + (f" [{units[s1]}]" if units.get(s1) else ""),
           ylabel=s2 + (f" [{units[s2]}]" if units.get(s2) else ""), xlim=bounds(x), ylim=bounds(y))  # fmt: skip
    name, unit = ds["value"].attrs.get("name", ""), ds["value"].attrs.get("units", "")
    if name:
        ax.set_title(f"{name} = {float(ds['value'].values[index]):.6g}" + (f" {unit}" if unit else ""), fontsize=9)


MAX_PANELS = 12
"""The most basin images one figure shows (evenly spread over the values)."""


def shown(n: int) -> np.ndarray:
    """The indices of the values whose images a figure of ``n`` values shows."""
    return np.unique(np.linspace(0, n - 1, min(n, MAX_PANELS)).round().astype(int))


def _same_value(values: np.ndarray, value: float) -> int | None:
    """The index of ``value`` among ``values`` (NaN matches NaN: a single point)."""
    for k, v in enumerate(np.asarray(values, dtype=float)):
        if (np.isnan(v) and np.isnan(value)) or np.isclose(v, value, rtol=1e-12, atol=0.0):
            return k
    return None


def image_figure(ds: xr.Dataset, path: str | Path, *, cycles: xr.Dataset | None = None,
                 title: str | None = None) -> Path:  # fmt: skip
    """Write figure (b): the basin image at each value (at most :data:`MAX_PANELS`, evenly
    spread: :func:`shown`), one legend of the attractors."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    from .run import save_figure

    indices = shown(ds.sizes["value"])
    columns = min(4, indices.size)
    rows = -(-indices.size // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.6 * columns + 1.8, 3.3 * rows), squeeze=False,
                             layout="constrained")  # fmt: skip
    for ax, index in zip(axes.ravel(), indices):
        draw_image(ax, ds, int(index), cycles)
    for ax in axes.ravel()[indices.size:]:
        ax.set_visible(False)
    colour = colours(ds)
    handles = [Patch(color=colour[int(i)], label=attractor_label(ds, k)) for k, i in enumerate(ds["attractor"].values)]
    handles += axes[0, 0].get_legend_handles_labels()[0]
    fig.legend(handles=handles, fontsize=7, loc="outside right center")
    fig.suptitle(title or f"{ds.attrs.get('system', '')}: basins of attraction".strip(": "))
    return save_figure(fig, path)
