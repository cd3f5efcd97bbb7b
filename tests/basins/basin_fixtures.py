"""Shared cases of the basin tests (a module, not a conftest.py: a second conftest module
would shadow tests/conftest.py for the files that import from it)."""

from __future__ import annotations

import math

import numpy as np

HOPF_SUBCRITICAL = {"a": 1.0, "b": -1.0}
HOPF_BOX = 1.2
"""Half-width L of the box x, y in [-L, L] (the stable cycle's radius stays below 1)."""

DECAYING_BELT = dict(m=1.0, k=1.0, c=0.05, N=1.0, mu_s=1.0, delta=3.0)
"""The belt of docs/periodic.md: Hopf point 2.24866 m/s (subcritical), fold at grazing 4.9968 m/s."""


def hopf_radii(mu: float) -> tuple[float, float]:
    """(r_u, r_s): the unstable and the stable cycle of the subcritical normal form,
    r^2 = (1 -+ sqrt(1 + 4 mu)) / 2."""
    root = math.sqrt(1.0 + 4.0 * mu)
    return math.sqrt((1.0 - root) / 2.0), math.sqrt((1.0 + root) / 2.0)


def rk4_alone(system, p, z0, dt, n_steps, t0=0.0):
    """One trajectory by the plain RK4 integrator (integrate/rk4.py), not the ensemble."""
    from brakevib.integrate import DEFAULT_BOUND
    from brakevib.integrate.rk4 import rk4_segment

    z = np.array(z0, dtype=float)
    out = np.empty((1, z.size))
    code = rk4_segment(system.rhs, z, np.ascontiguousarray(p, dtype=float), float(t0), float(dt), 1, int(n_steps), out,
                       DEFAULT_BOUND)  # fmt: skip
    assert code == -1
    return z
