"""Linear stability of steady sliding: complex eigenvalue analysis, stability maps, the
onset of self-excited vibration and its nature.

Written against :class:`~brakevib.model.system.System`; :class:`BrakeProblem` adapts the
disc brake (parameters by name, speed in km/h). Layers: model -> stability -> cli.
"""

from .equilibrium import newton_equilibrium, steady_state
from .locus import locus_crossings, root_locus, track_eigenvalues
from .maps import stability_map
from .modes import ModalAnalysis, Mode, largest_real_part, modal_analysis
from .onset import Crossing, Nature, Onset, critical_value, onset_nature, refine_crossings
from .problem import BeltProblem, BrakeProblem, StabilityProblem, belt_far_states

__all__ = [
    "BeltProblem", "BrakeProblem", "Crossing", "ModalAnalysis", "Mode", "Nature", "Onset", "StabilityProblem",
    "belt_far_states",
    "critical_value", "largest_real_part", "modal_analysis", "newton_equilibrium", "onset_nature",
    "locus_crossings", "refine_crossings", "root_locus", "stability_map", "steady_state", "track_eigenvalues",
]  # fmt: skip
