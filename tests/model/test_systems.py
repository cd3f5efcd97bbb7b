"""The system registry, the validation systems' analytic Jacobians, and a user-defined
system compiled the documented way (brakevib.model docstring, docs/systems.md)."""

import sys
from pathlib import Path

import numpy as np
import pytest

from brakevib.dynamics import lyapunov_spectrum
from brakevib.errors import ParameterError
from brakevib.integrate import integrate
from brakevib.model import SYSTEMS, get_system
from brakevib.model.brake import BRAKE, pack, steady_sliding
from brakevib.model.friction import FrictionLaw
from brakevib.model.linear import linear_system
from brakevib.model.lorenz import LORENZ, lorenz_equilibrium
from brakevib.model.parameters import BrakeParameters


def test_registry_holds_the_builtins():
    assert set(SYSTEMS) == {"brake", "belt", "lorenz", "rossler", "hopf", "coupled"}
    for name, system in SYSTEMS.items():
        assert system.name == name
        settings = system.settings
        assert len(settings.initial) == system.dimension
        assert settings.coordinate in system.state_names


def test_unknown_system_is_a_parameter_error():
    with pytest.raises(ParameterError, match="unknown system 'nope'"):
        get_system("nope")


def _finite_difference_jacobian(system, z, p, h=1e-6):
    J = np.empty((system.dimension, system.dimension))
    for j in range(system.dimension):
        step = h * max(1.0, abs(z[j]))
        zp, zm = z.copy(), z.copy()
        zp[j] += step
        zm[j] -= step
        J[:, j] = (system.f(0.0, zp, p) - system.f(0.0, zm, p)) / (2 * step)
    return J


def _cases():
    rng = np.random.default_rng(3)
    for name in ("lorenz", "rossler"):
        system = SYSTEMS[name]
        yield name, system, system.pack(), rng.normal(0, 5, system.dimension)
    belt = SYSTEMS["belt"]
    yield "belt-tanh", belt, belt.pack({"c": 0.1, "friction_law": 1, "eps": 0.05}), np.array([0.1, 0.13])
    params = BrakeParameters()
    z = steady_sliding(params) + rng.normal(0, 1e-6, 12)
    yield "brake-sliding", BRAKE, pack(params, FrictionLaw.named("tanh", 0.05)), z
    system, p = linear_system(rng.normal(size=(4, 4)))
    yield "linear", system, p, rng.normal(size=4)


@pytest.mark.parametrize("name, system, p, z", list(_cases()), ids=[c[0] for c in _cases()])
def test_analytic_jacobian_matches_finite_differences(name, system, p, z):
    J = system.jac(0.0, z, p)
    fd = _finite_difference_jacobian(system, z, p)
    scale = np.max(np.abs(J))
    assert np.max(np.abs(J - fd)) <= 1e-6 * scale


def test_lorenz_equilibria_are_fixed_points():
    p = LORENZ.pack({"rho": 20.0})
    for sign in (1.0, -1.0):
        assert np.allclose(LORENZ.f(0.0, lorenz_equilibrium(p, sign), p), 0.0, atol=1e-12)


def test_builtins_run_through_the_common_integrator():
    for name, system in SYSTEMS.items():
        s = system.settings
        traj = integrate(system, system.pack(), np.array(s.initial), 200 * s.dt, dt=s.dt)
        assert traj.states.shape == (201, system.dimension)
        assert np.all(np.isfinite(traj.states))


# -- a system of one's own, exactly as the brakevib.model docstring tells: the docs' example
# module (docs/_hooks/duffing_example.py, shown whole on the systems page) ---------------

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "docs" / "_hooks"))
from duffing_example import DUFFING  # noqa: E402


def test_user_system_runs_through_the_compiled_lyapunov_kernel():
    # the divergence of the unforced Duffing oscillator is -delta everywhere, so the
    # exponents sum to -delta (Liouville); on its way into a well both tend to -delta/2
    p = DUFFING.pack()
    res = lyapunov_spectrum(DUFFING, p, [0.5, 0.0], dt=0.01, duration=300.0)
    assert res.exponents.sum() == pytest.approx(-0.1, abs=1e-8)
    assert res.divergence == pytest.approx(-0.1, abs=1e-12)
    assert res.exponents[0] == pytest.approx(-0.05, abs=0.01)


@pytest.mark.parametrize("spec, refused", [("brake", ("friction_law", "eps", "formulation", "deceleration")),
                                           ("belt", ("friction_law", "eps")),
                                           ("examples/hoffmann-2dof.toml", ("friction_law", "eps"))])  # fmt: skip
def test_what_an_option_sets_is_no_quantity(spec, refused):
    """The packed parameters a builder's options set (the friction law's code, eps, the
    brake's formulation and deceleration) are not offered as quantities, and naming one
    says which options set it; every name the system lists builds a vector."""
    system = get_system(str(Path(__file__).resolve().parents[2] / spec) if spec.endswith(".toml") else spec)
    names = system.quantity_names()
    assert "delta" in names and not set(refused) & set(names)
    for name in refused:
        with pytest.raises(ParameterError, match=rf"^{name} of system '{system.name}' is set by its options \(--"):
            system.quantity(name)
    base = system.vector()
    for name in names:
        q = system.quantity(name)
        assert np.all(np.isfinite(system.vector({name: system.read(q, base)})))
