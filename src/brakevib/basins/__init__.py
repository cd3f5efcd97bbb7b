"""Basins of attraction: which disturbance of steady sliding leads where, and how likely.

* :mod:`.sampling`: initial states (uniform in a box of states, Gaussian around steady
  sliding in the scaled norm, or a disc in the least stable mode's plane), :class:`Sampler`;
* :mod:`.attractors`: the attractor each trajectory reaches (steady, periodic, stick-slip,
  quasiperiodic, chaotic, divergent, or undetermined), grouping, Wilson intervals of the
  fractions, matching across a swept parameter;
* :mod:`.run`: the passes on the ensemble engine (:func:`identify`), the whole sweep as a
  Dataset (:func:`basins`) and its JSON (:func:`summary`);
* :mod:`.critical`: the critical disturbance, the smallest one that leaves steady
  sliding's basin (:func:`critical_disturbance`);
* :mod:`.cycles`: the unstable cycle that bounds that basin (:func:`unstable_cycle`);
* :mod:`.branches`: what the figure draws from continuation (Hopf point, branches, folds);
* :mod:`.store`: the resumable store of a basin run (:func:`open_basins`).
"""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".sampling": ("Sampler", "default_sampler", "parse_box", "sample_states"),
    ".attractors": ("KINDS", "Attractor", "Members", "group", "match", "wilson_interval"),
    ".run": ("BasinSettings", "Runner", "basin_settings", "basins", "identify", "summary"),
    ".critical": ("Critical", "critical_disturbance", "critical_disturbances", "search_directions"),
    ".cycles": ("unstable_cycle",),
})  # fmt: skip

__all__ = ["KINDS", "Attractor", "BasinSettings", "Critical", "Members", "Runner", "Sampler", "basin_settings",
           "basins", "critical_disturbance", "critical_disturbances", "default_sampler", "group", "identify", "match",
           "parse_box", "sample_states", "search_directions", "summary", "unstable_cycle", "wilson_interval"]  # fmt: skip
