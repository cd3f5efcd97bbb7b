"""The generic :class:`StabilityProblem`: parameters by quantity in user units, and
sticking / the grazing margin read from a system's contact kernels, checked against the
sliding velocities written out by hand (the brake's vr = dx_pad - v - dx2, the belt's
vr = q' - v_belt)."""

import numpy as np
import pytest

from brakevib.model.belt import BELT, V
from brakevib.model.brake import BRAKE, SPEED, relative_velocities
from brakevib.model.hopf import HOPF
from brakevib.stability import StabilityProblem, sliding_margin


def test_brake_margin_is_the_largest_pad_sliding_velocity():
    problem = StabilityProblem(BRAKE, {"pressure": 8000.0})
    p = problem.vector()
    states = problem.equilibrium(p) + 0.3 * np.random.default_rng(1).standard_normal((200, 12))
    vr1, vr3 = relative_velocities(states, p[SPEED])
    assert sliding_margin(BRAKE, states, p) == max(np.max(vr1), np.max(vr3))  # bit for bit
    assert problem.sticking(states, p) == bool(max(np.max(vr1), np.max(vr3)) >= 0)
    assert problem.sticking(problem.equilibrium(p)[None, :], p) is False


def test_belt_margin_is_the_mass_speed_relative_to_the_belt():
    problem = StabilityProblem(BELT, {"c": 0.1})
    p = problem.vector()
    z = problem.equilibrium(p)
    states = z + np.array([[0.0, 0.1], [0.0, -0.3], [0.0, 0.15]])
    assert sliding_margin(BELT, states, p) == np.max(states[:, 1] - p[V])
    assert problem.sticking(states, p) is False
    assert problem.sticking(np.vstack([states, z + [0.0, p[V]]]), p) is True  # q' = v_belt: sticks


def test_no_contacts_no_verdict():
    problem = StabilityProblem(HOPF, {"mu": 0.1})
    assert problem.sticking(np.zeros((3, 2)), problem.vector()) is None
    assert problem.sliding_margin(np.zeros((3, 2)), problem.vector()) is None


def test_brake_quantities_in_user_units():
    problem = StabilityProblem(BRAKE)
    assert problem.unit("speed") == "km/h" and problem.unit("pressure") == "N"
    assert problem.parse("speed", "36") == 36.0 and problem.parse("speed", "10 m/s") == pytest.approx(36.0)
    p = problem.vector({"speed": 36.0, "pad_stiffness": 2e7})
    assert p[SPEED] == pytest.approx(10.0, rel=1e-15)
    assert problem.value("k1", p) == problem.value("k3", p) == 2e7
    assert problem.value("speed", p) == pytest.approx(36.0, rel=1e-15)
    with pytest.raises(ValueError, match="k9"):
        problem.vector({"k9": 1.0})
