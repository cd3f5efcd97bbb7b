"""``brakevib paper --quick``: every figure so far with its data, and a report whose
numbers are those of the data files."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from brakevib.analysis import dominant_frequency, peak_excursion, spectrum
from brakevib.study.claims import NOT_REPRODUCED, PARTLY, REPRODUCED, Check
from brakevib.study.paper import SINGLE_RUNS, STIFFNESS_RUNS

BRAKEVIB = str(Path(sys.executable).with_name("brakevib"))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    r = subprocess.run([BRAKEVIB, "paper", "--out", str(out), "--quick"], capture_output=True, text=True,
                       timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return out


def test_every_figure_has_its_data(study):
    numbers = sorted(n for case in SINGLE_RUNS for n in case.figures)
    assert numbers == [6, 7, 8, 9, 10, 11, 15, 16, 17, 18, 19, 20]
    for case in SINGLE_RUNS:
        for number, kind in zip(case.figures, ("time", "spectrum", "phase")):
            stem = study / f"fig{number:02d}_{kind}_{case.case}"
            assert stem.with_suffix(".png").stat().st_size > 10_000
            data = xr.open_dataset(stem.with_suffix(".nc"), engine="h5netcdf")
            assert {"x1", "x2"} <= set(data.data_vars)
            if kind != "spectrum":
                assert float(data.attrs["pressure"]) == case.pressure
                assert float(data.attrs["speed_kmh"]) == pytest.approx(case.speed_kmh, rel=1e-12)
    for s in STIFFNESS_RUNS:
        for number, kind in zip(s.figures, ("time", "spectrum", "phase")):
            stem = study / f"fig{number:02d}_{s.body}_{kind}_vs_{s.body}_stiffness"
            assert stem.with_suffix(".png").stat().st_size > 10_000
            data = xr.open_dataset(stem.with_suffix(".nc"), engine="h5netcdf")
            assert data["case"].attrs["units"] == "N/m" and data.sizes["case"] >= 3


CLAIMS = [
    "pad_frequency_p1000", "disc_frequency_p1000", "amplitude_grows_with_pressure", "settling_faster_with_pressure",
    "stick_slip_at_6000", "amplitude_grows_with_speed", "settling_faster_with_speed", "stick_slip_at_10kmh",
    "pad_amplitude_vs_pad_stiffness", "pad_spectrum_vs_pad_stiffness", "disc_amplitude_vs_disc_stiffness",
    "disc_frequency_vs_disc_stiffness", "self_excited_in_paper_range", "pressure_drives_instability",
    "chaos_p1000", "chaos_p6000", "amplitude_grows_with_pressure_bifurcation", "chaos_v10",
    "chaotic_region_grows_with_speed", "pad_stiffness_suppresses_chaos", "disc_stiffness_suppresses_chaos",
    "lyapunov_positive_fig05", "lyapunov_positive_fig14",
]  # fmt: skip

PAPER_FIGURES = [
    "fig03_bifurcation_p1000", "fig04_bifurcation_p6000", "fig05_lyapunov_vs_speed", "fig06_time_p1000",
    "fig07_time_p6000", "fig08_spectrum_p1000", "fig09_spectrum_p6000", "fig10_phase_p1000", "fig11_phase_p6000",
    "fig12_bifurcation_v10", "fig13_bifurcation_v60", "fig14_lyapunov_vs_pressure", "fig15_time_v10",
    "fig16_time_v60", "fig17_spectrum_v10", "fig18_spectrum_v60", "fig19_phase_v10", "fig20_phase_v60",
    "fig21_bifurcation_vs_pad_stiffness", "fig22_pad_time_vs_pad_stiffness", "fig23_pad_spectrum_vs_pad_stiffness",
    "fig24_pad_phase_vs_pad_stiffness", "fig25_bifurcation_vs_disc_stiffness", "fig26_disc_time_vs_disc_stiffness",
    "fig27_disc_spectrum_vs_disc_stiffness", "fig28_disc_phase_vs_disc_stiffness",
]  # fmt: skip


def test_figures_3_to_28_each_with_its_data(study):
    assert [int(n[3:5]) for n in PAPER_FIGURES] == list(range(3, 29))
    for stem in PAPER_FIGURES:
        assert (study / f"{stem}.png").stat().st_size > 10_000, stem
        xr.open_dataset(study / f"{stem}.nc", engine="h5netcdf").close()


def test_sweep_rows_read_their_files(study):
    claims = {c["key"]: c for c in json.loads((study / "claims.json").read_text())}
    bif = xr.open_dataset(study / "fig04_bifurcation_p6000.nc", engine="h5netcdf")
    (chaos,) = claims["chaos_p6000"]["checks"]
    assert chaos["measured"] == float(np.mean(bif.regime.values == "chaotic"))
    assert {"samples", "pad_samples", "regime", "largest_lyapunov"} <= set(bif.data_vars)
    lyap = xr.open_dataset(study / "fig05_lyapunov_vs_speed.nc", engine="h5netcdf")
    smallest, _ = claims["lyapunov_positive_fig05"]["checks"]
    assert smallest["measured"] == float(np.nanmin(lyap.largest_lyapunov.values))


def test_report_has_a_row_and_a_verdict_for_every_claim(study):
    claims = {c["key"]: c for c in json.loads((study / "claims.json").read_text())}
    assert set(CLAIMS) <= set(claims)
    md = (study / "report.md").read_text()
    page = (study / "report.html").read_text()
    for key in CLAIMS:
        c = claims[key]
        assert c["verdict"] in (REPRODUCED, PARTLY, NOT_REPRODUCED)
        # the verdict is the rule applied to the checks, each re-evaluated here
        passed = [Check(**{k: v for k, v in chk.items() if k in Check.__dataclass_fields__}).passed
                  for chk in c["checks"]]  # fmt: skip
        assert passed == [chk["passed"] for chk in c["checks"]]
        expected = REPRODUCED if all(passed) else PARTLY if any(passed) else NOT_REPRODUCED
        assert c["verdict"] == expected
        assert f"| {key} |" in md and f"id='{key}'" in page
    assert "Errata" in md and "Errata" in page


def test_quoted_numbers_are_those_of_the_data_files(study):
    claims = {c["key"]: c for c in json.loads((study / "claims.json").read_text())}
    spec = xr.open_dataset(study / "fig08_spectrum_p1000.nc", engine="h5netcdf")
    (pad,) = claims["pad_frequency_p1000"]["checks"]
    (disc,) = claims["disc_frequency_p1000"]["checks"]
    assert pad["source"] == disc["source"] == "fig08_spectrum_p1000.nc"
    assert pad["measured"] == dominant_frequency(spec)["x1"] and disc["measured"] == dominant_frequency(spec)["x2"]
    run = xr.open_dataset(study / "fig07_time_p6000.nc", engine="h5netcdf")
    assert claims["amplitude_grows_with_pressure"]["checks"][1]["measured"] == peak_excursion(run, ["x2"])["x2"]
    # ... and the spectrum file is the spectrum of the time file
    run = xr.open_dataset(study / "fig06_time_p1000.nc", engine="h5netcdf")
    assert np.allclose(spectrum(run, ["x2"]).x2.values, spec.x2.values)
    fam = xr.open_dataset(study / "fig27_disc_spectrum_vs_disc_stiffness.nc", engine="h5netcdf")
    low, high = claims["disc_frequency_vs_disc_stiffness"]["checks"]
    assert low["measured"] == dominant_frequency(fam.isel(case=0)[["x2"]])["x2"]
    assert high["measured"] == dominant_frequency(fam.isel(case=-1)[["x2"]])["x2"]


def test_model_disc_frequency_is_its_support_frequency(study):
    """Independent of the paper: the disc's main frequency is sqrt(k2x/m2)/2pi."""
    claims = {c["key"]: c for c in json.loads((study / "claims.json").read_text())}
    low, high = claims["disc_frequency_vs_disc_stiffness"]["checks"]
    resolution = 1 / 0.2  # the quick runs last 0.2 s
    assert abs(low["measured"] - np.sqrt(1e7 / 8.33) / (2 * np.pi)) <= resolution
    assert abs(high["measured"] - np.sqrt(6e7 / 8.33) / (2 * np.pi)) <= resolution


def test_stability_rows_read_the_map_and_onset_files(study):
    claims = {c["key"]: c for c in json.loads((study / "claims.json").read_text())}
    smap = xr.open_dataset(study / "stability_map_pressure_speed.nc", engine="h5netcdf")
    (worst,) = claims["self_excited_in_paper_range"]["checks"]
    assert worst["measured"] == float(smap.max_real.sel(pressure=slice(None, 6000.0)).max())
    onset = xr.open_dataset(study / "stability_onset_pressure.nc", engine="h5netcdf")
    measured = [c["measured"] for c in claims["pressure_drives_instability"]["checks"][:3]]
    assert measured == [float(x) for x in onset.critical_pressure.values]
    assert (study / "stability_map_pressure_speed.png").stat().st_size > 10_000
