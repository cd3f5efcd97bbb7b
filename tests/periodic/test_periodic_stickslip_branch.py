"""The branch of cycles through grazing (issue 9): where the loss of stability is
subcritical, the unstable smooth branch from the Hopf point grazes, the family switches
to the event-driven flow, and the stick-slip branch goes on from the grazing cycle in the
other direction: the combined branch turns at the grazing value. Checked on the belt with
the decaying law (c = 0.05, delta = 3) against stick-slip cycles shot independently from
long event-driven simulations, against the stick-slip cycle taken straight from a
simulation ever closer to grazing, and against event-driven sweeps. (The brake's case,
which shares the smooth branch of test_periodic_continuation.py, is tested there.)"""

import numpy as np
import pytest

from brakevib.model.belt import BELT, BELT_CONTACTS
from brakevib.model.friction import FrictionLaw
from brakevib.periodic import (ContinuationSettings, EventFlow, SmoothFlow, continue_from_hopf,
                               continue_through_grazing, family_of, guess_from_simulation, shoot)  # fmt: skip
from brakevib.simulation import belt_vector
from brakevib.stability import BeltProblem, critical_value
from brakevib.stickslip import integrate_events

DECAYING_BELT = dict(m=1.0, k=1.0, c=0.05, N=1.0, mu_s=1.0, delta=3.0)


def release(v):
    """The belt's release point: q' = v, k q + c v = mu_s N (every stick ends there)."""
    return np.array([1.0 - 0.05 * v, v])


@pytest.fixture(scope="module")
def belt():
    p = belt_vector({**DECAYING_BELT, "belt_speed": 1.0}, FrictionLaw.of("decaying", "sgn"))
    problem = BeltProblem(dict(zip(BELT.parameter_names, p)))
    onset = critical_value(problem, "belt_speed", 0.5, 10.0)
    family = family_of(problem, "belt_speed", flow=SmoothFlow(problem.system, max_evaluations=30_000))
    settings = ContinuationSettings(max_points=80, parameter_scale=0.3, max_step=0.5)
    smooth = continue_from_hopf(problem, "belt_speed", onset.critical_value, family=family, settings=settings)
    branch = continue_through_grazing(smooth, EventFlow(BELT_CONTACTS), settings=settings)
    return problem, onset, smooth, branch


def test_belt_branch_turns_at_grazing_onto_stable_stick_slip_cycles(belt):
    problem, onset, smooth, branch = belt
    assert smooth.stopped == "grazing"
    g = branch.grazing
    v_g = g.value
    assert v_g == pytest.approx(4.9968, abs=1e-3)
    kinds = [pt.kind for pt in branch.points]
    first = kinds.index("stick-slip")
    assert set(kinds[:first]) == {"smooth"} and set(kinds[first:]) == {"stick-slip"}
    assert len(kinds) - first > 20
    smooth_pts, stick = branch.points[:first], branch.points[first:]
    assert not any(pt.orbit.stable for pt in smooth_pts)  # the unstable branch from the subcritical Hopf point
    assert all(pt.orbit.stable for pt in stick)  # saltation monodromy: multipliers 1 and 0
    assert all(abs(pt.orbit.multipliers[1]) < 1e-10 and pt.orbit.transitions >= 2 for pt in stick)
    # the combined branch's parameter is largest at the grazing cycle: both branches lie below it
    values = branch.values()
    assert values.max() == pytest.approx(v_g, abs=1e-12)
    assert np.all(np.array([pt.value for pt in stick]) < v_g)
    assert branch.info["turns_at_grazing"] is True
    # non-smooth: the tangent's parameter component is far from zero on both sides of the turn
    assert branch.info["grazing_tangent_parameter"] > 0.9
    assert branch.info["stick_slip_tangent_parameter"] < -0.9
    folds = [s for s in branch.special if s.type == "fold"]
    assert len(folds) == 1 and folds[0].value == v_g and "non-smooth, at grazing" in folds[0].note
    assert [s.type for s in branch.special] == ["hopf", "grazing", "fold"]
    # the stick-slip branch, extrapolated linearly back to v_g, meets the grazing cycle
    a0, a1 = (pt.orbit.amplitudes[0] for pt in stick[:2])
    v0, v1 = stick[0].value, stick[1].value
    assert a0 + (a0 - a1) / (v0 - v1) * (v_g - v0) == pytest.approx(g.orbit.amplitudes[0], rel=1e-5)
    assert stick[0].orbit.period == pytest.approx(g.orbit.period, rel=1e-4)


def test_belt_stick_slip_branch_agrees_with_cycles_shot_from_simulations(belt):
    problem, onset, smooth, branch = belt
    stick = [pt for pt in branch.points if pt.kind == "stick-slip" and pt.value > 0.5]
    flow = EventFlow(BELT_CONTACTS)
    checked = 0
    for pt in stick[:: max(1, len(stick) // 5)]:
        v = pt.value
        p = problem.vector({"belt_speed": v})
        run = integrate_events(BELT_CONTACTS, p, release(v), 150.0, sample_interval=0.05)
        late = run.states[run.times > 100.0]
        z, T = guess_from_simulation(flow, p, late[np.argmin(late[:, 1])], 0.0, 3 * pt.orbit.period)
        orbit = shoot(flow, p, z, T)
        # measured: period to 2.3e-11, amplitude to 6.6e-12 relative (4.97 ... 1.37 m/s)
        assert orbit.period == pytest.approx(pt.orbit.period, rel=1e-8), v
        assert orbit.amplitudes[0] == pytest.approx(pt.orbit.amplitudes[0], rel=1e-8), v
        checked += 1
    assert checked >= 4


def test_belt_stick_slip_cycle_tends_to_the_grazing_cycle(belt):
    """The simulated stick-slip cycle (from the release point, one period: the cycle
    itself, its multiplier is 0) approaches the grazing cycle as v -> v_g from below: the
    stable and the unstable cycle meet there. (Closer than about 1e-4 v_g the integrator
    steps over the return's shallow crossing of vr = 0, a bump of ~1e-4 m/s, and sees a
    stick only every few loops: the limit of this check.)"""
    problem, onset, smooth, branch = belt
    g = branch.grazing
    errors = []
    for gap in (3e-3, 1e-3, 3e-4):
        v = g.value * (1 - gap)
        p = problem.vector({"belt_speed": v})
        run = integrate_events(BELT_CONTACTS, p, release(v), 30 * g.orbit.period, sample_interval=1e-3)
        slips = [t.time for t in run.transitions if t.kind == "slip"]
        assert len(slips) >= 2
        period = slips[-1] - slips[-2]  # from the release point back to it
        q = run.states[(run.times >= slips[-2]) & (run.times <= slips[-1]), 0]
        amplitude = 0.5 * (q.max() - q.min())
        errors.append((abs(period / g.orbit.period - 1), abs(amplitude / g.orbit.amplitudes[0] - 1)))
        assert errors[-1][0] < 0.1 * gap and errors[-1][1] < 2 * gap
    # the amplitude's error falls with the distance from grazing (first order)
    assert errors[0][1] > 2 * errors[1][1] > 4 * errors[2][1]


def test_belt_sweeps_see_stick_slip_disappear_at_the_turning_point(belt):
    """An event-driven sweep up from stick-slip keeps sticking to just below v_g and
    settles to steady sliding just above it. The state is carried from value to value at
    the last stick (the belt speed stepped while the mass sticks, which it follows), else
    at the end of the run."""
    problem, onset, smooth, branch = belt
    v_g = branch.grazing.value
    z = release(0.995 * v_g)
    seen = []
    for f in (0.995, 0.999, 1.001, 1.003):
        v = f * v_g
        z[1] = v if z[1] is None else z[1]
        run = integrate_events(BELT_CONTACTS, problem.vector({"belt_speed": v}), z.astype(float), 300.0,
                               sample_interval=0.05)  # fmt: skip
        seen.append(bool(np.max(run.states[run.times > 200.0][:, 1] - v) > -1e-9))
        sticks = [t for t in run.transitions if t.kind == "stick"]
        z = np.array([sticks[-1].state[0], None], dtype=object) if sticks else run.final_state.astype(object)
    assert seen == [True, True, False, False]
