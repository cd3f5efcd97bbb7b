"""The ``auto`` treatment across a kink of v(t) (a braking stop's end, the system's
``Recorded.breakpoints``): the step that contains it is taken in parts that end at its
sides (:func:`brakevib.integrate._switching_kernel.kinked_step`), so a contact that sticks
through the stop stays on vr = 0 and the run agrees with the event-driven reference; and
where a step cannot go on, the run ends in one line (every loop of the step is bounded)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from brakevib.ensemble import run_ensemble
from brakevib.errors import DivergenceError
from brakevib.integrate import switching
from brakevib.integrate.event import integrate_events
from brakevib.integrate.switching import run_switching
from brakevib.model.contacts import STICK
from brakevib.model.friction import COULOMB
from brakevib.model.matrix.layout import code_index, deceleration_index

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ensemble"))
from test_matrix_ensemble import DT, _model  # noqa: E402

MODEL = str(Path(__file__).resolve().parents[2] / "examples" / "paper-6dof.toml")
STEPS = 1400  # the run that hung stalled in its step 1358, after the stop at step 1275


@pytest.fixture(scope="module")
def stop():
    """The sparse matrix model's trajectory 1 stopping at 4 m/s^2 from 1.02 m/s (at rest at
    0.255 s), pressed harder (|p| + 50), its unilateral contact under Coulomb's law: both
    contacts stick through the stop, contact 2 slips again at 0.2718 s."""
    system, P, Z0 = _model("sparse")
    P = P.copy()
    P[1, deceleration_index(P[0])] = 4.0
    P[:, 1] = np.abs(P[:, 1]) + 50.0
    P[:, code_index(P[0], 1)] = COULOMB
    return system, P, Z0


def test_a_contact_stuck_through_the_stop_stays_on_vr_zero_as_the_event_driven_run(stop):
    system, P, Z0 = stop
    p = np.ascontiguousarray(P[1])
    assert system.record(p).breakpoints == (0.255,)
    cs = system.contacts
    run = run_switching(system, p, Z0[1], dt=DT, n_steps=STEPS)
    vr = np.empty((run.times.size, 2))
    for i, (t, z) in enumerate(zip(run.times, run.states)):
        cs.velocities(t, z, p, vr[i])
    stuck = (run.modes == STICK) & (run.times[:, None] > 0.255)
    assert stuck[:, 0].sum() > 50 and stuck[:, 1].sum() > 50
    # before: vr = 1.3e-4 = a dt / 6 while stuck (the stop's step straddled the kink)
    assert np.max(np.abs(vr[stuck])) < 1e-14
    ref = integrate_events(cs, p, Z0[1], STEPS * DT, breakpoints=[0.255], rtol=1e-12, atol=1e-14)
    assert [(t.contact, t.kind) for t in run.transitions] == [(t.contact, t.kind) for t in ref.transitions]
    # measured: transition times within 1.6e-7 s (8e-4 dt); the final displacements within
    # 3.1e-6 and the velocities within 2.1e-5 of their largest (1e-6 at dt / 4: converging)
    np.testing.assert_allclose([t.time for t in run.transitions], [t.time for t in ref.transitions], rtol=0, atol=1e-6)
    for part in (slice(0, 4), slice(4, 8)):
        error = np.max(np.abs(run.final_state[part] - ref.final_state[part])) / np.max(np.abs(ref.final_state[part]))
        assert error < 1e-4


@pytest.mark.parametrize("path", ["generic", "fast"])
def test_ensemble_lanes_split_at_their_own_stops_as_run_alone(stop, path):
    """Each lane its own deceleration (the first none, some stopping inside the run, the
    stuck one of the fixture among them): the lanes are the single runs bit for bit."""
    system, P, Z0 = stop
    P = P[:4].copy()
    P[:, deceleration_index(P[0])] = [0.0, 4.0, 3.0, 30.0]
    ens = run_ensemble(system, P, Z0[:4], DT, STEPS, switching=True, path=path, threads=1)
    assert np.all(ens.status == -1)
    for i in range(4):
        alone = run_switching(system, np.ascontiguousarray(P[i]), Z0[i], dt=DT, n_steps=STEPS)
        assert np.array_equal(ens.final_state[i].view(np.int64), alone.final_state.view(np.int64)), i
        assert np.array_equal(ens.modes[i], alone.final_modes), i


def test_a_step_that_cannot_go_on_ends_in_one_line(stop, monkeypatch):
    """Without the split (no kinks): the contact left stuck at vr = a dt / 6 is released
    against its mode at 0.2718 s and the step's parts no longer advance the time; the step
    ends (it looped forever) with a one-line DivergenceError naming the step's time."""
    system, P, Z0 = stop
    monkeypatch.setattr(switching, "kinks_of", lambda system, p: np.empty(0))
    with pytest.raises(DivergenceError) as err:
        run_switching(system, np.ascontiguousarray(P[1]), Z0[1], dt=DT, n_steps=STEPS)
    message = str(err.value)
    assert "\n" not in message and "t = 0.2716" in message and "no longer advance the time" in message, message


@pytest.fixture(scope="module", params=["brake", "model"])
def cli_stops(request, tmp_path_factory):
    """``simulate --speed 20 --deceleration "5 m/s^2" --pressure 16000 -t 1.5`` (at rest at
    1.11 s) under the default ``auto`` and the event-driven reference, on the brake or the
    matrix model of the paper's brake."""
    from brakevib.cli.main import main

    out = tmp_path_factory.mktemp(request.param)
    runs = []
    for treatment in ((), ("--friction-model", "event")):
        path = out / f"run{len(runs)}.nc"
        extra = ("--model", MODEL) if request.param == "model" else ()
        args = ["simulate", "--speed", "20", "--deceleration", "5 m/s^2", "--pressure", "16000", "-t", "1.2",
                "--sample-rate", "2000", "--json", "-o", str(path), *treatment, *extra]  # fmt: skip
        runs.append((args, path))
    return runs, main


def test_braking_stop_under_auto_agrees_with_the_event_driven_run(cli_stops, capsys):
    runs, main = cli_stops
    results = []
    for args, path in runs:
        assert main(args) == 0
        with xr.open_dataset(path) as ds:
            results.append((json.loads(capsys.readouterr().out), ds.load()))
    (auto, a), (event, e) = results
    assert auto["friction_model"] == "auto" and event["friction_model"] == "event"
    assert auto["stop_time_s"] == event["stop_time_s"] == pytest.approx(20 / 3.6 / 5, rel=1e-15)
    assert auto["transitions"] == event["transitions"] > 1000  # measured: equal
    states = [n for n in a.data_vars if n in auto["final_state"]]
    fa, fe = np.array([a[n].values[-1] for n in states]), np.array([e[n].values[-1] for n in states])
    # measured: 1.1e-7 of the largest displacement (before: 1e-3, the pads slid on in stick)
    np.testing.assert_allclose(fa, fe, rtol=0, atol=1e-6 * np.max(np.abs(fe)))
    t = a["time"].values
    after = t > auto["stop_time_s"] + 0.01
    sliding = [n for n in a.data_vars if n.startswith("vr")]
    assert len(sliding) == 2
    for n in sliding:  # stuck to the disc at rest (before: the pads slid on at vr = a dt / 6 = 8e-6 m/s)
        assert np.max(np.abs(a[n].values[after])) < 1e-9, n  # measured: 2e-12 (rounding)
