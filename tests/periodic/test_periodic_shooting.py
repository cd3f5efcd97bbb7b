"""Periodic orbits by shooting (issue 9) against independent results: the Hopf normal
form's circles (radius sqrt(mu), period 2 pi / omega, radial multiplier exp(-2 mu T)),
finite-difference monodromy matrices, the trivial multiplier of autonomous cycles, and the
belt's stick-slip benchmark cycle (piecewise solution of the stick-slip issue)."""

import math

import numpy as np
import pytest

from brakevib.model.belt import BELT_CONTACTS
from brakevib.model.friction import FrictionLaw
from brakevib.model.hopf import HOPF
from brakevib.errors import DivergenceError
from brakevib.periodic import ConvergenceError, EventFlow, SlidingFlow, SmoothFlow, guess_from_simulation, shoot
from brakevib.periodic.shooting import guess_from_mode
from brakevib.simulation import belt_vector
from brakevib.stability import BeltProblem, BrakeProblem

BENCHMARK = dict(m=1.0, k=1.0, c=0.0, N=1.0, mu_s=1.0, belt_speed=0.2, delta=3.0)
"""The stick-slip issue's belt: decaying law, piecewise reference in docs/stickslip.md."""
BENCHMARK_PERIOD, BENCHMARK_AMPLITUDE = 12.0010312948, 0.844688683
CUBIC_BELT = dict(c=0.05, belt_speed=0.47)
"""The belt with the paper's cubic law, sliding throughout on a cycle below its Hopf point."""


def fd_monodromy(flow, z, T, p, eps):
    """Central differences of the flow map over one period, column by column."""
    n = z.size
    M = np.empty((n, n))
    for j in range(n):
        dz = np.zeros(n)
        dz[j] = eps[j]
        M[:, j] = (flow(z + dz, T, p, False).end - flow(z - dz, T, p, False).end) / (2 * eps[j])
    return M


@pytest.mark.parametrize("mu, omega", [(0.25, 2.0), (0.04, 1.0)])
def test_hopf_normal_form_cycle_is_the_circle_of_radius_sqrt_mu(mu, omega):
    p = HOPF.pack({"mu": mu, "omega": omega})
    orbit = shoot(SmoothFlow(HOPF), p, np.array([1.5 * math.sqrt(mu), 0.3]), 0.8 * 2 * math.pi / omega)
    assert orbit.period == pytest.approx(2 * math.pi / omega, rel=1e-10)
    assert orbit.amplitude("x") == pytest.approx(math.sqrt(mu), rel=1e-8)
    assert np.hypot(*orbit.state) == pytest.approx(math.sqrt(mu), rel=1e-9)
    # radial multiplier exp(T d(r')/dr) at r^2 = mu: exp(-2 mu T)
    assert abs(orbit.multipliers[0] - 1) < 1e-9
    assert orbit.multipliers[1].real == pytest.approx(math.exp(-2 * mu * orbit.period), rel=1e-8)
    assert orbit.stable


def test_unstable_cycle_of_the_subcritical_normal_form_is_found_too():
    # r' = r (mu + r^2 - r^4): at mu = -0.16 cycles at r^2 = 0.2 (unstable) and 0.8 (stable)
    p = HOPF.pack({"mu": -0.16, "a": 1.0, "b": -1.0})
    small = shoot(SmoothFlow(HOPF), p, np.array([0.5, 0.0]), 6.0)
    large = shoot(SmoothFlow(HOPF), p, np.array([0.85, 0.0]), 6.0)
    assert small.amplitude("x") ** 2 == pytest.approx(0.2, rel=1e-8)
    assert large.amplitude("x") ** 2 == pytest.approx(0.8, rel=1e-8)
    # d(r')/dr = 2 r^2 (1 - 2 r^2) at the cycle: +0.24 and -0.96
    T = 2 * math.pi
    assert small.multipliers[0].real == pytest.approx(math.exp(0.24 * T), rel=1e-7)
    assert large.multipliers[1].real == pytest.approx(math.exp(-0.96 * T), rel=1e-6)
    assert not small.stable and large.stable


@pytest.fixture(scope="module")
def cubic_belt_cycle():
    problem = BeltProblem(CUBIC_BELT)
    flow = SmoothFlow(problem.system)
    p = problem.vector()
    z, T = guess_from_mode(problem, amplitude=0.25)
    return flow, p, shoot(flow, p, z, T)


def test_trivial_multiplier_and_finite_difference_monodromy_of_a_smooth_cycle(cubic_belt_cycle):
    flow, p, orbit = cubic_belt_cycle
    assert abs(orbit.trivial_multiplier - 1) < 1e-9
    # the monodromy maps the flow direction onto itself (the trivial eigenvector)
    f = flow.field(orbit.state, p)
    assert np.max(np.abs(orbit.monodromy @ f - f)) < 1e-8 * np.max(np.abs(f))
    M = fd_monodromy(flow, orbit.state, orbit.period, p, 1e-5 * orbit.amplitudes)
    assert np.max(np.abs(M - orbit.monodromy)) < 1e-6 * np.max(np.abs(M))


@pytest.fixture(scope="module")
def brake_cycle():
    """A self-excited disc-brake cycle sliding throughout: 30 km/h, just above the onset."""
    problem = BrakeProblem()
    p = problem.vector({"pressure": 12600.0, "speed": 30.0})
    flow = SmoothFlow(problem.system)
    z, T = guess_from_mode(problem, {"pressure": 12600.0, "speed": 30.0}, amplitude=1e-3, coordinate="x2")
    return flow, p, shoot(flow, p, z, T, tol=1e-9)


def test_brake_cycle_monodromy_matches_finite_differences(brake_cycle):
    flow, p, orbit = brake_cycle
    assert 1 / orbit.period == pytest.approx(275.7, abs=0.5)  # the disc's tangential mode
    assert abs(orbit.trivial_multiplier - 1) < 1e-8
    scale = np.maximum(orbit.amplitudes, 1e-3 * orbit.amplitudes.max())
    M = fd_monodromy(flow, orbit.state, orbit.period, p, 1e-4 * scale)
    # compare columns in the scaled variables
    S = np.diag(scale)
    err = np.linalg.inv(S) @ (M - orbit.monodromy) @ S
    assert np.max(np.abs(err)) < 1e-5 * np.max(np.abs(np.linalg.inv(S) @ M @ S))
    assert orbit.stable  # supercritical onset: the small cycle above it attracts


def test_sliding_flow_is_the_sgn_flow_while_sliding_and_goes_on_past_grazing(brake_cycle):
    """Holding the pads in slip changes nothing while they slide: over the brake's cycle
    at 12600 N the end state and the monodromy are the sgn flow's. From the same cycle
    blown up fourfold the disc overtakes the pads: the sgn flow's orbit sticks and its
    step control crawls on the jump (what stopped the cubic law's branch before grazing),
    the sliding flow goes on, its sliding velocity rising through 0 smoothly."""
    from brakevib.stability.problem import sliding_margin

    flow, p, orbit = brake_cycle
    sliding = SlidingFlow(flow.system)
    a, b = flow(orbit.state, orbit.period, p), sliding(orbit.state, orbit.period, p)
    scale = np.maximum(orbit.amplitudes, 1e-3 * orbit.amplitudes.max())
    assert np.max(np.abs(a.end - b.end) / scale) < 1e-9
    S = np.diag(scale)
    assert np.max(np.abs(np.linalg.inv(S) @ (a.monodromy - b.monodromy) @ S)) < 1e-7
    assert np.array_equal(sliding.field(orbit.state, p), flow.field(orbit.state, p))
    z_eq = BrakeProblem().equilibrium(p)
    far = z_eq + 4.0 * (orbit.state - z_eq)
    with pytest.raises(DivergenceError, match="evaluations"):
        SmoothFlow(flow.system, max_evaluations=60_000)(far, orbit.period, p, False)
    run = sliding(far, orbit.period, p, False)
    assert sliding_margin(flow.system, run.states, p) > 0.5  # m/s (0.93): past grazing, no stick


@pytest.fixture(scope="module")
def benchmark():
    p = belt_vector(BENCHMARK, FrictionLaw.of("decaying", "event"))
    flow = EventFlow(BELT_CONTACTS, rtol=1e-12, atol=1e-14)
    return flow, p, shoot(flow, p, np.array([0.0, -0.5]), 11.0)


def test_stick_slip_benchmark_cycle_by_shooting_from_a_rough_guess(benchmark):
    _, _, orbit = benchmark
    # the rough guess: q = 0, q' = -0.5 m/s, T = 11 s; the reference to its 12 digits
    assert abs(orbit.period / BENCHMARK_PERIOD - 1) < 1e-10
    assert abs(orbit.amplitude("q") / BENCHMARK_AMPLITUDE - 1) < 1e-8
    assert orbit.transitions == 2  # one stick, one release per period
    assert abs(orbit.trivial_multiplier - 1) < 1e-9
    # the stick phase forgets every perturbation: the other multiplier is 0
    assert abs(orbit.multipliers[1]) < 1e-9
    assert orbit.stable


def section_return(flow, p, orbit, start):
    """Where a simulation from ``start`` (on the cycle's section, off the cycle) first
    returns to the section n . (z - z*) = 0, n = f(z*), after half a period: the sample
    before the crossing, then Newton on the crossing time along the flow."""
    n = flow.field(orbit.state, p)
    run = flow(start, 1.5 * orbit.period, p, False)
    g = (run.states - orbit.state) @ n
    i = next(i for i in range(1, g.size) if run.times[i] > 0.5 * orbit.period and g[i - 1] < 0 <= g[i])
    z, dt = run.states[i - 1], (run.times[i] - run.times[i - 1]) * g[i - 1] / (g[i - 1] - g[i])
    for _ in range(4):
        end = flow(z, dt, p, False).end
        dt -= ((end - orbit.state) @ n) / (flow.field(end, p) @ n)
    return flow(z, dt, p, False).end


def decay_of_perturbation(flow, p, orbit, size):
    """|deviation at the first return| / |deviation at the start| for a start on the
    section off the cycle along the return map's eigenvector (a 2-state system)."""
    values, vectors = np.linalg.eig(orbit.monodromy)
    k = int(np.argmin(np.abs(values - 1)))
    w, f = np.real(vectors[:, 1 - k]), flow.field(orbit.state, p)
    direction = w - f * (f @ w) / (f @ f)  # into the section along the flow: P' w_s = m w_s
    start = orbit.state + size * direction / np.linalg.norm(direction)
    back = section_return(flow, p, orbit, start)
    return np.linalg.norm(back - orbit.state) / size, values[1 - k]


def test_smooth_cycle_multiplier_is_the_decay_of_a_perturbed_simulation(cubic_belt_cycle):
    flow, p, orbit = cubic_belt_cycle
    ratio, multiplier = decay_of_perturbation(flow, p, orbit, 1e-4)
    assert 0.05 < multiplier.real < 0.95  # a genuine contraction to compare
    assert ratio == pytest.approx(abs(multiplier), rel=1e-3)  # O(size) nonlinear part


def test_benchmark_multiplier_zero_is_the_decay_of_a_perturbed_simulation(benchmark):
    """Multiplier 0: a perturbed start is back on the cycle at its first return, up to the
    integration error, whatever the size of the perturbation."""
    flow, p, orbit = benchmark
    for size in (1e-2, 1e-3):
        ratio, multiplier = decay_of_perturbation(flow, p, orbit, size)
        assert abs(multiplier) < 1e-9
        assert ratio < 1e-7


def test_event_flow_monodromy_matches_finite_differences():
    """With damping the belt's cycle is still a stick-slip cycle; the saltation-carried
    monodromy against central differences of the event-driven flow."""
    p = belt_vector({**BENCHMARK, "c": 0.05}, FrictionLaw.of("decaying", "event"))
    flow = EventFlow(BELT_CONTACTS, rtol=1e-12, atol=1e-14)
    orbit = shoot(flow, p, np.array([0.0, -0.5]), 11.0)
    M = fd_monodromy(flow, orbit.state, orbit.period, p, np.array([1e-6, 1e-6]))
    assert np.max(np.abs(M - orbit.monodromy)) < 1e-5
    assert abs(orbit.trivial_multiplier - 1) < 1e-9


def test_guess_from_simulation_then_shoot_finds_the_attracting_cycle(benchmark):
    flow, p, orbit = benchmark
    z, T = guess_from_simulation(flow, p, np.zeros(2), 50.0, 40.0)
    again = shoot(flow, p, z, T)
    assert again.period == pytest.approx(BENCHMARK_PERIOD, rel=1e-10)


def test_no_cycle_is_a_convergence_error():
    # mu < 0 in the supercritical form: only the focus, no cycle to converge to
    p = HOPF.pack({"mu": -0.5})
    with pytest.raises(ConvergenceError):
        shoot(SmoothFlow(HOPF), p, np.array([0.5, 0.0]), 6.0, max_iterations=8)


@pytest.mark.parametrize("mu, a", [(0.25, -1.0), (-0.5, 1.0), (0.01, -1.0)])
def test_hopf_estimate_recovers_the_normal_form_coefficient(mu, a):
    """r' = r (mu + a r^2): the probe's growth gives a, and the cycle's radius sqrt(-mu / a)."""
    from brakevib.periodic.shooting import hopf_estimate
    from brakevib.stability import StabilityProblem

    problem = StabilityProblem(HOPF, {"mu": mu, "a": a})
    estimate = hopf_estimate(SmoothFlow(HOPF), problem, probe=0.1, coordinate="x")
    assert estimate.growth == pytest.approx(mu, rel=1e-12)
    assert estimate.coefficient == pytest.approx(a, rel=1e-5)
    assert estimate.amplitude == pytest.approx(math.sqrt(-mu / a), rel=1e-5)
