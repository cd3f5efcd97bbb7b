"""The unstable cycle that bounds steady sliding's basin (basins/cycles.py): the Hopf
normal form's in closed form, and the belt's against the event-driven flow that
``brakevib periodic-orbit`` shoots on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakevib.basins.cycles import unstable_cycle
from brakevib.errors import ParameterError
from brakevib.model import get_system
from brakevib.model.hopf import SUBCRITICAL
from brakevib.stability import StabilityProblem

BELT_DECAYING = {"c": 0.05, "mu_s": 1.0, "delta": 3.0}
"""docs/periodic.md: Hopf at 2.24866 m/s (subcritical), the unstable cycle grazes at 4.9968 m/s."""


@pytest.mark.parametrize("mu", [-0.2, -0.01])
def test_hopf_normal_form_radius_and_multiplier_in_closed_form(mu):
    orbit = unstable_cycle(StabilityProblem(get_system("hopf"), {"mu": mu, **SUBCRITICAL}))
    r2 = (1 - math.sqrt(1 + 4 * mu)) / 2
    assert abs(np.hypot(orbit.states[:, 0], orbit.states[:, 1]) - math.sqrt(r2)).max() < 1e-8
    assert abs(orbit.period - 2 * math.pi) < 1e-8
    # radial multiplier exp(T d(r')/dr) at r_u: d(r')/dr = 2 r^2 (1 - 2 r^2) there
    nontrivial = orbit.multipliers[np.argmax(np.abs(orbit.multipliers - 1.0))]
    assert abs(nontrivial - math.exp(2 * math.pi * 2 * r2 * (1 - 2 * r2))) < 1e-6


def test_belt_cycle_is_the_event_driven_one_of_periodic_orbit():
    """At 3.5 m/s (bistable): the event-driven flow of ``periodic-orbit --guess mode``,
    shot from the cycle found, returns it (it never sticks, so both flows agree)."""
    from brakevib.periodic import EventFlow
    from brakevib.periodic.shooting import shoot

    belt = get_system("belt")
    problem = StabilityProblem(belt, {**BELT_DECAYING, "belt_speed": 3.5}, friction="decaying")
    orbit = unstable_cycle(problem)
    assert not orbit.stable and orbit.transitions == 0
    p = problem.vector()
    event = shoot(EventFlow(belt.contacts, rtol=1e-10, atol=1e-13), p, orbit.state, orbit.period)
    assert not event.stable and event.transitions == 0
    assert abs(event.period - orbit.period) < 1e-8 * orbit.period
    assert abs(event.amplitude("q") - orbit.amplitude("q")) < 1e-7 * orbit.amplitude("q")
    # the continuation branch (docs/periodic.md's command) passes 3.4915 m/s at amplitude 3.1266 m and 3.5476 m/s
    # at 3.2059 m: between them
    assert 3.1266 < orbit.amplitude("q") < 3.2059
    # it slides all round: the mass slower than the belt
    assert orbit.states[:, 1].max() < 3.5


def test_no_unstable_cycle_where_steady_sliding_is_unstable():
    with pytest.raises(ParameterError, match="unstable"):
        unstable_cycle(StabilityProblem(get_system("hopf"), {"mu": 0.05, **SUBCRITICAL}))
