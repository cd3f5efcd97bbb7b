"""Event-driven stick-slip integration of any :class:`~brakevib.model.contacts.ContactSystem`.

Between transitions the contact modes are fixed and the dynamics smooth; the compiled
DOP853 core (:mod:`._kernel`) integrates them and stops where an event function crosses
zero, located by root finding on the step's interpolant:

* a sliding contact (direction s) reaches vr = 0 (s vr crosses zero): it sticks if the
  force that holds vr = 0 stays within mu_s N, else it slides opposite to that force (its
  sliding reverses; a contact that reached vr = 0 only to rounding, just released, keeps
  its direction);
* a sticking contact needs a force beyond mu_s N (mu_s N - |F| crosses zero): it slides,
  in the direction opposite to that force (friction then pulls the way the force pushed);
* a contact just set sliding off vr = 0 whose slip ends inside the step (a short slip at a
  grazing return) has the step halved until the step ends mid-slip, so that the return is
  located; where no step down to the time resolution does (the slip is below the state's
  rounding), or it never left, it turned back at once and sticks (:func:`_turned_back`).

After each transition every sticking contact is checked again (the other pad's switch can
break it loose), the state is put back on vr = 0 for a contact that sticks, and tangent
vectors, if carried, jump by the transition's saltation matrix (:mod:`.saltation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..errors import DivergenceError, ParameterError
from ..integrate import DEFAULT_BOUND
from ..model.contacts import SLIP_NEGATIVE, SLIP_POSITIVE, SMOOTH, STICK, ContactSystem
from . import _event_kernel as _kernel
from .saltation import saltation_matrix

MODE_NAMES = {SLIP_NEGATIVE: "slip-", STICK: "stick", SLIP_POSITIVE: "slip+", SMOOTH: "smooth"}
STUCK_SPEED = 1e-12
"""|vr| [m/s] below which a contact is taken as sticking at the start of a run."""
SIMULTANEOUS = 1e-13
"""Transitions of two contacts closer in time than this (times max(|t|, 1)) are one."""
MAX_CHATTER = 1000
"""Transitions in a row without time advancing before the run is called Zeno and stopped."""
HOLD_MARGIN = 1e-10
"""A sticking contact whose force is within this fraction of mu_s N at a transition is
released with it: the symmetric pads reach their bounds at the same instant, and one of
them found a hair below its bound would otherwise start its stick phase on the surface."""


@dataclass(frozen=True)
class Transition:
    """One stick/slip transition: at ``time`` contact ``contact`` switched ``kind``
    (``stick``, ``slip`` or ``reversal``); ``before``/``after`` are all contacts' modes,
    ``state`` the state there (after projection onto vr = 0 for a stick)."""

    time: float
    contact: int
    kind: str
    before: tuple[int, ...]
    after: tuple[int, ...]
    state: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class StickSlipRun:
    """An event-driven run: samples ``times`` (n,), ``states`` (n, dim), the contact
    ``modes`` (n, contacts) at each sample, the ``transitions``, the extrema of the
    observed coordinate (``extrema_times``, ``extrema_values``), the ``books`` (integrals
    of the model's power integrands over the run, J), the final state and modes, the final
    tangent vectors (``tangent``, or None) and step counts in ``stats``; ``extrema_found``
    counts the crossings located (the arrays keep the last ``extrema_capacity``)."""

    times: np.ndarray
    states: np.ndarray
    modes: np.ndarray
    transitions: list[Transition]
    extrema_times: np.ndarray
    extrema_values: np.ndarray
    books: dict[str, float]
    final_time: float
    final_state: np.ndarray
    final_modes: np.ndarray
    tangent: np.ndarray | None
    stats: dict[str, int]
    extrema_found: int = 0


def _contact_values(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray):
    out = np.zeros((cs.contacts, 3))
    grad = np.zeros((cs.contacts, 3, cs.dimension))
    cs.contact(float(t), np.ascontiguousarray(z, dtype=float), p, np.ascontiguousarray(modes, dtype=np.int64), out, grad)
    return out, grad


def _holds(force: float, bound: float) -> bool:
    """Whether a contact can stick: the force it needs within mu_s N (with HOLD_MARGIN);
    a contact that needs no force at all holds even without normal load."""
    return force == 0.0 or abs(force) < bound * (1 - HOLD_MARGIN)


def settle_modes(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray,
                 keep: int = -1) -> np.ndarray:  # fmt: skip
    """Modes in which every sticking contact can hold (|F| < mu_s N (1 - HOLD_MARGIN),
    N > 0): the one that needs most beyond its bound is released first, until all hold
    (contact ``keep`` stays stuck)."""
    modes = np.array(modes, dtype=np.int64)
    for _ in range(2 * cs.contacts + 1):
        out, _ = _contact_values(cs, t, z, p, modes)
        excess = [(abs(out[j, 1]) - out[j, 2], j) for j in range(cs.contacts)
                  if j != keep and modes[j] == STICK and not _holds(out[j, 1], out[j, 2])]  # fmt: skip
        if not excess:
            return modes
        _, j = max(excess)
        force = out[j, 1]
        modes[j] = SLIP_NEGATIVE if force > 0 else SLIP_POSITIVE
    raise DivergenceError(f"no consistent stick/slip modes at t = {t:.9g}", time=t)


def initial_modes(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Sliding in the sign of vr, or sticking where vr = 0 and the contact can hold."""
    modes = np.zeros(cs.contacts, dtype=np.int64)
    out, _ = _contact_values(cs, t, z, p, modes)
    for j in range(cs.contacts):
        vr = out[j, 0]
        modes[j] = STICK if abs(vr) <= STUCK_SPEED else (SLIP_POSITIVE if vr > 0 else SLIP_NEGATIVE)
    return settle_modes(cs, t, z, p, modes)


def switch_modes(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray, j: int):
    """The modes after contact ``j``'s event function crossed zero, and the kind of switch
    (``none``: a sliding contact at vr = 0 that cannot hold and is pushed on in its own
    direction keeps sliding; vr reached zero only to rounding, as just after a release)."""
    modes = np.array(modes, dtype=np.int64)
    if modes[j] == STICK:
        out, _ = _contact_values(cs, t, z, p, modes)
        modes[j] = SLIP_NEGATIVE if out[j, 1] > 0 else SLIP_POSITIVE
        return settle_modes(cs, t, z, p, modes), "slip"
    before = modes[j]
    trial = modes.copy()
    trial[j] = STICK
    out, _ = _contact_values(cs, t, z, p, trial)
    if _holds(out[j, 1], out[j, 2]):
        new = settle_modes(cs, t, z, p, trial)
        return new, ("stick" if new[j] == STICK else ("reversal" if new[j] != before else "slip"))
    trial[j] = SLIP_NEGATIVE if out[j, 1] > 0 else SLIP_POSITIVE  # against the force, as a release
    if trial[j] == before:
        return modes, "none"
    return settle_modes(cs, t, z, p, trial), "reversal"


def _crossed(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray, started: set) -> int:
    """A contact that has been sliding and is already at or past vr = 0 (s vr <= 0), or
    -1: two contacts that switch at the same instant (the symmetric pads) are handled one
    after the other. Contacts whose sliding ``started`` at this instant are left out."""
    out, _ = _contact_values(cs, t, z, p, modes)
    for j in range(cs.contacts):
        if j not in started and modes[j] in (SLIP_NEGATIVE, SLIP_POSITIVE) and modes[j] * out[j, 0] <= 0.0:
            return j
    return -1


def _kind(before: int, after: int) -> str:
    if after == STICK:
        return "stick"
    return "slip" if before == STICK else "reversal"


def _arriving(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray, j: int) -> list[int]:
    """Sliding contacts other than ``j`` that reach vr = 0 within SIMULTANEOUS of ``t``
    (at their approach rate in ``modes``): they switch with ``j``, as the two symmetric
    pads of the brake do, instead of being decided by rounding which of them is first."""
    out, grad = _contact_values(cs, t, z, p, modes)
    dz = np.empty(cs.dimension)
    cs.rhs(float(t), np.ascontiguousarray(z), p, np.ascontiguousarray(modes, dtype=np.int64), dz)
    tau = SIMULTANEOUS * max(abs(t), 1.0)
    found = []
    for i in range(cs.contacts):
        if i == j or modes[i] not in (SLIP_NEGATIVE, SLIP_POSITIVE):
            continue
        gap, rate = modes[i] * out[i, 0], modes[i] * float(grad[i, 0] @ dz)
        if gap <= 0.0 or (rate < 0.0 and gap <= -rate * tau):
            found.append(i)
    return found


def _turned_back(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray, j: int):
    """The modes and state where sliding contact ``j``, set off from vr = 0, turned back to
    it at once (a slip too short for the state's rounding, at a grazing return, or none
    at all: the force it needs a hair within mu_s N): it sticks, its force on its way back
    within the bound; the other sticking contacts are settled."""
    stuck = np.array(modes, dtype=np.int64)
    stuck[j] = STICK
    z = _project_on_stick(cs, t, z, p, stuck, j)
    out, grad = _contact_values(cs, t, z, p, stuck)
    dz = np.empty(cs.dimension)
    cs.rhs(float(t), np.ascontiguousarray(z), p, stuck, dz)
    if out[j, 1] * float(grad[j, 1] @ dz) > 0.0 and not _holds(out[j, 1], out[j, 2]):
        raise DivergenceError(f"contact {cs.contact_names[j]!r} turned back to vr = 0 at once at t = {t:.12g} "
                              "with the force that holds it beyond mu_s N and rising", time=t)  # fmt: skip
    return settle_modes(cs, t, z, p, stuck, keep=j), z


def _project_on_stick(cs: ContactSystem, t: float, z: np.ndarray, p: np.ndarray, modes: np.ndarray, j: int):
    out, grad = _contact_values(cs, t, z, p, modes)
    g = grad[j, 0]
    return z - out[j, 0] * g / np.dot(g, g)


def integrate_events(
    cs: ContactSystem,
    p: np.ndarray,
    z0: np.ndarray,
    duration: float,
    *,
    sample_interval: float | None = None,
    t0: float = 0.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_step: float = math.inf,
    tangent: np.ndarray | None = None,
    books: bool = False,
    smooth: bool = False,
    modes: Sequence[int] | None = None,
    breakpoints: Sequence[float] = (),
    bound: float = DEFAULT_BOUND,
    max_transitions: int = 10_000_000,
    extrema_capacity: int = 4096,
    max_steps: int = 100_000_000,
    crossing: tuple[int, float, int] | None = None,
    observed: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> StickSlipRun:
    """Integrate ``cs`` from ``z0`` at ``t0`` for ``duration`` with event-driven stick-slip.

    Samples every ``sample_interval`` (None: only the ends). ``tangent`` (dim, k) are
    tangent vectors carried along with the saltation matrices; ``books`` integrates the
    model's power integrands; ``smooth`` runs the plain sgn/tanh law (no events) with the
    same adaptive integrator; ``modes`` overrides the initial modes; ``breakpoints`` are
    times where the vector field has a kink in time (the end of a braking stop).
    ``crossing`` = (state index, level, direction +1/-1/0) records state ``observed``
    (default the model's) where that state crosses the level (a Poincare section) instead
    of the extrema of the observed coordinate (its velocity crossing 0 both ways).
    """
    n = cs.dimension
    p = np.ascontiguousarray(p, dtype=float)
    z0 = np.array(z0, dtype=float)
    if z0.shape != (n,):
        raise ParameterError(f"initial state has shape {z0.shape}, system {cs.name!r} needs ({n},)")
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration = {duration!r}: must be a positive time")
    if not smooth and cs.check is not None:
        cs.check(p)
    t_end = t0 + duration
    if sample_interval is None:
        out_times = np.array([t_end])
    else:
        if not (math.isfinite(sample_interval) and sample_interval > 0):
            raise ParameterError(f"sample interval = {sample_interval!r}: must be a positive time")
        count = int(math.floor(duration / sample_interval * (1 + 1e-12)))
        out_times = t0 + np.arange(1, count + 1) * sample_interval
    n_out = out_times.size
    out_states = np.empty((n_out, n))
    nc = cs.contacts
    out_modes = np.empty((n_out, nc), dtype=np.int64)
    out_pos = np.zeros(1, dtype=np.int64)
    k = 0 if tangent is None else np.asarray(tangent).shape[1]
    y = np.empty(n + n * k)
    y[:n] = z0
    if k:
        y[n:] = np.asarray(tangent, dtype=float).reshape(n, k).ravel()
    if modes is not None:
        current = np.array(modes, dtype=np.int64)
    elif smooth:
        current = np.full(nc, SMOOTH, dtype=np.int64)
    else:
        current = initial_modes(cs, t0, z0, p)
    first_modes = current.copy()
    quad = np.zeros(len(cs.power_names) if books else 0)
    ext_t = np.zeros(extrema_capacity)
    ext_v = np.zeros(extrema_capacity)
    ext_count = np.zeros(1, dtype=np.int64)
    stats = np.zeros(3, dtype=np.int64)
    tcur = np.array([t0])
    hcur = np.array([0.0])
    stops = sorted(b for b in breakpoints if t0 < b < t_end) + [t_end]
    transitions: list[Transition] = []
    chatter = 0
    obs = cs.observed if observed is None else int(observed)
    vel, level, direction = (cs.velocity_index, 0.0, 0) if crossing is None else crossing
    last_report = t0
    while tcur[0] < t_end:
        seg_end = next(b for b in stops if b > tcur[0])
        code = _kernel.event_segment(
            cs.rhs, cs.jacobian, cs.contact, cs.power, y, n, k, p, current, tcur, seg_end, hcur, rtol, atol,
            max_step, out_times, out_states, out_modes, out_pos, quad, int(vel), obs, float(level), int(direction),
            ext_t, ext_v, ext_count, bound, max_steps, stats,
        )  # fmt: skip
        t = float(tcur[0])
        if code == _kernel.REACHED_END:
            tcur[0] = seg_end
            if seg_end < t_end and not smooth:
                new = settle_modes(cs, seg_end, y[:n], p, current)
                for j in np.nonzero(new != current)[0]:
                    transitions.append(Transition(seg_end, int(j), _kind(current[j], new[j]), tuple(current),
                                                  tuple(new), y[:n].copy()))  # fmt: skip
                current = new
        elif code >= 0:
            j = int(code)
            if transitions and t - transitions[-1].time <= SIMULTANEOUS * max(abs(t), 1.0):
                chatter += 1
                if chatter > MAX_CHATTER:
                    raise DivergenceError(f"stick-slip chatter: {chatter} transitions without time advancing at "
                                          f"t = {t:.12g} (an accumulation of switches)", time=t)  # fmt: skip
            else:
                chatter = 0
            started = set()
            queue = _arriving(cs, t, y[:n], p, current, j)
            for _ in range(3 * nc + 1):
                z = y[:n].copy()
                new, kind = switch_modes(cs, t, z, p, current, j)
                if kind == "none":
                    started.add(j)  # decided at this instant (new = current): not picked again by _crossed
                elif new[j] == STICK:
                    z = _project_on_stick(cs, t, z, p, new, j)
                if k and kind != "none":
                    S = saltation_matrix(cs, t, z, p, current, new, j)
                    y[n:] = (S @ y[n:].reshape(n, k)).ravel()
                y[:n] = z
                if kind != "none":
                    transitions.append(Transition(t, j, kind, tuple(current), tuple(new), z.copy()))
                for i in np.nonzero(new != current)[0]:
                    if i != j:  # released (or stuck) along with j: on record under its own index too
                        transitions.append(Transition(t, int(i), _kind(current[i], new[i]), tuple(current),
                                                      tuple(new), z.copy()))  # fmt: skip
                started |= {i for i in range(nc) if new[i] != STICK and new[i] != current[i]}
                current = new
                # another contact that reached vr = 0 at the same instant (to rounding)
                queue = [i for i in queue if current[i] in (SLIP_NEGATIVE, SLIP_POSITIVE) and i not in started]
                pending = queue.pop(0) if queue else _crossed(cs, t, z, p, current, started)
                if pending < 0:
                    break
                j = pending
            hcur[0] = 0.0  # the new phase chooses its own first step
            if len(transitions) > max_transitions:
                raise DivergenceError(f"more than {max_transitions} stick/slip transitions by t = {t:.6g}", time=t)
        elif code <= _kernel.TURNED_BACK:
            j = _kernel.TURNED_BACK - int(code)
            new, z = _turned_back(cs, t, y[:n], p, current, j)
            if k:
                S = saltation_matrix(cs, t, z, p, current, new, j)
                y[n:] = (S @ y[n:].reshape(n, k)).ravel()
            y[:n] = z
            for i in np.nonzero(new != current)[0]:
                transitions.append(Transition(t, int(i), _kind(current[i], new[i]), tuple(current), tuple(new),
                                              z.copy()))  # fmt: skip
            current = new
            hcur[0] = 0.0
        else:
            what = {_kernel.DIVERGED: f"a state left the box |z| <= {bound:g}",
                    _kernel.STEP_UNDERFLOW: "the step size fell below the time resolution",
                    _kernel.TOO_MANY_STEPS: f"more than {max_steps} steps"}[code]  # fmt: skip
            raise DivergenceError(f"the event-driven run failed at t = {t:.9g}: {what}", time=t)
        if progress is not None and (tcur[0] - last_report) >= 0.01 * duration:
            last_report = float(tcur[0])
            progress(min(1.0, (last_report - t0) / duration))
    if out_pos[0] < n_out:  # the last sample sits at t_end up to rounding
        out_states[out_pos[0]:] = y[:n]
        out_modes[out_pos[0]:] = current
    count = int(ext_count[0])
    order = np.arange(max(0, count - extrema_capacity), count) % extrema_capacity
    times = np.concatenate([[t0], out_times])
    states = np.vstack([z0, out_states])
    all_modes = np.vstack([first_modes, out_modes])
    return StickSlipRun(
        times=times, states=states, modes=all_modes, transitions=transitions,
        extrema_times=ext_t[order].copy(), extrema_values=ext_v[order].copy(),
        books=dict(zip(cs.power_names, map(float, quad))) if books else {},
        final_time=float(tcur[0]), final_state=y[:n].copy(), final_modes=current.copy(),
        tangent=y[n:].reshape(n, k).copy() if k else None,
        stats={"steps": int(stats[0]), "rejected": int(stats[1]), "rhs_calls": int(stats[2]),
               "transitions": len(transitions)},
        extrema_found=count,
    )  # fmt: skip
