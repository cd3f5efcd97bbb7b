"""Stick-slip done right: Lyapunov exponents across the friction switches, stick-slip
cycles, braking stops (issue 7), on the event-driven integrator of
:mod:`brakevib.integrate.event` (re-exported here: :func:`integrate_events`, transitions
located on the step's interpolant, stick phases with the contact velocity held and the
friction force whatever holds it, up to mu_s N; :func:`saltation_matrix`, the jump of
tangent vectors at a transition, :mod:`brakevib.integrate.saltation`).

* :mod:`.lyapunov` -- largest exponent by tangent vectors with saltation matrices, and by
  two trajectories as the cross-check;
* :mod:`.reference` -- the belt's stick-slip cycle by a piecewise solution;
* :mod:`.cycle` -- period and amplitude of the final cycle of a run;
* :mod:`.braking` -- a braking stop, its energy books and spectrogram;
* :mod:`.convergence` -- event vs sgn (dt -> 0) vs tanh (eps -> 0) on the same cycle;
"""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    "..integrate.event": ("StickSlipRun", "Transition", "initial_modes", "integrate_events", "settle_modes", "switch_modes"),
    "..integrate.saltation": ("saltation_matrix",),
})  # fmt: skip

__all__ = ["StickSlipRun", "Transition", "initial_modes", "integrate_events", "saltation_matrix", "settle_modes",
           "switch_modes"]  # fmt: skip
