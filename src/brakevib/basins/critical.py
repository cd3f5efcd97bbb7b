"""The critical disturbance of steady sliding: the smallest perturbation that leaves its
basin of attraction (issue 16, item 3).

Linear stability says whether steady sliding z_eq survives an infinitesimal
disturbance; where the onset is subcritical it also survives small finite ones, up to a
size set by the unstable cycle around it. The critical disturbance at a parameter vector
p is the radius

    r_c = min over unit directions d of  inf { r > 0 : z_eq + r d leaves the basin }

in the scaled norm |w|^2 = sum_i (w_i / s_i)^2, s = :meth:`System.scale(p)
<brakevib.model.system.System.scale>`, along one given direction or over a set of them.
It falls to zero at the Hopf point (steady sliding linearly unstable: status
``unstable``, radius 0) and is undefined where nothing leaves (below the fold of cycles,
or beyond the radii searched: status ``none``, radius NaN, null in JSON).

Method: multisection in the radius (the bisection of a basin boundary along rays, with m
points a round instead of one, so a round narrows a bracket (m + 1)-fold). A ray's
bracket [lo, hi] holds lo, the largest radius whose start ended steady below hi, and hi,
the smallest radius whose start did not; a start whose verdict is ``undetermined``
narrows nothing. Over several directions only the best ray (least hi) is refined by m
points; every other ray gets one probe a round just above the best's lower end, so it
either stays steady there (its lo rises past the best's and it cannot hold the minimum)
or leaves there and becomes the best. Every round runs all its starts, of every
direction and every parameter vector, as one ensemble, classified by
:func:`brakevib.basins.run.identify` (through its ``runner``, so the CLI's stores and
executors apply). Assumed, as by every sampling of a basin: along each ray the basin
holds the sampled radii below the boundary (a steady start above a leaving one on the
same ray is not looked for).

Near the boundary no finite run decides: a start beside the unstable cycle lingers on
it for a time that grows as the log of its distance, and near the Hopf point steady
sliding decays and the cycle repels ever more slowly. Such a start must narrow nothing,
so a verdict of a cycle whose maxima move away ever faster is taken for none
(:func:`leaving_a_cycle`); where starts stay undetermined up to ``max_duration`` the
search stops with the bracket it has (``converged`` False): lengthen the runs to
narrow it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..errors import ParameterError

STEADY, LEFT, UNDETERMINED = 0, 1, 2
"""What a classifier says of a start: stayed in steady sliding's basin, left it, or no
verdict within the time allowed."""

STATUSES = ("found", "unstable", "none")

Classifier = Callable[[np.ndarray, np.ndarray, int], np.ndarray]
"""``(P (n, parameters), Z0 (n, dim), round) -> (n,)`` codes STEADY / LEFT / UNDETERMINED."""


@dataclass(frozen=True)
class Critical:
    """The critical disturbance at one parameter vector.

    ``radius``: the critical size in the scaled norm (the middle of ``bracket``; 0 where
    steady sliding is linearly unstable, NaN where nothing left the basin);
    ``direction``: the disturbance's direction, a unit vector of the scaled norm in the
    states' units (the critical start is z_eq + radius * direction; for ``none`` the
    first direction searched); ``bracket``: (lo, hi), lo the largest radius seen to stay
    and hi the smallest seen to leave (inf for ``none``), over all directions searched;
    ``status``: ``found``, ``unstable`` or ``none``; ``converged``: whether the bracket
    met the tolerance (False: some starts near the boundary stayed ``undetermined`` in
    the time allowed: the bracket is what was decided; lengthen the runs to narrow it);
    ``starts``: how many initial states were run."""

    radius: float
    direction: np.ndarray = field(repr=False)
    bracket: tuple[float, float]
    status: str
    converged: bool = True
    starts: int = 0

    def to_dict(self, state_names: Sequence[str] | None = None) -> dict:
        """JSON-ready: NaN and inf as None (:func:`brakevib.results.jsonable`), the
        direction by state name when ``state_names`` are given."""
        from ..results import jsonable

        direction = [float(v) for v in self.direction]
        return jsonable({
            "radius": float(self.radius),
            "direction": dict(zip(state_names, direction)) if state_names is not None else direction,
            "bracket": [float(self.bracket[0]), float(self.bracket[1])],
            "status": self.status,
            "converged": bool(self.converged),
            "starts": int(self.starts),
        })  # fmt: skip


# -- directions ----------------------------------------------------------------------


def _unit(system, vector: np.ndarray, scale: np.ndarray, what: str) -> np.ndarray:
    v = np.asarray(vector, dtype=float)
    if v.shape != (system.dimension,):
        raise ParameterError(f"direction {what}: {v.size} components, system {system.name!r} has "
                             f"{system.dimension} states ({', '.join(system.state_names)})")  # fmt: skip
    size = math.sqrt(float(np.sum((v / scale) ** 2)))
    if not (math.isfinite(size) and size > 0):
        raise ParameterError(f"direction {what}: must be a finite nonzero vector")
    return v / size


def search_directions(system, p: np.ndarray, direction=None, *, directions: int = 16, plane: int = 8,
                      seed: int = 0) -> np.ndarray:  # fmt: skip
    """The directions a critical-disturbance search tries at ``p``, rows of unit vectors
    of the scaled norm in the states' units.

    ``direction``: a state's name (that state alone) or a vector (one per state): that
    one. None: ``directions`` uniform on the unit sphere of the scaled norm
    (``np.random.default_rng(seed)``) and ``plane`` in the least stable mode's plane
    (spanned by Re v and Im v; :func:`~brakevib.basins.sampling.mode_plane`'s orthonormal
    basis b1, b2 of it in the scaled coordinates), S (cos(th) b1 + sin(th) b2) at
    th = 2 pi k / ``plane`` (a real mode: +v and -v)."""
    p = np.asarray(p, dtype=float)
    scale = system.scale(p)
    n = system.dimension
    if direction is not None:
        if isinstance(direction, str):
            if direction not in system.state_names:
                raise ParameterError(f"direction {direction!r}: not a state of {system.name!r}; states: "
                                     f"{', '.join(system.state_names)}")  # fmt: skip
            vector = np.eye(n)[system.state_names.index(direction)]
            return _unit(system, vector, scale, repr(direction))[None, :]
        return _unit(system, direction, scale, "vector")[None, :]
    if directions < 0 or plane < 0 or directions + plane == 0:
        raise ParameterError(f"directions = {directions}, plane = {plane}: at least one direction is needed")
    rows = []
    if directions:
        g = np.random.default_rng(seed).standard_normal((directions, n))
        rows.extend(_unit(system, row * scale, scale, "sample") for row in g)
    if plane:
        from .sampling import mode_plane

        basis = mode_plane(system, p)  # orthonormal in the scaled coordinates w / S
        if basis.shape[0] == 1:  # a real mode has one line: +v and -v
            angles = np.pi * np.arange(min(plane, 2))
            basis = np.vstack([basis, np.zeros_like(basis)])
        else:
            angles = 2 * np.pi * np.arange(plane) / plane
        rows.extend(scale * (math.cos(th) * basis[0] + math.sin(th) * basis[1]) for th in angles)
    return np.array(rows)


# -- multisection --------------------------------------------------------------------


@dataclass
class _Ray:
    direction: np.ndarray
    lo: float = 0.0
    hi: float = math.inf
    misses: int = 0  # rounds in a row whose starts were all undetermined
    stalled: bool = False

    def update(self, radii: np.ndarray, codes: np.ndarray, patience: int) -> None:
        left = radii[codes == LEFT]
        if left.size:
            self.hi = min(self.hi, float(left.min()))
        stayed = radii[(codes == STEADY) & (radii < self.hi)]
        if stayed.size:
            self.lo = max(self.lo, float(stayed.max()))
        if np.all(codes == UNDETERMINED):
            self.misses += 1
            self.stalled = self.misses >= patience
        else:
            self.misses = 0


class _Search:
    """The multisection at one parameter vector (module docstring)."""

    def __init__(self, z_eq: np.ndarray, directions: np.ndarray, max_radius: float, points: int, rtol: float):
        self.z_eq = z_eq
        self.rays = [_Ray(d) for d in directions]
        self.max_radius, self.points, self.rtol = max_radius, points, rtol
        self.starts = 0

    def best(self) -> int:
        return min(range(len(self.rays)), key=lambda j: (self.rays[j].hi, -self.rays[j].lo))

    def plan(self) -> list[tuple[int, np.ndarray]]:
        """(ray, radii) to run this round; empty when the search is over."""
        m, rays = self.points, self.rays
        b = self.best()
        if math.isinf(rays[b].hi):  # nothing left yet: search every ray up to the largest radius
            k = np.arange(1, m + 1) / m
            return [(j, r.lo + (self.max_radius - r.lo) * k) for j, r in enumerate(rays)
                    if not r.stalled and r.lo < self.max_radius]  # fmt: skip
        best = rays[b]
        if best.stalled:
            return []
        plan = []
        if best.hi - best.lo > self.rtol * best.hi:
            radii = best.lo + (best.hi - best.lo) * np.arange(1, m + 1) / (m + 1)
            plan.append((b, radii))
            probe = float(radii[0])
        else:
            probe = best.lo
        plan += [(j, np.array([probe])) for j, r in enumerate(rays) if j != b and not r.stalled and r.lo < probe]
        return plan

    def update(self, plan, codes: np.ndarray) -> None:
        at = 0
        for j, radii in plan:
            ray = self.rays[j]
            # the best ray's own round decides it; a probe of another ray may miss once
            ray.update(radii, codes[at:at + radii.size], patience=1 if radii.size > 1 else 2)
            at += radii.size
        self.starts += at

    def result(self) -> Critical:
        b = self.best()
        best = self.rays[b]
        if math.isinf(best.hi):
            lo = min((r.lo for r in self.rays), default=self.max_radius)
            converged = all(r.lo >= self.max_radius for r in self.rays)
            return Critical(math.nan, self.rays[0].direction, (lo, math.inf), "none", converged, self.starts)
        lo = min([best.lo] + [r.lo for j, r in enumerate(self.rays) if j != b and r.stalled and r.lo < best.lo])
        converged = not best.stalled and lo == best.lo and best.hi - best.lo <= self.rtol * best.hi
        return Critical(0.5 * (lo + best.hi), best.direction, (lo, best.hi), "found", converged, self.starts)


def multisection(P: np.ndarray, starts: Sequence[np.ndarray], directions: Sequence[np.ndarray],
                 classify: Classifier, *, max_radius: float,
                 points: int = 8, rtol: float = 1e-4, max_rounds: int = 100) -> list[Critical]:  # fmt: skip
    """The critical radius at every row of ``P`` from its steady state ``starts[i]`` over
    the unit ``directions[i]`` (rows, state units), by the multisection of the module
    docstring: each round's starts of every row in one call ``classify(P_rows, Z0,
    round)`` -> codes :data:`STEADY` / :data:`LEFT` / :data:`UNDETERMINED`."""
    if not (math.isfinite(max_radius) and max_radius > 0):
        raise ParameterError(f"max_radius = {max_radius!r}: must be a positive size (scaled norm)")
    if not (0 < rtol < 1):
        raise ParameterError(f"rtol = {rtol!r}: must lie in (0, 1)")
    if points < 1:
        raise ParameterError(f"points = {points!r}: at least one radius a round is needed")
    P = np.atleast_2d(np.asarray(P, dtype=float))
    searches = [_Search(np.asarray(z, float), np.atleast_2d(d), max_radius, points, rtol)
                for z, d in zip(starts, directions)]  # fmt: skip
    for round_ in range(max_rounds):
        plans = [s.plan() for s in searches]
        rows, Z0 = [], []
        for i, (s, plan) in enumerate(zip(searches, plans)):
            for j, radii in plan:
                Z0.append(s.z_eq[None, :] + radii[:, None] * s.rays[j].direction[None, :])
                rows.extend([i] * radii.size)
        if not rows:
            break
        codes = np.asarray(classify(P[rows], np.concatenate(Z0), round_))
        at = 0
        for s, plan in zip(searches, plans):
            size = sum(radii.size for _, radii in plan)
            s.update(plan, codes[at:at + size])
            at += size
    return [s.result() for s in searches]


# -- on a system ---------------------------------------------------------------------


def leaving_a_cycle(samples: np.ndarray) -> bool:
    """Whether the maxima ``samples`` of a record move away from a cycle ever faster:
    consecutive differences of one sign, the last larger than the first. Near a
    hyperbolic cycle with multiplier m the maxima's offsets go as m^k, their differences
    as m^k (m - 1): they shrink onto an attracting cycle (m < 1) and grow off a
    repelling one (m > 1), where a start just beside the unstable cycle lingers so long
    that its maxima pass the periodic test."""
    d = np.diff(np.asarray(samples, dtype=float))
    return d.size >= 2 and (bool(np.all(d > 0)) or bool(np.all(d < 0))) and abs(d[-1]) > abs(d[0])


def identify_classifier(system, settings, *, runner=None, progress=None) -> Classifier:
    """A classifier for :func:`multisection` by :func:`brakevib.basins.run.identify`: a
    start whose kind is ``steady`` stayed, ``undetermined`` has no verdict, any other
    kind left, except a cycle whose maxima, over its last record, move away from it
    ever faster (:func:`leaving_a_cycle`): a start lingering at the unstable cycle, not
    on an attractor, hence undetermined (near the Hopf point it repels too slowly for
    ``identify``'s own stability pass to tell). Each round's passes reach ``runner``
    labelled ``critical{round}-{pass}``, so that stores of different rounds do not meet."""
    from . import attractors as A
    from .run import identify

    def classify(P: np.ndarray, Z0: np.ndarray, round_: int) -> np.ndarray:
        results = []

        def hook(spec, label):
            label = f"critical{round_}-{label}"
            result = spec.run() if runner is None else runner(spec, label)
            results.append(result)
            return result

        members = identify(system, P, Z0, settings, runner=hook, progress=progress)
        kinds = np.asarray(members.kind).copy()
        # each member's last record: the pass whose final state is its final state (bit for bit)
        last = {}
        for result in results:
            for row, z in enumerate(result.final_state):
                last[z.tobytes()] = (result, row)
        for i in np.flatnonzero(np.isin(kinds, A.CYCLES)):
            found = last.get(members.final_state[i].tobytes())
            if found is None:  # not a pass's final state: no record of it to read
                continue
            result, row = found
            count = min(int(result.sample_count[row]), result.samples.shape[1])
            if leaving_a_cycle(result.samples[row, :count]):
                kinds[i] = A.UNDETERMINED
        return np.where(kinds == A.STEADY, STEADY, np.where(kinds == A.UNDETERMINED, UNDETERMINED, LEFT))

    return classify


def default_max_radius(system) -> float:
    """The largest radius searched by default: ten times the system's default disturbance
    (:attr:`RunSettings.disturbance`, scaled norm)."""
    return 10.0 * float(system.settings.disturbance)


def linearly_unstable(system, p: np.ndarray) -> bool:
    """Whether steady sliding at ``p`` has an eigenvalue of positive real part."""
    from ..stability.modes import largest_real_part

    z_eq = system.steady_state(p)
    return largest_real_part(system.jac(0.0, z_eq, p))[0] > 0.0


def default_directions(system) -> int:
    """How many random directions a minimised search tries by default: 16, or none where
    the system's default disturbances lie in the least stable mode's plane
    (``RunSettings.disturbance_kind`` ``mode``: the brake's, where a disturbance of the
    normal states as large as the tangential ones would pull the pads off the disc)."""
    return 0 if getattr(system.settings, "disturbance_kind", "around") == "mode" else 16


def critical_disturbances(system, P: np.ndarray, settings, *, direction=None, directions: int | None = None,
                          plane: int = 8, seed: int = 0, max_radius: float | None = None, points: int = 8,
                          rtol: float = 1e-4, runner=None, progress=None,
                          classify: Classifier | None = None) -> list[Critical]:  # fmt: skip
    """The critical disturbance (module docstring) at every row of ``P`` (packed
    parameter vectors), all rows' starts of a round in one ensemble.

    ``direction``: a state name or a vector (that direction only); None: minimised over
    :func:`search_directions` (``directions`` random ones, default
    :func:`default_directions`; ``seed``; ``plane`` in the least stable mode's plane).
    ``max_radius``: the largest size searched, scaled norm (default
    :func:`default_max_radius`); ``points``: radii a round on the best ray; ``rtol``:
    the search ends when hi - lo <= rtol * hi. ``settings``: the
    :class:`~brakevib.basins.run.BasinSettings` of the runs (their ``max_duration`` is
    what decides starts near the boundary); ``runner``, ``progress``: as
    :func:`~brakevib.basins.run.identify` takes them (``progress`` runs from 0 to 1 once
    a round); ``classify``: another verdict (:data:`Classifier`) instead of
    ``identify``'s. A row where steady sliding is linearly unstable is ``unstable`` with
    radius 0 and runs nothing.

    Cost: each start runs ``duration`` to ``max_duration``; a round holds ``points`` +
    (directions - 1) starts per row, about log(1 / rtol) / log(points + 1) rounds (the
    brake at 10000 N, 30 km/h, 4 mode-plane directions, rtol 1e-2: 77 starts, 76 s of
    CPU)."""
    P = np.atleast_2d(np.asarray(P, dtype=float))
    max_radius = default_max_radius(system) if max_radius is None else float(max_radius)
    directions = default_directions(system) if directions is None else int(directions)
    classify = classify or identify_classifier(system, settings, runner=runner, progress=progress)
    out: list[Critical | None] = [None] * len(P)
    todo = []
    for i, p in enumerate(P):
        if linearly_unstable(system, p):
            from .sampling import mode_plane

            out[i] = Critical(0.0, system.scale(p) * mode_plane(system, p)[0], (0.0, 0.0), "unstable")
        else:
            todo.append(i)
    if todo:
        starts = [system.steady_state(P[i]) for i in todo]
        rays = [search_directions(system, P[i], direction, directions=directions, plane=plane, seed=seed)
                for i in todo]  # fmt: skip
        found = multisection(P[todo], starts, rays, classify, max_radius=max_radius, points=points, rtol=rtol)
        for i, c in zip(todo, found):
            out[i] = c
    return out


def critical_disturbance(system, p: np.ndarray, settings, **options) -> Critical:
    """The critical disturbance at one parameter vector ``p``
    (:func:`critical_disturbances` of one row; the same options)."""
    return critical_disturbances(system, np.asarray(p, dtype=float)[None, :], settings, **options)[0]
