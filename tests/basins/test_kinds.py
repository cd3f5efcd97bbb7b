"""Kinds no cycle test shows: a strange attractor (the Lyapunov pass) and two equilibria
grouped apart, on the Lorenz system (sigma = 10, beta = 8/3); a torus (quasiperiodic)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakevib.basins import KINDS, Sampler, basin_settings, basins, summary
from brakevib.model import get_system

BOX = Sampler("box", (("x", -15.0, 15.0), ("y", -15.0, 15.0), ("z", 0.0, 40.0)), seed=0)


@pytest.fixture(scope="module")
def lorenz():
    return get_system("lorenz")


@pytest.fixture(scope="module")
def settings(lorenz):
    return basin_settings(lorenz, dt=0.01, duration=40.0, transient=10.0, max_duration=120.0)


def test_the_strange_attractor_is_chaotic(lorenz, settings):
    """rho = 28: every start ends on the strange attractor (largest exponent 0.906 > 0);
    its maxima never repeat, the Lyapunov pass tells it from a torus."""
    ds = basins(lorenz, None, {"rho": 28.0}, {}, BOX, 16, settings)
    kinds = np.array(KINDS)[ds["kind"].values[0]]
    assert set(kinds) <= {"chaotic", "undetermined"}
    assert (kinds == "chaotic").sum() >= 14
    assert np.all(ds["time"].values[0][kinds == "chaotic"] > settings.duration)  # they ran the Lyapunov pass


def test_two_equilibria_group_apart(lorenz, settings):
    """rho = 10: the stable foci C+- = (+-sqrt(beta (rho - 1)), +-sqrt(beta (rho - 1)), rho - 1)
    are two attractors of kind steady, each the equilibrium its members reach."""
    rho, beta = 10.0, 8.0 / 3.0
    ds = basins(lorenz, None, {"rho": rho}, {}, BOX, 16, settings)
    out = summary(ds)["basins"][0]["attractors"]
    assert [a["kind"] for a in out] == ["steady", "steady"]
    assert sum(a["count"] for a in out) == 16
    c = math.sqrt(beta * (rho - 1))
    ends = ds["final_state"].values[0]
    for a in out:
        mine = ends[ds["label"].values[0] == a["id"]]
        side = np.sign(mine[0, 0])
        assert mine == pytest.approx(np.tile([side * c, side * c, rho - 1], (len(mine), 1)), abs=1e-2)


def test_a_torus_is_quasiperiodic():
    """Two uncoupled stable cycles of frequencies 1 and sqrt(2) (a plug-in, torus_system.py):
    the sampled state's maxima never repeat and the largest exponent is zero."""
    from pathlib import Path

    torus = get_system(f"{Path(__file__).with_name('torus_system.py')}:TORUS")
    box = Sampler("box", (("u", -1.5, 1.5), ("y1", -1.5, 1.5), ("x2", -1.0, 1.0), ("y2", -1.0, 1.0)), seed=0)
    settings = basin_settings(torus, dt=0.05, duration=100.0, transient=20.0, max_duration=100.0)
    ds = basins(torus, None, {}, {}, box, 8, settings)
    (only,) = summary(ds)["basins"][0]["attractors"]
    assert only["kind"] == "quasiperiodic" and only["count"] == 8
    # on the torus u = x1 + c x2 with both radii 1 swings between -(1 + c) and 1 + c
    assert only["amplitude"] == pytest.approx(1.5, rel=1e-2)
