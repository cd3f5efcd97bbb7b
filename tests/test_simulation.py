"""The library's run functions default to the systems' run settings (RunSettings, the one
place of run defaults), and the generic run of a system is the brake's and the belt's own."""

from __future__ import annotations

import inspect

import numpy as np

import pytest

from brakevib.errors import ParameterError
from brakevib.model import BELT, BRAKE, get_system
from brakevib.model.contacts import integration_of
from brakevib.model.friction import FrictionLaw
from brakevib.model.parameters import BrakeParameters
from brakevib.simulation import belt_vector, brake_run, fixed_step_run, simulate, simulate_belt, simulate_system


def _defaults(func) -> dict:
    return {k: v.default for k, v in inspect.signature(func).parameters.items()}


def test_library_defaults_are_the_run_settings():
    for func, system in ((simulate, BRAKE), (brake_run, BRAKE), (simulate_belt, BELT)):
        d, s = _defaults(func), system.settings
        assert (d["duration"], d["dt"], d["sample_rate"]) == (s.span, s.dt, s.sample_rate), func.__name__
    assert _defaults(simulate)["atol"] == BRAKE.settings.atol and _defaults(simulate_belt)["atol"] == BELT.settings.atol


def test_the_generic_run_is_the_brakes_and_the_belts():
    params = BrakeParameters(pressure=4000.0, speed=10.0)
    ds = simulate(params, duration=2e-3, friction="sgn")
    p = BRAKE.vector({"pressure": 4000.0, "speed": 10.0}, friction="sgn")
    generic = simulate_system(BRAKE, p, np.zeros(12), duration=2e-3, dt=1e-5, sample_rate=20_000.0)
    for name in ("x2", "dy3", "vr1", "vr3", "disc_speed"):
        np.testing.assert_array_equal(ds[name].values, generic[name].values)
    law = FrictionLaw.of("decaying", "tanh", eps=0.01, delta=1.0)
    belt = simulate_belt({"c": 0.1}, duration=20.0, friction=law)
    run = fixed_step_run(BELT, belt_vector({"c": 0.1}, law), np.zeros(2), duration=20.0, dt=1e-3, sample_rate=100.0)
    np.testing.assert_array_equal(belt["vr"].values, run.collect()["vr"].values)
    assert belt["time"].attrs["units"] == "s" and belt.attrs["c_unit"] == "N*s/m"


def test_auto_switches_where_the_contacts_can_and_runs_the_smooth_flow_elsewhere():
    consistent, printed = BRAKE.vector({}), BRAKE.vector({}, formulation="printed")
    assert FrictionLaw().treatment == "auto" and FrictionLaw().code == FrictionLaw.of(treatment="sgn").code
    assert integration_of(BRAKE, consistent, FrictionLaw()).kind == "switching"
    assert integration_of(BRAKE, consistent, FrictionLaw.of(treatment="event")).kind == "event"
    assert integration_of(BRAKE, consistent, FrictionLaw.of(treatment="sgn")).kind == "smooth"
    # the printed equations have no stick mode: sgn as written, and a note that says so
    how = integration_of(BRAKE, printed, FrictionLaw())
    assert how.kind == "smooth" and "printed" in how.note and "sgn" in how.note
    with pytest.raises(ParameterError, match="printed"):
        integration_of(BRAKE, printed, FrictionLaw.of(treatment="event"))
    lorenz = get_system("lorenz")
    assert integration_of(lorenz, lorenz.vector({}), None) == integration_of(lorenz, lorenz.vector({}), FrictionLaw())
    assert integration_of(lorenz, lorenz.vector({}), None).kind == "smooth"


def test_the_default_brake_run_finds_the_event_driven_stick_slip_cycle():
    """15 kN, 10 km/h: the default (auto) run's last cycle against the adaptive
    event-driven reference (DOP853 at 1e-10), the one sgn's chattering misses."""
    from brakevib.stickslip.cycle import cycle_of

    params = BrakeParameters(pressure=15000.0, speed=10 / 3.6)
    auto = simulate(params, duration=0.3)
    event = simulate(params, duration=0.3, friction="event")
    a, e = cycle_of(auto, "x2"), cycle_of(event, "x2")
    assert auto.attrs["friction_model"] == "auto" and auto.attrs["transitions"] > 100
    assert abs(a["period_s"] / e["period_s"] - 1) < 1e-6 and abs(a["period_s"] - 3.625e-3) < 5e-6
    assert abs(a["amplitude"] / e["amplitude"] - 1) < 1e-4


def test_a_switching_run_streams_in_segments_as_one_run():
    """The belt's stick-slip (decaying law) over several segments of the record equals one
    call of the engine from the same start, sample for sample."""
    from brakevib.integrate.switching import run_switching

    law = FrictionLaw.of("decaying", delta=3.0)
    values = {"m": 1.0, "k": 1.0, "c": 0.0, "N": 1.0, "mu_s": 1.0, "belt_speed": 0.2}
    p = belt_vector(values, law)
    run = fixed_step_run(BELT, p, np.zeros(2), duration=450.0, dt=1e-3, switching=True)
    blocks = [(b["time"].values.copy(), b["q"].values.copy()) for b in run.blocks()]
    assert len(blocks) > 3  # the start, then segments of 2e5 steps
    whole = run_switching(BELT, p, np.zeros(2), dt=1e-3, n_steps=450_000)
    np.testing.assert_allclose(np.concatenate([t for t, _ in blocks]), whole.times, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(np.concatenate([q for _, q in blocks]), whole.states[:, 0])
    assert len(run.transitions) == len(whole.transitions) > 20
