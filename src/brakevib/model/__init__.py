"""The dynamical systems the package knows, by name.

:data:`SYSTEMS` maps a name to a :class:`~brakevib.model.system.System`; every algorithm
(integration, Lyapunov exponents, orbit diagrams, regimes) takes one of these, and the CLI
picks one with ``--system NAME``. :data:`RUN_SETTINGS` holds, per system, a step and
times that resolve its dynamics and a default initial state.

Adding a system of your own
---------------------------
1. Write the right-hand side and its analytic Jacobian as plain functions on arrays and
   compile them with the decorators of :mod:`brakevib.model.system`::

       from brakevib.model.system import System, rhs_kernel, jacobian_kernel

       @rhs_kernel
       def duffing_rhs(t, z, p, dz):          # p = (delta, alpha, beta)
           dz[0] = z[1]
           dz[1] = -p[0] * z[1] - p[1] * z[0] - p[2] * z[0] ** 3

       @jacobian_kernel
       def duffing_jacobian(t, z, p, J):
           J[0, 0] = 0.0; J[0, 1] = 1.0
           J[1, 0] = -p[1] - 3.0 * p[2] * z[0] ** 2; J[1, 1] = -p[0]

   Both must be free of Python objects (numba ``nopython``); write every entry of ``J``.
2. Describe it: ``DUFFING = System(name="duffing", state_names=("q", "dq"), ...,
   parameter_names=("delta", "alpha", "beta"), defaults=(0.1, -1.0, 1.0),
   rhs=duffing_rhs, jacobian=duffing_jacobian)``.
3. Register it (optional, for the CLI): ``SYSTEMS["duffing"] = DUFFING`` and
   ``RUN_SETTINGS["duffing"] = RunSettings(dt=0.01, duration=500, transient=100,
   initial=(0.1, 0.0))``. Put the module in ``brakevib/model`` and the two lines below to
   make it a built-in.

The compiled integrators take the kernels as first-class function arguments, so a new
system needs no new integrator code and nothing is recompiled but its own two kernels.
See ``docs/systems.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .._lazy import lazy_exports
from ..errors import ParameterError

_export, _exported = lazy_exports(globals(), {
    ".belt": ("BELT",), ".brake": ("BRAKE",), ".lorenz": ("LORENZ",), ".rossler": ("ROSSLER",), ".system": ("System",),
})  # fmt: skip


@dataclass(frozen=True)
class RunSettings:
    """How to run a system by default: RK4 step ``dt``, ``duration`` of the recorded part,
    ``transient`` discarded before it (all in the system's time unit), the ``initial``
    state, and the ``coordinate`` an orbit diagram samples."""

    dt: float
    duration: float
    transient: float
    initial: tuple[float, ...]
    coordinate: str


_BUILTIN = {"brake": "BRAKE", "belt": "BELT", "lorenz": "LORENZ", "rossler": "ROSSLER"}


def _systems() -> dict[str, System]:
    """``SYSTEMS``, the built-in systems by name, made on first use (a system's module
    loads numba); a system registered in it stays there."""
    global SYSTEMS
    if "SYSTEMS" not in globals():
        SYSTEMS = {name: _export(attribute) for name, attribute in _BUILTIN.items()}
    return SYSTEMS


def __getattr__(name: str):
    return _systems() if name == "SYSTEMS" else _export(name)


def __dir__() -> list[str]:
    return sorted(set(_exported()) | {"SYSTEMS"})


RUN_SETTINGS: dict[str, RunSettings] = {
    # 1e-5 s resolves the pads' 2.7 kHz normal mode with RK4; 0.5 s lets the load step settle
    "brake": RunSettings(dt=1e-5, duration=1.0, transient=0.5, initial=(0.0,) * 12, coordinate="x2"),
    # the belt defaults (m = k = 1) have a period of about 2 pi
    "belt": RunSettings(dt=1e-3, duration=300.0, transient=200.0, initial=(0.0, 0.0), coordinate="q"),
    "lorenz": RunSettings(dt=0.01, duration=1000.0, transient=50.0, initial=(1.0, 1.0, 1.0), coordinate="z"),
    "rossler": RunSettings(dt=0.02, duration=2000.0, transient=200.0, initial=(1.0, 1.0, 0.0), coordinate="x"),
}


def get_system(name: str) -> System:
    """The built-in system ``name``; an unknown name raises :class:`ParameterError`."""
    systems = _systems()
    try:
        return systems[name]
    except KeyError:
        raise ParameterError(f"unknown system {name!r}; known: {', '.join(systems)}") from None


__all__ = ["BELT", "BRAKE", "LORENZ", "ROSSLER", "RUN_SETTINGS", "RunSettings", "SYSTEMS", "System", "get_system"]
