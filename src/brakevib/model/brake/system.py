"""The brake's descriptor :data:`BRAKE`: what every algorithm asks of the disc brake, in one
place (:class:`~brakevib.model.system.System`): units, run settings, the quantities a user
sets and varies (``speed`` in km/h, ``pad_stiffness`` = k1 = k3, ...), the parameter
vector from user values, steady sliding, the norm scale of Lyapunov distances, the stick
modes of its two contacts and its own compiled ensemble kernels."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ...errors import ParameterError
from ..friction import FrictionLaw
from ..parameters import PARAMETER_GROUPS, PRESETS, BrakeParameters, unit_of
from ..quantity import Quantity
from ..system import FastPath, Recorded, RunSettings, System, newton_equilibrium
from .scalar import (
    CONSISTENT,
    DEFAULTS,
    FORMULATIONS,
    COORDINATES,
    K2X,
    M2,
    PARAMETER_NAMES,
    PHYSICAL_NAMES,
    PROFILE,
    SPEED,
    STATE_LONG_NAMES,
    STATE_NAMES,
    STATE_UNITS,
    brake_jacobian,
    brake_rhs,
    disc_speeds,
    pack,
    speed_breakpoints,
    steady_sliding,
    stop_time,
)
from .energy import kinetic_and_potential
from .stick import BRAKE_CONTACTS

_FIELDS = BrakeParameters.model_fields


def _description(symbol: str) -> str:
    return (_FIELDS[symbol].description or symbol).rsplit(" [", 1)[0]


def _bounds(symbol: str) -> tuple[float, float]:
    low = -math.inf
    for meta in _FIELDS[symbol].metadata:
        for attr in ("gt", "ge"):
            value = getattr(meta, attr, None)
            if value is not None:
                low = float(value)
    return low, math.inf


QUANTITIES = (
    Quantity("pressure", "N", "brake force p", bounds=_bounds("pressure"), span=(1000.0, 100000.0)),
    Quantity("speed", "m/s", "braking speed v", user_unit="km/h", bounds=_bounds("speed"), span=(1.0, 100.0)),
    *(Quantity(name, unit_of(symbols[0]), long_name, targets=symbols, bounds=_bounds(symbols[0]))
      for name, (symbols, long_name) in PARAMETER_GROUPS.items()),
    *(Quantity(symbol, unit_of(symbol), _description(symbol), bounds=_bounds(symbol))
      for symbol in PHYSICAL_NAMES if symbol not in ("pressure", "speed")),
    Quantity("delta", "s/m", "decay rate of the decaying friction law", bounds=(0.0, math.inf)),
)  # fmt: skip
"""What a user sets (``--set``, ``--pressure``, ``--speed``) and varies (``--vary``)."""


def build(values: Mapping[str, float], *, friction: FrictionLaw | str | None = None, formulation: str | None = None,
          preset: str | None = None, deceleration: float = 0.0, speed_profile=None) -> np.ndarray:  # fmt: skip
    """The brake's parameter vector: ``preset`` (Table 1 by default) with ``values`` (SI,
    by quantity name: symbols, aliases, ``pressure``, ``speed``) validated by
    :class:`BrakeParameters`, the friction law, the formulation (:func:`~.scalar.pack`)."""
    params = BrakeParameters.preset(preset) if preset else BrakeParameters()
    law = FrictionLaw.named(friction) if isinstance(friction, str) else (friction or FrictionLaw())
    changes: dict[str, float] = {}
    for name, value in values.items():
        for symbol in BRAKE.quantity(name).fields:
            if symbol == "delta":  # the law's rate: a value wins over the law's --delta
                FrictionLaw.of(delta=float(value))  # a ParameterError for a bad one
                law = FrictionLaw(**{**law.model_dump(exclude_unset=True), "delta": float(value)})
            else:  # the options' packed parameters are no quantities (set_by_options)
                changes[symbol] = float(value)
    if changes:
        params = params.with_(**changes)
    law.check_delta(law.delta)
    return pack(params, law, formulation or "consistent", deceleration, speed_profile)


def takes_brake_parameters(system) -> bool:
    """Whether ``system``'s parameter vectors are the brake's, that :func:`parameters_of`
    reads (its builder is the brake's): the sweeps of :mod:`brakevib.sweep.diagram` that take
    :class:`BrakeParameters` run it; every other system, a matrix model of the same brake
    included, runs the generic sweeps (on its own ensemble kernels where it has them)."""
    return system.build is build


def parameters_of(p: np.ndarray) -> BrakeParameters:
    """The :class:`BrakeParameters` inside a packed vector."""
    return BrakeParameters.create(**{n: float(p[PARAMETER_NAMES.index(n)]) for n in PHYSICAL_NAMES})


def friction_of(p: np.ndarray) -> FrictionLaw:
    """The friction law inside a packed vector."""
    names = PARAMETER_NAMES
    return FrictionLaw.from_packed(p[names.index("friction_law")], p[names.index("eps")], p[names.index("delta")])


def steady(p: np.ndarray) -> np.ndarray:
    """Steady sliding at a packed vector: the closed form of MODEL.md, Newton from it for
    the printed formulation (whose equilibrium it moves)."""
    names = PARAMETER_NAMES
    if p[names.index("deceleration")] != 0:
        raise ParameterError("deceleration > 0: a braking stop has no steady sliding to linearise about")
    z = steady_sliding(parameters_of(p), friction_of(p))
    if int(p[names.index("formulation")]) != CONSISTENT:
        z = newton_equilibrium(BRAKE, p, z)
    return z


def far_states(p: np.ndarray, z_eq: np.ndarray) -> list[np.ndarray]:
    """Starts far from steady sliding: from rest (the paper's load step), and steady
    sliding with the disc kicked to -v, so that both pads start at stick (vr = 0)."""
    kicked = z_eq.copy()
    kicked[8] -= p[SPEED]
    return [np.zeros(12), kicked]


def state_scale(p: np.ndarray) -> tuple[float, ...]:
    """Per-state scales of the tangent norm for Lyapunov exponents: displacements 1 m,
    velocities omega = sqrt(k2x / m2) m/s (the disc's tangential mode, the slowest), so
    that an oscillating tangent vector keeps its length over a period
    (:mod:`brakevib.dynamics.lyapunov`)."""
    omega = float(np.sqrt(p[K2X] / p[M2]))
    return (1.0,) * 6 + (omega,) * 6


def recorded(p: np.ndarray) -> Recorded:
    """What a brake run records beside its states: the disc speed and the sliding
    velocities of the pads (``vr1``, ``vr3``), the stop time of a braking stop and the
    knots of a speed profile, where the disc speed has kinks."""
    v_of = disc_speeds

    def derived(t, states):
        v = v_of(np.ascontiguousarray(t, dtype=float), p)
        out = {"disc_speed": (v, {"units": "m/s", "long_name": "speed of the disc surface"})}
        for name, i, pad in (("vr1", 6, "fixed pad"), ("vr3", 10, "movable pad")):
            out[name] = (states[:, i] - v - states[:, 8],
                         {"units": "m/s", "long_name": f"sliding velocity of the {pad} on the disc"})  # fmt: skip
        return out

    attrs: dict = {}
    if p.size > PROFILE:
        from ..speed_profile import SpeedProfile

        profile = SpeedProfile.from_packed(p[PROFILE:])
        attrs.update(speed_profile_time_s=profile.times, speed_profile_speed_m_s=profile.speeds)
    t_stop = stop_time(p)
    if math.isfinite(t_stop):
        attrs["stop_time_s"] = t_stop
    return Recorded(derived, ("vr1", "vr3"), attrs, tuple(speed_breakpoints(p)))


_UNITS = {symbol: unit_of(symbol) for symbol in PHYSICAL_NAMES}
_UNITS.update(eps="m/s", delta="s/m", deceleration="m/s**2")

BRAKE = System(
    name="brake",
    state_names=STATE_NAMES,
    state_units=STATE_UNITS,
    state_long_names=STATE_LONG_NAMES,
    parameter_names=PARAMETER_NAMES,
    defaults=DEFAULTS,
    rhs=brake_rhs,
    jacobian=brake_jacobian,
    description="6-DOF disc brake (two pads and the disc, tangential and normal) with Stribeck friction",
    parameter_units=tuple(_UNITS.get(n, "") for n in PARAMETER_NAMES),
    sliding_speed="speed",
    time_unit="s",
    parameter_long_names=tuple(_description(n) if n in _FIELDS else n for n in PARAMETER_NAMES),
    # 1e-5 s resolves the pads' 2.7 kHz normal mode with RK4; 0.5 s lets the load step
    # settle; a plain run shows 0.5 s at 20 kHz; the cycles have periods of a few ms.
    # Basins (measured on the decaying law's bistable band, docs/performance.md):
    # disturbances in the least stable mode's plane (the disc's x2, dx2 / omega), not in
    # every state: the scaled norm weighs the normal states like the tangential ones, and
    # a millimetre there is a contact force of 4e4 N (k12); radius 6e-3, 1.25 times the
    # grazing cycle's 4.8 mm, reaches both basins across the band. At 2e-5 s the verdicts
    # are those of 1e-5 s.
    run=RunSettings(dt=1e-5, duration=1.0, transient=0.5, initial=(0.0,) * 12, coordinate="x2", span=0.5,
                    sample_rate=20_000.0, window=0.05, amplitude=1e-3, ensemble=(1e-6, 0.2, 0.1), align=0.5,
                    basins=(2e-5, 1.5, 0.75, 6.0), disturbance=6e-3, disturbance_kind="mode",
                    summarised=COORDINATES, atol=1e-13),  # fmt: skip
    quantities=QUANTITIES,
    build=build,
    set_by_options={"friction_law": "--friction-law, --friction-model", "eps": "--eps",
                    "formulation": "--formulation", "deceleration": "--deceleration"},
    steady=steady,
    far_states=far_states,
    state_scale=state_scale,
    contacts=BRAKE_CONTACTS,
    fast_path=FastPath("brakevib.ensemble.kernel", "brake_ensemble", "brake_tangent_ensemble", "brake_switching_ensemble",
                       "brake_switching_tangent_ensemble"),
    presets=tuple(PRESETS),
    formulations=tuple(FORMULATIONS),
    recorded=recorded,
    energy=kinetic_and_potential,
)
"""The disc brake (MODEL.md) with every answer an algorithm may ask for."""
