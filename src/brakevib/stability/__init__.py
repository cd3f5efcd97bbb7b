"""Linear stability of steady sliding: complex eigenvalue analysis, stability maps, the
onset of self-excited vibration and its nature.

Written against :class:`~brakevib.model.system.System` (:class:`StabilityProblem`: any
system through its descriptor, parameters by name in their user units). Layers: model ->
stability -> cli.
"""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".equilibrium": ("newton_equilibrium", "steady_state"),
    ".locus": ("locus_crossings", "root_locus", "track_eigenvalues"),
    ".maps": ("stability_map",),
    ".modes": ("ModalAnalysis", "Mode", "largest_real_part", "modal_analysis"),
    ".onset": ("Crossing", "Nature", "Onset", "critical_value", "onset_nature", "refine_crossings"),
    ".problem": ("BeltProblem", "BrakeProblem", "StabilityProblem", "sliding_margin", "sliding_velocities"),
})  # fmt: skip

__all__ = [
    "BeltProblem", "BrakeProblem", "Crossing", "ModalAnalysis", "Mode", "Nature", "Onset", "StabilityProblem",
    "sliding_margin", "sliding_velocities",
    "critical_value", "largest_real_part", "modal_analysis", "newton_equilibrium", "onset_nature",
    "locus_crossings", "refine_crossings", "root_locus", "stability_map", "steady_state", "track_eigenvalues",
]  # fmt: skip
