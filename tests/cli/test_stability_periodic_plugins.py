"""``stability``, ``periodic-orbit`` and ``continuation`` on systems from a user's file
(``--system FILE.py:NAME``), with no edit of the package: a damped Duffing oscillator
(the eigenvalues of its equilibrium in closed form) and the Hopf normal form written anew
(its critical mu = 0, the cycle of radius sqrt(mu / -a) and period 2 pi / omega). The
units each command reports are the system's own: 1/s and Hz for the Duffing oscillator
(time in s), none for the dimensionless normal form."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from brakevib.cli.main import main

PLUGIN = '''
"""Two systems of a user's own, outside brakevib."""
from brakevib.model.system import System, jacobian_kernel, rhs_kernel


@rhs_kernel
def duffing_rhs(t, z, p, dz):
    # x'' + c x' + k x + beta x^3 = 0
    dz[0] = z[1]
    dz[1] = -p[1] * z[1] - p[0] * z[0] - p[2] * z[0] ** 3


@jacobian_kernel
def duffing_jacobian(t, z, p, J):
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -p[0] - 3.0 * p[2] * z[0] ** 2
    J[1, 1] = -p[1]


DUFFING = System(name="duffing", state_names=("x", "v"), state_units=("m", "m/s"),
                 state_long_names=("displacement", "velocity"), parameter_names=("k", "c", "beta"),
                 defaults=(4.0, 0.4, 1.0), rhs=duffing_rhs, jacobian=duffing_jacobian,
                 parameter_units=("1/s**2", "1/s", "1/(m**2*s**2)"), time_unit="s")


@rhs_kernel
def normal_form_rhs(t, z, p, dz):
    # r' = r (mu + a r^2 + b r^4), theta' = omega
    r2 = z[0] * z[0] + z[1] * z[1]
    g = p[0] + p[2] * r2 + p[3] * r2 * r2
    dz[0] = g * z[0] - p[1] * z[1]
    dz[1] = g * z[1] + p[1] * z[0]


@jacobian_kernel
def normal_form_jacobian(t, z, p, J):
    r2 = z[0] * z[0] + z[1] * z[1]
    g = p[0] + p[2] * r2 + p[3] * r2 * r2
    dg = p[2] + 2.0 * p[3] * r2
    J[0, 0] = g + 2.0 * z[0] * z[0] * dg
    J[0, 1] = 2.0 * z[0] * z[1] * dg - p[1]
    J[1, 0] = 2.0 * z[0] * z[1] * dg + p[1]
    J[1, 1] = g + 2.0 * z[1] * z[1] * dg


NORMAL_FORM = System(name="normal-form", state_names=("x", "y"), state_units=("", ""), state_long_names=("x", "y"),
                     parameter_names=("mu", "omega", "a", "b"), defaults=(0.25, 2.0, -1.0, 0.0),
                     rhs=normal_form_rhs, jacobian=normal_form_jacobian)
'''


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    path = tmp_path_factory.mktemp("plugin") / "my_systems.py"
    path.write_text(PLUGIN)
    return path


def run_json(capsys, *args):
    assert main([*args, "--json"]) == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def duffing_eigenvalue(k, c):
    """The eigenvalue with Im > 0 of x'' + c x' + k x = 0 (the linearisation at x = 0)."""
    return complex(-c / 2, math.sqrt(k - c * c / 4))


def test_duffing_modes_are_the_closed_form_in_its_units(capsys, plugin, tmp_path):
    nc = tmp_path / "modes.nc"
    out = run_json(capsys, "stability", "--system", f"{plugin}:DUFFING", "--set", "k=9", "--set", "c=0.6",
                   "-o", str(nc))  # fmt: skip
    lam = duffing_eigenvalue(9.0, 0.6)
    (mode,) = out["modes"]
    assert complex(*mode["eigenvalue"]) == pytest.approx(lam, rel=1e-14)
    assert mode["frequency_hz"] == pytest.approx(lam.imag / (2 * math.pi), rel=1e-14)
    assert mode["damping_ratio"] == pytest.approx(0.6 / (2 * 3.0), rel=1e-14)  # c / (2 sqrt(k))
    assert out["stable"] is True and out["steady_state"] == {"x": 0.0, "v": 0.0}
    assert (out["rate_unit"], out["frequency_unit"]) == ("1/s", "Hz")
    assert out["operating_point"]["k"] == 9.0 and out["operating_point"]["units"]["c"] == "1/s"
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        assert ds["growth_rate"].attrs["units"] == "1/s" and ds["frequency"].attrs["units"] == "Hz"
        assert ds["growth_rate"].item() == pytest.approx(lam.real, rel=1e-14)


def test_duffing_critical_damping_and_root_locus(capsys, plugin):
    out = run_json(capsys, "stability", "--system", f"{plugin}:DUFFING", "--critical", "c", "--range", "-1:1")
    # max Re lambda = -c / 2: steady state loses stability at c = 0, at sqrt(k) / 2 pi
    assert out["critical_value"] == pytest.approx(0.0, abs=1e-10) and out["kind"] == "hopf"
    assert out["unstable_side"] == "below" and out["unit"] == "1/s"
    assert out["frequency_hz"] == pytest.approx(2.0 / (2 * math.pi), rel=1e-9)
    locus = run_json(capsys, "stability", "--system", f"{plugin}:DUFFING", "--vary", "c=-0.9:1.1:9")
    for row in locus["locus"]:
        lam = duffing_eigenvalue(4.0, row["value"])
        (mode,) = row["modes"]
        assert mode["real"] == pytest.approx(lam.real, abs=1e-14)
        assert mode["frequency_hz"] == pytest.approx(lam.imag / (2 * math.pi), rel=1e-14)
    (crossing,) = locus["crossings"]
    assert crossing["value"] == pytest.approx(0.0, abs=1e-10) and crossing["direction"] == "unstable->stable"


def test_normal_form_critical_mu_is_zero(capsys, plugin):
    out = run_json(capsys, "stability", "--system", f"{plugin}:NORMAL_FORM", "--critical", "mu", "--range", "-1:1")
    assert out["critical_value"] == pytest.approx(0.0, abs=1e-10) and out["kind"] == "hopf"
    assert out["unstable_side"] == "above" and out["frequency_hz"] == pytest.approx(2.0 / (2 * math.pi), rel=1e-12)
    assert (out["rate_unit"], out["frequency_unit"], out["unit"]) == ("", "", "")


@pytest.mark.parametrize("mu, a", [(0.25, -1.0), (0.09, -4.0)])
def test_normal_form_periodic_orbit_is_the_circle_of_radius_sqrt_mu(capsys, plugin, mu, a):
    out = run_json(capsys, "periodic-orbit", "--system", f"{plugin}:NORMAL_FORM", "--set", f"mu={mu}",
                   "--set", f"a={a}")  # fmt: skip
    # r' = r (mu + a r^2): the cycle r = sqrt(mu / -a), theta' = omega = 2
    assert out["period_s"] == pytest.approx(math.pi, rel=1e-9) and out["time_unit"] == ""
    assert out["amplitude"] == pytest.approx(math.sqrt(mu / -a), rel=1e-8)
    # the radial multiplier exp(-2 mu T) (d r'/dr = mu + 3 a r^2 = -2 mu on the cycle)
    assert sorted(m[0] for m in out["multipliers"]) == pytest.approx([math.exp(-2 * mu * math.pi), 1.0], rel=1e-7)
    assert out["stable"] is True


def test_normal_form_continuation_follows_sqrt_mu(capsys, plugin, tmp_path):
    nc = tmp_path / "branch.nc"
    out = run_json(capsys, "continuation", "--system", f"{plugin}:NORMAL_FORM", "--from-hopf", "--vary", "mu",
                   "--range", "-1:1", "--max-points", "30", "--samples", "0", "-o", str(nc))  # fmt: skip
    assert out["hopf"]["critical_value"] == pytest.approx(0.0, abs=1e-10) and out["nature"] == "supercritical"
    mu = np.array([pt["value"] for pt in out["branch"]])
    amplitude = np.array([pt["amplitude"] for pt in out["branch"]])
    assert np.all(mu > 0) and mu.max() > 1 and out["stopped"] == "left the parameter range"
    # the first point is corrected at a fixed amplitude (1e-3): its mu = r^2 = 1e-6 holds to
    # the parameter's absolute tolerance; along the branch r = sqrt(mu) to 1e-7
    assert mu[0] == pytest.approx(amplitude[0] ** 2, abs=1e-11)
    np.testing.assert_allclose(amplitude[1:], np.sqrt(mu[1:]), rtol=1e-7)
    np.testing.assert_allclose([pt["period_s"] for pt in out["branch"]], math.pi, rtol=1e-9)
    assert all(pt["stable"] for pt in out["branch"])
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        assert ds["period"].attrs["units"] == "" and ds["steady_max_real"].attrs["units"] == ""
        assert ds.attrs["system"] == "normal-form"


@pytest.mark.parametrize("args, culprit", [
    (["stability", "--pressure", "4000"], "pressure"),
    (["stability", "--speed", "4"], "sliding speed"),
    (["stability", "--preset", "table1"], "--preset"),
    (["stability", "--friction-law", "cubic"], "friction law"),
    (["stability", "--set", "k9=1"], "k9"),
    (["periodic-orbit", "--friction-model", "event"], "friction"),
    (["continuation", "--from-hopf", "--vary", "c", "--range", "0.1:1"], "no Hopf point"),
])  # fmt: skip
def test_options_a_plugin_lacks_are_one_line_errors(capsys, plugin, args, culprit):
    command, *rest = args
    assert main([command, "--system", f"{plugin}:DUFFING", *rest]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("brakevib: error:") and culprit in err
