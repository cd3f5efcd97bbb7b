"""What the stability algorithms need from a model: a system, its parameters by name,
and the steady state at any parameter values.

:class:`StabilityProblem` serves any :class:`~brakevib.model.system.System` (parameters
by the names of its packed vector, SI). :class:`BrakeProblem` is the thin adapter for the
disc brake: any symbol of :class:`~brakevib.model.parameters.BrakeParameters`, plus
``pad_stiffness`` (k1 = k3) and ``disc_stiffness`` (k2x = k2y), with the braking
``speed`` in km/h (the unit users speak; every other parameter SI). Values handed to and
returned by the algorithms are in these *user units* (:meth:`StabilityProblem.unit`).
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np

from ..errors import ParameterError
from ..model.parameters import PARAMETER_GROUPS
from ..model.system import System
from ..units import to_si
from .equilibrium import steady_state
from .modes import ModalAnalysis, largest_real_part, modal_analysis

FarStates = Callable[[np.ndarray, np.ndarray], list[np.ndarray]]


class StabilityProblem:
    """A system with base parameter values, linearised about its steady state.

    ``values`` override the system's defaults (by name, SI). ``units`` optionally gives
    each parameter's unit for labels. ``far_states(p, z_eq)`` returns starts far from
    equilibrium for :func:`~brakevib.stability.onset.onset_nature` (default: the zero
    state, i.e. from rest).
    """

    def __init__(
        self,
        system: System,
        values: Mapping[str, float] | None = None,
        *,
        units: Mapping[str, str] | None = None,
        far_states: FarStates | None = None,
    ):
        self.system = system
        self.base = system.pack(values)
        self._units = dict(units or {})
        self._far_states = far_states

    # -- parameters -----------------------------------------------------------------

    @property
    def names(self) -> tuple[str, ...]:
        return self.system.parameter_names

    def check_name(self, name: str) -> None:
        if name not in self.names:
            raise ParameterError(f"unknown parameter {name!r} for {self.system.name!r}; known: {', '.join(self.names)}")

    def unit(self, name: str) -> str:
        """The unit of ``name`` as the algorithms take and return it."""
        self.check_name(name)
        return self._units.get(name, "")

    def long_name(self, name: str) -> str:
        return name

    def value(self, name: str) -> float:
        """The base value of ``name`` in user units."""
        self.check_name(name)
        return float(self.base[self.names.index(name)])

    def parse(self, name: str, text: str) -> float:
        """A user's text (``"40"``, ``"11 m/s"``) for parameter ``name``, in user units."""
        self.check_name(name)
        return to_si(text, name=name, si_unit=self.unit(name) or "")

    def vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """The packed parameter vector with ``values`` (user units) over the base."""
        p = self.base.copy()
        for name, value in (values or {}).items():
            self.check_name(name)
            if not math.isfinite(value):
                raise ParameterError(f"{name} = {value!r}: must be a finite number")
            p[self.names.index(name)] = float(value)
        return p

    # -- linearisation --------------------------------------------------------------

    def equilibrium(self, p: np.ndarray) -> np.ndarray:
        return steady_state(self.system, p)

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
        """(largest real part [1/s], its frequency [Hz]) at ``values``."""
        J, _, _ = self.linearise(values)
        return largest_real_part(J)

    def far_states(self, p: np.ndarray, z_eq: np.ndarray) -> list[np.ndarray]:
        """Starts far from steady sliding, for deciding the nature of an onset."""
        if self._far_states is not None:
            return [np.asarray(z, dtype=float) for z in self._far_states(p, z_eq)]
        return [np.zeros(self.system.dimension)]

    def sticking(self, states: np.ndarray, p: np.ndarray) -> bool | None:
        """Whether a contact stops sliding (relative velocity reaching zero) along
        ``states`` (n, dimension); None when the problem cannot tell."""
        return None

    def step(self, p: np.ndarray, z_eq: np.ndarray) -> float:
        """A fixed RK4 step [s] that resolves the fastest mode at steady sliding:
        |lambda| dt = 0.05, well inside RK4's stability region (|lambda| dt < 2.8) and
        fine enough for the stick phases of a stick-slip cycle."""
        lam = np.linalg.eigvals(self.system.jac(0.0, z_eq, p))
        return 0.05 / max(float(np.max(np.abs(lam))), 1e-300)

    def describe(self, values: Mapping[str, float] | None = None) -> dict:
        """The base parameters with ``values`` applied, by name (user units), for attrs."""
        p = self.vector(values)
        return {n: float(v) for n, v in zip(self.names, p)}


class BeltProblem(StabilityProblem):
    """The belt oscillator (:data:`~brakevib.model.belt.BELT`): parameters by the names
    of its packed vector (SI), far starts from :func:`belt_far_states`."""

    def __init__(self, values: Mapping[str, float] | None = None):
        from ..model.belt import BELT, UNITS

        super().__init__(BELT, values, units={k: v.replace("*", " ") for k, v in UNITS.items()},
                         far_states=belt_far_states)  # fmt: skip

    def sticking(self, states: np.ndarray, p: np.ndarray) -> bool:
        """The mass catches up with the belt: q' - v_belt reaches zero."""
        from ..model.belt import V

        return bool(np.max(states[:, 1] - p[V]) >= 0.0)


class BrakeProblem(StabilityProblem):
    """The disc brake's steady sliding as a stability problem.

    Parameters by the paper's symbol (SI), ``pressure`` in N, ``speed`` in km/h, and the
    aliases ``pad_stiffness`` (k1 and k3 together) and ``disc_stiffness`` (k2x and k2y).
    Steady sliding is the closed form of MODEL.md (Newton for the printed formulation).
    At speed 0 the sliding speed is zero: the linearisation is then the limit v -> 0+
    of sliding (the friction slope alpha), not the stuck brake.
    """

    ALIASES = {name: symbols for name, (symbols, _) in PARAMETER_GROUPS.items()}

    def __init__(self, params=None, friction=None, formulation: str = "consistent"):
        from ..model.brake import BRAKE, pack
        from ..model.friction import FrictionLaw
        from ..model.parameters import BrakeParameters

        self.params = params or BrakeParameters()
        self.friction = FrictionLaw.named(friction) if isinstance(friction, str) else (friction or FrictionLaw())
        self.formulation = formulation
        self._pack = pack
        super().__init__(BRAKE, dict(zip(BRAKE.parameter_names, pack(self.params, self.friction, formulation))))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(type(self.params).model_fields) + tuple(self.ALIASES)

    def unit(self, name: str) -> str:
        from ..model.parameters import unit_of

        self.check_name(name)
        if name == "speed":
            return "km/h"
        return unit_of(self.ALIASES.get(name, (name,))[0]).replace("*", " ")

    def long_name(self, name: str) -> str:
        self.check_name(name)
        if name in PARAMETER_GROUPS:
            return PARAMETER_GROUPS[name][1]
        field = type(self.params).model_fields[name]
        return (field.description or name).rsplit(" [", 1)[0]

    def value(self, name: str) -> float:
        self.check_name(name)
        symbol = self.ALIASES.get(name, (name,))[0]
        value = getattr(self.params, symbol)
        return value * 3.6 if name == "speed" else value

    def parse(self, name: str, text: str) -> float:
        from ..model.parameters import unit_of

        self.check_name(name)
        if name == "speed":
            return to_si(text, name=name, si_unit="m/s", default_unit="km/h") * 3.6
        return to_si(text, name=name, si_unit=unit_of(self.ALIASES.get(name, (name,))[0]))

    def parameters(self, values: Mapping[str, float] | None = None):
        """Validated :class:`BrakeParameters` with ``values`` (user units) applied."""
        changes: dict[str, float] = {}
        for name, value in (values or {}).items():
            self.check_name(name)
            value = float(value)
            if name == "speed":
                if value < 0:
                    raise ParameterError(f"speed = {value:g} km/h: must be >= 0")
                value /= 3.6
            for symbol in self.ALIASES.get(name, (name,)):
                changes[symbol] = value
        return self.params.with_(**changes) if changes else self.params

    def vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        return self._pack(self.parameters(values), self.friction, self.formulation)

    def far_states(self, p: np.ndarray, z_eq: np.ndarray) -> list[np.ndarray]:
        """From rest (the paper's load step), and steady sliding with the disc kicked to
        -v, so that both pads start at stick (vr = 0)."""
        from ..model.brake import SPEED

        kicked = z_eq.copy()
        kicked[8] -= p[SPEED]
        return [np.zeros(12), kicked]

    def sticking(self, states: np.ndarray, p: np.ndarray) -> bool:
        """A pad's sliding velocity vr = dx_pad - v - dx2 reaches zero."""
        from ..model.brake import SPEED, relative_velocities

        vr1, vr3 = relative_velocities(states, p[SPEED])
        return bool(max(np.max(vr1), np.max(vr3)) >= 0.0)

    def describe(self, values: Mapping[str, float] | None = None) -> dict:
        out = dict(self.parameters(values).model_dump())
        out.update(speed_kmh=out["speed"] * 3.6, friction_law=self.friction.kind, eps=self.friction.eps,
                   formulation=self.formulation)  # fmt: skip
        return out


def belt_far_states(p: np.ndarray, z_eq: np.ndarray) -> list[np.ndarray]:
    """For the belt oscillator: the mass kicked to twice the belt speed (it sticks on
    the way back) and the mass at rest undeformed."""
    from ..model.belt import V

    kicked = z_eq.copy()
    kicked[1] += 2.0 * p[V]
    return [kicked, np.zeros(2)]
