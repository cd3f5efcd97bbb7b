"""Lyapunov exponents across stick/slip transitions: saltation matrices against finite
differences of the event-driven flow, the trivial Floquet multiplier of an autonomous
cycle, zero for the belt's stick-slip cycle, and the two-trajectory cross-check."""

import math

import numpy as np
import pytest

from brakevib import BrakeParameters, steady_sliding
from brakevib.model.belt import BELT_CONTACTS
from brakevib.model.brake import BRAKE_CONTACTS, pack
from brakevib.model.contacts import STICK
from brakevib.model.friction import FrictionLaw
from brakevib.simulation import belt_vector
from brakevib.stickslip import integrate_events, saltation_matrix
from brakevib.stickslip.cycle import final_cycle
from brakevib.stickslip.lyapunov import saltation_lyapunov, two_trajectory_lyapunov

BELT_P = belt_vector(dict(m=1.0, k=1.0, c=0.0, N=1.0, mu_s=1.0, belt_speed=0.2, delta=3.0),
                     FrictionLaw.of("decaying", "event"))  # fmt: skip


def _uncertainty(a, b):
    """Block standard error plus the systematic error: the change of the estimate at a
    looser tolerance (saltation) or a wider separation (two trajectories)."""
    return math.hypot(float(a.uncertainty[0]), float(a.exponents[0] - b.exponents[0]))


def test_belt_stick_slip_cycle_has_largest_exponent_zero():
    settings = dict(transient=100.0, duration=1200.0, interval=6.0)
    tight = saltation_lyapunov(BELT_CONTACTS, BELT_P, np.zeros(2), rtol=1e-11, atol=1e-13, **settings)
    loose = saltation_lyapunov(BELT_CONTACTS, BELT_P, np.zeros(2), rtol=1e-9, atol=1e-11, **settings)
    u = _uncertainty(tight, loose)
    assert abs(tight.largest) <= 3 * u  # measured: -1.2e-11 +- 6.7e-9
    assert abs(tight.largest) < 1e-9  # against 1 / period = 0.083
    pair = two_trajectory_lyapunov(BELT_CONTACTS, BELT_P, np.zeros(2), d0=1e-7, rtol=1e-11, atol=1e-13, **settings)
    wider = two_trajectory_lyapunov(BELT_CONTACTS, BELT_P, np.zeros(2), d0=1e-6, rtol=1e-11, atol=1e-13, **settings)
    u = _uncertainty(pair, wider)  # block error plus the finite-separation bias
    assert abs(pair.largest) <= 3 * u  # measured: 1.4e-8 +- 1.5e-8
    assert abs(pair.largest) < 1e-7
    # every stick forgets the velocity perturbation: the second exponent is -inf
    both = saltation_lyapunov(BELT_CONTACTS, BELT_P, np.zeros(2), k=2, rtol=1e-11, atol=1e-13, **settings)
    assert both.exponents[1] == -math.inf


def test_stick_entry_saltation_projects_onto_the_stick_surface():
    run = integrate_events(BELT_CONTACTS, BELT_P, np.zeros(2), 20.0, rtol=1e-12, atol=1e-14)
    entry = next(tr for tr in run.transitions if tr.kind == "stick")
    S = saltation_matrix(BELT_CONTACTS, entry.time, entry.state, BELT_P, np.array(entry.before), np.array(entry.after), 0)
    assert np.allclose(S[1], 0.0, atol=1e-14)  # no dq perturbation survives a stick
    assert np.allclose(S @ np.array([0.2, 0.0]), [0.2, 0.0])  # the stick flow direction is kept


@pytest.fixture(scope="module")
def brake_cycle():
    params = BrakeParameters().with_(pressure=16000.0, speed=1.0)
    p = pack(params, FrictionLaw.of("cubic", "event"))
    z0 = steady_sliding(params)
    z0[8] -= params.speed
    run = integrate_events(BRAKE_CONTACTS, p, z0, 0.5, rtol=1e-12, atol=1e-16)
    cycle = final_cycle(run, observed=2)
    release = next(tr for tr in run.transitions if tr.before[tr.contact] == STICK and tr.time >= cycle["cycle_start_s"] - 1e-12)
    # a point of the cycle inside a slip phase, a tenth of a period after a release
    a = integrate_events(BRAKE_CONTACTS, p, release.state, 0.1 * cycle["period_s"], t0=release.time,
                         modes=release.after, rtol=1e-12, atol=1e-16)  # fmt: skip
    return p, z0, cycle["period_s"], a.final_time, a.final_state, a.final_modes


def test_tangent_with_saltation_matches_finite_differences_of_the_flow(brake_cycle):
    p, _, period, t0, z, modes = brake_cycle
    scale = np.r_[np.full(6, 3e-4), np.full(6, 1.0)]
    u = np.random.default_rng(1).standard_normal(12) * scale
    window = 3 * period
    run = integrate_events(BRAKE_CONTACTS, p, z, window, t0=t0, modes=modes, tangent=u[:, None], rtol=1e-12, atol=1e-16)
    assert len(run.transitions) >= 6
    linear = run.tangent[:, 0] / scale
    errors = []
    for eps in (1e-4, 1e-5):
        b = integrate_events(BRAKE_CONTACTS, p, z + eps * u, window, t0=t0, modes=modes, rtol=1e-12, atol=1e-16)
        fd = (b.final_state - run.final_state) / eps / scale
        errors.append(np.linalg.norm(fd - linear) / np.linalg.norm(linear))
    assert errors[1] < 1e-4  # measured 3.9e-5 (3.8e-4 at eps = 1e-4)
    assert errors[1] < errors[0] / 5  # the difference is the O(eps) nonlinearity, not a wrong jump


def test_monodromy_has_the_trivial_floquet_multiplier(brake_cycle):
    p, _, period, t0, z, modes = brake_cycle
    run = integrate_events(BRAKE_CONTACTS, p, z, period, t0=t0, modes=modes, tangent=np.eye(12), rtol=1e-12, atol=1e-16)
    assert np.max(np.abs(run.final_state - z) / np.r_[np.full(6, 3e-4), np.full(6, 1.0)]) < 1e-7  # on the cycle
    M = run.tangent
    f = np.empty(12)
    BRAKE_CONTACTS.rhs(t0, z, p, np.asarray(modes), f)
    assert np.linalg.norm(M @ f - f) / np.linalg.norm(f) < 1e-8  # measured 2e-10
    multipliers = np.linalg.eigvals(M)
    assert np.min(np.abs(multipliers - 1.0)) < 1e-8
    assert np.sort(np.abs(multipliers))[-2] < 1.0  # the cycle is stable


def test_saltation_and_two_trajectory_agree_on_the_brake_cycle(brake_cycle):
    p, z0, period, t0, z, modes = brake_cycle
    run = integrate_events(BRAKE_CONTACTS, p, z, period, t0=t0, modes=modes, tangent=np.eye(12), rtol=1e-12, atol=1e-16)
    floquet = np.sort(np.log(np.abs(np.linalg.eigvals(run.tangent))) / period)[::-1]
    settings = dict(transient=0.5, duration=40 * period, interval=period, align=0.3, rtol=1e-11, atol=1e-15)
    tangent = saltation_lyapunov(BRAKE_CONTACTS, p, z0, k=2, **settings)
    pair = two_trajectory_lyapunov(BRAKE_CONTACTS, p, z0, d0=1e-7, **settings)
    sigma = math.hypot(tangent.uncertainty[0], pair.uncertainty[0])
    # measured: saltation -8.4e-4 +- 3.4e-4, two trajectories 9.9e-3 +- 6.9e-3 (1/s)
    assert abs(tangent.largest - pair.largest) <= 3 * sigma
    for value in (tangent.largest, pair.largest):
        assert abs(value) < 1e-3 * abs(floquet[1])  # neutral along the flow
    # the second exponent is the cycle's leading Floquet exponent (measured -17.28 +- 0.14 vs -17.15)
    assert tangent.exponents[1] == pytest.approx(floquet[1], abs=3 * tangent.uncertainty[1] + 0.01 * abs(floquet[1]))
