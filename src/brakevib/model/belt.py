"""A 1-DOF mass on a moving belt with friction, the classic stick-slip test system.

    m q'' + c q' + k q = N mu(q' - v_belt)

with any of the package's friction laws (:mod:`brakevib.model.friction`), vr = q' - v_belt
the sliding velocity (negative while the belt drags the mass). With a falling law it loses
steady sliding where the equivalent damping c - N mu'(-v_belt) crosses zero.
State z = (q, dq); parameters by name in :data:`BELT.parameter_names`:

==========  =====================================  ======
m, c, k     mass, damping, stiffness               kg, N s/m, N/m
N           normal force                           N
belt_speed  belt speed v_belt                      m/s
mu_s, mu_m  static / minimum kinetic coefficient   -
v_m         speed of the cubic law's minimum       m/s
delta       decay rate of the decaying law         s/m
==========  =====================================  ======

The stick-slip kernels (:data:`BELT_CONTACTS`) give the dynamics with the contact
sliding (known direction) or sticking (q' = v_belt, friction k q + c v_belt).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .contacts import SMOOTH, STICK, ContactSystem, contact_kernel, mode_jacobian_kernel, mode_rhs_kernel
from .friction import friction_coefficient, friction_coefficient_slope, sliding_friction, sliding_friction_slope
from .quantity import Quantity
from .system import Recorded, RunSettings, System, jacobian_kernel, rhs_kernel

PARAMETER_NAMES = ("m", "c", "k", "N", "belt_speed", "mu_s", "mu_m", "v_m", "friction_law", "eps", "delta")
DEFAULTS = (1.0, 0.0, 1.0, 1.0, 0.2, 0.57, 0.35, 0.5, 0.0, 1e-3, 0.0)
M, C, K, N, V, MU_S, MU_M, V_M, LAW, EPS, DELTA = range(len(PARAMETER_NAMES))
UNITS = {"m": "kg", "c": "N*s/m", "k": "N/m", "N": "N", "belt_speed": "m/s", "mu_s": "", "mu_m": "", "v_m": "m/s",
         "delta": "s/m", "eps": "m/s"}  # fmt: skip


@nb.njit(cache=True, inline="always")
def _coefficients(p):
    mu_s, mu_m, v_m = p[MU_S], p[MU_M], p[V_M]
    return mu_s, mu_m, 1.5 * (mu_s - mu_m) / v_m, 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)


@nb.njit(cache=True, inline="always")
def _friction(z, p, mode):
    """(F, dF/dq, dF/ddq): the friction force on the mass in ``mode`` and its gradient."""
    mu_s, mu_m, alpha, beta = _coefficients(p)
    vr = z[1] - p[V]
    code = int(p[LAW])
    if mode == STICK:
        # q' = v_belt held: m q'' = 0 = F - c v_belt - k q
        return p[C] * z[1] + p[K] * z[0], p[K], p[C]
    if mode == SMOOTH:
        mu = friction_coefficient(code, vr, mu_s, mu_m, alpha, beta, p[EPS], p[DELTA])
        slope = friction_coefficient_slope(code, vr, mu_s, mu_m, alpha, beta, p[EPS], p[DELTA])
    else:
        mu = sliding_friction(code, vr, float(mode), mu_s, mu_m, alpha, beta, p[DELTA])
        slope = sliding_friction_slope(code, vr, float(mode), mu_s, mu_m, alpha, beta, p[DELTA])
    return p[N] * mu, 0.0, p[N] * slope


@nb.njit(cache=True, inline="always")
def _equations(z, p, force, dz):
    dz[0] = z[1]
    dz[1] = (force - p[C] * z[1] - p[K] * z[0]) / p[M]


@rhs_kernel
def belt_rhs(t, z, p, dz):
    force, _, _ = _friction(z, p, SMOOTH)
    _equations(z, p, force, dz)


@jacobian_kernel
def belt_jacobian(t, z, p, J):
    _, dq, ddq = _friction(z, p, SMOOTH)
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = (dq - p[K]) / p[M]
    J[1, 1] = (ddq - p[C]) / p[M]


@mode_rhs_kernel
def belt_mode_rhs(t, z, p, modes, dz):
    force, _, _ = _friction(z, p, modes[0])
    _equations(z, p, force, dz)


@mode_jacobian_kernel
def belt_mode_jacobian(t, z, p, modes, J):
    _, dq, ddq = _friction(z, p, modes[0])
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = (dq - p[K]) / p[M]
    J[1, 1] = (ddq - p[C]) / p[M]


@contact_kernel
def belt_contact(t, z, p, modes, out, grad):
    force, dq, ddq = _friction(z, p, modes[0])
    out[0, 0] = z[1] - p[V]
    out[0, 1] = force
    out[0, 2] = p[MU_S] * p[N]
    grad[0, 0, 0], grad[0, 0, 1] = 0.0, 1.0
    grad[0, 1, 0], grad[0, 1, 1] = dq, ddq
    grad[0, 2, 0], grad[0, 2, 1] = 0.0, 0.0

@rhs_kernel
def belt_velocities(t, z, p, vr):
    vr[0] = z[1] - p[V]


@mode_rhs_kernel
def belt_power(t, z, p, modes, out):
    """(friction power on the mass F q', damper power c q'^2, heat -F vr, belt drive F v)."""
    force, _, _ = _friction(z, p, modes[0])
    out[0] = force * z[1]
    out[1] = p[C] * z[1] * z[1]
    out[2] = -force * (z[1] - p[V])
    out[3] = force * p[V]





def belt_equilibrium(p: np.ndarray) -> np.ndarray:
    """Steady sliding of the belt system: q = N mu(-v_belt) / k, dq = 0."""
    mu_s, mu_m, alpha, beta = _coefficients.py_func(p)
    mu = friction_coefficient.py_func(int(p[LAW]), -p[V], mu_s, mu_m, alpha, beta, p[EPS], p[DELTA])
    return np.array([p[N] * mu / p[K], 0.0])


def belt_energy(states: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Mechanical energy m q'^2/2 + k q^2/2 [J] along states (..., 2)."""
    return 0.5 * p[M] * states[..., 1] ** 2 + 0.5 * p[K] * states[..., 0] ** 2


def belt_far_states(p: np.ndarray, z_eq: np.ndarray) -> list[np.ndarray]:
    """Starts far from steady sliding: the mass kicked to twice the belt speed (it
    sticks on the way back) and the mass at rest undeformed."""
    kicked = z_eq.copy()
    kicked[1] += 2.0 * p[V]
    return [kicked, np.zeros(2)]


BELT_CONTACTS = ContactSystem(
    contact_names=("belt",),
    rhs=belt_mode_rhs,
    jacobian=belt_mode_jacobian,
    contact=belt_contact,
    power=belt_power,
    power_names=("friction_power", "damping_power", "friction_heat", "drive_power"),
    observed=0,
    velocity_index=1,
    velocities=belt_velocities,
)
"""The belt as a contact system for :mod:`brakevib.stickslip`."""

def belt_build(values, *, friction=None) -> np.ndarray:
    """The belt's parameter vector: ``values`` (SI, by name) over the defaults, the
    friction law's code, eps and delta (a ``delta`` in ``values`` wins over the law's);
    m, k > 0 and c, N, mu_s, mu_m, delta >= 0, else :class:`ParameterError`."""
    from ..errors import ParameterError
    from .friction import FrictionLaw

    law = FrictionLaw.named(friction) if isinstance(friction, str) else (friction or FrictionLaw())
    packed: dict[str, float] = {}
    for name, value in dict(values or {}).items():
        for target in BELT.quantity(name).fields:  # the law's code and eps are no quantities (set_by_options)
            packed[target] = float(value)
    packed.setdefault("delta", law.delta)
    law.check_delta(packed["delta"])
    packed.update(friction_law=law.code, eps=law.eps)
    p = BELT.pack(packed)
    for name in ("m", "k"):
        if not p[PARAMETER_NAMES.index(name)] > 0:
            raise ParameterError(f"{name} = {p[PARAMETER_NAMES.index(name)]!r}: must be positive")
    for name in ("c", "N", "mu_s", "mu_m", "delta"):
        if not p[PARAMETER_NAMES.index(name)] >= 0:
            raise ParameterError(f"{name} = {p[PARAMETER_NAMES.index(name)]!r}: must not be negative")
    return p


def belt_recorded(p: np.ndarray) -> Recorded:
    """What a belt run records beside its states: the sliding velocity ``vr`` of the mass
    on the belt."""
    speed = p[V]

    def derived(t, states):
        return {"vr": (states[:, 1] - speed, {"units": "m/s", "long_name": "sliding velocity of the mass on the belt"})}

    return Recorded(derived, ("vr",))


BELT = System(
    name="belt",
    state_names=("q", "dq"),
    state_units=("m", "m/s"),
    state_long_names=("mass displacement", "mass velocity"),
    parameter_names=PARAMETER_NAMES,
    defaults=DEFAULTS,
    rhs=belt_rhs,
    jacobian=belt_jacobian,
    description="1-DOF mass on a moving belt with friction (stick-slip oscillator)",
    parameter_units=tuple(UNITS.get(name, "") for name in PARAMETER_NAMES),
    sliding_speed="belt_speed",
    time_unit="s",
    # the defaults (m = k = 1) have periods of about 2 pi s; a basin run: 45 s (7 periods) per
    # pass, RK4 at 0.05 s (the switching step at 0.1 s can overshoot a decaying law's pole)
    run=RunSettings(dt=1e-3, duration=300.0, transient=200.0, initial=(0.0, 0.0), coordinate="q", span=300.0,
                    sample_rate=100.0, window=60.0, amplitude=0.1, basins=(0.05, 45.0, 10.0, 240.0)),  # fmt: skip
    quantities=(Quantity("belt_speed", "m/s", "belt speed", bounds=(0.0, math.inf)),),
    build=belt_build,
    set_by_options={"friction_law": "--friction-law, --friction-model", "eps": "--eps"},
    recorded=belt_recorded,
    steady=belt_equilibrium,
    far_states=belt_far_states,
    contacts=BELT_CONTACTS,
)
"""The belt oscillator."""
