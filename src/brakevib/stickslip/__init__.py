"""Stick-slip done right: event-driven friction switching, Lyapunov exponents across the
switches, braking stops (issue 7).

* :func:`integrate_events` -- event-driven integration of a contact system (the brake,
  the belt): transitions located on the step's interpolant, stick phases with the contact
  velocity held and the friction force whatever holds it (up to mu_s N);
* :func:`saltation_matrix` -- the jump of tangent vectors at a transition;
* :mod:`.lyapunov` -- largest exponent by tangent vectors with saltation matrices, and by
  two trajectories as the cross-check;
* :mod:`.reference` -- the belt's stick-slip cycle by a piecewise solution;
* :mod:`.cycle` -- period and amplitude of the final cycle of a run;
* :mod:`.braking` -- a braking stop, its energy books and spectrogram;
* :mod:`.convergence` -- event vs sgn (dt -> 0) vs tanh (eps -> 0) on the same cycle;
* :mod:`.sweeps` -- orbit and Lyapunov diagrams (every sweep) with the event treatment.
"""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".integrator": ("StickSlipRun", "Transition", "initial_modes", "integrate_events", "settle_modes", "switch_modes"),
    ".saltation": ("saltation_matrix",),
})  # fmt: skip

__all__ = ["StickSlipRun", "Transition", "initial_modes", "integrate_events", "saltation_matrix", "settle_modes",
           "switch_modes"]  # fmt: skip
