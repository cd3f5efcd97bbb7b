"""Compile every kernel into numba's disk cache ahead of use, on all cores.

``python -m brakevib.precompile [--jobs N]`` is what ``make install`` runs once per
install: each kernel declared with :func:`~brakevib.model.system.compiled_on_first_use`
that the cache does not hold yet is compiled exactly once, the kernels spread over ``N``
processes (numba compiles one function at a time per process), the slowest first. Without
it every command still works: it compiles what it uses on first use, and processes that
start together may then compile the same kernel each.
"""

from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys
import time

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
)
"""Modules whose kernels are compiled, in order of their compile time (largest first)."""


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


def _compile(kernels: list[tuple[str, str]]) -> None:
    for module_name, name in kernels:
        kernel = getattr(importlib.import_module(module_name), name)
        kernel.get_compile_result(kernel.declared_signature)


def precompile(jobs: int | None = None) -> int:
    """Compile the pending kernels over ``jobs`` processes (default: every core); returns
    how many were compiled. Raises ``RuntimeError`` if a compiling process fails."""
    kernels = pending_kernels()
    if not kernels:
        return 0
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(kernels)))
    shares = [kernels[i::jobs] for i in range(jobs)]  # round robin: the slow ensemble kernels spread out
    procs = [subprocess.Popen([sys.executable, "-c", f"from brakevib.precompile import _compile; _compile({share!r})"])
             for share in shares]  # fmt: skip
    failed = [p for p in procs if p.wait() != 0]
    if failed:
        raise RuntimeError(f"{len(failed)} of {len(procs)} compiling processes failed")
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
