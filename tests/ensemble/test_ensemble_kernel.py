"""The ensemble kernel against one-at-a-time runs of ``integrate.rk4`` (bit for bit: the
same operations in the same order), samples against a reference in numpy, the
two-trajectory Lyapunov sums against a Python loop, and the Lorenz exponent against the
literature."""

import math

import numba as nb
import numpy as np
import pytest

from brakevib import BrakeParameters, FrictionLaw
from brakevib.ensemble import Reducer, run_ensemble
from brakevib.integrate.rk4 import rk4_segment
from brakevib.model import BELT, BRAKE, LORENZ
from brakevib.model.brake import STATE_NAMES, brake_lane_tangent, pack, steady_sliding
from brakevib.model.system import LANES


def _bits(a):
    return np.ascontiguousarray(a, dtype=float).view(np.int64)


def _one_at_a_time(system, P, Z0, dt, n_steps, every=None):
    """Final states (and every state when ``every`` == 1) of rk4_segment runs."""
    finals, paths = [], []
    for p, z0 in zip(P, Z0):
        z = np.array(z0, dtype=float)
        if every == 1:
            out = np.empty((n_steps, z.size))
            assert rk4_segment(system.rhs, z, np.ascontiguousarray(p), 0.0, dt, n_steps, 1, out, 1e3) == -1
            paths.append(np.vstack([z0, out]))
        else:
            out = np.empty((1, z.size))
            assert rk4_segment(system.rhs, z, np.ascontiguousarray(p), 0.0, dt, 1, n_steps, out, 1e3) == -1
        finals.append(z)
    return np.array(finals), paths


def _brake_ensemble(n=11, law="sgn", formulation="consistent", initial="rest", **changes):
    base = BrakeParameters().with_(**changes)
    pressures = np.linspace(1000, 15000, n)
    speeds = np.linspace(2 / 3.6, 100 / 3.6, n)[::-1]
    friction = FrictionLaw.named(law)
    P, Z0 = [], []
    for i, (pr, v) in enumerate(zip(pressures, speeds)):
        params = base.with_(pressure=float(pr), speed=float(v))
        P.append(pack(params, friction, formulation))
        z0 = np.zeros(12) if initial == "rest" else steady_sliding(params, friction)
        z0[6] += 0.01 * (i % 3)
        Z0.append(z0)
    return np.array(P), np.array(Z0)


@pytest.mark.parametrize("law", ["sgn", "tanh", "coulomb"])
@pytest.mark.parametrize("formulation", ["consistent", "printed"])
def test_brake_ensemble_equals_one_at_a_time_runs_bit_for_bit(law, formulation):
    P, Z0 = _brake_ensemble(n=11, law=law, formulation=formulation)  # 11: one full block and a padded one
    dt, n_steps = 1e-6, 3000
    ref, _ = _one_at_a_time(BRAKE, P, Z0, dt, n_steps)
    res = run_ensemble(BRAKE, P, Z0, dt, n_steps)
    assert np.all(res.status == -1)
    assert np.array_equal(_bits(res.final_state), _bits(ref))


def test_mixed_laws_and_a_braking_stop_in_one_ensemble():
    """Laws differing per trajectory take the per-trajectory path; the time-dependent
    disc speed (deceleration) sees the same stage times as rk4_segment."""
    P1, Z1 = _brake_ensemble(n=5, law="sgn")
    P2, Z2 = _brake_ensemble(n=5, law="tanh", initial="steady")
    P, Z0 = np.vstack([P1, P2]), np.vstack([Z1, Z2])
    P[:, BRAKE.parameter_names.index("deceleration")] = 3000.0  # 100 km/h to rest in ~9 ms
    ref, _ = _one_at_a_time(BRAKE, P, Z0, 1e-6, 4000)
    res = run_ensemble(BRAKE, P, Z0, 1e-6, 4000)
    assert np.array_equal(_bits(res.final_state), _bits(ref))


def test_result_does_not_depend_on_the_split_threads_or_path():
    P, Z0 = _brake_ensemble(n=13)
    reducer = Reducer(samples="maxima", coordinate=STATE_NAMES.index("x2"), capacity=16, transient=1000,
                      observables=((0.0,) * 2 + (1.0,) + (0.0,) * 9,))  # fmt: skip
    whole = run_ensemble(BRAKE, P, Z0, 1e-6, 4000, reducer, threads=2)
    serial = run_ensemble(BRAKE, P, Z0, 1e-6, 4000, reducer, threads=1)
    generic = run_ensemble(BRAKE, P, Z0, 1e-6, 4000, reducer, path="generic")
    order = np.random.default_rng(3).permutation(13)
    shuffled = run_ensemble(BRAKE, P[order], Z0[order], 1e-6, 4000, reducer)
    for name, a in whole.arrays().items():
        assert np.array_equal(a, serial.arrays()[name], equal_nan=True), name
        assert np.array_equal(a, generic.arrays()[name], equal_nan=True), name
        assert np.array_equal(a[order], shuffled.arrays()[name], equal_nan=True), name
    for i in (0, 7, 12):  # a trajectory alone in its block
        alone = run_ensemble(BRAKE, P[i : i + 1], Z0[i : i + 1], 1e-6, 4000, reducer)
        for name, a in alone.arrays().items():
            assert np.array_equal(a[0], whole.arrays()[name][i], equal_nan=True), name


def test_maxima_poincare_strobe_and_ranges_match_a_numpy_reference():
    P, Z0 = _brake_ensemble(n=3)
    dt, n_steps, transient = 1e-6, 12000, 2000
    _, paths = _one_at_a_time(BRAKE, P, Z0, dt, n_steps, every=1)
    c = STATE_NAMES.index("x2")
    maxima = run_ensemble(BRAKE, P, Z0, dt, n_steps, Reducer("maxima", c, 64, transient,
                          observables=tuple(tuple(float(k == i) for k in range(12)) for i in (c,))))  # fmt: skip
    plane = tuple(float(n == "dx2") for n in STATE_NAMES)
    crossings = run_ensemble(BRAKE, P, Z0, dt, n_steps, Reducer("poincare", c, 64, transient, plane=plane,
                                                                 direction=-1))  # fmt: skip
    strobe = run_ensemble(BRAKE, P, Z0, dt, n_steps, Reducer("strobe", c, 64, transient, strobe_every=250))
    for i, path in enumerate(paths):
        x = path[transient:, c]  # x[0]: the state when recording starts
        t = (transient + np.arange(x.size)) * dt
        # local maxima: x[k-1] > x[k-2] and x[k-1] >= x[k], vertex of the parabola
        k = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
        prev2, prev1, cur = x[k - 1], x[k], x[k + 1]
        curv = prev2 - 2.0 * prev1 + cur
        shift = np.where(curv == 0.0, 0.0, 0.5 * (prev2 - cur) / np.where(curv == 0.0, 1.0, curv))
        values = prev1 - 0.25 * (prev2 - cur) * shift
        n = maxima.sample_count[i]
        assert n == values.size > 0
        assert np.array_equal(maxima.samples[i, :n], values)
        assert np.allclose(maxima.sample_times[i, :n], t[k] + shift * dt, rtol=0, atol=1e-15)
        # Poincare: dx2 crosses 0 downwards
        g = path[transient:, STATE_NAMES.index("dx2")]
        down = np.flatnonzero((g[:-1] > 0.0) & (g[1:] <= 0.0))
        frac = g[down] / (g[down] - g[down + 1])
        assert crossings.sample_count[i] == down.size > 0
        assert np.array_equal(crossings.samples[i, : down.size], x[down] + frac * (x[down + 1] - x[down]))
        # stroboscopic samples every 250 steps, and the ranges over both halves
        assert np.array_equal(strobe.samples[i, : strobe.sample_count[i]], x[250::250])
        half = (n_steps - transient) // 2
        first, second = x[1 : half + 1], x[half + 1 :]
        assert np.array_equal(maxima.ranges[i, 0], [first.min(), first.max(), second.min(), second.max()])


def test_capacity_counts_every_sample_and_stores_the_first():
    P, Z0 = _brake_ensemble(n=2)
    full = run_ensemble(BRAKE, P, Z0, 1e-6, 4000, Reducer("maxima", 0, 100))
    short = run_ensemble(BRAKE, P, Z0, 1e-6, 4000, Reducer("maxima", 0, 2))
    assert np.array_equal(full.sample_count, short.sample_count)
    assert np.all(full.sample_count > 2)
    assert np.array_equal(short.samples, full.samples[:, :2])


def test_belt_and_lorenz_on_the_generic_path_equal_rk4():
    pb = np.array([BELT.pack({"belt_speed": v, "c": 0.05}) for v in (0.1, 0.2, 0.3)])
    zb = np.array([[0.1, 0.0], [0.0, 0.0], [0.5, 0.1]])
    ref, _ = _one_at_a_time(BELT, pb, zb, 1e-3, 5000)
    assert np.array_equal(_bits(run_ensemble(BELT, pb, zb, 1e-3, 5000).final_state), _bits(ref))
    pl = np.array([LORENZ.pack({}) for _ in range(3)])
    zl = np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 1.001], [-3.0, 2.0, 20.0]])
    ref, _ = _one_at_a_time(LORENZ, pl, zl, 0.005, 2000)
    assert np.array_equal(_bits(run_ensemble(LORENZ, pl, zl, 0.005, 2000).final_state), _bits(ref))


def test_two_trajectory_sums_equal_a_python_loop():
    P, Z0 = _brake_ensemble(n=2, initial="steady")
    dt, n_steps, every, d0 = 1e-6, 2000, 50, 1e-9
    red = Reducer(lyapunov_every=every, d0=d0, lyapunov_blocks=2)
    res = run_ensemble(BRAKE, P, Z0, dt, n_steps, red)
    direction = np.full(12, 1 / math.sqrt(12))
    for i in range(2):
        z, zp = Z0[i].copy(), Z0[i] + d0 * direction
        out = np.empty((1, 12))
        logs = []
        for k in range(n_steps // every):
            for y in (z, zp):
                rk4_segment(BRAKE.rhs, y, P[i], k * every * dt, dt, 1, every, out, 1e3)
            d = math.sqrt(float(np.sum((zp - z) * (zp - z))))
            logs.append(math.log(d / d0))
            zp[:] = z + (zp - z) * (d0 / d)
        half = len(logs) // 2
        assert np.allclose(res.lyapunov_sums[i], [sum(logs[:half]), sum(logs[half:])], rtol=1e-12, atol=1e-12)
        assert np.array_equal(_bits(res.final_state[i]), _bits(z))


def _tangent_one_at_a_time(system, P, Z0, w0, dt, n_intervals, every, weights):
    """Final states and per-interval log norms of ``dynamics._kernels.tangent_segment``."""
    from brakevib.dynamics._kernels import tangent_segment

    finals, logs = [], []
    for p, z0 in zip(P, Z0):
        z, W = np.array(z0, dtype=float), np.array(w0, dtype=float)[:, None].copy()
        log, div = np.zeros((n_intervals, 1)), np.zeros(n_intervals)
        assert tangent_segment(system.rhs, system.jacobian, z, W, np.ascontiguousarray(p), 0.0, dt, n_intervals,
                               every, weights, log, div, 1e3) == -1  # fmt: skip
        finals.append(z)
        logs.append(log[:, 0])
    return np.array(finals), np.array(logs)


@nb.njit
def _lane_products(p, z, V, t):
    """brake_lane_tangent(z, v) for each row v of ``V``, in lane 0 of a block workspace."""
    out = np.empty_like(V)
    w = np.zeros(p.size * LANES)
    for i in range(p.size):
        w[i * LANES] = p[i]
    for g in range(V.shape[0]):
        v = V[g]
        r = brake_lane_tangent(w, 0, t, z[1], z[3], z[5], z[6], z[7], z[8], z[9], z[10], z[11],
                               (v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11]), -1)
        for i in range(12):
            out[g, i] = r[i]
    return out


@pytest.mark.parametrize("law", ["sgn", "tanh", "coulomb", "decaying-sgn", "decaying-tanh"])
@pytest.mark.parametrize("formulation", ["consistent", "printed"])
def test_brake_lane_tangent_is_the_jacobian_times_the_vector_bit_for_bit(law, formulation):
    """``brake_lane_tangent`` (the scalar form of ``brake_jacobian`` the lanes use) against
    the dense Jacobian: J e_m is column m, and J v the product of ``tangent_segment``
    (sum over columns in order from 0.0), bit for bit, with a decelerating disc too."""
    from brakevib.model.brake import brake_jacobian

    rng = np.random.default_rng(3)
    friction = FrictionLaw.named(law, eps=0.05 if "tanh" in law else None, delta=0.8 if "decaying" in law else None)
    for speed, deceleration in ((11.0, 0.0), (3.0, 2.0)):
        params = BrakeParameters().with_(speed=speed)
        p = pack(params, friction, formulation, deceleration=deceleration)
        z = steady_sliding(params, friction) + 1e-3 * rng.standard_normal(12)
        t = 0.4
        J = np.zeros((12, 12))
        brake_jacobian(t, z, p, J)
        assert np.array_equal(_bits(_lane_products(p, z, np.eye(12), t).T), _bits(J + 0.0))
        V = rng.standard_normal((5, 12))
        dense = np.zeros((5, 12))
        for g in range(5):
            for i in range(12):
                acc = 0.0
                for m in range(12):
                    acc += J[i, m] * V[g, m]
                dense[g, i] = acc
        assert np.array_equal(_bits(_lane_products(p, z, V, t)), _bits(dense))


@pytest.mark.parametrize("law", ["sgn", "tanh", "decaying-sgn"])
@pytest.mark.parametrize("formulation", ["consistent", "printed"])
def test_tangent_method_equals_tangent_segment_bit_for_bit(law, formulation):
    """The tangent vector advanced beside each state (vectorised and generic paths): the
    states and every interval's log norm are those of ``tangent_segment`` bit for bit (one
    interval per block, so the block sums are the logarithms themselves)."""
    P, Z0 = _brake_ensemble(n=9, law=law, formulation=formulation, initial="steady")
    Z0[:, 9] += 1e-4
    dt, every, n_intervals = 1e-6, 10, 40
    w0 = np.random.default_rng(0).standard_normal(12)
    scale = np.r_[np.ones(6), np.full(6, 900.0)]
    weights = 1.0 / scale**2
    w0 = w0 / math.sqrt(float(np.sum(weights * w0 * w0)))
    ref, logs = _tangent_one_at_a_time(BRAKE, P, Z0, w0, dt, n_intervals, every, weights)
    red = Reducer(lyapunov_every=every, lyapunov_blocks=n_intervals, lyapunov_direction=tuple(w0),
                  lyapunov_scale=tuple(scale), lyapunov_method="tangent")  # fmt: skip
    for path in ("fast", "generic"):
        res = run_ensemble(BRAKE, P, Z0, dt, every * n_intervals, red, path=path, threads=2)
        assert np.all(res.status == -1)
        assert np.array_equal(_bits(res.final_state), _bits(ref)), path
        assert np.array_equal(_bits(res.lyapunov_sums), _bits(logs)), path


def test_lorenz_tangent_exponent_on_the_generic_path():
    """Any system's Jacobian on the generic path: Lorenz's largest exponent, bit for bit
    the logarithms of ``tangent_segment``, and the literature value 0.9056."""
    p = np.array([LORENZ.pack({})] * 2)
    z0 = np.array([[1.0, 1.0, 1.0], [-5.0, 3.0, 25.0]])
    w0 = np.array([1.0, 0.0, 0.0])
    red = Reducer(lyapunov_every=10, lyapunov_blocks=20, lyapunov_direction=tuple(w0), lyapunov_method="tangent")
    ref, logs = _tangent_one_at_a_time(LORENZ, p, z0, w0, 0.01, 20, 10, np.ones(3))
    res = run_ensemble(LORENZ, p, z0, 0.01, 200, red)
    assert np.array_equal(_bits(res.lyapunov_sums), _bits(logs)) and np.array_equal(_bits(res.final_state), _bits(ref))
    long = run_ensemble(LORENZ, p, z0, 0.01, 105_000, Reducer(transient=5000, lyapunov_every=10, lyapunov_blocks=5,
                                                               lyapunov_method="tangent"))  # fmt: skip
    assert np.all(np.abs(long.largest_lyapunov - 0.9056) < 0.05), long.largest_lyapunov


def test_hermite_crossings_are_the_same_on_the_vectorised_and_the_generic_path():
    """Poincare crossings on the cubic Hermite interpolant (``orbit_segment``'s rule, which
    tests/test_ensemble_orbits.py checks against ``record_orbit`` bit for bit): the
    vectorised brake kernel and the generic one agree bit for bit, and differ from the
    linear interpolation by far less than a step's change."""
    P, Z0 = _brake_ensemble(n=5)
    c, plane = STATE_NAMES.index("x2"), tuple(1.0 if s == "dx2" else 0.0 for s in STATE_NAMES)
    common = dict(samples="poincare", coordinate=c, capacity=64, transient=500, plane=plane, direction=0)
    runs = {path: run_ensemble(BRAKE, P, Z0, 1e-6, 4000, Reducer(**common, interpolation="hermite"), path=path)
            for path in ("fast", "generic")}  # fmt: skip
    linear = run_ensemble(BRAKE, P, Z0, 1e-6, 4000, Reducer(**common))
    fast, generic = runs["fast"], runs["generic"]
    assert np.all(fast.sample_count > 0) and np.array_equal(fast.sample_count, linear.sample_count)
    for name in ("samples", "sample_times", "sample_count", "final_state"):
        assert np.array_equal(getattr(fast, name), getattr(generic, name), equal_nan=True), name
    assert np.nanmax(np.abs(fast.sample_times - linear.sample_times)) < 1e-6


def test_lorenz_largest_exponent_is_the_literature_value():
    """0.9056 for sigma = 10, rho = 28, beta = 8/3 (Sprott, Chaos and Time-Series Analysis, 2003)."""
    p = np.array([LORENZ.pack({})] * 2)
    z0 = np.array([[1.0, 1.0, 1.0], [-5.0, 3.0, 25.0]])
    red = Reducer(transient=5000, lyapunov_every=10, lyapunov_blocks=5)
    res = run_ensemble(LORENZ, p, z0, 0.01, 105_000, red)
    assert np.all(np.abs(res.largest_lyapunov - 0.9056) < 0.05), res.largest_lyapunov


def test_a_diverging_trajectory_is_flagged_and_leaves_its_neighbours_alone():
    P, Z0 = _brake_ensemble(n=3)
    Z0[1, 6] = 5e2  # 500 m/s: beyond the default bound soon
    res = run_ensemble(BRAKE, P, Z0, 1e-6, 3000, bound=1e2)
    assert res.status[1] > 0 and res.status[0] == res.status[2] == -1
    alone = run_ensemble(BRAKE, P[[0, 2]], Z0[[0, 2]], 1e-6, 3000, bound=1e2)
    assert np.array_equal(_bits(alone.final_state), _bits(res.final_state[[0, 2]]))


def test_the_kernels_cache_is_dropped_for_every_module_whose_compiled_functions_they_inline():
    """numba's disk cache knows only kernel.py: its stamp covers the modules whose compiled
    functions the kernels reach (the brake's lanes and scalar equations, the friction
    laws, a braking stop's speed, the lanes' helpers, the orbit rules, the RK4 they call and the switching step of the
    contact kernel), not the brake's
    descriptor (run settings) nor modules without compiled functions."""
    from brakevib.ensemble import kernel as K

    names = {(p.parent.name, p.name) for p in K._inlined_sources(vars(K))}
    assert names == {("brake", "lanes.py"), ("brake", "scalar.py"), ("brake", "stick.py"), ("model", "friction.py"),
                     ("model", "speed_profile.py"), ("model", "system.py"), ("dynamics", "_kernels.py"), ("integrate", "rk4.py"),
                     ("integrate", "_switching_kernel.py"), ("integrate", "_event_kernel.py")}  # fmt: skip
