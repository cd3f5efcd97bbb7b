"""The interactive explorer: ``brakevib explore`` serves a Bokeh page in which the brake's
parameters are sliders and fields, and every change re-runs a short simulation, its
spectrum and phase plane, and the complex eigenvalue analysis of steady sliding.

:func:`evaluate` is the computation behind one update (no Bokeh in it); :func:`serve`
runs the Bokeh server.
"""

from .app import CONTROLS, Control, Evaluation, evaluate, make_document, parse_inputs, serve

__all__ = ["CONTROLS", "Control", "Evaluation", "evaluate", "make_document", "parse_inputs", "serve"]
