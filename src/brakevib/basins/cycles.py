"""The unstable cycle that bounds steady sliding's basin where the onset is subcritical.

Between the fold of cycles and a subcritical Hopf point steady sliding is stable, and
the unstable (sliding) cycle born at the Hopf point surrounds it: on the least stable
mode's plane the cycle is the edge of steady sliding's basin, what a 2-D basin image is
checked against and what its figure overlays. It is found by the library path of
``brakevib periodic-orbit --guess mode --amplitude A``
(:func:`brakevib.periodic.shooting.find_cycle`): shooting, which converges onto an
unstable cycle as readily as onto a stable one, from the least stable mode's ellipse
about steady sliding at amplitude A. A simulation cannot find the cycle (it repels), and
far from the Hopf point the normal form's amplitude
(:func:`~brakevib.periodic.shooting.hopf_estimate`) no longer predicts it, so A comes
from a scan: starts z_eq + a Re v on a ladder of sizes a, each run one mode period, whose
mode amplitude shrinks inside the cycle and grows outside it; A is where it first
changes from shrinking to growing (then the normal form's amplitude and the ladder's
sizes, should Newton fail from there). The ladder: fractions of the largest ellipse on
which every contact still slides (a sliding cycle lies inside it), or, without contacts,
multiples of the system's probe amplitude.

With friction contacts the cycle is shot on the flow with every contact held sliding
(:class:`~brakevib.periodic.SlidingFlow`, the one ``continuation`` follows smooth cycles
on): along a cycle that never sticks it is the event-driven flow ``periodic-orbit``
shoots on, and from a guess near the stick-slip cycle Newton cannot slide onto that one
(on the event-driven flow it does, near grazing).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import BrakevibError, ParameterError

FRACTIONS = (0.05, 0.1, 0.2, 0.35, 0.5, 0.65, 0.8, 0.9, 0.95, 0.98, 0.995, 1.02, 1.05, 1.1, 1.2)
"""The scan's sizes with friction contacts, as fractions of the largest mode ellipse that
still slides (a little past it too: the cycle is no ellipse, and near grazing it crosses
the mode's line beyond that ellipse)."""
LADDER = tuple(2.0 ** (k / 2) for k in range(-6, 15))
"""The scan's sizes without contacts, as multiples of the system's probe amplitude
(:attr:`RunSettings.amplitude`)."""


def cycle_flow(system):
    """The flow an unstable sliding cycle is shot on: every contact held sliding
    (:class:`~brakevib.periodic.SlidingFlow`) for a system with friction contacts, else the
    smooth one (:class:`~brakevib.periodic.SmoothFlow`)."""
    from ..periodic import SlidingFlow, SmoothFlow

    return SlidingFlow(system) if system.contacts is not None else SmoothFlow(system)


def _mode(problem, coordinate: str):
    """(lambda, v scaled to one in ``coordinate``, left eigenvector u, z_eq, p)."""
    from ..periodic.shooting import least_stable_pair

    lam, v, z_eq, J, p = least_stable_pair(problem)
    v = v / v[problem.system.state_names.index(coordinate)]
    left, vectors = np.linalg.eig(J.T)
    return lam, v, vectors[:, int(np.argmin(np.abs(left - lam)))], z_eq, p


def sliding_amplitude(problem, coordinate: str, *, largest: float) -> float:
    """The amplitude in ``coordinate`` of the largest ellipse of the least stable mode about
    steady sliding on which every contact still slides (``largest`` where that one does,
    or where the system has no contacts), by bisection."""
    _, v, _, z_eq, p = _mode(problem, coordinate)
    ring = np.real(np.outer(np.exp(1j * np.linspace(0.0, 2 * math.pi, 256, endpoint=False)), v))

    def sticks(a):
        return bool(problem.sticking(z_eq + a * ring, p))

    if problem.system.contacts is None or not sticks(largest):
        return largest
    lo, hi = 0.0, largest
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if sticks(mid) else (mid, hi)
    return lo


def basin_edge_on_mode(problem, flow, coordinate: str, sizes) -> float | None:
    """The size in ``coordinate`` where starts z_eq + a Re v (``sizes`` ascending) first
    change from shrinking to growing over one mode period (mode amplitude
    |2 u^T (z - z_eq) / u^T v|, as :func:`~brakevib.periodic.shooting.hopf_estimate`),
    interpolated in log a; None where none does."""
    lam, v, u, z_eq, p = _mode(problem, coordinate)
    period = 2 * math.pi / lam.imag
    norm = 2.0 / (u @ v)

    def growth(a):
        try:
            end = flow(z_eq + a * np.real(v), period, p, False).end
        except BrakevibError:  # diverged or crawled: grows
            return math.inf
        return math.log(abs(norm * (u @ (end - z_eq))) / a)

    previous = None
    for a in sizes:
        g = growth(a)
        if previous is not None and previous[1] < 0 < g:
            (a0, g0), (a1, g1) = previous, (a, g)
            if not math.isfinite(g1):
                return math.sqrt(a0 * a1)
            return math.exp(math.log(a0) + (math.log(a1) - math.log(a0)) * g0 / (g0 - g1))
        previous = (a, g)
    return None


def unstable_cycle(problem, *, flow=None, coordinate: str | None = None):
    """The unstable sliding cycle about stable steady sliding of ``problem`` (a
    :class:`~brakevib.stability.StabilityProblem` at its base values), a
    :class:`~brakevib.periodic.PeriodicOrbit` (``states``: one period; unstable, without
    stick-slip transitions, every contact sliding all round), by the guesses of the
    module docstring in order, the first that converges to such a cycle. ``flow``:
    default :func:`cycle_flow`; ``coordinate``: the one the guesses' amplitudes are in
    (default the system's sampled coordinate). Raises :class:`ParameterError` where
    steady sliding is unstable (no cycle bounds its basin) or no guess leads to an
    unstable sliding cycle."""
    from ..periodic.shooting import ConvergenceError, _small_cycle, find_cycle, hopf_estimate
    from ..errors import DivergenceError

    system = problem.system
    coordinate = coordinate or system.settings.coordinate
    if coordinate not in system.state_names:
        raise ParameterError(f"unknown coordinate {coordinate!r} of {system.name!r}; states: "
                             f"{', '.join(system.state_names)}")  # fmt: skip
    flow = flow or cycle_flow(system)
    lam = _mode(problem, coordinate)[0]
    if lam.real >= 0:
        raise ParameterError(f"steady sliding of {system.name!r} is unstable (Re lambda = {lam.real:.3g}): no "
                             "unstable cycle bounds its basin")  # fmt: skip
    probe = system.settings.amplitude
    if system.contacts is not None:
        top = sliding_amplitude(problem, coordinate, largest=probe * LADDER[-1])
        sizes = [f * top for f in FRACTIONS]
    else:
        sizes = [f * probe for f in LADDER]
    p = problem.vector()

    def guesses():  # each computed only where the ones before it failed
        yield basin_edge_on_mode(problem, flow, coordinate, sizes)
        estimate = hopf_estimate(flow, problem, probe=probe, coordinate=coordinate)
        if _small_cycle(problem, estimate, p):
            yield estimate.amplitude
        yield from sizes

    tried = []
    for amplitude in (a for a in guesses() if a is not None):
        try:
            orbit, _ = find_cycle(flow, problem, np.asarray(system.settings.initial, float), guess="mode",
                                  amplitude=amplitude, probe=probe, transient=0.0, window=system.settings.window,
                                  coordinate=coordinate)  # fmt: skip
        except (ConvergenceError, DivergenceError):
            tried.append(f"{amplitude:.3g}")
            continue
        slides = system.contacts is None or not problem.sticking(orbit.states, p)
        if not orbit.stable and orbit.transitions == 0 and slides:
            return orbit
        tried.append(f"{amplitude:.3g} (a {'stable' if orbit.stable else 'sticking'} cycle)")
    raise ParameterError(f"no unstable sliding cycle of {system.name!r} from the mode guesses of amplitude "
                         f"{', '.join(tried)} in {coordinate}")  # fmt: skip
