"""Unit conversion at the input boundary against pint itself."""

import numpy as np
import pint
import pytest

from brakevib.errors import ParameterError
from brakevib.units import to_si


def test_speed_in_kmh_without_the_registry_is_pints_float():
    """The default km/h of --speed is converted without loading pint's registry, to the
    same float as pint's (bit for bit, over the speeds a user types and random ones)."""
    registry = pint.UnitRegistry()
    speeds = [*range(0, 301), *np.round(np.arange(0, 300, 0.1), 1), *np.random.default_rng(12).uniform(0, 400, 2000)]
    for v in speeds:
        expected = float(registry.Quantity(float(v), "km/h").to("m/s").magnitude)
        assert to_si(float(v), name="speed", si_unit="m/s", default_unit="km/h") == expected, v
        assert to_si(str(float(v)), name="speed", si_unit="m/s", default_unit="km/h") == expected, v


def test_text_with_a_unit_still_goes_through_pint():
    assert to_si("11 m/s", name="speed", si_unit="m/s", default_unit="km/h") == 11.0
    assert to_si("36 km/h", name="speed", si_unit="m/s", default_unit="km/h") == pytest.approx(10.0, rel=1e-15)
    with pytest.raises(ParameterError, match="speed"):
        to_si("4 kN", name="speed", si_unit="m/s", default_unit="km/h")
