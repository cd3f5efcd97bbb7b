"""The ``brakevib`` command as a user runs it: real files, through its entry point in this
process (conftest.run_in_process: the same code from main() on, without an interpreter's
start-up each), one run and one bad input as a real process of the installed script."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

BRAKEVIB = str(Path(sys.executable).with_name("brakevib"))
KEYS = ("x1", "y1", "x2", "y2", "x3", "y3")


def brakevib(*args, cwd=None):
    return subprocess.run([BRAKEVIB, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_simulate_json_has_the_promised_fields(in_process):
    r = in_process("simulate", "--pressure", "4000", "--speed", "40", "--duration", "0.3", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("final_state", "equilibrium", "dominant_frequency_hz", "amplitude"):
        assert set(out[key]) == set(KEYS), key
    assert "settling_time_s" in out and set(out["stick_fraction"]) == {"pad1", "pad3"}
    # the analytic equilibrium of MODEL.md at p = 4000 N, v = 40 km/h
    v = 40 / 3.6
    mu0 = 0.57 - 0.0132 * v + 0.22 / (2 * 25**3) * v**3
    assert out["equilibrium"]["x1"] == pytest.approx(mu0 * 4000 / 2.5e7, rel=1e-9)
    assert out["equilibrium"]["y1"] == pytest.approx(4000 / 3.9e7, rel=1e-12)


def test_units_on_the_command_line(in_process):
    a = json.loads(in_process("simulate", "--pressure", "4 kN", "--speed", "40 km/h", "-t", "0.05", "--json").stdout)
    b = json.loads(in_process("simulate", "--pressure", "4000", "--speed", "11.1111111111111", "--speed", "40",
                              "-t", "0.05", "--json").stdout)  # fmt: skip
    assert a["final_state"] == b["final_state"]


def test_set_changes_the_model(in_process):
    r = in_process("simulate", "--set", "k2x=1e7", "--set", "k2y=1e7", "-t", "1", "--json")
    out = json.loads(r.stdout)
    assert out["dominant_frequency_hz"]["x2"] == pytest.approx(math.sqrt(1e7 / 8.33) / (2 * math.pi), abs=1.0)


def test_outputs_netcdf_and_figure(tmp_path):
    r = brakevib("simulate", "-t", "0.1", "-o", str(tmp_path / "run.nc"), "--plot", str(tmp_path / "run.png"))
    assert r.returncode == 0, r.stderr
    ds = xr.open_dataset(tmp_path / "run.nc", engine="h5netcdf")
    assert set(KEYS) | {"d" + k for k in KEYS} <= set(ds.data_vars)
    assert ds.time.attrs["units"] == "s" and ds.x1.attrs["units"] == "m" and ds.dx1.attrs["units"] == "m/s"
    for key in ("k2x", "friction_law", "formulation", "dt", "brakevib_version", "pressure", "speed"):
        assert key in ds.attrs, key
    assert (tmp_path / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_config_file(tmp_path, in_process):
    cfg = tmp_path / "run.toml"
    cfg.write_text('pressure = "6 kN"\nspeed = 60\nduration = 0.05\n[parameters]\nk2x = 1e7\n')
    a = json.loads(in_process("simulate", "--config", str(cfg), "--json").stdout)
    b = json.loads(in_process("simulate", "-p", "6000", "-v", "60", "-t", "0.05", "--set", "k2x=1e7", "--json").stdout)
    assert a == b


@pytest.mark.parametrize(
    "args, culprit",
    [
        (["--pressure", "-5"], "pressure"),
        (["--pressure", "4 kg"], "pressure"),
        (["--speed", "fast"], "speed"),
        (["--set", "m1=0"], "m1"),
        (["--set", "c1=-2"], "c1"),
        (["--set", "mu_m=0.9"], "mu_m"),
        (["--set", "k1=nan"], "k1"),
        (["--set", "zeta=1"], "zeta"),
        (["--set", "k1"], "k1"),
        (["--config", "/nonexistent/run.toml"], "run.toml"),
        (["--dt", "1e-3"], "dt"),
        (["--friction-law", "viscous"], "viscous"),
        (["--friction-model", "smooth"], "smooth"),
        (["--preset", "table7"], "table7"),
        (["--duration", "0"], "duration"),
        (["--perturb", "dz9=1"], "dz9"),
        (["--no-such-option"], "no-such-option"),
    ],
)
def test_bad_input_gives_one_line_naming_the_culprit(args, culprit, in_process):
    # the first case through the installed script, a real process; the others through its
    # entry point in this process (the same code from main() on, without a start-up each)
    r = (brakevib if args == ["--pressure", "-5"] else in_process)("simulate", "-t", "0.01", *args)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert culprit in lines[0] and "Traceback" not in r.stderr
    assert r.stdout == ""


@pytest.mark.parametrize("content, culprit", [("pressure = [", "TOML"), ("colour = 3", "colour"),
                                              ("[parameters]\nk9 = 1", "k9")])  # fmt: skip
def test_malformed_config(tmp_path, content, culprit, in_process):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(content)
    r = in_process("simulate", "--config", str(cfg))
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1 and culprit in r.stderr


def test_unwritable_output_is_one_line(tmp_path, in_process):
    blocker = tmp_path / "file"
    blocker.write_text("")
    r = in_process("simulate", "-t", "0.01", "-o", str(blocker / "run.nc"))
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1 and "run.nc" in r.stderr
