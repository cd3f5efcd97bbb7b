"""The matrix models' SIMD ensemble kernel (:mod:`brakevib.ensemble.matrix`) against the
same trajectories run one at a time through the scalar right-hand side and Jacobian
(:mod:`brakevib.model.matrix.kernels`, on the generic kernel and ``integrate.rk4``), bit
for bit: plain runs with samples and ranges, both Lyapunov methods, Hermite crossings, a
dense and a sparse/diagonal model, two contacts (one unilateral, losing contact on some
trajectories), parameters varied per trajectory."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from brakevib.ensemble import Reducer, run_ensemble
from brakevib.integrate.rk4 import rk4_segment
from brakevib.model.friction import COULOMB, COULOMB_TANH
from brakevib.model.matrix import MatrixContact, MatrixModel, model_system
from brakevib.model.matrix.layout import code_index, deceleration_index, unpack
from brakevib.model.system import FastPath

DT, STEPS = 2e-4, 1500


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
    contacts = (
        MatrixContact("c1", normals[0], tangents[0], 2e4, 3.0, False, "cubic", 0.6, 0.35, 2.0, 0.0),
        MatrixContact("c2", normals[1], tangents[1], 5e4, 1.0, True, "coulomb", 0.5, 0.3, 3.0, 0.0),
    )
    dofs = tuple(f"q{i}" for i in range(n))
    model = MatrixModel(Path(f"{kind}.toml"), f"matrix-{kind}", "", dofs, "m", M, C, K, load, 1.0, 50.0, contacts,
                        "q0", {"dt": DT, "transient": 0.05, "duration": 0.1})  # fmt: skip
    system = dataclasses.replace(model_system(model),
                                 fast_path=FastPath("brakevib.ensemble.matrix", "matrix_ensemble", "matrix_ensemble",
                                                           "matrix_switching_ensemble"))  # fmt: skip
    speeds = np.linspace(0.8, 3.0, 11)
    pressures = np.linspace(-100.0, 400.0, 11)  # some pull the unilateral contact open
    stiffness = np.linspace(1e4, 3e4, 11)
    P = np.array([system.vector({"speed": v, "pressure": 0.0}) for v in speeds])
    P[:, 1] = pressures  # below the quantity's bounds: the kernel's clamp of N at zero
    P[:, system.parameter_names.index("k_c1")] = stiffness
    P[:, code_index(P[0], 1)] = COULOMB_TANH  # the second contact's law with the tanh treatment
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
        normal = unpack(P[i])["normal"][1]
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


def test_auto_treatment_lanes_equal_the_switching_kernel_bit_for_bit(model):
    """Stick-slip at low speeds (the unilateral contact under Coulomb's law): the SIMD sgn
    step kept where every contact slid throughout, the switching step elsewhere, is
    ``contact_ensemble``'s run of each trajectory (samples, final states and modes)."""
    system, P, Z0 = model
    P = P.copy()
    P[:, 0] = np.linspace(0.02, 0.5, 11)
    P[:, 1] = np.abs(P[:, 1]) + 50.0
    P[:, code_index(P[0], 1)] = COULOMB  # the auto treatment's sgn kind
    reducer = Reducer(samples="maxima", coordinate=0, capacity=20, transient=500)
    fast = run_ensemble(system, P, Z0, DT, 3000, reducer, switching=True, path="fast", threads=1)
    alone = run_ensemble(system, P, Z0, DT, 3000, reducer, switching=True, path="generic", threads=1)
    assert np.all(fast.status == -1) and np.any(fast.modes == 0)  # some contacts stick at the end
    _same(fast, alone)


def _braking(P):
    """``P`` with each trajectory in a braking stop at its own deceleration (0 for the
    first: constant speed); most come to rest inside the run, at different steps."""
    P = P.copy()
    P[:, deceleration_index(P[0])] = np.linspace(0.0, 40.0, P.shape[0])
    return P


@pytest.mark.parametrize("reducer", [
    Reducer(samples="maxima", coordinate=1, capacity=20, transient=300, observables=((1, -1, 0, 0, 0, 0, 0, 2),)),
    Reducer(lyapunov_every=10, lyapunov_blocks=2, transient=200, lyapunov_method="tangent"),
], ids=["maxima", "tangent"])  # fmt: skip
def test_braking_stops_lanes_equal_one_at_a_time_runs_bit_for_bit(model, reducer):
    """Each lane's sliding speed v(t) from its own deceleration at the stage times of RK4
    (before, at and after its stop): bit for bit the scalar right-hand side's, and the
    final states those of rk4_segment (which passes the step times to the kernel)."""
    system, P, Z0 = model
    P = _braking(P)
    fast = run_ensemble(system, P, Z0, DT, STEPS, reducer, path="fast", threads=1)
    generic = run_ensemble(system, P, Z0, DT, STEPS, reducer, path="generic", threads=1)
    assert np.all(fast.status == -1)
    _same(fast, generic)
    z = Z0[5].copy()
    assert rk4_segment(system.rhs, z, np.ascontiguousarray(P[5]), 0.0, DT, 1, STEPS, np.empty((1, z.size)),
                       1e3) == -1  # fmt: skip
    assert np.array_equal(_bits(fast.final_state[5]), _bits(z))
    steady = run_ensemble(system, P - _decelerations(P), Z0, DT, STEPS, reducer, path="fast", threads=1)
    moved = np.any(steady.final_state != fast.final_state, axis=1)
    assert not moved[0] and np.all(moved[1:])  # the lanes read their own deceleration


def _decelerations(P):
    """Only the deceleration entries of ``P`` (to take them away)."""
    D = np.zeros_like(P)
    D[:, deceleration_index(P[0])] = P[:, deceleration_index(P[0])]
    return D


def test_slowing_lanes_auto_treatment_equal_the_switching_kernel_bit_for_bit(model):
    """Stick-slip while the speed falls (each lane its own deceleration, none at rest yet):
    the SIMD sgn step's sign checks at each stage's v(t) and the switching step elsewhere
    are ``contact_ensemble``'s runs of each trajectory."""
    system, P, Z0 = model
    P = P.copy()
    P[:, 0] = np.linspace(0.02, 0.5, 11)
    P[:, 1] = np.abs(P[:, 1]) + 50.0
    P[:, code_index(P[0], 1)] = COULOMB
    P[:, deceleration_index(P[0])] = 0.9 * P[:, 0] / (3000 * DT)  # 90 % of the speed lost by the end
    reducer = Reducer(samples="maxima", coordinate=0, capacity=20, transient=500)
    fast = run_ensemble(system, P, Z0, DT, 3000, reducer, switching=True, path="fast", threads=1)
    alone = run_ensemble(system, P, Z0, DT, 3000, reducer, switching=True, path="generic", threads=1)
    assert np.all(fast.status == -1) and np.any(fast.modes == 0)
    _same(fast, alone)


def test_the_matrix_kernels_cache_is_dropped_when_what_they_inline_changes():
    """numba's disk cache knows only ensemble/matrix.py: its stamp covers the lanes, the
    layout they read, the block bookkeeping and the switching step they inline."""
    from brakevib.ensemble import kernel as K
    from brakevib.ensemble import matrix

    names = {(p.parent.name, p.name) for p in K._inlined_sources(vars(matrix), matrix.__file__)}
    assert {("matrix", "lanes.py"), ("matrix", "layout.py"), ("ensemble", "kernel.py"),
            ("integrate", "_switching_kernel.py"), ("model", "friction.py")} <= names  # fmt: skip
    assert ("ensemble", "matrix.py") not in names
