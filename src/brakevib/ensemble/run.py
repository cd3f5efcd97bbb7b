"""Integrate an ensemble: many parameter vectors and initial states of one system in one
compiled call, keeping only what a :class:`Reducer` asks for.

:func:`run_ensemble` is the function every sweep builds on: a :class:`System`, a
parameter matrix ``P`` (trajectories x parameters), initial states ``Z0`` (trajectories x
states), a step and a number of steps, and a :class:`Reducer`; it returns an
:class:`EnsembleResult` of plain arrays, trajectory first. Memory grows with the number
of trajectories and the sample capacity, never with the number of steps.
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from ..dynamics.lyapunov import unit_direction
from ..errors import ParameterError
from ..integrate import DEFAULT_BOUND
from ..model.friction import COULOMB_TANH, DECAYING_TANH, TANH
from ..model.system import System
from . import kernel as K

LYAPUNOV_METHODS = {"two-trajectory": 0, "tangent": 1}
SAMPLE_KINDS = {"none": K.NO_SAMPLES, "maxima": K.MAXIMA, "poincare": K.POINCARE, "strobe": K.STROBE}
TANH_CODES = (TANH, COULOMB_TANH, DECAYING_TANH)
LAW_PARAMETER = "friction_law"
"""The packed parameter holding a friction law's code: where all trajectories share one, a
fast path compiles it in (``config[C_LAW]``, -1: read per lane)."""


@dataclass(frozen=True)
class Reducer:
    """What an ensemble run keeps of each trajectory (all counts in RK4 steps).

    * ``samples``: ``none``, ``maxima`` (local maxima of ``coordinate``), ``poincare``
      (values of ``coordinate`` where ``plane . z = offset`` is crossed in ``direction``:
      +1 increasing, -1 decreasing, 0 both; ``plane`` a weight per state, default the
      unit vector of ``coordinate``) or ``strobe`` (every ``strobe_every`` steps); at
      most ``capacity`` per trajectory are stored, all are counted; recorded after
      ``transient`` steps; a crossing is interpolated linearly in the step, or with
      ``interpolation="hermite"`` located on the cubic Hermite interpolant of the step
      as :func:`brakevib.dynamics._kernels.orbit_segment` does (one more right-hand side
      per step);
    * ``observables``: rows of weights per state; each row's min and max over the first
      and the second half of the record are kept (``ranges``);
    * ``lyapunov_every`` > 0: the largest Lyapunov exponent by the two-trajectory method
      (neighbour at ``d0`` along ``lyapunov_direction``, default all states equally,
      renormalised every ``lyapunov_every`` steps), summed in ``lyapunov_blocks`` blocks
      of the record for an error estimate; the transient is rounded up to a multiple of
      ``lyapunov_every``; distances in the norm |w|^2 = sum_i (w_i / lyapunov_scale_i)^2
      (default all scales 1), the direction made a unit vector in that norm;
    * ``lyapunov_method="tangent"``: the same exponent from the tangent (variational)
      dynamics dW/dt = J(z) W of one vector instead of a neighbour, the rule of
      :func:`brakevib.dynamics._kernels.tangent_segment` (the vector advanced in the
      state's RK4 stages, divided by its norm every ``lyapunov_every`` steps, log of the
      norm summed). It starts at ``lyapunov_direction`` as given (default: the unit
      vector of the default direction in that norm); ``d0`` is not used and the vector
      is not boxed.
    """

    samples: str = "none"
    coordinate: int = 0
    capacity: int = 0
    transient: int = 0
    plane: tuple[float, ...] | None = None
    offset: float = 0.0
    direction: int = 1
    strobe_every: int = 1
    observables: tuple[tuple[float, ...], ...] = ()
    lyapunov_every: int = 0
    lyapunov_blocks: int = 1
    d0: float = 1e-9
    lyapunov_direction: tuple[float, ...] | None = None
    lyapunov_scale: tuple[float, ...] | None = None
    lyapunov_method: str = "two-trajectory"
    interpolation: str = "linear"

    def validate(self, system: System, n_steps: int) -> None:
        n = system.dimension
        if self.samples not in SAMPLE_KINDS:
            raise ParameterError(f"unknown sample kind {self.samples!r}; known: {', '.join(SAMPLE_KINDS)}")
        if not 0 <= self.coordinate < n:
            raise ParameterError(f"coordinate index {self.coordinate} outside the {n} states of {system.name!r}")
        if self.capacity < 0 or self.transient < 0 or self.strobe_every < 1:
            raise ParameterError("capacity and transient must be >= 0, strobe_every >= 1")
        if self.transient >= n_steps:
            raise ParameterError(f"transient of {self.transient} steps leaves nothing of {n_steps} steps")
        if self.direction not in (-1, 0, 1):
            raise ParameterError(f"direction {self.direction!r}: must be +1, -1 or 0")
        for row in self.observables:
            if len(row) != n:
                raise ParameterError(f"an observable needs {n} weights, got {len(row)}")
        if self.plane is not None and len(self.plane) != n:
            raise ParameterError(f"the Poincare plane needs {n} weights, got {len(self.plane)}")
        if self.lyapunov_scale is not None and (len(self.lyapunov_scale) != n or min(self.lyapunov_scale) <= 0):
            raise ParameterError(f"the Lyapunov norm needs {n} positive scales, got {self.lyapunov_scale!r}")
        if self.interpolation not in ("linear", "hermite"):
            raise ParameterError(f"unknown interpolation {self.interpolation!r}; known: linear, hermite")
        if self.lyapunov_method not in LYAPUNOV_METHODS:
            raise ParameterError(f"unknown Lyapunov method {self.lyapunov_method!r}; known: "
                                 f"{', '.join(LYAPUNOV_METHODS)}")  # fmt: skip
        if self.lyapunov_every < 0 or self.lyapunov_blocks < 1 or not (self.d0 > 0):
            raise ParameterError("lyapunov_every >= 0, lyapunov_blocks >= 1 and d0 > 0 are needed")
        if self.lyapunov_every > 0:
            n_intervals = (n_steps - self.lyapunov_transient) // self.lyapunov_every
            if n_intervals < self.lyapunov_blocks:
                raise ParameterError(f"{n_intervals} Lyapunov intervals cannot fill {self.lyapunov_blocks} blocks")

    @property
    def lyapunov_transient(self) -> int:
        if self.lyapunov_every <= 0:
            return self.transient
        return -(-self.transient // self.lyapunov_every) * self.lyapunov_every

    def to_dict(self) -> dict:
        out = asdict(self)
        # the fingerprint of stores made before these fields existed
        if out["lyapunov_method"] == "two-trajectory":
            del out["lyapunov_method"]
        if out["interpolation"] == "linear":
            del out["interpolation"]
        return out


@dataclass
class EnsembleResult:
    """Arrays of an ensemble run, trajectory first (n = number of trajectories).

    ``final_state`` (n, dim); ``status`` (n,) -1 for a trajectory that stayed in the box,
    else the step (1-based) at which it left; ``sample_count`` (n,) samples found,
    ``samples``/``sample_times`` (n, capacity), NaN beyond what was stored; ``ranges``
    (n, observables, 4): min, max over the first half, min, max over the second half;
    ``lyapunov_sums`` (n, blocks) sums of log(d/d0); ``largest_lyapunov`` (n,) in 1/time
    and its standard error over blocks ``lyapunov_error``; ``diverged_at`` (n,) the time a
    trajectory left the box (NaN: it did not).
    """

    final_state: np.ndarray
    status: np.ndarray
    sample_count: np.ndarray
    samples: np.ndarray
    sample_times: np.ndarray
    ranges: np.ndarray
    lyapunov_sums: np.ndarray
    largest_lyapunov: np.ndarray
    lyapunov_error: np.ndarray
    diverged_at: np.ndarray
    steps: int = 0
    modes: np.ndarray | None = None
    """(n, contacts) the final contact modes of a switching run (``switching=True``), else None."""

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}

    @classmethod
    def concatenate(cls, parts: list["EnsembleResult"]) -> "EnsembleResult":
        first = parts[0]
        arrays = {k: np.concatenate([p.arrays()[k] for p in parts]) for k in first.arrays()}
        return cls(**arrays, steps=first.steps)


def to_blocks(a: np.ndarray, lanes: int = K.LANES) -> np.ndarray:
    """(n, m) trajectory-first array -> (blocks, m, lanes), the last block padded with
    copies of the last trajectory (their results are dropped)."""
    n, m = a.shape
    n_blocks = -(-n // lanes)
    padded = np.empty((n_blocks * lanes, m))
    padded[:n] = a
    padded[n:] = a[-1]
    return np.ascontiguousarray(padded.reshape(n_blocks, lanes, m).transpose(0, 2, 1))


def from_blocks(b: np.ndarray, n: int) -> np.ndarray:
    """Inverse of :func:`to_blocks`: (blocks, m, lanes) -> (n, m)."""
    n_blocks, m, lanes = b.shape
    return b.transpose(0, 2, 1).reshape(n_blocks * lanes, m)[:n].copy()


def available_threads() -> int:
    """The CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


_blas_lock = threading.Lock()
_blas_holders = 0
_blas_limit = None


@contextlib.contextmanager
def blas_on_one_thread() -> Iterator[None]:
    """BLAS and LAPACK on one thread per call while any caller is inside (nested and
    concurrent uses share the outermost's limit: threadpoolctl's search of the loaded
    libraries costs milliseconds, too much for each point of a map). A batch split over
    threads runs so that its threads do not fight the library's own, and a row's
    arithmetic does not depend on how many run at once."""
    global _blas_holders, _blas_limit
    with _blas_lock:
        if _blas_holders == 0:
            from threadpoolctl import threadpool_limits

            _blas_limit = threadpool_limits(limits=1, user_api="blas")
        _blas_holders += 1
    try:
        yield
    finally:
        with _blas_lock:
            _blas_holders -= 1
            if _blas_holders == 0:
                _blas_limit.restore_original_limits()
                _blas_limit = None


def on_threads(function: Callable[[Any], Any], items: Iterable, threads: int) -> list:
    """``[function(x) for x in items]`` on up to ``threads`` threads (the work must
    release the GIL to gain: a compiled loop, LAPACK), in :func:`blas_on_one_thread`."""
    items = list(items)
    threads = min(max(1, int(threads)), len(items))
    with blas_on_one_thread():
        if threads <= 1:
            return [function(x) for x in items]
        with ThreadPoolExecutor(max_workers=threads) as pool:
            return list(pool.map(function, items))


def _run_blocks(kernel, args, n_blocks: int, threads: int, lead: tuple = ()) -> None:
    """Call ``kernel`` on slices of blocks from ``threads`` threads (it releases the GIL).

    A slice of every per-block or per-trajectory array is a view, so each call writes its
    own part of the outputs. Blocks go out one at a time, so threads stay busy to the end.
    ``lead``: per-block arrays passed before ``args`` (the contact modes and the kinks of a
    switching run).
    """
    Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status = args

    def piece(lo: int, hi: int) -> None:
        a, c = lo * K.L, hi * K.L
        kernel(*(x[lo:hi] for x in lead), Z[lo:hi], Zp[lo:hi], P[lo:hi], config, fconfig, normal, weights, obs,
               samples[a:c], times[a:c], counts[a:c], R[lo:hi], lyap[a:c], status[a:c])  # fmt: skip

    threads = max(1, min(threads, n_blocks))
    if threads == 1:
        piece(0, n_blocks)
        return
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for future in [pool.submit(piece, b, b + 1) for b in range(n_blocks)]:
            future.result()


def fast_kernel(system: System, tangent: bool = False):
    """The system's own vectorised ensemble kernel (:attr:`System.fast_path`) for the plain
    or the tangent method, or None to run it on the generic kernel."""
    return None if system.fast_path is None else system.fast_path.kernel(tangent)


def default_direction(dimension: int) -> np.ndarray:
    return np.full(dimension, 1.0 / math.sqrt(dimension))


def run_ensemble(
    system: System,
    P: np.ndarray,
    Z0: np.ndarray,
    dt: float,
    n_steps: int,
    reducer: Reducer | None = None,
    *,
    t0: float = 0.0,
    bound: float = DEFAULT_BOUND,
    threads: int | None = None,
    path: str = "auto",
    switching: bool = False,
    modes: np.ndarray | None = None,
) -> EnsembleResult:
    """Integrate trajectory i from ``Z0[i]`` with parameters ``P[i]`` for ``n_steps`` RK4
    steps of ``dt`` from ``t0``, in one compiled call, and reduce as ``reducer`` says.

    ``threads``: None uses every CPU (blocks of trajectories on threads), 1 runs on the
    calling thread (inside a worker that is itself one of many). ``path``: ``auto`` (the
    system's vectorised kernel, :attr:`System.fast_path`, where it has one, else the
    generic kernel on its ``rhs`` and ``jacobian``), ``fast`` or ``generic``.
    The result does not depend on ``threads`` or ``path``.

    ``switching``: the system's contacts switch between stick and slip inside the steps
    (the ``auto`` treatment, :func:`brakevib.ensemble.kernel.contact_ensemble`, each
    trajectory as :func:`brakevib.integrate.switching.run_switching` runs it alone, bit for
    bit), from ``modes`` (n, contacts) or, by default, each trajectory's
    :func:`~brakevib.integrate.event.initial_modes`; the result's ``modes`` are the final
    ones. Lyapunov exponents need the tangent method there (its vector jumps by the
    saltation matrices).
    """
    reducer = reducer or Reducer()
    P = np.atleast_2d(np.asarray(P, dtype=float))
    Z0 = np.atleast_2d(np.asarray(Z0, dtype=float))
    n, dim = Z0.shape
    # a matrix model's vector with entries of its matrices set carries their record after its tail
    longer = system.tail is not None and P.shape[1] > system.parameter_size
    if P.shape != (n, system.parameter_size) and not (P.shape[0] == n and longer):
        raise ParameterError(f"parameter matrix has shape {P.shape}, expected ({n}, {system.parameter_size})")
    if dim != system.dimension:
        raise ParameterError(f"initial states have {dim} columns, {system.name!r} has {system.dimension} states")
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt = {dt!r}: must be a positive step")
    n_steps = int(n_steps)
    if n_steps < 1:
        raise ParameterError(f"n_steps = {n_steps}: must be at least 1")
    reducer.validate(system, n_steps)
    if n == 0:
        raise ParameterError("an ensemble needs at least one trajectory")
    if switching:
        M = _initial_modes(system, P, Z0, t0, modes, reducer)

    r = reducer
    transient = r.lyapunov_transient
    Z = to_blocks(Z0)
    Pb = to_blocks(P)
    n_blocks = Z.shape[0]
    n_pad = n_blocks * K.LANES
    weights = np.ones(dim) if r.lyapunov_scale is None else 1.0 / np.asarray(r.lyapunov_scale, dtype=float) ** 2
    tangent = r.lyapunov_every > 0 and r.lyapunov_method == "tangent"
    if tangent:
        direction = np.asarray(r.lyapunov_direction, dtype=float) if r.lyapunov_direction is not None else \
            unit_direction(default_direction(dim), weights)  # fmt: skip
        D = np.array(np.broadcast_to(direction, Z0.shape))
        if switching:  # a trajectory that starts sticking: its vector on the stick constraints (as run alone)
            from ..integrate.switching import contacts_of, onto_sticking

            cs, start = contacts_of(system), from_blocks(M.astype(float), n).astype(np.int64)
            for i in range(n):
                D[i] = onto_sticking(cs, t0, Z0[i], np.ascontiguousarray(P[i]), start[i], D[i][:, None])[:, 0]
        Zp = to_blocks(D)
    elif r.lyapunov_every > 0:
        direction = unit_direction(r.lyapunov_direction or default_direction(dim), weights)
        Zp = to_blocks(Z0 + r.d0 * direction)
    else:
        Zp = np.empty((n_blocks, 0, K.LANES))
    config = np.zeros(K.CONFIG_SIZE, dtype=np.int64)
    config[K.C_STEPS] = n_steps
    config[K.C_TRANSIENT] = transient
    config[K.C_MODE] = SAMPLE_KINDS[r.samples]
    config[K.C_COORDINATE] = r.coordinate
    config[K.C_DIRECTION] = r.direction
    config[K.C_STROBE_EVERY] = r.strobe_every
    config[K.C_LYAPUNOV_EVERY] = r.lyapunov_every
    config[K.C_LYAPUNOV_BLOCKS] = r.lyapunov_blocks
    config[K.C_TANGENT] = LYAPUNOV_METHODS[r.lyapunov_method]
    config[K.C_HERMITE] = 1 if r.interpolation == "hermite" else 0
    fconfig = np.zeros(K.FCONFIG_SIZE)
    fconfig[K.F_DT], fconfig[K.F_BOUND], fconfig[K.F_OFFSET], fconfig[K.F_D0], fconfig[K.F_T0] = (
        dt, bound, r.offset, r.d0, t0)  # fmt: skip
    normal = np.zeros(dim)
    if r.plane is None:
        normal[r.coordinate] = 1.0
    else:
        normal[:] = r.plane
    obs = np.ascontiguousarray(np.array(r.observables, dtype=float).reshape(len(r.observables), dim))
    samples = np.full((n_pad, r.capacity), np.nan)
    times = np.full((n_pad, r.capacity), np.nan)
    counts = np.zeros(n_pad, dtype=np.int64)
    R = np.empty((n_blocks, 4 * obs.shape[0], K.LANES))
    R[:, 0::2] = np.inf
    R[:, 1::2] = -np.inf
    lyap = np.zeros((n_pad, r.lyapunov_blocks if r.lyapunov_every > 0 else 0))
    status = np.full(n_pad, -1, dtype=np.int64)
    args = (Z, Zp, Pb, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status)

    lead = ()
    head = len(system.parameter_names)
    if system.tail is not None and path == "auto" and not np.all(P[:, head:] == P[:1, head:]):
        path = "generic"  # a system's own kernels share one tail (a matrix model's matrices) per block
    fast = None if path == "generic" or switching else fast_kernel(system, tangent)
    if switching:
        cs = system.contacts
        lead = (M, _kink_blocks(system, P))
        own = None if path == "generic" or system.fast_path is None else system.fast_path.switching_kernel(tangent)
        codes = np.unique(P[:, system.parameter_names.index(LAW_PARAMETER)]) if LAW_PARAMETER in \
            system.parameter_names else np.empty(0)  # fmt: skip
        if np.isin(codes, TANH_CODES).any():  # its SIMD step is the sgn one: the slip modes' field under sgn laws only
            own = None
        config[K.C_LAW] = int(codes[0]) if codes.size == 1 else -1
        switching_kernel = K.contact_ensemble if own is None else own

        def kernel(*a):
            switching_kernel(cs.rhs, cs.jacobian, cs.contact, *a)

    elif fast is not None:
        kernel = fast
        laws = np.unique(P[:, system.parameter_names.index(LAW_PARAMETER)]) if LAW_PARAMETER in \
            system.parameter_names else np.empty(0)  # fmt: skip
        config[K.C_LAW] = int(laws[0]) if laws.size == 1 else -1
    elif path == "fast":
        raise ParameterError(f"no vectorised kernel for system {system.name!r}")
    else:
        generic = K.generic_ensemble

        def kernel(*a):
            generic(system.rhs, system.jacobian, *a)

    _run_blocks(kernel, args, n_blocks, available_threads() if threads is None else int(threads), lead)

    status = status[:n].copy()
    ranges = from_blocks(R, n).reshape(n, obs.shape[0], 4)
    lyap = lyap[:n].copy()
    lam = np.full(n, np.nan)
    err = np.full(n, np.nan)
    if r.lyapunov_every > 0:
        n_intervals = (n_steps - transient) // r.lyapunov_every
        # intervals per block: block b holds intervals k with k * blocks // n_intervals == b
        k = np.arange(n_intervals)
        per_block = np.bincount(k * r.lyapunov_blocks // n_intervals, minlength=r.lyapunov_blocks)
        block_time = per_block * r.lyapunov_every * dt
        lam = lyap.sum(axis=1) / (n_intervals * r.lyapunov_every * dt)
        if r.lyapunov_blocks > 1:
            rates = lyap / block_time
            err = rates.std(axis=1, ddof=1) / math.sqrt(r.lyapunov_blocks)
        ok = status < 0
        lam[~ok] = np.nan
        err[~ok] = np.nan
    return EnsembleResult(
        final_state=from_blocks(Z, n),
        status=status,
        sample_count=counts[:n].copy(),
        samples=samples[:n].copy(),
        sample_times=times[:n].copy(),
        ranges=ranges,
        lyapunov_sums=lyap,
        largest_lyapunov=lam,
        lyapunov_error=err,
        diverged_at=np.where(status >= 0, t0 + status * dt, np.nan),
        steps=n_steps,
        modes=from_blocks(M.astype(float), n).astype(np.int64) if switching else None,
    )


def _kink_blocks(system: System, P: np.ndarray) -> np.ndarray:
    """The blocks (blocks, kinks, lanes) of each trajectory's kinks of the right-hand side
    in t (:func:`~brakevib.integrate.switching.kinks_of`), padded with inf, at which its
    switching steps are split as run alone."""
    from ..integrate.switching import kinks_of

    rows, inverse = np.unique(P, axis=0, return_inverse=True)
    kinks = [kinks_of(system, np.ascontiguousarray(row)) for row in rows]
    out = np.full((P.shape[0], max([1] + [k.size for k in kinks])), np.inf)
    for i, r in enumerate(np.ravel(inverse)):
        out[i, : kinks[r].size] = kinks[r]
    return to_blocks(out)


def _initial_modes(system: System, P: np.ndarray, Z0: np.ndarray, t0: float, modes, reducer: Reducer) -> np.ndarray:
    """The blocks of initial contact modes (blocks, contacts, lanes) of a switching run,
    after the checks that it can run."""
    from ..integrate.event import initial_modes
    from ..integrate.switching import contacts_of

    cs = contacts_of(system)
    if reducer.lyapunov_every > 0 and reducer.lyapunov_method != "tangent":
        raise ParameterError("Lyapunov exponents across stick/slip switches need the tangent method "
                             "(the two-trajectory method is not offered there)")  # fmt: skip
    if cs.check is not None:
        for row in np.unique(P, axis=0):
            cs.check(row)
    if modes is None:
        modes = np.array([initial_modes(cs, t0, z, np.ascontiguousarray(p)) for z, p in zip(Z0, P)])
    modes = np.atleast_2d(np.asarray(modes))
    if modes.shape != (Z0.shape[0], cs.contacts):
        raise ParameterError(f"modes have shape {modes.shape}, expected ({Z0.shape[0]}, {cs.contacts})")
    return np.ascontiguousarray(to_blocks(modes.astype(float)).astype(np.int64))
