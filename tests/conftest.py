"""Shared fixtures. Tests check numbers against independent results (analytic
solutions, a second integrator, conservation laws), never against the code's own output."""

from __future__ import annotations

import pytest

from brakevib import BrakeParameters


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
