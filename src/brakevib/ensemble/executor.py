"""Run an ensemble in chunks: in this process, on a local process pool or on Dask.

An :class:`EnsembleSpec` is the whole ensemble (system by spec, parameter matrix,
initial states, step, steps, reducer). :func:`plan_chunks` cuts it into chunks of
trajectories sized to take a few seconds each; an executor runs chunks and hands back
each one as it finishes, in any order; :func:`run_sweep` writes each finished chunk into
a :class:`~.store.SweepStore` (when given) before asking for the next, so an interrupted
sweep loses at most the chunks in flight. Because every trajectory's arithmetic is
independent of the others (:mod:`.kernel`), the result does not depend on the chunking,
the executor or the number of workers.

Executors (:func:`make_executor`):

* ``threads``: chunks one after another in this process, each on every core;
* ``processes[:N]``: a pool of N worker processes (default: one per CPU), one thread each;
* ``dask`` with ``tcp://HOST:PORT`` (a running scheduler) or ``local:N`` (a LocalCluster of
  N single-threaded workers started here). A chunk whose worker dies is resubmitted.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field, replace
from typing import Callable, Iterator, Sequence

import numpy as np

from ..errors import BrakevibError, ParameterError
from ..integrate import DEFAULT_BOUND
from ..model import get_system
from .run import EnsembleResult, Reducer, available_threads, run_ensemble

CHUNK_SECONDS = 3.0
"""Target duration of one chunk on one core."""
STEPS_PER_SECOND = 5e6
"""A conservative rate (RK4 steps per second per core, brake) for sizing chunks."""
MAX_ATTEMPTS = 4
"""How often a chunk whose worker was lost is tried before the sweep gives up."""


@dataclass(frozen=True)
class EnsembleSpec:
    """A whole ensemble: trajectory i starts at ``Z0[i]`` with parameters ``P[i]`` of the
    system ``system`` names (its :attr:`~brakevib.model.system.System.spec`, what
    :func:`~brakevib.model.get_system` takes in every worker: a built-in name or a
    plug-in's ``FILE.py:NAME``), and runs ``n_steps`` RK4 steps of ``dt``."""

    system: str
    P: np.ndarray
    Z0: np.ndarray
    dt: float
    n_steps: int
    reducer: Reducer = field(default_factory=Reducer)
    bound: float = DEFAULT_BOUND
    t0: float = 0.0
    switching: bool = False
    """Whether the trajectories switch their contacts' modes (the ``auto`` treatment)."""
    M0: np.ndarray | None = None
    """Initial contact modes (trajectories x contacts) of a switching ensemble; None: as
    each initial state suggests (:func:`~brakevib.integrate.event.initial_modes`)."""

    @property
    def size(self) -> int:
        return int(self.P.shape[0])

    def part(self, lo: int, hi: int) -> "EnsembleSpec":
        """Trajectories ``lo:hi`` as an ensemble of their own (what goes to a worker)."""
        return replace(self, P=np.ascontiguousarray(self.P[lo:hi]), Z0=np.ascontiguousarray(self.Z0[lo:hi]),
                       M0=None if self.M0 is None else np.ascontiguousarray(self.M0[lo:hi]))  # fmt: skip

    def describe(self) -> str:
        """What else determines the results, for the store's fingerprint: nothing for a
        smooth ensemble (the fingerprints of older stores), the switching and the initial
        modes for a switching one."""
        if not self.switching:
            return ""
        modes = "" if self.M0 is None else np.asarray(self.M0, dtype=np.int64).tobytes().hex()
        return f"switching contact modes {modes}"

    def plan(self, chunk_size: int | None = None, workers: int = 1) -> list["Chunk"]:
        """The chunks of trajectories (:func:`plan_chunks`)."""
        return plan_chunks(self.size, self.n_steps, chunk_size, workers)

    def combine(self, parts: Sequence[dict[str, np.ndarray]]) -> EnsembleResult:
        """The whole result from the chunks' arrays, in order."""
        return EnsembleResult.concatenate([EnsembleResult(**p, steps=self.n_steps) for p in parts])

    def work(self, trajectories: int) -> int:
        """RK4 steps of that many trajectories (twice with the tangent's exponents)."""
        return trajectories * self.n_steps * (2 if self.reducer.lyapunov_every > 0 else 1)

    def run(self, threads: int | None = None) -> EnsembleResult:
        extra = {"switching": True, "modes": self.M0} if self.switching else {}
        return run_ensemble(get_system(self.system), self.P, self.Z0, self.dt, self.n_steps, self.reducer,
                            t0=self.t0, bound=self.bound, threads=threads, **extra)  # fmt: skip


@dataclass(frozen=True)
class Chunk:
    index: int
    lo: int
    hi: int


def plan_chunks(n: int, n_steps: int, chunk_size: int | None = None, workers: int = 1) -> list[Chunk]:
    """Chunks of ``chunk_size`` trajectories (default: about :data:`CHUNK_SECONDS` of
    work on one core, a multiple of the kernel's block, and at least two per worker
    when the ensemble allows), the last one possibly shorter."""
    from ..model.system import LANES

    if chunk_size is None:
        per_core = CHUNK_SECONDS * STEPS_PER_SECOND / max(1, n_steps)
        chunk_size = max(LANES, int(per_core) // LANES * LANES)
        balanced = -(-n // (2 * max(1, workers)))  # two chunks per worker
        chunk_size = min(chunk_size, max(LANES, -(-balanced // LANES) * LANES))
    if chunk_size < 1:
        raise ParameterError(f"chunk size {chunk_size}: must be at least 1")
    return [Chunk(i, lo, min(n, lo + chunk_size)) for i, lo in enumerate(range(0, n, chunk_size))]


def run_chunk(spec: EnsembleSpec, threads: int | None = 1) -> dict[str, np.ndarray]:
    """The arrays of one chunk (``spec`` already cut to it): the task a worker runs."""
    return spec.run(threads=threads).arrays()


# -- executors --------------------------------------------------------------------------


class Executor:
    """Runs chunks; :meth:`run` yields ``(chunk, arrays)`` as each finishes."""

    workers: int = 1

    def run(self, spec: EnsembleSpec, chunks: Sequence[Chunk]) -> Iterator[tuple[Chunk, dict]]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class ThreadExecutor(Executor):
    """Chunks one after another in this process, each spread over ``threads`` threads."""

    def __init__(self, threads: int | None = None):
        self.threads = threads
        self.workers = 1

    def run(self, spec, chunks):
        for chunk in chunks:
            yield chunk, run_chunk(spec.part(chunk.lo, chunk.hi), threads=self.threads)


class ProcessExecutor(Executor):
    """A pool of ``workers`` fresh (spawned) processes, one chunk and one thread each."""

    def __init__(self, workers: int | None = None):
        self.workers = workers or available_threads()
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"))

    def run(self, spec, chunks):
        pending = {self._pool.submit(run_chunk, spec.part(c.lo, c.hi), 1): c for c in chunks}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    chunk = pending.pop(future)
                    yield chunk, future.result()
        finally:
            for future in pending:
                future.cancel()

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)


class DaskExecutor(Executor):
    """Chunks as tasks on a Dask cluster: ``tcp://HOST:PORT`` of a running scheduler, or
    ``local:N`` for a LocalCluster of N single-threaded worker processes started here.

    Each worker runs one chunk per thread on the calling thread of the task. A chunk
    whose worker is lost is rescheduled by the scheduler; a chunk that still fails is
    resubmitted up to :data:`MAX_ATTEMPTS` times.
    """

    def __init__(self, address: str):
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - depends on the installation
            raise BrakevibError("--dask needs the dask extra: pip install 'brakevib[dask]'") from None
        self._cluster = None
        if address.startswith("local:"):
            try:
                n = int(address.split(":", 1)[1])
            except ValueError:
                raise ParameterError(f"--dask {address!r}: expected local:N with N workers") from None
            if n < 1:
                raise ParameterError(f"--dask {address!r}: needs at least one worker")
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
            self.client = Client(self._cluster)
        elif address.startswith("tcp://"):
            try:
                self.client = Client(address, timeout=30)
            except OSError as exc:
                raise BrakevibError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        else:
            raise ParameterError(f"--dask {address!r}: expected tcp://HOST:PORT or local:N")
        info = self.client.scheduler_info()
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def run(self, spec, chunks):
        from distributed import as_completed

        token = f"{time.time_ns():x}"

        def submit(chunk: Chunk, attempt: int):
            return self.client.submit(run_chunk, spec.part(chunk.lo, chunk.hi), 1, pure=False,
                                      key=f"brakevib-chunk-{chunk.index}-{token}-{attempt}", retries=1)  # fmt: skip

        futures = {}
        for chunk in chunks:
            futures[submit(chunk, 0)] = (chunk, 0)
        queue = as_completed(list(futures))
        for future in queue:
            chunk, attempt = futures.pop(future)
            try:
                arrays = future.result()
            except BrakevibError:
                raise
            except Exception as exc:  # a lost worker (KilledWorker), a communication failure
                if attempt + 1 >= MAX_ATTEMPTS:
                    raise BrakevibError(f"chunk {chunk.index} failed {MAX_ATTEMPTS} times: {exc}") from None
                again = submit(chunk, attempt + 1)
                futures[again] = (chunk, attempt + 1)
                queue.add(again)
                continue
            future.release()
            yield chunk, arrays

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(dask: str | None = None, workers: int | None = None) -> Executor:
    """The executor the CLI asks for: Dask at ``dask``, else a process pool of
    ``workers`` (default: one per CPU), ``workers=0`` for this process's threads and
    ``workers=1`` for this process's calling thread (no pool to start)."""
    if dask:
        return DaskExecutor(dask)
    if workers is not None and workers < 0:
        raise ParameterError(f"--workers {workers}: must be 0 or more")
    if workers == 0:
        return ThreadExecutor()
    if workers == 1:
        return ThreadExecutor(threads=1)
    return ProcessExecutor(workers)


# -- a sweep ----------------------------------------------------------------------------


@dataclass
class SweepReport:
    """What :func:`run_sweep` did: chunks in all, computed now, found done in the store;
    ``steps``: the work computed now, in the spec's unit (:meth:`EnsembleSpec.work`: RK4
    steps; a map's CEA samples)."""

    chunks: int
    computed: int
    skipped: int
    seconds: float
    steps: int

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.seconds if self.seconds > 0 else math.nan


def run_sweep(
    spec: EnsembleSpec,
    executor: Executor | None = None,
    *,
    store=None,
    chunk_size: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[EnsembleResult, SweepReport]:
    """Run ``spec`` in chunks on ``executor`` (default: this process's threads).

    ``spec`` is an :class:`EnsembleSpec` or any work of that shape: ``size`` items,
    ``part(lo, hi)`` what a worker runs, whose ``run(threads)`` gives an object with
    ``arrays()``; ``plan(chunk_size, workers)`` its chunks, ``combine(parts)`` the whole
    result from the chunks' arrays, ``work(items)`` for the report (the UQ map's
    :class:`~brakevib.uq.chunked.MapSpec`).

    With a store (a :class:`~.store.SweepStore`, or another
    :class:`~.store.ChunkStore`), chunks the store records as done (and finds intact)
    are not run again, each finished chunk is written before the next result is taken,
    and the chunking is the store's. ``progress(fraction)`` is called after each chunk.
    Returns the whole result (read back from the store when there is one) and a
    :class:`SweepReport`.
    """
    executor = executor or ThreadExecutor()
    if store is not None:
        chunks = store.chunks()
        done = store.resume()
    else:
        chunks = spec.plan(chunk_size, executor.workers)
        done = set()
    todo = [c for c in chunks if c.index not in done]
    parts: dict[int, dict] = {}
    total = spec.size
    finished = sum(c.hi - c.lo for c in chunks if c.index in done)
    start = time.perf_counter()
    if progress is not None:
        progress(finished / total)
    for chunk, arrays in executor.run(spec, todo):
        if store is not None:
            store.write_chunk(chunk, arrays)
        else:
            parts[chunk.index] = arrays
        finished += chunk.hi - chunk.lo
        if progress is not None:
            progress(finished / total)
    seconds = time.perf_counter() - start
    if store is not None:
        result = store.result()
    else:
        result = spec.combine([parts[c.index] for c in sorted(chunks, key=lambda c: c.index)])
    report = SweepReport(chunks=len(chunks), computed=len(todo), skipped=len(chunks) - len(todo), seconds=seconds,
                         steps=spec.work(sum(c.hi - c.lo for c in todo)))  # fmt: skip
    return result, report
