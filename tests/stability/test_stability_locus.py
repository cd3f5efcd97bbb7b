"""The root locus along one parameter (brakevib.stability.locus): its zero crossing
against ``stability --critical`` through the CLI, the flutter point of the mode-coupling
oscillator against its closed form, the tracking of modes through a frequency crossing
of two uncoupled oscillators, and the files it writes."""

import json
import math
import struct

import numpy as np
import pytest
import xarray as xr

from brakevib.errors import ParameterError
from brakevib.model.belt import BELT
from brakevib.model.coupled import COUPLED, flutter_friction, flutter_frequency_hz, stiffness_terms
from brakevib.model.linear import linear_system
from brakevib.stability import BeltProblem, BrakeProblem, StabilityProblem, root_locus



def cli(*argv, cwd=None) -> dict:
    from conftest import run_in_process  # the command's entry point in this process, no start-up

    result = run_in_process("stability", *argv, "--json", cwd=cwd)
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads(result.stdout)


@pytest.fixture(scope="module")
def locus_30(tmp_path_factory):
    """The issue's command at 30 km/h, with the NetCDF file and the figure."""
    folder = tmp_path_factory.mktemp("locus")
    data = cli("--vary", "pressure=1000:30000:200", "--speed", "30", "-o", "locus.nc", "--plot", "locus.png",
               cwd=folder)  # fmt: skip
    return data, folder


@pytest.mark.parametrize("speed", [30, 10])
def test_zero_crossing_equals_critical_pressure(speed, locus_30):
    data = locus_30[0] if speed == 30 else cli("--vary", "pressure=1000:30000:200", "--speed", str(speed))
    critical = cli("--critical", "pressure", "--speed", str(speed))
    first = data["crossings"][0]
    assert first["value"] == pytest.approx(critical["critical_value"], rel=1e-6)
    assert first["frequency_hz"] == pytest.approx(critical["frequency_hz"], rel=1e-6)
    assert first["direction"] == "stable->unstable" and critical["unstable_side"] == "above"
    # the grid brackets it: largest real part negative before, positive after
    values = np.array([row["value"] for row in data["locus"]])
    largest = np.array([max(m["real"] for m in row["modes"]) for row in data["locus"]])
    i = np.searchsorted(values, first["value"])
    assert largest[i - 1] < 0 < largest[i]
    assert data["unit"] == "N" and len(values) == 200 and all(len(row["modes"]) == 6 for row in data["locus"])


def test_netcdf_round_trips_to_the_json(locus_30):
    data, folder = locus_30
    with xr.open_dataset(folder / "locus.nc", engine="h5netcdf") as ds:
        assert ds["frequency"].dims == ("pressure", "mode") and ds["pressure"].attrs["units"] == "N"
        assert ds["growth_rate"].attrs["units"] == "1/s" and ds["frequency"].attrs["units"] == "Hz"
        np.testing.assert_array_equal(ds["pressure"].values, [row["value"] for row in data["locus"]])
        np.testing.assert_array_equal(ds["frequency"].values,
                                      [[m["frequency_hz"] for m in row["modes"]] for row in data["locus"]])
        np.testing.assert_array_equal(ds["growth_rate"].values,
                                      [[m["real"] for m in row["modes"]] for row in data["locus"]])
        np.testing.assert_array_equal(ds["crossing_value"].values, [c["value"] for c in data["crossings"]])
        np.testing.assert_array_equal(ds["crossing_frequency"].values, [c["frequency_hz"] for c in data["crossings"]])
        assert json.loads(ds.attrs["parameters"])["speed"] == pytest.approx(30.0)  # in its user unit
        assert json.loads(ds.attrs["parameter_units"])["speed"] == "km/h"


def test_figure_is_a_png_of_the_expected_size(locus_30):
    png = (locus_30[1] / "locus.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", png[16:24])
    assert (width, height) == (990, 726)  # 9 x 6.6 in at 110 dpi


def test_modes_at_each_value_are_those_of_the_modal_analysis():
    problem = BrakeProblem()
    values = np.linspace(1000, 30000, 7)
    ds = root_locus(problem, "pressure", values, fixed={"speed": 30})
    for i, p in enumerate(values):
        modes = problem.modes({"pressure": p, "speed": 30}).modes
        expected = sorted((m.frequency_hz, m.growth_rate) for m in modes)
        got = sorted(zip(ds["frequency"].values[i], ds["growth_rate"].values[i]))
        assert np.allclose(got, expected, rtol=1e-12, atol=0)


def test_tracking_does_not_depend_on_the_grid():
    problem = BrakeProblem()
    coarse = root_locus(problem, "pressure", np.linspace(1000, 30000, 30), fixed={"speed": 30})
    fine = root_locus(problem, "pressure", np.linspace(1000, 30000, 88), fixed={"speed": 30})
    for name in ("frequency", "growth_rate"):
        np.testing.assert_allclose(fine[name].values[::3], coarse[name].values, rtol=1e-12)


def test_modes_keep_their_identity_where_frequencies_cross():
    # two uncoupled oscillators: x1'' + c1 x1' + k1 x1 = 0, x2'' + c2 x2' + k2 x2 = 0; k2 swept
    # through k1, so that the frequencies cross: each mode keeps its real part -c/2 throughout
    c1, c2, k1 = 0.2, 0.6, 1.0
    matrix = [[0, 0, 1, 0], [0, 0, 0, 1], [-k1, 0, -c1, 0], [0, -1.0, 0, -c2]]
    system, p = linear_system(matrix)
    problem = StabilityProblem(system, dict(zip(system.parameter_names, p)))
    k2 = np.linspace(0.5, 1.5, 41)
    ds = root_locus(problem, "a31", -k2[::-1])  # a31 = -k2, increasing
    k2 = k2[::-1]
    omega1 = math.sqrt(k1 - c1**2 / 4) / (2 * math.pi)
    omega2 = np.sqrt(k2 - c2**2 / 4) / (2 * math.pi)
    # mode 0 starts lowest (k2 = 1.5 -> the first oscillator), mode 1 is the second
    np.testing.assert_allclose(ds["growth_rate"].values[:, 0], -c1 / 2, rtol=1e-12)
    np.testing.assert_allclose(ds["growth_rate"].values[:, 1], -c2 / 2, rtol=1e-12)
    np.testing.assert_allclose(ds["frequency"].values[:, 0], omega1, rtol=1e-12)
    np.testing.assert_allclose(ds["frequency"].values[:, 1], omega2, rtol=1e-12)
    assert ds.sizes["crossing"] == 0


def test_a_pair_that_turns_real_becomes_two_modes():
    # x'' + c x' + x = 0 with c swept through critical damping 2: lambda = -c/2 -+ sqrt(c^2/4 - 1)
    system, p = linear_system([[0, 1], [-1, -1.0]])
    problem = StabilityProblem(system, dict(zip(system.parameter_names, p)))
    c = np.linspace(3.0, 1.0, 11)
    ds = root_locus(problem, "a11", -c)  # a11 = -c, increasing
    over, under = c > 2, c < 2
    root = np.sqrt(c[over] ** 2 / 4 - 1)
    np.testing.assert_allclose(ds["growth_rate"].values[over], np.c_[-c[over] / 2 - root, -c[over] / 2 + root],
                               rtol=1e-12)  # fmt: skip
    assert np.all(ds["frequency"].values[over] == 0)
    # underdamped: one oscillating mode, the conjugate half is no mode
    np.testing.assert_allclose(ds["growth_rate"].values[under, 0], -c[under] / 2, rtol=1e-12)
    np.testing.assert_allclose(ds["frequency"].values[under, 0], np.sqrt(1 - c[under] ** 2 / 4) / (2 * np.pi),
                               rtol=1e-12)  # fmt: skip
    assert np.all(np.isnan(ds["frequency"].values[under, 1])) and np.all(np.isnan(ds["growth_rate"].values[under, 1]))


def coupled_eigenvalues(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two upper eigenvalues of the sliding coupled oscillator in closed form: the
    stiffness eigenvalues kappa = s -+ sqrt(delta^2 + k12 (k12 - mu k3)), s = (k11 + k22
    + k3) / 2, and lambda = -c / 2m + i sqrt(kappa / m - (c / 2m)^2) (c on both
    coordinates, so the damping shifts every mode alike)."""
    k11, k12, k22 = stiffness_terms(p)
    m, c, k3, mu = p[0], p[1], p[4], p[7]
    s, delta = (k11 + k22 + k3) / 2, (k11 - k22 - k3) / 2
    root = np.sqrt(complex(delta**2 + k12 * (k12 - mu * k3)))
    return tuple(-c / (2 * m) + 1j * np.sqrt((s + sign * root) / m - (c / (2 * m)) ** 2) for sign in (-1, 1))


@pytest.mark.parametrize("damping", [10.0, 0.0])
def test_flutter_point_of_the_coupled_oscillator(damping):
    problem = StabilityProblem(COUPLED, {"c": damping})
    merge = flutter_friction(COUPLED.pack({"c": 0.0}))  # the undamped merging point, 0.288675
    mu = np.linspace(0.2, 0.4, 201)
    ds = root_locus(problem, "mu", mu)
    frequency, growth = ds["frequency"].values, ds["growth_rate"].values
    exact = np.array([coupled_eigenvalues(problem.vector({"mu": x})) for x in mu])
    scale = np.abs(exact).max()
    before, after = mu < merge, mu > merge
    # before the merge: mode 0 the lower branch, mode 1 the upper, both decaying at c / 2m
    np.testing.assert_allclose(frequency[before], exact[before].imag / (2 * np.pi), rtol=1e-9)
    np.testing.assert_allclose(growth[before], exact[before].real, atol=1e-9 * scale)
    # lock-in past it: one frequency, the real parts split about -c / 2m ...
    np.testing.assert_allclose(frequency[after, 0], frequency[after, 1], rtol=1e-12)
    np.testing.assert_allclose(frequency[after, 0], exact[after, 0].imag / (2 * np.pi), rtol=1e-9)
    np.testing.assert_allclose(np.sort(growth[after], axis=1), np.sort(exact[after].real, axis=1), atol=1e-9 * scale)
    # ... and the growing branch keeps its index all the way
    growing = growth[after] > -damping / 2
    assert np.all(growing[:, 0]) or np.all(growing[:, 1])
    assert np.all(growing.sum(axis=1) == 1)
    if damping > 0:
        assert ds.sizes["crossing"] == 1
        assert ds["crossing_value"].item() == pytest.approx(flutter_friction(problem.base), rel=1e-9)
        assert ds["crossing_value"].item() == pytest.approx(0.28925248486400, rel=1e-9)
        assert ds["crossing_frequency"].item() == pytest.approx(flutter_frequency_hz(problem.base), rel=1e-9)
        assert ds["crossing_direction"].item() == 1
    else:  # neutral up to the merge, growing after it: the largest real part never crosses zero
        assert ds.sizes["crossing"] == 0


def test_belt_speed_locus_crossing_matches_closed_form():
    # c = N mu'(-v): v_c = sqrt((alpha - c / N) / (3 beta)) (tests/test_stability_belt.py)
    mu_s, mu_m, v_m, c = 0.57, 0.35, 0.5, 0.1
    alpha, beta = 3 * (mu_s - mu_m) / (2 * v_m), (mu_s - mu_m) / (2 * v_m**3)
    ds = root_locus(BeltProblem({"c": c}), "belt_speed", np.linspace(0.05, 0.49, 45))
    assert BELT.name == ds.attrs["system"] and ds["belt_speed"].attrs["units"] == "m/s"
    assert ds["crossing_value"].item() == pytest.approx(math.sqrt((alpha - c) / (3 * beta)), rel=1e-9)
    assert ds["crossing_direction"].item() == -1  # unstable at low belt speed


@pytest.mark.parametrize(
    "values, culprit",
    [([5000.0], "at least two"), ([5000.0, 4000.0], "increase"), ([5000.0, math.nan], "finite"),
     ([-10.0, 5000.0], "pressure")],
)  # fmt: skip
def test_bad_values_are_refused(values, culprit):
    with pytest.raises(ParameterError, match=culprit):
        root_locus(BrakeProblem(), "pressure", values)
