"""The brake's right-hand side against hand transcriptions of MODEL.md and of the
paper's Eq. (2), its steady sliding state, and the pad mirror symmetry."""

import numpy as np
import pytest

from brakevib import BRAKE, BrakeParameters, FrictionLaw, simulate, steady_sliding
from brakevib.model.brake import pack

RNG = np.random.default_rng(7)


def _state():
    z = np.concatenate([RNG.normal(0, 1e-4, 6), RNG.normal(0, 0.05, 6)])
    return z


def _mu(P, vr):
    a, b = P.alpha, P.beta
    return -P.mu_s * np.sign(vr) + a * vr - b * vr**3


def _model_md(P, z):
    """The consistent equations exactly as MODEL.md writes them."""
    x1, y1, x2, y2, x3, y3, dx1, dy1, dx2, dy2, dx3, dy3 = z
    v, p = P.speed, P.pressure
    N1 = P.k12 * (y1 - y2) + P.c12 * (dy1 - dy2)
    N3 = P.k23 * (y2 - y3) + P.c23 * (dy2 - dy3)
    F1, F3 = _mu(P, dx1 - v - dx2) * N1, _mu(P, dx3 - v - dx2) * N3
    acc = [
        (F1 - P.c1 * dx1 - P.k1 * x1) / P.m1,
        (p - N1) / P.m1,
        (-F1 - F3 - P.c2x * dx2 - P.k2x * x2) / P.m2,
        (N1 - N3 - P.c2y * dy2 - P.k2y * y2) / P.m2,
        (F3 - P.c3 * dx3 - P.k3 * x3) / P.m3,
        (-p + N3) / P.m3,
    ]
    return np.concatenate([z[6:], acc])


def _eq2_as_printed(P, z):
    """Eq. (2) of the paper, term by term as printed (mu1, mu2 from Eq. (9))."""
    x1, y1, x2, y2, x3, y3, dx1, dy1, dx2, dy2, dx3, dy3 = z
    v, p = P.speed, P.pressure
    mu1, mu2 = _mu(P, dx1 - v - dx2), _mu(P, dx3 - v - dx2)
    c12, c23, k12, k23 = P.c12, P.c23, P.k12, P.k23
    r1 = P.c1 * dx1 - mu1 * c12 * dy1 - mu1 * c12 * dy2 + P.k1 * x1 - mu1 * k12 * y1 + mu1 * k12 * y2
    r2 = c12 * dy1 - c12 * dy2 + k12 * y1 - k12 * y2 - p
    r3 = (P.c2x * dx2 + mu1 * c12 * dy1 + (mu2 * c12 - mu1 * c12) * dy2 - mu2 * c12 * dy3 + P.k2x * x2
          + mu1 * k12 * y1 + (mu2 * k23 - mu1 * k12) * y2 - mu2 * k23 * y3)  # fmt: skip
    r4 = -c12 * dy1 + (P.c2y + 2 * c12) * dy2 - c12 * dy3 - k12 * y1 + (k12 + k23 + P.k2y) * y2 - k23 * y3
    r5 = P.c3 * dx3 - mu2 * c23 * dy2 + mu2 * c23 * dy3 + P.k3 * x3 - mu2 * k23 * y3 + mu2 * k23 * y2
    r6 = -c23 * dy2 + c23 * dy3 - k23 * y2 + k23 * y3 + p
    masses = np.array([P.m1, P.m1, P.m2, P.m2, P.m3, P.m3])
    return np.concatenate([z[6:], -np.array([r1, r2, r3, r4, r5, r6]) / masses])


@pytest.fixture
def params():
    # distinct values everywhere, so that a swapped symbol cannot hide
    return BrakeParameters.create(
        m1=0.13, m2=8.1, m3=0.15, k1=2.1e7, k3=2.9e7, k2x=2.4e7, k2y=2.7e7, k12=3.7e7, k23=4.1e7,
        c1=290, c3=310, c2x=280, c2y=305, c12=480, c23=515, mu_s=0.57, mu_m=0.35, v_m=25,
        pressure=3500, speed=9.0,
    )  # fmt: skip


def test_consistent_rhs_is_model_md(params):
    p = pack(params, FrictionLaw.of("cubic", "sgn"), "consistent")
    for _ in range(5):
        z = _state()
        assert np.allclose(BRAKE.f(0, z, p), _model_md(params, z), rtol=1e-12, atol=1e-9)


def test_printed_rhs_is_eq2_as_printed(params):
    p = pack(params, FrictionLaw.of("cubic", "sgn"), "printed")
    for _ in range(5):
        z = _state()
        assert np.allclose(BRAKE.f(0, z, p), _eq2_as_printed(params, z), rtol=1e-12, atol=1e-9)


def test_printed_and_consistent_differ_only_where_the_errata_say(params):
    z = _state()
    cons = BRAKE.f(0, z, pack(params, formulation="consistent"))
    prin = BRAKE.f(0, z, pack(params, formulation="printed"))
    differs = ~np.isclose(cons, prin, rtol=1e-12, atol=0)
    # pad 1 x (c12 dy2 sign), disc x and y (c12 for c23), pad 3 x (k23 sign); normal pad rows agree
    assert list(np.nonzero(differs)[0]) == [6, 8, 9, 10]


@pytest.mark.parametrize("law, treatment", [("cubic", "sgn"), ("cubic", "tanh"), ("coulomb", "sgn"),
                                             ("decaying", "sgn"), ("decaying", "tanh"), ("cubic", "event")])
def test_steady_sliding_is_an_equilibrium(params, law, treatment):
    friction = FrictionLaw.of(law, treatment, 1e-3, delta=0.05)
    z = steady_sliding(params, friction)
    f = BRAKE.f(0, z, pack(params, friction))
    accel_scale = params.pressure / params.m1
    assert np.max(np.abs(f)) < 1e-12 * accel_scale


def test_steady_sliding_closed_form(table1):
    z = steady_sliding(table1)
    mu0 = 0.57 - table1.alpha * table1.speed + table1.beta * table1.speed**3
    assert z[0] == pytest.approx(mu0 * 4000 / 2.5e7)
    assert z[2] == pytest.approx(-2 * mu0 * 4000 / 2.5e7)
    assert z[1] == pytest.approx(4000 / 3.9e7) and z[5] == pytest.approx(-4000 / 3.9e7)


def _swap_pads(P):
    d = P.model_dump()
    for a, b in (("m1", "m3"), ("k1", "k3"), ("c1", "c3"), ("k12", "k23"), ("c12", "c23")):
        d[a], d[b] = d[b], d[a]
    return BrakeParameters.create(**d)


def test_pads_are_mirror_images(params):
    """Under y -> -y the fixed and movable pads trade places: swapping their parameters
    swaps their motions (x1 <-> x3, y1 <-> -y3, y2 -> -y2, x2 unchanged)."""
    a = simulate(params, duration=0.03, dt=2e-6, sample_rate=None)
    b = simulate(_swap_pads(params), duration=0.03, dt=2e-6, sample_rate=None)
    scale = {c: float(np.abs(a[c]).max()) for c in ("x1", "y1", "x2", "y2")}
    assert np.allclose(a.x1, b.x3, rtol=0, atol=1e-10 * scale["x1"])
    assert np.allclose(a.y1, -b.y3, rtol=0, atol=1e-10 * scale["y1"])
    assert np.allclose(a.x2, b.x2, rtol=0, atol=1e-10 * scale["x2"])
    assert np.allclose(a.y2, -b.y2, rtol=0, atol=1e-10 * scale["y2"])
    assert scale["y2"] > 0  # the asymmetric case does move the disc normally


def test_symmetric_pads_move_alike(table1):
    run = simulate(table1, duration=0.05, sample_rate=None)
    assert np.array_equal(run.x1.values, run.x3.values)
    assert np.array_equal(run.y1.values, -run.y3.values)
    assert np.all(run.y2.values == 0)


def test_jacobian_matches_finite_differences(params):
    for formulation, law in (("consistent", "cubic"), ("printed", "cubic"), ("consistent", "decaying")):
        p = pack(params, FrictionLaw.of(law, "tanh", 0.5, delta=0.05), formulation)
        z = _state()
        J = BRAKE.jac(0, z, p)
        fd = np.empty_like(J)
        for j in range(12):
            h = 1e-7 * max(1.0, abs(z[j])) if j >= 6 else 1e-9
            e = np.zeros(12)
            e[j] = h
            fd[:, j] = (BRAKE.f(0, z + e, p) - BRAKE.f(0, z - e, p)) / (2 * h)
        assert np.allclose(J, fd, rtol=1e-6, atol=1e-6 * np.abs(J).max())
