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
contacts then know their system (:attr:`ContactSystem.system`). :func:`integration_of`
says how a run of a system integrates under a friction treatment: with switching or
event-driven contact modes, or its smooth right-hand side.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numba import types

from ..errors import ParameterError
from .friction import DEFAULT_TREATMENT
from .system import System, compile_kernel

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


def mode_rhs_kernel(func: Callable | None = None, /, **options) -> Callable:
    """Compile ``func(t, z, p, modes, dz)`` (also used for power integrands) (``options``: as :func:`~brakevib.model.system.rhs_kernel`'s)."""
    return compile_kernel(MODE_RHS_SIGNATURE, func, options)


def mode_jacobian_kernel(func: Callable | None = None, /, **options) -> Callable:
    """Compile ``func(t, z, p, modes, J)`` (``options``: as :func:`~brakevib.model.system.rhs_kernel`'s)."""
    return compile_kernel(MODE_JACOBIAN_SIGNATURE, func, options)


def contact_kernel(func: Callable | None = None, /, **options) -> Callable:
    """Compile ``func(t, z, p, modes, out, grad)`` (``options``: as :func:`~brakevib.model.system.rhs_kernel`'s)."""
    return compile_kernel(CONTACT_SIGNATURE, func, options)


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


INTEGRATIONS = ("switching", "event", "smooth")


@dataclass(frozen=True)
class Integration:
    """How a run of a system integrates its friction (:func:`integration_of`): ``kind``
    ``switching`` (fixed-step RK4 with the contacts' modes, switches located in the
    step), ``event`` (adaptive event-driven) or ``smooth`` (fixed-step RK4 of the
    right-hand side as written); ``note``: why a treatment asked for was not the one
    run (one line for stderr), else None."""

    kind: str
    note: str | None = None

    @property
    def switching(self) -> bool:
        return self.kind == "switching"

    @property
    def event_driven(self) -> bool:
        return self.kind == "event"


def integration_of(system: System, p, law=None) -> Integration:
    """The integration of ``system`` at the packed parameters ``p`` under ``law`` (None:
    the default treatment, ``auto``). ``auto`` switches contact modes where the system has
    contacts that can run at ``p``; a system without contacts has nothing to switch and
    runs its smooth flow; where its contacts refuse ``p`` (the brake's printed
    formulation, whose pad and disc feel different friction forces, has no stick mode)
    it runs the right-hand side as written, sgn as printed, with a note saying so. The
    ``event`` treatment there is an error (:class:`ParameterError`), as before."""
    treatment = law.treatment if law is not None else DEFAULT_TREATMENT
    if treatment not in ("auto", "event"):
        return Integration("smooth")
    cs = system.contacts
    if cs is None:
        if treatment == "event":
            raise ParameterError(f"the event-driven treatment needs contacts: {system.name} has none")
        return Integration("smooth")
    if cs.check is not None:
        try:
            cs.check(np.asarray(p, dtype=float))
        except ParameterError as exc:
            if treatment == "event":
                raise
            return Integration("smooth", f"{exc}; this run treats friction sgn, as written")
    return Integration("switching" if treatment == "auto" else "event")
