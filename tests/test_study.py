"""``brakevib paper --quick``: every single-run figure of the paper and its data."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from brakevib.analysis import dominant_frequency, spectrum
from brakevib.study.paper import SINGLE_RUNS

BRAKEVIB = str(Path(sys.executable).with_name("brakevib"))


def test_quick_study_writes_every_single_run_figure(tmp_path):
    r = subprocess.run([BRAKEVIB, "paper", "--out", str(tmp_path), "--quick"], capture_output=True, text=True,
                       timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr
    numbers = sorted(n for case in SINGLE_RUNS for n in case.figures)
    assert numbers == [6, 7, 8, 9, 10, 11, 15, 16, 17, 18, 19, 20]
    for case in SINGLE_RUNS:
        for number, kind in zip(case.figures, ("time", "spectrum", "phase")):
            stem = tmp_path / f"fig{number:02d}_{kind}_{case.case}"
            assert stem.with_suffix(".png").stat().st_size > 10_000
            data = xr.open_dataset(stem.with_suffix(".nc"), engine="h5netcdf")
            assert {"x1", "x2"} <= set(data.data_vars)
            if kind != "spectrum":
                assert float(data.attrs["pressure"]) == case.pressure
                assert float(data.attrs["speed_kmh"]) == pytest.approx(case.speed_kmh, rel=1e-12)
    summaries = json.loads((tmp_path / "single_runs.json").read_text())
    assert set(summaries) == {c.case for c in SINGLE_RUNS}
    # the summary's numbers are those of the data files beside the figures
    run = xr.open_dataset(tmp_path / "fig06_time_p1000.nc", engine="h5netcdf")
    spec = xr.open_dataset(tmp_path / "fig08_spectrum_p1000.nc", engine="h5netcdf")
    assert summaries["p1000"]["final_state"]["x2"] == float(run.x2.values[-1])
    assert np.isclose(summaries["p1000"]["dominant_frequency_hz"]["x2"], dominant_frequency(spec)["x2"])
    assert np.isclose(dominant_frequency(spectrum(run, ["x2"]))["x2"], dominant_frequency(spec)["x2"])
