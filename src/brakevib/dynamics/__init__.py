"""Nonlinear dynamics of any :class:`~brakevib.model.system.System`: Lyapunov exponents
(:mod:`.lyapunov`), orbit diagrams and Poincare sections (:mod:`.orbit`), regimes of
motion (:mod:`.regimes`). Nothing here knows the brake's equations."""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".lyapunov": ("LyapunovResult", "largest_lyapunov", "lyapunov_spectrum", "two_trajectory"),
    ".orbit": ("OrbitSettings", "Section", "lyapunov_diagram", "orbit_diagram", "record_orbit"),
    ".regimes": ("REGIMES", "Regime", "RegimeRule", "classify"),
})  # fmt: skip

__all__ = [
    "LyapunovResult", "OrbitSettings", "REGIMES", "Regime", "RegimeRule", "Section", "classify", "largest_lyapunov",
    "lyapunov_diagram", "lyapunov_spectrum", "orbit_diagram", "record_orbit", "two_trajectory",
]  # fmt: skip
