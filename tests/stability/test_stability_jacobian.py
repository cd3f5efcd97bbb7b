"""The analytic Jacobians the analysis linearises with, against central differences of
the right-hand side."""

import numpy as np
import pytest

from brakevib.model.belt import BELT, belt_equilibrium
from brakevib.model.brake import BRAKE, pack, steady_sliding
from brakevib.model.coupled import COUPLED, coupled_equilibrium
from brakevib.model.friction import FrictionLaw
from brakevib.model.parameters import BrakeParameters
from brakevib.units import KMH


def finite_difference_jacobian(system, z, p, scale):
    """Central differences, step 1e-6 of each state's scale: truncation error of order
    1e-12 relative, round-off of order 1e-10 relative."""
    J = np.empty((z.size, z.size))
    for j in range(z.size):
        h = 1e-6 * scale[j]
        up, down = z.copy(), z.copy()
        up[j] += h
        down[j] -= h
        J[:, j] = (system.f(0.0, up, p) - system.f(0.0, down, p)) / (2 * h)
    return J


def assert_jacobian_matches(system, z, p, scale):
    J = system.jac(0.0, z, p)
    fd = finite_difference_jacobian(system, z, p, scale)
    # compare column by column against the size of that column: entries span 1 ... 1e8
    for j in range(z.size):
        size = max(np.max(np.abs(J[:, j])), 1.0)
        assert np.max(np.abs(J[:, j] - fd[:, j])) <= 1e-7 * size, f"column {system.state_names[j]}"


@pytest.mark.parametrize("formulation", ["consistent", "printed"])
@pytest.mark.parametrize("law", ["sgn", "tanh"])
def test_brake_jacobian_at_steady_sliding_and_off_it(formulation, law):
    params = BrakeParameters().with_(pressure=6000.0, speed=60 * KMH)
    friction = FrictionLaw(kind=law, eps=0.5)
    p = pack(params, friction, formulation)
    scale = np.array([1e-4] * 6 + [1e-1] * 6)
    z = steady_sliding(params, friction)
    assert_jacobian_matches(BRAKE, z, p, scale)
    rng = np.random.default_rng(4)
    off = z + scale * rng.normal(size=12)  # a vibrating state, still sliding (|vr| ~ 17 m/s)
    assert_jacobian_matches(BRAKE, off, p, scale)


def test_belt_and_coupled_jacobians():
    p = BELT.pack({"c": 0.1})
    assert_jacobian_matches(BELT, belt_equilibrium(p) + [0.01, 0.02], p, np.array([0.1, 0.1]))
    p = COUPLED.pack({"mu": 0.4})
    scale = np.array([1e-4, 1e-4, 0.1, 0.1])
    assert_jacobian_matches(COUPLED, coupled_equilibrium(p) + [1e-5, -2e-5, 0.01, 0.02], p, scale)
