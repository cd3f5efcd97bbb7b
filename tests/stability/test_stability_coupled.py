"""Mode-coupling (flutter) instability: the Hoffmann-type 2-DOF friction oscillator, whose
two modes merge at a closed-form friction coefficient (brakevib.model.coupled)."""

import math

import numpy as np
import pytest

from brakevib.model.coupled import COUPLED, flutter_friction, flutter_frequency_hz
from brakevib.stability import StabilityProblem, critical_value, stability_map


def test_damped_flutter_friction_matches_closed_form():
    problem = StabilityProblem(COUPLED)  # c = 10 N s/m on both coordinates
    onset = critical_value(problem, "mu", 0.05, 0.6)
    # mu_c = (delta^2 + k12^2 + c^2 (k11 + k22 + k3) / 2m) / (k12 k3) = 0.289252
    assert onset.critical_value == pytest.approx(flutter_friction(problem.base), rel=1e-9)
    assert onset.frequency_hz == pytest.approx(flutter_frequency_hz(problem.base), rel=1e-9)
    assert onset.kind == "hopf" and onset.unstable_side == "above"


def test_undamped_modes_merge_at_hoffmanns_point():
    problem = StabilityProblem(COUPLED, {"c": 0.0})
    mu_c = flutter_friction(problem.base)  # (delta^2 + k12^2) / (k12 k3) = 0.288675
    assert mu_c == pytest.approx(0.2886751, rel=1e-6)
    below = problem.modes({"mu": mu_c * (1 - 1e-4)})
    above = problem.modes({"mu": mu_c * (1 + 1e-4)})
    f_below = sorted(m.frequency_hz for m in below.modes)
    f_above = sorted(m.frequency_hz for m in above.modes)
    # below: two neutral modes (undamped), distinct but close; the gap closes like sqrt(mu_c - mu)
    assert below.stable and max(abs(m.growth_rate) for m in below.modes) < 1e-9 * 2 * math.pi * f_below[1]
    assert f_below[1] - f_below[0] > 0
    # above: one frequency, growth rates +-sigma: a merged pair, one half unstable
    assert f_above[1] - f_above[0] < 1e-9 * f_above[0]
    rates = sorted(m.growth_rate for m in above.modes)
    assert rates[0] == pytest.approx(-rates[1], rel=1e-6) and rates[1] > 0 and not above.stable
    assert f_above[0] == pytest.approx(flutter_frequency_hz(problem.base), rel=1e-4)
    gap = [np.diff(sorted(m.frequency_hz for m in problem.modes({"mu": mu_c * (1 - d)}).modes))[0]
           for d in (1e-4, 4e-4)]  # fmt: skip
    assert gap[1] / gap[0] == pytest.approx(2.0, rel=1e-3)


def test_flutter_map_over_friction_and_damping():
    damping = np.linspace(0.0, 200.0, 5)
    ds = stability_map(StabilityProblem(COUPLED), ("mu", np.linspace(0.05, 0.6, 23)), ("c", damping[1:]))
    exact = [flutter_friction(COUPLED.pack({"c": c})) for c in damping[1:]]
    assert ds["boundary"].sel(crossing=0).values == pytest.approx(exact, rel=1e-9)
