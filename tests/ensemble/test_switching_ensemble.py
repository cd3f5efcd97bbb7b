"""Stick-slip on the ensemble engine (``run_ensemble(..., switching=True)``, issue 14):
every lane is the trajectory run alone by ``run_switching``, bit for bit, switches and
the tangent vector's saltation jumps included; the belt's stick-slip benchmark (the
piecewise solution of docs/stickslip.md) comes out of the engine's reducers."""

import numpy as np
import pytest

from brakevib import BrakeParameters, ParameterError, steady_sliding
from brakevib.ensemble.run import Reducer, run_ensemble
from brakevib.integrate.switching import run_switching
from brakevib.model.belt import BELT
from brakevib.model.brake import BRAKE, pack
from brakevib.model.friction import FrictionLaw
from brakevib.model.lorenz import LORENZ
from brakevib.simulation import belt_vector
from brakevib.stickslip.reference import belt_cycle

DT = 2e-6


@pytest.fixture(scope="module")
def brakes():
    """Nine brakes at 15 kN, 3 ... 35 km/h (two blocks), each starting with its pads at
    vr = 0 and a different kick of the disc: they stick, slip and reverse at their own times."""
    P, Z = [], []
    for i, kmh in enumerate(np.linspace(3.0, 35.0, 9)):
        params = BrakeParameters().with_(pressure=15000.0, speed=kmh / 3.6)
        z0 = steady_sliding(params)
        z0[8] -= params.speed * (1.0 + 0.05 * i)
        P.append(pack(params, FrictionLaw.of("cubic", "event")))
        Z.append(z0)
    return np.array(P), np.array(Z)


def test_every_lane_is_the_trajectory_run_alone_bit_for_bit(brakes):
    P, Z = brakes
    n_steps, every = 12_000, 40
    direction = np.full(12, 12**-0.5)
    reducer = Reducer(samples="strobe", coordinate=2, capacity=n_steps // every, strobe_every=every,
                      lyapunov_every=every, lyapunov_method="tangent", lyapunov_direction=tuple(direction))  # fmt: skip
    res = run_ensemble(BRAKE, P, Z, DT, n_steps, reducer, switching=True, threads=1)
    switches = 0
    for i in range(len(P)):
        alone = run_switching(BRAKE, P[i], Z[i], dt=DT, n_steps=n_steps, every=every, tangent=direction[:, None],
                              qr_every=every)  # fmt: skip
        switches += len(alone.transitions)
        assert np.array_equal(res.final_state[i], alone.final_state)
        assert np.array_equal(res.samples[i], alone.states[1:, 2])
        assert np.array_equal(res.modes[i], alone.final_modes)
        assert res.lyapunov_sums[i, 0] == alone.log_r[0]
    assert switches > 9 * 5  # measured: each trajectory switches many times in these 24 ms
    # the split into threads does not matter either
    again = run_ensemble(BRAKE, P, Z, DT, n_steps, reducer, switching=True, threads=2)
    assert np.array_equal(again.final_state, res.final_state)


def test_brake_simd_path_equals_the_per_lane_path_bit_for_bit(brakes):
    """The brake's own kernel (SIMD sgn steps, kept where they are the slip modes' steps,
    the other lanes redone with the switching step) gives every lane's run alone."""
    P, Z = brakes
    n_steps, every = 12_000, 40
    reducer = Reducer(samples="strobe", coordinate=2, capacity=n_steps // every, strobe_every=every,
                      observables=((0.0,) * 8 + (1.0,) + (0.0,) * 3,))  # fmt: skip
    fast = run_ensemble(BRAKE, P, Z, DT, n_steps, reducer, switching=True, threads=1)
    generic = run_ensemble(BRAKE, P, Z, DT, n_steps, reducer, switching=True, threads=1, path="generic")
    for key in ("final_state", "samples", "ranges", "modes", "status"):
        assert np.array_equal(getattr(fast, key), getattr(generic, key)), key
    for i in (0, 4, 8):
        alone = run_switching(BRAKE, P[i], Z[i], dt=DT, n_steps=n_steps, every=every)
        assert np.array_equal(fast.samples[i], alone.states[1:, 2])
        assert np.array_equal(fast.final_state[i], alone.final_state)
    for other in (Reducer(samples="maxima", coordinate=2, capacity=200, transient=n_steps // 2),
                  Reducer(samples="poincare", coordinate=2, plane=(0.0,) * 8 + (1.0,) + (0.0,) * 3, direction=1,
                          capacity=200, interpolation="hermite")):  # fmt: skip
        a = run_ensemble(BRAKE, P, Z, DT, n_steps, other, switching=True)
        b = run_ensemble(BRAKE, P, Z, DT, n_steps, other, switching=True, path="generic")
        assert a.sample_count.min() > 0
        assert np.array_equal(a.samples, b.samples, equal_nan=True)
        assert np.array_equal(a.sample_times, b.sample_times, equal_nan=True)


def test_brake_simd_tangent_path_equals_the_per_lane_path_bit_for_bit(brakes):
    """The tangent method on the brake's own kernel (SIMD sgn steps of the state and its
    tangent vector, kept where they are the slip modes' steps; the mode step or the
    switching step, saltation jumps included, elsewhere) gives the per-lane kernel's
    numbers and every lane's run alone, for each law of the sgn kind, sliding (6 kN) or
    sticking (15 kN)."""
    P, Z = brakes
    rng = np.random.default_rng(1)
    for law in (FrictionLaw.of("cubic", "event"), FrictionLaw.of("decaying", "event", delta=0.5),
                FrictionLaw.of("coulomb", "event")):  # fmt: skip
        for kmh in (10.0, 50.0):
            params = BrakeParameters().with_(pressure=6000.0, speed=kmh / 3.6)
            z0 = steady_sliding(params, law)
            z0[6:] += rng.normal(size=6) * 1e-3
            P = np.vstack([P, pack(params, law)])
            Z = np.vstack([Z, z0])
    n_steps, every = 12_000, 40
    direction = tuple(np.full(12, 12**-0.5))
    for reducer in (Reducer(samples="strobe", coordinate=2, capacity=n_steps // every, strobe_every=every,
                            lyapunov_every=every, lyapunov_method="tangent", lyapunov_direction=direction,
                            observables=((0.0,) * 8 + (1.0,) + (0.0,) * 3,)),
                    Reducer(samples="poincare", coordinate=2, plane=(0.0,) * 8 + (1.0,) + (0.0,) * 3, direction=1,
                            capacity=200, interpolation="hermite", lyapunov_every=every, lyapunov_method="tangent",
                            lyapunov_blocks=4)):  # fmt: skip
        fast = run_ensemble(BRAKE, P, Z, DT, n_steps, reducer, switching=True, threads=1)
        generic = run_ensemble(BRAKE, P, Z, DT, n_steps, reducer, switching=True, threads=1, path="generic")
        assert (fast.status == -1).all() and fast.sample_count.min() > 0
        for key in ("final_state", "samples", "sample_times", "ranges", "modes", "lyapunov_sums"):
            assert np.array_equal(getattr(fast, key), getattr(generic, key), equal_nan=True), key
        strobed = fast if reducer.samples == "strobe" else strobed
    for i in (0, 8, 9, 12, 14):  # stick-slip, then sliding under each law
        alone = run_switching(BRAKE, P[i], Z[i], dt=DT, n_steps=n_steps, every=every,
                              tangent=np.array(direction)[:, None], qr_every=every)  # fmt: skip
        assert np.array_equal(strobed.final_state[i], alone.final_state)
        assert np.array_equal(strobed.samples[i], alone.states[1:, 2])
        assert strobed.lyapunov_sums[i, 0] == alone.log_r[0]


def test_belt_benchmark_cycle_on_the_ensemble_engine():
    """Period and amplitude of the benchmark cycle from Hermite-located Poincare crossings of
    q' = 0 (the extremes of q) against the piecewise solution: 12.0010312948 s, 0.844688683 m."""
    p = belt_vector(dict(m=1.0, k=1.0, c=0.0, N=1.0, mu_s=1.0, belt_speed=0.2, delta=3.0),
                    FrictionLaw.of("decaying", "event"))  # fmt: skip
    ref = belt_cycle(p, rtol=1e-12, atol=1e-14)
    dt, n_steps, transient = 0.01, 40_000, 10_000
    found = {}
    for direction in (-1, 1):  # q' falling through 0: maxima of q; rising: minima
        reducer = Reducer(samples="poincare", coordinate=0, plane=(0.0, 1.0), direction=direction, capacity=100,
                          transient=transient, interpolation="hermite")  # fmt: skip
        res = run_ensemble(BELT, p[None], np.zeros((1, 2)), dt, n_steps, reducer, switching=True)
        count = int(res.sample_count[0])
        found[direction] = (res.sample_times[0, :count], res.samples[0, :count])
    times, highs = found[-1]
    period = np.mean(np.diff(times))
    amplitude = 0.5 * (highs.mean() - found[1][1].mean())
    assert period == pytest.approx(12.0010312948, rel=1e-6)  # measured: 8.1e-10 relative (dt = 0.01 s)
    assert amplitude == pytest.approx(0.844688683, rel=1e-6)  # measured: 1.0e-9 relative to the piecewise value
    assert period == pytest.approx(ref.period, rel=1e-6) and amplitude == pytest.approx(ref.amplitude, rel=1e-6)


def test_a_lane_leaving_the_box_stops_alone(brakes):
    P, Z = brakes
    Z = Z.copy()
    Z[3, 8] = 80.0  # beyond the box |z| <= 50 from the first step
    for path in ("auto", "generic"):
        res = run_ensemble(BRAKE, P, Z, DT, 2000, switching=True, bound=50.0, path=path)
        assert res.status[3] == 1 and res.diverged_at[3] == pytest.approx(DT)
        assert (np.delete(res.status, 3) == -1).all()
        alone = run_switching(BRAKE, P[4], Z[4], dt=DT, n_steps=2000, bound=50.0)
        assert np.array_equal(res.final_state[4], alone.final_state)


def test_what_switching_ensembles_refuse(brakes):
    P, Z = brakes
    with pytest.raises(ParameterError, match="tangent method"):
        run_ensemble(BRAKE, P, Z, DT, 100, Reducer(lyapunov_every=10), switching=True)
    with pytest.raises(ParameterError, match="no friction contacts"):
        run_ensemble(LORENZ, LORENZ.pack()[None], np.ones((1, 3)), 0.01, 100, switching=True)
    with pytest.raises(ParameterError, match="modes have shape"):
        run_ensemble(BRAKE, P, Z, DT, 100, switching=True, modes=np.zeros((2, 2)))
