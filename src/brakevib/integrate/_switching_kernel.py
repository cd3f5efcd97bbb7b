"""The compiled core of the ``auto`` treatment: fixed-step RK4 with contact modes, each
stick/slip switch located inside the step.

One call of :func:`switching_step` advances a state (and k tangent vectors) by one RK4
step of ``dt`` in the current contact modes. Where an event function of a contact (s vr
while sliding in direction s, mu_s N - |F| while sticking: those of
:mod:`brakevib.integrate.event`) changes sign over the step, the switch is located:

1. a first guess from the cubic Hermite interpolant of the event function over the
   step, from its values and time derivatives grad g . f at both ends;
2. refined by the Illinois method on tau -> g(RK4 sub-step of length tau from the step's
   start), so that the switch lies on the integrator's own solution (the sub-step is of
   the method's order: a located switch keeps RK4 fourth-order);
3. the switch is done with the rules of :mod:`brakevib.integrate.event` (compiled here:
   :func:`_settle`, :func:`_switch`, :func:`_arriving`, :func:`_crossed`; the same
   constants), the state projected onto vr = 0 for a contact that sticks, the tangent
   vectors jumped by the saltation matrix (:mod:`brakevib.integrate.saltation`);
4. the rest of the step is integrated in the new modes from the switch, so the time grid
   stays that of plain RK4 (a step without a switch is plain RK4, bit for bit).

Every trajectory's arithmetic depends on its own data only, so an ensemble lane and the
same run alone agree bit for bit.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import types

from ..model.contacts import SLIP_NEGATIVE, SLIP_POSITIVE, STICK, ContactType, ModeJacobianType, ModeRhsType
from ..model.system import NO_REFCOUNT, RhsType, compiled_on_first_use
from ._event_kernel import illinois
from .event import HOLD_MARGIN, MAX_CHATTER, SIMULTANEOUS

KIND_STICK, KIND_SLIP, KIND_REVERSAL, KIND_NONE = 0, 1, 2, 3
"""Codes of the switch kinds (``Transition.kind`` ``stick``, ``slip``, ``reversal``;
``KIND_NONE``: the contact keeps its mode, no switch)."""
FINISHED, FLUSH, DIVERGED, ZENO, INCONSISTENT, NOT_FINITE, STALLED = 0, 1, -2, -5, -6, -7, -8
"""Return codes of :func:`switching_segment` (and, negative, of :func:`switching_step`)."""
MAX_SWITCHES_PER_STEP = 256
"""Switch events inside one step beyond which the run is called Zeno; also the most parts
a step is taken in (beyond them, or where a part no longer advances the time, STALLED)."""
MAX_HALVINGS = 60
"""Halvings of a sub-step in which a contact that just started sliding turns back to
vr = 0 (beyond them the sub-step is taken whole)."""
RECORD_WIDTH = 2
KINK_WIDTH = 8.0
"""Half the width, in units of eps max(|t_k|, 1), of the short part a step containing a
kink t_k of the right-hand side in t is taken in (:func:`kinked_step`): wide enough that
both its ends lie on the sides of the kink as the right-hand side rounds it (a braking
stop's v0 - a t changes sign within 1.5 eps t_k of t_k = v0 / a)."""
"""Integer columns of a transition record before the modes: contact, kind."""
ROUNDING_WIDTH = 16.0
"""An event value within this many eps max |z_i| of zero is zero to the state's rounding
(a vr is a difference of state entries)."""


@nb.njit(cache=True)
def workspace(n, nc, k):
    """Work arrays of :func:`switching_step` for n states, nc contacts, k tangent vectors."""
    f = (np.empty((4, n)), np.empty(n), np.empty(n), np.empty((4, n, k)), np.empty((n, k)), np.empty((n, k)),
         np.zeros((nc, 3)), np.zeros((nc, 3, n)), np.zeros((nc, 3)), np.zeros((nc, 3, n)),
         np.empty(nc), np.empty(nc), np.empty(n), np.empty(n), np.zeros((n, n)), np.empty(n), np.empty(n))  # fmt: skip
    m = (np.empty(nc, dtype=np.int64), np.empty(nc, dtype=np.int64), np.empty(nc, dtype=np.int64),
         np.empty(nc, dtype=np.int64))  # fmt: skip
    return f, m


@nb.njit(cache=True)
def start_values(n, nc):
    """What :func:`switching_step` keeps of a step's end for the next one's start: the
    contact values and gradients, the event functions, and (known, time): the end of an
    accepted step is the next start where the next step starts at that very time."""
    return np.zeros((nc, 3)), np.zeros((nc, 3, n)), np.zeros(nc), np.zeros(2)


# -- one RK4 sub-step ----------------------------------------------------------------------


@nb.njit(cache=True, **NO_REFCOUNT)
def _rk4(rhs, jac, t, h, z, W, p, modes, K, tmp, out, KW, tmpW, outW, J, tangent, fresh=False):
    """``out`` = one RK4 step of length ``h`` from ``z`` at ``t`` in ``modes``
    (``integrate.rk4.rk4_step``'s arithmetic; ``K[0]`` keeps dz/dt at the start); with
    ``tangent``, ``outW`` = the columns of ``W`` advanced in the same stages with the
    Jacobian at each stage's state (``tangent_segment``'s arithmetic). ``fresh``: ``K[0]``
    already holds dz/dt at ``z``, ``t`` in ``modes`` (a sub-step of another length from the
    same start: the same value, not computed again)."""
    n = z.size
    k = W.shape[1]
    half = 0.5 * h
    for i in range(n):
        tmp[i] = z[i]
    if tangent:
        for i in range(n):
            for c in range(k):
                tmpW[i, c] = W[i, c]
    for stage in range(4):
        ts = t if stage == 0 else (t + half if stage < 3 else t + h)
        if tangent:
            jac(ts, tmp, p, modes, J)
        if stage > 0 or not fresh:
            rhs(ts, tmp, p, modes, K[stage])
        if tangent:
            for i in range(n):
                for c in range(k):
                    s = 0.0
                    for m in range(n):
                        s += J[i, m] * tmpW[m, c]
                    KW[stage, i, c] = s
        if stage < 3:
            a = h if stage == 2 else half
            for i in range(n):
                tmp[i] = z[i] + a * K[stage, i]
            if tangent:
                for i in range(n):
                    for c in range(k):
                        tmpW[i, c] = W[i, c] + a * KW[stage, i, c]
    sixth = h / 6.0
    for i in range(n):
        out[i] = z[i] + sixth * (K[0, i] + 2.0 * (K[1, i] + K[2, i]) + K[3, i])
    if tangent:
        for i in range(n):
            for c in range(k):
                outW[i, c] = W[i, c] + sixth * (KW[0, i, c] + 2.0 * (KW[1, i, c] + KW[2, i, c]) + KW[3, i, c])


# -- event functions and the switch rules of integrate.event ---------------------------------


@nb.njit(cache=True, **NO_REFCOUNT)
def _event_values(contact, t, z, p, modes, cout, cgrad, g):
    """g_j: s vr while sliding in direction s, mu_s N - |F| while sticking."""
    contact(t, z, p, modes, cout, cgrad)
    for j in range(modes.size):
        if modes[j] == STICK:
            g[j] = cout[j, 2] - abs(cout[j, 1])
        else:
            g[j] = modes[j] * cout[j, 0]


@nb.njit(cache=True, **NO_REFCOUNT)
def _event_values_of(cout_in, cgrad_in, modes, cout, cgrad, g):
    """:func:`_event_values` from contact values already computed (``cout_in``,
    ``cgrad_in``, at the same state and modes): copied, g from them the same way."""
    for j in range(modes.size):
        for c in range(3):
            cout[j, c] = cout_in[j, c]
            for i in range(cgrad.shape[2]):
                cgrad[j, c, i] = cgrad_in[j, c, i]
        if modes[j] == STICK:
            g[j] = cout[j, 2] - abs(cout[j, 1])
        else:
            g[j] = modes[j] * cout[j, 0]


@nb.njit(cache=True, **NO_REFCOUNT)
def _event_rate(cout, cgrad, modes, j, f):
    """dg_j/dt = grad g_j . f (``saltation.event_normal`` . f)."""
    s = 0.0
    if modes[j] == STICK:
        sign = 1.0 if cout[j, 1] > 0 else (-1.0 if cout[j, 1] < 0 else 0.0)
        for i in range(f.size):
            s += (cgrad[j, 2, i] - sign * cgrad[j, 1, i]) * f[i]
    else:
        for i in range(f.size):
            s += modes[j] * cgrad[j, 0, i] * f[i]
    return s


@nb.njit(cache=True, **NO_REFCOUNT)
def _holds(force, bound):
    return force == 0.0 or abs(force) < bound * (1 - HOLD_MARGIN)


@nb.njit(cache=True, **NO_REFCOUNT)
def _settle(contact, t, z, p, modes, cout, cgrad, keep=-1, known=False):
    """``event.settle_modes`` in place (contact ``keep`` stays stuck); False where no
    consistent modes exist. ``known``: ``cout``, ``cgrad`` already hold the contact values
    at ``z`` in ``modes`` (not computed again). Where it returns True they hold those of
    the settled modes."""
    nc = modes.size
    for it in range(2 * nc + 1):
        if it > 0 or not known:
            contact(t, z, p, modes, cout, cgrad)
        worst, excess = -1, 0.0
        for j in range(nc):
            if j != keep and modes[j] == STICK and not _holds(cout[j, 1], cout[j, 2]):
                e = abs(cout[j, 1]) - cout[j, 2]
                if worst < 0 or e >= excess:  # Python's max of (excess, j): the last of equals
                    worst, excess = j, e
        if worst < 0:
            return True
        modes[worst] = SLIP_NEGATIVE if cout[worst, 1] > 0 else SLIP_POSITIVE
    return False


@nb.njit(cache=True, **NO_REFCOUNT)
def _switch(contact, t, z, p, modes, new, j, cout, cgrad):
    """``event.switch_modes``: ``new`` = the modes after contact ``j``'s event; returns
    the kind's code (KIND_NONE: ``new`` = ``modes``), or -1 where no consistent modes exist.
    Unless KIND_NONE, ``cout``, ``cgrad`` then hold the contact values at ``z`` in ``new``."""
    for i in range(modes.size):
        new[i] = modes[i]
    if modes[j] == STICK:
        contact(t, z, p, modes, cout, cgrad)
        new[j] = SLIP_NEGATIVE if cout[j, 1] > 0 else SLIP_POSITIVE
        return KIND_SLIP if _settle(contact, t, z, p, new, cout, cgrad) else -1
    before = modes[j]
    new[j] = STICK
    contact(t, z, p, new, cout, cgrad)
    if _holds(cout[j, 1], cout[j, 2]):
        if not _settle(contact, t, z, p, new, cout, cgrad, -1, True):
            return -1
        if new[j] == STICK:
            return KIND_STICK
        return KIND_REVERSAL if new[j] != before else KIND_SLIP
    new[j] = SLIP_NEGATIVE if cout[j, 1] > 0 else SLIP_POSITIVE  # against the force, as a release
    if new[j] == before:  # pushed on its own way: it keeps sliding (vr = 0 only to rounding)
        return KIND_NONE
    return KIND_REVERSAL if _settle(contact, t, z, p, new, cout, cgrad) else -1


@nb.njit(cache=True, **NO_REFCOUNT)
def _kind(before, after):
    if after == STICK:
        return KIND_STICK
    return KIND_SLIP if before == STICK else KIND_REVERSAL


@nb.njit(cache=True, **NO_REFCOUNT)
def _arriving(rhs, contact, t, z, p, modes, j, cout, cgrad, dz, queue):
    """``event._arriving``: the sliding contacts other than ``j`` that reach vr = 0 within
    SIMULTANEOUS of ``t``, into ``queue``; returns how many."""
    contact(t, z, p, modes, cout, cgrad)
    rhs(t, z, p, modes, dz)
    tau = SIMULTANEOUS * max(abs(t), 1.0)
    count = 0
    for i in range(modes.size):
        if i == j or modes[i] == STICK:
            continue
        gap = modes[i] * cout[i, 0]
        rate = 0.0
        for m in range(z.size):
            rate += cgrad[i, 0, m] * dz[m]
        rate *= modes[i]
        if gap <= 0.0 or (rate < 0.0 and gap <= -rate * tau):
            queue[count] = i
            count += 1
    return count


@nb.njit(cache=True, **NO_REFCOUNT)
def _crossed(contact, t, z, p, modes, started, cout, cgrad):
    """``event._crossed``: a sliding contact not ``started`` at or past vr = 0, or -1."""
    contact(t, z, p, modes, cout, cgrad)
    for j in range(modes.size):
        if started[j] == 0 and modes[j] != STICK and modes[j] * cout[j, 0] <= 0.0:
            return j
    return -1


@nb.njit(cache=True, **NO_REFCOUNT)
def _jump(rhs, contact, t, z, W, p, before, after, j, cout, cgrad, fa, fb):
    """W <- S W, S the saltation matrix of contact ``j``'s event ``before`` -> ``after``
    at ``z`` (``saltation.saltation_matrix``)."""
    n, k = W.shape
    contact(t, z, p, before, cout, cgrad)
    rhs(t, z, p, before, fa)
    rhs(t, z, p, after, fb)
    rate = _event_rate(cout, cgrad, before, j, fa)
    if rate == 0.0:
        return
    sign = 0.0
    if before[j] == STICK:
        sign = 1.0 if cout[j, 1] > 0 else (-1.0 if cout[j, 1] < 0 else 0.0)
    for c in range(k):
        dot = 0.0
        for m in range(n):
            nm = (cgrad[j, 2, m] - sign * cgrad[j, 1, m]) if before[j] == STICK else before[j] * cgrad[j, 0, m]
            dot += nm * W[m, c]
        dot /= rate
        for i in range(n):
            W[i, c] += (fb[i] - fa[i]) * dot


@nb.njit(cache=True, **NO_REFCOUNT)
def _record(rec, t, j, kind, before, after, z):
    """Transition ``j`` of ``kind`` at ``t`` into the buffers ``rec`` = (times, ints,
    states, count) while they have room; the count always goes up."""
    times, ints, states, count = rec
    c = count[0]
    if c < times.size:
        times[c] = t
        ints[c, 0] = j
        ints[c, 1] = kind
        nc = before.size
        for i in range(nc):
            ints[c, RECORD_WIDTH + i] = before[i]
            ints[c, RECORD_WIDTH + nc + i] = after[i]
        for i in range(z.size):
            states[c, i] = z[i]
    count[0] = c + 1


@nb.njit(cache=True, **NO_REFCOUNT)
def _chatters(t, chatter):
    """Count a switch at ``t`` in ``chatter`` (see :func:`switching_step`): True where more
    than MAX_CHATTER came in a row without time advancing (Zeno)."""
    if chatter[1] > 0 and t - chatter[2] <= SIMULTANEOUS * max(abs(t), 1.0):
        chatter[0] += 1
        return chatter[0] > MAX_CHATTER
    chatter[0] = 0
    return False


@nb.njit(cache=True, **NO_REFCOUNT)
def _project_on_stick(contact, t, z, p, modes, j, cout, cgrad, known=False):
    """``event._project_on_stick`` in place: ``z`` put back on contact ``j``'s vr = 0
    (``known``: ``cout``, ``cgrad`` already hold the contact values at ``z`` in ``modes``)."""
    n = z.size
    if not known:
        contact(t, z, p, modes, cout, cgrad)
    gg = 0.0
    for i in range(n):
        gg += cgrad[j, 0, i] * cgrad[j, 0, i]
    vr = cout[j, 0]
    for i in range(n):
        z[i] = z[i] - vr * cgrad[j, 0, i] / gg


@nb.njit(cache=True, **NO_REFCOUNT)
def _do_switch(rhs, contact, t, z, W, p, modes, j, ws, rec, tangent, chatter):
    """The switches at ``t`` starting with contact ``j`` (the loop of
    ``event.integrate_events``): modes, projection, saltation, records. Returns 0, 1
    where ``f[6]``, ``f[7]`` hold the contact values at the final ``z`` in the final
    modes (its last look, :func:`_crossed`, found nothing), or a failure code."""
    f, m = ws
    cout, cgrad, dz, fa, fb = f[6], f[7], f[12], f[15], f[16]
    new, queue, started, spare = m
    nc = modes.size
    n = z.size
    if _chatters(t, chatter):
        return ZENO
    for i in range(nc):
        started[i] = 0
    count = _arriving(rhs, contact, t, z, p, modes, j, cout, cgrad, dz, queue)
    for _ in range(3 * nc + 1):
        kind = _switch(contact, t, z, p, modes, new, j, cout, cgrad)
        if kind < 0:
            return INCONSISTENT
        if kind == KIND_NONE:
            started[j] = 1  # decided at this instant (new = modes): not picked again by _crossed
        elif new[j] == STICK:
            _project_on_stick(contact, t, z, p, new, j, cout, cgrad, True)
        if tangent and kind != KIND_NONE:
            _jump(rhs, contact, t, z, W, p, modes, new, j, cout, cgrad, fa, fb)
        if kind != KIND_NONE:
            _record(rec, t, j, kind, modes, new, z)
        for i in range(nc):
            if i != j and new[i] != modes[i]:  # released (or stuck) along with j
                _record(rec, t, i, _kind(modes[i], new[i]), modes, new, z)
        for i in range(nc):
            if new[i] != STICK and new[i] != modes[i]:
                started[i] = 1
            modes[i] = new[i]
        kept = 0
        for q in range(count):
            i = queue[q]
            if modes[i] != STICK and started[i] == 0:
                queue[kept] = i
                kept += 1
        count = kept
        if count > 0:
            pending = queue[0]
            for q in range(1, count):
                queue[q - 1] = queue[q]
            count -= 1
        else:
            pending = _crossed(contact, t, z, p, modes, started, cout, cgrad)
            if pending < 0:
                chatter[1] = 1
                chatter[2] = t
                return 1
        if pending < 0:
            break
        j = pending
    chatter[1] = 1
    chatter[2] = t
    return 0


@nb.njit(cache=True, **NO_REFCOUNT)
def _turn_back(rhs, contact, t, z, W, p, modes, j, ws, rec, tangent, chatter):
    """``event._turned_back``: sliding contact ``j``, set off from vr = 0, turned back to it
    at once: it sticks (projected onto vr = 0, tangents jumped, recorded) and the other
    sticking contacts are settled. Returns 0, INCONSISTENT where the force that holds it
    is beyond mu_s N and rising, or ZENO."""
    f, m = ws
    cout, cgrad, dz, fa, fb = f[6], f[7], f[12], f[15], f[16]
    new = m[0]
    nc = modes.size
    n = z.size
    if _chatters(t, chatter):
        return ZENO
    for i in range(nc):
        new[i] = modes[i]
    new[j] = STICK
    _project_on_stick(contact, t, z, p, new, j, cout, cgrad)
    contact(t, z, p, new, cout, cgrad)
    rhs(t, z, p, new, dz)
    rate = 0.0
    for i in range(n):
        rate += cgrad[j, 1, i] * dz[i]
    if cout[j, 1] * rate > 0.0 and not _holds(cout[j, 1], cout[j, 2]):
        return INCONSISTENT
    if not _settle(contact, t, z, p, new, cout, cgrad, j):
        return INCONSISTENT
    if tangent:
        _jump(rhs, contact, t, z, W, p, modes, new, j, cout, cgrad, fa, fb)
    for i in range(nc):
        if new[i] != modes[i]:
            _record(rec, t, i, _kind(modes[i], new[i]), modes, new, z)
    for i in range(nc):
        modes[i] = new[i]
    chatter[1] = 1
    chatter[2] = t
    return 0


@nb.njit(cache=True, **NO_REFCOUNT)
def _locate(rhs, jac, contact, t, z, W, p, modes, h, j, a, ga, b, gb, guess, ws):
    """The time after ``t`` at which contact ``j``'s event function, along RK4 sub-steps
    from ``z``, reaches <= 0 (Illinois between ``a`` (g > 0) and ``b`` (g <= 0), first
    trial ``guess``); the sub-step's state goes to ``f[2]``."""
    f, _ = ws
    K, tmp, zb, cout, cgrad, g, J = f[0], f[1], f[2], f[8], f[9], f[11], f[14]
    KW, tmpW, outW = f[3], f[4], f[5]
    m = guess if a < guess < b else (a * gb - b * ga) / (gb - ga)
    side = 0
    for _ in range(200):
        if not (a < m < b):
            m = 0.5 * (a + b)
        if b - a <= 4.0 * np.finfo(np.float64).eps * max(abs(t + b), 1e-300):
            break
        _rk4(rhs, jac, t, m, z, W, p, modes, K, tmp, zb, KW, tmpW, outW, J, False, True)
        _event_values(contact, t + m, zb, p, modes, cout, cgrad, g)
        gm = g[j]
        a, ga, b, gb, side = illinois(a, ga, b, gb, side, m, gm)
        if gm == 0.0:
            break
        m = (a * gb - b * ga) / (gb - ga)
    return b


@nb.njit(cache=True, **NO_REFCOUNT)
def _hermite_guess(g0, g1, d0, d1, h):
    """The first root in (0, h) of the cubic Hermite interpolant with values g0 > 0,
    g1 <= 0 and derivatives d0, d1 at the ends (bisection on the cubic), as a time."""
    a, b = 0.0, 1.0
    for _ in range(60):
        x = 0.5 * (a + b)
        x2 = x * x
        x3 = x2 * x
        v = (2 * x3 - 3 * x2 + 1) * g0 + (x3 - 2 * x2 + x) * h * d0 + (-2 * x3 + 3 * x2) * g1 + (x3 - x2) * h * d1
        if v > 0.0:
            a = x
        else:
            b = x
    return b * h


@nb.njit(cache=True, **NO_REFCOUNT)
def _at_rounding(g, z):
    """Whether event value ``g`` is zero to the rounding of the state ``z`` (within
    ROUNDING_WIDTH eps max |z_i|)."""
    top = 0.0
    for i in range(z.size):
        top = max(top, abs(z[i]))
    return abs(g) <= ROUNDING_WIDTH * np.finfo(np.float64).eps * top


@nb.njit(cache=True, **NO_REFCOUNT)
def _turned_at_once(cout0, cgrad0, cout1, cgrad1, g0, g1, modes, f0, f1):
    """The first sliding contact at or past vr = 0 at both ends of a sub-step (g <= 0 at
    its start, < 0 at its end) that never left: it heads on past vr = 0 at the start
    (grad g . f < 0, with ``f0``), or does not move at the start and heads on at the end
    (``f1``); -1 where none."""
    for j in range(modes.size):
        if modes[j] != STICK and g0[j] <= 0.0 and g1[j] < 0.0:
            rate = _event_rate(cout0, cgrad0, modes, j, f0)
            if rate < 0.0 or (rate == 0.0 and _event_rate(cout1, cgrad1, modes, j, f1) < 0.0):
                return j
    return -1


@nb.njit(cache=True, inline="always")
def _accept(z, z1, W, W1, tangent):
    for i in range(z.size):
        z[i] = z1[i]
    if tangent:
        for i in range(W.shape[0]):
            for c in range(W.shape[1]):
                W[i, c] = W1[i, c]


@nb.njit(cache=True, **NO_REFCOUNT)
def switching_step(rhs, jac, contact, t, dt, z, W, p, modes, ws, rec, chatter, start):
    """Advance ``z`` (and the columns of ``W``) in place by one RK4 step of ``dt`` from
    ``t``, switching the contact ``modes`` where their event functions cross zero inside
    the step (module doc). ``chatter`` (float64[3]): transitions in a row without time
    advancing, whether one happened, the time of the last. ``start``
    (:func:`start_values`): the event values at the start, if known (set ``start[3][0]``
    to 0 when ``z`` or ``modes`` changed in between). Returns the number of switch events
    in the step, or ZENO / INCONSISTENT / STALLED (a step that cannot go on: the loop
    here makes at most (2 MAX_SWITCHES_PER_STEP + 2) (MAX_HALVINGS + 1) trials: at most
    that many switch events and parts, each after at most MAX_HALVINGS halvings)."""
    f, _ = ws
    K, tmp, z1, KW, tmpW, W1 = f[0], f[1], f[2], f[3], f[4], f[5]
    cout1, cgrad1, g1, f1, J = f[8], f[9], f[11], f[12], f[14]
    cout0, cgrad0, g0, known = start
    nc = modes.size
    tangent = W.shape[1] > 0
    t_end = t + dt
    ts = t
    h = dt
    events = 0
    halved = 0
    parts = 0
    turned = -1
    part = False
    whole = False
    h_whole = h
    leaving = 0
    if not (known[0] != 0.0 and known[1] == t):
        _event_values(contact, ts, z, p, modes, cout0, cgrad0, g0)
    known[0] = 0.0
    ending = False  # f[6], f[7]: the contact values at ts (the end of the last switch)
    while True:
        if ending:
            _event_values_of(f[6], f[7], modes, cout0, cgrad0, g0)
            ending = False
        elif events > 0 or part:
            _event_values(contact, ts, z, p, modes, cout0, cgrad0, g0)
        if halved == 0:
            h_whole = h
        _rk4(rhs, jac, ts, h, z, W, p, modes, K, tmp, z1, KW, tmpW, W1, J, tangent)
        _event_values(contact, ts + h, z1, p, modes, cout1, cgrad1, g1)
        first, when = -1, h
        for j in range(nc):
            if (g0[j] > 0.0 and g1[j] <= 0.0) or (modes[j] == STICK and g0[j] == 0.0 and g1[j] < 0.0):
                if first < 0:
                    rhs(ts + h, z1, p, modes, f1)
                guess = _hermite_guess(g0[j], g1[j], _event_rate(cout0, cgrad0, modes, j, K[0]),
                                       _event_rate(cout1, cgrad1, modes, j, f1), h)  # fmt: skip
                if first < 0 or guess < when:
                    first, when = j, guess
        if first < 0:
            # a contact that started this sub-step sliding its own way from vr = 0 (just
            # switched) and ends it back past vr = 0 turned inside: take the sub-step in
            # parts, so that its return is a crossing from s vr > 0. Where no part down to
            # the time resolution ends with s vr > 0 (the slip is below the state's
            # rounding) or the contact did not leave at all, and it heads on past vr = 0 at
            # the sub-step's end, it turned back at once: it sticks (event._turned_back).
            back = False
            turn = -1
            for j in range(nc):
                if not whole and modes[j] != STICK and g0[j] <= 0.0 and g1[j] < 0.0:
                    if _event_rate(cout0, cgrad0, modes, j, K[0]) > 0.0:
                        if not back and halved == 0:
                            rhs(ts + h, z1, p, modes, f1)
                            turned = j if _event_rate(cout1, cgrad1, modes, j, f1) < 0.0 else -1
                            leaving = j
                        back = True
                    elif turn < 0:
                        rhs(ts + h, z1, p, modes, f1)
                        if _event_rate(cout1, cgrad1, modes, j, f1) < 0.0:
                            turn = j
            if back and halved < MAX_HALVINGS and (ts + 0.5 * h > ts or turned < 0):
                h *= 0.5
                halved += 1
                continue
            if back and halved > 0 and turned >= 0:
                turn = turned
            elif back:
                turn = -1
            if turn < 0:
                if halved > 0 and not (ts + h > ts and parts < MAX_SWITCHES_PER_STEP):
                    if turned >= 0 or not _at_rounding(g0[leaving], z):
                        return STALLED  # the parts no longer advance the time: every loop here is bounded
                    # no part, halved down below the time resolution, ended with s vr > 0, the
                    # contact started at vr = 0 to the state's rounding and heads its own way
                    # at the sub-step's end (grad g . f >= 0): it did not come back, it leaves
                    # below the rounding (a release just before the step's end, whose vr grows
                    # as t^2). event_segment keeps such a step (no return: the end's rate is
                    # not negative); so is the sub-step kept whole here, once. (A contact that
                    # starts clearly on the wrong side slides against its mode: STALLED.)
                    h = h_whole
                    halved = 0
                    whole = True
                    continue
                _accept(z, z1, W, W1, tangent)
                if halved > 0:  # a part: go on from its end to the step's
                    parts += 1
                    ts = ts + h
                    h = t_end - ts
                    halved = 0
                    part = True
                    continue
                for j in range(nc):
                    g0[j] = g1[j]
                    for c in range(3):
                        cout0[j, c] = cout1[j, c]
                        for i in range(z.size):
                            cgrad0[j, c, i] = cgrad1[j, c, i]
                known[0] = 1.0
                known[1] = ts + h
                return events
            code = _turn_back(rhs, contact, ts, z, W, p, modes, turn, ws, rec, tangent, chatter)
        elif _turned_at_once(cout0, cgrad0, cout1, cgrad1, g0, g1, modes, K[0], f1) >= 0:
            # a sliding contact that never left vr = 0 (a pad reversed while its neighbour
            # still slid, which then stuck, and heads on past vr = 0)
            # turned back at ts, before any crossing inside the sub-step, as event_segment
            # finds it before it locates a crossing: it sticks. Left sliding, it slid
            # against its mode until the crossing, and the step stalled after it
            turn = _turned_at_once(cout0, cgrad0, cout1, cgrad1, g0, g1, modes, K[0], f1)
            code = _turn_back(rhs, contact, ts, z, W, p, modes, turn, ws, rec, tangent, chatter)
        else:
            # the earliest crossing: refine it, then make sure no other contact crossed before
            g_end = g1[first]
            j = first
            b = _locate(rhs, jac, contact, ts, z, W, p, modes, h, j, 0.0, g0[j], h, g_end, when, ws)
            done = False  # z1: the sub-step of b, without tangents
            for _ in range(nc):
                _rk4(rhs, jac, ts, b, z, W, p, modes, K, tmp, z1, KW, tmpW, W1, J, False, True)
                _event_values(contact, ts + b, z1, p, modes, cout1, cgrad1, g1)
                other = -1
                for i in range(nc):
                    if i != j and g0[i] > 0.0 and g1[i] <= 0.0:
                        other = i
                        break
                if other < 0:
                    done = True
                    break
                j = other
                b = _locate(rhs, jac, contact, ts, z, W, p, modes, b, j, 0.0, g0[j], b, g1[j], 0.5 * b, ws)
            if tangent or not done:
                _rk4(rhs, jac, ts, b, z, W, p, modes, K, tmp, z1, KW, tmpW, W1, J, tangent, True)
            _accept(z, z1, W, W1, tangent)
            ts = ts + b
            code = _do_switch(rhs, contact, ts, z, W, p, modes, j, ws, rec, tangent, chatter)
            ending = code == 1
        if code < 0:
            return code
        events += 1
        if events > MAX_SWITCHES_PER_STEP:
            return ZENO
        halved = 0
        h = t_end - ts
        if not (h > 0.0):
            return events


@nb.njit(cache=True, inline="always")
def kink_width(k):
    """Half the width of the part of a step around the kink at ``k`` (:data:`KINK_WIDTH`)."""
    return KINK_WIDTH * np.finfo(np.float64).eps * max(abs(k), 1.0)


@nb.njit(cache=True, inline="always")
def near_kink(k, t, dt):
    """Whether the kink at ``k`` lies in the step from ``t`` by ``dt`` or within its
    rounding width of it (:func:`kinked_step` splits the step)."""
    width = kink_width(k)
    return t - width < k < t + dt + width


@nb.njit(cache=True, inline="always")
def kink_near(kinks, t, dt):
    """Whether a kink of the right-hand side in t (an entry of ``kinks``) is near the step
    from ``t`` by ``dt`` (:func:`near_kink`)."""
    for i in range(kinks.size):
        if near_kink(kinks[i], t, dt):
            return True
    return False


@nb.njit(cache=True, **NO_REFCOUNT)
def kinked_step(rhs, jac, contact, t, dt, z, W, p, modes, ws, rec, chatter, start, kinks):
    """:func:`switching_step` from ``t`` by ``dt``, where a kink t_k of the right-hand side
    in t (``kinks``: sorted times, the end of a braking stop) lies in the step taken in
    parts t -> t_k - w -> t_k + w -> t + dt (w: :data:`KINK_WIDTH`), so that no RK4 stage
    straddles the kink (the output grid stays): across it RK4 loses its order, and a
    contact that sticks through a stop (whose stick force holds d vr/dt = dv/dt, which jumps
    from -a to 0) drifted off vr = 0 by about a dt / 6 and slid on in stick. The part
    across the kink is 2 w long: its error is of rounding size. The plain switching step,
    bit for bit, where no kink is near (:func:`kink_near`). Returns the events of all parts,
    or the first failure code."""
    t_end = t + dt
    ts = t
    events = 0
    for i in range(kinks.size):
        k = kinks[i]
        width = kink_width(k)
        if not (t - width < k < t_end + width):
            continue
        for cut in (k - width, k + width):
            if ts < cut < t_end:
                code = switching_step(rhs, jac, contact, ts, cut - ts, z, W, p, modes, ws, rec, chatter, start)
                if code < 0:
                    return code
                events += code
                ts = cut
    if ts == t:
        return switching_step(rhs, jac, contact, t, dt, z, W, p, modes, ws, rec, chatter, start)
    code = switching_step(rhs, jac, contact, ts, t_end - ts, z, W, p, modes, ws, rec, chatter, start)
    return code if code < 0 else events + code


_SEGMENT_SIGNATURE = types.int64(
    ModeRhsType, ModeJacobianType, ContactType, RhsType, types.int64, types.float64[::1], types.float64[:, ::1], types.float64[::1],
    types.int64[::1], types.float64, types.float64, types.int64, types.int64, types.int64[::1],
    types.float64[:, ::1], types.int64[:, ::1], types.int64, types.float64[::1],
    types.float64[::1], types.int64[:, ::1], types.float64[:, ::1], types.int64[::1], types.float64[::1],
    types.float64, types.float64[::1],
)  # fmt: skip


@nb.njit(cache=True, **NO_REFCOUNT)
def orthonormalise(W, logs):
    """Modified Gram-Schmidt (two passes) on the columns of ``W`` in place, log of each
    diagonal entry of R added to ``logs``; a zero column (a direction a stick forgot)
    adds -inf and stays zero. False where a column is not finite."""
    n, k = W.shape
    for j in range(k):
        for _ in range(2):
            for i in range(j):
                r = 0.0
                for m in range(n):
                    r += W[m, i] * W[m, j]
                for m in range(n):
                    W[m, j] -= r * W[m, i]
        norm = 0.0
        for m in range(n):
            norm += W[m, j] * W[m, j]
        norm = math.sqrt(norm)
        if not (norm < math.inf):
            return False
        if norm == 0.0:
            logs[j] = -math.inf
            continue
        for m in range(n):
            W[m, j] /= norm
        logs[j] += math.log(norm)
    return True


@nb.njit(cache=True, inline="always")
def rk4_modes(rhs, t, h, z, p, modes, K, tmp, out):
    """``out`` = one RK4 step of ``h`` from ``z`` in ``modes``, no tangent vectors:
    :func:`_rk4`'s arithmetic, unrolled and inlined (``rhs`` a first-class mode kernel,
    or a compiled mode right-hand side named directly, which is then inlined too)."""
    n = z.size
    half = 0.5 * h
    rhs(t, z, p, modes, K[0])
    for i in range(n):
        tmp[i] = z[i] + half * K[0, i]
    rhs(t + half, tmp, p, modes, K[1])
    for i in range(n):
        tmp[i] = z[i] + half * K[1, i]
    rhs(t + half, tmp, p, modes, K[2])
    for i in range(n):
        tmp[i] = z[i] + h * K[2, i]
    rhs(t + h, tmp, p, modes, K[3])
    sixth = h / 6.0
    for i in range(n):
        out[i] = z[i] + sixth * (K[0, i] + 2.0 * (K[1, i] + K[2, i]) + K[3, i])


@nb.njit(cache=True, **NO_REFCOUNT)
def _slid(velocities, t, z, p, modes, vr):
    """Whether every contact's vr at ``z`` has its slip mode's sign (g_j > 0 for all j;
    the contacts slide)."""
    velocities(t, z, p, vr)
    good = True
    for j in range(modes.size):
        good &= modes[j] * vr[j] > 0.0
    return good


@nb.njit(cache=True, **NO_REFCOUNT)
def slid_through(rhs, velocities, t, h, z, p, modes, K, tmp, out, vr):
    """Whether the step of ``h`` from ``t`` is one in which every contact slides and no
    vr reaches zero at its end: then its RK4 step in the slip modes (``_rk4``'s
    arithmetic, the first trial of :func:`switching_step`) is the switching step, and
    ``z`` is advanced in place; otherwise ``z`` is left as it was (redo the step with
    :func:`switching_step`). The end's vr from the contacts' cheap ``velocities`` kernel,
    not the contact values and their gradients: a sliding run then costs little more
    than plain RK4. No tangent vectors."""
    for j in range(modes.size):
        if modes[j] == STICK:
            return False
    rk4_modes(rhs, t, h, z, p, modes, K, tmp, out)
    if not _slid(velocities, t + h, out, p, modes, vr):
        return False
    for i in range(z.size):
        z[i] = out[i]
    return True


@compiled_on_first_use(_SEGMENT_SIGNATURE)
def switching_segment(rhs, jac, contact, velocities, slide, z, W, p, modes, t0, dt, n_steps, every, pos, out_states,
                      out_modes, qr_every, log_r, rec_times, rec_ints, rec_states, rec_count, chatter, bound,
                      kinks):  # fmt: skip
    """Steps ``pos[0]`` .. ``n_steps`` of :func:`switching_step` from ``t0`` (step i at
    t0 + i dt), the state and modes after every ``every`` steps into row ``pos[1]`` of
    ``out_states``/``out_modes``, the tangent vectors orthonormalised every ``qr_every``
    steps (``log_r`` += log |R_ii|); with ``slide`` != 0 and no tangent vectors, a step
    is first tried by :func:`slid_through` (the contacts' ``velocities`` kernel); a step
    near one of the ``kinks`` (sorted times where the right-hand side has a kink in t) is
    taken by :func:`kinked_step`. Returns
    FINISHED; FLUSH when the transition buffers are half full (empty them, call again);
    DIVERGED, ZENO, INCONSISTENT or NOT_FINITE (``pos[0]`` is then the failing step)."""
    n = z.size
    ws = workspace(n, modes.size, W.shape[1])
    start = start_values(n, modes.size)
    vr = np.empty(modes.size)
    K, tmp, z1 = np.empty((4, n)), np.empty(n), np.empty(n)
    slide = slide != 0 and W.shape[1] == 0
    rec = (rec_times, rec_ints, rec_states, rec_count)
    while pos[0] < n_steps:
        step = pos[0]
        t = t0 + step * dt
        if slide and not kink_near(kinks, t, dt) and slid_through(rhs, velocities, t, dt, z, p, modes, K, tmp, z1, vr):
            start[3][0] = 0.0  # the start values kept are no longer this step's
        else:
            code = kinked_step(rhs, jac, contact, t, dt, z, W, p, modes, ws, rec, chatter, start, kinks)
            if code < 0:
                return code
        for i in range(n):
            if not (abs(z[i]) <= bound):
                return DIVERGED
        pos[0] = step + 1
        if qr_every > 0 and pos[0] % qr_every == 0:
            if not orthonormalise(W, log_r):
                return NOT_FINITE
        if pos[0] % every == 0:
            row = pos[1]
            for i in range(n):
                out_states[row, i] = z[i]
            for j in range(modes.size):
                out_modes[row, j] = modes[j]
            pos[1] = row + 1
        if 2 * rec_count[0] >= rec_times.size:
            return FLUSH
    return FINISHED
