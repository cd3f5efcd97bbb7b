"""Sweep results in a Zarr store, written chunk by chunk, so that a sweep survives.

Layout of a store (Zarr v3, one directory):

* one array per result of :class:`~.run.EnsembleResult`, trajectory first, stored in
  Zarr chunks of exactly one work chunk of trajectories, so that each finished chunk
  writes its own files and nothing else;
* ``chunk_done`` (chunks,) 0/1 and ``chunk_finished_at`` (chunks,) Unix time, one Zarr
  chunk per entry, written after the chunk's data: a chunk counts as done only when all
  its data is on disk;
* the sweep's coordinates (``grid_*`` arrays, one per swept variable) and attributes:
  the system, the parameter matrix's fingerprint, the base parameters, step, steps,
  reducer, chunk size, the package version and when the store was created.

``SweepStore.create`` makes a new store (refusing to overwrite one unless asked);
``SweepStore.open`` reopens one for ``--resume`` and checks that it holds the same sweep
(the fingerprint of parameters, initial states, step, steps and reducer). The data of a
finished store does not depend on how often it was interrupted and resumed.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..errors import BrakevibError
from .executor import Chunk, EnsembleSpec, plan_chunks
from .run import EnsembleResult

FORMAT = "brakevib-sweep/1"
_RESULT_ARRAYS = ("final_state", "status", "sample_count", "samples", "sample_times", "ranges", "lyapunov_sums",
                  "largest_lyapunov", "lyapunov_error", "diverged_at")  # fmt: skip


def _zarr():
    try:
        import zarr
    except ImportError:  # pragma: no cover - depends on the installation
        raise BrakevibError("writing a sweep store needs zarr: pip install 'brakevib[dask]' (or zarr)") from None
    return zarr


def fingerprint(spec: EnsembleSpec) -> str:
    """A hash of everything that determines a sweep's results."""
    h = hashlib.sha256()
    h.update(spec.system.encode())
    for a in (spec.P, spec.Z0):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(str(a.shape).encode())
    h.update(json.dumps([spec.dt, spec.n_steps, spec.bound, spec.t0, spec.reducer.to_dict()], sort_keys=True).encode())
    h.update(spec.describe().encode())
    return h.hexdigest()


def _shapes(spec: EnsembleSpec) -> dict[str, tuple[tuple[int, ...], str]]:
    n, dim = spec.Z0.shape
    r = spec.reducer
    blocks = r.lyapunov_blocks if r.lyapunov_every > 0 else 0
    return {
        "final_state": ((n, dim), "float64"),
        "status": ((n,), "int64"),
        "sample_count": ((n,), "int64"),
        "samples": ((n, r.capacity), "float64"),
        "sample_times": ((n, r.capacity), "float64"),
        "ranges": ((n, len(r.observables), 4), "float64"),
        "lyapunov_sums": ((n, blocks), "float64"),
        "largest_lyapunov": ((n,), "float64"),
        "lyapunov_error": ((n,), "float64"),
        "diverged_at": ((n,), "float64"),
    }


_DIMS = {
    "final_state": ("trajectory", "state"),
    "status": ("trajectory",),
    "sample_count": ("trajectory",),
    "samples": ("trajectory", "sample"),
    "sample_times": ("trajectory", "sample"),
    "ranges": ("trajectory", "observable", "bound"),
    "lyapunov_sums": ("trajectory", "lyapunov_block"),
    "largest_lyapunov": ("trajectory",),
    "lyapunov_error": ("trajectory",),
    "diverged_at": ("trajectory",),
}


class SweepStore:
    """A Zarr store of one sweep; see the module docstring for the layout."""

    def __init__(self, path: Path, group):
        self.path = Path(path)
        self.group = group
        self.attrs = dict(group.attrs)

    # -- creating and opening -----------------------------------------------------------

    @classmethod
    def create(
        cls,
        path: str | Path,
        spec: EnsembleSpec,
        *,
        chunk_size: int | None = None,
        workers: int = 1,
        grid: dict[str, np.ndarray] | None = None,
        metadata: dict[str, Any] | None = None,
        overwrite: bool = False,
    ) -> "SweepStore":
        """A new, empty store for ``spec``; ``grid`` maps each swept variable to its values
        (the trajectories are their product, the last varying fastest)."""
        zarr = _zarr()
        path = Path(path)
        if path.exists():
            if not overwrite:
                raise BrakevibError(f"{path} exists; use --resume to continue that sweep, or remove it")
            shutil.rmtree(path)
        chunks = plan_chunks(spec.size, spec.n_steps, chunk_size, workers)
        size = chunks[0].hi - chunks[0].lo
        try:
            group = zarr.open_group(str(path), mode="w")
        except OSError as exc:
            raise BrakevibError(f"cannot create {path}: {exc}") from None
        for name, (shape, dtype) in _shapes(spec).items():
            fill = -1 if dtype == "int64" and name == "status" else (0 if dtype == "int64" else np.nan)
            group.create_array(name, shape=shape, dtype=dtype, chunks=(size,) + shape[1:] if shape[1:] else (size,),
                               fill_value=fill, dimension_names=_DIMS[name])  # fmt: skip
        group.create_array("chunk_done", shape=(len(chunks),), dtype="int8", chunks=(1,), fill_value=0,
                           dimension_names=("chunk",))  # fmt: skip
        group.create_array("chunk_finished_at", shape=(len(chunks),), dtype="float64", chunks=(1,),
                           fill_value=np.nan, dimension_names=("chunk",))  # fmt: skip
        group.create_array("parameters", shape=spec.P.shape, dtype="float64", chunks=spec.P.shape,
                           dimension_names=("trajectory", "parameter"))[...] = spec.P  # fmt: skip
        group.create_array("initial_state", shape=spec.Z0.shape, dtype="float64", chunks=spec.Z0.shape,
                           dimension_names=("trajectory", "state"))[...] = spec.Z0  # fmt: skip
        for name, values in (grid or {}).items():
            values = np.asarray(values, dtype=float)
            group.create_array(f"grid_{name}", shape=values.shape, dtype="float64", chunks=values.shape,
                               dimension_names=(name,))[...] = values  # fmt: skip
        group.attrs.update(
            {
                "format": FORMAT,
                "brakevib_version": __version__,
                "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "system": spec.system,
                "fingerprint": fingerprint(spec),
                "dt": spec.dt,
                "n_steps": spec.n_steps,
                "t0": spec.t0,
                "bound": spec.bound,
                "reducer": spec.reducer.to_dict(),
                "chunk_size": size,
                "n_chunks": len(chunks),
                "n_trajectories": spec.size,
                "grid": list((grid or {}).keys()),
                "metadata": metadata or {},
            }
        )
        return cls(path, group)

    @classmethod
    def open(cls, path: str | Path, spec: EnsembleSpec | None = None) -> "SweepStore":
        """Reopen a store (to resume it); with ``spec``, check that it is the same sweep."""
        zarr = _zarr()
        path = Path(path)
        if not path.exists():
            raise BrakevibError(f"cannot resume: {path} does not exist")
        try:
            group = zarr.open_group(str(path), mode="r+")
        except Exception as exc:
            raise BrakevibError(f"{path} is not a sweep store: {exc}") from None
        if group.attrs.get("format") != FORMAT:
            raise BrakevibError(f"{path} is not a brakevib sweep store")
        store = cls(path, group)
        if spec is not None and store.attrs["fingerprint"] != fingerprint(spec):
            raise BrakevibError(f"{path} holds a different sweep (other parameters, step or samples); "
                                "run without --resume into a new store")  # fmt: skip
        return store

    # -- chunks ---------------------------------------------------------------------------

    def chunks(self) -> list[Chunk]:
        n, size = int(self.attrs["n_trajectories"]), int(self.attrs["chunk_size"])
        return [Chunk(i, lo, min(n, lo + size)) for i, lo in enumerate(range(0, n, size))]

    def done_chunks(self) -> set[int]:
        done = np.asarray(self.group["chunk_done"][...])
        return {int(i) for i in np.flatnonzero(done)}

    def finished_at(self) -> np.ndarray:
        return np.asarray(self.group["chunk_finished_at"][...])

    def write_chunk(self, chunk: Chunk, arrays: dict[str, np.ndarray]) -> None:
        """Write a finished chunk's data, then mark it done (in that order)."""
        for name in _RESULT_ARRAYS:
            self.group[name][chunk.lo : chunk.hi] = arrays[name]
        self.group["chunk_finished_at"][chunk.index] = time.time()
        self.group["chunk_done"][chunk.index] = 1

    @property
    def complete(self) -> bool:
        return len(self.done_chunks()) == int(self.attrs["n_chunks"])

    # -- reading --------------------------------------------------------------------------

    def result(self) -> EnsembleResult:
        arrays = {name: np.asarray(self.group[name][...]) for name in _RESULT_ARRAYS}
        return EnsembleResult(**arrays, steps=int(self.attrs["n_steps"]))

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array of the store (for comparing two stores)."""
        return {name: np.asarray(self.group[name][...]) for name in self.group.array_keys()}


def open_store(path: str | Path) -> SweepStore:
    return SweepStore.open(path)
