"""Errors a user can cause and fix. The CLI prints them as one line, never a traceback."""


class BrakevibError(Exception):
    """Bad input or a run that cannot go on; the message names the culprit."""


class ParameterError(BrakevibError, ValueError):
    """A parameter is unknown, of the wrong unit, or out of its physical range."""


class ConfigError(BrakevibError):
    """A configuration file cannot be read or holds an unknown or malformed entry."""


class DivergenceError(BrakevibError):
    """The integration ran away (NaN, inf, or a state beyond the divergence bound)."""

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time


class StepSizeError(BrakevibError):
    """The fixed step is too large for the explicit integrator to be stable."""


class UnsettledError(BrakevibError):
    """A run is still drifting (towards or away from its attractor) after the longest
    transient allowed, so its exponents would measure that drift, not the attractor."""

    def __init__(self, message: str, transient: float, drift: float):
        super().__init__(message)
        self.transient = transient
        self.drift = drift
