"""The CLI tour (README.md) with ``--model examples/paper-6dof.toml``: every command runs on
the paper's brake written as a matrix model file, and gives the built-in brake's numbers
(the same equations, arithmetic in another order: equal to 1e-9 relative); bad model files
end in one line naming the culprit, exit 2. Small sizes throughout: short runs, few values."""

from __future__ import annotations

import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

MODEL = str(Path(__file__).resolve().parents[2] / "examples" / "paper-6dof.toml")
REL = 1e-9


def _run(in_process, *args, cwd=None):
    r = in_process(*args, cwd=cwd)
    assert r.returncode == 0, r.stderr[-2000:]
    return r


def both(in_process, args, brake=(), model=(), cwd=None):
    """The JSON of ``brakevib ARGS`` on the built-in brake (with ``brake`` added) and on the
    model file (with ``model`` added), and the two stderr texts."""
    a = _run(in_process, *args, *brake, cwd=cwd)
    b = _run(in_process, *args, "--model", MODEL, *model, cwd=cwd)
    return json.loads(a.stdout), json.loads(b.stdout), (a.stderr, b.stderr)


def close(a, b, rel=REL):
    """``a`` and ``b`` (numbers or nested lists) equal to ``rel`` of the largest |value|."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    assert np.array_equal(np.isnan(a), np.isnan(b))  # NaN where the same thing is undefined on both
    scale = np.max(np.abs(a[~np.isnan(a)]), initial=0.0)
    np.testing.assert_allclose(b, a, rtol=0, atol=rel * scale)
    return True


def same_response(a: dict, b: dict, rel=REL):
    """Two ``simulate --json`` summaries of one run: the amplitudes, dominant frequencies
    and final state, each relative to its largest entry (norm-wise)."""
    for key in ("amplitude", "dominant_frequency_hz"):
        close([a[key][s] for s in ("x1", "x2", "x3")], [b[key][s] for s in ("x1", "x2", "x3")], rel)
    close(list(a["final_state"].values()), list(b["final_state"].values()), rel)


# -- one run --------------------------------------------------------------------------------


def test_simulate(in_process):
    a, b, _ = both(in_process, ["simulate", "--pressure", "4000", "--speed", "40", "--duration", "0.05", "--json"])
    assert b["system"] == "paper-6dof"
    same_response(a, b)
    close(a["period_s"], b["period_s"])


def test_simulate_units_netcdf_csv(in_process, tmp_path):
    import xarray as xr

    args = ["simulate", "--pressure", "4 kN", "--speed", "11 m/s", "-t", "0.01"]
    _run(in_process, *args, "-o", "brake.nc", cwd=tmp_path)
    _run(in_process, *args, "--model", MODEL, "-o", "model.nc", cwd=tmp_path)
    _run(in_process, *args, "--model", MODEL, "-o", "model.csv", cwd=tmp_path)
    brake, model = xr.open_dataset(tmp_path / "brake.nc"), xr.open_dataset(tmp_path / "model.nc")
    assert model.sizes["time"] == brake.sizes["time"] == 201
    for name in ("x1", "y1", "x2", "y3", "dx2"):
        close(brake[name].values, model[name].values)
    csv = np.genfromtxt(tmp_path / "model.csv", delimiter=",", names=True)
    close(brake["x2"].values, csv[[n for n in csv.dtype.names if n.startswith("x2")][0]])


def test_simulate_set_contact_stiffness(in_process):
    """The tour's ``--set`` on the model's own quantities: the contact springs k_12, k_23
    (the brake's k12, k23); the file's K holds no named entries to set."""
    args = ["simulate", "-t", "0.02", "--json"]
    a, b, _ = both(in_process, args, brake=("--set", "k12=2e7", "--set", "k23=2e7"),
                   model=("--set", "k_12=2e7", "--set", "k_23=2e7"))  # fmt: skip
    same_response(a, b)
    c = json.loads(_run(in_process, *args, "--model", MODEL, "--set", "contact_stiffness=2e7").stdout)
    same_response(b, c, rel=0)


def test_simulate_tanh_fixed_step(in_process):
    a, b, _ = both(in_process, ["simulate", "--friction-model", "tanh", "--eps", "1e-3", "--dt", "1e-7", "-t", "0.002",
                                "--integrator", "rk4", "--json"])  # fmt: skip
    same_response(a, b)
    r = in_process("simulate", "--model", MODEL, "--formulation", "printed", "-t", "0.001")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--formulation" in r.stderr


def test_simulate_stiff_tanh_adaptive(in_process):
    """Stiff at stick: both integrate adaptively (LSODA with the analytic Jacobian, rtol
    1e-8); its step control turns rounding differences of the two right-hand sides into
    differences of the integration's own error, so they agree to its tolerance."""
    a, b, (ea, eb) = both(in_process, ["simulate", "--friction-model", "tanh", "--pressure", "15000", "-t", "0.01",
                                       "--json"])  # fmt: skip
    assert "integrating adaptively" in ea and "integrating adaptively" in eb
    same_response(a, b, rel=1e-6)


def test_simulate_steady_perturbed_dop853(in_process):
    a, b, _ = both(in_process, ["simulate", "--initial", "steady", "--perturb", "dx1=0.01", "--method", "dop853",
                                "-t", "0.01", "--json"])  # fmt: skip
    close(list(a["equilibrium"].values()), list(b["equilibrium"].values()))
    same_response(a, b, rel=1e-6)  # adaptive: agree to its tolerance, as above


def test_simulate_config(in_process, tmp_path):
    """A config file's settings and its [parameters] apply to a model as to the brake."""
    common = 'pressure = "6 kN"\nspeed = 60\nduration = 0.002\nfriction_model = "tanh"\neps = 1e-3\ndt = 1e-7\n'
    (tmp_path / "brake.toml").write_text(common + 'preset = "table1"\n[parameters]\nk12 = 2e7\n')
    (tmp_path / "model.toml").write_text(common + f'system = "{MODEL}"\n[parameters]\nk_12 = 2e7\n')
    run = ("simulate", "--integrator", "rk4", "--json", "--config")
    a = json.loads(_run(in_process, *run, "brake.toml", cwd=tmp_path).stdout)
    b = json.loads(_run(in_process, *run, "model.toml", cwd=tmp_path).stdout)
    assert b["system"] == "paper-6dof" and b["friction_model"] == "tanh"
    same_response(a, b)


# -- linear stability -----------------------------------------------------------------------


def test_stability_modes(in_process):
    a, b, _ = both(in_process, ["stability", "--pressure", "4000", "--speed", "40", "--json"])
    close([m["eigenvalue"] for m in a["modes"]], [m["eigenvalue"] for m in b["modes"]])
    close(list(a["steady_state"].values()), list(b["steady_state"].values()))


@pytest.mark.parametrize("speed", ["10", "40", "80"])
def test_stability_critical_pressure(in_process, speed):
    a, b, _ = both(in_process, ["stability", "--speed", speed, "--critical", "pressure", "--range", "1000:100000",
                                "--json"])  # fmt: skip
    assert a["kind"] == b["kind"] == "hopf"
    close(a["critical_value"], b["critical_value"])
    close(a["frequency_hz"], b["frequency_hz"])


def test_stability_critical_speed(in_process):
    a, b, _ = both(in_process, ["stability", "--pressure", "15000", "--critical", "speed", "--range", "1:100",
                                "--json"])  # fmt: skip
    assert b["critical_value"] is not None
    close(a["critical_value"], b["critical_value"])


def test_stability_locus_and_map(in_process, tmp_path):
    import xarray as xr

    locus = ["stability", "--vary", "pressure=1000:30000:5", "--speed", "30"]
    grid = ["stability", "--vary", "pressure=1kN:30kN:4", "--vary", "speed=0:100:3"]
    for name, args in (("locus", locus), ("map", grid)):
        _run(in_process, *args, "-o", f"{name}-brake.nc", cwd=tmp_path)
        _run(in_process, *args, "--model", MODEL, "-o", f"{name}-model.nc", cwd=tmp_path)
        a, b = (xr.open_dataset(tmp_path / f"{name}-{s}.nc") for s in ("brake", "model"))
        shared = [v for v in a.data_vars if v in b.data_vars and a[v].dtype.kind == "f"]
        assert "growth_rate" in shared or "max_real" in shared, shared
        for v in shared:
            close(a[v].values, b[v].values)


# -- nonlinear dynamics ---------------------------------------------------------------------


def _norm_ratio() -> float:
    """The brake's velocity scale over the model's (their norms of Lyapunov distances)."""
    from brakevib.model import get_system

    brake, model = get_system("brake"), get_system(MODEL)
    ratio = brake.scale(brake.pack())[-1] / model.scale(model.pack())[-1]
    assert 1 < ratio < 1.02
    return ratio


def test_lyapunov_spectrum(in_process):
    """Steady sliding attracts at 4 kN, 40 km/h: the largest exponent is the largest real
    part of its eigenvalues (-12.62 1/s) on both. Over a finite run the estimates depend on
    the norm, which scales velocities by the slowest structural frequency: the disc's
    tangential sqrt(k2x/m2) for the brake, the disc's normal mode with the pads for the
    model (1.6 % lower), so the two may differ by ln(1.016)/duration."""
    a, b, _ = both(in_process, ["lyapunov", "--pressure", "4000", "--speed", "40", "--spectrum", "3", "--duration",
                                "0.2", "--transient", "0.02", "--align", "0.01", "--json"])  # fmt: skip
    close(a["steady_sliding_max_real_eigenvalue"], b["steady_sliding_max_real_eigenvalue"])
    for out in (a, b):  # within 0.5 % after 0.2 s
        close(out["steady_sliding_max_real_eigenvalue"], out["exponents"][0], rel=5e-3)
    assert abs(a["exponents"][0] - b["exponents"][0]) < 2 * math.log(_norm_ratio()) / 0.2


def test_lyapunov_against_two_parameters(in_process, tmp_path):
    """``--vary`` with ``--pressures`` on a model (the generic sweeps): one curve per
    pressure, each the one-parameter sweep at that pressure, in memory and in a Zarr store;
    steady sliding's rate at every point of the grid, the CEA's."""
    import xarray as xr

    args = ["lyapunov", "--model", MODEL, "--vary", "speed=20:40:2", "--duration", "0.01", "--transient", "0.01",
            "--align", "0.005", "--workers", "1", "--json"]  # fmt: skip
    grid = json.loads(_run(in_process, *args, "--pressures", "1000,6000").stdout)
    assert grid["second_parameter"] == "pressure" and grid["second_values"] == [1000.0, 6000.0]
    store = json.loads(_run(in_process, *args, "--pressures", "1000,6000", "-o", "lyap.zarr", cwd=tmp_path).stdout)
    close(grid["largest_lyapunov"], store["largest_lyapunov"], rel=1e-12)  # other lanes of the compiled ensemble
    _run(in_process, *args, "--pressures", "1000,6000", "-o", "lyap.nc", cwd=tmp_path)
    with xr.open_dataset(tmp_path / "lyap.nc") as ds:  # steady sliding's rate at each point: the CEA's
        rates = ds["steady_state_rate"].transpose("pressure", "speed").values
    for (i, pressure), (j, speed) in itertools.product(enumerate(("1000", "6000")), enumerate(("20", "40"))):
        modes = json.loads(_run(in_process, "stability", "--model", MODEL, "--pressure", pressure, "--speed", speed,
                                "--json").stdout)  # fmt: skip
        close(modes["max_real"], rates[i, j], rel=1e-12)
    for row, pressure in zip(grid["largest_lyapunov"], ("1000", "6000")):
        line = json.loads(_run(in_process, *args, "--pressure", pressure).stdout)
        close(row, line["largest_lyapunov"], rel=1e-12)


def test_bifurcation(in_process, tmp_path):
    import xarray as xr

    args = ["bifurcation", "--vary", "speed=20:40:2", "--pressure", "6000", "--duration", "0.02", "--transient",
            "0.01", "--workers", "1"]  # fmt: skip
    _run(in_process, *args, "-o", "brake.nc", cwd=tmp_path)
    _run(in_process, *args, "--model", MODEL, "-o", "model.nc", cwd=tmp_path)
    _run(in_process, *args, "--model", MODEL, "-o", "model.zarr", cwd=tmp_path)
    a, b = xr.open_dataset(tmp_path / "brake.nc"), xr.open_dataset(tmp_path / "model.nc")
    c = xr.open_zarr(tmp_path / "model.zarr", consolidated=False)
    close(a["samples"].values, b["samples"].values)
    counted = b.sizes["sample"]
    close(b["samples"].values, c["samples"].values[:, :counted], rel=1e-12)  # the ensemble engine's lanes


def test_ensemble(in_process):
    args = ["ensemble", "--duration", "0.01", "--transient", "0.005", "--dt", "1e-6", "--workers", "0", "--json"]
    a, b, _ = both(in_process, args + ["--vary", "pressure=1000:6000:2", "--vary", "speed=40:100:2"])
    assert b["trajectories"] == 4
    close([a["max_x2_amplitude_m"], a["min_x2_amplitude_m"]], [b["max_x2_amplitude_m"], b["min_x2_amplitude_m"]])
    # two trajectories (sgn: the model's smooth flow until it has contact modes), each in its own
    # norm: equal to what the norms' ratio allows over the 5 ms recorded
    a, b, _ = both(in_process, args + ["--vary", "pressure=1000:6000:2", "--lyapunov-every", "10", "--friction-model",
                                       "sgn"])  # fmt: skip
    close(a["max_x2_amplitude_m"], b["max_x2_amplitude_m"])
    for key in ("max_largest_lyapunov", "min_largest_lyapunov"):
        assert abs(a[key] - b[key]) < 2 * math.log(_norm_ratio()) / 0.005
    a, b, _ = both(in_process, args, brake=("--vary", "k12=1e7:6e7:2"), model=("--vary", "k_12=1e7:6e7:2"))
    close(a["max_x2_amplitude_m"], b["max_x2_amplitude_m"])


# -- periodic orbits ------------------------------------------------------------------------


def test_periodic_orbit_near_hopf(in_process):
    a, b, _ = both(in_process, ["periodic-orbit", "--pressure", "12700", "--speed", "30", "--json"])
    assert a["stable"] and b["stable"]
    close(a["period_s"], b["period_s"], rel=1e-8)  # shooting to its residual (1e-10)
    close(a["amplitude"], b["amplitude"], rel=1e-8)


def test_continuation_from_hopf(in_process):
    a, b, _ = both(in_process, ["continuation", "--from-hopf", "--vary", "pressure", "--speed", "30", "--max-points",
                                "3", "--samples", "0", "--json"])  # fmt: skip
    assert a["nature"] == b["nature"] == "supercritical"
    close(a["hopf_value"], b["hopf_value"])
    close(a["hopf_frequency_hz"], b["hopf_frequency_hz"])


# -- stick-slip (the auto and event treatments need the model's contact modes) ----------------


def _has_contacts():
    from brakevib.model import get_system

    return get_system(MODEL).contacts is not None


stick_modes = pytest.mark.skipif(not _has_contacts(), reason="the matrix model's contact modes (stick) are not here")


@stick_modes
def test_bifurcation_stick_slip(in_process):
    a, b, _ = both(in_process, ["bifurcation", "--vary", "speed=5:15:3", "--pressure", "15000", "--duration", "0.1",
                                "--transient", "0.2", "--workers", "1", "--json"])  # fmt: skip
    assert a["regime"] == b["regime"]
    close(a["period"], b["period"], rel=1e-6)


@stick_modes
def test_simulate_event(in_process):
    a, b, _ = both(in_process, ["simulate", "--friction-model", "event", "--pressure", "15000", "--speed", "10",
                                "-t", "0.02", "--json"])  # fmt: skip
    same_response(a, b, rel=1e-6)


@stick_modes
def test_braking_stop(in_process, tmp_path):
    """The tour's braking stop (README: ``--deceleration``, event-driven, a spectrogram),
    shorter: from 20 km/h at 5 m/s^2 at rest at 1.11 s, on to 1.2 s. The model's v(t),
    its kink at the stop (a breakpoint) and its stick forces with dv/dt give the brake's
    stop time, transitions (the same step choices: equal), final state and energy books
    (each to 1e-9 of itself); the model's books close by its own energy (the drive and
    the pressure's work go to heat, dampers and the mechanical energy: measured residuals
    2e-12 of the drive's work, 9e-11 of the largest book, as the brake's)."""
    import xarray as xr

    from brakevib.stickslip.braking import energy_books

    args = ["simulate", "--speed", "20", "--deceleration", "5 m/s^2", "--pressure", "16000", "--friction-model",
            "event", "-t", "1.2", "--json"]  # fmt: skip
    a, b, _ = both(in_process, args, model=("-o", "stop.nc", "--spectrogram", "stop.png"), cwd=tmp_path)
    assert a["stop_time_s"] == b["stop_time_s"] == pytest.approx(20 / 3.6 / 5, rel=1e-15)
    assert a["transitions"] == b["transitions"] > 100  # stick-slip down to rest
    close(list(a["final_state"].values()), list(b["final_state"].values()))
    assert a["energy_books_j"].keys() == b["energy_books_j"].keys()
    for name, value in a["energy_books_j"].items():
        close(value, b["energy_books_j"][name])
    assert (tmp_path / "stop.png").stat().st_size > 0
    with xr.open_dataset(tmp_path / "stop.nc") as ds:
        ds = ds.load()
    assert ds.attrs["stop_time_s"] == b["stop_time_s"]
    t = ds["time"].values
    np.testing.assert_allclose(ds["disc_speed"].values, np.maximum(20 / 3.6 - 5.0 * t, 0.0), rtol=0, atol=1e-15)
    after = t > b["stop_time_s"] + 0.01
    assert np.max(np.abs(ds["vr_12"].values[after])) < 1e-9 and np.max(np.abs(ds["vr_23"].values[after])) < 1e-9
    books = energy_books(ds)
    assert abs(books["residual_drive"]) < 1e-9 * books["drive_work"]
    scale = max(abs(books[k]) for k in ("friction_work", "kinetic_change", "damper_work", "potential_change"))
    assert abs(books["residual"]) < 1e-9 * scale
    assert books["friction_heat"] > 0 and books["damper_work"] > 0


def test_speed_profile_refused(in_process, tmp_path):
    (tmp_path / "profile.csv").write_text("t [s], v [km/h]\n0, 20\n1, 0\n")
    r = in_process("simulate", "--model", MODEL, "--speed-profile", "profile.csv", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--speed-profile" in r.stderr, r.stderr


# -- bad model files: one line, exit 2 ------------------------------------------------------

PAPER = Path(MODEL).read_text()
MASS = re.search(r"mass = \[\[.*?\]\]", PAPER, flags=re.S).group(0)


@pytest.mark.parametrize("text, culprit", [
    (None, "no-such.toml"),
    (PAPER.replace(MASS, "mass = [[0.135, 0, 0, 0, 0, 0], [0, 0.135, 0, 0, 0, 0]]"), "mass"),
    (PAPER.replace("normal = { y1 = 1.0, y2 = -1.0 }", "normal = { y1 = 1.0, z9 = -1.0 }"), "z9"),
    (PAPER.replace(MASS, 'mass = "pickled.npy"'), "pickled.npy"),
])  # fmt: skip
def test_bad_model_file(in_process, tmp_path, text, culprit):
    """A missing file, a matrix of the wrong shape, a name not in ``dofs``, a pickle (a
    model file is data: never unpickled)."""
    path = tmp_path / ("no-such.toml" if text is None else "bad.toml")
    if text is not None:
        path.write_text(text)
    np.save(tmp_path / "pickled.npy", np.array([{"M": 1}], dtype=object), allow_pickle=True)
    r = in_process("stability", "--model", str(path))
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and culprit in r.stderr and "Traceback" not in r.stderr


def test_model_and_system_refused(in_process):
    r = in_process("simulate", "--model", MODEL, "--system", "brake")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--model" in r.stderr and "--system" in r.stderr
    r = in_process("stability", "--model", "brake.py:SYSTEM")
    assert r.returncode == 2 and "FILE.toml" in r.stderr


def test_help_says_what_a_model_file_is(in_process):
    for command in ("simulate", "stability", "lyapunov", "bifurcation", "ensemble", "periodic-orbit", "continuation"):
        text = " ".join(_run(in_process, command, "--help").stdout.split()).replace("- ", "-")
        assert "--model FILE.toml" in text and "docs/model-files.md" in text, command
