"""The ``auto`` verdict beside each figure of the paper's fixed-step ``sgn``.

The study's figures keep the paper's treatment (:data:`~.paper.PAPER_FRICTION`); the
default of the package is ``auto``, fixed-step RK4 whose pads stick and slip with each
switch located inside the step. Here every regime statement of the study is measured
again under ``auto`` for the same values: the bifurcation diagrams (regime, motion,
period, largest exponent with saltation jumps) on ``AUTO_POINTS`` values of the
figure's grid, the Lyapunov diagrams on a coarser grid of the same values, and the stick
claims of the single runs. Each comparison is written as ``<stem>_auto.nc`` beside the
figure's file. Where the paper's range is all steady sliding the pads never reach zero
sliding speed and the two treatments take the same steps; they part where the pads stick,
so the section ends with pressures across the Hopf onset at 10 km/h (11 - 20 kN), where
above it the fixed-step ``sgn`` chatters through its stick phases.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
import xarray as xr

from ..analysis.signal import stick_fraction
from ..model.friction import FrictionLaw
from ..model.parameters import BrakeParameters
from ..simulation import simulate
from ..sweep.diagram import brake_bifurcation, brake_lyapunov_diagram
from ..units import KMH
from .paper import PAPER_FRICTION, SAMPLE_RATE, SINGLE_RUNS, _params
from .sweeps import DIAGRAMS, _settings, lyapunov_grids

AUTO_FRICTION = FrictionLaw.of("cubic", "auto")
"""The paper's law under the package's default treatment."""

AUTO_POINTS = 6
"""Values of each swept axis that run under ``auto``, evenly among the figure's (6 of a bifurcation
diagram's 101, of Figure 5's 21 speeds; half as many in quick mode), and the two ends of a Lyapunov
diagram's second axis: the exponents under auto cost some 0.7 s of CPU a value."""

BEYOND_PRESSURES = (11000.0, 14000.0, 17000.0, 20000.0)
"""Across the Hopf onset at 10 km/h (11.3 kN): 11 kN decays onto steady sliding, above it the pads
stick and the two treatments part."""


@dataclass
class Comparison:
    """One figure's regimes under sgn and auto at the same values, read from ``file``."""

    figure: str
    file: str
    points: int
    sgn: dict[str, int]
    auto: dict[str, int]
    motion: dict[str, int]
    period_ms: tuple[float, float] | None
    lyapunov: tuple[float, float]
    lyapunov_sgn: tuple[float, float]
    differ: list[str]


def coarse(values: np.ndarray, points: int) -> np.ndarray:
    """``points`` of ``values``, evenly by index, ends included (all of them if there are fewer)."""
    if values.size <= points:
        return values
    return values[np.unique(np.round(np.linspace(0, values.size - 1, points)).astype(int))]


def _counts(values) -> dict[str, int]:
    return dict(sorted(Counter(map(str, np.ravel(values))).items()))


def compare(path, label: str) -> Comparison:
    """The comparison of one ``*_auto.nc`` file (variables ``regime_sgn``, ``regime``,
    ``motion``, ``period``, ``largest_lyapunov``)."""
    ds = xr.load_dataset(path, engine="h5netcdf")
    sgn, auto = ds["regime_sgn"], ds["regime"]
    differ = []
    for index in np.ndindex(auto.shape):
        if str(sgn.values[index]) != str(auto.values[index]):
            where = ", ".join(f"{d} = {ds[d].values[i]:.4g}" for d, i in zip(auto.dims, index))
            differ.append(f"{where}: {sgn.values[index]} (sgn) vs {auto.values[index]} (auto)")
    period = ds["period"].values[np.isfinite(ds["period"].values)] * 1e3
    return Comparison(label, path.name, int(auto.size), _counts(sgn.values), _counts(auto.values),
                      _counts(ds["motion"].values), (float(period.min()), float(period.max())) if period.size else None,
                      _range(ds["largest_lyapunov"]), _range(ds["largest_lyapunov_sgn"]), differ)  # fmt: skip


def _range(values: xr.DataArray) -> tuple[float, float]:
    return float(np.nanmin(values.values)), float(np.nanmax(values.values))


def _with_sgn(auto: xr.Dataset, sgn: xr.Dataset) -> xr.Dataset:
    keep = ["regime", "motion", "period", "largest_lyapunov", "lyapunov_uncertainty", "min_sliding_speed_pad1",
            "min_sliding_speed_pad3"]  # fmt: skip
    out = auto[keep].copy()
    at = sgn.sel({d: auto[d].values for d in auto["regime"].dims})
    for name in ("regime", "motion", "largest_lyapunov"):
        out[f"{name}_sgn"] = at[name].assign_attrs(at[name].attrs, treatment="sgn (the paper's, the figure's)")
    out.attrs.update(auto.attrs, friction_model="auto", compared_with="sgn, the same values of the figure's file")
    return out


def auto_bifurcations(study) -> list[Comparison]:
    """Every bifurcation figure's regimes under auto at ``AUTO_POINTS`` of its values."""
    kw = {**_settings(study.quick), "friction": AUTO_FRICTION}
    out = []
    for d in DIAGRAMS:
        stem = f"fig{d.number:02d}_{d.name}"
        sgn = xr.load_dataset(study.out / f"{stem}.nc", engine="h5netcdf")
        values = coarse(sgn[d.vary].values, AUTO_POINTS // (2 if study.quick else 1))
        params = BrakeParameters.preset("table1").with_(pressure=d.pressure, speed=d.speed_kmh * KMH)
        auto = brake_bifurcation(params, d.vary, values, coordinate="x2", lyapunov="tangent", **kw)
        name = study.write(_with_sgn(auto, sgn), f"{stem}_auto")
        out.append(compare(study.out / name, f"Fig. {d.number}"))
    return out


def auto_lyapunov_diagrams(study) -> list[Comparison]:
    """Figures 5 and 14 under auto on a coarser grid of their values (:data:`AUTO_POINTS`)."""
    kw = {**_settings(study.quick), "friction": AUTO_FRICTION}
    params = BrakeParameters.preset("table1")
    out = []
    for number, stem, first, second in lyapunov_grids(study.quick):
        sgn = xr.load_dataset(study.out / f"{stem}.nc", engine="h5netcdf")
        points = AUTO_POINTS // (2 if study.quick else 1)
        grid = [(first[0], coarse(first[1], points)), (second[0], coarse(second[1], 2))]
        auto = brake_lyapunov_diagram(params, grid[0], grid[1], **kw)
        name = study.write(_with_sgn(auto, sgn), f"{stem}_auto")
        out.append(compare(study.out / name, f"Fig. {number}"))
    return out


def auto_single_runs(study) -> tuple[str, list[dict]]:
    """The stick fraction of pad 1 (|vr1| < 1 mm/s) of each single run under both treatments."""
    rows = []
    for case in SINGLE_RUNS:
        row = {"case": case.case, "figures": case.figures}
        for key, law in (("sgn", PAPER_FRICTION), ("auto", AUTO_FRICTION)):
            ds = simulate(_params(case.pressure, case.speed_kmh), duration=study.duration, sample_rate=SAMPLE_RATE,
                          friction=law)  # fmt: skip
            row[f"stick_{key}"] = stick_fraction(ds)["pad1"]
            row[f"min_vr1_{key}"] = float(np.abs(ds["vr1"]).min())
        rows.append(row)
    cases = [r["case"] for r in rows]
    ds = xr.Dataset(
        {f"{q}_{k}": ("case", [r[f"{q}_{k}"] for r in rows], {"units": u, "treatment": k})
         for q, u in (("stick", "1"), ("min_vr1", "m/s")) for k in ("sgn", "auto")},
        coords={"case": cases},
        attrs={"stick": "fraction of the run with |vr1| < 1 mm/s", "duration_s": study.duration},
    )  # fmt: skip
    return study.write(ds, "single_runs_auto"), rows


def beyond_paper(study) -> Comparison:
    """Both treatments at 10 km/h and 11 - 20 kN (across the Hopf onset), with exponents."""
    params = BrakeParameters.preset("table1").with_(speed=10.0 * KMH)
    values = np.array(BEYOND_PRESSURES if not study.quick else BEYOND_PRESSURES[1::2])
    kw = _settings(study.quick)
    sgn = brake_bifurcation(params, "pressure", values, coordinate="x2", lyapunov="tangent", **kw)
    auto = brake_bifurcation(params, "pressure", values, coordinate="x2", lyapunov="tangent",
                             **{**kw, "friction": AUTO_FRICTION})  # fmt: skip
    name = study.write(_with_sgn(auto, sgn), "beyond_paper_v10_auto")
    return compare(study.out / name, "10 km/h, 11 - 20 kN (beyond the paper)")


def auto_section(study) -> dict:
    """Every comparison of this module, for the report (``study.auto``)."""
    single_file, single = auto_single_runs(study)
    return {"diagrams": auto_bifurcations(study) + auto_lyapunov_diagrams(study), "single_file": single_file,
            "single": single, "beyond": beyond_paper(study)}  # fmt: skip
