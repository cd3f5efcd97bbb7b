"""A stability map spread over threads (large systems, :data:`~brakevib.stability.maps.THREADED_DIMENSION`)
is the map computed point after point, bit for bit: every point alone, the same
arithmetic, BLAS on one thread either way; and its boundary is the closed form."""

import numpy as np

from brakevib.stability import BeltProblem, stability_map
from brakevib.stability import maps


def _map():
    return stability_map(BeltProblem({"c": 0.1}), ("N", np.linspace(0.05, 2.0, 8)),
                         ("belt_speed", np.linspace(0.05, 0.45, 3)))  # fmt: skip


def _bits(a):
    return a.view(np.int64) if a.dtype == float else a


def test_a_map_on_threads_is_the_map_point_after_point(monkeypatch):
    alone = _map()
    monkeypatch.setattr(maps, "THREADED_DIMENSION", 1)  # the belt's 2 states on every core
    threaded = _map()
    for name, var in alone.data_vars.items():
        assert np.array_equal(_bits(threaded[name].values), _bits(var.values)), name
    speeds = alone["belt_speed"].values
    alpha, beta = 3 * 0.22 / (2 * 0.5), 0.22 / (2 * 0.5**3)  # the belt's cubic law: mu_s - mu_m = 0.22, v_m = 0.5
    exact = 0.1 / (alpha - 3 * beta * speeds**2)
    assert np.max(np.abs(threaded["boundary"].sel(crossing=0).values / exact - 1)) < 1e-9
