"""The one interface every dynamical system of the package offers to the algorithms.

A :class:`System` is data: names and units of its states, the names of the entries of
its packed parameter vector, and two compiled kernels on plain arrays:

1. ``rhs(t, z, p, dz)`` writes dz/dt for state ``z`` at time ``t`` with parameter
   vector ``p`` into ``dz``;
2. ``jacobian(t, z, p, J)`` writes the analytic Jacobian d(dz/dt)/dz into ``J``.

Both are compiled with :data:`RHS_SIGNATURE` / :data:`JACOBIAN_SIGNATURE` (use
:func:`rhs_kernel` and :func:`jacobian_kernel` as decorators), so integrators compiled
once, and cached on disk, take any system as a first-class function argument.

3. Kernels are compiled, or loaded from numba's disk cache, on first use, not at import
   (:func:`compiled_on_first_use`): a command pays only for the kernels it runs, and
   says once on a terminal when it has to compile.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numba as nb
import numpy as np
from numba import types
from numba.core.compiler_lock import global_compiler_lock

from ..errors import ParameterError

RHS_SIGNATURE = types.void(types.float64, types.float64[::1], types.float64[::1], types.float64[::1])
JACOBIAN_SIGNATURE = types.void(types.float64, types.float64[::1], types.float64[::1], types.float64[:, ::1])
RhsType = types.FunctionType(RHS_SIGNATURE)
JacobianType = types.FunctionType(JACOBIAN_SIGNATURE)


_FIRST_USE = ("_compile_for_args", "get_compile_result", "get_call_template")
_TOLD = "BRAKEVIB_SAID_COMPILING"


def compiled_on_first_use(signature, **options) -> Callable:
    """``numba.njit(signature, cache=True, **options)``, except that the kernel is compiled
    (or loaded from the disk cache) when it is first called or passed to another kernel,
    not when its module is imported. As with an explicit signature, only ``signature`` is
    ever compiled, so the machine code, and every result, is the same."""

    def decorate(func: Callable) -> Callable:
        dispatcher = nb.njit(cache=True, **options)(func)

        def first_use(name: str) -> Callable:
            def compile_declared(*args, **kws):
                # numba's own lock: threads calling a kernel at once compile it once
                with global_compiler_lock:
                    if dispatcher._can_compile:
                        if not is_cached(dispatcher, signature):
                            _tell_compiling()
                        dispatcher.compile(signature)
                        dispatcher.disable_compile()
                        for hook in _FIRST_USE:
                            dispatcher.__dict__.pop(hook, None)
                # numba calls what _compile_for_args returns with the arguments
                return dispatcher if name == "_compile_for_args" else getattr(dispatcher, name)(*args, **kws)

            return compile_declared

        for hook in _FIRST_USE:
            setattr(dispatcher, hook, first_use(hook))
        dispatcher.declared_signature = signature
        return dispatcher

    return decorate


def compile_elsewhere(module: str, name: str):
    """Compile the :func:`compiled_on_first_use` kernel ``module.name`` into the disk
    cache in a process of its own (numba compiles one function at a time per process),
    so that this one can compile or run another meanwhile; ``wait()`` the returned
    process before the kernel's first use. None when the cache holds it already."""
    import importlib
    import subprocess

    kernel = getattr(importlib.import_module(module), name)
    if not kernel._can_compile or is_cached(kernel, kernel.declared_signature):
        return None
    _tell_compiling()
    code = f"import {module} as m; m.{name}.get_compile_result(m.{name}.declared_signature)"
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def is_cached(dispatcher, signature) -> bool:
    """Whether numba's disk cache holds ``dispatcher`` compiled for ``signature`` (reads
    the cache's index only)."""
    cache = dispatcher._cache
    try:
        index = cache._cache_file._load_index()
        return cache._index_key(signature, dispatcher.targetctx.codegen()) in index
    except Exception:  # no cache (a read-only install) or another numba: say nothing
        return True


def _tell_compiling() -> None:
    # once per command (the processes it starts afterwards, pools and compile_elsewhere,
    # inherit the mark), and, as the progress displays, only on a terminal: piped, an
    # error stays the one line on stderr
    if not os.environ.get(_TOLD) and sys.stderr.isatty():
        os.environ[_TOLD] = "1"
        print("compiling kernels, once per install...", file=sys.stderr, flush=True)


def rhs_kernel(func: Callable) -> Callable:
    """Compile ``func(t, z, p, dz)`` as a right-hand side that every integrator accepts."""
    return compiled_on_first_use(RHS_SIGNATURE)(func)


def jacobian_kernel(func: Callable) -> Callable:
    """Compile ``func(t, z, p, J)`` as an analytic Jacobian that every integrator accepts."""
    return compiled_on_first_use(JACOBIAN_SIGNATURE)(func)


LANES = 8
"""Trajectories side by side in the ensemble kernels' blocks (:mod:`brakevib.ensemble`)."""


@nb.njit(inline="always")
def lane_value(w, row, j):
    """Entry ``row`` of trajectory ``j`` in a block workspace: a flat array of rows of
    :data:`LANES` values, trajectories innermost. The row length is a compile-time
    constant, so equations written with it vectorise across the trajectories of a block."""
    return w[row * LANES + j]


@dataclass(frozen=True)
class System:
    """A first-order system dz/dt = f(t, z; p) with its analytic Jacobian.

    ``parameter_names`` lists the entries of the packed parameter vector in order and
    ``defaults`` their default values; :meth:`pack` builds a vector from names.
    ``parameter_units`` gives their SI units as pint reads them (empty: all dimensionless)
    and ``sliding_speed`` names the parameter that is the speed of sliding contact, which
    the CLI sets with ``--speed`` ("" for a system without one).
    """

    name: str
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    state_long_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    defaults: tuple[float, ...]
    rhs: Callable = field(repr=False)
    jacobian: Callable = field(repr=False)
    description: str = ""
    parameter_units: tuple[str, ...] = ()
    sliding_speed: str = ""

    @property
    def dimension(self) -> int:
        return len(self.state_names)

    def pack(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Parameter vector with ``values`` (by name) over the defaults."""
        values = dict(values or {})
        unknown = sorted(set(values) - set(self.parameter_names))
        if unknown:
            raise ParameterError(
                f"unknown parameter {unknown[0]!r} for system {self.name!r}; known: {', '.join(self.parameter_names)}"
            )
        return np.array([float(values.get(n, d)) for n, d in zip(self.parameter_names, self.defaults)])

    def parameter_unit(self, name: str) -> str:
        """The SI unit of parameter ``name`` ("" when dimensionless or not stated)."""
        return dict(zip(self.parameter_names, self.parameter_units)).get(name, "")

    def f(self, t: float, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """dz/dt as a new array (for Python callers: scipy, tests)."""
        dz = np.empty(self.dimension)
        self.rhs(float(t), np.ascontiguousarray(z, dtype=float), p, dz)
        return dz

    def jac(self, t: float, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The Jacobian as a new array."""
        J = np.zeros((self.dimension, self.dimension))
        self.jacobian(float(t), np.ascontiguousarray(z, dtype=float), p, J)
        return J
