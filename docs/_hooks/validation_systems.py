"""Systems of the validation page that the package does not ship: the Hopf normal forms
r' = r (mu + cubic r^2 + quintic r^4), theta' = 2 pi, as in tests/test_stability_onset.py.
(A module, not a code block: compiled kernels are cached next to their source file.)"""

import math

import numpy as np

from brakevib.model.system import System, jacobian_kernel, rhs_kernel


@rhs_kernel
def hopf_rhs(t, z, p, dz):
    r2 = z[0] * z[0] + z[1] * z[1]
    g = p[0] + p[1] * r2 + p[2] * r2 * r2
    dz[0] = g * z[0] - 2 * math.pi * z[1]
    dz[1] = 2 * math.pi * z[0] + g * z[1]


@jacobian_kernel
def hopf_jacobian(t, z, p, J):
    x, y = z[0], z[1]
    r2 = x * x + y * y
    g = p[0] + p[1] * r2 + p[2] * r2 * r2
    dg = p[1] + 2 * p[2] * r2  # dg / d(r^2)
    J[0, 0] = g + 2 * x * x * dg
    J[0, 1] = -2 * math.pi + 2 * x * y * dg
    J[1, 0] = 2 * math.pi + 2 * x * y * dg
    J[1, 1] = g + 2 * y * y * dg


HOPF = System("hopf", ("x", "y"), ("", ""), ("x", "y"), ("mu", "cubic", "quintic"), (0.0, -1.0, 0.0),
              hopf_rhs, hopf_jacobian, "Hopf normal form")  # fmt: skip


def far(p, z_eq):
    """The far start of the nature test: r = 1."""
    return [np.array([1.0, 0.0])]
