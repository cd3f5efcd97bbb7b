"""Continuation through grazing with the paper's cubic law (issue 14): the brake's
supercritical branch of smooth cycles grows with the pressure until the disc's velocity
amplitude reaches the sliding speed, and goes on along stick-slip cycles. Run as the
command (`brakevib continuation --from-hopf --vary pressure --speed V`, in this process),
checked against what does not come from the continuation: the grazing cycle integrated
on its own by the paper's sgn model (scipy DOP853, dense output) touches vr = 0 and no
more, and the stick-slip points are the cycles shot from event-driven runs started in a
stick."""

import contextlib
import io
import json

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from brakevib.cli.main import main
from brakevib.model.brake import BRAKE_CONTACTS, SPEED, relative_velocities
from brakevib.model.friction import FrictionLaw
from brakevib.periodic import EventFlow, guess_from_simulation, shoot
from brakevib.stability import BrakeProblem
from brakevib.stickslip import integrate_events


def continuation(cwd, speed: float, *options: str) -> dict:
    """``brakevib continuation --from-hopf --vary pressure --speed SPEED --json`` in ``cwd``:
    large first steps (the smooth branch in a few points) and no orbit diagram."""
    out = io.StringIO()
    argv = ["continuation", "--from-hopf", "--vary", "pressure", "--speed", str(speed), "--step", "2",
            "--samples", "0", *options, "--json"]  # fmt: skip
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out):
        assert main(argv) == 0, argv
    return json.loads(out.getvalue())


@pytest.fixture(scope="module")
def at_30(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("grazing30")
    result = continuation(cwd, 30, "--friction-model", "sgn", "--max-points", "8", "-o", "branch.nc")
    with xr.open_dataset(cwd / "branch.nc") as ds:
        return result, ds.load()


def largest_sliding_velocity(pressure: float, speed: float, state: np.ndarray, period: float) -> float:
    """max over one period of the pads' sliding velocities vr1, vr3 [m/s] from ``state``,
    the sgn model integrated by scipy's DOP853 (rtol 1e-12), the maximum of its dense
    output refined by a bounded scalar search."""
    problem = BrakeProblem(friction=FrictionLaw.of("cubic", "sgn"))
    p = problem.vector({"pressure": pressure, "speed": speed})
    system = problem.system
    sol = solve_ivp(lambda t, z: system.f(t, z, p), (0.0, period), state, method="DOP853", rtol=1e-12, atol=1e-15,
                    dense_output=True)  # fmt: skip
    assert sol.status == 0
    swing = np.ptp(sol.y, axis=1)
    for block in (slice(0, 6), slice(6, 12)):  # displacements, velocities: back where it started, it is a cycle
        assert np.max(np.abs(sol.y[block, -1] - state[block])) < 1e-8 * np.max(swing[block])
    grid = np.linspace(0.0, period, 4001)
    best = -np.inf
    for k in range(2):
        vr = relative_velocities(sol.sol(grid).T, p[SPEED])[k]
        i = int(np.argmax(vr))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        peak = minimize_scalar(lambda t: -relative_velocities(sol.sol(t), p[SPEED])[k], bounds=(lo, hi),
                               method="bounded", options={"xatol": 1e-13})  # fmt: skip
        best = max(best, -peak.fun, vr[i])
    return float(best)


def shot_from_a_stick(pressure: float, speed: float, period: float, duration: float = 0.8):
    """The stick-slip cycle at ``pressure``: an event-driven run of ``duration`` s from the
    brake's start in a stick (the disc kicked to the pads' speed), the first return to a
    section through the late state where the disc is farthest out (x2 largest: at rest
    there, the pads slide at -v; the flow crosses the section briskly), Newton on the
    event-driven flow."""
    problem = BrakeProblem(friction=FrictionLaw.of("cubic", "event"))
    p = problem.vector({"pressure": pressure, "speed": speed})
    start = problem.far_states(p, problem.equilibrium(p))[1]
    run = integrate_events(BRAKE_CONTACTS, p, start, duration, sample_interval=2e-5, rtol=1e-9, atol=1e-12)
    late = run.states[run.times > duration - 3 * period]
    assert np.max(relative_velocities(late, p[SPEED])[0]) > -1e-9  # it sticks
    flow = EventFlow(BRAKE_CONTACTS, rtol=1e-10, atol=1e-13)
    x2 = problem.system.state_names.index("x2")
    z, T = guess_from_simulation(flow, p, late[np.argmax(late[:, x2])], 0.0, 3 * period)
    return shoot(flow, p, z, T, tol=1e-10)


def grazing_of(result: dict) -> dict:
    (g,) = [s for s in result["special_points"] if s["type"] == "grazing"]
    return g


def test_cubic_brake_at_30_kmh_lists_the_grazing_point_near_12975_N(at_30):
    result, ds = at_30
    assert [s["type"] for s in result["special_points"]] == ["hopf", "grazing"]
    g = grazing_of(result)
    # measured: 12974.99298 N (the sliding flow's cycle; the sgn flow's trial orbits crawled on the jump before)
    assert g["value"] == pytest.approx(12975.0, abs=0.5)
    assert "passes through grazing onto stick-slip cycles" in g["note"]
    kinds = list(ds["kind"].values)
    first = kinds.index("stick-slip")
    assert set(kinds[:first]) == {"smooth"} and set(kinds[first:]) == {"stick-slip"} and len(kinds) - first >= 4
    assert result["stopped"] == "max_points reached" and result["through_grazing"] is True
    # the grazing cycle is the last smooth point: every smooth cycle before it slides throughout
    index = first - 1
    assert ds["pressure"].values[index] == g["value"]
    margins = ds["sliding_margin"].values
    assert ds["sliding_margin"].attrs["units"] == "m/s" and np.all(margins[:index] < -1e-3)
    # integrated on its own by the sgn model, the grazing cycle's largest sliding velocity is 0: it touches the
    # disc's speed (the largest of the 800 samples alone would miss the peak by up to 6e-5 m/s)
    touch = largest_sliding_velocity(g["value"], 30.0, ds["cycle_state"].values[index], float(ds["period"][index]))
    assert abs(touch) < 1e-7
    assert abs(margins[index]) < 1e-8


def test_cubic_brake_stick_slip_points_equal_cycles_shot_from_event_driven_runs(at_30):
    """The first stick-slip point (nearest grazing, where the cycle attracts slowest: at
    0.4 s from the stick the run is still outside Newton's reach, at 0.6 s inside) and
    the last, against cycles shot from event-driven runs."""
    result, ds = at_30
    stick = [pt for pt in result["branch"] if pt["kind"] == "stick-slip"]
    for pt in (stick[0], stick[-1]):
        orbit = shot_from_a_stick(pt["value"], 30.0, pt["period_s"])
        # measured: period to 4e-16, amplitude of x2 to 7e-12 relative
        assert orbit.period == pytest.approx(pt["period_s"], rel=1e-10), pt["value"]
        assert orbit.amplitude("x2") == pytest.approx(pt["amplitude"], rel=1e-9), pt["value"]
        assert orbit.transitions == pt["transitions_per_period"] == 4 and orbit.stable == pt["stable"]
    assert stick[0]["value"] > grazing_of(result)["value"]


@pytest.fixture(scope="module")
def at_10(tmp_path_factory):
    return continuation(tmp_path_factory.mktemp("grazing10"), 10, "--friction-model", "sgn", "--max-points", "5")


@pytest.mark.parametrize("speed", [10, 60])
def test_cubic_brake_passes_grazing_at_10_and_60_kmh(speed, at_10, tmp_path):
    result = at_10 if speed == 10 else continuation(tmp_path, speed, "--friction-model", "sgn", "--max-points", "11")
    g = grazing_of(result)
    points = result["branch"]
    index = [pt["value"] for pt in points].index(g["value"])
    assert {pt["kind"] for pt in points[:index + 1]} == {"smooth"}
    stick = points[index + 1:]
    assert len(stick) >= 2 and all(pt["kind"] == "stick-slip" and pt["value"] > g["value"] for pt in stick)
    orbit = shot_from_a_stick(stick[-1]["value"], float(speed), stick[-1]["period_s"])
    assert orbit.period == pytest.approx(stick[-1]["period_s"], rel=1e-10)
    assert orbit.amplitude("x2") == pytest.approx(stick[-1]["amplitude"], rel=1e-9)


def test_continuation_is_the_same_under_the_event_driven_treatment(at_10, tmp_path):
    """Every treatment with the law's jump at vr = 0 follows the same sliding cycles to
    grazing and the same event-driven stick-slip cycles after it."""
    event = continuation(tmp_path, 10, "--friction-model", "event", "--max-points", "5")
    assert event["branch"] == at_10["branch"] and event["special_points"] == at_10["special_points"]
