"""``brakevib lyapunov`` and ``brakevib bifurcation``: strict JSON, files, one-line errors."""

import json
import math

import numpy as np
import pytest

from brakevib.cli.main import main
from brakevib.results import load


def _strict(text):
    def no_constants(name):
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=no_constants)


def _run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_lyapunov_lorenz_json(capsys):
    status, out, _ = _run(capsys, "lyapunov", "--system", "lorenz", "--spectrum", "3", "--duration", "500", "--json")
    assert status == 0
    data = _strict(out)
    lam = data["exponents"]
    assert len(lam) == 3 and lam[0] > lam[1] > lam[2]
    assert lam[0] == pytest.approx(0.9056, abs=0.05)
    assert len(data["uncertainty"]) == 3
    assert data["two_trajectory"]["largest"] == pytest.approx(lam[0], abs=0.05)
    assert data["parameters"] == {"sigma": 10.0, "rho": 28.0, "beta": pytest.approx(8 / 3)}


def test_lyapunov_brake_json_and_files(capsys, tmp_path):
    nc, png = tmp_path / "l.nc", tmp_path / "l.png"
    status, out, _ = _run(capsys, "lyapunov", "--pressure", "4000", "--speed", "40", "--spectrum", "2",
                          "--duration", "0.3", "--transient", "0.2", "--align", "0.1", "--json", "-o", str(nc),
                          "--plot", str(png))  # fmt: skip
    assert status == 0
    data = _strict(out)
    assert data["units"] == "1/s" and len(data["exponents"]) == 2
    assert data["parameters"]["speed_kmh"] == pytest.approx(40.0)
    # steady sliding is stable here (accuracy of so short a run: tests/test_lyapunov.py)
    assert data["steady_sliding_max_real_eigenvalue"] == pytest.approx(-12.62, abs=0.01)
    assert data["exponents"][0] < 0 and data["two_trajectory"]["largest"] < 0
    assert png.stat().st_size > 0
    ds = load(nc)
    assert "exponents_tangent" in ds and "exponents_two_trajectory" in ds


def test_lyapunov_sweep_with_pressures(capsys, tmp_path):
    nc, png = tmp_path / "s.nc", tmp_path / "s.png"
    status, out, _ = _run(capsys, "lyapunov", "--vary", "speed=20:60:2", "--pressures", "1000,6000", "--duration",
                          "0.1", "--transient", "0.2", "--align", "0.05", "--workers", "2", "-o", str(nc),
                          "--plot", str(png), "--json")  # fmt: skip
    assert status == 0
    data = _strict(out)
    assert data["parameter"] == "speed" and data["units"] == "km/h" and data["values"] == [20.0, 60.0]
    assert data["second_parameter"] == "pressure" and data["second_values"] == [1000.0, 6000.0]
    assert len(data["largest_lyapunov"]) == 2 and len(data["largest_lyapunov"][0]) == 2
    ds = load(nc)
    assert ds["largest_lyapunov"].dims == ("pressure", "speed")
    assert ds["speed"].attrs["units"] == "km/h"
    assert png.stat().st_size > 0


def test_bifurcation_brake_json(capsys, tmp_path):
    nc, png = tmp_path / "b.nc", tmp_path / "b.png"
    status, out, _ = _run(capsys, "bifurcation", "--vary", "speed=20:80:3", "--pressure", "6000", "--duration", "0.05",
                          "--transient", "0.2", "--lyapunov", "--align", "0.02", "-o", str(nc), "--plot", str(png),
                          "--json")  # fmt: skip
    assert status == 0
    data = _strict(out)
    assert data["parameter"] == "speed" and data["values"] == [20.0, 50.0, 80.0]
    assert len(data["regime"]) == 3 and len(data["largest_lyapunov"]) == 3
    ds = load(nc)
    assert set(ds["regime"].values) <= {"steady", "periodic", "quasiperiodic", "chaotic", "aperiodic", "diverged",
                                        "undetermined"}  # fmt: skip
    assert ds.attrs["param_pressure"] == 6000.0
    assert png.stat().st_size > 0


def test_bifurcation_other_system_poincare_up_down(capsys):
    status, out, _ = _run(capsys, "bifurcation", "--system", "rossler", "--vary", "c=2.5:3.5:3", "--section",
                          "poincare", "--plane", "y=0", "--direction", "down", "--sweep", "up-down", "--duration",
                          "300", "--transient", "300", "--json")  # fmt: skip
    assert status == 0
    data = _strict(out)
    assert data["direction"] == ["up", "down"] and data["section"] == "poincare"
    assert len(data["regime"]) == 2 and data["regime"][0][0] == "periodic"
    assert "largest_lyapunov" not in data


@pytest.mark.parametrize(
    "argv, message",
    [
        (["bifurcation", "--vary", "warp=1:2:3"], "unknown parameter 'warp' for system 'brake'"),
        (["bifurcation", "--vary", "speed=1:2"], "expected START:STOP:COUNT"),
        (["bifurcation", "--vary", "speed=1:2:3", "--section", "strobe"], "needs --strobe-period"),
        (["bifurcation", "--vary", "speed=1:2:3", "--coordinate", "x9"], "--coordinate 'x9'"),
        (["bifurcation", "--vary", "pressure=-10:10:3", "--duration", "0.01"], "pressure = -10.0"),
        (["bifurcation", "--system", "lorenz", "--vary", "rho=1:2:3", "--pressure", "10"], "--pressure: lorenz has no pressure"),
        (["lyapunov", "--system", "nope"], "unknown system 'nope'"),
        (["lyapunov", "--pressures", "1000"], "need --vary"),
        (["lyapunov", "--method", "wolf"], "unknown method"),
        (["lyapunov", "--system", "lorenz", "--spectrum", "5"], "spectrum size 5"),
        (["lyapunov", "--system", "lorenz", "--initial", "1,2"], "has 3 states"),
        (["lyapunov", "--dt", "0.01"], "too large for RK4"),
    ],
)
def test_bad_input_is_one_line(capsys, argv, message):
    status, out, err = _run(capsys, *argv)
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("brakevib: error:")
    assert message in err


def test_the_hopf_normal_form_runs_in_the_run_commands(capsys):
    """The supercritical normal form at mu = 0.25, omega = 2: the cycle r = sqrt(mu) = 0.5 of
    period 2 pi / omega = pi, exponents 0 and -2 mu on it (Kuznetsov Sec. 3.4)."""
    hopf = ("--system", "hopf", "--set", "mu=0.25", "--set", "omega=2")
    status, out, err = _run(capsys, "simulate", *hopf, "--duration", "100", "--json")
    assert status == 0, err
    data = _strict(out)
    assert data["period"] == pytest.approx(math.pi, rel=1e-6) and "period_s" not in data  # dimensionless time
    assert data["cycle_amplitude"] == pytest.approx(0.5, rel=1e-6)
    status, out, err = _run(capsys, "lyapunov", *hopf, "--spectrum", "2", "--duration", "100", "--transient", "50",
                            "--method", "tangent", "--json")  # fmt: skip
    assert status == 0, err
    data = _strict(out)
    assert data["units"] == ""
    np.testing.assert_allclose(data["exponents"], [0.0, -0.5], atol=1e-3)
    status, out, err = _run(capsys, "bifurcation", "--system", "hopf", "--vary", "mu=-0.5,0.5", "--duration", "50",
                            "--transient", "20", "--json")  # fmt: skip
    assert status == 0, err
    data = _strict(out)
    assert data["regime"] == ["steady", "periodic"] and data["period"][1] == pytest.approx(2 * math.pi, rel=1e-6)
