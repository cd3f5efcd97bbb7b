"""The belt oscillator's stick-slip limit cycle by a piecewise solution, independent of the
event integrator: slip phases integrated by scipy's DOP853 at tight tolerance (plain
numpy right-hand side, its own event location), stick phases in closed form.

While the mass sticks, q' = v_belt and q = q_e + v_belt (t - t_e); the spring and damper
force k q + c v_belt grows until it reaches mu_s N at the release point
q_r = (mu_s N - c v_belt) / k. Every stick ends there, in the state (q_r, v_belt), so the
cycle is the slip phase from that state until q' = v_belt again (where it sticks, if the
holding force k q_e + c v_belt is within mu_s N) plus the stick phase back to q_r: period
T = T_slip + (q_r - q_e) / v_belt, no transient to wait for (Popp & Stelter, Phil. Trans.
R. Soc. A 332, 1990; Leine et al., Nonlinear Dyn. 16, 1998, for the cycle's structure).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import BrakevibError
from ..model.belt import C, DELTA, K, M, MU_M, MU_S, N, V, V_M, LAW
from ..model.friction import law_name_of_code


@dataclass(frozen=True)
class BeltCycle:
    """The stick-slip cycle: ``period`` and ``amplitude`` (half peak-to-peak of q), the
    phase durations, the release and stick-entry displacements and the extremes of q."""

    period: float
    amplitude: float
    slip_time: float
    stick_time: float
    release_q: float
    stick_q: float
    q_max: float
    q_min: float


def _mu_sliding_backwards(p: np.ndarray, vr: float) -> float:
    """mu for vr <= 0 (the belt drags the mass) for the law of ``p``."""
    law = law_name_of_code(int(p[LAW]))
    mu_s, mu_m = p[MU_S], p[MU_M]
    if law == "coulomb":
        return mu_m
    if law == "decaying":
        return mu_s / (1.0 + p[DELTA] * abs(vr))
    alpha = 1.5 * (mu_s - mu_m) / p[V_M]
    beta = 0.5 * (mu_s - mu_m) / p[V_M] ** 3
    return mu_s + alpha * vr - beta * vr**3


def belt_cycle(p: np.ndarray, rtol: float = 1e-12, atol: float = 1e-14) -> BeltCycle:
    """The stick-slip cycle of the belt with parameters ``p`` (any law; the mass lags the
    belt while it slides). Raises :class:`BrakevibError` if the slip phase does not end
    in a stick (no simple stick-slip cycle)."""
    m, c, k, normal, v = p[M], p[C], p[K], p[N], p[V]
    q_release = (p[MU_S] * normal - c * v) / k

    def slip(t, z):
        return [z[1], (normal * _mu_sliding_backwards(p, z[1] - v) - c * z[1] - k * z[0]) / m]

    def catches_belt(t, z):
        return z[1] - v

    catches_belt.terminal = True
    catches_belt.direction = 1.0

    def turns(t, z):
        return z[1]

    period_guess = 2 * np.pi * np.sqrt(m / k)
    sol = solve_ivp(slip, (0.0, 100.0 * period_guess), [q_release, v], method="DOP853", rtol=rtol, atol=atol,
                    events=(catches_belt, turns), dense_output=True)  # fmt: skip
    if sol.status != 1 or sol.t_events[0].size == 0:
        raise BrakevibError("the belt's slip phase did not end by catching the belt: no stick-slip cycle")
    t_slip = float(sol.t_events[0][0])
    q_stick = float(sol.y_events[0][0][0])
    if abs(k * q_stick + c * v) > p[MU_S] * normal:
        raise BrakevibError("the mass reaches the belt speed where it cannot stick: no simple stick-slip cycle")
    q_turns = [float(y[0]) for y in sol.y_events[1]]
    candidates = [q_release, q_stick] + q_turns
    t_stick = (q_release - q_stick) / v
    return BeltCycle(
        period=t_slip + t_stick, amplitude=0.5 * (max(candidates) - min(candidates)), slip_time=t_slip,
        stick_time=t_stick, release_q=q_release, stick_q=q_stick, q_max=max(candidates), q_min=min(candidates),
    )  # fmt: skip
