"""Fixtures of the matrix-model tests: the built-in brake and the same brake as a model
file (imported by the test files; a tests/model/conftest.py would shadow tests/conftest.py
for the files that import ``run_in_process`` from it)."""

from __future__ import annotations

from pathlib import Path

import pytest

from brakevib.model import get_system

PAPER = Path(__file__).resolve().parents[2] / "examples" / "paper-6dof.toml"


@pytest.fixture(scope="module")
def brake():
    return get_system("brake")


@pytest.fixture(scope="module")
def paper():
    return get_system(str(PAPER))
