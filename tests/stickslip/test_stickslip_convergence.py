"""Regime coverage: event-driven, sgn with shrinking steps and tanh with shrinking eps
converge to the same stick-slip cycle, on the belt (against its piecewise solution) and
on the brake (against the event-driven cycle). Orders are measured, not assumed."""

import numpy as np
import pytest

from brakevib import BrakeParameters, steady_sliding
from brakevib.model.belt import BELT_CONTACTS
from brakevib.model.brake import BRAKE_CONTACTS, pack
from brakevib.model.friction import FrictionLaw
from brakevib.simulation import belt_vector
from brakevib.plots.stickslip import treatment_convergence_figure
from brakevib.stickslip.convergence import regime_convergence
from brakevib.stickslip.reference import belt_cycle

BELT_VALUES = dict(m=1.0, k=1.0, c=0.0, N=1.0, mu_s=1.0, belt_speed=0.2, delta=3.0)


@pytest.fixture(scope="module")
def belt_study():
    return regime_convergence(BELT_CONTACTS, lambda law: belt_vector(BELT_VALUES, law), np.zeros(2), "decaying", 300.0,
                              dts=[1e-3, 5e-4, 2.5e-4, 1.25e-4], epss=[3e-3, 1e-3, 3e-4, 1e-4], tail=0.3, cycles=5)  # fmt: skip


def test_belt_reference_of_the_study_is_the_piecewise_solution(belt_study):
    ref = belt_cycle(belt_vector(BELT_VALUES, FrictionLaw.of("decaying", "event")))
    assert belt_study.attrs["reference_period_s"] == pytest.approx(ref.period, rel=1e-8)
    assert belt_study.attrs["reference_amplitude"] == pytest.approx(ref.amplitude, rel=1e-8)


@pytest.mark.parametrize("name", ["tanh", "sgn"])
def test_belt_regularised_and_fixed_step_runs_approach_the_cycle(belt_study, name):
    for quantity in ("period", "amplitude"):
        err = np.abs(belt_study[f"{name}_{quantity}_error"].values)
        assert err[-1] < err[0] / 4, (name, quantity, err)  # converging over the 8x (tanh 30x) range
        order = belt_study.attrs[f"{name}_{quantity}_order"]
        # measured: tanh 0.90 (period), 0.91 (amplitude); sgn 0.91, 0.80 -- first order
        assert 0.6 < order < 1.5, (name, quantity, order)
    finest = {"tanh": 3e-3, "sgn": 1e-3}[name]  # measured 1.0e-3 / 1.8e-3 (tanh), 1.4e-4 / 2.7e-4 (sgn)
    assert np.abs(belt_study[f"{name}_amplitude_error"].values[-1]) < finest


def test_brake_sgn_and_tanh_converge_to_the_event_driven_cycle(tmp_path):
    params = BrakeParameters().with_(pressure=16000.0, speed=1.0)
    z0 = steady_sliding(params)
    z0[8] -= params.speed
    ds = regime_convergence(BRAKE_CONTACTS, lambda law: pack(params, law), z0, "cubic", 0.6,
                            dts=[2e-6, 1e-6, 5e-7], epss=[3e-2, 1e-2, 3e-3], tanh_sample_interval=1e-6)  # fmt: skip
    for name in ("sgn", "tanh"):
        amp = np.abs(ds[f"{name}_amplitude_error"].values)
        assert np.all(np.diff(amp) < 0), (name, amp)
        # measured: sgn 0.98, tanh 1.03
        assert 0.7 < ds.attrs[f"{name}_amplitude_order"] < 1.4
        assert amp[-1] < 0.02  # measured 1.3e-2 (sgn, dt = 5e-7 s), 6.2e-3 (tanh, eps = 3e-3 m/s)
        # the period is the disc mode's: within 1e-4 at every step and eps (measured <= 4e-5)
        assert np.all(np.abs(ds[f"{name}_period_error"].values) < 1e-4)
    # the sgn run jitters from cycle to cycle (its chatter at stick), less with a finer step
    spread = ds["sgn_amplitude_spread"].values
    assert spread[-1] < spread[0]
    assert treatment_convergence_figure(ds, tmp_path / "convergence.png").exists()
