"""``brakevib periodic-orbit`` and ``brakevib continuation`` (issue 9) as a user runs them:
the promised JSON fields, the NetCDF file with units, the figure, one-line errors."""

import json
import math

import pytest
import xarray as xr

from brakevib.cli.main import main
from brakevib.stability import BrakeProblem, critical_value


def run_json(capsys, *args):
    assert main([*args, "--json"]) == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def test_periodic_orbit_of_the_normal_form(capsys):
    out = run_json(capsys, "periodic-orbit", "--system", "hopf", "--set", "mu=0.25", "--set", "omega=2")
    assert {"period_s", "amplitude", "multipliers", "stable"} <= set(out)
    assert out["period_s"] == pytest.approx(math.pi, rel=1e-9)
    assert out["amplitude"] == pytest.approx(0.5, rel=1e-8)
    assert out["stable"] is True
    assert [m[0] for m in out["multipliers"]] == pytest.approx([1.0, math.exp(-0.5 * math.pi)], rel=1e-7)


def test_periodic_orbit_of_the_stick_slip_benchmark_from_a_simulation(capsys):
    out = run_json(capsys, "periodic-orbit", "--system", "belt", "--friction-law", "decaying", "--friction-model",
                   "event", "--speed", "0.2", "--set", "c=0", "--set", "mu_s=1", "--set", "delta=3")
    assert out["period_s"] == pytest.approx(12.0010312948, rel=1e-9)
    assert out["amplitude"] == pytest.approx(0.844688683, rel=1e-8)
    assert out["transitions_per_period"] == 2 and out["stable"] is True


def test_periodic_orbit_human_output(capsys):
    assert main(["periodic-orbit", "--pressure", "12600", "--speed", "30", "--guess", "mode"]) == 0
    text = capsys.readouterr().out
    assert "period 0.0036264" in text and "Floquet multipliers" in text and "stable" in text


def test_continuation_writes_branch_netcdf_and_figure(capsys, tmp_path):
    nc, png = tmp_path / "branch.nc", tmp_path / "branch.png"
    out = run_json(capsys, "continuation", "--system", "hopf", "--set", "a=1", "--set", "b=-1", "--from-hopf",
                   "--vary", "mu", "--max-points", "25", "--samples", "3", "-o", str(nc), "--plot", str(png))
    point = out["branch"][0]
    assert {"value", "period_s", "amplitude", "stable", "multipliers"} <= set(point)
    kinds = {s["type"]: s["value"] for s in out["special_points"]}
    assert kinds["hopf"] == 0.0 and kinds["fold"] == pytest.approx(-0.25, abs=1e-8)
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        assert ds.sizes["point"] == len(out["branch"])
        assert ds["amplitude"].attrs["long_name"].startswith("amplitude")
        assert "units" in ds["period"].attrs and "units" in ds["steady_max_real"].attrs
        assert set(ds["special_type"].values) == {"hopf", "fold"}
    assert png.stat().st_size > 10_000


def test_continuation_of_the_brake_in_pressure(capsys):
    out = run_json(capsys, "continuation", "--from-hopf", "--vary", "pressure", "--speed", "30", "--max-points", "5",
                   "--samples", "0")
    onset = critical_value(BrakeProblem(), "pressure", 1000, 100000, fixed={"speed": 30})  # the library's own
    assert out["hopf"]["critical_value"] == pytest.approx(onset.critical_value, rel=1e-9)
    assert out["nature"] == "supercritical" and out["unit"] == "N"
    assert all(pt["value"] > out["hopf"]["critical_value"] for pt in out["branch"])
    assert all(pt["stable"] for pt in out["branch"][1:])
    assert out["branch"][-1]["period_s"] == pytest.approx(1 / 275.749, rel=1e-4)


@pytest.mark.parametrize("args, culprit", [
    (["periodic-orbit", "--system", "nope"], "unknown system 'nope'"),
    (["continuation", "--system", "hopf", "--from-hopf", "--vary", "mu", "--range", "0.1:1"], "no Hopf point"),
    (["periodic-orbit", "--system", "hopf", "--set", "mu=-0.5", "--guess", "mode"], "shooting"),
])  # fmt: skip
def test_bad_input_is_one_line_with_exit_2(capsys, args, culprit):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("brakevib: error:") and culprit in err


def test_continuation_of_the_brake_in_speed(capsys):
    out = run_json(capsys, "continuation", "--from-hopf", "--vary", "speed", "--pressure", "20000", "--max-points",
                   "3", "--samples", "0")
    assert out["unit"] == "km/h" and out["parameter"] == "speed"
    # measured: the Hopf point at 59.79 km/h for p = 20 kN, the disc's mode
    assert out["hopf"]["critical_value"] == pytest.approx(59.79, abs=0.01)
    assert out["hopf"]["frequency_hz"] == pytest.approx(275.75, abs=0.05)
    assert len(out["branch"]) == 3


def test_continuation_through_grazing_onto_the_stick_slip_branch(capsys, tmp_path):
    """The belt with the decaying law (subcritical): smooth points, then the stick-slip
    branch from the grazing cycle; the grazing point and the non-smooth fold there."""
    png = tmp_path / "through.png"
    args = ["continuation", "--system", "belt", "--friction-law", "decaying", "--set", "c=0.05", "--set", "mu_s=1",
            "--set", "delta=3", "--speed", "1", "--from-hopf", "--vary", "belt_speed", "--range", "0.5:10",
            "--samples", "0", "--max-points", "90"]  # fmt: skip
    out = run_json(capsys, *args, "--plot", str(png))
    kinds = [pt["kind"] for pt in out["branch"]]
    assert kinds[0] == "smooth" and kinds[-1] == "stick-slip" and len(kinds) == 90
    special = {s["type"]: s for s in out["special_points"]}
    assert set(special) == {"hopf", "grazing", "fold"}
    assert special["fold"]["value"] == special["grazing"]["value"] == pytest.approx(4.9968, abs=1e-3)
    assert "non-smooth, at grazing" in special["fold"]["note"]
    assert all(pt["stable"] for pt in out["branch"] if pt["kind"] == "stick-slip")
    assert not any(pt["stable"] for pt in out["branch"] if pt["kind"] == "smooth")
    assert png.stat().st_size > 10_000


def test_periodic_orbit_near_the_hopf_point_follows_the_normal_form(capsys):
    """12600 and 12700 N at 30 km/h, just past the Hopf point: the default finds the
    cycle from the Hopf mode (said in one line on stderr); its amplitude grows as
    sqrt(p - p_H) (p_H from the stability analysis), and it is the cycle that an explicit
    mode guess finds."""
    onset = critical_value(BrakeProblem(), "pressure", 1000, 100000, fixed={"speed": 30}).critical_value
    found = {}
    for pressure in ("12600", "12700"):
        assert main(["periodic-orbit", "--pressure", pressure, "--speed", "30", "--json"]) == 0
        captured = capsys.readouterr()
        found[pressure] = out = json.loads(captured.out)
        assert captured.err.count("\n") == 1 and "Hopf" in captured.err and "--guess mode" in captured.err
        assert out["guess"] == "mode" and out["stable"] is True
    ratio = found["12700"]["amplitude"] / found["12600"]["amplitude"]
    assert ratio == pytest.approx(math.sqrt((12700 - onset) / (12600 - onset)), rel=0.01)  # measured -0.4 %
    explicit = run_json(capsys, "periodic-orbit", "--pressure", "12700", "--speed", "30", "--guess", "mode",
                        "--amplitude", "3e-3")  # fmt: skip
    assert explicit["period_s"] == pytest.approx(found["12700"]["period_s"], rel=1e-9)
    assert explicit["amplitude"] == pytest.approx(found["12700"]["amplitude"], rel=1e-7)


@pytest.mark.parametrize("args, option", [
    (["--pressure", "12600", "--speed", "30", "--guess", "simulation"], "--guess mode --amplitude"),
    (["--pressure", "16000", "--speed", "30", "--friction-model", "sgn"], "--friction-model event"),
])  # fmt: skip
def test_a_failing_periodic_orbit_names_the_option_that_finds_it(capsys, args, option):
    assert main(["periodic-orbit", *args, "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("brakevib: error:") and f"try {option}" in err
    suggested = err.split("try ")[-1].split(" (")[0].split()
    out = run_json(capsys, "periodic-orbit", *args[:4], *suggested)
    assert out["period_s"] == pytest.approx(1 / 275.75, rel=1e-3)  # the disc mode's cycle
