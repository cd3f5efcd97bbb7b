"""Basins through stick-slip: the belt with the decaying law in its bistable range
(docs/periodic.md: Hopf point 2.24866 m/s, fold at grazing 4.9968 m/s), run with the
``auto`` switching of contact modes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from basin_fixtures import DECAYING_BELT

from brakevib.basins import KINDS, Sampler, basin_settings, basins, summary
from brakevib.integrate.event import integrate_events
from brakevib.integrate.switching import run_switching
from brakevib.model import get_system
from brakevib.model.friction import FrictionLaw

SPEED = 3.6  # between the Hopf point and the fold: steady sliding and a stick-slip cycle coexist


@pytest.fixture(scope="module")
def belt():
    return get_system("belt")


@pytest.fixture(scope="module")
def case(belt):
    options = {"friction": FrictionLaw.of("decaying", "auto")}
    values = {**DECAYING_BELT, "belt_speed": SPEED}
    p = belt.vector(values, **options)
    q_s = belt.steady_state(p)[0]
    sampler = Sampler("box", (("q", q_s - 5.0, q_s + 5.0),), seed=0)
    settings = basin_settings(belt, dt=0.01, duration=60.0, transient=30.0, max_duration=120.0)
    ds = basins(belt, None, values, options, sampler, 16, settings)
    return p, settings, ds


def test_stick_slip_and_steady_sliding_coexist(case):
    p, settings, ds = case
    out = summary(case[2])
    json.dumps(out)  # JSON-ready
    kinds = {a["kind"]: a for a in out["basins"][0]["attractors"]}
    assert set(kinds) == {"steady", "stick-slip"}
    assert sum(a["count"] for a in kinds.values()) == 16
    cycle = kinds["stick-slip"]
    # against the event-driven integrator (adaptive, rtol 1e-10) from the release point
    # q' = v, k q + c v = mu_s N, where every stick of the cycle ends
    events = integrate_events(get_system("belt").contacts, p, np.array([1.0 - 0.05 * SPEED, SPEED]), 40.0)
    extrema = events.extrema_values[: events.extrema_found][-4:]
    sticks = [t.time for t in events.transitions if t.kind == "stick"]
    assert cycle["amplitude"] == pytest.approx(0.5 * (extrema.max() - extrema.min()), rel=1e-5)
    assert cycle["period_s"] == pytest.approx(sticks[-1] - sticks[-2], rel=1e-6)
    # every stuck member is on that one cycle (its multiplier is 0: the stick forgets)
    assert ds["amplitude"].values[0][ds["kind"].values[0] == KINDS.index("stick-slip")].std() < 1e-6
    assert ds.attrs["stick_detection"] == 1
    # the larger disturbances stick, the smaller decay: a threshold in |q - q_s|
    offset = np.abs(ds["initial_state"].values[0, :, 0] - belt_steady(p))
    sticks = ds["kind"].values[0] == KINDS.index("stick-slip")
    assert offset[sticks].min() > offset[~sticks].max()


def belt_steady(p):
    return get_system("belt").steady_state(p)[0]


def test_every_member_is_its_switching_run_alone(belt, case):
    """Each member, continued or not, ends where run_switching (one trajectory, one long
    run) ends after the same time, bit for bit."""
    p, settings, ds = case
    times = ds["time"].values[0]
    assert times.max() > settings.duration  # some were continued
    for z0, final, t in zip(ds["initial_state"].values[0], ds["final_state"].values[0], times):
        alone = run_switching(belt, p, z0, dt=settings.dt, n_steps=int(round(t / settings.dt)), every=1000)
        assert np.array_equal(alone.final_state, final)


def test_brake_members_sticking_and_continued_are_their_runs_alone():
    """The brake's own switching kernel: two members, one kicked into stick, both
    undetermined after a pass too short for four maxima and continued, end where
    run_switching ends after the same time, bit for bit."""
    from brakevib.basins import identify

    brake = get_system("brake")
    p = brake.vector({"pressure": 10_300.0, "speed": 30 / 3.6}, friction=FrictionLaw.of("decaying", "auto", delta=0.05))
    z_s = brake.steady_state(p)
    Z0 = np.tile(z_s, (2, 1))
    Z0[:, 2] += [0.5e-3, 6e-3]
    settings = basin_settings(brake, dt=2e-5, duration=0.01, transient=0.005, max_duration=0.02, lyapunov=False)
    members = identify(brake, np.tile(p, (2, 1)), Z0, settings)
    assert np.all(members.time == 0.02)
    for z0, final in zip(Z0, members.final_state):
        alone = run_switching(brake, p, z0, dt=settings.dt, n_steps=1000, every=1000)
        assert np.array_equal(alone.final_state, final)
    sticks = run_switching(brake, p, Z0[1], dt=settings.dt, n_steps=1000, every=1000).transitions
    assert any(t.kind == "stick" for t in sticks)
