"""Orbit and Lyapunov diagrams of the brake on the ensemble engine: the same samples,
ranges and regimes as one value per task, bit for bit (Poincare crossings on the cubic
Hermite interpolant too); the two-trajectory and the tangent
exponents to the last bits of a sum (the tangent one through the CLI into a Zarr store
too, and at stable sliding the largest real part of the eigenvalues); event-driven
values one at a time in the same chunks and store; a Zarr store killed midway and
resumed equals an uninterrupted one; what cannot run on it is a one-line error."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from brakevib import BrakeParameters
from brakevib.dynamics.orbit import Section
from brakevib.errors import ParameterError
from brakevib.model.friction import FrictionLaw
from brakevib.sweep.diagram import brake_bifurcation, brake_lyapunov_diagram
from ensemble_helpers import kill_after_chunks

import zarr  # noqa: E402,F401  (a test dependency: missing is a failure, not a skip)

PARAMS = BrakeParameters.preset("table1").with_(pressure=6000.0)
SPEEDS = np.linspace(20.0, 80.0, 5)
TIMES = dict(duration=0.05, transient=0.05, dt=1e-5, friction=FrictionLaw.of(treatment="sgn"))
"""The smooth sgn runs these checks compare (the default, auto, is checked beside them)."""


def _assert_same(a, b):
    assert set(a.data_vars) == set(b.data_vars) and a.attrs == b.attrs
    for name in a.data_vars:
        x, y = a[name].values, b[name].values
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name


@pytest.mark.parametrize(
    "section",
    [Section("x2"), Section("x1", "strobe", period=2e-4), Section("x2", "poincare", "dx2"),
     Section("x1", "poincare", "dx2", direction=0)],
    ids=["maxima", "strobe", "poincare", "poincare-both"],
)  # fmt: skip
def test_bifurcation_on_the_ensemble_equals_one_value_per_task_bit_for_bit(section):
    one_by_one = brake_bifurcation(PARAMS, "speed", SPEEDS, section=section, engine="values", workers=1, **TIMES)
    ensemble = brake_bifurcation(PARAMS, "speed", SPEEDS, section=section, engine="ensemble", workers=1, **TIMES)
    assert one_by_one["regime"].values.tolist()[1:] == ["steady"] * 4  # the sweep holds more than one regime
    assert one_by_one["regime"].values[0] != "steady"
    _assert_same(one_by_one, ensemble)


def test_two_trajectory_exponents_equal_one_value_per_task_to_the_summation_order():
    """Same logarithms; the total is summed by blocks instead of pairwise (a few ulps)."""
    common = dict(lyapunov="two-trajectory", align=0.01, workers=1, **TIMES)
    one_by_one = brake_bifurcation(PARAMS, "speed", SPEEDS, engine="values", **common)
    ensemble = brake_bifurcation(PARAMS, "speed", SPEEDS, engine="ensemble", **common)
    for name in ("largest_lyapunov", "lyapunov_uncertainty"):
        np.testing.assert_allclose(ensemble[name].values, one_by_one[name].values, rtol=1e-13, atol=0)
    for name in ("samples", "sample_time", "regime", "n_samples"):
        assert np.array_equal(ensemble[name].values, one_by_one[name].values), name


@pytest.mark.parametrize("law", ["sgn", "tanh"])
def test_tangent_exponents_equal_one_value_per_task_to_the_summation_order(law):
    """The tangent vector of one value advances in the state's RK4 stages by the model's
    Jacobian (``brake_lane_tangent``, the scalar form of ``brake_jacobian``): the logarithms
    are the one-at-a-time ones bit for bit, so the exponent differs only in the order of
    its final sum (blocks, then their sum, against numpy's pairwise sum: a few ulps of the
    sum of |log| over ~500 intervals, measured 2e-15 relative), the uncertainty likewise."""
    from brakevib import FrictionLaw

    friction = FrictionLaw.named(law, eps=0.5 if law == "tanh" else None)  # tanh: eps large enough for dt = 1e-5
    common = dict(lyapunov="tangent", align=0.01, workers=1, **{**TIMES, "friction": friction})
    one_by_one = brake_bifurcation(PARAMS, "speed", SPEEDS, engine="values", **common)
    ensemble = brake_bifurcation(PARAMS, "speed", SPEEDS, engine="ensemble", **common)
    assert ensemble.attrs["lyapunov_method"] == "tangent"
    for name in ("largest_lyapunov", "lyapunov_uncertainty"):
        assert np.all(np.isfinite(one_by_one[name].values)), name
        np.testing.assert_allclose(ensemble[name].values, one_by_one[name].values, rtol=1e-12, atol=0)
    for name in ("samples", "sample_time", "regime", "n_samples"):
        assert np.array_equal(ensemble[name].values, one_by_one[name].values), name


def test_tangent_exponent_at_stable_sliding_is_the_largest_real_eigenvalue():
    """An independent check of the ensemble's tangent method (as tests/test_lyapunov.py
    checks the one-at-a-time one): at stable sliding (Table 1, 4000 N, 40 km/h) the
    exponent is the largest real part of the steady state's eigenvalues (the
    ``steady_growth_rate`` the Dataset carries, from ``stability``'s modal analysis)."""
    params = BrakeParameters.preset("table1")
    ds = brake_bifurcation(params, "speed", [40.0], lyapunov="tangent", engine="ensemble", workers=1,
                           initial="steady", perturbation={"dx2": 1e-3}, dt=1e-5, duration=1.0, transient=0.0,
                           align=0.5)  # fmt: skip
    from brakevib.sweep.diagram import stable_sliding_rate

    expected = stable_sliding_rate(params)
    assert expected < 0
    assert float(ds["largest_lyapunov"][0]) == pytest.approx(expected, rel=0.01)


def test_lyapunov_diagram_on_the_ensemble():
    common = dict(method="two-trajectory", align=0.01, workers=1, **TIMES)
    args = (PARAMS, ("speed", SPEEDS[:3]), ("pressure", [2000.0, 6000.0]))
    one_by_one = brake_lyapunov_diagram(*args, engine="values", **common)
    ensemble = brake_lyapunov_diagram(*args, engine="ensemble", **common)
    assert ensemble["largest_lyapunov"].dims == ("pressure", "speed")
    np.testing.assert_allclose(ensemble["largest_lyapunov"].values, one_by_one["largest_lyapunov"].values,
                               rtol=1e-13, atol=0)  # fmt: skip
    assert np.array_equal(ensemble["regime"].values, one_by_one["regime"].values)


def test_event_driven_values_run_one_at_a_time_in_the_chunks_of_a_store(tmp_path):
    """The event-driven recorder, value by value, through chunks into a store: the records
    of worker processes, bit for bit."""
    from brakevib.ensemble.executor import ThreadExecutor
    from brakevib.ensemble.orbits import OrbitEnsemble
    from brakevib.ensemble.store import SweepStore
    from brakevib.model.friction import FrictionLaw

    common = dict(friction=FrictionLaw.of("cubic", "event"), duration=0.02, transient=0.02, dt=1e-5, workers=1)
    one_by_one = brake_bifurcation(PARAMS, "speed", SPEEDS[::2], engine="values", **common)
    runner = OrbitEnsemble(executor=ThreadExecutor(1), store=tmp_path / "event.zarr", chunk_size=2)
    chunked = brake_bifurcation(PARAMS, "speed", SPEEDS[::2], engine="ensemble", ensemble=runner, **common)
    _assert_same(one_by_one, chunked)
    assert one_by_one.attrs["friction_model"] == "event"
    store = SweepStore.open(tmp_path / "event.zarr")
    assert store.complete and len(store.chunks()) == 2


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (dict(sweep="up-down"), "--sweep fresh"),
    ],
)
def test_what_the_ensemble_cannot_run_is_a_one_line_error(changes, message):
    with pytest.raises(ParameterError, match=message) as info:
        brake_bifurcation(PARAMS, "speed", SPEEDS, engine="ensemble", **{**TIMES, **changes})
    assert "\n" not in str(info.value)


def test_cli_errors_are_one_line(capsys, tmp_path):
    from brakevib.cli.main import main

    cases = [
        (["bifurcation", "--vary", "speed=20:80:3", "--resume"], "--resume needs the store"),
        (["bifurcation", "--vary", "speed=20:80:3", "--sweep", "up-down", "--dask", "local:1"], "--sweep fresh"),
        (["lyapunov", "--dask", "local:1"], "apply to sweeps (--vary)"),
        (["bifurcation", "--vary", "speed=20:80:3", "-o", str(tmp_path / "r.zarr"), "--resume"], "cannot resume"),
    ]  # fmt: skip
    for argv, message in cases:
        assert main(argv) != 0, argv
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1, (argv, err)


def test_a_system_without_its_own_kernels_sweeps_into_a_store_as_one_value_per_task(tmp_path, capsys):
    """bifurcation --system lorenz -o STORE.zarr runs on the generic ensemble kernels and
    gives the samples and times of the one-value-per-task run (NetCDF) bit for bit, its
    exponents to rounding (the tangent sums are added in another order); --resume of the
    finished store computes nothing."""
    import xarray as xr

    from brakevib.cli.main import main

    argv = ["bifurcation", "--system", "lorenz", "--vary", "rho=20:28:4", "--duration", "20", "--transient", "5",
            "--lyapunov", "--max-samples", "64", "--workers", "1", "--chunk-size", "2", "--json"]  # fmt: skip
    assert main(argv + ["-o", str(tmp_path / "l.nc")]) == 0
    capsys.readouterr()
    assert main(argv + ["-o", str(tmp_path / "l.zarr")]) == 0
    report = json.loads(capsys.readouterr().out)["ensemble"]
    assert (report["computed"], report["skipped"]) == (4, 0)
    with xr.open_dataset(tmp_path / "l.nc") as one, xr.open_zarr(tmp_path / "l.zarr", group="diagram", consolidated=False) as store:
        for name in ("sample", "sample_time"):
            np.testing.assert_array_equal(store[name].values, one[name].values, err_msg=name)
        np.testing.assert_allclose(store["largest_lyapunov"].values, one["largest_lyapunov"].values, rtol=1e-12)
        assert store.attrs["time_unit"] == "" and store["largest_lyapunov"].attrs["units"] == ""
    assert main(argv + ["-o", str(tmp_path / "l.zarr"), "--resume"]) == 0
    report = json.loads(capsys.readouterr().out)["ensemble"]
    assert (report["computed"], report["skipped"]) == (0, 4)


BIFURCATION = ["bifurcation", "--friction-model", "sgn", "--vary", "speed=20:80:48", "--pressure", "6000",
               "--duration", "0.2", "--transient", "0.2", "--dt", "1e-6", "--max-samples", "64", "--workers", "1",
               "--chunk-size", "8", "--json"]  # fmt: skip


def test_a_bifurcation_killed_midway_and_resumed_equals_an_uninterrupted_one(tmp_path, capsys):
    """SIGKILL after two of six chunks are stored; --resume computes only the other four."""
    import xarray as xr

    from brakevib.cli.main import main
    from brakevib.ensemble.store import SweepStore

    path = tmp_path / "killed.zarr"
    brakevib = str(Path(sys.executable).parent / "brakevib")
    proc = subprocess.Popen([brakevib] + BIFURCATION + ["-o", str(path)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)  # fmt: skip
    done = kill_after_chunks(proc, path, 2)
    assert 2 <= done < 6, "the sweep should have been killed midway"
    before = SweepStore.open(path)
    done_before, stamps = before.done_chunks(), before.finished_at()

    assert main(BIFURCATION + ["-o", str(path), "--resume"]) == 0
    resumed = json.loads(capsys.readouterr().out)
    assert resumed["ensemble"]["skipped"] == len(done_before)
    assert resumed["ensemble"]["computed"] == 6 - len(done_before)
    after = SweepStore.open(path)
    assert after.complete and all(after.finished_at()[i] == stamps[i] for i in done_before)

    assert main(BIFURCATION + ["-o", str(tmp_path / "clean.zarr")]) == 0
    clean = json.loads(capsys.readouterr().out)
    assert {k: v for k, v in clean.items() if k not in ("store", "ensemble")} == \
        {k: v for k, v in resumed.items() if k not in ("store", "ensemble")}  # fmt: skip
    a, b = after.arrays(), SweepStore.open(tmp_path / "clean.zarr").arrays()
    for name in a:
        if name != "chunk_finished_at":
            assert np.array_equal(a[name], b[name], equal_nan=True), name
    d1 = xr.open_zarr(path, group="diagram", consolidated=False).load()
    d2 = xr.open_zarr(tmp_path / "clean.zarr", group="diagram", consolidated=False).load()
    assert d1.identical(d2)


def test_tangent_lyapunov_diagram_through_the_cli_into_a_zarr_store(tmp_path, capsys):
    """``brakevib lyapunov --vary`` with its default (tangent) method, into a Zarr store:
    the record and the tangent ensembles stored, and the exponents those of the
    one-value-per-task path to the summation order."""
    import xarray as xr

    from brakevib.cli.main import main
    from brakevib.ensemble.store import SweepStore

    path = tmp_path / "lyap.zarr"
    argv = ["lyapunov", "--vary", "speed=20:80:3", "--pressures", "2000,6000", "--duration", "0.05", "--transient",
            "0.05", "--dt", "1e-5", "--align", "0.01", "--workers", "1", "--friction-model", "sgn", "--json"]  # fmt: skip
    assert main(argv + ["-o", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ensemble"]["computed"] >= 2 and out["store"] == str(path)
    assert SweepStore.open(path).complete and SweepStore.open(path / "lyapunov").complete
    ds = xr.open_zarr(path, group="diagram", consolidated=False).load()
    assert ds.attrs["lyapunov_method"] == "tangent"
    one_by_one = brake_lyapunov_diagram(PARAMS, ("speed", [20.0, 50.0, 80.0]), ("pressure", [2000.0, 6000.0]),
                                        method="tangent", align=0.01, engine="values", workers=1, **TIMES)  # fmt: skip
    np.testing.assert_allclose(ds["largest_lyapunov"].values, one_by_one["largest_lyapunov"].values, rtol=1e-12,
                               atol=0)  # fmt: skip
    assert np.array_equal(np.asarray(out["largest_lyapunov"]), ds["largest_lyapunov"].values)


def test_a_plugin_system_runs_on_the_generic_kernels_into_a_store_and_resumes(tmp_path, capsys):
    """A user's Duffing oscillator (a file outside the package, no fast path of its own) on
    the ensemble engine into a Zarr store: the samples of one value per task bit for bit,
    its tangent exponent that of one value per task to the summation order and, beta = 0,
    the real part of the eigenvalues -delta/2 +- i sqrt(alpha - delta^2/4); a resumed store
    (a chunk's samples lost) equals the whole."""
    import shutil

    from brakevib.dynamics.orbit import OrbitSettings, orbit_diagram
    from brakevib.ensemble.orbits import OrbitEnsemble
    from brakevib.model import get_system

    shutil.copy(Path(__file__).parents[1] / "plugins" / "duffing.py", tmp_path / "duffing.py")
    system = get_system(f"{tmp_path / 'duffing.py'}:DUFFING")
    assert system.fast_path is None
    p, deltas, z0 = system.vector({"beta": 0.0}), [0.1, 0.2], np.array([0.1, 0.0])
    settings = OrbitSettings(dt=0.01, duration=200.0, transient=10.0, section=Section("x"), lyapunov="tangent",
                             align=10.0)  # fmt: skip
    one = orbit_diagram(system, p, "delta", deltas, settings, z0=z0, workers=1)
    store = tmp_path / "duffing.zarr"
    whole = orbit_diagram(system, p, "delta", deltas, settings, z0=z0,
                          runner=OrbitEnsemble(store=store, chunk_size=1, threads=1))  # fmt: skip
    for name in ("samples", "sample_time", "period"):
        assert np.array_equal(whole[name].values, one[name].values, equal_nan=True), name
    np.testing.assert_allclose(whole["largest_lyapunov"].values, one["largest_lyapunov"].values, rtol=1e-12)
    np.testing.assert_allclose(whole["largest_lyapunov"].values, -np.array(deltas) / 2, rtol=5e-3)
    for f in [f for f in (store / "samples" / "c" / "1").rglob("*") if f.is_file()]:
        f.unlink()
    resumed = orbit_diagram(system, p, "delta", deltas, settings, z0=z0,
                            runner=OrbitEnsemble(store=store, resume=True, threads=1))  # fmt: skip
    assert "recomputing chunk 1" in capsys.readouterr().err
    _assert_same(resumed, whole)
