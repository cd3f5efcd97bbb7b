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
    "disc_frequency_vs_disc_stiffness",
]  # fmt: skip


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
