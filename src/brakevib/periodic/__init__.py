"""Periodic orbits: shooting, Floquet multipliers, continuation of limit-cycle branches,
stick-slip cycles included (issue 9).

* :mod:`.shooting` -- :func:`shoot`: Newton on the return map to a Poincare section, the
  monodromy from the tangent dynamics (:class:`SmoothFlow`: DOP853 variational
  equations; :class:`SlidingFlow`: the same with every friction contact held sliding,
  for smooth cycles up to and past grazing; :class:`EventFlow`: the event-driven
  stick-slip integrator with saltation matrices);
* :mod:`.floquet` -- multipliers, stability verdict, bifurcation test functions;
* :mod:`.continuation` -- pseudo-arclength continuation from a Hopf point or a found
  cycle, with folds, period doublings, torus bifurcations and grazing located;
* :mod:`.plots` -- the bifurcation diagram engineers read.
"""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".continuation": ("Branch", "ContinuationSettings", "Family", "SpecialPoint", "continue_cycle",
                      "continue_from_hopf", "continue_through_grazing", "continuation_settings", "cycle_flows", "family_of",
                      "steady_branch"),
    ".floquet": ("counts", "exponents", "is_stable", "multipliers"),
    ".shooting": ("ConvergenceError", "EventFlow", "PeriodicOrbit", "SlidingFlow", "SmoothFlow",
                  "guess_from_mode", "guess_from_simulation", "orbit_from", "shoot"),
})  # fmt: skip

__all__ = [
    "Branch", "ContinuationSettings", "ConvergenceError", "EventFlow", "Family", "PeriodicOrbit", "SlidingFlow",
    "SmoothFlow", "SpecialPoint", "continue_cycle", "continue_from_hopf", "continue_through_grazing",
    "continuation_settings", "counts", "cycle_flows", "exponents", "family_of",
    "guess_from_mode", "guess_from_simulation", "is_stable", "multipliers", "orbit_from", "shoot", "steady_branch",
]  # fmt: skip
