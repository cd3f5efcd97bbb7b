"""The batched CEA of a large design in chunks: a probability map in chunks of its points,
a point in chunks of its samples; the work an executor runs, and the Zarr store each
finished chunk is written to, so that a large design survives and scales.

:func:`map_spec` checks a map and fixes its design: the system, the base values and
options, the samples of the joint law (the same at every point), the two axes;
:func:`point_spec` a point's. A :class:`MapSpec` (a :class:`PointSpec`) is that work as
:func:`~brakevib.ensemble.executor.run_sweep` takes it (a map's points in row-major order
over (second axis, first axis), a point's samples; ``part(lo, hi)`` what a worker runs),
so that the executors of ``brakevib ensemble`` run it (this process's threads, a process
pool, Dask) and a :class:`MapStore` (:class:`PointStore`), the generic
:class:`~brakevib.ensemble.store.ChunkStore` (checksums, damage reports, resume), keeps
it. A sample's verdict and least stable mode depend on its row alone (:mod:`.cea`), so
the results do not depend on the chunks, the executor, the workers or how often the run
was interrupted: bit for bit.

The store's fingerprint hashes the packed base vector (every base value and option),
the samples and the design's description (system, values, options, laws, correlation,
samples, method, seed, steady state, the axes); a store of another design is refused in
one line naming what differs.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping, Sequence

import numpy as np

from ..ensemble.executor import Chunk
from ..ensemble.store import ChunkStore
from ..errors import BrakevibError, ParameterError
from .cea import DEFAULT_STEADY, UQPoint, _draw, least_stable_of, sample_vectors, spectra, unstable_of
from .distributions import Joint

CHUNK_SAMPLES = 1 << 17
"""Sample analyses per chunk of a 12-state system: about 2 s on one core (the brake's
17 us a sample); scaled by (12 / states)^3 for other systems."""


@dataclass(frozen=True)
class MapResult:
    """Per point of a map (row-major over (second axis, first axis)): the unstable
    samples' count and the mean over the samples of the largest real part."""

    unstable_count: np.ndarray
    mean_max_real: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        return {"unstable_count": self.unstable_count, "mean_max_real": self.mean_max_real}


@dataclass(frozen=True)
class PointResult:
    """Per sample of a point: unstable (1) or not, the least stable mode's growth rate
    (largest real part), frequency and damping ratio, and every eigenvalue."""

    unstable: np.ndarray
    growth_rate: np.ndarray
    frequency: np.ndarray
    damping_ratio: np.ndarray
    eigenvalues: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in ("unstable", "growth_rate", "frequency", "damping_ratio",
                                                       "eigenvalues")}  # fmt: skip


@dataclass(frozen=True)
class SampledWork:
    """What a map and a point share: the samples ``X`` (SI) of the uncertain quantities
    ``names`` at the base ``values`` and ``options`` (``base``: their packed vector, for
    the fingerprint), items ``lo:hi`` (None: to the end). A chunk packs its parameter
    vectors itself (:func:`~brakevib.uq.cea.sample_vectors`): a matrix model's vectors are
    large, its samples small."""

    system: str
    base: np.ndarray
    X: np.ndarray
    names: tuple[str, ...]
    values: dict[str, float]
    options: dict[str, Any]
    dimension: int
    steady: str = DEFAULT_STEADY
    design: dict = field(default_factory=dict)
    """What determines the results, described (for a store's fingerprint and its refusals)."""
    lo: int = 0
    hi: int | None = None

    ITEM: ClassVar[str] = "item"
    RESULT: ClassVar[type] = MapResult

    def items(self) -> int:
        """Items of the whole work."""
        raise NotImplementedError

    def analyses(self) -> int:
        """Sample analyses (a linearisation and an eigenvalue problem each) an item costs."""
        raise NotImplementedError

    def arrays(self) -> dict[str, tuple]:
        """Each result array: (dtype, fill value of an item not computed, trailing shape)."""
        raise NotImplementedError

    @property
    def size(self) -> int:
        return (self.items() if self.hi is None else self.hi) - self.lo

    @property
    def samples(self) -> int:
        return int(self.X.shape[0])

    def part(self, lo: int, hi: int):
        return replace(self, lo=self.lo + lo, hi=self.lo + hi)

    def plan(self, chunk_size: int | None = None, workers: int = 1) -> list[Chunk]:
        """Chunks of ``chunk_size`` items (default: about :data:`CHUNK_SAMPLES` sample
        analyses, and at least two chunks per worker when the work allows)."""
        n = self.size
        if chunk_size is None:
            per_chunk = CHUNK_SAMPLES * (12 / max(self.dimension, 1)) ** 3 / self.analyses()
            chunk_size = max(1, min(int(per_chunk), -(-n // (2 * max(1, workers)))))
        if chunk_size < 1:
            raise ParameterError(f"--chunk-size {chunk_size}: must be at least 1")
        return [Chunk(i, lo, min(n, lo + chunk_size)) for i, lo in enumerate(range(0, n, chunk_size))]

    def combine(self, parts: Sequence[dict[str, np.ndarray]]):
        return self.RESULT(**{name: np.concatenate([p[name] for p in parts]) for name in self.arrays()})

    def work(self, items: int) -> int:
        """Sample analyses of that many items."""
        return items * self.analyses()

    def fingerprint(self) -> str:
        h = hashlib.sha256()
        h.update(self.system.encode())
        for a in (self.base, self.X):
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
            h.update(str(a.shape).encode())
        for name, values in getattr(self, "axes", ()):
            h.update(name.encode())
            h.update(np.ascontiguousarray(values, dtype=float).tobytes())
        h.update(json.dumps(self.design, sort_keys=True, default=str).encode())
        return h.hexdigest()


@dataclass(frozen=True)
class PointSpec(SampledWork):
    """A point's samples as chunked work: samples ``lo:hi``, each through
    :func:`~brakevib.uq.cea.spectra`."""

    ITEM: ClassVar[str] = "sample"
    RESULT: ClassVar[type] = PointResult

    def items(self) -> int:
        return self.samples

    def analyses(self) -> int:
        return 1

    def arrays(self) -> dict[str, tuple]:
        return {"unstable": ("int8", -1, ()), "growth_rate": ("float64", np.nan, ()),
                "frequency": ("float64", np.nan, ()), "damping_ratio": ("float64", np.nan, ()),
                "eigenvalues": ("complex128", np.nan, (self.dimension,))}  # fmt: skip

    def run(self, threads: int | None = None) -> PointResult:
        from ..model import get_system

        system = get_system(self.system)
        X = self.X[self.lo : self.lo + self.size]
        lam = spectra(system, sample_vectors(system, self.values, self.options, self.names, X), steady=self.steady,
                      threads=threads)  # fmt: skip
        return PointResult(unstable_of(lam).astype(np.int8), *least_stable_of(lam), lam)

    def point(self, result: PointResult, level: float = 0.95) -> UQPoint:
        """The :class:`~brakevib.uq.cea.UQPoint` of the whole point's ``result``."""
        from ..analysis.proportions import wilson_interval

        unstable = result.unstable.astype(bool)
        k, n = int(unstable.sum()), self.samples
        low, high = wilson_interval(k, n, level)
        return UQPoint(k / n, (float(low), float(high)), n, k, level, self.design["method"], self.design["seed"],
                       self.names, self.X, unstable, result.growth_rate, result.frequency, result.damping_ratio,
                       result.eigenvalues)  # fmt: skip


@dataclass(frozen=True)
class MapSpec(SampledWork):
    """A probability map as chunked work: points ``lo:hi`` of the grid ``axes`` = ((name,
    SI values), (name, SI values)), each the parameter vectors of the samples at the
    first point with the axes' packed fields set (every row by the builder where it
    derives more from them)."""

    axes: tuple = ()

    ITEM: ClassVar[str] = "point"
    RESULT: ClassVar[type] = MapResult

    @property
    def shape(self) -> tuple[int, int]:
        return self.axes[1][1].size, self.axes[0][1].size

    def items(self) -> int:
        return self.shape[0] * self.shape[1]

    def analyses(self) -> int:
        return self.samples

    def arrays(self) -> dict[str, tuple]:
        return {"unstable_count": ("int64", -1, ()), "mean_max_real": ("float64", np.nan, ())}

    def run(self, threads: int | None = None) -> MapResult:
        """The points ``lo:hi``, one after another, each point's samples on ``threads``
        threads (:func:`~brakevib.uq.cea.spectra`)."""
        from ..ensemble.run import blas_on_one_thread
        from ..model import get_system

        system = get_system(self.system)
        (name1, values1), (name2, values2) = self.axes
        # an axis of the tail (a matrix entry) is written by the builder: every point is built
        index1, index2 = ([] if q.tail else [system.parameter_names.index(f) for f in q.fields]
                          for q in map(system.quantity, (name1, name2)))  # fmt: skip
        n1 = values1.size
        hi = self.lo + self.size
        count = np.empty(hi - self.lo, dtype=np.int64)
        mean = np.empty(hi - self.lo)
        first_sample = dict(zip(self.names, map(float, self.X[0])))
        P0 = sample_vectors(system, self.values, self.options, self.names, self.X)
        with blas_on_one_thread():  # once for the chunk: each point's spectra nest in it
            for k in range(self.lo, hi):
                i, j = divmod(k, n1)
                a, b = float(values1[j]), float(values2[i])
                here = dict(self.values, **{name1: a, name2: b})
                P = P0.copy()
                P[:, index1] = a
                P[:, index2] = b
                first = system.vector({**here, **first_sample}, **self.options)
                if not np.array_equal(first, P[0]):  # a builder that derives more from the axes: every row by it
                    P = sample_vectors(system, here, self.options, self.names, self.X)
                lam = spectra(system, P, steady=self.steady, threads=threads)
                count[k - self.lo] = int(unstable_of(lam).sum())
                mean[k - self.lo] = float(np.mean(np.max(lam.real, axis=1)))
        return MapResult(count, mean)


def map_spec(system, varies: Sequence[tuple[str, Sequence[float]]], values: Mapping[str, float] | None,
             options: Mapping[str, Any] | None, joint: Joint, samples: int = 4096, method: str = "sobol",
             seed: int | None = 0, *, X: np.ndarray | None = None, steady: str = DEFAULT_STEADY) -> MapSpec:  # fmt: skip
    """The map of :func:`~brakevib.uq.cea.probability_map` as a :class:`MapSpec`
    (``varies`` in user units), checked: two different quantities, neither uncertain,
    every axis value within its quantity's bounds."""
    if len(varies) != 2:
        raise ParameterError(f"a probability map varies two quantities, got {len(varies)}")
    (name1, values1), (name2, values2) = varies
    q1, q2 = (system.quantity(getattr(name, "name", name)) for name in (name1, name2))
    if q1.name == q2.name:
        raise ParameterError(f"map over {name1} twice: give two quantities")
    for q in (q1, q2):
        if q.name in joint.names:
            raise ParameterError(f"{q.name} is both uncertain and a map axis: choose one")
    user = [np.asarray(values1, dtype=float), np.asarray(values2, dtype=float)]
    si = []
    for q, shown in zip((q1, q2), user):
        si.append(np.array([q.to_si(float(v)) for v in shown]))
        for v in si[-1]:
            q.check(float(v))
    axes = {q1.name: float(si[0][0]), q2.name: float(si[1][0])}
    fields = _sampled(system, values, axes, options, joint, samples, method, seed, X, steady)
    fields["design"]["map"] = {q1.name: user[0].tolist(), q2.name: user[1].tolist()}
    return MapSpec(**fields, axes=((q1.name, si[0]), (q2.name, si[1])))


def point_spec(system, values: Mapping[str, float] | None, options: Mapping[str, Any] | None, joint: Joint,
               samples: int = 4096, method: str = "sobol", seed: int | None = 0, *, X: np.ndarray | None = None,
               steady: str = DEFAULT_STEADY) -> PointSpec:  # fmt: skip
    """The point of :func:`~brakevib.uq.cea.probability_unstable` as a :class:`PointSpec`."""
    return PointSpec(**_sampled(system, values, {}, options, joint, samples, method, seed, X, steady))


def _sampled(system, values, at: dict, options, joint: Joint, samples, method, seed, X, steady) -> dict:
    """The fields of a :class:`SampledWork` (the base values ``values`` and ``at``), its
    samples drawn and checked against their quantities' bounds."""
    how = method if X is None else "given"
    X = _draw(joint, samples, method, seed, X)
    base = {**dict(values or {}), **at}
    built = {k: v for k, v in (options or {}).items() if v is not None}
    sample_vectors(system, base, built, joint.names, X)  # every sample within its quantity's bounds: one error
    law = joint.to_dict()
    design = {
        "system": system.spec,
        "values": {k: float(v) for k, v in sorted((values or {}).items())},
        "options": {k: v.describe() if hasattr(v, "describe") else v for k, v in sorted(built.items())},
        "distributions": [m["describe"] for m in law["marginals"]],
        "correlation": law["correlation"],
        "samples": int(X.shape[0]),
        "method": how,
        "seed": None if seed is None else int(seed),
        "steady": steady,
    }
    return dict(system=system.spec, base=system.vector(base, **built), X=X, names=tuple(joint.names), values=base,
                options=built, dimension=system.dimension, steady=steady, design=design)  # fmt: skip


def map_dataset(system, spec: MapSpec, result: MapResult, level: float = 0.95, attrs: Mapping[str, Any] | None = None):
    """The map's ``xarray.Dataset`` (dims (second, first), as
    :func:`~brakevib.stability.maps.stability_map`'s): ``probability``, ``ci_low``,
    ``ci_high`` (Wilson, at ``level``), ``unstable_count``, ``mean_max_real``; the axes
    in their user units."""
    import xarray as xr

    from .._version import __version__
    from ..analysis.proportions import wilson_interval

    (name1, _), (name2, _) = spec.axes
    q1, q2 = system.quantity(name1), system.quantity(name2)
    values1, values2 = (np.asarray(spec.design["map"][n], dtype=float) for n in (name1, name2))
    n = spec.samples
    count = result.unstable_count.reshape(spec.shape)
    mean_re = result.mean_max_real.reshape(spec.shape)
    low, high = wilson_interval(count, n, level)
    dims = (q2.name, q1.name)
    data = {
        "probability": (dims, count / n, {"units": "", "long_name": "probability that steady sliding is unstable"}),
        "ci_low": (dims, low, {"units": "", "long_name": f"{level:.0%} Wilson interval, low end"}),
        "ci_high": (dims, high, {"units": "", "long_name": f"{level:.0%} Wilson interval, high end"}),
        "unstable_count": (dims, count, {"units": "", "long_name": "unstable samples"}),
        "mean_max_real": (dims, mean_re, {"units": system.rate_unit,
                                          "long_name": "mean over the samples of the largest real part"}),
    }  # fmt: skip
    coords = {
        q1.name: (q1.name, values1, {"units": q1.display_unit, "long_name": q1.long_name or q1.name}),
        q2.name: (q2.name, values2, {"units": q2.display_unit, "long_name": q2.long_name or q2.name}),
    }
    seed = spec.design["seed"]
    base = {"system": system.spec, "samples": n, "method": spec.design["method"],
            "seed": -1 if seed is None else seed, "level": level, "uncertain": list(spec.names),
            "distributions": list(spec.design["distributions"]), "brakevib_version": __version__}  # fmt: skip
    return xr.Dataset(data, coords=coords, attrs={**base, **dict(attrs or {})})


class UQStore(ChunkStore):
    """A Zarr store of a UQ design's results (:class:`SampledWork`) item by item, in
    chunks of the work's chunks, with the generic bookkeeping of
    :class:`~brakevib.ensemble.store.ChunkStore`; the design in the attribute
    ``design``. The finished Dataset goes into a group of it
    (:func:`~brakevib.ensemble.store.write_group`)."""

    REQUIRED = (("design", dict), ("samples", int))
    RESULT: type = MapResult

    @staticmethod
    def fingerprint_of(spec: SampledWork) -> str:
        return spec.fingerprint()

    @classmethod
    def create(cls, path: str | Path, spec: SampledWork, *, chunk_size: int | None = None, workers: int = 1,
               metadata: dict[str, Any] | None = None, overwrite: bool = False):  # fmt: skip
        chunks = spec.plan(chunk_size, workers)
        n = spec.size
        results = {name: ((n, *trailing), dtype, fill, (spec.ITEM, *("mode",) * len(trailing)))
                   for name, (dtype, fill, trailing) in spec.arrays().items()}  # fmt: skip
        axes = spec.design.get("map", {})
        grid = {name: axes[name] for name in reversed(list(axes))}  # the last varies fastest
        attributes = {"system": spec.system, "design": spec.design, "samples": spec.samples,
                      "results": list(spec.arrays())}  # fmt: skip
        return cls._new(path, spec, chunks, results, grid=grid, attributes=attributes, metadata=metadata,
                        overwrite=overwrite,
                        instead="use --resume to continue it, or --overwrite to replace it")  # fmt: skip

    def _refuse_another(self, spec: SampledWork) -> None:
        there = self.attrs.get("design") or {}
        differ = [key for key in spec.design if there.get(key) != spec.design[key]]
        what = "; ".join(f"{key} {_short(key, there.get(key))} there, {_short(key, spec.design[key])} here"
                         for key in differ)  # fmt: skip
        raise BrakevibError(f"store {self.path} holds another design ({what or 'other parameter vectors'}); run "
                            "without --resume into a new store, or --overwrite it")  # fmt: skip

    def result(self):
        """The :attr:`RESULT` of the items done (the others hold the fill values)."""
        return self.RESULT(**self.result_arrays())


class MapStore(UQStore):
    """A probability map's store (:class:`MapSpec`): ``unstable_count`` and
    ``mean_max_real`` point by point (row-major over (second axis, first axis)), the axes
    as ``grid_*``; the map's Dataset in the group ``map``."""

    FORMAT = "brakevib-uq-map/1"
    WHAT = "uq map store"
    COUNT = "n_points"
    ITEMS = "points"
    RESULT = MapResult


class PointStore(UQStore):
    """A point's store (:class:`PointSpec`): each sample's verdict, least stable mode and
    eigenvalues; the samples' Dataset in the group ``samples``."""

    FORMAT = "brakevib-uq-point/1"
    WHAT = "uq point store"
    COUNT = "n_samples"
    ITEMS = "samples"
    RESULT = PointResult


def _short(key: str, value) -> str:
    """A design's entry for a one-line message: an axis as its range and count."""
    if key == "map" and isinstance(value, dict):
        return ", ".join(f"{name} {v[0]:g}..{v[-1]:g} ({len(v)} values)" if isinstance(v, list) and v and
                         all(isinstance(x, (int, float)) for x in v) else f"{name} {v}" for name, v in value.items())
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else text[:57] + "..."


def run_chunked(spec: SampledWork, executor=None, *, store: str | Path | None = None, resume: bool = False,
                overwrite: bool = False, chunk_size: int | None = None, threads: int | None = None,
                progress: Callable[[float], None] | None = None, metadata: dict[str, Any] | None = None):  # fmt: skip
    """Run ``spec`` (a :class:`MapSpec` or a :class:`PointSpec`) in chunks on ``executor``
    (default: this process's ``threads``), into the Zarr ``store`` when given (created,
    or reopened and checked with ``resume``: only the chunks not in it are computed);
    ``progress(fraction)`` after each chunk. Returns (its :class:`MapResult` or
    :class:`PointResult`, the :class:`~brakevib.ensemble.executor.SweepReport`)."""
    from ..ensemble.executor import ThreadExecutor, run_sweep

    executor = executor or ThreadExecutor(threads)
    kind = store_kind(spec)
    kept = None
    if store is not None:
        if resume:
            kept = kind.open(store, spec)
        else:
            kept = kind.create(store, spec, chunk_size=chunk_size, workers=executor.workers, metadata=metadata,
                               overwrite=overwrite)  # fmt: skip
    elif resume:
        raise ParameterError("--resume needs the store to continue: -o STORE.zarr")
    return run_sweep(spec, executor, store=kept, chunk_size=chunk_size, progress=progress)


def store_kind(spec: SampledWork) -> type[UQStore]:
    """The store of a map or of a point."""
    return MapStore if isinstance(spec, MapSpec) else PointStore
