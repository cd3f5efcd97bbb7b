"""Compile every kernel into numba's disk cache ahead of use, on all cores.

``python -m brakevib.precompile [--jobs N]`` is what ``make install`` runs once per
install: each kernel declared with :func:`~brakevib.model.system.compiled_on_first_use`
that the cache does not hold yet is compiled exactly once, the kernels handed out one at a
time to ``N`` processes (numba compiles one function at a time per process), each to the
first process that is free, the slowest first (:data:`ORDER`). Without it every command
still works: it compiles what it uses on first use, and processes that start together may
then compile the same kernel each.
"""

from __future__ import annotations

import argparse
import importlib
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

KERNEL_MODULES = (
    "brakevib.ensemble.kernel",  # the SIMD ensemble blocks: by far the slowest to compile
    "brakevib.ensemble.matrix",
    "brakevib.dynamics._kernels",
    "brakevib.integrate._event_kernel",
    "brakevib.integrate._stiff_kernels",
    "brakevib.integrate._switching_kernel",
    "brakevib.integrate.rk4",
    "brakevib.integrate.switching",  # the empty stand-in for a kernel the contacts lack
    "brakevib.model.brake.scalar",
    "brakevib.model.brake.stick",
    "brakevib.model.belt",
    "brakevib.model.lorenz",
    "brakevib.model.rossler",
    "brakevib.model.hopf",
    "brakevib.model.coupled",
    "brakevib.model.linear",
    "brakevib.model.matrix.modes",
    "brakevib.model.matrix.kernels",
    "brakevib.uq._kernels",
)
"""Modules whose kernels are compiled, in order of their compile time (largest first)."""

_ENSEMBLE = "brakevib.ensemble.kernel"
ORDER = (
    (_ENSEMBLE, "contact_ensemble"),  # compiles the switching step, which the two switching kernels below call
    (_ENSEMBLE, "_brake_tangent_stage"),
    (_ENSEMBLE, "_brake_stage"),
    (_ENSEMBLE, "brake_tangent_ensemble"),  # after its stage; compiles the tangent RK4 step, as the next its own
    (_ENSEMBLE, "brake_ensemble"),
    (_ENSEMBLE, "brake_switching_ensemble"),
    (_ENSEMBLE, "brake_switching_tangent_ensemble"),
    (_ENSEMBLE, "generic_ensemble"),
    ("brakevib.ensemble.matrix", "matrix_switching_ensemble"),  # after contact_ensemble: the switching step
    ("brakevib.ensemble.matrix", "matrix_ensemble"),
)
"""The ensemble kernels, the slowest (3 to 17 s of CPU time each, 90 of all kernels' 125),
first and in this order (the others follow in the order of :data:`KERNEL_MODULES`): each
finds the compiled functions it shares with another (not inlined: the switching step, the
brake's RK4 steps and stages) already in the cache, compiled by an earlier one, where two
processes that both lacked one would each compile it (10 s of CPU time for the switching
step, which the round robin of before compiled twice)."""


def pending_kernels() -> list[tuple[str, str]]:
    """``(module, name)`` of every declared kernel the disk cache does not hold yet."""
    from .model.system import is_cached

    out = []
    for module_name in KERNEL_MODULES:
        module = importlib.import_module(module_name)
        for name, value in vars(module).items():
            signature = getattr(value, "declared_signature", None)
            if signature is not None and value.__module__ == module_name and value._can_compile \
                    and not is_cached(value, signature):  # fmt: skip
                out.append((module_name, name))
    return out


def _compile(module_name: str, name: str) -> None:
    kernel = getattr(importlib.import_module(module_name), name)
    kernel.get_compile_result(kernel.declared_signature)


def precompile(jobs: int | None = None) -> int:
    """Compile the pending kernels over ``jobs`` processes (default: every core), in the
    order of :data:`ORDER`, each to the next free process; returns how many were compiled.
    Raises ``RuntimeError`` if a kernel fails to compile (or its process dies)."""
    rank = {kernel: i for i, kernel in enumerate(ORDER)}
    kernels = sorted(pending_kernels(), key=lambda kernel: rank.get(kernel, len(ORDER)))  # stable: the rest in turn
    if not kernels:
        return 0
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(kernels)))
    # fresh interpreters (not forks of this one, which holds numba): as before, one per job
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(_compile, *kernel) for kernel in kernels]  # taken in this order by the free ones
        failed = [kernel for kernel, future in zip(kernels, futures) if future.exception() is not None]
    if failed:
        raise RuntimeError(f"{len(failed)} of {len(kernels)} kernels failed to compile: {failed[0][0]}.{failed[0][1]} ...")
    return len(kernels)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m brakevib.precompile", description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=None, help="processes [default: every core]")
    args = parser.parse_args(argv)
    t = time.perf_counter()
    if not pending_kernels():
        return 0
    print("compiling kernels, once per install...", file=sys.stderr, flush=True)
    try:
        n = precompile(args.jobs)
    except RuntimeError as exc:
        print(f"brakevib.precompile: error: {exc}", file=sys.stderr)
        return 1
    print(f"{n} kernels compiled in {time.perf_counter() - t:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
