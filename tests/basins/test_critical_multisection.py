"""The multisection of the critical disturbance against basins whose boundary is known
exactly (a verdict by formula, nothing integrated): the radius found along a ray and the
minimum over rays, the bracket kept honest where verdicts are missing, ``none`` and
``unstable``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakevib.basins.critical import (LEFT, STEADY, UNDETERMINED, critical_disturbance, multisection,
                                      search_directions)  # fmt: skip
from brakevib.errors import ParameterError
from brakevib.model import get_system
from brakevib.model.hopf import SUBCRITICAL

HOPF = get_system("hopf")


def boundary(angle):
    """A star-shaped basin about the origin: radius 0.3 + 0.1 cos(angle - 1), least 0.2."""
    return 0.3 + 0.1 * np.cos(angle - 1.0)


def verdict(band: float = 0.0):
    """Steady inside :func:`boundary`, left outside; undetermined within ``band`` of it."""

    def classify(P, Z0, round_):
        r = np.hypot(Z0[:, 0], Z0[:, 1])
        b = boundary(np.arctan2(Z0[:, 1], Z0[:, 0]))
        codes = np.where(r < b, STEADY, LEFT)
        return np.where(np.abs(r - b) < band, UNDETERMINED, codes)

    return classify


def p_of(mu):
    return HOPF.vector({"mu": mu, **SUBCRITICAL})


@pytest.mark.parametrize("angle", [0.0, 2.5, 4.0])
def test_along_a_direction_the_boundary_to_rtol(angle):
    d = np.array([math.cos(angle), math.sin(angle)])
    c = multisection(p_of(-0.1), [np.zeros(2)], [d[None, :]], verdict(), max_radius=1.0, rtol=1e-6)[0]
    exact = boundary(angle)
    assert c.status == "found" and c.converged
    assert c.bracket[0] < exact <= c.bracket[1]
    assert c.bracket[1] - c.bracket[0] <= 1e-6 * c.bracket[1]
    assert abs(c.radius - exact) < 1e-6 * exact
    # 8 radii a round narrow the bracket 9-fold: 1 (up to max_radius) + log_9(1 / 1e-6) rounds
    assert c.starts <= 8 * (1 + math.ceil(math.log(1e6) / math.log(9)))


def test_minimised_over_directions_the_least_of_them():
    p = p_of(-0.1)
    rays = search_directions(HOPF, p, directions=12, plane=6, seed=3)
    assert rays.shape == (18, 2)
    assert np.allclose(np.hypot(rays[:, 0], rays[:, 1]), 1.0)  # the hopf system's scale is 1
    c = multisection(p, [np.zeros(2)], [rays], verdict(), max_radius=1.0, rtol=1e-6)[0]
    each = boundary(np.arctan2(rays[:, 1], rays[:, 0]))
    k = int(np.argmin(each))
    assert c.status == "found" and c.converged
    assert abs(c.radius - each[k]) < 1e-6 * each[k]
    assert np.allclose(c.direction, rays[k])
    # only the best ray is refined: far fewer starts than every ray to rtol (18 x 8 x 8)
    assert c.starts < 18 * 8 + 10 * (8 + 17)


def test_undetermined_verdicts_narrow_nothing():
    d = np.array([[1.0, 0.0]])
    exact = boundary(0.0)
    c = multisection(p_of(-0.1), [np.zeros(2)], [d], verdict(band=1e-3), max_radius=1.0, rtol=1e-6)[0]
    assert c.status == "found" and not c.converged
    lo, hi = c.bracket
    assert lo <= exact - 1e-3 and hi >= exact + 1e-3  # decided only outside the band
    assert hi - lo < 0.05  # and narrowed down to it


def test_nothing_leaves_up_to_max_radius_is_none():
    c = multisection(p_of(-0.1), [np.zeros(2)], [np.eye(2)], verdict(), max_radius=0.15)[0]
    assert c.status == "none" and c.converged and math.isnan(c.radius)
    assert c.bracket == (0.15, math.inf)
    assert c.to_dict(HOPF.state_names)["radius"] is None


def test_several_parameter_vectors_in_one_call_per_round():
    rounds = []

    def classify(P, Z0, round_):
        rounds.append(round_)
        # the boundary scaled by the row's mu: each row its own basin
        r = np.hypot(Z0[:, 0], Z0[:, 1])
        return np.where(r < -P[:, 0] * boundary(np.arctan2(Z0[:, 1], Z0[:, 0])), STEADY, LEFT)

    P = np.array([p_of(-0.5), p_of(-1.0)])
    d = np.array([[0.0, 1.0]])
    out = multisection(P, [np.zeros(2)] * 2, [d, d], classify, max_radius=1.0, rtol=1e-5)
    assert [c.status for c in out] == ["found", "found"]
    assert abs(out[0].radius - 0.5 * boundary(math.pi / 2)) < 1e-5
    assert abs(out[1].radius - boundary(math.pi / 2)) < 1e-5
    assert rounds == list(range(len(rounds)))  # one call a round for both rows


def test_linearly_unstable_is_radius_zero_without_runs():
    def never(P, Z0, round_):
        raise AssertionError("nothing may run where steady sliding is unstable")

    c = critical_disturbance(HOPF, p_of(0.05), None, classify=never)
    assert c.status == "unstable" and c.radius == 0.0 and c.bracket == (0.0, 0.0)


def test_bad_directions_name_the_culprit():
    with pytest.raises(ParameterError, match="'z'"):
        search_directions(HOPF, p_of(-0.1), "z")
    with pytest.raises(ParameterError, match="3 components"):
        search_directions(HOPF, p_of(-0.1), [1.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="nonzero"):
        search_directions(HOPF, p_of(-0.1), [0.0, 0.0])
    assert np.allclose(search_directions(HOPF, p_of(-0.1), "y"), [[0.0, 1.0]])


def test_bad_search_settings_name_the_culprit():
    for bad, match in ((dict(max_radius=0.0), "max_radius"), (dict(max_radius=1.0, rtol=1.5), "rtol"),
                       (dict(max_radius=1.0, points=0), "points")):  # fmt: skip
        with pytest.raises(ParameterError, match=match):
            multisection(p_of(-0.1), [np.zeros(2)], [np.eye(2)], verdict(), **bad)
    with pytest.raises(ParameterError, match="at least one direction"):
        search_directions(HOPF, p_of(-0.1), directions=0, plane=0)


def test_random_directions_only_where_the_default_disturbances_are_isotropic():
    from types import SimpleNamespace

    from brakevib.basins.critical import default_directions

    assert default_directions(HOPF) == 16
    assert default_directions(SimpleNamespace(settings=SimpleNamespace(disturbance_kind="mode"))) == 0
