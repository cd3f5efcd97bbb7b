"""Complex eigenvalue analysis: the brake's eigenvalues against M, C, K matrices built
by hand from the equations of MODEL.md, and the bookkeeping of modes."""

import math

import numpy as np
import pytest
from scipy.linalg import eig

from brakevib.model.belt import BELT
from brakevib.model.parameters import BrakeParameters
from brakevib.stability import BrakeProblem, StabilityProblem, modal_analysis
from brakevib.units import KMH


def quadratic_eigenvalues(M, C, K):
    """Eigenvalues of det(lambda^2 M + lambda C + K) = 0 from the generalised pencil
    [[0, I], [-K, -C]] - lambda [[I, 0], [0, M]] (scipy's QZ, not the Jacobian's path)."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    return eig(A, B, right=False)


def brake_matrices(P: BrakeParameters):
    """(M, C, K) of the normal (y1, y2, y3) and the tangential (x1, x2, x3) subsystems
    linearised at steady sliding: the normal one is linear and sees no x; the tangential
    one sees the constant normal load p and the friction slope s = mu'(-v) as negative
    damping -p s on each pad's relative velocity dx_pad - dx2."""
    s = P.alpha - 3 * P.beta * P.speed**2
    M = np.diag([P.m1, P.m2, P.m3])
    Ky = np.array([[P.k12, -P.k12, 0], [-P.k12, P.k12 + P.k23 + P.k2y, -P.k23], [0, -P.k23, P.k23]])
    Cy = np.array([[P.c12, -P.c12, 0], [-P.c12, P.c12 + P.c23 + P.c2y, -P.c23], [0, -P.c23, P.c23]])
    relative = np.array([[1, -1, 0], [-1, 2, -1], [0, -1, 1]])
    Kx = np.diag([P.k1, P.k2x, P.k3])
    Cx = np.diag([P.c1, P.c2x, P.c3]) - P.pressure * s * relative
    return M, (Cy, Ky), (Cx, Kx)


def sort(lam):
    return np.array(sorted(lam, key=lambda z: (round(z.imag, 3), z.real)))


@pytest.mark.parametrize("pressure, speed_kmh", [(4000.0, 40.0), (16000.0, 40.0), (60000.0, 5.0), (3000.0, 95.0)])
def test_brake_eigenvalues_match_hand_built_matrices(pressure, speed_kmh):
    P = BrakeParameters().with_(pressure=pressure, speed=speed_kmh * KMH)
    analysis = BrakeProblem(P).modes()
    M, (Cy, Ky), (Cx, Kx) = brake_matrices(P)
    expected = sort(np.concatenate([quadratic_eigenvalues(M, Cy, Ky), quadratic_eigenvalues(M, Cx, Kx)]))
    found = sort(analysis.eigenvalues)
    assert np.max(np.abs(found - expected) / np.abs(expected)) < 1e-9
    assert analysis.max_real == pytest.approx(np.max(expected.real), rel=1e-8, abs=1e-8)


def test_brake_modes_bookkeeping_at_table1():
    analysis = BrakeProblem().modes()
    assert len(analysis.modes) == 6  # six underdamped pairs, one mode each
    for mode in analysis.modes:
        assert sum(mode.participation.values()) == pytest.approx(1.0, rel=1e-12)
        lam = mode.eigenvalue
        assert mode.damping_ratio == pytest.approx(-lam.real / abs(lam), rel=1e-12)
    disc = max(analysis.modes, key=lambda m: m.participation["x2"])
    # the disc's tangential mode: sqrt(k2x / m2) / 2 pi = 276 Hz (MODEL.md), nearly all x2
    assert disc.frequency_hz == pytest.approx(math.sqrt(2.5e7 / 8.33) / (2 * math.pi), rel=2e-3)
    assert disc.participation["x2"] > 0.99
    assert analysis.least_stable is disc and analysis.stable
    data = analysis.to_dict()
    assert set(data) >= {"max_real", "frequency_hz", "stable", "modes"}
    assert data["frequency_hz"] == disc.frequency_hz


def test_one_dof_damping_ratio_and_frequency():
    # m q'' + (c - N s) q' + k q = 0: lambda = -zeta w0 +- i w0 sqrt(1 - zeta^2)
    problem = StabilityProblem(BELT, {"m": 2.0, "k": 50.0, "c": 3.0, "N": 1.0, "belt_speed": 0.2})
    analysis = problem.modes()
    s = 0.66 - 3 * 0.88 * 0.2**2
    w0, zeta = 5.0, (3.0 - s) / (2 * math.sqrt(2.0 * 50.0))
    (mode,) = analysis.modes
    assert mode.damping_ratio == pytest.approx(zeta, rel=1e-12)
    assert mode.frequency_hz == pytest.approx(w0 * math.sqrt(1 - zeta**2) / (2 * math.pi), rel=1e-12)
    assert mode.participation == {"q": 1.0}


def test_real_eigenvalues_and_non_mechanical_participation():
    J = np.array([[-1.0, 0.0, 0.0], [0.0, 0.5, -2.0], [0.0, 2.0, 0.5]])
    analysis = modal_analysis(J, ("a", "b", "c"))
    assert [m.frequency_hz for m in analysis.modes] == pytest.approx([0.0, 2 / (2 * math.pi)])
    assert analysis.modes[0].damping_ratio == pytest.approx(1.0)
    assert analysis.modes[1].unstable and not analysis.stable
    assert analysis.modes[1].participation == pytest.approx({"a": 0.0, "b": 0.5, "c": 0.5})
