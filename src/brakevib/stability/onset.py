"""Where steady sliding loses stability along one parameter, and how.

:func:`critical_value` scans the largest real part of the eigenvalues along a parameter
range and refines each sign change by Brent's method: at the root a complex pair crosses
the imaginary axis (a Hopf point; a real eigenvalue crossing would be a divergence).
:func:`onset_nature` decides by nonlinear simulations whether the loss is
*supercritical* (small self-excited vibration grows out of the Hopf point, and steady
sliding just before it attracts every start tried) or *subcritical* (a large, typically
stick-slip, cycle coexists with stable steady sliding before the onset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np
from scipy.optimize import brentq

from ..errors import DivergenceError, ParameterError
from ..integrate import integrate
from ..model.contacts import integration_of
from .problem import StabilityProblem


@dataclass(frozen=True)
class Crossing:
    """One zero of the largest real part along a parameter."""

    value: float
    frequency_hz: float
    kind: str  # "hopf" (complex pair) or "divergence" (real eigenvalue)
    unstable_side: str  # "above" or "below": where the largest real part is positive


@dataclass(frozen=True)
class Onset:
    """The loss of stability of steady sliding along ``parameter`` (user units)."""

    parameter: str
    unit: str
    critical_value: float | None
    frequency_hz: float | None
    kind: str | None
    unstable_side: str | None
    range: tuple[float, float]
    fixed: dict = field(default_factory=dict)
    crossings: tuple[Crossing, ...] = ()
    stable_throughout: bool | None = None

    def to_dict(self) -> dict:
        return {
            "parameter": self.parameter,
            "unit": self.unit,
            "critical_value": self.critical_value,
            "frequency_hz": self.frequency_hz,
            "kind": self.kind,
            "unstable_side": self.unstable_side,
            "range": list(self.range),
            "stable_throughout": self.stable_throughout,
            "crossings": [c.__dict__ for c in self.crossings],
        }


def scan_grid(low: float, high: float, samples: int) -> np.ndarray:
    """Scan points over [low, high]: geometric when the range spans a decade or more."""
    if low > 0 and high / low >= 10:
        return np.geomspace(low, high, samples)
    return np.linspace(low, high, samples)


def refine_crossings(
    problem: StabilityProblem,
    name: str,
    grid: np.ndarray,
    growth: np.ndarray,
    fixed: Mapping[str, float] | None = None,
    *,
    rtol: float = 1e-10,
    eigenvalues: Callable[[float], np.ndarray] | None = None,
) -> list[Crossing]:
    """The zeros of the largest real part between sign changes of ``growth`` (sampled on
    ``grid``), each refined by Brent's method to ``rtol`` relative to the range.

    ``eigenvalues(x)``, if given, returns every eigenvalue of the Jacobian at ``name`` =
    ``x`` (a cheaper way to the same numbers, e.g. a map row's
    :class:`~brakevib.stability.lowrank.AffineFamily`); default the dense eigenvalues."""
    fixed = dict(fixed or {})

    def g(x: float) -> float:
        if eigenvalues is not None:
            return float(np.max(eigenvalues(x).real))
        return problem.max_real({**fixed, name: x})[0]

    out = []
    xtol = rtol * max(abs(grid[0]), abs(grid[-1]), 1e-300)
    for i in range(grid.size - 1):
        a, b, ga, gb = grid[i], grid[i + 1], growth[i], growth[i + 1]
        if not (np.isfinite(ga) and np.isfinite(gb)) or (ga > 0) == (gb > 0):
            continue
        root = a if ga == 0 else brentq(g, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps)
        if eigenvalues is not None:
            lam = eigenvalues(root)
        else:
            J, _, _ = problem.linearise({**fixed, name: root})
            lam = np.linalg.eigvals(J)
        k = int(np.argmax(lam.real))
        out.append(Crossing(
            value=float(root),
            frequency_hz=abs(float(lam[k].imag)) / (2 * math.pi),
            kind="hopf" if abs(lam[k].imag) > 1e-8 * abs(lam[k]) else "divergence",
            unstable_side="above" if gb > 0 else "below",
        ))  # fmt: skip
    return out


def critical_value(
    problem: StabilityProblem,
    name: str,
    low: float,
    high: float,
    *,
    fixed: Mapping[str, float] | None = None,
    samples: int = 64,
    rtol: float = 1e-10,
) -> Onset:
    """The critical value of parameter ``name`` in [low, high] (user units) where steady
    sliding loses stability: the first zero of the largest real part from ``low``.

    ``fixed`` sets other parameters. When the range holds no crossing, ``critical_value``
    is None and ``stable_throughout`` says whether it is stable everywhere.
    """
    problem.check_name(name)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ParameterError(f"range of {name} = {low!r}:{high!r}: expected two numbers, low < high")
    fixed = dict(fixed or {})
    grid = scan_grid(low, high, samples)
    growth = np.array([problem.max_real({**fixed, name: x})[0] for x in grid])
    crossings = refine_crossings(problem, name, grid, growth, fixed, rtol=rtol)
    base = dict(parameter=name, unit=problem.unit(name), range=(float(low), float(high)), fixed=fixed,
                crossings=tuple(crossings))  # fmt: skip
    if not crossings:
        return Onset(critical_value=None, frequency_hz=None, kind=None, unstable_side=None,
                     stable_throughout=bool(np.all(growth < 0)), **base)  # fmt: skip
    first = crossings[0]
    return Onset(critical_value=first.value, frequency_hz=first.frequency_hz, kind=first.kind,
                 unstable_side=first.unstable_side, stable_throughout=False, **base)  # fmt: skip


# -- the nature of the onset, by simulation -------------------------------------------


@dataclass(frozen=True)
class Run:
    """One simulation for :func:`onset_nature`: where it started and what it became."""

    side: str  # "stable" or "unstable": the side of the onset it ran on
    start: str  # "near" or "far"
    value: float  # the parameter value (user units)
    duration: float
    initial_amplitude: float
    previous_amplitude: float  # over the last tenth but one
    final_amplitude: float
    sticks: bool | None = None  # a contact stops sliding in the last tenth (None: cannot tell)
    diverged: bool = False  # the run left every bound (its amplitudes are then inf)

    @property
    def sustained(self) -> bool:
        """The response did not die out: its late amplitude is at least 5 % of its start."""
        return self.final_amplitude >= 0.05 * self.initial_amplitude

    @property
    def settled(self) -> bool:
        """The amplitude changed by less than 5 % over the last tenth of the run."""
        return abs(self.final_amplitude - self.previous_amplitude) <= 0.05 * max(self.final_amplitude, 1e-300)

    def to_dict(self) -> dict:
        return {**self.__dict__, "sustained": self.sustained, "settled": self.settled}


@dataclass(frozen=True)
class Nature:
    """The verdict of :func:`onset_nature` and the runs it rests on."""

    nature: str  # "supercritical", "subcritical" or "undetermined"
    response: str  # the state whose oscillation amplitude was measured
    runs: tuple[Run, ...]
    reason: str

    @property
    def cycle(self) -> Run:
        """The run from a small start on the unstable side: the self-excited vibration."""
        return next(r for r in self.runs if r.side == "unstable" and r.start == "near")

    def to_dict(self) -> dict:
        cycle = self.cycle
        return {"nature": self.nature, "response": self.response, "reason": self.reason, "cycle_value": cycle.value,
                "cycle_amplitude": cycle.final_amplitude, "cycle_sticks": cycle.sticks,
                "runs": [r.to_dict() for r in self.runs]}  # fmt: skip


def _amplitude(states: np.ndarray, index: int, z_eq: np.ndarray, part: slice) -> float:
    window = states[part, index] - z_eq[index]
    return 0.5 * float(np.max(window) - np.min(window))


def _states(system, p, z0, duration, dt, sample_rate, switching) -> np.ndarray:
    """The samples of a run for :func:`onset_nature`: fixed-step RK4, with switching
    contact modes or of the right-hand side as written."""
    if not switching:
        return integrate(system, p, z0, duration, dt=dt, sample_rate=sample_rate).states
    from ..integrate import output_grid
    from ..integrate.switching import run_switching

    n_out, every = output_grid(duration, dt, sample_rate)
    return run_switching(system, p, z0, dt=dt, n_steps=n_out * every, every=every).states


def onset_nature(
    problem: StabilityProblem,
    onset: Onset,
    *,
    offset: float = 0.05,
    delta: float | None = None,
    near: float = 1e-3,
    efolds: float = 6.0,
    min_periods: float = 50.0,
    max_duration: float | None = None,
    dt: float | None = None,
    switching: bool | None = None,
) -> Nature:
    """Supercritical or subcritical: simulations near and far from steady sliding at
    ``onset.critical_value * (1 -+ offset)`` on its stable and its unstable side (or
    ``critical -+ delta`` when ``delta`` is given, e.g. for a critical value of zero).

    Near starts are steady sliding plus the critical mode's shape, scaled to ``near``
    times the largest distance of a far start (:meth:`StabilityProblem.far_states`) in
    the state that moves most in the critical mode (the *response*).
    Each run lasts long enough for ``efolds`` e-folds of the linear rate on its side
    (plus the growth from ``near`` to the far size above the onset), at least
    ``min_periods`` periods, at most ``max_duration`` s (no cap when None); fixed-step
    RK4 of ``dt`` (default :meth:`StabilityProblem.step`), with switching contact modes
    where ``switching`` (None: where the problem's friction treatment, ``auto`` by
    default, switches them, :func:`~brakevib.model.contacts.integration_of`). Amplitudes
    are half the peak-to-peak swing of the response about steady sliding over a tenth of a run.

    Verdict: *subcritical* if some far start on the stable side keeps oscillating
    (coexistence with stable sliding); *supercritical* if every start there dies out and
    the near start on the unstable side grows and settles on a cycle (its amplitude steady
    to 5 % over the last tenth); else *undetermined* (also when that start runs away).
    """
    if onset.critical_value is None:
        raise ParameterError(f"no onset of instability in {onset.parameter} = {onset.range[0]:g}:{onset.range[1]:g}")
    if not 0 < offset < 1:
        raise ParameterError(f"offset = {offset!r}: must be a fraction between 0 and 1")
    if delta is not None and not (math.isfinite(delta) and delta > 0):
        raise ParameterError(f"delta = {delta!r}: must be a positive step of the parameter")
    name, critical = onset.parameter, onset.critical_value
    step_size = delta if delta is not None else abs(critical) * offset
    if step_size == 0:
        raise ParameterError(f"the critical {name} is 0: give an absolute delta instead of a relative offset")
    sign = 1.0 if onset.unstable_side == "above" else -1.0
    values = {"stable": critical - sign * step_size, "unstable": critical + sign * step_size}

    J, _, _ = problem.linearise({**onset.fixed, name: critical})
    lam, vectors = np.linalg.eig(J)
    k = int(np.argmax(lam.real))
    index = int(np.argmax(np.abs(vectors[:, k])))
    # the critical mode's shape, turned so that the response state is real and one
    shape = np.real(vectors[:, k] / vectors[index, k])

    if switching is None:
        switching = integration_of(problem.system, problem.vector(), problem.options.get("friction")).switching
    runs = []
    for side, value in values.items():
        J, z_eq, p = problem.linearise({**onset.fixed, name: value})
        lam = np.linalg.eigvals(J)
        k = int(np.argmax(lam.real))
        sigma, omega = float(lam[k].real), abs(float(lam[k].imag))
        if (side == "unstable") != (sigma > 0):
            raise ParameterError(
                f"{name} = {value:g} is on the {side} side of the onset at {critical:g} but has max Re lambda = "
                f"{sigma:.3g} {problem.system.rate_unit}; choose a smaller offset"
            )
        fars = problem.far_states(p, z_eq)
        distance = max(abs(float(z[index] - z_eq[index])) for z in fars)
        near_start = z_eq + near * distance * shape
        period = 2 * math.pi / omega if omega > 0 else 1.0 / abs(sigma)
        need = (efolds + (math.log(1.0 / near) if side == "unstable" else 0.0)) / abs(sigma)
        duration = max(need, min_periods * period)
        duration = duration if max_duration is None else min(duration, max_duration)
        step = dt or problem.step(p, z_eq)
        for start, z0 in [("near", near_start)] + [("far", z) for z in fars]:
            # 25 samples a period of the critical mode measure its amplitude to about 1 %
            try:
                states = _states(problem.system, p, z0, duration, step, min(25.0 / period, 1.0 / step), switching)
            except DivergenceError:
                runs.append(Run(side, start, float(value), float(duration), math.inf, math.inf, math.inf, None, True))
                continue
            n = states.shape[0]
            tenth = max(n // 10, 2)
            runs.append(Run(side, start, float(value), float(duration),
                            _amplitude(states, index, z_eq, slice(0, tenth)),
                            _amplitude(states, index, z_eq, slice(n - 2 * tenth, n - tenth)),
                            _amplitude(states, index, z_eq, slice(n - tenth, None)),
                            problem.sticking(states[n - tenth :], p)))  # fmt: skip

    below = [r for r in runs if r.side == "stable"]
    above_near = next(r for r in runs if r.side == "unstable" and r.start == "near")
    if any(r.sustained for r in below if r.start == "far"):
        verdict, reason = "subcritical", "a far start keeps oscillating on the stable side of the onset"
    elif above_near.diverged:
        verdict, reason = "undetermined", "on the unstable side the small start runs away: no bounded cycle"
    elif not any(r.sustained for r in below) and above_near.sustained and above_near.settled:
        verdict, reason = "supercritical", (
            "every start dies out on the stable side; on the unstable side a small start settles on a cycle"
        )
    else:
        verdict, reason = "undetermined", "the runs fit neither picture (try a longer max_duration or another offset)"
    return Nature(verdict, problem.system.state_names[index], tuple(runs), reason)
