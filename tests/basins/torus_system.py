"""A plug-in system whose attractor is a 2-torus, for the quasiperiodic kind of the basin
tests: two uncoupled supercritical Hopf oscillators (r_k' = r_k (1 - r_k^2), theta_k' =
omega_k, a stable cycle r_k = 1 each) with incommensurate frequencies, seen through the
linear change of coordinates u = x1 + c x2 (states u, y1, x2, y2), so that the sampled
state u carries both frequencies and its maxima never repeat. Its largest Lyapunov
exponent is 0 (both phases neutral, both radii contract at rate 2)."""

import math

from brakevib.model import RunSettings, System
from brakevib.model.system import jacobian_kernel, rhs_kernel

OMEGA1, OMEGA2, MIX = range(3)


@rhs_kernel
def torus_rhs(t, z, p, dz):
    x1 = z[0] - p[MIX] * z[2]
    y1, x2, y2 = z[1], z[2], z[3]
    g1 = 1.0 - (x1 * x1 + y1 * y1)
    g2 = 1.0 - (x2 * x2 + y2 * y2)
    f0 = x1 * g1 - p[OMEGA1] * y1
    dz[1] = y1 * g1 + p[OMEGA1] * x1
    dz[2] = x2 * g2 - p[OMEGA2] * y2
    dz[3] = y2 * g2 + p[OMEGA2] * x2
    dz[0] = f0 + p[MIX] * dz[2]


@jacobian_kernel
def torus_jacobian(t, z, p, J):
    c = p[MIX]
    x1 = z[0] - c * z[2]
    y1, x2, y2 = z[1], z[2], z[3]
    g1 = 1.0 - (x1 * x1 + y1 * y1)
    g2 = 1.0 - (x2 * x2 + y2 * y2)
    # in (x1, y1, x2, y2): two 2 x 2 blocks
    a11, a12 = g1 - 2.0 * x1 * x1, -2.0 * x1 * y1 - p[OMEGA1]
    a21, a22 = -2.0 * x1 * y1 + p[OMEGA1], g1 - 2.0 * y1 * y1
    b11, b12 = g2 - 2.0 * x2 * x2, -2.0 * x2 * y2 - p[OMEGA2]
    b21, b22 = -2.0 * x2 * y2 + p[OMEGA2], g2 - 2.0 * y2 * y2
    for i in range(4):
        for j in range(4):
            J[i, j] = 0.0
    # J_z = A J_w A^-1 with A = I + c e0 e2^T: row 0 gains c row 2, column 2 loses c column 0
    J[1, 0], J[1, 1], J[1, 2] = a21, a22, -c * a21
    J[2, 2], J[2, 3] = b11, b12
    J[3, 2], J[3, 3] = b21, b22
    J[0, 0], J[0, 1] = a11, a12
    J[0, 2] = -c * a11 + c * b11
    J[0, 3] = c * b12


TORUS = System(
    name="torus",
    state_names=("u", "y1", "x2", "y2"),
    state_units=("", "", "", ""),
    state_long_names=("x1 + c x2", "y1", "x2", "y2"),
    parameter_names=("omega1", "omega2", "c"),
    defaults=(1.0, math.sqrt(2.0), 0.5),
    rhs=torus_rhs,
    jacobian=torus_jacobian,
    description="two uncoupled Hopf oscillators: a 2-torus (test plug-in)",
    run=RunSettings(dt=0.05, duration=100.0, transient=20.0, initial=(1.0, 0.0, 1.0, 0.0), coordinate="u"),
)
