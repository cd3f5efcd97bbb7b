"""Pseudo-arclength continuation of a branch of periodic orbits in one parameter.

Unknowns Y = (z0, T, lambda): a point of the cycle, its period and the parameter. Each
step predicts along the branch's tangent and corrects by Newton on

    phi_T(z0; lambda) - z0 = 0                    (periodicity)
    n . (z0 - z_prev) = 0                         (section through the last point,
                                                   n = f(z_prev))
    tau . (Y - Y_prev) / S - h = 0                (pseudo-arclength, step h)

in variables scaled by S (typical sizes of the states, the period and the parameter);
the tangent tau is the null vector of the first n + 1 rows of Newton's matrix (Keller,
in *Applications of Bifurcation Theory*, Academic Press 1977; Doedel, Keller & Kernevez,
Int. J. Bifurcation Chaos 1, 1991; Seydel 2010, Ch. 4 and 7). d phi / d lambda comes
from a finite difference, the monodromy from the tangent dynamics (:mod:`.shooting`).

*From a Hopf point* (:func:`continue_from_hopf`): the critical mode e^{i omega t} v of
the linearisation gives the small cycle z_eq + eps Re(v e^{i omega t}) of period 2 pi /
omega; the first point is corrected at a fixed small amplitude eps with the parameter
free. Its parameter offset gives the normal-form coefficient c in
lambda - lambda_H = c eps^2 (a numerical first Lyapunov coefficient): cycles on the
unstable side of steady sliding (supercritical) or on the stable side (subcritical), and
the amplitude scale of the branch.

Along the branch: stability from the Floquet multipliers, folds (the parameter component
of the tangent changes sign: a real multiplier passes +1), period doubling (a real
multiplier passes -1), torus bifurcations (a complex pair leaves the unit circle), and,
for friction models in a smooth treatment, *grazing*: the cycle's sliding velocity
reaches zero, where stick-slip begins and the smooth branch ends. Each is located by
regula falsi (Illinois) on a continuous test function along the arclength. For a law
with its jump at vr = 0 the smooth cycles come from the flow with every contact held
sliding (:class:`~.shooting.SlidingFlow`): past grazing its cycles are virtual, so the
sliding margin (refined between samples) changes sign along the branch and its zero is
found like any other.

*Through grazing* (:func:`continue_through_grazing`): the family switches to the
event-driven flow, the stick-slip cycle beside the grazing cycle is shot and continued,
first on the side away from the smooth branch; every point says its ``kind`` (smooth,
stick-slip), and a turn at grazing is a ``fold`` noted non-smooth when the parameter's
extreme sits at the grazing cycle itself (Leine & Nijmeijer 2004, Ch. 8).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping

import numpy as np
import xarray as xr

from .._version import __version__
from ..errors import BrakevibError, DivergenceError, ParameterError
from . import floquet
from .shooting import (EventFlow, Flow, PeriodicOrbit, SlidingFlow, SmoothFlow, least_stable_pair, orbit_from,
                       refined_extreme, state_scale)  # fmt: skip

SPECIAL_TYPES = ("hopf", "fold", "period-doubling", "torus", "grazing")
POINT_KINDS = ("smooth", "stick-slip")


@dataclass(frozen=True)
class Family:
    """A one-parameter family of systems for continuation: the ``flow``, the packed
    parameter vector at a value of the parameter (user units) ``vector(value)``, the
    parameter's ``name`` and ``unit``, the cycle's ``coordinate`` whose amplitude is
    reported, and optionally ``margin(states, p)``, the largest sliding velocity over a
    cycle (negative while every contact slides; zero at grazing)."""

    flow: Flow
    vector: Callable[[float], np.ndarray]
    name: str
    unit: str = ""
    coordinate: str | None = None
    margin: Callable[[np.ndarray, np.ndarray], float] | None = None
    time_unit: str = ""

    @property
    def system(self):
        return self.flow.system

    @property
    def response(self) -> int:
        return self.system.state_names.index(self.coordinate or self.system.state_names[0])

    @property
    def velocity_unit(self) -> str:
        """The unit of the sliding margin: that of the contacts' velocity state ("" without
        contacts)."""
        contacts = self.system.contacts
        return self.system.state_units[contacts.velocity_index] if contacts is not None else ""


def family_of(problem, name: str, *, fixed: Mapping[str, float] | None = None, flow: Flow | None = None,
              coordinate: str | None = None) -> Family:  # fmt: skip
    """The :class:`Family` of a :class:`~brakevib.stability.StabilityProblem` along
    ``name`` (user units), the other parameters at ``fixed`` over the problem's base."""
    problem.check_name(name)
    fixed = dict(fixed or {})
    system = problem.system
    if coordinate is not None and coordinate not in system.state_names:
        raise ParameterError(f"unknown coordinate {coordinate!r} of {system.name!r}; states: "
                             f"{', '.join(system.state_names)}")  # fmt: skip

    def vector(value: float) -> np.ndarray:
        return problem.vector({**fixed, name: float(value)})

    margin = None
    if system.contacts is not None:  # the grazing test: the contacts' sliding velocities over a cycle
        from ..stability.problem import sliding_margin

        def margin(states: np.ndarray, p: np.ndarray) -> float:
            return sliding_margin(system, states, p)

    return Family(flow or SmoothFlow(system), vector, name, problem.unit(name), coordinate, margin,
                  system.time_unit)  # fmt: skip


@dataclass(frozen=True)
class ContinuationSettings:
    """Steps in the scaled arclength (``step`` first, between ``min_step`` and
    ``max_step``), at most ``max_points``, the parameter kept in ``bounds`` (user units),
    Newton to ``tol`` in at most ``max_iterations``; ``parameter_scale`` (user units;
    default 1 % of the start value, 1 at zero) and ``first_amplitude`` (the first point
    from a Hopf point, in the response coordinate; default 1e-3 of the start's scale);
    ``locate``: refine special points (``locate_iterations`` regula falsi steps);
    ``difference``: relative step of d phi / d lambda."""

    step: float = 0.05
    min_step: float = 1e-5
    max_step: float = 0.3
    max_points: int = 100
    bounds: tuple[float, float] | None = None
    tol: float = 1e-9
    max_iterations: int = 10
    parameter_scale: float | None = None
    first_amplitude: float | None = None
    locate: bool = True
    locate_iterations: int = 14
    difference: float = 1e-6
    stability_tolerance: float = 1e-6
    stop_at_grazing: bool = True

    def __post_init__(self):
        for name in ("step", "min_step", "max_step", "tol", "difference"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"continuation {name} = {value!r}: must be a positive number")
        if not self.min_step <= self.step <= self.max_step:
            raise ParameterError(f"continuation step {self.step:g} must lie in [min_step, max_step] = "
                                 f"[{self.min_step:g}, {self.max_step:g}]")  # fmt: skip
        if self.max_points < 2:
            raise ParameterError(f"max_points = {self.max_points}: must be at least 2")
        if self.bounds is not None and not (self.bounds[0] < self.bounds[1]):
            raise ParameterError(f"continuation bounds {self.bounds!r}: expected (low, high) with low < high")


@dataclass(frozen=True)
class BranchPoint:
    """A converged point of a branch: the parameter ``value``, the :class:`PeriodicOrbit`,
    the unit tangent in scaled variables, the scales and the section's normal."""

    value: float
    orbit: PeriodicOrbit
    tangent: np.ndarray
    scale: np.ndarray
    margin: float = math.nan
    iterations: int = 0
    kind: str = "smooth"
    """``smooth`` (every contact slides throughout) or ``stick-slip`` (an event-driven
    cycle with stick phases)."""

    @property
    def Y(self) -> np.ndarray:
        return np.concatenate([self.orbit.state, [self.orbit.period, self.value]])


@dataclass(frozen=True)
class SpecialPoint:
    """A bifurcation found along a branch, between points ``index`` and ``index + 1``."""

    type: str
    value: float
    index: int
    period: float = math.nan
    amplitude: float = math.nan
    multipliers: np.ndarray | None = None
    note: str = ""

    def to_dict(self) -> dict:
        out = {"type": self.type, "value": float(self.value), "index": int(self.index), "period_s": float(self.period),
               "amplitude": float(self.amplitude), "note": self.note}  # fmt: skip
        if self.multipliers is not None:
            out["multipliers"] = floquet.as_pairs(self.multipliers)
        return out


@dataclass
class Branch:
    """A branch of cycles: its points, the special points and why it ended."""

    family: Family
    points: list[BranchPoint] = field(default_factory=list)
    special: list[SpecialPoint] = field(default_factory=list)
    stopped: str = ""
    info: dict = field(default_factory=dict)
    grazing: BranchPoint | None = field(default=None, repr=False)
    """The located grazing cycle where a smooth branch stopped (None otherwise)."""

    def values(self) -> np.ndarray:
        return np.array([pt.value for pt in self.points])

    def to_dict(self) -> dict:
        r = self.family.response
        return {
            "parameter": self.family.name,
            "unit": self.family.unit,
            "time_unit": self.family.time_unit,
            "coordinate": self.family.system.state_names[r],
            "branch": [{"value": float(pt.value), "period_s": float(pt.orbit.period),
                        "amplitude": float(pt.orbit.amplitudes[r]), "stable": bool(pt.orbit.stable),
                        "multipliers": floquet.as_pairs(pt.orbit.multipliers), "kind": pt.kind,
                        "transitions_per_period": int(pt.orbit.transitions)} for pt in self.points],
            "special_points": [s.to_dict() for s in self.special],
            "stopped": self.stopped,
            **self.info,
        }  # fmt: skip

    def to_dataset(self) -> xr.Dataset:
        """The branch as a Dataset: dimension ``point`` (with ``state`` and ``multiplier``),
        the special points along ``special``; units in attributes."""
        fam = self.family
        sys_ = fam.system
        r = fam.response
        unit = sys_.state_units[r]
        orbits = [pt.orbit for pt in self.points]
        n = sys_.dimension
        mult = np.array([o.multipliers for o in orbits]) if orbits else np.zeros((0, n), complex)
        data = {
            "period": ("point", [o.period for o in orbits], {"units": fam.time_unit, "long_name": "period of the cycle"}),
            "amplitude": ("point", [o.amplitudes[r] for o in orbits],
                          {"units": unit, "long_name": f"amplitude of {sys_.state_names[r]} (half peak-to-peak)"}),
            "maximum": ("point", [o.maximum[r] for o in orbits], {"units": unit, "long_name": f"maximum of {sys_.state_names[r]}"}),
            "minimum": ("point", [o.minimum[r] for o in orbits], {"units": unit, "long_name": f"minimum of {sys_.state_names[r]}"}),
            "stable": ("point", np.array([o.stable for o in orbits], dtype=np.int8),
                       {"long_name": "cycle stable (1) or unstable (0) by its Floquet multipliers"}),
            "cycle_state": (("point", "state"), np.array([o.state for o in orbits]).reshape(-1, n),
                            {"long_name": "point of the cycle on the section"}),
            "amplitudes": (("point", "state"), np.array([o.amplitudes for o in orbits]).reshape(-1, n),
                           {"long_name": "amplitude of every state"}),
            "multiplier_real": (("point", "multiplier"), mult.real, {"long_name": "Floquet multipliers, real part"}),
            "multiplier_imag": (("point", "multiplier"), mult.imag, {"long_name": "Floquet multipliers, imaginary part"}),
            "sliding_margin": ("point", [pt.margin for pt in self.points],
                               {"units": fam.velocity_unit, "long_name": "largest sliding velocity over the cycle (0: grazing)"}),
            "kind": ("point", np.array([pt.kind for pt in self.points], dtype=object),
                     {"long_name": "kind of cycle: smooth (sliding throughout) or stick-slip"}),
            "special_type": ("special", np.array([s.type for s in self.special], dtype=object), {"long_name": "kind of special point"}),
            "special_value": ("special", [s.value for s in self.special], {"units": fam.unit, "long_name": f"{fam.name} at the special point"}),
            "special_amplitude": ("special", [s.amplitude for s in self.special],
                                  {"units": unit, "long_name": f"amplitude of {sys_.state_names[r]} at the special point"}),
        }  # fmt: skip
        coords = {
            fam.name: ("point", self.values(), {"units": fam.unit, "long_name": fam.name}),
            "state": ("state", list(sys_.state_names)),
        }
        attrs = {"system": sys_.name, "parameter": fam.name, "coordinate": sys_.state_names[r], "flow": fam.flow.kind,
                 "stopped": self.stopped, "brakevib_version": __version__, **self.info}  # fmt: skip
        return xr.Dataset(data, coords=coords, attrs=attrs)


# -- the corrector ----------------------------------------------------------------------


class _Failed(Exception):
    pass


def _evaluate(family: Family, z, T, lam, settings, tangent=True):
    p = family.vector(lam)
    res = family.flow(z, T, p, tangent)
    return p, res


def _matrix(family: Family, z, T, lam, p, res, scale, normal_s, settings):
    """Rows of Newton's matrix for periodicity and the section, in scaled variables, and
    the residual of periodicity."""
    n = z.size
    sz, sT, sl = scale[:n], scale[n], scale[n + 1]
    delta = settings.difference * max(abs(lam), sl)
    shifted = family.flow(z, T, family.vector(lam + delta), False).end
    dphi = (shifted - res.end) / delta
    A = np.zeros((n + 1, n + 2))
    A[:n, :n] = (res.monodromy - np.eye(n)) * sz[None, :] / sz[:, None]
    A[:n, n] = res.field_end * sT / sz
    A[:n, n + 1] = dphi * sl / sz
    A[n, :n] = normal_s
    return A, (res.end - z) / sz


def _null_vector(A: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    _, _, vt = np.linalg.svd(A)
    t = vt[-1]
    t /= np.linalg.norm(t)
    if previous is not None and t @ previous < 0:
        t = -t
    return t


def _correct(family: Family, Y0: np.ndarray, scale: np.ndarray, normal_s: np.ndarray, anchor: np.ndarray,
             constraint: np.ndarray, h: float, settings: ContinuationSettings, previous_tangent: np.ndarray | None,
             predictor: np.ndarray | None = None):  # fmt: skip
    """Newton from the predictor Y0 + h constraint S (or ``predictor``) on periodicity,
    the section through ``anchor`` normal ``normal_s`` (scaled) and the constraint
    ``constraint . (Y - Y0) / S = h``. Returns (Y, p, flow result, tangent, iterations)."""
    n = Y0.size - 2
    Y = Y0 + h * constraint * scale if predictor is None else predictor.copy()
    for iteration in range(settings.max_iterations + 1):
        z, T, lam = Y[:n], Y[n], Y[n + 1]
        if not 0.5 * Y0[n] < T < 2.0 * Y0[n]:  # a step along a branch changes the period gradually
            raise _Failed("the period jumped")
        try:
            p, res = _evaluate(family, z, T, lam, settings)
            A, r = _matrix(family, z, T, lam, p, res, scale, normal_s, settings)
        except (DivergenceError, ParameterError, BrakevibError) as exc:
            raise _Failed(str(exc)) from None
        F = np.concatenate([r, [normal_s @ ((z - anchor) / scale[:n])], [constraint @ ((Y - Y0) / scale) - h]])
        if not np.all(np.isfinite(F)):
            raise _Failed("non-finite residual")
        big = np.vstack([A, constraint])
        try:
            step = np.linalg.solve(big, -F)
        except np.linalg.LinAlgError:
            raise _Failed("singular Newton matrix") from None
        if np.max(np.abs(F)) < settings.tol and np.max(np.abs(step)) < 100 * settings.tol:
            return Y, p, res, _null_vector(A, previous_tangent if previous_tangent is not None else constraint), iteration
        Y = Y + step * scale
    raise _Failed(f"Newton did not converge in {settings.max_iterations} iterations")


def _point(family: Family, Y, p, res, tangent, scale, iterations, settings) -> BranchPoint:
    n = Y.size - 2
    orbit = orbit_from(family.flow, p, Y[:n], Y[n], res, iterations, 0.0, settings.stability_tolerance)
    margin = _cycle_margin(family, orbit) if family.margin is not None else math.nan
    kind = "stick-slip" if family.flow.kind == "event" and orbit.transitions > 0 else "smooth"
    return BranchPoint(float(Y[n + 1]), orbit, tangent, scale, margin, iterations, kind)


def _cycle_margin(family: Family, orbit: PeriodicOrbit) -> float:
    """``family.margin`` over a cycle, its peak refined by the cubic Hermite interpolant
    (:func:`~.shooting.refined_extreme`, the margin's rate by a central difference along
    the flow), so that grazing is located to the integration's accuracy: the largest of
    the samples alone misses a peak of a sliding velocity of amplitude V by up to
    V (pi / samples)^2 / 2 (6e-5 m/s on the brake at 30 km/h)."""
    p = orbit.p
    z = orbit.states[:-1]
    values = np.array([family.margin(row[None, :], p) for row in z])
    step = 1e-6 * orbit.period

    def rate(i: int) -> float:
        ahead = step * family.flow.field(z[i], p)
        return (family.margin((z[i] + ahead)[None, :], p) - family.margin((z[i] - ahead)[None, :], p)) / (2 * step)

    return float(refined_extreme(orbit.times, values, rate, 1.0))


def _scale(orbit: PeriodicOrbit, reference: np.ndarray, settings, parameter_scale: float) -> np.ndarray:
    sz = np.maximum(state_scale(orbit.states), reference)
    return np.concatenate([sz, [orbit.period, parameter_scale]])


def _normal(family: Family, pt: BranchPoint) -> np.ndarray:
    n = pt.orbit.state.size
    f = family.flow.field(pt.orbit.state, pt.orbit.p) * pt.scale[:n]
    return f / np.linalg.norm(f)


# -- special points ---------------------------------------------------------------------


def _tests(pt: BranchPoint) -> dict[str, float]:
    """Sign-carrying test functions at a point: the tangent's parameter component (fold),
    the multiplier counts (period doubling, torus), the sliding margin (grazing)."""
    c = floquet.counts(pt.orbit.multipliers)
    return {"fold": float(pt.tangent[-1]), "period-doubling": c["period-doubling"], "torus": c["torus"],
            "grazing": pt.margin}  # fmt: skip


def _continuous(pt: BranchPoint, kind: str, sign: float) -> float:
    if kind == "fold":
        return float(pt.tangent[-1])
    if kind == "grazing":
        return pt.margin
    return floquet.test_value(pt.orbit.multipliers, kind) * sign


def _locate(family: Family, a: BranchPoint, b: BranchPoint, h: float, kind: str, settings) -> BranchPoint:
    """The point between ``a`` and ``b`` (arclength ``h`` apart from ``a`` along its
    tangent) where the test function of ``kind`` vanishes, by the Illinois method."""
    sign = 1.0
    fa, fb = _continuous(a, kind, sign), _continuous(b, kind, sign)
    if kind in ("period-doubling", "torus"):
        # the multiplier crossing: inside at one end, outside at the other
        if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb > 0:
            return b
    lo, hi, glo, ghi = 0.0, h, fa, fb
    best = b
    side = 0
    normal_s = _normal(family, a)
    for _ in range(settings.locate_iterations):
        s = hi - ghi * (hi - lo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
        if not (lo < s < hi):
            s = 0.5 * (lo + hi)
        try:
            Y, p, res, tangent, it = _correct(family, a.Y, a.scale, normal_s, a.orbit.state, a.tangent, s, settings,
                                              a.tangent)  # fmt: skip
        except _Failed:
            break
        pt = _point(family, Y, p, res, tangent, a.scale, it, settings)
        g = _continuous(pt, kind, sign)
        if not np.isfinite(g):
            break
        best = pt
        if abs(g) < 1e-12 or (hi - lo) < 1e-9 * h:
            break
        if (g > 0) == (glo > 0):
            lo, glo = s, g
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi, ghi = s, g
            if side == 1:
                glo *= 0.5
            side = 1
    return best


def _multiplier_near_one(mu: np.ndarray, tolerance: float = 1e-3) -> bool:
    """Whether a nontrivial real positive multiplier lies within ``tolerance`` of +1 (a
    smooth fold of the cycles needs one)."""
    gap = floquet.test_value(mu, "fold")
    return bool(np.isfinite(gap) and abs(gap) < tolerance)


def _special(kind: str, pt: BranchPoint, index: int, family: Family, note: str = "") -> SpecialPoint:
    r = family.response
    return SpecialPoint(kind, pt.value, index, pt.orbit.period, float(pt.orbit.amplitudes[r]), pt.orbit.multipliers,
                        note)  # fmt: skip


# -- the continuation loop ---------------------------------------------------------------


def _run(family: Family, first: BranchPoint, settings: ContinuationSettings, branch: Branch,
         progress: Callable[[float], None] | None = None) -> Branch:  # fmt: skip
    h = settings.step
    branch.points.append(first)
    n = first.orbit.state.size
    reference = branch.info.pop("_reference")
    parameter_scale = first.scale[n + 1]
    start_period = first.orbit.period
    while len(branch.points) < settings.max_points:
        a = branch.points[-1]
        normal_s = _normal(family, a)
        try:
            Y, p, res, tangent, it = _correct(family, a.Y, a.scale, normal_s, a.orbit.state, a.tangent, h, settings,
                                              a.tangent)  # fmt: skip
        except _Failed as exc:
            h *= 0.5
            if h < settings.min_step:
                branch.stopped = f"Newton failed at the smallest step ({exc})"
                break
            continue
        b = _point(family, Y, p, res, tangent, a.scale, it, settings)
        b = replace(b, scale=_scale(b.orbit, reference, settings, parameter_scale))
        ta, tb = _tests(a), _tests(b)
        index = len(branch.points) - 1
        grazed = (settings.stop_at_grazing and a.kind == b.kind == "smooth" and np.isfinite(tb["grazing"])
                  and tb["grazing"] >= 0)  # fmt: skip
        if grazed:
            hit = _locate(family, a, b, h, "grazing", settings) if settings.locate else b
            branch.special.append(_special("grazing", hit, index, family, "a contact reaches zero sliding speed: "
                                           "stick-slip begins, the smooth cycle ends"))  # fmt: skip
            branch.grazing = hit
            branch.stopped = "grazing"
            break
        if a.kind == "stick-slip" and b.kind == "smooth":
            branch.stopped = "the stick phase vanished (grazing)"
            break
        for kind in ("fold", "period-doubling", "torus"):
            if kind == "fold":
                changed = (ta["fold"] > 0) != (tb["fold"] > 0)
            else:
                changed = ta[kind] != tb[kind]
            if changed:
                hit = _locate(family, a, b, h, kind, settings) if settings.locate else b
                note = ""
                if kind == "fold" and hit.kind == "stick-slip" and not _multiplier_near_one(hit.orbit.multipliers):
                    note = ("suspect: the tangent turned with no nontrivial multiplier near +1 (a non-smooth point "
                            "of the branch, not a fold of its cycles?)")  # fmt: skip
                branch.special.append(_special(kind, hit, index, family, note))
        branch.points.append(b)
        if progress is not None:
            progress(len(branch.points) / settings.max_points)
        lam = b.value
        if settings.bounds is not None and not (settings.bounds[0] <= lam <= settings.bounds[1]):
            branch.stopped = "left the parameter range"
            break
        if b.orbit.period > 50 * start_period:
            branch.stopped = "period grows without bound (homoclinic orbit?)"
            break
        if np.max(b.orbit.amplitudes / reference) < 1e-4:
            branch.special.append(_special("hopf", b, index, family, "the cycle shrinks to steady sliding"))
            branch.stopped = "back at a Hopf point"
            break
        h = min(settings.max_step, h * 1.5) if it <= 3 else (max(settings.min_step, h * 0.6) if it > 5 else h)
    else:
        branch.stopped = "max_points reached"
    return branch


def continue_cycle(family: Family, orbit: PeriodicOrbit, value: float, *, settings: ContinuationSettings | None = None,
                   direction: int = 1, progress: Callable[[float], None] | None = None) -> Branch:  # fmt: skip
    """The branch through a found ``orbit`` at parameter ``value`` (user units), first
    towards increasing (``direction`` +1) or decreasing (-1) parameter."""
    settings = settings or ContinuationSettings()
    if direction not in (-1, 1):
        raise ParameterError(f"direction {direction!r}: must be +1 or -1")
    n = orbit.state.size
    sl = settings.parameter_scale or (0.01 * abs(value) if value != 0 else 1.0)
    reference = 0.1 * state_scale(orbit.states)
    scale = _scale(orbit, reference, settings, sl)
    p = family.vector(value)
    res = family.flow(orbit.state, orbit.period, p, True)
    f = family.flow.field(orbit.state, p) * scale[:n]
    A, _ = _matrix(family, orbit.state, orbit.period, value, p, res, scale, f / np.linalg.norm(f), settings)
    tangent = _null_vector(A, None)
    if tangent[-1] * direction < 0:
        tangent = -tangent
    first = _point(family, np.concatenate([orbit.state, [orbit.period, value]]), p, res, tangent, scale, 0, settings)
    branch = Branch(family, info={"start": "cycle", "start_value": float(value), "_reference": reference})
    return _run(family, first, settings, branch, progress)


def continue_from_hopf(problem, name: str, hopf_value: float, *, fixed: Mapping[str, float] | None = None,
                       family: Family | None = None, settings: ContinuationSettings | None = None,
                       progress: Callable[[float], None] | None = None) -> Branch:  # fmt: skip
    """The branch of cycles born at the Hopf point ``hopf_value`` (user units) of
    parameter ``name`` of a :class:`~brakevib.stability.StabilityProblem` (module doc)."""
    settings = settings or ContinuationSettings()
    family = family or family_of(problem, name, fixed=fixed)
    fixed = dict(fixed or {})
    lam, v, z_eq, J, p = least_stable_pair(problem, {**fixed, name: hopf_value})
    omega = float(lam.imag)
    if abs(lam.real) > 1e-6 * abs(lam):
        raise ParameterError(f"{name} = {hopf_value:g} is no Hopf point: the critical pair has Re lambda = "
                             f"{lam.real:.3g} (give the critical value of the stability analysis)")  # fmt: skip
    r = family.response if family.coordinate else int(np.argmax(np.abs(v)))
    if family.coordinate is None:
        family = replace(family, coordinate=problem.system.state_names[r])
    v = v / v[r]  # the response component real and one
    n = z_eq.size
    T = 2 * math.pi / omega
    sl = settings.parameter_scale or (0.01 * abs(hopf_value) if hopf_value != 0 else 1.0)
    shape = np.maximum(np.abs(v), 1e-300)
    hint = _amplitude_hint(family, p, z_eq, omega, v)
    eps = settings.first_amplitude or 1e-3 * hint
    # the first point: amplitude eps in the response coordinate, the parameter free
    sz = hint * np.maximum(shape, 1e-3 * np.max(shape))
    scale = np.concatenate([sz, [T, sl]])
    Y0 = np.concatenate([z_eq, [T, hopf_value]])
    normal = -np.imag(v) * sz  # the small cycle's velocity at phase 0 is -eps omega Im v
    if not np.any(normal):
        normal = np.real(J @ np.real(v)) * sz
    normal_s = normal / np.linalg.norm(normal)
    constraint = np.zeros(n + 2)
    constraint[r] = 1.0
    predictor = Y0.copy()
    predictor[:n] += eps * np.real(v)
    try:
        Y, p1, res, tangent, it = _correct(family, Y0, scale, normal_s, z_eq, constraint, eps / sz[r], settings, None,
                                           predictor)  # fmt: skip
    except _Failed as exc:
        raise BrakevibError(f"no small cycle found near the Hopf point {name} = {hopf_value:g}: {exc}") from None
    c = (Y[n + 1] - hopf_value) / eps**2  # lambda - lambda_H = c eps^2
    # the amplitude at which the parameter has moved by its scale
    amplitude = math.sqrt(sl / abs(c)) if c != 0 else 1e3 * eps
    amplitude = min(max(amplitude, 10 * eps), 1e3 * hint)
    reference = 1e-3 * amplitude * np.maximum(shape, 1e-3 * np.max(shape))
    sz = amplitude * np.maximum(shape, 1e-3 * np.max(shape))
    scale = np.concatenate([sz, [T, sl]])
    # the tangent in the new scaling, pointing to growing amplitude
    A, _ = _matrix(family, Y[:n], Y[n], Y[n + 1], p1, res, scale, _unit(family.flow.field(Y[:n], p1) * sz), settings)
    tangent = _null_vector(A, None)
    if tangent[:n] @ ((Y[:n] - z_eq) / sz) < 0:
        tangent = -tangent
    first = _point(family, Y, p1, res, tangent, scale, it, settings)
    sign_side = problem_side(problem, name, hopf_value, fixed)
    nature = "supercritical" if (c > 0) == (sign_side > 0) else "subcritical"
    branch = Branch(family, info={"start": "hopf", "hopf_value": float(hopf_value), "hopf_frequency_hz": omega / (2 * math.pi),
                                  "normal_form_coefficient": float(c), "nature": nature, "first_amplitude": float(eps),
                                  "_reference": reference})  # fmt: skip
    branch.special.append(SpecialPoint("hopf", float(hopf_value), 0, T, 0.0, None, f"{nature} Hopf point"))
    return _run(family, first, settings, branch, progress)


def _stick_slip_start(family: Family, grazing: BranchPoint, value: float, settings: ContinuationSettings):
    """The stick-slip cycle at ``value`` near the ``grazing`` cycle, shot with the event
    flow of ``family``: a few periods simulated from the grazing cycle's point deepest in
    slip (the stick-slip cycle attracts, the sliding one beside it repels), the guess
    from the first return, the section through a sample deep in slip. None when the
    simulation finds no stick-slip cycle there (then stick-slip lies on the other side)."""
    from .shooting import ConvergenceError, guess_from_simulation, shoot

    flow = family.flow
    p = family.vector(value)
    g = grazing.orbit
    T = g.period

    def deepest(states):
        vr = [family.margin(states[i:i + 1], p) for i in range(states.shape[0])]
        return states[int(np.argmin(vr))]

    try:
        z = deepest(g.states[:-1])
        z = flow(z, 6 * T, p, False).end  # settle onto the attracting stick-slip cycle
        window = flow(z, 1.5 * T, p, False)
        z = deepest(window.states)
        z, period = guess_from_simulation(flow, p, z, 0.0, 2.5 * T, closeness=0.05)
        orbit = shoot(flow, p, z, period, tol=settings.tol, stability_tolerance=settings.stability_tolerance)
    except (ConvergenceError, DivergenceError, BrakevibError):
        return None
    return orbit if orbit.transitions > 0 else None


def continue_through_grazing(branch: Branch, event_flow: Flow, *, settings: ContinuationSettings | None = None,
                             progress: Callable[[float], None] | None = None) -> Branch:  # fmt: skip
    """The smooth ``branch`` (stopped at grazing) continued along the stick-slip branch:
    the family switched to ``event_flow`` (:class:`~.shooting.EventFlow`), the stick-slip
    cycle next to the grazing cycle shot on the side away from the smooth branch (the
    branch turns) or, when none is there, on the far side (it passes through), and
    continued from it with Floquet multipliers from the saltation monodromy. Returns the
    combined branch: the smooth points, the grazing cycle, the stick-slip points (``kind``
    of each point), the smooth branch's special points, a ``fold`` at grazing where the
    branch turns there (non-smooth: the parameter reaches its extreme at the grazing cycle
    itself while the smooth branch's tangent still moves the parameter), and the stick-slip
    branch's own special points. A branch that did not stop at grazing is returned as is."""
    settings = settings or ContinuationSettings()
    g = branch.grazing
    if g is None or branch.stopped != "grazing":
        return branch
    if branch.family.margin is None:
        raise ParameterError("continuing through grazing needs a friction system (a sliding margin)")
    family = replace(branch.family, flow=event_flow)
    n = g.orbit.state.size
    heading = 1.0 if g.tangent[-1] > 0 else -1.0  # the parameter's direction along the smooth branch at grazing
    start = side = None
    # turned first, then passing through; close to grazing Newton may slide onto the
    # unstable smooth cycle beside the stick-slip one: then a little farther
    for side in (-heading, heading):
        for offset in (1e-3 * g.scale[n + 1], 1e-2 * g.scale[n + 1], 0.1 * g.scale[n + 1]):
            start = _stick_slip_start(family, g, g.value + side * offset, settings)
            if start is not None:
                break
        if start is not None:
            break
    info = {**branch.info}
    combined = Branch(branch.family, list(branch.points) + [g], list(branch.special), branch.stopped, info, g)
    if start is None:
        combined.stopped = "grazing (no stick-slip cycle found beside the grazing cycle)"
        return combined
    rest = replace(settings, max_points=max(2, settings.max_points - len(combined.points)))
    ev = continue_cycle(family, start, g.value + side * offset, settings=rest, direction=int(side), progress=progress)
    turns = side != heading
    first = len(combined.points)
    values = ev.values()
    extreme = bool(np.all((values - g.value) * heading <= 0)) if turns else False
    info.update({"through_grazing": True, "turns_at_grazing": bool(turns),
                 "grazing_tangent_parameter": float(g.tangent[-1]),
                 "stick_slip_tangent_parameter": float(ev.points[0].tangent[-1]) if ev.points else math.nan,
                 "stick_slip_flow": event_flow.kind})  # fmt: skip
    if turns:
        note = ("non-smooth, at grazing: the unstable smooth branch and the stick-slip branch meet at the grazing "
                "cycle, where the parameter reaches its extreme while the smooth branch's tangent still moves it")
        if not extreme:
            note = "at grazing, but the stick-slip branch comes back past the grazing value"
        combined.special.append(_special("fold", g, first - 1, branch.family, note))
    else:  # the smooth branch's grazing point, now on the combined branch's grazing cycle
        combined.special = [sp for sp in combined.special if sp.type != "grazing"]
        combined.special.append(SpecialPoint("grazing", g.value, first - 1, g.orbit.period,
                                             float(g.orbit.amplitudes[branch.family.response]), g.orbit.multipliers,
                                             "the branch passes through grazing onto stick-slip cycles"))  # fmt: skip
    combined.points.extend(ev.points)
    combined.special.extend(replace(sp, index=sp.index + first) for sp in ev.special)
    combined.stopped = ev.stopped
    return combined


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x)


def problem_side(problem, name: str, value: float, fixed: Mapping[str, float] | None = None) -> float:
    """+1 when steady sliding is unstable above ``value`` of ``name``, -1 below."""
    fixed = dict(fixed or {})
    d = 1e-4 * max(abs(value), 1e-3)
    above = problem.max_real({**fixed, name: value + d})[0]
    below = problem.max_real({**fixed, name: value - d})[0]
    return 1.0 if above > below else -1.0


def _amplitude_hint(family: Family, p: np.ndarray, z_eq: np.ndarray, omega: float, v: np.ndarray) -> float:
    """A size of the response for the branch's scales: for a friction system the
    amplitude at which the critical mode's sliding velocity would reach zero
    (|d vr / d eps| eps = sliding speed), else max(|z_eq|, 1)."""
    if family.margin is not None:
        base = family.margin(z_eq[None, :], p)
        states = z_eq[None, :] + np.real(np.outer(np.exp(1j * np.linspace(0, 2 * np.pi, 64)), v))
        swing = family.margin(states, p) - base  # the rise of max vr at unit amplitude
        if base < 0 and swing > 0:
            return float(-base / swing)
    return float(max(np.max(np.abs(z_eq)), 1.0))


def steady_branch(problem, name: str, values: np.ndarray, *, fixed: Mapping[str, float] | None = None,
                  coordinate: str | None = None) -> xr.Dataset:  # fmt: skip
    """Steady sliding along ``values`` of ``name``: the ``coordinate``'s steady value, the
    largest real part of the eigenvalues and the stability verdict (for the diagram)."""
    fixed = dict(fixed or {})
    system = problem.system
    r = system.state_names.index(coordinate or system.state_names[0])
    response, growth = [], []
    for x in values:
        J, z, _ = problem.linearise({**fixed, name: float(x)})
        response.append(float(z[r]))
        growth.append(float(np.max(np.linalg.eigvals(J).real)))
    growth = np.array(growth)
    return xr.Dataset(
        {"steady_response": ("steady_point", response, {"units": system.state_units[r],
                                                        "long_name": f"{system.state_names[r]} at steady sliding"}),
         "steady_max_real": ("steady_point", growth, {"units": system.rate_unit, "long_name": "largest real part of the eigenvalues"}),
         "steady_stable": ("steady_point", (growth < 0).astype(np.int8), {"long_name": "steady sliding stable (1)"})},
        coords={"steady_value": ("steady_point", np.asarray(values, float), {"units": problem.unit(name), "long_name": name})},
    )  # fmt: skip


def cycle_flows(problem, treatment: str = "auto"):
    """The flows the cycles of ``problem``'s system are continued on (by ``brakevib
    continuation`` too): (smooth flow, event-driven flow or None). A system with friction contacts and a
    law with its jump at vr = 0 (every treatment but tanh) follows its smooth cycles with
    every contact held sliding (:class:`~brakevib.periodic.SlidingFlow`: past grazing they
    are virtual, so grazing can be located) and its stick-slip cycles event-driven; any
    other system its smooth flow only."""
    system = problem.system
    if system.contacts is not None and treatment != "tanh":
        return SlidingFlow(system), EventFlow(system.contacts, rtol=1e-10, atol=1e-13)
    if system.contacts is not None:
        return SmoothFlow(system, max_evaluations=60_000), None
    return SmoothFlow(system), None


def continuation_settings(hopf: float, low: float, high: float, max_points: int = 60, step: float = 0.05):
    """The :class:`~brakevib.periodic.ContinuationSettings` of a branch from the Hopf point
    ``hopf`` kept in [low, high], as ``brakevib continuation`` takes them: the parameter's
    scale 5 % of the Hopf value (the default at zero), so that a branch reaches grazing in
    tens of points."""
    return ContinuationSettings(step=step, max_step=max(step, 0.5), max_points=max_points, bounds=(low, high),
                                parameter_scale=0.05 * abs(hopf) or None)  # fmt: skip
