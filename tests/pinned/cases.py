"""The pinned cases: small runs of every command through the CLI, and the numbers each
gives (data variables and coordinates of its NetCDF or Zarr output, and selected numeric
leaves of its --json). tests/pinned/generate.py wrote them once into pinned.npz from the
code of main before issue 13's refactor (57e17c7); tests/pinned/test_pinned.py recomputes them with
the same functions here and compares them exactly.

Only numbers are pinned, never attributes, string coordinates or JSON keys: units and
names may be corrected, the numbers must stay bit for bit. A case goes through the
command line (not the Python modules, whose paths move) and returns a flat mapping
``key -> array``; its keys are ``nc:<file>:<variable>`` (a NetCDF file or a Zarr store)
or ``json:<path>``. A key that
disappears means an output was renamed: change the key here, never the number.

Cases of the brake name ``--friction-model sgn``, the treatment they were pinned with (the
default is ``auto`` since issue 14).

Left out because they are not results: a store's bookkeeping (chunk checksums, done marks,
finish times) and every wall-clock figure (``seconds``, ``steps_per_second``). Every other
number is the same run to run, and with any --workers or --chunk-size (checked once).
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np

# a store's bookkeeping: how it was written, not what it holds
STORE_BOOKKEEPING = ("chunk_checksum", "chunk_done", "chunk_finished_at")


def cli(cwd: Path, *args: str) -> str:
    """Run ``brakevib ARGS`` in ``cwd``, in this process (the command's own entry point,
    :func:`brakevib.cli.main.main`, without a second interpreter's start-up); its stdout
    (it must succeed)."""
    import contextlib
    import io
    import os

    from brakevib.cli.main import main

    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(list(args))
    finally:
        os.chdir(here)
    assert code == 0, f"brakevib {' '.join(args)} failed:\n{err.getvalue()[-3000:]}"
    assert "Traceback" not in err.getvalue(), err.getvalue()[-3000:]
    return out.getvalue()


def _numeric(values: np.ndarray) -> bool:
    return values.dtype.kind in "biufc"


def dataset_numbers(ds, label: str, skip: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Every numeric data variable and coordinate of ``ds`` (strings and attributes left out)."""
    out = {}
    for name in sorted({*map(str, ds.data_vars), *map(str, ds.coords)}):
        if name in skip:
            continue
        values = np.asarray(ds[name].values)
        if _numeric(values):
            out[f"nc:{label}:{name}"] = values
    return out


def netcdf(path: Path) -> dict[str, np.ndarray]:
    import xarray as xr

    with xr.open_dataset(path, decode_times=False, decode_timedelta=False) as ds:
        return dataset_numbers(ds.load(), path.name)


def zarr_store(path: Path) -> dict[str, np.ndarray]:
    import xarray as xr

    with xr.open_zarr(path, consolidated=False, decode_times=False, decode_timedelta=False) as ds:
        return dataset_numbers(ds.load(), path.name, skip=STORE_BOOKKEEPING)


def json_leaves(text: str, paths: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The numeric leaves of a JSON object at dotted ``paths``: ``a.b`` a key, ``*`` every
    item of a list (in order) or every value of an object (by sorted key); null is NaN."""
    obj = json.loads(text)

    def pick(node, keys: list[str], where: str):
        if not keys:
            return node
        key, rest = keys[0], keys[1:]
        if key == "*":
            items = [node[k] for k in sorted(node)] if isinstance(node, dict) else list(node)
            return [pick(item, rest, where) for item in items]
        assert isinstance(node, dict) and key in node, (
            f"JSON path {where!r}: key {key!r} is missing (renamed? then change the path in "
            f"tests/pinned/cases.py, never the number)")  # fmt: skip
        return pick(node[key], rest, where)

    out = {}
    for path in paths:
        value = pick(obj, path.split("."), path)
        out[f"json:{path}"] = np.array(value, dtype=float)  # None -> nan, bools -> 0/1
    return out


# -- the cases -----------------------------------------------------------------------------

def simulate_brake(tmp: Path) -> dict:
    """The brake from rest, RK4, 300 steps of 1e-5 s, sgn friction."""
    text = cli(tmp, "simulate", "--pressure", "4000", "--speed", "40", "--duration", "0.003", "--friction-model", "sgn",
               "-o", "sim.nc", "--json")  # fmt: skip
    return netcdf(tmp / "sim.nc") | json_leaves(text, (
        "final_state.*", "equilibrium.*", "amplitude.*", "dominant_frequency_hz.*", "frequency_resolution_hz",
        "stick_fraction.*", "settling_time_s", "period_s"))  # fmt: skip


def simulate_belt_event(tmp: Path) -> dict:
    """The belt's stick-slip cycle, event-driven (the README's tour command, 30 time units)."""
    text = cli(tmp, "simulate", "--system", "belt", "--friction-law", "decaying", "--friction-model", "event",
               "--speed", "0.2 m/s", "--set", "m=1", "--set", "k=1", "--set", "c=0", "--set", "N=1",
               "--set", "mu_s=1", "--set", "delta=3", "--duration", "30", "-o", "belt.nc", "--json")  # fmt: skip
    out = netcdf(tmp / "belt.nc") | json_leaves(text, (
        "period_s", "cycle_amplitude", "cycle_multiplicity", "final_state.*", "stick_fraction", "transitions",
        "energy_books_j.*"))  # fmt: skip
    out["json:amplitude"] = out.pop("json:cycle_amplitude")  # the cycle's amplitude, "amplitude" before issue 13
    return out


ENSEMBLE = ("ensemble", "--vary", "pressure=1000:6000:3", "--vary", "speed=10:50:2", "--friction-model", "sgn",
            "--duration", "0.004",
            "--transient", "0.002", "--dt", "1e-6", "--samples", "8", "--lyapunov-every", "10",
            "--chunk-size", "2", "--workers", "0", "-o", "sweep.zarr", "--json")  # fmt: skip
ENSEMBLE_JSON = ("dims.*", "diverged", "max_x2_amplitude_m", "min_x2_amplitude_m", "trajectories",
                 "steps_per_trajectory", "chunks", "computed", "skipped")  # fmt: skip


def ensemble(tmp: Path) -> dict:
    """A 3 x 2 grid (pressure, speed) on the ensemble engine into a Zarr store, maxima of x2
    and the largest Lyapunov exponent (tangent), 4000 steps of 1e-6 s, in 3 chunks of 2;
    then chunk 1 of its samples removed and --resume, which recomputes that chunk (keys
    ``resumed:...``; generate.py checks they equal the uninterrupted store's)."""
    text = cli(tmp, *ENSEMBLE)
    store = tmp / "sweep.zarr"
    out = zarr_store(store) | json_leaves(text, ENSEMBLE_JSON)
    files = [f for f in sorted((store / "samples" / "c" / "1").rglob("*")) if f.is_file()]
    assert files, f"no file of chunk 1 in {store / 'samples'} (the store's layout changed?)"
    for f in files:
        f.unlink()
    text = cli(tmp, *ENSEMBLE, "--resume")
    return out | {f"resumed:{k}": v for k, v in (zarr_store(store) | json_leaves(text, ENSEMBLE_JSON)).items()}


def bifurcation_brake(tmp: Path) -> dict:
    """Brake, 3 speeds, Poincare section dx2 = 0 up, with the tangent largest exponent (the
    ensemble engine in this process)."""
    text = cli(tmp, "bifurcation", "--vary", "speed=10:60:3", "--pressure", "6000", "--friction-model", "sgn",
               "--duration", "0.01",
               "--transient", "0.005", "--section", "poincare", "--lyapunov", "--align", "0.002", "--workers", "1",
               "-o", "bif.nc", "--json")  # fmt: skip
    return netcdf(tmp / "bif.nc") | json_leaves(text, ("values", "largest_lyapunov", "uncertainty", "period"))


def bifurcation_brake_event(tmp: Path) -> dict:
    """Brake at 16 kN, 2 speeds, event-driven stick-slip: the pads stick at 0.5 km/h, slip at 2."""
    text = cli(tmp, "bifurcation", "--vary", "speed=0.5:2:2", "--pressure", "16000", "--friction-model", "event",
               "--duration", "0.01", "--transient", "0.005", "--workers", "1", "-o", "bifev.nc", "--json")  # fmt: skip
    return netcdf(tmp / "bifev.nc") | json_leaves(text, ("values", "period"))


LYAPUNOV_JSON = ("exponents", "uncertainty", "standard_error", "half_difference", "sum_of_computed_exponents",
                 "mean_divergence_full_spectrum", "two_trajectory.largest", "two_trajectory.uncertainty",
                 "settings.transient", "settings.align")  # fmt: skip


def lyapunov_lorenz(tmp: Path) -> dict:
    """Lorenz, the spectrum of 3 by tangent dynamics beside the two-trajectory largest."""
    text = cli(tmp, "lyapunov", "--system", "lorenz", "--spectrum", "3", "--duration", "8", "--transient", "5",
               "-o", "lorenz.nc", "--json")  # fmt: skip
    return netcdf(tmp / "lorenz.nc") | json_leaves(text, LYAPUNOV_JSON + ("frame_difference", "settings.align_mismatch"))


def lyapunov_brake(tmp: Path) -> dict:
    """The brake at 4000 N, 40 km/h: 3 exponents (tangent) and the two-trajectory largest in
    the brake's scaled norm; the transient is extended until the motion settles."""
    text = cli(tmp, "lyapunov", "--pressure", "4000", "--speed", "40", "--friction-model", "sgn", "--spectrum", "3",
               "--duration", "0.02",
               "--transient", "0.01", "--align", "0.005", "-o", "lyap.nc", "--json")  # fmt: skip
    return netcdf(tmp / "lyap.nc") | json_leaves(text, LYAPUNOV_JSON + ("steady_sliding_max_real_eigenvalue",))


def stability_modes(tmp: Path) -> dict:
    """The brake's modes of steady sliding at 4000 N, 40 km/h."""
    text = cli(tmp, "stability", "--pressure", "4000", "--speed", "40", "--friction-model", "sgn", "-o", "modes.nc",
               "--json")  # fmt: skip
    return netcdf(tmp / "modes.nc") | json_leaves(text, (
        "max_real", "frequency_hz", "damping_ratio", "unstable_modes", "modes.*.eigenvalue", "modes.*.frequency_hz",
        "modes.*.growth_rate", "modes.*.damping_ratio", "modes.*.participation.*", "steady_state.*"))  # fmt: skip


def stability_critical(tmp: Path) -> dict:
    """The brake's critical pressure at 10 km/h (a Hopf onset near 11.3 kN)."""
    text = cli(tmp, "stability", "--speed", "10", "--critical", "pressure", "--range", "1000:100000",
               "--friction-model", "sgn", "--json")  # fmt: skip
    return json_leaves(text, ("critical_value", "frequency_hz", "range", "crossings.*.value",
                              "crossings.*.frequency_hz"))  # fmt: skip


PERIODIC_JSON = ("period_s", "amplitude", "multipliers", "trivial_multiplier_error", "state.*", "amplitudes.*",
                 "iterations", "residual", "transitions_per_period", "frequency_hz")  # fmt: skip


def periodic_orbit_belt_event(tmp: Path) -> dict:
    """The belt's stick-slip cycle by shooting with the event-driven flow (saltation)."""
    text = cli(tmp, "periodic-orbit", "--system", "belt", "--friction-law", "decaying", "--friction-model", "event",
               "--speed", "0.2 m/s", "--set", "c=0", "--set", "mu_s=1", "--set", "delta=3", "--json")  # fmt: skip
    return json_leaves(text, PERIODIC_JSON)


def continuation_brake(tmp: Path) -> dict:
    """The brake's branch of cycles from its Hopf point in pressure at 30 km/h, 4 points."""
    text = cli(tmp, "continuation", "--from-hopf", "--vary", "pressure", "--speed", "30", "--friction-model", "sgn",
               "--max-points", "4",
               "--samples", "0", "-o", "branch.nc", "--json")  # fmt: skip
    return netcdf(tmp / "branch.nc") | json_leaves(text, (
        "branch.*.value", "branch.*.period_s", "branch.*.amplitude", "branch.*.stable", "branch.*.multipliers",
        "special_points.*.value", "special_points.*.period_s", "special_points.*.amplitude", "hopf_value",
        "hopf_frequency_hz", "normal_form_coefficient", "first_amplitude"))  # fmt: skip


CASES: dict[str, Callable[[Path], dict]] = {f.__name__: f for f in (
    simulate_brake, simulate_belt_event, ensemble, bifurcation_brake, bifurcation_brake_event, lyapunov_lorenz,
    lyapunov_brake, stability_modes, stability_critical, periodic_orbit_belt_event, continuation_brake)}  # fmt: skip


def compute(name: str, tmp: Path) -> dict[str, np.ndarray]:
    """The numbers of case ``name``, its files written into the empty folder ``tmp``."""
    return {f"{name}/{key}": np.asarray(value) for key, value in CASES[name](tmp).items()}


def run_all(tmp: Path) -> dict[str, np.ndarray]:
    out = {}
    for name in CASES:
        folder = tmp / name
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        out |= compute(name, folder)
    return out
