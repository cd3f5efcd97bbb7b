"""A large system's stability map row by row (brakevib.stability.lowrank): where the
Jacobian is affine in the first parameter with a slope of low rank, the eigenvalues of
one eigendecomposition a row plus Aberth's iteration equal the dense eigenvalues of every
point, through a mode-coupling lock-in, within what the eigenvalues' own condition
allows; a row that is not affine takes the dense path; the structure is found from the
numbers alone.

The model: Hoffmann's two-DOF mode-coupling oscillator (examples/hoffmann-2dof.toml) with
62 more dofs of random modes coupled to it and a second contact on them, in coordinates
turned by a random orthogonal matrix, so that every matrix and vector is dense.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from brakevib.model import load_model
from brakevib.stability import stability_map
from brakevib.stability.lowrank import EPS, affine_family
from brakevib.stability.problem import StabilityProblem

sys.path.insert(0, str(Path(__file__).parent))
from stability_helpers import assert_maps_agree, count_answers, dense_map  # noqa: E402

N_DOFS = 64


def _write_model(folder, n: int = N_DOFS, law: str = "coulomb", seed: int = 3):
    rng = np.random.default_rng(seed)
    m = np.concatenate([[1.0, 1.0], rng.uniform(0.5, 2.0, n - 2)])
    K = np.zeros((n, n))
    K[:2, :2] = [[1125000.0, 216506.35094610965], [216506.35094610965, 375000.0]]
    B = rng.standard_normal((n - 2, n - 2))
    K[2:, 2:] = B @ B.T * 2e4 + np.diag(rng.uniform(1e5, 4e7, n - 2))
    for i in range(2, n):  # weak springs from the oscillator to every extra dof
        k = rng.uniform(1e2, 1e3)
        K[[0, i], [0, i]] += k
        K[0, i] -= k
        K[i, 0] -= k
    C = 20.0 * np.diag(m) + 1e-8 * K
    e = np.eye(n)
    vectors = {"load": e[1] + 0.5 * e[3], "n1": e[1], "t1": e[0], "n2": e[3] - e[4], "t2": e[2] - e[5]}
    R = np.linalg.qr(rng.standard_normal((n, n)))[0]
    arrays = {"M": R.T @ np.diag(m) @ R, "K": R.T @ K @ R, "C": R.T @ C @ R, **{k: R.T @ v for k, v in vectors.items()}}
    arrays["M"] = 0.5 * (arrays["M"] + arrays["M"].T)
    for key, a in arrays.items():
        np.save(folder / f"{key}.npy", a)
    friction = ('{ law = "coulomb", mu_m = 0.3 }' if law == "coulomb"
                else '{ law = "cubic", mu_s = 0.57, mu_m = 0.35, v_m = 25.0 }')  # fmt: skip
    contacts = "".join(f"""
[[contact]]
name = "{j}"
normal = "n{j}.npy"
tangential = "t{j}.npy"
stiffness = {k}
damping = 0.0
friction = {friction}
""" for j, k in ((1, 5e5), (2, 2e6)))  # fmt: skip
    path = folder / f"coupled-{law}.toml"
    path.write_text(f"""name = "coupled"
dofs = [{", ".join(f'"q{i}"' for i in range(n))}]
mass = "M.npy"
damping = "C.npy"
stiffness = "K.npy"
load = "load.npy"
speed = 1.0
pressure = 1000.0
""" + contacts)
    return path


@pytest.fixture(scope="module")
def problems(tmp_path_factory):
    folder = tmp_path_factory.mktemp("coupled")
    return {law: StabilityProblem(load_model(_write_model(folder, law=law))) for law in ("coulomb", "cubic")}


@pytest.fixture
def answered(monkeypatch):
    return count_answers(monkeypatch)


def test_friction_map_through_the_lock_in_equals_the_dense_map(problems, monkeypatch, answered):
    # constant friction: J is affine in mu (the contacts' mu k Mt n^T), rank 2; the
    # oscillator's two modes merge near mu = 0.58 and one then grows
    problem = problems["coulomb"]
    args = (problem, ("mu_m", np.linspace(0.4, 1.0, 13)), ("contact_stiffness", [5e5, 6e5]))
    structured = stability_map(*args)
    assert answered["refused"] == 0 and answered["answered"] > 26  # every point and Brent's
    dense = dense_map(monkeypatch, *args)
    assert np.all(dense.unstable.values[:, 0] == 0) and np.all(dense.unstable.values[:, -1] == 1)
    assert_maps_agree(problem, structured, dense, "mu_m", "contact_stiffness")


def test_pressure_map_equals_the_dense_map(problems, monkeypatch, answered):
    # the falling law: the brake force enters through N mu'(v) Mt t^T, rank 2
    problem = problems["cubic"]
    args = (problem, ("pressure", np.linspace(500.0, 40000.0, 9)), ("speed", [5.0, 40.0]))
    structured = stability_map(*args)
    assert answered["refused"] == 0 and answered["answered"] > 18
    assert_maps_agree(problem, structured, dense_map(monkeypatch, *args), "pressure", "speed")


def test_a_row_of_another_form_is_the_dense_map_bit_for_bit(problems, monkeypatch, answered):
    # along the speed the cubic law's slope is not affine: no family, every point dense
    args = (problems["cubic"], ("speed", np.linspace(5.0, 100.0, 5)), ("pressure", [4000.0, 8000.0]))
    structured = stability_map(*args)
    assert answered == {"answered": 0, "refused": 0}
    dense = dense_map(monkeypatch, *args)
    for name, var in dense.data_vars.items():
        assert np.array_equal(structured[name].values, var.values, equal_nan=True), name


def test_the_structure_is_found_from_the_numbers(problems):
    problem = problems["coulomb"]

    def jacobian(name):
        return lambda a: problem.linearise({name: a})[0]

    family = affine_family(jacobian("mu_m"), np.linspace(0.4, 1.0, 13))
    assert family.r == 2 and family.n == 2 * N_DOFS
    # the speed enters the cubic law's slope nonlinearly: no affine row
    assert affine_family(lambda v: problems["cubic"].linearise({"speed": v})[0], np.linspace(5.0, 100.0, 5)) is None


def test_at_an_exact_double_root_the_root_is_right_or_refused():
    # J(a) = S diag(B(a), others) S^-1, B(a) = [[mu, 1], [c (a - 1), mu]]: eigenvalues
    # mu +- sqrt(c (a - 1)), a Jordan block at a = 1 (the lock-in), slope of rank one
    rng = np.random.default_rng(7)
    n, mu, c = 96, 5.0, 1e4
    S = np.linalg.qr(rng.standard_normal((n, n)))[0] @ np.diag(rng.uniform(0.5, 2.0, n))
    others = rng.uniform(-200.0, -1.0, n - 2) + 0j
    others[: (n - 2) // 2 * 2 : 2] += 1j * rng.uniform(10.0, 1e3, (n - 2) // 2)
    others[1 : (n - 2) // 2 * 2 : 2] = others[: (n - 2) // 2 * 2 : 2].conj()
    T = np.zeros((n - 2, n - 2))
    for i in range(0, n - 2, 2):  # real 2 x 2 blocks of the conjugate pairs
        x, y = others[i].real, others[i].imag
        T[i : i + 2, i : i + 2] = [[x, y], [-y, x]]

    def jacobian(a):
        A = np.zeros((n, n))
        A[:2, :2] = [[mu, 1.0], [c * (a - 1.0), mu]]
        A[2:, 2:] = T
        return S @ A @ np.linalg.inv(S)

    values = np.linspace(0.0, 2.0, 9)
    family = affine_family(jacobian, values)
    assert family.r == 1
    split = np.sqrt(EPS * np.linalg.norm(jacobian(1.0)) * np.linalg.cond(S))  # a double root's error
    answers = 0
    start = family.roots(0.75, family.start(0.75))
    for a in (0.75, 1.0 - 1e-6, 1.0 - 1e-12, 1.0, 1.0 + 1e-12, 1.0 + 1e-6, 1.25):
        z = family.eigenvalues(a, jacobian(a), start)
        exact = mu + np.sqrt(complex(c * (a - 1.0)))
        if z is None:
            continue
        answers += 1
        dense = np.linalg.eigvals(jacobian(a))
        for top in (z[np.argmax(z.real)], dense[np.argmax(dense.real)]):  # the dense one is no closer
            assert abs(top.real - exact.real) <= 10 * split + 1e-9 * abs(exact), a
            assert abs(abs(top.imag) - abs(exact.imag)) <= 10 * split + 1e-9 * abs(exact), a
        start = z
    assert answers >= 4  # the iteration answers away from the double root, at least
