"""Lyapunov exponents of any :class:`~brakevib.model.system.System`.

Two independent methods:

* :func:`lyapunov_spectrum` -- the first K exponents from the tangent (variational)
  dynamics dW/dt = J(z) W, integrated in the same RK4 stages as the state, with QR
  (Gram-Schmidt) re-orthonormalisation at a fixed interval (Benettin, Galgani, Giorgilli &
  Strelcyn, Meccanica 15, 1980; Shimada & Nagashima, Prog. Theor. Phys. 61, 1979);
* :func:`two_trajectory` -- the largest exponent from a reference trajectory and a
  neighbour at distance d0, renormalised at a fixed interval (Benettin, Galgani &
  Strelcyn, Phys. Rev. A 14, 1976). It needs no Jacobian, so it also sees what the
  tangent method misses: the jumps of a non-smooth friction law (``sgn``), which the
  tangent dynamics would need saltation matrices for.

Both discard a ``transient`` of the state first, let the directions ``align`` for a while
without counting their stretching (optional), start from seeded random directions, and
return a :class:`LyapunovResult` with the convergence history and an uncertainty.
Exponents are in 1/s for the brake (1 / time unit of the system in general), largest
first.

Three things bias a finite run, and each is checked from the data:

* an unsettled transient: just past a Hopf point the run spirals out of unstable steady
  sliding for seconds, and its exponents measure that departure (a positive exponent
  that is not chaos). With ``settle=True`` (:func:`settle_transient`) the envelope of the
  state over successive windows of the transient's last half must have stopped drifting
  (a trend test), or be decaying exponentially (onto an equilibrium, whose linearisation
  the tangent dynamics then see); else the transient is doubled, up to
  :data:`SETTLE_CAP` times the one asked for, and at the cap the run is refused
  (:class:`~brakevib.errors.UnsettledError`);
* directions not yet aligned with the Oseledets directions: with ``align="auto"`` two
  frames from different seeds are evolved together along the same trajectory, window by
  window, until their stretching over a window agrees to :data:`ALIGN_TOLERANCE`
  e-folds (at most :data:`ALIGN_CAP` durations);
* what remains: ``uncertainty`` combines the standard error of the mean over ``blocks``
  equal blocks (``standard_error``) with the difference between the estimates of the
  first and the second half of the run (``half_difference``), which a drift or a late
  alignment makes large, and with ``align="auto"`` the difference from the estimate of
  the other frame, evolved beside it (``frame_difference``, what the start directions
  still decide): uncertainty = sqrt(standard_error^2 + half_difference^2 +
  frame_difference^2).

Lengths in tangent space are measured in the norm |w|^2 = sum_i (w_i / scale_i)^2. The
exponents do not depend on the norm, but their convergence does: in a mechanical system
whose state mixes displacements and velocities, the Euclidean norm of an oscillating
tangent vector swings by the factor omega every period, which adds an error of about
log(omega) / T. Scaling the velocities by 1/omega (``scale``) removes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import xarray as xr

from ..errors import DivergenceError, ParameterError, UnsettledError
from ..integrate import DEFAULT_BOUND
from ..integrate import stiff
from ..integrate.choice import RK4, Integrator
from ..model.system import System
from ._kernels import tangent_segment, two_trajectory_segment

METHODS = ("tangent", "two-trajectory")
HISTORY_POINTS = 200
"""At most this many points of the convergence history are kept."""
STEPS_PER_CALL = 200_000
"""Compiled calls are cut into pieces of about this many steps, for the progress display."""
AUTO = "auto"
SETTLE_CAP = 64
"""An unsettled transient is doubled up to this multiple of the one asked for."""
SETTLE_WINDOWS = 8
"""Windows of the transient's last half whose envelopes the trend test compares."""
DRIFT_TOLERANCE = 1e-3
"""A trend of the envelope below this many e-folds over the recorded duration is settled:
the exponents it biases (by about the drift rate, a few times it for the contracting
directions) then move by less than 1e-3 / duration."""
SETTLE_DECAY = 5.0
"""e-folds: an exponential decay this deep across the windows is settled onto its equilibrium."""
ALIGN_TOLERANCE = 1e-4
"""e-folds: two seeded frames whose stretching over a window agrees this well are aligned."""
ALIGN_TREND = 8
"""Windows in which a mismatch that changes sign shows an oscillation, not a lag."""
ALIGN_WINDOW = 1 / 16
"""The alignment is checked every this fraction of the duration."""
ALIGN_CAP = 8
"""The directions align for at most this many durations."""


@dataclass(frozen=True)
class LyapunovResult:
    """Exponents (largest first) with their uncertainty and convergence history.

    ``exponents`` and ``uncertainty`` have shape (K,); ``history`` (m, K) is the running
    estimate at times ``history_time`` (m,) after the transient; ``block_exponents``
    (blocks, K) the estimate of each block; ``uncertainty`` combines ``standard_error``
    (of the mean over blocks), ``half_difference`` (|first-half - second-half
    estimate|, the drift left) and, with ``align="auto"``, ``frame_difference`` (|this
    estimate - the other seeded frame's|, the alignment left) in quadrature; ``mean_divergence_full_spectrum`` the time
    average of the trace of the Jacobian along the trajectory, which the *full* spectrum
    sums to (Liouville; tangent method only, else NaN): compare it with
    ``sum_of_computed_exponents`` only when all exponents were computed.
    """

    exponents: np.ndarray
    uncertainty: np.ndarray
    history_time: np.ndarray
    history: np.ndarray
    block_exponents: np.ndarray
    method: str
    mean_divergence_full_spectrum: float = math.nan
    settings: dict = field(default_factory=dict)
    standard_error: np.ndarray | None = None
    half_difference: np.ndarray | None = None
    frame_difference: np.ndarray | None = None

    @property
    def largest(self) -> float:
        return float(self.exponents[0])

    @property
    def sum_of_computed_exponents(self) -> float:
        """The sum of the K exponents computed (the full spectrum's only when K = dimension)."""
        return float(self.exponents.sum())

    @property
    def drifting(self) -> np.ndarray:
        """(K,) whether an estimate still drifts: its halves differ by more than 3 standard
        deviations of that difference (2 standard errors each) for a stationary run, the
        standard error taken from successive blocks (a trend does not inflate it).
        A drift that outlasts the run can bias the exponent beyond its uncertainty."""
        if self.half_difference is None:
            return np.zeros(self.exponents.size, dtype=bool)
        return drifting(self.block_exponents, self.half_difference)

    @property
    def divergence(self) -> float:
        """Old name of :attr:`mean_divergence_full_spectrum`."""
        return self.mean_divergence_full_spectrum

    def to_dataset(self, system: System | None = None) -> xr.Dataset:
        """The result as a Dataset: dims ``exponent`` (1..K), ``checkpoint``, ``block``."""
        k = self.exponents.size
        index = xr.Variable("exponent", np.arange(1, k + 1), {"long_name": "exponent index, largest first"})
        unit = "" if system is None else system.rate_unit
        data = {
            "exponents": ("exponent", self.exponents, {"units": unit, "long_name": "Lyapunov exponent"}),
            "uncertainty": ("exponent", self.uncertainty,
                            {"units": unit, "long_name": "sqrt(standard_error^2 + half_difference^2 + "
                                                         "frame_difference^2)"}),
            "standard_error": ("exponent", self.standard_error if self.standard_error is not None else
                               np.full(k, math.nan), {"units": unit, "long_name": "standard error of the mean "
                                                                                  "over blocks"}),
            "half_difference": ("exponent", self.half_difference if self.half_difference is not None else
                                np.full(k, math.nan), {"units": unit, "long_name": "|first-half - second-half "
                                                                                   "estimate|"}),
            "history": (("checkpoint", "exponent"), self.history, {"units": unit, "long_name": "running estimate"}),
            "block_exponents": (("block", "exponent"), self.block_exponents,
                                {"units": unit, "long_name": "estimate of each block"}),
        }  # fmt: skip
        if self.frame_difference is not None:
            data["frame_difference"] = ("exponent", self.frame_difference,
                                        {"units": unit, "long_name": "|estimate - the other seeded frame's|"})
        coords = {
            "exponent": index,
            "history_time": ("checkpoint", self.history_time, {"units": "" if system is None else system.time_unit,
                                                               "long_name": "time after the transient"}),
        }  # fmt: skip
        attrs = {"method": self.method, "computed_exponents": k,
                 "sum_of_computed_exponents": self.sum_of_computed_exponents,
                 "mean_divergence_full_spectrum": self.mean_divergence_full_spectrum,
                 "mean_divergence_full_spectrum_note": "time average of the trace of the Jacobian: the sum of all "
                                                       f"{system.dimension if system else 'the'} exponents, not of "
                                                       "the computed ones", **self.settings}  # fmt: skip
        if system is not None:
            attrs["system"] = system.name
        return xr.Dataset(data, coords=coords, attrs=attrs)


def _steps(name: str, value: float, dt: float, allow_zero: bool = False) -> int:
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ParameterError(f"{name} = {value!r}: must be a {'non-negative' if allow_zero else 'positive'} time")
    return int(round(value / dt))


def _check(system: System, p: np.ndarray, z0: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt = {dt!r}: must be a positive time step")
    z = np.array(z0, dtype=float)
    if z.shape != (system.dimension,):
        raise ParameterError(f"initial state has shape {z.shape}, system {system.name!r} needs ({system.dimension},)")
    return z, np.ascontiguousarray(p, dtype=float)


def _blocks(logs: np.ndarray, interval: float, blocks: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block estimates (blocks, K), the standard error of their mean (K,) and the
    difference between the estimates of the first and the second half of the run (K,)."""
    n = logs.shape[0]
    blocks = max(1, min(blocks, n))
    edges = np.linspace(0, n, blocks + 1).astype(int)
    est = np.array([logs[a:b].sum(axis=0) / ((b - a) * interval) for a, b in zip(edges[:-1], edges[1:])])
    half = edges[blocks // 2] if blocks >= 2 else n // 2  # the halves along the blocks' edges
    halves = np.full(logs.shape[1], math.nan) if half < 1 else \
        np.abs(logs[:half].sum(axis=0) / (half * interval) - logs[half:].sum(axis=0) / ((n - half) * interval))
    if blocks < 2:
        return est, np.full(logs.shape[1], math.nan), halves
    return est, est.std(axis=0, ddof=1) / math.sqrt(blocks), halves


def drifting(block_exponents: np.ndarray, half_difference: np.ndarray) -> np.ndarray:
    """Whether each estimate's halves differ by more than 3 standard deviations of that
    difference in a stationary run (2 standard errors, the standard error of the mean
    over the blocks from successive blocks' differences, which a trend does not inflate)."""
    b = np.asarray(block_exponents, dtype=float)
    if b.shape[0] < 3:
        return np.zeros(b.shape[1], dtype=bool)
    noise = np.sqrt((np.diff(b, axis=0) ** 2).sum(axis=0) / (2 * (b.shape[0] - 1)) / b.shape[0])
    return np.asarray(half_difference) > 6 * noise


def combined_uncertainty(standard_error: np.ndarray, half_difference: np.ndarray) -> np.ndarray:
    """sqrt(standard_error^2 + half_difference^2): the statistical error and the drift left."""
    d = np.where(np.isfinite(half_difference), half_difference, 0.0)
    return np.sqrt(standard_error**2 + d**2)


@dataclass(frozen=True)
class Settling:
    """How a transient went: ``transient`` run (``asked`` for, at least the duration,
    ``doublings`` times doubled while unsettled), whether it ``settled``, and the
    envelope's trend ``drift`` (1/time, NaN: not checked) over its last half."""

    transient: float
    asked: float
    settled: bool = True
    drift: float = math.nan
    doublings: int = 0


def envelope_trend(amplitudes: np.ndarray, window: float, duration: float) -> tuple[float, bool]:
    """(trend rate of log amplitude [1/time], settled) of envelopes over successive windows.

    Settled: the trend moves the envelope by at most :data:`DRIFT_TOLERANCE` e-folds over
    ``duration``; or it is not significant (within 3 standard errors of the fitted slope,
    as the envelope of a chaotic motion wanders); or the envelope decays exponentially
    (the slope changes by under 10 % across the windows: the approach to an equilibrium)
    by :data:`SETTLE_DECAY` e-folds or more across them (so that the motion is deep in the
    equilibrium's linear range, where the nonlinear terms no longer bias the exponents).
    Growth, a decay that slows (onto a cycle) and a slow decay are unsettled.
    """
    a = np.asarray(amplitudes, dtype=float)
    if not np.any(a > 0):
        return 0.0, True  # at rest, or at an equilibrium to the last bit
    y = np.log(np.maximum(a, np.max(a) * 1e-300))
    t = window * np.arange(a.size)
    slope, _ = np.polyfit(t, y, 1)
    resid = y - np.polyval(np.polyfit(t, y, 1), t)
    stderr = math.sqrt(float(resid @ resid) / max(1, a.size - 2) / float(((t - t.mean()) ** 2).sum()))
    if abs(slope) * duration <= DRIFT_TOLERANCE or abs(slope) <= 3 * stderr:
        return float(slope), True
    if slope < 0 and -slope * window * a.size >= SETTLE_DECAY:
        curvature = np.polyfit(t, y, 2)[0]
        return float(slope), bool(abs(2 * curvature * (t[-1] - t[0])) <= 0.1 * abs(slope))
    return float(slope), False


def _tangent_segment(integrator: Integrator, system: System, z, W, p, t0, dt, n_intervals, every, weights, logs,
                     divergence, bound) -> int:  # fmt: skip
    """:func:`~._kernels.tangent_segment` (RK4) or :func:`~brakevib.integrate.stiff.tangent_segment`."""
    if integrator.adaptive:
        return stiff.tangent_segment(system, z, W, p, t0, dt, n_intervals, every, weights, logs, divergence, bound,
                                     integrator.rtol, integrator.atol)  # fmt: skip
    return tangent_segment(system.rhs, system.jacobian, z, W, p, t0, dt, n_intervals, every, weights, logs,
                           divergence, bound)  # fmt: skip


def _two_trajectory_segment(integrator: Integrator, system: System, z, zp, p, t0, dt, n_intervals, every, d0,
                            weights, logs, bound) -> int:  # fmt: skip
    """:func:`~._kernels.two_trajectory_segment` (RK4) or its adaptive twin in :mod:`~brakevib.integrate.stiff`."""
    if integrator.adaptive:
        return stiff.two_trajectory_segment(system, z, zp, p, t0, dt, n_intervals, every, d0, weights, logs, bound,
                                            integrator.rtol, integrator.atol)  # fmt: skip
    return two_trajectory_segment(system.rhs, z, zp, p, t0, dt, n_intervals, every, d0, weights, logs, bound)


def _advance(system: System, p: np.ndarray, z: np.ndarray, t0: float, dt: float, n: int, out: np.ndarray,
             every: int, bound: float, integrator: Integrator = RK4) -> None:  # fmt: skip
    """``n`` steps (RK4, or grid steps of the ``integrator``) of ``z`` in place, in
    pieces; with ``every`` > 0 the state every ``every`` steps into the rows of ``out``."""
    scratch = np.empty((1, z.size))
    done = 0
    while done < n:
        chunk = min(STEPS_PER_CALL, n - done)
        if every > 0:
            rows = chunk // every
            chunk = rows * every
            failed = integrator.state_segment(system, z, p, t0 + done * dt, dt, rows, every,
                                              out[done // every:done // every + rows], bound)  # fmt: skip
        else:
            failed = integrator.state_segment(system, z, p, t0 + done * dt, dt, 1, chunk, scratch, bound)
        if failed >= 0:
            t = t0 + (done + failed) * dt
            raise DivergenceError(f"the run diverged during the transient at t = {t:.6g}", time=t)
        done += chunk


def discard_transient(system: System, p: np.ndarray, z: np.ndarray, dt: float, transient: float,
                      bound: float = DEFAULT_BOUND, integrator: Integrator = RK4) -> tuple[np.ndarray, float]:  # fmt: skip
    """(state, time) after integrating ``z`` for ``transient`` with RK4 steps of ``dt``
    (or the ``integrator``'s)."""
    n = _steps("transient", transient, dt, allow_zero=True)
    z = np.array(z, dtype=float)
    _advance(system, p, z, 0.0, dt, n, np.empty((0, z.size)), 0, bound, integrator)
    return z, n * dt


def settle_transient(system: System, p: np.ndarray, z: np.ndarray, dt: float, transient: float, *,
                     duration: float, scale: np.ndarray | None = None, cap: int = SETTLE_CAP,
                     bound: float = DEFAULT_BOUND, integrator: Integrator = RK4) -> tuple[np.ndarray, Settling]:  # fmt: skip
    """(state, :class:`Settling`) after a transient of at least ``transient`` that has
    settled by :func:`envelope_trend`: the envelope (half the range of every state in the
    ``scale``-weighted norm) over :data:`SETTLE_WINDOWS` windows of the transient's last
    half; while unsettled the transient is doubled (the new half checked), up to ``cap``
    times ``transient``. ``duration`` (the recorded time after it) sets the tolerance and
    the shortest transient checked."""
    # windows too short for the envelope of the slowest oscillation would read as noise:
    # the checked half is at least half the duration
    n0 = max(_steps("transient", transient, dt, allow_zero=True), _steps("duration", duration, dt))
    z = np.array(z, dtype=float)
    inv = 1.0 / (np.ones(z.size) if scale is None else np.asarray(scale, dtype=float))
    if n0 < 2 * SETTLE_WINDOWS:
        _advance(system, p, z, 0.0, dt, n0, np.empty((0, z.size)), 0, bound, integrator)
        return z, Settling(n0 * dt, transient)
    done = n0 - n0 // 2
    _advance(system, p, z, 0.0, dt, done, np.empty((0, z.size)), 0, bound, integrator)
    check = n0 // 2
    doublings = 0
    while True:
        window = check // SETTLE_WINDOWS
        every = max(1, window // 256)
        window = window // every * every
        lead = check - SETTLE_WINDOWS * window
        _advance(system, p, z, done * dt, dt, lead, np.empty((0, z.size)), 0, bound, integrator)
        out = np.empty((SETTLE_WINDOWS * window // every, z.size))
        _advance(system, p, z, (done + lead) * dt, dt, SETTLE_WINDOWS * window, out, every, bound, integrator)
        done += check
        rows = out.reshape(SETTLE_WINDOWS, -1, z.size)
        amplitudes = np.sqrt((((rows.max(axis=1) - rows.min(axis=1)) * 0.5 * inv) ** 2).sum(axis=1))
        drift, settled = envelope_trend(amplitudes, window * dt, duration)
        if settled or 2 * done > cap * n0:
            return z, Settling(done * dt, transient, settled, drift, doublings)
        check = done
        doublings += 1


def _settled(system, p, z, dt, transient, settle, duration, scale, bound, integrator) -> tuple[np.ndarray, Settling]:
    if not settle:
        z, t = discard_transient(system, p, z, dt, transient, bound, integrator)
        return z, Settling(t, transient)
    z, s = settle_transient(system, p, z, dt, transient, duration=duration, scale=scale, bound=bound,
                            integrator=integrator)  # fmt: skip
    if not s.settled:
        raise UnsettledError(f"the transient has not settled after {s.transient:g} (the envelope of the motion "
                             f"still drifts at {s.drift:+.3g} per time unit): exponents would measure that drift; "
                             f"give a longer transient (--transient {2 * s.transient:g} or more)",
                             transient=s.transient, drift=s.drift)  # fmt: skip
    return z, s


def _history(logs: np.ndarray, interval: float) -> tuple[np.ndarray, np.ndarray]:
    cum = np.cumsum(logs, axis=0)
    times = interval * np.arange(1, logs.shape[0] + 1)
    pick = np.unique(np.linspace(0, logs.shape[0] - 1, min(HISTORY_POINTS, logs.shape[0])).astype(int))
    return times[pick], cum[pick] / times[pick, None]


def initial_directions(dimension: int, k: int, seed: int, scale: np.ndarray | None = None) -> np.ndarray:
    """K directions (columns) orthonormal in the ``scale``-weighted norm, drawn from a
    seeded normal distribution."""
    rng = np.random.default_rng(seed)
    q, r = np.linalg.qr(rng.standard_normal((dimension, k)))
    q = q * np.sign(np.diag(r))
    if scale is not None:
        q = q * np.asarray(scale, dtype=float)[:, None]
    return np.ascontiguousarray(q)


def unit_direction(direction, weights: np.ndarray) -> np.ndarray:
    """``direction`` scaled to unit length in the norm |w|^2 = sum_i weights_i w_i^2 (the
    neighbour's offset of the two-trajectory method, here and in :mod:`brakevib.ensemble`)."""
    d = np.asarray(direction, dtype=float)
    return d / math.sqrt(float(np.sum(weights * d * d)))


def _weights(system: System, scale) -> tuple[np.ndarray | None, np.ndarray]:
    if scale is None:
        return None, np.ones(system.dimension)
    s = np.array(scale, dtype=float)
    if s.shape != (system.dimension,) or not np.all(np.isfinite(s)) or not np.all(s > 0):
        raise ParameterError(f"scale must hold {system.dimension} positive numbers, one per state")
    return s, 1.0 / s**2


def _align_auto(advance, first, second, n_window: int, max_windows: int) -> tuple[int, float]:
    """Evolve two frames along the same trajectory, ``n_window`` intervals at a time
    (``advance(frame, n)`` returns the stretching of each direction over them, e-folds),
    until they are aligned: the mismatch of their stretching over a window is below
    :data:`ALIGN_TOLERANCE` e-folds for every direction, or it has changed sign within the
    last :data:`ALIGN_TREND` windows (of at least twice as many) in every direction still
    above it. A frame not yet
    aligned lags the other with a steady sign; a mismatch that changes sign is an
    oscillation that longer alignment cannot remove (the directions of a complex pair of
    an equilibrium turn in their plane for ever). At most ``max_windows`` windows.
    Returns (intervals evolved, the last mismatch in e-folds)."""
    history = []
    for w in range(1, max_windows + 1):
        history.append(advance(second, n_window) - advance(first, n_window))
        last = np.abs(history[-1])
        open_ = last > ALIGN_TOLERANCE
        if not np.any(open_):
            break
        if w >= 2 * ALIGN_TREND:  # the first windows hold the decay of the random start
            recent = np.array(history[-ALIGN_TREND:])[:, open_]
            if np.all((recent > 0).any(axis=0) & (recent < 0).any(axis=0)):
                break
    return w * n_window, float(np.max(np.abs(history[-1])))


def _alignment(align, dt: float, every: int, n_intervals: int) -> tuple[int, int] | int:
    """The fixed number of alignment intervals, or for ``"auto"`` (window, at most windows)."""
    if isinstance(align, str):
        if align != AUTO:
            raise ParameterError(f"align = {align!r}: a non-negative time or {AUTO!r}")
        window = max(1, int(round(n_intervals * ALIGN_WINDOW)))
        return window, max(1, ALIGN_CAP * n_intervals // window)
    return _steps("align", align, dt, allow_zero=True) // every


def _finish(logs, interval, blocks, n_intervals, method, divergence, settings, second=None) -> LyapunovResult:
    """The result of the accumulated ``logs`` (intervals, K); ``second``: the logs of the
    other frame (``align="auto"``), whose estimate's difference joins the uncertainty."""
    est, err, halves = _blocks(logs, interval, blocks)
    h_t, h = _history(logs, interval)
    total = n_intervals * interval
    exponents = logs.sum(axis=0) / total
    frames = None
    if second is not None:
        frames = np.abs(exponents - np.sort(second.sum(axis=0) / total)[::-1])
    settings["blocks"] = est.shape[0]
    uncertainty = combined_uncertainty(err, halves)
    if frames is not None:
        uncertainty = np.sqrt(uncertainty**2 + frames**2)
    return LyapunovResult(
        exponents=exponents, uncertainty=uncertainty, history_time=h_t, history=h, block_exponents=est,
        method=method, mean_divergence_full_spectrum=divergence, settings=settings, standard_error=err,
        half_difference=halves, frame_difference=frames,
    )  # fmt: skip


def lyapunov_spectrum(
    system: System,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    k: int | None = None,
    dt: float,
    duration: float,
    transient: float = 0.0,
    settle: bool = False,
    reorthonormalize: float | None = None,
    align: float | str = 0.0,
    scale: np.ndarray | None = None,
    seed: int = 0,
    blocks: int = 10,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
    integrator: Integrator = RK4,
) -> LyapunovResult:
    """The first ``k`` Lyapunov exponents (all when None) by the tangent-space method.

    Integrates ``duration`` after a ``transient`` (both in the system's time unit; with
    ``settle`` extended until it has settled, :func:`settle_transient`), RK4 step ``dt``,
    re-orthonormalising every ``reorthonormalize`` (default 10 steps); the first ``align``
    of the duration's start evolves the directions uncounted (it is extra time, after the
    transient; ``"auto"``: until two seeded frames agree, see the module docstring).
    ``scale``: per-state scales of the tangent norm. An adaptive ``integrator``
    (:mod:`brakevib.integrate.choice`) chooses its own steps, ``dt`` then the interval of
    its grid, and with k = 1 re-orthonormalises by default every 1/100 of the duration.
    """
    z, p = _check(system, p, z0, dt)
    n = system.dimension
    k = n if k is None else int(k)
    if not 1 <= k <= n:
        raise ParameterError(f"spectrum size {k}: must be between 1 and the dimension {n} of {system.name!r}")
    every = integrator.interval(duration, dt, k) if reorthonormalize is None else \
        max(1, _steps("reorthonormalisation interval", reorthonormalize, dt))  # fmt: skip
    n_intervals = _steps("duration", duration, dt) // every
    if n_intervals < 1:
        raise ParameterError(f"duration = {duration:g} is shorter than one re-orthonormalisation interval")
    scale, weights = _weights(system, scale)
    alignment = _alignment(align, dt, every, n_intervals)
    z, settling = _settled(system, p, z, dt, transient, settle, duration, scale, bound, integrator)
    t0 = settling.transient
    W = initial_directions(n, k, seed, scale)
    clock = [0]  # intervals done after the transient

    def advance(zz, WW, m, logs, div):
        failed = _tangent_segment(integrator, system, zz, WW, p, t0 + clock[0] * every * dt, dt, m, every, weights,
                                  logs, div, bound)  # fmt: skip
        if failed >= 0:
            t = t0 + (clock[0] * every + failed) * dt
            raise DivergenceError(f"the tangent run diverged at t = {t:.6g} (state or tangent vectors)", time=t)

    mismatch = math.nan
    if isinstance(alignment, tuple):
        window, windows = alignment
        other = [initial_directions(n, k, seed + 1, scale)]

        def frame(which, m):
            logs, div = np.zeros((m, k)), np.zeros(m)
            if which is other:
                zz = z.copy()
                advance(zz, other[0], m, logs, div)
            else:
                advance(z, W, m, logs, div)
                clock[0] += m
            return logs.sum(axis=0)

        n_align, mismatch = _align_auto(frame, W, other, window, windows)
    else:
        n_align = alignment
    logs = np.zeros((n_align + n_intervals, k))
    divergence = np.zeros(n_align + n_intervals)
    second = np.zeros((n_intervals, k)) if isinstance(alignment, tuple) else None  # the other frame's
    start = clock[0]
    per_call = max(1, STEPS_PER_CALL // every)
    while clock[0] < n_align + n_intervals:
        m = min(per_call, n_align + n_intervals - clock[0])
        if second is not None:
            done = clock[0] - n_align
            advance(z.copy(), other[0], m, second[done:done + m], np.zeros(m))
        advance(z, W, m, logs[clock[0]:clock[0] + m], divergence[clock[0]:clock[0] + m])
        clock[0] += m
        if progress is not None:
            progress((clock[0] - start) / (n_align + n_intervals - start))
    logs, divergence = logs[n_align:], divergence[n_align:]
    interval = every * dt
    order = np.argsort(-logs.sum(axis=0), kind="stable")
    logs = logs[:, order]
    settings = dict(dt=dt, **integrator.describe(), duration=n_intervals * interval, transient=settling.transient,
                    transient_asked=transient, transient_doublings=settling.doublings,
                    transient_drift=settling.drift, align=n_align * interval,
                    align_mismatch=mismatch, reorthonormalization_interval=interval, seed=seed,
                    scaled_norm=scale is not None)  # fmt: skip
    return _finish(logs, interval, blocks, n_intervals, "tangent", float(divergence.sum() / (n_intervals * interval)),
                   settings, second)  # fmt: skip


def two_trajectory(
    system: System,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    dt: float,
    duration: float,
    transient: float = 0.0,
    settle: bool = False,
    renormalize: float | None = None,
    d0: float = 1e-9,
    align: float | str = 0.0,
    scale: np.ndarray | None = None,
    seed: int = 0,
    blocks: int = 10,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
    integrator: Integrator = RK4,
) -> LyapunovResult:
    """The largest Lyapunov exponent by Benettin's two-trajectory method.

    The neighbour starts at distance ``d0`` (Euclidean, in the state's units: pick it far
    below the attractor's size and far above round-off) in a seeded random direction and
    is pulled back to ``d0`` every ``renormalize`` (default 10 steps). Distances are
    in the ``scale``-weighted norm; ``settle`` and ``align`` as in :func:`lyapunov_spectrum`
    (``"auto"``: a second neighbour from another seed); ``integrator`` as there.
    """
    z, p = _check(system, p, z0, dt)
    if not (math.isfinite(d0) and d0 > 0):
        raise ParameterError(f"d0 = {d0!r}: must be a positive distance")
    every = integrator.interval(duration, dt) if renormalize is None else \
        max(1, _steps("renormalisation interval", renormalize, dt))  # fmt: skip
    n_intervals = _steps("duration", duration, dt) // every
    if n_intervals < 1:
        raise ParameterError(f"duration = {duration:g} is shorter than one renormalisation interval")
    scale, weights = _weights(system, scale)
    alignment = _alignment(align, dt, every, n_intervals)
    z, settling = _settled(system, p, z, dt, transient, settle, duration, scale, bound, integrator)
    t0 = settling.transient

    def neighbour(s):
        return z + d0 * unit_direction(initial_directions(system.dimension, 1, s, scale)[:, 0], weights)

    zp = neighbour(seed)
    clock = [0]

    def advance(zz, zzp, m, logs):
        failed = _two_trajectory_segment(integrator, system, zz, zzp, p, t0 + clock[0] * every * dt, dt, m, every,
                                         d0, weights, logs, bound)  # fmt: skip
        if failed >= 0:
            t = t0 + (clock[0] * every + failed) * dt
            raise DivergenceError(f"the two-trajectory run diverged at t = {t:.6g}", time=t)

    mismatch = math.nan
    if isinstance(alignment, tuple):
        window, windows = alignment
        other = [neighbour(seed + 1)]

        def frame(which, m):
            logs = np.zeros(m)
            if which is other:
                advance(z.copy(), other[0], m, logs)
            else:
                advance(z, zp, m, logs)
                clock[0] += m
            return np.array([logs.sum()])

        n_align, mismatch = _align_auto(frame, zp, other, window, windows)
    else:
        n_align = alignment
    logs = np.zeros(n_align + n_intervals)
    second = np.zeros(n_intervals) if isinstance(alignment, tuple) else None  # the other neighbour's
    start = clock[0]
    per_call = max(1, STEPS_PER_CALL // (2 * every))
    while clock[0] < n_align + n_intervals:
        m = min(per_call, n_align + n_intervals - clock[0])
        if second is not None:
            done = clock[0] - n_align
            advance(z.copy(), other[0], m, second[done:done + m])
        advance(z, zp, m, logs[clock[0]:clock[0] + m])
        clock[0] += m
        if progress is not None:
            progress((clock[0] - start) / (n_align + n_intervals - start))
    interval = every * dt
    logs = logs[n_align:, None]
    settings = dict(dt=dt, **integrator.describe(), duration=n_intervals * interval, transient=settling.transient,
                    transient_asked=transient, transient_doublings=settling.doublings,
                    transient_drift=settling.drift, align=n_align * interval,
                    align_mismatch=mismatch, renormalization_interval=interval, d0=d0, seed=seed,
                    scaled_norm=scale is not None)  # fmt: skip
    return _finish(logs, interval, blocks, n_intervals, "two-trajectory", math.nan, settings,
                   None if second is None else second[:, None])  # fmt: skip


def largest_lyapunov(system: System, p: np.ndarray, z0: np.ndarray, *, method: str = "tangent",
                     **kwargs) -> LyapunovResult:  # fmt: skip
    """The largest exponent by ``method`` (``tangent`` or ``two-trajectory``)."""
    if method == "tangent":
        kwargs.pop("d0", None)
        renorm = kwargs.pop("renormalize", None)
        kwargs.setdefault("reorthonormalize", renorm)
        return lyapunov_spectrum(system, p, z0, k=1, **kwargs)
    if method == "two-trajectory":
        reorth = kwargs.pop("reorthonormalize", None)
        kwargs.setdefault("renormalize", reorth)
        return two_trajectory(system, p, z0, **kwargs)
    raise ParameterError(f"unknown Lyapunov method {method!r}; known: {', '.join(METHODS)}")
