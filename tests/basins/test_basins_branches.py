"""What the basin figures draw from the local analyses, checked on the subcritical Hopf
normal form (a = 1, b = -1), whose branches are known in closed form: the Hopf point at
mu = 0, unstable cycles r_u^2 = (1 - sqrt(1 + 4 mu)) / 2 down to the fold of cycles at
mu = -1/4, stable ones (r^2 > 1/2) above it (Kuznetsov 2004, 3.4)."""

import numpy as np
import pytest

from brakevib.basins.branches import branches, projected_cycles, unstable_cycle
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


def test_unstable_cycle_is_the_basin_boundary_circle(hopf):
    problem, ds = hopf
    orbit = unstable_cycle(problem, "mu", -0.1, branch=ds)
    assert not orbit.stable and orbit.period == pytest.approx(2 * np.pi, rel=1e-9)
    np.testing.assert_allclose(np.hypot(orbit.states[:, 0], orbit.states[:, 1]), r_u(-0.1), rtol=1e-7)
    # projected for an image: none above the Hopf point (only the stable cycle is there)
    cycles = projected_cycles(problem, "mu", np.array([-0.2, 0.01]), ("x", "y"), branch=ds, points=50)
    # resampled linearly between the flow's samples of the circle: chords inside it by < 1e-4
    np.testing.assert_allclose(np.hypot(cycles["cycle_x"].values[0], cycles["cycle_y"].values[0]), r_u(-0.2),
                               rtol=1e-4)  # fmt: skip
    assert np.isnan(cycles["cycle_x"].values[1]).all() and np.isnan(cycles["cycle_period"].values[1])
