"""A run's record in bounded memory (brakevib.record): streamed to .nc, .zarr and .csv
files equal to the run held in memory, refused up front where it cannot fit, and a long
run's memory independent of its length. Real files, real subprocesses of the CLI."""

import csv
import json
import math
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from brakevib import BRAKE, BrakeParameters, FrictionLaw
from brakevib.integrate import output_grid, rk4_blocks
from brakevib.integrate.rk4 import rk4_segment
from brakevib.model.brake import pack
from brakevib.record import Recorder, record_run
from brakevib.simulation import brake_run, simulate

BRAKEVIB = str(Path(sys.executable).with_name("brakevib"))
STOP = dict(duration=5.0, deceleration=2.0)
"""A braking stop: the disc speed, so the right-hand side, depends on t; 5e5 RK4 steps,
three integration segments of 2e5 steps."""


@pytest.fixture(scope="module")
def held():
    return simulate(BrakeParameters(), **STOP)


def _same(a: xr.Dataset, b: xr.Dataset) -> None:
    assert set(a.variables) == set(b.variables)
    for name in b.variables:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
        assert a[name].attrs.get("units") == b[name].attrs.get("units"), name


def test_segments_continue_one_call_bit_for_bit():
    """The segments of rk4_blocks are one rk4_segment call over the whole run."""
    params = BrakeParameters().with_(pressure=15000.0, speed=5 / 3.6)
    p = pack(params, FrictionLaw())
    z0 = np.zeros(12)
    n_out, every = output_grid(5.0, 1e-5, 20_000.0)
    one = np.empty((n_out, 12))
    assert rk4_segment(BRAKE.rhs, z0.copy(), p, 0.0, 1e-5, n_out, every, one, 1e3) == -1
    blocks = [(t.copy(), s.copy()) for t, s in rk4_blocks(BRAKE, p, z0, 5.0, dt=1e-5, sample_rate=20_000.0)]
    assert len(blocks) == 1 + 3
    states = np.concatenate([s for _, s in blocks])
    np.testing.assert_array_equal(states[1:], one)
    np.testing.assert_array_equal(states[0], z0)
    np.testing.assert_array_equal(np.concatenate([t for t, _ in blocks]), np.arange(n_out + 1) * (every * 1e-5))


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_streamed_file_equals_the_run_in_memory(tmp_path, held, suffix):
    """A braking stop over three segments and 13 file chunks, read back from its file,
    is simulate()'s Dataset bit for bit, attributes included."""
    path = tmp_path / f"run{suffix}"
    run = brake_run(BrakeParameters(), **STOP)
    rec = record_run(run, path, Recorder(run), chunk=8192)
    assert run.samples == held.sizes["time"] == 100_001 and math.ceil(run.samples / 8192) == 13
    back = xr.open_dataset(path, engine="h5netcdf") if suffix == ".nc" else xr.open_zarr(path, consolidated=False)
    _same(back.load(), held)
    assert back.attrs["stop_time_s"] == held.attrs["stop_time_s"] and back.attrs["dt"] == 1e-5
    assert back.attrs["perturbation"] == held.attrs["perturbation"]
    _same(rec.dataset(), held)
    assert not (tmp_path / f"run{suffix}.partial").exists()


def test_csv_from_the_command_line_equals_the_run_in_memory(tmp_path, in_process):
    """The CLI's CSV (header of names and units, shortest round-trip floats) reads back
    to the run in memory exactly."""
    r = in_process("simulate", "-t", "0.05", "--deceleration", "2", "-o", str(tmp_path / "run.csv"), "--json")
    assert r.returncode == 0, r.stderr
    ref = simulate(BrakeParameters(), duration=0.05, deceleration=2.0)
    with open(tmp_path / "run.csv", newline="") as f:
        rows = list(csv.reader(f))
    names = ["time"] + [str(n) for n in ref.data_vars]
    assert rows[0] == [f"{n} [{ref[n].attrs['units']}]" for n in names]
    table = np.array(rows[1:], dtype=float)
    assert table.shape == (ref.sizes["time"], len(names))
    for j, name in enumerate(names):
        np.testing.assert_array_equal(table[:, j], ref[name].values, err_msg=name)


def test_zarr_from_the_command_line_and_the_printed_summary(tmp_path, in_process):
    """The CLI's Zarr store equals the run in memory; a run that fits prints the
    summary of the run held whole (no ``record`` entry)."""
    r = in_process("simulate", "-t", "0.2", "-o", str(tmp_path / "run.zarr"), "--json")
    assert r.returncode == 0, r.stderr
    ref = simulate(BrakeParameters(), duration=0.2)
    _same(xr.open_zarr(tmp_path / "run.zarr", consolidated=False).load(), ref)
    assert "record" not in json.loads(r.stdout)


def test_long_run_summary_from_running_summaries():
    """A run past the kept samples: amplitude and stick fraction of all samples equal
    the analyses of the whole run in memory; the settling time lies within one envelope
    bin after it; the averaged spectrum's peak within its resolution of the whole run's."""
    from brakevib.analysis.signal import summary
    from brakevib.model.brake import COORDINATES
    from brakevib.record import brake_summary

    params = BrakeParameters().with_(pressure=15000.0, speed=5 / 3.6)
    settings = dict(duration=6.0, sample_rate=50_000.0, friction="sgn")  # the recorder's check, at sgn's speed
    whole = summary(simulate(params, **settings))
    run = brake_run(params, **settings)
    rec = record_run(run, recorder=Recorder(run, COORDINATES, ("vr1", "vr3")))
    assert not rec.whole and rec.samples == 300_001
    out = brake_summary(rec)
    assert out["amplitude"] == whole["amplitude"]
    assert out["stick_fraction"] == whole["stick_fraction"] and whole["stick_fraction"]["pad1"] > 0
    assert out["final_state"] == whole["final_state"]
    step = out["record"]["settling_time_resolution_s"]
    if whole["settling_time_s"] is None:
        assert out["settling_time_s"] is None
    else:
        assert 0 <= out["settling_time_s"] - whole["settling_time_s"] <= step
    for c in ("x1", "x2"):
        assert abs(out["dominant_frequency_hz"][c] - whole["dominant_frequency_hz"][c]) <= out["frequency_resolution_hz"]


def test_unknown_suffix_is_refused_in_one_line(tmp_path, in_process):
    for args, accepted in ((["simulate", "-t", "0.01"], ".nc (NetCDF), .zarr (Zarr store), .csv (CSV)"),
                           (["stability"], ".nc (NetCDF)"),
                           (["bifurcation", "--vary", "pressure=1000:2000:2"], ".nc (NetCDF), .zarr (Zarr store)")):  # fmt: skip
        r = in_process(*args, "-o", str(tmp_path / "run.xyz"))
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.count("\n") == 1 and "unknown suffix '.xyz'" in r.stderr and accepted in r.stderr, r.stderr
    assert not list(tmp_path.iterdir())


def test_a_record_that_cannot_fit_is_refused_before_it_runs(tmp_path, in_process):
    """1e6 s at 20 kHz (2e10 samples of 16 float64) is 2.3 TiB on disk; 1e4 s held in
    memory by DOP853 is 48 GiB. Both end in one line naming the size and the option."""
    r = in_process("simulate", "--duration", "1e6", "-o", str(tmp_path / "run.nc"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "2.33 TiB on disk" in r.stderr and "--sample-rate" in r.stderr and "--duration" in r.stderr
    assert not list(tmp_path.iterdir())
    r = in_process("simulate", "--duration", "1e4", "--method", "dop853")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "47.7 GiB of memory" in r.stderr and "--sample-rate" in r.stderr


def test_memory_stays_bounded_on_a_long_run(tmp_path):
    """50 s recorded every step is 5e6 samples of 16 float64: 0.6 GiB of record alone.
    Streamed to NetCDF, the whole process (interpreter and libraries included) peaks
    below that (resident set), which a record held in memory cannot."""
    wrapper = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]); "
               "print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")  # fmt: skip
    path = tmp_path / "long.nc"
    lines = subprocess.run([sys.executable, "-c", wrapper, BRAKEVIB, "simulate", "--friction-model", "sgn", "--duration",
                            "50", "--sample-rate", "1e5", "-o", str(path), "--json"], capture_output=True, text=True,
                           timeout=300).stdout.splitlines()  # fmt: skip
    rc, peak_kib = (int(v) for v in lines[-1].split())
    assert rc == 0
    record_bytes = 5_000_001 * 16 * 8
    assert peak_kib * 1024 < record_bytes
    assert json.loads(lines[0])["record"]["samples"] == 5_000_001
    with xr.open_dataset(path, engine="h5netcdf") as back:
        assert back.sizes["time"] == 5_000_001


def test_an_interrupted_run_keeps_what_it_computed(tmp_path, held):
    """Ctrl-C midway through a streamed run: exit 130, one stderr line naming the kept
    ``.partial`` file, and that file holds the first samples of the run bit for bit (a
    5000 s braking stop interrupted once over 40 MB, i.e. three 12.6 MB chunks, are written)."""
    import signal
    import time

    path = tmp_path / "stop.nc"
    partial = tmp_path / "stop.nc.partial"
    # a shell's background job ignores SIGINT, and Python keeps an ignored SIGINT ignored:
    # give the run the default disposition, as a terminal's Ctrl-C finds it
    proc = subprocess.Popen([BRAKEVIB, "simulate", "--deceleration", "2", "-t", "5000", "-o", str(path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and not (partial.exists() and partial.stat().st_size > 40_000_000):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert f"kept in {partial}" in err and "Traceback" not in err
    assert not path.exists()
    with xr.open_dataset(partial, engine="h5netcdf") as back:
        n = held.sizes["time"]  # 100001 samples; more than 2 chunks of 65536 are written
        assert back.sizes["time"] > n
        for name in ("x2", "dx2", "vr1"):
            np.testing.assert_array_equal(back[name].values[:n], held[name].values[:n], err_msg=name)
