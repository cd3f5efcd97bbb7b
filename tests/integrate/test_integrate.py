"""RK4 and the DOP853 reference against a matrix-exponential solution, each other, an
energy balance, and the analytic equilibrium; divergence and step-size errors."""

import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.linalg import expm

from brakevib import BRAKE, DivergenceError, FrictionLaw, ParameterError, StepSizeError, simulate, steady_sliding
from brakevib import System, rhs_kernel
from brakevib.integrate import integrate, output_grid, rk4_amplification
from brakevib.model.brake import STATE_NAMES, energy_budget, pack


def _states(run):
    return np.stack([run[n].values for n in STATE_NAMES], axis=1)


def test_rk4_converges_at_fourth_order(table1):
    """Error at t = 20 ms against DOP853 at rtol 1e-13, while sliding (smooth)."""
    params = table1.with_(pressure=6000, speed=60 / 3.6)
    kw = dict(duration=0.02, initial="steady", perturbation={"dx1": 0.05, "dx2": 0.02, "dy1": 0.01})
    ref = _states(simulate(params, method="dop853", dt=1e-4, sample_rate=None, rtol=1e-13, atol=1e-16, **kw))[-1]
    dts = np.array([2e-5, 1e-5, 5e-6, 2.5e-6])  # omega dt <= 0.34 for the fastest mode
    errors = []
    for dt in dts:
        end = _states(simulate(params, dt=dt, sample_rate=None, **kw))[-1]
        errors.append(np.max(np.abs(end - ref)[6:]))
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert 3.8 < slope < 4.2, (slope, errors)


def _linear_system(P, mu):
    """M q'' + C q' + K q = f with constant friction mu, from MODEL.md by hand."""
    M = np.diag([P.m1, P.m1, P.m2, P.m2, P.m3, P.m3])
    # rows: x1 y1 x2 y2 x3 y3; N1 = k12 (y1 - y2) + ..., N3 = k23 (y2 - y3) + ...
    n1 = np.array([0, 1, 0, -1, 0, 0.0])
    n3 = np.array([0, 0, 0, 1, 0, -1.0])
    K = np.zeros((6, 6))
    C = np.zeros((6, 6))
    for mat, g1, g3, support in ((K, P.k12, P.k23, (P.k1, P.k2x, P.k2y, P.k3)),
                                 (C, P.c12, P.c23, (P.c1, P.c2x, P.c2y, P.c3))):  # fmt: skip
        s1, s2x, s2y, s3 = support
        mat[0, 0], mat[2, 2], mat[3, 3], mat[4, 4] = s1, s2x, s2y, s3
        mat[0] -= mu * g1 * n1  # m1 x1'' + ... = mu N1
        mat[1] += g1 * n1  # m1 y1'' = p - N1
        mat[2] += mu * (g1 * n1 + g3 * n3)  # = -mu N1 - mu N3
        mat[3] += -g1 * n1 + g3 * n3  # = N1 - N3
        mat[4] -= mu * g3 * n3  # = mu N3
        mat[5] -= g3 * n3  # = -p + N3
    f = np.array([0, P.pressure, 0, 0, 0, -P.pressure])
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Minv @ K, -Minv @ C]])
    b = np.concatenate([np.zeros(6), Minv @ f])
    return A, b


def test_constant_friction_run_is_the_matrix_exponential_solution(table1):
    P = table1.with_(pressure=3000, speed=70 / 3.6, k1=2e7, c12=450)
    A, b = _linear_system(P, P.mu_m)
    aug = np.zeros((13, 13))
    aug[:12, :12], aug[:12, 12] = A, b
    for method, dt in (("rk4", 5e-7), ("dop853", 1e-4)):
        run = simulate(P, duration=0.05, dt=dt, sample_rate=2000, friction=FrictionLaw.of("coulomb"), method=method)
        assert np.all(run.vr1 < 0) and np.all(run.vr3 < 0)  # sliding throughout: linear
        z0 = np.append(np.zeros(12), 1.0)
        exact = np.array([(expm(aug * t) @ z0)[:12] for t in run.time.values])
        scale = np.abs(exact).max(axis=0) + 1e-30
        assert np.max(np.abs(_states(run) - exact) / scale) < 1e-7, method


def test_energy_balance(table1):
    """E(t) - E(0) = work of p + work of friction - damper dissipation (consistent form)."""
    P = table1.with_(pressure=5000, speed=30 / 3.6)
    law = FrictionLaw.of("cubic", "sgn")
    run = simulate(P, duration=0.04, dt=1e-6, sample_rate=None, friction=law)
    budget = energy_budget(_states(run), P, law)
    t = run.time.values
    work = {k: simpson(budget[k], x=t) for k in ("pressure_power", "friction_power", "damping_power")}
    change = budget["energy"][-1] - budget["energy"][0]
    balance = work["pressure_power"] + work["friction_power"] - work["damping_power"]
    scale = sum(abs(w) for w in work.values())
    assert abs(change - balance) < 1e-8 * scale, (change, balance, work)


def test_run_from_rest_settles_onto_the_analytic_equilibrium(table1):
    run = simulate(table1, duration=1.5)
    eq = steady_sliding(table1)
    end = np.array([run[c].values[-1] for c in STATE_NAMES[:6]])
    assert np.allclose(end, eq[:6], rtol=1e-6, atol=1e-12)


def test_same_call_reaches_the_reference_and_they_agree(table1):
    a = simulate(table1, duration=0.05, dt=2e-6)
    b = simulate(table1, duration=0.05, method="dop853", rtol=1e-11, atol=1e-14)
    assert a.attrs["method"] == "rk4" and b.attrs["method"] == "dop853"
    assert np.allclose(a.time.values, b.time.values, rtol=1e-12, atol=0)
    assert np.allclose(a.x2, b.x2, rtol=0, atol=1e-8 * np.abs(b.x2).max())


def test_output_is_decimated_to_the_sample_rate(table1):
    run = simulate(table1, duration=0.1, dt=1e-5, sample_rate=2000)
    assert run.sizes["time"] == 201
    assert np.allclose(np.diff(run.time.values), 5e-4)
    assert run.attrs["sample_interval"] == pytest.approx(5e-4)


def test_too_large_a_step_is_refused_before_running(table1):
    with pytest.raises(StepSizeError, match="dt = 0.0002"):
        simulate(table1, dt=2e-4)
    # the bound it states is RK4's: just below it the fastest mode is stable
    simulate(table1, dt=1.5e-4, duration=0.01)


def test_regularised_law_needs_a_finer_step_where_pads_stick(table1):
    with pytest.raises(StepSizeError):
        simulate(table1, dt=1e-5, duration=0.01, friction=FrictionLaw.of("cubic", "tanh", 1e-5))


@rhs_kernel
def _blow_up(t, z, p, dz):
    dz[0] = z[0] * z[0]  # q(t) = 1 / (1 - t): infinite at t = 1


def test_divergence_is_reported_with_its_time():
    blow_up = System("blow-up", ("q",), ("m",), ("q",), (), (), _blow_up, None)
    for method in ("rk4", "dop853"):
        with pytest.raises(DivergenceError) as err:
            integrate(blow_up, np.zeros(0), np.array([1.0]), 2.0, dt=1e-4, method=method)
        # q = 1e3 (the bound) is reached at t = 1 - 1e-3
        assert err.value.time == pytest.approx(0.999, abs=2e-3), method
    assert "smaller step" in str(err.value) or "failed" in str(err.value)


def test_divergence_bound_stops_a_brake_run(table1):
    with pytest.raises(DivergenceError, match="smaller step") as err:
        simulate(table1, duration=0.5, bound=1e-5, friction="sgn")  # the RK4 path's message and time
    assert 0 < err.value.time < 0.5


def test_rk4_stability_function():
    # RK4's stability interval on the negative real axis ends near -2.785
    assert rk4_amplification(np.array([-2.78])) < 1 < rk4_amplification(np.array([-2.80]))
    assert rk4_amplification(np.array([2.82j])) < 1 < rk4_amplification(np.array([2.84j]))


@pytest.mark.parametrize("kw", [dict(duration=-1.0, dt=1e-5), dict(duration=0.1, dt=0.0),
                                dict(duration=1e-6, dt=1e-5), dict(duration=0.1, dt=1e-5, sample_rate=-3)])  # fmt: skip
def test_bad_grids_are_refused(kw):
    with pytest.raises(ParameterError):
        output_grid(kw["duration"], kw["dt"], kw.get("sample_rate"))


def test_unknown_method(table1):
    with pytest.raises(ParameterError, match="euler"):
        integrate(BRAKE, pack(table1), np.zeros(12), 0.01, method="euler")
