"""Which attractor each trajectory reaches, how they group, and their basin fractions.

**Per member** (:func:`member_kinds`), from what an ensemble pass kept of it (the maxima
s_i of the sampled coordinate after the transient, each state's range over the two halves
of that record, and each contact's sliding velocity vr_j over them), in order:

1. ``divergent``: it left the divergence box (or became NaN).
2. The rule of :mod:`brakevib.dynamics.regimes` (:func:`~brakevib.dynamics.regimes.classify`,
   thresholds :class:`~brakevib.dynamics.regimes.RegimeRule`) on the sampled coordinate:
   ``steady`` (decayed, or still decaying), ``undetermined`` (still growing, or too
   few maxima), ``periodic`` (the maxima repeat with a period of P maxima) or aperiodic.
3. A member still drifting is ``undetermined``: a periodic one whose range changed by more
   than :data:`DRIFT_RTOL` between A1 and A2 (the rule's period test allows its maxima to
   creep by ``period_rtol`` of the range per period: a slowly growing or decaying
   oscillation near the Hopf point passes it), an aperiodic one whose maxima change
   monotonically over at least ``min_samples`` maxima (converging onto, or leaving, a
   cycle rather than moving on a torus or a strange attractor).
4. A steady member must be settling on a *stable* equilibrium: Newton from its final
   state (:meth:`~brakevib.model.system.System.steady_state`) gives the equilibrium it
   approaches, and where that one's Jacobian has an eigenvalue with positive real part
   the member is aperiodic instead (the range of a chaotic motion may shrink between the
   halves of a record by chance: Lorenz's does, near its unstable foci);
   :func:`brakevib.basins.run.identify` applies this after each pass.
5. A periodic member one of whose contacts' vr reaches zero over the second half of the
   record (``min vr <= tol`` and ``max vr >= -tol``, tol = ``stick_rtol`` |vr| at steady
   sliding) is a ``stick-slip`` cycle; an aperiodic one that does stays aperiodic.
6. Aperiodic members are told apart by the largest Lyapunov exponent lambda (the
   tangent method, the only one offered across stick/slip switches) with the regime
   rule's test: ``chaotic`` when lambda > max(3 sigma, ``zero_per_cycle`` / tau), else
   ``quasiperiodic``.

In a continued pass (an extension or the Lyapunov pass, :func:`brakevib.basins.run.identify`)
A1 is the range over the member's whole previous record and A2 that over this pass's
second half: the trend over a whole pass, which a slow decay shows where no half record
does.

``undetermined`` exists because no finite run decides every start: near the unstable
cycle, which separates the basins, a trajectory lingers for a time that grows as the log
of its distance to it, and near the Hopf point every motion decays or grows ever more
slowly (critical slowing down). Such members are continued (:func:`brakevib.basins.run.identify`)
and what is still undetermined at the end is reported with its own fraction.

**Grouping** (:func:`group`, one parameter value): members group by kind; within a kind

* cycles (``periodic``, ``stick-slip``): single linkage on the relative distance
  max(|a_i - a_j| / max(a_i, a_j), |T_i - T_j| / max(T_i, T_j)) of amplitude a and period
  T, linked below :data:`CYCLE_RTOL` (3 %);
* ``steady``: single linkage on the equilibrium each member decays to (Newton from its
  final state, :meth:`~brakevib.model.system.System.steady_state`) in the scaled norm,
  linked below :data:`EQUILIBRIUM_RTOL` times the size of the disturbances;
* ``quasiperiodic``, ``chaotic``, ``divergent``, ``undetermined``: one group each.

Fractions are count / n with Wilson score intervals (:func:`wilson_interval`; Wilson 1927,
Agresti & Coull 1998). **Matching** across parameter values (:func:`match`), each value's
attractors against the latest attractor of every id seen before it, pairs them by the Hungarian algorithm (``scipy.optimize.linear_sum_assignment``) on
the feature distance of :func:`attractor_distance`: a kind change between the two cycle
kinds costs :data:`KIND_PENALTY` (a periodic cycle that grazes into stick-slip keeps its
id), other kind changes are not matched; pairs farther apart than :data:`MATCH_LIMIT`
are not matched either; what is left gets new ids.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..analysis.proportions import wilson_interval

KINDS = ("steady", "periodic", "stick-slip", "quasiperiodic", "chaotic", "divergent", "undetermined")
STEADY, PERIODIC, STICK_SLIP, QUASIPERIODIC, CHAOTIC, DIVERGENT, UNDETERMINED = range(len(KINDS))
APERIODIC = -1
"""The interim code of a member whose maxima do not repeat, before its Lyapunov pass."""
CYCLES = (PERIODIC, STICK_SLIP)

DRIFT_RTOL = 0.01
"""A periodic member's range may differ by this (relative) between the first and the
second half of its record (the min/max over steps is resolved to about (omega dt)^2 / 2)."""
CYCLE_RTOL = 0.03
"""Cycles whose amplitudes and periods differ by less than this (relative) are one attractor."""
EQUILIBRIUM_RTOL = 1e-3
"""Equilibria closer than this times the RMS size of the disturbances (scaled norm) are one."""
KIND_PENALTY = 0.5
"""The matching cost of a change between the two cycle kinds (periodic <-> stick-slip)."""
MATCH_LIMIT = 1.0
"""Attractors of consecutive values farther apart than this are not the same branch."""

FEATURES = ("amplitude", "period", "steady_distance", "initial_distance")
"""The first columns of :attr:`Members.features`; then the equilibrium reached (steady
members, else the final state) divided by the scales S, one column per state."""


@dataclass(frozen=True)
class Members:
    """One row per trajectory, in the order of P / Z0.

    ``kind``: codes into :data:`KINDS`; ``period``: in the system's time unit, NaN unless a
    cycle; ``amplitude``: half the range of the sampled coordinate over the last record, in
    its unit; ``features`` (n, 4 + dim): :data:`FEATURES` (amplitude, period, the scaled
    distance of the final state to steady sliding, the scaled distance of the initial state
    to it), then the equilibrium reached (steady members; else the final state) divided by
    S; ``final_state``; ``time``: total time each ran (all passes)."""

    kind: np.ndarray
    period: np.ndarray
    amplitude: np.ndarray
    features: np.ndarray
    final_state: np.ndarray
    time: np.ndarray


@dataclass(frozen=True)
class Attractor:
    """One attractor at one parameter value: its ``id`` (global after :func:`match`),
    ``kind``, ``count`` of members and ``fraction`` of the value's samples with the Wilson
    interval ``ci``, ``period_s`` (mean over its members, the system's time unit, NaN
    unless a cycle), ``amplitude`` (mean half-range of the sampled coordinate; 0 for an
    equilibrium, NaN for ``divergent``) and
    ``feature``: (amplitude, period, steady distance, the equilibrium / S...) means."""

    id: int
    kind: str
    count: int
    fraction: float
    ci: tuple[float, float]
    period_s: float
    amplitude: float
    feature: tuple[float, ...]


# -- per member ---------------------------------------------------------------------------


def member_kinds(result, rows_coordinate: int, contact_rows: slice | None, contact_offsets: np.ndarray | None,
                 contact_tolerance: np.ndarray | None, rule, lyapunov: bool = False,
                 previous_range: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """(kind codes, periods, amplitudes) of the members of one ensemble pass ``result``
    (module docstring, steps 1-6; step 6 only when ``lyapunov``: the pass computed
    exponents). ``previous_range``: for a continued member, the range of the coordinate
    over its previous pass's whole record, which then stands for the first half's range
    A1 of the regime rule (the trend over a whole pass: a slow decay that no half record
    shows is seen across passes). ``rows_coordinate``: the observable row of the sampled coordinate;
    ``contact_rows``: the rows of the contacts' w_j . z (vr_j = w_j . z + c_j, c_j per
    member in ``contact_offsets`` (n, contacts), tolerances ``contact_tolerance`` (n,
    contacts)), None where vr is not affine (no stick detection)."""
    from ..dynamics.regimes import classify

    n = result.final_state.shape[0]
    kind = np.full(n, UNDETERMINED, dtype=np.int64)
    period = np.full(n, np.nan)
    R = result.ranges
    lo = np.minimum(R[:, rows_coordinate, 0], R[:, rows_coordinate, 2])
    hi = np.maximum(R[:, rows_coordinate, 1], R[:, rows_coordinate, 3])
    amplitude = 0.5 * (hi - lo)
    touches = touching(result, contact_rows, contact_offsets, contact_tolerance)
    for i in range(n):
        diverged = result.status[i] >= 0 or not np.all(np.isfinite(result.final_state[i]))
        if diverged:
            kind[i] = DIVERGENT
            amplitude[i] = np.nan
            continue
        count = min(int(result.sample_count[i]), result.samples.shape[1])
        s, t = result.samples[i, :count], result.sample_times[i, :count]
        a1 = R[i, rows_coordinate, 1] - R[i, rows_coordinate, 0] if previous_range is None else previous_range[i]
        a2 = R[i, rows_coordinate, 3] - R[i, rows_coordinate, 2]
        magnitude = max(abs(lo[i]), abs(hi[i]))
        regime = classify(s, t, a1, a2, magnitude, rule=rule)
        name = regime.name
        if name == "steady":
            kind[i] = STEADY
        elif name == "undetermined":
            kind[i] = UNDETERMINED
        elif name == "periodic":
            if abs(a2 - a1) > DRIFT_RTOL * max(a1, a2):
                kind[i] = UNDETERMINED  # still growing or decaying, slowly
            else:
                kind[i] = STICK_SLIP if touches[i] else PERIODIC
                period[i] = regime.period
        else:
            d = np.diff(s)
            if d.size >= rule.min_samples - 1 and (np.all(d > 0) or np.all(d < 0)):
                kind[i] = UNDETERMINED  # still converging onto a cycle, or leaving one
            elif lyapunov and math.isfinite(result.largest_lyapunov[i]):
                kind[i] = _by_exponent(float(result.largest_lyapunov[i]), float(result.lyapunov_error[i]), t, rule)
            else:
                kind[i] = APERIODIC
    return kind, period, amplitude


def touching(result, contact_rows: slice | None, contact_offsets: np.ndarray | None,
             contact_tolerance: np.ndarray | None) -> np.ndarray:
    """(n,) whether a contact's sliding velocity reached zero over the second half of each
    member's record (step 5 of the module docstring); all False without stick detection."""
    if contact_rows is None:
        return np.zeros(result.final_state.shape[0], dtype=bool)
    R = result.ranges
    vr_lo = R[:, contact_rows, 2] + contact_offsets
    vr_hi = R[:, contact_rows, 3] + contact_offsets
    return ((vr_lo <= contact_tolerance) & (vr_hi >= -contact_tolerance)).any(axis=1)


def _by_exponent(lam: float, error: float, times: np.ndarray, rule) -> int:
    """The regime rule's test of the largest exponent (:mod:`brakevib.dynamics.regimes`,
    step 5): ``CHAOTIC`` or ``QUASIPERIODIC``."""
    tau = float(np.mean(np.diff(times))) if times.size > 1 else math.inf
    sigma = error if math.isfinite(error) else 0.0
    return CHAOTIC if lam > max(3.0 * sigma, rule.zero_per_cycle / tau) else QUASIPERIODIC


# -- grouping -----------------------------------------------------------------------------


def _single_linkage(points: np.ndarray, radius: float, norm: float = 2.0) -> np.ndarray:
    """Cluster labels 0.. (in order of first member) of single linkage of ``points`` (n, k)
    at ``radius`` (the ``norm``-norm; ``inf``: the largest component): i and j together
    when a chain of links at most ``radius`` long joins them. Computed on cells: each
    point not yet in a cell opens one with every such point within ``radius`` / 2 of it
    (they are within ``radius`` of each other: one group), and two cells link when their
    first points are within ``radius``; with a k-d tree, so the work grows with the cells,
    not with n^2, however dense a cluster (the members on one equilibrium)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = points.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    tree = cKDTree(points)
    cell = np.full(n, -1, dtype=np.int64)
    leaders: list[int] = []
    for i in range(n):
        if cell[i] < 0:
            near = np.asarray(tree.query_ball_point(points[i], 0.5 * radius, p=norm), dtype=np.int64)
            cell[near[cell[near] < 0]] = len(leaders)
            cell[i] = len(leaders)
            leaders.append(i)
    m = len(leaders)
    pairs = cKDTree(points[leaders]).query_pairs(radius, p=norm, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    _, labels = connected_components(graph, directed=False)
    seen: dict[int, int] = {}
    return np.array([seen.setdefault(int(c), len(seen)) for c in labels[cell]], dtype=np.int64)


def cycle_labels(amplitude: np.ndarray, period: np.ndarray) -> np.ndarray:
    """Single linkage of cycles by the relative distance of amplitude and period below
    :data:`CYCLE_RTOL`: |x - y| / max(x, y) <= r is |log x - log y| <= -log(1 - r) for
    positive x, y, so the largest-component norm of the logarithms decides it exactly."""
    points = np.log(np.maximum(np.column_stack([amplitude, period]), 1e-300))
    return _single_linkage(points, -math.log1p(-CYCLE_RTOL), np.inf)


def group(members: Members, rows: np.ndarray, level: float = 0.95) -> tuple[np.ndarray, list[Attractor]]:
    """Group the members ``rows`` (the samples of one parameter value; module docstring):
    (a label per row, 0.., and the attractors in label order, ``id`` = label)."""
    rows = np.asarray(rows)
    n = rows.size
    labels = np.full(n, -1, dtype=np.int64)
    attractors: list[Attractor] = []
    kinds = members.kind[rows]
    F = members.features[rows]
    reference = float(np.sqrt(np.mean(F[:, 3] ** 2))) if n else 0.0
    for code in range(len(KINDS)):
        idx = np.flatnonzero(kinds == code)
        if idx.size == 0:
            continue
        if code in CYCLES:
            sub = cycle_labels(F[idx, 0], F[idx, 1])
        elif code == STEADY:
            sub = _single_linkage(F[idx, len(FEATURES):], EQUILIBRIUM_RTOL * max(reference, 1e-300))
        else:
            sub = np.zeros(idx.size, dtype=np.int64)
        for c in range(int(sub.max()) + 1):
            mine = idx[sub == c]
            label = len(attractors)
            labels[mine] = label
            count = int(mine.size)
            period = float(np.mean(F[mine, 1])) if code in CYCLES else math.nan
            amplitude = 0.0 if code == STEADY else (float(np.mean(F[mine, 0])) if code != DIVERGENT else math.nan)
            feature = tuple(float(v) for v in np.mean(F[mine], axis=0)) if code != DIVERGENT else ()
            attractors.append(Attractor(label, KINDS[code], count, count / n, wilson_interval(count, n, level),
                                        period, amplitude, feature))  # fmt: skip
    return labels, attractors


# -- matching -----------------------------------------------------------------------------


def attractor_distance(a: Attractor, b: Attractor) -> float:
    """The matching cost of ``a`` (one value) and ``b`` (the next): relative distance of
    amplitude and period for cycles (plus :data:`KIND_PENALTY` across the two cycle kinds),
    the scaled distance of the equilibria relative to their distance to steady sliding for
    steady ones, 0 between two attractors of one of the kinds that group as one; inf for
    any other kind change."""
    ka, kb = KINDS.index(a.kind), KINDS.index(b.kind)
    if ka in CYCLES and kb in CYCLES:
        rel = [abs(x - y) / max(abs(x), abs(y)) if max(abs(x), abs(y)) > 0 else 0.0
               for x, y in ((a.amplitude, b.amplitude), (a.period_s, b.period_s))]  # fmt: skip
        return max(rel) + (KIND_PENALTY if ka != kb else 0.0)
    if ka != kb:
        return math.inf
    if ka == STEADY:
        x, y = np.array(a.feature[len(FEATURES):]), np.array(b.feature[len(FEATURES):])
        size = max(np.linalg.norm(x), np.linalg.norm(y), a.feature[3], b.feature[3], 1e-300)
        return float(np.linalg.norm(x - y) / size)
    return 0.0


def match(per_value: list[list[Attractor]]) -> list[list[Attractor]]:
    """The attractors of each value with ids consistent across values (module docstring):
    the first value's keep theirs (0..), a matched one takes its partner's id, an
    unmatched one the next new id. The partners are the latest of every id seen so far,
    so an attractor missing at a value in between (an undetermined group, a small basin
    no sample fell in) keeps its id where it comes back."""
    from scipy.optimize import linear_sum_assignment

    out: list[list[Attractor]] = []
    next_id = 0
    latest: dict[int, Attractor] = {}
    for attractors in per_value:
        previous = list(latest.values())
        ids = [-1] * len(attractors)
        if previous and attractors:
            cost = np.array([[attractor_distance(a, b) for b in attractors] for a in previous])
            finite = np.where(np.isfinite(cost), cost, 1e6)
            for i, j in zip(*linear_sum_assignment(finite)):
                if cost[i, j] <= MATCH_LIMIT:
                    ids[j] = previous[i].id
        for j in range(len(attractors)):
            if ids[j] < 0:
                ids[j] = next_id
                next_id += 1
            next_id = max(next_id, ids[j] + 1)
        now = [replace(a, id=i) for a, i in zip(attractors, ids)]
        out.append(now)
        latest.update((a.id, a) for a in now)
    return out
