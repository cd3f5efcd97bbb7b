"""Steady sliding: the closed forms against Newton's method on the right-hand side."""

import numpy as np
import pytest

from brakevib.model.belt import BELT, belt_equilibrium
from brakevib.model.brake import BRAKE, pack, steady_sliding
from brakevib.model.coupled import COUPLED, coupled_equilibrium
from brakevib.model.parameters import BrakeParameters
from brakevib.stability import BrakeProblem, newton_equilibrium, steady_state
from brakevib.units import KMH


@pytest.mark.parametrize("pressure, speed_kmh", [(4000.0, 40.0), (20000.0, 10.0), (1000.0, 95.0)])
def test_brake_newton_finds_the_closed_form(pressure, speed_kmh):
    params = BrakeParameters().with_(pressure=pressure, speed=speed_kmh * KMH)
    p = pack(params)
    exact = steady_sliding(params)
    found = newton_equilibrium(BRAKE, p)  # from the undeformed state
    assert np.max(np.abs(found - exact)) <= 1e-12 * np.max(np.abs(exact))
    assert np.max(np.abs(BRAKE.f(0.0, exact, p))) < 1e-6  # forces of 1e3 N, accelerations of 1e5 m/s^2


def test_brake_printed_formulation_moves_the_equilibrium():
    problem = BrakeProblem(formulation="printed")
    p = problem.vector()
    z = steady_state(BRAKE, p)
    assert np.max(np.abs(BRAKE.f(0.0, z, p))) < 1e-6
    consistent = steady_sliding(BrakeParameters())
    # Eq. (2) as printed reverses the stiffness term of F3: the movable pad is pulled the other way
    assert z[4] == pytest.approx(-consistent[4], rel=1e-12)


def test_belt_and_coupled_closed_forms_match_newton():
    p = BELT.pack({"c": 0.1})
    assert np.allclose(newton_equilibrium(BELT, p), belt_equilibrium(p), rtol=1e-13, atol=0)
    p = COUPLED.pack()
    z = coupled_equilibrium(p)
    assert np.allclose(newton_equilibrium(COUPLED, p), z, rtol=1e-13, atol=0)
    assert np.max(np.abs(COUPLED.f(0.0, z, p))) < 1e-9
