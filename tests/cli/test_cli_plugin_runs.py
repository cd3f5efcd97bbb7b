"""simulate, lyapunov and bifurcation run a user's own system, a damped Duffing oscillator
written to a file outside the package and named ``--system FILE.py:NAME``, with no edit of
the package; each result is checked against the closed form of its linearisation at the
origin (a stable focus: x(t) of the damped linear oscillator, Lyapunov exponents both equal
to the real part -delta/2 of its eigenvalues), and the units it reports are its own."""

from __future__ import annotations

import contextlib
import io
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from brakevib.cli.main import main


PLUGIN = Path(__file__).parents[1] / "plugins" / "duffing.py"


@pytest.fixture(scope="module")
def duffing(tmp_path_factory) -> str:
    """tests/plugins/duffing.py copied outside the package: ``FILE.py:DUFFING``."""
    path = tmp_path_factory.mktemp("plugin") / "duffing.py"
    shutil.copy(PLUGIN, path)
    return f"{path}:DUFFING"


def brakevib(cwd: Path, *args: str) -> dict:
    """``brakevib ARGS --json`` in ``cwd``, in this process (the command's entry point)."""
    out = io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out):
        assert main([*args, "--json"]) == 0, args
    return json.loads(out.getvalue())


def damped(t: np.ndarray, x0: float, delta: float, alpha: float) -> np.ndarray:
    """x(t) of x'' + delta x' + alpha x = 0 from x0 at rest."""
    sigma, omega = delta / 2, math.sqrt(alpha - delta**2 / 4)
    return x0 * np.exp(-sigma * t) * (np.cos(omega * t) + sigma / omega * np.sin(omega * t))


def test_simulate_follows_the_damped_oscillator(duffing, tmp_path):
    import xarray as xr

    # amplitude 1e-3 m: the cubic term shifts the frequency by 3/8 beta x0^2 / alpha ~ 4e-7
    out = brakevib(tmp_path, "simulate", "--system", duffing, "--set", "damping=0.3 1/s", "--set", "alpha=2",
                   "--duration", "20", "--initial", "1e-3,0", "--sample-rate", "10", "-o", "run.nc")  # fmt: skip
    with xr.open_dataset(tmp_path / "run.nc") as ds:
        t, x = ds["time"].values, ds["x"].values
        assert ds["time"].attrs["units"] == "s" and ds["x"].attrs["units"] == "m"
        assert ds.attrs["delta"] == 0.3 and ds.attrs["delta_unit"] == "1/s"
    assert t[-1] == pytest.approx(20.0) and t.size == 201
    np.testing.assert_allclose(x, damped(t, 1e-3, 0.3, 2.0), rtol=0, atol=1e-9)  # measured 3.8e-10
    assert out["system"] == "duffing" and out["final_state"]["x"] == pytest.approx(damped(np.array([20.0]), 1e-3, 0.3,
                                                                                          2.0)[0], abs=1e-9)
    assert out["equilibrium"] == {"x": 0.0, "v": 0.0}
    assert out["dominant_frequency_hz"]["x"] == pytest.approx(math.sqrt(2.0 - 0.3**2 / 4) / (2 * math.pi), abs=0.05)
    assert "stick_fraction" not in out  # no contacts


def test_lyapunov_exponents_are_the_real_parts_of_the_eigenvalues(duffing, tmp_path):
    out = brakevib(tmp_path, "lyapunov", "--system", duffing, "--set", "delta=0.4", "--spectrum", "2",
                   "--duration", "200", "--transient", "10", "--initial", "1e-3,0")  # fmt: skip
    # eigenvalues at the origin -delta/2 +- i sqrt(alpha - delta^2/4): both exponents -0.2 1/s
    assert out["units"] == "1/s"
    np.testing.assert_allclose(out["exponents"], [-0.2, -0.2], atol=0.005)  # measured 5e-4, uncertainty 2e-3
    assert all(abs(lam + 0.2) <= 3 * err + 1e-3 for lam, err in zip(out["exponents"], out["uncertainty"]))
    assert out["two_trajectory"]["largest"] == pytest.approx(-0.2, abs=0.005)
    assert out["steady_sliding_max_real_eigenvalue"] == pytest.approx(-0.2, rel=1e-12)
    assert out["sum_of_computed_exponents"] == pytest.approx(-0.4, abs=1e-6)  # the trace -delta


def test_bifurcation_over_the_damping_is_steady_with_exponent_minus_half_delta(duffing, tmp_path):
    import xarray as xr

    out = brakevib(tmp_path, "bifurcation", "--system", duffing, "--vary", "damping=0.2:0.6:3", "--lyapunov",
                   "--duration", "100", "--transient", "10", "--initial", "1e-3,0", "--workers", "1", "-o", "bif.nc")  # fmt: skip
    assert out["system"] == "duffing" and out["values"] == [0.2, 0.4, 0.6] and out["units"] == "1/s"
    assert out["regime"] == ["steady"] * 3
    np.testing.assert_allclose(out["largest_lyapunov"], [-0.1, -0.2, -0.3], atol=0.005)  # measured <= 2.5e-3
    with xr.open_dataset(tmp_path / "bif.nc") as ds:
        assert ds["largest_lyapunov"].attrs["units"] == "1/s" and ds["sample_time"].attrs["units"] == "s"


def test_options_the_system_lacks_are_one_line_errors(duffing, capsys):
    from brakevib.cli.main import main

    for args, message in ((("--pressure", "10"), "--pressure: duffing has no pressure"),
                          (("--speed", "1"), "--speed: duffing has no sliding speed"),
                          (("--preset", "table1"), "--preset: duffing has none"),
                          (("--friction-model", "tanh"), "--friction-model: duffing has no friction law"),
                          (("--deceleration", "1"), "duffing has none"),
                          (("--set", "k=1"), "unknown parameter 'k'")):  # fmt: skip
        capsys.readouterr()
        status = main(["simulate", "--system", duffing, *args])
        out = capsys.readouterr()
        assert status == 2 and out.out == ""
        assert out.err.count("\n") == 1 and out.err.startswith("brakevib: error:"), out.err
        assert message in out.err
