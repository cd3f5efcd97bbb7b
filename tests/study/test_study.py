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
from brakevib.study.auto import BEYOND_PRESSURES
from brakevib.study.paper import SINGLE_RUNS, STIFFNESS_RUNS
from brakevib.study.sweeps import DIAGRAMS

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


AUTO_FILES = [f"fig{d.number:02d}_{d.name}" for d in DIAGRAMS] + ["fig05_lyapunov_vs_speed",
                                                                    "fig14_lyapunov_vs_pressure"]


def _row(md: str, name: str) -> str:
    return next(line for line in md.splitlines() if line.startswith("| ") and f"`{name}`" in line)


def test_auto_verdict_beside_every_sweep_figure(study):
    md = (study / "report.md").read_text()
    assert "id='auto'" in (study / "report.html").read_text()
    for stem in AUTO_FILES:
        auto = xr.load_dataset(study / f"{stem}_auto.nc", engine="h5netcdf")
        figure = xr.load_dataset(study / f"{stem}.nc", engine="h5netcdf")
        # the sgn verdicts beside auto's are the figure's own, at the same values
        at = figure.sel({d: auto[d].values for d in auto["regime"].dims})
        assert np.array_equal(auto["regime_sgn"].values, at["regime"].values)
        assert np.array_equal(auto["largest_lyapunov_sgn"].values, at["largest_lyapunov"].values)
        row = _row(md, f"{stem}_auto.nc")
        regimes, counts = np.unique(auto["regime"].values, return_counts=True)
        assert "| " + ", ".join(f"{r} {n}" for r, n in zip(regimes, counts)) + " |" in row
        # no pad comes near sticking in the paper's ranges, so auto integrates the same slip flow
        # as sgn (the slip modes' field is the sgn law's) on another kernel: the same regime and
        # exponent to round-off (measured: at most 1.5e-9 1/s)
        slowest = np.minimum(auto["min_sliding_speed_pad1"], auto["min_sliding_speed_pad3"])
        assert float(slowest.min()) > 0.1
        assert np.array_equal(auto["regime"].values, auto["regime_sgn"].values)
        assert row.endswith(f"| nowhere | `{stem}_auto.nc` |")
        assert np.max(np.abs(auto["largest_lyapunov"] - auto["largest_lyapunov_sgn"]).values) < 1e-6


def test_auto_beyond_the_paper_finds_the_event_driven_cycles(study):
    """Above the Hopf onset at 10 km/h the pads stick: auto's period is that of the cycle the
    adaptive event-driven integrator finds, its exponent zero within its uncertainty (a limit
    cycle's), where the fixed-step sgn runs are not periodic and have positive exponents."""
    from brakevib import BrakeParameters, steady_sliding
    from brakevib.model.brake import BRAKE_CONTACTS, pack
    from brakevib.model.friction import FrictionLaw
    from brakevib.stickslip import integrate_events
    from brakevib.stickslip.cycle import final_cycle

    ds = xr.load_dataset(study / "beyond_paper_v10_auto.nc", engine="h5netcdf")
    assert list(ds["pressure"].values) == list(BEYOND_PRESSURES[1::2])
    row = _row((study / "report.md").read_text(), "beyond_paper_v10_auto.nc")
    for i, pressure in enumerate(ds["pressure"].values):
        params = BrakeParameters().with_(pressure=float(pressure), speed=10.0 / 3.6)
        z0 = steady_sliding(params)
        z0[8] -= params.speed
        run = integrate_events(BRAKE_CONTACTS, pack(params, FrictionLaw.of("cubic", "event")), z0, 0.5, rtol=1e-10,
                               atol=1e-14)  # fmt: skip
        reference = final_cycle(run, observed=2)["period_s"]
        at = ds.isel(pressure=i)
        assert str(at["regime"].values) == "periodic" and str(at["motion"].values) == "stick-slip"
        assert float(at["period"]) == pytest.approx(reference, rel=1e-5)  # measured 2.6e-7, 7e-8
        assert abs(float(at["largest_lyapunov"])) < 3 * float(at["lyapunov_uncertainty"])
        assert str(at["regime_sgn"].values) != "periodic" and float(at["largest_lyapunov_sgn"]) > 0
        assert f"pressure = {pressure:.4g}: {at['regime_sgn'].values} (sgn) vs periodic (auto)" in row


def test_auto_stick_fractions_of_the_single_runs(study):
    claims = {c["key"]: c for c in json.loads((study / "claims.json").read_text())}
    runs = xr.load_dataset(study / "single_runs_auto.nc", engine="h5netcdf")
    for case, key, stem in (("p6000", "stick_slip_at_6000", "fig07_time_p6000"),
                            ("v10", "stick_slip_at_10kmh", "fig15_time_v10")):  # fmt: skip
        # the sgn run beside auto is the figure's run
        (check,) = claims[key]["checks"]
        assert float(runs["stick_sgn"].sel(case=case)) == check["measured"]
        figure = xr.load_dataset(study / f"{stem}.nc", engine="h5netcdf")
        assert float(runs["min_vr1_sgn"].sel(case=case)) == float(np.abs(figure["vr1"]).min())
        # the pads slide throughout, so auto takes the sgn law's RK4 steps bit for bit
        assert float(runs["min_vr1_auto"].sel(case=case)) == float(runs["min_vr1_sgn"].sel(case=case))
        assert float(runs["stick_auto"].sel(case=case)) == 0.0
