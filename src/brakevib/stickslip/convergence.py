"""Regime coverage: on a stick-slip limit cycle the event-driven treatment, ``sgn`` with
shrinking fixed steps and ``tanh`` with shrinking eps converge to the same cycle.

The event-driven cycle is the reference (its period and amplitude located on transitions
and interpolated extrema, to root-finding precision). ``sgn`` runs fixed-step RK4 (the
paper's method); its chatter at vr = 0 makes the cycle jitter, so it is compared in the
mean over the last cycles, with the spread reported. ``tanh`` runs the adaptive DOP853 of
the event integrator without events (smooth, stiff as eps -> 0). The orders are the
least-squares slopes of log |error| against log dt or log eps.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import xarray as xr

from ..errors import BrakevibError
from ..integrate import integrate
from ..model.contacts import ContactSystem
from ..model.friction import FrictionLaw
from .cycle import final_cycle, sampled_cycle_statistics
from ..integrate.event import integrate_events


SPREAD = {"period_s": "period_spread_s", "amplitude": "amplitude_spread"}


def fitted_order(steps: Sequence[float], errors: Sequence[float]) -> float:
    """Slope of log |error| against log step (least squares)."""
    steps, errors = np.asarray(steps, float), np.abs(np.asarray(errors, float))
    return float(np.polyfit(np.log(steps), np.log(errors), 1)[0])


def regime_convergence(
    cs: ContactSystem,
    p_of: callable,
    z0: np.ndarray,
    law: str,
    duration: float,
    *,
    dts: Sequence[float],
    epss: Sequence[float],
    tail: float = 1 / 3,
    cycles: int = 20,
    rtol: float = 1e-12,
    atol: float = 1e-16,
    tanh_rtol: float = 1e-8,
    tanh_atol: float = 1e-12,
    tanh_sample_interval: float | None = None,
) -> xr.Dataset:
    """Period and amplitude (of the contact system's observed coordinate) of the cycle
    reached from ``z0`` after ``duration``: event-driven (the reference), ``sgn`` RK4 at
    each of ``dts``, ``tanh`` at each of ``epss``; relative errors against the reference,
    orders in ``attrs``. ``p_of(friction)`` gives the parameter vector for a law."""
    event = FrictionLaw.of(law, "event")
    run = integrate_events(cs, p_of(event), z0, duration, rtol=rtol, atol=atol)
    ref = final_cycle(run, cs.observed)
    if ref["period_s"] is None:
        raise BrakevibError("the event-driven run ends on no stick-slip cycle: no reference to converge to")
    obs = cs.observed

    def stats(t, x):
        n = int(len(t) * tail)
        return sampled_cycle_statistics(t[-n:], x[-n:], cycles)

    rows = {"sgn": [], "tanh": []}
    for dt in dts:
        tr = integrate(cs.system, p_of(FrictionLaw.of(law, "sgn")), z0, duration, dt=dt)
        rows["sgn"].append(stats(tr.times, tr.states[:, obs]))
    for eps in epss:
        sample = tanh_sample_interval or duration / 2e5
        r = integrate_events(cs, p_of(FrictionLaw.of(law, "tanh", eps=eps)), z0, duration, smooth=True,
                             sample_interval=sample, rtol=tanh_rtol, atol=tanh_atol)  # fmt: skip
        rows["tanh"].append(stats(r.times, r.states[:, obs]))
    data = {}
    for name, dim, values in (("sgn", "dt", dts), ("tanh", "eps", epss)):
        for key, unit in (("period_s", "s"), ("amplitude", cs.system.state_units[obs])):
            got = np.array([np.nan if s[key] is None else s[key] for s in rows[name]])
            spread = np.array([np.nan if s[key] is None else s[SPREAD[key]] for s in rows[name]])
            label = key.replace("_s", "")
            data[f"{name}_{label}"] = (dim, got, {"units": unit, "long_name": f"{label} with {name}"})
            data[f"{name}_{label}_error"] = (dim, got / ref[key] - 1, {"units": "", "long_name": f"relative error of the {label}, {name}"})
            data[f"{name}_{label}_spread"] = (dim, spread / ref[key], {"units": "", "long_name": f"cycle-to-cycle spread of the {label}, {name}, relative"})
    ds = xr.Dataset(data, coords={"dt": ("dt", np.asarray(dts, float), {"units": "s", "long_name": "RK4 step (sgn)"}),
                                  "eps": ("eps", np.asarray(epss, float), {"units": "m/s", "long_name": "tanh regularisation velocity"})})  # fmt: skip
    ds.attrs.update(reference_period_s=ref["period_s"], reference_amplitude=ref["amplitude"], friction_law=law,
                    observed=cs.system.state_names[obs], system=cs.name)  # fmt: skip
    for name, dim in (("sgn", "dt"), ("tanh", "eps")):
        for label in ("period", "amplitude"):
            err = ds[f"{name}_{label}_error"].values
            ok = np.isfinite(err) & (err != 0)
            if ok.sum() >= 2:
                ds.attrs[f"{name}_{label}_order"] = fitted_order(ds[dim].values[ok], err[ok])
    return ds
