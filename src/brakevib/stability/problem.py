"""What the stability algorithms need from a model: a system, its parameters by name,
and the steady state at any parameter values.

:class:`StabilityProblem` serves any :class:`~brakevib.model.system.System` through its
descriptor alone: the parameters are the system's quantities
(:meth:`~brakevib.model.system.System.quantity_names`: declared quantities with their
aliases, and every packed parameter), each in its *user unit*
(:attr:`~brakevib.model.quantity.Quantity.display_unit`: the brake's braking speed in
km/h, every other parameter SI); values handed to and returned by the algorithms are in
these units (:meth:`StabilityProblem.unit`). The parameter vector comes from
:meth:`~brakevib.model.system.System.vector` (validation, presets, a friction law, a
formulation), steady sliding from :meth:`~brakevib.model.system.System.steady_state`,
starts far from it from the system's ``far_states``, and whether a run sticks from its
friction contacts (:attr:`~brakevib.model.system.System.contacts`).

:func:`BrakeProblem` and :func:`BeltProblem` make the problem of the disc brake and of the
belt oscillator from the arguments earlier code passed (validated brake parameters, the
belt's values by name).
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np

from ..errors import ParameterError
from ..model.system import System
from .modes import ModalAnalysis, largest_real_part, modal_analysis

FarStates = Callable[[np.ndarray, np.ndarray], list[np.ndarray]]


class StabilityProblem:
    """A system with base parameter values, linearised about its steady state.

    ``values`` set quantities of the system over its defaults (by quantity name, SI);
    ``friction``, ``formulation`` and ``preset`` go to the system's parameter builder
    (:meth:`~brakevib.model.system.System.vector`; None: its default). ``far_states(p,
    z_eq)`` overrides the system's starts far from equilibrium for
    :func:`~brakevib.stability.onset.onset_nature` (default: the system's own, else the
    zero state, i.e. from rest).
    """

    def __init__(
        self,
        system: System,
        values: Mapping[str, float] | None = None,
        *,
        friction=None,
        formulation: str | None = None,
        preset: str | None = None,
        far_states: FarStates | None = None,
    ):
        self.system = system
        self.values = {name: float(value) for name, value in (values or {}).items()}
        options = {"friction": friction, "formulation": formulation, "preset": preset}
        self.options = {k: v for k, v in options.items() if v is not None}
        self.base = system.vector(self.values, **self.options)
        self._far_states = far_states

    # -- parameters (user units) -----------------------------------------------------

    @property
    def names(self) -> tuple[str, ...]:
        """Every parameter the problem takes by name (:meth:`System.quantity_names`)."""
        return self.system.quantity_names()

    def quantity(self, name: str):
        """The :class:`~brakevib.model.quantity.Quantity` called ``name`` (an unknown name
        raises :class:`ParameterError` listing the known ones)."""
        return self.system.quantity(name)

    def check_name(self, name: str) -> None:
        self.quantity(name)

    def unit(self, name: str) -> str:
        """The unit of ``name`` as the algorithms take and return it (its user unit)."""
        return self.quantity(name).display_unit

    def long_name(self, name: str) -> str:
        return self.quantity(name).long_name or name

    def value(self, name: str, p: np.ndarray | None = None) -> float:
        """The value of ``name`` in user units in the parameter vector ``p`` (default the
        base)."""
        p = self.base if p is None else p
        return self.quantity(name).from_si(self.system.read(self.quantity(name), p))

    def parse(self, name: str, text: str) -> float:
        """A user's text (``"40"``, ``"11 m/s"``) for parameter ``name``, in user units:
        a bare number is taken in them, a number with a unit converted to them."""
        from ..units import reader

        q = self.quantity(name)
        value = reader(name, q.display_unit)(str(text).strip())
        q.check(q.to_si(value))
        return value

    def vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """The packed parameter vector with ``values`` (user units) over the base."""
        if not values:
            return self.base.copy()
        given = dict(self.values)
        for name, value in values.items():
            q = self.quantity(name)
            if not math.isfinite(value):
                raise ParameterError(f"{name} = {value!r}: must be a finite number")
            given[name] = q.to_si(value)
        return self.system.vector(given, **self.options)

    # -- linearisation --------------------------------------------------------------

    def equilibrium(self, p: np.ndarray) -> np.ndarray:
        return self.system.steady_state(p)

    def linearise(self, values: Mapping[str, float] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Jacobian, steady state, parameter vector) at ``values``."""
        p = self.vector(values)
        z = self.equilibrium(p)
        return self.system.jac(0.0, z, p), z, p

    def modes(self, values: Mapping[str, float] | None = None) -> ModalAnalysis:
        """Complex eigenvalue analysis of steady sliding at ``values``."""
        J, z, _ = self.linearise(values)
        return modal_analysis(J, self.system.state_names, z)

    def max_real(self, values: Mapping[str, float] | None = None) -> tuple[float, float]:
        """(largest real part [rate unit], its frequency [frequency unit]) at ``values``."""
        J, _, _ = self.linearise(values)
        return largest_real_part(J)

    def far_states(self, p: np.ndarray, z_eq: np.ndarray) -> list[np.ndarray]:
        """Starts far from steady sliding, for deciding the nature of an onset."""
        far = self._far_states or self.system.far_states
        if far is not None:
            return [np.asarray(z, dtype=float) for z in far(p, z_eq)]
        return [np.zeros(self.system.dimension)]

    def sliding_margin(self, states: np.ndarray, p: np.ndarray) -> float | None:
        """The largest sliding velocity over ``states`` (n, dimension) of any contact,
        signed so that it is negative while every contact slides as at steady sliding and
        zero where one sticks (:func:`sliding_margin`); None without contacts."""
        return sliding_margin(self.system, states, p)

    def sticking(self, states: np.ndarray, p: np.ndarray) -> bool | None:
        """Whether a contact stops sliding (its sliding velocity reaching zero) along
        ``states`` (n, dimension); None for a system without friction contacts."""
        margin = self.sliding_margin(states, p)
        return None if margin is None else bool(margin >= 0.0)

    def step(self, p: np.ndarray, z_eq: np.ndarray) -> float:
        """A fixed RK4 step [time unit] that resolves the fastest mode at steady sliding:
        |lambda| dt = 0.05, well inside RK4's stability region (|lambda| dt < 2.8) and
        fine enough for the stick phases of a stick-slip cycle."""
        lam = np.linalg.eigvals(self.system.jac(0.0, z_eq, p))
        return 0.05 / max(float(np.max(np.abs(lam))), 1e-300)

    def describe(self, values: Mapping[str, float] | None = None) -> dict:
        """Every parameter by name (:attr:`names`) with ``values`` applied, in user units
        (:meth:`units`), and the parameter builder's options, for attrs."""
        p = self.vector(values)
        out = {name: self.value(name, p) for name in self._shown(values)}
        for option, value in self.options.items():  # by name: the law's kind (the packed code's place)
            out["friction_law" if option == "friction" else option] = getattr(value, "kind", value)
        return out

    def units(self) -> dict[str, str]:
        """The user unit of every parameter (:attr:`names`), "" when dimensionless."""
        return {name: self.unit(name) for name in self._shown()}

    def _shown(self, values: Mapping[str, float] | None = None) -> tuple[str, ...]:
        """:attr:`names` and the quantities set here that they do not list (a matrix
        model's entries: resolved by name, never listed)."""
        listed = set(self.names)
        tail = [self.quantity(n).name for n in (*self.values, *(values or {})) if n not in listed]
        return self.names + tuple(n for n in dict.fromkeys(tail) if n not in listed)


def sliding_velocities(system: System, states: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The sliding velocity of every contact of ``system`` at each of ``states`` (n,
    dimension): the ``vr`` of its contact kernel (:mod:`brakevib.model.contacts`) with
    every contact in the run's smooth treatment, at t = 0; shape (n, contacts)."""
    from ..model.contacts import SMOOTH

    contacts = system.contacts
    states = np.ascontiguousarray(np.atleast_2d(states), dtype=float)
    p = np.ascontiguousarray(p, dtype=float)
    modes = np.full(contacts.contacts, SMOOTH, dtype=np.int64)
    out = np.empty((contacts.contacts, 3))
    grad = np.empty((contacts.contacts, 3, system.dimension))
    vr = np.empty((states.shape[0], contacts.contacts))
    for i in range(states.shape[0]):
        contacts.contact(0.0, states[i], p, modes, out, grad)
        vr[i] = out[:, 0]
    return vr


_DIRECTIONS: dict = {}


def _sliding_directions(system: System, p: np.ndarray) -> np.ndarray:
    """Per contact +1 or -1: the sign of its sliding velocity at steady sliding (-1 where
    it is zero, as at rest relative to a counterpart at speed 0, or where the system has
    no steady state at ``p``: the sign of the built-in systems, whose counterpart moves
    forward). Kept for the last few ``p``: a cycle's margin is asked point by point."""
    from ..errors import BrakevibError

    key = (id(system), p.tobytes())
    if key not in _DIRECTIONS:
        if len(_DIRECTIONS) > 64:
            _DIRECTIONS.clear()
        try:
            vr = sliding_velocities(system, system.steady_state(p), p)[0]
        except BrakevibError:  # no steady sliding to read it from: the built-in systems' sign
            vr = np.full(system.contacts.contacts, -1.0)
        _DIRECTIONS[key] = np.where(vr > 0, 1.0, -1.0)
    return _DIRECTIONS[key]


def sliding_margin(system: System, states: np.ndarray, p: np.ndarray) -> float | None:
    """max over ``states`` and contacts of -s vr, with s the sign of the contact's sliding
    velocity vr at steady sliding: negative while every contact slides in its steady
    direction, zero where one comes to rest on its counterpart (stick, or grazing of a
    cycle). None for a system without contacts."""
    if system.contacts is None:
        return None
    p = np.ascontiguousarray(p, dtype=float)
    return float(np.max(-_sliding_directions(system, p) * sliding_velocities(system, states, p)))


def BrakeProblem(params=None, friction=None, formulation: str = "consistent") -> StabilityProblem:
    """The disc brake's steady sliding as a :class:`StabilityProblem`: validated
    :class:`~brakevib.model.parameters.BrakeParameters` (default Table 1), the friction
    law (a :class:`~brakevib.model.friction.FrictionLaw` or its name) and the formulation.
    Parameters by the paper's symbol (SI), ``pressure`` in N, ``speed`` in km/h, and the
    aliases ``pad_stiffness`` (k1 = k3) and ``disc_stiffness`` (k2x = k2y)."""
    from ..model.brake import BRAKE
    from ..model.friction import FrictionLaw

    values = {} if params is None else params.model_dump()
    law = FrictionLaw.named(friction) if isinstance(friction, str) else (friction or FrictionLaw())
    return StabilityProblem(BRAKE, values, friction=law, formulation=formulation)


def BeltProblem(values: Mapping[str, float] | None = None) -> StabilityProblem:
    """The belt oscillator (:data:`~brakevib.model.belt.BELT`) as a
    :class:`StabilityProblem`: parameters by the names of its packed vector (SI)."""
    from ..model.belt import BELT
    from ..model.friction import FrictionLaw

    values = dict(values or {})
    friction = None
    if "friction_law" in values or "eps" in values:  # a packed vector's entries: the law they code
        friction = FrictionLaw.from_packed(values.pop("friction_law", 0), values.pop("eps", 1e-3),
                                           values.get("delta", 0.0))  # fmt: skip
    return StabilityProblem(BELT, values, friction=friction)
