"""``brakevib uq``: the probability of instability through the command, checked against
the closed form of the mode-coupling oscillator (mu uniform: the measure of mu above the
flutter value), the map against the point, the critical value of the nominal parameters
against ``brakevib stability --critical``, the NetCDF and figure it writes; bad input is
one line and exit status 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

HOFFMANN = ("--model", "examples/hoffmann-2dof.toml")
FLUTTER_MU = 0.5810453109124398
"""The flutter friction coefficient of examples/hoffmann-2dof.toml (its closed form, tests/model)."""
BRAKE_POINT = ("--distribution", "mu_s=normal(0.57, 0.02)", "--distribution", "k12=uniform(3.5e7, 4.3e7)",
               "--pressure", "14000", "--speed", "40")  # fmt: skip


def _json(in_process, *args, cwd=None):
    r = in_process("uq", *args, "--json", cwd=cwd)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize("args, culprit", [
    (("--distribution", "mu_s=gauss(0.57, 0.02)"), "gauss"),
    (("--distribution", "mu_q=normal(0.57, 0.02)"), "mu_q"),
    (("--distribution", "mu_s=normal(0.57)"), "normal takes 2 arguments"),
    ((), "no uncertain parameter"),
    (BRAKE_POINT[:2] + ("--map", "pressure=1000:30000:5"), "--map: give two"),
    (BRAKE_POINT[:2] + ("--map", "pressure=1000:30000", "--map", "speed=0:100:3"), "--map 'pressure=1000:30000'"),
    (BRAKE_POINT[:2] + ("--map", "pressure=1000:30000:4", "--map", "speed=0:100:3", "--critical", "pressure"),
     "--critical and --map"),
    (BRAKE_POINT[:2] + ("--range", "1000:2000"), "--range needs --critical"),
    (BRAKE_POINT[:2] + ("--samples", "1"), "--samples 1"),
    (BRAKE_POINT[:2] + ("--level", "95"), "--level 95"),
    (BRAKE_POINT[:2] + ("-o", "uq.txt"), "uq.txt"),
    (BRAKE_POINT[:2] + ("--plot", "uq.pdf"), "uq.pdf"),
    (BRAKE_POINT[:2] + ("--method", "halton"), "halton"),
    (BRAKE_POINT[:2] + ("--map", "pressure=1000:30000:4", "--map", "mu_s=0.5:0.6:3"), "mu_s"),
    (BRAKE_POINT[:2] + ("--critical", "mu_s"), "mu_s"),
    (BRAKE_POINT[:2] + ("--sensitivity", "sobol", "--samples", "1000"), "power of two"),
    (BRAKE_POINT[:2] + ("--correlation", "mu_s,k12=0.5"), "k12 has no distribution"),
    (BRAKE_POINT[:2] + ("--duration", "0.1"), "--duration needs --surrogate"),
    (BRAKE_POINT[:2] + ("--surrogate", "amplitude", "--friction-model", "event"), "fixed-step RK4"),
    (BRAKE_POINT[:2] + ("--surrogate", "amplitude", "--map", "pressure=1000:30000:4", "--map", "speed=0:100:3"),
     "--surrogate and --map"),
    (BRAKE_POINT[:2] + ("--set", "mu_s=0.6"), "mu_s is given a value (--set, --pressure, --speed or the config's "
                                               "[parameters]) and a distribution: give one"),
    (("--distribution", "pad_stiffness=uniform(35MN/m, 43MN/m)", "--set", "k1=4e7"),
     "k1 is given a value (--set, --pressure, --speed or the config's [parameters]) and pad_stiffness a distribution"),
    (("--distribution", "pressure=uniform(10000, 15000)", "--pressure", "14000"), "pressure is given a value"),
])  # fmt: skip
def test_bad_input_is_one_line_naming_the_culprit(in_process, tmp_path, args, culprit):
    r = in_process("uq", *args, cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("brakevib: error: ") and culprit in r.stderr, r.stderr


def test_a_bad_uncertain_table_in_a_config_names_its_key(in_process, tmp_path):
    (tmp_path / "uq.toml").write_text('pressure = 14000\n[uncertain]\nmu_s = "normal(0.57, -0.02)"\n')
    r = in_process("uq", "--config", "uq.toml", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "[uncertain] mu_s" in r.stderr, r.stderr


@pytest.fixture(scope="module")
def repo():
    from pathlib import Path

    return Path(__file__).resolve().parents[2]


def test_mode_coupling_probability_is_the_measure_of_mu_above_flutter(in_process, repo, tmp_path):
    """mu_m ~ uniform(0.4, 0.8) from a config's [uncertain] table: P = (0.8 - mu_c) / 0.4
    inside the interval, the unstable modes at the merged frequency sqrt((k11 + k22 + k3)
    / 2m) / 2 pi = 159.2 Hz."""
    (tmp_path / "uq.toml").write_text('[uncertain]\nmu_m = "uniform(0.4, 0.8)"\n')
    out = _json(in_process, "--model", str(repo / HOFFMANN[1]), "--config", "uq.toml", "--samples", "1024",
                "--method", "random", "--seed", "3", cwd=tmp_path)  # fmt: skip
    exact = (0.8 - FLUTTER_MU) / 0.4
    assert out["samples"] == 1024 and out["method"] == "random" and out["seed"] == 3
    assert out["ci"][0] < exact < out["ci"][1] and out["ci"][1] - out["ci"][0] < 0.07
    assert out["unstable_samples"] == round(out["probability_unstable"] * 1024)
    assert [d["describe"] for d in out["distributions"]] == ["mu_m ~ uniform(0.4, 0.8)"]
    frequency = np.sqrt((1125000.0 + 375000.0 + 5e5) / 2) / (2 * np.pi)
    assert out["unstable_modes"]["count"] == out["unstable_samples"]  # one growing pair a sample
    assert abs(out["unstable_modes"]["frequency"]["median"] - frequency) < 0.02 * frequency


def test_map_of_the_mode_coupling_oscillator_is_the_point_everywhere(in_process, repo, tmp_path):
    """Its Jacobian depends on neither the preload nor the belt speed: with the same
    samples at every point, the map's probability is the point's at each of them."""
    import xarray as xr

    model = ("--model", str(repo / HOFFMANN[1]), "--distribution", "mu_m=uniform(0.4, 0.8)", "--samples", "256")
    point = _json(in_process, *model)
    out = _json(in_process, *model, "--map", "pressure=500:2000:4", "--map", "speed=0.5:2:3", "-o", "uq.nc",
                "--plot", "uq.png", cwd=tmp_path)  # fmt: skip
    assert out["shape"] == [3, 4] and np.all(np.array(out["probability"]) == point["probability_unstable"])
    ds = xr.load_dataset(tmp_path / "uq.nc", engine="h5netcdf")
    assert ds["probability"].dims == ("speed", "pressure") and ds["pressure"].attrs["units"] == "N"
    assert np.all(ds["ci_low"].values == point["ci"][0]) and np.all(ds["ci_high"].values == point["ci"][1])
    assert ds.attrs["samples"] == 256 and ds.attrs["method"] == "sobol"
    assert (tmp_path / "uq.png").read_bytes()[:4] == b"\x89PNG"


def test_nominal_critical_pressure_is_the_stability_commands(in_process, tmp_path):
    import xarray as xr

    args = ("--speed", "40", "--critical", "pressure", "--range", "5000:30000")
    out = _json(in_process, *BRAKE_POINT[:4], *args, "--samples", "64", "-o", "uq.nc", cwd=tmp_path)
    single = json.loads(in_process("stability", *args, "--json").stdout)
    critical = out["critical"]
    assert critical["nominal"] == pytest.approx(single["critical_value"], rel=1e-9)
    assert critical["found"] == 64 and critical["quantity"] == "pressure" and critical["unit"] == "N"
    ds = xr.load_dataset(tmp_path / "uq.nc", engine="h5netcdf")
    assert ds["critical_value"].attrs["units"] == "N" and ds.sizes["sample"] == 64
    assert np.mean(ds["critical_value"].values) == pytest.approx(critical["mean"], rel=1e-12)
    # the samples' spread straddles the nominal value: mu_s and k12 move the boundary both ways
    assert ds["critical_value"].min() < critical["nominal"] < ds["critical_value"].max()


@pytest.mark.parametrize("extra, output", [
    ((), "max_real"),
    (("--map", "pressure=6000:16000:3", "--map", "speed=20:60:2"), "unstable_fraction"),
])  # fmt: skip
def test_sobol_indices_of_a_function_of_mu_s_alone(in_process, tmp_path, extra, output):
    """Below the 2160 Hz pair's onset the least stable mode is the disc's tangential one,
    which the normal contact stiffness k12 does not enter (its growth rate at the ends of
    k12's range agrees to rounding): every output is a function of mu_s alone, so S1 = ST = 1 for mu_s
    (within the bootstrap interval) and 0 for k12."""
    from brakevib.stability import BrakeProblem

    problem = BrakeProblem()
    ends = [problem.max_real({"pressure": 14000, "speed": 40, "k12": k})[0] for k in (3.5e7, 4.3e7)]
    assert ends[0] == pytest.approx(ends[1], rel=1e-11)
    out = _json(in_process, *BRAKE_POINT, "--samples", "256", "--sensitivity", "sobol", *extra, "-o", "uq.nc",
                cwd=tmp_path)["sensitivity"]  # fmt: skip
    assert out["output"] == output and out["model_runs"] == 256 * 4
    mu_s, k12 = out["indices"]["mu_s"], out["indices"]["k12"]
    assert abs(k12["S1"]) < 1e-9 and abs(k12["ST"]) < 1e-9
    for index in ("S1", "ST"):
        assert abs(mu_s[index] - 1) < max(2 * mu_s[f"{index}_conf"], 0.02), mu_s
    import xarray as xr

    ds = xr.load_dataset(tmp_path / "uq.nc", engine="h5netcdf")
    assert list(ds["parameter"].values) == ["mu_s", "k12"] and ds["ST"].values[0] == mu_s["ST"]
    if extra:  # the indicator's indices at every point where the samples disagree: k12 has no part anywhere
        k12_map = ds["map_ST"].sel(parameter="k12").values
        assert ds["map_ST"].dims == ("parameter", "speed", "pressure") and np.isfinite(k12_map).sum() >= 2
        assert np.nanmax(np.abs(k12_map)) < 1e-9


def test_morris_ranks_mu_s_first_and_gives_k12_no_effect(in_process):
    out = _json(in_process, *BRAKE_POINT, "--samples", "16", "--sensitivity", "morris")["sensitivity"]
    assert out["model_runs"] == 16 * 3 and out["indices"]["mu_s"]["rank"] == 1
    assert 0 <= out["indices"]["k12"]["mu_star"] < 1e-9 * out["indices"]["mu_s"]["mu_star"]


def test_surrogate_of_the_hopf_cycle_amplitude_is_sqrt_mu(in_process, tmp_path):
    """The Hopf normal form's stable cycle has radius sqrt(mu) whatever omega: the
    simulated amplitudes are sqrt(mu), the chaos's mean is E sqrt(mu) = 2 (b^1.5 - a^1.5)
    / 3 (b - a) for mu ~ uniform(a, b), its held-out error small, and its Sobol indices
    give omega no part."""
    import xarray as xr

    out = _json(in_process, "--system", "hopf", "--distribution", "mu=uniform(0.05, 0.2)", "--distribution",
                "omega=uniform(0.8, 1.2)", "--samples", "64", "--surrogate", "amplitude", "--duration", "300",
                "--transient", "200", "-o", "uq.nc", cwd=tmp_path)["surrogate"]  # fmt: skip
    ds = xr.load_dataset(tmp_path / "uq.nc", engine="h5netcdf")
    # the extremes are read off samples every dt = 0.01: short of the radius by at most 1 - cos(omega dt / 2)
    np.testing.assert_allclose(ds["amplitude"].values, np.sqrt(ds["mu"].values), rtol=(1.2 * 0.01) ** 2 / 8)
    a, b = 0.05, 0.2
    assert out["mean"] == pytest.approx(2 * (b**1.5 - a**1.5) / (3 * (b - a)), rel=1e-3)
    assert (out["fitted"], out["held_out"], out["terms"]) == (51, 13, 10) and out["validation_error"] < 0.01
    assert out["indices"]["mu"]["S1"] == pytest.approx(1, abs=1e-6) and out["indices"]["omega"]["ST"] < 1e-6
    assert list(ds["surrogate_ST"].values) == [out["indices"]["mu"]["ST"], out["indices"]["omega"]["ST"]]
