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
from typing import Any, Callable, Mapping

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


NO_REFCOUNT = {"_nrt": False}
"""numba options of a compiled function that allocates no array and returns none: it is
compiled without numba's reference counting. Every array a counting function binds,
slices or takes from a tuple costs an atomic increment and decrement; in the switching
step's helpers, called dozens of times per step on arrays of a dozen entries, those took
more time than the arithmetic. The arithmetic, and every result, is the same. A function
so compiled that allocates fails to compile (numba: "NRT required")."""


def compile_kernel(signature, func: Callable | None, options: dict) -> Callable:
    """:func:`compiled_on_first_use` of ``func`` with ``signature`` and numba's
    ``options``, or the decorator that does it (``func`` None)."""
    decorate = compiled_on_first_use(signature, **options)
    return decorate if func is None else decorate(func)


def rhs_kernel(func: Callable | None = None, /, **options) -> Callable:
    """Compile ``func(t, z, p, dz)`` as a right-hand side that every integrator accepts
    (``options``: numba's, e.g. ``**NO_REFCOUNT``; then ``@rhs_kernel(**options)``)."""
    return compile_kernel(RHS_SIGNATURE, func, options)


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
class RunSettings:
    """How to run a system by default, in its time unit: the fixed ``dt`` of RK4, the
    ``transient`` an analysis discards and the ``duration`` it records after it (Lyapunov
    exponents, orbit diagrams, ensembles), the ``initial`` state (empty: 0.1 in the first
    state, zero elsewhere), the ``coordinate`` an orbit diagram samples, and for a plain
    run (``simulate``) its whole length ``span`` and output ``sample_rate`` (None: every
    step). ``window`` is the time a periodic-orbit search simulates to find a first
    return (several periods), ``amplitude`` the size of a Hopf-mode guess in
    ``coordinate``. ``align`` is the time an orbit diagram's Lyapunov direction evolves
    uncounted before its exponent (``bifurcation --lyapunov``).

    A plain run's ``span`` is its whole length from the start, nothing discarded; an
    analysis runs ``transient`` and then records ``duration`` (``span`` defaults to
    their sum). These are the only run defaults: every command reads them here
    (:attr:`System.settings`)."""

    dt: float = 0.01
    duration: float = 100.0
    transient: float = 0.0
    initial: tuple[float, ...] = ()
    coordinate: str = ""
    span: float | None = None
    sample_rate: float | None = None
    window: float | None = None
    amplitude: float = 0.1
    ensemble: tuple[float, float, float] | None = None
    """(dt, duration, transient) of a plain ensemble sweep (``brakevib ensemble``, whose
    duration includes the transient); None: ``dt``, ``transient + duration``, ``transient``."""
    basins: tuple[float, float, float, float] | None = None
    """(dt, duration, transient, max_duration) of a basin-of-attraction run (``brakevib
    basins``: each initial state runs ``duration``, transient included; one that has not
    settled goes on up to ``max_duration``); None: the ensemble's (dt, duration,
    transient) and four times the duration."""
    disturbance: float | None = None
    """The size, in the scaled norm (:meth:`System.scale`), of the disturbances a basin
    run samples by default around steady sliding; None: ``amplitude``."""
    disturbance_kind: str = "around"
    """How a basin run draws its disturbances by default (``brakevib basins`` with neither
    ``--box`` nor ``--around``): ``around``, Gaussian in every state of RMS size
    ``disturbance``, or ``mode``, uniform in the disc of radius ``disturbance`` in the
    plane of steady sliding's least stable mode (:mod:`brakevib.basins.sampling`)."""
    align: float = 0.0
    summarised: tuple[str, ...] = ()
    """The states a run's summary reports (``simulate``: final state, amplitude,
    spectrum, settling time); empty: every state."""
    atol: float = 1e-12
    """Absolute tolerance of the adaptive integrators (event-driven, DOP853) of a plain run,
    in the states' units."""


@dataclass(frozen=True)
class Recorded:
    """What a run of a system records beside its states at a parameter vector
    (:attr:`System.recorded`): ``derived`` variables, ``(times, states) -> {name: (values,
    attrs)}`` (sliding velocities, a disc speed); ``sliding``, the derived sliding
    velocity of each contact (its stick fraction); ``attrs``, facts of the run (a stop
    time); ``breakpoints``, times where the right-hand side has a kink in t, where the
    event-driven integrator stops and the switching RK4 step is split."""

    derived: Callable | None = None
    sliding: tuple[str, ...] = ()
    attrs: Mapping[str, Any] = field(default_factory=dict)
    breakpoints: tuple[float, ...] = ()


@dataclass(frozen=True)
class FastPath:
    """A system's own compiled ensemble kernels (optional): ``module`` and the names of
    its ``plain`` and ``tangent`` (Lyapunov) entry points, with the signature of
    :mod:`brakevib.ensemble.kernel`'s blocks; imported on first use."""

    module: str
    plain: str
    tangent: str = ""
    switching: str = ""
    """Its kernel for stick/slip switching runs (the signature of
    :func:`brakevib.ensemble.kernel.contact_ensemble`, without Lyapunov exponents); empty:
    they run on ``contact_ensemble``."""
    switching_tangent: str = ""
    """Its kernel for stick/slip switching runs with the tangent method (same signature);
    empty: they run on ``contact_ensemble``."""

    def kernel(self, tangent: bool = False) -> Callable | None:
        import importlib

        name = self.tangent if tangent else self.plain
        return getattr(importlib.import_module(self.module), name) if name else None

    def switching_kernel(self, tangent: bool = False) -> Callable | None:
        import importlib

        name = self.switching_tangent if tangent else self.switching
        return getattr(importlib.import_module(self.module), name) if name else None


def pack_parameters(system_name: str, names: tuple[str, ...], defaults: tuple[float, ...],
                    values: Mapping[str, float] | None = None) -> np.ndarray:  # fmt: skip
    """The packed vector of parameters ``names`` with ``values`` (by name) over ``defaults``;
    an unknown name raises :class:`ParameterError`."""
    values = dict(values or {})
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ParameterError(f"unknown parameter {unknown[0]!r} for system {system_name!r}; known: {', '.join(names)}")
    return np.array([float(values.get(n, d)) for n, d in zip(names, defaults)])


@dataclass(frozen=True)
class System:
    """A first-order system dz/dt = f(t, z; p) with its analytic Jacobian, and everything
    an algorithm may ask of it. Only the first eight fields are required; every other one
    has a default, so a minimal system is its kernels and names.

    What the algorithms ask, numbered once:

    1. ``state_names`` / ``state_units`` / ``state_long_names``: the state z;
    2. ``parameter_names`` / ``defaults`` (SI) / ``parameter_units`` (pint's spelling,
       empty: dimensionless) / ``parameter_long_names``: the packed vector p
       (:meth:`pack`), which may carry a ``tail`` of data after the named parameters
       (:attr:`parameter_size` entries in all);
    3. ``rhs`` / ``jacobian``: the compiled kernels (module docstring);
    4. ``time_unit``: "s" for a physical system, "" for a dimensionless one; rates are
       per that unit (:attr:`rate_unit`);
    5. ``run``: default run settings (:class:`RunSettings`, :attr:`settings`);
    6. ``quantities``: what a user may set and vary beyond the bare parameters, with user
       units, aliases and bounds (:class:`~brakevib.model.quantity.Quantity`,
       :meth:`quantity`); ``sliding_speed`` names the quantity ``--speed`` sets;
       ``resolve`` gives on demand those too many to list (a matrix model's matrix
       entries), which live in the packed vector's tail (:attr:`Quantity.tail`: only
       ``build`` and :meth:`write` write them; :meth:`read` reads any quantity from a
       vector);
    7. ``build``: the parameter vector from user values (:meth:`vector`): validation,
       presets, a friction law, a formulation (default: :meth:`pack` of the values);
    8. ``steady``: the steady (sliding) state at p in closed form (default: Newton,
       :meth:`steady_state`); ``far_states``: starts far from it for the nature of an
       onset (default: the zero state);
    9. ``state_scale``: per-state scales of the norm of Lyapunov distances at p
       (:meth:`scale`, default ones);
    10. ``contacts``: its friction contacts for the event-driven treatment
        (:class:`~brakevib.model.contacts.ContactSystem`), None without any;
    11. ``fast_path``: its own compiled ensemble kernels (:class:`FastPath`), None to run
        ensembles on the generic kernels with ``rhs`` / ``jacobian``;
    12. ``presets`` / ``formulations``: names ``build`` accepts, for help and errors.
    13. ``recorded``: what a run records beside its states (:class:`Recorded`: derived
        variables such as sliding velocities, facts such as a stop time, kinks in time).
    14. ``energy``: its mechanical energy, ``(p, states (..., dimension)) -> (kinetic,
        potential)`` [J], which the energy books of an event-driven run close with
        (:func:`brakevib.stickslip.braking.energy_books`); None: no books.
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
    time_unit: str = ""
    parameter_long_names: tuple[str, ...] = ()
    run: RunSettings | None = None
    quantities: tuple = ()
    build: Callable | None = field(default=None, repr=False)
    steady: Callable | None = field(default=None, repr=False)
    far_states: Callable | None = field(default=None, repr=False)
    state_scale: Callable | None = field(default=None, repr=False)
    contacts: Any = field(default=None, repr=False, compare=False)
    fast_path: FastPath | None = None
    presets: tuple[str, ...] = ()
    formulations: tuple[str, ...] = ()
    origin: str = field(default="", compare=False)
    """How :func:`brakevib.model.get_system` was asked for it (``brake``,
    ``path/to/file.py:NAME``): what another process, a spawned worker or a store's
    reader, passes to ``get_system`` to get it back (:attr:`spec`)."""
    recorded: Callable | None = field(default=None, repr=False)
    """``p -> Recorded``: what a run records beside the states (:class:`Recorded`,
    :meth:`record`); None: the states only."""
    tail: np.ndarray | None = field(default=None, repr=False, compare=False)
    """Data the packed vector carries after its named parameters, which :meth:`pack`
    appends (a matrix model's matrices, :mod:`brakevib.model.matrix.layout`); None: the
    vector is the named parameters (:attr:`parameter_size`)."""
    energy: Callable | None = field(default=None, repr=False)
    """``(p, states) -> (kinetic, potential)`` [J] along states (..., dimension) (14)."""
    resolve: Callable | None = field(default=None, repr=False, compare=False)
    """``name -> Quantity | None``: the quantities not in ``quantities``, resolved by name
    on demand (6; a matrix model's entries, :mod:`brakevib.model.matrix.entries`), None
    for a name it does not know; its ``hint`` says what it knows, its ``read(q, p)``
    reads one of them from a packed vector and ``write(p, {name: value})`` writes some
    (:meth:`read`, :meth:`write`)."""
    set_by_options: Mapping[str, str] = field(default_factory=dict, compare=False)
    """Packed parameters the builder's options set, not values (6): name -> the options
    that set it (``{"eps": "--friction-law, --eps"}``). :meth:`quantity` refuses them
    naming those options, :meth:`quantity_names` leaves them out."""

    def __post_init__(self):
        if self.contacts is not None:  # the contacts describe this system
            object.__setattr__(self.contacts, "system", self)

    @property
    def dimension(self) -> int:
        return len(self.state_names)

    @property
    def parameter_size(self) -> int:
        """The length of the packed vectors :meth:`pack` and :meth:`vector` give: the named
        parameters and the :attr:`tail` after them."""
        return len(self.parameter_names) + (0 if self.tail is None else len(self.tail))

    @property
    def spec(self) -> str:
        """What :func:`brakevib.model.get_system` takes to give this system back."""
        return self.origin or self.name

    # -- 1, 2, 4: names and units ---------------------------------------------------------

    def pack(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Parameter vector with ``values`` (by name) over the defaults, the :attr:`tail`
        after them."""
        p = pack_parameters(self.name, self.parameter_names, self.defaults, values)
        return p if self.tail is None else np.concatenate([p, self.tail])

    def parameter_unit(self, name: str) -> str:
        """The SI unit of parameter ``name`` ("" when dimensionless or not stated)."""
        return dict(zip(self.parameter_names, self.parameter_units)).get(name, "")

    def state_unit(self, name: str) -> str:
        """The unit of state ``name``."""
        return dict(zip(self.state_names, self.state_units)).get(name, "")

    @property
    def rate_unit(self) -> str:
        """The unit of rates (eigenvalue real parts, Lyapunov exponents): "1/s", or "" for
        a dimensionless time."""
        return f"1/{self.time_unit}" if self.time_unit else ""

    @property
    def frequency_unit(self) -> str:
        """The unit of frequencies: "Hz", or "" for a dimensionless time."""
        return "Hz" if self.time_unit == "s" else (f"1/{self.time_unit}" if self.time_unit else "")

    # -- 5: run settings ----------------------------------------------------------------

    @property
    def settings(self) -> RunSettings:
        """The run settings with every default filled in (initial state, coordinate)."""
        import dataclasses

        run = self.run or RunSettings()
        initial = run.initial or (0.1,) + (0.0,) * (self.dimension - 1)
        settings = dataclasses.replace(run, initial=tuple(initial), coordinate=run.coordinate or self.state_names[0],
                                       span=run.duration + run.transient if run.span is None else run.span,
                                       window=run.window if run.window is not None else run.duration,
                                       ensemble=run.ensemble or (run.dt, run.transient + run.duration, run.transient))  # fmt: skip
        ensemble = settings.ensemble
        return dataclasses.replace(settings, basins=run.basins or ensemble + (4.0 * ensemble[1],),
                                   disturbance=run.amplitude if run.disturbance is None else run.disturbance)

    # -- 6, 7: quantities and parameter vectors -------------------------------------------

    def quantity(self, name: str):
        """The :class:`~brakevib.model.quantity.Quantity` users call ``name``: a declared
        quantity or alias, else the packed parameter of that name (SI); anything else
        raises :class:`ParameterError` listing what is known."""
        from .quantity import Quantity

        for q in self.quantities:
            if name == q.name or name in q.aliases:
                return q
        if name in self.set_by_options:
            raise ParameterError(f"{name} of system {self.name!r} is set by its options ({self.set_by_options[name]}), "
                                 "not as a value")  # fmt: skip
        if name in self.parameter_names:
            i = self.parameter_names.index(name)
            long = self.parameter_long_names[i] if i < len(self.parameter_long_names) else ""
            return Quantity(name, unit=self.parameter_unit(name), long_name=long or name)
        found = None if self.resolve is None else self.resolve(name)
        if found is not None:
            return found
        hint = getattr(self.resolve, "hint", "")
        raise ParameterError(f"unknown parameter {name!r} for system {self.name!r}; known: "
                             f"{', '.join(self.quantity_names())}{' ' + hint if hint else ''}")  # fmt: skip

    def write(self, p: np.ndarray, quantity, si_value: float) -> np.ndarray:
        """The packed vector ``p`` with ``quantity`` (a Quantity or its name) set to
        ``si_value``, checked against its bounds: its fields set in a copy, or for a
        quantity of the tail the vector :attr:`resolve` writes. What the builder derives
        from values (a friction law's checks) is not redone: set what it packs as given."""
        q = self.quantity(quantity) if isinstance(quantity, str) else quantity
        value = q.check(float(si_value))
        if q.tail:
            return self.resolve.write(np.asarray(p, dtype=float), {q.name: value})
        out = np.array(p, dtype=float)
        out[[self.parameter_names.index(f) for f in q.fields]] = value
        return out

    def read(self, quantity, p: np.ndarray) -> float:
        """The SI value of ``quantity`` (a :class:`~brakevib.model.quantity.Quantity` or
        its name) in the packed vector ``p``: its first field, or for a quantity of the
        tail what :attr:`resolve` reads."""
        q = self.quantity(quantity) if isinstance(quantity, str) else quantity
        if q.tail:
            return float(self.resolve.read(q, p))
        return float(p[self.parameter_names.index(q.fields[0])])

    def quantity_names(self) -> tuple[str, ...]:
        """Every name :meth:`quantity` knows: declared quantities first, then the packed
        parameters they do not cover (but those :attr:`set_by_options`)."""
        declared = tuple(q.name for q in self.quantities)
        return declared + tuple(n for n in self.parameter_names if n not in declared and n not in self.set_by_options)

    def vector(self, values: Mapping[str, float] | None = None, **options) -> np.ndarray:
        """The parameter vector for ``values`` (SI, by quantity name) and the ``options``
        :attr:`build` takes (``friction``, ``formulation``, ``preset``): ``build`` when the
        system has one, else each quantity's packed fields over the defaults."""
        if self.build is not None:
            return self.build(dict(values or {}), **options)
        given = {k: v for k, v in options.items() if v is not None}
        if given:
            raise ParameterError(f"{', '.join(sorted(given))}: not a choice of system {self.name!r}")
        packed: dict[str, float] = {}
        for name, value in (values or {}).items():
            q = self.quantity(name)
            for target in q.fields:
                packed[target] = q.check(float(value))
        return self.pack(packed)

    def record(self, p: np.ndarray) -> Recorded:
        """What a run at ``p`` records beside the states (:attr:`recorded`)."""
        return Recorded() if self.recorded is None else self.recorded(p)

    # -- 8, 9: steady state, norm scale --------------------------------------------------

    def steady_state(self, p: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray:
        """The steady (sliding) state at ``p``: the closed form :attr:`steady` when the
        system has one and no ``guess`` is given, else Newton from ``guess`` (zero)."""
        if self.steady is not None and guess is None:
            return np.asarray(self.steady(np.asarray(p, dtype=float)), dtype=float)
        return newton_equilibrium(self, p, guess)

    def scale(self, p: np.ndarray) -> np.ndarray:
        """Per-state scales of the norm for Lyapunov distances at ``p`` (ones by default)."""
        if self.state_scale is None:
            return np.ones(self.dimension)
        return np.asarray(self.state_scale(np.asarray(p, dtype=float)), dtype=float)

    # -- 3: calls from Python -------------------------------------------------------------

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


def newton_equilibrium(
    system: System,
    p: np.ndarray,
    guess: np.ndarray | None = None,
    *,
    rtol: float = 1e-13,
    max_iterations: int = 50,
) -> np.ndarray:
    """A state z with f(0, z; p) = 0, by Newton's method from ``guess`` (default zero).

    Steps use the system's analytic Jacobian; the iteration stops when a step is below
    ``rtol`` times the size of the state (or below 1e-300 for a zero state). Raises
    :class:`BrakevibError` when the Jacobian is singular or Newton does not converge.
    """
    from ..errors import BrakevibError

    z = np.zeros(system.dimension) if guess is None else np.array(guess, dtype=float)
    p = np.ascontiguousarray(p, dtype=float)
    for _ in range(max_iterations):
        f = system.f(0.0, z, p)
        try:
            step = np.linalg.solve(system.jac(0.0, z, p), -f)
        except np.linalg.LinAlgError:
            raise BrakevibError(f"steady state of {system.name!r}: singular Jacobian, Newton cannot go on") from None
        z = z + step
        if not np.all(np.isfinite(z)):
            break
        if np.max(np.abs(step)) <= rtol * np.max(np.abs(z)) or np.max(np.abs(step)) < 1e-300:
            return z
    raise BrakevibError(f"steady state of {system.name!r}: Newton did not converge in {max_iterations} iterations")
