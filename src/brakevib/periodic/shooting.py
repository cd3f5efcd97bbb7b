"""Periodic orbits by shooting: Newton on the return map to a Poincare section.

A cycle of period T through z0 is a fixed point of the flow, phi_T(z0) = z0. On the
section (the hyperplane n . (z - z_s) = 0 through a guess point z_s with normal
n = f(z_s)) the unknowns (z0, T) solve

    phi_T(z0) - z0 = 0,    n . (z0 - z_s) = 0,

which is the return map's fixed point with its return time (Keller's bordered form of
Newton's method on the Poincare map; Seydel, *Practical Bifurcation and Stability
Analysis*, 3rd ed., Springer 2010, Sec. 7.3; Parker & Chua, *Practical Numerical
Algorithms for Chaotic Systems*, Springer 1989, Ch. 5). Newton's matrix is

    [ M - I   f(phi_T(z0)) ]
    [ n^T     0            ]

with the monodromy M = d phi_T / d z0 from the tangent dynamics: the variational
equations dPhi/dt = J Phi integrated with the state (DOP853, see
:class:`SmoothFlow`) or, for stick-slip cycles, the event-driven integrator carrying
the tangent vectors across every stick and slip transition with its saltation matrix
(:class:`EventFlow`, :mod:`brakevib.integrate.saltation`). Converged or not, unstable
cycles are found as easily as stable ones: Newton does not care about attraction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping, Protocol

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import BrakevibError, DivergenceError, ParameterError
from ..integrate import DEFAULT_BOUND
from ..model.contacts import ContactSystem
from ..model.system import System
from . import floquet

SAMPLES = 800
"""Samples per period kept of a cycle, for its amplitudes and plots."""


EQUILIBRIUM_SWING = 1e-5
"""A 'cycle' whose states swing less than this fraction of the guess's is an equilibrium."""


class ConvergenceError(BrakevibError):
    """Newton's method found no periodic orbit from the guess."""


class _Crawl(Exception):
    pass


@dataclass(frozen=True)
class FlowResult:
    """One period's integration: the end state, the monodromy (or None), dz/dt at the
    end and at the start, and ``samples`` (times, states) over the period."""

    end: np.ndarray
    monodromy: np.ndarray | None
    field_end: np.ndarray
    field_start: np.ndarray
    times: np.ndarray
    states: np.ndarray
    transitions: int = 0


class Flow(Protocol):
    """What the shooting and continuation need of an integrator:

    1. ``system``: the :class:`~brakevib.model.system.System` (names, dimension);
    2. ``__call__(z0, T, p, tangent)`` -> :class:`FlowResult` (the monodromy when
       ``tangent``);
    3. ``field(z, p)``: dz/dt at ``z`` (for the section's normal);
    4. ``kind``: a name for the records.
    """

    system: System
    kind: str

    def __call__(self, z0: np.ndarray, T: float, p: np.ndarray, tangent: bool = True) -> FlowResult: ...

    def field(self, z: np.ndarray, p: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class SmoothFlow:
    """Flow of a smooth system with its variational equations by DOP853 (scipy, to
    ``rtol``/``atol``, at most ``max_evaluations`` right-hand sides per call). An
    adaptive step keeps phi_T smooth in T, which Newton needs (a fixed step would change
    the number of steps with the period)."""

    system: System
    rtol: float = 1e-11
    atol: float = 1e-13
    samples: int = SAMPLES
    bound: float = DEFAULT_BOUND
    max_evaluations: int = 400_000
    kind: str = "smooth-dop853"

    def field(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        return self.system.f(0.0, z, p)

    def __call__(self, z0: np.ndarray, T: float, p: np.ndarray, tangent: bool = True) -> FlowResult:
        if not (math.isfinite(T) and T > 0):
            raise DivergenceError(f"period {T!r} is not a positive time", time=0.0)
        z0 = np.array(z0, dtype=float)
        p = np.ascontiguousarray(p, dtype=float)
        return self._dop853(z0, T, p, tangent)

    def _kernels(self, p: np.ndarray):
        """The compiled right-hand side and Jacobian the integration calls, (t, z, p, out)."""
        return self.system.rhs, self.system.jacobian

    def _dop853(self, z0, T, p, tangent):
        n = self.system.dimension
        rhs, jac = self._kernels(p)
        dz = np.empty(n)
        J = np.zeros((n, n))

        calls = [0]

        def count():
            # a discontinuity (sgn friction at vr = 0 on a trial orbit) makes the step control crawl
            calls[0] += 1
            if calls[0] > self.max_evaluations:
                raise _Crawl

        def plain(t, y):
            count()
            rhs(t, np.ascontiguousarray(y), p, dz)
            return dz.copy()

        def extended(t, y):
            count()
            z = np.ascontiguousarray(y[:n])
            rhs(t, z, p, dz)
            jac(t, z, p, J)
            return np.concatenate([dz, (J @ y[n:].reshape(n, n)).ravel()])

        y0 = np.concatenate([z0, np.eye(n).ravel()]) if tangent else z0
        times = np.linspace(0.0, T, self.samples + 1)
        atol = np.full(y0.size, self.atol)
        try:
            sol = solve_ivp(extended if tangent else plain, (0.0, T), y0, method="DOP853", rtol=self.rtol, atol=atol,
                            t_eval=times)  # fmt: skip
        except _Crawl:
            raise DivergenceError(f"the orbit integration took over {self.max_evaluations} evaluations (a "
                                  "discontinuity on the orbit?)", time=0.0) from None  # fmt: skip
        if sol.status != 0 or not np.all(np.isfinite(sol.y[:, -1])) or np.max(np.abs(sol.y[:n])) > self.bound:
            raise DivergenceError(f"the orbit integration failed: {sol.message}", time=float(sol.t[-1]))
        end = sol.y[:n, -1].copy()
        M = sol.y[n:, -1].reshape(n, n).copy() if tangent else None
        return FlowResult(end, M, self.field(end, p), self.field(z0, p), sol.t, sol.y[:n].T.copy())


@dataclass(frozen=True)
class SlidingFlow(SmoothFlow):
    """Flow of a friction system with every contact held in the slip mode of its steady
    sliding direction (the contacts' mode kernels, :mod:`brakevib.model.contacts`): the
    law's sgn replaced by that direction, a smooth vector field equal to the sgn and the
    event-driven flow while every contact slides, continued analytically past vr = 0.
    Its cycles are the friction system's smooth cycles while their sliding margin is
    negative and *virtual* ones past grazing, so that along a branch the margin is a
    smooth test function whose zero is the grazing cycle, as in the continuation of
    Filippov systems by SlideCont (Dercole & Kuznetsov, ACM Trans. Math. Softw. 31, 2005).
    The sgn flow cannot be continued there: a trial orbit that reaches vr = 0 sticks, and
    its step control crawls on the jump."""

    kind: str = "sliding-dop853"

    def __post_init__(self):
        if self.system.contacts is None:
            raise ParameterError(f"system {self.system.name!r} has no friction contacts to hold sliding")

    def modes(self, p: np.ndarray) -> np.ndarray:
        """The slip mode of every contact: the sign of its sliding velocity at steady
        sliding (that of :func:`~brakevib.stability.problem.sliding_margin`)."""
        from ..stability.problem import _sliding_directions

        return _sliding_directions(self.system, np.ascontiguousarray(p, dtype=float)).astype(np.int64)

    def _kernels(self, p: np.ndarray):
        contacts = self.system.contacts
        rhs, jac, modes = contacts.rhs, contacts.jacobian, self.modes(p)
        return (lambda t, z, p, out: rhs(t, z, p, modes, out)), (lambda t, z, p, out: jac(t, z, p, modes, out))

    def field(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        from ..integrate.saltation import mode_field

        p = np.ascontiguousarray(p, dtype=float)
        return mode_field(self.system.contacts, 0.0, np.asarray(z, dtype=float), p, self.modes(p))


@dataclass(frozen=True)
class EventFlow:
    """Flow of a stick-slip system by the event-driven integrator
    (:func:`brakevib.stickslip.integrate_events`), tangent vectors carried across the
    transitions by saltation matrices. The cycle's start should lie in a slip phase."""

    contacts: ContactSystem
    rtol: float = 1e-11
    atol: float = 1e-13
    samples: int = SAMPLES
    bound: float = DEFAULT_BOUND
    kind: str = "event"

    @property
    def system(self) -> System:
        return self.contacts.system

    def _modes(self, z, p):
        from ..stickslip import initial_modes

        return initial_modes(self.contacts, 0.0, np.asarray(z, dtype=float), p)

    def field(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        from ..integrate.saltation import mode_field

        return mode_field(self.contacts, 0.0, np.asarray(z, dtype=float), p, self._modes(z, p))

    def __call__(self, z0: np.ndarray, T: float, p: np.ndarray, tangent: bool = True) -> FlowResult:
        from ..stickslip import integrate_events
        from ..integrate.saltation import mode_field

        if not (math.isfinite(T) and T > 0):
            raise DivergenceError(f"period {T!r} is not a positive time", time=0.0)
        n = self.system.dimension
        p = np.ascontiguousarray(p, dtype=float)
        run = integrate_events(self.contacts, p, z0, T, sample_interval=T / self.samples, rtol=self.rtol,
                               atol=self.atol, tangent=np.eye(n) if tangent else None, bound=self.bound)  # fmt: skip
        end = run.final_state
        return FlowResult(end, run.tangent, mode_field(self.contacts, T, end, p, run.final_modes),
                          mode_field(self.contacts, 0.0, np.asarray(z0, float), p, run.modes[0]), run.times,
                          run.states, len(run.transitions))  # fmt: skip


def _hermite_extreme(t0: float, t1: float, y0: float, y1: float, d0: float, d1: float, sign: float) -> float | None:
    """The extreme (``sign`` +1: maximum, -1: minimum) of the cubic Hermite interpolant
    through (t0, y0, y0') and (t1, y1, y1') inside [t0, t1], or None when it has none."""
    h = t1 - t0
    if not h > 0:
        return None
    # y(s) = h00 y0 + h10 h d0 + h01 y1 + h11 h d1 on s in [0, 1]; dy/ds = a s^2 + b s + c
    a = 6.0 * (y0 - y1) + 3.0 * h * (d0 + d1)
    b = 6.0 * (y1 - y0) - 2.0 * h * (2.0 * d0 + d1)
    c = h * d0
    roots = [-c / b] if a == 0 and b != 0 else [] if a == 0 else [
        r.real for r in np.roots([a, b, c]) if abs(r.imag) < 1e-12]  # fmt: skip
    best = None
    for s in roots:
        if 0.0 <= s <= 1.0:
            y = (2 * s**3 - 3 * s**2 + 1) * y0 + (s**3 - 2 * s**2 + s) * h * d0 + (-2 * s**3 + 3 * s**2) * y1 \
                + (s**3 - s**2) * h * d1
            if best is None or sign * y > sign * best:
                best = y
    return best


def extremes(times: np.ndarray, states: np.ndarray, field: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) of every state over one period sampled at ``times`` (the last sample
    repeats the first), each refined by the cubic Hermite interpolant (values and
    ``field(z)`` = dz/dt) on the two sample intervals beside the extreme sample, wrapping
    around the period: error O(h^4) in the sample spacing h instead of O(h^2)."""
    z = states[:-1]
    m, n = z.shape
    fields: dict[int, np.ndarray] = {}

    def f(i):
        i %= m
        if i not in fields:
            fields[i] = np.asarray(field(z[i]), dtype=float)
        return fields[i]

    lo, hi = np.empty(n), np.empty(n)
    for k in range(n):
        lo[k] = refined_extreme(times, z[:, k], lambda i: f(i)[k], -1.0)
        hi[k] = refined_extreme(times, z[:, k], lambda i: f(i)[k], 1.0)
    return lo, hi


def refined_extreme(times: np.ndarray, values: np.ndarray, rate: Callable[[int], float], sign: float) -> float:
    """The maximum (``sign`` +1) or minimum (-1) over one period of a signal sampled at
    ``times`` (one more than ``values``: the last time closes the period), refined by the
    cubic Hermite interpolant (values and ``rate(i)``, the time derivative at sample i)
    on the two sample intervals beside the extreme sample, wrapping around the period."""
    t, m = times[:-1], values.shape[0]
    period = times[-1] - times[0]
    j = int(np.argmax(sign * values))
    best = values[j]
    if m > 3:
        for a in (j - 1, j):
            b = a + 1
            ta = t[a % m] - (period if a < 0 else 0.0)
            tb = t[b % m] + (period if b >= m else 0.0)
            y = _hermite_extreme(ta, tb, values[a % m], values[b % m], rate(a % m), rate(b % m), sign)
            if y is not None and sign * y > sign * best:
                best = y
    return best


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit: the point ``state`` on the section, the ``period``, the
    ``monodromy`` and its Floquet ``multipliers`` (largest modulus first), the stability
    verdict, per-state ``minimum``/``maximum`` over the cycle, one period of
    ``times``/``states``, and how Newton got there (``iterations``, ``residual``)."""

    system: System
    p: np.ndarray
    state: np.ndarray
    period: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    stable: bool
    minimum: np.ndarray
    maximum: np.ndarray
    times: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    iterations: int = 0
    residual: float = 0.0
    flow: str = ""
    transitions: int = 0

    @property
    def amplitudes(self) -> np.ndarray:
        """Half peak-to-peak of every state."""
        return 0.5 * (self.maximum - self.minimum)

    def amplitude(self, name: str) -> float:
        return float(self.amplitudes[self.system.state_names.index(name)])

    @property
    def trivial_multiplier(self) -> complex:
        return complex(floquet.split_trivial(self.multipliers)[0])

    def to_dict(self, coordinate: str | None = None) -> dict:
        coordinate = coordinate or self.system.state_names[0]
        return {
            "system": self.system.name,
            "period_s": float(self.period),
            "time_unit": self.system.time_unit,
            "amplitude": self.amplitude(coordinate),
            "coordinate": coordinate,
            "multipliers": floquet.as_pairs(self.multipliers),
            "stable": bool(self.stable),
            "trivial_multiplier_error": float(abs(self.trivial_multiplier - 1.0)),
            "state": dict(zip(self.system.state_names, map(float, self.state))),
            "amplitudes": dict(zip(self.system.state_names, map(float, self.amplitudes))),
            "iterations": int(self.iterations),
            "residual": float(self.residual),
            "flow": self.flow,
            "transitions_per_period": int(self.transitions),
        }


def state_scale(states: np.ndarray, floor: float = 1e-3) -> np.ndarray:
    """Typical size of each state along ``states`` (half its swing), floored at ``floor``
    times the largest swing of its block (displacements, velocities: the two halves of a
    mechanical state) so that states that barely move do not dominate the norm."""
    swing = 0.5 * (states.max(axis=0) - states.min(axis=0))
    n = swing.size
    blocks = [slice(0, n // 2), slice(n // 2, n)] if n % 2 == 0 and n > 2 else [slice(0, n)]
    out = swing.copy()
    for block in blocks:
        top = float(np.max(swing[block])) if swing[block].size else 0.0
        out[block] = np.maximum(swing[block], floor * top if top > 0 else 1.0)
    return np.where(out > 0, out, 1.0)


def orbit_from(flow: Flow, p: np.ndarray, z0: np.ndarray, T: float, result: FlowResult | None = None,
               iterations: int = 0, residual: float = 0.0, tolerance: float = 1e-6) -> PeriodicOrbit:  # fmt: skip
    """The :class:`PeriodicOrbit` through ``z0`` with period ``T`` (``result``: its
    integration with the monodromy, else integrated here)."""
    result = result if result is not None and result.monodromy is not None else flow(z0, T, p, True)
    mult = floquet.multipliers(result.monodromy)
    lo, hi = extremes(result.times, result.states, lambda z: flow.field(z, p))
    return PeriodicOrbit(flow.system, np.array(p, float), np.array(z0, float), float(T), result.monodromy, mult,
                         floquet.is_stable(mult, tolerance), lo, hi, result.times, result.states, iterations,
                         residual, flow.kind, result.transitions)  # fmt: skip


def shoot(
    flow: Flow,
    p: np.ndarray,
    guess: np.ndarray,
    period: float,
    *,
    scale: np.ndarray | None = None,
    tol: float = 1e-10,
    max_iterations: int = 30,
    stability_tolerance: float = 1e-6,
) -> PeriodicOrbit:
    """The periodic orbit near the ``guess`` state with about ``period``: Newton's method
    on the bordered shooting equations of the module doc, the section through the guess
    normal to the flow there. Converged when the scaled residual |(phi_T(z0) - z0) /
    scale|_inf and the scaled Newton step fall below ``tol`` (``scale``: typical sizes of
    the states, default their sizes at the guess, see :func:`state_scale`). Raises
    :class:`ConvergenceError` when Newton does not converge."""
    p = np.ascontiguousarray(p, dtype=float)
    z = np.array(guess, dtype=float)
    n = flow.system.dimension
    if z.shape != (n,):
        raise ParameterError(f"guess has shape {z.shape}, system {flow.system.name!r} needs ({n},)")
    if not (math.isfinite(period) and period > 0):
        raise ParameterError(f"period guess {period!r}: must be a positive time")
    T = float(period)
    normal = flow.field(z, p)
    if not np.any(normal):
        raise ParameterError("the guess is an equilibrium (dz/dt = 0): no section through it")
    rescale = scale is None
    if scale is None:
        scale = state_scale(flow(z, T, p, False).states)
    scale = np.asarray(scale, dtype=float)
    normal_s = normal * scale  # the section's normal in the scaled variables
    normal_s /= np.linalg.norm(normal_s)
    anchor = z.copy()

    def residual_of(res, z):
        return np.max(np.abs((res.end - z) / scale))

    res = flow(z, T, p, True)
    r = residual_of(res, z)
    for iteration in range(1, max_iterations + 1):
        A = np.zeros((n + 1, n + 1))
        A[:n, :n] = (res.monodromy - np.eye(n)) * scale[None, :] / scale[:, None]
        A[:n, n] = res.field_end * T / scale
        A[n, :n] = normal_s
        b = -np.concatenate([(res.end - z) / scale, [normal_s @ ((z - anchor) / scale)]])
        try:
            step = np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(A, b, rcond=None)[0]
        if not np.all(np.isfinite(step)):
            raise ConvergenceError("Newton's matrix of the shooting problem is singular")
        for _ in range(8):  # damped: accept a step that does not make things much worse
            z_new = z + step[:n] * scale
            T_new = T * (1.0 + step[n])
            try:
                if not 0.1 * period < T_new < 10.0 * period:  # a period far off the guess is no cycle of it
                    raise DivergenceError("period far off the guess", time=0.0)
                trial = flow(z_new, T_new, p, True)
                r_new = residual_of(trial, z_new)
            except DivergenceError:
                r_new = math.inf
            if r_new <= max(2.0 * r, 10 * tol):
                break
            step *= 0.5
        else:
            raise ConvergenceError(f"shooting did not converge: residual {r:.3g} after {iteration} iterations")
        z, T, res, r = z_new, T_new, trial, r_new
        if rescale:  # measure the residual against the orbit found, not the guess
            new_scale = state_scale(res.states)
            r *= np.max(np.abs(res.end - z) / new_scale) / max(np.max(np.abs(res.end - z) / scale), 1e-300)
            scale = new_scale
            normal_s = normal * scale / np.linalg.norm(normal * scale)
        if np.max(np.ptp(res.states, axis=0) / (2 * scale)) < EQUILIBRIUM_SWING:
            raise ConvergenceError("shooting slid onto steady sliding (an equilibrium, any period fits): no cycle "
                                   "near the guess; try a guess nearer the cycle (larger amplitude)")  # fmt: skip
        if r < tol and np.max(np.abs(step)) < math.sqrt(tol):
            return orbit_from(flow, p, z, T, res, iteration, r, stability_tolerance)
    raise ConvergenceError(f"shooting did not converge in {max_iterations} iterations (residual {r:.3g})")


def guess_from_simulation(flow: Flow, p: np.ndarray, z0: np.ndarray, transient: float, longest: float,
                          *, closeness: float = 0.05) -> tuple[np.ndarray, float]:  # fmt: skip
    """A guess (state, period) for :func:`shoot`: run ``transient`` from ``z0``, then look
    over ``longest`` (several periods) for the first return to the section through the
    end state, normal to the flow there, that comes within ``closeness`` times the
    orbit's size of where it started."""
    p = np.ascontiguousarray(p, dtype=float)
    z = np.asarray(z0, dtype=float)
    if transient > 0:
        z = flow(z, transient, p, False).end
    window = flow(z, longest, p, False)
    normal = flow.field(z, p)
    scale = state_scale(window.states)
    g = ((window.states - z) / scale) @ (normal * scale)
    best = None
    for i in range(2, g.size):
        if g[i - 1] < 0 <= g[i]:
            frac = g[i - 1] / (g[i - 1] - g[i])
            when = window.times[i - 1] + frac * (window.times[i] - window.times[i - 1])
            crossing = window.states[i - 1] + frac * (window.states[i] - window.states[i - 1])
            distance = float(np.max(np.abs((crossing - z) / scale)))
            if distance < closeness:
                return z, float(when)
            if best is None or distance < best[0]:
                best = (distance, float(when))
    if best is None:
        raise ConvergenceError(f"no return to the section within {longest:g}: no periodic motion to start from")
    return z, best[1]


def least_stable_pair(problem, values: Mapping[str, float] | None = None):
    """The linearisation at steady sliding and its least stable complex eigenvalue pair:
    (eigenvalue with Im > 0, its eigenvector, steady state, Jacobian, parameter vector).
    Raises :class:`ParameterError` when the Jacobian has no complex pair."""
    J, z_eq, p = problem.linearise(values)
    lam, vectors = np.linalg.eig(J)
    candidates = [k for k in range(lam.size) if lam[k].imag > 0]
    if not candidates:
        raise ParameterError(f"steady sliding of {problem.system.name!r} has no oscillating mode "
                             "(no complex eigenvalue pair)")  # fmt: skip
    k = max(candidates, key=lambda i: lam[i].real)
    return complex(lam[k]), vectors[:, k], z_eq, J, p


def guess_from_mode(problem, values: Mapping[str, float] | None = None, *, amplitude: float,
                    coordinate: str | None = None) -> tuple[np.ndarray, float]:  # fmt: skip
    """A guess (state, period) for :func:`shoot` from the least stable mode of steady
    sliding (the Hopf mode near an onset): z_eq + amplitude Re(v) with v scaled so that its
    ``coordinate`` component (default: the largest) is real and one, period 2 pi / omega."""
    lam, v, z_eq, _, _ = least_stable_pair(problem, values)
    names = problem.system.state_names
    if coordinate is not None and coordinate not in names:
        raise ParameterError(f"unknown coordinate {coordinate!r} of {problem.system.name!r}; states: {', '.join(names)}")
    r = names.index(coordinate) if coordinate else int(np.argmax(np.abs(v)))
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise ParameterError(f"amplitude {amplitude!r}: must be a positive number")
    return z_eq + amplitude * np.real(v / v[r]), 2 * math.pi / lam.imag


HOPF_EFOLDS = 5.0
"""Near a Hopf point: steady sliding's least stable pair grows or decays by fewer than
this many e-folds over the transient of a simulation guess, so the simulation cannot
settle on a cycle whose attraction rate (2 Re lambda near the onset) is as slow."""


@dataclass(frozen=True)
class HopfEstimate:
    """Steady sliding's least stable pair lambda = ``growth`` + i 2 pi ``frequency_hz``
    and the radial Hopf normal form r' = r (``growth`` + ``coefficient`` r^2) fitted to
    one probing run: ``amplitude`` sqrt(-growth / coefficient) of the small cycle it
    predicts in ``coordinate`` (None where it predicts none: growth and coefficient of
    one sign, or the probe failed)."""

    growth: float
    frequency_hz: float
    coefficient: float | None
    amplitude: float | None
    coordinate: str


def hopf_estimate(flow: Flow, problem, values: Mapping[str, float] | None = None, *, probe: float,
                  coordinate: str | None = None, periods: int = 20) -> HopfEstimate:  # fmt: skip
    """The :class:`HopfEstimate` of steady sliding: lambda and its right and left
    eigenvectors v, u (v scaled to one in ``coordinate``, default its largest component),
    then a run from z_eq + ``probe`` Re v over ``periods`` mode periods (at most the time
    Re lambda alone takes to change it twofold), whose mode amplitude
    r(t) = |2 u^T (z(t) - z_eq) / u^T v| follows d ln r / dt = Re lambda + coefficient r^2
    (the radial Hopf normal form, coefficient the first Lyapunov coefficient; Kuznetsov,
    *Elements of Applied Bifurcation Theory*, 3rd ed., Springer 2004, Sec. 3.5): the
    coefficient is the least-squares slope of ln r - Re lambda t against the integral of
    r^2, over the run."""
    lam, v, z_eq, J, p = least_stable_pair(problem, values)
    names = problem.system.state_names
    r = names.index(coordinate) if coordinate else int(np.argmax(np.abs(v)))
    v = v / v[r]
    left, vectors = np.linalg.eig(J.T)
    u = vectors[:, int(np.argmin(np.abs(left - lam)))]
    growth, frequency = float(lam.real), float(lam.imag) / (2 * math.pi)
    none = HopfEstimate(growth, frequency, None, None, names[r])
    duration = min(periods / frequency, math.log(2.0) / abs(growth) if growth else math.inf)
    sampled = replace(flow, samples=32 * periods) if hasattr(flow, "samples") else flow
    try:
        run = sampled(z_eq + probe * np.real(v), duration, p, False)
    except BrakevibError:  # the probe diverged or crawled (a stick on the way): no estimate
        return none
    radius = np.abs(2.0 * ((run.states - z_eq) @ u) / (u @ v))
    if not np.all(radius > 0):
        return none
    squared = np.concatenate([[0.0], np.cumsum(0.5 * (radius[1:] ** 2 + radius[:-1] ** 2) * np.diff(run.times))])
    coefficient = float(np.polyfit(squared, np.log(radius) - growth * run.times, 1)[0])
    if coefficient == 0 or growth / coefficient >= 0:
        return HopfEstimate(growth, frequency, coefficient, None, names[r])
    return HopfEstimate(growth, frequency, coefficient, math.sqrt(-growth / coefficient), names[r])


NEAR_HOPF_ITERATIONS = 10
"""Newton iterations allowed a simulation guess near a Hopf point (30 elsewhere): there it
starts on the slow spiral, not on the cycle, and rarely converges; fail soon instead."""


class CycleNotFound(ConvergenceError):
    """No guess led Newton to a cycle; ``suggestion`` holds settings to try next
    (``guess``, ``amplitude`` in the coordinate's unit, ``transient`` in s, or
    ``friction_model`` "event" for a stick-slip cycle)."""

    def __init__(self, message: str, suggestion: Mapping[str, object]):
        super().__init__(message)
        self.suggestion = dict(suggestion)


def _small_cycle(problem, estimate: HopfEstimate, p: np.ndarray) -> bool:
    """Whether the normal form predicts a small smooth cycle: an amplitude, and the mode's
    ellipse of that size about steady sliding does not stick (past grazing the cycle is a
    stick-slip one, which a simulation finds)."""
    if estimate.amplitude is None:
        return False
    lam, v, z_eq, _, _ = least_stable_pair(problem)
    r = problem.system.state_names.index(estimate.coordinate)
    phase = np.exp(1j * np.linspace(0.0, 2 * math.pi, 64))
    ellipse = z_eq + estimate.amplitude * np.real(np.outer(phase, v / v[r]))
    return not problem.sticking(ellipse, p)


def find_cycle(flow: Flow, problem, start: np.ndarray, *, guess: str | None = None, amplitude: float | None = None,
               probe: float, transient: float, window: float, coordinate: str | None = None, tol: float = 1e-9,
               notify: Callable[[str], None] | None = None) -> tuple[PeriodicOrbit, str]:  # fmt: skip
    """The periodic orbit of ``problem`` (base parameters) by :func:`shoot`, and the guess
    it came from (``"simulation"`` or ``"mode"``).

    ``guess="simulation"``: run ``transient`` [s] from ``start`` (by the compiled RK4 for
    a smooth flow), then the first return within ``window`` (:func:`guess_from_simulation`).
    ``guess="mode"``: the least stable mode of steady sliding (:func:`guess_from_mode`) of
    ``amplitude`` in ``coordinate``, default the normal form's (:func:`hopf_estimate`,
    probed at ``probe``) or ``probe``. ``guess=None``: the mode guess near a Hopf point
    (|Re lambda| ``transient`` < :data:`HOPF_EFOLDS`: the simulation cannot settle) when
    the normal form predicts a small smooth cycle there (``notify`` is told so), the
    simulation guess otherwise or when that fails; near a Hopf point the simulation's
    Newton gets :data:`NEAR_HOPF_ITERATIONS`. Raises :class:`CycleNotFound` with what to
    try next."""
    if guess not in (None, "simulation", "mode"):
        raise ParameterError(f"guess {guess!r}: known simulation, mode")
    p = problem.vector()
    try:
        growth = least_stable_pair(problem)[0].real
    except ParameterError:  # no oscillating mode: only a simulation can give a guess
        if guess == "mode":
            raise
        growth = math.inf
    near = abs(growth) * transient < HOPF_EFOLDS
    estimate = predicted = None
    if (guess is None and near) or (guess == "mode" and amplitude is None):
        estimate = hopf_estimate(flow, problem, probe=probe, coordinate=coordinate)
        predicted = estimate.amplitude if _small_cycle(problem, estimate, p) else None
    names = problem.system.state_names
    shown = estimate.coordinate if estimate else coordinate or names[0]
    unit = problem.system.state_units[names.index(shown)]
    unit = f" {unit}" if unit else ""
    system = problem.system
    rate, frequency = (f" {u}" if u else "" for u in (system.rate_unit, system.frequency_unit))
    duration = f"{transient:g}{' ' + system.time_unit if system.time_unit else ''}"

    def from_mode(size: float) -> PeriodicOrbit:
        z, T = guess_from_mode(problem, amplitude=size, coordinate=coordinate)
        return shoot(flow, p, z, T, tol=tol)

    def from_simulation(iterations: int) -> PeriodicOrbit:
        z0, first = np.asarray(start, dtype=float), transient
        if first > 0 and not isinstance(flow, EventFlow):  # the transient by the compiled fixed-step RK4
            from ..integrate import integrate

            step = problem.step(p, problem.equilibrium(p))
            z0, first = integrate(problem.system, p, z0, first, dt=step).states[-1], 0.0
        z, T = guess_from_simulation(flow, p, z0, first, window)
        return shoot(flow, p, z, T, tol=tol, max_iterations=iterations)

    if guess == "mode":
        size = amplitude or predicted or probe
        try:
            return from_mode(size), "mode"
        except (ConvergenceError, DivergenceError) as exc:
            raise CycleNotFound(f"{exc} from the mode guess of amplitude {size:.3g}{unit}",
                                {"guess": "mode", "amplitude": 2 * size}) from None  # fmt: skip
    failures = []
    tried_mode = guess is None and near and predicted is not None
    if tried_mode:
        if notify is not None:
            notify(f"near a Hopf point (steady sliding's least stable pair: Re lambda = {estimate.growth:.3g}{rate}, "
                   f"{estimate.frequency_hz:.6g}{frequency}), a simulation cannot settle in {duration}: shooting from "
                   f"the Hopf mode at the normal form's amplitude {predicted:.3g}{unit} of {shown} "
                   "(--guess mode)")  # fmt: skip
        try:
            return from_mode(predicted), "mode"
        except (ConvergenceError, DivergenceError) as exc:
            failures.append(f"from the mode guess ({exc})")
    try:
        return from_simulation(NEAR_HOPF_ITERATIONS if near else 30), "simulation"
    except (ConvergenceError, DivergenceError) as exc:
        failures.append(f"from the simulation guess ({exc})")
    if near and estimate is None:
        estimate = hopf_estimate(flow, problem, probe=probe, coordinate=coordinate)
        predicted = estimate.amplitude if _small_cycle(problem, estimate, p) else None
    sticks = estimate is not None and estimate.amplitude is not None and predicted is None
    if sticks and not isinstance(flow, EventFlow):
        suggestion = {"friction_model": "event"}
        why = (f"near a Hopf point (Re lambda = {growth:.3g}{rate}) the normal form's cycle (amplitude "
               f"{estimate.amplitude:.3g}{unit} of {shown}) would stick: the cycle is a stick-slip one")  # fmt: skip
    elif near:  # Newton reaches a cycle near a Hopf point from a larger guess more surely than from a smaller
        size = 2 * predicted if tried_mode else predicted or 2 * probe
        suggestion = {"guess": "mode", "amplitude": size}
        why = (f"near a Hopf point (Re lambda = {growth:.3g}{rate}"
               + (f", normal-form amplitude {predicted:.3g}{unit}" if predicted else ", no small cycle predicted")
               + ")")  # fmt: skip
    else:
        suggestion = {"transient": 4 * transient, "guess": "mode", "amplitude": 2 * (predicted or probe)}
        why = "the simulation may not have settled on the cycle"
    raise CycleNotFound(f"no periodic orbit found {'; '.join(failures)}; {why}", suggestion)
