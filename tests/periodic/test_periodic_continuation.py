"""Continuation of limit-cycle branches (issue 9) against independent results: the Hopf
normal form's branches (radius sqrt(mu); the subcritical fold at mu = -1/4, r^2 = 1/2),
the averaging formula of the belt with the paper's cubic law (Thomsen & Fidlin 2003),
the square-root growth of the brake's supercritical branch, and, where the onset is
subcritical (the decaying law), the unstable branch ending where event-driven
simulations see the stick-slip cycle disappear."""

import math

import numpy as np
import pytest

from brakevib.model.belt import BELT, BELT_CONTACTS
from brakevib.model.friction import FrictionLaw
from brakevib.model.hopf import HOPF, SUBCRITICAL
from brakevib.periodic import (ContinuationSettings, EventFlow, SlidingFlow, continue_from_hopf,
                               continue_through_grazing, family_of, steady_branch)  # fmt: skip
from brakevib.simulation import belt_vector
from brakevib.stability import BeltProblem, BrakeProblem, StabilityProblem, critical_value
from brakevib.stickslip import integrate_events


def test_supercritical_normal_form_branch_is_sqrt_mu_with_period_2_pi_over_omega():
    problem = StabilityProblem(HOPF, {"omega": 2.0})
    branch = continue_from_hopf(problem, "mu", 0.0, settings=ContinuationSettings(bounds=(-1, 1), max_points=30))
    mu = branch.values()
    amplitude = np.array([pt.orbit.amplitudes[0] for pt in branch.points])
    assert mu.max() > 0.5 and np.all(mu > 0)
    assert np.allclose(amplitude, np.sqrt(mu), rtol=1e-7)
    assert np.allclose([pt.orbit.period for pt in branch.points], math.pi, rtol=1e-9)
    assert all(pt.orbit.stable for pt in branch.points)
    assert branch.info["nature"] == "supercritical"
    assert branch.info["normal_form_coefficient"] == pytest.approx(1.0, rel=1e-4)  # mu = r^2
    assert [s.type for s in branch.special] == ["hopf"]


def test_subcritical_normal_form_branch_is_unstable_and_turns_at_the_fold():
    problem = StabilityProblem(HOPF, SUBCRITICAL)
    branch = continue_from_hopf(problem, "mu", 0.0, settings=ContinuationSettings(bounds=(-1, 1), max_points=40))
    assert branch.info["nature"] == "subcritical"
    folds = [s for s in branch.special if s.type == "fold"]
    assert len(folds) == 1
    # r' = r (mu + r^2 - r^4): the two cycles r^2 = (1 +- sqrt(1 + 4 mu)) / 2 meet at mu = -1/4
    assert folds[0].value == pytest.approx(-0.25, abs=1e-8)
    assert folds[0].amplitude == pytest.approx(math.sqrt(0.5), rel=1e-4)
    for pt in branch.points:
        r2 = pt.orbit.amplitudes[0] ** 2
        small = r2 < 0.5
        assert pt.value == pytest.approx(r2 * r2 - r2, abs=1e-8)
        assert pt.orbit.stable == (not small) or abs(r2 - 0.5) < 1e-2


def averaging_amplitude(v, c=0.05, N=1.0, k=1.0, m=1.0, mu_s=0.57, mu_m=0.35, v_m=0.5):
    """First-order averaging of m u'' + k u = -c u' + N [mu(-v + u') - mu(-v)] with the
    cubic law mu(vr) = mu_s + alpha vr - beta vr^3 (vr < 0): the u'^2 term does no work
    over a cycle, so with u = a cos(w t), w^2 = k / m,
        da/dt = a (N (alpha - 3 beta v^2) - c) / (2 m) - 3 N beta w^2 a^3 / (8 m),
    a^2 = 4 (N (alpha - 3 beta v^2) - c) / (3 N beta w^2) (Thomsen & Fidlin, Int. J.
    Non-Linear Mech. 38, 2003, Eq. for the pure-slip amplitude; derived here anew)."""
    alpha, beta = 1.5 * (mu_s - mu_m) / v_m, 0.5 * (mu_s - mu_m) / v_m**3
    d = N * (alpha - 3 * beta * v * v) - c
    return math.sqrt(max(4 * d / (3 * N * beta * k / m), 0.0))


def test_belt_with_the_cubic_law_follows_the_averaging_formula_near_the_hopf_point():
    problem = BeltProblem({"c": 0.05})
    onset = critical_value(problem, "belt_speed", 0.05, 1.0)
    alpha, beta = 0.66, 0.88
    assert onset.critical_value == pytest.approx(math.sqrt((alpha - 0.05) / (3 * beta)), rel=1e-9)
    branch = continue_from_hopf(problem, "belt_speed", onset.critical_value,
                                settings=ContinuationSettings(max_points=40))
    assert branch.info["nature"] == "supercritical"
    errors = []
    for pt in branch.points[1:]:
        a = averaging_amplitude(pt.value)
        errors.append((a, abs(pt.orbit.amplitudes[0] / a - 1)))
        assert pt.orbit.stable
        assert pt.orbit.period == pytest.approx(2 * math.pi, rel=0.05)
    near = [e for a, e in errors if a < 0.03]
    far = [e for a, e in errors if 0.1 < a < 0.3]
    # averaging is first order: the error falls with the amplitude squared towards the Hopf point
    assert near and max(near) < 1e-3
    assert far and max(far) < 0.05


@pytest.fixture(scope="module")
def brake_branch():
    problem = BrakeProblem()
    onset = critical_value(problem, "pressure", 1000, 100000, fixed={"speed": 30})
    family = family_of(problem, "pressure", fixed={"speed": 30}, coordinate="x2")
    branch = continue_from_hopf(problem, "pressure", onset.critical_value, fixed={"speed": 30}, family=family,
                                settings=ContinuationSettings(max_points=14))
    return problem, onset, branch


def test_brake_onset_at_30_kmh_is_supercritical_with_a_sqrt_branch(brake_branch):
    problem, onset, branch = brake_branch
    assert onset.critical_value == pytest.approx(12569.67, rel=1e-5)  # the stability analysis's value
    assert 1 / branch.points[0].orbit.period == pytest.approx(onset.frequency_hz, rel=1e-6)
    assert branch.info["nature"] == "supercritical"
    p = branch.values()
    a = np.array([pt.orbit.amplitudes[branch.family.response] for pt in branch.points])
    assert np.all(p > onset.critical_value)  # cycles on the unstable side of steady sliding
    assert all(pt.orbit.stable for pt in branch.points[1:])
    # amplitude^2 proportional to p - p_H near the Hopf point (the normal form's sqrt law)
    ratio = a**2 / (p - onset.critical_value)
    assert a.max() > 30 * a[0]
    assert np.ptp(ratio) < 1e-3 * ratio.mean()  # measured: 3.5e-5 m^2/N over 4.8e-6 ... 1.9e-4 m
    assert np.all(np.array([pt.margin for pt in branch.points]) < 0)  # sliding throughout


def test_steady_branch_agrees_with_the_onset(brake_branch):
    problem, onset, _ = brake_branch
    pc = onset.critical_value
    steady = steady_branch(problem, "pressure", np.array([0.99 * pc, 1.01 * pc]), fixed={"speed": 30},
                           coordinate="x2")
    assert steady["steady_stable"].values.tolist() == [1, 0]
    assert steady["steady_response"].attrs["units"] == "m"


DECAYING_BELT = dict(m=1.0, k=1.0, c=0.05, N=1.0, mu_s=1.0, delta=3.0)
"""The benchmark belt with damping: mu = mu_s / (1 + delta |vr|) falls ever more gently,
so the cubic term of the friction force is destabilising: a subcritical onset."""


@pytest.fixture(scope="module")
def decaying_belt():
    p = belt_vector({**DECAYING_BELT, "belt_speed": 1.0}, FrictionLaw.of("decaying", "sgn"))
    problem = BeltProblem(dict(zip(problem_names(), p)))
    onset = critical_value(problem, "belt_speed", 0.5, 10.0)
    # every contact held sliding: trial orbits past grazing are virtual cycles, not stuck on the jump of sgn
    family = family_of(problem, "belt_speed", flow=SlidingFlow(problem.system))
    branch = continue_from_hopf(problem, "belt_speed", onset.critical_value, family=family,
                                settings=ContinuationSettings(max_points=120, parameter_scale=0.3, max_step=0.5))
    return problem, onset, branch


def problem_names():
    return BELT.parameter_names


def test_decaying_law_onset_is_subcritical_and_its_branch_unstable_up_to_grazing(decaying_belt):
    problem, onset, branch = decaying_belt
    # c = N mu_s delta / (1 + delta v)^2 at the onset
    assert onset.critical_value == pytest.approx((math.sqrt(60) - 1) / 3, rel=1e-9)
    assert onset.unstable_side == "below"
    assert branch.info["nature"] == "subcritical"
    assert np.all(branch.values() >= onset.critical_value - 1e-9)  # on the stable side of steady sliding
    assert not any(pt.orbit.stable for pt in branch.points)
    assert branch.stopped == "grazing"
    grazing = branch.special[-1]
    assert grazing.type == "grazing"
    # at grazing the velocity amplitude reaches the belt speed
    assert grazing.amplitude == pytest.approx(grazing.value, rel=0.02)


def test_stick_slip_cycle_disappears_where_the_unstable_branch_grazes(decaying_belt):
    """The non-smooth fold: the stable stick-slip cycle and the unstable sliding cycle
    meet at the grazing orbit. Event-driven runs from a stick start keep sticking just
    below the grazing speed and settle to steady sliding just above it (a sweep down
    from stick-slip loses it there; a sweep up from steady sliding keeps sliding to the
    Hopf point)."""
    problem, onset, branch = decaying_belt
    v_g = branch.special[-1].value
    for v, sticks in ((0.97 * v_g, True), (1.03 * v_g, False), (0.5 * (onset.critical_value + v_g), True)):
        p = belt_vector({**DECAYING_BELT, "belt_speed": v}, FrictionLaw.of("decaying", "event"))
        start = np.array([(1.0 - 0.05 * v) / 1.0, v])  # just released from a stick
        run = integrate_events(BELT_CONTACTS, p, start, 400.0, sample_interval=0.05)
        late = run.states[run.times > 300.0]
        assert (np.max(late[:, 1] - v) > -1e-9) == sticks, v
    # and between the Hopf point and the fold, steady sliding attracts small disturbances too
    v = 0.5 * (onset.critical_value + v_g)
    p = belt_vector({**DECAYING_BELT, "belt_speed": v}, FrictionLaw.of("decaying", "event"))
    z_eq = problem.equilibrium(problem.vector({"belt_speed": v}))
    run = integrate_events(BELT_CONTACTS, p, z_eq + np.array([0.0, 0.05]), 300.0, sample_interval=0.05)
    assert np.max(np.abs(run.states[-200:, 1])) < 1e-3


@pytest.fixture(scope="module")
def decaying_brake():
    problem = BrakeProblem(friction=FrictionLaw.of("decaying", "sgn", delta=0.05))
    onset = critical_value(problem, "pressure", 1000, 100000, fixed={"speed": 30})
    family = family_of(problem, "pressure", fixed={"speed": 30}, coordinate="x2", flow=SlidingFlow(problem.system))
    branch = continue_from_hopf(problem, "pressure", onset.critical_value, fixed={"speed": 30}, family=family,
                                settings=ContinuationSettings(max_points=60, parameter_scale=0.05 * onset.critical_value,
                                                              max_step=0.5))  # fmt: skip
    return onset, branch


def test_brake_with_the_decaying_law_has_a_subcritical_onset_and_an_unstable_branch(decaying_brake):
    onset, branch = decaying_brake
    assert onset.critical_value == pytest.approx(10385.70, rel=1e-5)
    assert branch.info["nature"] == "subcritical"
    assert np.all(branch.values() <= onset.critical_value)  # on the stable side: pressures below the onset
    assert not any(pt.orbit.stable for pt in branch.points)
    assert branch.stopped == "grazing"
    # measured: grazing at 9706.6 N, x2 amplitude 4.81e-3 m (disc velocity amplitude = 8.33 m/s)
    assert 9000 < branch.special[-1].value < 10000


def test_brake_stick_slip_cycle_disappears_at_the_grazing_pressure(decaying_brake):
    """Event-driven runs from a stick (both pads at vr = 0): stick-slip persists just above
    the grazing pressure and dies out just below it, as a sweep down from stick-slip sees."""
    from brakevib.model.brake import BRAKE_CONTACTS, SPEED, relative_velocities

    onset, branch = decaying_brake
    p_g = branch.special[-1].value
    problem = BrakeProblem(friction=FrictionLaw.of("decaying", "event", delta=0.05))
    for pressure, sticks in ((1.01 * p_g, True), (0.99 * p_g, False)):
        p = problem.vector({"pressure": pressure, "speed": 30})
        start = problem.far_states(p, problem.equilibrium(p))[1]
        run = integrate_events(BRAKE_CONTACTS, p, start, 0.6, sample_interval=2e-5, rtol=1e-9, atol=1e-12)
        vr1, vr3 = relative_velocities(run.states[run.times > 0.5], p[SPEED])
        assert (max(vr1.max(), vr3.max()) > -1e-6) == sticks, pressure


def test_brake_stick_slip_branch_turns_at_grazing_inside_the_sweeps_bracket(decaying_brake):
    """Through grazing: the stick-slip branch goes back up in pressure from the grazing
    cycle, every cycle stable; the combined branch turns at the grazing pressure, inside
    the bracket 9650 ... 9750 N of a sweep down from stick-slip (docs/periodic.md)."""
    from brakevib.model.brake import BRAKE_CONTACTS

    onset, smooth = decaying_brake
    settings = ContinuationSettings(max_points=len(smooth.points) + 7, parameter_scale=0.05 * onset.critical_value,
                                    max_step=0.5)  # fmt: skip
    branch = continue_through_grazing(smooth, EventFlow(BRAKE_CONTACTS, rtol=1e-10, atol=1e-13), settings=settings)
    p_g = branch.grazing.value
    assert p_g == pytest.approx(9706.6, abs=0.5)
    assert 9650 < p_g < 9750
    stick = [pt for pt in branch.points if pt.kind == "stick-slip"]
    assert len(stick) == 6
    # measured: the first at 9711.8 N (x2 amplitude 4.816e-3 m), nontrivial |multipliers| 0.979, 0.940
    assert all(pt.orbit.stable and pt.value > p_g and pt.orbit.transitions == 4 for pt in stick)
    assert branch.values().min() == pytest.approx(p_g, abs=1e-9)
    assert branch.info["turns_at_grazing"] is True
    fold = [s for s in branch.special if s.type == "fold"]
    assert len(fold) == 1 and fold[0].value == p_g and "non-smooth" in fold[0].note
