"""The ensemble kernel of matrix models (:mod:`brakevib.model.matrix`): the trajectories
of a block stepped together, SIMD across them, by the lane equations of
:mod:`brakevib.model.matrix.lanes` (sparse or dense products per block, the lanes
innermost), with the layout, the reductions and the bookkeeping of
:mod:`brakevib.ensemble.kernel` (:data:`~brakevib.ensemble.kernel.ARRAYS`).

Every lane's arithmetic is the scalar kernels' (:func:`brakevib.integrate.rk4.rk4_step`
with the model's right-hand side; for the tangent method
:func:`brakevib.ensemble.kernel.generic_ensemble`'s step with the dense Jacobian), so
results are bit for bit those of one-at-a-time runs. A lane that stopped (it left the
box) stays where it stopped, as on the generic kernel. One compiled kernel serves the
plain runs, the two-trajectory and the tangent method (``config[C_TANGENT]``); another
the ``auto`` treatment's stick/slip switching (:func:`matrix_switching_ensemble`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..integrate import _switching_kernel as _switching
from ..model.contacts import STICK
from ..model.friction import COULOMB_TANH, DECAYING_TANH, TANH
from ..model.matrix import lanes as _lanes
from ..model.system import compiled_on_first_use
from . import kernel as K

K._drop_stale_cache(__file__, globals())

L = K.L


@nb.njit(cache=True, error_model="numpy")
def _derivative(ts, T, D, TW, DW, p, lay, head, fr, w, structure, tangent):
    """dz/dt of the block at time ``ts`` and states ``T`` into ``D`` and, with ``tangent``,
    J(T) TW into ``DW``;
    compiled once, called from every stage (inlined, the equations would be compiled once
    per call site)."""
    if tangent:
        _lanes.lanes_tangent(ts, T, TW, D, DW, p, lay, head, fr, w, structure)
    else:
        _lanes.lanes_rhs(ts, T, D, p, lay, head, fr, w, False)


@nb.njit(inline="always")
def _axpy(out, x, h, y):
    """out = x + h y over flat rows (long loops: vectorised)."""
    for q in range(out.size):
        out[q] = x[q] + h * y[q]


@nb.njit(inline="always")
def _combine(x, sixth, k):
    for q in range(x.size):
        x[q] += sixth * (k[0, q] + 2.0 * (k[1, q] + k[2, q]) + k[3, q])


@nb.njit(inline="always")
def _signs_kept(vt, speeds, M, b, ok):
    """ok[j] &= every contact of lane ``j`` has vr = t . dq - v (``vt`` = t . dq, the
    kernels' arithmetic; ``speeds[0, j]`` = the lane's v at the state's time) of its
    mode's sign."""
    for c in range(M.shape[1]):
        for j in range(L):
            ok[j] = ok[j] & (M[b, c, j] * (vt[c, j] - speeds[0, j]) > 0.0)


@nb.njit(inline="always")
def _rk4(time, x, v, t, tw, ks, kw, dt, model, tangent, signs=None):
    """One RK4 step from ``time`` of the block's states ``x`` (and, with ``tangent``, of their tangent
    vectors ``v`` in the same stages, the Jacobian at each stage's state), in place: the
    stages of :func:`brakevib.integrate.rk4.rk4_step` and of ``generic_ensemble``'s
    tangent step. Flat rows of the states and of the stages ``ks``/``kw`` (4 rows);
    ``model``: (p, layout, head, constants, work, structure); ``signs`` (M, block, ok):
    ``ok[j]`` &= each stage state's vr of its contact's mode's sign (:func:`_signs_kept`)."""
    p, lay, head, fr, w, structure = model
    dim = x.size // L
    half = 0.5 * dt
    t[:] = x
    if tangent:
        tw[:] = v
    for stage in range(4):  # at the stage times of rk4_step: t, t + dt/2, t + dt/2, t + dt
        ts = time if stage == 0 else (time + dt if stage == 3 else time + half)
        _derivative(ts, t.reshape((dim, L)), ks[stage].reshape((dim, L)), tw.reshape((dim, L)),
                    kw[stage].reshape((dim, L)), p, lay, head, fr, w, structure, tangent)  # fmt: skip
        if signs is not None:  # each stage's sliding velocities, as its right-hand side computed them
            _signs_kept(w[6], w[16], signs[0], signs[1], signs[2])
        if stage < 3:
            h = dt if stage == 2 else half
            _axpy(t, x, h, ks[stage])
            if tangent:
                _axpy(tw, v, h, kw[stage])
    sixth = dt / 6.0
    _combine(x, sixth, ks)
    if tangent:
        _combine(v, sixth, kw)


@nb.njit(inline="always")
def _shared_tail(P, b, p):
    """The block's packed vector of its first lane into ``p``; whether every lane has the
    same tail (the model's matrices), which the block's products share."""
    n_par = P.shape[1]
    for i in range(n_par):
        p[i] = P[b, i, 0]
    same = True
    for i in range(int(p[n_par - 1]), n_par):
        for j in range(1, L):
            same = same and P[b, i, j] == p[i]
    return same


@nb.njit(inline="always")
def _block_model(P, b, p, tangent):
    """Block ``b``'s model for the lanes: (packed vector of its first lane, layout, heads,
    friction constants, work arrays, the tangent product's structure where ``tangent``)."""
    if not _shared_tail(P, b, p):
        raise ValueError("the trajectories of an ensemble block must share the model's matrices")
    lay = _lanes.block_layout(p)
    nc = lay[1]
    head = np.empty((int(p[p.size - 1]), L))
    for i in range(head.shape[0]):
        for j in range(L):
            head[i, j] = P[b, i, j]
    fr = np.empty((nc, _lanes.FRICTION_ROWS, L))
    _lanes.lane_constants(head, nc, fr)
    structure = _lanes.tangent_structure(p, lay) if tangent else \
        (np.zeros(1, dtype=np.int64), np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64))  # fmt: skip
    return p, lay, head, fr, _lanes.lane_work(lay[0], nc), structure


@compiled_on_first_use(K._ENSEMBLE_SIGNATURE, nogil=True, error_model="numpy")
def matrix_ensemble(Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status):
    """The ensemble of a matrix model on the calling thread, block after block, SIMD
    across each block's trajectories (module doc), for the plain runs and both Lyapunov
    methods; the threads of :func:`brakevib.ensemble.run.run_ensemble` take slices of
    blocks (it releases the GIL)."""
    dim, n_par = Z.shape[1], P.shape[1]
    arrays = (Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status)
    dt, t_start = fconfig[K.F_DT], fconfig[K.F_T0]
    transient, mode = config[K.C_TRANSIENT], config[K.C_MODE]
    lyapunov = config[K.C_LYAPUNOV_EVERY] > 0
    tangent = lyapunov and config[K.C_TANGENT] != 0
    neighbour = lyapunov and not tangent
    hermite = mode == K.POINCARE and config[K.C_HERMITE] != 0
    obs_unit = K._unit_rows(obs)
    Zs, Zn = np.empty(dim * L), np.empty(dim * L)  # flat rows of LANES values, as the bookkeeping reads them
    X, V = Zs.reshape((dim, L)), Zn.reshape((dim, L))
    S, SV = np.empty((dim, L)), np.empty((dim, L))  # the step's start, for lanes that stopped
    T, TW = np.empty(dim * L), np.empty(dim * L)
    Ks, KW = np.empty((4, dim * L)), np.empty((4, dim * L))
    H = np.empty(3 * dim * L)
    p = np.empty(n_par)
    for b in range(Z.shape[0]):
        model = _block_model(P, b, p, tangent)
        p, lay, head, fr, w, structure = model
        K._load(Zs, 0, Z, b)
        if lyapunov:
            K._load(Zn, 0, Zp, b)
        mem = np.zeros((4, L))
        for step in range(config[K.C_STEPS]):
            if step == transient and mode != K.NO_SAMPLES:
                K._start_record(Zs, 0, dim, mem, normal, fconfig[K.F_OFFSET], config[K.C_COORDINATE])
            t = t_start + step * dt
            stopped = 0
            for j in range(L):
                stopped += 1 if status[b * L + j] >= 0 else 0
            if stopped > 0:
                for i in range(dim):
                    for j in range(L):
                        S[i, j] = X[i, j]
                        SV[i, j] = V[i, j]
            if hermite:
                for q in range(dim * L):
                    H[q] = Zs[q]
            _rk4(t, Zs, Zn, T, TW, Ks, KW, dt, model, tangent)
            if hermite:  # k1 is dz/dt at the step's start; one more right-hand side at its end
                H[dim * L : 2 * dim * L] = Ks[0]
                T2 = T.reshape((dim, L))
                _derivative(t + dt, X, T2, T2, T2, p, lay, head, fr, model[4], structure, False)
                H[2 * dim * L :] = T
            if neighbour:
                _rk4(t, Zn, Zn, T, TW, Ks, KW, dt, model, False)
            if stopped > 0:
                for j in range(L):
                    if status[b * L + j] >= 0:
                        for i in range(dim):
                            X[i, j] = S[i, j]
                            V[i, j] = SV[i, j]
            if K._after_step_numpy(Zs, 0, Zn, dim, b, step, arrays, obs_unit, mem, H) == 0:
                break
        K._store(Zs, 0, Z, b)
        if lyapunov:
            K._store(Zn, 0, Zp, b)


@compiled_on_first_use(K._CONTACT_SIGNATURE, nogil=True, error_model="numpy")
def matrix_switching_ensemble(rhs, jac, contact, M, B, Z, Zp, P, config, fconfig, normal, weights, obs, samples, times,
                              counts, R, lyap, status):  # fmt: skip
    """:func:`brakevib.ensemble.kernel.contact_ensemble` for matrix models (their mode
    kernels ``rhs``, ``jac``, ``contact``), bit for bit, faster: each step runs the block's
    SIMD step with the sgn law (:func:`_rk4`, the treatment's law under ``auto``) and keeps
    it for the lanes where it is the switching step: every contact in a slip mode with vr
    of the mode's sign at every stage state and at the end (there the sgn law is the slip
    modes' field, a slip mode's right-hand side the sgn one bit for bit, and no event
    function crossed zero); the other lanes are redone from their start by the switching
    step (:func:`brakevib.integrate._switching_kernel.switching_step`). A lane that
    stopped stays where it stopped. Not for Lyapunov exponents (``contact_ensemble``
    carries the tangent vector)."""
    dim, n_par, nc = Z.shape[1], P.shape[1], M.shape[1]
    arrays = (Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status)
    dt, t_start = fconfig[K.F_DT], fconfig[K.F_T0]
    transient, mode = config[K.C_TRANSIENT], config[K.C_MODE]
    hermite = mode == K.POINCARE and config[K.C_HERMITE] != 0
    obs_unit = K._unit_rows(obs)
    Zs, Zn, S = np.empty(dim * L), np.empty(0), np.empty(dim * L)
    X = Zs.reshape((dim, L))
    T, TW = np.empty(dim * L), np.empty(dim * L)
    Ks, KW = np.empty((4, dim * L)), np.empty((4, dim * L))
    H = np.empty(3 * dim * L)
    p = np.empty(n_par)
    kept = np.empty(L, dtype=np.bool_)
    V = np.empty((dim, 0))
    ws = _switching.workspace(dim, nc, 0)
    rec = (np.empty(0), np.empty((0, 0), dtype=np.int64), np.empty((0, 0)), np.zeros(1, dtype=np.int64))
    chatter = np.zeros((L, 3))
    start = (np.zeros((L, nc, 3)), np.zeros((L, nc, 3, dim)), np.zeros((L, nc)), np.zeros((L, 2)))
    lane = (np.empty(n_par), np.empty(nc, dtype=np.int64), np.empty(dim), np.empty(dim))
    for b in range(Z.shape[0]):
        model = _block_model(P, b, p, False)
        p, lay, head, fr, w, structure = model
        sgn = True  # the block's SIMD step is the slip modes' field only under sgn laws
        for c in range(nc):
            code = lay[2][c]
            sgn = sgn and code != TANH and code != COULOMB_TANH and code != DECAYING_TANH
        K._load(Zs, 0, Z, b)
        chatter[:, :] = 0.0
        start[3][:, :] = 0.0
        mem = np.zeros((4, L))
        for step in range(config[K.C_STEPS]):
            if step == transient and mode != K.NO_SAMPLES:
                K._start_record(Zs, 0, dim, mem, normal, fconfig[K.F_OFFSET], config[K.C_COORDINATE])
            t = t_start + step * dt
            S[:] = Zs
            for j in range(L):
                kept[j] = sgn
                for c in range(nc):
                    kept[j] = kept[j] and M[b, c, j] != STICK
            _rk4(t, Zs, Zn, T, TW, Ks, KW, dt, model, False, (M, b, kept))
            _lanes._contact_lanes(t + dt, X, p, lay, head, fr, w, False)  # vr at the step's end
            _signs_kept(w[6], w[16], M, b, kept)
            for j in range(L):  # a lane near its kink: split there, by the switching step
                kept[j] = kept[j] and not _switching.kink_near(B[b, :, j], t, dt)
            if hermite:  # k1 is dz/dt at the step's start; one more right-hand side at its end
                H[: dim * L] = S
                H[dim * L : 2 * dim * L] = Ks[0]
                T2 = T.reshape((dim, L))
                _derivative(t + dt, X, T2, T2, T2, p, lay, head, fr, w, structure, False)
                H[2 * dim * L :] = T
            redo = False
            for j in range(L):
                if status[b * L + j] >= 0:  # stopped: back to where it was
                    for i in range(dim):
                        Zs[i * L + j] = S[i * L + j]
                elif kept[j]:
                    start[3][j, 0] = 0.0
                else:
                    _lane_switch(rhs, jac, contact, S, Zs, P, M, B, b, j, t, dt, V, ws, rec, chatter, start, hermite,
                                 H, lane, status, step)  # fmt: skip
                    redo = True
            if redo:
                rec[3][0] = 0
            if K._after_step_numpy(Zs, 0, Zn, dim, b, step, arrays, obs_unit, mem, H) == 0:
                break
        K._store(Zs, 0, Z, b)


@nb.njit(inline="always")
def _lane_switch(rhs, jac, contact, S, Zs, P, M, B, b, j, t, dt, V, ws, rec, chatter, start, hermite, H, lane,
                 status, step):  # fmt: skip
    """Lane ``j``'s switching step from its start in ``S`` into ``Zs`` (a stop is noted in
    ``status``)."""
    code = K._lane_switching_step(rhs, jac, contact, S, Zs, 0, P, M, b, j, t, dt, V, ws, rec, chatter, start, hermite,
                                  H, lane, B)  # fmt: skip
    if code < 0:
        status[b * L + j] = step + 1
