"""Friction laws against the properties Eq. (8) is built to have (MODEL.md)."""

import numpy as np
import pytest

from brakevib import FrictionLaw, ParameterError
from brakevib.model.friction import friction_slope

MU_S, MU_M, V_M = 0.57, 0.35, 25.0
ALPHA, BETA = 3 * (MU_S - MU_M) / (2 * V_M), (MU_S - MU_M) / (2 * V_M**3)


def test_cubic_law_hits_its_defining_points():
    law = FrictionLaw.named("sgn")
    assert law(-1e-12, MU_S, MU_M, V_M) == pytest.approx(MU_S, abs=1e-12)  # mu(0-) = mu_s
    assert law(-V_M, MU_S, MU_M, V_M) == pytest.approx(MU_M)  # mu(-v_m) = mu_m
    assert law(V_M, MU_S, MU_M, V_M) == pytest.approx(-MU_M)  # odd
    # the minimum of |mu| sits at |vr| = v_m: zero slope there
    h = 1e-4
    assert (law(-V_M + h, MU_S, MU_M, V_M) - law(-V_M - h, MU_S, MU_M, V_M)) / (2 * h) == pytest.approx(0, abs=1e-9)
    assert law(0.0, MU_S, MU_M, V_M) == 0.0  # sgn(0) = 0, the paper's form


def test_tanh_law_tends_to_sgn_law():
    vr = np.array([-30.0, -5.0, -0.5, 0.5, 7.0])
    sgn = FrictionLaw.named("sgn")(vr, MU_S, MU_M, V_M)
    for eps, tol in ((1e-1, 1e-2), (1e-3, 1e-12)):
        assert np.allclose(FrictionLaw.named("tanh", eps)(vr, MU_S, MU_M, V_M), sgn, atol=tol)


def test_coulomb_law_is_constant_while_sliding():
    law = FrictionLaw.named("coulomb")
    assert np.allclose(law(np.array([-20.0, -1.0, -1e-3]), MU_S, MU_M, V_M), MU_M)


@pytest.mark.parametrize("kind", ["sgn", "tanh", "coulomb"])
def test_slope_matches_finite_difference(kind):
    law = FrictionLaw.named(kind, 0.05)
    for vr in (-20.0, -3.0, -0.07, 0.02, 4.0):
        h = 1e-6
        fd = (law(vr + h, MU_S, MU_M, V_M) - law(vr - h, MU_S, MU_M, V_M)) / (2 * h)
        assert friction_slope.py_func(law.code, vr, MU_S, MU_M, ALPHA, BETA, law.eps) == pytest.approx(fd, rel=1e-6, abs=1e-9)


def test_bad_law_names_the_culprit():
    with pytest.raises(ParameterError, match="viscous"):
        FrictionLaw.named("viscous")
    with pytest.raises(ParameterError, match="eps"):
        FrictionLaw.named("tanh", -1.0)
