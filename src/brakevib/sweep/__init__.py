"""Parameter sweeps: one system run over a grid of parameter values.

* :mod:`.diagram` -- orbit (bifurcation) and Lyapunov diagrams of the brake, on the
  ensemble engine or one run per value (:func:`~.diagram.brake_bifurcation`,
  :func:`~.diagram.brake_lyapunov_diagram`);
* :mod:`.ensemble` -- the plain sweep of ``brakevib ensemble`` (maxima, RMS, exponents)
  into resumable Zarr stores (:func:`~.ensemble.ensemble_sweep`), of any system;
* :mod:`.events` -- the recorder of event-driven (stick-slip) runs for every sweep.
"""
