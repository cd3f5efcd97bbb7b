"""One vocabulary across the commands (issue 12): ``--friction-law`` and
``--friction-model`` mean the same law and treatment in every command, the removed
``--friction`` names its new spelling, ``--speed`` is the sliding speed of every system
that has one, and ``--vary`` takes units."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from brakevib.cli.main import main
from brakevib.model.friction import FrictionLaw
from brakevib.model.parameters import BrakeParameters

COMMANDS = ("simulate", "bifurcation", "lyapunov", "ensemble", "stability", "periodic-orbit", "continuation",
            "basins", "uq")
REQUIRED = {"ensemble": ["--vary", "pressure=4000"], "bifurcation": ["--vary", "pressure=4000"],
            "continuation": ["--from-hopf", "--vary", "pressure"],
            "uq": ["--distribution", "mu_s=normal(0.57, 0.02)"]}  # fmt: skip
"""What a command needs besides the option under test to get as far as parsing it."""
BENCHMARK_PERIOD = 12.0010312948
"""The belt's stick-slip cycle (m = k = N = mu_s = 1, c = 0, decaying law delta = 3 s/m,
belt at 0.2 m/s): the piecewise solution of docs/stickslip.md."""
BELT_BENCHMARK = ["--system", "belt", "--set", "c=0", "--set", "mu_s=1"]
BELT_HOPF = ["--system", "belt", "--set", "c=0.05", "--set", "mu_s=1"]


def belt_delta(law: FrictionLaw) -> list[str]:
    """The decaying law's rate of the belt cases, 3 s/m (another law takes none)."""
    return ["--set", "delta=3"] if law.law == "decaying" else []


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def run_json(capsys, *argv):
    status, out, err = run(capsys, *argv, "--json")
    assert status == 0, err
    return json.loads(out)


def friction_args(law: FrictionLaw) -> list[str]:
    return ["--friction-law", law.law, "--friction-model", law.treatment, "--eps", repr(law.eps),
            "--delta", repr(law.delta)]  # fmt: skip


def _simulate(capsys, law, tmp_path):
    out = run_json(capsys, "simulate", "-t", "0.002", *friction_args(law))
    from brakevib.simulation import simulate

    ds = simulate(BrakeParameters(), duration=0.002, friction=law)
    assert (out["friction_law"], out["friction_model"]) == (law.law, law.treatment)
    return out["final_state"]["x2"], float(ds["x2"].values[-1])


def _stability(capsys, law, tmp_path):
    from brakevib.stability import BrakeProblem

    out = run_json(capsys, "stability", *friction_args(law))
    return out["max_real"], BrakeProblem(BrakeParameters(), law).modes().max_real


def _lyapunov(capsys, law, tmp_path):
    from brakevib.sweep.diagram import stable_sliding_rate

    out = run_json(capsys, "lyapunov", "--initial", "steady", "--transient", "0", "--duration", "0.002", "--method",
                   "tangent", *friction_args(law))  # fmt: skip
    assert (out["parameters"]["friction_model"], out["parameters"]["eps"]) == (law.treatment, law.eps)
    return out["steady_sliding_max_real_eigenvalue"], stable_sliding_rate(BrakeParameters(), law)


def _bifurcation(capsys, law, tmp_path):
    from brakevib.sweep.diagram import stable_sliding_rate

    nc = tmp_path / "diagram.nc"
    run_json(capsys, "bifurcation", "--vary", "pressure=4000", "--initial", "steady", "--transient", "0",
             "--duration", "0.002", "--workers", "1", "-o", str(nc), *friction_args(law))  # fmt: skip
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        assert (ds.attrs["friction_law"], ds.attrs["eps"]) == (law.kind, law.eps)
        rate = float(ds["steady_sliding_rate"].values[0])
    return rate, stable_sliding_rate(BrakeParameters().with_(pressure=4000.0), law)


def _ensemble(capsys, law, tmp_path):
    from brakevib.ensemble.executor import make_executor, run_sweep
    from brakevib.model import BRAKE
    from brakevib.sweep.ensemble import ensemble_sweep, parse_vary, summary, sweep_dataset

    out = run_json(capsys, "ensemble", "--vary", "pressure=4000", "--transient", "0", "--duration", "0.002",
                   "--workers", "0", *friction_args(law))  # fmt: skip
    spec, grid = ensemble_sweep(BRAKE, [parse_vary(BRAKE, "pressure=4000")], duration=0.002, dt=1e-6,
                                transient=0.0, options={"friction": law})  # fmt: skip
    with make_executor(None, 0) as executor:
        result, _ = run_sweep(spec, executor)
    return out["max_x2_amplitude_m"], summary(sweep_dataset(BRAKE, result, grid))["max_x2_amplitude_m"]


def _periodic_orbit(capsys, law, tmp_path):
    """The belt's cycle from a simulation, as the library finds it with that law."""
    from brakevib.model.belt import BELT_CONTACTS
    from brakevib.periodic import EventFlow, guess_from_simulation, shoot
    from brakevib.simulation import belt_vector

    out = run_json(capsys, "periodic-orbit", *BELT_BENCHMARK, *belt_delta(law), "--speed", "0.2", *friction_args(law))
    flow = EventFlow(BELT_CONTACTS, rtol=1e-10, atol=1e-13)
    p = belt_vector({"c": 0.0, "mu_s": 1.0, "belt_speed": 0.2, **({"delta": 3.0} if belt_delta(law) else {})}, law)
    z, T = guess_from_simulation(flow, p, np.zeros(2), 200.0, 60.0)
    return out["period_s"], shoot(flow, p, z, T, tol=1e-9).period


def _continuation(capsys, law, tmp_path):
    """The belt's Hopf point, where the friction slope cancels the damping: N |mu'(v)| = c."""
    out = run_json(capsys, "continuation", *BELT_HOPF, *belt_delta(law), "--speed", "1", "--from-hopf", "--vary",
                   "belt_speed", "--range", "0.1:10", "--max-points", "2", "--samples", "0",
                   *friction_args(law))  # fmt: skip
    c, delta, mu_s, mu_m, v_m = 0.05, 3.0, 1.0, 0.35, 0.5
    if law.law == "decaying":  # mu_s delta / (1 + delta v)^2 = c
        expected = (math.sqrt(mu_s * delta / c) - 1) / delta
    else:  # alpha - 3 beta v^2 = c
        alpha, beta = 1.5 * (mu_s - mu_m) / v_m, 0.5 * (mu_s - mu_m) / v_m**3
        expected = math.sqrt((alpha - c) / (3 * beta))
    return out["hopf"]["critical_value"], expected


def _basins(capsys, law, tmp_path):
    """Four disturbances of steady sliding at 10 kN, 30 km/h for 0.4 s: the members' kinds
    and amplitudes as the library's basin run gives them for that law."""
    from brakevib.basins import basin_settings, basins, default_sampler, summary
    from brakevib.model import BRAKE

    short = {"duration": 0.4, "transient": 0.2, "max_duration": 0.4}
    out = run_json(capsys, "basins", "--pressure", "10000", "--speed", "30", "--samples", "4", "--duration", "0.4",
                   "--transient", "0.2", "--max-duration", "0.4", "--workers", "0", *friction_args(law))  # fmt: skip
    values = {"pressure": 10000.0, "speed": 30 / 3.6}
    ds = basins(BRAKE, None, values, {"friction": law}, default_sampler(BRAKE, BRAKE.vector(values)), 4,
                basin_settings(BRAKE, **short))  # fmt: skip
    assert out["basins"] == summary(ds)["basins"]
    return sum(a["amplitude"] * a["fraction"] for a in out["basins"][0]["attractors"]), \
        sum(a["amplitude"] * a["fraction"] for a in summary(ds)["basins"][0]["attractors"])  # fmt: skip


def _uq(capsys, law, tmp_path):
    """The mean largest real part of 64 Sobol samples of mu_s at 14 kN, 40 km/h."""
    from brakevib.model import BRAKE
    from brakevib.uq import joint_from, probability_unstable

    out = run_json(capsys, "uq", "--distribution", "mu_s=normal(0.57, 0.02)", "--pressure", "14000", "--speed", "40",
                   "--samples", "64", *friction_args(law))  # fmt: skip
    point = probability_unstable(BRAKE, {"pressure": 14000.0, "speed": 40 / 3.6}, {"friction": law},
                                 joint_from(BRAKE, ["mu_s=normal(0.57, 0.02)"]), 64, "sobol", seed=0)  # fmt: skip
    assert out["probability_unstable"] == point.probability
    return out["max_real"]["mean"], float(np.mean(point.growth_rate))


# the same two laws in every command: the paper's (the default) and another law and treatment
BRAKE_LAWS = (FrictionLaw.of("decaying", "tanh", eps=0.1, delta=0.5), FrictionLaw.of("cubic", "sgn"))
TABLE = [
    ("simulate", _simulate, BRAKE_LAWS, 0.0),
    ("stability", _stability, BRAKE_LAWS, 0.0),
    ("lyapunov", _lyapunov, BRAKE_LAWS, 0.0),
    ("bifurcation", _bifurcation, BRAKE_LAWS, 0.0),
    ("ensemble", _ensemble, BRAKE_LAWS, 0.0),
    # the belt's stick-slip cycle needs the event treatment; continuation follows smooth cycles
    ("periodic-orbit", _periodic_orbit, (FrictionLaw.of("decaying", "event"), FrictionLaw.of("cubic", "event")), 0.0),
    ("continuation", _continuation, (FrictionLaw.of("decaying", "sgn"), FrictionLaw.of("cubic", "sgn")), 1e-9),
    ("basins", _basins, BRAKE_LAWS, 0.0),
    ("uq", _uq, BRAKE_LAWS, 0.0),
]
"""Per command: what the command gives for a law (from --friction-law/--friction-model/
--eps/--delta) and what the library (or a closed form) gives for that law, the two laws,
and the relative tolerance (0: the same number)."""


@pytest.mark.parametrize("command, case, laws, rel", TABLE, ids=[row[0] for row in TABLE])
def test_friction_options_mean_the_same_law_in_every_command(capsys, tmp_path, command, case, laws, rel):
    got = []
    for law in laws:
        value, expected = case(capsys, law, tmp_path)
        assert value == pytest.approx(expected, rel=rel, abs=0.0), law
        got.append(value)
    assert got[0] != pytest.approx(got[1], rel=1e-6)  # the option was not ignored


def test_the_table_covers_every_command():
    assert {row[0] for row in TABLE} == set(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("old, new", [("tanh", "--friction-law cubic --friction-model tanh"),
                                      ("coulomb", "--friction-law coulomb --friction-model sgn"),
                                      ("sgn", "--friction-law cubic --friction-model sgn")])  # fmt: skip
def test_removed_friction_option_names_the_new_spelling(capsys, command, old, new):
    status, out, err = run(capsys, command, *REQUIRED.get(command, []), "--friction", old)
    assert status == 2 and out == ""
    assert err == f"brakevib: error: --friction is gone: use {new}\n"


@pytest.mark.parametrize("command", ["simulate", "stability", "ensemble", "bifurcation", "lyapunov"])
def test_removed_friction_config_key_names_the_new_keys(capsys, tmp_path, command):
    cfg = tmp_path / "run.toml"
    cfg.write_text('friction = "tanh"\n')
    status, _, err = run(capsys, command, *REQUIRED.get(command, []), "--config", str(cfg))
    assert status == 2 and err.count("\n") == 1
    assert 'key friction is gone: use friction_law = "cubic" and friction_model = "tanh"' in err


def test_every_command_has_the_same_friction_options():
    from click.testing import CliRunner

    from brakevib.cli.main import _register, app

    _register()
    tables = {}
    for command in COMMANDS:
        result = CliRunner().invoke(app, [command, "--help"], terminal_width=400)
        assert result.exit_code == 0, result.output
        lines = [" ".join(line.split()) for line in result.output.splitlines()]
        tables[command] = {line.split()[0]: line for line in lines if line.startswith(("--friction", "--eps ",
                                                                                      "--delta "))}  # fmt: skip
    reference = tables["simulate"]
    assert set(reference) == {"--friction-law", "--friction-model", "--eps", "--delta"}  # --friction is hidden
    assert "[default: cubic" in reference["--friction-law"] and "[default: auto]" in reference["--friction-model"]
    assert all(table == reference for table in tables.values())


def test_speed_with_a_unit_is_the_belt_speed_in_simulate_and_periodic_orbit(capsys):
    event = ["--friction-law", "decaying", "--friction-model", "event", "--set", "delta=3"]
    runs = [run_json(capsys, "simulate", *BELT_BENCHMARK, "--set", "m=1", "--set", "k=1", "--set", "N=1", *event,
                     "--speed", speed, "--duration", "120") for speed in ("0.2 m/s", "0.2", "20 cm/s")]  # fmt: skip
    assert runs[0] == runs[1] == runs[2]
    orbits = [run_json(capsys, "periodic-orbit", *BELT_BENCHMARK, *event, "--speed", speed)
              for speed in ("0.2 m/s", "0.2")]  # fmt: skip
    assert orbits[0] == orbits[1]
    # both at the benchmark's belt speed: the simulated cycle is the shot one
    assert orbits[0]["period_s"] == pytest.approx(BENCHMARK_PERIOD, rel=1e-9)
    assert runs[0]["period_s"] == pytest.approx(BENCHMARK_PERIOD, rel=1e-6)


def _without_timings(out: dict) -> dict:
    drop = {"seconds", "steps_per_second"}
    out = {k: v for k, v in out.items() if k not in drop}
    if "ensemble" in out:
        out["ensemble"] = {k: v for k, v in out["ensemble"].items() if k not in drop}
    return out


@pytest.mark.parametrize("argv, key, expected", [
    (["stability", "--vary", "{}", "--vary", "speed=10:30:3"], "shape", [3, 3]),
    (["ensemble", "--vary", "{}", "--duration", "0.002", "--transient", "0", "--workers", "0"], "dims",
     {"pressure": 3}),
    (["bifurcation", "--vary", "{}", "--duration", "0.002", "--transient", "0", "--workers", "1"], "values",
     [4000.0, 5000.0, 6000.0]),
    # a fixed --align keeps the sweep on the compiled ensemble (the default aligns from the data)
    (["lyapunov", "--vary", "{}", "--duration", "0.002", "--transient", "0", "--align", "0.001", "--workers", "1"],
     "values", [4000.0, 5000.0, 6000.0]),
], ids=["stability", "ensemble", "bifurcation", "lyapunov"])  # fmt: skip
def test_vary_takes_units(capsys, argv, key, expected):
    outs = [_without_timings(run_json(capsys, *[a.format(vary) if a == "{}" else a for a in argv]))
            for vary in ("pressure=4kN:6kN:3", "pressure=4 kN:6000 N:3", "pressure=4000:6000:3")]  # fmt: skip
    assert outs[0] == outs[1] == outs[2]
    assert outs[0][key] == expected


def test_vary_parser_reads_units_into_the_sweep_unit():
    from brakevib.model import BRAKE
    from brakevib.sweep.ensemble import parse_vary as ensemble_vary
    from brakevib.sweep.diagram import parse_values, parse_vary

    var, values = parse_vary("speed=10km/h:30 km/h:5")
    assert var.display_unit == "km/h" and values.tolist() == [10.0, 15.0, 20.0, 25.0, 30.0]
    assert parse_vary("pressure=4kN:6kN:3")[1].tolist() == [4000.0, 5000.0, 6000.0]
    assert ensemble_vary(BRAKE, "pressure=4 kN,5000")[1].tolist() == [4000.0, 5000.0]
    assert parse_values("1 kN,2000", "--pressures", "pressure").tolist() == [1000.0, 2000.0]
    assert parse_vary("speed=3 m/s:3 m/s:1")[1][0] == pytest.approx(10.8, rel=1e-14)


@pytest.mark.parametrize("argv, message", [
    # a treatment a command cannot run
    (["ensemble", "--vary", "pressure=4000", "--friction-model", "event"], "--friction-model event: the ensemble"),
    (["stability", "--critical", "pressure", "--nature", "--friction-model", "event"], "--nature with --friction-model event"),
    (["simulate", "--friction-model", "event", "--method", "dop853"], "--method with --friction-model event"),
    (["lyapunov", "--system", "lorenz", "--friction-law", "decaying"], "--friction-law: lorenz has no friction law"),
    # a speed where there is none, or spelt the old way
    (["lyapunov", "--system", "lorenz", "--speed", "3"], "--speed: lorenz has no sliding speed"),
    (["bifurcation", "--system", "rossler", "--vary", "c=2:3:2", "--speed", "3"], "--speed: rossler has no sliding"),
    (["periodic-orbit", "--system", "belt", "--set", "belt_speed=0.2"], "--set belt_speed=...: use --speed"),
    (["simulate", "--system", "belt", "--set", "belt_speed=0.2"], "--set belt_speed=...: use --speed"),
    (["periodic-orbit", "--system", "belt", "--speed", "3 kN"], "speed: '3 kN' has the wrong unit"),
    # a --vary that cannot be read
    (["bifurcation", "--vary", "pressure=4kg:6kN:3"], "pressure: '4kg' has the wrong unit"),
    (["bifurcation", "--vary", "pressure=4kN:6kN"], "expected START:STOP:COUNT"),
    (["ensemble", "--vary", "pressure"], "expected NAME=START:STOP:COUNT"),
    # a decay rate for a law that has none (it would be ignored)
    (["stability", "--delta", "0.05"], "delta = 0.05 s/m is the decaying law's rate, and the friction law is cubic"),
    (["stability", "--set", "delta=0.05", "--friction-law", "coulomb"], "and the friction law is coulomb"),
    (["simulate", "--system", "belt", "--set", "delta=3"], "delta = 3 s/m is the decaying law's rate"),
    (["uq", "--distribution", "delta=uniform(0.01, 0.1)"], "choose --friction-law decaying, or leave delta at 0"),
])  # fmt: skip
def test_what_a_command_cannot_do_is_one_line_naming_the_option(capsys, argv, message):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == "" and err.count("\n") == 1 and message in err


@pytest.mark.parametrize("command", ["lyapunov", "bifurcation", "basins", "uq"])
def test_a_negative_seed_is_one_line_naming_it(capsys, command):
    status, out, err = run(capsys, command, *REQUIRED.get(command, []), "--seed", "-1")
    assert status == 2 and out == ""
    assert err == "brakevib: error: Invalid value for '--seed': -1 is not in the range x>=0.\n"
