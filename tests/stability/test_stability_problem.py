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


def test_margin_takes_the_steady_sign_of_a_contact_that_slides_forward():
    """A user's contact whose sliding velocity vr = v_belt - q' is positive while it
    slides: the margin is -vr = q' - v_belt (negative while sliding, zero at stick)."""
    from brakevib.model.contacts import ContactSystem, contact_kernel
    from brakevib.model.system import System

    @contact_kernel
    def forward_contact(t, z, p, modes, out, grad):
        out[0, 0] = p[1] - z[1]
        out[0, 1] = 0.0
        out[0, 2] = 0.0
        grad[0, :, :] = 0.0

    contacts = ContactSystem(contact_names=("belt",), rhs=None, jacobian=None, contact=forward_contact, power=None,
                             power_names=(), observed=0, velocity_index=1)  # fmt: skip
    # kernels borrowed for the descriptor only: nothing here integrates the system
    system = System("forward", ("q", "dq"), ("m", "m/s"), ("q", "dq"), ("k", "v_belt"), (1.0, 0.5), BELT.rhs,
                    BELT.jacobian, steady=lambda p: np.zeros(2), contacts=contacts)  # fmt: skip
    p = np.array([1.0, 0.5])
    states = np.array([[0.0, 0.1], [0.0, -0.2], [0.0, 0.3]])
    assert sliding_margin(system, states, p) == np.max(states[:, 1] - 0.5)
    problem = StabilityProblem(system)
    assert problem.sticking(states, p) is False
    assert problem.sticking(np.vstack([states, [0.0, 0.5]]), p) is True
