"""Results as ``xarray.Dataset``: named dimensions, SI units in attributes, NetCDF out."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._version import __version__
from .errors import BrakevibError, ParameterError

if TYPE_CHECKING:
    import xarray as xr

    from .integrate import Trajectory
    from .model.system import System


def trajectory_dataset(system: System, trajectory: Trajectory, attrs: dict | None = None) -> xr.Dataset:
    """A Dataset with dimension ``time`` (in the system's time unit) and one variable per
    state of ``system``."""
    import xarray as xr

    time = xr.Variable("time", trajectory.times, {"units": system.time_unit, "long_name": "time"})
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
    if system.origin:  # a model file or plugin: where get_system finds it again (analysis.signal)
        meta["system_spec"] = system.spec
    meta.update(attrs or {})
    return xr.Dataset(data, coords={"time": time}, attrs=meta)


def _storable(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` (a shallow copy) with attributes that are dicts, lists or bools as JSON text or int."""
    out = ds.copy()
    out.attrs = {k: (json.dumps(v) if isinstance(v, (dict, list, tuple)) else v) for k, v in ds.attrs.items()}
    out.attrs = {k: (int(v) if isinstance(v, bool) else v) for k, v in out.attrs.items()}
    return out


def save(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` as NetCDF-4 (h5netcdf); attributes that are dicts go in as JSON text."""
    path = Path(path)
    out = _storable(ds)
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


FORMATS = {".nc": "NetCDF", ".zarr": "Zarr store", ".csv": "CSV"}
"""What a record is written as, by the suffix of its path."""


def output_format(path: str | Path, accepted: tuple[str, ...] = tuple(FORMATS), option: str = "-o") -> str:
    """The format of an output file from the suffix of ``path`` (a key of :data:`FORMATS`);
    any other suffix is refused in one line naming those ``accepted``."""
    suffix = Path(path).suffix.lower()
    if suffix not in accepted:
        what = f"unknown suffix {suffix!r}" if suffix else "no suffix"
        known = ", ".join(f"{s} ({FORMATS[s]})" for s in accepted)
        raise ParameterError(f"{option} {path}: {what}; accepted: {known}")
    return suffix


MEMORY_CAP = 4 * 2**30
"""At most this many bytes [B] of memory for a record held whole."""
RECORD_COPIES = 2
"""A record held whole is in memory about twice: the states, and the Dataset and its analyses."""


def _size(n: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 2**10:.3g} KiB"


def available_memory() -> int:
    """Memory [B] the system can give without swapping (MemAvailable, else free pages)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    import os

    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def memory_budget() -> int:
    """Bytes a record held whole may take: a quarter of the available memory, at most
    :data:`MEMORY_CAP`."""
    return int(min(available_memory() / 4, MEMORY_CAP))


def require_memory(samples: int, variables: int, remedy: str) -> None:
    """Refuse, before any work, a record of ``samples`` rows of ``variables`` float64
    columns that would not fit in :func:`memory_budget`; ``remedy`` says what to change."""
    need = float(samples) * variables * 8 * RECORD_COPIES
    budget = memory_budget()
    if need > budget:
        raise ParameterError(f"the run's record ({samples:.3g} samples of {variables} variables) would take about "
                             f"{_size(need)} of memory, more than the {_size(budget)} allowed (a quarter of the "
                             f"available memory, at most {_size(MEMORY_CAP)}): {remedy}")  # fmt: skip


CSV_BYTES = 24
"""Bytes per value of a CSV record (a shortest round-trip float and a comma), about."""


def require_disk(path: str | Path, samples: int, variables: int, remedy: str) -> None:
    """Refuse, before any work, a record that would not fit on the disk of ``path``
    (float64 columns, uncompressed; :data:`CSV_BYTES` a value in CSV)."""
    import shutil

    path = Path(path)
    per_value = CSV_BYTES if output_format(path) == ".csv" else 8
    need = float(samples) * variables * per_value
    place = path.absolute().parent
    while not place.exists() and place != place.parent:
        place = place.parent
    try:
        free = shutil.disk_usage(place).free
    except OSError:
        return
    if need > free:
        raise ParameterError(f"-o {path}: the record ({samples:.3g} samples of {variables} variables) would take "
                             f"about {_size(need)} on disk, where {_size(free)} are free: {remedy}")  # fmt: skip


class RecordWriter:
    """Writes a run's record to ``path`` block after block, in bounded memory, in the
    format its suffix names (:func:`output_format`): NetCDF-4 with an unlimited ``time``
    dimension, a Zarr store appended along ``time``, or a CSV table (a header of names
    and units, then one row per sample of the variables along ``time``, floats written
    shortest round-trip). Files open with xarray as :func:`save`'s do.

    The first block gives the attributes and any variables not along ``time``; rows are
    buffered to ``chunk`` and written as one chunk. The record lives at
    ``NAME.partial`` until :meth:`close` renames it, so a failed run leaves no file that
    looks complete; an exception inside ``with`` (a failure, Ctrl-C) keeps what was
    computed in ``NAME.partial`` and says so on stderr: a long run never loses finished work.
    """

    def __init__(self, path: str | Path, chunk: int = 1 << 16):
        self.path = Path(path)
        self.format = output_format(self.path)
        self.partial = self.path.with_name(self.path.name + ".partial")
        self.chunk = chunk
        self.rows = 0
        self._pending: list[xr.Dataset] = []
        self._pending_rows = 0
        self._file = None
        if self.path.is_dir() and not (self.format == ".zarr" and _is_zarr(self.path)):
            raise BrakevibError(f"cannot write {self.path}: a directory of that name is in the way")

    def __enter__(self) -> RecordWriter:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.close()
        else:
            self.keep_partial()

    def keep_partial(self) -> Path | None:
        """Write what is buffered, close, and leave the record at ``NAME.partial`` (said on
        stderr); with nothing written yet, remove it. Returns the partial file, if kept."""
        import sys

        try:
            self._flush()
            self._close_file()
        except Exception:  # what could be written is in the file; keep it
            try:
                self._close_file()
            except Exception:
                pass
        if self.rows == 0:
            self.abort()
            return None
        print(f"brakevib: the {self.rows} samples computed so far are kept in {self.partial}", file=sys.stderr)
        return self.partial

    def append(self, block: xr.Dataset) -> None:
        """Add the rows of ``block`` (its arrays are copied)."""
        self._pending.append(block.copy(deep=True))
        self._pending_rows += block.sizes["time"]
        if self._pending_rows >= self.chunk:
            self._flush()

    def close(self) -> Path:
        """Write what is buffered and give the record its name."""
        self._flush()
        self._close_file()
        try:
            _remove(self.path)
            self.partial.rename(self.path)
        except OSError as exc:
            raise BrakevibError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        return self.path

    def abort(self) -> None:
        """Drop the partial record."""
        self._pending = []
        try:
            self._close_file()
        except Exception:  # the file is removed anyway
            pass
        try:
            _remove(self.partial)
        except OSError:
            pass

    def _close_file(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def _flush(self) -> None:
        import xarray as xr

        if not self._pending:
            return
        ds = self._pending[0] if len(self._pending) == 1 else xr.concat(self._pending, "time", data_vars="minimal",
                                                                          coords="minimal", compat="override",
                                                                          combine_attrs="override")  # fmt: skip
        self._pending, self._pending_rows = [], 0
        try:
            if self.rows == 0:
                self.partial.parent.mkdir(parents=True, exist_ok=True)
                _remove(self.partial)
            getattr(self, "_write_" + self.format[1:])(ds)
        except OSError as exc:
            raise BrakevibError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        self.rows += ds.sizes["time"]

    def _along_time(self, ds: xr.Dataset) -> list[str]:
        return ["time"] + [str(n) for n in ds.data_vars if ds[n].dims == ("time",)]

    def _write_nc(self, ds: xr.Dataset) -> None:
        if self.rows == 0:
            encoding = {n: {"chunksizes": (self.chunk,)} for n in self._along_time(ds)}
            _storable(ds).to_netcdf(self.partial, engine="h5netcdf", unlimited_dims=["time"], encoding=encoding)
            return
        if self._file is None:
            import h5netcdf

            self._file = h5netcdf.File(self.partial, "a")
        end = self.rows + ds.sizes["time"]
        self._file.resize_dimension("time", end)
        for name in self._along_time(ds):
            self._file.variables[name][self.rows : end] = ds[name].values

    def _write_zarr(self, ds: xr.Dataset) -> None:
        if self.rows == 0:
            import warnings

            encoding = {n: {"chunks": (self.chunk,)} for n in self._along_time(ds)}
            with warnings.catch_warnings():
                # the state and contact names of an event-driven run: xarray reads them back as written
                warnings.filterwarnings("ignore", message="The data type .* does not have a Zarr V3 specification")
                _storable(ds).to_zarr(self.partial, mode="w", encoding=encoding, consolidated=False)
        else:
            # an append rewrites the group's attributes: write them again
            _storable(ds[self._along_time(ds)[1:]]).to_zarr(self.partial, append_dim="time", consolidated=False)

    def _write_csv(self, ds: xr.Dataset) -> None:
        names = self._along_time(ds)
        if self._file is None:
            self._file = open(self.partial, "w", newline="")
            units = [ds[n].attrs.get("units", "") for n in names]
            self._file.write(",".join(f"{n} [{u}]" if u else n for n, u in zip(names, units)) + "\n")
        rows = np.column_stack([ds[n].values.astype(float) for n in names]).tolist()
        self._file.write("".join(",".join(map(repr, row)) + "\n" for row in rows))


def write_record(ds: xr.Dataset, path: str | Path) -> Path:
    """Write a whole run Dataset in the format the suffix of ``path`` names (see
    :class:`RecordWriter`; CSV holds the variables along ``time`` only)."""
    with RecordWriter(path, chunk=max(1, ds.sizes.get("time", 1))) as writer:
        writer.append(ds)
    return writer.path


def _is_zarr(path: Path) -> bool:
    return any((path / name).exists() for name in ("zarr.json", ".zgroup", ".zattrs"))


def _remove(path: Path) -> None:
    import shutil

    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def jsonable(value: Any) -> Any:
    """``value`` with NaN/inf replaced by None, so that the output is strict JSON."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
