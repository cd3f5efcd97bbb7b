"""A basin run in one Zarr store that resumes: every pass of
:func:`~brakevib.basins.run.identify` in a sweep store of its own, the final Dataset
beside them.

Layout of ``basins.zarr`` (a Zarr v3 group, attribute ``format`` = :data:`FORMAT`):

* one :class:`~brakevib.ensemble.store.SweepStore` per pass, named by the pass's label
  (``pass0``, ``stability0``, ``extend1``, ..., the Lyapunov pass; ``critical0-pass0``,
  ... for the rounds of the critical disturbance), each written chunk by chunk by
  :func:`~brakevib.ensemble.executor.run_sweep`;
* ``basins``: the Dataset of :func:`~brakevib.basins.run.basins` (written by xarray,
  once every pass is done; :func:`open_basins` reads it back);
* ``branches``: where ``--plot`` drew them, the branches from continuation
  (:func:`~brakevib.basins.branches.branches`), so that the figure can be drawn again
  from the store alone (:func:`open_branches`);
* the root's attributes: the command's settings (``metadata``), ``passes`` (the labels
  in the order run) and ``complete`` (1 once ``basins`` is written).

Resuming (:meth:`BasinStore.open`) runs :func:`~brakevib.basins.run.basins` again with a
runner (:meth:`BasinStore.runner`) that opens each pass's store instead of creating it:
its fingerprint check refuses a store of another run, its chunks already done are not
computed again. The later passes' ensembles are made from the earlier passes' results
only, which the store gives back bit for bit, so they are the same ensembles as in the
uninterrupted run, and so is every number of the result.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from .._version import __version__
from ..errors import BrakevibError

FORMAT = "brakevib-basins/1"
DATASET = "basins"
"""The group of the final Dataset."""
BRANCHES = "branches"
"""The group of the branches a figure drew (:func:`~brakevib.basins.branches.branches`)."""


@dataclass
class PassReport:
    """What one pass did: its label and :class:`~brakevib.ensemble.executor.SweepReport`."""

    label: str
    trajectories: int
    chunks: int
    computed: int
    skipped: int
    seconds: float
    steps: int


@dataclass
class BasinStore:
    """The store of a basin run (module docstring); ``reports``: the passes run so far."""

    path: Path
    group: Any
    resuming: bool = False
    reports: list[PassReport] = field(default_factory=list)

    @classmethod
    def create(cls, path: str | Path, *, metadata: dict | None = None, overwrite: bool = False) -> "BasinStore":
        """A new, empty store (refusing to replace one unless ``overwrite``)."""
        from ..ensemble.store import new_group

        path = Path(path)
        group = new_group(path, "basins store", "use --resume to continue that run, or --overwrite to replace it",
                          overwrite)  # fmt: skip
        group.attrs.update({"format": FORMAT, "brakevib_version": __version__, "passes": [], "complete": 0,
                            "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                            "metadata": metadata or {}})  # fmt: skip
        return cls(path, group)

    @classmethod
    def open(cls, path: str | Path) -> "BasinStore":
        """Reopen a store to resume it (its passes are checked as they are met)."""
        from ..ensemble.store import open_group

        path = Path(path)
        return cls(path, open_group(path, FORMAT, "basins store"), resuming=True)

    @property
    def metadata(self) -> dict:
        return dict(self.group.attrs.get("metadata", {}))

    def runner(self, executor=None, *, chunk_size: int | None = None,
               progress: Callable[[str, float], None] | None = None) -> Callable:  # fmt: skip
        """The runner for :func:`~brakevib.basins.run.identify`: each pass (its label)
        through :func:`~brakevib.ensemble.executor.run_sweep` on ``executor`` into the
        sweep store named by the label, created (``chunk_size`` trajectories a chunk,
        default the engine's) or, when resuming and there, reopened; ``progress(label,
        fraction)`` after each chunk."""
        from ..ensemble.executor import ThreadExecutor, run_sweep
        from ..ensemble.store import SweepStore

        executor = executor or ThreadExecutor()

        def run(spec, label: str):
            path = self.path / label
            if self.resuming and (path / "zarr.json").exists():
                store = SweepStore.open(path, spec)
            else:
                store = SweepStore.create(path, spec, chunk_size=chunk_size, workers=executor.workers,
                                          metadata={"pass": label}, overwrite=self.resuming)  # fmt: skip
            if label not in self._passes():
                self.group.attrs["passes"] = self._passes() + [label]
            tick = None if progress is None else (lambda fraction: progress(label, fraction))
            result, report = run_sweep(spec, executor, store=store, progress=tick)
            self.reports.append(PassReport(label, spec.size, report.chunks, report.computed, report.skipped,
                                           report.seconds, report.steps))  # fmt: skip
            return result

        return run

    def _passes(self) -> list[str]:
        return list(self.group.attrs.get("passes", []))

    def write(self, ds, group: str = DATASET) -> None:
        """Write the final Dataset (group :data:`DATASET`, and then the store is complete)
        or the branches (:data:`BRANCHES`)."""
        import warnings

        with warnings.catch_warnings():  # the attractors' kinds: zarr v3 has no specified string dtype yet
            warnings.filterwarnings("ignore", message="The data type .* does not have a Zarr V3 specification")
            ds.to_zarr(str(self.path), group=group, mode="w", consolidated=False)
        if group == DATASET:
            self.group.attrs["complete"] = 1


def open_basins(path: str | Path, group: str = DATASET):
    """The basins Dataset of a finished store, in memory (``group`` :data:`BRANCHES`: the
    branches its figure drew); a store whose run did not finish is refused in one line
    (resume it)."""
    import xarray as xr

    store = BasinStore.open(path)
    if not int(store.group.attrs.get("complete", 0)):
        raise BrakevibError(f"store {path}: the basin run did not finish; resume it (--resume) to complete it")
    if group not in store.group:
        raise BrakevibError(f"store {path} holds no {group}")
    try:
        return xr.open_zarr(str(path), group=group, consolidated=False).load()
    except Exception as exc:
        from ..ensemble.store import _why

        raise BrakevibError(f"store {path}: its {group} Dataset cannot be read ({_why(exc)})") from None


def open_branches(path: str | Path):
    """The branches a finished store's figure drew (:func:`open_basins` of :data:`BRANCHES`)."""
    return open_basins(path, BRANCHES)
