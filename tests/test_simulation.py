"""The library's run functions default to the systems' run settings (RunSettings, the one
place of run defaults), and the generic run of a system is the brake's and the belt's own."""

from __future__ import annotations

import inspect

import numpy as np

from brakevib.model import BELT, BRAKE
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
    ds = simulate(params, duration=2e-3)
    p = BRAKE.vector({"pressure": 4000.0, "speed": 10.0}, friction="sgn")
    generic = simulate_system(BRAKE, p, np.zeros(12), duration=2e-3, dt=1e-5, sample_rate=20_000.0)
    for name in ("x2", "dy3", "vr1", "vr3", "disc_speed"):
        np.testing.assert_array_equal(ds[name].values, generic[name].values)
    law = FrictionLaw.of("decaying", "tanh", eps=0.01, delta=1.0)
    belt = simulate_belt({"c": 0.1}, duration=20.0, friction=law)
    run = fixed_step_run(BELT, belt_vector({"c": 0.1}, law), np.zeros(2), duration=20.0, dt=1e-3, sample_rate=100.0)
    np.testing.assert_array_equal(belt["vr"].values, run.collect()["vr"].values)
    assert belt["time"].attrs["units"] == "s" and belt.attrs["c_unit"] == "N*s/m"
