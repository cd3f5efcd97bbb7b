"""Compiled ensemble kernels: many trajectories of one system in one call.

Layout (structure of arrays, trajectories innermost). Trajectories are grouped in blocks
of :data:`~brakevib.model.system.LANES`; the inputs are ``Z[block, state, lane]`` and
``P[block, parameter, lane]``. Each block is integrated in a flat workspace of rows of
``LANES`` values (parameters, state, RK4 stages, the Lyapunov neighbour), so every row
offset is a compile-time constant: the compiler proves that the rows do not overlap and
turns each stage, a loop over the lanes, into SIMD instructions. Blocks are independent;
:func:`brakevib.ensemble.run.run_ensemble` spreads them over threads (the kernels release
the GIL). Nothing is stored per step; what a run keeps is reduced on the fly:

* samples of one state: local maxima (vertex of the parabola through three steps),
  crossings of a hyperplane (Poincare section: linear interpolation in the step, or, with
  ``C_HERMITE``, on the cubic Hermite interpolant by ``orbit_segment``'s own functions, the
  derivative at the step's end from one more right-hand side) or stroboscopic samples,
  after a transient, at most ``capacity`` per trajectory (more are counted); the rules and
  sample times are those of :func:`brakevib.dynamics._kernels.orbit_segment` as
  :func:`brakevib.dynamics.orbit.record_orbit` calls it;
* the running min/max of linear observables over the first and the second half of the
  record;
* the largest Lyapunov exponent by Benettin's two-trajectory method (a neighbour at
  distance d0 advanced beside each trajectory, renormalised every ``lyapunov_every``
  steps, log(d/d0) summed per block of the record), the rule of
  :func:`brakevib.dynamics._kernels.two_trajectory_segment`; or, ``C_TANGENT``, by the
  tangent method: one tangent vector advanced by dW/dt = J(z) W in the state's RK4 stages
  (the Jacobian at each stage's state: the brake's from
  :func:`brakevib.model.brake.brake_lane_tangent`, any other system's own compiled one),
  divided by its norm every ``lyapunov_every`` steps, log of the norm summed, the rule of
  :func:`brakevib.dynamics._kernels.tangent_segment` for one vector;
* the final state, and the step at which a trajectory left the box |z_i| <= bound.

Every trajectory's arithmetic is the one of :func:`brakevib.integrate.rk4.rk4_segment`
(same stage formulas in the same order, no ``fastmath``, so no reassociation and no
contraction to FMA; vector and scalar IEEE operations round alike) and no lane reads
another's data, so results are bit for bit those of one-at-a-time runs whatever the split
into blocks, threads, chunks or machines. ``error_model="numpy"`` lets divisions
vectorise (no Python ZeroDivisionError branch); it changes no finite result.

The brake has a vectorised path (:func:`brakevib.model.brake.brake_lane_accelerations`
and, for the tangent method, :func:`~brakevib.model.brake.brake_lane_tangent`, the law
code compiled in for ``sgn``): :func:`brake_ensemble` and :func:`brake_tangent_ensemble`,
which its descriptor names as its :attr:`~brakevib.model.system.System.fast_path` (any
system may name kernels of its own with the signature of :data:`ARRAYS`). Any other
:class:`System` runs on the generic path, :func:`generic_ensemble`, which calls its
compiled right-hand side per trajectory (no SIMD across trajectories, still every core).
A system with contacts under the ``auto`` treatment runs on :func:`contact_ensemble`: each
trajectory with its own stick/slip modes, stepped by the switching RK4 step of
:mod:`brakevib.integrate._switching_kernel` (switches located inside the step).
"""

from __future__ import annotations

import hashlib
import math
import types as types_
from pathlib import Path

import numba as nb
import numpy as np
from numba import types

from ..dynamics import _kernels
from ..integrate import _switching_kernel as _switching
from ..model import brake
from ..model.brake.stick import mode_rhs as _brake_mode_rhs
from ..model.brake.stick import modes_hold as _brake_modes_hold
from ..model.contacts import STICK, ContactType, ModeJacobianType, ModeRhsType
from ..model.friction import SGN
from ..model.system import LANES, NO_REFCOUNT, JacobianType, RhsType, compiled_on_first_use


def _inlined_sources(namespace: dict, own: str = __file__) -> list[Path]:
    """The source files whose compiled functions the kernels of ``namespace`` (the module
    ``own``'s) may inline: the package's modules, but ``own``, that define compiled
    functions and that ``namespace`` reaches through the modules (a package: its loaded
    submodules) and compiled functions it holds, and they hold in turn."""
    import sys

    package = __name__.split(".")[0] + "."
    Dispatcher = nb.core.dispatcher.Dispatcher
    seen: set[str] = set()
    files: set[Path] = set()
    todo = [namespace]
    while todo:
        for value in list(todo.pop().values()):
            if isinstance(value, types_.ModuleType):
                modules = [value, *(m for n, m in sorted(sys.modules.items()) if n.startswith(value.__name__ + "."))] \
                    if hasattr(value, "__path__") else [value]  # fmt: skip
            elif isinstance(value, Dispatcher):
                modules = [sys.modules[value.py_func.__module__]]
            else:
                continue
            for module in modules:
                if not module.__name__.startswith(package) or module.__name__ in seen:
                    continue
                seen.add(module.__name__)
                todo.append(vars(module))
                if getattr(module, "__file__", None) and any(
                        isinstance(v, Dispatcher) and v.py_func.__module__ == module.__name__
                        for v in vars(module).values()):  # fmt: skip
                    files.add(Path(module.__file__))
    return sorted(files - {Path(own)})


def _drop_stale_cache(file: str = __file__, namespace: dict | None = None) -> None:
    """Numba's disk cache of a kernel knows only the kernel's own source file, but these
    kernels inline the functions of the modules they import: drop the cache of the
    module ``file`` (default this one; ``namespace``: its globals) when it or any of
    those (:func:`_inlined_sources`) changed."""
    here = Path(file)
    sources = [here, *_inlined_sources(globals() if namespace is None else namespace, file)]
    stamp = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
    cache = here.parent / "__pycache__"
    record = cache / f"{here.stem}.sources"
    try:
        if record.exists() and record.read_text() == stamp:
            return
        cache.mkdir(exist_ok=True)
        for old in cache.glob(f"{here.stem}.*.nb[ic]"):
            old.unlink()
        record.write_text(stamp)
    except OSError:  # a read-only installation: numba then does not cache here either
        pass


_drop_stale_cache()

L = LANES
NO_SAMPLES, MAXIMA, POINCARE, STROBE = -1, 0, 1, 2
"""Sample modes (the codes of :mod:`brakevib.dynamics._kernels` for the three kinds)."""

# integer settings, in this order, in the ``config`` argument of the kernels
(C_STEPS, C_TRANSIENT, C_MODE, C_COORDINATE, C_DIRECTION, C_STROBE_EVERY, C_LYAPUNOV_EVERY,
 C_LYAPUNOV_BLOCKS, C_LAW, C_TANGENT, C_HERMITE) = range(11)  # fmt: skip
CONFIG_SIZE = 11
# float settings in ``fconfig``
F_DT, F_BOUND, F_OFFSET, F_D0, F_T0 = range(5)
FCONFIG_SIZE = 5

# the brake's block workspace: one flat array of rows of LANES values (parameters, the
# stage state, the four stages, the state), so that every offset is a constant and the
# compiler needs no run-time overlap checks to vectorise
_BP = len(brake.PARAMETER_NAMES)
_BN = 12
R_T = _BP
R_K1, R_K2, R_K3, R_K4 = (_BP + _BN * i for i in range(1, 5))
R_Z = _BP + 5 * _BN
# the tangent method's rows after them: the stage tangent vector, its four stages, the vector
R_WT = _BP + 6 * _BN
R_WK1, R_WK2, R_WK3, R_WK4 = (R_WT + _BN * i for i in range(1, 5))
R_V = R_WT + 5 * _BN
# where a stage function writes dz/dt (and the tangent's): copied from there to the stage's rows
R_KS = R_WT + 6 * _BN
R_WKS = R_KS + _BN
R_ROWS = R_WKS + _BN


@nb.njit(inline="always")
def _stage(W, h, kr, n, tr=R_T, zr=R_Z):
    """The next stage's state T = Z + h K (rows of W; ``tr``, ``zr``: the tangent's rows)."""
    for q in range(n * L):
        W[tr * L + q] = W[zr * L + q] + h * W[kr * L + q]


@nb.njit(inline="always")
def _combine(W, sixth, n, zr=R_Z, k1=R_K1, k2=R_K2, k3=R_K3, k4=R_K4):
    for q in range(n * L):
        W[zr * L + q] += sixth * (W[k1 * L + q] + 2.0 * (W[k2 * L + q] + W[k3 * L + q]) + W[k4 * L + q])


@nb.njit(inline="always")
def _brake_lanes(W, t, kr, law):
    for j in range(L):
        b = R_T * L + j
        a = brake.brake_lane_accelerations(
            W, j, t, W[b], W[b + L], W[b + 2 * L], W[b + 3 * L], W[b + 4 * L], W[b + 5 * L], W[b + 6 * L],
            W[b + 7 * L], W[b + 8 * L], W[b + 9 * L], W[b + 10 * L], W[b + 11 * L], law,
        )  # fmt: skip
        k = kr * L + j
        for i in range(6):
            W[k + i * L] = W[b + (6 + i) * L]
        W[k + 6 * L] = a[0]
        W[k + 7 * L] = a[1]
        W[k + 8 * L] = a[2]
        W[k + 9 * L] = a[3]
        W[k + 10 * L] = a[4]
        W[k + 11 * L] = a[5]


@nb.njit(error_model="numpy", cache=True, **NO_REFCOUNT)
def _brake_lanes_any(W, t, kr):
    # any law, each lane's code read from its parameters (tanh's call does not vectorise)
    _brake_lanes(W, t, kr, -1)


@nb.njit(inline="always")
def _brake_lanes_law(W, t, kr, law):
    # the paper's sgn law compiled in (no branch left, SIMD); other laws per lane
    if law == SGN:
        _brake_lanes(W, t, kr, SGN)
    else:
        _brake_lanes_any(W, t, kr)


@nb.njit(inline="always")
def _brake_tangent_lanes(W, t, kr, wkr, law):
    """The state's stage (as :func:`_brake_lanes`) and the tangent's, J(T) WT
    (:func:`brakevib.model.brake.brake_lane_tangent`), into rows ``kr`` and ``wkr``."""
    _brake_lanes(W, t, kr, law)
    for j in range(L):
        b = R_T * L + j
        v = R_WT * L + j
        jv = brake.brake_lane_tangent(
            W, j, t, W[b + L], W[b + 3 * L], W[b + 5 * L], W[b + 6 * L], W[b + 7 * L], W[b + 8 * L], W[b + 9 * L],
            W[b + 10 * L], W[b + 11 * L],
            (W[v], W[v + L], W[v + 2 * L], W[v + 3 * L], W[v + 4 * L], W[v + 5 * L], W[v + 6 * L], W[v + 7 * L],
             W[v + 8 * L], W[v + 9 * L], W[v + 10 * L], W[v + 11 * L]), law,
        )  # fmt: skip
        k = wkr * L + j
        for i in range(12):
            W[k + i * L] = jv[i]


@nb.njit(error_model="numpy", cache=True, **NO_REFCOUNT)
def _brake_tangent_lanes_any(W, t, kr, wkr):
    _brake_tangent_lanes(W, t, kr, wkr, -1)


@nb.njit(inline="always")
def _brake_tangent_lanes_law(W, t, kr, wkr, law):
    if law == SGN:
        _brake_tangent_lanes(W, t, kr, wkr, SGN)
    else:
        _brake_tangent_lanes_any(W, t, kr, wkr)


_STAGE_SIGNATURE = types.void(types.float64[::1], types.float64, types.int64)


# The stage functions are compiled once and called for each of the four stages (and the
# Hermite one); inlined, the equations were compiled once per call site, and most of
# the kernels' compile time went into those copies.
@compiled_on_first_use(_STAGE_SIGNATURE, error_model="numpy", **NO_REFCOUNT)
def _brake_stage(W, t, law):
    """dz/dt of the block at the stage state (rows R_T) into rows R_KS."""
    _brake_lanes_law(W, t, R_KS, law)


@compiled_on_first_use(_STAGE_SIGNATURE, error_model="numpy", **NO_REFCOUNT)
def _brake_tangent_stage(W, t, law):
    """dz/dt into rows R_KS (as :func:`_brake_stage`) and J(T) WT into rows R_WKS."""
    _brake_tangent_lanes_law(W, t, R_KS, R_WKS, law)


@nb.njit(inline="always")
def _copy_rows(W, to, source, n):
    for q in range(n * L):
        W[to * L + q] = W[source * L + q]


@nb.njit(inline="always")
def _tangent_stage(W, t, law, kr, wkr):
    _brake_tangent_stage(W, t, law)
    _copy_rows(W, kr, R_KS, _BN)
    _copy_rows(W, wkr, R_WKS, _BN)


@nb.njit(error_model="numpy", cache=True, **NO_REFCOUNT)
def _brake_tangent_step(W, t, dt, law):
    """One RK4 step of the block state (rows R_Z) and its tangent vector (rows R_V) in the
    same stages, the Jacobian at each stage's state: ``tangent_segment``'s arithmetic."""
    half = 0.5 * dt
    _copy_rows(W, R_T, R_Z, _BN)
    _copy_rows(W, R_WT, R_V, _BN)
    _tangent_stage(W, t, law, R_K1, R_WK1)
    _stage(W, half, R_K1, _BN)
    _stage(W, half, R_WK1, _BN, R_WT, R_V)
    _tangent_stage(W, t + half, law, R_K2, R_WK2)
    _stage(W, half, R_K2, _BN)
    _stage(W, half, R_WK2, _BN, R_WT, R_V)
    _tangent_stage(W, t + half, law, R_K3, R_WK3)
    _stage(W, dt, R_K3, _BN)
    _stage(W, dt, R_WK3, _BN, R_WT, R_V)
    _tangent_stage(W, t + dt, law, R_K4, R_WK4)
    sixth = dt / 6.0
    _combine(W, sixth, _BN)
    _combine(W, sixth, _BN, R_V, R_WK1, R_WK2, R_WK3, R_WK4)


@nb.njit(inline="always")
def _plain_stage(W, t, law, kr):
    _brake_stage(W, t, law)
    _copy_rows(W, kr, R_KS, _BN)


@nb.njit(error_model="numpy", cache=True, **NO_REFCOUNT)
def _brake_step(W, t, dt, law):
    """One RK4 step of the block state (rows R_Z of W), the stages of ``integrate.rk4``."""
    half = 0.5 * dt
    _copy_rows(W, R_T, R_Z, _BN)
    _plain_stage(W, t, law, R_K1)
    _stage(W, half, R_K1, _BN)
    _plain_stage(W, t + half, law, R_K2)
    _stage(W, half, R_K2, _BN)
    _plain_stage(W, t + half, law, R_K3)
    _stage(W, dt, R_K3, _BN)
    _plain_stage(W, t + dt, law, R_K4)
    _combine(W, dt / 6.0, _BN)


@nb.njit(inline="always")
def _swap(W, row, Zn, n):
    for q in range(n * L):
        v = W[row * L + q]
        W[row * L + q] = Zn[q]
        Zn[q] = v


# -- reductions, per lane ------------------------------------------------------------------


@nb.njit(inline="always")
def _in_box(W, zr, n, j, bound):
    for i in range(n):
        if not (abs(W[(zr + i) * L + j]) <= bound):
            return False
    return True


@nb.njit(inline="always")
def _record(samples, times, counts, g, value, when):
    c = counts[g]
    if c < samples.shape[1]:
        samples[g, c] = value
        times[g, c] = when
    counts[g] = c + 1


@nb.njit(inline="always")
def _record_maximum(samples, times, counts, g, prev2, prev1, c, t, dt):
    """The local maximum at the middle of three steps ending at time ``t``: the vertex of
    the parabola through (-1, prev2), (0, prev1), (1, c)."""
    curv = prev2 - 2.0 * prev1 + c
    shift = 0.0 if curv == 0.0 else 0.5 * (prev2 - c) / curv
    _record(samples, times, counts, g, prev1 - 0.25 * (prev2 - c) * shift, t - dt + shift * dt)


@nb.njit(inline="always")
def _start_record(W, zr, n, mem, normal, offset, coordinate):
    """Reducer memory at the first recorded step: (prev2, prev1, g_prev, c_prev) per lane."""
    for j in range(L):
        c = W[(zr + coordinate) * L + j]
        g = 0.0
        for i in range(n):
            g += normal[i] * W[(zr + i) * L + j]
        g -= offset
        mem[0, j] = c
        mem[1, j] = c
        mem[2, j] = g
        mem[3, j] = c


@nb.njit(inline="always")
def _sample(W, zr, n, j, g, s, t, dt, mode, coordinate, normal, offset, direction, strobe_every, mem,
            samples, times, counts, H, hermite):  # fmt: skip
    """The sample rules of ``dynamics._kernels.orbit_segment`` after local step ``s``."""
    c = W[(zr + coordinate) * L + j]
    if mode == MAXIMA:
        prev2, prev1 = mem[0, j], mem[1, j]
        if s >= 1 and prev1 > prev2 and prev1 >= c:
            _record_maximum(samples, times, counts, g, prev2, prev1, c, t, dt)
        mem[0, j] = prev1
        mem[1, j] = c
    elif mode == POINCARE:
        gv = -offset
        for i in range(n):
            gv += normal[i] * W[(zr + i) * L + j]
        g_prev, c_prev = mem[2, j], mem[3, j]
        up = g_prev < 0.0 and gv >= 0.0
        down = g_prev > 0.0 and gv <= 0.0
        if (up and direction >= 0) or (down and direction <= 0):
            frac = g_prev / (g_prev - gv)
            if hermite:  # on the cubic Hermite interpolant of the step, as ``orbit_segment`` locates it
                # the lane's rows, as strided views (nothing allocated)
                z0, z1 = H[j : n * L : L], W[zr * L + j : (zr + n) * L : L]
                f0, f1 = H[n * L + j : 2 * n * L : L], H[2 * n * L + j : 3 * n * L : L]
                frac = _kernels._hermite_root(z0, z1, f0, f1, dt, normal, offset, frac)
                value = _kernels._hermite(z0[coordinate], z1[coordinate], f0[coordinate], f1[coordinate], dt, frac)
            else:
                value = c_prev + frac * (c - c_prev)
            _record(samples, times, counts, g, value, t - dt + frac * dt)
        mem[2, j] = gv
        mem[3, j] = c
    elif mode == STROBE:
        if (s + 1) % strobe_every == 0:
            _record(samples, times, counts, g, c, t)


@nb.njit(inline="always")
def _renormalise(Z, zr, Zn, n, j, d0, weights):
    """log(d/d0) of the neighbour's distance d = sqrt(sum_i weights_i diff_i^2), the
    neighbour pulled back to d0 (``two_trajectory_segment``'s rule); NaN when d is 0 or
    not finite."""
    d = 0.0
    for i in range(n):
        diff = Zn[i * L + j] - Z[(zr + i) * L + j]
        d += weights[i] * diff * diff
    d = math.sqrt(d)
    if not (d > 0.0 and d < math.inf):
        return math.nan
    scale = d0 / d
    for i in range(n):
        Zn[i * L + j] = Z[(zr + i) * L + j] + (Zn[i * L + j] - Z[(zr + i) * L + j]) * scale
    return math.log(d / d0)


@nb.njit(inline="always")
def _normalise_tangent(V, n, j, weights):
    """log |v| of the tangent vector in the norm |v|^2 = sum_i weights_i v_i^2, the vector
    divided by it (``gram_schmidt``'s rule for one vector); NaN when |v| is 0 or not finite."""
    norm = 0.0
    for i in range(n):
        norm += weights[i] * V[i * L + j] * V[i * L + j]
    norm = math.sqrt(norm)
    if not (norm > 0.0 and norm < math.inf):
        return math.nan
    for i in range(n):
        V[i * L + j] /= norm
    return 0.0 + math.log(norm)


@nb.njit(inline="always")
def _outside(Z, zr, n, bound):
    """How many entries of the block's state are outside the box (a vectorised count)."""
    count = 0
    for q in range(n * L):
        count += 0 if abs(Z[zr * L + q]) <= bound else 1
    return count


@nb.njit(inline="always")
def _unit_rows(obs):
    """For each observable, the state it picks when it is a unit vector, else -1."""
    out = np.full(obs.shape[0], -1, dtype=np.int64)
    for r in range(obs.shape[0]):
        pick, ones, others = -1, 0, 0
        for i in range(obs.shape[1]):
            if obs[r, i] == 1.0:
                pick, ones = i, ones + 1
            elif obs[r, i] != 0.0:
                others += 1
        if ones == 1 and others == 0:
            out[r] = pick
    return out


def _bookkeeping(Z, zr, Zn, n, b, step, arrays, obs_unit, mem, H):
    """Bookkeeping of block ``b`` after RK4 step ``step`` (0-based): box check, samples,
    ranges, Lyapunov renormalisation, into the outputs among the kernel's ``arrays``
    (:data:`ARRAYS`). Returns the number of lanes still running. Compiled twice, as
    :func:`_after_step` and :func:`_after_step_numpy`."""
    config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status = arrays[3:]
    n_steps, transient = config[C_STEPS], config[C_TRANSIENT]
    mode, coordinate = config[C_MODE], config[C_COORDINATE]
    lyap_every, lyap_blocks = config[C_LYAPUNOV_EVERY], config[C_LYAPUNOV_BLOCKS]
    dt, bound, offset, d0 = fconfig[F_DT], fconfig[F_BOUND], fconfig[F_OFFSET], fconfig[F_D0]
    done = step + 1
    s = step - transient  # local step of the record
    t0 = fconfig[F_T0] + transient * dt
    tangent = config[C_TANGENT] != 0  # Zn holds a tangent vector (not boxed), else the neighbour
    neighbour = lyap_every > 0 and not tangent
    check_lanes = _outside(Z, zr, n, bound) > 0 or (neighbour and _outside(Zn, 0, n, bound) > 0)
    renormalise = lyap_every > 0 and done % lyap_every == 0
    running = 0
    when = 0.0
    if s >= 0 and mode != NO_SAMPLES:
        # the time after this step as ``dynamics.orbit.record_orbit`` counts it, half of the record by half
        half = (n_steps - transient) // 2
        when = t0 + (s + 1) * dt if s < half else (t0 + half * dt) + (s - half + 1) * dt
    # local maxima with every lane in the box and no renormalisation: the test of each lane
    # vectorised, the rare maximum recorded lane by lane (the rule of ``_sample``)
    fast_maxima = mode == MAXIMA and s >= 1 and not (check_lanes or renormalise)
    if fast_maxima:
        row = (zr + coordinate) * L
        found = 0
        for j in range(L):
            found += 1 if (mem[1, j] > mem[0, j] and mem[1, j] >= Z[row + j]) else 0
        if found > 0:
            for j in range(L):
                g = b * L + j
                prev2, prev1, c = mem[0, j], mem[1, j], Z[row + j]
                if status[g] < 0 and prev1 > prev2 and prev1 >= c:
                    _record_maximum(samples, times, counts, g, prev2, prev1, c, when, dt)
        for j in range(L):
            mem[0, j] = mem[1, j]
            mem[1, j] = Z[row + j]
    if not fast_maxima and (check_lanes or (s >= 0 and mode != NO_SAMPLES) or renormalise):
        for j in range(L):
            g = b * L + j
            if status[g] >= 0:
                continue
            if check_lanes and (not _in_box(Z, zr, n, j, bound) or (neighbour and not _in_box(Zn, 0, n, j, bound))):
                status[g] = done
                continue
            if s >= 0 and mode != NO_SAMPLES:
                _sample(Z, zr, n, j, g, s, when, dt, mode, coordinate, normal, offset,
                        config[C_DIRECTION], config[C_STROBE_EVERY], mem, samples, times, counts, H,
                        config[C_HERMITE] != 0)  # fmt: skip
            if renormalise:
                if tangent:
                    growth = _normalise_tangent(Zn, n, j, weights)
                else:
                    growth = _renormalise(Z, zr, Zn, n, j, d0, weights)
                if growth != growth:
                    status[g] = done
                    continue
                if done > transient:
                    k = (done - transient) // lyap_every - 1
                    n_intervals = (n_steps - transient) // lyap_every
                    lyap[g, k * lyap_blocks // n_intervals] += growth
            running += 1
    else:
        for j in range(L):
            if status[b * L + j] < 0:
                running += 1
    if s >= 0 and obs.shape[0] > 0:
        window = 0 if s < (n_steps - transient) // 2 else 1
        for r in range(obs.shape[0]):
            lo = 4 * r + 2 * window
            unit = obs_unit[r]
            if unit >= 0:  # a state itself: no dot product
                for j in range(L):
                    v = Z[(zr + unit) * L + j]
                    if v < R[b, lo, j]:
                        R[b, lo, j] = v
                    if v > R[b, lo + 1, j]:
                        R[b, lo + 1, j] = v
            else:
                for j in range(L):
                    v = 0.0
                    for i in range(n):
                        v += obs[r, i] * Z[(zr + i) * L + j]
                    if v < R[b, lo, j]:
                        R[b, lo, j] = v
                    if v > R[b, lo + 1, j]:
                        R[b, lo + 1, j] = v
    return running


_after_step = nb.njit(**NO_REFCOUNT)(_bookkeeping)
""":func:`_bookkeeping` for kernels of Python's error model: a call, once per block and
step, without reference counting (inlined, the kernel's arrays it unpacks cost a pair of
atomic counts each, every step: a third of a sliding brake ensemble's time). Not cached
on its own (a kernel's cache holds it)."""
_after_step_numpy = nb.njit(error_model="numpy", **NO_REFCOUNT)(_bookkeeping)
""":func:`_after_step` for kernels of ``error_model="numpy"``."""


@nb.njit(inline="always")
def _load(W, row, A, b):
    """Rows ``row ...`` of the workspace <- ``A[b]`` (rows x LANES)."""
    for i in range(A.shape[1]):
        for j in range(L):
            W[(row + i) * L + j] = A[b, i, j]


@nb.njit(inline="always")
def _store(W, row, A, b):
    for i in range(A.shape[1]):
        for j in range(L):
            A[b, i, j] = W[(row + i) * L + j]


# -- the kernels ---------------------------------------------------------------------------

ARRAYS = ("Z", "Zp", "P", "config", "fconfig", "normal", "weights", "obs", "samples", "times", "counts", "R", "lyap",
          "status")  # fmt: skip
"""The arrays every ensemble kernel takes, in this order (:data:`_ENSEMBLE_SIGNATURE`): the
block inputs (states, neighbours or tangent vectors, parameters), the settings and the
outputs; inside, they travel together as one tuple."""
f8, i8 = types.float64, types.int64
_blocks = types.float64[:, :, ::1]
_ENSEMBLE_SIGNATURE = types.void(_blocks, _blocks, _blocks, i8[::1], f8[::1], f8[::1], f8[::1], f8[:, ::1],
                                 f8[:, ::1], f8[:, ::1], i8[::1], _blocks, f8[:, ::1], i8[::1])  # fmt: skip


@nb.njit(inline="always")
def _brake_block(advance, stage, b, W, Zn, arrays):
    """Integrate block ``b`` of the brake for all steps with the RK4 step ``advance`` and the
    ``stage`` function of the kernel (its dz/dt in rows R_KS); ``arrays``: the kernel's
    arguments (:data:`ARRAYS`)."""
    Z, Zp, P, config, fconfig, normal = arrays[:6]
    _load(W, 0, P, b)
    _load(W, R_Z, Z, b)
    tangent = config[C_LYAPUNOV_EVERY] > 0 and config[C_TANGENT] != 0
    with_neighbour = config[C_LYAPUNOV_EVERY] > 0 and not tangent
    if with_neighbour:
        _load(Zn, 0, Zp, b)
    if tangent:  # the tangent vector lives in rows R_V of the workspace; Zn is a view of them
        _load(W, R_V, Zp, b)
        Zn = W[R_V * L : (R_V + _BN) * L]
    mem = np.zeros((4, L))
    obs_unit = _unit_rows(arrays[7])
    dt, t_start = fconfig[F_DT], fconfig[F_T0]
    transient, mode, law = config[C_TRANSIENT], config[C_MODE], config[C_LAW]
    hermite = mode == POINCARE and config[C_HERMITE] != 0
    H = np.empty(3 * _BN * L)  # Hermite crossings: the state before the step, dz/dt there and after it
    for step in range(config[C_STEPS]):
        if step == transient and mode != NO_SAMPLES:
            _start_record(W, R_Z, _BN, mem, normal, fconfig[F_OFFSET], config[C_COORDINATE])
        t = t_start + step * dt
        if hermite:
            for q in range(_BN * L):
                H[q] = W[R_Z * L + q]
        advance(W, t, dt, law)
        if hermite:  # k1 of the step is dz/dt at its start; one more stage gives it at its end
            for q in range(_BN * L):
                H[_BN * L + q] = W[R_K1 * L + q]
                W[R_T * L + q] = W[R_Z * L + q]
            stage(W, t + dt, law)
            for q in range(_BN * L):
                H[2 * _BN * L + q] = W[R_KS * L + q]
        if with_neighbour:  # the neighbour takes the state's rows for its step
            _swap(W, R_Z, Zn, _BN)
            advance(W, t, dt, law)
            _swap(W, R_Z, Zn, _BN)
        if _after_step_numpy(W, R_Z, Zn, _BN, b, step, arrays, obs_unit, mem, H) == 0:
            break
    _store(W, R_Z, Z, b)
    if with_neighbour:
        _store(Zn, 0, Zp, b)
    if tangent:
        _store(W, R_V, Zp, b)


@nb.njit(inline="always")
def _brake_blocks(advance, stage, arrays):
    W = np.empty(R_ROWS * L)
    Zn = np.empty(_BN * L)
    for b in range(arrays[0].shape[0]):
        _brake_block(advance, stage, b, W, Zn, arrays)


@compiled_on_first_use(_ENSEMBLE_SIGNATURE, nogil=True, error_model="numpy")
def brake_ensemble(Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status):
    """The brake ensemble on the calling thread, block after block (release the GIL and
    call it from several threads on disjoint slices of blocks to use every core); not
    for the tangent method (:func:`brake_tangent_ensemble`)."""
    _brake_blocks(_brake_step, _brake_stage, (Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts,
                                              R, lyap, status))  # fmt: skip


@compiled_on_first_use(_ENSEMBLE_SIGNATURE, nogil=True, error_model="numpy")
def brake_tangent_ensemble(Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status):
    """:func:`brake_ensemble` for the tangent method (``C_TANGENT`` set): a kernel of its
    own, so that a run without it never compiles the tangent dynamics."""
    _brake_blocks(_brake_tangent_step, _brake_tangent_stage, (Z, Zp, P, config, fconfig, normal, weights, obs, samples,
                                                              times, counts, R, lyap, status))  # fmt: skip


@nb.njit(inline="always")
def _rk4_lane(rhs, y, p, t, dt, k1, k2, k3, k4, tmp):
    """One RK4 step of a 1-D state with a first-class rhs (``integrate.rk4``'s stages)."""
    n = y.size
    half = 0.5 * dt
    rhs(t, y, p, k1)
    for i in range(n):
        tmp[i] = y[i] + half * k1[i]
    rhs(t + half, tmp, p, k2)
    for i in range(n):
        tmp[i] = y[i] + half * k2[i]
    rhs(t + half, tmp, p, k3)
    for i in range(n):
        tmp[i] = y[i] + dt * k3[i]
    rhs(t + dt, tmp, p, k4)
    sixth = dt / 6.0
    for i in range(n):
        y[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


@nb.njit(inline="always")
def _rk4_tangent_lane(rhs, jac, y, v, p, t, dt, J, k, K, tmp, tmpv):
    """One RK4 step of a state ``y`` and its tangent vector ``v`` in the same stages, the
    Jacobian at each stage's state: ``tangent_segment``'s arithmetic for one vector (rows of
    ``k``/``K``: the four stages of the state/the vector)."""
    n = y.size
    half = 0.5 * dt
    for i in range(n):
        tmp[i] = y[i]
        tmpv[i] = v[i]
    for stage in range(4):
        h = dt if stage >= 2 else half
        ts = t if stage == 0 else (t + half if stage < 3 else t + dt)
        jac(ts, tmp, p, J)
        rhs(ts, tmp, p, k[stage])
        for i in range(n):
            s = 0.0
            for m in range(n):
                s += J[i, m] * tmpv[m]
            K[stage, i] = s
        if stage < 3:
            for i in range(n):
                tmp[i] = y[i] + h * k[stage, i]
                tmpv[i] = v[i] + h * K[stage, i]
    sixth = dt / 6.0
    for i in range(n):
        y[i] += sixth * (k[0, i] + 2.0 * (k[1, i] + k[2, i]) + k[3, i])
        v[i] += sixth * (K[0, i] + 2.0 * (K[1, i] + K[2, i]) + K[3, i])


@nb.njit(inline="always")
def _hermite_ends(rhs, H, n, j, y, f0, p, t, tmp):
    """Lane ``j``'s dz/dt at the start of the step (``f0``, its k1) and at its end ``y``
    (one more rhs call, into ``tmp``) into the rows of ``H`` after the state before it."""
    rhs(t, y, p, tmp)
    for i in range(n):
        H[(n + i) * L + j] = f0[i]
        H[(2 * n + i) * L + j] = tmp[i]


_GENERIC_SIGNATURE = types.void(RhsType, JacobianType, *_ENSEMBLE_SIGNATURE.args)


@compiled_on_first_use(_GENERIC_SIGNATURE, nogil=True)
def generic_ensemble(rhs, jac, Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap,
                     status):  # fmt: skip
    """An ensemble of any system (its rhs and Jacobian first-class functions), block after
    block; within a block each trajectory is stepped by the system's own compiled rhs (and,
    for the tangent method, its Jacobian)."""
    n, n_par = Z.shape[1], P.shape[1]
    Zs = np.empty(n * L)
    Zn = np.empty(n * L)
    lane = np.empty((2, n))
    par = np.empty(n_par)
    k1, k2, k3, k4, tmp = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    dt, t_start = fconfig[F_DT], fconfig[F_T0]
    transient, mode = config[C_TRANSIENT], config[C_MODE]
    with_neighbour = config[C_LYAPUNOV_EVERY] > 0
    tangent = with_neighbour and config[C_TANGENT] != 0
    J = np.zeros((n, n))
    kk, KK, tmpv = np.empty((4, n)), np.empty((4, n)), np.empty(n)
    obs_unit = _unit_rows(obs)
    hermite = mode == POINCARE and config[C_HERMITE] != 0
    H = np.empty(3 * n * L)
    arrays = (Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status)
    for b in range(Z.shape[0]):
        _load(Zs, 0, Z, b)
        if with_neighbour:
            _load(Zn, 0, Zp, b)
        mem = np.zeros((4, L))
        for step in range(config[C_STEPS]):
            if step == transient and mode != NO_SAMPLES:
                _start_record(Zs, 0, n, mem, normal, fconfig[F_OFFSET], config[C_COORDINATE])
            t = t_start + step * dt
            for j in range(L):
                if status[b * L + j] >= 0:
                    continue
                for i in range(n_par):
                    par[i] = P[b, i, j]
                if hermite:
                    for i in range(n):
                        H[i * L + j] = Zs[i * L + j]
                if tangent:
                    y, v = lane[0], lane[1]
                    for i in range(n):
                        y[i] = Zs[i * L + j]
                        v[i] = Zn[i * L + j]
                    _rk4_tangent_lane(rhs, jac, y, v, par, t, dt, J, kk, KK, tmp, tmpv)
                    for i in range(n):
                        Zs[i * L + j] = y[i]
                        Zn[i * L + j] = v[i]
                    if hermite:
                        _hermite_ends(rhs, H, n, j, y, kk[0], par, t + dt, tmp)
                    continue
                for which in range(2 if with_neighbour else 1):
                    S = Zs if which == 0 else Zn
                    y = lane[which]
                    for i in range(n):
                        y[i] = S[i * L + j]
                    _rk4_lane(rhs, y, par, t, dt, k1, k2, k3, k4, tmp)
                    for i in range(n):
                        S[i * L + j] = y[i]
                    if hermite and which == 0:
                        _hermite_ends(rhs, H, n, j, y, k1, par, t + dt, tmp)
            if _after_step(Zs, 0, Zn, n, b, step, arrays, obs_unit, mem, H) == 0:
                break
        _store(Zs, 0, Z, b)
        if with_neighbour:
            _store(Zn, 0, Zp, b)


@nb.njit(cache=True, **NO_REFCOUNT)
def _lane_switching_step(rhs, jac, contact, src, dst, row, P, M, b, j, t, dt, V, ws, rec, chatter, start, hermite, H,
                         lane, B):  # fmt: skip
    """Lane ``j``'s switching step (:func:`brakevib.integrate._switching_kernel.switching_step`)
    from its state in the rows of ``src`` into rows ``row ...`` of ``dst``, its modes in
    ``M``, its tangent vector ``V``, its ``chatter`` and ``start`` records
    (:func:`~brakevib.integrate._switching_kernel.start_values`, as tuples of rows for the
    lanes); with ``hermite``, dz/dt at both ends into ``H``.
    ``lane``: work arrays (parameters, modes, state, dz/dt); ``B[block, :, lane]``: its
    kinks of the right-hand side in t (:func:`~brakevib.integrate._switching_kernel.kinked_step`).
    Returns the step's code. A call, not inlined, without reference counting (the views
    of the lane's rows it takes cost atomic increments in a kernel that counts)."""
    par, modes, y, f = lane
    n = y.size
    for i in range(par.size):
        par[i] = P[b, i, j]
    for i in range(modes.size):
        modes[i] = M[b, i, j]
    for i in range(n):
        y[i] = src[i * L + j]
    if hermite:
        rhs(t, y, par, modes, f)
        for i in range(n):
            H[(n + i) * L + j] = f[i]
    code = _switching.kinked_step(rhs, jac, contact, t, dt, y, V, par, modes, ws, rec, chatter[j],
                                  (start[0][j], start[1][j], start[2][j], start[3][j]), B[b, :, j])  # fmt: skip
    for i in range(n):
        dst[(row + i) * L + j] = y[i]
    for i in range(modes.size):
        M[b, i, j] = modes[i]
    if hermite and code >= 0:
        rhs(t + dt, y, par, modes, f)
        for i in range(n):
            H[(2 * n + i) * L + j] = f[i]
    return code


@nb.njit(inline="always")
def _lane_kink_near(B, b, j, t, dt):
    """:func:`~brakevib.integrate._switching_kernel.kink_near` of lane ``j``'s kinks
    ``B[b, :, j]``, read in place (a view costs reference counts, every lane, every step)."""
    for i in range(B.shape[1]):
        if _switching.near_kink(B[b, i, j], t, dt):
            return True
    return False


_CONTACT_SIGNATURE = types.void(ModeRhsType, ModeJacobianType, ContactType, types.int64[:, :, ::1],
                                types.float64[:, :, ::1], *_ENSEMBLE_SIGNATURE.args)  # fmt: skip


@compiled_on_first_use(_CONTACT_SIGNATURE, nogil=True)
def contact_ensemble(rhs, jac, contact, M, B, Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts,
                     R, lyap, status):  # fmt: skip
    """An ensemble of a system with contacts under the ``auto`` treatment: each trajectory
    stepped by :func:`brakevib.integrate._switching_kernel.switching_step` (RK4 with its
    stick/slip switches located inside the step) with its own contact modes, ``M[block,
    contact, lane]`` (in: the initial modes, out: the final ones), its step split at its
    own kinks of the right-hand side in t, ``B[block, :, lane]`` (sorted, inf-padded:
    :func:`brakevib.integrate._switching_kernel.kinked_step`), and reduced as
    :func:`generic_ensemble` reduces (the tangent method's vector jumps by the saltation
    matrix at each switch; the two-trajectory method is not offered). A lane whose
    switches accumulate (Zeno), find no consistent modes or stall stops as a divergence
    does."""
    n, n_par, nc = Z.shape[1], P.shape[1], M.shape[1]
    Zs = np.empty(n * L)
    Zn = np.empty(n * L)
    y = np.empty(n)
    par = np.empty(n_par)
    modes = np.empty(nc, dtype=np.int64)
    dt, t_start = fconfig[F_DT], fconfig[F_T0]
    transient, mode = config[C_TRANSIENT], config[C_MODE]
    tangent = config[C_LYAPUNOV_EVERY] > 0 and config[C_TANGENT] != 0
    V = np.empty((n, 1 if tangent else 0))
    ws = _switching.workspace(n, nc, V.shape[1])
    rec = (np.empty(0), np.empty((0, 0), dtype=np.int64), np.empty((0, 0)), np.zeros(1, dtype=np.int64))
    chatter = np.zeros((L, 3))
    start = (np.zeros((L, nc, 3)), np.zeros((L, nc, 3, n)), np.zeros((L, nc)), np.zeros((L, 2)))
    known = start[3]
    f0 = np.empty(n)
    lane = (par, modes, y, f0)  # the lane's work arrays (_lane_switching_step)
    obs_unit = _unit_rows(obs)
    hermite = mode == POINCARE and config[C_HERMITE] != 0
    H = np.empty(3 * n * L)
    arrays = (Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status)
    for b in range(Z.shape[0]):
        _load(Zs, 0, Z, b)
        if tangent:
            _load(Zn, 0, Zp, b)
        chatter[:, :] = 0.0
        start[3][:, :] = 0.0
        mem = np.zeros((4, L))
        for step in range(config[C_STEPS]):
            if step == transient and mode != NO_SAMPLES:
                _start_record(Zs, 0, n, mem, normal, fconfig[F_OFFSET], config[C_COORDINATE])
            t = t_start + step * dt
            for j in range(L):
                g = b * L + j
                if status[g] >= 0:
                    continue
                if tangent:
                    for i in range(n):
                        V[i, 0] = Zn[i * L + j]
                if hermite:
                    for i in range(n):
                        H[i * L + j] = Zs[i * L + j]
                code = _lane_switching_step(rhs, jac, contact, Zs, Zs, 0, P, M, b, j, t, dt, V, ws, rec, chatter, start,
                                            hermite, H, lane, B)  # fmt: skip
                if tangent:
                    for i in range(n):
                        Zn[i * L + j] = V[i, 0]
                if code < 0:
                    status[g] = step + 1
            rec[3][0] = 0
            if _after_step(Zs, 0, Zn, n, b, step, arrays, obs_unit, mem, H) == 0:
                break
        _store(Zs, 0, Z, b)
        if tangent:
            _store(Zn, 0, Zp, b)


@nb.njit(inline="always")
def _vr_signs_kept(W, S, M, b, ok, ts, dxr, a, kr):
    """ok[j] &= both pads' vr of their mode's sign at the stage state S + a K (rows ``dxr``
    of S, ``kr`` of W; ``kr`` < 0: the state rows of W at the step's end) at time ``ts``,
    with the stage's arithmetic and :func:`disc_speed`'s; a loop over the lanes that
    vectorises."""
    for j in range(L):
        v = W[brake.SPEED * L + j]
        deceleration = W[brake.DECELERATION * L + j]
        if deceleration > 0.0:
            v = v - deceleration * ts
            if not v > 0.0:
                v = 0.0
        if kr < 0:
            dx1, dx2, dx3 = W[(R_Z + 6) * L + j], W[(R_Z + 8) * L + j], W[(R_Z + 10) * L + j]
        elif a == 0.0:
            dx1, dx2, dx3 = S[(dxr + 6) * L + j], S[(dxr + 8) * L + j], S[(dxr + 10) * L + j]
        else:
            dx1 = S[(dxr + 6) * L + j] + a * W[(kr + 6) * L + j]
            dx2 = S[(dxr + 8) * L + j] + a * W[(kr + 8) * L + j]
            dx3 = S[(dxr + 10) * L + j] + a * W[(kr + 10) * L + j]
        ok[j] = ok[j] & (M[b, 0, j] * (dx1 - v - dx2) > 0.0) & (M[b, 1, j] * (dx3 - v - dx2) > 0.0)


@nb.njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _slid_with_sgn(W, S, M, b, t, dt, ok):
    """ok[j]: whether the block's sgn step of lane ``j`` is its switching step: both pads
    in a slip mode, their vr of the mode's sign at every stage state (rebuilt from the start
    ``S`` and the stages in W) and at the end, so that the sgn law is the slip modes' field
    all along and no event function crossed zero."""
    for j in range(L):
        ok[j] = (M[b, 0, j] != STICK) & (M[b, 1, j] != STICK)
    half = 0.5 * dt
    _vr_signs_kept(W, S, M, b, ok, t, 0, 0.0, 0)
    _vr_signs_kept(W, S, M, b, ok, t + half, 0, half, R_K1)
    _vr_signs_kept(W, S, M, b, ok, t + half, 0, half, R_K2)
    _vr_signs_kept(W, S, M, b, ok, t + dt, 0, dt, R_K3)
    _vr_signs_kept(W, S, M, b, ok, t + dt, 0, 0.0, -1)


@nb.njit(inline="always")
def _held_step(t, h, z, p, modes, K, tmp, out):
    """``out`` = the RK4 step of ``h`` from ``z`` in ``modes`` (the arithmetic of
    :func:`brakevib.integrate._switching_kernel._rk4` with the brake's mode right-hand
    side inlined); whether every event function is positive at its end
    (:func:`brakevib.model.brake.stick.modes_hold`), i.e. whether it is the switching step."""
    _switching.rk4_modes(_brake_mode_rhs, t, h, z, p, modes, K, tmp, out)
    return _brake_modes_hold(t + h, out, p, modes)


@nb.njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _lane_held_step(S, W, Pl, M, b, j, t, dt, hermite, H, work):
    """Lane ``j``'s step when a pad sticks: :func:`_held_step` from its start in ``S``
    (parameters ``Pl[j]``, modes ``M[b, :, j]``), into rows R_Z of ``W`` where no event
    function crossed zero (with ``hermite``, dz/dt at both ends into ``H``); False, and
    nothing written, where one did (the switching step's to do)."""
    K, tmp, y, out, modes = work
    n = y.size
    for i in range(modes.size):
        modes[i] = M[b, i, j]
    for i in range(n):
        y[i] = S[i * L + j]
    p = Pl[j]
    if not _held_step(t, dt, y, p, modes, K, tmp, out):
        return False
    for i in range(n):
        W[(R_Z + i) * L + j] = out[i]
    if hermite:
        _brake_mode_rhs(t + dt, out, p, modes, tmp)
        for i in range(n):
            H[(n + i) * L + j] = K[0, i]
            H[(2 * n + i) * L + j] = tmp[i]
    return True


@compiled_on_first_use(_CONTACT_SIGNATURE, nogil=True, error_model="numpy")
def brake_switching_ensemble(rhs, jac, contact, M, B, Z, Zp, P, config, fconfig, normal, weights, obs, samples, times,
                             counts, R, lyap, status):  # fmt: skip
    """:func:`contact_ensemble` for the brake (its mode kernels ``rhs``, ``jac``,
    ``contact``), bit for bit, faster: each step runs the block's SIMD sgn step
    (:func:`_brake_step`, every lane's law of the sgn kind), keeps it for the lanes where
    it is the switching step (:func:`_slid_with_sgn`: sliding throughout, no sign change of
    vr), steps the lanes with a sticking pad by :func:`_lane_held_step` (the mode step,
    inlined, kept where no event function crossed zero) and redoes the others from their
    start with the switching step. Not for
    Lyapunov exponents (:func:`contact_ensemble` carries the tangent vector)."""
    n, n_par, nc = _BN, P.shape[1], M.shape[1]
    W = np.empty(R_ROWS * L)
    S = np.empty(n * L)
    Zn = np.empty(0)
    y = np.empty(n)
    par = np.empty(n_par)
    modes = np.empty(nc, dtype=np.int64)
    kept = np.empty(L, dtype=np.bool_)  # lanes whose sgn step is their switching step
    dt, t_start = fconfig[F_DT], fconfig[F_T0]
    transient, mode, law = config[C_TRANSIENT], config[C_MODE], config[C_LAW]
    V = np.empty((n, 0))
    ws = _switching.workspace(n, nc, 0)
    rec = (np.empty(0), np.empty((0, 0), dtype=np.int64), np.empty((0, 0)), np.zeros(1, dtype=np.int64))
    chatter = np.zeros((L, 3))
    start = (np.zeros((L, nc, 3)), np.zeros((L, nc, 3, n)), np.zeros((L, nc)), np.zeros((L, 2)))
    known = start[3]
    f0 = np.empty(n)
    lane = (par, modes, y, f0)  # the lane's work arrays (_lane_switching_step)
    obs_unit = _unit_rows(obs)
    hermite = mode == POINCARE and config[C_HERMITE] != 0
    H = np.empty(3 * n * L)
    Pl = np.empty((L, n_par))  # the block's parameters by lane
    held = (np.empty((4, n)), np.empty(n), np.empty(n), np.empty(n), np.empty(nc, dtype=np.int64))
    arrays = (Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status)
    for b in range(Z.shape[0]):
        _load(W, 0, P, b)
        _load(W, R_Z, Z, b)
        for j in range(L):
            for i in range(n_par):
                Pl[j, i] = P[b, i, j]
        chatter[:, :] = 0.0
        start[3][:, :] = 0.0
        mem = np.zeros((4, L))
        for step in range(config[C_STEPS]):
            if step == transient and mode != NO_SAMPLES:
                _start_record(W, R_Z, n, mem, normal, fconfig[F_OFFSET], config[C_COORDINATE])
            t = t_start + step * dt
            for q in range(n * L):
                S[q] = W[R_Z * L + q]
            _brake_step(W, t, dt, law)
            if hermite:
                for q in range(n * L):
                    H[q] = S[q]
                    H[n * L + q] = W[R_K1 * L + q]
            _slid_with_sgn(W, S, M, b, t, dt, kept)
            redo = 0
            for j in range(L):
                near = _lane_kink_near(B, b, j, t, dt)  # split at its kink: the switching step
                kept[j] = (kept[j] and not near) or status[b * L + j] >= 0
                redo += 0 if kept[j] else 1
                if kept[j]:
                    known[j, 0] = 0.0
            if hermite:  # dz/dt at the end for the lanes kept (the others' below)
                for q in range(n * L):
                    W[R_T * L + q] = W[R_Z * L + q]
                _brake_stage(W, t + dt, law)
                for q in range(n * L):
                    H[2 * n * L + q] = W[R_KS * L + q]
            if redo > 0:
                for j in range(L):
                    if kept[j]:
                        continue
                    if (M[b, 0, j] == STICK or M[b, 1, j] == STICK) and not _lane_kink_near(
                            B, b, j, t, dt) and _lane_held_step(S, W, Pl, M, b, j, t, dt, hermite, H, held):
                        known[j, 0] = 0.0
                        continue
                    code = _lane_switching_step(rhs, jac, contact, S, W, R_Z, P, M, b, j, t, dt, V, ws, rec, chatter,
                                                start, hermite, H, lane, B)  # fmt: skip
                    if code < 0:
                        status[b * L + j] = step + 1
                rec[3][0] = 0
            if _after_step_numpy(W, R_Z, Zn, n, b, step, arrays, obs_unit, mem, H) == 0:
                break
        _store(W, R_Z, Z, b)


@nb.njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _lane_held_tangent_step(rhs, jac, S, SV, W, Pl, M, b, j, t, dt, hermite, H, work):
    """:func:`_lane_held_step` with the lane's tangent vector (its start in ``SV``, into
    rows R_V of ``W``): the first trial of the switching step
    (:func:`brakevib.integrate._switching_kernel._rk4`, the mode kernels ``rhs``/``jac``),
    kept where no event function crossed zero; False, and nothing written, where one did."""
    K, tmp, y, out, modes, V, KW, tmpW, Vout, J = work
    n = y.size
    for i in range(modes.size):
        modes[i] = M[b, i, j]
    for i in range(n):
        y[i] = S[i * L + j]
        V[i, 0] = SV[i * L + j]
    p = Pl[j]
    _switching._rk4(rhs, jac, t, dt, y, V, p, modes, K, tmp, out, KW, tmpW, Vout, J, True)
    if not _brake_modes_hold(t + dt, out, p, modes):
        return False
    for i in range(n):
        W[(R_Z + i) * L + j] = out[i]
        W[(R_V + i) * L + j] = Vout[i, 0]
    if hermite:
        rhs(t + dt, out, p, modes, tmp)
        for i in range(n):
            H[(n + i) * L + j] = K[0, i]
            H[(2 * n + i) * L + j] = tmp[i]
    return True


@compiled_on_first_use(_CONTACT_SIGNATURE, nogil=True, error_model="numpy")
def brake_switching_tangent_ensemble(rhs, jac, contact, M, B, Z, Zp, P, config, fconfig, normal, weights, obs, samples,
                                     times, counts, R, lyap, status):  # fmt: skip
    """:func:`brake_switching_ensemble` for the tangent method, bit for bit
    :func:`contact_ensemble`: each step runs the block's SIMD sgn step of the state and
    its tangent vector (:func:`_brake_tangent_step`) and keeps it for the lanes that slid
    throughout with no sign change of vr (:func:`_slid_with_sgn`; there the sgn
    Jacobian is the slip modes' one, :func:`brakevib.model.brake.scalar._directed_jacobian`);
    lanes with a sticking pad take the mode step with the tangent vector
    (:func:`_lane_held_tangent_step`) where no event function crossed zero; the others
    are redone from their start, state and vector, by the switching step (saltation
    jumps included). A stopped lane stays where it stopped."""
    n, n_par, nc = _BN, P.shape[1], M.shape[1]
    W = np.empty(R_ROWS * L)
    S = np.empty(n * L)  # the block's state and tangent vector at the step's start
    SV = np.empty(n * L)
    y = np.empty(n)
    par = np.empty(n_par)
    modes = np.empty(nc, dtype=np.int64)
    kept = np.empty(L, dtype=np.bool_)
    dt, t_start = fconfig[F_DT], fconfig[F_T0]
    transient, mode, law = config[C_TRANSIENT], config[C_MODE], config[C_LAW]
    V = np.empty((n, 1))
    ws = _switching.workspace(n, nc, 1)
    rec = (np.empty(0), np.empty((0, 0), dtype=np.int64), np.empty((0, 0)), np.zeros(1, dtype=np.int64))
    chatter = np.zeros((L, 3))
    start = (np.zeros((L, nc, 3)), np.zeros((L, nc, 3, n)), np.zeros((L, nc)), np.zeros((L, 2)))
    known = start[3]
    f0 = np.empty(n)
    lane = (par, modes, y, f0)  # the lane's work arrays (_lane_switching_step)
    obs_unit = _unit_rows(obs)
    hermite = mode == POINCARE and config[C_HERMITE] != 0
    H = np.empty(3 * n * L)
    Pl = np.empty((L, n_par))
    held = (np.empty((4, n)), np.empty(n), np.empty(n), np.empty(n), np.empty(nc, dtype=np.int64), np.empty((n, 1)),
            np.empty((4, n, 1)), np.empty((n, 1)), np.empty((n, 1)), np.zeros((n, n)))  # fmt: skip
    arrays = (Z, Zp, P, config, fconfig, normal, weights, obs, samples, times, counts, R, lyap, status)
    Zn = W[R_V * L : (R_V + n) * L]  # the tangent vector's rows, as _after_step reads them
    for b in range(Z.shape[0]):
        _load(W, 0, P, b)
        _load(W, R_Z, Z, b)
        _load(W, R_V, Zp, b)
        for j in range(L):
            for i in range(n_par):
                Pl[j, i] = P[b, i, j]
        chatter[:, :] = 0.0
        start[3][:, :] = 0.0
        mem = np.zeros((4, L))
        for step in range(config[C_STEPS]):
            if step == transient and mode != NO_SAMPLES:
                _start_record(W, R_Z, n, mem, normal, fconfig[F_OFFSET], config[C_COORDINATE])
            t = t_start + step * dt
            for q in range(n * L):
                S[q] = W[R_Z * L + q]
                SV[q] = W[R_V * L + q]
            _brake_tangent_step(W, t, dt, law)
            if hermite:
                for q in range(n * L):
                    H[q] = S[q]
                    H[n * L + q] = W[R_K1 * L + q]
            _slid_with_sgn(W, S, M, b, t, dt, kept)
            redo = 0
            for j in range(L):
                near = _lane_kink_near(B, b, j, t, dt)  # split at its kink: the switching step
                kept[j] = kept[j] and not near and status[b * L + j] < 0
                redo += 0 if kept[j] else 1
                if kept[j]:
                    known[j, 0] = 0.0
            if hermite:
                for q in range(n * L):
                    W[R_T * L + q] = W[R_Z * L + q]
                _brake_stage(W, t + dt, law)
                for q in range(n * L):
                    H[2 * n * L + q] = W[R_KS * L + q]
            if redo > 0:
                for j in range(L):
                    if kept[j]:
                        continue
                    if status[b * L + j] >= 0:  # stopped: back to where it was
                        for i in range(n):
                            W[(R_Z + i) * L + j] = S[i * L + j]
                            W[(R_V + i) * L + j] = SV[i * L + j]
                        continue
                    if (M[b, 0, j] == STICK or M[b, 1, j] == STICK) and not _lane_kink_near(
                            B, b, j, t, dt) and _lane_held_tangent_step(
                            rhs, jac, S, SV, W, Pl, M, b, j, t, dt, hermite, H, held):  # fmt: skip
                        known[j, 0] = 0.0
                        continue
                    for i in range(n):
                        V[i, 0] = SV[i * L + j]
                    code = _lane_switching_step(rhs, jac, contact, S, W, R_Z, P, M, b, j, t, dt, V, ws, rec, chatter,
                                                start, hermite, H, lane, B)  # fmt: skip
                    for i in range(n):
                        W[(R_V + i) * L + j] = V[i, 0]
                    if code < 0:
                        status[b * L + j] = step + 1
                rec[3][0] = 0
            if _after_step_numpy(W, R_Z, Zn, n, b, step, arrays, obs_unit, mem, H) == 0:
                break
        _store(W, R_Z, Z, b)
        _store(W, R_V, Zp, b)
