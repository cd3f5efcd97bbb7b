"""Lyapunov exponents near the Hopf point of the brake at 30 km/h (12569.67 N), with the
command's defaults, against references the Lyapunov code does not compute: below the
Hopf point the real part of the least stable eigenvalue of steady sliding
(:mod:`brakevib.stability`), past it 0 and log|mu| / T of the cycle's least stable
nontrivial Floquet multiplier (shooting, :mod:`brakevib.periodic`).

From rest the run spirals out of unstable steady sliding for about 10 s and approaches the
cycle at its second exponent's rate: the default transient must be extended, the
directions aligned for seconds, and what bias is left shown in the uncertainty."""

import json

import numpy as np
import pytest

from brakevib.dynamics.lyapunov import envelope_trend
from brakevib.results import load
from brakevib.stability.problem import BrakeProblem

SPEED = "30"


def _cli(*argv, check=True):
    from conftest import run_in_process  # the entry point in this process, no start-up

    proc = run_in_process(*argv)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


@pytest.fixture(scope="module")
def floquet_12900():
    """(largest, second) exponents of the 12900 N cycle from its Floquet multipliers."""
    orbit = json.loads(_cli("periodic-orbit", "--pressure", "12900", "--speed", SPEED, "--json").stdout)
    mu = np.array([complex(*m) for m in orbit["multipliers"]])
    trivial = int(np.argmin(np.abs(mu - 1.0)))
    others = np.delete(mu, trivial)
    return 0.0, float(np.log(np.max(np.abs(others))) / orbit["period_s"])


def test_default_exponents_past_the_hopf_point_are_the_cycles(floquet_12900, tmp_path):
    nc = tmp_path / "l.nc"
    proc = _cli("lyapunov", "--pressure", "12900", "--speed", SPEED, "--spectrum", "2", "--json", "-o", str(nc))
    data = json.loads(proc.stdout)
    lam, err = np.array(data["exponents"]), np.array(data["uncertainty"])
    ref = np.array(floquet_12900)
    assert ref[1] == pytest.approx(-0.931, abs=0.002)
    # the references lie within the printed uncertainty, which is small enough to mean it
    assert np.all(np.abs(lam - ref) <= err), (lam, err, ref)
    assert err[0] < 0.02 and err[1] < 0.05 * abs(ref[1])
    tt = data["two_trajectory"]
    assert abs(tt["largest"]) <= tt["uncertainty"] < 0.02
    # the transient was extended, and the user told so once
    assert data["settings"]["transient"] > data["settings"]["transient_asked"] == 0.5
    assert proc.stderr.count("extended") == 1 and "--transient" in proc.stderr
    # item 8: the sum of the computed exponents is not set beside the full spectrum's
    assert data["computed_exponents"] == 2 and "sum" not in data and "mean_divergence" not in data
    assert data["sum_of_computed_exponents"] == pytest.approx(lam.sum(), rel=1e-12)
    assert data["mean_divergence_full_spectrum"] < -1000  # the trace: all 12 exponents
    attrs = load(nc).attrs
    assert attrs["computed_exponents"] == 2
    assert attrs["sum_of_computed_exponents"] == pytest.approx(lam.sum(), rel=1e-12)
    assert attrs["mean_divergence_full_spectrum"] == pytest.approx(data["mean_divergence_full_spectrum"])


def test_sweep_across_the_hopf_point_gives_the_eigenvalue_then_zero():
    values = (12000.0, 12300.0, 12900.0)
    data = json.loads(_cli("lyapunov", "--vary", "pressure=" + ",".join(f"{v:g}" for v in values), "--speed", SPEED,
                           "--workers", "1", "--json").stdout)  # fmt: skip
    problem = BrakeProblem()
    rates = [problem.modes({"pressure": v, "speed": float(SPEED)}).max_real for v in values]
    assert rates[0] < rates[1] < 0 < rates[2]  # the Hopf point lies between 12300 and 12900 N
    expected = [rates[0], rates[1], 0.0]  # steady sliding below, the cycle's flow direction past it
    lam, err = np.array(data["largest_lyapunov"]), np.array(data["uncertainty"])
    assert data["lyapunov_settled"] == [True, True, True]
    assert np.all(np.abs(lam - expected) <= err), (lam, err, expected)
    assert np.all(err < 0.02)


def test_an_unsettled_transient_is_refused_in_one_line():
    # a short run (0.1 s) caps the transient at 64 x 0.1 s, while the run still spirals out
    proc = _cli("lyapunov", "--pressure", "12900", "--speed", SPEED, "--duration", "0.1", "--transient", "0.1",
                "--json", check=False)  # fmt: skip
    assert proc.returncode == 2 and proc.stdout == ""
    line = proc.stderr.strip()
    assert "\n" not in line and "not settled" in line and "--transient" in line and "Traceback" not in line


def test_alignment_from_the_data_removes_the_bias_a_fixed_one_leaves(floquet_12900):
    """Started on the cycle, a fixed 0.5 s alignment leaves the first direction turning for
    seconds (-0.18 and -0.74 measured): a bias far beyond the standard error, which the
    difference between the run's halves shows (the command then says the exponents still
    drift); aligned until two seeded frames agree, the exponents are the cycle's."""
    from brakevib.dynamics.lyapunov import lyapunov_spectrum, settle_transient
    from brakevib.model import BRAKE
    from brakevib.model.brake import pack
    from brakevib.model.parameters import BrakeParameters

    params = BrakeParameters().with_(pressure=12900.0, speed=30 / 3.6)
    p = pack(params)
    scale = BRAKE.scale(p)
    z, settling = settle_transient(BRAKE, p, np.zeros(12), 1e-5, 16.0, duration=1.0, scale=scale)
    assert settling.settled
    ref = np.array(floquet_12900)
    kw = dict(k=2, dt=1e-5, duration=1.0, scale=scale)
    fixed = lyapunov_spectrum(BRAKE, p, z, align=0.5, **kw)
    assert np.all(np.abs(fixed.exponents - ref) > 3 * fixed.standard_error)  # a real bias, beyond the noise
    assert fixed.drifting.any()  # and it shows
    auto = lyapunov_spectrum(BRAKE, p, z, align="auto", **kw)
    assert auto.settings["align"] > 2.0
    assert np.all(np.abs(auto.exponents - ref) <= auto.uncertainty)
    assert not np.any(auto.drifting)
    assert np.all(auto.uncertainty < fixed.uncertainty / 4)


@pytest.mark.parametrize("envelope, settled", [
    (lambda t: np.exp(0.4 * t), False),  # spiralling out of an unstable equilibrium
    (lambda t: 1.0 - 0.5 * np.exp(-t), False),  # still approaching a cycle
    (lambda t: np.exp(-12.6 * t), True),  # decaying onto a stable equilibrium, linearly
    (lambda t: 1.0 + 0.05 * np.sin(7.3 * t), True),  # a stationary envelope that wanders
    (lambda t: np.zeros_like(t), True),  # at rest
])  # fmt: skip
def test_envelope_trend_tells_drift_from_settled_motion(envelope, settled):
    t = 0.125 * np.arange(8)
    assert envelope_trend(envelope(t), 0.125, duration=1.0)[1] is settled


def test_envelope_trend_rate_is_the_growth_rate():
    t = 0.25 * np.arange(8)
    rate, settled = envelope_trend(2e-3 * np.exp(0.465 * t), 0.25, duration=1.0)
    assert rate == pytest.approx(0.465, rel=1e-9) and not settled
