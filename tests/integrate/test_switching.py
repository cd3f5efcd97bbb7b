"""Fixed-step RK4 with located stick/slip switches (the ``auto`` treatment, issue 14)
against independent results: the belt's piecewise stick-slip cycle, the event-driven
adaptive DOP853 reference at tight tolerances (brake at 15 kN), plain RK4 of the sgn law
where nothing switches, fourth-order convergence, and the cycle's Floquet multipliers from
the event-driven monodromy matrix."""

import math

import numpy as np
import pytest

from brakevib import BrakeParameters, DivergenceError, ParameterError, steady_sliding
from brakevib.integrate.rk4 import rk4_segment
from brakevib.integrate.switching import run_switching
from brakevib.model.belt import BELT
from brakevib.model.brake import BRAKE, BRAKE_CONTACTS, pack
from brakevib.model.contacts import STICK
from brakevib.model.friction import FrictionLaw
from brakevib.model.lorenz import LORENZ
from brakevib.simulation import belt_vector
from brakevib.stickslip import integrate_events
from brakevib.stickslip.convergence import fitted_order
from brakevib.stickslip.cycle import _peaks, cycle_from_transitions, final_cycle
from brakevib.stickslip.reference import belt_cycle

BELT_P = belt_vector(dict(m=1.0, k=1.0, c=0.0, N=1.0, mu_s=1.0, belt_speed=0.2, delta=3.0),
                     FrictionLaw.of("decaying", "event"))  # fmt: skip
"""The stick-slip benchmark belt (docs/stickslip.md): period 12.0010312948 s."""


def switching_cycle(run, observed):
    """:func:`cycle_from_transitions` of a switching run, its extrema the parabola-refined
    ones of the samples."""
    tr = run.transitions
    t_hi, v_hi = _peaks(run.times, run.states[:, observed], 1.0)
    t_lo, v_lo = _peaks(run.times, run.states[:, observed], -1.0)
    nc = run.modes.shape[1]
    return cycle_from_transitions(
        np.array([x.time for x in tr]), np.array([x.contact for x in tr]),
        np.array([x.before for x in tr]).reshape(-1, nc), np.array([x.after for x in tr]).reshape(-1, nc),
        np.array([x.state for x in tr]), np.r_[t_hi, t_lo], np.r_[v_hi, v_lo], observed,
    )  # fmt: skip


def brake_start(kmh):
    """15 kN at ``kmh``: steady sliding with the disc's velocity set back by v (both pads
    start at vr = 0); the brake settles on its stick-slip cycle within 0.2 s."""
    params = BrakeParameters().with_(pressure=15000.0, speed=kmh / 3.6)
    z0 = steady_sliding(params)
    z0[8] -= params.speed
    return pack(params, FrictionLaw.of("cubic", "event")), z0


@pytest.mark.parametrize("kmh", [10.0, 30.0])
def test_brake_stick_slip_cycle_equals_the_event_driven_reference(kmh):
    p, z0 = brake_start(kmh)
    ref_run = integrate_events(BRAKE_CONTACTS, p, z0, 0.3, rtol=1e-12, atol=1e-16)
    ref = final_cycle(ref_run, observed=2)
    run = run_switching(BRAKE, p, z0, dt=2e-6, n_steps=150_000)
    got = switching_cycle(run, observed=2)
    assert got["multiplicity"] == ref["multiplicity"] == 1
    # measured at dt = 2e-6 s: period 2.1e-11 / 6.3e-13, amplitude 3.0e-10 / 4.6e-10 (10 / 30 km/h)
    assert got["period_s"] == pytest.approx(ref["period_s"], rel=1e-6)
    assert got["amplitude"] == pytest.approx(ref["amplitude"], rel=1e-4)
    # each contact switches as in the reference, each switch located in time within the step
    # (the symmetric pads switch at one instant, in either order)
    for j in range(2):
        mine = [x for x in run.transitions if x.contact == j]
        theirs = [x for x in ref_run.transitions if x.contact == j]
        assert [x.kind for x in mine] == [x.kind for x in theirs]
        assert max(abs(a.time - b.time) for a, b in zip(mine, theirs)) < 1e-3 * run.dt


def test_belt_benchmark_converges_at_fourth_order():
    ref = belt_cycle(BELT_P, rtol=1e-12, atol=1e-14)
    dts = (0.04, 0.02, 0.01)
    errors = []
    for dt in dts:
        run = run_switching(BELT, BELT_P, np.zeros(2), dt=dt, n_steps=int(round(100.0 / dt)))
        errors.append(switching_cycle(run, observed=0)["period_s"] / ref.period - 1)
    # measured: 1.9e-7, 1.3e-8, 8.1e-10 (order 3.94)
    assert abs(errors[-1]) < 2e-9
    assert 3.7 < fitted_order(dts, errors) < 4.3


def test_brake_final_state_converges_at_fourth_order_to_the_event_driven_run():
    p, z0 = brake_start(10.0)
    ref = integrate_events(BRAKE_CONTACTS, p, z0, 0.06, rtol=1e-12, atol=1e-16)
    scale = np.r_[np.full(6, 3e-4), np.full(6, 1.0)]
    dts = (8e-6, 4e-6, 2e-6)
    errors = [np.max(np.abs(run_switching(BRAKE, p, z0, dt=dt, n_steps=int(round(0.06 / dt))).final_state
                            - ref.final_state) / scale) for dt in dts]  # fmt: skip
    assert 3.7 < fitted_order(dts, errors) < 4.3  # measured 4.0x


def test_where_nothing_switches_the_run_is_plain_rk4_of_the_sgn_law():
    """Steady sliding at 6 kN, perturbed: both pads slide throughout, and every step is the
    sgn law's RK4 step bit for bit (the slip modes' field is the sgn law's)."""
    params = BrakeParameters().with_(pressure=6000.0, speed=5.0)
    z0 = steady_sliding(params) + np.r_[np.zeros(8), 0.01, np.zeros(3)]
    run = run_switching(BRAKE, pack(params, FrictionLaw.of("cubic", "event")), z0, dt=1e-6, n_steps=3000, every=10)
    assert run.transitions == []
    out = np.empty((300, 12))
    z = z0.copy()
    assert rk4_segment(BRAKE.rhs, z, pack(params, FrictionLaw.of("cubic", "sgn")), 0.0, 1e-6, 300, 10, out, 1e3) == -1
    assert np.array_equal(run.states[1:], out)
    assert np.array_equal(run.final_state, z)


def test_return_to_the_cycle_follows_the_event_driven_floquet_multipliers():
    """From its symmetric start the brake returns to the 15 kN cycle at each release by the
    leading multiplier pair of the symmetric motions; the event-driven monodromy matrix
    (saltation matrices, DOP853 at rtol 1e-12) has it among its eigenvalues."""
    p, z0 = brake_start(10.0)
    run = run_switching(BRAKE, p, z0, dt=2e-6, n_steps=80_000)
    releases = [x for x in run.transitions if x.contact == 0 and x.before[0] == STICK]
    scale = np.r_[np.full(6, 3e-4), np.full(6, 1.0)]
    # the cycle's release point: the last release, where the transient has died out to rounding
    D = np.array([(x.state - releases[-1].state) / scale for x in releases[10:30]])
    X = np.stack([D[1:-1].ravel(), D[:-2].ravel()], 1)
    (c1, c0), *_ = np.linalg.lstsq(X, D[2:].ravel(), rcond=None)  # D_k+2 = c1 D_k+1 + c0 D_k: one complex pair
    returned = np.roots([1.0, -c1, -c0])
    last = releases[-1]
    period = releases[-1].time - releases[-2].time
    mono = integrate_events(BRAKE_CONTACTS, p, last.state, period, t0=last.time, modes=last.after, tangent=np.eye(12),
                            rtol=1e-12, atol=1e-16)  # fmt: skip
    multipliers = np.linalg.eigvals(mono.tangent)
    for mu in returned:
        closest = multipliers[np.argmin(np.abs(multipliers - mu))]
        assert abs(mu - closest) < 1e-3 * abs(closest)  # measured: 0.28520 +- 0.16311 i


def test_saltation_exponent_of_the_cycle_is_zero():
    """The largest Lyapunov exponent of the 15 kN cycle, from one tangent vector carried
    through every switch by its saltation matrix, is zero within its uncertainty (the
    cycle's trivial Floquet multiplier). Blocks span whole periods from one phase (mid-slip),
    so that the along-flow factor |f(z)| cancels between their ends."""
    p, z0 = brake_start(10.0)
    dt = 2e-6
    run = run_switching(BRAKE, p, z0, dt=dt, n_steps=50_000)
    releases = [x.time for x in run.transitions if x.contact == 0 and x.before[0] == STICK]
    period = releases[-1] - releases[-2]
    # the vector aligns for 0.25 s (the slowest transversal direction decays at 17 1/s)
    first = int(round((releases[-1] + 0.1 * period + 0.25) / dt))
    run = run_switching(BRAKE, p, run.final_state, dt=dt, n_steps=first - 50_000, t0=run.final_time,
                        modes0=run.final_modes, vectors=1, qr_every=1000)  # fmt: skip
    edges = [first + int(round(b * 6 * period / dt)) for b in range(11)]
    z, modes, W = run.final_state, run.final_modes, run.tangent / np.linalg.norm(run.tangent)
    rates = []
    for a, b in zip(edges[:-1], edges[1:]):
        r = run_switching(BRAKE, p, z, dt=dt, n_steps=b - a, t0=a * dt, modes0=modes, tangent=W, qr_every=b - a)
        z, modes, W = r.final_state, r.final_modes, r.tangent
        rates.append(r.log_r[0] / ((b - a) * dt))
    largest, sigma = np.mean(rates), np.std(rates, ddof=1) / math.sqrt(len(rates))
    assert abs(largest) <= 3 * sigma  # measured 0.008 +- 0.12 1/s
    assert sigma < 0.02 * 17.15  # against the leading transversal Floquet exponent, -17.15 1/s


def test_bad_input_and_divergence():
    p, z0 = brake_start(10.0)
    with pytest.raises(ParameterError, match="no friction contacts"):
        run_switching(LORENZ, LORENZ.pack(), np.ones(3), dt=0.01, n_steps=10)
    with pytest.raises(ParameterError, match="shape"):
        run_switching(BRAKE, p, z0[:5], dt=1e-6, n_steps=10)
    with pytest.raises(ParameterError, match="dt"):
        run_switching(BRAKE, p, z0, dt=-1.0, n_steps=10)
    with pytest.raises(DivergenceError, match="left the box"):
        run_switching(BRAKE, p, z0, dt=1e-6, n_steps=10, bound=1e-9)


def test_the_cheap_contact_checks_are_the_contact_kernels_event_functions():
    """The shortcuts of the sliding and sticking steps (the contacts' ``velocities`` kernel,
    the brake's ``modes_hold``) decide as the event functions of the contact kernel do, on
    states around the 15 kN cycle in every mode pair, both outcomes occurring."""
    from brakevib.model.belt import BELT_CONTACTS
    from brakevib.model.brake.stick import modes_hold

    p, z0 = brake_start(10.0)
    rng = np.random.default_rng(7)
    outcomes = set()
    for _ in range(40):
        z = z0 + rng.normal(size=12) * np.r_[np.full(6, 1e-6), np.full(6, 0.05)]
        t = rng.uniform(0.0, 0.1)
        vr = np.empty(2)
        BRAKE_CONTACTS.velocities(t, z, p, vr)
        for m in (-1, 0, 1):
            for n in (-1, 0, 1):
                modes = np.array([m, n], dtype=np.int64)
                out, grad = np.zeros((2, 3)), np.zeros((2, 3, 12))
                BRAKE_CONTACTS.contact(t, z, p, modes, out, grad)
                assert np.array_equal(vr, out[:, 0])
                g = [out[j, 2] - abs(out[j, 1]) if modes[j] == STICK else modes[j] * out[j, 0] for j in range(2)]
                holds = modes_hold(t, z, p, modes)
                assert holds == (min(g) > 0.0)
                outcomes.add((STICK in modes, holds))
    assert outcomes == {(True, True), (True, False), (False, True), (False, False)}
    vb, out = np.empty(1), np.zeros((1, 3))
    BELT_CONTACTS.velocities(0.0, np.array([0.3, -0.1]), BELT_P, vb)
    BELT_CONTACTS.contact(0.0, np.array([0.3, -0.1]), BELT_P, np.array([-1]), out, np.zeros((1, 3, 2)))
    assert vb[0] == out[0, 0]
