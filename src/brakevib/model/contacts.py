"""The interface a model with frictional contacts offers to event-driven stick-slip integration.

A :class:`ContactSystem` is a :class:`~brakevib.model.system.System` whose friction
contacts (``contacts`` of them) each are in one of the modes

* :data:`SLIP_NEGATIVE` (-1) / :data:`SLIP_POSITIVE` (+1): sliding with that sign of the
  sliding velocity vr; the law's sgn is the known direction (no jump inside a phase);
* :data:`STICK` (0): vr is held at zero, the friction force is whatever holds it;
* :data:`SMOOTH` (2): the law with the run's smooth treatment (sgn or tanh of vr).

The model supplies three compiled kernels (physics stays in the model):

1. ``rhs(t, z, p, modes, dz)``: dz/dt in the given modes (stick: the constrained dynamics);
2. ``jacobian(t, z, p, modes, J)``: its analytic Jacobian;
3. ``contact(t, z, p, modes, out, grad)``: per contact j, ``out[j] = (vr, F, bound)`` with
   the sliding velocity vr [m/s], the friction force F on the pad (the one the stick
   constraint needs while sticking) [N] and the bound mu_s N [N]; ``grad[j, i]`` is the
   gradient d out[j, i] / dz.

plus ``power(t, z, p, modes, out)``, the integrands of the energy books (model-defined,
integrated along a run by the event integrator), and ``velocity_index``, the state whose
zero crossings mark extrema of ``observed``. The sliding surfaces are the zeros of the
``contact`` kernel's vr (the model's own speed of the sliding counterpart is inside it).

A system names its contacts with ``System(..., contacts=ContactSystem(...))``; the
contacts then know their system (:attr:`ContactSystem.system`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from numba import types

from .system import System, compiled_on_first_use

SLIP_NEGATIVE, STICK, SLIP_POSITIVE, SMOOTH = -1, 0, 1, 2

MODE_RHS_SIGNATURE = types.void(types.float64, types.float64[::1], types.float64[::1], types.int64[::1],
                                types.float64[::1])  # fmt: skip
MODE_JACOBIAN_SIGNATURE = types.void(types.float64, types.float64[::1], types.float64[::1], types.int64[::1],
                                     types.float64[:, ::1])  # fmt: skip
CONTACT_SIGNATURE = types.void(types.float64, types.float64[::1], types.float64[::1], types.int64[::1],
                               types.float64[:, ::1], types.float64[:, :, ::1])  # fmt: skip
ModeRhsType = types.FunctionType(MODE_RHS_SIGNATURE)
ModeJacobianType = types.FunctionType(MODE_JACOBIAN_SIGNATURE)
ContactType = types.FunctionType(CONTACT_SIGNATURE)


def mode_rhs_kernel(func: Callable) -> Callable:
    """Compile ``func(t, z, p, modes, dz)`` (also used for power integrands)."""
    return compiled_on_first_use(MODE_RHS_SIGNATURE)(func)


def mode_jacobian_kernel(func: Callable) -> Callable:
    """Compile ``func(t, z, p, modes, J)``."""
    return compiled_on_first_use(MODE_JACOBIAN_SIGNATURE)(func)


def contact_kernel(func: Callable) -> Callable:
    """Compile ``func(t, z, p, modes, out, grad)``."""
    return compiled_on_first_use(CONTACT_SIGNATURE)(func)


@dataclass(frozen=True)
class ContactSystem:
    """A system with ``contacts`` frictional contacts and its mode kernels (module doc)."""

    contact_names: tuple[str, ...]
    rhs: Callable = field(repr=False)
    jacobian: Callable = field(repr=False)
    contact: Callable = field(repr=False)
    power: Callable = field(repr=False)
    power_names: tuple[str, ...]
    observed: int
    velocity_index: int
    check: Callable | None = field(default=None, repr=False)
    """``check(p)`` raises ParameterError where the model cannot run event-driven."""
    velocities: Callable | None = field(default=None, repr=False)
    """Optional ``velocities(t, z, p, vr)`` (compiled with ``system.RHS_SIGNATURE``): vr of
    every contact, the ``contact`` kernel's ``out[:, 0]`` with the same arithmetic, without
    the forces and gradients: lets a step in which every contact slides be checked cheaply."""
    system: System | None = field(default=None, repr=False, compare=False)
    """The system these contacts belong to: set when the :class:`System` is made with
    ``contacts=`` this."""

    @property
    def contacts(self) -> int:
        return len(self.contact_names)

    @property
    def name(self) -> str:
        return self.system.name

    @property
    def dimension(self) -> int:
        return self.system.dimension
