"""Sweep results in a Zarr store, written chunk by chunk, so that a sweep survives.

:class:`ChunkStore` is the store of any work done in chunks of items (its bookkeeping,
checksums, checks and damage reports, below); :class:`SweepStore` is an ensemble
sweep's, :class:`~brakevib.uq.chunked.MapStore` a UQ probability map's (and
:class:`~brakevib.uq.chunked.PointStore` a point's).

Layout of a store (Zarr v3, one directory):

* one array per result of :class:`~.run.EnsembleResult`, trajectory first, stored in
  Zarr chunks of exactly one work chunk of trajectories, so that each finished chunk
  writes its own files and nothing else;
* ``chunk_checksum`` (chunks, results) a 64-bit BLAKE2b of each result's part of each
  chunk, then ``chunk_done`` (chunks,) 0/1 and ``chunk_finished_at`` (chunks,) Unix time,
  one Zarr chunk per entry, written after the chunk's data: a chunk counts as done only
  when all its data is on disk; every chunk file is written, even one that holds only
  the fill value, so that a missing file is a damaged store;
* the sweep's coordinates (``grid_*`` arrays, one per swept variable) and attributes:
  the system (what :func:`~brakevib.model.get_system` takes) and its units (``time_unit``
  of times, ``rate_unit`` of exponents, ``state_units``), the parameter matrix's
  fingerprint, the base parameters, step, steps, reducer, chunk size, the package version
  and when the store was created.

``SweepStore.create`` makes a new store (refusing to overwrite one unless asked);
``SweepStore.open`` reopens one for ``--resume`` and checks that it holds the same sweep
(the fingerprint of parameters, initial states, step, steps and reducer). The data of a
finished store does not depend on how often it was interrupted and resumed.

A damaged store: metadata that cannot be read (a ``zarr.json`` or an attribute, the
parameters, initial states or grid) is refused in one line naming what is wrong.
Before a resumed sweep takes a chunk as done, :meth:`SweepStore.resume` decodes every
array's part of it and compares it with its checksum; a chunk with a file damaged or
missing is named in one line on stderr and computed again, so the finished store equals
an uninterrupted one. Reading the results of a damaged store (:meth:`SweepStore.result`)
names the damaged chunk in one line.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..errors import BrakevibError
from .executor import Chunk, EnsembleSpec
from ..model.contacts import SMOOTH
from .run import EnsembleResult

FORMAT = "brakevib-sweep/1"
LAYOUT = 2
"""Stores of layout 2 (``attrs["layout"]``) have ``chunk_checksum`` and every chunk file;
of layout 1 (older), only decoding checks a chunk."""
_RESULT_ARRAYS = ("final_state", "status", "sample_count", "samples", "sample_times", "ranges", "lyapunov_sums",
                  "largest_lyapunov", "lyapunov_error", "diverged_at")  # fmt: skip
MODES = "modes"
"""The result array of a switching ensemble's final contact modes (``attrs["results"]``
lists the result arrays of a store that has it)."""


def _result_names(spec: EnsembleSpec) -> tuple[str, ...]:
    return _RESULT_ARRAYS + ((MODES,) if spec.switching else ())


def _zarr():
    try:
        import zarr
    except ImportError:  # pragma: no cover - depends on the installation
        raise BrakevibError("writing a sweep store needs zarr: pip install 'brakevib[dask]' (or zarr)") from None
    return zarr


def _every_chunk(zarr):
    """A Zarr configuration in which chunks that hold only the fill value are written too."""
    return zarr.config.set({"array.write_empty_chunks": True})


def new_group(path: Path, what: str, instead: str, overwrite: bool = False):
    """A new, empty Zarr group at ``path`` for a store (``what`` it is); one that exists is
    replaced only with ``overwrite``, else refused in one line saying what to do
    ``instead``."""
    zarr = _zarr()
    if path.exists():
        if not path.is_dir():
            raise BrakevibError(f"{path} is a file, not a {what} (a folder): choose another name")
        if not overwrite:
            raise BrakevibError(f"{path} exists; {instead}")
        shutil.rmtree(path)
    try:
        return zarr.open_group(str(path), mode="w")
    except OSError as exc:
        raise BrakevibError(f"cannot create {path}: {exc}") from None


def open_group(path: Path, format: str, what: str):
    """The Zarr group of a store at ``path`` whose attribute ``format`` is ``format``
    (``what`` it is, for the one-line refusals: missing, unreadable, another kind)."""
    zarr = _zarr()
    if not path.exists():
        raise BrakevibError(f"cannot resume: {path} does not exist")
    try:
        group = zarr.open_group(str(path), mode="r+")
        attrs = dict(group.attrs)
    except Exception as exc:
        raise BrakevibError(f"store {path}: its metadata ({path / 'zarr.json'}) cannot be read ({_why(exc)}); "
                            f"it is not a usable {what}") from None  # fmt: skip
    if attrs.get("format") != format:
        raise BrakevibError(f"{path} is not a brakevib {what}")
    return group


def _checksum(values: np.ndarray) -> int:
    digest = hashlib.blake2b(np.ascontiguousarray(values).tobytes(), digest_size=8).digest()
    return int.from_bytes(digest, "little")


def _why(exc: Exception) -> str:
    """An exception as a short phrase for a one-line message."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 120 else text[:117] + "..."


def _units(spec: str) -> dict[str, Any]:
    """The units of a store's results, from the system's descriptor: times (``dt``, ``t0``,
    ``sample_times``, ``diverged_at``) in ``time_unit``, exponents in ``rate_unit``, states
    (``final_state``, ``initial_state``, ranges) in ``state_units``."""
    from ..model import get_system

    system = get_system(spec)
    return {"time_unit": system.time_unit, "rate_unit": system.rate_unit, "state_names": list(system.state_names),
            "state_units": list(system.state_units)}  # fmt: skip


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
    modes = {}
    if spec.switching:
        from ..model import get_system

        modes[MODES] = ((n, get_system(spec.system).contacts.contacts), "int64")
    return {**modes,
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
    MODES: ("trajectory", "contact"),
}


class ChunkStore:
    """A Zarr store of work computed in chunks of items (a sweep's trajectories, a UQ
    map's points); see the module docstring for the layout. A subclass names its format
    and what it is (:attr:`FORMAT`, :attr:`WHAT`, the attribute :attr:`COUNT` of its
    items), makes its stores with :meth:`_new` and says how it tells its work
    (:meth:`fingerprint_of`, :meth:`_refuse_another`) and what its results are
    (:meth:`result`); the bookkeeping, checksums, checks and damage reports are these."""

    FORMAT = ""
    WHAT = "store"
    COUNT = "n_items"
    """The attribute holding how many items the store has."""
    ITEMS = "items"
    RESULTS: tuple[str, ...] = ()
    """The result arrays of a store whose attributes do not list them (older sweeps)."""
    REQUIRED: tuple[tuple[str, type], ...] = ()
    """More attributes (name, type) a store of this kind must have."""
    INPUTS: tuple[str, ...] = ()
    """Arrays recording the work's inputs, one row per item, checked against the spec's."""

    def __init__(self, path: Path, group):
        self.path = Path(path)
        self.group = group
        self.attrs = dict(group.attrs)
        self._done: set[int] | None = None
        self._values: dict[str, np.ndarray] = {}  # the results as read when checked, then as written
        self.damage: dict[int, dict[str, str]] = {}
        """What is damaged in each chunk marked done: {chunk: {array: "missing" or "damaged (why)"}}."""

    # -- what a kind of store says ---------------------------------------------------------

    @staticmethod
    def fingerprint_of(spec) -> str:
        """A hash of everything that determines the results of ``spec``."""
        raise NotImplementedError

    def _refuse_another(self, spec) -> None:
        """Raise the one line saying that the store holds other work than ``spec``."""
        raise BrakevibError(f"{self.path} holds other work; run without --resume into a new store")

    def _inputs(self, spec) -> dict[str, np.ndarray]:
        """The arrays of :attr:`INPUTS` as ``spec`` has them."""
        return {}

    def result(self):
        raise NotImplementedError

    # -- creating and opening -----------------------------------------------------------

    @classmethod
    def _new(cls, path: str | Path, spec, chunks: list[Chunk], results: dict[str, tuple], *,
             inputs: dict[str, tuple] | None = None, grid: dict[str, np.ndarray] | None = None,
             attributes: dict[str, Any] | None = None, metadata: dict[str, Any] | None = None,
             overwrite: bool = False, instead: str = "use --resume to continue, or remove it"):  # fmt: skip
        """A new, empty store at ``path`` for ``spec`` in ``chunks``: ``results`` maps each
        result array to (shape, dtype, fill value, dimension names), item first;
        ``inputs`` each input array to (values, dimension names); ``grid`` each swept
        variable to its values; ``attributes`` the kind's own."""
        zarr = _zarr()
        path = Path(path)
        size = chunks[0].hi - chunks[0].lo
        group = new_group(path, cls.WHAT, instead, overwrite)
        with _every_chunk(zarr):
            for name, (shape, dtype, fill, dims) in results.items():
                group.create_array(name, shape=shape, dtype=dtype, chunks=(size,) + tuple(shape[1:]),
                                   fill_value=fill, dimension_names=dims)  # fmt: skip
            group.create_array("chunk_done", shape=(len(chunks),), dtype="int8", chunks=(1,), fill_value=0,
                               dimension_names=("chunk",))  # fmt: skip
            group.create_array("chunk_finished_at", shape=(len(chunks),), dtype="float64", chunks=(1,),
                               fill_value=np.nan, dimension_names=("chunk",))  # fmt: skip
            for name, (values, dims) in (inputs or {}).items():
                group.create_array(name, shape=values.shape, dtype="float64", chunks=values.shape,
                                   dimension_names=dims)[...] = values  # fmt: skip
            group.create_array("chunk_checksum", shape=(len(chunks), len(results)), dtype="uint64",
                               chunks=(1, len(results)), fill_value=0, dimension_names=("chunk", "result"))  # fmt: skip
            for name, values in (grid or {}).items():
                values = np.asarray(values, dtype=float)
                group.create_array(f"grid_{name}", shape=values.shape, dtype="float64", chunks=values.shape,
                                   dimension_names=(name,))[...] = values  # fmt: skip
        group.attrs.update(
            {
                "format": cls.FORMAT,
                "layout": LAYOUT,
                "brakevib_version": __version__,
                "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                **(attributes or {}),
                "fingerprint": cls.fingerprint_of(spec),
                "chunk_size": size,
                "n_chunks": len(chunks),
                cls.COUNT: spec.size,
                "grid": list((grid or {}).keys()),
                "metadata": metadata or {},
            }
        )
        return cls(path, group)

    @classmethod
    def open(cls, path: str | Path, spec=None):
        """Reopen a store (to resume it or read it), refusing one whose metadata cannot be
        read; with ``spec``, check that it holds the same work."""
        path = Path(path)
        store = cls(path, open_group(path, cls.FORMAT, cls.WHAT))
        store._check_metadata(spec)
        return store

    def _check_metadata(self, spec) -> None:
        """Refuse a store whose attributes or arrays cannot be read, or (with ``spec``) that
        holds other work; the data of the chunks are checked by :meth:`done_chunks`."""
        path, attrs = self.path, self.attrs

        def refuse(what: str):
            raise BrakevibError(f"store {path}: {what}; it is not a usable {self.WHAT}")

        for key, kind in (("fingerprint", str), (self.COUNT, int), ("chunk_size", int), ("n_chunks", int),
                          *self.REQUIRED, ("grid", list)):  # fmt: skip
            if not isinstance(attrs.get(key), kind):
                refuse(f"its attribute {key!r} is missing or damaged")
        if not isinstance(attrs.get("layout", 1), int):
            refuse("its attribute 'layout' is damaged")
        n, size, n_chunks = attrs[self.COUNT], attrs["chunk_size"], attrs["n_chunks"]
        if size < 1 or n_chunks != -(-n // size):
            refuse(f"its attributes disagree: {n} {self.ITEMS} in {n_chunks} chunks of {size}")
        if spec is not None and attrs["fingerprint"] != self.fingerprint_of(spec):
            self._refuse_another(spec)
        bookkeeping = ("chunk_done", "chunk_finished_at") + (("chunk_checksum",) if self.layout >= 2 else ())
        rows = {**{name: n for name in self.names + self.INPUTS},
                **{name: n_chunks for name in bookkeeping}, **{f"grid_{g}": None for g in attrs["grid"]}}  # fmt: skip
        for name, length in rows.items():
            try:
                array = self.group[name]
            except KeyError:
                refuse(f"its array {name} is missing")
            except Exception as exc:
                refuse(f"the metadata of its array {name} ({path / name / 'zarr.json'}) cannot be read ({_why(exc)})")
            if not isinstance(array, _zarr().Array):
                refuse(f"its {name} is not an array")
            if length is not None and (array.ndim == 0 or array.shape[0] != length):
                refuse(f"its array {name} has shape {array.shape}, where {length} rows are due")
            if name in self.names and array.chunks[0] != size:
                refuse(f"its array {name} is in chunks of {array.chunks[0]} rows, where the store's are {size}")
        expected = {} if spec is None else self._inputs(spec)
        for name in self.INPUTS + tuple(f"grid_{g}" for g in attrs["grid"]):
            try:
                values = np.asarray(self.group[name][...])
            except Exception as exc:
                refuse(f"its array {name} cannot be read ({_why(exc)})")
            if name in expected and not np.array_equal(values, expected[name]):
                refuse(f"its array {name} differs from what its fingerprint records (damaged)")

    @property
    def layout(self) -> int:
        return int(self.attrs.get("layout", 1))

    @property
    def names(self) -> tuple[str, ...]:
        """The result arrays of the store (its attribute ``results``, else :attr:`RESULTS`)."""
        names = self.attrs.get("results", self.RESULTS)
        if not (isinstance(names, (list, tuple)) and all(isinstance(n, str) for n in names)):
            raise BrakevibError(f"store {self.path}: its attribute 'results' is damaged; it is not a usable {self.WHAT}")
        return tuple(names)

    # -- chunks ---------------------------------------------------------------------------

    def chunks(self) -> list[Chunk]:
        n, size = int(self.attrs[self.COUNT]), int(self.attrs["chunk_size"])
        return [Chunk(i, lo, min(n, lo + size)) for i, lo in enumerate(range(0, n, size))]

    def done_chunks(self) -> set[int]:
        """The chunks marked done whose data are intact: every array's part of them decodes,
        its chunk file is there and (layout 2) matches its checksum. What is wrong with the
        others marked done is in :attr:`damage`."""
        if self._done is None:
            self._verify()
        return set(self._done)

    def resume(self) -> set[int]:
        """The chunks a resumed sweep keeps (:meth:`done_chunks`); the damaged ones are named
        in one line on stderr, to be computed again."""
        done = self.done_chunks()
        if self.damage:
            again = sorted(self.damage)
            which = f"chunk {again[0]}" if len(again) == 1 else f"chunks {', '.join(map(str, again))}"
            # a notice, not an error: the sweep goes on and ends equal to an uninterrupted one
            print(f"brakevib: {self._damage_line()}; recomputing {which}", file=sys.stderr, flush=True)
        return done

    def finished_at(self) -> np.ndarray:
        return np.asarray(self.group["chunk_finished_at"][...])

    def write_chunk(self, chunk: Chunk, arrays: dict[str, np.ndarray]) -> None:
        """Write a finished chunk's data and their checksums, then mark it done (in that order)."""
        zarr = _zarr()
        sums = []
        with _every_chunk(zarr):
            for name in self.names:
                array = self.group[name]
                values = np.asarray(arrays[name], dtype=array.dtype)
                array[chunk.lo : chunk.hi] = values
                sums.append(_checksum(values))
                if name in self._values:
                    self._values[name][chunk.lo : chunk.hi] = values
            if self.layout >= 2:
                self.group["chunk_checksum"][chunk.index] = np.array(sums, dtype=np.uint64)
            self.group["chunk_finished_at"][chunk.index] = time.time()
            self.group["chunk_done"][chunk.index] = 1
        if self._done is not None:
            self._done.add(chunk.index)
            self.damage.pop(chunk.index, None)

    @property
    def complete(self) -> bool:
        return len(self.done_chunks()) == int(self.attrs["n_chunks"])

    def _verify(self) -> None:
        chunks = self.chunks()
        damage: dict[int, dict[str, str]] = {}
        flags = self._read("chunk_done", range(len(chunks)), damage, exist=False)
        marked = [c.index for c in chunks if c.index not in damage and flags[c.index] == 1]
        checked = self.layout >= 2
        self._read("chunk_finished_at", marked, damage, exist=checked)
        sums = self._read("chunk_checksum", marked, damage, exist=True) if checked else None
        for k, name in enumerate(self.names):
            values = self._values[name] = self._read(name, marked, damage, exist=checked)
            for i in marked if sums is not None else ():
                bad = damage.get(i, {})
                if name not in bad and "chunk_checksum" not in bad:
                    if _checksum(values[chunks[i].lo : chunks[i].hi]) != int(sums[i, k]):
                        damage.setdefault(i, {})[name] = "damaged (its data differ from their checksum)"
        self._done = set(marked) - set(damage)
        self.damage = damage

    def _read(self, name: str, wanted, damage: dict[int, dict[str, str]], *, exist: bool) -> np.ndarray:
        """The whole array ``name``, its parts of the chunks ``wanted`` checked: one that does
        not decode, or (``exist``) whose file is missing, is entered in ``damage``; the parts
        that could not be read hold the fill value."""
        array = self.group[name]
        per_chunk = name.startswith("chunk_")
        chunks = self.chunks()

        def rows(i: int) -> slice:
            return slice(i, i + 1) if per_chunk else slice(chunks[i].lo, chunks[i].hi)

        try:
            values = np.asarray(array[...])
        except Exception:  # a damaged chunk file: find which
            values = np.full(array.shape, array.fill_value, dtype=array.dtype)
            for i in wanted:
                try:
                    values[rows(i)] = array[rows(i)]
                except Exception as exc:
                    damage.setdefault(i, {})[name] = f"damaged ({_why(exc)})"
        if exist and array.size:
            for i in wanted:
                key = array.metadata.encode_chunk_key((i,) + (0,) * (array.ndim - 1))
                if name not in damage.get(i, {}) and not (self.path / name / key).is_file():
                    damage.setdefault(i, {})[name] = "missing"
        return values

    def _damage_line(self) -> str:
        parts = [f"chunk {i} of {name} is {what}" for i in sorted(self.damage) for name, what in self.damage[i].items()]
        return f"store {self.path}: " + ", ".join(parts)

    # -- reading --------------------------------------------------------------------------

    def result_arrays(self) -> dict[str, np.ndarray]:
        """The result arrays; the items of chunks not done hold the fill values. A store
        with a damaged chunk is refused in one line naming it."""
        done = self.done_chunks()
        if self.damage:
            raise BrakevibError(f"{self._damage_line()}; resume the sweep (--resume) to recompute it")
        arrays = {}
        for name in self.names:  # as checked by done_chunks, and since written
            values = self._values[name].copy()
            fill = self.group[name].fill_value
            for c in self.chunks():
                if c.index not in done:
                    values[c.lo : c.hi] = fill
            arrays[name] = values
        return arrays

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array of the store (for comparing two stores)."""
        return {name: np.asarray(self.group[name][...]) for name in self.group.array_keys()}


class SweepStore(ChunkStore):
    """A Zarr store of one ensemble sweep (:class:`~.executor.EnsembleSpec`)."""

    FORMAT = FORMAT
    WHAT = "sweep store"
    COUNT = "n_trajectories"
    ITEMS = "trajectories"
    RESULTS = _RESULT_ARRAYS
    REQUIRED = (("n_steps", int),)
    INPUTS = ("parameters", "initial_state")
    fingerprint_of = staticmethod(fingerprint)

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
        chunks = spec.plan(chunk_size, workers)  # a bad chunk size removes nothing
        results = {}
        for name, (shape, dtype) in _shapes(spec).items():
            fill = -1 if dtype == "int64" and name == "status" else (0 if dtype == "int64" else np.nan)
            results[name] = (shape, dtype, SMOOTH if name == MODES else fill, _DIMS[name])
        inputs = {"parameters": (spec.P, ("trajectory", "parameter")),
                  "initial_state": (spec.Z0, ("trajectory", "state"))}  # fmt: skip
        attributes = {"system": spec.system, **_units(spec.system), "dt": spec.dt, "n_steps": spec.n_steps,
                      "t0": spec.t0, "bound": spec.bound, "reducer": spec.reducer.to_dict(),
                      **({"results": list(_result_names(spec))} if spec.switching else {})}  # fmt: skip
        return cls._new(path, spec, chunks, results, inputs=inputs, grid=grid, attributes=attributes,
                        metadata=metadata, overwrite=overwrite,
                        instead="use --resume to continue that sweep, or remove it")  # fmt: skip

    def _refuse_another(self, spec) -> None:
        raise BrakevibError(f"{self.path} holds a different sweep (other parameters, step or samples); "
                            "run without --resume into a new store")  # fmt: skip

    def _inputs(self, spec) -> dict[str, np.ndarray]:
        return {"parameters": spec.P, "initial_state": spec.Z0}

    def result(self) -> EnsembleResult:
        """The results; the points of chunks not done hold the fill values (NaN, status -1,
        no samples). A store with a damaged chunk is refused in one line naming it."""
        return EnsembleResult(**self.result_arrays(), steps=int(self.attrs["n_steps"]))


def write_group(ds, store: str | Path, group: str) -> None:
    """A finished Dataset into the group ``group`` of a store (read it back with
    ``xarray.open_zarr(store, group=group, consolidated=False)``)."""
    import warnings

    with warnings.catch_warnings():  # zarr v3 calls its string dtype and consolidation unstable
        warnings.simplefilter("ignore")
        ds.to_zarr(str(store), group=group, mode="w", consolidated=False)


def open_store(path: str | Path) -> SweepStore:
    return SweepStore.open(path)
