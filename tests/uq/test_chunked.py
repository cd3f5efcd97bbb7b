"""The probability map in chunks: any chunking, a store interrupted after some chunks and
resumed, and a real Dask cluster on loopback give the arrays of one uninterrupted run in
this process, bit for bit, and each point's count is the single point's
(``probability_unstable``); a store of another design, or a damaged one, is one line."""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest

import distributed  # noqa: F401  (a test dependency: missing is a failure, not a skip)
import zarr  # noqa: F401

from brakevib.errors import BrakevibError
from brakevib.model import get_system
from brakevib.uq import joint_from, probability_unstable
from brakevib.uq.chunked import MapStore, map_spec, run_chunked

AXES = [("pressure", [6000.0, 10000.0, 14000.0, 18000.0, 22000.0]), ("speed", [10.0, 40.0, 70.0])]
LAWS = ["mu_s=normal(0.57, 0.03)", "k12=uniform(35MN/m, 43MN/m)"]
SAMPLES = 64
MAP = ("--distribution", LAWS[0], "--distribution", LAWS[1], "--map", "pressure=6000:22000:5", "--map",
       "speed=10:70:3", "--samples", str(SAMPLES), "--json")  # fmt: skip
"""The same map through the command (its axes, laws and samples)."""


@pytest.fixture(scope="module")
def brake():
    return get_system("brake")


@pytest.fixture(scope="module")
def spec(brake):
    return map_spec(brake, AXES, {}, {}, joint_from(brake, LAWS), SAMPLES)


@pytest.fixture(scope="module")
def whole(spec):
    """The map in one chunk, no store, on one thread."""
    result, report = run_chunked(spec, chunk_size=spec.size, threads=1)
    assert report.chunks == 1
    return result


def _same(a, b):
    for name, x in a.arrays().items():
        assert x.dtype == b.arrays()[name].dtype and np.array_equal(x, b.arrays()[name]), name


def test_each_point_is_the_single_points_count(brake, spec, whole):
    """Independent of the chunks: probability_unstable at two points, on the same samples."""
    joint = joint_from(brake, LAWS)
    count = whole.unstable_count.reshape(spec.shape)
    assert 0 < count.sum() < count.size * SAMPLES  # stable and unstable points: the test can fail
    for i, j in ((0, 2), (2, 4)):
        speed = brake.quantity("speed").to_si(AXES[1][1][i])  # km/h
        point = probability_unstable(brake, {"pressure": AXES[0][1][j], "speed": speed}, {}, joint, X=spec.X)
        assert count[i, j] == point.unstable_count
        assert whole.mean_max_real.reshape(spec.shape)[i, j] == np.mean(point.growth_rate)


class Interrupt(Exception):
    pass


def test_a_map_interrupted_after_some_chunks_and_resumed_equals_the_whole(spec, whole, tmp_path):
    path = tmp_path / "uq.zarr"
    seen = []

    def stop_after_two(fraction):
        seen.append(fraction)
        if len(seen) == 3:  # 0, then after each of two chunks
            raise Interrupt

    with pytest.raises(Interrupt):
        run_chunked(spec, store=path, chunk_size=4, progress=stop_after_two)
    store = MapStore.open(path, spec)
    assert store.done_chunks() == {0, 1} and not store.complete
    stamps = store.finished_at()
    fractions = []
    resumed, report = run_chunked(spec, store=path, resume=True, progress=fractions.append)
    assert (report.chunks, report.computed, report.skipped) == (4, 2, 2)
    assert fractions == [8 / 15, 12 / 15, 1.0]  # progress per chunk, from what the store held
    _same(resumed, whole)
    after = MapStore.open(path, spec)
    assert after.complete and np.array_equal(after.finished_at()[:2], stamps[:2])  # not computed again
    # any other split of the points, in this process's threads, gives the same arrays
    _same(run_chunked(spec, chunk_size=2, threads=2)[0], whole)


@pytest.fixture(scope="module")
def loopback():
    """A real Dask cluster on 127.0.0.1 (scheduler and two one-thread workers over TCP,
    in this process: no interpreters to start)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp://", host="127.0.0.1",
                      dashboard_address=None) as cluster:  # fmt: skip
        yield cluster.scheduler_address


def test_a_map_on_dask_equals_the_threaded_run(loopback, in_process, tmp_path):
    """``--dask tcp://...`` into a store: the Dataset in its group 'map' equals ``-o
    uq.nc`` of the run on this process's threads, every variable bit for bit."""
    import xarray as xr

    from brakevib.results import load

    assert loopback.startswith("tcp://127.0.0.1:")
    local = in_process("uq", *MAP, "-o", "uq.nc", cwd=tmp_path)
    remote = in_process("uq", *MAP, "-o", "uq.zarr", "--dask", loopback, "--chunk-size", "4", cwd=tmp_path)
    assert local.returncode == 0 and remote.returncode == 0, local.stderr + remote.stderr
    a, b = json.loads(local.stdout), json.loads(remote.stdout)
    assert b["run"] == {**b["run"], "chunks": 4, "computed": 4, "skipped": 0, "store": "uq.zarr"}
    assert a["probability"] == b["probability"] and 0 < a["probability_range"][1]
    nc = load(tmp_path / "uq.nc")
    zr = xr.open_zarr(tmp_path / "uq.zarr", group="map", consolidated=False).load()
    for name in nc.data_vars:
        assert np.array_equal(nc[name].values, zr[name].values, equal_nan=True), name
    # and --resume of the finished store computes nothing
    again = in_process("uq", *MAP, "-o", "uq.zarr", "--resume", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["run"]["computed"] == 0


@pytest.fixture(scope="module")
def clean_store(tmp_path_factory):
    """A finished store of MAP, written by the command (copy it before damaging it)."""
    from conftest import run_in_process

    where = tmp_path_factory.mktemp("clean")
    r = run_in_process("uq", *MAP, "-o", "clean.zarr", "--chunk-size", "4", cwd=where)
    assert r.returncode == 0, r.stderr
    return where / "clean.zarr"


def _one_line_error(r, *parts):
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith("brakevib: error: ")
    for part in parts:
        assert part in r.stderr, r.stderr


def test_a_store_of_another_design_is_one_line_naming_what_differs(in_process, clean_store, tmp_path):
    shutil.copytree(clean_store, tmp_path / "uq.zarr")
    other = [a if a != str(SAMPLES) else "32" for a in MAP]
    r = in_process("uq", *other, "-o", "uq.zarr", "--resume", cwd=tmp_path)
    _one_line_error(r, "store uq.zarr holds another design (samples 64 there, 32 here)")
    moved = [a if a != "speed=10:70:3" else "speed=10:70:4" for a in MAP]
    r = in_process("uq", *moved, "-o", "uq.zarr", "--resume", cwd=tmp_path)
    _one_line_error(r, "another design (map pressure 6000..22000 (5 values), speed 10..70 (3 values) there, "
                       "pressure 6000..22000 (5 values), speed 10..70 (4 values) here)")  # fmt: skip
    r = in_process("uq", *MAP, "-o", "uq.zarr", cwd=tmp_path)
    _one_line_error(r, "uq.zarr exists; use --resume to continue it, or --overwrite to replace it")
    with pytest.raises(BrakevibError, match="not a brakevib uq map store"):
        MapStore.open(tmp_path / "uq.zarr" / "map")


def test_a_damaged_store_is_named_and_resumed_to_the_clean_one(in_process, clean_store, tmp_path):
    path = tmp_path / "uq.zarr"
    shutil.copytree(clean_store, path)
    (path / "unstable_count" / "c" / "1").write_bytes(os.urandom(32))
    (path / "mean_max_real" / "c" / "2").unlink()
    r = in_process("uq", *MAP, "-o", "uq.zarr", "--resume", cwd=tmp_path)
    assert r.returncode == 0 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith("brakevib: store uq.zarr: chunk 1 of unstable_count is damaged (")
    assert "chunk 2 of mean_max_real is missing; recomputing chunks 1, 2" in r.stderr
    assert json.loads(r.stdout)["run"] == {**json.loads(r.stdout)["run"], "computed": 2, "skipped": 2}
    clean, after = MapStore.open(clean_store).arrays(), MapStore.open(path).arrays()
    for name in clean:
        if name != "chunk_finished_at":
            assert np.array_equal(clean[name], after[name], equal_nan=True), name
    # metadata that cannot be read: refused in one line
    (path / "zarr.json").write_text("{")
    r = in_process("uq", *MAP, "-o", "uq.zarr", "--resume", cwd=tmp_path)
    _one_line_error(r, "store uq.zarr: its metadata", "it is not a usable uq map store")


def test_the_command_interrupted_and_resumed_equals_its_uninterrupted_store(in_process, clean_store, tmp_path,
                                                                           monkeypatch):  # fmt: skip
    """Ctrl-C (a KeyboardInterrupt from the progress callback) after two chunks: exit 130,
    the two in the store; ``--resume`` computes the other two, and the store equals the
    one written without interruption."""
    import contextlib

    import brakevib.cli.progress

    calls = []

    @contextlib.contextmanager
    def interrupting(label, enabled=True):
        def tick(fraction):
            calls.append(fraction)
            if len(calls) == 3:
                raise KeyboardInterrupt

        yield tick

    with monkeypatch.context() as m:
        m.setattr(brakevib.cli.progress, "progress_bar", interrupting)
        r = in_process("uq", *MAP, "-o", "uq.zarr", "--chunk-size", "4", cwd=tmp_path)
    assert r.returncode == 130 and r.stderr.strip() == "brakevib: error: aborted"
    assert MapStore.open(tmp_path / "uq.zarr").done_chunks() == {0, 1}
    r = in_process("uq", *MAP, "-o", "uq.zarr", "--resume", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["run"] == {**json.loads(r.stdout)["run"], "computed": 2, "skipped": 2}
    clean, after = MapStore.open(clean_store).arrays(), MapStore.open(tmp_path / "uq.zarr").arrays()
    assert sorted(clean) == sorted(after)
    for name in clean:
        if name != "chunk_finished_at":
            assert np.array_equal(clean[name], after[name], equal_nan=True), name


@pytest.mark.parametrize("args, culprit", [
    (("--resume",), "--resume needs the run's store"),
    (("-o", "uq.nc", "--overwrite"), "--overwrite needs the run's store"),
    (("-o", "uq.zarr", "--resume", "--overwrite"), "--resume and --overwrite"),
    (("-o", "uq.zarr", "--resume"), "cannot resume: uq.zarr does not exist"),
    (("--dask", "udp://1.2.3.4:5"), "expected tcp://HOST:PORT or local:N"),
])  # fmt: skip
def test_store_and_executor_options_are_checked_in_one_line(in_process, tmp_path, args, culprit):
    r = in_process("uq", "--distribution", LAWS[0], *args, cwd=tmp_path)
    _one_line_error(r, culprit)
    assert not (tmp_path / "uq.zarr").exists()


def test_a_point_in_chunks_interrupted_and_resumed_is_the_whole_point(brake, tmp_path):
    """A point's samples in chunks into a store, stopped after two chunks, resumed: every
    sample's verdict, least stable mode and eigenvalues are probability_unstable's (one
    batch, no chunks), bit for bit."""
    from brakevib.uq.chunked import PointStore, point_spec

    joint = joint_from(brake, LAWS)
    values = {"pressure": 14000.0, "speed": brake.quantity("speed").to_si(40.0)}
    whole = probability_unstable(brake, values, {}, joint, 256, keep_eigenvalues=True)
    assert 0.2 < whole.probability < 0.8
    spec = point_spec(brake, values, {}, joint, 256)
    seen = []

    def stop_after_two(fraction):
        seen.append(fraction)
        if len(seen) == 3:
            raise Interrupt

    with pytest.raises(Interrupt):
        run_chunked(spec, store=tmp_path / "p.zarr", chunk_size=64, progress=stop_after_two)
    assert PointStore.open(tmp_path / "p.zarr", spec).done_chunks() == {0, 1}
    found, report = run_chunked(spec, store=tmp_path / "p.zarr", resume=True)
    assert (report.computed, report.skipped) == (2, 2)
    point = spec.point(found)
    assert (point.probability, point.ci, point.unstable_count) == (whole.probability, whole.ci, whole.unstable_count)
    for name in ("X", "unstable", "growth_rate", "frequency", "damping_ratio", "eigenvalues"):
        assert np.array_equal(getattr(point, name), getattr(whole, name)), name
    assert point.unstable.dtype == bool and point.eigenvalues.dtype == complex


def test_a_point_on_dask_equals_the_threaded_one(loopback, in_process, tmp_path):
    import xarray as xr

    from brakevib.results import load

    args = ("--distribution", LAWS[0], "--distribution", LAWS[1], "--pressure", "14000", "--speed", "40",
            "--samples", "128", "--json")  # fmt: skip
    local = in_process("uq", *args, "-o", "p.nc", cwd=tmp_path)
    remote = in_process("uq", *args, "-o", "p.zarr", "--dask", loopback, "--chunk-size", "48", cwd=tmp_path)
    assert local.returncode == 0 and remote.returncode == 0, local.stderr + remote.stderr
    a, b = json.loads(local.stdout), json.loads(remote.stdout)
    ran = b.pop("run")
    assert (ran["chunks"], ran["computed"], ran["skipped"], ran["store"]) == (3, 3, 0, "p.zarr") and "run" not in a
    assert 0 < a["unstable_samples"] < 128
    assert {k: v for k, v in a.items() if k != "output"} == {k: v for k, v in b.items() if k != "output"}
    nc = load(tmp_path / "p.nc")
    zr = xr.open_zarr(tmp_path / "p.zarr", group="samples", consolidated=False).load()
    for name in nc.data_vars:
        assert np.array_equal(nc[name].values, zr[name].values, equal_nan=True), name
