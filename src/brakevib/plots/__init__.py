"""Every figure of the package, a module per kind of result; each function takes the
Dataset an analysis returns (or writes) and a path, and returns the path it wrote.

* :mod:`.run` -- a single run: time series, spectrum, phase plane; the paper's figures;
* :mod:`.dynamics` -- orbit (bifurcation) and Lyapunov diagrams, convergence of exponents;
* :mod:`.stability` -- stability maps and root loci;
* :mod:`.periodic` -- branches of cycles from continuation;
* :mod:`.stickslip` -- braking stops and the event/sgn/tanh convergence study;
* :mod:`.basins` -- basin fractions against a parameter with the branches, basin images.
* :mod:`.uq` -- the probability of instability under scatter: its map over two
  parameters, Sobol indices with intervals, the histogram of a critical value.

matplotlib is imported by these modules only, when a figure is drawn.
"""
