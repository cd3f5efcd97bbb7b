"""Lyapunov exponents against values known before the code: literature spectra (Lorenz,
Rossler), eigenvalues (linear system, stable equilibria), Liouville's formula (the sum of
the spectrum is the time average of the divergence), and one method against the other."""

import math

import numpy as np
import pytest

from brakevib.dynamics import largest_lyapunov, lyapunov_spectrum, two_trajectory
from brakevib.errors import DivergenceError, ParameterError
from brakevib.integrate import integrate
from brakevib.model import BRAKE, LORENZ, ROSSLER
from brakevib.model.brake import pack, steady_sliding
from brakevib.model.linear import linear_system
from brakevib.model.lorenz import lorenz_equilibrium
from brakevib.model.parameters import BrakeParameters
from brakevib.sweep.diagram import stable_sliding_rate


def brake_scale(params):
    return BRAKE.scale(pack(params))  # the brake's norm scale of Lyapunov distances

# Sprott, Chaos and Time-Series Analysis (Oxford 2003), Table of Lyapunov exponents
LORENZ_SPECTRUM = (0.9056, 0.0, -14.5723)
ROSSLER_LARGEST = 0.0714


@pytest.fixture(scope="module")
def lorenz():
    p = LORENZ.pack()
    kw = dict(dt=0.01, duration=5000.0, transient=50.0)
    return p, lyapunov_spectrum(LORENZ, p, [1.0, 1.0, 1.0], **kw), two_trajectory(LORENZ, p, [1.0, 1.0, 1.0], **kw)


def test_lorenz_spectrum_matches_the_literature(lorenz):
    _, res, _ = lorenz
    lam = res.exponents
    assert lam[0] == pytest.approx(LORENZ_SPECTRUM[0], rel=0.015)
    assert lam[2] == pytest.approx(LORENZ_SPECTRUM[2], rel=0.015)
    # the zero exponent (the flow direction): 1.5 % of lambda_1 as absolute tolerance
    assert abs(lam[1]) < 0.015 * LORENZ_SPECTRUM[0]
    assert np.all(np.diff(lam) < 0)


def test_lorenz_spectrum_sums_to_the_constant_divergence(lorenz):
    p, res, _ = lorenz
    sigma, _, beta = p
    # the RK4 tangent map's determinant differs from exp(trace dt) by O((lambda dt)^5):
    # 1.0e-4 measured at dt = 0.01 for lambda_3 = -14.6
    assert res.sum_of_computed_exponents == pytest.approx(-(sigma + 1 + beta), abs=2e-4)
    assert res.mean_divergence_full_spectrum == pytest.approx(-(sigma + 1 + beta), abs=1e-10)
    assert res.divergence == res.mean_divergence_full_spectrum  # the old name
    attrs = res.to_dataset(LORENZ).attrs
    assert attrs["computed_exponents"] == 3 and attrs["sum_of_computed_exponents"] == res.exponents.sum()


def test_lorenz_both_methods_agree(lorenz):
    _, tangent, benettin = lorenz
    assert benettin.method == "two-trajectory"
    err = math.hypot(tangent.uncertainty[0], benettin.uncertainty[0])
    assert abs(benettin.largest - tangent.largest) < max(3 * err, 0.005)


def test_lorenz_uncertainty_and_history(lorenz):
    _, res, _ = lorenz
    assert res.block_exponents.shape == (10, 3)
    assert np.all(res.uncertainty > 0)
    # the literature value lies within a few standard errors of the estimate
    assert abs(res.largest - LORENZ_SPECTRUM[0]) < 4 * res.uncertainty[0] + 0.002
    assert res.history.shape[1] == 3 and res.history_time[-1] == pytest.approx(5000.0)
    np.testing.assert_allclose(res.history[-1], res.exponents, rtol=1e-12)
    ds = res.to_dataset(LORENZ)
    assert set(ds.data_vars) >= {"exponents", "uncertainty", "history", "block_exponents"}
    assert ds.attrs["system"] == "lorenz" and ds.attrs["seed"] == 0


def test_lorenz_stable_equilibrium_gives_the_least_stable_eigenvalue():
    p = LORENZ.pack({"rho": 20.0})
    lam = np.linalg.eigvals(LORENZ.jac(0.0, lorenz_equilibrium(p), p))
    expected = lam.real.max()
    assert expected == pytest.approx(-0.155, abs=5e-4)
    kw = dict(dt=0.01, duration=1000.0, transient=200.0)
    res = lyapunov_spectrum(LORENZ, p, [1.0, 1.0, 1.0], k=1, **kw)
    # another start direction: near an equilibrium both methods apply the same linear map,
    # so with the same seed they would agree to O(d0) by construction
    other = two_trajectory(LORENZ, p, [1.0, 1.0, 1.0], seed=1, **kw)
    assert res.largest == pytest.approx(expected, rel=0.02)
    assert other.largest == pytest.approx(expected, rel=0.02)


def test_rossler_largest_exponent_matches_the_literature():
    p = ROSSLER.pack()
    kw = dict(dt=0.02, duration=20000.0, transient=200.0)
    res = lyapunov_spectrum(ROSSLER, p, [1.0, 1.0, 0.0], **kw)
    other = two_trajectory(ROSSLER, p, [1.0, 1.0, 0.0], **kw)
    # finite-time statistics: standard error about 1e-3 at this length (measured)
    assert res.largest == pytest.approx(ROSSLER_LARGEST, abs=0.004)
    assert other.largest == pytest.approx(ROSSLER_LARGEST, abs=0.004)
    assert abs(res.largest - other.largest) < 3 * math.hypot(res.uncertainty[0], other.uncertainty[0]) + 1e-3
    assert res.exponents[2] == pytest.approx(-5.3943, rel=0.015)


def test_linear_system_exponents_are_the_real_parts_of_the_eigenvalues():
    rng = np.random.default_rng(1)
    d = np.array([[0.3, 2.0, 0, 0], [-2.0, 0.3, 0, 0], [0, 0, -0.5, 0], [0, 0, 0, -1.2]])
    s = np.eye(4) + 0.5 * rng.standard_normal((4, 4))  # non-normal: eigenvectors not orthogonal
    a = s @ d @ np.linalg.inv(s)
    system, p = linear_system(a)
    expected = np.sort(np.linalg.eigvals(a).real)[::-1]
    res = lyapunov_spectrum(system, p, np.zeros(4), dt=0.01, duration=2000.0)
    other = two_trajectory(system, p, np.zeros(4), dt=0.01, duration=2000.0, seed=1)
    # finite-time error ~ log(condition of the eigenvectors) / T
    np.testing.assert_allclose(res.exponents, expected, atol=5e-3)
    assert other.largest == pytest.approx(expected[0], abs=5e-3)
    # Liouville; what remains is RK4's truncation of the tangent map (3.7e-9 measured)
    assert res.exponents.sum() == pytest.approx(np.trace(a), abs=1e-8)


def test_seeded_directions_are_reproducible():
    p = LORENZ.pack()
    kw = dict(dt=0.01, duration=100.0, transient=10.0)
    a = lyapunov_spectrum(LORENZ, p, [1.0, 1.0, 1.0], seed=7, **kw)
    b = lyapunov_spectrum(LORENZ, p, [1.0, 1.0, 1.0], seed=7, **kw)
    c = lyapunov_spectrum(LORENZ, p, [1.0, 1.0, 1.0], seed=8, **kw)
    np.testing.assert_array_equal(a.history, b.history)
    assert not np.array_equal(a.history, c.history)


def test_brake_spectrum_sum_is_the_time_average_of_the_divergence():
    """Liouville: sum of all 12 exponents over [0, T] = (1/T) * integral of trace J along
    the trajectory, the latter from an independent run and the trapezoidal rule."""
    params = BrakeParameters()
    p = pack(params)
    duration = 0.05  # from rest: the load step, a strongly varying trace
    traj = integrate(BRAKE, p, np.zeros(12), duration, dt=1e-6)
    trace = np.array([np.trace(BRAKE.jac(0.0, z, p)) for z in traj.states])
    mean_divergence = np.trapezoid(trace, traj.times) / duration
    assert np.ptp(trace) > 0.05 * abs(mean_divergence)  # the trace really varies
    errors = []
    for dt in (1e-5, 5e-6):
        res = lyapunov_spectrum(BRAKE, p, np.zeros(12), dt=dt, duration=duration, scale=brake_scale(params))
        assert res.mean_divergence_full_spectrum == pytest.approx(mean_divergence, rel=1e-7)
        errors.append(abs(res.exponents.sum() - mean_divergence))
    # the remaining difference is RK4's truncation of the tangent map (|lambda dt| = 0.17
    # for the pads' 2.7 kHz modes at 1e-5 s): small, and falling at about the method's
    # order 4 (ratio 16 asymptotically, 13.7 measured at these steps)
    assert errors[0] < 1e-4 * abs(mean_divergence)
    assert errors[1] < errors[0] / 10


def test_brake_at_stable_sliding_gives_the_largest_real_eigenvalue():
    params = BrakeParameters()  # Table 1 at p = 4000 N, v = 40 km/h: steady sliding is stable
    p = pack(params)
    expected = stable_sliding_rate(params)
    assert expected < 0
    z0 = steady_sliding(params)
    z0[8] += 1e-3  # a kick of the disc
    kw = dict(dt=1e-5, duration=2.0, align=0.5, scale=brake_scale(params))
    res = lyapunov_spectrum(BRAKE, p, z0, k=1, **kw)
    other = two_trajectory(BRAKE, p, z0, seed=1, **kw)  # another start direction
    assert res.largest == pytest.approx(expected, rel=0.01)
    assert other.largest == pytest.approx(expected, rel=0.01)


def test_largest_lyapunov_dispatches_and_checks():
    p = LORENZ.pack()
    kw = dict(dt=0.01, duration=50.0)
    assert largest_lyapunov(LORENZ, p, [1.0, 1.0, 1.0], method="tangent", **kw).method == "tangent"
    assert largest_lyapunov(LORENZ, p, [1.0, 1.0, 1.0], method="two-trajectory", **kw).method == "two-trajectory"
    with pytest.raises(ParameterError, match="unknown Lyapunov method"):
        largest_lyapunov(LORENZ, p, [1.0, 1.0, 1.0], method="wolf", **kw)
    with pytest.raises(ParameterError, match="spectrum size"):
        lyapunov_spectrum(LORENZ, p, [1.0, 1.0, 1.0], k=4, **kw)
    with pytest.raises(ParameterError, match="initial state"):
        lyapunov_spectrum(LORENZ, p, [1.0, 1.0], **kw)
    with pytest.raises(DivergenceError):
        lyapunov_spectrum(LORENZ, LORENZ.pack({"sigma": -10.0}), [1.0, 1.0, 1.0], **kw)


def test_kernels_are_compiled_once_with_explicit_signatures():
    from brakevib.dynamics import _kernels

    for kernel in (_kernels.tangent_segment, _kernels.two_trajectory_segment, _kernels.orbit_segment):
        kernel.get_compile_result(kernel.declared_signature)  # compiled (or loaded) on first use
        assert len(kernel.signatures) == 1 and not kernel._can_compile  # one version serves every system
        assert type(kernel._cache).__name__ == "FunctionCache"  # cache=True: on disk
        assert not kernel.targetoptions.get("fastmath", False)
