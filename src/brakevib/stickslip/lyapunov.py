"""Lyapunov exponents of the non-smooth stick-slip system.

* :func:`saltation_lyapunov` -- tangent vectors integrated with the variational equations
  of each phase's smooth dynamics (dW/dt = J_mode(z) W, in the event integrator's stages)
  and carried across every transition by its saltation matrix
  (:func:`~brakevib.integrate.saltation.saltation_matrix`), QR re-orthonormalised every
  ``interval`` (Benettin et al., Meccanica 15, 1980; Müller, Chaos Solitons Fractals 5,
  1995, for the non-smooth extension). A stick collapses the perturbation of the sticking
  contact's sliding velocity, so exponents beyond the ones the sticks leave can be -inf.
* :func:`two_trajectory_lyapunov` -- the largest exponent from a reference trajectory and
  a neighbour at distance d0, both integrated event-driven (each finds its own
  transitions), renormalised every ``interval`` (Benettin, Galgani & Strelcyn, Phys. Rev.
  A 14, 1976); it needs no Jacobian and no saltation matrix: the cross-check.

Both integrate event-driven (adaptive DOP853 at ``rtol``/``atol``); the tangent method,
given a step ``dt``, by fixed-step RK4 with each switch located inside its step
(:func:`~brakevib.integrate.switching.run_switching`, the ``auto`` treatment), every
interval then a whole number of steps.

Distances use the norm |dz / scale| (``scale``: typical sizes of the states, by default
the displacement and velocity amplitudes of the transient). The uncertainty is the
standard error of the mean over ``blocks`` equal blocks of the run.
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.lyapunov import LyapunovResult
from ..errors import ParameterError
from ..model.contacts import STICK, ContactSystem
from ..integrate.event import initial_modes, integrate_events

HISTORY_POINTS = 200


def _blocks(logs: np.ndarray, interval: float, blocks: int) -> tuple[np.ndarray, np.ndarray]:
    n = logs.shape[0]
    blocks = max(1, min(blocks, n))
    edges = np.linspace(0, n, blocks + 1).astype(int)
    est = np.array([logs[a:b].sum(axis=0) / ((b - a) * interval) for a, b in zip(edges[:-1], edges[1:])])
    if blocks < 2:
        return est, np.full(logs.shape[1], math.nan)
    with np.errstate(invalid="ignore"):
        return est, est.std(axis=0, ddof=1) / math.sqrt(blocks)


def _history(logs: np.ndarray, interval: float) -> tuple[np.ndarray, np.ndarray]:
    cum = np.cumsum(logs, axis=0)
    times = interval * np.arange(1, logs.shape[0] + 1)
    pick = np.unique(np.linspace(0, logs.shape[0] - 1, min(HISTORY_POINTS, logs.shape[0])).astype(int))
    return times[pick], cum[pick] / times[pick, None]


def _advance(cs, p, z, span, t, modes, rtol, atol, dt=None, tangent=None, samples=0):
    """The run over ``span`` from time ``t``, state ``z`` and ``modes`` (tangent vectors
    ``tangent`` carried): event-driven, or with ``dt`` fixed-step RK4 with located switches
    (a whole number of steps); ``samples`` > 0 asks for about that many samples. Returns
    (final state, final modes, final time, final tangent vectors or None, sampled states)."""
    if dt is None:
        run = integrate_events(cs, p, z, span, t0=t, tangent=tangent, modes=modes, rtol=rtol, atol=atol,
                               **({"sample_interval": span / samples} if samples else {}))  # fmt: skip
        return run.final_state, run.final_modes, run.final_time, run.tangent, run.states
    from ..integrate.switching import run_switching

    n = max(1, int(round(span / dt)))
    run = run_switching(cs.system, p, z, dt=dt, n_steps=n, t0=t, every=max(1, n // samples) if samples else n,
                        modes0=modes, tangent=tangent)  # fmt: skip
    return run.final_state, run.final_modes, run.final_time, run.tangent, run.states


def slides_after(cs: ContactSystem, p: np.ndarray, z0: np.ndarray, transient: float, duration: float,
                 dt: float) -> bool:  # fmt: skip
    """Whether every contact slides, without a switch, from ``transient`` on over
    ``duration`` from ``z0`` on the fixed step ``dt``
    (:func:`~brakevib.integrate.switching.run_switching`; a stick in the transient, e.g.
    the load step from rest, does not count): then the motion there is the smooth
    right-hand side's (sgn) and its exponents are those of the fixed-step rules of
    :mod:`brakevib.dynamics.lyapunov` (tangent QR every few steps, a transient that must
    settle, an alignment from the data)."""
    from ..integrate.switching import run_switching

    n = max(1, int(round((transient + duration) / dt)))
    run = run_switching(cs.system, p, z0, dt=dt, n_steps=n, every=n)
    return not any(t.time > transient for t in run.transitions) and not np.any(run.final_modes == STICK)


def _transient(cs, p, z0, transient, rtol, atol, t0=0.0, modes=None, dt=None):
    """(state, modes, time, scale) after the transient; scale from its second half (ones
    without a transient: the start is already on the attractor, e.g. in a sweep)."""
    if transient == 0:
        start = initial_modes(cs, t0, z0, p) if modes is None else np.array(modes, dtype=np.int64)
        return np.array(z0, dtype=float), start, t0, np.ones(cs.dimension)
    z, modes, t, _, states = _advance(cs, p, z0, transient, t0, modes, rtol, atol, dt, samples=2000)
    tail = states[states.shape[0] // 2:]
    half = cs.dimension // 2
    scale = np.empty(cs.dimension)
    for block in (slice(0, half), slice(half, None)):
        size = np.max(np.abs(tail[:, block] - tail[:, block].mean(axis=0)))
        scale[block] = size if size > 0 else 1.0
    return z, modes, t, scale


def _check(transient: float, duration: float, interval: float) -> int:
    for name, value in (("duration", duration), ("interval", interval)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} = {value!r}: must be a positive time")
    if not (math.isfinite(transient) and transient >= 0):
        raise ParameterError(f"transient = {transient!r}: must be a non-negative time")
    count = int(round(duration / interval))
    if count < 2:
        raise ParameterError(f"duration = {duration:g} holds fewer than 2 intervals of {interval:g}")
    return count


def saltation_lyapunov(
    cs: ContactSystem,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    transient: float,
    duration: float,
    interval: float,
    k: int = 1,
    scale: np.ndarray | None = None,
    rtol: float = 1e-11,
    atol: float = 1e-14,
    blocks: int = 10,
    seed: int = 0,
    align: float | None = None,
    t0: float = 0.0,
    modes: np.ndarray | None = None,
    dt: float | None = None,
) -> LyapunovResult:
    """The first ``k`` exponents [1/time] of the stick-slip system by tangent vectors with
    saltation matrices (module doc), after ``transient``, over ``duration``; the tangent
    vectors first align for ``align`` (default two intervals), not counted. The run starts
    at time ``t0`` in contact ``modes`` (default: as ``z0`` suggests); ``dt``: fixed-step
    RK4 with located switches instead of the event-driven integrator (module doc)."""
    interval = _on_grid(interval, dt)
    count = _check(transient, duration, interval)
    n = cs.dimension
    if not 1 <= k <= n:
        raise ParameterError(f"k = {k}: must lie between 1 and the dimension {n}")
    z, modes, t, auto_scale = _transient(cs, p, z0, transient, rtol, atol, t0, modes, dt)
    scale = auto_scale if scale is None else np.asarray(scale, dtype=float)
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, k)))
    W = Q * scale[:, None]  # orthonormal in the scaled norm
    n_align = int(round((2 * interval if align is None else align) / interval))
    logs = np.empty((count + n_align, k))
    for i in range(count + n_align):
        z, modes, t, W, _ = _advance(cs, p, z, interval, t, modes, rtol, atol, dt, tangent=W)
        Q, R = np.linalg.qr(W / scale[:, None])
        d = np.abs(np.diag(R))
        with np.errstate(divide="ignore"):
            logs[i] = np.log(d)
        signs = np.where(np.diag(R) < 0, -1.0, 1.0)
        W = (Q * signs) * scale[:, None]
    logs = logs[n_align:]
    step = {"rtol": rtol} if dt is None else {"dt": dt}
    return _result(logs, interval, blocks, "saltation",
                   dict(transient=transient, duration=count * interval, interval=interval, **step, k=k, seed=seed))


def _on_grid(interval: float, dt: float | None) -> float:
    """``interval`` as a whole number (at least one) of steps ``dt`` (as it is, without)."""
    return interval if dt is None else max(1, int(round(interval / dt))) * dt


def _project(cs, t, z, p, modes):
    """The state moved onto vr = 0 for each sticking contact (removes rounding drift)."""
    out = np.zeros((cs.contacts, 3))
    grad = np.zeros((cs.contacts, 3, cs.dimension))
    cs.contact(float(t), np.ascontiguousarray(z), p, np.ascontiguousarray(modes, dtype=np.int64), out, grad)
    for j in range(cs.contacts):
        if modes[j] == STICK:
            g = grad[j, 0]
            z = z - out[j, 0] * g / np.dot(g, g)
    return z


def two_trajectory_lyapunov(
    cs: ContactSystem,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    transient: float,
    duration: float,
    interval: float,
    d0: float = 1e-7,
    scale: np.ndarray | None = None,
    rtol: float = 1e-11,
    atol: float = 1e-14,
    blocks: int = 10,
    seed: int = 0,
    align: float | None = None,
    t0: float = 0.0,
    modes: np.ndarray | None = None,
) -> LyapunovResult:
    """The largest exponent [1/time] from two event-driven trajectories at scaled distance
    ``d0``, renormalised every ``interval`` (or a little later, once both are in the same
    stick/slip modes, so that the rescaled neighbour starts in consistent modes); the
    separation first aligns for ``align`` (default two intervals), not counted."""
    count = _check(transient, duration, interval)
    n = cs.dimension
    z, modes, t, auto_scale = _transient(cs, p, z0, transient, rtol, atol, t0, modes)
    scale = auto_scale if scale is None else np.asarray(scale, dtype=float)
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(n)
    zp = z + d0 * scale * u / np.linalg.norm(u)
    modes_p = modes.copy()
    zp = _project(cs, t, zp, p, modes_p)
    n_align = int(round((2 * interval if align is None else align) / interval))
    logs = np.empty((count + n_align, 1))
    elapsed = 0.0
    for i in range(count + n_align):
        step = interval
        total = 0.0
        for _ in range(1000):
            z_a, m_a, t_a, _, _ = _advance(cs, p, z, step, t, modes, rtol, atol)
            zp, modes_p, _, _, _ = _advance(cs, p, zp, step, t, modes_p, rtol, atol)
            z, modes, t = z_a, m_a, t_a
            total += step
            if np.array_equal(modes, modes_p):
                break
            step = interval / 50
        d = np.linalg.norm((zp - z) / scale)
        logs[i] = math.log(d / d0)
        zp = _project(cs, t, z + (zp - z) * (d0 / d), p, modes)
        modes_p = modes.copy()
        if i >= n_align:
            elapsed += total
    logs = logs[n_align:]
    # intervals may have been stretched: weight by the time they took
    result = _result(logs, elapsed / count, blocks, "two-trajectory",
                     dict(transient=transient, duration=elapsed, interval=interval, d0=d0, rtol=rtol, seed=seed))
    return result


def _result(logs, interval, blocks, method, settings) -> LyapunovResult:
    block_est, err = _blocks(logs, interval, blocks)
    hist_t, hist = _history(logs, interval)
    total = logs.shape[0] * interval
    return LyapunovResult(exponents=logs.sum(axis=0) / total, uncertainty=err, history_time=hist_t, history=hist,
                          block_exponents=block_est, method=method, settings=settings)  # fmt: skip
