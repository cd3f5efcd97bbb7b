"""The interactive explorer: ``brakevib explore`` serves a Bokeh page in which the brake's
parameters are sliders and fields and its friction law and treatment are selectors, and
every change re-runs a short simulation, its spectrum and phase plane, and the complex
eigenvalue analysis of steady sliding.

:func:`evaluate` is the computation behind one update (no Bokeh in it); :func:`serve`
runs the Bokeh server.
"""

from .._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(globals(), {
    ".app": ("CHOICES", "CONTROLS", "Choice", "Control", "Evaluation", "default_values", "evaluate", "friction_from",
             "make_document", "parse_inputs", "serve"),
})  # fmt: skip

__all__ = ["CHOICES", "CONTROLS", "Choice", "Control", "Evaluation", "default_values", "evaluate", "friction_from",
           "make_document", "parse_inputs", "serve"]  # fmt: skip
