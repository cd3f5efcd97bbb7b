"""Other readings of the paper's ambiguous equations and tables, and whether they would
change a verdict.

The study's default reading is that of docs/model.md. Here the claims that a reading can
affect are measured again under each alternative: Eq. (2) exactly as printed, and Table 1
taken literally (m1 = m2 = 0.135 kg, m3 = 8.33 kg, so the disc is light and one pad heavy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from ..analysis.signal import dominant_frequency, spectrum, stick_fraction
from ..model.parameters import BrakeParameters
from ..simulation import simulate
from ..units import KMH
from .claims import Check
from .paper import PAPER_FRICTION


@dataclass(frozen=True)
class Reading:
    key: str
    description: str
    changes: dict
    formulation: str = "consistent"


READINGS = (
    Reading("model_md", "docs/model.md (the default): pads 0.135 kg, disc 8.33 kg, consistent equations", {}),
    Reading("printed_eq2", "Eq. (2) exactly as printed (sign typos, c12 for c23)", {}, "printed"),
    Reading("literal_table1", "Table 1 literally: m1 = m2 = 0.135 kg, m3 = 8.33 kg", {"m2": 0.135, "m3": 8.33}),
)


def measure(reading: Reading, duration: float) -> dict[str, float]:
    """The reading-sensitive numbers: main frequencies at 1000 N / 60 km/h, stick at
    6000 N / 60 km/h, and the largest growth rate of steady sliding for p <= 6000 N."""
    from ..stability import BrakeProblem, stability_map

    base = BrakeParameters.preset("table1").with_(**reading.changes)
    run = simulate(base.with_(pressure=1000.0, speed=60 * KMH), duration=duration, formulation=reading.formulation,
                   friction=PAPER_FRICTION)  # fmt: skip
    freq = dominant_frequency(spectrum(run, ["x1", "x2"]))
    hard = simulate(base.with_(pressure=6000.0, speed=60 * KMH), duration=duration, formulation=reading.formulation,
                    friction=PAPER_FRICTION)  # fmt: skip
    problem = BrakeProblem(base, formulation=reading.formulation)
    grid = stability_map(problem, ("pressure", np.linspace(1000.0, 6000.0, 11)), ("speed", np.linspace(0, 100, 11)),
                         trace=False)  # fmt: skip
    return {
        "pad_frequency_hz": freq["x1"],
        "disc_frequency_hz": freq["x2"],
        "stick_fraction_6000": stick_fraction(hard)["pad1"],
        "max_growth_rate": float(grid["max_real"].max()),
    }


CHECKS = {
    "pad_frequency_p1000": lambda m: Check("pad main frequency", m["pad_frequency_hz"], "near", 210.0, 0.10, "Hz"),
    "disc_frequency_p1000": lambda m: Check("disc main frequency", m["disc_frequency_hz"], "near", 300.0, 0.10, "Hz"),
    "stick_slip_at_6000": lambda m: Check("stick fraction of pad 1", m["stick_fraction_6000"], "above", 0.0),
    "self_excited_in_paper_range": lambda m: Check("largest growth rate, p <= 6000 N", m["max_growth_rate"], "above",
                                                   0.0, unit="1/s"),
}  # fmt: skip
"""The claims a reading can change, as the same checks the main study makes."""


def alternative_readings(study) -> dict:
    """Measure every reading, write ``alternative_readings.nc``, and return, per claim and
    reading, the measured number and whether its check passes."""
    duration = study.duration
    measured = {r.key: measure(r, duration) for r in READINGS}
    quantities = list(next(iter(measured.values())))
    ds = xr.Dataset(
        {q: ("reading", [measured[r.key][q] for r in READINGS]) for q in quantities},
        coords={"reading": [r.key for r in READINGS]},
        attrs={f"reading_{r.key}": r.description for r in READINGS},
    )
    name = study.write(ds, "alternative_readings")
    table = {}
    for claim, make in CHECKS.items():
        row = {}
        for r in READINGS:
            check = make(measured[r.key])
            check.source = name
            row[r.key] = check
        table[claim] = row
    return {"file": name, "readings": READINGS, "table": table}
