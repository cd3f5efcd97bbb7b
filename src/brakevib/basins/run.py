"""Basins of attraction of any system: sampled initial states, integrated as an ensemble,
identified, grouped and matched across a swept parameter.

:func:`identify` integrates the members (trajectory i: parameters ``P[i]`` from ``Z0[i]``)
in passes on the ensemble engine (:class:`~brakevib.ensemble.executor.EnsembleSpec`; the
``auto`` stick/slip switching where the system has contacts):

1. ``pass0``: every member runs ``duration`` (the ``transient`` discarded, then the maxima
   of the sampled coordinate and the range of every state and of every contact's sliding
   velocity over the two halves of the record kept) and is classified
   (:func:`~brakevib.basins.attractors.member_kinds`);
2. ``extend1``, ``extend2``, ...: the members still ``undetermined``, and those whose
   maxima do not repeat (an aperiodic record may be a long transient: onto a cycle, or
   transient chaos), continue from their
   final state (and final contact modes) at the time they reached for another
   ``duration`` each, until ``max_duration``: a continued member is the same trajectory as
   one longer run (the step's arithmetic sees only z, the modes and t = t0 + k dt; for
   an autonomous system t does not enter at all, so the states agree bit for bit);
3. ``lyapunov``: the members whose maxima still do not repeat at ``max_duration``
   continue once more with the
   largest Lyapunov exponent (the tangent method, in the scaled norm of the first
   parameter vector) to tell ``chaotic`` from ``quasiperiodic``;
4. ``stability0``, ``stability1``, ... after each pass, ``stability_lyapunov`` after the
   Lyapunov pass: a finite record cannot tell a member on a stable cycle from one that lingers on
   the *unstable* cycle between the basins (it repeats as well). The middle member (by
   amplitude) of each group of the cycles just found (per parameter row, as
   :func:`~brakevib.basins.attractors.group` groups them) runs one more pass with the
   exponent, its state not kept: on a stable cycle the exponent is zero, on an unstable
   one positive; the cycle counts as unstable where the exponent exceeds both 3 standard
   errors and :data:`UNSTABLE_EFOLDS` e-folds over the record (finer than the regime
   rule's ``zero_per_cycle`` per oscillation, since a cycle next to the Hopf point is
   only weakly unstable), or where a group of smooth (``periodic``) cycles is unstable by
   the Floquet multipliers of the cycle shot from its middle member (on the flow that
   holds the contacts sliding under ``auto``, on the members' own smooth flow under sgn or
   tanh; :func:`~brakevib.periodic.shooting.shoot`: next to the Hopf point a start lingering on
   the unstable cycle repeats over a whole pass and its exponent over one record is too
   small to tell), and then the whole group is ``undetermined`` (and continued, as any).
   A few members per value: next to nothing.

5. after each extension pass, a slow decay onto steady sliding: the regime rule compares
   a record with the one before it, 1.5 s apart on the brake, so it sees only decays
   faster than ln(1 / decay_ratio) per pass, and next to the Hopf point (decay rates of
   0.06 1/s on the brake 35 N below it) every member stays undetermined however long it
   runs. A continued undetermined member is steady where it slid through the second half of
   its last record (no contact reached vr = 0), that record still decayed (second half's
   range below the first's), its late range is below ``decay_ratio`` times its first
   record's, and half that range is below every cycle decided at its parameters (by
   ``CYCLE_RTOL``): a member decaying from outside onto a cycle is larger than the cycle,
   one decaying onto steady sliding from inside the unstable cycle is smaller. Where no
   cycle is decided at its parameters it stays undetermined (step 4 of the attractors
   module, the stable equilibrium, still applies).

Passes 3 and 4 run where ``lyapunov`` is on; a pass whose members started at several
times runs one ensemble per start time, its label followed by the number of passes
behind them (``lyapunov_2``). Every label is used once per call.

Each pass's ensemble goes through a *runner* ``(spec, label) -> EnsembleResult`` (default
``spec.run()``), so that a command can run it on its executor and store each pass apart
(``basins.zarr/pass0``, ...): a later pass's spec is made from the earlier passes'
results only, hence identical on resume.

The sliding velocity of contact j enters the reducer as a linear observable,
vr_j = w_j . z + c_j, with w_j and c_j read off the contacts' compiled ``contact`` kernel
(``out[j, 0]`` = vr, ``grad[j, 0]`` = d vr / dz) at steady sliding and checked to be affine
at a second state and a second time (it is for every current system); a system whose vr
is not affine gets no stick detection (attrs ``stick_detection`` = 0).

:func:`basins` does this for every value of a swept quantity (all values in one ensemble
per pass), groups each value's members, matches the attractors across values and returns
a Dataset (:func:`basins` says what it holds); :func:`summary` is its JSON.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Callable

import numpy as np

from ..dynamics.regimes import RegimeRule
from ..ensemble.executor import EnsembleSpec
from ..ensemble.run import EnsembleResult, Reducer
from ..errors import DivergenceError, ParameterError
from ..model.system import System
from . import attractors as A
from .sampling import Sampler, sample_states

Runner = Callable[[EnsembleSpec, str], EnsembleResult]
"""(spec, pass label: ``pass0``, ``extend1``, ..., ``lyapunov``) -> its result."""

LYAPUNOV_INTERVALS = 100
"""Renormalisations of the tangent vector over the record of the Lyapunov pass."""
LYAPUNOV_BLOCKS = 4
"""Blocks of the record whose exponents give the standard error."""
UNSTABLE_EFOLDS = 0.25
"""A cycle is unstable where its tangent vector grows by more than this many e-folds over
the record (and 3 standard errors): the brake's unstable sliding cycle at 10000 N (30 km/h,
decaying law, delta 0.05 s/m) gives 0.94 e-folds over 0.75 s, its stable stick-slip cycle
0.002 to 0.01 (the tangent vector's initial alignment)."""
STICK_RTOL = 1e-6
"""A contact's vr "reaches zero" within this times |vr| at steady sliding."""


@dataclass(frozen=True)
class BasinSettings:
    """How every member runs, in the system's time unit: RK4 step ``dt``, ``duration`` of
    a pass (``transient`` included), ``max_duration`` of an undetermined member's passes
    together; the sampled ``coordinate`` (empty: the system's), ``capacity`` maxima kept
    per member and pass; ``switching``: the contacts switch modes (the ``auto``
    treatment) where the system has contacts that can; ``lyapunov``: aperiodic members
    get the Lyapunov pass (without it they stay ``undetermined``); ``rule``: the regime
    rule's thresholds."""

    dt: float
    duration: float
    transient: float
    max_duration: float
    coordinate: str = ""
    capacity: int = 64
    switching: bool = True
    lyapunov: bool = True
    rule: RegimeRule = field(default_factory=RegimeRule)

    def steps(self) -> tuple[int, int, int]:
        """(steps per pass, transient steps, passes at most)."""
        n = int(round(self.duration / self.dt))
        return n, int(round(self.transient / self.dt)), max(1, int(math.floor(self.max_duration / self.duration + 1e-9)))

    def as_attrs(self) -> dict:
        out = {k: v for k, v in asdict(self).items() if k != "rule"}
        out.update(switching=int(self.switching), lyapunov=int(self.lyapunov))
        out.update(self.rule.as_attrs())
        return out


def basin_settings(system: System, *, dt: float | None = None, duration: float | None = None,
                   transient: float | None = None, max_duration: float | None = None, coordinate: str | None = None,
                   capacity: int | None = None, switching: bool | None = None, lyapunov: bool | None = None,
                   rule: RegimeRule | None = None) -> BasinSettings:  # fmt: skip
    """The settings of a basin run of ``system``: what is given over the system's defaults
    (:attr:`~brakevib.model.system.RunSettings.basins`: dt, duration, transient,
    max_duration; a max_duration not given is at least the duration); checked, one-line
    :class:`ParameterError` naming the culprit."""
    run = system.settings
    d_dt, d_duration, d_transient, d_max = run.basins if run.basins is not None else \
        (run.dt, run.transient + run.duration, run.transient, 4 * (run.transient + run.duration))  # fmt: skip
    dt = float(d_dt if dt is None else dt)
    duration = float(d_duration if duration is None else duration)
    transient = float(d_transient if transient is None else transient)
    if max_duration is None:
        max_duration = max(float(d_max), duration)
    max_duration = float(max_duration)
    coordinate = coordinate or run.coordinate
    unit = f" {system.time_unit}" if system.time_unit else ""
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"--dt {dt!r}: must be a positive step")
    if not (math.isfinite(duration) and duration >= 2 * dt):
        raise ParameterError(f"--duration {duration:g}{unit}: must be at least two steps of {dt:g}{unit}")
    if not (0 <= transient and int(round(transient / dt)) < int(round(duration / dt))):
        raise ParameterError(f"--transient {transient:g}{unit}: must lie in [0, duration {duration:g}{unit})")
    if not (max_duration >= duration):
        raise ParameterError(f"--max-duration {max_duration:g}{unit}: must not be below the duration {duration:g}{unit}")
    if coordinate not in system.state_names:
        raise ParameterError(f"--coordinate {coordinate!r}: states of {system.name}: {', '.join(system.state_names)}")
    capacity = 64 if capacity is None else int(capacity)
    if capacity < rule_of(rule).min_samples:
        raise ParameterError(f"--capacity {capacity}: must keep at least {rule_of(rule).min_samples} maxima")
    return BasinSettings(dt, duration, transient, max_duration, coordinate, capacity,
                         True if switching is None else bool(switching), True if lyapunov is None else bool(lyapunov),
                         rule_of(rule))  # fmt: skip


def rule_of(rule: RegimeRule | None) -> RegimeRule:
    return RegimeRule() if rule is None else rule


def _default_runner(spec: EnsembleSpec, label: str) -> EnsembleResult:
    return spec.run()


# -- sliding velocities as observables ------------------------------------------------------


@dataclass(frozen=True)
class SlidingRows:
    """vr_j = ``weights[j]`` . z + ``offsets[i, j]`` for member i; ``tolerance[i, j]``: when
    vr_j counts as zero; None weights: not affine, no stick detection."""

    weights: np.ndarray | None
    offsets: np.ndarray | None
    tolerance: np.ndarray | None


def sliding_rows(system: System, P: np.ndarray, steady: dict) -> SlidingRows:
    """The affine form of every contact's sliding velocity per distinct parameter row
    (module docstring)."""
    cs = system.contacts
    if cs is None:
        return SlidingRows(None, None, None)
    nc, dim = cs.contacts, system.dimension
    modes = np.full(nc, 2, dtype=np.int64)  # SMOOTH: vr is kinematic, the same in every mode

    def evaluate(t, z, p):
        out, grad = np.zeros((nc, 3)), np.zeros((nc, 3, dim))
        cs.contact(float(t), np.ascontiguousarray(z, dtype=float), p, modes, out, grad)
        return out[:, 0].copy(), grad[:, 0, :].copy()

    weights = None
    per_row = {}
    for key, (p, z_s, scale) in steady.items():
        vr, w = evaluate(0.0, z_s, p)
        c = vr - w @ z_s
        z2 = z_s + scale * np.linspace(0.3, 1.1, dim)
        vr2, w2 = evaluate(1.0, z2, p)
        affine = np.array_equal(w, w2) and np.allclose(vr2, w @ z2 + c, rtol=1e-9, atol=1e-12 * (1 + np.abs(c)).max())
        if not affine or (weights is not None and not np.array_equal(weights, w)):
            return SlidingRows(None, None, None)
        weights = w
        per_row[key] = (c, STICK_RTOL * np.maximum(np.abs(vr), 1e-300))
    keys = [row.tobytes() for row in P]
    return SlidingRows(weights, np.array([per_row[k][0] for k in keys]), np.array([per_row[k][1] for k in keys]))


def _steady_of(system: System, P: np.ndarray) -> dict:
    """{row bytes: (p, steady sliding, scales)} per distinct parameter row."""
    out = {}
    for row in P:
        key = row.tobytes()
        if key not in out:
            p = np.ascontiguousarray(row)
            out[key] = (p, np.asarray(system.steady_state(p), dtype=float), system.scale(p))
    return out


# -- identification -------------------------------------------------------------------------


def _switching(system: System, P: np.ndarray, settings: BasinSettings) -> bool:
    from ..model.contacts import integration_of

    return bool(settings.switching and system.contacts is not None and integration_of(system, P[0]).switching)


def identify(system: System, P: np.ndarray, Z0: np.ndarray, settings: BasinSettings, *, runner: Runner | None = None,
             progress: Callable[[float], None] | None = None) -> A.Members:  # fmt: skip
    """The attractor each member reaches (module docstring): trajectory i with parameters
    ``P[i]`` from ``Z0[i]``; ``progress(fraction)`` after each pass."""
    runner = runner or _default_runner
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    Z0 = np.ascontiguousarray(np.atleast_2d(Z0), dtype=float)
    n, dim = Z0.shape
    n_steps, n_transient, passes = settings.steps()
    ci = system.state_names.index(settings.coordinate or system.settings.coordinate)
    steady = _steady_of(system, P)
    rows = sliding_rows(system, P, steady)
    units = tuple(tuple(1.0 if k == i else 0.0 for k in range(dim)) for i in range(dim))
    contact_rows = None
    observables = units
    if rows.weights is not None:
        observables = units + tuple(tuple(float(v) for v in w) for w in rows.weights)
        contact_rows = slice(dim, dim + rows.weights.shape[0])
    reducer = Reducer(samples="maxima", coordinate=ci, capacity=settings.capacity, transient=n_transient,
                      observables=observables)  # fmt: skip
    switching = _switching(system, P, settings)
    total = passes + (1 if settings.lyapunov else 0)
    every = max(1, (n_steps - n_transient) // LYAPUNOV_INTERVALS)
    tangent = replace(reducer, lyapunov_every=every, lyapunov_blocks=LYAPUNOV_BLOCKS, lyapunov_method="tangent",
                      lyapunov_scale=tuple(float(s) for s in steady[P[0].tobytes()][2]))  # fmt: skip
    kind = np.full(n, A.UNDETERMINED, dtype=np.int64)
    period, amplitude, record_range = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    first_range, late_range = np.full(n, np.nan), np.full(n, np.nan)
    sliding = np.ones(n, dtype=bool)  # no contact reached vr = 0 over the last record's second half
    final, time = Z0.copy(), np.zeros(n)
    modes = None
    exponent_kind: dict[int, int] = {}
    if progress is not None:
        progress(0.0)

    def run_on(which, reducer, name):
        """Members ``which`` run one more pass from where they are: yields (their rows, the
        result), one ensemble per start time (members continued a different number of
        times start at different times; the count of passes is then in the label)."""
        starts = np.unique(time[which])
        for start in starts:
            these = which[time[which] == start]
            first = start == 0.0 and these.size == n
            spec = EnsembleSpec(system.spec, P[these], final[these], settings.dt, n_steps, reducer, t0=float(start),
                                switching=switching, M0=None if first or not switching else modes[these])  # fmt: skip
            label = name if starts.size == 1 else f"{name}_{int(round(start / (n_steps * settings.dt)))}"
            yield these, runner(spec, label)

    def advance(which, reducer, name, lyapunov=False):
        """One pass of ``which``, kept: the members' kinds, final states and times."""
        nonlocal modes
        for these, result in run_on(which, reducer, name):
            previous = None if time[these[0]] == 0.0 else record_range[these]
            kind[these], period[these], amplitude[these] = A.member_kinds(
                result, ci, contact_rows, None if rows.offsets is None else rows.offsets[these],
                None if rows.tolerance is None else rows.tolerance[these], settings.rule, lyapunov, previous)  # fmt: skip
            R = result.ranges[:, ci]
            record_range[these] = np.maximum(R[:, 1], R[:, 3]) - np.minimum(R[:, 0], R[:, 2])
            first_half, second_half = R[:, 1] - R[:, 0], R[:, 3] - R[:, 2]
            late_range[these] = np.where(second_half < first_half, second_half, np.inf)  # inf: not decaying
            if previous is None:
                first_range[these] = record_range[these]
            sliding[these] = ~A.touching(result, contact_rows, None if rows.offsets is None else rows.offsets[these],
                                         None if rows.tolerance is None else rows.tolerance[these])  # fmt: skip
            if lyapunov:
                for j, i in enumerate(these):
                    t = result.sample_times[j, : min(int(result.sample_count[j]), result.samples.shape[1])]
                    lam, err = float(result.largest_lyapunov[j]), float(result.lyapunov_error[j])
                    if math.isfinite(lam):
                        exponent_kind[int(i)] = A._by_exponent(lam, err, t, settings.rule)
            final[these] = result.final_state
            if switching:
                modes = result.modes.copy() if modes is None else modes
                modes[these] = result.modes
            time[these] += n_steps * settings.dt

    reached = np.full((n, dim), np.nan)
    stable_at: dict[bytes, bool] = {}

    def check_equilibria(which, lyapunov=False):
        """Steady members must settle on a stable equilibrium (attractors module, step 4)."""
        for i in which[kind[which] == A.STEADY]:
            p, z_s, scale = steady[P[i].tobytes()]
            e = _equilibrium(system, p, final[i], z_s, scale)
            reached[i] = final[i] if e is None else e
            if e is None:
                continue
            if e is z_s:
                key = P[i].tobytes()  # steady sliding itself: its stability once per parameter row
                if key not in stable_at:
                    stable_at[key] = _linearly_stable(system, p, z_s)
                stable = stable_at[key]
            else:
                stable = _linearly_stable(system, p, e)
            if not stable:
                kind[i] = A.APERIODIC
        if lyapunov:
            for i in which[kind[which] == A.APERIODIC]:
                kind[i] = exponent_kind.get(int(i), A.APERIODIC)

    def check_slow_decay(which):
        """Step 5 of the module docstring: a slow decay onto steady sliding."""
        cycles: dict[bytes, float] = {}
        for i in np.flatnonzero(np.isin(kind, A.CYCLES)):
            key = P[i].tobytes()
            cycles[key] = min(cycles.get(key, math.inf), amplitude[i])
        for i in which[(kind[which] == A.UNDETERMINED) & (time[which] > n_steps * settings.dt)]:
            smallest = cycles.get(P[i].tobytes())
            if (smallest is not None and sliding[i] and late_range[i] <= settings.rule.decay_ratio * first_range[i]
                    and 0.5 * late_range[i] < (1.0 - A.CYCLE_RTOL) * smallest):  # fmt: skip
                kind[i] = A.STEADY

    def check_cycles(which, name):
        """The stability pass (module docstring, 4) of the cycle groups among ``which``."""
        groups = _cycle_groups(P, kind, amplitude, period, which)
        if not (settings.lyapunov and groups):
            return
        middle = np.array([g[len(g) // 2] for g in groups])
        unstable = set()
        record = (n_steps - tangent.lyapunov_transient) * settings.dt
        for these, result in run_on(middle, tangent, name):
            for j, i in enumerate(these):
                lam, err = float(result.largest_lyapunov[j]), float(result.lyapunov_error[j])
                if math.isfinite(lam) and lam > max(3.0 * (err if math.isfinite(err) else 0.0), UNSTABLE_EFOLDS / record):
                    unstable.add(int(i))
        for g, i in zip(groups, middle):
            if int(i) not in unstable and kind[i] == A.PERIODIC and \
                    not _stable_cycle(system, P[i], final[i], period[i], smooth=not switching):  # fmt: skip
                unstable.add(int(i))
            if int(i) in unstable:  # lingering on an unstable cycle: the boundary between basins
                kind[g], period[g] = A.UNDETERMINED, np.nan

    todo = np.arange(n)
    for k in range(passes):
        if todo.size == 0:
            break
        advance(todo, reducer, "pass0" if k == 0 else f"extend{k}")
        check_cycles(todo, f"stability{k}")
        check_slow_decay(todo)
        check_equilibria(todo)
        # an aperiodic record may be a long transient (onto a cycle, or transient chaos): it
        # goes on too while time is left, and only what is aperiodic at the end gets its exponent
        todo = np.flatnonzero((kind == A.UNDETERMINED) | (kind == A.APERIODIC))
        if progress is not None:
            progress((k + 1) / total)
    aperiodic = np.flatnonzero(kind == A.APERIODIC)
    if settings.lyapunov and aperiodic.size:
        advance(aperiodic, tangent, "lyapunov", lyapunov=True)
        check_equilibria(aperiodic, lyapunov=True)
        check_cycles(aperiodic, "stability_lyapunov")
    kind[kind == A.APERIODIC] = A.UNDETERMINED
    if progress is not None:
        progress(1.0)
    features = _features(P, Z0, final, reached, kind, amplitude, period, steady)
    return A.Members(kind=kind, period=period, amplitude=amplitude, features=features, final_state=final, time=time)


def _stable_cycle(system: System, p: np.ndarray, z: np.ndarray, period: float, *, smooth: bool = False) -> bool:
    """Whether the smooth cycle a member seems to be on is stable by its Floquet
    multipliers: the cycle shot from the member's final state and period
    (:func:`~brakevib.periodic.shooting.shoot` on :func:`~.cycles.cycle_flow`, contacts held
    sliding; with ``smooth``, on the members' own smooth flow, where they ran on it: the
    sgn or tanh treatment, whose cycles may pass through vr = 0). Where Newton does not
    converge from there, or the shot's integration fails, the member is on no cycle it can
    confirm (False: undetermined, continued). A start that lingers on the unstable cycle
    next to the Hopf point repeats to the regime rule's tolerance over a whole pass, and its
    tangent exponent over one record is too small to tell (0.015 to 0.04 1/s measured on
    the brake 35 N below the Hopf point, where the cycle's exponent is about 0.12 1/s)."""
    from ..periodic import SmoothFlow
    from ..periodic.shooting import ConvergenceError, shoot
    from .cycles import cycle_flow

    flow = SmoothFlow(system) if smooth else cycle_flow(system)
    try:
        return bool(shoot(flow, np.ascontiguousarray(p), np.array(z), float(period)).stable)
    except (ConvergenceError, DivergenceError, ParameterError, np.linalg.LinAlgError):
        return False


def _cycle_groups(P: np.ndarray, kind: np.ndarray, amplitude: np.ndarray, period: np.ndarray,
                  which: np.ndarray) -> list[np.ndarray]:  # fmt: skip
    """The members ``which`` on cycles, grouped per parameter row as
    :func:`~.attractors.group` groups them, each group's members sorted by amplitude (its
    middle one represents it)."""
    cycles = which[np.isin(kind[which], A.CYCLES)]
    out = []
    rows: dict[bytes, list[int]] = {}
    for i in cycles:
        rows.setdefault(P[i].tobytes(), []).append(int(i))
    for members in rows.values():
        idx = np.array(members)
        for code in A.CYCLES:
            mine = idx[kind[idx] == code]
            if mine.size == 0:
                continue
            labels = A.cycle_labels(amplitude[mine], period[mine])
            for c in range(int(labels.max()) + 1):
                g = mine[labels == c]
                out.append(g[np.argsort(amplitude[g], kind="stable")])
    return out


def _equilibrium(system: System, p: np.ndarray, z: np.ndarray, z_s: np.ndarray, scale: np.ndarray) -> np.ndarray | None:
    """The equilibrium Newton finds from ``z``: steady sliding ``z_s`` itself (the same
    object) where one Newton step from ``z`` lands at least ten times closer to it than
    ``z`` is (Newton's quadratic convergence: ``z`` is in its basin), else Newton from that
    step on; None where it does not converge."""
    from ..errors import BrakevibError

    distance = np.linalg.norm((z - z_s) / scale)
    if distance == 0.0:
        return z_s
    try:
        z1 = z + np.linalg.solve(system.jac(0.0, z, p), -system.f(0.0, z, p))
        if np.linalg.norm((z1 - z_s) / scale) <= 0.1 * distance:
            return z_s
        e = np.asarray(system.steady_state(p, guess=z1), dtype=float)
    except (BrakevibError, np.linalg.LinAlgError, FloatingPointError):
        return None
    return e if np.all(np.isfinite(e)) else None


def _linearly_stable(system: System, p: np.ndarray, e: np.ndarray) -> bool:
    """No eigenvalue of the Jacobian at ``e`` with a positive real part (beyond round-off,
    :data:`brakevib.stability.modes.NEUTRAL_TOLERANCE`)."""
    from ..stability.modes import NEUTRAL_TOLERANCE

    lam = np.linalg.eigvals(system.jac(0.0, e, p))
    return bool(np.all(lam.real <= NEUTRAL_TOLERANCE * np.abs(lam)))


def _features(P, Z0, final, reached, kind, amplitude, period, steady) -> np.ndarray:
    """:attr:`Members.features`: amplitude, period, scaled distances of the final and the
    initial state to steady sliding, then the equilibrium reached (steady members: Newton
    from the final state, the final state where Newton fails; every other member: its
    final state) over the scales."""
    n, dim = final.shape
    keys = [row.tobytes() for row in P]
    z_s = np.array([steady[k][1] for k in keys]).reshape(n, dim)
    scale = np.array([steady[k][2] for k in keys]).reshape(n, dim)
    here = np.where(((kind == A.STEADY) & np.all(np.isfinite(reached), axis=1))[:, None], reached, final)
    F = np.empty((n, len(A.FEATURES) + dim))
    F[:, 0], F[:, 1] = amplitude, period
    F[:, 2] = np.linalg.norm((final - z_s) / scale, axis=1)
    F[:, 3] = np.linalg.norm((Z0 - z_s) / scale, axis=1)
    F[:, len(A.FEATURES):] = here / scale
    return F


# -- the whole sweep --------------------------------------------------------------------------


def parameter_vectors(system: System, varied, values: dict | None, options: dict | None) -> tuple[np.ndarray, np.ndarray]:
    """(the swept values in user units (one NaN for a single point), their parameter
    vectors): :meth:`System.vector` of the base ``values`` (SI) with each swept value."""
    base = dict(values or {})
    opts = dict(options or {})
    if varied is None:
        return np.array([np.nan]), system.vector(base, **opts)[None, :]
    quantity, grid = varied
    grid = np.asarray(grid, dtype=float)
    if grid.size < 1:
        raise ParameterError(f"--vary {quantity.name}: no values")
    return grid, np.array([system.vector({**base, quantity.name: quantity.to_si(float(v))}, **opts) for v in grid])


def basins(system: System, varied, values: dict | None, options: dict | None, sampler: Sampler, samples: int,
           settings: BasinSettings, *, runner: Runner | None = None, progress: Callable[[float], None] | None = None,
           level: float = 0.95):  # fmt: skip
    """Attractors and basin fractions of ``system`` at each value of ``varied`` = (quantity,
    values in its user unit), or at the one point ``values`` when None: ``samples``
    initial states per value drawn by ``sampler`` (a grid: its grid**2), identified
    (:func:`identify`, all values in one ensemble per pass), grouped per value and
    matched across values. ``values``: base values (SI, by quantity name); ``options``:
    what :meth:`System.vector` takes (``friction``, ``formulation``, ``preset``).

    The Dataset: dims ``value`` (the swept quantity in its user unit, attrs ``name``,
    ``units``, ``long_name``; one NaN value and ``name`` "" for a single point), ``sample``,
    ``state`` and ``attractor`` (global ids after matching). Per member (value, sample):
    ``kind`` (int8 codes into attrs ``kinds``), ``label`` (the attractor's id, -1 none),
    ``period``, ``amplitude``, ``time`` (run in all), and (value, sample, state)
    ``initial_state``, ``final_state``. Per attractor (value, attractor): ``fraction``,
    ``ci_low``, ``ci_high`` (Wilson, ``level``), ``count`` (NaN / 0 where it does not
    exist), ``attractor_period``, ``attractor_amplitude``; and ``attractor_kind``
    (attractor): its kind, or the kinds a matched branch takes along the values joined
    by ``/`` (``periodic/stick-slip``). Attrs: the system's spec, the sampler
    (``sampler``, ``sampler_kind``, ``box`` or ``radius``, ``seed``), ``grid`` (the image
    size, 0 for random samples) and ``image_states`` (its two states, first fastest),
    ``samples``, ``coordinate``, ``time_unit``, ``state_units``, ``stick_detection``,
    the base ``values`` and ``options`` (JSON) and ``settings_*``."""
    import xarray as xr

    from .._version import __version__
    from ..model.contacts import integration_of
    from ..model.friction import FrictionLaw

    sampler.validate(system)
    if sampler.grid == 0 and int(samples) < 1:
        raise ParameterError(f"--samples {samples}: must be at least 1")
    grid, vectors = parameter_vectors(system, varied, values, options)
    law = dict(options or {}).get("friction")
    law = FrictionLaw.named(law) if isinstance(law, str) else law
    if settings.switching and not integration_of(system, vectors[0], law).switching:
        settings = replace(settings, switching=False)
    starts = [sample_states(system, p, sampler, int(samples), index=k) for k, p in enumerate(vectors)]
    per = starts[0].shape[0]
    P = np.repeat(vectors, per, axis=0)
    Z0 = np.concatenate(starts)
    members = identify(system, P, Z0, settings, runner=runner, progress=progress)
    labelled = []
    local_labels = []
    for k in range(grid.size):
        labels, found = A.group(members, np.arange(k * per, (k + 1) * per), level)
        local_labels.append(labels)
        labelled.append(found)
    matched = A.match(labelled)
    ids = sorted({a.id for found in matched for a in found})
    column = {i: c for c, i in enumerate(ids)}
    nv, na, dim = grid.size, len(ids), system.dimension
    label = np.full((nv, per), -1, dtype=np.int64)
    fraction = np.full((nv, na), np.nan)
    ci_low, ci_high = np.full((nv, na), np.nan), np.full((nv, na), np.nan)
    count = np.zeros((nv, na), dtype=np.int64)
    a_period, a_amplitude = np.full((nv, na), np.nan), np.full((nv, na), np.nan)
    a_kind = [""] * na
    for k, found in enumerate(matched):
        for j, a in enumerate(found):
            c = column[a.id]
            label[k, local_labels[k] == j] = a.id
            fraction[k, c], (ci_low[k, c], ci_high[k, c]), count[k, c] = a.fraction, a.ci, a.count
            a_period[k, c], a_amplitude[k, c] = a.period_s, a.amplitude
            a_kind[c] = a.kind if not a_kind[c] else (a_kind[c] if a_kind[c] == a.kind else f"{a_kind[c]}/{a.kind}")
    shape = (nv, per)
    coordinate = settings.coordinate or system.settings.coordinate
    time_unit = system.time_unit
    if varied is None:
        value_attrs = {"name": "", "units": "", "long_name": "a single parameter point"}
    else:
        q = varied[0]
        value_attrs = {"name": q.name, "units": q.display_unit, "long_name": q.long_name or q.name}
    coords = {
        "value": xr.Variable("value", grid, value_attrs),
        "sample": np.arange(per),
        "state": xr.Variable("state", list(system.state_names), {"units": list(system.state_units)}),
        "attractor": np.array(ids, dtype=np.int64),
    }
    each = "the unit of each state (state_units)"
    data = {
        "kind": (("value", "sample"), members.kind.reshape(shape).astype(np.int8),
                 {"kinds": list(A.KINDS), "long_name": "kind of attractor reached (index into kinds)"}),
        "label": (("value", "sample"), label, {"long_name": "attractor reached (global id)"}),
        "period": (("value", "sample"), members.period.reshape(shape), {"units": time_unit, "long_name": "period"}),
        "amplitude": (("value", "sample"), members.amplitude.reshape(shape),
                      {"units": system.state_unit(coordinate), "long_name": f"half-range of {coordinate}"}),
        "time": (("value", "sample"), members.time.reshape(shape), {"units": time_unit, "long_name": "time run"}),
        "initial_state": (("value", "sample", "state"), Z0.reshape(shape + (dim,)), {"units": each}),
        "final_state": (("value", "sample", "state"), members.final_state.reshape(shape + (dim,)), {"units": each}),
        "fraction": (("value", "attractor"), fraction, {"long_name": "basin fraction"}),
        "ci_low": (("value", "attractor"), ci_low, {"long_name": f"Wilson interval, lower end (level {level})"}),
        "ci_high": (("value", "attractor"), ci_high, {"long_name": f"Wilson interval, upper end (level {level})"}),
        "count": (("value", "attractor"), count, {"long_name": "members reaching the attractor"}),
        "attractor_kind": (("attractor",), np.array(a_kind, dtype=str),
                           {"long_name": "kind of the attractor (the kinds of a matched branch, joined by /)"}),
        "attractor_period": (("value", "attractor"), a_period, {"units": time_unit, "long_name": "mean period"}),
        "attractor_amplitude": (("value", "attractor"), a_amplitude,
                                {"units": system.state_unit(coordinate), "long_name": f"mean half-range of {coordinate}"}),
    }  # fmt: skip
    image = [name for name, _, _ in sampler.box] if sampler.grid else []
    attrs = {
        "brakevib_version": __version__, "system": system.spec, "sampler": sampler.describe(),
        "sampler_kind": sampler.kind, "grid": int(sampler.grid), "image_states": image, "samples": int(per),
        "seed": int(sampler.seed), "coordinate": coordinate, "time_unit": time_unit,
        "state_units": list(system.state_units), "kinds": list(A.KINDS), "level": float(level),
        "stick_detection": int(sliding_rows(system, vectors, _steady_of(system, vectors)).weights is not None),
        "values": json.dumps(dict(values or {}), sort_keys=True),
        "options": json.dumps({k: str(v) for k, v in dict(options or {}).items() if v is not None}, sort_keys=True),
        **{f"settings_{k}": v for k, v in settings.as_attrs().items()},
    }  # fmt: skip
    if sampler.kind == "box":
        attrs["box"] = json.dumps([[n, lo, hi] for n, lo, hi in sampler.box])
    else:
        attrs["radius"] = float(sampler.radius)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _number(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def summary(ds) -> dict:
    """``{"basins": [{"value", "attractors": [{"id", "kind", "fraction", "ci": [lo, hi],
    "period_s", "amplitude", "count"}]}], ...}`` of a :func:`basins` Dataset (NaN: null;
    per value only the attractors it has)."""
    out = []
    values = ds["value"].values
    ids = ds["attractor"].values
    for k, v in enumerate(values):
        found = []
        for c, i in enumerate(ids):
            n = int(ds["count"].values[k, c])
            if n == 0:
                continue
            found.append({"id": int(i), "kind": _kind_at(ds, k, c), "fraction": float(ds["fraction"].values[k, c]),
                          "ci": [float(ds["ci_low"].values[k, c]), float(ds["ci_high"].values[k, c])],
                          "period_s": _number(ds["attractor_period"].values[k, c]),
                          "amplitude": _number(ds["attractor_amplitude"].values[k, c]), "count": n})  # fmt: skip
        out.append({"value": _number(v), "attractors": found})
    return {"basins": out, "quantity": ds["value"].attrs.get("name", ""), "units": ds["value"].attrs.get("units", ""),
            "system": ds.attrs.get("system", ""), "samples": int(ds.sizes["sample"]), "sampler": ds.attrs.get("sampler", "")}  # fmt: skip


def _kind_at(ds, k: int, c: int) -> str:
    """The kind attractor column ``c`` has at value ``k`` (a matched branch may change
    between the two cycle kinds): the kind of its members there."""
    mine = ds["label"].values[k] == ds["attractor"].values[c]
    codes = np.unique(ds["kind"].values[k][mine])
    return A.KINDS[int(codes[0])] if codes.size else str(ds["attractor_kind"].values[c])
