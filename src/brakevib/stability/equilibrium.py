"""Steady sliding: the equilibrium about which the stability analysis linearises.

Closed forms where the model has one (the brake's steady sliding of MODEL.md, the belt
oscillator, the mode-coupling oscillator), Newton's method on the right-hand side with
the analytic Jacobian for any other :class:`~brakevib.model.system.System` (and for the
brake's ``printed`` formulation, whose equilibrium differs from the consistent one).
"""

from __future__ import annotations

import numpy as np

from ..model.system import System, newton_equilibrium  # noqa: F401 (re-exported)


def steady_state(system: System, p: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray:
    """The steady (sliding) state of ``system`` at parameters ``p``: its closed form when
    it has one (:attr:`System.steady`), else Newton from ``guess``
    (:func:`~brakevib.model.system.newton_equilibrium`)."""
    return system.steady_state(p, guess)
