"""The ``auto`` friction treatment on the command line: the default of every command, what
it does where it cannot switch contact modes, and the single-point Lyapunov exponents of
the 15 kN stick-slip cycle by saltation matrices on the fixed step."""

import json

import pytest

from brakevib.cli.main import main
from brakevib.cli.options import FRICTION_MODEL_DEFAULT


def _run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_auto_is_the_default_and_named_in_the_help(capsys):
    assert FRICTION_MODEL_DEFAULT == "auto"
    status, out, _ = _run(capsys, "simulate", "--help")
    assert status == 0 and "[default: auto]" in " ".join(out.split())


def test_the_printed_formulation_runs_sgn_as_written_with_a_note(capsys):
    common = ("simulate", "--pressure", "15000", "--speed", "10", "--duration", "0.02", "--formulation", "printed",
              "--json")  # fmt: skip
    status, out, err = _run(capsys, *common)
    assert status == 0
    notes = [line for line in err.splitlines() if line.startswith("brakevib: note:")]
    assert len(notes) == 1 and "printed" in notes[0] and "sgn" in notes[0]
    status, sgn, _ = _run(capsys, *common, "--friction-model", "sgn")
    assert status == 0
    auto, sgn = json.loads(out), json.loads(sgn)
    assert auto["final_state"] == sgn["final_state"] and auto["amplitude"] == sgn["amplitude"]


def test_auto_on_a_system_without_contacts_is_its_smooth_flow(capsys):
    args = ("simulate", "--system", "lorenz", "--duration", "2", "--json")
    status, plain, _ = _run(capsys, *args)
    assert status == 0
    status, auto, err = _run(capsys, *args, "--friction-model", "auto")
    assert status == 0 and err == "" and json.loads(auto)["final_state"] == json.loads(plain)["final_state"]
    status, _, err = _run(capsys, *args, "--friction-model", "sgn")
    assert status == 2 and "lorenz has no friction law" in err


def test_lyapunov_of_the_stick_slip_cycle_under_auto(capsys):
    """15 kN, 10 km/h: on the periodic stick-slip cycle the largest exponent is 0 (the
    direction along the flow), within its uncertainty (event-driven: -5 +- 3 1/s)."""
    status, out, err = _run(capsys, "lyapunov", "--pressure", "15000", "--speed", "10", "--duration", "0.5",
                            "--transient", "0.3", "--json")  # fmt: skip
    assert status == 0
    assert err.count("brakevib: note:") == 1 and "two-trajectory" in err  # not across switches on the step
    data = json.loads(out)
    assert "two_trajectory" not in data
    assert data["method"] == "saltation" and data["settings"]["dt"] == 1e-5
    assert abs(data["exponents"][0]) < 3 * data["uncertainty"][0] + 1.0
    assert data["parameters"]["friction_model"] == "auto"


def test_two_trajectory_under_auto_is_a_one_line_error(capsys):
    status, _, err = _run(capsys, "bifurcation", "--vary", "speed=5:15:2", "--pressure", "15000", "--duration", "0.01",
                          "--transient", "0.01", "--lyapunov", "--lyapunov-method", "two-trajectory")  # fmt: skip
    assert status == 2 and len(err.strip().splitlines()) == 1 and "--lyapunov-method tangent" in err
    status, _, err = _run(capsys, "lyapunov", "--pressure", "15000", "--speed", "10", "--duration", "0.05",
                          "--transient", "0.3", "--method", "two-trajectory")  # fmt: skip
    assert status == 2 and len(err.strip().splitlines()) == 1 and "--method tangent" in err
