"""Steady sliding: the equilibrium about which the stability analysis linearises.

Closed forms where the model has one (the brake's steady sliding of MODEL.md, the belt
oscillator, the mode-coupling oscillator), Newton's method on the right-hand side with
the analytic Jacobian for any other :class:`~brakevib.model.system.System` (and for the
brake's ``printed`` formulation, whose equilibrium differs from the consistent one).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import BrakevibError
from ..model.system import System

EquilibriumFunction = Callable[[np.ndarray], np.ndarray]


def newton_equilibrium(
    system: System,
    p: np.ndarray,
    guess: np.ndarray | None = None,
    *,
    rtol: float = 1e-13,
    max_iterations: int = 50,
) -> np.ndarray:
    """A state z with f(0, z; p) = 0, by Newton's method from ``guess`` (default zero).

    Steps use the system's analytic Jacobian; the iteration stops when a step is below
    ``rtol`` times the size of the state (or below 1e-300 for a zero state). Raises
    :class:`BrakevibError` when the Jacobian is singular or Newton does not converge.
    """
    z = np.zeros(system.dimension) if guess is None else np.array(guess, dtype=float)
    p = np.ascontiguousarray(p, dtype=float)
    for _ in range(max_iterations):
        f = system.f(0.0, z, p)
        try:
            step = np.linalg.solve(system.jac(0.0, z, p), -f)
        except np.linalg.LinAlgError:
            raise BrakevibError(f"steady state of {system.name!r}: singular Jacobian, Newton cannot go on") from None
        z = z + step
        if not np.all(np.isfinite(z)):
            break
        if np.max(np.abs(step)) <= rtol * np.max(np.abs(z)) or np.max(np.abs(step)) < 1e-300:
            return z
    raise BrakevibError(f"steady state of {system.name!r}: Newton did not converge in {max_iterations} iterations")


def _brake_state(p: np.ndarray) -> np.ndarray:
    from ..errors import ParameterError
    from ..model import brake
    from ..model.friction import LAW_CODES, FrictionLaw
    from ..model.parameters import BrakeParameters

    names = brake.PARAMETER_NAMES
    if "deceleration" in names and p[names.index("deceleration")] != 0:
        raise ParameterError("deceleration > 0: a braking stop has no steady sliding to linearise about")
    params = BrakeParameters.create(**{n: float(p[names.index(n)]) for n in brake.PHYSICAL_NAMES})
    kind = {code: name for name, code in LAW_CODES.items()}[int(p[names.index("friction_law")])]
    extra = {"delta": float(p[names.index("delta")])} if "delta" in names else {}
    friction = FrictionLaw.named(kind, float(p[names.index("eps")]), **extra)
    z = brake.steady_sliding(params, friction)
    if int(p[names.index("formulation")]) != brake.CONSISTENT:
        # Eq. (2) as printed moves the equilibrium; start Newton at the consistent one
        z = newton_equilibrium(brake.BRAKE, p, z)
    return z


def _belt_state(p: np.ndarray) -> np.ndarray:
    from ..model.belt import belt_equilibrium

    return belt_equilibrium(p)


def _coupled_state(p: np.ndarray) -> np.ndarray:
    from ..model.coupled import coupled_equilibrium

    return coupled_equilibrium(p)


CLOSED_FORMS: dict[str, EquilibriumFunction] = {"brake": _brake_state, "belt": _belt_state, "coupled": _coupled_state}
"""Closed-form steady states by system name."""


def steady_state(system: System, p: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray:
    """The steady (sliding) state of ``system`` at parameters ``p``: the closed form of
    :data:`CLOSED_FORMS` when the system has one, else Newton from ``guess``."""
    if system.name in CLOSED_FORMS and guess is None:
        return CLOSED_FORMS[system.name](np.asarray(p, dtype=float))
    return newton_equilibrium(system, p, guess)
