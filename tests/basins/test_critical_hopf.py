"""The critical disturbance of the subcritical Hopf normal form (a = 1, b = -1) against
its closed form: for -1/4 < mu < 0 the origin's basin is the disc inside the unstable
cycle, r_u^2 = (1 - sqrt(1 + 4 mu)) / 2, in every direction; for mu > 0 the origin is
unstable; for mu < -1/4 (no cycle: r' = r (mu + r^2 - r^4) < 0 for every r) it attracts
everything. Integrated through :func:`brakevib.basins.run.identify`."""

from __future__ import annotations

import math

import numpy as np
import pytest
from basin_fixtures import HOPF_SUBCRITICAL, hopf_radii

from brakevib.basins import basin_settings
from brakevib.basins.critical import critical_disturbance, critical_disturbances
from brakevib.model import get_system

HOPF = get_system("hopf")


@pytest.fixture(scope="module")
def settings():
    # records of 40 time units (6 periods 2 pi: enough maxima for the periodic test); a start 1e-4 r_u off the
    # cycle leaves it at the radial exponent 2 r^2 (1 - 2 r^2) (0.06 at mu = -0.03) in about 160: max_duration
    return basin_settings(HOPF, dt=0.05, duration=60.0, transient=20.0, max_duration=240.0)


def p_of(mu):
    return HOPF.vector({"mu": mu, **HOPF_SUBCRITICAL})


@pytest.mark.parametrize("mu", [-0.2, -0.1])
@pytest.mark.parametrize("how", [dict(direction="x"), dict(direction=[1.0, -2.0]), dict(directions=4, plane=4)],
                         ids=["x", "vector", "minimised"])  # fmt: skip
def test_the_unstable_cycles_radius(settings, mu, how):
    r_u = hopf_radii(mu)[0]
    c = critical_disturbance(HOPF, p_of(mu), settings, max_radius=1.0, rtol=1e-4, **how)
    assert c.status == "found" and c.converged
    lo, hi = c.bracket
    assert lo < r_u < hi and hi - lo <= 1e-4 * hi
    assert abs(c.radius - r_u) < 1e-3 * r_u  # relative, hence absolute too (r_u < 1)
    assert math.isclose(float(np.hypot(*c.direction)), 1.0)  # a unit vector (the hopf system's scale is 1)


def test_a_sweep_in_one_ensemble_per_round(settings):
    """Three values of mu, one each side of the range and one inside it: the pass labels
    show one ensemble a round for all of them."""
    from brakevib.basins.run import _default_runner

    labels = []

    def runner(spec, label):
        labels.append((label, spec.P.shape[0]))
        return _default_runner(spec, label)

    out = critical_disturbances(HOPF, np.array([p_of(0.05), p_of(-0.03), p_of(-0.3)]), settings, direction="y",
                                max_radius=1.0, runner=runner)  # fmt: skip
    unstable, found, none = out
    assert unstable.status == "unstable" and unstable.radius == 0.0
    assert found.status == "found" and found.converged
    assert found.bracket[0] < hopf_radii(-0.03)[0] < found.bracket[1]
    assert none.status == "none" and math.isnan(none.radius) and none.bracket == (1.0, math.inf)
    assert none.to_dict()["radius"] is None
    first = [n for label, n in labels if label == "critical0-pass0"]
    assert first == [16]  # round 0: 8 radii of each of the two stable values together
    rounds = {label.split("-")[0] for label, _ in labels}
    assert rounds == {f"critical{k}" for k in range(len(rounds))}
