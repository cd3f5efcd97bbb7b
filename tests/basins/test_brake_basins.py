"""The brake's basins across its bistable band (decaying law, delta = 0.05 s/m, 30 km/h):
the stick-slip cycle attracts only above the fold at grazing, steady sliding only below
the Hopf point, each within 50 N (the spacing of the issue's 41-value sweep) of where
continuation puts them. Through :func:`brakevib.basins.run.basins` with the brake's own
defaults (step, durations, the disturbance of its descriptor)."""

from __future__ import annotations

import numpy as np
import pytest

from brakevib.basins.attractors import KINDS
from brakevib.basins.run import basin_settings, basins
from brakevib.basins.sampling import Sampler, sample_states
from brakevib.model import get_system
from brakevib.model.friction import FrictionLaw
from brakevib.stability.onset import critical_value
from brakevib.stability.problem import BrakeProblem

SPACING = 50.0
"""N: the spacing of the issue's sweep, pressure = 9000:11000:41."""
FOLD = 9706.61
"""N: the fold of the cycles at grazing, from ``continuation --from-hopf`` through grazing
(docs/periodic.md; tests/periodic/test_periodic_continuation.py computes it, 9706.6 +- 0.5,
in 8 s: too dear to repeat here). Its cycle's x2 half-range is 4.81e-3 m."""
GRAZING_AMPLITUDE = 4.81e-3
SAMPLES = 16


def fractions(pressures, radius: float, samples: int = SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """(kind codes (value, sample), the initial states' scaled distances from steady sliding)
    of ``samples`` disturbances per pressure in the least stable mode's plane."""
    system = get_system("brake")
    law = FrictionLaw.of("decaying", "auto", delta=0.05)  # auto: stick/slip switching
    sampler = Sampler(kind=system.settings.disturbance_kind, radius=radius)
    ds = basins(system, (system.quantity("pressure"), np.asarray(pressures)), {"speed": 30 / 3.6}, {"friction": law},
                sampler, samples, basin_settings(system))  # fmt: skip
    p = [system.vector({"pressure": v, "speed": 30 / 3.6}, friction=law) for v in pressures]
    distance = np.array([np.linalg.norm((ds.initial_state.values[k] - system.steady_state(p[k])) / system.scale(p[k]),
                                        axis=1) for k in range(len(pressures))])  # fmt: skip
    return ds.kind.values, distance


def counts(kinds: np.ndarray) -> dict:
    return {KINDS[c]: int(np.sum(kinds == c)) for c in np.unique(kinds)}


@pytest.fixture(scope="module")
def hopf():
    problem = BrakeProblem(friction=FrictionLaw.of("decaying", "sgn", delta=0.05))
    return critical_value(problem, "pressure", 9000, 11000, fixed={"speed": 30}).critical_value


def contact_forces(system, p: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """(n, 2) normal contact forces N1 = k12 (y1 - y2) + c12 (dy1 - dy2), N3 = k23 (y2 - y3)
    + c23 (dy2 - dy3) [N] at states Z (docs/model.md), compression positive."""
    par = dict(zip(system.parameter_names, p))
    y = {name: Z[:, system.state_names.index(name)] for name in ("y1", "y2", "y3", "dy1", "dy2", "dy3")}
    return np.stack([par["k12"] * (y["y1"] - y["y2"]) + par["c12"] * (y["dy1"] - y["dy2"]),
                     par["k23"] * (y["y2"] - y["y3"]) + par["c23"] * (y["dy2"] - y["dy3"])], axis=1)  # fmt: skip


def test_the_brakes_default_disturbances_keep_the_pads_pressed_and_reach_past_the_grazing_cycle():
    """The brake's default disturbances (the least stable mode's plane, radius 6e-3) leave
    the contact forces at steady sliding's and reach the grazing cycle's x2 half-range; an
    isotropic Gaussian of that size in the scaled norm (the ``around`` sampler) would pull
    the pads off the disc (tensile forces of 1e5 N)."""
    system = get_system("brake")
    p = system.vector({"pressure": FOLD + SPACING, "speed": 30 / 3.6}, friction=FrictionLaw.of("decaying", delta=0.05))
    run = system.settings
    steady = contact_forces(system, p, system.steady_state(p)[None, :])[0]
    Z = sample_states(system, p, Sampler(kind=run.disturbance_kind, radius=run.disturbance), 200)
    assert np.abs(contact_forces(system, p, Z) - steady).max() < 1e-3 * steady.min()
    reach = np.abs(Z[:, system.state_names.index("x2")] - system.steady_state(p)[system.state_names.index("x2")])
    assert reach.max() > GRAZING_AMPLITUDE
    isotropic = sample_states(system, p, Sampler(kind="around", radius=run.disturbance), 200)
    assert contact_forces(system, p, isotropic).min() < -5 * steady.min()


def test_stick_slip_attracts_above_the_fold_at_grazing_only():
    """50 N below the fold every disturbance of the brake's default size decays to steady
    sliding; 50 N above it the ones outside the unstable cycle stick and slip, the ones
    inside it, the nearer ones, slide."""
    system = get_system("brake")
    kinds, distance = fractions([FOLD - SPACING, FOLD + SPACING], system.settings.disturbance)
    below, above = kinds
    assert counts(below) == {"steady": SAMPLES}, counts(below)
    stick, steady = above == KINDS.index("stick-slip"), above == KINDS.index("steady")
    assert stick.sum() >= 3 and steady.sum() >= 3 and stick.sum() + steady.sum() == SAMPLES, counts(above)
    # the unstable cycle separates them: every steady start nearer than every stick-slip one,
    # and inside the grazing cycle, the largest the unstable cycle gets
    assert distance[1][steady].max() < distance[1][stick].min()
    assert distance[1][steady].max() < GRAZING_AMPLITUDE


@pytest.fixture(scope="module")
def hopf_band(hopf):
    """Kinds 50 N below and 50 N above the Hopf point, of disturbances up to 2e-3 (the
    unstable cycle there is about 1.3 mm: a third of them inside it, 7 of 24 measured)."""
    return fractions([hopf - SPACING, hopf + SPACING], 2e-3, samples=12)[0]


def test_the_hopf_point_is_the_documented_one(hopf):
    assert hopf == pytest.approx(10385.70, abs=0.01)


def test_steady_sliding_attracts_50_N_below_the_hopf_point(hopf_band):
    """Small disturbances decay there, at 0.085 1/s at most (critical slowing down): too
    slowly for the regime rule between two records 1.5 s apart, but the slow-decay rule of
    :mod:`brakevib.basins.run` (step 5) tells them within the brake's longest run (6 s)."""
    below = hopf_band[0]
    assert np.sum(below == KINDS.index("steady")) >= 1, counts(below)


def test_steady_sliding_attracts_nothing_50_N_above_the_hopf_point(hopf_band):
    """Every disturbance grows there (slowly, at 0.085 1/s near steady sliding): none is
    steady, and none is taken for a smooth cycle (no smooth cycle exists above the Hopf
    point: the branch leaves it towards lower pressure, docs/periodic.md); members still
    growing after the brake's longest run are undetermined."""
    above = hopf_band[1]
    assert set(np.unique(above)) <= {KINDS.index("stick-slip"), KINDS.index("undetermined")}, counts(above)
