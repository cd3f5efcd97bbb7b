"""Jump (saltation) matrices of stick/slip transitions.

Where the trajectory crosses the switching surface g(z) = 0 of a contact at z*, going from
the vector field f- to f+, a perturbation dz just before maps to S dz just after with

    S = I + (f+ - f-) n^T / (n^T f-),    n = grad g(z*)

(Aizerman & Gantmakher 1958; Leine & Nijmeijer, *Dynamics and Bifurcations of Non-Smooth
Mechanical Systems*, Springer 2004, Ch. 7; Müller, Chaos Solitons Fractals 5, 1995, for
Lyapunov exponents). For a transition into stick, n^T f+ = 0 (vr is held), so S projects
the perturbation onto the stick surface: sticking contacts forget velocity perturbations.
Autonomous event functions (no explicit time dependence) are assumed.
"""

from __future__ import annotations

import numpy as np

from ..model.contacts import STICK, ContactSystem


def event_normal(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray, j: int) -> np.ndarray:
    """grad g_j in ``modes``: s grad vr while sliding, grad (mu_s N) - sgn(F) grad F sticking."""
    out = np.zeros((cs.contacts, 3))
    grad = np.zeros((cs.contacts, 3, cs.dimension))
    cs.contact(float(t), np.ascontiguousarray(z), p, np.ascontiguousarray(modes, dtype=np.int64), out, grad)
    if modes[j] == STICK:
        return grad[j, 2] - np.sign(out[j, 1]) * grad[j, 1]
    return modes[j] * grad[j, 0]


def mode_field(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray) -> np.ndarray:
    """dz/dt in ``modes``."""
    dz = np.empty(cs.dimension)
    cs.rhs(float(t), np.ascontiguousarray(z), p, np.ascontiguousarray(modes, dtype=np.int64), dz)
    return dz


def saltation_matrix(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, before: np.ndarray,
                     after: np.ndarray, j: int) -> np.ndarray:  # fmt: skip
    """S for contact ``j``'s event at ``z`` switching the modes ``before`` -> ``after``."""
    normal = event_normal(cs, t, z, p, before, j)
    f_minus = mode_field(cs, t, z, p, before)
    f_plus = mode_field(cs, t, z, p, after)
    rate = float(normal @ f_minus)
    S = np.eye(cs.dimension)
    if rate != 0.0:
        S += np.outer(f_plus - f_minus, normal) / rate
    return S
