"""Shared fixtures. Tests check numbers against independent results (analytic
solutions, a second integrator, conservation laws), never against the code's own output."""

from __future__ import annotations

import os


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
