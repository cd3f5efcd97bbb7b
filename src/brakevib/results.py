"""Results as ``xarray.Dataset``: named dimensions, SI units in attributes, NetCDF out."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._version import __version__
from .errors import BrakevibError

if TYPE_CHECKING:
    import xarray as xr

    from .integrate import Trajectory
    from .model.system import System


def trajectory_dataset(system: System, trajectory: Trajectory, attrs: dict | None = None) -> xr.Dataset:
    """A Dataset with dimension ``time`` [s] and one variable per state of ``system``."""
    import xarray as xr

    time = xr.Variable("time", trajectory.times, {"units": "s", "long_name": "time"})
    data = {
        name: xr.Variable("time", trajectory.states[:, i], {"units": unit, "long_name": long})
        for i, (name, unit, long) in enumerate(zip(system.state_names, system.state_units, system.state_long_names))
    }
    meta = {
        "system": system.name,
        "method": trajectory.method,
        "dt": np.nan if trajectory.dt is None else trajectory.dt,
        "sample_interval": trajectory.sample_interval,
        "brakevib_version": __version__,
    }
    meta.update(attrs or {})
    return xr.Dataset(data, coords={"time": time}, attrs=meta)


def save(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` as NetCDF-4 (h5netcdf); attributes that are dicts go in as JSON text."""
    path = Path(path)
    out = ds.copy()
    out.attrs = {k: (json.dumps(v) if isinstance(v, (dict, list, tuple)) else v) for k, v in ds.attrs.items()}
    out.attrs = {k: (int(v) if isinstance(v, bool) else v) for k, v in out.attrs.items()}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        out.to_netcdf(path, engine="h5netcdf")
    except OSError as exc:
        raise BrakevibError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def load(path: str | Path) -> xr.Dataset:
    """Read a Dataset written by :func:`save`."""
    import xarray as xr

    try:
        return xr.load_dataset(path, engine="h5netcdf")
    except (OSError, ValueError) as exc:
        raise BrakevibError(f"cannot read {path}: {exc}") from None


def jsonable(value: Any) -> Any:
    """``value`` with NaN/inf replaced by None, so that the output is strict JSON."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
