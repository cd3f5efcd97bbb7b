"""The paper's study, regenerated from the model, with a claim-by-claim verdict.

Every figure is written as ``figNN_<name>.png`` with the data it shows beside it as
``figNN_<name>.nc``. Each claim of the paper becomes a :class:`~.claims.Claim` whose
numbers are measured from those data files (the check names its file); ``report.md``,
``report.html`` and ``claims.json`` say what holds.

Sections: the single runs (Figures 6-11 at v = 60 km/h, p = 1000 and 6000 N; Figures
15-20 at p = 4000 N, v = 10 and 60 km/h), the support stiffness studies (Figures 22-24,
pad, Table 2; Figures 26-28, disc, Table 3), the stability map of steady sliding (what
the paper lacks), the sweeps of :mod:`.sweeps` (Figures 3-5, 12-14, 21, 25), and the
verdict of the package's default treatment ``auto`` beside the figures' ``sgn`` (:mod:`.auto`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import xarray as xr

from ..analysis.signal import dominant_frequency, peak_excursion, settling_time, spectrum, stick_fraction
from ..model.friction import FrictionLaw
from ..model.parameters import STIFFNESS_STUDIES, BrakeParameters
from ..plots.run import family_figure, paper_figure
from ..results import jsonable, save
from ..simulation import simulate
from ..units import KMH
from .claims import Check, Claim

PAPER_FRICTION = FrictionLaw.of("cubic", "sgn")
"""The paper's law and its fixed-step sgn, which the study's figures keep (the default is auto)."""

SAMPLE_RATE = 50_000.0
"""Output rate of the study's runs [Hz]: some 20 samples a period of the pads' 2.2 kHz motion."""


@dataclass
class Study:
    """Where the study writes, how long its runs are, and what it has produced so far."""

    out: Path
    quick: bool
    files: list[Path] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    readings: dict | None = None
    auto: dict | None = None

    @property
    def duration(self) -> float:
        """Simulated time of each single run [s]."""
        return 0.2 if self.quick else 1.0

    def write(self, data: xr.Dataset, stem: str) -> str:
        """Save ``data`` as ``stem.nc``; returns the file name (what checks cite)."""
        path = save(data, self.out / f"{stem}.nc")
        self.files.append(path)
        return path.name

    def figure(self, path: Path) -> None:
        self.files.append(path)


def _params(pressure: float, speed_kmh: float, **changes: float) -> BrakeParameters:
    return BrakeParameters.preset("table1").with_(pressure=pressure, speed=speed_kmh * KMH, **changes)


# -- single runs (Figures 6-11, 15-20) ----------------------------------------------------


@dataclass(frozen=True)
class SingleRun:
    """One operating point of the paper and the numbers of its three figures."""

    case: str
    pressure: float  # N
    speed_kmh: float
    figures: tuple[int, int, int]  # time, spectrum, phase


SINGLE_RUNS = (
    SingleRun("p1000", 1000.0, 60.0, (6, 8, 10)),
    SingleRun("p6000", 6000.0, 60.0, (7, 9, 11)),
    SingleRun("v10", 4000.0, 10.0, (15, 17, 19)),
    SingleRun("v60", 4000.0, 60.0, (16, 18, 20)),
)


@dataclass
class RunMeasures:
    """What the claims read off one single run, and from which files."""

    time_file: str
    spectrum_file: str
    frequency: dict
    excursion: dict
    settling: dict
    stick: dict


def single_run(study: Study, case: SingleRun) -> RunMeasures:
    """Simulate one operating point from rest; write its three figures and their data."""
    ds = simulate(_params(case.pressure, case.speed_kmh), duration=study.duration, sample_rate=SAMPLE_RATE,
                  friction=PAPER_FRICTION)  # fmt: skip
    shown = ds[["x1", "x2", "dx1", "dx2", "vr1", "vr3"]]
    spec = spectrum(ds, ["x1", "x2"])
    title = f"p = {case.pressure:g} N, v = {case.speed_kmh:g} km/h (model, from rest)"
    names = {}
    for number, kind, data in zip(case.figures, ("time", "spectrum", "phase"), (shown, spec, shown)):
        stem = f"fig{number:02d}_{kind}_{case.case}"
        study.figure(paper_figure(kind, data, study.out / f"{stem}.png", title))
        names[kind] = study.write(data, stem)
    return measure_run(study.out / names["time"], study.out / names["spectrum"])


def measure_run(time_file: Path, spectrum_file: Path) -> RunMeasures:
    """The numbers of one run, read back from its data files (as the report's reader can)."""
    run = xr.load_dataset(time_file, engine="h5netcdf")
    spec = xr.load_dataset(spectrum_file, engine="h5netcdf")
    return RunMeasures(
        time_file=time_file.name,
        spectrum_file=spectrum_file.name,
        frequency=dominant_frequency(spec),
        excursion=peak_excursion(run, ["x1", "x2"]),
        settling=settling_time(run, ["x1", "x2"]),
        stick=stick_fraction(run),
    )


def single_run_claims(m: dict[str, RunMeasures]) -> list[Claim]:
    """Claims of Section 3.1 (pressure) and 3.2 (speed) on the single runs."""
    lo, hi, v10, v60 = m["p1000"], m["p6000"], m["v10"], m["v60"]

    def freq(r: RunMeasures, var: str, target: float) -> Check:
        return Check(f"main frequency of {var}", r.frequency[var], "near", target, 0.10, "Hz", r.spectrum_file)

    def excursion(r, var, rule, other):
        return Check(f"largest excursion of {var} at {r.time_file}", r.excursion[var], rule,
                     other.excursion[var], unit="m", source=f"{r.time_file} vs {other.time_file}")  # fmt: skip

    def settle(r, var, other):
        return Check(f"settling time of {var} (2 % band)", _nan(r.settling[var]), "below",
                     _nan(other.settling[var]), unit="s", source=f"{r.time_file} vs {other.time_file}")  # fmt: skip

    return [
        Claim("pad_frequency_p1000", "Fig. 8", "At 1000 N (60 km/h) the main frequency of the pad is 210 Hz.",
              [freq(lo, "x1", 210.0)]),
        Claim("disc_frequency_p1000", "Fig. 8", "At 1000 N (60 km/h) the main frequency of the disc is 300 Hz.",
              [freq(lo, "x2", 300.0)],
              alternative="With the literal Table 1 (m2 = 0.135 kg) the disc's support frequency is "
                          f"{math.sqrt(2.5e7 / 0.135) / (2 * math.pi):.0f} Hz, outside 0-500 Hz: still not 300 Hz."),
        Claim("amplitude_grows_with_pressure", "Figs. 6, 7",
              "As the braking pressure increases the vibration amplitude of pad and disc becomes larger.",
              [excursion(hi, "x1", "above", lo), excursion(hi, "x2", "above", lo)]),
        Claim("settling_faster_with_pressure", "Figs. 6, 7",
              "As the pressure increases the time for the pad to reach equal-amplitude vibration decreases.",
              [settle(hi, "x1", lo)]),
        Claim("stick_slip_at_6000", "Fig. 11",
              "At 6000 N the pad goes from pure sliding into stick-slip motion.",
              [Check("fraction of time pad 1 sticks (|vr1| < 1 mm/s)", hi.stick["pad1"], "above", 0.0,
                     source=hi.time_file)]),
        Claim("amplitude_grows_with_speed", "Figs. 15, 16",
              "The amplitude of pad and disc increases with braking speed (4000 N).",
              [excursion(v60, "x1", "above", v10), excursion(v60, "x2", "above", v10)]),
        Claim("settling_faster_with_speed", "Figs. 15, 16, 19, 20",
              "As the braking speed increases the time to reach the stable state becomes shorter.",
              [settle(v60, "x1", v10), settle(v60, "x2", v10)]),
        Claim("stick_slip_at_10kmh", "Fig. 19",
              "At 10 km/h (4000 N) pad and disc show obvious stick-slip.",
              [Check("fraction of time pad 1 sticks (|vr1| < 1 mm/s)", v10.stick["pad1"], "above", 0.0,
                     source=v10.time_file)]),
    ]  # fmt: skip


def _nan(x):
    return float("nan") if x is None else x


# -- support stiffness studies (Figures 22-24, 26-28) -------------------------------------


@dataclass(frozen=True)
class StiffnessStudy:
    table: str
    body: str  # "pad" or "disc"
    variable: str
    figures: tuple[int, int, int]


STIFFNESS_RUNS = (
    StiffnessStudy("table2", "pad", "x1", (22, 23, 24)),
    StiffnessStudy("table3", "disc", "x2", (26, 27, 28)),
)
STIFFNESS_VALUES = (1e7, 2e7, 3e7, 4e7, 5e7, 6e7)


def stiffness_study(study: Study, spec_: StiffnessStudy) -> dict:
    """Runs at each support stiffness of Table 2 or 3; three family figures and their data."""
    fields = STIFFNESS_STUDIES[spec_.table]["fields"]
    base = BrakeParameters.preset(spec_.table)
    values = STIFFNESS_VALUES if not study.quick else (1e7, 3.5e7, 6e7)
    runs, spectra = [], []
    for k in values:
        ds = simulate(base.with_(**{f: k for f in fields}), duration=study.duration, sample_rate=SAMPLE_RATE,
                      friction=PAPER_FRICTION)  # fmt: skip
        runs.append(ds[["x1", "x2", "dx1", "dx2"]])
        spectra.append(spectrum(ds, ["x1", "x2"]))
    case = xr.Variable("case", np.array(values), {"units": "N/m", "long_name": f"{spec_.body} support stiffness"})
    run = xr.concat(runs, dim="case", combine_attrs="drop_conflicts").assign_coords(case=case)
    spec = xr.concat(spectra, dim="case", combine_attrs="drop_conflicts").assign_coords(case=case)
    run.attrs["varied"] = ", ".join(fields)
    title = f"{spec_.body} support stiffness ({' = '.join(fields)}), p = {base.pressure:g} N, v = {base.speed / KMH:g} km/h"
    files = {}
    for number, kind, data in zip(spec_.figures, ("time", "spectrum", "phase"), (run, spec, run)):
        stem = f"fig{number:02d}_{spec_.body}_{kind}_vs_{spec_.body}_stiffness"
        study.figure(family_figure(kind, data, spec_.variable, study.out / f"{stem}.png", title))
        files[kind] = study.write(data, stem)
    return measure_family(study.out / files["time"], study.out / files["spectrum"], spec_.variable)


def measure_family(time_file: Path, spectrum_file: Path, variable: str) -> dict:
    """Per stiffness: main frequency, spectral peak, largest excursion, settling time."""
    run = xr.load_dataset(time_file, engine="h5netcdf")
    spec = xr.load_dataset(spectrum_file, engine="h5netcdf")
    out = {"time_file": time_file.name, "spectrum_file": spectrum_file.name, "stiffness": [], "frequency": [],
           "spectral_peak": [], "excursion": [], "settling": []}  # fmt: skip
    for k in run["case"].values:
        r, s = run.sel(case=k), spec.sel(case=k)
        out["stiffness"].append(float(k))
        out["frequency"].append(dominant_frequency(s[[variable]])[variable])
        out["spectral_peak"].append(float(s[variable].max()))
        out["excursion"].append(peak_excursion(r, [variable])[variable])
        out["settling"].append(_nan(settling_time(r, [variable])[variable]))
    return out


def stiffness_claims(pad: dict, disc: dict) -> list[Claim]:
    def at(m, key, i):
        return m[key][i]

    def chk(m, key, i, what, rule, target, tol=0.0, unit="m", src="time_file"):
        return Check(f"{what} at {m['stiffness'][i]:.0e} N/m", at(m, key, i), rule, target, tol, unit, m[src])

    return [
        Claim("pad_amplitude_vs_pad_stiffness", "Fig. 22",
              "As pad support stiffness rises from 1e7 to 6e7 N/m the pad amplitude falls from 0.004 m to 0.002 m.",
              [chk(pad, "excursion", 0, "largest pad excursion", "ratio", 0.004, 1.5),
               chk(pad, "excursion", -1, "largest pad excursion", "ratio", 0.002, 1.5),
               chk(pad, "excursion", -1, "largest pad excursion", "below", pad["excursion"][0])]),
        Claim("pad_spectrum_vs_pad_stiffness", "Fig. 23",
              "The pad's main frequency does not change significantly with pad stiffness; its spectral "
              "amplitude falls from 0.005 m to 0.0002 m.",
              [chk(pad, "frequency", -1, "pad main frequency", "near", pad["frequency"][0], 0.10, "Hz",
                   "spectrum_file"),
               chk(pad, "spectral_peak", 0, "pad spectral peak", "ratio", 0.005, 1.5, src="spectrum_file"),
               chk(pad, "spectral_peak", -1, "pad spectral peak", "ratio", 0.0002, 1.5, src="spectrum_file")]),
        Claim("disc_amplitude_vs_disc_stiffness", "Fig. 26",
              "As disc support stiffness increases the amplitude decreases and the time to steady motion shortens.",
              [chk(disc, "excursion", -1, "largest disc excursion", "below", disc["excursion"][0]),
               chk(disc, "settling", -1, "disc settling time", "below", disc["settling"][0], unit="s")]),
        Claim("disc_frequency_vs_disc_stiffness", "Fig. 27",
              "At disc support stiffness 1e7 N/m the main frequency is 170 Hz, rising to 240 Hz at 6e7 N/m.",
              [chk(disc, "frequency", 0, "disc main frequency", "near", 170.0, 0.10, "Hz", "spectrum_file"),
               chk(disc, "frequency", -1, "disc main frequency", "near", 240.0, 0.10, "Hz", "spectrum_file")],
              alternative="The disc's support frequency sqrt(k2x/m2)/2pi is 174 Hz at 1e7 N/m and "
                          f"{math.sqrt(6e7 / 8.33) / (2 * math.pi):.0f} Hz at 6e7 N/m; no reading of m2 gives "
                          "both 170 and 240 Hz (their ratio 1.41 would need a stiffness ratio of 2, not 6)."),
    ]  # fmt: skip


# -- linear stability of steady sliding (what the paper lacks) ----------------------------

ONSET_SPEEDS_KMH = (10.0, 40.0, 60.0)


def stability_section(study: Study) -> list[Claim]:
    """The pressure-speed stability map of steady sliding with the onset traced, and the
    claims it decides: is the paper's vibration at 1000-6000 N self-excited?"""
    from ..stability import BrakeProblem, critical_value, stability_map
    from ..plots.stability import stability_map_figure

    problem = BrakeProblem(BrakeParameters.preset("table1"))
    n_p, n_v = (25, 11) if study.quick else (60, 51)
    pressures = np.linspace(1000.0, 60000.0, n_p)
    speeds = np.linspace(0.0, 100.0, n_v)
    ds = stability_map(problem, ("pressure", pressures), ("speed", speeds))
    name = study.write(ds, "stability_map_pressure_speed")
    figure = stability_map_figure(ds, study.out / "stability_map_pressure_speed.png",
                                  "steady sliding, Table 1: where self-excited vibration sets in")  # fmt: skip
    study.figure(figure)
    onsets = {v: critical_value(problem, "pressure", 1000.0, 100000.0, fixed={"speed": v}) for v in ONSET_SPEEDS_KMH}
    onset_ds = xr.Dataset(
        {"critical_pressure": ("speed", [np.nan if o.critical_value is None else o.critical_value
                                         for o in onsets.values()], {"units": "N"}),
         "frequency": ("speed", [np.nan if o.frequency_hz is None else o.frequency_hz for o in onsets.values()],
                       {"units": "Hz"})},
        coords={"speed": ("speed", list(onsets), {"units": "km/h"})},
    )  # fmt: skip
    onset_name = study.write(onset_ds, "stability_onset_pressure")
    paper_range = ds["max_real"].sel(pressure=slice(None, 6000.0))
    worst = float(paper_range.max())
    crit = onset_ds["critical_pressure"].values
    return [
        Claim("self_excited_in_paper_range", "Figs. 3-11",
              "Over 1000-6000 N and 0-100 km/h the system vibrates in a sustained (chaotic) way.",
              [Check("largest growth rate of steady sliding over 1000-6000 N, 0-100 km/h", worst, "above", 0.0,
                     unit="1/s", source=name)],
              reading="consistent equations, sgn law, linearised at steady sliding (v = 0 as the limit v -> 0+)",
              images=[figure.name]),
        Claim("pressure_drives_instability", "Sec. 3.1",
              "Excessive brake pressure is one of the important factors that induce nonlinear vibration.",
              [Check(f"critical pressure at {v:g} km/h", float(c), "below", 100000.0, unit="N", source=onset_name)
               for v, c in zip(onsets, crit)]
              + [Check(f"critical pressure at {ONSET_SPEEDS_KMH[0]:g} km/h, inside the paper's range", float(crit[0]),
                       "below", 6000.0, unit="N", source=onset_name)],
              reading="Hopf onset of steady sliding found by root finding on the largest real part",
              images=[figure.name]),
    ]  # fmt: skip


# -- the whole study ----------------------------------------------------------------------


def run_study(out: str | Path, *, quick: bool = False, progress: Callable[[float], None] | None = None) -> list[Path]:
    """Write every figure, its data, ``claims.json``, ``report.md`` and ``report.html``."""
    from .report import write_report
    from .auto import auto_section
    from .readings import alternative_readings
    from .sweeps import STEPS, run_sweeps

    study = Study(Path(out), quick)
    study.out.mkdir(parents=True, exist_ok=True)
    steps = len(SINGLE_RUNS) + len(STIFFNESS_RUNS) + 3 + STEPS
    done = 0

    def tick():
        nonlocal done
        done += 1
        if progress:
            progress(done / steps)

    measures = {}
    for case in SINGLE_RUNS:
        measures[case.case] = single_run(study, case)
        tick()
    study.claims += single_run_claims(measures)
    families = {}
    for s in STIFFNESS_RUNS:
        families[s.body] = stiffness_study(study, s)
        tick()
    study.claims += stiffness_claims(families["pad"], families["disc"])
    study.claims += stability_section(study)
    tick()
    study.claims += run_sweeps(study, tick)
    study.readings = alternative_readings(study)
    tick()
    study.auto = auto_section(study)
    tick()

    claims_path = study.out / "claims.json"
    claims_path.write_text(json.dumps(jsonable([c.as_dict() for c in study.claims]), indent=2))
    study.files.append(claims_path)
    study.files += write_report(study)
    return study.files
