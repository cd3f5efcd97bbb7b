"""One run of any system (:func:`simulate_system`; the disc brake's :func:`simulate`, the
belt's :func:`simulate_belt`): parameters in, a labelled ``xarray.Dataset`` out.

The friction treatment picks the integrator (:func:`integration_of`): ``auto`` (the
default) fixed-step RK4 with the contacts' modes and located stick-slip switches
(:func:`~brakevib.integrate.switching.run_switching`), ``sgn`` and ``tanh`` fixed-step
RK4 of the right-hand side as written (or the DOP853 reference), ``event`` the
event-driven stick-slip integrator of :mod:`brakevib.stickslip`, whose Dataset also holds
the transitions (dimension ``transition``), the located extrema of the observed
coordinate (``extremum``) and the energy books (``attrs["energy_books"]``, J).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Callable, Iterator, Mapping

import numpy as np
import xarray as xr

from .errors import ParameterError
from .integrate import DEFAULT_BOUND, Trajectory, check_step, integrate, output_grid, rk4_blocks
from .model.belt import BELT, belt_equilibrium
from .model.brake import BRAKE, STATE_NAMES, pack, steady_sliding
from .model.contacts import STICK, ContactSystem, Integration, integration_of
from .model.friction import DEFAULT_TREATMENT, FrictionLaw
from .model.parameters import BrakeParameters
from .model.speed_profile import SpeedProfile
from .model.system import System
from .results import require_memory, trajectory_dataset

INITIAL_STATES = ("rest", "steady")
def initial_state(
    params: BrakeParameters,
    initial: str = "rest",
    perturbation: Mapping[str, float] | None = None,
    friction: FrictionLaw | None = None,
) -> np.ndarray:
    """The 12-state start: ``rest`` (undeformed, at rest) or ``steady`` (steady sliding),
    plus ``perturbation`` added by state name (e.g. ``{"dx1": 0.01}``, SI)."""
    if initial == "rest":
        z0 = np.zeros(12)
    elif initial == "steady":
        z0 = steady_sliding(params, friction)
    else:
        raise ParameterError(f"unknown initial state {initial!r}; known: {', '.join(INITIAL_STATES)}")
    return _perturbed(z0, STATE_NAMES, perturbation)


def _perturbed(z0: np.ndarray, names, perturbation) -> np.ndarray:
    for name, value in (perturbation or {}).items():
        if name not in names:
            raise ParameterError(f"cannot perturb {name!r}: states are {', '.join(names)}")
        z0[list(names).index(name)] += float(value)
    return z0


def representative_states(params: BrakeParameters, friction: FrictionLaw) -> list[np.ndarray]:
    """States a run visits, for the step-size check: steady sliding, and both pads
    sticking (vr = 0), where a regularised law is stiffest."""
    sliding = steady_sliding(params, friction)
    sticking = sliding.copy()
    sticking[6] = sticking[10] = params.speed
    return [sliding, sticking]


def _law(friction: FrictionLaw | str) -> FrictionLaw:
    return FrictionLaw.named(friction) if isinstance(friction, str) else friction


def event_dataset(cs: ContactSystem, run, attrs: dict) -> xr.Dataset:
    """The Dataset of an event-driven run (:class:`~brakevib.stickslip.StickSlipRun`)."""
    system = cs.system
    traj = Trajectory(times=run.times, states=run.states, method="event", dt=None,
                      sample_interval=float(run.times[1] - run.times[0]) if run.times.size > 1 else math.nan)  # fmt: skip
    ds = trajectory_dataset(system, traj, attrs)
    for j, name in enumerate(cs.contact_names):
        ds[f"stick_{name}"] = ("time", (run.modes[:, j] == STICK).astype(np.int8),
                               {"units": "", "long_name": f"1 while the {name} contact sticks"})  # fmt: skip
    tr = run.transitions
    nc, dim = cs.contacts, cs.dimension
    ds = ds.assign_coords(state=("state", list(system.state_names)), contact=("contact", list(cs.contact_names)))
    ds["transition_time"] = ("transition", np.array([t.time for t in tr]), {"units": system.time_unit, "long_name": "transition time"})
    ds["transition_contact"] = ("transition", np.array([t.contact for t in tr], dtype=np.int64),
                                {"long_name": "index of the contact that switched"})  # fmt: skip
    ds["transition_mode_before"] = (("transition", "contact"), np.array([t.before for t in tr], dtype=np.int64).reshape(-1, nc),
                                    {"long_name": "contact modes before (-1/+1 slip, 0 stick)"})  # fmt: skip
    ds["transition_mode_after"] = (("transition", "contact"), np.array([t.after for t in tr], dtype=np.int64).reshape(-1, nc),
                                   {"long_name": "contact modes after (-1/+1 slip, 0 stick)"})  # fmt: skip
    ds["transition_state"] = (("transition", "state"), np.array([t.state for t in tr]).reshape(-1, dim),
                              {"long_name": "state at the transition"})  # fmt: skip
    observed = system.state_names[cs.observed]
    ds["extremum_time"] = ("extremum", run.extrema_times, {"units": system.time_unit, "long_name": f"time of an extremum of {observed}"})
    ds["extremum_value"] = ("extremum", run.extrema_values, {"units": system.state_units[cs.observed],
                                                             "long_name": f"extremum of {observed}"})  # fmt: skip
    ds.attrs["energy_books"] = dict(run.books)
    ds.attrs["transitions"] = len(tr)
    ds.attrs["steps"] = run.stats["steps"]
    ds.attrs["observed"] = observed
    return ds


def simulate_system(
    system: System,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    duration: float,
    dt: float,
    sample_rate: float | None = None,
    event_driven: bool = False,
    switching: bool = False,
    method: str = "rk4",
    rtol: float = 1e-10,
    atol: float = 1e-13,
    bound: float = DEFAULT_BOUND,
    attrs: Mapping | None = None,
    progress: Callable[[float], None] | None = None,
    states: list[np.ndarray] | None = None,
) -> xr.Dataset:
    """One run of any ``system`` from ``z0`` at ``p`` for ``duration`` (its time unit):
    fixed-step RK4 of ``dt`` (or ``method="dop853"``, or the stiff ``"adaptive"``, at
    ``rtol``/``atol``, sampled on the grid of ``dt``), with ``switching`` fixed-step RK4
    of ``dt`` with the contacts' modes (switches located in the step), or with
    ``event_driven`` the event-driven stick-slip integrator on the system's contacts
    (adaptive, ``dt`` not used). Output sampled at ``sample_rate`` (per time unit; None:
    every step). The Dataset holds the states, what the system records beside them
    (:meth:`~brakevib.model.system.System.record`: sliding velocities...) and ``attrs``.
    RK4's step is checked at ``states`` (:func:`fixed_step_run`).

    The record is held in memory whole, so a run whose record would not fit is refused
    before it starts (:func:`~brakevib.results.require_memory`); a long RK4 run streams
    in bounded memory through :func:`fixed_step_run` and :func:`brakevib.record.record_run`.
    """
    recorded = system.record(p)
    attrs = {**dict(attrs or {}), **recorded.attrs}
    extra = len(recorded.derived(np.zeros(1), np.asarray(z0, dtype=float)[None])) if recorded.derived else 0
    if event_driven:
        from .stickslip import integrate_events

        cs = system.contacts
        if cs is None:
            raise ParameterError(f"the event-driven treatment needs contacts: {system.name} has none")
        interval = 1.0 / sample_rate if sample_rate is not None else dt
        _require_record(system, duration, interval, extra + len(cs.contact_names))
        run = integrate_events(cs, p, z0, duration, sample_interval=interval, rtol=rtol, atol=atol, books=True,
                               breakpoints=list(recorded.breakpoints), bound=bound, progress=progress)  # fmt: skip
        attrs.update(rtol=rtol, atol=atol)
        ds = event_dataset(cs, run, attrs)
    elif method == "rk4" or switching:
        return fixed_step_run(system, p, z0, duration=duration, dt=dt, sample_rate=sample_rate, bound=bound,
                              attrs=attrs, states=states, switching=switching).collect(progress)  # fmt: skip
    else:
        _require_record(system, duration, output_grid(duration, dt, sample_rate)[1] * dt, extra)
        traj = integrate(system, p, z0, duration, dt=dt, sample_rate=sample_rate, method=method, rtol=rtol,
                         atol=atol, bound=bound, progress=progress)  # fmt: skip
        if method in ("dop853", "adaptive"):
            attrs.update(rtol=rtol, atol=atol)
        ds = trajectory_dataset(system, traj, attrs)
    return _with_derived(ds, system, recorded.derived) if recorded.derived else ds


def fixed_step_run(
    system: System,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    duration: float,
    dt: float,
    sample_rate: float | None = None,
    bound: float = DEFAULT_BOUND,
    attrs: Mapping | None = None,
    states: list[np.ndarray] | None = None,
    switching: bool = False,
) -> FixedStepRun:
    """The fixed-step RK4 run :func:`simulate_system` makes, set up and its step checked
    (:func:`~brakevib.integrate.check_step` at ``states``, default those a run visits:
    the start, the steady state and the starts far from it) but not started: stream its
    record with :meth:`FixedStepRun.blocks`, or collect it with :meth:`FixedStepRun.collect`.
    ``switching``: with the system's contact modes, each switch located in its step."""
    output_grid(duration, dt, sample_rate)
    if switching and system.contacts is None:
        raise ParameterError(f"switching contact modes needs contacts: {system.name} has none")
    check_step(system, p, visited_states(system, p, z0) if states is None else states, dt)
    recorded = system.record(p)
    attrs = {**dict(attrs or {}), **recorded.attrs}
    if switching:
        attrs["integrator"] = "rk4 with located stick-slip switches"
    return FixedStepRun(system, p, np.asarray(z0, dtype=float), duration, dt, sample_rate, bound, attrs,
                        recorded.derived or _nothing, switching)  # fmt: skip


def _nothing(t, states) -> dict:
    return {}


def visited_states(system: System, p: np.ndarray, z0: np.ndarray) -> list[np.ndarray]:
    """States a run visits, for the step-size check (:func:`~brakevib.integrate.check_step`):
    the start, the steady state and the starts far from it (sticking contacts, where a
    regularised law is stiffest), where the system has them."""
    from .errors import BrakevibError

    states = [np.asarray(z0, dtype=float)]
    try:
        steady = np.array(system.steady_state(p), dtype=float)
    except BrakevibError:  # no steady state to speak of (a braking stop, a singular one)
        return states
    states.append(steady)
    if system.far_states is not None:
        states.extend(np.asarray(z, dtype=float) for z in system.far_states(p, steady))
    return states


def simulate(
    params: BrakeParameters | None = None,
    *,
    duration: float = 0.5,
    dt: float = 1e-5,
    sample_rate: float | None = 20_000.0,
    friction: FrictionLaw | str = DEFAULT_TREATMENT,
    formulation: str = "consistent",
    initial: str = "rest",
    perturbation: Mapping[str, float] | None = None,
    method: str = "rk4",
    deceleration: float = 0.0,
    speed_profile: SpeedProfile | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-13,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
) -> xr.Dataset:
    """Simulate the brake for ``duration`` s (:func:`simulate_system` of :data:`BRAKE`).

    ``auto`` (the default): fixed-step RK4 of ``dt`` s with the pads' stick-slip switches
    located in the step (:func:`integration_of`: sgn as written for the printed
    formulation); ``sgn``/``tanh`` treatments: fixed-step RK4 of ``dt`` s (or
    ``method="dop853"``);
    ``event``: event-driven stick-slip (adaptive DOP853 at ``rtol``/``atol``, ``dt`` is
    not used). Output is sampled at ``sample_rate`` Hz (RK4: rounded to a whole number of
    steps). ``deceleration`` [m/s^2] > 0 makes it a braking stop: the disc speed falls
    from ``params.speed`` to rest at ``attrs["stop_time_s"]``; a ``speed_profile``
    (:class:`~brakevib.model.speed_profile.SpeedProfile`) makes it follow that profile
    instead (``params.speed`` is then its speed at t = 0). Returns a Dataset with the
    12 states, the sliding velocities ``vr1``/``vr3``, the disc speed and every parameter,
    the friction law, treatment, formulation, method and step in ``attrs``.
    """
    params, law, p, z0, attrs = _brake_setup(params, friction, formulation, initial, perturbation, deceleration,
                                             speed_profile)  # fmt: skip
    how = _integration(BRAKE, p, law, method)
    return simulate_system(BRAKE, p, z0, duration=duration, dt=dt, sample_rate=sample_rate,
                           event_driven=how.event_driven, switching=how.switching, method=method, rtol=rtol, atol=atol,
                           bound=bound, attrs=attrs, progress=progress,
                           states=representative_states(params, law))  # fmt: skip


def brake_run(
    params: BrakeParameters | None = None,
    *,
    duration: float = 0.5,
    dt: float = 1e-5,
    sample_rate: float | None = 20_000.0,
    friction: FrictionLaw | str = DEFAULT_TREATMENT,
    formulation: str = "consistent",
    initial: str = "rest",
    perturbation: Mapping[str, float] | None = None,
    deceleration: float = 0.0,
    speed_profile: SpeedProfile | None = None,
    bound: float = DEFAULT_BOUND,
) -> FixedStepRun:
    """The fixed-step RK4 run :func:`simulate` makes with these settings (an ``auto``,
    ``sgn`` or ``tanh`` treatment), set up and its step checked but not started
    (:func:`fixed_step_run` of :data:`BRAKE`)."""
    params, law, p, z0, attrs = _brake_setup(params, friction, formulation, initial, perturbation, deceleration,
                                             speed_profile)  # fmt: skip
    if law.event_driven:
        raise ParameterError(f"the {law.treatment} treatment is event-driven, not a fixed-step run")
    return fixed_step_run(BRAKE, p, z0, duration=duration, dt=dt, sample_rate=sample_rate, bound=bound, attrs=attrs,
                          states=representative_states(params, law),
                          switching=integration_of(BRAKE, p, law).switching)  # fmt: skip


def _integration(system: System, p: np.ndarray, law: FrictionLaw, method: str) -> Integration:
    """:func:`integration_of`, where ``method`` asks for the DOP853 reference of the
    right-hand side as written: that, for ``auto`` (one integrator per run)."""
    if law.switching and method != "rk4":
        return Integration("smooth")
    return integration_of(system, p, law)


def _brake_setup(params, friction, formulation, initial, perturbation, deceleration, speed_profile):
    params = params or BrakeParameters()
    if speed_profile is not None:
        params = params.with_(speed=speed_profile.initial_speed)
    law = _law(friction)
    p = pack(params, law, formulation, deceleration, speed_profile)
    z0 = initial_state(params, initial, perturbation, law)
    attrs = dict(params.model_dump())
    attrs.update(speed_kmh=params.speed * 3.6, **law.describe(), formulation=formulation, initial_state=initial,
                 perturbation=json.dumps(dict(perturbation or {})), deceleration=deceleration)  # fmt: skip
    return params, law, p, z0, attrs


def _with_derived(ds: xr.Dataset, system: System, derived: Callable) -> xr.Dataset:
    states = np.stack([ds[n].values for n in system.state_names], axis=-1)
    for name, (values, attrs) in derived(ds["time"].values, states).items():
        ds[name] = ("time", values, attrs)
    return ds


STREAM_REMEDY = "lower --sample-rate, shorten --duration, or stream the record to a file (-o FILE)"
HELD_REMEDY = "lower --sample-rate or shorten --duration (only fixed-step rk4 runs stream to a file)"


def _require_record(system: System, duration: float, interval: float, extra: int) -> None:
    """Refuse a run (event-driven, DOP853) whose record, held in memory whole, would not
    fit (see :func:`~brakevib.results.require_memory`)."""
    if interval > 0 and math.isfinite(duration / interval) and duration > 0:
        require_memory(int(duration / interval) + 1, 1 + system.dimension + extra, HELD_REMEDY)


@dataclass(frozen=True)
class FixedStepRun:
    """A fixed-step RK4 run of a system, set up but not started.

    It knows before it starts what it will record (:attr:`samples` rows of the time, the
    states and the ``derived`` variables, with ``attrs``), so that a caller can check the
    room the record needs; :meth:`blocks` integrates it one segment at a time in bounded
    memory, :meth:`collect` in one piece. Both give the same record bit for bit.
    """

    system: System
    p: np.ndarray
    z0: np.ndarray
    duration: float
    dt: float
    sample_rate: float | None
    bound: float
    attrs: dict
    derived: Callable
    """(times, states) -> {name: (values, attrs)}: variables computed from the states."""
    switching: bool = False
    """With the contacts' modes (:func:`~brakevib.integrate.switching.run_switching`)."""
    transitions: list = field(default_factory=list, compare=False, repr=False)
    """The stick-slip transitions of a switching run, filled as it runs."""

    @property
    def samples(self) -> int:
        """Rows of the record, t = 0 included."""
        return output_grid(self.duration, self.dt, self.sample_rate)[0] + 1

    @property
    def steps(self) -> int:
        n_out, every = output_grid(self.duration, self.dt, self.sample_rate)
        return n_out * every

    @property
    def sample_interval(self) -> float:
        """Time between records [s]."""
        return output_grid(self.duration, self.dt, self.sample_rate)[1] * self.dt

    @property
    def variables(self) -> int:
        """Columns of the record: the time, the states and the derived variables."""
        return 1 + self.system.dimension + len(self.derived(np.zeros(1), self.z0[None]))

    def dataset(self, times: np.ndarray, states: np.ndarray) -> xr.Dataset:
        """The Dataset of the record rows ``times`` (n,) [s], ``states`` (n, dimension)."""
        traj = Trajectory(times=times, states=states, method="rk4", dt=self.dt, sample_interval=self.sample_interval)
        attrs = self.attrs if not self.switching else {**self.attrs, "transitions": len(self.transitions)}
        ds = trajectory_dataset(self.system, traj, attrs)
        for name, (values, attrs) in self.derived(times, states).items():
            ds[name] = ("time", values, attrs)
        return ds

    def blocks(self, progress: Callable[[float], None] | None = None) -> Iterator[xr.Dataset]:
        """The record as Datasets of consecutive rows (first the row at t = 0, then
        segments of about 2e5 steps). Their arrays are reused for the next block: copy
        what you keep."""
        for times, states in self._rows(progress):
            yield self.dataset(times, states)

    def _rows(self, progress):
        if not self.switching:
            return rk4_blocks(self.system, self.p, self.z0, self.duration, dt=self.dt, sample_rate=self.sample_rate,
                              bound=self.bound, progress=progress)  # fmt: skip
        return self._switching_rows(progress)

    def _switching_rows(self, progress):
        """The rows of :meth:`_rows` with contact modes: segments of about 2e5 steps, each
        continued from the time, state and modes the one before ended in."""
        from .integrate.switching import run_switching

        n_out, every = output_grid(self.duration, self.dt, self.sample_rate)
        self.transitions.clear()
        yield np.zeros(1), self.z0[None].copy()
        z, modes, row = self.z0, None, 0
        rows_per_segment = max(1, 200_000 // every)
        while row < n_out:
            rows = min(rows_per_segment, n_out - row)
            run = run_switching(self.system, self.p, z, dt=self.dt, n_steps=rows * every, t0=row * every * self.dt,
                                every=every, modes0=modes, bound=self.bound)  # fmt: skip
            start = run.states.shape[0] - rows  # 1 where the samples hold the segment's start
            self.transitions.extend(run.transitions)
            z, modes, row = run.final_state, run.final_modes, row + rows
            if progress:
                progress(row / n_out)
            yield np.asarray(run.times[start:]), np.asarray(run.states[start:])

    def collect(self, progress: Callable[[float], None] | None = None) -> xr.Dataset:
        """The whole record in memory, refused up front where it would not fit
        (:func:`~brakevib.results.require_memory`)."""
        require_memory(self.samples, self.variables, STREAM_REMEDY)
        if self.switching:
            rows = [(t.copy(), z.copy()) for t, z in self._rows(progress)]
            return self.dataset(np.concatenate([t for t, _ in rows]), np.concatenate([z for _, z in rows]))
        traj = integrate(self.system, self.p, self.z0, self.duration, dt=self.dt, sample_rate=self.sample_rate,
                         bound=self.bound, progress=progress)  # fmt: skip
        return self.dataset(traj.times, traj.states)


def belt_vector(values: Mapping[str, float] | None, friction: FrictionLaw) -> np.ndarray:
    """The belt's parameter vector: ``values`` by name over the defaults, the law's code,
    eps and delta (``delta`` in ``values`` wins over the law's); the belt's builder
    (:func:`brakevib.model.belt.belt_build`)."""
    return BELT.vector(values, friction=friction)


def simulate_belt(
    values: Mapping[str, float] | None = None,
    *,
    duration: float = 300.0,
    dt: float = 1e-3,
    sample_rate: float | None = 100.0,
    friction: FrictionLaw | str = DEFAULT_TREATMENT,
    initial: Mapping[str, float] | None = None,
    method: str = "rk4",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
) -> xr.Dataset:
    """Simulate the belt oscillator (:mod:`brakevib.model.belt`) from rest (plus
    ``initial`` by state name, q and dq). Treatments as in :func:`simulate`."""
    law = _law(friction)
    p = belt_vector(values, law)
    z0 = _perturbed(np.zeros(2), BELT.state_names, initial)
    attrs = {**run_attrs(BELT, p, law), "initial_state": json.dumps(dict(initial or {}))}
    # sliding at steady state, and sticking (vr = 0), where tanh is stiffest
    sticking = np.array([0.0, p[BELT.parameter_names.index("belt_speed")]])
    how = _integration(BELT, p, law, method)
    return simulate_system(BELT, p, z0, duration=duration, dt=dt, sample_rate=sample_rate,
                           event_driven=how.event_driven, switching=how.switching, method=method, rtol=rtol, atol=atol,
                           bound=bound, attrs=attrs, progress=progress,
                           states=[belt_equilibrium(p), sticking])  # fmt: skip


def packed_law(system: System, p: np.ndarray, law: FrictionLaw) -> FrictionLaw:
    """``law`` with the law family ``p`` packs (its ``friction_law`` code): a model whose
    contacts keep laws of their own (a matrix model's file) runs them, not the default
    law the options left unchosen."""
    from .model.friction import law_name_of_code

    name = law_name_of_code(int(p[system.parameter_names.index("friction_law")]))
    return law if name == law.law else law.model_copy(update={"law": name})


def run_parameters(system: System, p: np.ndarray, law: FrictionLaw | None = None,
                   formulation: str | None = None) -> dict:  # fmt: skip
    """What a command reports of a parameter vector: every packed parameter by name
    (SI), except the friction law's codes (its names instead: ``friction_law``,
    ``friction_model``, ``eps``, ``delta``) and the formulation's (its name); each
    quantity read in a user unit also in that unit (``speed_kmh``)."""
    out: dict = {}
    coded = {"friction_law", "formulation"}
    for name, value in zip(system.parameter_names, map(float, p)):
        if name not in coded:
            out[name] = value
    for q in system.quantities:
        if q.user_unit not in (None, q.unit) and q.name in out:
            out[f"{q.name}_{q.user_unit.replace('/', '')}"] = q.from_si(out[q.name])
    if law is not None and "friction_law" in system.parameter_names:
        law = packed_law(system, p, law)
        out.update(friction_law=law.kind, friction_model=law.treatment, eps=law.eps)
    elif law is not None:  # a friction of the system's own: only its treatment was chosen
        out["friction_model"] = law.treatment
    elif "friction_law" in system.parameter_names:
        out["friction_law"] = float(p[system.parameter_names.index("friction_law")])
    if formulation is not None:
        out["formulation"] = formulation
    return out


def run_attrs(system: System, p: np.ndarray, law: FrictionLaw | None = None, formulation: str | None = None) -> dict:
    """The attributes of a run's Dataset: its parameters by name, the friction law by name
    (:meth:`~brakevib.model.friction.FrictionLaw.describe`), the formulation, and each
    parameter's unit as ``NAME_unit``."""
    attrs = run_parameters(system, p, law, formulation)
    if law is not None and "friction_law" in system.parameter_names:
        attrs.update(packed_law(system, p, law).describe())
    for name in list(attrs):
        unit = system.parameter_unit(name)
        if unit:
            attrs[f"{name}_unit"] = unit
    return attrs


def parameters_of(ds: xr.Dataset) -> BrakeParameters:
    """The parameters a run was made with, read back from its attributes."""
    return BrakeParameters.create(**{k: float(ds.attrs[k]) for k in BrakeParameters.model_fields})
