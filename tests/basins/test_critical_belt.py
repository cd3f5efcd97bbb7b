"""The critical disturbance through stick-slip: the belt with the decaying law at 3.5 m/s
(bistable, docs/periodic.md), run with the ``auto`` switching, against the unstable
cycle shot independently (basins/cycles.py): along each direction the basin ends where
the ray from steady sliding meets the cycle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from basin_fixtures import DECAYING_BELT

from brakevib.basins import basin_settings
from brakevib.basins.critical import critical_disturbance, search_directions
from brakevib.basins.cycles import unstable_cycle
from brakevib.model import get_system
from brakevib.model.friction import FrictionLaw
from brakevib.stability import StabilityProblem

SPEED = 3.5


@pytest.fixture(scope="module")
def belt_case():
    belt = get_system("belt")
    values = {**DECAYING_BELT, "belt_speed": SPEED}
    p = belt.vector(values, friction=FrictionLaw.of("decaying", "auto"))
    cycle = unstable_cycle(StabilityProblem(belt, values, friction="decaying"))
    # as the image's: decay seen over 17.5 s halves, starts near the cycle extended (dt: test_belt_basin_image.py)
    settings = basin_settings(belt, dt=0.05, duration=45.0, transient=10.0, max_duration=240.0)
    return belt, p, cycle, settings


def crossing(cycle, z_eq, direction):
    """Where the ray z_eq + r d (r > 0) meets the cycle (star-shaped about z_eq; the belt's
    scale is one): the radius of the cycle's polygon at the ray's angle."""
    rel = cycle.states - z_eq
    angle, radius = np.arctan2(rel[:, 1], rel[:, 0]), np.hypot(rel[:, 0], rel[:, 1])
    order = np.argsort(angle)
    return float(np.interp(math.atan2(direction[1], direction[0]), angle[order], radius[order], period=2 * np.pi))


@pytest.mark.parametrize("how", [dict(direction="q"), dict(directions=0, plane=4)], ids=["q", "mode-plane"])
def test_the_basin_ends_on_the_unstable_cycle(belt_case, how):
    belt, p, cycle, settings = belt_case
    assert np.array_equal(belt.scale(p), np.ones(2))
    z_eq = belt.steady_state(p)
    c = critical_disturbance(belt, p, settings, max_radius=4.5, rtol=1e-3, **how)
    assert c.status == "found" and c.converged
    rays = search_directions(belt, p, how.get("direction"), directions=how.get("directions", 16),
                             plane=how.get("plane", 8))  # fmt: skip
    each = [crossing(cycle, z_eq, d) for d in rays]
    k = int(np.argmin(each))
    assert np.allclose(c.direction, rays[k])  # the direction whose ray meets the cycle first
    lo, hi = c.bracket
    assert lo < each[k] < hi and hi - lo <= 1e-3 * hi  # radius measured 3e-5 (q), 1.2e-5 (mode plane) from the crossing


def test_along_the_belt_speed_zero_below_the_hopf_point_none_past_the_fold(belt_case):
    """One sweep (all speeds a round in one ensemble): 2 m/s, below the Hopf point
    (2.24866 m/s), steady sliding is unstable: radius 0; 5.5 m/s, past the fold at grazing
    (4.9968 m/s), no cycle is left and nothing leaves the basin: none; 2.3 m/s, just past
    the Hopf point, steady sliding decays at 1e-3 1/s and the cycle repels at 2e-3 1/s:
    no run of 240 s decides the starts near the cycle, and the bracket says so, holding
    the cycle's crossing."""
    from brakevib.basins.critical import critical_disturbances

    belt, _, _, settings = belt_case
    law = FrictionLaw.of("decaying", "auto")
    P = np.array([belt.vector({**DECAYING_BELT, "belt_speed": v}, friction=law) for v in (2.0, 2.3, 5.5)])
    below, near, past = critical_disturbances(belt, P, settings, direction="q", max_radius=5.5, rtol=1e-3)
    assert below.status == "unstable" and below.radius == 0.0
    assert past.status == "none" and past.converged and past.bracket == (5.5, math.inf)
    assert near.status == "found" and not near.converged
    values = {**DECAYING_BELT, "belt_speed": 2.3}
    cycle = unstable_cycle(StabilityProblem(belt, values, friction="decaying"))
    lo, hi = near.bracket
    assert lo < crossing(cycle, belt.steady_state(P[1]), near.direction) < hi


def test_a_start_leaving_the_unstable_cycle_is_told_from_one_reaching_a_cycle():
    from brakevib.basins.critical import leaving_a_cycle

    k = np.arange(8)
    assert leaving_a_cycle(1.0 + 1e-4 * 1.05**k)  # off a repelling cycle (multiplier 1.05)
    assert leaving_a_cycle(1.0 - 1e-4 * 1.05**k)
    assert not leaving_a_cycle(1.0 + 1e-4 * 0.95**k)  # onto an attracting one
    assert not leaving_a_cycle(1.0 + 1e-12 * np.array([0, 1, -1, 2, 0, 1, 1, -2]))  # on it, rounding only
    assert not leaving_a_cycle(np.array([1.0, 1.0 + 1e-4]))  # one difference shows no trend
