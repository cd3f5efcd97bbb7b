"""``stability``, ``periodic-orbit`` and ``continuation`` on systems from a user's file
(``--system FILE.py:NAME``), with no edit of the package: a damped Duffing oscillator
(the eigenvalues of its equilibrium in closed form) and the Hopf normal form written anew
(its critical mu = 0, the cycle of radius sqrt(mu / -a) and period 2 pi / omega). The
units each command reports are the system's own: 1/s and Hz for the Duffing oscillator
(time in s), none for the dimensionless normal form."""

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from brakevib.cli.main import main

PLUGINS = Path(__file__).parents[1] / "plugins"


@pytest.fixture(scope="module")
def duffing(tmp_path_factory) -> str:
    """tests/plugins/duffing.py copied outside the package: ``FILE.py:DUFFING``."""
    path = tmp_path_factory.mktemp("plugin") / "duffing.py"
    shutil.copy(PLUGINS / "duffing.py", path)
    return f"{path}:DUFFING"


@pytest.fixture(scope="module")
def normal_form(tmp_path_factory) -> str:
    """tests/plugins/normal_form.py copied outside the package: ``FILE.py:NORMAL_FORM``."""
    path = tmp_path_factory.mktemp("plugin") / "normal_form.py"
    shutil.copy(PLUGINS / "normal_form.py", path)
    return f"{path}:NORMAL_FORM"


def run_json(capsys, *args):
    assert main([*args, "--json"]) == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def duffing_eigenvalue(alpha, delta):
    """The eigenvalue with Im > 0 of x'' + delta x' + alpha x = 0 (the linearisation at x = 0)."""
    return complex(-delta / 2, math.sqrt(alpha - delta * delta / 4))


def test_duffing_modes_are_the_closed_form_in_its_units(capsys, duffing, tmp_path):
    nc = tmp_path / "modes.nc"
    out = run_json(capsys, "stability", "--system", duffing, "--set", "alpha=9", "--set", "delta=0.6",
                   "-o", str(nc))  # fmt: skip
    lam = duffing_eigenvalue(9.0, 0.6)
    (mode,) = out["modes"]
    assert complex(*mode["eigenvalue"]) == pytest.approx(lam, rel=1e-14)
    assert mode["frequency_hz"] == pytest.approx(lam.imag / (2 * math.pi), rel=1e-14)
    assert mode["damping_ratio"] == pytest.approx(0.6 / (2 * 3.0), rel=1e-14)  # delta / (2 sqrt(alpha))
    assert out["stable"] is True and out["steady_state"] == {"x": 0.0, "v": 0.0}
    assert (out["rate_unit"], out["frequency_unit"]) == ("1/s", "Hz")
    assert out["operating_point"]["alpha"] == 9.0 and out["operating_point"]["units"]["delta"] == "1/s"
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        assert ds["growth_rate"].attrs["units"] == "1/s" and ds["frequency"].attrs["units"] == "Hz"
        assert ds["growth_rate"].item() == pytest.approx(lam.real, rel=1e-14)


def test_duffing_critical_damping_and_root_locus(capsys, duffing):
    out = run_json(capsys, "stability", "--system", duffing, "--critical", "delta", "--range", "-1:1")
    # max Re lambda = -delta / 2: steady state loses stability at delta = 0, at sqrt(alpha) / 2 pi (alpha = 1)
    assert out["critical_value"] == pytest.approx(0.0, abs=1e-10) and out["kind"] == "hopf"
    assert out["unstable_side"] == "below" and out["unit"] == "1/s"
    assert out["frequency_hz"] == pytest.approx(1.0 / (2 * math.pi), rel=1e-9)
    locus = run_json(capsys, "stability", "--system", duffing, "--vary", "delta=-0.9:1.1:9")
    for row in locus["locus"]:
        lam = duffing_eigenvalue(1.0, row["value"])
        (mode,) = row["modes"]
        assert mode["real"] == pytest.approx(lam.real, abs=1e-14)
        assert mode["frequency_hz"] == pytest.approx(lam.imag / (2 * math.pi), rel=1e-14)
    (crossing,) = locus["crossings"]
    assert crossing["value"] == pytest.approx(0.0, abs=1e-10) and crossing["direction"] == "unstable->stable"


def test_normal_form_critical_mu_is_zero(capsys, normal_form):
    out = run_json(capsys, "stability", "--system", normal_form, "--critical", "mu", "--range", "-1:1")
    assert out["critical_value"] == pytest.approx(0.0, abs=1e-10) and out["kind"] == "hopf"
    assert out["unstable_side"] == "above" and out["frequency_hz"] == pytest.approx(2.0 / (2 * math.pi), rel=1e-12)
    assert (out["rate_unit"], out["frequency_unit"], out["unit"]) == ("", "", "")


@pytest.mark.parametrize("mu, a", [(0.25, -1.0), (0.09, -4.0)])
def test_normal_form_periodic_orbit_is_the_circle_of_radius_sqrt_mu(capsys, normal_form, mu, a):
    out = run_json(capsys, "periodic-orbit", "--system", normal_form, "--set", f"mu={mu}",
                   "--set", f"a={a}")  # fmt: skip
    # r' = r (mu + a r^2): the cycle r = sqrt(mu / -a), theta' = omega = 2
    assert out["period_s"] == pytest.approx(math.pi, rel=1e-9) and out["time_unit"] == ""
    assert out["amplitude"] == pytest.approx(math.sqrt(mu / -a), rel=1e-8)
    # the radial multiplier exp(-2 mu T) (d r'/dr = mu + 3 a r^2 = -2 mu on the cycle)
    assert sorted(m[0] for m in out["multipliers"]) == pytest.approx([math.exp(-2 * mu * math.pi), 1.0], rel=1e-7)
    assert out["stable"] is True


def test_normal_form_continuation_follows_sqrt_mu(capsys, normal_form, tmp_path):
    nc = tmp_path / "branch.nc"
    out = run_json(capsys, "continuation", "--system", normal_form, "--from-hopf", "--vary", "mu",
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
        assert ds.attrs["system"] == "normal_form"


@pytest.mark.parametrize("args, culprit", [
    (["stability", "--pressure", "4000"], "pressure"),
    (["stability", "--speed", "4"], "sliding speed"),
    (["stability", "--preset", "table1"], "--preset"),
    (["stability", "--friction-law", "cubic"], "friction law"),
    (["stability", "--set", "k9=1"], "k9"),
    (["periodic-orbit", "--friction-model", "event"], "friction"),
    (["continuation", "--from-hopf", "--vary", "delta", "--range", "0.1:1"], "no Hopf point"),
])  # fmt: skip
def test_options_a_plugin_lacks_are_one_line_errors(capsys, duffing, args, culprit):
    command, *rest = args
    assert main([command, "--system", duffing, *rest]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("brakevib: error:") and culprit in err
