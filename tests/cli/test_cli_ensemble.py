"""``brakevib ensemble`` on a system of the user's own: a Duffing oscillator in a file
outside the package (``--system FILE.py:NAME``), run on the generic ensemble kernel into a
Zarr store and resumed, its numbers checked against the closed forms of the damped linear
oscillator x'' + delta x' + alpha x = 0 (beta = 0): the largest Lyapunov exponent is the
real part of the eigenvalues, -delta/2, and successive maxima shrink by the factor
exp(-delta/2 * T_d), T_d = 2 pi / sqrt(alpha - delta^2/4)."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

BRAKEVIB = Path(sys.executable).with_name("brakevib")
PLUGIN = Path(__file__).parents[1] / "plugins" / "duffing.py"

DELTAS = (0.1, 0.2)
ALPHA = 1.0


def brakevib(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(BRAKEVIB), *args], cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def plugin(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("plugin") / "duffing.py"
    shutil.copy(PLUGIN, path)
    return path


def sweep_args(plugin: Path, store: Path) -> list[str]:
    return ["ensemble", "--system", f"{plugin}:DUFFING", "--vary", "damping=" + ",".join(map(str, DELTAS)),
            "--set", "beta=0", "--duration", "410", "--transient", "10", "--lyapunov-every", "10", "--samples", "200",
            "--chunk-size", "1", "--workers", "0", "-o", str(store), "--json"]  # fmt: skip


def test_a_plugin_system_sweeps_resumes_and_meets_the_closed_forms(plugin, tmp_path, capsys):
    store = tmp_path / "duffing.zarr"
    first = brakevib(tmp_path, *sweep_args(plugin, store))
    assert first.returncode == 0, first.stderr
    out = json.loads(first.stdout)
    assert out["dims"] == {"delta": 2} and out["computed"] == 2 and out["diverged"] == 0
    assert out["time_unit"] == "s" and out["rate_unit"] == "1/s" and "max_x_amplitude_m" in out
    with xr.open_zarr(store, consolidated=False) as ds:
        whole = {k: ds[k].values.copy() for k in ("samples", "sample_times", "largest_lyapunov", "final_state")}

    # an interrupted sweep: chunk 1's samples lost; --resume computes that chunk only
    for f in [f for f in (store / "samples" / "c" / "1").rglob("*") if f.is_file()]:
        f.unlink()
    from brakevib.cli.main import main

    capsys.readouterr()
    assert main([*sweep_args(plugin, store), "--resume"]) == 0  # in this process this time
    again = capsys.readouterr()
    assert "recomputing chunk 1" in again.err and json.loads(again.out)["computed"] == 1

    from brakevib.ensemble.store import SweepStore
    from brakevib.sweep.ensemble import open_sweep

    ds = open_sweep(store)
    for k, v in whole.items():
        np.testing.assert_array_equal(ds[k].values.reshape(v.shape), v)
    assert ds["largest_lyapunov"].attrs["units"] == "1/s" and ds["sample_times"].attrs["units"] == "s"
    assert ds["delta"].attrs["units"] == "1/s" and ds.attrs["system"] == f"{plugin}:DUFFING"
    attrs = SweepStore.open(store).attrs
    assert (attrs["time_unit"], attrs["rate_unit"], attrs["state_units"]) == ("s", "1/s", ["m", "m/s"])
    for i, delta in enumerate(DELTAS):
        # the largest exponent: the real part of the eigenvalues -delta/2 +- i sqrt(alpha - delta^2/4)
        assert float(ds["largest_lyapunov"][i]) == pytest.approx(-delta / 2, rel=5e-3)
        # the maxima: one damped period apart, shrinking by exp(-delta/2 T_d)
        count = int(ds["sample_count"][i])
        x, t = ds["samples"][i].values[:count], ds["sample_times"][i].values[:count]
        period = 2 * math.pi / math.sqrt(ALPHA - delta**2 / 4)
        assert count >= 40
        np.testing.assert_allclose(np.diff(t), period, rtol=1e-5)
        np.testing.assert_allclose(np.diff(np.log(x)), -delta / 2 * period, rtol=1e-5)


def test_a_plugin_without_the_brakes_options_refuses_them_in_one_line(plugin, capsys):
    from brakevib.cli.main import main

    for option, value, message in (("--pressure", "3", "duffing has no quantity pressure"),
                                   ("--friction-law", "cubic", "duffing has no friction law"),
                                   ("--record", "poincare", "duffing has no state dx")):  # fmt: skip
        status = main(["ensemble", "--system", f"{plugin}:DUFFING", "--vary", "delta=0.1", "--workers", "0", option,
                       value])  # fmt: skip
        out, err = capsys.readouterr()
        assert status == 2 and out == "", err
        assert err.count("\n") == 1 and err.startswith("brakevib: error: ") and message in err, err


@pytest.mark.parametrize("times, message", [
    (["--dt", "0"], "--dt 0: must be a positive step"),
    (["--dt", "nan"], "--dt nan s: must be a finite time, not negative"),
    (["-t", "inf"], "--duration inf s: must be a finite time, not negative"),
    (["--transient", "-1"], "--transient -1.0 s: must be a finite time, not negative"),
    (["-t", "0.01", "--transient", "0.01"], "duration 0.01 s must exceed the transient 0.01 s by a step or more"),
])  # fmt: skip
def test_bad_times_are_one_line_naming_the_option(times, message, in_process):
    run = in_process("ensemble", "--vary", "pressure=4000,5000", "-t", "0.01", *times)
    assert run.returncode == 2 and run.stderr == f"brakevib: error: {message}\n", run.stderr
