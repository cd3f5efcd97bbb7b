"""Sweep results in a Zarr store, written chunk by chunk, so that a sweep survives.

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
from .executor import Chunk, EnsembleSpec, plan_chunks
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


class SweepStore:
    """A Zarr store of one sweep; see the module docstring for the layout."""

    def __init__(self, path: Path, group):
        self.path = Path(path)
        self.group = group
        self.attrs = dict(group.attrs)
        self._done: set[int] | None = None
        self._values: dict[str, np.ndarray] = {}  # the results as read when checked, then as written
        self.damage: dict[int, dict[str, str]] = {}
        """What is damaged in each chunk marked done: {chunk: {array: "missing" or "damaged (why)"}}."""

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
        chunks = plan_chunks(spec.size, spec.n_steps, chunk_size, workers)  # a bad chunk size removes nothing
        size = chunks[0].hi - chunks[0].lo
        group = new_group(path, "sweep store", "use --resume to continue that sweep, or remove it", overwrite)
        with _every_chunk(zarr):
            cls._create_arrays(group, spec, chunks, size, grid)
        group.attrs.update(
            {
                "format": FORMAT,
                "layout": LAYOUT,
                "brakevib_version": __version__,
                "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "system": spec.system,
                **_units(spec.system),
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
                **({"results": list(_result_names(spec))} if spec.switching else {}),
            }
        )
        return cls(path, group)

    @staticmethod
    def _create_arrays(group, spec: EnsembleSpec, chunks: list[Chunk], size: int, grid) -> None:
        for name, (shape, dtype) in _shapes(spec).items():
            fill = -1 if dtype == "int64" and name == "status" else (0 if dtype == "int64" else np.nan)
            fill = SMOOTH if name == MODES else fill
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
        names = _result_names(spec)
        group.create_array("chunk_checksum", shape=(len(chunks), len(names)), dtype="uint64",
                           chunks=(1, len(names)), fill_value=0, dimension_names=("chunk", "result"))  # fmt: skip
        for name, values in (grid or {}).items():
            values = np.asarray(values, dtype=float)
            group.create_array(f"grid_{name}", shape=values.shape, dtype="float64", chunks=values.shape,
                               dimension_names=(name,))[...] = values  # fmt: skip

    @classmethod
    def open(cls, path: str | Path, spec: EnsembleSpec | None = None) -> "SweepStore":
        """Reopen a store (to resume it or read it), refusing one whose metadata cannot be
        read; with ``spec``, check that it is the same sweep."""
        path = Path(path)
        store = cls(path, open_group(path, FORMAT, "sweep store"))
        store._check_metadata(spec)
        return store

    def _check_metadata(self, spec: EnsembleSpec | None) -> None:
        """Refuse a store whose attributes or arrays cannot be read, or (with ``spec``) that
        holds another sweep; the data of the chunks are checked by :meth:`done_chunks`."""
        path, attrs = self.path, self.attrs

        def refuse(what: str):
            raise BrakevibError(f"store {path}: {what}; it is not a usable sweep store")

        for key, kind in (("fingerprint", str), ("n_trajectories", int), ("chunk_size", int), ("n_chunks", int),
                          ("n_steps", int), ("grid", list)):  # fmt: skip
            if not isinstance(attrs.get(key), kind):
                refuse(f"its attribute {key!r} is missing or damaged")
        if not isinstance(attrs.get("layout", 1), int):
            refuse("its attribute 'layout' is damaged")
        n, size, n_chunks = attrs["n_trajectories"], attrs["chunk_size"], attrs["n_chunks"]
        if size < 1 or n_chunks != -(-n // size):
            refuse(f"its attributes disagree: {n} trajectories in {n_chunks} chunks of {size}")
        if spec is not None and attrs["fingerprint"] != fingerprint(spec):
            raise BrakevibError(f"{path} holds a different sweep (other parameters, step or samples); "
                                "run without --resume into a new store")  # fmt: skip
        bookkeeping = ("chunk_done", "chunk_finished_at") + (("chunk_checksum",) if self.layout >= 2 else ())
        rows = {**{name: n for name in self.names + ("parameters", "initial_state")},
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
        expected = {} if spec is None else {"parameters": spec.P, "initial_state": spec.Z0}
        for name in ("parameters", "initial_state") + tuple(f"grid_{g}" for g in attrs["grid"]):
            try:
                values = np.asarray(self.group[name][...])
            except Exception as exc:
                refuse(f"its array {name} cannot be read ({_why(exc)})")
            if name in expected and not np.array_equal(values, expected[name]):
                refuse(f"its array {name} differs from the sweep its fingerprint records (damaged)")

    @property
    def layout(self) -> int:
        return int(self.attrs.get("layout", 1))

    @property
    def names(self) -> tuple[str, ...]:
        """The result arrays of the store (those of :data:`_RESULT_ARRAYS`, and the final
        contact modes of a switching ensemble)."""
        names = self.attrs.get("results", _RESULT_ARRAYS)
        if not (isinstance(names, (list, tuple)) and all(isinstance(n, str) for n in names)):
            raise BrakevibError(f"store {self.path}: its attribute 'results' is damaged; it is not a usable sweep store")
        return tuple(names)

    # -- chunks ---------------------------------------------------------------------------

    def chunks(self) -> list[Chunk]:
        n, size = int(self.attrs["n_trajectories"]), int(self.attrs["chunk_size"])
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

    def result(self) -> EnsembleResult:
        """The results; the points of chunks not done hold the fill values (NaN, status -1,
        no samples). A store with a damaged chunk is refused in one line naming it."""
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
        return EnsembleResult(**arrays, steps=int(self.attrs["n_steps"]))

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array of the store (for comparing two stores)."""
        return {name: np.asarray(self.group[name][...]) for name in self.group.array_keys()}


def open_store(path: str | Path) -> SweepStore:
    return SweepStore.open(path)
