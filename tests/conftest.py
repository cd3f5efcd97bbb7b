"""Shared fixtures. Tests check numbers against independent results (analytic
solutions, a second integrator, conservation laws), never against the code's own output."""

from __future__ import annotations

import pytest

from brakevib import BrakeParameters


@pytest.fixture
def table1() -> BrakeParameters:
    return BrakeParameters.preset("table1")
