"""Fixed-step RK4 with stick/slip switches located inside the step: the ``auto`` treatment.

:func:`run_switching` integrates any :class:`~brakevib.model.system.System` with
``contacts`` (:class:`~brakevib.model.contacts.ContactSystem`) on the fixed time grid of
plain RK4: each contact is sliding (in a known direction) or sticking, the mode kernels
give the dynamics, and where a contact's event function crosses zero inside a step the
switch is located there, done by the rules of :mod:`brakevib.integrate.event`, and the
rest of the step is integrated in the new modes (the compiled core,
:mod:`._switching_kernel`). Tangent vectors, if asked for, are advanced in the RK4 stages
with the Jacobian of the current modes, jumped by the saltation matrix at every switch
(:mod:`.saltation`) and orthonormalised every ``qr_every`` steps, for the Lyapunov
spectrum across the switches (Müller, Chaos Solitons Fractals 5, 1995).

The event-driven :func:`~brakevib.integrate.event.integrate_events` (adaptive DOP853) is
the reference it is tested against; this one keeps RK4's time grid, so samples,
stroboscopic maps and maxima keep their fixed-step rules, and it runs in the ensemble
engine (:func:`brakevib.ensemble.kernel.contact_ensemble`, the same step per lane).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DivergenceError, ParameterError
from ..model.contacts import STICK, ContactSystem
from ..model.system import rhs_kernel
from . import DEFAULT_BOUND
from . import _switching_kernel as _kernel
from .event import Transition, _contact_values, initial_modes

KIND_NAMES = {_kernel.KIND_STICK: "stick", _kernel.KIND_SLIP: "slip", _kernel.KIND_REVERSAL: "reversal"}


@dataclass(frozen=True)
class SwitchingRun:
    """A run of :func:`run_switching`: samples every ``every`` steps (``times`` (m,),
    ``states`` (m, dim), contact ``modes`` (m, contacts), the start included), the
    ``transitions`` (:class:`~brakevib.integrate.event.Transition`, located in time), the
    final time, state and modes, the final tangent vectors ``tangent`` (dim, k) or None,
    and ``log_r`` (k,), the sums of log |R_ii| of their orthonormalisations (the Lyapunov
    spectrum is ``log_r / (final_time - t0)`` once ``qr_every`` divides the steps)."""

    times: np.ndarray
    states: np.ndarray
    modes: np.ndarray
    transitions: list[Transition]
    final_time: float
    final_state: np.ndarray
    final_modes: np.ndarray
    tangent: np.ndarray | None
    log_r: np.ndarray
    dt: float


def contacts_of(system) -> ContactSystem:
    """The system's contacts; ParameterError for a system without any."""
    cs = getattr(system, "contacts", None)
    if cs is None:
        raise ParameterError(f"system {system.name!r} has no friction contacts: nothing to switch")
    return cs


def kinks_of(system, p: np.ndarray) -> np.ndarray:
    """The sorted times where ``system``'s right-hand side at ``p`` has a kink in t
    (:attr:`~brakevib.model.system.Recorded.breakpoints`: a braking stop's end), at which
    the switching step is split (:func:`._switching_kernel.kinked_step`)."""
    record = getattr(system, "record", None)
    return np.array(sorted(record(p).breakpoints) if record is not None else [], dtype=float)


def record_capacity(contacts: int) -> int:
    """Transition records the compiled core may write between flushes: twice what one
    step may produce before it is called Zeno."""
    return 2 * _kernel.MAX_SWITCHES_PER_STEP * (3 * contacts + 1) * contacts + 1024


def onto_sticking(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray,
                  W: np.ndarray) -> np.ndarray:
    """Tangent vectors ``W`` (dim, k) of a run that starts with sticking contacts, each put
    on the stick constraints' tangent space (d vr_j = 0 for every sticking j: the
    Euclidean projection along the gradients of their vr) and brought back to its norm;
    ``W`` itself where nothing sticks. A vector off that space is no perturbation of a
    sticking state (the stick mode holds d vr at whatever it is, so such a vector drifts
    without bound: a spurious positive exponent)."""
    stuck = [j for j in range(cs.contacts) if modes[j] == STICK]
    if not stuck:
        return W
    _, grad = _contact_values(cs, t, z, p, np.asarray(modes, dtype=np.int64))
    A = grad[stuck, 0, :]
    out = W - A.T @ np.linalg.solve(A @ A.T, A @ W)
    norms, kept = np.linalg.norm(W, axis=0), np.linalg.norm(out, axis=0)
    return np.ascontiguousarray(out * np.where(kept > 0, norms / np.where(kept > 0, kept, 1.0), 0.0))


def run_switching(
    system,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    dt: float,
    n_steps: int,
    t0: float = 0.0,
    every: int = 1,
    modes0=None,
    vectors: int = 0,
    qr_every: int = 0,
    bound: float = DEFAULT_BOUND,
    tangent: np.ndarray | None = None,
) -> SwitchingRun:
    """Integrate ``system`` (one with ``contacts``) from ``z0`` at ``t0`` for ``n_steps``
    RK4 steps of ``dt`` with located stick/slip switches (module doc).

    ``modes0``: the initial contact modes (default :func:`~brakevib.integrate.event.initial_modes`,
    sliding in the sign of vr, sticking where vr = 0 and the contact can hold).
    ``vectors`` > 0 carries that many tangent vectors (``tangent`` (dim, k) as given,
    default orthonormal random ones of seed 0), orthonormalised every ``qr_every`` steps
    (0: never). A step with a kink of the right-hand side in t (:func:`kinks_of`) is
    taken in parts that end at its sides. Raises :class:`DivergenceError` when the state leaves |z_i| <= ``bound``,
    the switches accumulate (Zeno) or no consistent modes exist.
    """
    cs = contacts_of(system)
    n = cs.dimension
    p = np.ascontiguousarray(p, dtype=float)
    z = np.array(z0, dtype=float)
    if z.shape != (n,):
        raise ParameterError(f"initial state has shape {z.shape}, system {cs.name!r} needs ({n},)")
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt = {dt!r}: must be a positive step")
    n_steps, every, vectors, qr_every = int(n_steps), int(every), int(vectors), int(qr_every)
    if n_steps < 1 or every < 1:
        raise ParameterError(f"n_steps = {n_steps}, every = {every}: both must be at least 1")
    if not 0 <= vectors <= n or qr_every < 0:
        raise ParameterError(f"vectors = {vectors} must lie in 0 .. {n}, qr_every = {qr_every} must be >= 0")
    if cs.check is not None:
        cs.check(p)
    modes = initial_modes(cs, t0, z, p) if modes0 is None else np.array(modes0, dtype=np.int64)
    if modes.shape != (cs.contacts,):
        raise ParameterError(f"modes0 has shape {modes.shape}, system {cs.name!r} has {cs.contacts} contacts")
    if tangent is not None:
        W = np.array(tangent, dtype=float).reshape(n, -1)
        vectors = W.shape[1]
    elif vectors:
        W = np.linalg.qr(np.random.default_rng(0).standard_normal((n, vectors)))[0]
    else:
        W = np.empty((n, 0))
    W = np.ascontiguousarray(onto_sticking(cs, t0, z, p, modes, W) if vectors else W)
    rows = n_steps // every
    states = np.empty((rows + 1, n))
    out_modes = np.empty((rows + 1, cs.contacts), dtype=np.int64)
    states[0], out_modes[0] = z, modes
    pos = np.array([0, 1], dtype=np.int64)
    log_r = np.zeros(vectors)
    cap = record_capacity(cs.contacts)
    rec_times = np.empty(cap)
    rec_ints = np.empty((cap, _kernel.RECORD_WIDTH + 2 * cs.contacts), dtype=np.int64)
    rec_states = np.empty((cap, n))
    rec_count = np.zeros(1, dtype=np.int64)
    chatter = np.zeros(3)
    transitions: list[Transition] = []
    kinks = kinks_of(system, p)
    slide = int(cs.velocities is not None)
    velocities = cs.velocities or _unused
    while True:
        code = _kernel.switching_segment(
            cs.rhs, cs.jacobian, cs.contact, velocities, slide, z, W, p, modes, float(t0), float(dt), n_steps, every, pos, states,
            out_modes, qr_every, log_r, rec_times, rec_ints, rec_states, rec_count, chatter, float(bound), kinks,
        )  # fmt: skip
        transitions += _transitions(rec_times, rec_ints, rec_states, int(rec_count[0]), cs.contacts)
        rec_count[0] = 0
        if code == _kernel.FINISHED:
            break
        if code != _kernel.FLUSH:
            raise DivergenceError(_failure(code, t0 + pos[0] * dt, bound), time=float(t0 + pos[0] * dt))
    times = t0 + np.arange(rows + 1) * (every * dt)
    return SwitchingRun(
        times=times, states=states, modes=out_modes, transitions=transitions, final_time=float(t0 + n_steps * dt),
        final_state=z, final_modes=modes, tangent=W if vectors else None, log_r=log_r, dt=float(dt),
    )  # fmt: skip


@rhs_kernel
def _unused(t, z, p, out):  # the kernel passed for an optional one the contacts lack
    pass


def _transitions(times, ints, states, count, nc) -> list[Transition]:
    w = _kernel.RECORD_WIDTH
    return [Transition(float(times[i]), int(ints[i, 0]), KIND_NAMES[int(ints[i, 1])], tuple(int(m) for m in ints[i, w:w + nc]),
                       tuple(int(m) for m in ints[i, w + nc:w + 2 * nc]), states[i].copy())
            for i in range(count)]  # fmt: skip


def _failure(code: int, t: float, bound: float) -> str:
    what = {_kernel.DIVERGED: f"a state left the box |z| <= {bound:g}",
            _kernel.ZENO: "stick-slip chatter: the switches accumulate (Zeno)",
            _kernel.INCONSISTENT: "no consistent stick/slip modes",
            _kernel.NOT_FINITE: "a tangent vector is no longer finite",
            _kernel.STALLED: "its parts no longer advance the time (a contact slides against its mode)"}[code]  # fmt: skip
    return f"the switching RK4 run failed in the step from t = {t:.9g}: {what}"
