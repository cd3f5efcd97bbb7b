"""The paper's single-run figures: time domain, spectrum and phase plane (Figures 6-11
at v = 60 km/h, p = 1000 and 6000 N; Figures 15-20 at p = 4000 N, v = 10 and 60 km/h).

Each figure is written as ``figNN_<kind>_<case>.png`` with the data it shows beside it as
``figNN_<kind>_<case>.nc``; ``single_runs.json`` holds each run's summary.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..analysis.signal import spectrum, summary
from ..model.parameters import BrakeParameters
from ..plots import paper_figure
from ..results import jsonable, save
from ..simulation import simulate
from ..units import KMH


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


def run_single(case: SingleRun, out: Path, duration: float) -> tuple[list[Path], dict]:
    """Simulate one operating point from rest and write its three figures and their data."""
    params = BrakeParameters.preset("table1").with_(pressure=case.pressure, speed=case.speed_kmh * KMH)
    # 50 kHz output: the pads' 2.2 kHz motion needs some 20 samples a period in a phase plane
    ds = simulate(params, duration=duration, sample_rate=50_000.0)
    spec = spectrum(ds, ["x1", "x2"])
    title = f"p = {case.pressure:g} N, v = {case.speed_kmh:g} km/h (model, from rest)"
    written = []
    shown = ds[["x1", "x2", "dx1", "dx2"]]
    for number, kind, data in zip(case.figures, ("time", "spectrum", "phase"), (shown, spec, shown)):
        stem = out / f"fig{number:02d}_{kind}_{case.case}"
        written.append(paper_figure(kind, data, stem.with_suffix(".png"), title))
        written.append(save(data, stem.with_suffix(".nc")))
    return written, summary(ds)


def run_study(out: str | Path, *, quick: bool = False, progress: Callable[[float], None] | None = None) -> list[Path]:
    """Write every figure the study has so far into ``out``; returns the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    duration = 0.2 if quick else 1.0
    written: list[Path] = []
    summaries = {}
    for i, case in enumerate(SINGLE_RUNS):
        files, summaries[case.case] = run_single(case, out, duration)
        written += files
        if progress:
            progress((i + 1) / len(SINGLE_RUNS))
    path = out / "single_runs.json"
    path.write_text(json.dumps(jsonable(summaries), indent=2))
    written.append(path)
    return written
