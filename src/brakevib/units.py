"""Units at the input boundary: turn "40", "11 m/s" or "4 kN" into an SI float.

Inside the package every number is SI (m, s, kg, N). Only text typed by a user (CLI
options, config files) carries units; this module converts it once, with pint, and
raises a :class:`ParameterError` naming the quantity when the unit does not fit.
"""

from __future__ import annotations

import functools

from .errors import ParameterError

KMH = 1.0 / 3.6
"""One km/h in m/s."""
_FACTORS = {("km/h", "m/s"): 1000.0 / 3600.0}
"""Default units converted without loading pint's registry (a second per process): the
float pint itself multiplies by (tests/test_units.py)."""


@functools.cache
def _registry():
    import pint

    return pint.UnitRegistry()


def to_si(value: object, *, name: str, si_unit: str, default_unit: str | None = None) -> float:
    """Convert ``value`` (a number, or text such as ``"4 kN"``) to a float in ``si_unit``.

    A bare number is taken in ``default_unit`` (``si_unit`` when None). Raises
    :class:`ParameterError` naming ``name`` for text that is not a number, or whose unit
    is not of the dimension of ``si_unit``.
    """
    unit = default_unit or si_unit
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ParameterError(f"{name}: expected a number, got {value!r}")
    if isinstance(value, str):
        text = value.strip()
        try:
            value = float(text)
        except ValueError:
            return _parse_with_unit(text, name, si_unit, unit)
    number = float(value)
    if unit == si_unit:
        return number
    return _convert(number, unit, si_unit, name)


def _parse_with_unit(text: str, name: str, si_unit: str, default_unit: str) -> float:
    try:
        quantity = _registry().Quantity(text)
    except Exception:
        raise ParameterError(f"{name}: cannot read {text!r} as a number with a unit (e.g. '1 {si_unit}')") from None
    if quantity.dimensionless:
        return _convert(float(quantity.to("").magnitude), default_unit, si_unit, name)
    try:
        return float(quantity.to(si_unit).magnitude)
    except Exception:
        raise ParameterError(f"{name}: {text!r} has the wrong unit; expected a quantity in {si_unit}") from None


def _convert(number: float, unit: str, si_unit: str, name: str) -> float:
    if unit == si_unit:
        return number
    if (unit, si_unit) in _FACTORS:
        return number * _FACTORS[unit, si_unit]
    try:
        return float(_registry().Quantity(number, unit).to(si_unit).magnitude)
    except Exception:
        raise ParameterError(f"{name}: {number} {unit} cannot be expressed in {si_unit}") from None
