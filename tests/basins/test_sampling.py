"""Initial states of basin runs: the box, the Gaussian around steady sliding, the least
stable mode's disc, the image grid, seeds, and one-line errors on bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from basin_fixtures import HOPF_SUBCRITICAL

from brakevib.basins import Sampler, basin_settings, default_sampler, parse_box, sample_states
from brakevib.errors import ParameterError
from brakevib.model import get_system


@pytest.fixture(scope="module")
def belt():
    return get_system("belt")


@pytest.fixture(scope="module")
def hopf():
    return get_system("hopf")


def test_parse_box_reads_the_states_unit(belt):
    assert parse_box(belt, "q=-5cm:5cm") == pytest.approx(("q", -0.05, 0.05))
    assert parse_box(belt, "dq=-1:2") == ("dq", -1.0, 2.0)
    assert parse_box(belt, " dq = -2 km/h : 1 ") == pytest.approx(("dq", -2 / 3.6, 1.0))


@pytest.mark.parametrize("text, culprit", [("x2=-1:1", "x2: unknown state"), ("q=1:1", "LOW must be below HIGH"),
                                           ("q=2:1", "LOW must be below HIGH"), ("q=1", "STATE=LOW:HIGH"),
                                           ("q=1s:2", "wrong unit")])  # fmt: skip
def test_parse_box_errors_name_the_culprit(belt, text, culprit):
    with pytest.raises(ParameterError, match=culprit) as err:
        parse_box(belt, text)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("sampler, culprit", [
    (Sampler("around", radius=0.0), "--radius 0.0"), (Sampler("mode", radius=-1.0), "--radius -1.0"),
    (Sampler("around"), "--radius nan"), (Sampler("box", (("q", 0.0, 1.0),), grid=8), "exactly two --box states"),
    (Sampler("box", (("z", 0.0, 1.0),)), "--box z: unknown state"), (Sampler("box"), "at least one state"),
    (Sampler("box", (("q", 1.0, 0.0),)), "LOW must be below HIGH"), (Sampler("ring", radius=1.0), "unknown sampler"),
])  # fmt: skip
def test_bad_samplers_are_one_line_errors(belt, sampler, culprit):
    p = belt.vector({})
    with pytest.raises(ParameterError, match=culprit) as err:
        sample_states(belt, p, sampler, 4)
    assert "\n" not in str(err.value)


def test_bad_counts_and_durations(belt):
    p = belt.vector({})
    with pytest.raises(ParameterError, match="--samples 0"):
        sample_states(belt, p, Sampler("box", (("q", 0.0, 1.0),)), 0)
    with pytest.raises(ParameterError, match="--max-duration 1"):
        basin_settings(belt, dt=0.01, duration=2.0, transient=1.0, max_duration=1.0)
    with pytest.raises(ParameterError, match="--transient 3"):
        basin_settings(belt, dt=0.01, duration=2.0, transient=3.0)


def test_box_is_uniform_in_the_named_states_only(belt):
    p = belt.vector({"belt_speed": 1.0})
    z_s = belt.steady_state(p)
    Z = sample_states(belt, p, Sampler("box", (("dq", -1.0, 3.0),), seed=4), 4000)
    assert np.all(Z[:, 0] == z_s[0])
    assert Z[:, 1].min() >= -1.0 and Z[:, 1].max() < 3.0
    # mean and variance of U(-1, 3): 1 and 16 / 12, to a few standard errors
    assert Z[:, 1].mean() == pytest.approx(1.0, abs=4 * math.sqrt(16 / 12 / 4000))
    assert Z[:, 1].var() == pytest.approx(16 / 12, rel=0.05)


def test_seeds_depend_on_the_value_index_only(belt):
    """default_rng([seed, index]): the same states for a value whatever else is drawn."""
    p = belt.vector({})
    sampler = Sampler("box", (("q", -1.0, 1.0), ("dq", -1.0, 1.0)), seed=7)
    a = sample_states(belt, p, sampler, 50, index=3)
    assert np.array_equal(a, sample_states(belt, p, sampler, 50, index=3))
    assert np.array_equal(a[:20], sample_states(belt, p, sampler, 20, index=3))  # more samples extend, not change
    assert not np.array_equal(a, sample_states(belt, p, sampler, 50, index=4))
    rng = np.random.default_rng([7, 3])
    assert np.array_equal(a[:, 0], -1.0 + 2.0 * rng.random((50, 2))[:, 0])


def test_grid_is_cell_centres_first_state_fastest(belt):
    p = belt.vector({})
    Z = sample_states(belt, p, Sampler("box", (("dq", 0.0, 1.0), ("q", -2.0, 2.0)), grid=4), 999)
    assert Z.shape == (16, 2)
    image = Z.reshape(4, 4, 2)  # [row: q, column: dq]
    assert np.allclose(image[0, :, 1], [0.125, 0.375, 0.625, 0.875])
    assert np.allclose(image[:, 0, 0], [-1.5, -0.5, 0.5, 1.5])


def test_around_has_the_rms_radius_in_the_scaled_norm():
    brake = get_system("brake")
    p = brake.vector({})
    z_s, scale = brake.steady_state(p), brake.scale(p)
    assert not np.allclose(scale, scale[0])  # a norm with different scales per state
    Z = sample_states(brake, p, Sampler("around", radius=2e-3, seed=1), 3000)
    d2 = (((Z - z_s) / scale) ** 2).sum(axis=1)
    # E d^2 = R^2; d^2 / (R^2 / n) is chi-squared with n = 12: relative sd sqrt(2 / 12 / 3000)
    assert d2.mean() == pytest.approx(4e-6, rel=4 * math.sqrt(2 / 12 / 3000))
    # every state equally: the scaled per-state variance is R^2 / n
    assert (((Z - z_s) / scale) ** 2).mean(axis=0) == pytest.approx(np.full(12, 4e-6 / 12), rel=0.15)
    # the brake's default is the least stable mode's disc (RunSettings.disturbance_kind), others' the Gaussian
    assert default_sampler(brake, p) == Sampler("mode", radius=brake.settings.disturbance) == Sampler("mode", radius=6e-3)
    hopf = get_system("hopf")
    assert default_sampler(hopf, hopf.vector()) == Sampler("around", radius=hopf.settings.amplitude)


def test_mode_disc_lies_in_the_least_stable_plane(hopf):
    """At the Hopf normal form's origin the least stable pair spans the whole (x, y) plane:
    the disc is the disc |z| <= R, uniform (a quarter of the points within R / 2)."""
    p = hopf.vector({**HOPF_SUBCRITICAL, "mu": -0.1})
    Z = sample_states(hopf, p, Sampler("mode", radius=0.3, seed=2), 4000)
    r = np.hypot(Z[:, 0], Z[:, 1])
    assert r.max() <= 0.3 + 1e-15
    assert np.mean(r < 0.15) == pytest.approx(0.25, abs=4 * math.sqrt(0.25 * 0.75 / 4000))


def test_mode_disc_on_the_brake_is_spanned_by_the_least_stable_mode():
    from brakevib.stability.modes import modal_analysis

    brake = get_system("brake")
    p = brake.vector({"pressure": 10_000.0})
    z_s, scale = brake.steady_state(p), brake.scale(p)
    Z = sample_states(brake, p, Sampler("mode", radius=1e-3, seed=3), 200)
    W = (Z - z_s) / scale
    assert np.sqrt((W**2).sum(axis=1)).max() <= 1e-3 * (1 + 1e-12)
    v = modal_analysis(brake.jac(0.0, z_s, p), brake.state_names).least_stable.vector
    basis = np.linalg.qr(np.column_stack([v.real, v.imag]) / scale[:, None])[0]
    assert np.allclose(W - (W @ basis) @ basis.T, 0.0, atol=1e-15)


def test_settings_read_the_systems_basin_defaults(belt):
    brake = get_system("brake")
    s = basin_settings(brake)
    assert (s.dt, s.duration, s.transient, s.max_duration) == brake.settings.basins
    assert s.coordinate == brake.settings.coordinate and s.switching and s.lyapunov
    # a system without basin defaults: its ensemble's (dt, duration, transient), four durations at most
    hopf = get_system("hopf")
    run = hopf.settings
    s = basin_settings(hopf, duration=250.0)
    assert (s.dt, s.duration, s.transient) == (run.ensemble[0], 250.0, run.ensemble[2])
    assert s.max_duration == 4 * run.ensemble[1] == 2000.0
    assert s.steps() == (25_000, 20_000, 8)  # passes of 250 time units within 2000
