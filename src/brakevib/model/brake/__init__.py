"""The six-degree-of-freedom disc brake of the paper: equations of motion, Jacobian,
steady sliding, energy.

State (MODEL.md): z = (x1, y1, x2, y2, x3, y3, dx1, dy1, dx2, dy2, dx3, dy3); body 1 is
the fixed pad, 2 the disc, 3 the movable pad; x tangential, y normal to the disc face.
With contact forces (compression positive)

    N1 = k12 (y1 - y2) + c12 (dy1 - dy2),     N3 = k23 (y2 - y3) + c23 (dy2 - dy3),

relative sliding velocities vr1 = dx1 - v - dx2, vr3 = dx3 - v - dx2 and friction forces
F1 = mu(vr1) N1, F3 = mu(vr3) N3, the consistent equations are

    m1 ddx1 + c1  dx1 + k1  x1 =  F1            m1 ddy1 =  p - N1
    m2 ddx2 + c2x dx2 + k2x x2 = -F1 - F3       m2 ddy2 + c2y dy2 + k2y y2 = N1 - N3
    m3 ddx3 + c3  dx3 + k3  x3 =  F3            m3 ddy3 = -p + N3

The ``printed`` formulation is Eq. (2) of the paper exactly as printed: the normal
force inside F1 has ``+ c12 dy2`` (instead of ``-``), the one inside F3 has its stiffness
term reversed, and the disc equations use c12 where c23 belongs (MODEL.md, errata).

The equations have four audiences, a module each: :mod:`.scalar` (one trajectory: the
right-hand side, the Jacobian, :data:`BRAKE`, :func:`pack`, steady sliding),
:mod:`.lanes` (the ensemble blocks), :mod:`.stick` (stick-slip modes and contacts,
:data:`BRAKE_CONTACTS`) and :mod:`.energy` (energy and power books); :mod:`.system` describes it to the algorithms
(:data:`BRAKE`).
"""

from .scalar import (  # fmt: skip
    CONSISTENT,
    PRINTED,
    FORMULATIONS,
    COORDINATES,
    STATE_NAMES,
    STATE_LONG_NAMES,
    STATE_UNITS,
    PHYSICAL_NAMES,
    PARAMETER_NAMES,
    M1,
    M2,
    M3,
    K1,
    K3,
    K2X,
    K2Y,
    K12,
    K23,
    C1,
    C3,
    C2X,
    C2Y,
    C12,
    C23,
    MU_S,
    MU_M,
    V_M,
    PRESSURE,
    SPEED,
    LAW,
    EPS,
    FORM,
    DECELERATION,
    DELTA,
    PROFILE,
    disc_speed,
    disc_speeds,
    stop_time,
    speed_breakpoints,
    brake_rhs,
    brake_jacobian,
    pack,
    steady_sliding,
    natural_frequencies_hz,
)
from .lanes import brake_lane_accelerations, brake_lane_tangent
from .stick import brake_mode_rhs, brake_mode_jacobian, brake_contact, brake_power, BRAKE_CONTACTS
from .energy import relative_velocities, normal_forces, energy_budget, mechanical_energy
from .system import BRAKE, QUANTITIES, build, far_states, friction_of, parameters_of, state_scale, steady
