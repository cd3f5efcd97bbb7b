"""Event-driven stick-slip integration (issue 7) against independent results: the belt's
piecewise solution, closed-form stick phases, the model's own smooth kernels and finite
differences, and the periodicity of the brake's stick-slip cycle."""

import json
import math
import sys

import numpy as np
import pytest

from brakevib import BrakeParameters, ParameterError, steady_sliding
from brakevib.model.belt import BELT, BELT_CONTACTS
from brakevib.model.brake import BRAKE, BRAKE_CONTACTS, pack
from brakevib.model.contacts import SLIP_NEGATIVE, SLIP_POSITIVE, SMOOTH, STICK
from brakevib.model.friction import FrictionLaw
from brakevib.simulation import belt_vector, simulate, simulate_system
from brakevib.stickslip import integrate_events
from brakevib.stickslip.cycle import final_cycle
from brakevib.stickslip.reference import belt_cycle

BELT_VALUES = dict(m=1.0, k=1.0, c=0.0, N=1.0, mu_s=1.0, belt_speed=0.2, delta=3.0)
"""The issue's belt: decaying law mu = -mu_s sgn(vr) / (1 + delta |vr|)."""


def belt_p(treatment="event", eps=None, **changes):
    return belt_vector({**BELT_VALUES, **changes}, FrictionLaw.of("decaying", treatment, eps))


@pytest.fixture(scope="module")
def reference():
    return belt_cycle(belt_p(), rtol=1e-12, atol=1e-14)


@pytest.fixture(scope="module")
def belt_run():
    return integrate_events(BELT_CONTACTS, belt_p(), np.zeros(2), 300.0, sample_interval=0.01, rtol=1e-10, atol=1e-12)


def test_piecewise_reference_is_converged_to_many_digits(reference):
    tighter = belt_cycle(belt_p(), rtol=1e-13, atol=1e-15)
    assert tighter.period == pytest.approx(reference.period, rel=1e-10)
    assert tighter.amplitude == pytest.approx(reference.amplitude, rel=1e-10)
    # closed-form pieces: the release point is mu_s N / k and the stick phase is linear
    assert reference.release_q == 1.0
    assert reference.stick_time == pytest.approx((1.0 - reference.stick_q) / 0.2, rel=1e-14)


def test_event_driven_cycle_reproduces_the_piecewise_solution(reference, belt_run):
    cycle = final_cycle(belt_run, observed=0)
    assert cycle["multiplicity"] == 1
    assert cycle["period_s"] == pytest.approx(reference.period, rel=1e-6)
    assert cycle["amplitude"] == pytest.approx(reference.amplitude, rel=1e-6)
    # measured: both agree to ~3e-10 at rtol 1e-10
    assert abs(cycle["period_s"] / reference.period - 1) < 1e-8
    assert abs(cycle["amplitude"] / reference.amplitude - 1) < 1e-8


@pytest.mark.parametrize("every", [1, 10, 50])
def test_period_of_the_sampled_stick_slip_cycle_from_interpolated_crossings(reference, belt_run, every):
    """The belt's cycle read off its samples only (every 0.01, 0.1, 0.5 s, as a sampled
    run is): the period between interpolated crossings of the cycle's mean agrees with the
    piecewise solution far inside one sample (maxima, parabola-refined, were off by
    4e-6 to 6e-5 s)."""
    from brakevib.stickslip.cycle import sampled_final_cycle

    t, q = belt_run.times[::every], belt_run.states[::every, 0]
    dt = t[1] - t[0]
    cycle = sampled_final_cycle(t, q)
    assert abs(cycle["period_s"] - reference.period) < 1e-6 * dt  # measured 1.5e-9 s at every spacing


def test_stick_phases_hold_the_velocity_and_release_at_mu_s_n(belt_run, reference):
    p = belt_p()
    stuck = belt_run.modes[:, 0] == STICK
    assert stuck.any() and (~stuck).any()
    assert np.allclose(belt_run.states[stuck, 1], 0.2, atol=1e-12, rtol=0)  # q' = v_belt
    # the holding force k q + c v stays within mu_s N = 1 while stuck
    assert np.all(np.abs(belt_run.states[stuck, 0]) <= 1.0 + 1e-12)
    entries = [tr for tr in belt_run.transitions if tr.kind == "stick"]
    releases = [tr for tr in belt_run.transitions if tr.kind == "slip"]
    assert len(entries) > 10 and len(releases) > 10
    for tr in entries:
        assert abs(tr.state[1] - 0.2) < 1e-14  # located on vr = 0 (and put back on it)
    for tr in releases:
        assert tr.state[0] == pytest.approx(1.0, abs=1e-9)  # |F| = mu_s N at the release
    # the stick phase is closed form: release time = entry time + (q_r - q_e) / v
    for a in entries:
        b = next((r for r in releases if r.time > a.time), None)
        if b is not None:
            assert b.time == pytest.approx(a.time + (1.0 - a.state[0]) / 0.2, abs=1e-8)
    assert p[BELT.parameter_names.index("delta")] == 3.0


def test_cli_reports_period_and_amplitude_of_the_final_cycle(reference, in_process):
    r = in_process("simulate", "--system", "belt", "--friction-law", "decaying", "--friction-model", "event",
                   "--speed", "0.2 m/s", "--set", "m=1", "--set", "k=1", "--set", "c=0", "--set", "N=1",
                   "--set", "mu_s=1", "--set", "delta=3", "--duration", "300", "--json")  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["period_s"] == pytest.approx(reference.period, rel=1e-6)
    assert out["cycle_amplitude"] == pytest.approx(reference.amplitude, rel=1e-6)
    assert out["friction_law"] == "decaying" and out["friction_model"] == "event"


@pytest.mark.parametrize("v", [3.1165, 3.1151902851273814])
def test_short_slip_after_a_grazing_return_is_located(v):
    """The damped belt near 3.116 m/s (c = 0.05) comes back to vr = 0 a hair beyond
    |k q + c v| = mu_s N: its sliding reverses for a short slip of 2 eps / (k v) (eps =
    |k q + c v| - mu_s N, the hold force rising at k v) and it sticks. The whole slip fits in
    the step that starts it, which began at vr = 0 exactly: it was missed, the mass slid on
    with vr < 0 in the reversed mode into the law's pole at vr = -1/delta and the run
    failed (the continuation's branch landed on 3.11519...). The run follows the
    switching engine's (fixed-step RK4, switches located in the step), and each short
    slip lasts 2 eps / (k v) to the next order in eps."""
    p = belt_vector(dict(m=1.0, k=1.0, c=0.05, N=1.0, mu_s=1.0, delta=3.0, belt_speed=v),
                    FrictionLaw.of("decaying", "event"))  # fmt: skip
    z0 = np.array([1.0 - 0.05 * v, v])  # the release point
    run = integrate_events(BELT_CONTACTS, p, z0, 70.0, sample_interval=0.05)
    kinds = [tr.kind for tr in run.transitions]
    assert kinds[:3] == ["reversal", "stick", "slip"] and kinds.count("reversal") == 11
    for a, b in zip(run.transitions, run.transitions[1:]):
        if a.kind == "reversal":
            assert a.after == (SLIP_POSITIVE,) and b.kind == "stick"
            eps = abs(a.state[0] + 0.05 * v) - 1.0
            assert 1e-5 < eps < 1e-3  # beyond the bound, well clear of HOLD_MARGIN
            # measured: 0.3 eps to 0.6 eps off
            assert abs((b.time - a.time) / (2.0 * eps / v) - 1.0) < eps
    rk4 = simulate_system(BELT, p, z0, duration=70.0, dt=1e-3, sample_rate=20.0, switching=True)
    assert np.allclose(rk4["time"].values, run.times, rtol=0, atol=1e-9)
    assert np.abs(rk4["q"].values - run.states[:, 0]).max() < 1e-8  # measured 1.0e-9


@pytest.mark.parametrize("v", [3.1167003304376513, 3.116700329437651])
def test_slip_below_rounding_at_grazing_sticks_at_once(v):
    """Closer to grazing (eps ~ 1e-11 to 3e-10) the short slip peaks at eps^2 / (2 k v) ~
    1e-20 m/s, below vr's rounding: no step, however short, ends with vr > 0. The mass
    turned back at once and sticks (the event run failed, the switching engine slid on
    into the pole and hung there). Both engines give the same run, and every reversal
    ends in a stick before the force has moved on by 1e-6 mu_s N."""
    p = belt_vector(dict(m=1.0, k=1.0, c=0.05, N=1.0, mu_s=1.0, delta=3.0, belt_speed=v),
                    FrictionLaw.of("decaying", "event"))  # fmt: skip
    z0 = np.array([1.0 - 0.05 * v, v])
    run = integrate_events(BELT_CONTACTS, p, z0, 20.0, sample_interval=0.05)
    tr = run.transitions
    assert [x.kind for x in tr[:3]] == ["reversal", "stick", "slip"]
    for a, b in zip(tr, tr[1:]):
        if a.kind == "reversal":
            assert abs(a.state[0] + 0.05 * v) - 1.0 < 1e-9 and b.kind == "stick"
            assert (b.time - a.time) * v < 1e-6  # measured: up to 2.7e-7 s
    rk4 = simulate_system(BELT, p, z0, duration=20.0, dt=1e-3, sample_rate=20.0, switching=True)
    assert np.abs(rk4["q"].values - run.states[:, 0]).max() < 1e-8  # measured 1.0e-9


@pytest.mark.parametrize("args, culprit", [
    (["--system", "belt", "--pressure", "4000"], "--pressure"),
    (["--system", "belt", "--set", "zeta=1"], "zeta"),
    (["--system", "belt", "--set", "m=0"], "m"),
    (["--system", "wheel"], "wheel"),
    (["--friction-law", "viscous"], "viscous"),
    (["--friction-model", "smooth"], "smooth"),
    (["--friction-model", "event", "--formulation", "printed"], "consistent"),
])  # fmt: skip
def test_cli_bad_stick_slip_input_is_one_line(capsys, args, culprit):
    from brakevib.cli.main import main

    assert main(["simulate", "-t", "0.01", *args]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and culprit in err[0], err


@pytest.fixture(scope="module")
def brake_case():
    """Table 1 at p = 16 kN, v = 1 m/s: steady sliding is unstable (the disc mode's
    friction slope), the brake settles on a stick-slip cycle."""
    params = BrakeParameters().with_(pressure=16000.0, speed=1.0)
    law = FrictionLaw.of("cubic", "event")
    z0 = steady_sliding(params, law)
    z0[8] -= params.speed  # both pads start at vr = 0
    return params, pack(params, law), z0


def _finite_difference(f, z, h_rel=1e-7):
    cols = []
    for i in range(z.size):
        h = h_rel * max(1e-3, abs(z[i]))
        e = np.zeros(z.size)
        e[i] = h
        cols.append((f(z + e) - f(z - e)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("law", ["cubic", "decaying", "coulomb"])
def test_brake_mode_kernels_agree_with_the_smooth_model_and_finite_differences(brake_case, law):
    params, _, _ = brake_case
    friction = FrictionLaw.of(law, "event", delta=0.5)
    p = pack(params, friction)
    rng = np.random.default_rng(3)
    z = steady_sliding(params, friction) + rng.normal(size=12) * 1e-5
    z[6:] += rng.normal(size=6) * 0.05

    def rhs(z, modes):
        dz = np.empty(12)
        BRAKE_CONTACTS.rhs(0.0, z, p, np.array(modes, dtype=np.int64), dz)
        return dz

    vr1, vr3 = z[6] - params.speed - z[8], z[10] - params.speed - z[8]
    sliding = [SLIP_NEGATIVE if vr1 < 0 else SLIP_POSITIVE, SLIP_NEGATIVE if vr3 < 0 else SLIP_POSITIVE]
    assert np.array_equal(rhs(z, sliding), BRAKE.f(0.0, z, p))  # sliding phases are the sgn law
    assert np.array_equal(rhs(z, [SMOOTH, SMOOTH]), BRAKE.f(0.0, z, p))
    J = np.zeros((12, 12))
    BRAKE_CONTACTS.jacobian(0.0, z, p, np.array(sliding, dtype=np.int64), J)
    assert np.array_equal(J, BRAKE.jac(0.0, z, p))  # and so is their Jacobian (the SIMD sgn tangent step is theirs)
    for modes in (sliding, [STICK, sliding[1]], [sliding[0], STICK], [STICK, STICK]):
        m = np.array(modes, dtype=np.int64)
        J = np.zeros((12, 12))
        BRAKE_CONTACTS.jacobian(0.0, z, p, m, J)
        assert np.allclose(J, _finite_difference(lambda x: rhs(x, m), z), rtol=1e-6, atol=1e-6 * np.abs(J).max())
        out, grad = np.zeros((2, 3)), np.zeros((2, 3, 12))
        BRAKE_CONTACTS.contact(0.0, z, p, m, out, grad)

        def contact(x):
            o = np.zeros((2, 3))
            BRAKE_CONTACTS.contact(0.0, x, p, m, o, np.zeros((2, 3, 12)))
            return o

        assert np.allclose(grad, _finite_difference(contact, z), rtol=1e-6, atol=1e-6 * np.abs(grad).max())
        dz = rhs(z, m)
        for j, (pad, scale) in enumerate(((6, abs(dz[6])), (10, abs(dz[10])))):
            if modes[j] == STICK:  # the stick force holds d vr / dt = 0
                assert abs(dz[pad] - dz[8]) <= 1e-12 * max(scale, abs(dz[8]))


def test_brake_settles_on_a_periodic_stick_slip_cycle(brake_case):
    _, p, z0 = brake_case
    run = integrate_events(BRAKE_CONTACTS, p, z0, 0.6, rtol=1e-11, atol=1e-15)
    cycle = final_cycle(run, observed=2, tol=1e-9)
    assert cycle["period_s"] is not None
    # the cycle is the unstable disc mode (276 Hz uncoupled) turned stick-slip
    assert 1 / cycle["period_s"] == pytest.approx(math.sqrt(2.5e7 / 8.33) / (2 * math.pi), rel=0.02)
    kinds = {tr.kind for tr in run.transitions}
    assert {"stick", "slip"} <= kinds
    assert cycle["amplitude"] > 1e-4


def test_event_treatment_through_simulate_and_its_dataset(brake_case):
    params, _, z0 = brake_case
    ds = simulate(params, duration=0.05, friction=FrictionLaw.of("cubic", "event"), initial="steady",
                  perturbation={"dx2": -params.speed}, sample_rate=20_000)  # fmt: skip
    assert ds.attrs["friction_model"] == "event" and ds.attrs["friction_law"] == "cubic"
    assert ds.sizes["transition"] == ds.attrs["transitions"] > 0
    stuck = ds["stick_pad1"].values == 1
    assert stuck.any() and np.all(np.abs(ds["vr1"].values[stuck]) < 1e-9)


def test_event_treatment_needs_the_consistent_formulation(table1):
    with pytest.raises(ParameterError, match="consistent"):
        simulate(table1, duration=0.01, friction=FrictionLaw.of("cubic", "event"), formulation="printed")


def test_at_zero_speed_the_pads_stick_from_rest(table1):
    ds = simulate(table1.with_(speed=0.0), duration=0.02, friction=FrictionLaw.of("cubic", "event"))
    assert np.all(ds["stick_pad1"].values == 1) and np.all(ds["stick_pad3"].values == 1)
    # no tangential load, no tangential motion; the normal load step still rings
    assert np.max(np.abs(ds["x2"].values)) < 1e-15 and np.max(np.abs(ds["y1"].values)) > 0


def test_final_cycle_of_a_fixed_step_sgn_run_is_the_event_driven_one(brake_case):
    from brakevib.stickslip.cycle import cycle_of

    params, p, z0 = brake_case
    event = final_cycle(integrate_events(BRAKE_CONTACTS, p, z0, 0.4, rtol=1e-11, atol=1e-15), observed=2)
    ds = simulate(params, duration=0.4, dt=1e-6, sample_rate=1e6, initial="steady", perturbation={"dx2": -params.speed})
    cycle = cycle_of(ds, "x2")  # the sgn run jitters: its mean cycle
    assert cycle["period_s"] == pytest.approx(event["period_s"], rel=1e-4)  # measured 7e-6
    assert cycle["amplitude"] == pytest.approx(event["amplitude"], rel=0.05)  # measured -2.7e-2 (first order in dt)
