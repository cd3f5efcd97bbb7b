"""Performance figures of the ensemble engine (``make bench``): a table on stdout and
``bench.json`` (plus ``work_precision.png``) in ``--out``. Nothing here passes or fails.

Measured, on the machine at hand:

1. single-trajectory RK4 (``integrate.rk4.rk4_segment``, the straightforward scalar numba
   loop, one thread) in RK4 steps per second;
2. the ensemble kernel's steps per second against the number of trajectories and threads;
3. a 201-value orbit (bifurcation) diagram, 1 s per value at dt = 1e-6 (2.01e8 steps),
   through the ``brakevib bifurcation`` command and through ``brake_bifurcation``;
4. floating-point operations per step counted from the kernel's compiled IR, and the
   achieved fraction of the machine's peak;
5. scipy ``solve_ivp`` (RK45, DOP853, LSODA) on the same stick-slip work at the accuracy
   of the ensemble's RK4, as time ratios; diffrax under ``jax.vmap`` where it installs;
6. peak memory of a sweep against its size and its duration;
7. a work-precision diagram (error against time per trajectory) for the brake sliding
   and in stick-slip;
8. start-up: the median wall time of a few commands (help, a short run) against
   ``python -c "import numpy"`` in the same run, and the cold compile time of the
   commands (an empty numba cache): ``--only startup`` runs just these.
9. peak memory (RSS) and wall time of ``brakevib simulate --duration 200 -o run.nc``
   (2e7 RK4 steps, its record streamed to the file); ``--only memory`` runs only this.
10. a regularised law: ``brakevib lyapunov`` of the tanh brake at 15 kN, which integrates
    adaptively (the stable RK4 step is 4.3e-8 s), against the fixed-step cost extrapolated
    from short RK4 runs; ``--only stiff`` runs only this.
11. the ``auto`` treatment on the ensemble engine (``run_ensemble(..., switching=True)``):
    lane-steps per second of a sliding sweep (6 kN) and of a stick-slip sweep (15 kN) of
    the same size and step, against today's ``sgn`` sliding sweep, and their ratios; the
    same with tangent Lyapunov exponents (``tangent_...``); one sliding trajectory by
    ``run_switching`` against plain ``sgn`` RK4 (process CPU time);
    ``--only switching`` runs only this.
12. a matrix model on the ensemble engine (``--model`` files, issue 15): a 50-dof model,
    64 trajectories x 1e5 RK4 steps, the SIMD kernel (``brakevib.ensemble.matrix``)
    against the same trajectories one at a time through the scalar kernel
    (``rk4_segment``), both in this run, process CPU time, as a ratio (target >= 5x);
    ``--only matrix-ensemble`` runs only this.
13. complex eigenvalue analysis of a matrix model over a map: the 60 x 51 pressure-speed
    stability map of a 200-dof model with its boundary traced (``stability_map``), wall
    and process CPU time (target < 30 s); two of its rows again, row by row
    (``stability.lowrank``) and from the dense eigenvalues point by point: the ratio of CPU
    times and how far apart they put the largest real part; ``--only matrix-cea`` runs only this.
14. basins of attraction on the brake's bistable band (issue 16): the issue's sweep, 41
    pressures 9000 ... 11000 N x 1000 disturbances (the brake's default sampler) x 1.5 s
    under ``auto`` (decaying law, delta = 0.05 s/m, 30 km/h), through
    :func:`brakevib.basins.run.basins`, wall and process CPU time (target < 5 minutes on
    2 cores) and the time of each pass; ``brakevib continuation --from-hopf`` timed apart;
    the brackets of the fold and the Hopf point the fractions give (stick-slip's first
    value, steady sliding's last) against continuation's values; ``--only basins`` runs
    only this (with ``--quick``: 100 disturbances per value).
15. squeal propensity at a point (``brakevib.uq``, issue 17): 1e5 samples of two
    uncertain parameters of the brake (the 12 x 12 CEA each) at 14 kN, 40 km/h, sampled,
    packed, their steady states, Jacobians and eigenvalues, the probability of instability
    and its interval; wall and process CPU time (target < 10 s); ``--only uq-point``.
16. the probability map: 60 x 51 pressure-speed points, 4096 samples each (12.5e6 CEA),
    wall and process CPU time (target < 10 minutes on 2 cores); ``--only uq-map``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from brakevib import BrakeParameters, FrictionLaw
from brakevib.ensemble import Reducer, run_ensemble
from brakevib.ensemble.run import available_threads
from brakevib.integrate.rk4 import rk4_segment
from brakevib.model.brake import BRAKE, STATE_NAMES, pack, steady_sliding

SGN = FrictionLaw.named("sgn")
SLIDING = BrakeParameters().with_(pressure=4000.0, speed=40 / 3.6)
STICK_SLIP = BrakeParameters().with_(pressure=15000.0, speed=5 / 3.6)
"""Steady sliding is unstable at 15 kN and 5 km/h: after ~2 s pad 1 sticks once a cycle."""


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def sliding_state(params=SLIDING):
    z = steady_sliding(params, SGN)
    z[6] += 0.01
    z[8] += 0.005
    return z


def stick_slip_state():
    """A state on the stick-slip cycle: 2 s after a kick of the disc from steady sliding."""
    p = pack(STICK_SLIP, SGN)
    z0 = steady_sliding(STICK_SLIP, SGN)
    z0[8] += 0.1
    res = run_ensemble(BRAKE, p[None], z0[None], 1e-6, 2_000_000)
    return p, res.final_state[0]


# -- 1, 2, 3: throughput -------------------------------------------------------------------


def bench_single(n_steps=2_000_000):
    p = pack(SLIDING, SGN)
    out = np.empty((1, 12))

    def run():
        z = sliding_state()
        rk4_segment(BRAKE.rhs, z, p, 0.0, 1e-6, 1, n_steps, out, 1e3)

    run()
    seconds = best_of(run)
    return {"steps": n_steps, "seconds": seconds, "steps_per_second": n_steps / seconds}


def _ensemble_inputs(n):
    pressures = np.linspace(1000.0, 6000.0, n)
    P = np.array([pack(SLIDING.with_(pressure=float(x)), SGN) for x in pressures])
    Z0 = np.zeros((n, 12))
    return P, Z0


def bench_ensemble(sizes=(8, 32, 128, 512), threads=(1, 2)):
    rows = []
    reducer = Reducer(samples="maxima", coordinate=STATE_NAMES.index("x2"), capacity=64, transient=1000)
    for n in sizes:
        P, Z0 = _ensemble_inputs(n)
        n_steps = int(max(20_000, 2e7 / n))
        for th in threads:
            if th > available_threads():
                continue
            run_ensemble(BRAKE, P[:8], Z0[:8], 1e-6, 2000, reducer, threads=th)
            seconds = best_of(lambda: run_ensemble(BRAKE, P, Z0, 1e-6, n_steps, reducer, threads=th), repeat=2)
            rows.append({"trajectories": n, "threads": th, "steps": n * n_steps, "seconds": seconds,
                         "steps_per_second": n * n_steps / seconds})  # fmt: skip
    return rows


def _speed_sweep(pressure: float, n: int, friction) -> tuple[np.ndarray, np.ndarray]:
    """``n`` brakes at ``pressure``, 1 ... 30 km/h, from steady sliding with the disc set back
    by v (both pads at vr = 0: stick-slip where steady sliding is unstable) or kicked by
    5 mm/s (6 kN: they slide back to steady sliding)."""
    P, Z = [], []
    for kmh in np.linspace(1.0, 30.0, n):
        params = BrakeParameters().with_(pressure=pressure, speed=kmh / 3.6)
        z0 = steady_sliding(params)
        z0[8] += -params.speed if pressure > 10_000 else 0.005
        P.append(pack(params, friction))
        Z.append(z0)
    return np.array(P), np.array(Z)


def bench_switching(n: int = 64, n_steps: int = 50_000, dt: float = 1e-6, threads: int = 1) -> dict:
    """Lane-steps per second of the ``auto`` treatment (stick/slip switches located in the
    step) on the engine: a 6 kN sliding sweep and a 15 kN stick-slip sweep (after 0.2 s,
    untimed, on their cycles), against the sgn sliding sweep of the same size and step;
    and one sliding trajectory by ``run_switching`` against plain sgn RK4."""
    from brakevib.integrate.switching import run_switching
    from brakevib.model.friction import FrictionLaw as Law

    def cpu_seconds(run, repeat=3):  # CPU time of this process: steadier than wall time on shared CPUs
        best = math.inf
        for _ in range(repeat):
            t = time.process_time()
            run()
            best = min(best, time.process_time() - t)
        return best

    reducer = Reducer(samples="maxima", coordinate=STATE_NAMES.index("x2"), capacity=64, transient=n_steps // 2)
    tangent = Reducer(samples="maxima", coordinate=STATE_NAMES.index("x2"), capacity=64, transient=n_steps // 2,
                      lyapunov_every=100, lyapunov_method="tangent")  # fmt: skip
    out = {"trajectories": n, "steps": n_steps, "dt": dt, "threads": threads, "clock": "process CPU time"}
    P, Z = _speed_sweep(6000.0, n, SGN)
    run_ensemble(BRAKE, P[:8], Z[:8], dt, 100, threads=threads)
    run_ensemble(BRAKE, P[:8], Z[:8], dt, 100, Reducer(lyapunov_every=10, lyapunov_method="tangent"), threads=threads)
    for prefix, red in (("", reducer), ("tangent_", tangent)):
        out[f"{prefix}sgn_sliding_seconds"] = cpu_seconds(lambda: run_ensemble(BRAKE, P, Z, dt, n_steps, red,
                                                                               threads=threads))  # fmt: skip
    for label, pressure in (("sliding", 6000.0), ("stick_slip", 15000.0)):
        Pa, Za = _speed_sweep(pressure, n, Law.of("cubic", "event"))
        settled = run_ensemble(BRAKE, Pa, Za, dt, 200_000, switching=True, threads=threads)
        Za, modes = settled.final_state, settled.modes
        for prefix, red in (("", reducer), ("tangent_", tangent)):
            out[f"{prefix}auto_{label}_seconds"] = cpu_seconds(lambda: run_ensemble(
                BRAKE, Pa, Za, dt, n_steps, red, switching=True, modes=modes, threads=threads))  # fmt: skip
    for prefix in ("", "tangent_"):
        for key in ("sgn_sliding", "auto_sliding", "auto_stick_slip"):
            out[f"{prefix}{key}_steps_per_second"] = n * n_steps / out[f"{prefix}{key}_seconds"]
        sgn, sliding, sticking = (out[f"{prefix}{key}_seconds"] for key in ("sgn_sliding", "auto_sliding", "auto_stick_slip"))
        out[f"{prefix}auto_sliding_over_sgn_sliding"] = sliding / sgn
        out[f"{prefix}auto_stick_slip_over_sgn_sliding"] = sticking / sgn
        out[f"{prefix}auto_stick_slip_over_auto_sliding"] = sticking / sliding
    # one trajectory, all sliding (4 kN, 40 km/h, 1 s): run_switching against plain sgn RK4
    p_auto, p_sgn, z0 = pack(SLIDING, Law.of("cubic", "event")), pack(SLIDING, SGN), sliding_state()
    single, rows = 1_000_000, np.empty((1000, 12))
    run_switching(BRAKE, p_auto, z0, dt=dt, n_steps=10)
    out["single_sgn_seconds"] = cpu_seconds(lambda: rk4_segment(BRAKE.rhs, z0.copy(), p_sgn, 0.0, dt, 1000, 1000, rows,
                                                                1e3))  # fmt: skip
    out["single_auto_seconds"] = cpu_seconds(lambda: run_switching(BRAKE, p_auto, z0, dt=dt, n_steps=single, every=1000))
    out["single_steps"] = single
    out["single_auto_over_sgn"] = out["single_auto_seconds"] / out["single_sgn_seconds"]
    return out


def report_switching(results: dict) -> None:
    sw = results["switching"] = bench_switching()
    print(f"\n11. auto treatment on the engine ({sw['trajectories']} trajectories x {sw['steps']} steps, dt = "
          f"{sw['dt']:g} s, {sw['threads']} thread): lane-steps/s sgn sliding (6 kN) "
          f"{sw['sgn_sliding_steps_per_second']:.3g}, auto sliding {sw['auto_sliding_steps_per_second']:.3g} "
          f"({sw['auto_sliding_over_sgn_sliding']:.2f}x the time), auto stick-slip (15 kN) "
          f"{sw['auto_stick_slip_steps_per_second']:.3g} ({sw['auto_stick_slip_over_sgn_sliding']:.2f}x the sgn "
          f"sliding sweep's time, {sw['auto_stick_slip_over_auto_sliding']:.2f}x the auto sliding one's); one "
          f"trajectory sliding (4 kN, 40 km/h, {sw['single_steps']} steps): run_switching "
          f"{sw['single_steps'] / sw['single_auto_seconds']:.3g} steps/s, plain sgn RK4 "
          f"{sw['single_steps'] / sw['single_sgn_seconds']:.3g} ({sw['single_auto_over_sgn']:.2f}x the time)")  # fmt: skip
    print(f"    with tangent Lyapunov exponents: sgn sliding {sw['tangent_sgn_sliding_steps_per_second']:.3g}, auto sliding "
          f"{sw['tangent_auto_sliding_steps_per_second']:.3g} ({sw['tangent_auto_sliding_over_sgn_sliding']:.2f}x the "
          f"time), auto stick-slip {sw['tangent_auto_stick_slip_steps_per_second']:.3g} "
          f"({sw['tangent_auto_stick_slip_over_sgn_sliding']:.2f}x the sgn sliding time)")  # fmt: skip


def _chains_brake(n: int, rotate: bool, seed: int = 0) -> dict:
    """The paper's 6-dof brake (Table 1, as ``examples/paper-6dof.toml``) with two chains
    of masses hung on the disc (its x and y), n dofs in all; ``rotate``: in coordinates
    turned by a random orthogonal matrix, so that every matrix and vector is dense (as a
    reduced finite-element model's), the same dynamics."""
    extra = n - 6
    m = np.concatenate([[0.135, 0.135, 8.33, 8.33, 0.135, 0.135], np.full(extra, 0.05)])
    M, K, C = np.diag(m), np.zeros((n, n)), np.diag(np.concatenate([np.zeros(6), np.full(extra, 5.0)]))
    for i in (0, 2, 3, 4):  # k1, k2x, k2y, k3 and their dampers
        K[i, i] += 2.5e7
        C[i, i] += 295.0
    half = extra // 2
    for first, count, anchor in ((6, half, 2), (6 + half, extra - half, 3)):
        for a, b in zip([anchor] + list(range(first, first + count - 1)), range(first, first + count)):
            for A, k in ((K, 2e6), (C, 20.0)):
                A[[a, b], [a, b]] += k
                A[a, b] -= k
                A[b, a] -= k
    e = np.eye(n)
    vectors = {"load": e[1] - e[5], "n1": e[1] - e[3], "t1": e[0] - e[2], "n2": e[3] - e[5], "t2": e[4] - e[2]}
    if rotate:
        R = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))[0]
        M, K, C = R.T @ M @ R, R.T @ K @ R, R.T @ C @ R
        M = 0.5 * (M + M.T)
        vectors = {k: R.T @ v for k, v in vectors.items()}
    return {"M": M, "K": K, "C": C, **vectors}


def write_matrix_model(folder: Path, n: int, rotate: bool) -> Path:
    """:func:`_chains_brake` as a model file (TOML and .npy files) in ``folder``."""
    arrays = _chains_brake(n, rotate)
    for key, a in arrays.items():
        np.save(folder / f"{key}.npy", a)
    dofs = ", ".join(f'"q{i}"' for i in range(n))
    contacts = "".join(f"""
[[contact]]
name = "{j}"
normal = "n{j}.npy"
tangential = "t{j}.npy"
stiffness = 3.9e7
damping = 495.0
friction = {{ law = "cubic", mu_s = 0.57, mu_m = 0.35, v_m = 25.0 }}
""" for j in (1, 2))  # fmt: skip
    path = folder / f"chains-{n}.toml"
    path.write_text(f"""name = "chains-{n}"
dofs = [{dofs}]
mass = "M.npy"
damping = "C.npy"
stiffness = "K.npy"
load = "load.npy"
speed = 11.11111111111111
pressure = 4000.0
""" + contacts)  # fmt: skip
    return path


def bench_matrix_ensemble(n_dofs: int = 50, n: int = 64, n_steps: int = 100_000) -> dict:
    """The SIMD ensemble of a dense ``n_dofs`` matrix model against the scalar loop over the
    same trajectories (steady sliding at 1-8 kN, 20-80 km/h, kicked), process CPU time."""
    from brakevib.model import load_model

    with tempfile.TemporaryDirectory() as tmp:
        system = load_model(write_matrix_model(Path(tmp), n_dofs, rotate=True))
    dt = system.settings.dt
    rng = np.random.default_rng(1)
    P = np.array([system.vector({"pressure": float(pr), "speed": float(v)})
                  for pr, v in zip(rng.uniform(1000, 8000, n), rng.uniform(20 / 3.6, 80 / 3.6, n))])  # fmt: skip
    Z = np.array([system.steady_state(p) for p in P])
    Z[:, n_dofs:] += 1e-3 * rng.standard_normal((n, n_dofs))
    run_ensemble(system, P[:8], Z[:8], dt, 10, threads=1)
    out_row = np.empty((1, 2 * n_dofs))
    rk4_segment(system.rhs, Z[0].copy(), np.ascontiguousarray(P[0]), 0.0, dt, 1, 10, out_row, 1e3)
    t = time.process_time()
    res = run_ensemble(system, P, Z, dt, n_steps, threads=1)
    simd = time.process_time() - t
    finals = np.empty_like(Z)
    t = time.process_time()
    for i in range(n):
        z = Z[i].copy()
        rk4_segment(system.rhs, z, np.ascontiguousarray(P[i]), 0.0, dt, 1, n_steps, out_row, 1e3)
        finals[i] = z
    scalar = time.process_time() - t
    return {"dofs": n_dofs, "trajectories": n, "steps": n_steps, "dt": dt, "threads": 1, "clock": "process CPU time",
            "fast_path": system.fast_path is not None, "simd_seconds": simd, "scalar_seconds": scalar,
            "ratio": scalar / simd, "bit_for_bit": bool(np.array_equal(res.final_state, finals)),
            "stayed_in_box": int(np.sum(res.status < 0))}  # fmt: skip


def report_matrix_ensemble(results: dict, quick: bool = False) -> None:
    me = results["matrix_ensemble"] = bench_matrix_ensemble(n_steps=10_000 if quick else 100_000)
    print(f"\n12. matrix model on the ensemble engine ({me['dofs']} dofs, dense, {me['trajectories']} trajectories x "
          f"{me['steps']:.0e} RK4 steps, 1 thread, CPU time): SIMD {me['simd_seconds']:.2f} s, scalar rk4_segment "
          f"loop {me['scalar_seconds']:.2f} s: {me['ratio']:.2f}x (target >= 5x; bit for bit: {me['bit_for_bit']}, "
          f"{me['stayed_in_box']} in the box; own fast path: {me['fast_path']})")  # fmt: skip


def bench_matrix_cea(n_dofs: int = 200, pressures: int = 60, speeds: int = 51) -> dict:
    """The pressure-speed stability map (0.5-40 kN x 5-100 km/h) of an ``n_dofs`` matrix
    model with its boundary traced, on every core."""
    from brakevib.model import load_model
    from brakevib.stability import maps
    from brakevib.stability.maps import stability_map
    from brakevib.stability.problem import StabilityProblem

    with tempfile.TemporaryDirectory() as tmp:
        problem = StabilityProblem(load_model(write_matrix_model(Path(tmp), n_dofs, rotate=False)))
    t, w = time.process_time(), time.perf_counter()
    ds = stability_map(problem, ("pressure", np.linspace(500.0, 40000.0, pressures)),
                       ("speed", np.linspace(5.0, 100.0, speeds)))  # fmt: skip
    cpu, wall = time.process_time() - t, time.perf_counter() - w
    # two rows (speeds 40 and 45 km/h, one per thread) again, and from the dense eigenvalues point by point
    rows = {}
    saved = maps.STRUCTURED_DIMENSION
    for dense in (False, True):
        maps.STRUCTURED_DIMENSION = 10**9 if dense else saved
        try:
            t = time.process_time()
            rows[dense] = stability_map(problem, ("pressure", np.linspace(500.0, 40000.0, pressures)),
                                        ("speed", [40.0, 45.0]))  # fmt: skip
            rows[dense].attrs["cpu"] = time.process_time() - t
        finally:
            maps.STRUCTURED_DIMENSION = saved
    structured, dense = rows[False], rows[True]
    size = np.hypot(dense.max_real.values, 2 * np.pi * dense.frequency.values)
    return {"dofs": n_dofs, "points": pressures * speeds, "grid": [pressures, speeds], "threads": available_threads(),
            "wall_seconds": wall, "cpu_seconds": cpu, "cpu_seconds_per_point": cpu / (pressures * speeds),
            "unstable_points": int(ds.unstable.sum()), "boundary_points": int(np.isfinite(ds.boundary.values).sum()),
            "two_rows_cpu_seconds": structured.attrs["cpu"], "two_rows_dense_cpu_seconds": dense.attrs["cpu"],
            "two_rows_speedup": dense.attrs["cpu"] / structured.attrs["cpu"],
            "two_rows_max_relative_difference": float(np.max(np.abs(structured.max_real.values - dense.max_real.values)
                                                             / size))}  # fmt: skip


def report_matrix_cea(results: dict, quick: bool = False) -> None:
    mc = results["matrix_cea"] = bench_matrix_cea(**({"pressures": 12, "speeds": 11} if quick else {}))
    print(f"\n13. stability map of a {mc['dofs']}-dof matrix model ({mc['grid'][0]} x {mc['grid'][1]} pressure-speed, "
          f"boundary traced, {mc['threads']} threads): {mc['wall_seconds']:.1f} s wall, {mc['cpu_seconds']:.1f} s CPU "
          f"({1e3 * mc['cpu_seconds_per_point']:.1f} ms CPU a point; target < 30 s); {mc['unstable_points']} unstable "
          f"points, {mc['boundary_points']} boundary crossings; two rows again: {mc['two_rows_cpu_seconds']:.2f} s CPU "
          f"row by row (stability.lowrank) against {mc['two_rows_dense_cpu_seconds']:.2f} s from the dense eigenvalues "
          f"({mc['two_rows_speedup']:.1f}x), largest real parts {mc['two_rows_max_relative_difference']:.1e} apart "
          f"relative to the eigenvalue")  # fmt: skip


BASIN_PRESSURES = np.linspace(9000.0, 11000.0, 41)
"""The issue's sweep, ``--vary pressure=9000:11000:41`` (N)."""
CONTINUATION = ["continuation", "--from-hopf", "--vary", "pressure", "--speed", "30", "--friction-law", "decaying",
                "--set", "delta=0.05", "--json"]  # fmt: skip


def _bracket(values: np.ndarray, present: np.ndarray, rising: bool) -> list[float] | None:
    """[last value without, first value with] an attractor (``rising``: it appears as the
    value grows), where every value beyond the edge agrees; None where there is no edge."""
    edges = np.flatnonzero(present[1:] != present[:-1])
    if edges.size != 1 or present[edges[0] + 1] != rising:
        return None
    k = int(edges[0])
    return [float(values[k]), float(values[k + 1])]


def bench_basins(samples: int = 1000) -> dict:
    """Item 14 (module docstring): the brake's basins over the issue's sweep, through the
    library with the brake's default settings and sampler, then continuation's fold and
    Hopf point against the brackets the fractions give."""
    from brakevib.basins.attractors import KINDS
    from brakevib.basins.run import basin_settings, basins
    from brakevib.basins.sampling import Sampler
    from brakevib.model import get_system

    system = get_system("brake")
    law = FrictionLaw.of("decaying", "auto", delta=0.05)
    run = system.settings
    sampler = Sampler(kind=run.disturbance_kind, radius=run.disturbance)
    settings = basin_settings(system)
    passes = {}

    def runner(spec, label):
        t, c = time.perf_counter(), time.process_time()
        result = spec.run()
        passes[label] = {"members": spec.size, "steps": spec.n_steps, "wall_seconds": time.perf_counter() - t,
                         "cpu_seconds": time.process_time() - c}  # fmt: skip
        return result

    t, c = time.perf_counter(), time.process_time()
    ds = basins(system, (system.quantity("pressure"), BASIN_PRESSURES), {"speed": 30 / 3.6}, {"friction": law}, sampler,
                samples, settings, runner=runner)  # fmt: skip
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    kinds = ds.kind.values
    per_value = [{KINDS[code]: int(np.sum(row == code)) for code in np.unique(row)} for row in kinds]
    ran = np.rint(ds.time.values / settings.duration).astype(int)  # passes each member ran
    undetermined = [[int(np.sum(r > k)) for k in range(1, int(ran.max()))] + [int(np.sum(row == KINDS.index("undetermined")))]
                    for r, row in zip(ran, kinds)]  # fmt: skip
    stick = np.array([row.get("stick-slip", 0) > 0 for row in per_value])
    steady = np.array([row.get("steady", 0) > 0 for row in per_value])

    t = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "brakevib.cli.main", *CONTINUATION], capture_output=True, text=True,
                         check=True).stdout  # fmt: skip
    continuation_seconds = time.perf_counter() - t
    cont = json.loads(out)
    fold = next(pt["value"] for pt in cont["special_points"] if pt["type"] == "fold")
    hopf = cont["hopf_value"]
    fold_bracket, hopf_bracket = _bracket(BASIN_PRESSURES, stick, True), _bracket(BASIN_PRESSURES, steady, False)
    inside = lambda b, v: b is not None and b[0] < v < b[1]  # noqa: E731
    lane_steps = samples * len(BASIN_PRESSURES) * settings.steps()[0]
    return {"values": len(BASIN_PRESSURES), "samples": samples, "sampler": sampler.describe(),
            "settings": settings.as_attrs(), "threads": available_threads(), "wall_seconds": wall, "cpu_seconds": cpu,
            "pass0_lane_steps": lane_steps, "passes": passes, "pressures": BASIN_PRESSURES.tolist(),
            "kinds_per_value": per_value, "undetermined_after_each_pass": undetermined,
            "continuation_command": "brakevib " + " ".join(CONTINUATION), "continuation_seconds": continuation_seconds,
            "fold": fold, "hopf": hopf, "fold_bracket": fold_bracket, "hopf_bracket": hopf_bracket,
            "fold_inside": inside(fold_bracket, fold), "hopf_inside": inside(hopf_bracket, hopf)}  # fmt: skip


def report_basins(results: dict, quick: bool = False) -> None:
    b = results["basins"] = bench_basins(100 if quick else 1000)
    p0 = b["passes"]["pass0"]
    print(f"\n14. basins of the brake (decaying law, 30 km/h): {b['values']} pressures x {b['samples']} disturbances "
          f"({b['sampler']}) x {b['settings']['duration']:g} s at dt = {b['settings']['dt']:g} s under auto, "
          f"{b['threads']} threads: {b['wall_seconds']:.1f} s wall, {b['cpu_seconds']:.1f} s CPU (target < 300 s "
          f"wall); pass0 {p0['wall_seconds']:.1f} s wall, {p0['cpu_seconds']:.1f} s CPU "
          f"({b['pass0_lane_steps'] / p0['cpu_seconds']:.3g} lane-steps per CPU second)")  # fmt: skip
    for label, p in b["passes"].items():
        if label != "pass0":
            print(f"    {label}: {p['members']} members, {p['wall_seconds']:.1f} s wall, {p['cpu_seconds']:.1f} s CPU")
    print(f"    `{b['continuation_command']}`: {b['continuation_seconds']:.1f} s; fold at grazing {b['fold']:.2f} N, "
          f"Hopf {b['hopf']:.2f} N; from the fractions: stick-slip appears in {b['fold_bracket']} "
          f"(fold inside: {b['fold_inside']}), steady sliding's basin ends in {b['hopf_bracket']} "
          f"(Hopf inside: {b['hopf_inside']})")  # fmt: skip
    print(table([{"pressure": fmt(v, 6), **row, "undetermined after passes": str(u)}
                 for v, row, u in zip(b["pressures"], b["kinds_per_value"], b["undetermined_after_each_pass"])],
                ["pressure", "steady", "stick-slip", "periodic", "quasiperiodic", "chaotic", "divergent",
                 "undetermined", "undetermined after passes"]))  # fmt: skip
UQ_DISTRIBUTIONS = ("mu_s=normal(0.57, 0.02)", "k12=uniform(3.5e7, 4.3e7)")
"""The issue's two uncertain parameters of the brake: the static friction coefficient and
the contact stiffness of the fixed pad."""


def _uq_setup():
    from brakevib.cli.options import system_values
    from brakevib.model import get_system
    from brakevib.uq.distributions import joint_from

    given = system_values(get_system("brake"), pressure="14000", speed="40")
    return given, joint_from(given.system, list(UQ_DISTRIBUTIONS), None)


def bench_uq_point(samples: int = 100_000) -> dict:
    """``samples`` Sobol points of :data:`UQ_DISTRIBUTIONS` through the batched CEA of the
    brake at 14 kN, 40 km/h (``uq.cea.probability_unstable``), on every core."""
    from brakevib.uq.cea import probability_unstable

    given, joint = _uq_setup()
    probability_unstable(given.system, given.values, given.options, joint, 1024)  # warm: kernels, imports
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 1e5 is not a power of two: the Sobol points' balance, not their speed
        t, w = time.process_time(), time.perf_counter()
        point = probability_unstable(given.system, given.values, given.options, joint, samples)
        cpu, wall = time.process_time() - t, time.perf_counter() - w
    return {"samples": samples, "dimension": given.system.dimension, "threads": available_threads(),
            "wall_seconds": wall, "cpu_seconds": cpu, "microseconds_per_sample_cpu": 1e6 * cpu / samples,
            "probability_unstable": point.probability, "ci": list(point.ci)}  # fmt: skip


def report_uq_point(results: dict, quick: bool = False) -> None:
    up = results["uq_point"] = bench_uq_point(10_000 if quick else 100_000)
    print(f"\n15. probability of instability of the brake at 14 kN, 40 km/h under {', '.join(UQ_DISTRIBUTIONS)}: "
          f"{up['samples']:.0e} samples of the {up['dimension']}x{up['dimension']} CEA, {up['threads']} threads: "
          f"{up['wall_seconds']:.2f} s wall (target < 10 s), {up['cpu_seconds']:.2f} s CPU "
          f"({up['microseconds_per_sample_cpu']:.1f} us CPU a sample); probability {up['probability_unstable']:.4f}, "
          f"interval {up['ci'][0]:.4f}..{up['ci'][1]:.4f}")  # fmt: skip


def bench_uq_map(pressures: int = 60, speeds: int = 51, samples: int = 4096) -> dict:
    """The probability map over 1-30 kN x 0-100 km/h, ``samples`` Sobol points of
    :data:`UQ_DISTRIBUTIONS` at every point (``uq.cea.probability_map``), on every core."""
    from brakevib.uq.cea import probability_map

    given, joint = _uq_setup()
    varies = [("pressure", np.linspace(1000.0, 30000.0, pressures)), ("speed", np.linspace(0.0, 100.0, speeds))]
    t, w = time.process_time(), time.perf_counter()
    ds = probability_map(given.system, varies, given.values, given.options, joint, samples)
    cpu, wall = time.process_time() - t, time.perf_counter() - w
    points = pressures * speeds
    probability = ds["probability"].values
    return {"grid": [pressures, speeds], "samples_per_point": samples, "eigenvalue_problems": points * samples,
            "threads": available_threads(), "wall_seconds": wall, "cpu_seconds": cpu,
            "microseconds_per_sample_cpu": 1e6 * cpu / (points * samples),
            "points_certainly_stable": int((probability == 0).sum()),
            "points_certainly_unstable": int((probability == 1).sum())}  # fmt: skip


def report_uq_map(results: dict, quick: bool = False) -> None:
    um = results["uq_map"] = bench_uq_map(**({"pressures": 12, "speeds": 11, "samples": 512} if quick else {}))
    print(f"\n16. probability map of the brake ({um['grid'][0]} x {um['grid'][1]} pressure-speed, "
          f"{um['samples_per_point']} samples a point: {um['eigenvalue_problems']:.3g} CEA, {um['threads']} threads): "
          f"{um['wall_seconds']:.1f} s wall (target < 600 s), {um['cpu_seconds']:.1f} s CPU "
          f"({um['microseconds_per_sample_cpu']:.1f} us CPU a sample); probability 0 at "
          f"{um['points_certainly_stable']} points, 1 at {um['points_certainly_unstable']}")  # fmt: skip


def bifurcation_command(count: int = 201) -> list[str]:
    """``count`` pressures, 1 s each at dt = 1e-6 (0.5 s transient, then local maxima of x2)."""
    return ["bifurcation", "--vary", f"pressure=1000:6000:{count}", "--speed", "40", "--transient", "0.5",
            "--duration", "0.5", "--dt", "1e-6", "--json"]  # fmt: skip


def bench_bifurcation(count: int = 201):
    """The 201-value orbit diagram: the real ``brakevib bifurcation`` command (a fresh
    process, its default local process pool, regimes and the Dataset included), and the
    same diagram from Python in this process's threads (``brake_bifurcation``)."""
    from brakevib.sweep.diagram import brake_bifurcation

    brakevib = Path(sys.executable).parent / "brakevib"
    t = time.perf_counter()
    command = bifurcation_command(count)
    done = subprocess.run([str(brakevib), *command], capture_output=True, text=True, check=True)
    out = {"values": count, "command": "brakevib " + " ".join(command), "command_seconds": time.perf_counter() - t}
    info = json.loads(done.stdout)
    out["command_sweep_seconds"] = info["ensemble"]["seconds"]
    out["command_steps_per_second"] = info["ensemble"]["steps_per_second"]
    out["chunks"] = info["ensemble"]["chunks"]
    out["regimes"] = {r: info["regime"].count(r) for r in sorted(set(info["regime"]))}
    t = time.perf_counter()
    brake_bifurcation(BrakeParameters().with_(speed=40 / 3.6), "pressure", np.linspace(1000.0, 6000.0, count),
                      dt=1e-6, duration=0.5, transient=0.5, engine="ensemble")  # fmt: skip
    out["threads_seconds"] = time.perf_counter() - t
    out["steps"] = count * 1_000_000
    return out


# -- 10: a regularised law -------------------------------------------------------------------

STIFF_COMMAND = ["lyapunov", "--pressure", "15000", "--friction-model", "tanh", "--json"]


def bench_stiff_lyapunov(probe: float = 2e-3, dt: float = 4e-8) -> dict:
    """``brakevib lyapunov`` of the tanh brake at 15 kN (eps = 1e-3 m/s) as it runs (auto:
    the adaptive stiff integrator), from start to exit, against fixed-step RK4 at ``dt``
    (below the stable 4.3e-8 s): NOT run (hundreds of seconds) but EXTRAPOLATED from
    ``probe`` s of brake time of each of its compiled pieces (the state, one tangent
    vector, two trajectories) to the brake time the command integrates: its transient
    twice (the tangent and the two-trajectory runs settle their own), and for each
    method two frames over the alignment and the duration (``--align auto``)."""
    from brakevib.dynamics._kernels import tangent_segment, two_trajectory_segment

    import resource

    brakevib = Path(sys.executable).parent / "brakevib"
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run([str(brakevib), *STIFF_COMMAND], capture_output=True, text=True, check=True)
    seconds = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_seconds = after.ru_utime + after.ru_stime - cpu.ru_utime - cpu.ru_stime
    info = json.loads(done.stdout)
    s = info["settings"]
    p = BRAKE.vector({"pressure": 15000.0}, friction="tanh")
    z0 = BRAKE.steady_state(p)
    z0[8] += 0.1  # a kick of the disc: the pads stick and slip
    n = int(round(probe / dt))
    weights, W = np.ones(12), np.eye(12)[:, :1].copy()
    pieces = {
        "state": lambda z: rk4_segment(BRAKE.rhs, z, p, 0.0, dt, 1, n, np.empty((1, 12)), 1e3),
        "tangent": lambda z: tangent_segment(BRAKE.rhs, BRAKE.jacobian, z, W.copy(), p, 0.0, dt, n // 10, 10, weights,
                                             np.zeros((n // 10, 1)), np.zeros(n // 10), 1e3),
        "two_trajectory": lambda z: two_trajectory_segment(BRAKE.rhs, z, z + 1e-9, p, 0.0, dt, n // 10, 10, 1e-9,
                                                           weights, np.zeros(n // 10), 1e3),
    }  # fmt: skip
    per_second = {}
    for name, piece in pieces.items():
        piece(z0.copy())  # compiled, or loaded from the cache, before the clock starts
        per_second[name] = best_of(lambda: piece(z0.copy()), repeat=2) / probe
    brake_time = {"state": 2 * s["transient"], "tangent": 2 * (s["align"] + s["duration"]),
                  "two_trajectory": 2 * (s["align"] + s["duration"])}  # fmt: skip
    estimate = sum(per_second[k] * brake_time[k] for k in pieces)
    return {"command": "brakevib " + " ".join(STIFF_COMMAND), "command_seconds": seconds, "command_cpu_seconds": cpu_seconds,
            "integrator": s.get("integrator", "rk4"), "rk4_stable_step": s.get("rk4_stable_step"),
            "largest": info["exponents"][0], "uncertainty": info["uncertainty"][0], "transient": s["transient"],
            "align": s["align"], "duration": s["duration"], "rk4_dt": dt, "rk4_probe_brake_seconds": probe,
            "rk4_seconds_per_brake_second": per_second, "brake_seconds": brake_time,
            "rk4_estimated_seconds": estimate, "speedup_estimated": estimate / seconds}  # fmt: skip


def report_stiff(results: dict) -> None:
    results["stiff_lyapunov"] = r = bench_stiff_lyapunov()
    print(f"\n10. `{r['command']}` (integrator {r['integrator']}; RK4 stable below {r['rk4_stable_step']:.2g} s): "
          f"{r['command_seconds']:.1f} s from start to exit ({r['command_cpu_seconds']:.1f} s of CPU), lambda_1 = {r['largest']:.3g} +- {r['uncertainty']:.2g} 1/s "
          f"(transient {r['transient']:g} s, align {r['align']:g} s, duration {r['duration']:g} s); fixed-step RK4 at "
          f"dt = {r['rk4_dt']:g} s EXTRAPOLATED from {r['rk4_probe_brake_seconds']:g} s runs: about "
          f"{r['rk4_estimated_seconds']:.0f} s ({r['speedup_estimated']:.1f}x)")  # fmt: skip


# -- 4: flops ------------------------------------------------------------------------------


def count_flops():
    """Floating-point operations of one RK4 step of one trajectory, counted in the
    optimised LLVM IR of the kernel's scalar code: the accelerations (sgn law, compiled
    once for one lane, straight-line code) times four, plus the stage updates."""
    import numba as nb

    from brakevib.ensemble import kernel as K
    from brakevib.model.brake import brake_lane_accelerations

    @nb.njit(error_model="numpy")
    def one_lane(W, t):
        return brake_lane_accelerations(W, 0, t, W[0], W[1], W[2], W[3], W[4], W[5], W[6], W[7], W[8], W[9], W[10],
                                        W[11], K.SGN)  # fmt: skip

    W = np.ones(K.R_ROWS * K.L)
    one_lane(W, 0.0)
    ir = next(iter(one_lane.inspect_llvm().values()))
    body = ir[ir.index("define"):]
    counts = {op: len(re.findall(rf"= {op} (?:fast |contract )?double", body)) for op in ("fadd", "fsub", "fmul", "fdiv")}
    counts["fneg"] = len(re.findall(r"= fneg double", body))
    rhs = sum(counts.values())
    n = 12
    # stages T = Z + h K (2 flops per state, 3 stages), Z += dt/6 (K1 + 2 (K2 + K3) + K4) (6 per state), h's
    combine = 3 * 2 * n + 6 * n + 3
    return {"per_rhs": counts, "rhs_flops": rhs, "rk4_combination_flops": combine, "per_step": 4 * rhs + combine,
            "divisions_per_step": 4 * counts["fdiv"]}  # fmt: skip


def peak_flops():
    """Theoretical double-precision peak: cores x clock x 32 flops/cycle (two AVX-512 FMA
    units: 2 x 8 lanes x 2); the kernel uses no FMA (no contraction, for bitwise
    reproducibility) and LLVM's 256-bit vectors on this CPU, so 8 flops/cycle/core (two
    4-wide add/mul ports) is the attainable ceiling for its instruction mix."""
    mhz = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("cpu MHz"):
                mhz = float(line.split(":")[1])
                break
    except OSError:
        pass
    ghz = (mhz or 2600.0) / 1000.0
    cores = available_threads()
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    per_cycle = 32 if "avx512f" in flags else (16 if "fma" in flags else 8)
    return {"cores": cores, "ghz": ghz, "flops_per_cycle_theoretical": per_cycle,
            "peak_gflops": cores * ghz * per_cycle, "no_fma_256bit_gflops": cores * ghz * 8}  # fmt: skip


# -- 5, 7: accuracy and peers --------------------------------------------------------------


def rk4_final(p, z0, dt, duration):
    z = z0.copy()
    out = np.empty((1, 12))
    rk4_segment(BRAKE.rhs, z, p, 0.0, dt, 1, int(round(duration / dt)), out, 1e3)
    return z


def error_of(z, ref):
    """Max abs error of the velocities at the end [m/s] (displacements are ~1e-4 m and
    follow the velocities)."""
    return float(np.max(np.abs(z[6:] - ref[6:])))


def ensemble_time_per_trajectory(p, z0, dt, duration, n=256):
    P = np.repeat(p[None], n, 0)
    P[:, BRAKE.parameter_names.index("pressure")] *= 1 + 1e-9 * np.arange(n)  # same work, distinct runs
    Z0 = np.repeat(z0[None], n, 0)
    steps = int(round(duration / dt))
    run_ensemble(BRAKE, P[:8], Z0[:8], dt, 10)
    return best_of(lambda: run_ensemble(BRAKE, P, Z0, dt, steps), repeat=2) / n


def scipy_run(method, p, z0, duration, rtol, atol, budget=20.0):
    from scipy.integrate import solve_ivp

    dz = np.empty(12)
    calls = [0]
    start = time.perf_counter()

    def fun(t, z):
        calls[0] += 1
        if calls[0] % 2000 == 0 and time.perf_counter() - start > budget:
            raise TimeoutError
        BRAKE.rhs(t, np.ascontiguousarray(z), p, dz)
        return dz.copy()

    try:
        sol = solve_ivp(fun, (0.0, duration), z0, method=method, rtol=rtol, atol=atol)
    except TimeoutError:
        return None, time.perf_counter() - start, calls[0]
    seconds = time.perf_counter() - start
    if sol.status != 0:
        return None, seconds, calls[0]
    return sol.y[:, -1], seconds, calls[0]


def work_precision(regime, p, z0, duration, rk4_dts, rtols, methods=("RK45", "DOP853", "LSODA"), budget=20.0):
    ref_dt = min(rk4_dts) / 16
    ref = rk4_final(p, z0, ref_dt, duration)
    check = rk4_final(p, z0, ref_dt * 2, duration)
    points = []
    for dt in rk4_dts:
        z = rk4_final(p, z0, dt, duration)
        t_single = best_of(lambda: rk4_final(p, z0, dt, duration), repeat=2)
        t_ens = ensemble_time_per_trajectory(p, z0, dt, duration)
        points.append({"method": "RK4 single", "setting": dt, "error": error_of(z, ref), "seconds": t_single})
        points.append({"method": "RK4 ensemble", "setting": dt, "error": error_of(z, ref), "seconds": t_ens})
    for method in methods:
        for rtol in rtols:  # loose to tight: after a run out of budget, tighter ones would be too
            z, seconds, calls = scipy_run(method, p, z0, duration, rtol, rtol * 1e-4, budget)
            points.append({"method": f"solve_ivp {method}", "setting": rtol,
                           "error": None if z is None else error_of(z, ref), "seconds": seconds, "rhs_calls": calls})  # fmt: skip
            if z is None:
                break
    return {"regime": regime, "duration": duration, "reference": f"RK4 at dt = {ref_dt:.3g} s",
            "reference_self_error": error_of(check, ref), "points": points}  # fmt: skip


def matched_ratios(wp):
    """Time ratio solve_ivp / ensemble RK4 at the same accuracy: for each solve_ivp run,
    the cheapest ensemble RK4 run at least as accurate; per method the smallest ratio
    (the one most favourable to solve_ivp). A run that did not finish within its budget
    gives a lower bound (budget over the cheapest RK4 run)."""
    rk4 = sorted((pt for pt in wp["points"] if pt["method"] == "RK4 ensemble"), key=lambda pt: pt["seconds"])
    out = {}
    for method in ("RK45", "DOP853", "LSODA"):
        best = None
        for pt in (q for q in wp["points"] if q["method"] == f"solve_ivp {method}"):
            if pt["error"] is None:
                cand = {"rtol": pt["setting"], "error": None, "seconds": pt["seconds"], "bound": True,
                        "rk4_dt": rk4[0]["setting"], "ratio": pt["seconds"] / rk4[0]["seconds"]}  # fmt: skip
            else:
                match = next((q for q in rk4 if q["error"] <= pt["error"]), None)
                if match is None:
                    continue
                cand = {"rtol": pt["setting"], "error": pt["error"], "seconds": pt["seconds"], "bound": False,
                        "rk4_dt": match["setting"], "rk4_error": match["error"], "rk4_seconds": match["seconds"],
                        "ratio": pt["seconds"] / match["seconds"]}  # fmt: skip
            if best is None or (best["bound"] and not cand["bound"]) or (
                    best["bound"] == cand["bound"] and cand["ratio"] < best["ratio"]):  # fmt: skip
                best = cand
        out[method] = best
    return out


def plot_work_precision(results, path):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, axes = plt.subplots(1, len(results), figsize=(6 * len(results), 4.5))
    for ax, wp in zip(np.atleast_1d(axes), results):
        for method in dict.fromkeys(pt["method"] for pt in wp["points"]):
            pts = [pt for pt in wp["points"] if pt["method"] == method and pt["error"]]
            if pts:
                ax.loglog([pt["seconds"] for pt in pts], [pt["error"] for pt in pts], "o-", label=method)
        ax.set_xlabel("time per trajectory [s]")
        ax.set_ylabel("max velocity error at the end [m/s]")
        ax.set_title(f"brake, {wp['regime']}, {wp['duration'] * 1e3:g} ms")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)


def bench_diffrax(n=64, n_steps=20_000, dt=1e-6):
    """The brake (sgn law, constant speed) in jax, fixed-step Tsit5 under ``jax.vmap``."""
    try:
        import jax

        jax.config.update("jax_enable_x64", True)
        import diffrax
        import jax.numpy as jnp
    except Exception as exc:  # not installed: skip
        return {"skipped": f"{type(exc).__name__}: {exc}"}
    P = BrakeParameters()
    alpha, beta = P.alpha, P.beta

    def mu(vr):
        return -P.mu_s * jnp.sign(vr) + alpha * vr - beta * vr**3

    def f(t, z, args):
        pressure, v = args
        x1, y1, x2, y2, x3, y3, dx1, dy1, dx2, dy2, dx3, dy3 = z
        n1 = P.k12 * (y1 - y2) + P.c12 * (dy1 - dy2)
        n3 = P.k23 * (y2 - y3) + P.c23 * (dy2 - dy3)
        f1 = mu(dx1 - v - dx2) * n1
        f3 = mu(dx3 - v - dx2) * n3
        acc = jnp.stack([(f1 - P.c1 * dx1 - P.k1 * x1) / P.m1, (pressure - n1) / P.m1,
                         (-f1 - f3 - P.c2x * dx2 - P.k2x * x2) / P.m2, (n1 - n3 - P.c2y * dy2 - P.k2y * y2) / P.m2,
                         (f3 - P.c3 * dx3 - P.k3 * x3) / P.m3, (-pressure + n3) / P.m3])  # fmt: skip
        return jnp.concatenate([z[6:], acc])

    term = diffrax.ODETerm(f)
    solver = diffrax.Tsit5()

    def one(pressure):
        sol = diffrax.diffeqsolve(term, solver, 0.0, n_steps * dt, dt, jnp.zeros(12), args=(pressure, 40 / 3.6),
                                  stepsize_controller=diffrax.ConstantStepSize(), max_steps=n_steps + 10,
                                  saveat=diffrax.SaveAt(t1=True))  # fmt: skip
        return sol.ys[-1]

    batched = jax.jit(jax.vmap(one))
    pressures = jnp.linspace(1000.0, 6000.0, n)
    t = time.perf_counter()
    batched(pressures).block_until_ready()
    compile_s = time.perf_counter() - t
    seconds = best_of(lambda: batched(pressures).block_until_ready(), repeat=2)
    # the same work in the ensemble kernel (RK4, 4 stages per step against Tsit5's 6)
    Pm, Z0 = _ensemble_inputs(n)
    ens = best_of(lambda: run_ensemble(BRAKE, Pm, Z0, dt, n_steps), repeat=2)
    return {"trajectories": n, "steps": n_steps, "solver": "diffrax Tsit5, ConstantStepSize, jax.vmap, x64",
            "compile_seconds": compile_s, "seconds": seconds, "steps_per_second": n * n_steps / seconds,
            "ensemble_seconds": ens, "ensemble_steps_per_second": n * n_steps / ens,
            "ratio_time_diffrax_over_ensemble": seconds / ens, "jax": jax.__version__}  # fmt: skip


# -- 6: memory -----------------------------------------------------------------------------

_MEMORY_CHILD = """
import resource, sys, numpy as np
from brakevib import BrakeParameters, FrictionLaw
from brakevib.ensemble import Reducer, run_ensemble
from brakevib.model.brake import BRAKE, pack
n, steps = int(sys.argv[1]), int(sys.argv[2])
P = np.repeat(pack(BrakeParameters(), FrictionLaw())[None], n, 0)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
run_ensemble(BRAKE, P, np.zeros((n, 12)), 1e-6, steps, Reducer("maxima", 2, 64, steps // 2))
print(base, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def bench_memory(sizes=(256, 4096, 32768), durations=(2_000, 8_000)):
    rows = []
    for n in sizes:
        for steps in durations:
            out = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, str(n), str(steps)], capture_output=True,
                                 text=True, check=True).stdout.split()  # fmt: skip
            base, peak = (int(v) for v in out[-2:])
            rows.append({"trajectories": n, "steps": steps, "rss_before_mib": base / 1024, "peak_rss_mib": peak / 1024,
                         "growth_mib": (peak - base) / 1024})  # fmt: skip
    return rows


_RUN_CHILD = """
import resource, subprocess, sys, time
t = time.perf_counter()
rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL).returncode
print(rc, time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


def bench_long_run(duration: float = 200.0):
    """Peak RSS of one long ``brakevib simulate -o run.nc`` process, and of a 0.01 s run
    (the interpreter and libraries) for comparison."""

    brakevib = str(Path(sys.executable).with_name("brakevib"))
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, t in (("short", 0.01), ("long", duration)):
            path = Path(tmp) / f"{label}.nc"
            out = subprocess.run([sys.executable, "-c", _RUN_CHILD, brakevib, "simulate", "--duration", str(t), "-o",
                                  str(path)], capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
            rc, seconds, peak = int(out[0]), float(out[1]), int(out[2])
            rows[label] = {"duration_s": t, "exit_status": rc, "seconds": seconds, "peak_rss_mib": peak / 1024,
                           "file_mib": path.stat().st_size / 2**20 if path.exists() else None}  # fmt: skip
    return {"command": f"brakevib simulate --duration {duration:g} -o run.nc", "steps": int(round(duration / 1e-5)),
            **rows["long"], "short_run_peak_rss_mib": rows["short"]["peak_rss_mib"]}  # fmt: skip


def report_long_run(results: dict) -> None:
    results["long_run_memory"] = r = bench_long_run()
    print(f"\n9. `{r['command']}` ({r['steps']:.3g} steps): peak RSS {r['peak_rss_mib']:.0f} MiB "
          f"(a 0.01 s run: {r['short_run_peak_rss_mib']:.0f} MiB), {r['seconds']:.1f} s, "
          f"file {r['file_mib']:.0f} MiB, exit status {r['exit_status']}")  # fmt: skip


# -- 8: start-up ----------------------------------------------------------------------------

STARTUP = {
    "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
    "brakevib --help": ["--help"],
    "brakevib simulate --help": ["simulate", "--help"],
    "brakevib simulate --duration 0.01 --json": ["simulate", "--duration", "0.01", "--json"],
    "brakevib stability --pressure 4000 --speed 40 --json": ["stability", "--pressure", "4000", "--speed", "40",
                                                             "--json"],
}  # fmt: skip
"""Start-up figures: the command (arguments of ``brakevib`` unless a full command line)."""
COLD = {
    "simulate": ["simulate", "--duration", "0.01", "--json"],
    "stability": ["stability", "--pressure", "4000", "--speed", "40", "--json"],
    "bifurcation": ["bifurcation", "--vary", "pressure=1000:6000:3", "--speed", "40", "--duration", "0.01",
                    "--transient", "0.01", "--json"],
    "lyapunov": ["lyapunov", "--vary", "pressure=1000:6000:3", "--speed", "40", "--duration", "0.02",
                 "--transient", "0.01", "--json"],
    "ensemble": ["ensemble", "--vary", "pressure=1000:6000:3", "--duration", "0.01", "--transient", "0.005",
                 "--json"],
}  # fmt: skip
"""Commands run first on an empty numba cache: the bifurcation diagram and the plain
ensemble use the plain ensemble kernel, the Lyapunov diagram the tangent one."""


def _command(args: list[str]) -> list[str]:
    return args if args[0] == sys.executable else [str(Path(sys.executable).parent / "brakevib"), *args]


def _timed(args: list[str], env: dict | None = None) -> float:
    t = time.perf_counter()
    subprocess.run(_command(args), capture_output=True, check=True, env=env)
    return time.perf_counter() - t


def bench_startup(runs: int = 5) -> dict:
    """Median wall time of each command over ``runs`` (after one run that warms the
    caches), and its ratio to the numpy import measured in the same round."""
    out = {}
    for name, args in STARTUP.items():
        _timed(args)
        seconds = [_timed(args) for _ in range(runs)]
        out[name] = {"median_seconds": statistics.median(seconds), "seconds": seconds}
    numpy_import = out["python -c 'import numpy'"]["median_seconds"]
    for row in out.values():
        row["vs_numpy_import"] = row["median_seconds"] / numpy_import
    return out


def bench_cold_compile(commands: dict = COLD) -> dict:
    """Each command on an empty numba cache (NUMBA_CACHE_DIR a fresh directory), then
    again on the cache it filled: the difference is the time it waited for compilation."""
    out = {}
    for name, args in commands.items():
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            t = time.perf_counter()
            subprocess.run(_command(args), capture_output=True, check=True, env=env)
            cold_seconds = time.perf_counter() - t
            warm_seconds = _timed(args, env)
        out[name] = {"command": "brakevib " + " ".join(args), "cold_seconds": cold_seconds,
                     "warm_seconds": warm_seconds, "compile_seconds": cold_seconds - warm_seconds}  # fmt: skip
    return out


def report_startup(results: dict) -> None:
    print("\n8. start-up (median of 5, warm caches) and cold compile (empty numba cache)")
    columns = ["median_seconds", "vs_numpy_import"]
    print(table([{"command": k, **{c: fmt(v[c]) for c in columns}} for k, v in results["startup"].items()],
                ["command", *columns]))
    columns = ["cold_seconds", "warm_seconds", "compile_seconds"]
    print(table([{"command": v["command"], **{c: fmt(v[c]) for c in columns}} for v in results["cold_compile"].values()],
                ["command", *columns]))


# -- report --------------------------------------------------------------------------------


def table(rows, columns):
    widths = [max(len(c), *(len(f"{r.get(c, '')}") for r in rows)) for c in columns]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths))]
    for r in rows:
        lines.append("  ".join(f"{r.get(c, '')}".rjust(w) for c, w in zip(columns, widths)))
    return "\n".join(lines)


def fmt(x, digits=3):
    return "-" if x is None else (f"{x:.{digits}g}" if isinstance(x, float) else str(x))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    parser.add_argument("--quick", action="store_true",
                        help="every item, smaller: fewer sizes, a 21-value diagram, fewer work-precision points, "
                             "1e4 steps of the matrix ensemble, a 12 x 11 matrix map, 100 disturbances a value of the "
                             "basins sweep, 1e4 samples at the uq point, a 12 x 11 probability map of 512 samples a point")
    parser.add_argument("--only", choices=["startup", "memory", "stiff", "switching", "matrix-ensemble", "matrix-cea",
                                           "basins", "uq-point", "uq-map"], default=None,
                        help="run only this item (startup: 8, memory: 9, the peak memory of a 200 s run, stiff: 10, "
                             "the tanh brake's exponents, switching: 11, the auto treatment's speed, matrix-ensemble: "
                             "12, a matrix model's SIMD ensemble, matrix-cea: 13, a matrix model's stability map, "
                             "basins: 14, the brake's basins over the issue's sweep, uq-point: 15, 1e5 samples of the "
                             "brake's CEA, uq-map: 16, its probability map); its "
                             "results replace theirs in an existing bench.json")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg()
    results = {"machine": {"python": platform.python_version(), "cpu": platform.processor() or platform.machine(),
                           "cpus": available_threads(), "load_average_at_start": load,
                           "note": "other processes may share the CPUs: see load_average_at_start"}}  # fmt: skip
    print(f"brakevib benchmarks on {available_threads()} CPUs, load average {load[0]:.2f} at start")
    if args.only is not None:
        path = args.out / "bench.json"
        merged = json.loads(path.read_text()) if path.exists() else {}
        if args.only == "startup":
            results["startup"], results["cold_compile"] = bench_startup(), bench_cold_compile()
            report_startup(results)
            merged.update(startup=results["startup"], cold_compile=results["cold_compile"])
        else:  # an item's report and the key of its results
            report, key = {"stiff": (report_stiff, "stiff_lyapunov"), "switching": (report_switching, "switching"),
                           "matrix-ensemble": (report_matrix_ensemble, "matrix_ensemble"),
                           "matrix-cea": (report_matrix_cea, "matrix_cea"),
                           "uq-point": (report_uq_point, "uq_point"), "uq-map": (report_uq_map, "uq_map"),
                           "memory": (report_long_run, "long_run_memory"),
                           "basins": (lambda r: report_basins(r, args.quick), "basins")}[args.only]  # fmt: skip
            report(results)
            merged[key] = results[key]
        merged[f"{args.only}_machine"] = {**results["machine"], "load_average_at_end": os.getloadavg()}
        path.write_text(json.dumps(merged, indent=2, default=float))
        print(f"\nwritten: {path}")
        return

    results["single_rk4"] = single = bench_single()
    print(f"\n1. single-trajectory RK4 (rk4_segment, 1 thread): {single['steps_per_second']:.3g} steps/s")

    results["ensemble"] = ens = bench_ensemble(sizes=(8, 128) if args.quick else (8, 32, 128, 512))
    for r in ens:
        r["vs_single"] = r["steps_per_second"] / single["steps_per_second"]
    print("\n2. ensemble kernel")
    print(table([{k: fmt(v) for k, v in r.items()} for r in ens],
                ["trajectories", "threads", "steps", "seconds", "steps_per_second", "vs_single"]))  # fmt: skip

    flops = count_flops()
    peak = peak_flops()
    best = max(ens, key=lambda r: r["steps_per_second"])
    one = max((r for r in ens if r["threads"] == 1), key=lambda r: r["steps_per_second"])
    achieved = best["steps_per_second"] * flops["per_step"] / 1e9
    results["flops"] = {**flops, **peak, "achieved_gflops": achieved, "fraction_of_peak": achieved / peak["peak_gflops"],
                        "fraction_of_no_fma_256bit": achieved / peak["no_fma_256bit_gflops"],
                        "achieved_gflops_one_thread": one["steps_per_second"] * flops["per_step"] / 1e9}  # fmt: skip
    print(f"\n4. flops per RK4 step (counted in the kernel's IR): {flops['per_step']} "
          f"({flops['rhs_flops']} per rhs x 4 + {flops['rk4_combination_flops']}), {flops['divisions_per_step']} divisions")
    print(f"   achieved {achieved:.3g} GFLOP/s = {achieved / peak['peak_gflops']:.1%} of the theoretical peak "
          f"{peak['peak_gflops']:.3g} GFLOP/s ({peak['cores']} cores x {peak['ghz']:.2f} GHz x "
          f"{peak['flops_per_cycle_theoretical']}), {achieved / peak['no_fma_256bit_gflops']:.1%} of the no-FMA 256-bit "
          f"ceiling {peak['no_fma_256bit_gflops']:.3g}")  # fmt: skip

    results["bifurcation"] = bif = bench_bifurcation(21 if args.quick else 201)
    print(f"\n3. {bif['values']}-value orbit diagram, 1 s each at dt = 1e-6 ({bif['steps']:.3g} steps): "
          f"`{bif['command']}` {bif['command_seconds']:.2f} s from start to exit (the sweep "
          f"{bif['command_sweep_seconds']:.2f} s on the process pool, {bif['chunks']} chunks); brake_bifurcation in "
          f"this process's threads {bif['threads_seconds']:.2f} s; regimes {bif['regimes']}")  # fmt: skip

    results["memory"] = mem = bench_memory(sizes=(256, 4096) if args.quick else (256, 4096, 32768))
    print("\n6. peak memory (RSS) of a sweep against its size and duration")
    print(table([{k: fmt(v, 5) for k, v in r.items()} for r in mem],
                ["trajectories", "steps", "rss_before_mib", "peak_rss_mib", "growth_mib"]))  # fmt: skip

    p_ss, z_ss = stick_slip_state()
    p_sl = pack(SLIDING, SGN)
    pick = (lambda xs: xs[::3]) if args.quick else (lambda xs: xs)  # --quick: the loosest and tightest settings
    budget = 5.0 if args.quick else 20.0
    wps = [
        work_precision("sliding (4 kN, 40 km/h)", p_sl, sliding_state(), 0.02, pick([1e-5, 4e-6, 2e-6, 1e-6]),
                       pick([1e-4, 1e-6, 1e-8, 1e-10]), budget=budget),
        work_precision("stick-slip (15 kN, 5 km/h, sgn)", p_ss, z_ss, 0.02, pick([4e-6, 2e-6, 1e-6, 5e-7]),
                       pick([1e-3, 1e-5, 1e-7, 1e-9]), budget=budget),
    ]  # fmt: skip
    results["work_precision"] = wps
    results["work_precision_plot"] = plot_work_precision(wps, args.out / "work_precision.png")
    results["scipy_matched"] = {wp["regime"]: matched_ratios(wp) for wp in wps}
    print("\n5, 7. work-precision: error of the final velocities against time per trajectory")
    for wp in wps:
        print(f"  {wp['regime']} (reference {wp['reference']}, its own error {wp['reference_self_error']:.2g})")
        print(table([{k: fmt(v) for k, v in pt.items()} for pt in wp["points"]],
                    ["method", "setting", "error", "seconds", "rhs_calls"]))  # fmt: skip
    print("\n  time ratio solve_ivp / ensemble RK4 at the same accuracy (smallest over each method's runs)")
    for regime, m in results["scipy_matched"].items():
        parts = []
        for method, r in m.items():
            if r is None:
                parts.append(f"{method} -")
            elif r["bound"]:
                parts.append(f"{method} >= {r['ratio']:.3g}x (rtol {r['rtol']:g} ran out of its {r['seconds']:.0f} s)")
            else:
                parts.append(f"{method} {r['ratio']:.3g}x (rtol {r['rtol']:g}: error {r['error']:.2g} vs RK4 "
                             f"dt {r['rk4_dt']:g}: {r['rk4_error']:.2g})")  # fmt: skip
        print(f"  {regime}: " + "; ".join(parts))
    results["diffrax"] = dfx = bench_diffrax()
    if "skipped" in dfx:
        print(f"\n  diffrax: skipped ({dfx['skipped']})")
    else:
        print(f"\n  diffrax (Tsit5 fixed step under jax.vmap, {dfx['trajectories']} runs): "
              f"{dfx['steps_per_second']:.3g} steps/s, ensemble {dfx['ensemble_steps_per_second']:.3g} steps/s, "
              f"time ratio {dfx['ratio_time_diffrax_over_ensemble']:.3g}x (compile {dfx['compile_seconds']:.1f} s)")  # fmt: skip
    results["startup"], results["cold_compile"] = bench_startup(), bench_cold_compile()
    report_startup(results)
    report_long_run(results)
    report_stiff(results)
    report_switching(results)
    report_matrix_ensemble(results, args.quick)
    report_matrix_cea(results, args.quick)
    report_basins(results, args.quick)
    report_uq_point(results, args.quick)
    report_uq_map(results, args.quick)
    results["load_average_at_end"] = os.getloadavg()
    path = args.out / "bench.json"
    path.write_text(json.dumps(results, indent=2, default=float))
    print(f"\nwritten: {path}")


if __name__ == "__main__":
    main()
