"""The figures label their axes with the units of the system the data came from (the
descriptor's, never a guess by the system's name), for the brake, the belt (seconds) and
Lorenz (dimensionless time), and write real PNG files."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from brakevib.analysis.signal import spectrum  # noqa: E402
from brakevib.model import get_system  # noqa: E402
from brakevib.plots.run import draw_phase, draw_spectrum, draw_time, panels_of, run_figure  # noqa: E402
from brakevib.simulation import simulate_system  # noqa: E402


def _run(name: str):
    system = get_system(name)
    s = system.settings
    return system, simulate_system(system, system.pack(), np.array(s.initial, dtype=float), duration=400 * s.dt,
                                   dt=s.dt)  # fmt: skip


@pytest.mark.parametrize("name", ["brake", "belt", "lorenz"])
def test_time_and_phase_axes_carry_the_systems_units(name):
    system, ds = _run(name)
    first = system.state_names[0]
    panels = panels_of(ds, [first])
    fig, axes = plt.subplots(1, 2)
    try:
        draw_time(axes[:1], ds, panels)
        time_unit = f" [{system.time_unit}]" if system.time_unit else ""
        assert axes[0].get_xlabel() == "time" + time_unit
        unit = system.state_units[0]
        assert axes[0].get_ylabel() == first + (f" [{unit}]" if unit else "")
        draw_phase(axes[1:], ds, panels=panels)
        if "d" + first in system.state_names:
            dunit = system.state_unit("d" + first)
            assert axes[1].get_ylabel() == f"d{first}/dt" + (f" [{dunit}]" if dunit else "")
    finally:
        plt.close(fig)


def test_spectrum_axis_is_in_the_systems_frequency_unit():
    system, ds = _run("belt")
    spec = spectrum(ds, ["q"])
    fig, ax = plt.subplots()
    try:
        draw_spectrum([ax], spec, panels_of(ds, ["q"]))
        assert ax.get_xlabel() == f"frequency [{system.frequency_unit}]"
    finally:
        plt.close(fig)


def test_run_figure_writes_a_png(tmp_path):
    _, ds = _run("belt")
    path = run_figure(ds, tmp_path / "belt.png", coordinates=["q"])
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
