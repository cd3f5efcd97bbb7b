"""Friction laws against the properties they are built to have (MODEL.md, issue 7): the
law (cubic, decaying, coulomb) and its treatment of vr = 0 (sgn, tanh, event) apart."""

import numpy as np
import pytest

from brakevib import FrictionLaw, ParameterError
from brakevib.model.friction import (
    COULOMB,
    LAW_CODES,
    SGN,
    TANH,
    friction_coefficient,
    friction_coefficient_slope,
    friction_mu,
    friction_slope,
    sliding_friction,
    sliding_friction_slope,
)

MU_S, MU_M, V_M = 0.57, 0.35, 25.0
ALPHA, BETA = 3 * (MU_S - MU_M) / (2 * V_M), (MU_S - MU_M) / (2 * V_M**3)


def test_cubic_law_hits_its_defining_points():
    law = FrictionLaw.of("cubic", "sgn")
    assert law(-1e-12, MU_S, MU_M, V_M) == pytest.approx(MU_S, abs=1e-12)  # mu(0-) = mu_s
    assert law(-V_M, MU_S, MU_M, V_M) == pytest.approx(MU_M)  # mu(-v_m) = mu_m
    assert law(V_M, MU_S, MU_M, V_M) == pytest.approx(-MU_M)  # odd
    # the minimum of |mu| sits at |vr| = v_m: zero slope there
    h = 1e-4
    assert (law(-V_M + h, MU_S, MU_M, V_M) - law(-V_M - h, MU_S, MU_M, V_M)) / (2 * h) == pytest.approx(0, abs=1e-9)
    assert law(0.0, MU_S, MU_M, V_M) == 0.0  # sgn(0) = 0, the paper's form


def test_tanh_treatment_tends_to_sgn():
    vr = np.array([-30.0, -5.0, -0.5, 0.5, 7.0])
    for name in ("cubic", "decaying", "coulomb"):
        sgn = FrictionLaw.of(name, "sgn", delta=2.0)(vr, MU_S, MU_M, V_M)
        for eps, tol in ((1e-1, 1e-2), (1e-3, 1e-12)):
            assert np.allclose(FrictionLaw.of(name, "tanh", eps, delta=2.0)(vr, MU_S, MU_M, V_M), sgn, atol=tol)


def test_coulomb_law_is_constant_while_sliding():
    law = FrictionLaw.of("coulomb")
    assert np.allclose(law(np.array([-20.0, -1.0, -1e-3]), MU_S, MU_M, V_M), MU_M)


def test_decaying_law_falls_from_mu_s():
    law = FrictionLaw.of("decaying", delta=3.0)
    vr = np.array([-2.0, -0.2, -1e-9])
    assert np.allclose(law(vr, MU_S, MU_M, V_M), MU_S / (1 + 3.0 * np.abs(vr)), rtol=1e-15)
    assert law(0.5, MU_S, MU_M, V_M) == pytest.approx(-MU_S / 2.5)  # odd
    assert np.allclose(FrictionLaw.of("decaying")(vr, MU_S, MU_M, V_M), MU_S)  # delta = 0: Coulomb at mu_s


LAWS = [(law, treatment) for law in ("cubic", "decaying", "coulomb") for treatment in ("sgn", "tanh")]


@pytest.mark.parametrize("law, treatment", LAWS)
def test_slope_matches_finite_difference(law, treatment):
    f = FrictionLaw.of(law, treatment, 0.05, delta=1.5)
    for vr in (-20.0, -3.0, -0.07, 0.02, 4.0):
        h = 1e-6
        fd = (f(vr + h, MU_S, MU_M, V_M) - f(vr - h, MU_S, MU_M, V_M)) / (2 * h)
        slope = friction_coefficient_slope.py_func(f.code, vr, MU_S, MU_M, ALPHA, BETA, f.eps, f.delta)
        assert slope == pytest.approx(fd, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("law", ["cubic", "decaying", "coulomb"])
def test_sliding_phase_law_is_the_sgn_law_with_its_direction(law):
    code = FrictionLaw.of(law, "event").code
    for vr in (-3.0, -0.01, 0.2, 5.0):
        s = np.sign(vr)
        assert sliding_friction.py_func(code, vr, s, MU_S, MU_M, ALPHA, BETA, 2.0) == pytest.approx(
            friction_coefficient.py_func(code, vr, MU_S, MU_M, ALPHA, BETA, 1e-3, 2.0), rel=1e-15)  # fmt: skip
        h = 1e-6
        fd = (sliding_friction.py_func(code, vr + h, s, MU_S, MU_M, ALPHA, BETA, 2.0)
              - sliding_friction.py_func(code, vr - h, s, MU_S, MU_M, ALPHA, BETA, 2.0)) / (2 * h)  # fmt: skip
        assert sliding_friction_slope.py_func(code, vr, s, MU_S, MU_M, ALPHA, BETA, 2.0) == pytest.approx(fd, rel=1e-6, abs=1e-9)
    # at vr = 0 a sliding phase starts at the static value in its direction
    static = MU_M if law == "coulomb" else MU_S
    assert sliding_friction.py_func(code, 0.0, -1.0, MU_S, MU_M, ALPHA, BETA, 2.0) == static


def test_legacy_names_and_codes_keep_working():
    # code space of the kernels others call: 0, 1, 2 as before, new codes beside them
    assert (FrictionLaw.named("sgn").code, FrictionLaw.named("tanh").code, FrictionLaw.named("coulomb").code) == (
        SGN, TANH, COULOMB) == (0, 1, 2)  # fmt: skip
    for kind, code in LAW_CODES.items():
        law = FrictionLaw(kind=kind, eps=0.01)
        assert law.code == code and law.kind == kind and law.eps == 0.01
    assert FrictionLaw.named("tanh", 0.02) == FrictionLaw.of("cubic", "tanh", 0.02)
    assert FrictionLaw.named("decaying-event", delta=2.0) == FrictionLaw.of("decaying", "event", delta=2.0)
    assert FrictionLaw.of("cubic", "event").code == SGN  # the right-hand side sees sgn; stick is the integrator's
    for vr in (-3.0, 0.4):
        assert friction_mu.py_func(TANH, vr, MU_S, MU_M, ALPHA, BETA, 0.05) == friction_coefficient.py_func(
            TANH, vr, MU_S, MU_M, ALPHA, BETA, 0.05, 0.0)  # fmt: skip
        assert friction_slope.py_func(SGN, vr, MU_S, MU_M, ALPHA, BETA, 0.05) == pytest.approx(ALPHA - 3 * BETA * vr**2)


def test_attrs_round_trip():
    law = FrictionLaw.of("decaying", "tanh", 0.004, 3.0)
    assert FrictionLaw.from_attrs(law.describe()) == law
    assert FrictionLaw.from_attrs({"friction_law": "tanh", "eps": 0.5}) == FrictionLaw.of("cubic", "tanh", 0.5)


def test_bad_law_names_the_culprit():
    with pytest.raises(ParameterError, match="viscous"):
        FrictionLaw.named("viscous")
    with pytest.raises(ParameterError, match="viscous"):
        FrictionLaw.of("viscous")
    with pytest.raises(ParameterError, match="smooth"):
        FrictionLaw.of("cubic", "smooth")
    with pytest.raises(ParameterError, match="eps"):
        FrictionLaw.named("tanh", -1.0)
    with pytest.raises(ParameterError, match="delta"):
        FrictionLaw.of("decaying", delta=-1.0)
