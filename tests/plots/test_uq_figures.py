"""The figures of brakevib.plots.uq draw what their Datasets hold: the probability map's
colours are the probabilities, with the nominal boundary on it; one bar per Sobol index
and parameter, as tall as the index, with its interval as the error bar; the histogram
counts every sample that has a critical value, with the nominal value marked; axes
labelled with units."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from brakevib.plots.uq import (draw_histogram, draw_morris, draw_probability_map, draw_sobol_indices,  # noqa: E402
                              uq_figure)


@pytest.fixture
def axes():
    fig, ax = plt.subplots()
    yield ax
    plt.close(fig)


def _map() -> xr.Dataset:
    pressure, speed = np.linspace(1000.0, 30000.0, 6), np.linspace(0.0, 100.0, 4)
    probability = np.clip((pressure[None, :] - 10000.0 - 100.0 * speed[:, None]) / 15000.0, 0.0, 1.0)
    return xr.Dataset(
        {"probability": (("speed", "pressure"), probability, {"units": "", "long_name": "probability of instability"}),
         "ci_low": (("speed", "pressure"), probability * 0.9, {"units": ""}),
         "ci_high": (("speed", "pressure"), np.minimum(probability * 1.1 + 0.01, 1.0), {"units": ""}),
         "nominal_boundary": (("speed", "crossing"), (17500.0 + 100.0 * speed)[:, None], {"units": "N"})},
        coords={"pressure": ("pressure", pressure, {"units": "N", "long_name": "brake pressure"}),
                "speed": ("speed", speed, {"units": "km/h", "long_name": "braking speed"})},
        attrs={"samples": 256, "level": 0.95},
    )  # fmt: skip


def test_probability_map_colours_are_the_probabilities_and_the_nominal_boundary_is_drawn(axes):
    ds = _map()
    mesh = draw_probability_map(axes, ds)
    assert np.allclose(np.asarray(mesh.get_array()).reshape(4, 6), ds["probability"].values)
    assert mesh.get_clim() == (0.0, 1.0)
    assert axes.get_xlabel() == "brake pressure [N]" and axes.get_ylabel() == "braking speed [km/h]"
    (line,) = [ln for ln in axes.get_lines() if ln.get_label().startswith("nominal")]
    assert np.allclose(line.get_xdata(), 17500.0 + 100.0 * ds["speed"].values)


def _sobol() -> xr.Dataset:
    return xr.Dataset(
        {"S1": ("parameter", [0.31, 0.44, 0.0]), "ST": ("parameter", [0.56, 0.44, 0.24]),
         "S1_conf": ("parameter", [0.02, 0.03, 0.01]), "ST_conf": ("parameter", [0.04, 0.02, 0.02])},
        coords={"parameter": ["x1", "x2", "x3"]}, attrs={"output": "Ishigami", "level": 0.95},
    )  # fmt: skip


def test_sobol_bars_are_the_indices_with_their_intervals(axes):
    ds = _sobol()
    first, total = draw_sobol_indices(axes, ds)
    assert [round(b.get_height(), 12) for b in first] == [0.31, 0.44, 0.0]
    assert [round(b.get_height(), 12) for b in total] == [0.56, 0.44, 0.24]
    assert len(axes.patches) == 2 * ds.sizes["parameter"]
    for bars, index in ((first, "S1"), (total, "ST")):
        (segments,) = bars.errorbar.lines[2]  # the vertical error-bar lines, one a bar
        lengths = [seg[1, 1] - seg[0, 1] for seg in segments.get_segments()]
        assert np.allclose(lengths, 2 * ds[f"{index}_conf"].values)
    assert [t.get_text() for t in axes.get_xticklabels()] == ["x1", "x2", "x3"]
    assert axes.get_ylabel() == "Sobol index [-]" and axes.get_title().startswith("Sobol indices of the Ishigami")


def test_morris_points_are_mu_star_against_sigma_with_the_interval(axes):
    ds = xr.Dataset({"mu_star": ("parameter", [3720.0, 4260.0, 0.1], {"units": "N", "output": "critical pressure"}),
                     "sigma": ("parameter", [414.0, 302.0, 0.01], {"units": "N"}),
                     "mu_star_conf": ("parameter", [50.0, 36.0, 0.002])}, coords={"parameter": ["mu_s", "c2x", "m2"]})
    bars = draw_morris(axes, ds)
    x, y = bars.lines[0].get_data()
    assert np.array_equal(x, ds["mu_star"].values) and np.array_equal(y, ds["sigma"].values)
    (segments,) = bars.lines[2]
    assert np.allclose([seg[1, 0] - seg[0, 0] for seg in segments.get_segments()], 2 * ds["mu_star_conf"].values)
    assert [t.get_text() for t in axes.texts] == ["mu_s", "c2x", "m2"]
    assert axes.get_xlabel().endswith("[N]") and axes.get_ylabel() == "sigma [N]"
    assert axes.get_title() == "Morris screening of the critical pressure"


def _critical() -> xr.Dataset:
    values = np.r_[np.random.default_rng(1).normal(12000.0, 500.0, 190), np.full(10, np.nan)]
    return xr.Dataset({"critical_value": ("sample", values, {"units": "N", "long_name": "critical pressure",
                                                             "nominal": 12100.0})})  # fmt: skip


def test_critical_histogram_counts_the_samples_with_a_critical_value(axes):
    ds = _critical()
    patches = draw_histogram(axes, ds)
    assert sum(p.get_height() for p in patches) == 190
    nominal = [ln for ln in axes.get_lines() if ln.get_label().startswith("nominal")]
    assert len(nominal) == 1 and np.allclose(nominal[0].get_xdata(), 12100.0)
    assert axes.get_xlabel() == "critical pressure [N]" and axes.get_ylabel() == "samples"


def test_the_figure_has_a_panel_for_each_result(tmp_path, monkeypatch):
    """A map: its probability and its interval's width; a point: the histogram; the Sobol
    bars beside either."""
    import brakevib.plots.run as run

    panels = []
    monkeypatch.setattr(run, "save_figure", lambda fig, path: panels.append([ax.get_title() for ax in fig.axes
                                                                              if ax.get_label() != "<colorbar>"]))
    uq_figure(_map(), tmp_path / "map.png")
    uq_figure(xr.merge([_critical(), _sobol()]), tmp_path / "point.png")
    assert [len(p) for p in panels] == [2, 2]
    assert panels[0][0].startswith("probability of instability") and panels[1][0].startswith("distribution of")
    assert panels[1][1].startswith("Sobol indices")


def test_the_figure_is_written_as_png(tmp_path):
    path = uq_figure(_map(), tmp_path / "map.png", title="t")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
