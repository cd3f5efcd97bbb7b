"""A sweep through a real Dask scheduler and two workers started on 127.0.0.1 equals the
local run; with one worker killed (SIGKILL) midway it still loses nothing."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import distributed  # noqa: E402,F401  (a test dependency: missing is a failure, not a skip)
import zarr  # noqa: E402,F401  (a test dependency: missing is a failure, not a skip)

from brakevib.model import BRAKE  # noqa: E402
from brakevib.sweep.ensemble import ensemble_sweep, parse_vary  # noqa: E402
from brakevib.ensemble.executor import DaskExecutor, ThreadExecutor, plan_chunks, run_sweep  # noqa: E402
from brakevib.ensemble.store import SweepStore  # noqa: E402

BIN = Path(sys.executable).parent


def _dask_command(name: str) -> list[str]:
    exe = BIN / "dask"
    return [str(exe), name] if exe.exists() else [sys.executable, "-m", f"distributed.cli.dask_{name}"]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two single-threaded workers without nannies (so a kill is a loss)."""
    tmp = tmp_path_factory.mktemp("dask")
    scheduler_file = tmp / "scheduler.json"
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__DAEMON="False")
    procs = [subprocess.Popen(_dask_command("scheduler") + ["--host", "127.0.0.1", "--port", "0",
                                                             "--dashboard-address", ":0",
                                                             "--scheduler-file", str(scheduler_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)]  # fmt: skip
    deadline = time.time() + 60
    while not scheduler_file.exists() and time.time() < deadline:
        time.sleep(0.1)
    address = json.loads(scheduler_file.read_text())["address"]
    workers = []
    for _ in range(2):
        workers.append(subprocess.Popen(_dask_command("worker") + [address, "--nthreads", "1", "--no-nanny",
                                                                    "--host", "127.0.0.1", "--no-dashboard"],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env))  # fmt: skip
    from distributed import Client

    with Client(address, timeout=60) as client:
        client.wait_for_workers(2, timeout=60)
    yield address, workers
    for p in workers + procs:
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
        p.wait()


def _spec(duration):
    varies = [parse_vary(BRAKE, "pressure=1000:6000:6"), parse_vary(BRAKE, "speed=20,90")]
    return ensemble_sweep(BRAKE, varies, duration=duration, dt=1e-6, transient=duration / 2, capacity=16)


def _same(a, b):
    for name, x in a.arrays().items():
        assert np.array_equal(x, b.arrays()[name], equal_nan=True), name


def test_dask_sweep_equals_the_local_run(cluster, tmp_path):
    address, _ = cluster
    spec, grid = _spec(0.02)
    local, _ = run_sweep(spec, ThreadExecutor(), chunk_size=4)
    with DaskExecutor(address) as executor:
        assert executor.workers == 2
        store = SweepStore.create(tmp_path / "d.zarr", spec, chunk_size=4, grid=grid)
        remote, report = run_sweep(spec, executor, store=store)
    assert report.computed == 3 and store.complete
    _same(local, remote)


@pytest.mark.parametrize("argv", [
    # sliding, sgn, the two-trajectory method
    ["--vary", "speed=20:80:6", "--pressure", "6000", "--friction-model", "sgn", "--lyapunov-method", "two-trajectory"],
    # stick-slip under auto (the default), the disc kicked so that the pads stick: switching lanes, tangent
    # exponents with saltation jumps
    ["--vary", "speed=5:15:6", "--pressure", "15000", "--initial", "steady", "--perturb", "dx2=-3"],
], ids=["sgn-sliding", "auto-stick-slip"])  # fmt: skip
def test_bifurcation_through_dask_equals_the_local_run(cluster, tmp_path, capsys, argv):
    """``brakevib bifurcation --dask tcp://...`` into a store equals the run in this process."""
    import xarray as xr

    from brakevib.cli.main import main

    address, _ = cluster
    argv = ["bifurcation", *argv, "--duration", "0.02", "--transient", "0.02", "--lyapunov", "--align", "0.005",
            "--json"]  # fmt: skip
    store = tmp_path / "b.zarr"
    outs = []
    for extra in (["--workers", "1", "-o", str(tmp_path / "b.nc")], ["--dask", address, "-o", str(store),
                                                                      "--chunk-size", "2"]):  # fmt: skip
        assert main(argv + extra) == 0
        outs.append(json.loads(capsys.readouterr().out))
    local, remote = outs
    if "15000" in argv:
        assert "stick-slip" in local["motion"]
    assert remote["ensemble"]["computed"] == remote["ensemble"]["chunks"] == 3 + 3  # record, then Lyapunov
    for key in ("values", "regime", "motion", "largest_lyapunov", "uncertainty", "period"):
        assert remote[key] == local[key], key
    from brakevib.results import load

    a, b = load(tmp_path / "b.nc"), xr.open_zarr(store, group="diagram", consolidated=False).load()
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values, equal_nan=a[name].dtype.kind == "f"), name


def test_a_worker_killed_midway_loses_nothing(cluster):
    address, workers = cluster
    spec, _ = _spec(0.5)  # 12 runs of 5e5 steps in 6 chunks: each chunk takes a while
    chunks = plan_chunks(spec.size, spec.n_steps, chunk_size=2)
    local, _ = run_sweep(spec, ThreadExecutor(), chunk_size=2)
    got = {}
    with DaskExecutor(address) as executor:
        for chunk, arrays in executor.run(spec, chunks):
            got[chunk.index] = arrays
            if len(got) == 1:  # the other worker is busy with a chunk now
                workers[1].send_signal(signal.SIGKILL)
                workers[1].wait()
        alive = len(executor.client.scheduler_info()["workers"])
    assert alive == 1
    assert sorted(got) == [c.index for c in chunks]
    for chunk in chunks:
        for name, a in got[chunk.index].items():
            assert np.array_equal(a, local.arrays()[name][chunk.lo : chunk.hi], equal_nan=True), name
