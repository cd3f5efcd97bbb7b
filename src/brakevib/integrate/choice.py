"""Which integrator a run of a system uses: fixed-step RK4 (the paper's method) or the
adaptive stiff one (:mod:`.stiff`), decided in one place, :func:`choose_integrator`.

RK4 is stable for a decaying mode lambda while |lambda dt| stays inside its stability
region (about 2.78 on the real axis, 2.83 on the imaginary one). A stiff mode (a
regularised friction law at stick) forces a step far below what the motion needs; where
the largest stable RK4 step at the states a run visits falls below the system's default
step (:attr:`~brakevib.model.system.RunSettings.dt`) divided by :data:`STIFF_RATIO`,
``auto`` integrates adaptively instead, and says so (:attr:`Integrator.note`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable

import numpy as np

from ..errors import ParameterError
from . import stiff

if TYPE_CHECKING:
    from ..model.system import System

INTEGRATORS = ("auto", "rk4", "adaptive")
STIFF_RATIO = 10.0
"""``auto`` integrates adaptively where the stable RK4 step is below the system's default
step divided by this."""
ADAPTIVE_INTERVALS = 100
"""The adaptive runs' interval of the largest exponent alone defaults to the duration over
this many (the solver restarts at each, so short intervals cost)."""


@dataclass(frozen=True)
class Integrator:
    """How a run advances: ``rk4`` (fixed step ``dt``, the compiled kernels) or
    ``adaptive`` (:mod:`.stiff` at ``rtol``/``atol``, ``dt`` the interval of its output
    grid). ``stable_step`` is the estimated largest stable RK4 step (NaN: not
    estimated); ``note`` the one line a command prints about an automatic choice ("" for
    none). :meth:`state_segment` takes the arguments of
    :func:`~brakevib.integrate.rk4.rk4_segment` (the system in place of its kernel) and
    returns as it does; the tangent and two-trajectory segments of either integrator are
    picked in :mod:`brakevib.dynamics.lyapunov`."""

    name: str = "rk4"
    rtol: float = stiff.RTOL
    atol: float = stiff.ATOL
    stable_step: float = math.nan
    note: str = ""

    @property
    def adaptive(self) -> bool:
        return self.name == "adaptive"

    def interval(self, duration: float, dt: float, vectors: int = 1) -> int:
        """Grid steps between re-orthonormalisations (renormalisations) when none is given:
        10, or for the adaptive solver with one vector (the largest exponent)
        :data:`ADAPTIVE_INTERVALS` per duration. Several vectors keep 10 grid steps: the
        solver controls each vector's error relative to the largest entries, so a vector
        that contracts by more than about ln(1/rtol) e-folds within an interval is lost."""
        if self.adaptive and vectors == 1:
            return max(1, int(round(duration / ADAPTIVE_INTERVALS / dt)))
        return 10

    def state_segment(self, system, z, p, t0, dt, n_out, every, out, bound) -> int:
        if self.adaptive:
            return stiff.state_segment(system, z, p, t0, dt, n_out, every, out, bound, self.rtol, self.atol)
        from .rk4 import rk4_segment

        return rk4_segment(system.rhs, z, p, t0, dt, n_out, every, out, bound)

    def describe(self) -> dict:
        """What a result's attributes record of an adaptive integrator (nothing for RK4)."""
        if not self.adaptive:  # RK4's results read as they always have
            return {}
        out = {"integrator": self.name, "integrator_method": stiff.METHOD, "integrator_rtol": self.rtol,
               "integrator_atol": self.atol}  # fmt: skip
        if math.isfinite(self.stable_step):
            out["rk4_stable_step"] = self.stable_step
        return out


RK4 = Integrator()


def stable_step(system: System, p: np.ndarray, states: Iterable[np.ndarray]) -> tuple[float, complex]:
    """(the largest stable RK4 step, estimated as 2.78 / |lambda| for the fastest decaying
    mode lambda of the Jacobian at ``states``, and that lambda); (inf, 0) without one."""
    fastest = 0j
    for z in states:
        lam = np.linalg.eigvals(system.jac(0.0, z, p))
        lam = lam[lam.real <= 0]
        if lam.size and np.max(np.abs(lam)) > abs(fastest):
            fastest = complex(lam[np.argmax(np.abs(lam))])
    return (2.78 / abs(fastest) if fastest else math.inf), fastest


def choose_integrator(system: System, p: np.ndarray, states: Iterable[np.ndarray], dt: float,
                      requested: str | None = "auto", *, rtol: float | None = None) -> Integrator:  # fmt: skip
    """The integrator of a run of ``system`` at ``p`` visiting ``states`` (the start, the
    steady state...; :func:`brakevib.simulation.visited_states`) on steps (RK4) or a grid
    (adaptive) of ``dt``: ``requested`` ``rk4`` or ``adaptive`` as asked, ``auto`` (or
    None) adaptive where the stable RK4 step (:func:`stable_step`) is below
    ``system.settings.dt / STIFF_RATIO``, with a :attr:`~Integrator.note` saying so.
    Where RK4 is the choice, ``dt`` must be stable (:func:`~brakevib.integrate.check_step`
    raises :class:`~brakevib.errors.StepSizeError`)."""
    from . import check_step

    requested = requested or "auto"
    if requested not in INTEGRATORS:
        raise ParameterError(f"unknown integrator {requested!r}; known: {', '.join(INTEGRATORS)}")
    tol = {} if rtol is None else {"rtol": rtol}
    states = list(states)
    limit, lam = stable_step(system, p, states) if requested != "rk4" else (math.nan, 0j)
    if requested == "rk4" or (requested == "auto" and limit >= system.settings.dt / STIFF_RATIO):
        check_step(system, p, states, dt)
        return RK4
    if requested == "adaptive":
        return Integrator("adaptive", stable_step=limit, **tol)
    unit = f" {system.time_unit}" if system.time_unit else ""
    rate = f" {system.rate_unit}" if system.rate_unit else ""
    note = (f"brakevib: stiff: RK4 would need steps below {limit:.2g}{unit} (a mode of |lambda| = {abs(lam):.3g}{rate}); "
            f"integrating adaptively ({stiff.METHOD}, analytic Jacobian, rtol {tol.get('rtol', stiff.RTOL):g}); "
            "--integrator rk4 forces the fixed step")  # fmt: skip
    return Integrator("adaptive", stable_step=limit, note=note, **tol)
