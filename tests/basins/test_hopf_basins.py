"""The main check: basins of the subcritical Hopf normal form against the closed form.

With a = 1, b = -1 and -1/4 < mu < 0 the origin is stable and its basin is the disc
inside the unstable cycle r_u^2 = (1 - sqrt(1 + 4 mu)) / 2; everything outside goes to the
stable cycle r_s^2 = (1 + sqrt(1 + 4 mu)) / 2 of period 2 pi / omega. Initial states
uniform in the box x, y in [-L, L] then reach the origin with probability
pi r_u^2 / (2 L)^2.

Seed 1 was the first tried. Measured over seeds 0..29 (same settings, 150 intervals of
level 0.95): the closed form lay inside 92.7 % of them (95 % expected, standard error
1.8 %), all five at once for 20 of 30 seeds (0.95^5: 23 expected), and not one of the
45000 members reached another attractor than its start's side of r_u says.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from basin_fixtures import HOPF_BOX, HOPF_SUBCRITICAL, hopf_radii, rk4_alone

from brakevib.basins import KINDS, Sampler, basin_settings, basins, identify, summary
from brakevib.model import get_system

MUS = np.array([-0.22, -0.18, -0.14, -0.10, -0.06])
SAMPLES = 300


@pytest.fixture(scope="module")
def hopf():
    return get_system("hopf")


@pytest.fixture(scope="module")
def settings(hopf):
    # RK4 at dt 0.05 is accurate here (omega = 1); 30 time units of transient, 30 of record
    return basin_settings(hopf, dt=0.05, duration=60.0, transient=30.0, max_duration=240.0)


@pytest.fixture(scope="module")
def swept(hopf, settings):
    sampler = Sampler("box", (("x", -HOPF_BOX, HOPF_BOX), ("y", -HOPF_BOX, HOPF_BOX)), seed=1)
    return basins(hopf, (hopf.quantity("mu"), MUS), HOPF_SUBCRITICAL, {}, sampler, SAMPLES, settings)


def test_steady_fraction_is_the_disc_inside_the_unstable_cycle(swept):
    out = summary(swept)
    assert [b["value"] for b in out["basins"]] == pytest.approx(MUS.tolist())
    for b in out["basins"]:
        r_u, _ = hopf_radii(b["value"])
        exact = math.pi * r_u**2 / (2 * HOPF_BOX) ** 2
        (steady,) = [a for a in b["attractors"] if a["kind"] == "steady"]
        assert steady["ci"][0] <= exact <= steady["ci"][1], (b["value"], steady, exact)


def test_each_member_reaches_the_attractor_of_its_start(swept):
    """Sharper than the fractions: a start inside r_u decays, outside goes to the cycle."""
    for k, mu in enumerate(MUS):
        r_u, _ = hopf_radii(mu)
        z0 = swept["initial_state"].values[k]
        inside = np.hypot(z0[:, 0], z0[:, 1]) < r_u
        kinds = np.array(KINDS)[swept["kind"].values[k]]
        decided = kinds != "undetermined"
        assert decided.sum() >= SAMPLES - 2
        assert np.array_equal(kinds[decided] == "steady", inside[decided])
        assert set(kinds[decided & ~inside]) == {"periodic"}


def test_the_other_attractor_is_the_stable_cycle(swept):
    for k, mu in enumerate(MUS):
        _, r_s = hopf_radii(mu)
        kinds = swept["attractor_kind"].values
        (column,) = np.flatnonzero(kinds == "periodic")
        assert swept["attractor_amplitude"].values[k, column] == pytest.approx(r_s, rel=1e-4)
        assert swept["attractor_period"].values[k, column] == pytest.approx(2 * math.pi, rel=1e-6)
    # one steady and one periodic branch across all values: matched, not relabelled
    assert sorted(swept["attractor_kind"].values.tolist()) == ["periodic", "steady"]
    assert int(swept["count"].sum()) == SAMPLES * MUS.size


def test_extended_members_are_one_longer_run(hopf, settings):
    """Starts next to the unstable cycle linger (undetermined) and are continued; every
    member, continued or not, ends where one RK4 run of its whole time ends, bit for bit
    (the system is autonomous: t = t0 + k dt never enters)."""
    mu = -0.1
    r_u, r_s = hopf_radii(mu)
    p = hopf.vector({**HOPF_SUBCRITICAL, "mu": mu})
    radii = np.array([0.5 * r_u, r_u * (1 - 1e-6), r_u * (1 + 1e-6), r_u * (1 + 1e-3), 1.1])
    Z0 = np.column_stack([radii, np.zeros_like(radii)])
    labels = []
    members = identify(hopf, np.tile(p, (radii.size, 1)), Z0, settings, runner=lambda spec, label: labels.append(label) or spec.run())
    assert labels[:3] == ["pass0", "stability0", "extend1"]
    kinds = [KINDS[k] for k in members.kind]
    assert kinds[0] == "steady" and kinds[-1] == "periodic"
    assert members.time.max() > settings.duration  # some were continued
    n = int(round(settings.duration / settings.dt))
    for i in range(radii.size):
        steps = int(round(members.time[i] / settings.dt))
        assert steps % n == 0
        assert np.array_equal(members.final_state[i], rk4_alone(hopf, p, Z0[i], settings.dt, steps))
