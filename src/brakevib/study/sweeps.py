"""The study's sweeps: bifurcation diagrams (Figures 3, 4, 12, 13, 21, 25) and Lyapunov
diagrams (Figures 5, 14), and the claims they decide.

Each bifurcation figure shows the pad (x1, left) and the disc (x2, right), as the paper
does; its data file holds both sample sets, the regime of every swept value and the
largest Lyapunov exponent (tangent method) behind the classification.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from ..plots.dynamics import draw_lyapunov, draw_orbit, lyapunov_figure
from ..model.parameters import BrakeParameters
from ..plots.run import save_figure
from ..sweep.diagram import brake_bifurcation, brake_lyapunov_diagram
from ..units import KMH
from .claims import Check, Claim
from .paper import PAPER_FRICTION

LOWEST_SPEED_KMH = 1.0
"""Speed sweeps start here, not at 0: with the sgn law, sgn(0) = 0 removes friction."""


@dataclass(frozen=True)
class Diagram:
    number: int
    name: str
    vary: str
    low: float
    high: float
    pressure: float  # N
    speed_kmh: float
    paper: str


DIAGRAMS = (
    Diagram(3, "bifurcation_p1000", "speed", LOWEST_SPEED_KMH, 50.0, 1000.0, 60.0,
            "At 1000 N and 0-50 km/h the pad and the disc vibrate randomly (chaotically)."),
    Diagram(4, "bifurcation_p6000", "speed", LOWEST_SPEED_KMH, 95.0, 6000.0, 60.0,
            "At 6000 N and 0-95 km/h pad and disc show strong chaotic characteristics."),
    Diagram(12, "bifurcation_v10", "pressure", 1000.0, 6000.0, 4000.0, 10.0,
            "At 10 km/h the motion of pad and disc is chaotic over the pressure range."),
    Diagram(13, "bifurcation_v60", "pressure", 1000.0, 6000.0, 4000.0, 60.0,
            "At 60 km/h the chaotic region is larger than at 10 km/h."),
    Diagram(21, "bifurcation_vs_pad_stiffness", "pad_stiffness", 1e7, 6e7, 4000.0, 40.0,
            "As pad support stiffness increases the pad's chaotic characteristics diminish."),
    Diagram(25, "bifurcation_vs_disc_stiffness", "disc_stiffness", 1e7, 6e7, 4000.0, 40.0,
            "As disc support stiffness increases the disc's chaotic characteristics diminish."),
)  # fmt: skip


def _settings(quick: bool) -> dict:
    times = dict(duration=0.4, transient=0.3, align=0.2) if quick else dict(duration=1.0, transient=0.5, align=0.5)
    return {**times, "friction": PAPER_FRICTION}


def bifurcation(study, d: Diagram) -> dict:
    """One diagram of pad and disc; returns the measures its claims need."""
    params = BrakeParameters.preset("table1").with_(pressure=d.pressure, speed=d.speed_kmh * KMH)
    values = np.linspace(d.low, d.high, 21 if study.quick else 101)
    kw = _settings(study.quick)
    disc = brake_bifurcation(params, d.vary, values, coordinate="x2", lyapunov="tangent", **kw)
    pad = brake_bifurcation(params, d.vary, values, coordinate="x1", duration=kw["duration"],
                            transient=kw["transient"], friction=PAPER_FRICTION)  # fmt: skip
    data = disc.copy()
    data["pad_samples"] = pad["samples"].rename(sample="pad_sample")
    data["pad_regime"] = pad["regime"]
    data["pad_samples"].attrs.update(pad["samples"].attrs, long_name="samples of x1 (pad)")
    stem = f"fig{d.number:02d}_{d.name}"
    name = study.write(data, stem)

    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 7), layout="constrained")
    draw_orbit(axes[0, 0], pad)
    axes[0, 0].set_title("brake pad (x1)")
    draw_orbit(axes[0, 1], disc)
    axes[0, 1].set_title("brake disc (x2)")
    draw_lyapunov(axes[1, 1], disc)
    axes[1, 0].axis("off")
    axes[1, 0].text(0.02, 0.5, _regime_text(disc), va="center", family="monospace", fontsize=9)
    fig.suptitle(f"Figure {d.number} (model): p = {d.pressure:g} N, v = {d.speed_kmh:g} km/h unless swept, from rest")
    study.figure(save_figure(fig, study.out / f"{stem}.png"))
    return measure_bifurcation(study.out / name)


def _regime_text(ds: xr.Dataset) -> str:
    regimes, counts = np.unique(ds["regime"].values, return_counts=True)
    lam = ds["largest_lyapunov"].values
    lines = [f"{r:>14s}: {c} of {ds['regime'].size} values" for r, c in zip(regimes, counts)]
    lines.append(f"largest exponent: {np.nanmin(lam):.3g} ... {np.nanmax(lam):.3g} 1/s")
    return "\n".join(lines)


def measure_bifurcation(path: Path) -> dict:
    """Fractions of swept values per regime and the spread of the samples, from the file."""
    ds = xr.load_dataset(path, engine="h5netcdf")
    name = ds.attrs["parameter"]
    x = ds[name].values
    half = x >= 0.5 * (x[0] + x[-1])

    def chaotic(sel=slice(None)):
        return float(np.mean(ds["regime"].values[sel] == "chaotic"))

    spread = ds["samples"].max("sample") - ds["samples"].min("sample")
    return {
        "file": path.name,
        "chaotic_fraction": chaotic(),
        "chaotic_fraction_low": chaotic(~half),
        "chaotic_fraction_high": chaotic(half),
        "positive_lyapunov_fraction": float(np.mean(ds["largest_lyapunov"].values > 0)),
        "max_lyapunov": float(np.nanmax(ds["largest_lyapunov"].values)),
        "mean_spread": float(spread.mean()),
        "regimes": sorted(set(map(str, ds["regime"].values))),
    }


def bifurcation_claims(m: dict[int, dict]) -> list[Claim]:
    reading = (f"Table 1, consistent equations, sgn law, from rest; speed sweeps start at {LOWEST_SPEED_KMH:g} km/h "
               "(sgn(0) = 0 removes friction); Figures 12 and 13 sweep pressure 1000-6000 N (the paper does not "
               "say what they sweep)")  # fmt: skip

    def most_chaotic(n):
        return Check(f"fraction of swept values classified chaotic (Fig. {n})", m[n]["chaotic_fraction"], "above",
                     0.5, source=m[n]["file"])  # fmt: skip

    return [
        Claim("chaos_p1000", "Fig. 3", DIAGRAMS[0].paper, [most_chaotic(3)], reading=reading),
        Claim("chaos_p6000", "Fig. 4", DIAGRAMS[1].paper, [most_chaotic(4)], reading=reading),
        Claim("amplitude_grows_with_pressure_bifurcation", "Figs. 3, 4",
              "As the brake pressure increases the amplitude of pad and disc vibration increases significantly.",
              [Check("mean spread of the disc samples at 6000 N vs 1000 N", m[4]["mean_spread"], "above",
                     m[3]["mean_spread"], unit="m", source=f"{m[4]['file']} vs {m[3]['file']}")], reading=reading),
        Claim("chaos_v10", "Fig. 12", DIAGRAMS[2].paper, [most_chaotic(12)], reading=reading),
        Claim("chaotic_region_grows_with_speed", "Figs. 12, 13", DIAGRAMS[3].paper,
              [most_chaotic(13),
               Check("chaotic fraction at 60 km/h vs 10 km/h", m[13]["chaotic_fraction"], "above",
                     m[12]["chaotic_fraction"], source=f"{m[13]['file']} vs {m[12]['file']}")], reading=reading),
        Claim("pad_stiffness_suppresses_chaos", "Fig. 21", DIAGRAMS[4].paper,
              [Check("chaotic fraction in the lower half of the stiffness range", m[21]["chaotic_fraction_low"],
                     "above", 0.0, source=m[21]["file"]),
               Check("chaotic fraction, upper half vs lower half", m[21]["chaotic_fraction_high"], "below",
                     m[21]["chaotic_fraction_low"], source=m[21]["file"])], reading=reading),
        Claim("disc_stiffness_suppresses_chaos", "Fig. 25", DIAGRAMS[5].paper,
              [Check("chaotic fraction in the lower half of the stiffness range", m[25]["chaotic_fraction_low"],
                     "above", 0.0, source=m[25]["file"]),
               Check("chaotic fraction, upper half vs lower half", m[25]["chaotic_fraction_high"], "below",
                     m[25]["chaotic_fraction_low"], source=m[25]["file"])], reading=reading),
    ]  # fmt: skip


# -- Lyapunov diagrams (Figures 5 and 14) ---------------------------------------------------


def lyapunov_grids(quick: bool) -> list[tuple[int, str, tuple[str, np.ndarray], tuple[str, np.ndarray]]]:
    """(figure, stem, first, second) of Figures 5 and 14: exponent against ``first`` for each of ``second``."""
    pressures = np.array([1000.0, 6000.0]) if quick else np.linspace(1000.0, 6000.0, 6)
    speeds = np.linspace(LOWEST_SPEED_KMH, 100.0, 6 if quick else 21)
    speeds14 = np.array([10.0, 60.0]) if quick else np.array([10.0, 20.0, 40.0, 60.0, 80.0, 100.0])
    return [(5, "fig05_lyapunov_vs_speed", ("speed", speeds), ("pressure", pressures)),
            (14, "fig14_lyapunov_vs_pressure", ("pressure", np.linspace(1000.0, 6000.0, 6 if quick else 11)),
             ("speed", speeds14))]  # fmt: skip


def lyapunov_diagrams(study) -> list[Claim]:
    params = BrakeParameters.preset("table1")
    kw = _settings(study.quick)
    fig5, fig14 = (brake_lyapunov_diagram(params, first, second, **kw)
                   for _, _, first, second in lyapunov_grids(study.quick))  # fmt: skip
    claims = []
    for number, stem, ds, text in (
        (5, "fig05_lyapunov_vs_speed", fig5, "Under different braking pressures the largest Lyapunov exponent is "
                                            "always greater than 0: the system is always chaotic."),
        (14, "fig14_lyapunov_vs_pressure", fig14, "At different braking speeds the maximum Lyapunov exponent is "
                                                  "greater than 0 and the system is chaotic."),
    ):  # fmt: skip
        name = study.write(ds, stem)
        study.figure(lyapunov_figure(ds, study.out / f"{stem}.png"))
        lam = xr.load_dataset(study.out / name, engine="h5netcdf")["largest_lyapunov"].values
        claims.append(Claim(
            f"lyapunov_positive_fig{number:02d}", f"Fig. {number}", text,
            [Check("smallest largest-exponent over the grid", float(np.nanmin(lam)), "above", 0.0, unit="1/s",
                   source=name),
             Check("fraction of grid points with a positive largest exponent", float(np.mean(lam > 0)), "above",
                   0.99, source=name)],
            reading="tangent method with the scaled norm of the brake descriptor (BRAKE.scale), after a transient and an "
                    "alignment time, from rest; speed from 1 km/h",
        ))  # fmt: skip
    return claims


def run_sweeps(study, tick) -> list[Claim]:
    """Every sweep figure of the study and its claims."""
    measures = {}
    for d in DIAGRAMS:
        measures[d.number] = bifurcation(study, d)
        tick()
    claims = bifurcation_claims(measures)
    claims += lyapunov_diagrams(study)
    tick()
    return claims


STEPS = len(DIAGRAMS) + 1
"""Progress steps of :func:`run_sweeps`."""
