"""The finite-element disc brake of ``examples/fe_disc_brake.py`` (issue 15): the disc's
frequencies against the exact annular plate, the reduced model against the full-order
one, the model file through brakevib's loader, its mode-coupling squeal (root locus) and
a simulated perturbation growing at the rate complex eigenvalue analysis predicts.

Every reference is independent of what it checks: the exact plate from Bessel functions
(itself checked in the narrow-annulus limit of a cantilever strip), the full-order model
by sparse shift-invert Arnoldi on every finite-element dof, the CEA of the model file
(brakevib's Jacobian of the file's equations) against numpy's eigenvalues of the
example's own matrices, and the simulation (brakevib's RK4 on the nonlinear right-hand
side) against that CEA.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

ROOT = Path(__file__).resolve().parents[2]


def _example():
    spec = importlib.util.spec_from_file_location("fe_disc_brake", ROOT / "examples" / "fe_disc_brake.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


fe = _example()
MU = 0.42
"""The friction coefficient of the model file, past the lock-in (about 0.4)."""


@pytest.fixture(scope="module")
def disc():
    return fe.disc_model(fe.DiscBrake(), fe.MESHES["coarse"])


@pytest.fixture(scope="module")
def reduced(disc):
    return fe.reduced_model(disc)


@pytest.fixture(scope="module")
def full_order(disc):
    """The CEA of the full-order model at MU: its 40 eigenvalues of smallest magnitude."""
    full = fe.full_model(disc)
    assert full.size > 1000
    return fe.eigenvalues(full, MU, count=40)


@pytest.fixture(scope="module")
def system(reduced, tmp_path_factory):
    from brakevib.model import load_model

    return load_model(fe.write_model(reduced, tmp_path_factory.mktemp("fe")))


def test_exact_plate_tends_to_a_cantilever_strip():
    # a narrow annulus clamped inside is a clamped-free strip of length a - b: its lowest
    # frequency parameter k (a - b) -> 1.8751 (the cantilever's), the curvature's
    # correction falling as (a - b) / a
    brake = fe.DiscBrake()
    errors = []
    for ratio in (0.98, 0.99):
        narrow = replace(brake, hub_radius=ratio * brake.outer_radius)
        omega = 2 * math.pi * fe.annular_plate_frequencies(narrow, 0)[0]
        k = math.sqrt(omega / math.sqrt(narrow.rigidity / (narrow.density * narrow.thickness)))
        errors.append((k * (narrow.outer_radius - narrow.hub_radius)) ** 2 / 1.8751040687**2 - 1)
    assert abs(errors[1]) < 3e-3
    assert 1.8 < errors[0] / errors[1] < 2.2


def test_disc_frequencies_converge_to_the_exact_annular_plate():
    # the 9 lowest: n = 0 and the doublets n = 1..4 (no nodal circle); Morley's
    # frequencies lie below the exact ones (Rannacher 1979) and converge as h^2
    brake = fe.DiscBrake()
    exact = np.array([fe.annular_plate_frequencies(brake, n)[0] for n in range(5)])
    exact = np.concatenate([[exact[0]], np.repeat(exact[1:], 2)])
    coarse, _ = fe.disc_modes(fe.disc_model(brake, (6, 48)), 9)
    fine, _ = fe.disc_modes(fe.disc_model(brake, (12, 96)), 9)
    for f in (coarse, fine):
        np.testing.assert_allclose(f[1::2], f[2::2], rtol=1e-10)  # doublets: cyclic symmetry
    e_coarse, e_fine = coarse / exact - 1, fine / exact - 1
    assert np.all(e_coarse < e_fine) and np.all(e_fine < 0)
    assert np.all(np.abs(e_fine) < 0.011)
    order = np.log2(e_coarse / e_fine)
    assert np.all((1.7 < order) & (order < 2.3)), order
    richardson = (4 * fine - coarse) / 3
    np.testing.assert_allclose(richardson, exact, rtol=2.5e-3)


def _below(lam, hz):
    return lam[lam.imag < 2 * np.pi * hz]


def _matched(mine, reference):
    """The eigenvalue of ``reference`` matched to each of ``mine`` (one to one, nearest)."""
    rows, cols = linear_sum_assignment(np.abs(mine[:, None] - reference[None, :]))
    return reference[cols[np.argsort(rows)]]


def test_reduced_model_keeps_the_full_order_cea_below_10_khz(reduced, full_order):
    assert reduced.size < 100
    assert full_order.imag.max() > 2 * np.pi * 12e3  # the reference spans the band
    mine = _below(fe.eigenvalues(reduced, MU), 10e3)
    nearest = _matched(mine, full_order)
    np.testing.assert_allclose(mine.imag, nearest.imag, rtol=0.01)
    # and the squeal's growth rate too
    i = np.argmax(mine.real)
    assert mine[i].real > 0
    assert nearest[i].real == pytest.approx(mine[i].real, rel=0.01)


def test_plain_modal_truncation_misses_the_squeal(disc, full_order):
    # the same modes without the static corrections: the stiff contacts see too stiff a
    # disc, frequencies off by over 1 % and the squeal's growth rate several times too large
    plain = _below(fe.eigenvalues(fe.reduced_model(disc, static_correction=False), MU), 10e3)
    nearest = _matched(plain, full_order)
    assert np.max(np.abs(plain.imag / nearest.imag - 1)) > 0.01
    assert plain.real.max() > 3 * full_order.real.max() > 0


def test_model_file_cea_equals_the_example_matrices(system, reduced):
    from brakevib.stability.problem import StabilityProblem

    modes = StabilityProblem(system).modes({"mu_m": MU})
    lam = np.sort_complex(_below(modes.eigenvalues[modes.eigenvalues.imag >= 0], 20e3))
    mine = np.sort_complex(_below(fe.eigenvalues(reduced, MU), 20e3))
    np.testing.assert_allclose(lam, mine, rtol=1e-9)


def test_friction_locks_two_disc_modes_into_squeal(system, reduced):
    from brakevib.stability import locus_crossings, root_locus
    from brakevib.stability.problem import StabilityProblem

    locus = root_locus(StabilityProblem(system), "mu_m", np.linspace(0.0, 0.6, 13))
    (crossing,) = locus_crossings(locus)
    assert crossing["direction"] == "stable->unstable"
    assert 0.35 < crossing["value"] < 0.45 and 2e3 < crossing["frequency_hz"] < 4e3
    # the numpy CEA of the matrices is neutral there
    lam = fe.eigenvalues(reduced, crossing["value"])
    assert abs(lam.real.max()) < 1e-3 * abs(lam[np.argmax(lam.real)])
    # the unstable mode and its partner: apart at mu = 0, together past the crossing,
    # where one grows and the other decays
    growth, frequency = locus.growth_rate.values, locus.frequency.values
    unstable = int(np.nanargmax(growth[-1]))
    gap = np.abs(frequency - frequency[:, [unstable]])
    gap[:, unstable] = np.inf
    partner = int(np.nanargmin(gap[-1]))
    assert gap[0, partner] > 20.0
    past = locus.mu_m.values > crossing["value"] + 0.02
    assert np.all(gap[past, partner] < 1e-3 * frequency[past, unstable])
    assert np.all(growth[past, unstable] > 0) and np.all(growth[past, partner] < 0)


def test_the_squeal_map_row_by_row_equals_the_dense_map(system, monkeypatch):
    # along mu (constant friction) the Jacobian is affine with a slope of rank 4 (the
    # contacts): one eigendecomposition a row (brakevib.stability.lowrank) and every point
    # and boundary iterate checked, against the dense eigenvalues point by point
    from brakevib.stability import stability_map
    from brakevib.stability.problem import StabilityProblem

    sys.path.insert(0, str(ROOT / "tests" / "stability"))
    from stability_helpers import assert_maps_agree, count_answers, dense_map

    problem = StabilityProblem(system)
    k = fe.DiscBrake().contact_stiffness
    args = (problem, ("mu_m", np.linspace(0.0, 0.6, 13)), ("contact_stiffness", [0.5 * k, k]))
    answered = count_answers(monkeypatch)
    structured = stability_map(*args)
    assert answered["refused"] == 0 and answered["answered"] > 26
    assert_maps_agree(problem, structured, dense_map(monkeypatch, *args), "mu_m", "contact_stiffness")


def test_the_squeal_needs_the_friction_offset(reduced):
    # friction acts h/2 off the mid-plane: without the slope of w in the tangential
    # vectors it only drags the pads along, which feeds nothing back: no eigenvalue
    # moves with mu (the frictionless ones), none grows
    disc = reduced.size - len(fe.CALIPER_DOFS)
    flat = tuple(fe.Contact(c.name, c.normal, np.concatenate([np.zeros(disc), c.tangential[disc:]]))
                 for c in reduced.contacts)  # fmt: skip
    without, frictionless = fe.eigenvalues(replace(reduced, contacts=flat), 1.0), fe.eigenvalues(reduced, 0.0)
    np.testing.assert_allclose(np.sort_complex(without), np.sort_complex(frictionless), rtol=1e-9)
    assert frictionless.real.max() < 0 < fe.eigenvalues(reduced, MU).real.max()


def test_a_perturbation_grows_at_the_cea_rate(system, reduced):
    from brakevib.simulation import simulate_system

    lam, left = _squeal(reduced)
    p = system.vector({})
    steady = system.steady_state(p)
    z0 = steady.copy()
    z0[system.state_names.index("u1")] += 1e-9  # a small push of the top pad, not a mode
    ds = simulate_system(system, p, z0, duration=0.06, dt=fe.RUN["dt"], sample_rate=50_000)
    states = np.array([ds[name].values for name in system.state_names]).T
    # the squeal's modal coordinate (left eigenvector): exp(lambda t) while the motion is linear
    eta = np.abs((states - steady) @ left)
    t = ds.time.values
    window = t > 0.01
    rate = np.polyfit(t[window], np.log(eta[window]), 1)[0]
    assert rate == pytest.approx(lam.real, rel=0.02)
    assert 5.0 < lam.real < 100.0 and 1e3 < lam.imag / (2 * np.pi) < 10e3


def _squeal(model):
    """The least stable eigenvalue of steady sliding at MU and its left eigenvector over the
    states [q, q'] (numpy, from the example's matrices)."""
    import scipy.linalg as la

    lam, left = la.eig(fe.state_matrix(model, MU), left=True, right=False)
    i = int(np.argmax(lam.real + 1e-9 * np.abs(lam.imag)))  # the conjugate with omega > 0
    if lam[i].imag < 0:
        i = int(np.argmin(np.abs(lam - np.conj(lam[i]))))
    return lam[i], np.conj(left[:, i])
