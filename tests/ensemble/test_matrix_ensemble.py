"""The matrix models' SIMD ensemble kernel (:mod:`brakevib.ensemble.matrix`) against the
same trajectories run one at a time through the scalar right-hand side and Jacobian (the
generic kernel and ``integrate.rk4``), bit for bit: plain runs with samples and ranges,
both Lyapunov methods, Hermite crossings, a dense and a sparse/diagonal model, two
contacts (one of them unilateral and losing contact), parameters varied per trajectory."""

from __future__ import annotations

import numpy as np
import pytest

from brakevib.ensemble import Reducer, run_ensemble
from brakevib.integrate.rk4 import rk4_segment
from brakevib.model.friction import COULOMB_TANH, SGN, friction_coefficient, friction_coefficient_slope
from brakevib.model.system import FastPath, System, jacobian_kernel, rhs_kernel

import numba as nb

HEAD = ("speed", "pressure", "friction_law", "eps") + tuple(
    f"{k}_{c}" for c in ("c1", "c2") for k in ("k", "c", "mu_s", "mu_m", "v_m", "delta"))  # fmt: skip


def _csr(A):
    rows = [np.flatnonzero(r) for r in A]
    indptr = np.concatenate([[0], np.cumsum([len(r) for r in rows])])
    indices = np.concatenate(rows) if rows else np.empty(0)
    data = np.concatenate([A[i, r] for i, r in enumerate(rows)])
    return [len(indices), *indptr, *indices, *data]


def _pack(M, C, K, load, contacts, speed, pressure, eps=1e-3):
    """The packed vector of the contract (PLAN15.md) of a model."""
    n = M.shape[0]
    head = [speed, pressure, contacts[0]["code"], eps]
    for c in contacts:
        head += [c["k"], c["c"], c["mu_s"], c["mu_m"], c["v_m"], c["delta"]]
    Mi = np.linalg.inv(M)
    tail = [n, len(contacts)]
    for c in contacts:
        tail += [c["code"], 1.0 if c["unilateral"] else 0.0]
    tail += list(Mi @ load)
    for c in contacts:
        tail += list(c["n"]) + list(c["t"]) + list(Mi @ c["n"]) + list(Mi @ c["t"])
    tail += _csr(Mi @ K) + _csr(Mi @ C) + _csr(C)
    return np.array(head + tail + [len(head)], dtype=float)


@nb.njit(inline="always")
def _layout(p):
    T = int(p[p.size - 1])
    n, nc = int(p[T]), int(p[T + 1])
    V = T + 2 + 2 * nc
    S = V + n * (1 + 4 * nc)
    return T, n, nc, V, S, S + 2 + n + 2 * int(p[S])


@nb.njit(inline="always")
def _contacts(z, p, N, F, act, slope, mus):
    T, n, nc, V = _layout(p)[:4]
    for c in range(nc):
        on = V + n * (1 + 4 * c)
        g = 0.0
        for i in range(n):
            g += p[on + i] * z[i]
        dg = 0.0
        for i in range(n):
            dg += p[on + i] * z[n + i]
        vt = 0.0
        for i in range(n):
            vt += p[on + n + i] * z[n + i]
        h = 4 + 6 * c
        k, cc, mu_s, mu_m, v_m, delta = p[h], p[h + 1], p[h + 2], p[h + 3], p[h + 4], p[h + 5]
        Nc = k * g + cc * dg
        unilateral = p[T + 3 + 2 * c] != 0.0
        if unilateral and Nc < 0.0:
            Nc = 0.0
        vr = vt - p[0]
        alpha, beta = 1.5 * (mu_s - mu_m) / v_m, 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)
        code = int(p[T + 2 + 2 * c])
        mu = friction_coefficient(code, vr, mu_s, mu_m, alpha, beta, p[3], delta)
        N[c], F[c], mus[c] = Nc, mu * Nc, mu
        act[c] = not unilateral or Nc > 0.0
        slope[c] = Nc * friction_coefficient_slope(code, vr, mu_s, mu_m, alpha, beta, p[3], delta)


@rhs_kernel
def reference_rhs(t, z, p, dz):
    """PLAN15.md's arithmetic, written out for one trajectory."""
    T, n, nc, V, SK, SC = _layout(p)
    N, F, mus, slope = np.empty(nc), np.empty(nc), np.empty(nc), np.empty(nc)
    act = np.empty(nc, dtype=np.bool_)
    _contacts(z, p, N, F, act, slope, mus)
    for i in range(n):
        dz[i] = z[n + i]
    for i in range(n):
        a = 0.0
        for k in range(int(p[SK + 1 + i]), int(p[SK + 2 + i])):
            a += p[SK + 2 + n + int(p[SK]) + k] * z[int(p[SK + 2 + n + k])]
        b = 0.0
        for k in range(int(p[SC + 1 + i]), int(p[SC + 2 + i])):
            b += p[SC + 2 + n + int(p[SC]) + k] * z[n + int(p[SC + 2 + n + k])]
        r = p[1] * p[V + i] - a - b
        for c in range(nc):
            on = V + n * (1 + 4 * c)
            r += F[c] * p[on + 3 * n + i] - N[c] * p[on + 2 * n + i]
        dz[n + i] = r


@jacobian_kernel
def reference_jacobian(t, z, p, J):
    T, n, nc, V, SK, SC = _layout(p)
    N, F, mus, slope = np.empty(nc), np.empty(nc), np.empty(nc), np.empty(nc)
    act = np.empty(nc, dtype=np.bool_)
    _contacts(z, p, N, F, act, slope, mus)
    J[:, :] = 0.0
    for i in range(n):
        J[i, n + i] = 1.0
        for k in range(int(p[SK + 1 + i]), int(p[SK + 2 + i])):
            J[n + i, int(p[SK + 2 + n + k])] = -p[SK + 2 + n + int(p[SK]) + k]
        for k in range(int(p[SC + 1 + i]), int(p[SC + 2 + i])):
            J[n + i, n + int(p[SC + 2 + n + k])] = -p[SC + 2 + n + int(p[SC]) + k]
    for c in range(nc):
        if not act[c]:
            continue
        on = V + n * (1 + 4 * c)
        k, cc = p[4 + 6 * c], p[5 + 6 * c]
        for i in range(n):
            coef = mus[c] * p[on + 3 * n + i] - p[on + 2 * n + i]
            for m in range(n):
                J[n + i, m] += coef * k * p[on + m]
                J[n + i, n + m] += coef * cc * p[on + m]
                J[n + i, n + m] += slope[c] * p[on + 3 * n + i] * p[on + n + m]


def _model(kind):
    rng = np.random.default_rng(7 if kind == "dense" else 8)
    n = 4
    if kind == "dense":
        A = rng.standard_normal((n, n))
        M = np.eye(n) + 0.1 * (A @ A.T)
        B = rng.standard_normal((n, n))
        K = 1e4 * (np.eye(n) + 0.2 * (B @ B.T))
        C = 1e-4 * K + 0.5 * M
        normals = [rng.standard_normal(n), rng.standard_normal(n)]
        tangents = [rng.standard_normal(n), rng.standard_normal(n)]
    else:  # diagonal mass, tridiagonal stiffness, diagonal damping, contact vectors with zeros
        M = np.diag([1.0, 2.0, 0.5, 1.5])
        K = 1e4 * (2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1))
        C = np.diag([1.0, 0.0, 2.0, 1.0])
        normals = [np.array([0.0, 1.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0, 0.0])]
        tangents = [np.array([1.0, 0.0, 0.0, -1.0]), np.array([0.0, 0.0, 0.0, 1.0])]
    load = np.array([0.0, 1.0, 0.0, -0.5])
    contacts = [
        dict(n=normals[0], t=tangents[0], k=2e4, c=3.0, mu_s=0.6, mu_m=0.35, v_m=2.0, delta=0.0, code=SGN,
             unilateral=False),
        dict(n=normals[1], t=tangents[1], k=5e4, c=1.0, mu_s=0.5, mu_m=0.3, v_m=3.0, delta=0.0, code=COULOMB_TANH,
             unilateral=True),
    ]  # fmt: skip
    p0 = _pack(M, C, K, load, contacts, speed=1.0, pressure=50.0)
    names = HEAD + tuple(f"tail{i}" for i in range(p0.size - len(HEAD)))
    system = System(f"matrix-{kind}", tuple(f"q{i}" for i in range(n)) + tuple(f"dq{i}" for i in range(n)),
                    ("m",) * n + ("m/s",) * n, ("",) * 2 * n, names, tuple(p0), reference_rhs, reference_jacobian,
                    fast_path=FastPath("brakevib.ensemble.matrix", "matrix_ensemble", "matrix_ensemble"))  # fmt: skip
    P = np.tile(p0, (11, 1))  # 11: one full block and a padded one
    P[:, 0] = np.linspace(0.8, 3.0, 11)  # speeds
    P[:, 1] = np.linspace(-100.0, 400.0, 11)  # pressures: some pull the unilateral contact open
    P[:, 4] = np.linspace(1e4, 3e4, 11)  # k of the first contact
    Z0 = 1e-3 * np.random.default_rng(3).standard_normal((11, 2 * n))
    return system, P, Z0


@pytest.fixture(scope="module", params=["dense", "sparse"])
def model(request):
    return _model(request.param)


def _bits(a):
    return np.ascontiguousarray(a, dtype=float).view(np.int64)


def _same(a, b):
    for name, x in a.arrays().items():
        y = b.arrays()[name]
        if x.dtype.kind == "f":
            assert np.array_equal(_bits(np.nan_to_num(x, nan=0.5)), _bits(np.nan_to_num(y, nan=0.5))), name
        else:
            assert np.array_equal(x, y), name


DT, STEPS = 2e-4, 1500


@pytest.mark.parametrize("reducer", [
    Reducer(samples="maxima", coordinate=1, capacity=20, transient=300, observables=((1, -1, 0, 0, 0, 0, 0, 2),)),
    Reducer(samples="poincare", coordinate=2, plane=(1, 0, 0, 0, 0, 0, 0, 0), offset=1e-4, capacity=20,
            interpolation="hermite", lyapunov_every=10),
    Reducer(lyapunov_every=10, lyapunov_blocks=2, transient=200, lyapunov_method="tangent", samples="strobe",
            strobe_every=50, capacity=40),
], ids=["maxima", "poincare-neighbour", "tangent"])  # fmt: skip
def test_lanes_equal_one_at_a_time_runs_bit_for_bit(model, reducer):
    system, P, Z0 = model
    fast = run_ensemble(system, P, Z0, DT, STEPS, reducer, path="fast", threads=1)
    generic = run_ensemble(system, P, Z0, DT, STEPS, reducer, path="generic", threads=1)
    assert np.all(fast.status == -1)
    if reducer.samples != "none":
        assert fast.sample_count.sum() > 10  # the comparison covers samples
    if reducer.lyapunov_every:
        assert np.all(np.isfinite(fast.largest_lyapunov))
    _same(fast, generic)


def test_one_trajectory_through_integrate_rk4_and_contact_loss(model):
    """The first lanes' final states are rk4_segment's; the unilateral contact opens on
    some (its normal force clamped to zero: the branch the lanes take per lane)."""
    system, P, Z0 = model
    fast = run_ensemble(system, P, Z0, DT, STEPS, path="fast", threads=1)
    opened = 0
    for i in (0, 5, 10):
        z = Z0[i].copy()
        out = np.empty((STEPS, z.size))
        assert rk4_segment(system.rhs, z, np.ascontiguousarray(P[i]), 0.0, DT, STEPS, 1, out, 1e3) == -1
        assert np.array_equal(_bits(fast.final_state[i]), _bits(z))
        normal = P[i, len(HEAD) + 2 + 4 + 4 + 4 * 4:][:4]  # the second contact's n
        opened += int(np.any(out[:, :4] @ normal < 0.0))
    assert opened > 0


def test_a_stopped_lane_stays_where_it_stopped(model):
    system, P, Z0 = model
    Z0 = Z0.copy()
    Z0[3, 0] = 40.0  # leaves the box at once
    fast = run_ensemble(system, P, Z0, DT, 300, path="fast", threads=1, bound=50.0)
    generic = run_ensemble(system, P, Z0, DT, 300, path="generic", threads=1, bound=50.0)
    assert fast.status[3] > 0 and np.all(np.delete(fast.status, 3) == -1)
    _same(fast, generic)
