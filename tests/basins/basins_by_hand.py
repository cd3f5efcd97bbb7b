"""A basins Dataset of the schema of :func:`brakevib.basins.run.basins`, built by hand from
the subcritical Hopf normal form's closed form (the origin's basin: the disc inside the
unstable cycle r_u^2 = (1 - sqrt(1 + 4 mu)) / 2), for tests of what reads such a
Dataset (figures, store) without integrating anything."""

from __future__ import annotations

import numpy as np
import xarray as xr

KINDS = ("steady", "periodic", "stick-slip", "quasiperiodic", "chaotic", "divergent", "undetermined")


def unstable_radius(mu):
    return np.sqrt((1 - np.sqrt(1 + 4 * np.asarray(mu))) / 2)


def hopf_basins(mus=(-0.2, -0.15, -0.1, -0.05), grid: int = 0, half: float = 1.0, samples: int = 64,
                seed: int = 0) -> xr.Dataset:  # fmt: skip
    """Initial states uniform in [-half, half]^2 (or a grid x grid image), the origin's
    members those inside the unstable cycle, the others on the large stable cycle
    (r_s^2 = (1 + sqrt(1 + 4 mu)) / 2, period 2 pi)."""
    mus = np.asarray(mus, float)
    rng = np.random.default_rng(seed)
    if grid:
        axis = np.linspace(-half, half, grid)
        xx, yy = np.meshgrid(axis, axis)  # the first state fastest
        z = np.stack([xx.ravel(), yy.ravel()], axis=1)
        z = np.broadcast_to(z, (mus.size,) + z.shape).copy()
    else:
        z = rng.uniform(-half, half, (mus.size, samples, 2))
    n = z.shape[1]
    inside = np.hypot(z[..., 0], z[..., 1]) < unstable_radius(mus)[:, None]
    label = np.where(inside, 0, 1)
    kind = np.where(inside, KINDS.index("steady"), KINDS.index("periodic")).astype(np.int8)
    big = np.sqrt((1 + np.sqrt(1 + 4 * mus)) / 2)
    count = np.stack([inside.sum(1), (~inside).sum(1)], axis=1)
    fraction = count / n
    spread = 1.96 * np.sqrt(fraction * (1 - fraction) / n) + 1 / n
    ds = xr.Dataset(
        {
            "kind": (("value", "sample"), kind, {"kinds": list(KINDS)}),
            "label": (("value", "sample"), label),
            "period": (("value", "sample"), np.where(inside, np.nan, 2 * np.pi), {"units": ""}),
            "amplitude": (("value", "sample"), np.where(inside, 0.0, big[:, None]), {"units": ""}),
            "initial_state": (("value", "sample", "state"), z),
            "final_state": (("value", "sample", "state"), np.zeros_like(z)),
            "fraction": (("value", "attractor"), fraction),
            "ci_low": (("value", "attractor"), np.clip(fraction - spread, 0, 1)),
            "ci_high": (("value", "attractor"), np.clip(fraction + spread, 0, 1)),
            "count": (("value", "attractor"), count),
            "attractor_kind": ("attractor", np.array(["steady", "periodic"], dtype=object)),
            "attractor_period": (("value", "attractor"), np.stack([np.full(mus.size, np.nan),
                                                                   np.full(mus.size, 2 * np.pi)], axis=1),
                                 {"units": ""}),  # fmt: skip
            "attractor_amplitude": (("value", "attractor"), np.stack([np.zeros(mus.size), big], axis=1),
                                    {"units": ""}),  # fmt: skip
        },
        coords={"value": ("value", mus, {"name": "mu", "units": "", "long_name": "bifurcation parameter mu"}),
                "sample": np.arange(n), "state": ["x", "y"], "attractor": [0, 1]},  # fmt: skip
        attrs={"system": "hopf", "grid": grid, "image_states": ["x", "y"] if grid else []},
    )
    return ds


def hopf_branches(low: float = -0.3, high: float = 0.05, points: int = 40) -> xr.Dataset:
    """The branches of the subcritical Hopf normal form in closed form, laid out as
    :func:`brakevib.basins.branches.branches` gives them: the unstable cycles r_u from the
    Hopf point mu = 0 down to the fold mu = -1/4 (r^2 = 1/2), the stable ones r_s back up
    to ``high``; steady sliding (the origin) stable below mu = 0."""
    s = np.linspace(-1, 1, points)  # r^2 - 1/2 along the branch, unstable first
    r2 = 0.5 + 0.5 * s
    mu = r2 * r2 - r2  # the cycles' mu + r^2 - r^4 = 0
    keep = (mu >= low) & (mu <= high)
    r2, mu = r2[keep], mu[keep]
    r = np.sqrt(r2)
    stable = (r2 > 0.5).astype(np.int8)
    steady = np.linspace(low, high, 21)
    return xr.Dataset(
        {"period": ("point", np.full(mu.size, 2 * np.pi)), "amplitude": ("point", r, {"units": ""}),
         "maximum": ("point", r), "minimum": ("point", -r), "stable": ("point", stable),
         "kind": ("point", np.array(["smooth"] * mu.size, dtype=object)),
         "cycle_state": (("point", "state"), np.stack([r, np.zeros_like(r)], axis=1)),
         "special_type": ("special", np.array(["hopf", "fold"], dtype=object)),
         "special_value": ("special", [0.0, -0.25]), "special_amplitude": ("special", [0.0, np.sqrt(0.5)]),
         "steady_response": ("steady_point", np.zeros(steady.size)),
         "steady_max_real": ("steady_point", steady), "steady_stable": ("steady_point", (steady < 0).astype(np.int8))},
        coords={"mu": ("point", mu), "state": ["x", "y"], "steady_value": ("steady_point", steady)},
        attrs={"system": "hopf", "parameter": "mu", "coordinate": "x", "hopf_value": 0.0, "hopf_nature": "subcritical"},
    )  # fmt: skip
