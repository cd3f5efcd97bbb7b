"""Ensembles: many trajectories in one compiled call, distributed in chunks, stored as
they finish.

* :func:`run_ensemble` (:mod:`.run`) integrates a parameter matrix and initial states of
  any :class:`~brakevib.model.system.System`, reducing samples on the fly
  (:class:`Reducer`), with the SIMD kernels of :mod:`.kernel`;
* :class:`EnsembleSpec` and :func:`run_sweep` (:mod:`.executor`) cut an ensemble into
  chunks and run them in this process, on a local process pool or on a Dask cluster
  (:func:`make_executor`);
* :class:`~.store.SweepStore` (:mod:`.store`) writes each finished chunk into a Zarr
  store, so that a resumed sweep goes on where an interrupted one stopped;
* :func:`brakevib.sweep.ensemble.ensemble_sweep` builds, on these, the plain sweep of any
  system over one or two parameters that ``brakevib ensemble`` runs.

Every result is bit for bit independent of how the work is split.
"""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".executor": ("EnsembleSpec", "make_executor", "plan_chunks", "run_sweep"),
    ".run": ("EnsembleResult", "Reducer", "run_ensemble"),
})  # fmt: skip

__all__ = ["EnsembleResult", "EnsembleSpec", "Reducer", "make_executor", "plan_chunks", "run_ensemble", "run_sweep"]
