"""One run of the disc brake: parameters in, a labelled ``xarray.Dataset`` out."""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np
import xarray as xr

from .errors import ParameterError
from .integrate import DEFAULT_BOUND, check_step, integrate
from .model.brake import BRAKE, STATE_NAMES, pack, relative_velocities, steady_sliding
from .model.friction import FrictionLaw
from .model.parameters import BrakeParameters
from .results import trajectory_dataset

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
    for name, value in (perturbation or {}).items():
        if name not in STATE_NAMES:
            raise ParameterError(f"cannot perturb {name!r}: states are {', '.join(STATE_NAMES)}")
        z0[STATE_NAMES.index(name)] += float(value)
    return z0


def representative_states(params: BrakeParameters, friction: FrictionLaw) -> list[np.ndarray]:
    """States a run visits, for the step-size check: steady sliding, and both pads
    sticking (vr = 0), where a regularised law is stiffest."""
    sliding = steady_sliding(params, friction)
    sticking = sliding.copy()
    sticking[6] = sticking[10] = params.speed
    return [sliding, sticking]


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
    rtol: float = 1e-10,
    atol: float = 1e-13,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
) -> xr.Dataset:
    """Simulate the brake for ``duration`` s (fixed-step RK4 of ``dt`` s by default).

    Output is sampled at ``sample_rate`` Hz (rounded to a whole number of steps). Returns
    a Dataset with the 12 states, the sliding velocities ``vr1``/``vr3`` and every
    parameter, the friction law, formulation, method and step in ``attrs``.
    """
    params = params or BrakeParameters()
    law = FrictionLaw.named(friction) if isinstance(friction, str) else friction
    p = pack(params, law, formulation)
    z0 = initial_state(params, initial, perturbation, law)
    if method == "rk4":
        check_step(BRAKE, p, representative_states(params, law), dt)
    traj = integrate(BRAKE, p, z0, duration, dt=dt, sample_rate=sample_rate, method=method, rtol=rtol, atol=atol,
                     bound=bound, progress=progress)  # fmt: skip
    attrs = dict(params.model_dump())
    attrs.update(
        speed_kmh=params.speed * 3.6,
        friction_law=law.kind,
        eps=law.eps,
        formulation=formulation,
        initial_state=initial,
        perturbation=dict(perturbation or {}),
    )
    if method == "dop853":
        attrs.update(rtol=rtol, atol=atol)
    ds = trajectory_dataset(BRAKE, traj, attrs)
    vr1, vr3 = relative_velocities(traj.states, params.speed)
    for name, vr, pad in (("vr1", vr1, "fixed pad"), ("vr3", vr3, "movable pad")):
        ds[name] = ("time", vr, {"units": "m/s", "long_name": f"sliding velocity of the {pad} on the disc"})
    return ds


def parameters_of(ds: xr.Dataset) -> BrakeParameters:
    """The parameters a run was made with, read back from its attributes."""
    return BrakeParameters.create(**{k: float(ds.attrs[k]) for k in BrakeParameters.model_fields})
