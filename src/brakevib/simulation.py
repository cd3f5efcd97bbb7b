"""One run of the disc brake (or the belt oscillator): parameters in, a labelled
``xarray.Dataset`` out.

The friction treatment picks the integrator: ``sgn`` and ``tanh`` run fixed-step RK4 (or
the DOP853 reference), ``event`` the event-driven stick-slip integrator of
:mod:`brakevib.stickslip`, whose Dataset also holds the transitions (dimension
``transition``), the located extrema of the observed coordinate (``extremum``) and the
energy books (``attrs["energy_books"]``, J).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Callable, Iterator, Mapping

import numpy as np
import xarray as xr

from .errors import ParameterError
from .integrate import DEFAULT_BOUND, Trajectory, check_step, integrate, output_grid, rk4_blocks
from .model.belt import BELT, BELT_CONTACTS, belt_equilibrium
from .model.belt import UNITS as BELT_UNITS
from .model.brake import BRAKE, BRAKE_CONTACTS, STATE_NAMES, disc_speeds, pack, speed_breakpoints, steady_sliding
from .model.brake import stop_time
from .model.contacts import STICK, ContactSystem
from .model.friction import FrictionLaw
from .model.parameters import BrakeParameters
from .model.speed_profile import SpeedProfile
from .model.system import System
from .results import require_memory, trajectory_dataset

INITIAL_STATES = ("rest", "steady")
SYSTEM_NAMES = ("brake", "belt")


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
    ds["transition_time"] = ("transition", np.array([t.time for t in tr]), {"units": "s", "long_name": "transition time"})
    ds["transition_contact"] = ("transition", np.array([t.contact for t in tr], dtype=np.int64),
                                {"long_name": "index of the contact that switched"})  # fmt: skip
    ds["transition_mode_before"] = (("transition", "contact"), np.array([t.before for t in tr], dtype=np.int64).reshape(-1, nc),
                                    {"long_name": "contact modes before (-1/+1 slip, 0 stick)"})  # fmt: skip
    ds["transition_mode_after"] = (("transition", "contact"), np.array([t.after for t in tr], dtype=np.int64).reshape(-1, nc),
                                   {"long_name": "contact modes after (-1/+1 slip, 0 stick)"})  # fmt: skip
    ds["transition_state"] = (("transition", "state"), np.array([t.state for t in tr]).reshape(-1, dim),
                              {"long_name": "state at the transition"})  # fmt: skip
    observed = system.state_names[cs.observed]
    ds["extremum_time"] = ("extremum", run.extrema_times, {"units": "s", "long_name": f"time of an extremum of {observed}"})
    ds["extremum_value"] = ("extremum", run.extrema_values, {"units": system.state_units[cs.observed],
                                                             "long_name": f"extremum of {observed}"})  # fmt: skip
    ds.attrs["energy_books"] = dict(run.books)
    ds.attrs["transitions"] = len(tr)
    ds.attrs["steps"] = run.stats["steps"]
    ds.attrs["observed"] = observed
    return ds


def simulate(
    params: BrakeParameters | None = None,
    *,
    duration: float = 0.5,
    dt: float = 1e-5,
    sample_rate: float | None = 20_000.0,
    friction: FrictionLaw | str = "sgn",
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
    """Simulate the brake for ``duration`` s.

    ``sgn``/``tanh`` treatments: fixed-step RK4 of ``dt`` s (or ``method="dop853"``);
    ``event``: event-driven stick-slip (adaptive DOP853 at ``rtol``/``atol``, ``dt`` is
    not used). Output is sampled at ``sample_rate`` Hz (RK4: rounded to a whole number of
    steps). ``deceleration`` [m/s^2] > 0 makes it a braking stop: the disc speed falls
    from ``params.speed`` to rest at ``attrs["stop_time_s"]``; a ``speed_profile``
    (:class:`~brakevib.model.speed_profile.SpeedProfile`) makes it follow that profile
    instead (``params.speed`` is then its speed at t = 0). Returns a Dataset with the
    12 states, the sliding velocities ``vr1``/``vr3``, the disc speed and every parameter,
    the friction law, treatment, formulation, method and step in ``attrs``.

    The record is held in memory whole, so a run whose record would not fit is refused
    before it starts (:func:`~brakevib.results.require_memory`); a long RK4 run streams
    in bounded memory through :func:`brake_run` and :func:`brakevib.record.record_run`.
    """
    params, law, p, z0, attrs = _brake_setup(params, friction, formulation, initial, perturbation, deceleration,
                                             speed_profile)  # fmt: skip
    if law.event_driven:
        from .stickslip import integrate_events

        interval = 1.0 / sample_rate if sample_rate is not None else dt
        _require_record(BRAKE, duration, interval, 3 + len(BRAKE_CONTACTS.contact_names))
        run = integrate_events(BRAKE_CONTACTS, p, z0, duration, sample_interval=interval, rtol=rtol, atol=atol,
                               books=True, breakpoints=speed_breakpoints(p), bound=bound,
                               progress=progress)  # fmt: skip
        attrs.update(rtol=rtol, atol=atol)
        return _with_derived(event_dataset(BRAKE_CONTACTS, run, attrs), BRAKE, _brake_derived(p))
    if method == "rk4":
        run = _brake_run(params, law, p, z0, attrs, duration, dt, sample_rate, bound)
        return run.collect(progress)
    _require_record(BRAKE, duration, output_grid(duration, dt, sample_rate)[1] * dt, 3)
    traj = integrate(BRAKE, p, z0, duration, dt=dt, sample_rate=sample_rate, method=method, rtol=rtol, atol=atol,
                     bound=bound, progress=progress)  # fmt: skip
    if method == "dop853":
        attrs.update(rtol=rtol, atol=atol)
    return _with_derived(trajectory_dataset(BRAKE, traj, attrs), BRAKE, _brake_derived(p))


def brake_run(
    params: BrakeParameters | None = None,
    *,
    duration: float = 0.5,
    dt: float = 1e-5,
    sample_rate: float | None = 20_000.0,
    friction: FrictionLaw | str = "sgn",
    formulation: str = "consistent",
    initial: str = "rest",
    perturbation: Mapping[str, float] | None = None,
    deceleration: float = 0.0,
    speed_profile: SpeedProfile | None = None,
    bound: float = DEFAULT_BOUND,
) -> FixedStepRun:
    """The fixed-step RK4 run :func:`simulate` makes with these settings (a ``sgn`` or
    ``tanh`` treatment), set up and its step checked but not started: stream its record
    with :meth:`FixedStepRun.blocks`, or collect it with :meth:`FixedStepRun.collect`."""
    params, law, p, z0, attrs = _brake_setup(params, friction, formulation, initial, perturbation, deceleration,
                                             speed_profile)  # fmt: skip
    if law.event_driven:
        raise ParameterError(f"the {law.treatment} treatment is event-driven, not a fixed-step run")
    return _brake_run(params, law, p, z0, attrs, duration, dt, sample_rate, bound)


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
    if speed_profile is not None:
        attrs.update(speed_profile_time_s=speed_profile.times, speed_profile_speed_m_s=speed_profile.speeds)
    t_stop = stop_time(p)
    if math.isfinite(t_stop):
        attrs["stop_time_s"] = t_stop
    return params, law, p, z0, attrs


def _brake_run(params, law, p, z0, attrs, duration, dt, sample_rate, bound) -> FixedStepRun:
    output_grid(duration, dt, sample_rate)
    check_step(BRAKE, p, representative_states(params, law), dt)
    return FixedStepRun(BRAKE, p, z0, duration, dt, sample_rate, bound, attrs, _brake_derived(p))


def _brake_derived(p: np.ndarray) -> Callable:
    def derived(t, states):
        v = disc_speeds(np.ascontiguousarray(t, dtype=float), p)
        out = {"disc_speed": (v, {"units": "m/s", "long_name": "speed of the disc surface"})}
        for name, i, pad in (("vr1", 6, "fixed pad"), ("vr3", 10, "movable pad")):
            out[name] = (states[:, i] - v - states[:, 8],
                         {"units": "m/s", "long_name": f"sliding velocity of the {pad} on the disc"})  # fmt: skip
        return out

    return derived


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
        ds = trajectory_dataset(self.system, traj, self.attrs)
        for name, (values, attrs) in self.derived(times, states).items():
            ds[name] = ("time", values, attrs)
        return ds

    def blocks(self, progress: Callable[[float], None] | None = None) -> Iterator[xr.Dataset]:
        """The record as Datasets of consecutive rows (first the row at t = 0, then
        segments of about 2e5 steps). Their arrays are reused for the next block: copy
        what you keep."""
        for times, states in rk4_blocks(self.system, self.p, self.z0, self.duration, dt=self.dt,
                                        sample_rate=self.sample_rate, bound=self.bound, progress=progress):  # fmt: skip
            yield self.dataset(times, states)

    def collect(self, progress: Callable[[float], None] | None = None) -> xr.Dataset:
        """The whole record in memory, refused up front where it would not fit
        (:func:`~brakevib.results.require_memory`)."""
        require_memory(self.samples, self.variables, STREAM_REMEDY)
        traj = integrate(self.system, self.p, self.z0, self.duration, dt=self.dt, sample_rate=self.sample_rate,
                         bound=self.bound, progress=progress)  # fmt: skip
        return self.dataset(traj.times, traj.states)


def belt_vector(values: Mapping[str, float] | None, friction: FrictionLaw) -> np.ndarray:
    """The belt's parameter vector: ``values`` by name over the defaults, the law's code,
    eps and delta (``delta`` in ``values`` wins over the law's)."""
    values = dict(values or {})
    values.setdefault("delta", friction.delta)
    values.update(friction_law=friction.code, eps=friction.eps)
    p = BELT.pack(values)
    for name in ("m", "k"):
        if not p[BELT.parameter_names.index(name)] > 0:
            raise ParameterError(f"{name} = {p[BELT.parameter_names.index(name)]!r}: must be positive")
    for name in ("c", "N", "mu_s", "mu_m", "delta"):
        if not p[BELT.parameter_names.index(name)] >= 0:
            raise ParameterError(f"{name} = {p[BELT.parameter_names.index(name)]!r}: must not be negative")
    return p


def simulate_belt(
    values: Mapping[str, float] | None = None,
    *,
    duration: float = 300.0,
    dt: float = 1e-3,
    sample_rate: float | None = 100.0,
    friction: FrictionLaw | str = "sgn",
    initial: Mapping[str, float] | None = None,
    method: str = "rk4",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
) -> xr.Dataset:
    """Simulate the belt oscillator (:mod:`brakevib.model.belt`) from rest (plus
    ``initial`` by state name, q and dq). Treatments as in :func:`simulate`."""
    law, p, z0, attrs = _belt_setup(values, friction, initial)
    if law.event_driven:
        from .stickslip import integrate_events

        interval = 1.0 / sample_rate if sample_rate is not None else dt
        _require_record(BELT, duration, interval, 2)
        run = integrate_events(BELT_CONTACTS, p, z0, duration, sample_interval=interval, rtol=rtol, atol=atol,
                               books=True, bound=bound, progress=progress)  # fmt: skip
        attrs.update(rtol=rtol, atol=atol)
        ds = event_dataset(BELT_CONTACTS, run, attrs)
    elif method == "rk4":
        ds = _belt_run(law, p, z0, attrs, duration, dt, sample_rate, bound).collect(progress)
    else:
        _require_record(BELT, duration, output_grid(duration, dt, sample_rate)[1] * dt, 1)
        traj = integrate(BELT, p, z0, duration, dt=dt, sample_rate=sample_rate, method=method, rtol=rtol, atol=atol,
                         bound=bound, progress=progress)  # fmt: skip
        ds = trajectory_dataset(BELT, traj, attrs)
    if "vr" not in ds:
        ds = _with_derived(ds, BELT, _belt_derived(p))
    return _with_units(ds)


def belt_run(
    values: Mapping[str, float] | None = None,
    *,
    duration: float = 300.0,
    dt: float = 1e-3,
    sample_rate: float | None = 100.0,
    friction: FrictionLaw | str = "sgn",
    initial: Mapping[str, float] | None = None,
    bound: float = DEFAULT_BOUND,
) -> FixedStepRun:
    """The fixed-step RK4 run :func:`simulate_belt` makes with these settings, set up but
    not started (as :func:`brake_run`)."""
    law, p, z0, attrs = _belt_setup(values, friction, initial)
    if law.event_driven:
        raise ParameterError(f"the {law.treatment} treatment is event-driven, not a fixed-step run")
    return _belt_run(law, p, z0, attrs, duration, dt, sample_rate, bound)


def _belt_setup(values, friction, initial):
    law = _law(friction)
    p = belt_vector(values, law)
    z0 = _perturbed(np.zeros(2), BELT.state_names, initial)
    attrs = {name: float(p[i]) for i, name in enumerate(BELT.parameter_names) if name not in ("friction_law", "eps", "delta")}
    attrs.update(**law.describe(), initial_state=dict(initial or {}))
    return law, p, z0, attrs


def _belt_run(law, p, z0, attrs, duration, dt, sample_rate, bound) -> FixedStepRun:
    output_grid(duration, dt, sample_rate)
    # sliding at steady state, and sticking (vr = 0), where tanh is stiffest
    sticking = np.array([0.0, p[BELT.parameter_names.index("belt_speed")]])
    check_step(BELT, p, [belt_equilibrium(p), sticking], dt)
    attrs = {**attrs, **{f"{name}_unit": unit for name, unit in BELT_UNITS.items() if name in attrs}}
    return FixedStepRun(BELT, p, z0, duration, dt, sample_rate, bound, attrs, _belt_derived(p))


def _belt_derived(p: np.ndarray) -> Callable:
    speed = p[BELT.parameter_names.index("belt_speed")]

    def derived(t, states):
        return {"vr": (states[:, 1] - speed, {"units": "m/s", "long_name": "sliding velocity of the mass on the belt"})}

    return derived


def _with_units(ds: xr.Dataset) -> xr.Dataset:
    for name, unit in BELT_UNITS.items():
        if name in ds.attrs:
            ds.attrs[f"{name}_unit"] = unit
    return ds


def parameters_of(ds: xr.Dataset) -> BrakeParameters:
    """The parameters a run was made with, read back from its attributes."""
    return BrakeParameters.create(**{k: float(ds.attrs[k]) for k in BrakeParameters.model_fields})
