"""Fixed-step RK4 with located stick/slip switches (the ``auto`` treatment, issue 14)
against independent results: the belt's piecewise stick-slip cycle, the event-driven
adaptive DOP853 reference at tight tolerances (brake at 15 kN), plain RK4 of the sgn law
where nothing switches, fourth-order convergence, and the cycle's Floquet multipliers from
the event-driven monodromy matrix."""

import math
from collections import Counter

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
from brakevib.stickslip.lyapunov import _project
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


def assert_no_chain(transitions, instant=1e-9):
    """At no instant (transitions less than ``instant`` s apart) more transitions than the
    brake's two pads, nor one pad twice."""
    times = np.array([x.time for x in transitions])
    group = np.cumsum(np.diff(times, prepend=-np.inf) >= instant)
    assert max(Counter(group).values(), default=0) <= 2
    assert max(Counter(zip(group, (x.contact for x in transitions))).values(), default=0) <= 1


def test_decaying_law_joint_releases_follow_the_event_driven_run_at_fourth_order():
    """14 kN, 5 km/h, decaying law (delta = 0.5 s/m) from rest (docs/tutorials/explorer.md):
    the pads stick and release together, one a hair after the other. A pad released an
    instant earlier sits at vr = 0 to rounding and must keep sliding the way its force
    pushes it (not reverse into the wrong direction, where this law's friction grows without
    bound: dt = 1e-5 left the box at t = 0.0124). Against the event-driven DOP853 run, the
    state on a 1 ms grid converges at fourth order, with the same switches."""
    params = BrakeParameters().with_(pressure=14000.0, speed=5 / 3.6)
    p = pack(params, FrictionLaw.of("decaying", "event", delta=0.5))
    z0 = np.zeros(12)
    ref = integrate_events(BRAKE_CONTACTS, p, z0, 0.05, sample_interval=1e-3, rtol=1e-12, atol=1e-16)
    assert_no_chain(ref.transitions)
    scale = np.r_[np.full(6, 3e-4), np.full(6, 1.0)]
    dts = (1e-5, 5e-6, 2.5e-6)
    errors = []
    for dt in dts:
        run = run_switching(BRAKE, p, z0, dt=dt, n_steps=round(0.05 / dt))
        every = round(1e-3 / dt)
        errors.append(np.max(np.abs(run.states[::every] - ref.states) / scale))
        assert np.array_equal(run.modes[::every], ref.modes)
        # a sliding pad never moves against its mode's direction (beyond rounding)
        vr = np.c_[run.states[:, 6], run.states[:, 10]] - params.speed - run.states[:, 8:9]
        assert np.all((run.modes * vr)[run.modes != STICK] > -1e-12)
        assert_no_chain(run.transitions)
        for j in range(2):
            mine = [x for x in run.transitions if x.contact == j]
            theirs = [x for x in ref.transitions if x.contact == j]
            assert [x.kind for x in mine] == [x.kind for x in theirs]
            assert max(abs(a.time - b.time) for a, b in zip(mine, theirs)) < 0.2 * dt  # measured 0.084 dt at 1e-5
    # measured: 3.7e-2, 1.6e-3, 8.5e-5 (the reference itself moves by 1.8e-5 from rtol 1e-12 to 1e-13)
    assert errors[-1] < 2e-4
    assert 3.7 < fitted_order(dts, errors) < 4.7  # measured 4.38


def test_pads_that_turn_back_to_vr_0_just_after_a_reversal_stick_as_in_the_event_driven_run():
    """12 kN, 2 km/h, decaying law (delta = 3 s/m): both pads reverse at t = 0.0128915 and,
    4 us later, inside the same RK4 step, come back to vr = 0 and stick. That return starts
    from s vr = 0, not s vr > 0: unless the step is split it went unseen and the pads slid
    on against their modes (s vr = -1.1 m/s in 30 us, beyond the law's pole at -1/delta).
    From the state before, against the event-driven run over 2 ms."""
    params = BrakeParameters().with_(pressure=12000.0, speed=2 / 3.6)
    p = pack(params, FrictionLaw.of("decaying", "event", delta=3.0))
    start = run_switching(BRAKE, p, np.zeros(12), dt=1e-5, n_steps=1280)
    z, modes, t = start.final_state, start.final_modes, start.final_time
    ref = integrate_events(BRAKE_CONTACTS, p, z, 2e-3, t0=t, modes=modes, sample_interval=1e-4, rtol=1e-12,
                           atol=1e-16)  # fmt: skip
    assert [x.kind for x in ref.transitions[:4]] == ["reversal", "reversal", "stick", "stick"]
    scale = np.r_[np.full(6, 3e-4), np.full(6, 1.0)]
    dts = (1e-5, 5e-6, 2.5e-6)
    errors = []
    for dt in dts:
        run = run_switching(BRAKE, p, z, dt=dt, n_steps=round(2e-3 / dt), t0=t, modes0=modes, every=round(1e-4 / dt))
        assert np.array_equal(run.modes, ref.modes)
        for j in range(2):
            mine = [x for x in run.transitions if x.contact == j]
            theirs = [x for x in ref.transitions if x.contact == j]
            assert [x.kind for x in mine] == [x.kind for x in theirs]
            assert max(abs(a.time - b.time) for a, b in zip(mine, theirs)) < 0.02 * dt  # measured 0.003 dt
        errors.append(np.max(np.abs(run.states - ref.states) / scale))
    # measured: 8.0e-3, 9.1e-4, 8.6e-5 (h times the pads' growth rate 1.5e5 1/s is 1.5 at 1e-5: not yet fourth order)
    assert errors[-1] < 2e-4
    assert fitted_order(dts, errors) > 3.0  # measured 3.3


def test_a_neighbour_of_the_15_kn_cycle_stays_on_it():
    """Two-trajectory exponent of the 15 kN, 10 km/h cycle at dt = 1e-5: a neighbour 1e-9
    off it (the pads' symmetry broken by a hair, so they release an instant apart) is
    renormalised every 5 ms. Both keep the same modes, no pad switches twice at an instant,
    and the largest exponent is the cycle's zero within its uncertainty, which is small
    against the leading transversal Floquet exponent (-17.15 1/s). Measured before the
    release direction was fixed: 318 +- 169 1/s, with reversal chains at every release."""
    p = pack(BrakeParameters().with_(pressure=15000.0, speed=10 / 3.6), FrictionLaw.of("cubic", "event"))
    dt, steps, d0 = 1e-5, 500, 1e-9
    run = run_switching(BRAKE, p, np.zeros(12), dt=dt, n_steps=30_000)
    z, modes, t = run.final_state, run.final_modes, run.final_time
    scale = BRAKE.scale(p)
    u = np.random.default_rng(0).standard_normal(12)
    zp = _project(BRAKE_CONTACTS, t, z + d0 * scale * u / np.linalg.norm(u), p, modes.copy())
    rates = []
    for _ in range(160):
        a = run_switching(BRAKE, p, z, dt=dt, n_steps=steps, t0=t, modes0=modes)
        b = run_switching(BRAKE, p, zp, dt=dt, n_steps=steps, t0=t, modes0=modes)
        assert np.array_equal(a.final_modes, b.final_modes)
        assert_no_chain(a.transitions)
        assert_no_chain(b.transitions)
        d = np.linalg.norm((b.final_state - a.final_state) / scale)
        rates.append(math.log(d / d0) / (steps * dt))
        z, modes, t = a.final_state, a.final_modes, a.final_time
        zp = _project(BRAKE_CONTACTS, t, z + (b.final_state - z) * (d0 / d), p, modes.copy())
    rates = rates[60:]  # 0.3 s to align with the cycle's direction
    largest, sigma = np.mean(rates), np.std(rates, ddof=1) / math.sqrt(len(rates))
    assert abs(largest) <= 3 * sigma  # measured 0.24 +- 3.2 1/s
    assert 3 * sigma < 17.15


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


def test_a_run_that_starts_sticking_carries_its_tangent_vectors_on_the_stick_constraints():
    """At v = 0 from rest both pads stick throughout. A tangent vector off the stick
    constraints (d vr != 0) is no perturbation of that motion and drifted without bound
    (largest exponent +3.9 1/s before the vectors were put on them); on them, the frozen
    pad-disc offset is a neutral direction and the rest is damped: largest exponent 0, and
    d vr stays 0 along the run (the constraint, checked on the final vectors)."""
    from brakevib.integrate.switching import onto_sticking

    p = pack(BrakeParameters().with_(pressure=1000.0, speed=0.0), FrictionLaw.of("cubic", "auto"))
    settle = run_switching(BRAKE, p, np.zeros(12), dt=1e-5, n_steps=100_000, vectors=1, qr_every=10)
    run = run_switching(BRAKE, p, settle.final_state, dt=1e-5, n_steps=100_000, t0=settle.final_time, vectors=1,
                        qr_every=10, modes0=settle.final_modes, tangent=settle.tangent)  # fmt: skip
    assert not settle.transitions and not run.transitions and list(run.final_modes) == [STICK, STICK]
    assert abs(run.log_r[0] / 1.0) < 1e-3  # 1 s after 1 s: the damped parts are down by e^-8
    out, grad = np.zeros((2, 3)), np.zeros((2, 3, 12))
    BRAKE_CONTACTS.contact(run.final_time, run.final_state, p, run.final_modes, out, grad)
    # d vr has no restoring force in stick: rounding (~1e-13 a step against the stiff rows) adds up over 2e5
    # steps to ~1e-9; a vector left off the constraints keeps a d vr of the order of its norm
    assert np.abs(grad[:, 0, :] @ run.tangent).max() < 1e-7 * np.abs(run.tangent).max()
    W = np.random.default_rng(1).standard_normal((12, 3))
    on = onto_sticking(BRAKE_CONTACTS, 0.0, np.zeros(12), p, np.array([STICK, STICK]), W)
    assert np.abs(grad[:, 0, :] @ on).max() < 1e-12 and np.allclose(np.linalg.norm(on, axis=0), np.linalg.norm(W, axis=0))


STALLED_STARTS = {
    # 10350 N, 30 km/h, decaying law (delta 0.05 s/m), both pads stuck 3 steps of 2e-5 s before
    # they release together 9e-12 s before a step's end (the basin sampler's member 429 of
    # index 3, run from its start at dt = 2e-5 s, the mode sampler of radius 6e-3)
    10350.0: (53124, [STICK, STICK], ["0x1.a3d6679f9ec0fp-13", "0x1.1646a3e72c041p-12", "-0x1.50feb7b103255p-10",
              "0x1.6353bbaa9b9e2p-70", "0x1.a3d6679f9ec14p-13", "-0x1.1646a3e72c044p-12", "-0x1.898af6581593dp-5",
              "-0x1.9fbc3f7e78c3ep-52", "-0x1.0c3435a102c05p+3", "0x1.9f0a1c0b1e52ep-57", "-0x1.898af65815848p-5",
              "-0x1.a0b8a1c9eeffep-52"]),
    # 9050 N: both pads reach vr = 0 together 1.7 us into the first step; one reverses, the
    # other sticks, and the first slides against its mode until the second releases (index 1, member 91)
    9050.0: (0, None, ["0x1.8eaf8c9276ab7p-13", "0x1.e6a5955b61ffep-13", "-0x1.67da4c719a53ap-10",
             "-0x1.0c2ac66fbdd16p-68", "0x1.8eaf8c9276ab0p-13", "-0x1.e6a5955b61ffep-13", "-0x1.0a7a7fe533864p-6",
             "0x1.88cb0a51ea064p-58", "-0x1.0f943a764d987p+3", "0x1.8736c2ee88c16p-62", "-0x1.0a7a7fe53387cp-6",
             "-0x1.06ac76c93cb92p-57"]),
}  # fmt: skip


@pytest.mark.parametrize("pressure", sorted(STALLED_STARTS))
def test_steps_where_a_pad_starts_sliding_at_vr_0_to_rounding_do_not_stall(pressure):
    """Two steps of 2e-5 s that stalled ("its parts no longer advance the time") in the
    run alone and on the ensemble. At 10350 N both pads release 9e-12 s before the step's
    end, at s vr <= 0 to rounding, and head their own way, but vr grows as t^2 and does
    not reach s vr > 0 by the step's end: the part was halved below the time resolution for
    a return that never came (it is kept whole now). At 9050 N both reach vr = 0 together:
    one reverses while the other still slides, the other then sticks, and the first heads
    on past vr = 0 at once; a crossing of its neighbour in the same step hid that, it slid
    against its mode (s vr down to -8e-4 m/s) and the step stalled at the neighbour's
    release (it turns back and sticks now, as in the event-driven run). Over 5 ms: the
    event-driven run's switches (the pads are symmetric: which is named first at a joint
    switch is rounding), no pad sliding against its mode, and every lane of both ensemble
    paths equal to the run alone, bit for bit."""
    from brakevib.ensemble.run import run_ensemble

    dt, n_steps = 2e-5, 250
    first, modes0, state = STALLED_STARTS[pressure]
    t0, z0 = first * dt, np.array([float.fromhex(x) for x in state])
    p = BRAKE.vector({"pressure": pressure, "speed": 30 / 3.6}, friction=FrictionLaw.named("decaying", delta=0.05))
    run = run_switching(BRAKE, p, z0, dt=dt, n_steps=n_steps, t0=t0, modes0=modes0)
    ref = integrate_events(BRAKE_CONTACTS, p, z0, n_steps * dt, t0=t0, modes=modes0, rtol=1e-12, atol=1e-16)
    assert len(run.transitions) >= 6  # measured 6 and 9
    assert [x.kind for x in run.transitions] == [x.kind for x in ref.transitions]
    assert max(abs(a.time - b.time) for a, b in zip(run.transitions, ref.transitions)) < 0.01 * dt  # measured 6e-4 dt
    assert np.array_equal(run.final_modes, ref.final_modes)
    vr = np.c_[run.states[:, 6], run.states[:, 10]] - p[BRAKE.parameter_names.index("speed")] - run.states[:, 8:9]
    assert np.all((run.modes * vr)[run.modes != STICK] > -1e-12)
    for path in ("fast", "generic"):
        res = run_ensemble(BRAKE, p[None], z0[None], dt, n_steps, t0=t0, switching=True, threads=1, path=path,
                           modes=None if modes0 is None else np.array([modes0]))  # fmt: skip
        assert res.status[0] < 0 and np.array_equal(res.final_state[0], run.final_state)
        assert np.array_equal(res.modes[0], run.final_modes)
