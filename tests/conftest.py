"""Shared fixtures. Tests check numbers against independent results (analytic
solutions, a second integrator, conservation laws), never against the code's own output."""

from __future__ import annotations

import os
from pathlib import Path


def _one_blas_kernel_set() -> None:
    """OpenBLAS picks its kernels by CPU (DYNAMIC_ARCH) unless OPENBLAS_CORETYPE names
    them: on an AMD EPYC its Zen kernels, on an Intel Xeon its SkylakeX ones, and LAPACK's
    eigenvalues then differ in the last digits (up to 9e-14 relative; a continuation's
    amplitude by 7e-6, through its step control), so tests/pinned's numbers would hold on
    one kind of machine only. The tests run on OpenBLAS's Haswell kernels wherever the CPU
    has their AVX2 (every x86-64 server CPU since 2013), whatever the machine's own
    setting: the pinned numbers are theirs. Set before numpy is first imported."""
    try:
        with open("/proc/cpuinfo") as cpu:
            flags = next((line.split() for line in cpu if line.startswith("flags")), [])
    except OSError:
        return
    if {"avx2", "fma"} <= set(flags):
        os.environ["OPENBLAS_CORETYPE"] = "Haswell"


# the test workers fill the cores already: BLAS threads of their own would only contend
# (a 102 x 102 eigvals took 138 ms with them on a loaded 2-core machine, 4 ms without)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


_one_blas_kernel_set()

import pytest  # noqa: E402

from brakevib import BrakeParameters  # noqa: E402

SLOWEST_FIRST = (
    "test_readme.py", "test_docs.py", "study/test_study.py", "test_record.py", "ensemble/test_ensemble_store.py",
    "periodic/test_periodic_continuation.py", "explorer/test_explorer.py", "periodic/test_periodic_grazing_cubic.py",
    "test_startup.py", "dynamics/test_lyapunov_hopf.py", "ensemble/test_ensemble_dask.py",
    "ensemble/test_ensemble_orbits.py", "stability/test_stability_brake.py", "cli/test_cli_model.py",
)  # fmt: skip
"""The test files that take longest (5 to 75 s each in a 2-worker run), run first, in this
order, and the others after them as collected: ``make test``'s workers (``--dist loadfile
--no-loadscope-reorder``) take the files in this order, so that no long file starts last
while the other worker has run out of files."""


def pytest_collection_modifyitems(items):
    here = Path(__file__).parent
    rank = {name: i for i, name in enumerate(SLOWEST_FIRST)}

    def key(item):
        name = item.path.relative_to(here).as_posix() if item.path.is_relative_to(here) else ""
        return rank.get(name, len(SLOWEST_FIRST))

    items.sort(key=key)  # stable: in a file, and among the other files, the order stays


@pytest.fixture
def table1() -> BrakeParameters:
    return BrakeParameters.preset("table1")


def run_in_process(*args: str, cwd=None):
    """``brakevib ARGS`` through the console script's entry point
    (:func:`brakevib.cli.main.main`) in this process, in ``cwd``: its exit code and what it
    wrote (``returncode``, ``stdout``, ``stderr``, as ``subprocess.run`` gives them), the
    same code from ``main`` on without an interpreter's start-up."""
    import contextlib
    import io
    import os
    from types import SimpleNamespace

    from brakevib.cli.main import main

    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(list(args))
    finally:
        os.chdir(here)
    return SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


@pytest.fixture
def in_process():
    """:func:`run_in_process`, for a test to run commands in this process."""
    return run_in_process
