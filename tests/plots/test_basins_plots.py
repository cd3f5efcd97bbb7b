"""The basin figures draw what the Dataset holds, and only that: on a Dataset of the basins
schema built by hand (the subcritical Hopf normal form's basins and branches in closed
form, tests/basins/basins_by_hand.py), the stacked fractions fill the unit interval with
one band per attractor, the branches are the lines of the cycles and steady sliding, the
Hopf point and the fold are vertical lines at their values, and a basin image's pixels
are the attractor each initial state reached, whatever order the samples are in."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "basins"))
from basins_by_hand import hopf_basins, hopf_branches, unstable_radius  # noqa: E402

from brakevib.plots.basins import (colours, draw_branches, draw_fractions, draw_image, fractions_figure,  # noqa: E402
                                   image_figure, image_of)  # fmt: skip

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def ds():
    return hopf_basins(samples=200)


def test_fractions_stack_to_one_with_an_interval_per_band(ds):
    fig, ax = plt.subplots()
    try:
        draw_fractions(ax, ds)
        bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
        assert len(bands) == ds.sizes["attractor"]
        tops = [np.asarray(band.get_paths()[0].vertices) for band in bands]
        # the last band's upper edge is 1 at every value: the fractions add up
        top = tops[-1][:, 1]
        assert np.max(top) == pytest.approx(1.0)
        steady = ds["fraction"].values[:, 0]
        first = tops[0]  # the steady band from 0 to its fraction
        assert np.allclose(sorted(set(np.round(first[:, 1], 12)) - {0.0}), sorted(np.round(steady, 12)))
        whiskers = [c for c in ax.collections if isinstance(c, LineCollection)]
        assert len(whiskers) == 1  # the steady band's; the top band reaches 1
        segments = whiskers[0].get_segments()
        lows = np.array([s[0][1] for s in segments])
        np.testing.assert_allclose(lows, ds["ci_low"].values[:, 0])
        assert [t.get_text() for t in ax.legend().get_texts()] == ["0: steady", "1: periodic, T = 6.28"]
    finally:
        plt.close(fig)


def test_branches_are_drawn_stable_solid_unstable_dashed_with_hopf_and_fold(ds):
    br = hopf_branches()
    fig, ax = plt.subplots()
    try:
        draw_branches(ax, br, ds)
        vertical = [line for line in ax.lines if len(set(line.get_xdata())) == 1 and len(line.get_xdata()) == 2]
        assert sorted(float(line.get_xdata()[0]) for line in vertical) == [-0.25, 0.0]
        cycles = [line for line in ax.lines if line.get_color() == "tab:blue" and len(line.get_xdata())]
        styles = {line.get_linestyle() for line in cycles}
        assert styles == {"-", "--"}
        for line in cycles:  # unstable dashed on r^2 < 1/2, stable solid beyond (joined by one point)
            r = np.asarray(line.get_ydata())
            if line.get_linestyle() == "--":
                assert np.all(r[:-1] ** 2 < 0.5) and r[-1] ** 2 > 0.5
            else:
                assert np.all(r**2 > 0.5)
        dots = [line for line in ax.lines if line.get_marker() == "o"]
        np.testing.assert_allclose(dots[-1].get_ydata(), ds["attractor_amplitude"].values[:, 1])
        assert ax.get_ylabel() == "amplitude of x"
    finally:
        plt.close(fig)


def test_basin_image_pixels_are_the_attractors_reached(tmp_path):
    grid = hopf_basins(mus=(-0.2, -0.1), grid=21)
    shuffled = grid.isel(sample=np.random.default_rng(1).permutation(grid.sizes["sample"]))
    x, y, labels = image_of(shuffled, 1)
    assert x.size == y.size == 21
    inside = np.hypot(*np.meshgrid(x, y)) < unstable_radius(-0.1)
    np.testing.assert_array_equal(labels, np.where(inside, 0, 1))
    cycles = __import__("xarray").Dataset(
        {"cycle_x": (("value", "cycle_point"), np.stack([unstable_radius(m) * np.cos(np.linspace(0, 6.3, 30))
                                                         for m in (-0.1, -0.2)])),
         "cycle_y": (("value", "cycle_point"), np.stack([unstable_radius(m) * np.sin(np.linspace(0, 6.3, 30))
                                                         for m in (-0.1, -0.2)]))},
        coords={"value": [-0.1, -0.2]})  # fmt: skip  (matched by value, not position: listed the other way round)
    fig, ax = plt.subplots()
    try:
        draw_image(ax, shuffled, 0, cycles)
        mesh = ax.collections[0]
        assert mesh.get_array().size == 21 * 21
        assert [line.get_label() for line in ax.lines] == ["unstable cycle"]
        np.testing.assert_allclose(np.hypot(ax.lines[0].get_xdata(), ax.lines[0].get_ydata()), unstable_radius(-0.2))
        assert ax.get_title() == "mu = -0.2" and ax.get_xlabel() == "x"
    finally:
        plt.close(fig)
    path = image_figure(grid, tmp_path / "image.png", cycles=cycles)
    assert path.read_bytes()[:8] == PNG
    assert set(colours(grid)) == {0, 1}


def test_fractions_figure_writes_a_png_with_the_critical_panel(ds, tmp_path):
    with_critical = ds.assign(critical_disturbance=("value", np.r_[np.nan, unstable_radius(ds["value"].values[1:])]))
    path = fractions_figure(with_critical, tmp_path / "fractions.png", branches=hopf_branches())
    assert path.read_bytes()[:8] == PNG
    image = matplotlib.image.imread(path)
    assert image.shape[0] > image.shape[1] * 0.7  # two rows: fractions over the critical disturbance
