"""``brakevib basins`` on the subcritical Hopf normal form (cheap: two states, a compiled
ensemble of a few hundred members): the issue's JSON, the critical disturbance along x
against the unstable cycle's radius, a store that reopens to the same numbers, an
interrupted run that resumes to the same numbers bit for bit computing only
what was missing, a basin image with the unstable cycle, and bad input as one line with
exit status 2."""

import json
import re

import numpy as np
import pytest
import xarray as xr

from brakevib.basins.store import open_basins

KINDS = {"steady", "periodic", "stick-slip", "quasiperiodic", "chaotic", "divergent", "undetermined"}
HOPF = ["basins", "--system", "hopf", "--set", "a=1", "--set", "b=-1", "--box", "x=-1:1", "--box", "y=-1:1",
        "--duration", "40", "--transient", "20", "--max-duration", "80", "--workers", "1"]  # fmt: skip
SWEEP = HOPF + ["--vary", "mu=-0.2:-0.05:4", "--samples", "48", "--chunk-size", "48", "--json"]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    from conftest import run_in_process

    path = tmp_path_factory.mktemp("basins") / "whole.zarr"
    r = run_in_process(*SWEEP, "-o", str(path), "--plot", str(path.with_suffix(".png")))
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), path


def test_json_of_the_issue_and_the_store_that_reopens(uninterrupted):
    info, path = uninterrupted
    assert [round(v["value"], 12) for v in info["basins"]] == [-0.2, -0.15, -0.1, -0.05]
    for value in info["basins"]:
        kinds = [a["kind"] for a in value["attractors"]]
        assert set(kinds) <= KINDS and "steady" in kinds and "periodic" in kinds
        assert sum(a["fraction"] for a in value["attractors"]) == pytest.approx(1.0)
        for a in value["attractors"]:
            assert set(a) >= {"kind", "fraction", "ci", "period_s", "amplitude"}
            assert a["ci"][0] <= a["fraction"] <= a["ci"][1]
            if a["kind"] == "periodic":  # the stable cycle: a circle of period 2 pi / omega
                assert a["period_s"] == pytest.approx(2 * np.pi, rel=1e-4)
    assert info["computed"] == info["chunks"] > 1 and info["skipped"] == 0
    ds = open_basins(path)
    np.testing.assert_array_equal(ds["fraction"].values[:, 0], [v["attractors"][0]["fraction"] for v in info["basins"]])



def test_the_branches_drawn_are_the_hopf_normal_forms(uninterrupted):
    """The branches the figure drew (basins/branches.py, in the sweep's range padded by
    half its width) against the closed form: the Hopf point at mu = 0, subcritical; every
    cycle a circle where r' = r (mu + r^2 - r^4) vanishes, to the continuation's Newton
    tolerance (1e-9, scaled) and the amplitude's from the cycle's interpolated extremes
    (near the Hopf point r_u(mu) itself is ill-conditioned), stable beyond r^2 = 1/2, the
    fold at -1/4; steady sliding (the origin) stable below mu = 0."""
    from brakevib.basins.store import open_branches

    ds = open_branches(uninterrupted[1])
    assert ds.attrs["hopf_value"] == pytest.approx(0.0, abs=1e-9) and ds.attrs["hopf_nature"] == "subcritical"
    assert [str(t) for t in ds["special_type"].values] == ["hopf", "fold"]
    assert ds["special_value"].values[1] == pytest.approx(-0.25, abs=1e-7)
    mu, amplitude, stable = ds["mu"].values, ds["amplitude"].values, ds["stable"].values.astype(bool)
    assert (~stable).sum() >= 5 and stable.sum() >= 2
    np.testing.assert_allclose(mu + amplitude**2 - amplitude**4, 0.0, atol=1e-8)
    np.testing.assert_array_equal(stable, amplitude**2 > 0.5)
    np.testing.assert_array_equal(ds["steady_stable"].values, (ds["steady_value"].values < 0).astype(np.int8))


def test_the_figure_is_drawn_from_the_store_alone(uninterrupted, tmp_path):
    """The fractions with the branches continued from the Hopf point at mu = 0 (the fold
    at -1/4 in the padded range), drawn again from the store: the same PNG, byte for byte."""
    from brakevib.basins.store import open_branches
    from brakevib.plots.basins import fractions_figure

    info, path = uninterrupted
    assert info["hopf_value"] == pytest.approx(0.0, abs=1e-9) and info["folds"] == [pytest.approx(-0.25, abs=1e-7)]
    again = fractions_figure(open_basins(path), tmp_path / "again.png", branches=open_branches(path))
    assert again.read_bytes() == path.with_suffix(".png").read_bytes()


def test_the_critical_disturbance_is_the_unstable_cycles_radius(in_process):
    """Along x the smallest disturbance that leaves the origin's basin is the unstable
    cycle's radius r_u; past the Hopf point steady sliding is unstable: 0."""
    # near the boundary a start decides slowly: runs up to 120 (the last --max-duration counts)
    r = in_process(*HOPF, "--max-duration", "120", "--vary", "mu=-0.2,-0.1,0.02", "--samples", "8", "--critical", "x",
                   "--json")  # fmt: skip
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    for value in info["basins"][:2]:
        r_u = np.sqrt((1 - np.sqrt(1 + 4 * value["value"])) / 2)
        low, high = value["critical"]["bracket"]
        assert value["critical"]["status"] == "found" and low <= r_u <= high and high - low < 1e-3 * r_u
        assert low <= value["critical_disturbance"] <= high
    assert info["basins"][2]["critical_disturbance"] == 0.0 and info["basins"][2]["critical"]["status"] == "unstable"


def test_an_interrupted_run_resumes_to_the_same_numbers(uninterrupted, tmp_path, monkeypatch, in_process):
    """Interrupted (as Ctrl-C would) after its first chunk is stored; --resume computes the
    rest only, and every pass's arrays and the basins equal the uninterrupted run's."""
    import brakevib.ensemble.executor as executor

    info, whole = uninterrupted
    real = executor.run_sweep

    def interrupted(spec, ex, *, store=None, progress=None, **options):
        def tick(fraction):
            if fraction > 0:
                raise KeyboardInterrupt
        return real(spec, ex, store=store, progress=tick, **options)

    path = tmp_path / "cut.zarr"
    monkeypatch.setattr(executor, "run_sweep", interrupted)
    r = in_process(*SWEEP, "-o", str(path))
    assert r.returncode == 130 and r.stderr.strip() == "brakevib: error: aborted"
    monkeypatch.setattr(executor, "run_sweep", real)
    r = in_process(*SWEEP, "-o", str(path), "--resume")
    assert r.returncode == 0, r.stderr
    resumed = json.loads(r.stdout)
    assert resumed["basins"] == info["basins"]
    assert resumed["passes"][0]["skipped"] == 1 and resumed["computed"] == info["computed"] - 1
    xr.testing.assert_identical(open_basins(path), open_basins(whole))
    from brakevib.ensemble.store import SweepStore

    for p in info["passes"]:
        a, b = (SweepStore.open(root / p["label"]).arrays() for root in (path, whole))
        for name in set(a) - {"chunk_finished_at"}:
            np.testing.assert_array_equal(a[name], b[name], err_msg=f"{p['label']}/{name}")


def test_a_basin_image_with_the_unstable_cycle_and_the_table(tmp_path, in_process):
    r = in_process(*HOPF[:7], "--set", "mu=-0.1", "--box", "x=-0.6:0.6", "--box", "y=-0.6:0.6", *HOPF[11:],
                   "--grid", "12", "--plot", str(tmp_path / "image.png"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    text = " ".join(r.stdout.split())  # as printed, unwrapped
    assert "basins of hopf: 144 initial states per value (box x=-0.6:0.6 y=-0.6:0.6 grid 12x12" in text
    rows = [line.split("│") for line in r.stdout.splitlines() if line.count("│") == 8]
    kinds = {row[3].strip() for row in rows}
    assert {"steady", "periodic"} <= kinds, r.stdout
    # within the 80 columns of a pipe, every number whole: the interval's two ends
    table = [line for line in r.stdout.splitlines() if line[:1] in "┏┃┡│├└"]
    assert max(map(len, table)) <= 80 and "…" not in r.stdout
    assert all(re.fullmatch(r"[01]\.\d{3}-[01]\.\d{3}", row[5].strip()) for row in rows), r.stdout
    assert f"plot written to {tmp_path / 'image.png'}" in text
    assert (tmp_path / "image.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, culprit", [
    (["--box", "x=1:-1"], "--box"),
    (["--box", "q=-1:1"], "--box q"),
    (["--around", "steady", "--box", "x=-1:1"], "--box and --around"),
    (["--grid", "5"], "--grid 5"),
    (["--radius", "0.1"], "--radius"),
    (["--plane", "mode"], "--plane mode needs --radius on hopf"),
    (["--resume"], "--resume"),
    (["--critical", "z"], "--critical z"),
    (["--vary", "mu=-0.2:0:3", "--vary", "omega=1:2:2"], "--vary"),
    (["-o", "out.nc"], "-o out.nc"),
    (["--plot", "figure.pdf"], "--plot figure.pdf"),
])  # fmt: skip
def test_bad_input_is_one_line_and_exit_status_2(args, culprit, in_process, tmp_path):
    r = in_process("basins", "--system", "hopf", *args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and culprit in r.stderr and "Traceback" not in r.stderr


def test_event_treatment_is_refused_in_one_line(in_process):
    r = in_process("basins", "--system", "belt", "--friction-law", "decaying", "--friction-model", "event")
    assert r.returncode == 2 and "--friction-model event" in r.stderr and r.stderr.count("\n") == 1


def test_the_brakes_mode_disc_radius_is_not_taken_for_an_isotropic_disturbance(in_process, tmp_path):
    # its default disturbance (a 6e-3 disc in the mode plane) as a Gaussian of every state
    # pulls the pads off the disc: the command asks for the size instead
    r = in_process("basins", "--pressure", "10000", "--speed", "30", "--around", "steady", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "--around steady needs --radius on brake" in r.stderr and "sized for --plane mode" in r.stderr


def test_under_tanh_a_member_on_the_stable_cycle_is_that_cycle(in_process):
    """The decaying law under the tanh treatment (eps 0.1 m/s, delta 0.5 s/m, 10 kN, 30 km/h):
    one of four members settles on a smooth cycle through vr = 0. Its Floquet check shoots
    on the members' own smooth flow (on the flow that holds the contacts sliding, the shot
    failed in the integrator and the run ended). The group is periodic, with the period
    and amplitude of the stable cycle that periodic-orbit shoots from a 5.2 mm guess (at
    5e-6 s; at the default 2e-5 s RK4 across the steep tanh makes the amplitude 0.6 % small,
    at 1e-5 s 0.02 %)."""
    law = ["--pressure", "10000", "--speed", "30", "--friction-law", "decaying", "--friction-model", "tanh", "--eps",
           "0.1", "--delta", "0.5"]  # fmt: skip
    run = in_process("basins", *law, "--samples", "4", "--duration", "0.4", "--transient", "0.2", "--max-duration",
                     "0.4", "--dt", "5e-6", "--workers", "0", "--json")  # fmt: skip
    assert run.returncode == 0, run.stderr
    attractors = {a["kind"]: a for a in json.loads(run.stdout)["basins"][0]["attractors"]}
    assert set(attractors) == {"steady", "periodic"} and attractors["periodic"]["count"] == 1
    orbit = in_process("periodic-orbit", *law, "--guess", "mode", "--amplitude", "0.0052", "--json")
    assert orbit.returncode == 0, orbit.stderr
    cycle = json.loads(orbit.stdout.splitlines()[-1])
    assert cycle["stable"]
    assert attractors["periodic"]["period_s"] == pytest.approx(cycle["period_s"], rel=1e-6)
    assert attractors["periodic"]["amplitude"] == pytest.approx(cycle["amplitude"], rel=1e-4)
