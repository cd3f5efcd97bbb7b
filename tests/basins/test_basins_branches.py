"""What the basin figures draw from the local analyses, checked on the subcritical Hopf
normal form (a = 1, b = -1), whose cycles are known in closed form: unstable ones of
radius r_u^2 = (1 - sqrt(1 + 4 mu)) / 2 from the Hopf point mu = 0 down to the fold of
cycles at mu = -1/4 (Kuznetsov 2004, 3.4). The branches themselves
(:func:`brakevib.basins.branches.branches`) are checked against it where the command
draws them (tests/cli/test_basins_cli.py: one continuation for both)."""

import numpy as np
import pytest

from brakevib.basins.branches import projected_cycles
from brakevib.model import get_system
from brakevib.model.hopf import SUBCRITICAL
from brakevib.stability import StabilityProblem


def r_u(mu):
    return np.sqrt((1 - np.sqrt(1 + 4 * np.asarray(mu))) / 2)


def test_unstable_cycles_projected_for_images_are_the_basin_boundary_circles():
    problem = StabilityProblem(get_system("hopf"), SUBCRITICAL)
    cycles = projected_cycles(problem, "mu", np.array([-0.2, -0.1, 0.01]), ("x", "y"), points=50)
    # resampled linearly between the flow's samples of the circle: chords inside it by < 1e-4
    for k, mu in enumerate((-0.2, -0.1)):
        radius = np.hypot(cycles["cycle_x"].values[k], cycles["cycle_y"].values[k])
        np.testing.assert_allclose(radius, r_u(mu), rtol=1e-4)
        assert cycles["cycle_period"].values[k] == pytest.approx(2 * np.pi, rel=1e-9)
    # above the Hopf point steady sliding is unstable: no cycle bounds its basin
    assert np.isnan(cycles["cycle_x"].values[2]).all() and np.isnan(cycles["cycle_period"].values[2])
