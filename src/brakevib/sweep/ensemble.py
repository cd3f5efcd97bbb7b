"""Plain ensemble sweeps of the disc brake over one or two parameters.

A swept variable is named as elsewhere in the package: ``pressure`` [N], ``speed``
[km/h], ``pad_stiffness`` (k1 = k3) and ``disc_stiffness`` (k2x = k2y) [N/m], or any
symbol of the model (SI). :func:`brake_sweep` builds the :class:`~.executor.EnsembleSpec`
of the grid (the product of the values, the last variable fastest) and
:func:`sweep_dataset` turns results into an ``xarray.Dataset`` on that grid, with the
coordinates in user units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import xarray as xr

from .._version import __version__
from ..errors import ParameterError
from ..model.brake import BRAKE, PHYSICAL_NAMES, STATE_NAMES, STATE_UNITS, pack
from ..model.friction import FrictionLaw
from ..model.parameters import BrakeParameters, unit_of
from ..simulation import initial_state
from ..units import KMH, parse_grid, reader, split_vary
from ..ensemble.executor import EnsembleSpec
from ..ensemble.run import EnsembleResult, Reducer


@dataclass(frozen=True)
class Variable:
    """A swept quantity: the model ``fields`` it sets together, its user ``unit`` and the
    factor ``to_si`` from that unit to SI."""

    name: str
    fields: tuple[str, ...]
    unit: str
    to_si: float
    long_name: str


VARIABLES = {
    "pressure": Variable("pressure", ("pressure",), "N", 1.0, "brake force p"),
    "speed": Variable("speed", ("speed",), "km/h", KMH, "braking speed v"),
    "pad_stiffness": Variable("pad_stiffness", ("k1", "k3"), "N/m", 1.0, "pad support stiffness k1 = k3"),
    "disc_stiffness": Variable("disc_stiffness", ("k2x", "k2y"), "N/m", 1.0, "disc support stiffness k2x = k2y"),
}


def variable(name: str) -> Variable:
    """The swept variable ``name``: one of :data:`VARIABLES` or a model symbol (SI)."""
    if name in VARIABLES:
        return VARIABLES[name]
    if name in PHYSICAL_NAMES:
        return Variable(name, (name,), unit_of(name).replace("*", " "), 1.0, name)
    known = ", ".join(list(VARIABLES) + [n for n in PHYSICAL_NAMES if n not in VARIABLES])
    raise ParameterError(f"cannot vary {name!r}; known: {known}")


def parse_vary(text: str) -> tuple[Variable, np.ndarray]:
    """``"pressure=1000:6000:11"`` (start:stop:count, ends included) or
    ``"speed=10,40,100"``, in the variable's user unit (or with a unit: ``4kN:6kN:3``)."""
    name, values = split_vary(text)
    var = variable(name)
    return var, parse_grid(values, f"--vary {name}", reader(name, var.unit))


def brake_sweep(
    params: BrakeParameters,
    varies: list[tuple[Variable, np.ndarray]],
    *,
    duration: float,
    dt: float,
    transient: float = 0.0,
    friction: FrictionLaw | None = None,
    formulation: str = "consistent",
    initial: str = "rest",
    perturbation: Mapping[str, float] | None = None,
    samples: str = "maxima",
    coordinate: str = "x2",
    capacity: int = 64,
    lyapunov_every: int = 0,
) -> tuple[EnsembleSpec, dict[str, np.ndarray]]:
    """The ensemble of a brake sweep and its grid ``{variable: values in user units}``.

    Every grid point starts from ``initial`` (``rest`` or ``steady`` sliding of its own
    parameters, plus ``perturbation``) and runs ``duration`` s (transient included) with
    RK4 steps of ``dt``; samples of ``coordinate`` (``maxima``, ``poincare`` crossings of
    zero upwards, or ``none``) are kept after ``transient``, and the range of every state
    over the two halves of the record.
    """
    if not 1 <= len(varies) <= 2:
        raise ParameterError("an ensemble sweep varies one or two parameters (--vary NAME=...)")
    names = [v.name for v, _ in varies]
    if len(set(names)) != len(names):
        raise ParameterError(f"--vary {names[0]} given twice")
    friction = friction or FrictionLaw()
    if coordinate not in STATE_NAMES:
        raise ParameterError(f"unknown coordinate {coordinate!r}; states: {', '.join(STATE_NAMES)}")
    n_steps = int(round(duration / dt))
    n_transient = int(round(transient / dt))
    if n_steps < 2 or n_transient >= n_steps:
        raise ParameterError(f"duration {duration:g} s must exceed the transient {transient:g} s by a step or more")
    grids = [values for _, values in varies]
    points = np.stack(np.meshgrid(*grids, indexing="ij"), axis=-1).reshape(-1, len(varies))
    P = np.empty((points.shape[0], len(BRAKE.parameter_names)))
    Z0 = np.empty((points.shape[0], BRAKE.dimension))
    for i, point in enumerate(points):
        changes = {f: float(value) * var.to_si for (var, _), value in zip(varies, point) for f in var.fields}
        p_i = params.with_(**changes)
        P[i] = pack(p_i, friction, formulation)
        Z0[i] = initial_state(p_i, initial, perturbation, friction)
    index = STATE_NAMES.index
    plane = None
    if samples == "poincare":
        plane = tuple(1.0 if n == "d" + coordinate else 0.0 for n in STATE_NAMES)
    reducer = Reducer(
        samples=samples,
        coordinate=index(coordinate),
        capacity=capacity if samples != "none" else 0,
        transient=n_transient,
        plane=plane,
        direction=-1 if samples == "poincare" else 1,
        observables=tuple(tuple(1.0 if k == i else 0.0 for k in range(BRAKE.dimension)) for i in range(BRAKE.dimension)),
        lyapunov_every=lyapunov_every,
        lyapunov_blocks=4 if lyapunov_every else 1,
    )
    spec = EnsembleSpec("brake", P, Z0, dt, n_steps, reducer)
    return spec, {var.name: values for var, values in varies}


def sweep_dataset(result: EnsembleResult, grid: Mapping[str, np.ndarray], attrs: Mapping | None = None) -> xr.Dataset:
    """Results of a brake sweep on its grid: dims = the swept variables (user units)."""
    names = list(grid)
    shape = tuple(len(grid[n]) for n in names)
    coords = {}
    for n in names:
        var = variable(n)
        coords[n] = xr.Variable(n, np.asarray(grid[n]), {"units": var.unit, "long_name": var.long_name})
    coords["state"] = xr.Variable("state", list(STATE_NAMES))

    def grid_of(a: np.ndarray) -> np.ndarray:
        return a.reshape(shape + a.shape[1:])

    ranges = grid_of(result.ranges)  # (..., observable=state, 4)
    lo = np.minimum(ranges[..., 0], ranges[..., 2])
    hi = np.maximum(ranges[..., 1], ranges[..., 3])
    data = {
        "final_state": (names + ["state"], grid_of(result.final_state), {"long_name": "state at the end"}),
        "amplitude": (names + ["state"], 0.5 * (hi - lo),
                      {"long_name": "half the range of each state after the transient", "units": "SI"}),
        "late_amplitude": (names + ["state"], 0.5 * (ranges[..., 3] - ranges[..., 2]),
                           {"long_name": "half the range over the second half of the record", "units": "SI"}),
        "sample_count": (names, grid_of(result.sample_count), {"long_name": "samples found after the transient"}),
        "samples": (names + ["sample"], grid_of(result.samples), {"long_name": "sampled values (NaN: none)"}),
        "sample_times": (names + ["sample"], grid_of(result.sample_times), {"units": "s"}),
        "diverged_at_step": (names, grid_of(result.status), {"long_name": "step at which the run left the box, -1: never"}),
    }  # fmt: skip
    if np.isfinite(result.largest_lyapunov).any():
        data["largest_lyapunov"] = (names, grid_of(result.largest_lyapunov), {"units": "1/s"})
        data["lyapunov_error"] = (names, grid_of(result.lyapunov_error), {"units": "1/s"})
    meta = {"brakevib_version": __version__, "system": "brake", "state_units": list(STATE_UNITS)}
    meta.update(attrs or {})
    return xr.Dataset(data, coords=coords, attrs={k: v for k, v in meta.items() if not isinstance(v, dict)})


def summary(ds: xr.Dataset) -> dict:
    """A small JSON-friendly summary of a sweep Dataset."""
    names = [d for d in ds["sample_count"].dims]
    amp = ds["amplitude"].sel(state="x2")
    return {
        "dims": {n: int(ds.sizes[n]) for n in names},
        "diverged": int((ds["diverged_at_step"] >= 0).sum()),
        "max_x2_amplitude_m": float(np.nanmax(amp.values)) if amp.size else math.nan,
        "min_x2_amplitude_m": float(np.nanmin(amp.values)) if amp.size else math.nan,
    }


def open_sweep(path) -> xr.Dataset:
    """The Dataset of a finished (or partly finished) brake sweep store on its grid; the
    points of chunks not yet done are NaN (``diverged_at_step`` -1, ``sample_count`` 0)."""
    from ..ensemble.store import SweepStore

    store = SweepStore.open(path)
    grid = {name: np.asarray(store.group[f"grid_{name}"][...]) for name in store.attrs["grid"]}
    attrs = {k: store.attrs[k] for k in ("brakevib_version", "created", "dt", "n_steps", "chunk_size", "n_chunks")}
    attrs["complete"] = int(store.complete)
    return sweep_dataset(store.result(), grid, attrs)
