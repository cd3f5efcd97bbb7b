"""Plain ensemble sweeps of any system over one or two of its quantities.

A swept quantity is one of the system's :class:`~brakevib.model.quantity.Quantity` (its
:meth:`~brakevib.model.system.System.quantity`: for the brake ``pressure`` [N], ``speed``
[km/h], ``pad_stiffness`` (k1 = k3), or any symbol of the model, SI), its values in the
quantity's user unit. :func:`ensemble_sweep` builds the :class:`~.executor.EnsembleSpec`
of the grid (the product of the values, the last quantity fastest; the system's own
vectorised kernel where it has one, :attr:`~brakevib.model.system.System.fast_path`, else
the generic kernel on its ``rhs``) and :func:`sweep_dataset` turns results into an
``xarray.Dataset`` on that grid, with the coordinates in user units, times in the
system's time unit and exponents in its rate unit.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import xarray as xr

from .._version import __version__
from ..ensemble.executor import EnsembleSpec
from ..ensemble.run import EnsembleResult, Reducer
from ..errors import ParameterError
from ..model.contacts import integration_of
from ..model.friction import FrictionLaw
from ..model.quantity import Quantity
from ..model.system import System
from ..units import split_vary

INITIAL_STATES = ("default", "rest", "steady")
"""Starts of every grid point: the system's default initial state (its run settings),
``rest`` (the zero state) or ``steady`` (its steady state at the point's parameters)."""
RECORDS = ("maxima", "poincare", "none")


def parse_vary(system: System, text: str) -> tuple[Quantity, np.ndarray]:
    """``"pressure=1000:6000:11"`` (start:stop:count, ends included) or
    ``"speed=10,40,100"`` -> (the system's quantity, its values in the quantity's user
    unit; each may carry a unit: ``4kN:6kN:3``)."""
    name, values = split_vary(text)
    quantity = system.quantity(name)
    return quantity, quantity.parse_values(values, what=f"--vary {name}")


def start_state(system: System, p: np.ndarray, initial: str | None, perturbation: Mapping[str, float] | None = None,
                ) -> np.ndarray:  # fmt: skip
    """The start of a trajectory with parameters ``p``: ``initial`` of :data:`INITIAL_STATES`
    (None: ``default``), plus ``perturbation`` by state name."""
    initial = initial or "default"
    if initial == "default":
        z = np.array(system.settings.initial, dtype=float)
    elif initial == "rest":
        z = np.zeros(system.dimension)
    elif initial == "steady":
        z = np.array(system.steady_state(p), dtype=float)
    else:
        raise ParameterError(f"unknown initial state {initial!r}; known: {', '.join(INITIAL_STATES)}")
    for name, value in (perturbation or {}).items():
        if name not in system.state_names:
            raise ParameterError(f"cannot perturb {name!r}: states of {system.name} are {', '.join(system.state_names)}")
        z[system.state_names.index(name)] += float(value)
    return z


def ensemble_sweep(
    system: System,
    varies: list[tuple[Quantity, np.ndarray]],
    *,
    duration: float,
    dt: float,
    transient: float = 0.0,
    values: Mapping[str, float] | None = None,
    options: Mapping[str, object] | None = None,
    initial: str | None = None,
    perturbation: Mapping[str, float] | None = None,
    samples: str = "maxima",
    coordinate: str | None = None,
    capacity: int = 64,
    lyapunov_every: int = 0,
    switching: bool | None = None,
) -> tuple[EnsembleSpec, dict[str, np.ndarray]]:
    """The ensemble of a sweep of ``system`` and its grid ``{quantity: values in user units}``.

    Every grid point's parameter vector is :meth:`System.vector` of the base ``values``
    (SI, by quantity name) with the point's values, and the ``options`` its builder takes
    (``friction``, ``formulation``, ``preset``); it starts from ``initial``
    (:func:`start_state`) plus ``perturbation`` and runs ``duration`` (transient included,
    in the system's time unit) with RK4 steps of ``dt``. Samples of ``coordinate``
    (default: the system's sampled coordinate): ``maxima``, ``poincare`` (its velocity
    state ``d<coordinate>`` crossing zero downwards: the maxima on the section) or
    ``none``, kept after ``transient``, and the range of every state over the two halves
    of the record. ``switching``: the trajectories switch their contacts' modes (None:
    where the friction treatment, ``auto`` by default, does,
    :func:`~brakevib.model.contacts.integration_of`).
    """
    if not 1 <= len(varies) <= 2:
        raise ParameterError("an ensemble sweep varies one or two parameters (--vary NAME=...)")
    names = [q.name for q, _ in varies]
    if len(set(names)) != len(names):
        raise ParameterError(f"--vary {names[0]} given twice")
    if len(varies) == 2 and not (varies[0][0].tail or varies[1][0].tail) and \
            set(varies[0][0].fields) & set(varies[1][0].fields):  # fmt: skip
        raise ParameterError(f"cannot sweep {names[0]!r} against {names[1]!r}: they set the same parameter")
    if samples not in RECORDS:
        raise ParameterError(f"--record {samples!r}: expected {', '.join(RECORDS)}")
    coordinate = coordinate or system.settings.coordinate
    states = system.state_names
    if coordinate not in states:
        raise ParameterError(f"unknown coordinate {coordinate!r}; states of {system.name}: {', '.join(states)}")
    plane = None
    if samples == "poincare":
        if "d" + coordinate not in states:
            raise ParameterError(f"--record poincare samples {coordinate} where its velocity d{coordinate} falls "
                                 f"through zero; {system.name} has no state d{coordinate}")  # fmt: skip
        plane = tuple(1.0 if n == "d" + coordinate else 0.0 for n in states)
    unit = f" {system.time_unit}" if system.time_unit else ""
    for flag, value in (("--dt", dt), ("--duration", duration), ("--transient", transient)):
        if not (math.isfinite(value) and value >= 0):
            raise ParameterError(f"{flag} {value!r}{unit}: must be a finite time, not negative")
    if not dt > 0:
        raise ParameterError("--dt 0: must be a positive step")
    n_steps = int(round(duration / dt))
    n_transient = int(round(transient / dt))
    if n_steps < 2 or n_transient >= n_steps:
        raise ParameterError(f"duration {duration:g}{unit} must exceed the transient {transient:g}{unit} by a step "
                             "or more")  # fmt: skip
    grids = [v for _, v in varies]
    points = np.stack(np.meshgrid(*grids, indexing="ij"), axis=-1).reshape(-1, len(varies))
    Z0 = np.empty((points.shape[0], system.dimension))
    base = dict(values or {})
    rows = []  # a matrix model's vectors with entries set are longer than its default (their override record)
    for i, point in enumerate(points):
        here = {**base, **{q.name: q.to_si(float(v)) for (q, _), v in zip(varies, point)}}
        rows.append(system.vector(here, **dict(options or {})))
        Z0[i] = start_state(system, rows[-1], initial, perturbation)
    P = np.stack(rows)
    n = system.dimension
    reducer = Reducer(
        samples=samples,
        coordinate=states.index(coordinate),
        capacity=capacity if samples != "none" else 0,
        transient=n_transient,
        plane=plane,
        direction=-1 if samples == "poincare" else 1,
        observables=tuple(tuple(1.0 if k == i else 0.0 for k in range(n)) for i in range(n)),
        lyapunov_every=lyapunov_every,
        lyapunov_blocks=4 if lyapunov_every else 1,
    )
    if switching is None:
        law = dict(options or {}).get("friction")
        law = FrictionLaw.named(law) if isinstance(law, str) else law
        switching = integration_of(system, P[0], law).switching
    spec = EnsembleSpec(system.spec, P, Z0, dt, n_steps, reducer, switching=switching)
    return spec, {q.name: v for q, v in varies}


def sweep_dataset(system: System, result: EnsembleResult, grid: Mapping[str, np.ndarray],
                  attrs: Mapping | None = None, coordinate: str | None = None) -> xr.Dataset:  # fmt: skip
    """Results of a sweep of ``system`` on its grid: dims = the swept quantities (user
    units); ``coordinate`` is the sampled state (default the system's)."""
    names = list(grid)
    shape = tuple(len(grid[n]) for n in names)
    coords = {}
    for n in names:
        q = system.quantity(n)
        coords[n] = xr.Variable(n, np.asarray(grid[n]), {"units": q.display_unit, "long_name": q.long_name or n})
    coords["state"] = xr.Variable("state", list(system.state_names), {"units": list(system.state_units)})

    def grid_of(a: np.ndarray) -> np.ndarray:
        return a.reshape(shape + a.shape[1:])

    ranges = grid_of(result.ranges)  # (..., observable=state, 4)
    lo = np.minimum(ranges[..., 0], ranges[..., 2])
    hi = np.maximum(ranges[..., 1], ranges[..., 3])
    each = "the unit of each state (state_units)"
    data = {
        "final_state": (names + ["state"], grid_of(result.final_state),
                        {"long_name": "state at the end", "units": each}),
        "amplitude": (names + ["state"], 0.5 * (hi - lo),
                      {"long_name": "half the range of each state after the transient", "units": each}),
        "late_amplitude": (names + ["state"], 0.5 * (ranges[..., 3] - ranges[..., 2]),
                           {"long_name": "half the range over the second half of the record", "units": each}),
        "sample_count": (names, grid_of(result.sample_count), {"long_name": "samples found after the transient"}),
        "samples": (names + ["sample"], grid_of(result.samples), {"long_name": "sampled values (NaN: none)"}),
        "sample_times": (names + ["sample"], grid_of(result.sample_times), {"units": system.time_unit}),
        "diverged_at_step": (names, grid_of(result.status), {"long_name": "step at which the run left the box, -1: never"}),
    }  # fmt: skip
    coordinate = coordinate or system.settings.coordinate
    data["samples"][2]["units"] = system.state_unit(coordinate)
    if np.isfinite(result.largest_lyapunov).any():
        data["largest_lyapunov"] = (names, grid_of(result.largest_lyapunov), {"units": system.rate_unit})
        data["lyapunov_error"] = (names, grid_of(result.lyapunov_error), {"units": system.rate_unit})
    meta = {"brakevib_version": __version__, "system": system.spec, "state_units": list(system.state_units),
            "time_unit": system.time_unit, "rate_unit": system.rate_unit, "coordinate": coordinate}  # fmt: skip
    meta.update(attrs or {})
    return xr.Dataset(data, coords=coords, attrs={k: v for k, v in meta.items() if not isinstance(v, dict)})


def summary_keys(coordinate: str, unit: str) -> tuple[str, str]:
    """The summary's keys of the largest and the smallest half-range of ``coordinate``
    (``max_x2_amplitude_m``: the unit last, none for a dimensionless state)."""
    suffix = "_" + unit.replace("**", "").replace("/", "_per_").replace(" ", "_") if unit else ""
    return f"max_{coordinate}_amplitude{suffix}", f"min_{coordinate}_amplitude{suffix}"


def summary(ds: xr.Dataset) -> dict:
    """A small JSON-friendly summary of a sweep Dataset (its sampled coordinate's
    half-range, in that state's unit)."""
    names = [d for d in ds["sample_count"].dims]
    coordinate = ds.attrs["coordinate"]
    unit = dict(zip(ds["state"].values.tolist(), ds.attrs["state_units"])).get(coordinate, "")
    amp = ds["amplitude"].sel(state=coordinate)
    largest, smallest = summary_keys(coordinate, unit)
    out = {
        "dims": {n: int(ds.sizes[n]) for n in names},
        "diverged": int((ds["diverged_at_step"] >= 0).sum()),
        largest: float(np.nanmax(amp.values)) if amp.size else math.nan,
        smallest: float(np.nanmin(amp.values)) if amp.size else math.nan,
        "coordinate": coordinate,
        "time_unit": ds.attrs["time_unit"],
        "rate_unit": ds.attrs["rate_unit"],
    }
    if "largest_lyapunov" in ds:  # in rate_unit
        lam = ds["largest_lyapunov"].values
        out.update(max_largest_lyapunov=float(np.nanmax(lam)), min_largest_lyapunov=float(np.nanmin(lam)))
    return out


def open_sweep(path) -> xr.Dataset:
    """The Dataset of a finished (or partly finished) sweep store on its grid; the points
    of chunks not yet done are NaN (``diverged_at_step`` -1, ``sample_count`` 0)."""
    from ..ensemble.store import SweepStore
    from ..model import get_system

    store = SweepStore.open(path)
    system = get_system(store.attrs.get("system", ""))
    grid = {name: np.asarray(store.group[f"grid_{name}"][...]) for name in store.attrs["grid"]}
    attrs = {k: store.attrs[k] for k in ("brakevib_version", "created", "dt", "n_steps", "chunk_size", "n_chunks")}
    attrs["complete"] = int(store.complete)
    metadata = store.attrs.get("metadata") or {}
    return sweep_dataset(system, store.result(), grid, attrs, metadata.get("coordinate"))
