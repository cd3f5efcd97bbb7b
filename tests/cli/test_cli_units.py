"""Every system reports the same units in every run command's JSON and NetCDF: times in its
time unit (the belt's "s", lorenz's "" dimensionless), rates per that unit."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest

from brakevib.cli.main import main


def brakevib(cwd: Path, *args: str) -> dict:
    """``brakevib ARGS --json`` in ``cwd``, in this process (the command's entry point)."""
    out = io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out):
        assert main([*args, "--json"]) == 0, args
    return json.loads(out.getvalue())


@pytest.mark.parametrize("system, time, rate, vary", [("belt", "s", "1/s", "c=0.1,0.2"),
                                                      ("lorenz", "", "", "rho=20,28")])  # fmt: skip
def test_times_and_rates_in_the_systems_units(system, time, rate, vary, tmp_path):
    import xarray as xr

    short = ("--duration", "5", "--transient", "1")
    run = brakevib(tmp_path, "simulate", "--system", system, "--duration", "5", "-o", "run.nc")
    lyap = brakevib(tmp_path, "lyapunov", "--system", system, *short, "-o", "lyap.nc")
    bif = brakevib(tmp_path, "bifurcation", "--system", system, "--vary", vary, "--lyapunov", *short, "--workers",
                   "1", "-o", "bif.nc")  # fmt: skip
    assert ("period_s" in run) == (time == "s") and ("period" in run) == (time == "")
    assert lyap["units"] == rate
    with xr.open_dataset(tmp_path / "run.nc") as ds:
        assert ds["time"].attrs["units"] == time
    with xr.open_dataset(tmp_path / "lyap.nc") as ds:
        assert ds["exponents_tangent"].attrs["units"] == rate and ds["history_time"].attrs["units"] == time
    with xr.open_dataset(tmp_path / "bif.nc") as ds:
        assert ds["sample_time"].attrs["units"] == time and ds["period"].attrs["units"] == time
        assert ds["largest_lyapunov"].attrs["units"] == rate
    assert bif["units"] == ("N*s/m" if system == "belt" else "")


def test_a_unit_in_brackets_stays_on_screen(in_process):
    """The terminal tables print text as written: ``[km/h]`` (lowercase, so a rich markup tag
    if markup were on) is in the header, and a red verdict keeps its words."""
    boundary = in_process("stability", "--vary", "pressure=1kN:30kN:4", "--vary", "speed=0:100:3")
    assert boundary.returncode == 0 and "speed [km/h]" in boundary.stdout, boundary.stdout
    uq = in_process("uq", "--distribution", "mu_s=normal(0.57, 0.02)", "--map", "pressure=1000:30000:4", "--map",
                    "speed=0:100:3", "--samples", "16")  # fmt: skip
    assert uq.returncode == 0 and "speed [km/h]" in uq.stdout and "pressure [N]" in uq.stdout, uq.stdout
    point = in_process("stability", "--pressure", "14000", "--speed", "40")
    assert point.returncode == 0 and "steady sliding is unstable (1 mode(s))" in " ".join(point.stdout.split())
