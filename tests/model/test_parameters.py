"""Parameters: Table 1 as MODEL.md reads it, presets, validation that names the culprit."""

import math

import pytest

from brakevib import BrakeParameters, ParameterError
from brakevib.model.parameters import PRESETS, STIFFNESS_STUDIES, unit_of
from brakevib.units import KMH, to_si


def test_table1_values_as_model_md_reads_them(table1):
    assert (table1.m1, table1.m2, table1.m3) == (0.135, 8.33, 0.135)
    assert table1.k1 == table1.k3 == table1.k2x == table1.k2y == 2.5e7
    assert table1.k12 == table1.k23 == 3.9e7
    assert table1.c1 == table1.c3 == table1.c2x == table1.c2y == 295
    assert table1.c12 == table1.c23 == 495
    assert (table1.mu_s, table1.mu_m) == (0.57, 0.35)
    assert table1.v_m == pytest.approx(90 * KMH)


def test_friction_coefficients_in_si(table1):
    # MODEL.md: alpha = 0.0132 s/m, beta = 7.04e-6 s^3/m^3
    assert table1.alpha == pytest.approx(0.0132, rel=1e-3)
    assert table1.beta == pytest.approx(7.04e-6, rel=1e-3)


def test_presets_and_studies():
    assert set(PRESETS) == {"table1", "table2", "table3"}
    for name in ("table2", "table3"):
        p = BrakeParameters.preset(name)
        assert p.pressure == 4000 and p.speed == pytest.approx(40 / 3.6)
        assert STIFFNESS_STUDIES[name]["range"] == (1e7, 6e7)
    assert STIFFNESS_STUDIES["table2"]["fields"] == ("k1", "k3")
    assert STIFFNESS_STUDIES["table3"]["fields"] == ("k2x", "k2y")


def test_every_field_documents_its_unit():
    for name, field in BrakeParameters.model_fields.items():
        assert "[" in field.description, name
    assert unit_of("k1") == "N/m" and unit_of("c12") == "N*s/m" and unit_of("mu_s") == ""


@pytest.mark.parametrize(
    "change, culprit",
    [
        ({"m2": 0.0}, "m2"),
        ({"m1": -1.0}, "m1"),
        ({"k12": 0.0}, "k12"),
        ({"v_m": 0.0}, "v_m"),
        ({"c2x": -1.0}, "c2x"),
        ({"mu_m": 0.6}, "mu_m"),
        ({"k1": math.nan}, "k1"),
        ({"c1": math.inf}, "c1"),
        ({"pressure": -1.0}, "pressure"),
        ({"nonsense": 1.0}, "nonsense"),
    ],
)
def test_bad_values_raise_an_error_naming_the_field(table1, change, culprit):
    with pytest.raises(ParameterError) as err:
        table1.with_(**change)
    assert culprit in str(err.value)
    assert "\n" not in str(err.value)


def test_unknown_preset():
    with pytest.raises(ParameterError, match="table9"):
        BrakeParameters.preset("table9")


def test_parameters_are_immutable(table1):
    with pytest.raises(Exception):
        table1.m1 = 1.0


def test_units_at_the_boundary():
    assert to_si("4 kN", name="pressure", si_unit="N") == pytest.approx(4000)
    assert to_si("40", name="speed", si_unit="m/s", default_unit="km/h") == pytest.approx(40 / 3.6)
    assert to_si(36, name="speed", si_unit="m/s", default_unit="km/h") == pytest.approx(10)
    assert to_si("11 m/s", name="speed", si_unit="m/s", default_unit="km/h") == pytest.approx(11)
    assert to_si("90 km/h", name="v_m", si_unit="m/s") == pytest.approx(25)
    assert to_si("1e7 N/m", name="k2x", si_unit="N/m") == 1e7
    with pytest.raises(ParameterError, match="speed"):
        to_si("4 kg", name="speed", si_unit="m/s")
    with pytest.raises(ParameterError, match="pressure"):
        to_si("lots", name="pressure", si_unit="N")


def test_with_text_takes_units(table1):
    p = table1.with_text({"v_m": "90 km/h", "k2x": "10 MN/m", "c12": "500"})
    assert p.v_m == pytest.approx(25) and p.k2x == pytest.approx(1e7) and p.c12 == 500
    with pytest.raises(ParameterError, match="k2x"):
        table1.with_text({"k2x": "3 kg"})
