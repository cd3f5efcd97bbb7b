"""Analyses of simulated responses."""

from .signal import (
    DEFAULT_BAND,
    dominant_frequency,
    frequency_uncertainty,
    peak_excursion,
    phase_plane,
    settling_time,
    spectrum,
    steady_amplitude,
    stick_fraction,
    summary,
)

__all__ = [
    "DEFAULT_BAND", "dominant_frequency", "frequency_uncertainty", "peak_excursion", "phase_plane", "settling_time", "spectrum", "steady_amplitude",
    "stick_fraction", "summary",
]  # fmt: skip
