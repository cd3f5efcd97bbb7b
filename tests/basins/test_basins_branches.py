"""What the basin figures draw from the local analyses, checked on the subcritical Hopf
normal form (a = 1, b = -1), whose branches are known in closed form: the Hopf point at
mu = 0, unstable cycles r_u^2 = (1 - sqrt(1 + 4 mu)) / 2 down to the fold of cycles at
mu = -1/4, stable ones (r^2 > 1/2) above it (Kuznetsov 2004, 3.4)."""

import numpy as np
import pytest

from brakevib.basins.branches import branches, projected_cycles
from brakevib.model import get_system
from brakevib.model.hopf import SUBCRITICAL
from brakevib.stability import StabilityProblem


def r_u(mu):
    return np.sqrt((1 - np.sqrt(1 + 4 * np.asarray(mu))) / 2)


@pytest.fixture(scope="module")
def hopf():
    problem = StabilityProblem(get_system("hopf"), SUBCRITICAL)
    return problem, branches(problem, "mu", -0.3, 0.02, max_points=30, steady_points=7)


def test_branches_of_the_subcritical_hopf_normal_form(hopf):
    _, ds = hopf
    assert ds.attrs["hopf_value"] == pytest.approx(0.0, abs=1e-9)
    assert ds.attrs["hopf_nature"] == "subcritical"
    types = [str(t) for t in ds["special_type"].values]
    assert types == ["hopf", "fold"]
    assert ds["special_value"].values[1] == pytest.approx(-0.25, abs=1e-7)
    mu, amplitude, stable = ds["mu"].values, ds["amplitude"].values, ds["stable"].values.astype(bool)
    assert (~stable).sum() >= 5 and stable.sum() >= 2
    # every cycle a circle where r' = r (mu + r^2 - r^4) vanishes, to the continuation's Newton
    # tolerance (1e-9, scaled) and the amplitude's from the cycle's interpolated extremes (near
    # the Hopf point r_u(mu) itself is ill-conditioned); stable beyond r^2 = 1/2
    np.testing.assert_allclose(mu + amplitude**2 - amplitude**4, 0.0, atol=1e-8)
    np.testing.assert_array_equal(stable, amplitude**2 > 0.5)
    # steady sliding (the origin) stable below the Hopf point, unstable above
    np.testing.assert_array_equal(ds["steady_stable"].values, (ds["steady_value"].values < 0).astype(np.int8))


def test_unstable_cycles_projected_for_images_are_the_basin_boundary_circles(hopf):
    problem, _ = hopf
    cycles = projected_cycles(problem, "mu", np.array([-0.2, -0.1, 0.01]), ("x", "y"), points=50)
    # resampled linearly between the flow's samples of the circle: chords inside it by < 1e-4
    for k, mu in enumerate((-0.2, -0.1)):
        radius = np.hypot(cycles["cycle_x"].values[k], cycles["cycle_y"].values[k])
        np.testing.assert_allclose(radius, r_u(mu), rtol=1e-4)
        assert cycles["cycle_period"].values[k] == pytest.approx(2 * np.pi, rel=1e-9)
    # above the Hopf point steady sliding is unstable: no cycle bounds its basin
    assert np.isnan(cycles["cycle_x"].values[2]).all() and np.isnan(cycles["cycle_period"].values[2])
