"""``brakevib stability``: the JSON it prints, the files it writes, its one-line errors."""

import json

import pytest

from brakevib.cli.main import main
from brakevib.results import load


def run(capsys, *argv):
    status = main(list(argv))
    out = capsys.readouterr()
    return status, out.out, out.err


def test_modes_as_json(capsys):
    status, out, _ = run(capsys, "stability", "--pressure", "4000", "--speed", "40", "--json")
    assert status == 0
    data = json.loads(out)
    assert set(data) >= {"max_real", "frequency_hz", "stable", "modes"}
    assert data["stable"] is True and data["max_real"] == pytest.approx(-12.62, abs=0.01)
    assert len(data["modes"]) == 6 and data["frequency_hz"] == pytest.approx(275.71, abs=0.01)


def test_modes_table_and_set(capsys):
    status, out, _ = run(capsys, "stability", "--pressure", "30 kN", "--speed", "40", "--set", "c2x=100")
    assert status == 0 and "unstable" in out and "frequency [Hz]" in out


def test_critical_pressure_as_json(capsys):
    status, out, _ = run(capsys, "stability", "--speed", "10", "--critical", "pressure", "--range", "1000:100000",
                         "--json")  # fmt: skip
    assert status == 0
    data = json.loads(out)
    assert data["parameter"] == "pressure" and data["unit"] == "N"
    assert data["critical_value"] == pytest.approx(11312.7, rel=1e-5)
    assert data["frequency_hz"] == pytest.approx(275.75, abs=0.01)


def test_critical_without_crossing_is_null(capsys):
    status, out, _ = run(capsys, "stability", "--speed", "95", "--critical", "pressure", "--json")
    assert status == 0 and json.loads(out)["critical_value"] is None


def test_map_writes_dataset_and_figure(capsys, tmp_path):
    nc, png = tmp_path / "map.nc", tmp_path / "map.png"
    status, out, _ = run(capsys, "stability", "--vary", "pressure=1000:30000:12", "--vary", "speed=0:100:6",
                         "-o", str(nc), "--plot", str(png), "--json")  # fmt: skip
    assert status == 0
    data = json.loads(out)
    ds = load(nc)
    assert ds["max_real"].dims == ("speed", "pressure") and ds["speed"].attrs["units"] == "km/h"
    assert ds["boundary"].sel(speed=40.0, crossing=0).item() == pytest.approx(13923.3, rel=1e-5)
    assert data["boundary"]["40"] == [pytest.approx(13923.3, rel=1e-5)] and data["boundary"]["100"] == []
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, culprit",
    [
        (["--vary", "pressur=1:2:3", "--vary", "speed=0:100:5"], "pressur"),
        (["--vary", "pressure=1000:2000:5", "--vary", "speed=0:1:2", "--vary", "k1=1:2:2"], "got 3"),
        (["--vary", "pressure=1000:30000:1"], "N = 1"),
        (["--vary", "pressure=1000:30000:20", "--critical", "pressure"], "--critical"),
        (["--vary", "pressure=1000:2000:x", "--vary", "speed=0:10:2"], "N = 'x'"),
        (["--critical", "speed", "--range", "50:10"], "--range"),
        (["--critical", "pressure", "--range", "-5:100"], "pressure"),
        (["--critical", "speed", "--range", "-10:50"], "speed"),
        (["--range", "1:2"], "--critical"),
        (["--plot", "x.png"], "--vary"),
        (["--set", "k9=1"], "k9"),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, argv, culprit):
    status, out, err = run(capsys, "stability", *argv)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and culprit in err



def test_set_delta_is_the_laws_delta_as_in_the_run_commands(capsys):
    """``--set delta=...`` reads the decaying law's rate as ``--delta`` does (one parsing of
    the parameters for every command): the same law, the same steady sliding modes."""
    from brakevib.cli.options import system_values
    from brakevib.model import BRAKE

    by_set = system_values(BRAKE, sets=("delta=0.05",), friction_law="decaying", config={})
    by_flag = system_values(BRAKE, delta="0.05", friction_law="decaying", config={})
    assert by_set.law == by_flag.law and by_set.law.delta == 0.05
    base = ("stability", "--pressure", "10000", "--speed", "30", "--friction-law", "decaying", "--json")
    results = []
    for extra in (("--set", "delta=0.05"), ("--delta", "0.05"), ()):
        status, out, _ = run(capsys, *base, *extra)
        assert status == 0
        results.append(json.loads(out))
    a, b, c = results
    assert a["max_real"] == b["max_real"] and a["frequency_hz"] == b["frequency_hz"]
    assert c["max_real"] != a["max_real"]  # delta matters: the law decays with it
