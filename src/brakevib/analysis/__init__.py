"""Analyses of simulated responses."""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".proportions": ("wilson_interval",),
    ".signal": ("DEFAULT_BAND", "dominant_frequency", "frequency_uncertainty", "peak_excursion", "phase_plane",
                "settling_time", "spectrum", "steady_amplitude", "stick_fraction", "summary"),
})  # fmt: skip

__all__ = [
    "DEFAULT_BAND", "dominant_frequency", "frequency_uncertainty", "peak_excursion", "phase_plane", "settling_time", "spectrum", "steady_amplitude",
    "stick_fraction", "summary", "wilson_interval",
]  # fmt: skip
