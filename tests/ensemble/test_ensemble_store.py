"""Sweeps in chunks into Zarr stores: any chunking gives the same store, a sweep killed
midway (SIGKILL) and resumed equals an uninterrupted one without recomputing what had
finished, a resumed store must be the same sweep, and the CLI drives it all."""

import json
import shutil
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import zarr  # noqa: E402,F401  (a test dependency: missing is a failure, not a skip)

from brakevib.model import BRAKE  # noqa: E402
from brakevib.sweep.ensemble import ensemble_sweep, parse_vary, sweep_dataset  # noqa: E402
from brakevib.ensemble.executor import ProcessExecutor, ThreadExecutor, run_sweep  # noqa: E402
from brakevib.ensemble.store import SweepStore  # noqa: E402
from brakevib.model.friction import FrictionLaw  # noqa: E402
from brakevib.errors import BrakevibError, ParameterError  # noqa: E402
from ensemble_helpers import kill_after_chunks  # noqa: E402
from conftest import run_in_process  # noqa: E402

BREVIB = [str(Path(sys.executable).parent / "brakevib")]
RESULTS = ("final_state", "status", "sample_count", "samples", "sample_times", "ranges", "lyapunov_sums",
           "largest_lyapunov", "lyapunov_error")  # fmt: skip


def _spec(n=21, duration=0.02):
    varies = [parse_vary(BRAKE, f"pressure=1000:6000:{n}"), parse_vary(BRAKE, "speed=10,80")]
    return ensemble_sweep(BRAKE, varies, duration=duration, dt=1e-6, transient=duration / 2, capacity=16,
                          options={"friction": FrictionLaw.of(treatment="sgn")})  # fmt: skip


def _same(a: dict, b: dict, names=RESULTS):
    for name in names:
        assert np.array_equal(a[name], b[name], equal_nan=True), name


def test_any_chunk_split_gives_the_same_store(tmp_path):
    spec, grid = _spec()
    stores = []
    for size in (8, 16, 40, 42):
        store = SweepStore.create(tmp_path / f"s{size}.zarr", spec, chunk_size=size, grid=grid)
        run_sweep(spec, ThreadExecutor(), store=store)
        assert store.complete
        stores.append(SweepStore.open(tmp_path / f"s{size}.zarr", spec).arrays())
    direct, _ = run_sweep(spec, ThreadExecutor(threads=1), chunk_size=5)
    for arrays in stores[1:]:
        _same(stores[0], arrays, RESULTS + ("parameters", "initial_state", "grid_pressure", "grid_speed"))
    _same(stores[0], direct.arrays())


def test_a_process_pool_gives_the_same_result(tmp_path):
    spec, _ = _spec(n=9)
    local, _ = run_sweep(spec, ThreadExecutor(), chunk_size=8)
    with ProcessExecutor(2) as pool:
        pooled, report = run_sweep(spec, pool, chunk_size=8)
    assert report.computed == 3
    _same(local.arrays(), pooled.arrays())


def test_resume_refuses_another_sweep_and_create_an_existing_store(tmp_path):
    spec, grid = _spec(n=3)
    SweepStore.create(tmp_path / "s.zarr", spec, grid=grid)
    other, _ = _spec(n=4)
    with pytest.raises(BrakevibError, match="different sweep"):
        SweepStore.open(tmp_path / "s.zarr", other)
    with pytest.raises(BrakevibError, match="exists"):
        SweepStore.create(tmp_path / "s.zarr", spec)
    with pytest.raises(BrakevibError, match="does not exist"):
        SweepStore.open(tmp_path / "missing.zarr")


def test_store_records_parameters_version_and_chunks(tmp_path):
    spec, grid = _spec(n=3)
    store = SweepStore.create(tmp_path / "s.zarr", spec, chunk_size=2, grid=grid)
    run_sweep(spec, store=store)
    attrs = SweepStore.open(tmp_path / "s.zarr").attrs
    assert attrs["brakevib_version"] and attrs["system"] == "brake" and attrs["n_chunks"] == 3
    assert attrs["reducer"]["samples"] == "maxima" and attrs["dt"] == 1e-6
    arrays = store.arrays()
    assert np.array_equal(arrays["parameters"], spec.P) and np.all(arrays["chunk_done"] == 1)
    assert np.all(np.isfinite(arrays["chunk_finished_at"]))
    ds = sweep_dataset(BRAKE, store.result(), grid)
    assert ds["amplitude"].dims == ("pressure", "speed", "state") and ds.pressure.attrs["units"] == "N"


def _cli(args, **kw):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(BREVIB + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, **kw)


SWEEP = ["ensemble", "--friction-model", "sgn", "--vary", "pressure=2000:6000:8", "--vary", "speed=20,60,100", "-t",
         "0.4", "--transient", "0.2", "--dt", "1e-6", "--chunk-size", "4", "--workers", "0", "--json"]  # fmt: skip


def test_a_sweep_killed_midway_and_resumed_equals_an_uninterrupted_one(tmp_path):
    """SIGKILL after the first chunks are stored; --resume recomputes only the rest."""
    path = tmp_path / "killed.zarr"
    done = kill_after_chunks(_cli(SWEEP + ["-o", str(path)]), path, 2)
    assert 2 <= done < 6, "the sweep should have been killed midway"
    before = SweepStore.open(path)
    done_before = before.done_chunks()
    stamps_before = before.finished_at()

    resumed = run_in_process(*SWEEP, "-o", str(path), "--resume")  # the killed one was a process
    assert resumed.returncode == 0, resumed.stderr
    info = json.loads(resumed.stdout)
    assert info["skipped"] == len(done_before) and info["computed"] == info["chunks"] - len(done_before)
    after = SweepStore.open(path)
    assert after.complete
    for i in done_before:  # finished chunks were not written again
        assert after.finished_at()[i] == stamps_before[i]

    clean = run_in_process(*SWEEP, "-o", str(tmp_path / "clean.zarr"))
    assert clean.returncode == 0, clean.stderr
    _same(after.arrays(), SweepStore.open(tmp_path / "clean.zarr").arrays(),
          RESULTS + ("parameters", "initial_state", "chunk_done"))  # fmt: skip


def test_cli_errors_are_one_line(tmp_path):
    from brakevib.cli.main import main

    assert main(["ensemble", "--vary", "nonsense=1:2:3", "--workers", "0"]) == 2
    assert main(["ensemble", "--vary", "pressure=1000:2000:2", "--resume", "--workers", "0"]) == 2
    with pytest.raises(ParameterError):
        parse_vary(BRAKE, "pressure=1:2")
    var, values = parse_vary(BRAKE, "speed=36 km/h:72 km/h:3")
    assert var.display_unit == "km/h" and np.allclose(values, [36, 54, 72])


def test_open_sweep_gives_the_grid_dataset(tmp_path):
    from brakevib.sweep.ensemble import open_sweep

    spec, grid = _spec(n=3)
    store = SweepStore.create(tmp_path / "s.zarr", spec, chunk_size=2, grid=grid)
    result, _ = run_sweep(spec, store=store)
    ds = open_sweep(tmp_path / "s.zarr")
    assert dict(ds.sizes)["pressure"] == 3 and dict(ds.sizes)["speed"] == 2 and ds.attrs["complete"] == 1
    assert np.array_equal(ds["final_state"].values.reshape(6, 12), result.final_state)


DAMAGE_SWEEP = ["ensemble", "--vary", "pressure=2000:6000:8", "-t", "0.01", "--transient", "0.005", "--samples", "4",
                "--chunk-size", "2", "--workers", "0", "--json"]  # fmt: skip


def _run(args):
    r = run_in_process(*args)  # the command's entry point in this process, no start-up
    return r.returncode, r.stdout, r.stderr


@pytest.fixture(scope="module")
def clean_store(tmp_path_factory):
    """A finished store of DAMAGE_SWEEP, written by the CLI (copy it before damaging it)."""
    path = tmp_path_factory.mktemp("clean") / "clean.zarr"
    rc, _, err = _run(DAMAGE_SWEEP + ["-o", str(path)])
    assert rc == 0, err
    return path


def test_a_damaged_store_is_resumed_to_an_uninterrupted_one(tmp_path, clean_store):
    """One chunk file overwritten by garbage, one removed, one replaced by another chunk's
    (it decodes, but not to its checksum): --resume names the three in one line and
    recomputes them, keeping the intact chunk, and the store equals the undamaged one."""
    clean, damaged = clean_store, tmp_path / "damaged.zarr"
    shutil.copytree(clean, damaged)
    (damaged / "samples" / "c" / "1" / "0").write_bytes(os.urandom(64))
    (damaged / "ranges" / "c" / "2" / "0" / "0").unlink()
    shutil.copyfile(damaged / "final_state" / "c" / "0" / "0", damaged / "final_state" / "c" / "3" / "0")
    stamp = SweepStore.open(damaged).finished_at()[0]

    rc, out, err = _run(DAMAGE_SWEEP + ["-o", str(damaged), "--resume"])
    assert rc == 0, err
    assert len(err.splitlines()) == 1, err
    assert f"store {damaged}: chunk 1 of samples is damaged (" in err
    assert "chunk 2 of ranges is missing" in err
    assert "chunk 3 of final_state is damaged (its data differ from their checksum)" in err
    assert err.rstrip().endswith("recomputing chunks 1, 2, 3")
    info = json.loads(out)
    assert (info["computed"], info["skipped"]) == (3, 1)
    after = SweepStore.open(damaged)
    assert after.complete and not after.damage and after.finished_at()[0] == stamp
    expected = SweepStore.open(clean).arrays()
    _same(after.arrays(), expected, tuple(n for n in expected if n != "chunk_finished_at"))


@pytest.mark.parametrize("damage", ["group metadata", "array metadata", "parameters missing", "attribute missing"])
def test_a_store_whose_metadata_is_damaged_is_refused_in_one_line(tmp_path, clean_store, damage):
    path = tmp_path / "s.zarr"
    shutil.copytree(clean_store, path)
    if damage == "group metadata":
        (path / "zarr.json").write_text("garbage{")
        culprit = f"its metadata ({path / 'zarr.json'}) cannot be read"
    elif damage == "array metadata":
        (path / "samples" / "zarr.json").write_bytes(os.urandom(64))
        culprit = f"the metadata of its array samples ({path / 'samples' / 'zarr.json'}) cannot be read"
    elif damage == "parameters missing":
        shutil.rmtree(path / "parameters")
        culprit = "its array parameters is missing"
    else:
        meta = json.loads((path / "zarr.json").read_text())
        del meta["attributes"]["n_chunks"]
        (path / "zarr.json").write_text(json.dumps(meta))
        culprit = "its attribute 'n_chunks' is missing or damaged"
    rc, out, err = _run(DAMAGE_SWEEP + ["-o", str(path), "--resume"])
    assert rc == 2 and out == ""
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"brakevib: error: store {path}: {culprit}") and err.endswith("; it is not a usable sweep store\n")


def test_reading_a_damaged_store_names_the_chunk(tmp_path):
    from brakevib.sweep.ensemble import open_sweep

    spec, grid = _spec(n=3)
    path = tmp_path / "s.zarr"
    run_sweep(spec, store=SweepStore.create(path, spec, chunk_size=2, grid=grid))
    (path / "samples" / "c" / "1" / "0").unlink()
    with pytest.raises(BrakevibError, match=r"chunk 1 of samples is missing; resume the sweep \(--resume\)"):
        open_sweep(path)


def test_a_switching_sweep_keeps_its_final_modes_and_resumes_a_lost_chunk(tmp_path):
    """The belt's stick-slip (auto, the default) over a grid into a store: the final contact
    modes are a result array, each trajectory's those of the engine run alone; a chunk whose
    modes file is lost is named and recomputed, and the store equals the intact one; the
    fingerprint tells it from the same grid without switching."""
    from brakevib.integrate.switching import run_switching
    from brakevib.model import BELT

    law = FrictionLaw.of("decaying", delta=3.0)
    varies = [parse_vary(BELT, "belt_speed=0.1:0.5:6")]
    common = dict(duration=30.0, dt=1e-3, transient=10.0, capacity=8, options={"friction": law},
                  values={"m": 1.0, "k": 1.0, "c": 0.0, "N": 1.0, "mu_s": 1.0})  # fmt: skip
    spec, grid = ensemble_sweep(BELT, varies, **common)
    smooth, _ = ensemble_sweep(BELT, varies, **common, switching=False)
    assert spec.switching and not smooth.switching
    store = SweepStore.create(tmp_path / "s.zarr", spec, chunk_size=2, grid=grid)
    result, _ = run_sweep(spec, ThreadExecutor(threads=1), store=store)
    assert store.attrs["fingerprint"] != SweepStore.create(tmp_path / "o.zarr", smooth, grid=grid).attrs["fingerprint"]
    for i in range(spec.size):
        alone = run_switching(BELT, spec.P[i], spec.Z0[i], dt=spec.dt, n_steps=spec.n_steps, every=spec.n_steps)
        assert np.array_equal(result.modes[i], alone.final_modes) and np.array_equal(result.final_state[i],
                                                                                      alone.final_state)
    assert set(result.modes[:, 0]) <= {-1, 0, 1} and 0 in set(result.modes[:, 0])  # some end in a stick
    clean = SweepStore.open(tmp_path / "s.zarr").arrays()
    (tmp_path / "s.zarr" / "modes" / "c" / "1" / "0").unlink()
    again = SweepStore.open(tmp_path / "s.zarr", spec)
    assert again.done_chunks() == {0, 2} and again.damage == {1: {"modes": "missing"}}
    _, report = run_sweep(spec, ThreadExecutor(threads=1), store=again)
    assert (report.computed, report.skipped) == (1, 2)
    _same(SweepStore.open(tmp_path / "s.zarr").arrays(), clean, tuple(n for n in clean if n != "chunk_finished_at"))
