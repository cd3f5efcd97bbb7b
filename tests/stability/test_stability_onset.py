"""Onset and its nature on systems whose answer is known: the Hopf normal forms
r' = r (mu - r^2) (supercritical) and r' = r (mu + r^2 - r^4) (subcritical, Bautin),
written in Cartesian coordinates with rotation at 1 Hz."""

import math

import numpy as np
import pytest

from brakevib.model.hopf import HOPF, SUBCRITICAL
from brakevib.stability import StabilityProblem, critical_value, onset_nature

OMEGA = 2 * math.pi


# the package's normal form, rotating at 1 Hz: a = cubic, b = quintic coefficient
ONE_HZ = {"omega": OMEGA}


def far(p, z_eq):
    return [np.array([1.0, 0.0])]


def test_critical_value_and_frequency_of_the_normal_form():
    onset = critical_value(StabilityProblem(HOPF, ONE_HZ, far_states=far), "mu", -0.5, 0.7)
    assert onset.critical_value == pytest.approx(0.0, abs=1e-12)
    assert onset.frequency_hz == pytest.approx(1.0, rel=1e-12)
    assert onset.kind == "hopf" and onset.unstable_side == "above"


def test_supercritical_onset_and_its_cycle():
    problem = StabilityProblem(HOPF, ONE_HZ, far_states=far)
    onset = critical_value(problem, "mu", -0.5, 0.7)
    nature = onset_nature(problem, onset, delta=0.05)
    assert nature.nature == "supercritical"
    cycle = next(r for r in nature.runs if r.side == "unstable" and r.start == "near")
    # the cycle has r = sqrt(mu); 25 samples a period read the swing at most 1 - cos(pi/25) = 0.8 % low
    assert cycle.final_amplitude == pytest.approx(math.sqrt(0.05), rel=0.01)


def test_subcritical_onset_is_found_by_the_coexisting_cycle():
    problem = StabilityProblem(HOPF, ONE_HZ | SUBCRITICAL, far_states=far)
    onset = critical_value(problem, "mu", -0.5, 0.7)
    assert onset.critical_value == pytest.approx(0.0, abs=1e-12)
    nature = onset_nature(problem, onset, delta=0.05)
    assert nature.nature == "subcritical"
    far_run = next(r for r in nature.runs if r.side == "stable" and r.start == "far")
    near_run = next(r for r in nature.runs if r.side == "stable" and r.start == "near")
    assert not near_run.sustained  # steady state stable against small starts
    # the far start ends on the large stable cycle r^2 = (1 + sqrt(1 + 4 mu)) / 2 at mu = -0.05
    assert far_run.final_amplitude == pytest.approx(math.sqrt((1 + math.sqrt(0.8)) / 2), rel=0.01)


def test_nature_needs_an_onset():
    problem = StabilityProblem(HOPF, ONE_HZ, far_states=far)
    onset = critical_value(problem, "mu", 0.1, 0.7)
    assert onset.critical_value is None and onset.stable_throughout is False
    with pytest.raises(ValueError, match="no onset"):
        onset_nature(problem, onset)


def test_runaway_above_the_onset_is_undetermined():
    # r' = r (mu + r^2): no quintic term, no large cycle; a start past sqrt(-mu) runs away
    problem = StabilityProblem(HOPF, ONE_HZ | {"a": 1.0}, far_states=lambda p, z: [np.array([0.1, 0.0])])
    onset = critical_value(problem, "mu", -0.5, 0.7)
    nature = onset_nature(problem, onset, delta=0.05)
    assert nature.nature == "undetermined" and nature.cycle.diverged
    assert all(r.diverged for r in nature.runs if r.side == "unstable")
